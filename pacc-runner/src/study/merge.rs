//! Combining the output folders of a study's shards into one folder.

use super::error::StudyError;
use super::folder::{RunState, StudyFolder, FAILURE_FILE, STUDY_FILE};
use super::spec::StudyRun;
use super::tables::write_tables;
use pacc_sim::output::files::{temp_path, SUMMARY_FILE};
use pacc_sim::output::FolderLock;
use pacc_sim::summary::RunSummary;
use std::path::{Path, PathBuf};

/// What a merge did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MergeReport {
    /// Finished runs copied into the target.
    pub copied: usize,
    /// Finished runs the target already held.
    pub already_present: usize,
    /// Runs no folder holds a summary of (failed or missing), by name.
    pub not_finished: Vec<String>,
}

/// The results of a run that two copies must share: everything but the wall-clock timings.
fn results(s: &RunSummary) -> serde_json::Value {
    let mut v = serde_json::to_value(s).expect("a summary serialises");
    if let Some(map) = v.as_object_mut() {
        for timing in ["wall_time_s", "mpc_solve_us_median", "mpc_solve_us_p99"] {
            map.remove(timing);
        }
    }
    v
}

/// The finished summary of `run` in `folder`, if any.
fn finished(folder: &StudyFolder, run: &StudyRun) -> Option<RunSummary> {
    match folder.state(run) {
        RunState::Finished(s) => Some(*s),
        _ => None,
    }
}

/// Refuses two folders holding different results for one run (same seed, same software: a
/// run is reproducible bit for bit, so a difference means one copy is not what it claims).
fn check_agreement(
    run: &StudyRun,
    copies: &[(&StudyFolder, RunSummary)],
) -> Result<(), StudyError> {
    let Some((first_dir, first)) = copies.first() else {
        return Ok(());
    };
    for (dir, other) in &copies[1..] {
        if results(other) != results(first) {
            return Err(StudyError::Folder {
                dir: dir.dir.clone(),
                message: format!(
                    "holds run {} with other results than {} (outcome {} vs {}, {} vs {} \
                     steps); remove the wrong copy, nothing was changed",
                    run.scenario.name,
                    first_dir.dir.display(),
                    other.outcome.as_str(),
                    first.outcome.as_str(),
                    other.steps,
                    first.steps
                ),
            });
        }
    }
    Ok(())
}

/// Copies every finished run of the `sources` (folders of the same study, same fingerprint)
/// into `out` (new, empty, or holding the same study), then writes `runs.csv` and `table.csv`.
/// Nothing is written when the sources disagree (other studies, or other results for one run),
/// when `out` holds another study, or while a sweep writes into a source or the target.
pub fn merge(sources: &[PathBuf], out: &Path) -> Result<MergeReport, StudyError> {
    let Some(first) = sources.first() else {
        return Err(StudyError::Folder {
            dir: out.to_path_buf(),
            message: "merge needs at least one source folder".into(),
        });
    };
    // Read locks: a source still being written would be merged half-done.
    let _source_locks = sources
        .iter()
        .map(|s| FolderLock::shared_if_locked(s).map_err(super::folder::lock_error))
        .collect::<Result<Vec<_>, _>>()?;
    let folders = sources
        .iter()
        .map(|s| StudyFolder::open(s))
        .collect::<Result<Vec<_>, _>>()?;
    let fingerprint = folders[0].study.fingerprint();
    for f in &folders[1..] {
        if f.study.fingerprint() != fingerprint {
            return Err(StudyError::Folder {
                dir: f.dir.clone(),
                message: format!(
                    "holds study {:?} (fingerprint {}), but {} holds {:?} (fingerprint \
                     {fingerprint}); only shards of one study can be merged, nothing was changed",
                    f.study.spec.name,
                    f.study.fingerprint(),
                    first.display(),
                    folders[0].study.spec.name
                ),
            });
        }
    }
    // The target as it is now (when it already holds the study), for the agreement check.
    let existing = out
        .join(STUDY_FILE)
        .exists()
        .then(|| StudyFolder::open(out))
        .transpose()?;
    for run in folders[0].study.runs() {
        let copies: Vec<(&StudyFolder, RunSummary)> = existing
            .iter()
            .chain(&folders)
            .filter_map(|f| finished(f, run).map(|s| (f, s)))
            .collect();
        check_agreement(run, &copies)?;
    }
    let target = StudyFolder::prepare(out, &folders[0].study)?;
    let mut report = MergeReport::default();
    for run in target.study.runs() {
        if target.state(run).is_finished() {
            report.already_present += 1;
            continue;
        }
        let name = &run.scenario.name;
        let dest = target.checked_run_dir(name, false)?;
        if let Some(src) = folders.iter().find(|f| f.state(run).is_finished()) {
            copy_run(&src.run_dir(name), &dest)?;
            report.copied += 1;
            continue;
        }
        report.not_finished.push(name.clone());
        if let Some(src) = folders
            .iter()
            .find(|f| matches!(f.state(run), RunState::Failed(_)))
        {
            target.checked_run_dir(name, true)?;
            let from = src.run_dir(name).join(FAILURE_FILE);
            if from.exists() {
                copy_file(&from, &dest.join(FAILURE_FILE))?;
            }
        }
    }
    write_tables(&target)?;
    Ok(report)
}

/// Copies `from` to `to` under a temporary name, then renames it into place (a link at `to`
/// is replaced, not followed).
fn copy_file(from: &Path, to: &Path) -> Result<(), StudyError> {
    let tmp = temp_path(to);
    let _ = std::fs::remove_file(&tmp);
    if let Err(e) = std::fs::copy(from, &tmp) {
        let _ = std::fs::remove_file(&tmp);
        return Err(StudyError::io(to, e));
    }
    std::fs::rename(&tmp, to).map_err(|e| StudyError::io(to, e))
}

/// Copies a run folder's files (regular files only, no temporary or hidden ones),
/// `summary.json` last so that an interrupted copy leaves no valid summary.
fn copy_run(from: &Path, to: &Path) -> Result<(), StudyError> {
    // `to` was checked to be inside the target (no link on the way); created here.
    std::fs::create_dir_all(to).map_err(|e| StudyError::io(to, e))?;
    let _ = std::fs::remove_file(to.join(FAILURE_FILE));
    let _ = std::fs::remove_file(to.join(SUMMARY_FILE));
    let mut files: Vec<PathBuf> = std::fs::read_dir(from)
        .map_err(|e| StudyError::io(from, e))?
        .filter_map(|e| e.ok())
        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n != FAILURE_FILE && !n.to_string_lossy().starts_with('.'))
        })
        .collect();
    files.sort_by_key(|p| p.file_name().is_some_and(|n| n == SUMMARY_FILE));
    for f in files {
        let name = f.file_name().expect("a file name");
        copy_file(&f, &to.join(name))?;
    }
    Ok(())
}
