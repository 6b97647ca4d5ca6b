//! Reading files that a hostile or careless user may have replaced: capped in size, regular
//! files only, optionally never through a symbolic link.
//!
//! A FIFO at a file's place would block a reader forever, `/dev/zero` (or a link to it) would
//! fill the memory, and a link inside an output folder can make a run's results come from
//! anywhere. [`read_capped`] opens without blocking (`O_NONBLOCK`), refuses anything but a
//! regular file before reading a byte, and stops after `max_bytes`.
//!
//! ```
//! use pacc_sim::output::read::{read_capped, Links};
//! let dir = tempfile::tempdir().unwrap();
//! let file = dir.path().join("summary.json");
//! std::fs::write(&file, "{}").unwrap();
//! assert_eq!(read_capped(&file, 100, Links::Refuse).unwrap(), b"{}");
//! let too_large = read_capped(&file, 1, Links::Refuse).unwrap_err().to_string();
//! assert!(too_large.contains("larger than 1 bytes"));
//! let link = dir.path().join("link.json");
//! std::os::unix::fs::symlink(&file, &link).unwrap();
//! assert!(read_capped(&link, 100, Links::Refuse).unwrap_err().to_string().contains("symbolic link"));
//! assert!(read_capped(&link, 100, Links::Follow).is_ok());
//! let folder = read_capped(dir.path(), 100, Links::Follow).unwrap_err().to_string();
//! assert!(folder.contains("a folder"));
//! let device = read_capped("/dev/zero".as_ref(), 100, Links::Follow).unwrap_err();
//! assert!(device.to_string().contains("a device"));
//! ```

use std::fs::OpenOptions;
use std::io::Read;
use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
use std::path::Path;

/// What to do with a symbolic link at the file's own name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Links {
    /// Read the file it points to (input files named on the command line).
    Follow,
    /// Refuse it (files inside an output folder).
    Refuse,
}

/// What a file that is not a regular file is, for messages (`a folder`, `a FIFO (named
/// pipe)`, `a device`, ...).
pub fn kind_of(t: std::fs::FileType) -> &'static str {
    if t.is_dir() {
        "a folder"
    } else if t.is_fifo() {
        "a FIFO (named pipe)"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_char_device() || t.is_block_device() {
        "a device"
    } else if t.is_symlink() {
        "a symbolic link"
    } else {
        "not a regular file"
    }
}

/// Why a file was not read. Its text is one phrase without the path (the caller names the
/// file): `is a FIFO (named pipe), not a regular file`, `is larger than N bytes (M bytes)`,
/// `is a symbolic link, which is not read here`, `cannot read the file: <OS error>`.
#[derive(Debug)]
pub enum ReadError {
    /// A symbolic link where links are refused.
    Link,
    /// Not a regular file: what it is ([`kind_of`]).
    NotRegular(&'static str),
    /// Larger than the cap.
    TooLarge {
        /// The cap, bytes.
        max_bytes: u64,
        /// The file's size, when known, bytes.
        len: Option<u64>,
    },
    /// Not UTF-8 text ([`read_text_capped`]).
    NotText(std::string::FromUtf8Error),
    /// The OS refused to open or read it.
    Io(std::io::Error),
}

impl std::fmt::Display for ReadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReadError::Link => write!(f, "is a symbolic link, which is not read here"),
            ReadError::NotRegular(what) => write!(f, "is {what}, not a regular file"),
            ReadError::TooLarge {
                max_bytes,
                len: Some(len),
            } => write!(f, "is larger than {max_bytes} bytes ({len} bytes)"),
            ReadError::TooLarge {
                max_bytes,
                len: None,
            } => {
                write!(f, "is larger than {max_bytes} bytes")
            }
            ReadError::NotText(e) => write!(f, "is not UTF-8 text: {e}"),
            ReadError::Io(e) => write!(f, "cannot read the file: {e}"),
        }
    }
}

impl std::error::Error for ReadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ReadError::Io(e) => Some(e),
            ReadError::NotText(e) => Some(e),
            _ => None,
        }
    }
}

/// Reads at most `max_bytes` of the regular file `path` ([`ReadError`] says why not).
pub fn read_capped(path: &Path, max_bytes: u64, links: Links) -> Result<Vec<u8>, ReadError> {
    if links == Links::Refuse {
        if let Ok(m) = std::fs::symlink_metadata(path) {
            if m.file_type().is_symlink() {
                return Err(ReadError::Link);
            }
        }
    }
    let mut flags = libc::O_NONBLOCK | libc::O_CLOEXEC;
    if links == Links::Refuse {
        flags |= libc::O_NOFOLLOW;
    }
    let file = OpenOptions::new()
        .read(true)
        .custom_flags(flags)
        .open(path)
        .map_err(|e| match e.raw_os_error() {
            Some(libc::ELOOP) => ReadError::Link,
            _ => ReadError::Io(e),
        })?;
    let meta = file.metadata().map_err(ReadError::Io)?;
    if !meta.file_type().is_file() {
        return Err(ReadError::NotRegular(kind_of(meta.file_type())));
    }
    if meta.len() > max_bytes {
        return Err(ReadError::TooLarge {
            max_bytes,
            len: Some(meta.len()),
        });
    }
    let mut bytes = Vec::new();
    file.take(max_bytes + 1)
        .read_to_end(&mut bytes)
        .map_err(ReadError::Io)?;
    if bytes.len() as u64 > max_bytes {
        return Err(ReadError::TooLarge {
            max_bytes,
            len: None,
        });
    }
    Ok(bytes)
}

/// [`read_capped`] as UTF-8 text.
pub fn read_text_capped(path: &Path, max_bytes: u64, links: Links) -> Result<String, ReadError> {
    let bytes = read_capped(path, max_bytes, links)?;
    String::from_utf8(bytes).map_err(ReadError::NotText)
}
