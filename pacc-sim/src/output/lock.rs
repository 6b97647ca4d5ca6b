//! Advisory locks on output folders.
//!
//! A folder that is written holds a lock file, [`LOCK_FILE`], with POSIX record locks
//! (`fcntl(F_SETLK)`) on it:
//!
//! - a single run locks the whole file of its run folder;
//! - a sweep locks one byte per run of its shard (byte `k + 1` for run `k` of the matrix), so
//!   that shards of one study may share a folder while two sweeps of overlapping run sets (the
//!   same array submitted twice) cannot;
//! - `merge` locks the whole file of its target folder (no sweep may run into it meanwhile);
//! - a single run into a study's run folder (`<study>/runs/<name>`) locks the study folder's
//!   whole file besides its own run folder's, so it never writes beside a sweep, a merge or a
//!   report of that study;
//! - `report` locks one byte far beyond the runs' (two reports of a folder exclude each
//!   other, a sweep goes on);
//! - byte 0 serialises the set-up of a study folder (its `study.toml` and `fingerprint`) between
//!   shards that start together ([`FolderLock::during_setup`]).
//!
//! Locks are taken without waiting: a second writer is refused at once, and the error names the
//! process that holds the lock (`F_GETLK`). The kernel drops the locks when the holder exits,
//! however it exits (even SIGKILL), so a stale lock file never blocks anyone; the file itself
//! stays (removing it would race with a writer that has just opened it).
//!
//! Limits: the locks are advisory (a program that does not take them is not stopped); they hold
//! between processes, not between threads of one process; on NFS they work through the lock
//! manager (NFSv4, or `lockd` for v3; a mount with `nolock` makes them local to each machine)
//! and the holder's pid may be reported as 0 or as a pid on another machine; some cluster file
//! systems need a client setting for locks that hold across machines (Lustre's `flock` mount
//! option where it is not the default, BeeGFS's `tuneUseGlobalFileLocks`).
//!
//! ```
//! use pacc_sim::output::FolderLock;
//! let dir = tempfile::tempdir().unwrap();
//! let lock = FolderLock::whole(dir.path()).unwrap();
//! assert!(dir.path().join(".lock").exists());
//! drop(lock); // released; the next writer gets it
//! assert!(FolderLock::whole(dir.path()).is_ok());
//! ```

use std::fmt;
use std::fs::{File, OpenOptions};
use std::os::fd::AsRawFd;
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};

/// Name of the lock file in a locked folder.
pub const LOCK_FILE: &str = ".lock";

/// Why a folder could not be locked.
#[derive(Debug)]
pub enum LockError {
    /// Another process holds a conflicting lock: nothing was written.
    Held {
        /// The locked folder.
        dir: PathBuf,
        /// The holder's pid as the kernel reports it (0 when unknown, e.g. on NFS).
        pid: i32,
    },
    /// The lock file is a symbolic link (never followed): the folder is refused.
    Link {
        /// The lock file.
        path: PathBuf,
    },
    /// The lock file could not be created or locked.
    Io {
        /// The lock file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
}

impl fmt::Display for LockError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LockError::Held { dir, pid } => {
                let who = if *pid > 0 {
                    format!("process {pid}")
                } else {
                    "another process (pid unknown: on another machine, or just ended)".to_string()
                };
                write!(
                    f,
                    "{}: is being written by {who}, which holds the lock on {}; nothing was \
                     changed: wait for it to end or choose another output folder",
                    dir.display(),
                    dir.join(LOCK_FILE).display()
                )
            }
            LockError::Link { path } => write!(
                f,
                "{}: is a symbolic link, not a lock file; nothing was changed",
                path.display()
            ),
            LockError::Io { path, source } => {
                write!(f, "{}: cannot lock: {source}", path.display())
            }
        }
    }
}

impl std::error::Error for LockError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            LockError::Io { source, .. } => Some(source),
            LockError::Held { .. } | LockError::Link { .. } => None,
        }
    }
}

/// Held locks on one folder's lock file; released when dropped (or when the process ends).
#[derive(Debug)]
pub struct FolderLock {
    /// The open lock file, kept open for the locks' lifetime (closing it releases every lock
    /// of this process on it).
    file: File,
    path: PathBuf,
    /// Whether the locks cover the whole file (byte 0, the set-up byte, included).
    whole: bool,
}

/// The byte of the lock file that a report locks: beyond every run's byte (a study has at
/// most a few million runs).
const REPORT_BYTE: u64 = 1 << 40;

/// A byte range of the lock file: `(start, len)`, `len == 0` meaning "to the end and beyond".
type Range = (u64, u64);

impl FolderLock {
    /// Locks all of `dir` (created when missing) for writing: refused when any other writer
    /// holds any part of it.
    pub fn whole(dir: &Path) -> Result<FolderLock, LockError> {
        FolderLock::ranges(dir, &[(0, 0)], true)
    }

    /// Locks the runs `indices` (0-based positions in the study's run list) of the study
    /// folder `dir` (created when missing): refused when another writer holds one of them, or
    /// the whole folder.
    pub fn runs(dir: &Path, indices: &[usize]) -> Result<FolderLock, LockError> {
        let mut ranges: Vec<Range> = Vec::new();
        let mut sorted: Vec<u64> = indices.iter().map(|&k| k as u64 + 1).collect();
        sorted.sort_unstable();
        sorted.dedup();
        // Consecutive runs as one range: one system call for an unsharded sweep.
        for b in sorted {
            match ranges.last_mut() {
                Some((start, len)) if *start + *len == b => *len += 1,
                _ => ranges.push((b, 1)),
            }
        }
        FolderLock::ranges(dir, &ranges, true)
    }

    /// Locks the report of the study folder `dir` (its `report/` folder): refused while another
    /// report or a whole-folder writer (`merge`, a single run of the study) holds it; sweeps
    /// lock only their runs and go on meanwhile.
    pub fn report(dir: &Path) -> Result<FolderLock, LockError> {
        FolderLock::ranges(dir, &[(REPORT_BYTE, 1)], true)
    }

    /// A shared (read) lock on all of `dir` when it has a lock file: refused while a writer
    /// holds any part of it. `None` when the folder has no lock file (no writer ever locked it).
    pub fn shared_if_locked(dir: &Path) -> Result<Option<FolderLock>, LockError> {
        if !dir.join(LOCK_FILE).is_file() {
            return Ok(None);
        }
        FolderLock::ranges(dir, &[(0, 0)], false).map(Some)
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Runs `setup` holding the set-up byte of the folder, waiting (briefly: a set-up writes two
    /// small files) for another process's set-up to end. A whole-folder lock holds it already.
    pub fn during_setup<T>(&self, setup: impl FnOnce() -> T) -> Result<T, LockError> {
        if self.whole {
            return Ok(setup());
        }
        let io = |source| LockError::Io {
            path: self.path.clone(),
            source,
        };
        fcntl(&self.file, libc::F_SETLKW, (0, 1), libc::F_WRLCK).map_err(io)?;
        let result = setup();
        fcntl(&self.file, libc::F_SETLK, (0, 1), libc::F_UNLCK).map_err(io)?;
        Ok(result)
    }

    fn ranges(dir: &Path, ranges: &[Range], exclusive: bool) -> Result<FolderLock, LockError> {
        let path = dir.join(LOCK_FILE);
        let io = |source| LockError::Io {
            path: path.clone(),
            source,
        };
        if exclusive {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let file = OpenOptions::new()
            .read(true)
            .write(exclusive)
            .create(exclusive)
            .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
            .mode(0o644)
            .open(&path)
            .map_err(|e| match e.raw_os_error() {
                Some(libc::ELOOP) => LockError::Link { path: path.clone() },
                _ => io(e),
            })?;
        for &range in ranges {
            if let Err(e) = set_lock(&file, range, exclusive) {
                let busy = matches!(e.raw_os_error(), Some(libc::EAGAIN) | Some(libc::EACCES));
                if !busy {
                    return Err(io(e));
                }
                let pid = holder(&file, range, exclusive).unwrap_or(0);
                return Err(LockError::Held {
                    dir: dir.to_path_buf(),
                    pid,
                });
            }
        }
        let whole = ranges.iter().any(|r| r.0 == 0);
        Ok(FolderLock { file, path, whole })
    }
}

/// The `flock` record of `range` for a lock of `kind` (`F_WRLCK`, `F_RDLCK`, `F_UNLCK`).
fn flock_of(range: Range, kind: libc::c_int) -> libc::flock {
    // SAFETY: `flock` is a plain C struct; all-zero is a valid value of every field.
    let mut fl: libc::flock = unsafe { std::mem::zeroed() };
    fl.l_type = kind as libc::c_short;
    fl.l_whence = libc::SEEK_SET as libc::c_short;
    fl.l_start = range.0 as libc::off_t;
    fl.l_len = range.1 as libc::off_t;
    fl
}

fn kind(exclusive: bool) -> libc::c_int {
    if exclusive {
        libc::F_WRLCK
    } else {
        libc::F_RDLCK
    }
}

/// `fcntl(F_SETLK)`: takes the lock or fails at once.
fn set_lock(file: &File, range: Range, exclusive: bool) -> std::io::Result<()> {
    fcntl(file, libc::F_SETLK, range, kind(exclusive))
}

/// `fcntl(command)` (`F_SETLK`, `F_SETLKW`) with a lock of `kind` on `range`.
fn fcntl(
    file: &File,
    command: libc::c_int,
    range: Range,
    kind: libc::c_int,
) -> std::io::Result<()> {
    let fl = flock_of(range, kind);
    loop {
        // SAFETY: the descriptor is open for the call's duration and `fl` is a valid `flock`.
        let r = unsafe { libc::fcntl(file.as_raw_fd(), command, &fl) };
        if r != -1 {
            return Ok(());
        }
        let e = std::io::Error::last_os_error();
        // A signal (SIGINT, SIGTERM: handled, not fatal) interrupts a waiting F_SETLKW.
        if e.kind() != std::io::ErrorKind::Interrupted {
            return Err(e);
        }
    }
}

/// `fcntl(F_GETLK)`: the pid of a process holding a lock that conflicts with `range`.
fn holder(file: &File, range: Range, exclusive: bool) -> Option<i32> {
    let mut fl = flock_of(range, kind(exclusive));
    // SAFETY: as in `set_lock`; the kernel fills `fl` in.
    let r = unsafe { libc::fcntl(file.as_raw_fd(), libc::F_GETLK, &mut fl) };
    (r != -1 && fl.l_type != libc::F_UNLCK as libc::c_short).then_some(fl.l_pid)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Another process (Python's `fcntl.lockf`, the same POSIX record locks) holds the bytes of
    /// runs 0 and 1: those runs and the whole folder are refused with its pid, run 2 is free.
    #[test]
    fn runs_held_by_another_process_are_refused_with_its_pid_and_the_others_are_free() {
        let dir = tempfile::tempdir().unwrap();
        drop(FolderLock::whole(dir.path()).unwrap()); // creates the lock file
        let script = "import fcntl, sys\n\
                      f = open(sys.argv[1], 'r+')\n\
                      fcntl.lockf(f, fcntl.LOCK_EX | fcntl.LOCK_NB, 2, 1)\n\
                      print('locked', flush=True)\n\
                      sys.stdin.read()\n";
        let Ok(mut holder) = std::process::Command::new("python3")
            .args(["-c", script])
            .arg(dir.path().join(LOCK_FILE))
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .spawn()
        else {
            eprintln!("skipped: python3 is not available");
            return;
        };
        let mut line = String::new();
        std::io::BufRead::read_line(
            &mut std::io::BufReader::new(holder.stdout.take().unwrap()),
            &mut line,
        )
        .unwrap();
        assert_eq!(line.trim(), "locked");
        let pid = holder.id() as i32;
        for refused in [
            FolderLock::runs(dir.path(), &[1]),
            FolderLock::whole(dir.path()),
        ] {
            match refused {
                Err(LockError::Held { pid: p, .. }) => assert_eq!(p, pid),
                other => panic!("{other:?}"),
            }
        }
        let e = FolderLock::runs(dir.path(), &[0, 2]).unwrap_err();
        assert!(e.to_string().contains(&format!("process {pid}")), "{e}");
        assert!(FolderLock::runs(dir.path(), &[2, 3]).is_ok());
        drop(holder.stdin.take()); // the holder ends, its locks go with it
        holder.wait().unwrap();
        assert!(FolderLock::whole(dir.path()).is_ok());
    }

    #[test]
    fn the_lock_file_is_created_in_the_folder_and_never_followed_through_a_link() {
        let dir = tempfile::tempdir().unwrap();
        let lock = FolderLock::runs(dir.path(), &[3, 0, 1, 2, 7]).unwrap();
        assert_eq!(lock.path(), dir.path().join(LOCK_FILE));
        drop(lock);
        // A lock file that is a symbolic link is refused (O_NOFOLLOW), its target untouched.
        let other = tempfile::tempdir().unwrap();
        let target = other.path().join("victim");
        std::fs::write(&target, "keep").unwrap();
        std::os::unix::fs::symlink(&target, other.path().join(LOCK_FILE)).unwrap();
        let e = FolderLock::whole(other.path()).unwrap_err();
        assert!(matches!(e, LockError::Link { .. }), "{e}");
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep");
    }
}
