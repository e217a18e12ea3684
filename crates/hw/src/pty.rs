//! A pseudo-terminal pair for the robot emulator: `biped emulate` prints the slave's path, the
//! host opens that path as if it were the robot's serial port, and the emulator serves the
//! master end.
//!
//! The pair comes from `serialport::TTYPort::pair`, which sets the slave to raw mode (no echo,
//! no newline translation: the protocol is binary). We keep our own copy of the slave open
//! until the host's first byte arrives, because until some process holds the slave a read on
//! the master reports a hang-up; after that we close it, so that the host closing its end is
//! seen as the hang-up that ends the emulator's run. To serve another host after that
//! ([`Pty::wait_for_host`]), the master is watched until some process opens the slave again:
//! the kernel reports the hang-up on the master until then, and clears it when the slave
//! is opened. (Holding the slave open again ourselves would also work, but a host that was
//! killed can leave the slave in exclusive mode, `TIOCEXCL`, which only the next host's
//! serial library clears for itself.)

use crate::error::HwError;
use crate::port::{Port, Received};
use serialport::{ClearBuffer, SerialPort, TTYPort};
use std::io;
use std::os::unix::io::AsRawFd;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// The master end of a pseudo-terminal, and the path of its slave end.
pub struct Pty {
    master: TTYPort,
    keepalive: Option<TTYPort>,
    slave_path: String,
    name: String,
}

/// Open a new pseudo-terminal pair.
pub fn open_pty() -> Result<Pty, HwError> {
    let (master, slave) = TTYPort::pair().map_err(|e| HwError::Pty {
        what: "open a pseudo-terminal pair".into(),
        source: e.into(),
    })?;
    let slave_path = slave.name().ok_or_else(|| HwError::Pty {
        what: "find the slave's path".into(),
        source: io::Error::other("the pty has no name"),
    })?;
    Ok(Pty {
        master,
        keepalive: Some(slave),
        name: format!("pty master of {slave_path}"),
        slave_path,
    })
}

impl Pty {
    /// The device path the host opens (`/dev/pts/N`).
    pub fn slave_path(&self) -> &str {
        &self.slave_path
    }

    /// Whether the host has sent anything yet (after which its hang-up ends the link).
    pub fn host_seen(&self) -> bool {
        self.keepalive.is_none()
    }

    /// After a host hung up: discard what it left unread, then wait until a process opens the
    /// slave again (the next host), or `stop` is set. Whether a host came.
    pub fn wait_for_host(&mut self, stop: &AtomicBool) -> Result<bool, HwError> {
        let pty_err = |what: &str, source: io::Error| HwError::Pty {
            what: what.into(),
            source,
        };
        // Best effort: with no slave open there may be nothing the kernel lets us flush.
        let _ = self.master.clear(ClearBuffer::All);
        let fd = self.master.as_raw_fd();
        loop {
            if stop.load(Ordering::SeqCst) {
                return Ok(false);
            }
            match poll_fd(fd, libc::POLLIN, HOST_POLL)
                .map_err(|e| pty_err("wait for the next host", e))?
            {
                // No slave open: the master reports a hang-up at once, every time.
                Some(r) if r & (libc::POLLHUP | libc::POLLERR) != 0 => {
                    std::thread::sleep(HOST_POLL)
                }
                // Bytes, or quiet with the slave open: a host is there.
                _ => return Ok(true),
            }
        }
    }
}

/// How often [`Pty::wait_for_host`] looks for the next host (and at the stop flag).
const HOST_POLL: Duration = Duration::from_millis(20);

/// `poll(2)` one descriptor for `events`, waiting at most `timeout` (rounded up to a
/// millisecond, so that a short wait does not become a busy loop).
fn poll_fd(fd: i32, events: i16, timeout: Duration) -> io::Result<Option<i16>> {
    let ms = timeout.as_micros().div_ceil(1000).min(i32::MAX as u128) as i32;
    let mut pfd = libc::pollfd {
        fd,
        events,
        revents: 0,
    };
    // SAFETY: `pfd` is a valid pollfd for the duration of the call and we pass a count of one.
    let r = unsafe { libc::poll(&mut pfd, 1, ms) };
    if r < 0 {
        let e = io::Error::last_os_error();
        return if e.kind() == io::ErrorKind::Interrupted {
            Ok(None)
        } else {
            Err(e)
        };
    }
    Ok(if r == 0 { None } else { Some(pfd.revents) })
}

impl Port for Pty {
    fn name(&self) -> &str {
        &self.name
    }

    fn read_some(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<Received> {
        let fd = self.master.as_raw_fd();
        let Some(revents) = poll_fd(fd, libc::POLLIN, timeout)? else {
            return Ok(Received::TimedOut);
        };
        if revents & libc::POLLIN != 0 {
            // SAFETY: `buf` is valid for writes of `buf.len()` bytes.
            let n = unsafe { libc::read(fd, buf.as_mut_ptr().cast(), buf.len()) };
            if n > 0 {
                self.keepalive = None;
                return Ok(Received::Bytes(n as usize));
            }
            if n == 0 {
                return Ok(Received::HungUp);
            }
            let e = io::Error::last_os_error();
            // Linux reports the slave's last close as EIO on the master.
            return match e.raw_os_error() {
                Some(libc::EIO) => Ok(Received::HungUp),
                Some(libc::EAGAIN) | Some(libc::EINTR) => Ok(Received::TimedOut),
                _ => Err(e),
            };
        }
        if revents & (libc::POLLHUP | libc::POLLERR) != 0 {
            return Ok(Received::HungUp);
        }
        Ok(Received::TimedOut)
    }

    fn write_all(&mut self, mut bytes: &[u8]) -> io::Result<()> {
        let fd = self.master.as_raw_fd();
        while !bytes.is_empty() {
            // The host may have stopped reading; do not block forever on a full pty buffer.
            match poll_fd(fd, libc::POLLOUT, Duration::from_millis(500))? {
                Some(r) if r & libc::POLLOUT != 0 => {}
                Some(_) => {
                    return Err(io::Error::new(
                        io::ErrorKind::BrokenPipe,
                        "the host closed the pseudo-terminal",
                    ))
                }
                None => {
                    return Err(io::Error::new(
                        io::ErrorKind::TimedOut,
                        "the host does not read the pseudo-terminal",
                    ))
                }
            }
            // SAFETY: `bytes` is valid for reads of `bytes.len()` bytes.
            let n = unsafe { libc::write(fd, bytes.as_ptr().cast(), bytes.len()) };
            if n < 0 {
                let e = io::Error::last_os_error();
                if e.kind() == io::ErrorKind::Interrupted || e.kind() == io::ErrorKind::WouldBlock {
                    continue;
                }
                return Err(e);
            }
            bytes = &bytes[n as usize..];
        }
        Ok(())
    }
}
