//! Running a study's runs on local worker threads, resumably.
//!
//! A run whose folder already holds a valid summary of exactly its scenario is skipped; every
//! other run of the shard is (re)done. `run_episode` writes `summary.json` last and atomically,
//! so a run killed midway leaves no valid summary and is redone by the next sweep. A panic in
//! one run is caught and recorded in its `failure.txt`; the sweep goes on.
//!
//! The sweep locks its shard's runs in the folder ([`StudyFolder::prepare_for_runs`]) for its
//! whole duration. On a stop request (SIGINT, SIGTERM: [`pacc_sim::output::stop`]) it starts no
//! more runs; the runs in flight end with the outcome `interrupted` and are redone by the next
//! sweep; the tables are written as usual.

use super::error::StudyError;
use super::folder::{check_is_folder, write_atomic, RunState, StudyFolder, FAILURE_FILE};
use super::shard::Shard;
use super::spec::{Study, StudyRun};
use super::tables::write_tables;
use pacc_sim::episode::{resolve_scene, run_episode, EpisodeError, EpisodeOptions};
use pacc_sim::output::stop::{self, StopSignal};
use pacc_sim::scenario::Scenario;
use pacc_sim::summary::{Outcome, RunSummary};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Instant;

/// How to run a sweep.
#[derive(Debug, Clone, Copy)]
pub struct SweepOptions {
    /// Worker threads, >= 1.
    pub jobs: usize,
    /// The slice of the run list to run.
    pub shard: Shard,
}

/// How one run of the sweep ended.
#[derive(Debug, Clone, PartialEq)]
pub enum RunResult {
    /// A summary was written; the run's outcome (`completed` or why it ended early).
    Finished(Outcome),
    /// No summary: the run panicked or could not start; the reason.
    Failed(String),
    /// The run's files (or some of them) could not be written: the path and the OS error.
    OutputError(String),
}

/// Reported once per run that was executed (skipped runs are counted in [`SweepPlan`]).
#[derive(Debug, Clone)]
pub struct RunEvent {
    /// Runs executed so far, this one included.
    pub done: usize,
    /// Runs to execute in this sweep.
    pub total: usize,
    /// The run's name.
    pub name: String,
    /// How it ended.
    pub result: RunResult,
    /// Wall time of the run, s.
    pub wall_time_s: f64,
}

/// What a sweep is about to do.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SweepPlan {
    /// Runs of the matrix.
    pub matrix_runs: usize,
    /// Runs in this shard.
    pub shard_runs: usize,
    /// Shard runs already finished (skipped).
    pub skipped: usize,
    /// Shard runs to execute.
    pub to_run: usize,
}

/// What a sweep did.
#[derive(Debug, Clone)]
pub struct SweepReport {
    /// The plan it followed.
    pub plan: SweepPlan,
    /// Executed runs that completed.
    pub completed: usize,
    /// Executed runs that ended early (fell, diverged, ...), by name.
    pub ended_early: Vec<(String, Outcome)>,
    /// Executed runs without a summary, by name, with the reason.
    pub failed: Vec<(String, String)>,
    /// Executed runs whose files could not all be written, by name, with the path and the OS
    /// error (also counted in `failed`).
    pub output_errors: Vec<(String, String)>,
    /// Runs stopped by a signal, by name.
    pub interrupted: Vec<String>,
    /// Runs of the plan not started because of a stop request.
    pub not_started: usize,
    /// The signal that stopped the sweep, if one did.
    pub stopped_by: Option<StopSignal>,
    /// Wall time of the whole sweep, s.
    pub wall_time_s: f64,
}

impl SweepReport {
    /// True when every run of the plan was executed and completed.
    pub fn all_completed(&self) -> bool {
        self.ended_early.is_empty()
            && self.failed.is_empty()
            && self.interrupted.is_empty()
            && self.not_started == 0
    }
}

/// Runs one scenario into a run folder and returns its summary (written there as
/// `summary.json`, last).
pub type EpisodeFn = dyn Fn(&Scenario, &Path) -> Result<RunSummary, EpisodeError> + Sync;

/// The episode of a sweep: [`run_episode`] with the scenario's scene, writing into `run_dir`.
pub fn default_episode(scenario: &Scenario, run_dir: &Path) -> Result<RunSummary, EpisodeError> {
    run_episode(
        scenario,
        EpisodeOptions {
            scene: resolve_scene(&scenario.sim.scene),
            run_dir: Some(run_dir.to_path_buf()),
            progress: None,
            live: None,
        },
    )
}

/// Runs `study` into `out` (see the module docs). `on_plan` is called once before the first
/// run, `on_run` after each executed run (on the calling thread). Writes `runs.csv` and
/// `table.csv` at the end for every run present in the folder.
pub fn sweep(
    study: &Study,
    out: &Path,
    options: SweepOptions,
    on_plan: &mut dyn FnMut(&SweepPlan),
    on_run: &mut dyn FnMut(&RunEvent),
) -> Result<SweepReport, StudyError> {
    sweep_with(study, out, options, &default_episode, on_plan, on_run)
}

/// As [`sweep`], with `episode` running each run instead of [`default_episode`].
pub fn sweep_with(
    study: &Study,
    out: &Path,
    options: SweepOptions,
    episode: &EpisodeFn,
    on_plan: &mut dyn FnMut(&SweepPlan),
    on_run: &mut dyn FnMut(&RunEvent),
) -> Result<SweepReport, StudyError> {
    let started = Instant::now();
    let mine: Vec<usize> = (0..study.runs().len())
        .filter(|k| options.shard.contains(*k))
        .collect();
    let folder = StudyFolder::prepare_for_runs(out, study, &mine)?;
    let planned = plan(study, out, options.shard)?;
    let todo: Vec<&StudyRun> = planned
        .iter()
        .filter(|p| !p.state.is_finished())
        .map(|p| p.run)
        .collect();
    let plan = SweepPlan {
        matrix_runs: study.runs().len(),
        shard_runs: planned.len(),
        skipped: planned.len() - todo.len(),
        to_run: todo.len(),
    };
    on_plan(&plan);

    let next = AtomicUsize::new(0);
    let (tx, rx) = mpsc::channel::<(String, RunResult, f64)>();
    let mut report = SweepReport {
        plan: plan.clone(),
        completed: 0,
        ended_early: Vec::new(),
        failed: Vec::new(),
        output_errors: Vec::new(),
        interrupted: Vec::new(),
        not_started: 0,
        stopped_by: None,
        wall_time_s: 0.0,
    };
    let started_runs = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for _ in 0..options.jobs.max(1).min(todo.len().max(1)) {
            let tx = tx.clone();
            let (todo, next, folder, started_runs) = (&todo, &next, &folder, &started_runs);
            scope.spawn(move || loop {
                if stop::requested().is_some() {
                    break;
                }
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(run) = todo.get(k) else { break };
                started_runs.fetch_add(1, Ordering::Relaxed);
                let t0 = Instant::now();
                let result = execute(folder, run, episode);
                if tx
                    .send((
                        run.scenario.name.clone(),
                        result,
                        t0.elapsed().as_secs_f64(),
                    ))
                    .is_err()
                {
                    break;
                }
            });
        }
        drop(tx);
        for (done, (name, result, wall_time_s)) in rx.iter().enumerate() {
            match &result {
                RunResult::Finished(Outcome::Completed) => report.completed += 1,
                RunResult::Finished(Outcome::Interrupted) => report.interrupted.push(name.clone()),
                RunResult::Finished(o) => report.ended_early.push((name.clone(), *o)),
                RunResult::OutputError(why) => {
                    report.output_errors.push((name.clone(), why.clone()));
                    report.failed.push((name.clone(), why.clone()));
                }
                RunResult::Failed(why) => report.failed.push((name.clone(), why.clone())),
            }
            on_run(&RunEvent {
                done: done + 1,
                total: plan.to_run,
                name,
                result,
                wall_time_s,
            });
        }
    });
    report.not_started = todo.len() - started_runs.load(Ordering::Relaxed);
    report.stopped_by = stop::requested();
    write_tables(&folder)?;
    report.wall_time_s = started.elapsed().as_secs_f64();
    Ok(report)
}

/// One run of a shard and what the output folder already holds for it.
#[derive(Debug, Clone)]
pub struct PlannedRun<'a> {
    /// Position in the matrix (0-based).
    pub index: usize,
    /// The run (its scenario holds the name and the seed).
    pub run: &'a StudyRun,
    /// What `out` holds for it ([`RunState::Missing`] when `out` does not exist yet).
    pub state: RunState,
}

/// The runs of `shard`, in matrix order, with what `out` already holds for each; creates and
/// changes nothing. An error when `out` holds something else than this study (as [`sweep`]
/// would refuse it).
///
/// ```
/// use pacc_runner::study::{sweep::plan, RunState, Shard, Study};
/// let study = Study::from_toml_str(
///     "name = \"s\"\ngaits = [\"cc\"]\npayloads_kg = [0, 5]\nrepetitions = 2\n",
///     "s.toml",
/// )?;
/// let out = std::env::temp_dir().join("pacc_plan_doc_missing");
/// let runs = plan(&study, &out, Shard::parse("1/2")?)?;
/// assert_eq!(runs.len(), 4); // 1 gait x 2 payloads x D/UD x 2 reps = 8, every 2nd
/// assert!(runs.iter().all(|p| p.state == RunState::Missing));
/// assert_eq!(runs[1].index, 2);
/// assert!(!out.exists());
/// # Ok::<(), pacc_runner::study::StudyError>(())
/// ```
pub fn plan<'a>(
    study: &'a Study,
    out: &Path,
    shard: Shard,
) -> Result<Vec<PlannedRun<'a>>, StudyError> {
    check_is_folder(out)?;
    let folder = StudyFolder::check(out, study)?;
    study
        .runs()
        .iter()
        .enumerate()
        .filter(|(k, _)| shard.contains(*k))
        .map(|(index, run)| {
            let state = match &folder {
                Some(f) => {
                    // A run folder (or `runs`) that is a link is refused before any run starts.
                    f.checked_run_dir(&run.scenario.name, false)?;
                    f.state(run)
                }
                None => RunState::Missing,
            };
            Ok(PlannedRun { index, run, state })
        })
        .collect()
}

/// Runs one episode into its folder; a panic or a set-up error becomes `failure.txt`.
pub(crate) fn execute(folder: &StudyFolder, run: &StudyRun, episode: &EpisodeFn) -> RunResult {
    let dir = match folder.checked_run_dir(&run.scenario.name, true) {
        Ok(dir) => dir,
        Err(e @ StudyError::Io { .. }) => return RunResult::OutputError(e.to_string()),
        Err(e) => return RunResult::Failed(e.to_string()),
    };
    let outcome = catch_unwind(AssertUnwindSafe(|| episode(&run.scenario, &dir)));
    let why = match outcome {
        Ok(Ok(summary)) => match summary.output_error {
            Some(e) => return RunResult::OutputError(e),
            None => return RunResult::Finished(summary.outcome),
        },
        Ok(Err(e)) if e.is_output() => return RunResult::OutputError(e.to_string()),
        Ok(Err(e)) => format!("the run could not start: {e}"),
        Err(panic) => {
            let msg = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic payload".into());
            format!("panicked: {msg}")
        }
    };
    if let Err(e) = write_atomic(&dir.join(FAILURE_FILE), &format!("{why}\n")) {
        return RunResult::Failed(format!("{why} (and {e})"));
    }
    RunResult::Failed(why)
}
