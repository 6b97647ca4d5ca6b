//! Output integrity: what keeps the files of a run or a study whole when two writers meet, a
//! signal arrives, the disk fills up or a path is hostile.
//!
//! - [`lock`]: advisory locks on output folders, so that a second writer is refused at once
//!   and names the holder's pid ([`FolderLock`]);
//! - [`stop`]: SIGINT / SIGTERM turned into a stop request that the episode loop and the sweep
//!   poll ([`stop::install_handlers`], [`stop::requested`]);
//! - [`read`]: files read capped in size, regular files only, optionally never through a
//!   link ([`read::read_capped`]);
//! - [`files`]: files written under temporary names and renamed into place, never through a
//!   symbolic link ([`write_file`], [`RunFolder`]), and write errors that name the path and
//!   the OS error ([`OutputError`]).
//!
//! The user documentation (exit codes, what is on disk after each kind of ending) is the
//! README's "Exit codes and files on disk".

pub mod files;
pub mod lock;
pub mod read;
pub mod stop;

pub use files::{error_chain, write_file, OutputError, RunFolder};
pub use lock::{FolderLock, LockError};
