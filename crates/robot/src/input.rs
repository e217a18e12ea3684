//! Reading the files a command is given (scenarios, checkpoints, a sweep's partial tables):
//! regular files only, up to a size limit, as UTF-8 text.
//!
//! Why: a path may name something that is not a file. `/dev/urandom` never ends (read whole, it
//! fills memory until the kernel kills the process), a FIFO blocks its reader until a writer
//! comes (so the run cannot even be stopped by a signal), a directory cannot be read at all.
//! So the file's type is checked before it is opened, the file is opened without blocking, its
//! type and size are checked again on the open handle (it may have been replaced in between),
//! and the read itself stops one byte past the limit, so a file that grows while it is read is
//! refused too.

use std::fs::{File, OpenOptions};
use std::io::Read;
use std::path::Path;

/// The largest scenario file read, bytes (4 MiB). The shipped scenarios are about 32 KB; a
/// scenario holds settings, never weights, so anything near this is not a scenario.
pub const MAX_SCENARIO_BYTES: u64 = 4 << 20;

/// The largest checkpoint (or sweep partial table) read, bytes (64 MiB). The largest
/// checkpoint in `results/` is 129 KB; a checkpoint grows by about 250 bytes an episode, so
/// this holds some 200,000 episodes more, or CMACs hundreds of times larger than the shipped
/// ones.
pub const MAX_CHECKPOINT_BYTES: u64 = 64 << 20;

/// Why an input file was not read.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// The path names a directory, a FIFO, a device or a socket.
    #[error("{file}: is {kind}, not a regular file")]
    NotAFile {
        /// The path, as given.
        file: String,
        /// What it is instead ("a directory", "a FIFO (named pipe)", ...).
        kind: &'static str,
    },
    /// The file is larger than the limit for its kind.
    #[error("{file}: is {size} bytes, over the {limit_mib} MiB limit for {what}")]
    TooLarge {
        /// The path, as given.
        file: String,
        /// Its size, bytes (at least: a growing file is measured up to the limit).
        size: u64,
        /// The limit, MiB.
        limit_mib: u64,
        /// What the file was read as ("a scenario", "a checkpoint").
        what: &'static str,
    },
    /// The file is not UTF-8 text.
    #[error("{file}: is not UTF-8 text (not {what})")]
    NotText {
        /// The path, as given.
        file: String,
        /// What the file was read as.
        what: &'static str,
    },
    /// The operating system could not open or read it (missing, no permission, I/O error).
    #[error("{file}: cannot be read: {source}")]
    Read {
        /// The path, as given.
        file: String,
        /// The operating system's error.
        source: std::io::Error,
    },
}

impl InputError {
    /// What is wrong, without the file's name (for errors that name the file themselves).
    pub fn problem(&self) -> String {
        let text = self.to_string();
        let file = match self {
            InputError::NotAFile { file, .. }
            | InputError::TooLarge { file, .. }
            | InputError::NotText { file, .. }
            | InputError::Read { file, .. } => file,
        };
        text.strip_prefix(&format!("{file}: "))
            .unwrap_or(&text)
            .to_string()
    }
}

/// Read `path` as text if it is a regular file of at most `limit` bytes; `what` names the
/// kind of file in errors ("a scenario"). Never blocks on a FIFO or a device.
pub fn read_text(path: &Path, limit: u64, what: &'static str) -> Result<String, InputError> {
    let file = path.display().to_string();
    let read_err = |source| InputError::Read {
        file: file.clone(),
        source,
    };
    // Before opening: opening a FIFO for reading blocks until a writer opens it.
    let meta = std::fs::metadata(path).map_err(read_err)?;
    check_kind(&file, &meta)?;
    check_size(&file, meta.len(), limit, what)?;
    let opened = open_nonblocking(path).map_err(read_err)?;
    // Again on the handle: the path may have been replaced since it was looked at.
    let meta = opened.metadata().map_err(read_err)?;
    check_kind(&file, &meta)?;
    check_size(&file, meta.len(), limit, what)?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    opened
        .take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(read_err)?;
    check_size(&file, bytes.len() as u64, limit, what)?;
    String::from_utf8(bytes).map_err(|_| InputError::NotText { file, what })
}

fn check_kind(file: &str, meta: &std::fs::Metadata) -> Result<(), InputError> {
    if meta.is_file() {
        return Ok(());
    }
    Err(InputError::NotAFile {
        file: file.to_string(),
        kind: kind_of(meta),
    })
}

fn check_size(file: &str, size: u64, limit: u64, what: &'static str) -> Result<(), InputError> {
    if size <= limit {
        return Ok(());
    }
    Err(InputError::TooLarge {
        file: file.to_string(),
        size,
        limit_mib: limit >> 20,
        what,
    })
}

/// What a path that is not a regular file is, in words.
fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    let t = meta.file_type();
    if t.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    "not a regular file"
}

#[cfg(unix)]
fn open_nonblocking(path: &Path) -> std::io::Result<File> {
    use std::os::unix::fs::OpenOptionsExt;
    // O_NONBLOCK: should the path have become a FIFO since it was looked at, the open returns
    // at once instead of waiting for a writer (the handle's type is checked next). On a
    // regular file the flag changes nothing.
    OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
}

#[cfg(not(unix))]
fn open_nonblocking(path: &Path) -> std::io::Result<File> {
    OpenOptions::new().read(true).open(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir()
            .join("biped-input-tests")
            .join(format!("{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_small_text_file_is_read_whole() {
        let dir = scratch("small");
        let path = dir.join("s.json");
        std::fs::write(&path, "{}").unwrap();
        assert_eq!(read_text(&path, 2, "a scenario").unwrap(), "{}");
        let e = read_text(&path, 1, "a scenario").unwrap_err();
        assert!(matches!(e, InputError::TooLarge { size: 2, .. }), "{e}");
        std::fs::write(&path, [0xff, 0xfe]).unwrap();
        assert!(matches!(
            read_text(&path, 10, "a scenario"),
            Err(InputError::NotText { .. })
        ));
    }

    #[test]
    fn a_directory_and_a_device_are_refused_without_reading() {
        let dir = scratch("kinds");
        let e = read_text(&dir, MAX_SCENARIO_BYTES, "a scenario").unwrap_err();
        assert!(e.to_string().contains("is a directory"), "{e}");
        #[cfg(unix)]
        {
            let e =
                read_text(Path::new("/dev/zero"), MAX_SCENARIO_BYTES, "a scenario").unwrap_err();
            assert!(e.to_string().contains("character device"), "{e}");
        }
        let e = read_text(&dir.join("missing"), 10, "a scenario").unwrap_err();
        assert!(matches!(e, InputError::Read { .. }), "{e}");
    }
}
