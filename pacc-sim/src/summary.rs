//! `summary.json`: one run's outcome, locomotion quality, the study's metrics and the scenario.

use crate::episode::locomotion::LocomotionSummary;
use crate::output::read::{read_text_capped, Links, ReadError};
use crate::output::{write_file, OutputError};
use crate::scenario::Scenario;
use pacc_metrics::RunSummaryMetrics;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The full duration was simulated without a fall.
    Completed,
    /// The trunk went too low or tilted too far.
    Fell,
    /// The simulation produced a bad state (NaN, MuJoCo warning).
    Diverged,
    /// The payload touched the floor.
    PayloadOnFloor,
    /// The controller refused its input (e.g. a non-finite state).
    ControllerError,
    /// A SIGINT or SIGTERM stopped the run (a sweep redoes it).
    Interrupted,
}

impl Outcome {
    /// The snake_case name used in files and tables.
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::Completed => "completed",
            Outcome::Fell => "fell",
            Outcome::Diverged => "diverged",
            Outcome::PayloadOnFloor => "payload_on_floor",
            Outcome::ControllerError => "controller_error",
            Outcome::Interrupted => "interrupted",
        }
    }
}

/// One run's summary (serialised as `summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Run name (`<gait>_<payload>kg_<arm>_r<rep>` in sweeps, `<arm>` = `D`, `UD` or a grid
    /// point's label).
    pub name: String,
    /// How the run ended.
    pub outcome: Outcome,
    /// Why, in words (empty for `completed`).
    pub outcome_detail: String,
    /// Simulated time reached, s.
    pub sim_time_s: f64,
    /// Wall-clock time of the episode loop, s.
    pub wall_time_s: f64,
    /// Physics steps taken.
    pub steps: u64,
    /// Speed, attitude, stance, height and hook-force estimate error after the transient.
    #[serde(flatten)]
    pub locomotion: LocomotionSummary,
    /// The study's metrics over the post-transient interval.
    #[serde(flatten)]
    pub metrics: RunSummaryMetrics,
    /// Spectra of the arm, trunk and hook signals after the transient, and the arm's linear
    /// model's prediction from the measured trunk motion (`None`: too short a run).
    #[serde(default)]
    pub excitation: Option<crate::episode::excitation::ExcitationSummary>,
    /// What each of the scenario's events did, in the file's order (empty without events).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub events: Vec<EventSummary>,
    /// Median MPC solve time, us.
    pub mpc_solve_us_median: Option<f64>,
    /// 99th percentile of the MPC solve time, us.
    pub mpc_solve_us_p99: Option<f64>,
    /// MPC solves.
    pub mpc_solves: u64,
    /// Failed or inaccurate MPC solves (the previous plan was reused).
    pub mpc_failures: u64,
    /// Software name and version.
    pub software: String,
    /// The controller profile the run used (`pacc`, `robust`).
    pub controller_profile: String,
    /// The complete controller configuration the run used: the scenario's `[controller]`
    /// table with every key resolved (profile values included).
    pub controller_config: crate::controller_spec::ControllerSpec,
    /// Output files of the run that could not be written (path and OS error); absent when
    /// every file was written. A study redoes such a run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_error: Option<String>,
    /// The scenario that produced the run.
    pub scenario: Scenario,
}

/// One event of the run and what it did ([`pacc_metrics::events`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EventSummary {
    /// The event's `kind` (`push`, `hook_impulse`, `payload_mass`).
    pub kind: String,
    /// Its start, s.
    pub start_s: f64,
    /// How long it acted, s (0 for a mass change).
    pub duration_s: f64,
    /// Margins in its window, recovery, arm excursion, fall.
    #[serde(flatten)]
    pub metrics: pacc_metrics::events::EventMetrics,
}

/// The largest `summary.json` read, bytes (a summary has a few tens of kilobytes).
pub const MAX_SUMMARY_BYTES: u64 = 16 << 20;

impl RunSummary {
    /// The summary as pretty JSON (the content of `summary.json`).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a summary always serialises")
    }

    /// Writes the summary as pretty JSON, atomically (temporary file + rename, see
    /// [`write_file`]), so a reader never sees a half-written summary.
    pub fn write(&self, path: &Path) -> Result<(), OutputError> {
        write_file(path, self.to_json().as_bytes())
    }

    /// Reads a summary written by [`RunSummary::write`]: a regular file of at most
    /// [`MAX_SUMMARY_BYTES`], never through a symbolic link (a FIFO, a device or a link in a
    /// run folder is refused at once, see [`read_capped`](crate::output::read::read_capped)).
    pub fn read(path: &Path) -> Result<RunSummary, SummaryReadError> {
        let fail = |problem| SummaryReadError {
            path: path.to_path_buf(),
            problem,
        };
        let text = read_text_capped(path, MAX_SUMMARY_BYTES, Links::Refuse)
            .map_err(|e| fail(SummaryProblem::Read(e)))?;
        serde_json::from_str(&text).map_err(|e| fail(SummaryProblem::Parse(e)))
    }
}

/// A summary that could not be read: the file and what went wrong.
#[derive(Debug)]
pub struct SummaryReadError {
    /// The summary file.
    pub path: PathBuf,
    /// What went wrong.
    pub problem: SummaryProblem,
}

/// What went wrong reading a summary.
#[derive(Debug)]
pub enum SummaryProblem {
    /// The file could not be read (missing, not a regular file, too large, a link).
    Read(ReadError),
    /// The file is not a summary of this format (damaged, truncated, another file).
    Parse(serde_json::Error),
}

impl SummaryReadError {
    /// No file at the path (a run that never wrote one), as opposed to a damaged one.
    pub fn is_missing(&self) -> bool {
        matches!(&self.problem, SummaryProblem::Read(ReadError::Io(e)) if e.kind() == std::io::ErrorKind::NotFound)
    }
}

impl std::fmt::Display for SummaryReadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.problem {
            SummaryProblem::Read(e) => write!(f, "{}: {e}", self.path.display()),
            SummaryProblem::Parse(e) => write!(f, "{}: {e}", self.path.display()),
        }
    }
}

impl std::error::Error for SummaryReadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.problem {
            SummaryProblem::Read(e) => Some(e),
            SummaryProblem::Parse(e) => Some(e),
        }
    }
}

/// Median and 99th percentile of a sample (sorted in place); `None` when empty.
pub fn median_p99(values: &mut [f64]) -> (Option<f64>, Option<f64>) {
    if values.is_empty() {
        return (None, None);
    }
    values.sort_by(f64::total_cmp);
    let at = |q: f64| values[((values.len() - 1) as f64 * q).round() as usize];
    (Some(at(0.5)), Some(at(0.99)))
}
