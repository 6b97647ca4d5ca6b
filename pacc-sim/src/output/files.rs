//! Files written under temporary names and renamed into place, never through a symbolic link.
//!
//! A run folder holds one run's files or none of a finished run: the log is written as
//! `.run.mcap.partial` and the summary as a temporary file; [`RunFolder::commit`] renames them
//! into place at the end, summary last. A rename replaces a symbolic link at the final name
//! instead of writing through it, and temporary files are created with `O_EXCL`, which does not
//! follow links either.
//!
//! ```
//! use pacc_sim::output::write_file;
//! let dir = tempfile::tempdir().unwrap();
//! let victim = dir.path().join("victim.txt");
//! std::fs::write(&victim, "keep").unwrap();
//! let path = dir.path().join("table.csv");
//! std::os::unix::fs::symlink(&victim, &path).unwrap();
//! write_file(&path, b"a,b\n").unwrap();
//! assert_eq!(std::fs::read_to_string(&path).unwrap(), "a,b\n");
//! assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep"); // the link was replaced
//! ```

use std::fmt;
use std::fs::OpenOptions;
use std::io::Write;
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};

/// A run's summary.
pub const SUMMARY_FILE: &str = "summary.json";
/// A run's MCAP log.
pub const LOG_FILE: &str = "run.mcap";
/// Written instead of a summary when a study run could not finish.
pub const FAILURE_FILE: &str = "failure.txt";
/// Suffix of temporary files.
const PARTIAL: &str = ".partial";

/// A file or folder of the output could not be written: the path, what was being done and the
/// OS error.
#[derive(Debug)]
pub struct OutputError {
    /// The file or folder.
    pub path: PathBuf,
    /// What was being done, e.g. `write`.
    pub action: &'static str,
    /// The OS error.
    pub source: std::io::Error,
}

impl OutputError {
    fn new(path: &Path, action: &'static str, source: std::io::Error) -> OutputError {
        OutputError {
            path: path.to_path_buf(),
            action,
            source,
        }
    }
}

impl fmt::Display for OutputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: cannot {}: {}",
            self.path.display(),
            self.action,
            self.source
        )
    }
}

impl std::error::Error for OutputError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.source)
    }
}

/// An error with its chain of causes, `error: cause: cause`, each printed once (some errors
/// print their cause themselves, some, like the MCAP writer's I/O error, do not).
///
/// ```
/// use pacc_sim::output::error_chain;
/// let os = std::io::Error::from_raw_os_error(28);
/// let e = mcap::McapError::Io(os);
/// assert!(error_chain(&e).contains("No space left on device"));
/// ```
pub fn error_chain(error: &dyn std::error::Error) -> String {
    let mut text = error.to_string();
    let mut cause = error.source();
    while let Some(c) = cause {
        let part = c.to_string();
        if !text.contains(&part) {
            text.push_str(": ");
            text.push_str(&part);
        }
        cause = c.source();
    }
    text
}

/// The temporary name of `path` for this process: `.<name>.<pid>.partial`, in the same folder
/// (so that the rename stays on one file system).
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}{PARTIAL}", std::process::id()))
}

/// Creates `path` anew (`O_EXCL`: never an existing file, never through a link), writes
/// `bytes` and flushes them to the disk. Errors name `shown`, the file the user knows (the
/// final name of a temporary file).
fn create_and_write(path: &Path, shown: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let mut file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .custom_flags(libc::O_CLOEXEC)
        .mode(0o644)
        .open(path)
        .map_err(|e| OutputError::new(shown, "create", e))?;
    file.write_all(bytes)
        .map_err(|e| OutputError::new(shown, "write", e))?;
    file.sync_all()
        .map_err(|e| OutputError::new(shown, "write", e))
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, then a rename
/// over `path` (a reader sees the old file or the new one, a symbolic link at `path` is
/// replaced, not followed). On failure the temporary file is removed and `path` is untouched.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let tmp = temp_path(path);
    remove_if_present(&tmp)?;
    let result = create_and_write(&tmp, path, bytes).and_then(|()| {
        std::fs::rename(&tmp, path).map_err(|e| OutputError::new(path, "rename into place", e))
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Removes `path` (a link itself, not its target); absent is fine.
fn remove_if_present(path: &Path) -> Result<(), OutputError> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            Err(OutputError::new(path, "remove", e))
        }
        _ => Ok(()),
    }
}

/// Refuses a symbolic link (or anything but a folder) at `dir`, saying why; a missing `dir`
/// is fine.
pub fn check_real_dir(dir: &Path) -> Result<(), &'static str> {
    match std::fs::symlink_metadata(dir) {
        Ok(m) if m.file_type().is_symlink() => {
            Err("is a symbolic link; runs are written only into real folders, nothing was changed")
        }
        Ok(m) if !m.is_dir() => Err("exists and is not a folder; nothing was changed"),
        _ => Ok(()),
    }
}

/// The folder of one run while it is written (the caller holds its lock: the run's own
/// [`FolderLock`](super::FolderLock), or the study folder's).
#[derive(Debug)]
pub struct RunFolder {
    dir: PathBuf,
}

impl RunFolder {
    /// Opens `dir` for a new run: creates it when missing (a symbolic link or a file at its
    /// place is refused) and removes the temporary files of earlier, killed attempts. The
    /// files of an earlier finished run stay until [`RunFolder::commit`] replaces them.
    pub fn prepare(dir: &Path) -> Result<RunFolder, OutputError> {
        let refuse = |why: &str| OutputError::new(dir, "use the run folder", other(why));
        check_real_dir(dir).map_err(refuse)?;
        std::fs::create_dir_all(dir).map_err(|e| OutputError::new(dir, "create", e))?;
        check_real_dir(dir).map_err(refuse)?;
        let entries = std::fs::read_dir(dir).map_err(|e| OutputError::new(dir, "list", e))?;
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            // `summary.json.tmp`: the temporary name of earlier versions.
            let temporary = name.starts_with('.') && name.ends_with(PARTIAL);
            if temporary || name == "summary.json.tmp" {
                remove_if_present(&entry.path())?;
            }
        }
        Ok(RunFolder {
            dir: dir.to_path_buf(),
        })
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Where the log is written until [`RunFolder::commit`]: `.run.mcap.partial`.
    pub fn log_partial(&self) -> PathBuf {
        self.dir.join(format!(".{LOG_FILE}{PARTIAL}"))
    }

    /// Removes the partial log (after a write error: it is unreadable, and frees the space).
    pub fn discard_log(&self) {
        let _ = std::fs::remove_file(self.log_partial());
    }

    /// Puts the new run in place of whatever the folder held: writes the summary (first: it is
    /// small and the most valuable), removes the files of an earlier run (its summary, its log
    /// when this run has none, its `failure.txt`), renames the log, then the summary. Every step
    /// is tried; the first error is returned. After a failure the folder holds no summary (of
    /// this run or an earlier one), and the log when it could be renamed.
    pub fn commit(&self, summary_json: &[u8], has_log: bool) -> Result<(), OutputError> {
        let summary = self.dir.join(SUMMARY_FILE);
        let summary_tmp = temp_path(&summary);
        let mut first: Option<OutputError> = None;
        let mut keep = |r: Result<(), OutputError>| {
            if let Err(e) = r {
                first.get_or_insert(e);
            }
        };
        let written = remove_if_present(&summary_tmp)
            .and_then(|()| create_and_write(&summary_tmp, &summary, summary_json));
        let summary_ok = written.is_ok();
        if !summary_ok {
            let _ = std::fs::remove_file(&summary_tmp);
        }
        keep(written);
        keep(remove_if_present(&summary));
        keep(remove_if_present(&self.dir.join(FAILURE_FILE)));
        let log = self.dir.join(LOG_FILE);
        if has_log {
            keep(
                std::fs::rename(self.log_partial(), &log)
                    .map_err(|e| OutputError::new(&log, "rename into place", e)),
            );
        } else {
            keep(remove_if_present(&log));
        }
        if summary_ok {
            keep(
                std::fs::rename(&summary_tmp, &summary)
                    .map_err(|e| OutputError::new(&summary, "rename into place", e)),
            );
        }
        match first {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

fn other(message: &str) -> std::io::Error {
    std::io::Error::other(message.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commit_replaces_an_earlier_run_and_cleans_temporary_files() {
        let dir = tempfile::tempdir().unwrap();
        let run = dir.path().join("r");
        std::fs::create_dir(&run).unwrap();
        for (f, text) in [
            (SUMMARY_FILE, "old"),
            (LOG_FILE, "old log"),
            (FAILURE_FILE, "old failure"),
            (".summary.json.99.partial", ""),
            ("summary.json.tmp", ""),
        ] {
            std::fs::write(run.join(f), text).unwrap();
        }
        let folder = RunFolder::prepare(&run).unwrap();
        assert!(!run.join(".summary.json.99.partial").exists());
        assert!(!run.join("summary.json.tmp").exists());
        // The earlier run stays whole until the commit.
        assert_eq!(
            std::fs::read_to_string(run.join(LOG_FILE)).unwrap(),
            "old log"
        );
        folder.commit(b"new", false).unwrap();
        let mut names: Vec<String> = std::fs::read_dir(&run)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, [SUMMARY_FILE]);
        assert_eq!(
            std::fs::read_to_string(run.join(SUMMARY_FILE)).unwrap(),
            "new"
        );
    }

    #[test]
    fn a_symbolic_link_as_run_folder_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let elsewhere = dir.path().join("elsewhere");
        std::fs::create_dir(&elsewhere).unwrap();
        std::os::unix::fs::symlink(&elsewhere, dir.path().join("r")).unwrap();
        let e = RunFolder::prepare(&dir.path().join("r")).unwrap_err();
        assert!(e.to_string().contains("symbolic link"), "{e}");
        assert_eq!(std::fs::read_dir(&elsewhere).unwrap().count(), 0);
    }
}
