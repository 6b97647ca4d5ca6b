//! The layout of a study's output folder, and what state each run is in.
//!
//! ```text
//! <out>/study.toml              the study file, as given
//! <out>/fingerprint             hash of the expanded matrix (Study::fingerprint)
//! <out>/runs/<name>/summary.json written last, atomically: its presence marks a finished run
//! <out>/runs/<name>/run.mcap     the time series
//! <out>/runs/<name>/failure.txt  why a run could not produce a summary (panic, set-up error)
//! <out>/runs.csv, <out>/table.csv
//! ```

use super::error::StudyError;
use super::spec::{Study, StudyRun};
use crate::summary::RunSummary;
use std::path::{Path, PathBuf};

/// File holding the matrix fingerprint.
pub const FINGERPRINT_FILE: &str = "fingerprint";
/// Copy of the study file.
pub const STUDY_FILE: &str = "study.toml";
/// Written instead of a summary when a run could not finish.
pub const FAILURE_FILE: &str = "failure.txt";

/// A study output folder whose fingerprint matches its study.
#[derive(Debug, Clone)]
pub struct StudyFolder {
    /// The folder.
    pub dir: PathBuf,
    /// The study it holds.
    pub study: Study,
}

/// What a folder holds for one run.
#[derive(Debug, Clone, PartialEq)]
pub enum RunState {
    /// A valid summary of exactly this run (whatever its outcome).
    Finished(Box<RunSummary>),
    /// The run could not produce a summary; the reason.
    Failed(String),
    /// Nothing valid (never run, interrupted, or a summary of a different scenario).
    Missing,
}

/// Writes `text` to `path` atomically (a unique temporary file, then a rename).
pub(crate) fn write_atomic(path: &Path, text: &str) -> Result<(), StudyError> {
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, text).map_err(|e| StudyError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| StudyError::io(path, e))
}

impl StudyFolder {
    /// Opens `dir` for writing `study`: creates it (with `study.toml` and `fingerprint`) when it
    /// is new or empty, accepts it when it holds the same study, and refuses it, touching
    /// nothing, when it holds a different study or anything else.
    pub fn prepare(dir: &Path, study: &Study) -> Result<StudyFolder, StudyError> {
        Self::check(dir, study)?;
        std::fs::create_dir_all(dir.join("runs")).map_err(|e| StudyError::io(dir, e))?;
        write_atomic(&dir.join(STUDY_FILE), &study.source_text)?;
        write_atomic(
            &dir.join(FINGERPRINT_FILE),
            &format!("{}\n", study.fingerprint()),
        )?;
        Ok(StudyFolder {
            dir: dir.to_path_buf(),
            study: study.clone(),
        })
    }

    /// Whether [`StudyFolder::prepare`] would accept `dir` for `study`, touching nothing:
    /// `Ok(Some(folder))` when it already holds this study, `Ok(None)` when it is absent or
    /// empty, an error naming the reason otherwise.
    pub fn check(dir: &Path, study: &Study) -> Result<Option<StudyFolder>, StudyError> {
        let fp_path = dir.join(FINGERPRINT_FILE);
        let fingerprint = study.fingerprint();
        if !fp_path.exists() {
            if dir.exists() {
                let mut entries = std::fs::read_dir(dir).map_err(|e| StudyError::io(dir, e))?;
                if entries.next().is_some() {
                    return Err(StudyError::Folder {
                        dir: dir.to_path_buf(),
                        message: "is not empty and holds no study (no `fingerprint` file); \
                                  nothing was changed, choose another output folder"
                            .into(),
                    });
                }
            }
            return Ok(None);
        }
        let found = read_fingerprint(dir)?;
        if found != fingerprint {
            let other_text = std::fs::read_to_string(dir.join(STUDY_FILE)).ok();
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
        Ok(Some(StudyFolder {
            dir: dir.to_path_buf(),
            study: study.clone(),
        }))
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
        let study = Study::from_file(&study_path)?;
        let found = read_fingerprint(dir)?;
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
        })
    }

    /// The folder of the run called `name`.
    pub fn run_dir(&self, name: &str) -> PathBuf {
        self.dir.join("runs").join(name)
    }

    /// What the folder holds for `run`. Only a summary that parses and embeds exactly the
    /// run's scenario counts as finished.
    pub fn state(&self, run: &StudyRun) -> RunState {
        let dir = self.run_dir(&run.scenario.name);
        match RunSummary::read(&dir.join("summary.json")) {
            Ok(s) if s.scenario == run.scenario => return RunState::Finished(Box::new(s)),
            _ => {}
        }
        match std::fs::read_to_string(dir.join(FAILURE_FILE)) {
            Ok(reason) => RunState::Failed(reason.trim().to_string()),
            Err(_) => RunState::Missing,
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

fn read_fingerprint(dir: &Path) -> Result<String, StudyError> {
    let path = dir.join(FINGERPRINT_FILE);
    std::fs::read_to_string(&path)
        .map(|s| s.trim().to_string())
        .map_err(|e| StudyError::io(path, e))
}
