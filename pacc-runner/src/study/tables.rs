//! `runs.csv` (one row a run), `events.csv` (one row an event of a run, for studies whose runs
//! have disturbance events) and `table.csv` (one row a condition: mean, sample standard
//! deviation, minimum and maximum over the completed repetitions of every metric).
//!
//! Only runs whose outcome is `completed` enter `table.csv`; the others are counted in its
//! `n_not_completed` column and listed by name in `runs.csv`, never averaged.

use super::csv::field;
use super::error::StudyError;
use super::folder::{write_atomic, RunState, StudyFolder};
use super::spec::{Condition, StudyRun};
use pacc_metrics::{RepetitionStats, SummaryMetric};
use pacc_sim::summary::{Outcome, RunSummary};

/// Every scalar metric of the tables, in column order.
pub const TABLE_METRICS: [SummaryMetric; SummaryMetric::ALL.len()] = SummaryMetric::ALL;

/// The column name of a metric (`rms_q1_rad`, `a13_rad`, ...).
pub fn metric_column(metric: SummaryMetric) -> &'static str {
    match metric {
        SummaryMetric::RmsQ1Rad => "rms_q1_rad",
        SummaryMetric::RmsQ2Rad => "rms_q2_rad",
        SummaryMetric::RmsQ3Rad => "rms_q3_rad",
        SummaryMetric::MeanQ1Rad => "mean_q1_rad",
        SummaryMetric::MeanQ2Rad => "mean_q2_rad",
        SummaryMetric::MeanQ3Rad => "mean_q3_rad",
        SummaryMetric::RmsEqQ1Rad => "rms_eq_q1_rad",
        SummaryMetric::RmsEqQ2Rad => "rms_eq_q2_rad",
        SummaryMetric::RmsEqQ3Rad => "rms_eq_q3_rad",
        SummaryMetric::A13EqRad => "a13_eq_rad",
        SummaryMetric::RmsEndQ1Rad => "rms_end_q1_rad",
        SummaryMetric::RmsEndQ2Rad => "rms_end_q2_rad",
        SummaryMetric::RmsEndQ3Rad => "rms_end_q3_rad",
        other => other.name(),
    }
}

/// One condition's repetitions.
#[derive(Debug, Clone)]
pub struct ConditionRuns<'a> {
    /// The condition.
    pub condition: &'a Condition,
    /// Summaries of its completed runs.
    pub completed: Vec<&'a RunSummary>,
    /// Names of its runs that did not complete (ended early, failed or missing).
    pub not_completed: Vec<String>,
}

impl ConditionRuns<'_> {
    /// Statistics of `metric` over the completed runs; `None` when no run defines it.
    pub fn stats(&self, metric: SummaryMetric) -> Option<RepetitionStats> {
        RepetitionStats::from_values(
            metric.name(),
            self.completed.iter().map(|s| metric.value(&s.metrics)),
        )
        .ok()
    }
}

/// The states of a folder's runs grouped by condition, in matrix order.
pub fn group_by_condition<'a>(
    folder: &'a StudyFolder,
    states: &'a [(&'a StudyRun, RunState)],
) -> Vec<ConditionRuns<'a>> {
    folder
        .study
        .conditions()
        .iter()
        .map(|condition| {
            let mut group = ConditionRuns {
                condition,
                completed: Vec::new(),
                not_completed: Vec::new(),
            };
            for (run, state) in states.iter().filter(|(r, _)| &r.condition == condition) {
                match state {
                    RunState::Finished(s) if s.outcome == Outcome::Completed => {
                        group.completed.push(s)
                    }
                    _ => group.not_completed.push(run.scenario.name.clone()),
                }
            }
            group
        })
        .collect()
}

/// The columns that describe a condition's arm after its `arm` label: the springs and dampers
/// of the three joints, the gait's stride frequency, the grid coordinates (empty for a preset,
/// and for the quantities the grid does not have) and the grid's joints that a target below
/// their gravity floor left without a spring (`3`, `1 3`; `impedance.gravity_floor = "clamp"`).
pub const ARM_COLUMNS: [&str; 13] = [
    "k1_nm_per_rad",
    "k2_nm_per_rad",
    "k3_nm_per_rad",
    "d1_nms_per_rad",
    "d2_nms_per_rad",
    "d3_nms_per_rad",
    "stride_frequency_hz",
    "grid_k_nm_per_rad",
    "grid_d_nms_per_rad",
    "grid_frequency_hz",
    "grid_frequency_ratio",
    "grid_damping_ratio",
    "grid_clamped_joints",
];

/// The values of [`ARM_COLUMNS`] for a condition.
pub fn arm_fields(c: &Condition) -> Vec<String> {
    let g = c.arm.grid_point();
    let f = c.stride_frequency_hz;
    let mut out: Vec<String> = c
        .k_nm_per_rad
        .iter()
        .chain(&c.d_nms_per_rad)
        .map(|v| v.to_string())
        .collect();
    out.push(f.to_string());
    for v in [
        g.and_then(|g| g.k_nm_per_rad()),
        g.and_then(|g| g.d_nms_per_rad()),
        g.and_then(|g| g.frequency_hz(f)),
        g.and_then(|g| g.frequency_ratio(f)),
        g.and_then(|g| g.damping_ratio()),
    ] {
        out.push(num(v));
    }
    let clamped: Vec<String> = (0..3)
        .filter(|j| c.clamped_joints[*j])
        .map(|j| (j + 1).to_string())
        .collect();
    out.push(clamped.join(" "));
    out
}

fn num(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| x.to_string())
}

/// The outcome column of a run: its summary's outcome, `interrupted`, `failed`, `unreadable`
/// or `missing`.
pub fn state_label(state: &RunState) -> &'static str {
    match state {
        RunState::Finished(s) => s.outcome.as_str(),
        RunState::Interrupted(_) => "interrupted",
        RunState::Failed(_) => "failed",
        RunState::Unreadable(_) => "unreadable",
        RunState::Missing => "missing",
    }
}

/// Why a run is in its state, in words (empty for a run that is missing or completed).
pub fn state_detail(state: &RunState) -> String {
    match state {
        RunState::Finished(s) => pacc_sim::scenario::printable(&s.outcome_detail, 2000),
        RunState::Interrupted(why) | RunState::Failed(why) | RunState::Unreadable(why) => {
            why.clone()
        }
        RunState::Missing => String::new(),
    }
}

/// Text of `runs.csv`.
pub fn runs_csv(states: &[(&StudyRun, RunState)]) -> String {
    let mut out = format!(
        "name,gait,payload_kg,arm,{},controller,repetition,seed,outcome,outcome_detail,\
         sim_time_s,wall_time_s,mean_forward_velocity_mps",
        ARM_COLUMNS.join(",")
    );
    for m in TABLE_METRICS {
        out.push(',');
        out.push_str(metric_column(m));
    }
    out.push_str(",mpc_solve_us_median,mpc_solve_us_p99,mpc_failures\n");
    for (run, state) in states {
        let c = &run.condition;
        let summary = match state {
            RunState::Finished(s) => Some(s.as_ref()),
            _ => None,
        };
        let detail = state_detail(state);
        let mut row = vec![
            field(&run.scenario.name),
            field(c.gait.as_str()),
            c.payload_kg.to_string(),
            field(c.arm.label()),
        ];
        row.extend(arm_fields(c));
        row.extend([
            field(&c.controller),
            run.repetition.to_string(),
            run.scenario.seed.to_string(),
            state_label(state).to_string(),
            field(&detail),
            num(summary.map(|s| s.sim_time_s)),
            num(summary.map(|s| s.wall_time_s)),
            num(summary.and_then(|s| s.locomotion.mean_forward_velocity_mps)),
        ]);
        for m in TABLE_METRICS {
            row.push(num(summary.and_then(|s| m.value(&s.metrics))));
        }
        row.push(num(summary.and_then(|s| s.mpc_solve_us_median)));
        row.push(num(summary.and_then(|s| s.mpc_solve_us_p99)));
        row.push(summary.map_or(String::new(), |s| s.mpc_failures.to_string()));
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// Text of `table.csv`.
pub fn table_csv(groups: &[ConditionRuns<'_>]) -> String {
    let mut out = format!(
        "gait,payload_kg,arm,{},controller,n_completed,n_not_completed",
        ARM_COLUMNS.join(",")
    );
    for m in TABLE_METRICS {
        let c = metric_column(m);
        out.push_str(&format!(",{c}_mean,{c}_std,{c}_min,{c}_max"));
    }
    out.push('\n');
    for g in groups {
        let c = g.condition;
        out.push_str(&format!(
            "{},{},{},{},{},{},{}",
            field(c.gait.as_str()),
            c.payload_kg,
            field(c.arm.label()),
            arm_fields(c).join(","),
            field(&c.controller),
            g.completed.len(),
            g.not_completed.len()
        ));
        for m in TABLE_METRICS {
            let s = g.stats(m);
            out.push_str(&format!(
                ",{},{},{},{}",
                num(s.map(|s| s.mean)),
                num(s.and_then(|s| s.std_sample)),
                num(s.map(|s| s.min)),
                num(s.map(|s| s.max))
            ));
        }
        out.push('\n');
    }
    out
}

/// The columns of `events.csv` after the run's name and the event's index, kind and times.
const EVENT_COLUMNS: [&str; 17] = [
    "zmp_min_m",
    "zmp_time_below_violation_s",
    "zmp_time_below_near_boundary_s",
    "cop_min_m",
    "cop_time_below_violation_s",
    "static_hook_min_m",
    "cart_zmp_min_m",
    "cart_zmp_time_below_violation_s",
    "cart_zmp_time_below_near_boundary_s",
    "recovery_time_s",
    "recovered",
    "arm_peak_excursion_q1_rad",
    "arm_peak_excursion_q2_rad",
    "arm_peak_excursion_q3_rad",
    "fell",
    "samples",
    "outcome",
];

/// Text of `events.csv`: one row per event of every finished run (`None` when no run has
/// events). The columns are those of the summary's `events` ([`pacc_metrics::events`]).
pub fn events_csv(states: &[(&StudyRun, RunState)]) -> Option<String> {
    let mut out = format!(
        "name,gait,payload_kg,arm,controller,repetition,event,kind,start_s,duration_s,{}\n",
        EVENT_COLUMNS.join(",")
    );
    let mut any = false;
    for (run, state) in states {
        let RunState::Finished(s) = state else {
            continue;
        };
        let c = &run.condition;
        for (i, e) in s.events.iter().enumerate() {
            any = true;
            let m = &e.metrics;
            let peak = m.arm_peak_excursion_rad;
            let row = [
                field(&run.scenario.name),
                field(c.gait.as_str()),
                c.payload_kg.to_string(),
                field(c.arm.label()),
                field(&c.controller),
                run.repetition.to_string(),
                i.to_string(),
                field(&e.kind),
                e.start_s.to_string(),
                e.duration_s.to_string(),
                num(m.zmp.min_m),
                m.zmp.time_below_violation_s.to_string(),
                m.zmp.time_below_near_boundary_s.to_string(),
                num(m.cop.min_m),
                m.cop.time_below_violation_s.to_string(),
                num(m.static_hook.min_m),
                num(m.cart_zmp.min_m),
                m.cart_zmp.time_below_violation_s.to_string(),
                m.cart_zmp.time_below_near_boundary_s.to_string(),
                num(m.recovery_time_s),
                m.recovered.to_string(),
                num(peak.map(|p| p[0])),
                num(peak.map(|p| p[1])),
                num(peak.map(|p| p[2])),
                m.fell.to_string(),
                m.samples.to_string(),
                s.outcome.as_str().to_string(),
            ];
            out.push_str(&row.join(","));
            out.push('\n');
        }
    }
    any.then_some(out)
}

/// Writes `runs.csv` and `table.csv` into the folder, for the runs it holds, and
/// `events.csv` when its runs have disturbance events.
pub fn write_tables(folder: &StudyFolder) -> Result<(), StudyError> {
    let states = folder.states();
    write_atomic(&folder.dir.join("runs.csv"), &runs_csv(&states))?;
    if let Some(events) = events_csv(&states) {
        write_atomic(&folder.dir.join("events.csv"), &events)?;
    }
    let groups = group_by_condition(folder, &states);
    write_atomic(&folder.dir.join("table.csv"), &table_csv(&groups))
}
