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
//! assert!(read_capped(&file, 1, Links::Refuse).unwrap_err().contains("larger than 1 bytes"));
//! let link = dir.path().join("link.json");
//! std::os::unix::fs::symlink(&file, &link).unwrap();
//! assert!(read_capped(&link, 100, Links::Refuse).unwrap_err().contains("symbolic link"));
//! assert!(read_capped(&link, 100, Links::Follow).is_ok());
//! assert!(read_capped(dir.path(), 100, Links::Follow).unwrap_err().contains("a folder"));
//! assert!(read_capped("/dev/zero".as_ref(), 100, Links::Follow)
//!     .unwrap_err()
//!     .contains("a device"));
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

/// Reads at most `max_bytes` of the regular file `path`. Errors are one phrase without the
/// path (the caller names the file): `is a FIFO (named pipe), not a regular file`, `is larger
/// than N bytes`, `is a symbolic link ...`, or the OS error.
pub fn read_capped(path: &Path, max_bytes: u64, links: Links) -> Result<Vec<u8>, String> {
    if links == Links::Refuse {
        if let Ok(m) = std::fs::symlink_metadata(path) {
            if m.file_type().is_symlink() {
                return Err("is a symbolic link, which is not read here".into());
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
            Some(libc::ELOOP) => "is a symbolic link, which is not read here".to_string(),
            _ => format!("cannot read the file: {e}"),
        })?;
    let meta = file
        .metadata()
        .map_err(|e| format!("cannot read the file: {e}"))?;
    if !meta.file_type().is_file() {
        return Err(format!(
            "is {}, not a regular file",
            kind_of(meta.file_type())
        ));
    }
    if meta.len() > max_bytes {
        return Err(format!(
            "is larger than {max_bytes} bytes ({} bytes)",
            meta.len()
        ));
    }
    let mut bytes = Vec::new();
    file.take(max_bytes + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("cannot read the file: {e}"))?;
    if bytes.len() as u64 > max_bytes {
        return Err(format!("is larger than {max_bytes} bytes"));
    }
    Ok(bytes)
}

/// [`read_capped`] as UTF-8 text.
pub fn read_text_capped(path: &Path, max_bytes: u64, links: Links) -> Result<String, String> {
    let bytes = read_capped(path, max_bytes, links)?;
    String::from_utf8(bytes).map_err(|e| format!("is not UTF-8 text: {e}"))
}
