//! The layout of a study's output folder, and what state each run is in.
//!
//! ```text
//! <out>/.lock                   lock file of the writers (see `output::lock`)
//! <out>/study.toml              the study file, as given
//! <out>/fingerprint             hash of the expanded matrix (Study::fingerprint)
//! <out>/presets.csv             with an `[impedance]` grid: the presets' arm facts
//!                               (`super::presets`), for the report's maps
//! <out>/runs/<name>/summary.json written last, atomically: its presence marks a finished run
//! <out>/runs/<name>/run.mcap     the time series
//! <out>/runs/<name>/failure.txt  why a run could not produce a summary (panic, set-up error)
//! <out>/runs.csv, <out>/table.csv
//! ```
//!
//! Every file is written under a temporary name and renamed into place
//! ([`pacc_sim::output::files`]); a writer holds the folder's lock while it writes.

use super::error::StudyError;
use super::grid::TargetConverter;
use super::spec::{Study, StudyRun};
use pacc_sim::output::files::SUMMARY_FILE;
use pacc_sim::output::lock::LOCK_FILE;
use pacc_sim::output::read::{read_text_capped, Links};
use pacc_sim::output::{write_file, FolderLock};
use pacc_sim::scenario::{printable, MAX_INPUT_BYTES};
use pacc_sim::summary::{Outcome, RunSummary};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// File holding the matrix fingerprint.
pub const FINGERPRINT_FILE: &str = "fingerprint";
/// Copy of the study file.
pub const STUDY_FILE: &str = "study.toml";
/// The target axes' springs and dampers as the study's expansion designed them
/// ([`super::grid::TargetConverter`]); read back instead of designing them again with MuJoCo.
pub const DESIGNS_FILE: &str = "designs.json";
/// The folder of the run folders.
pub const RUNS_DIR: &str = "runs";
pub use pacc_sim::output::files::FAILURE_FILE;

/// A study output folder whose fingerprint matches its study.
#[derive(Debug, Clone)]
pub struct StudyFolder {
    /// The folder.
    pub dir: PathBuf,
    /// The study it holds.
    pub study: Study,
    /// The lock held while writing (none when opened for reading); released with the last
    /// clone.
    _lock: Option<Arc<FolderLock>>,
}

/// What a folder holds for one run.
#[derive(Debug, Clone, PartialEq)]
pub enum RunState {
    /// A valid summary of exactly this run, with all its files written (whatever its
    /// outcome, but `interrupted`).
    Finished(Box<RunSummary>),
    /// The run was stopped by a signal (its summary says when); the next sweep redoes it.
    Interrupted(String),
    /// The run could not produce a summary or all its files; the reason. Redone by the next
    /// sweep.
    Failed(String),
    /// A `summary.json` that cannot be read or parsed (damaged); the reason. Redone by the next
    /// sweep.
    Unreadable(String),
    /// Nothing valid (never run, killed, or a summary of a different scenario).
    Missing,
}

impl RunState {
    /// True when the run is finished and needs no redoing.
    pub fn is_finished(&self) -> bool {
        matches!(self, RunState::Finished(_))
    }
}

/// Writes `text` to `path` atomically (a unique temporary file, then a rename).
pub(crate) fn write_atomic(path: &Path, text: &str) -> Result<(), StudyError> {
    write_file(path, text.as_bytes()).map_err(|e| StudyError::Io {
        path: e.path,
        source: e.source,
    })
}

/// `base/rel` as a real folder inside `base` (created when `create`): a symbolic link or a
/// file on the way is refused (exit 2), an OS error is an I/O error (exit 3).
pub(crate) fn inside(base: &Path, rel: &Path, create: bool) -> Result<PathBuf, StudyError> {
    use pacc_sim::output::files::{check_dir_inside, create_dir_inside};
    let walked = if create {
        create_dir_inside(base, rel)
    } else {
        check_dir_inside(base, rel)
    };
    walked.map_err(|e| {
        if e.is_refusal() {
            StudyError::Folder {
                dir: e.path,
                message: e.source.to_string(),
            }
        } else {
            StudyError::Io {
                path: e.path,
                source: e.source,
            }
        }
    })
}

/// A lock that could not be taken: held by another writer or a lock file that is a link
/// (refused, exit 2), or an OS error (exit 3).
pub(crate) fn lock_error(e: pacc_sim::output::LockError) -> StudyError {
    use pacc_sim::output::LockError;
    match e {
        LockError::Held { .. } | LockError::Link { .. } => StudyError::Locked(e.to_string()),
        LockError::Io { path, source } => StudyError::Io { path, source },
    }
}

/// Refuses an output folder path that is not a folder: `dir` itself, or, when it is missing,
/// the first of its parents that exists (following a link the user chose).
pub fn check_is_folder(dir: &Path) -> Result<(), StudyError> {
    for path in dir.ancestors() {
        match std::fs::metadata(path) {
            Ok(m) if m.is_dir() => return Ok(()),
            Ok(_) => {
                return Err(StudyError::Folder {
                    dir: path.to_path_buf(),
                    message: "exists and is not a folder; nothing was changed".into(),
                })
            }
            Err(_) => continue,
        }
    }
    Ok(())
}

/// The study folder that `run_dir` is a run folder of (`<study>/runs/<name>`, the study
/// folder holding a `study.toml` or a `fingerprint`), if any.
pub fn enclosing_study(run_dir: &Path) -> Option<PathBuf> {
    let runs = run_dir.parent()?;
    if runs.file_name()? != RUNS_DIR {
        return None;
    }
    let study = match runs.parent()? {
        p if p.as_os_str().is_empty() => Path::new("."),
        p => p,
    };
    let marked = [STUDY_FILE, FINGERPRINT_FILE]
        .iter()
        .any(|f| std::fs::symlink_metadata(study.join(f)).is_ok());
    marked.then(|| study.to_path_buf())
}

/// Which part of a study folder a writer locks.
enum LockScope<'a> {
    /// Everything (merge).
    Whole,
    /// These runs (a sweep's shard), by position in the run list.
    Runs(&'a [usize]),
}

impl StudyFolder {
    /// Opens `dir` for writing `study` and locks all of it: creates it (with `study.toml`,
    /// `fingerprint` and, for a grid study, `presets.csv`; rewritten when it already holds the
    /// study) when it is new or empty, accepts it when it holds the same study, and refuses it,
    /// touching nothing, when it holds a different study or anything else, or when another
    /// process writes into it.
    pub fn prepare(dir: &Path, study: &Study) -> Result<StudyFolder, StudyError> {
        StudyFolder::prepare_locked(dir, study, LockScope::Whole)
    }

    /// As [`StudyFolder::prepare`], locking only the runs `indices` (positions in the study's
    /// run list): other processes may write the other runs (disjoint shards).
    pub fn prepare_for_runs(
        dir: &Path,
        study: &Study,
        indices: &[usize],
    ) -> Result<StudyFolder, StudyError> {
        StudyFolder::prepare_locked(dir, study, LockScope::Runs(indices))
    }

    fn prepare_locked(
        dir: &Path,
        study: &Study,
        scope: LockScope<'_>,
    ) -> Result<StudyFolder, StudyError> {
        // Checked before the lock file is created (a refused folder stays untouched), then
        // again during the set-up, which is serialised between the writers of one folder (a
        // writer of another shard may be setting it up at this moment).
        check_is_folder(dir)?;
        let first_writer = std::fs::symlink_metadata(dir.join(LOCK_FILE)).is_err();
        StudyFolder::check_for(dir, study, first_writer)?;
        let locked = match scope {
            LockScope::Whole => FolderLock::whole(dir),
            LockScope::Runs(indices) => FolderLock::runs(dir, indices),
        };
        let lock = locked.map_err(lock_error)?;
        let setup = || -> Result<(), StudyError> {
            StudyFolder::check_for(dir, study, true)?;
            write_atomic(&dir.join(STUDY_FILE), &study.source_text)?;
            write_atomic(
                &dir.join(FINGERPRINT_FILE),
                &format!("{}\n", study.fingerprint()),
            )?;
            if let Some(designs) = study.designs_json() {
                write_atomic(&dir.join(DESIGNS_FILE), &designs)?;
            }
            if study.grid.is_some() && study.spec.push_envelope.is_none() {
                let presets = super::presets::preset_arms(study);
                write_atomic(
                    &dir.join(super::presets::PRESETS_FILE),
                    &super::presets::presets_csv(&presets),
                )?;
            }
            inside(dir, Path::new(RUNS_DIR), true).map(|_| ())
        };
        lock.during_setup(setup).map_err(lock_error)??;
        Ok(StudyFolder {
            dir: dir.to_path_buf(),
            study: study.clone(),
            _lock: Some(Arc::new(lock)),
        })
    }

    /// Refuses `dir` for `study` when it holds another study or (with `strict`) anything but a
    /// study. Without `strict` a folder without a fingerprint passes: its lock file says a
    /// writer is setting it up, the check under the set-up lock decides.
    fn check_for(dir: &Path, study: &Study, strict: bool) -> Result<(), StudyError> {
        let fp_path = dir.join(FINGERPRINT_FILE);
        let fingerprint = study.fingerprint();
        if !fp_path.exists() && dir.join(STUDY_FILE).exists() {
            // The fingerprint file was lost: the folder's own study file says what it holds.
            let found = read_study_file(dir)
                .map(|s| s.fingerprint())
                .unwrap_or_default();
            if found == fingerprint {
                return Ok(());
            }
            return Err(StudyError::Folder {
                dir: dir.to_path_buf(),
                message: format!(
                    "has no `{FINGERPRINT_FILE}` and its `{STUDY_FILE}` is not this study \
                     (fingerprint {fingerprint}); nothing was changed, choose another output \
                     folder"
                ),
            });
        }
        if fp_path.exists() {
            let found = read_fingerprint(dir)?;
            if found != fingerprint {
                let other_text =
                    read_text_capped(&dir.join(STUDY_FILE), MAX_INPUT_BYTES, Links::Refuse).ok();
                if other_text.as_deref() == Some(study.source_text.as_str()) {
                    return Err(StudyError::Folder {
                        dir: dir.to_path_buf(),
                        message: format!(
                            "holds this study file expanded by another software version \
                             (fingerprint {found}, now {fingerprint}: scenario defaults \
                             changed); nothing was changed, choose another output folder"
                        ),
                    });
                }
                let other = other_text
                    .and_then(|t| toml::from_str::<toml::Table>(&t).ok())
                    .and_then(|t| t.get("name").and_then(|n| n.as_str().map(String::from)))
                    .unwrap_or_else(|| "?".into());
                return Err(StudyError::Folder {
                    dir: dir.to_path_buf(),
                    message: format!(
                        "holds the results of a different study ({other:?}, fingerprint \
                         {found}), not of {:?} (fingerprint {fingerprint}); nothing was \
                         changed, choose another output folder",
                        study.spec.name
                    ),
                });
            }
        } else if strict && dir.exists() {
            let entries = std::fs::read_dir(dir).map_err(|e| StudyError::io(dir, e))?;
            // Hidden files do not count: the lock file and the temporary files of a writer
            // that has just started (or was killed before it wrote anything).
            let mut entries = entries.filter(|e| {
                e.as_ref()
                    .map_or(true, |e| !e.file_name().to_string_lossy().starts_with('.'))
            });
            if entries.next().is_some() {
                return Err(StudyError::Folder {
                    dir: dir.to_path_buf(),
                    message: "is not empty and holds no study (no `fingerprint` file); \
                              nothing was changed, choose another output folder"
                        .into(),
                });
            }
        }
        Ok(())
    }

    /// Whether [`StudyFolder::prepare`] would accept `dir` for `study`, touching nothing:
    /// `Ok(Some(folder))` when it already holds this study, `Ok(None)` when it is absent or
    /// empty, an error naming the reason otherwise.
    pub fn check(dir: &Path, study: &Study) -> Result<Option<StudyFolder>, StudyError> {
        StudyFolder::check_for(dir, study, true)?;
        if dir.join(FINGERPRINT_FILE).exists() || dir.join(STUDY_FILE).exists() {
            Ok(Some(StudyFolder {
                dir: dir.to_path_buf(),
                study: study.clone(),
                _lock: None,
            }))
        } else {
            Ok(None)
        }
    }

    /// Opens an existing study folder for reading: parses its `study.toml` and checks it
    /// against its `fingerprint`.
    pub fn open(dir: &Path) -> Result<StudyFolder, StudyError> {
        let study_path = dir.join(STUDY_FILE);
        if !study_path.exists() {
            return Err(StudyError::Folder {
                dir: dir.to_path_buf(),
                message: format!("is not a study folder (no `{STUDY_FILE}`)"),
            });
        }
        let study = read_study_file(dir)?;
        // A lost fingerprint file is rewritten by the next sweep; its study file still says
        // what the folder holds.
        let found = if dir.join(FINGERPRINT_FILE).exists() {
            read_fingerprint(dir)?
        } else {
            study.fingerprint()
        };
        if found != study.fingerprint() {
            return Err(StudyError::Folder {
                dir: dir.to_path_buf(),
                message: format!(
                    "its `{FINGERPRINT_FILE}` ({found}) does not match its `{STUDY_FILE}` \
                     ({}); the software's scenario defaults may have changed since",
                    study.fingerprint()
                ),
            });
        }
        Ok(StudyFolder {
            dir: dir.to_path_buf(),
            study,
            _lock: None,
        })
    }

    /// The folder of the run called `name`.
    pub fn run_dir(&self, name: &str) -> PathBuf {
        self.dir.join(RUNS_DIR).join(name)
    }

    /// The folder of the run called `name`, checked to lie inside the study folder (no link
    /// on the way) and created when `create`.
    pub fn checked_run_dir(&self, name: &str, create: bool) -> Result<PathBuf, StudyError> {
        inside(&self.dir, &Path::new(RUNS_DIR).join(name), create)
    }

    /// What the folder holds for `run`. Only a summary that parses, embeds exactly the run's
    /// scenario, was not interrupted and records no write error counts as finished.
    pub fn state(&self, run: &StudyRun) -> RunState {
        let dir = self.run_dir(&run.scenario.name);
        let path = dir.join(SUMMARY_FILE);
        match RunSummary::read(&path) {
            Ok(s) if s.scenario == run.scenario => {
                return match (&s.output_error, s.outcome) {
                    (Some(e), _) => {
                        RunState::Failed(format!("its files could not all be written: {e}"))
                    }
                    (None, Outcome::Interrupted) => {
                        RunState::Interrupted(printable(&s.outcome_detail, MAX_REASON_CHARS))
                    }
                    (None, _) => RunState::Finished(Box::new(s)),
                }
            }
            Ok(_) => {}
            Err(why) if !why.is_missing() => {
                return RunState::Unreadable(printable(&why.to_string(), MAX_REASON_CHARS))
            }
            Err(_) => {}
        }
        let failure = dir.join(FAILURE_FILE);
        if std::fs::symlink_metadata(&failure).is_err() {
            return RunState::Missing;
        }
        match read_text_capped(&failure, MAX_FAILURE_BYTES, Links::Refuse) {
            Ok(reason) => RunState::Failed(printable(reason.trim(), MAX_REASON_CHARS)),
            Err(why) => RunState::Failed(printable(
                &format!("{}: {why}", failure.display()),
                MAX_REASON_CHARS,
            )),
        }
    }

    /// The state of every run of the study, in matrix order.
    pub fn states(&self) -> Vec<(&StudyRun, RunState)> {
        self.study
            .runs()
            .iter()
            .map(|r| (r, self.state(r)))
            .collect()
    }
}

/// The longest reason of a run's state kept (the text of `failure.txt`, a summary's detail),
/// characters; control characters in it are escaped (it reaches terminals and `report.md`).
const MAX_REASON_CHARS: usize = 2000;

/// The largest `failure.txt` read, bytes.
const MAX_FAILURE_BYTES: u64 = 64 << 10;

fn read_fingerprint(dir: &Path) -> Result<String, StudyError> {
    let path = dir.join(FINGERPRINT_FILE);
    read_text_capped(&path, 4096, Links::Refuse)
        .map(|s| s.trim().to_string())
        .map_err(|message| StudyError::Folder {
            dir: dir.to_path_buf(),
            message: format!("its `{FINGERPRINT_FILE}` {message}"),
        })
}

/// The folder's own `study.toml`: a regular file, never read through a link.
fn read_study_file(dir: &Path) -> Result<Study, StudyError> {
    let path = dir.join(STUDY_FILE);
    let label = path.display().to_string();
    let text = read_text_capped(&path, MAX_INPUT_BYTES, Links::Refuse).map_err(|message| {
        StudyError::File {
            file: label.clone(),
            key: String::new(),
            message: format!("the file {message}"),
        }
    })?;
    // The recorded designs, if any (a folder of an older version, or an unreadable file: they
    // are designed again, and the fingerprint still checks the result).
    let known = read_text_capped(&dir.join(DESIGNS_FILE), MAX_INPUT_BYTES, Links::Refuse)
        .map(|text| TargetConverter::from_json(&text))
        .unwrap_or_default();
    Study::from_toml_str_with(&text, &label, known)
}
