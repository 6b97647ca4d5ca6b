//! Push-recovery envelopes: per condition and push direction, the largest push the robot
//! survives, found by bisection on the force.
//!
//! A study file with a `[push_envelope]` table is this kind of study. Its matrix (gaits x
//! payloads x arms x controllers, one repetition) gives the conditions; each condition is
//! pushed in `directions` horizontal directions, evenly spaced counter-clockwise from straight
//! ahead (+x, the walking direction; 90 degrees is to the robot's left), with a force held for
//! `duration_s` from `start_s`:
//!
//! ```text
//! probe max_force_n: survived -> the envelope is at least max_force_n (censored)
//! else bisect [0, max_force_n]: survived -> raise the lower end, fell -> lower the upper end,
//!      until the interval is at most resolution_n wide
//! ```
//!
//! A probe *survives* when its run completes (no fall, no payload on the floor, no divergence).
//! Every probe is a run of the study folder (`runs/<condition>_r0_dir<k>_<force>N/`), so an
//! interrupted sweep resumes where it stopped: the bisection is deterministic, and a probe
//! whose folder holds a valid summary of exactly its scenario is read instead of run.
//! `envelope.csv` holds one row per condition and direction.

use super::error::StudyError;
use super::folder::{write_atomic, RunState, StudyFolder};
pub use super::spec::PushEnvelopeSpec;
use super::spec::{Study, StudyRun};
use super::sweep::{execute, EpisodeFn, RunResult};
use pacc_sim::events::EventSpec;
use pacc_sim::output::stop;
use pacc_sim::summary::Outcome;

use std::fmt;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;

/// The envelope of one condition in one direction.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvelopePoint {
    /// The condition's reference run (its scenario without the push).
    pub run: StudyRun,
    /// Direction index, 0-based.
    pub direction: u32,
    /// Direction, degrees counter-clockwise from +x (straight ahead).
    pub direction_deg: f64,
    /// Largest force survived, N (0 when only unpushed walking is known to survive).
    pub survived_n: f64,
    /// Smallest force that ended the run, N (`None`: the largest force tried was survived).
    pub failed_n: Option<f64>,
    /// How the smallest failing probe ended.
    pub failed_outcome: Option<Outcome>,
    /// Probes run or read.
    pub probes: u32,
    /// Probes that could not run (no summary), with the reason: the point is incomplete.
    pub problems: Vec<String>,
}

/// The run of a probe: the condition's run pushed with `force_n` in direction `k`.
pub fn probe_run(run: &StudyRun, spec: &PushEnvelopeSpec, k: u32, force_n: f64) -> StudyRun {
    let angle = spec.direction_deg(k).to_radians();
    let mut probe = run.clone();
    let s = &mut probe.scenario;
    s.name = format!("{}_dir{k:02}_{force_n:.1}N", run.scenario.name);
    s.events = vec![EventSpec::Push {
        start_s: spec.start_s,
        duration_s: spec.duration_s,
        force_w_n: [force_n * angle.cos(), force_n * angle.sin(), 0.0],
        after_s: spec.after_s,
    }];
    probe
}

/// Why a probe has no outcome.
#[derive(Debug, Clone, PartialEq)]
pub enum ProbeError {
    /// It was stopped by a signal.
    Interrupted,
    /// It failed to start or panicked: the sweep's reason.
    Failed(String),
    /// Its files could not all be written: the path and the OS error.
    Output(String),
}

impl fmt::Display for ProbeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ProbeError::Interrupted => write!(f, "interrupted"),
            ProbeError::Failed(why) | ProbeError::Output(why) => write!(f, "{why}"),
        }
    }
}

impl std::error::Error for ProbeError {}

/// Outcome of a probe, running it unless the folder holds its summary; `Err` with the reason
/// when it has none (failed to start, interrupted, files not written).
fn probe_outcome(
    folder: &StudyFolder,
    probe: &StudyRun,
    episode: &EpisodeFn,
) -> Result<Outcome, ProbeError> {
    if let RunState::Finished(s) = folder.state(probe) {
        return Ok(s.outcome);
    }
    match execute(folder, probe, episode) {
        RunResult::Finished(Outcome::Interrupted) => Err(ProbeError::Interrupted),
        RunResult::Finished(o) => Ok(o),
        RunResult::Failed(why) => Err(ProbeError::Failed(why)),
        RunResult::OutputError(why) => Err(ProbeError::Output(why)),
    }
}

/// Bisection of one condition in one direction (see the module docs).
fn bisect(
    folder: &StudyFolder,
    run: &StudyRun,
    spec: &PushEnvelopeSpec,
    k: u32,
    episode: &EpisodeFn,
) -> EnvelopePoint {
    let mut point = EnvelopePoint {
        run: run.clone(),
        direction: k,
        direction_deg: spec.direction_deg(k),
        survived_n: 0.0,
        failed_n: None,
        failed_outcome: None,
        probes: 0,
        problems: Vec::new(),
    };
    let mut force_n = spec.max_force_n;
    loop {
        if stop::requested().is_some() {
            point
                .problems
                .push("stopped before the bisection ended".into());
            return point;
        }
        let probe = probe_run(run, spec, k, force_n);
        point.probes += 1;
        match probe_outcome(folder, &probe, episode) {
            Ok(Outcome::Completed) => point.survived_n = force_n,
            Ok(o) => {
                point.failed_n = Some(force_n);
                point.failed_outcome = Some(o);
            }
            Err(why) => {
                point
                    .problems
                    .push(format!("{}: {why}", probe.scenario.name));
                return point;
            }
        }
        let Some(hi) = point.failed_n else {
            return point; // the largest force was survived
        };
        if hi - point.survived_n <= spec.resolution_n + 1e-9 {
            return point;
        }
        // The midpoint on a 0.1 N grid (the probes' names carry 0.1 N).
        force_n = ((point.survived_n + hi) * 5.0).round() / 10.0;
    }
}

/// What an envelope sweep did.
#[derive(Debug, Clone)]
pub struct EnvelopeReport {
    /// One point per condition and direction, in matrix then direction order.
    pub points: Vec<EnvelopePoint>,
}

/// Runs the envelope of `study` (it has a `[push_envelope]` table) into `out` with `jobs`
/// worker threads, each bisecting one condition and direction at a time; `on_point` is called
/// after each point. Writes `envelope.csv`.
pub fn sweep_envelope(
    study: &Study,
    out: &Path,
    jobs: usize,
    episode: &EpisodeFn,
    on_point: &mut dyn FnMut(&EnvelopePoint, usize, usize),
) -> Result<EnvelopeReport, StudyError> {
    let spec = study
        .spec
        .push_envelope
        .as_ref()
        .expect("an envelope study has a [push_envelope] table");
    let folder = StudyFolder::prepare(out, study)?;
    let tasks: Vec<(usize, u32)> = (0..study.runs().len())
        .flat_map(|r| (0..spec.directions).map(move |k| (r, k)))
        .collect();
    let next = AtomicUsize::new(0);
    let (tx, rx) = mpsc::channel::<(usize, EnvelopePoint)>();
    let mut points: Vec<Option<EnvelopePoint>> = vec![None; tasks.len()];
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, tasks.len().max(1)) {
            let tx = tx.clone();
            let (tasks, next, folder) = (&tasks, &next, &folder);
            scope.spawn(move || loop {
                if stop::requested().is_some() {
                    break;
                }
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(&(r, k)) = tasks.get(i) else { break };
                let point = bisect(folder, &study.runs()[r], spec, k, episode);
                if tx.send((i, point)).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        for (done, (i, point)) in rx.iter().enumerate() {
            on_point(&point, done + 1, tasks.len());
            points[i] = Some(point);
        }
    });
    let points: Vec<EnvelopePoint> = points.into_iter().flatten().collect();
    write_atomic(&out.join(ENVELOPE_FILE), &envelope_csv(spec, &points))?;
    Ok(EnvelopeReport { points })
}

/// The table of an envelope study, in its folder.
pub const ENVELOPE_FILE: &str = "envelope.csv";

/// Text of `envelope.csv`: one row per condition and direction.
pub fn envelope_csv(spec: &PushEnvelopeSpec, points: &[EnvelopePoint]) -> String {
    let mut out = String::from(
        "gait,payload_kg,arm,controller,direction_deg,survived_force_n,failed_force_n,\
         survived_impulse_ns,failed_outcome,probes,complete\n",
    );
    for p in points {
        let c = &p.run.condition;
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            c.gait,
            c.payload_kg,
            c.arm.label(),
            c.controller,
            p.direction_deg,
            p.survived_n,
            p.failed_n.map_or(String::new(), |f| f.to_string()),
            // Force x duration, to 1e-6 N s (no binary-fraction tail in the table).
            (p.survived_n * spec.duration_s * 1e6).round() / 1e6,
            p.failed_outcome.map_or("", |o| o.as_str()),
            p.probes,
            p.problems.is_empty(),
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> PushEnvelopeSpec {
        PushEnvelopeSpec {
            directions: 8,
            start_s: 6.0,
            duration_s: 0.1,
            max_force_n: 400.0,
            resolution_n: 10.0,
            after_s: 3.0,
        }
    }

    #[test]
    fn directions_probes_and_ranges() {
        let s = spec();
        assert_eq!(s.direction_deg(2), 90.0);
        assert_eq!(s.max_probes(), 7); // 400, then 200, 100, 50, 25, 12.5, 6.25 wide
        assert!(s.validate(10.0, 2.0).is_ok());
        let key = |s: PushEnvelopeSpec| s.validate(10.0, 2.0).unwrap_err().key;
        assert_eq!(
            key(PushEnvelopeSpec {
                directions: 3,
                ..spec()
            }),
            "push_envelope.directions"
        );
        assert_eq!(
            key(PushEnvelopeSpec {
                start_s: 1.0,
                ..spec()
            }),
            "push_envelope.start_s"
        );
        assert_eq!(
            key(PushEnvelopeSpec {
                after_s: 4.0,
                ..spec()
            }),
            "push_envelope.after_s"
        );
        assert_eq!(
            key(PushEnvelopeSpec {
                resolution_n: 500.0,
                ..spec()
            }),
            "push_envelope.resolution_n"
        );
        assert_eq!(
            key(PushEnvelopeSpec {
                max_force_n: 2000.0,
                ..spec()
            }),
            "push_envelope.max_force_n"
        );
    }
}
