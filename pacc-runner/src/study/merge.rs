//! Combining the output folders of a study's shards into one folder.

use super::error::StudyError;
use super::folder::{RunState, StudyFolder, FAILURE_FILE};
use super::tables::write_tables;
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

/// Copies every finished run of the `sources` (folders of the same study, same fingerprint)
/// into `out` (new, empty, or holding the same study), then writes `runs.csv` and `table.csv`.
/// Nothing is written when the sources disagree or `out` holds another study.
pub fn merge(sources: &[PathBuf], out: &Path) -> Result<MergeReport, StudyError> {
    let Some(first) = sources.first() else {
        return Err(StudyError::Folder {
            dir: out.to_path_buf(),
            message: "merge needs at least one source folder".into(),
        });
    };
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
    let target = StudyFolder::prepare(out, &folders[0].study)?;
    let mut report = MergeReport::default();
    for run in target.study.runs() {
        if matches!(target.state(run), RunState::Finished(_)) {
            report.already_present += 1;
            continue;
        }
        let name = &run.scenario.name;
        let dest = target.run_dir(name);
        let finished = folders
            .iter()
            .find(|f| matches!(f.state(run), RunState::Finished(_)));
        if let Some(src) = finished {
            copy_run(&src.run_dir(name), &dest)?;
            report.copied += 1;
            continue;
        }
        report.not_finished.push(name.clone());
        if let Some(src) = folders
            .iter()
            .find(|f| matches!(f.state(run), RunState::Failed(_)))
        {
            std::fs::create_dir_all(&dest).map_err(|e| StudyError::io(&dest, e))?;
            let from = src.run_dir(name).join(FAILURE_FILE);
            std::fs::copy(&from, dest.join(FAILURE_FILE)).map_err(|e| StudyError::io(from, e))?;
        }
    }
    write_tables(&target)?;
    Ok(report)
}

/// Copies a run folder's files, `summary.json` last so that an interrupted copy leaves no
/// valid summary.
fn copy_run(from: &Path, to: &Path) -> Result<(), StudyError> {
    std::fs::create_dir_all(to).map_err(|e| StudyError::io(to, e))?;
    let _ = std::fs::remove_file(to.join(FAILURE_FILE));
    let _ = std::fs::remove_file(to.join("summary.json"));
    let mut files: Vec<PathBuf> = std::fs::read_dir(from)
        .map_err(|e| StudyError::io(from, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.file_name().is_some_and(|n| n != FAILURE_FILE))
        .collect();
    files.sort_by_key(|p| p.file_name().is_some_and(|n| n == "summary.json"));
    for f in files {
        let name = f.file_name().expect("a file name");
        let dest = to.join(name);
        let tmp = dest.with_extension("copying");
        std::fs::copy(&f, &tmp).map_err(|e| StudyError::io(&f, e))?;
        std::fs::rename(&tmp, &dest).map_err(|e| StudyError::io(&dest, e))?;
    }
    Ok(())
}
