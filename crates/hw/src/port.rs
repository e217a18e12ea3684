//! A byte link with read timeouts: the serial port the host opens with the `serialport` crate,
//! the pseudo-terminal master the emulator serves (`crate::pty`), or an in-memory link in
//! tests. Both protocol ends are written against this trait so that the same code runs over
//! real hardware, a pty and a test double.

use std::io;
use std::time::Duration;

/// What one read brought.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Received {
    /// This many bytes were put at the start of the buffer (at least one).
    Bytes(usize),
    /// Nothing arrived within the timeout.
    TimedOut,
    /// The other end closed the link (the device was unplugged, the pty's other side closed).
    HungUp,
}

/// A bidirectional byte link.
pub trait Port: Send {
    /// A name for messages: the device path.
    fn name(&self) -> &str;

    /// Wait at most `timeout` for bytes and read what is there.
    fn read_some(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<Received>;

    /// Write all of `bytes`; a link that cannot take them within a reasonable time is an error.
    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()>;
}

/// How long a write may block before the link counts as stuck: a full frame takes under 8 ms
/// at 115200 baud, so half a second means the device no longer reads.
const WRITE_TIMEOUT: Duration = Duration::from_millis(500);

/// A serial device opened with the `serialport` crate.
pub struct SerialLink {
    port: Box<dyn serialport::SerialPort>,
    name: String,
}

impl SerialLink {
    /// Open `path` at `baud_rate`, 8 data bits, no parity, one stop bit, no flow control.
    pub fn open(path: &str, baud_rate: u32) -> Result<SerialLink, serialport::Error> {
        let port = serialport::new(path, baud_rate)
            .data_bits(serialport::DataBits::Eight)
            .parity(serialport::Parity::None)
            .stop_bits(serialport::StopBits::One)
            .flow_control(serialport::FlowControl::None)
            .timeout(WRITE_TIMEOUT)
            .open()?;
        Ok(SerialLink {
            port,
            name: path.to_string(),
        })
    }
}

impl Port for SerialLink {
    fn name(&self) -> &str {
        &self.name
    }

    fn read_some(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<Received> {
        // A zero timeout would make serialport's poll return at once even with bytes on the
        // way; one millisecond is below any frame time.
        self.port
            .set_timeout(timeout.max(Duration::from_millis(1)))
            .map_err(io::Error::from)?;
        loop {
            return match self.port.read(buf) {
                Ok(0) => Ok(Received::HungUp),
                Ok(n) => Ok(Received::Bytes(n)),
                Err(e) if e.kind() == io::ErrorKind::TimedOut => Ok(Received::TimedOut),
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) if e.kind() == io::ErrorKind::BrokenPipe => Ok(Received::HungUp),
                Err(e) => Err(e),
            };
        }
    }

    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.port
            .set_timeout(WRITE_TIMEOUT)
            .map_err(io::Error::from)?;
        // No flush: serialport's flush is tcdrain, which on a pseudo-terminal waits for the
        // other side to read and has no timeout; the kernel sends the bytes without it.
        io::Write::write_all(&mut self.port, bytes)
    }
}
