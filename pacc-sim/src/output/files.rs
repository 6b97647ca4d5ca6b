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

/// The action of an [`OutputError`] that refuses a folder (a link, a file, foreign files)
/// before anything is written, as opposed to a failed write.
const REFUSE: &str = "use the folder";

impl OutputError {
    /// True when the folder was refused before anything was written (a symbolic link, a file
    /// at a folder's place, files that are not a run's), false for an OS error while writing.
    pub fn is_refusal(&self) -> bool {
        self.action == REFUSE
    }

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

/// Creates the folder `base/rel` (each missing component in turn) and refuses, creating
/// nothing further, when a component below `base` is a symbolic link or not a folder: every
/// write of a command stays inside its output folder `base` (which may itself be a link the
/// user chose). `rel` is relative, without `..`.
///
/// ```
/// use pacc_sim::output::files::create_dir_inside;
/// let out = tempfile::tempdir().unwrap();
/// let elsewhere = tempfile::tempdir().unwrap();
/// assert!(create_dir_inside(out.path(), "runs/r0".as_ref()).unwrap().is_dir());
/// std::os::unix::fs::symlink(elsewhere.path(), out.path().join("report")).unwrap();
/// let e = create_dir_inside(out.path(), "report".as_ref()).unwrap_err();
/// assert!(e.to_string().contains("symbolic link"), "{e}");
/// ```
pub fn create_dir_inside(base: &Path, rel: &Path) -> Result<PathBuf, OutputError> {
    walk_inside(base, rel, true)
}

/// As [`create_dir_inside`], creating nothing: `Ok` when every existing component of
/// `base/rel` below `base` is a real folder (missing ones are fine).
pub fn check_dir_inside(base: &Path, rel: &Path) -> Result<PathBuf, OutputError> {
    walk_inside(base, rel, false)
}

fn walk_inside(base: &Path, rel: &Path, create: bool) -> Result<PathBuf, OutputError> {
    use std::path::Component;
    let mut path = base.to_path_buf();
    if create {
        std::fs::create_dir_all(base).map_err(|e| OutputError::new(base, "create", e))?;
    }
    for part in rel.components() {
        let Component::Normal(part) = part else {
            return Err(OutputError::new(
                &base.join(rel),
                REFUSE,
                other("is not a plain path inside the output folder"),
            ));
        };
        path.push(part);
        match std::fs::symlink_metadata(&path) {
            Ok(m) if m.file_type().is_symlink() => {
                return Err(OutputError::new(
                    &path,
                    REFUSE,
                    other(&format!(
                        "is a symbolic link; nothing is written outside the output folder {}, \
                         nothing was changed",
                        base.display()
                    )),
                ))
            }
            Ok(m) if !m.is_dir() => {
                return Err(OutputError::new(
                    &path,
                    REFUSE,
                    other("exists and is not a folder; nothing was changed"),
                ))
            }
            Ok(_) => {}
            Err(_) if !create => {}
            Err(_) => match std::fs::create_dir(&path) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    // Created meanwhile by another writer: check it again.
                    let m = std::fs::symlink_metadata(&path)
                        .map_err(|e| OutputError::new(&path, "create", e))?;
                    if !m.is_dir() {
                        return Err(OutputError::new(
                            &path,
                            REFUSE,
                            other("is not a real folder; nothing was changed"),
                        ));
                    }
                }
                Err(e) => return Err(OutputError::new(&path, "create", e)),
            },
        }
    }
    Ok(path)
}

/// The folder of one run while it is written (the caller holds its lock: the run's own
/// [`FolderLock`](super::FolderLock), or the study folder's).
#[derive(Debug)]
pub struct RunFolder {
    dir: PathBuf,
}

impl RunFolder {
    /// Opens `dir` for a new run: creates it when missing (a symbolic link or a file at its
    /// place is refused) and removes the temporary files of earlier, killed attempts (only the
    /// names this module gives them). A folder holding anything else than a run's own files
    /// ([`SUMMARY_FILE`], [`LOG_FILE`], [`FAILURE_FILE`], the lock file) is refused, touching
    /// nothing. The files of an earlier finished run stay until [`RunFolder::commit`] replaces
    /// them.
    pub fn prepare(dir: &Path) -> Result<RunFolder, OutputError> {
        let refuse = |why: &str| OutputError::new(dir, REFUSE, other(why));
        check_real_dir(dir).map_err(refuse)?;
        std::fs::create_dir_all(dir).map_err(|e| OutputError::new(dir, "create", e))?;
        check_real_dir(dir).map_err(refuse)?;
        let entries = std::fs::read_dir(dir).map_err(|e| OutputError::new(dir, "list", e))?;
        let mut temporary = Vec::new();
        for entry in entries {
            let entry = entry.map_err(|e| OutputError::new(dir, "list", e))?;
            let name = entry.file_name().to_string_lossy().into_owned();
            if is_temporary(&name) {
                temporary.push(entry.path());
            } else if !RUN_FILES.contains(&name.as_str()) {
                return Err(refuse(&format!(
                    "holds {:?}, which is not a file of a run; nothing was changed: move it or \
                     choose another output folder",
                    name
                )));
            }
        }
        for path in temporary {
            remove_if_present(&path)?;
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

    /// Puts the new run in place of whatever the folder held, once the new run's files are
    /// complete: writes the summary under its temporary name (first: it is small and the most
    /// valuable), then renames the log over the old one (or removes the old log when this run
    /// has none), removes an earlier `failure.txt` and renames the summary into place.
    ///
    /// Nothing of an earlier run is touched before the new summary is on disk: when it cannot
    /// be written (a full disk), or when the new run is `incomplete` (its log failed) and the
    /// folder holds an earlier summary, the earlier run stays whole, the new run's partial
    /// files are removed and an error says so.
    pub fn commit(
        &self,
        summary_json: &[u8],
        has_log: bool,
        incomplete: bool,
    ) -> Result<(), OutputError> {
        let summary = self.dir.join(SUMMARY_FILE);
        let earlier = std::fs::symlink_metadata(&summary).is_ok();
        if incomplete && earlier {
            self.discard_log();
            return Err(OutputError::new(
                &summary,
                "replace the earlier run",
                other("this run's files are incomplete; the earlier run's files were kept"),
            ));
        }
        let summary_tmp = temp_path(&summary);
        let written = remove_if_present(&summary_tmp)
            .and_then(|()| create_and_write(&summary_tmp, &summary, summary_json));
        if let Err(e) = written {
            let _ = std::fs::remove_file(&summary_tmp);
            self.discard_log();
            return Err(if earlier {
                OutputError::new(
                    &e.path,
                    e.action,
                    other(&format!("{}; the earlier run's files were kept", e.source)),
                )
            } else {
                e
            });
        }
        let mut first: Option<OutputError> = None;
        let mut keep = |r: Result<(), OutputError>| {
            if let Err(e) = r {
                first.get_or_insert(e);
            }
        };
        let log = self.dir.join(LOG_FILE);
        if has_log {
            keep(
                std::fs::rename(self.log_partial(), &log)
                    .map_err(|e| OutputError::new(&log, "rename into place", e)),
            );
        } else {
            keep(remove_if_present(&log));
        }
        keep(remove_if_present(&self.dir.join(FAILURE_FILE)));
        keep(
            std::fs::rename(&summary_tmp, &summary)
                .map_err(|e| OutputError::new(&summary, "rename into place", e)),
        );
        match first {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

/// The files a run folder may hold besides temporary files.
const RUN_FILES: &[&str] = &[SUMMARY_FILE, LOG_FILE, FAILURE_FILE, super::lock::LOCK_FILE];

/// Whether `name` is a temporary file this module writes: `.run.mcap.partial` or
/// `.<file>.<pid>.partial` for a run file.
fn is_temporary(name: &str) -> bool {
    if name == format!(".{LOG_FILE}{PARTIAL}") {
        return true;
    }
    let Some(inner) = name.strip_prefix('.').and_then(|n| n.strip_suffix(PARTIAL)) else {
        return false;
    };
    let Some((file, pid)) = inner.rsplit_once('.') else {
        return false;
    };
    RUN_FILES.contains(&file) && !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit())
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
        ] {
            std::fs::write(run.join(f), text).unwrap();
        }
        let folder = RunFolder::prepare(&run).unwrap();
        assert!(!run.join(".summary.json.99.partial").exists());
        // The earlier run stays whole until the commit.
        assert_eq!(
            std::fs::read_to_string(run.join(LOG_FILE)).unwrap(),
            "old log"
        );
        folder.commit(b"new", false, false).unwrap();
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
    fn files_that_are_not_a_run_s_are_refused_and_kept() {
        for name in [
            "notes.txt",
            "summary.json.tmp",
            ".notes.partial",
            ".summary.json.x.partial",
        ] {
            let dir = tempfile::tempdir().unwrap();
            std::fs::write(dir.path().join(name), "mine").unwrap();
            let e = RunFolder::prepare(dir.path()).unwrap_err();
            assert!(e.to_string().contains("not a file of a run"), "{e}");
            assert_eq!(
                std::fs::read_to_string(dir.path().join(name)).unwrap(),
                "mine"
            );
        }
    }

    /// A rerun that cannot write its summary, or whose log failed, leaves the earlier run whole.
    #[test]
    fn a_failed_rerun_keeps_the_earlier_run() {
        let dir = tempfile::tempdir().unwrap();
        let folder = RunFolder::prepare(dir.path()).unwrap();
        std::fs::write(folder.log_partial(), "log 1").unwrap();
        folder.commit(b"summary 1", true, false).unwrap();
        // The log of the rerun failed: the earlier run stays.
        std::fs::write(folder.log_partial(), "half a log").unwrap();
        let e = folder.commit(b"summary 2", false, true).unwrap_err();
        assert!(
            e.to_string().contains("earlier run's files were kept"),
            "{e}"
        );
        let read = |f: &str| std::fs::read_to_string(dir.path().join(f)).unwrap();
        assert_eq!(
            (read(SUMMARY_FILE), read(LOG_FILE)),
            ("summary 1".into(), "log 1".into())
        );
        assert!(!folder.log_partial().exists());
        // A complete rerun replaces it.
        folder.commit(b"summary 3", false, false).unwrap();
        assert_eq!(read(SUMMARY_FILE), "summary 3");
        assert!(!dir.path().join(LOG_FILE).exists());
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
