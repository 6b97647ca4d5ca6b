//! How long each arm preset needs to forget its start, and which runs' transient is too short
//! for it.
//!
//! Each joint's free oscillation decays as `exp(-t / tau)` with `tau = 1 / (2 pi f zeta)`, from
//! the arm's linear model at the run's carrying equilibrium (`excitation.arm` of the summary:
//! the joint's natural frequency `f` and damping ratio `zeta` with the other joints held). After
//! three decay times 5 % of a start disturbance is left; a run whose discarded transient is
//! shorter than that still carries some of its start in its metrics. The summary's RMS about the
//! value at the end of the transient (`rms_q_about_transient_end_rad`) shows how far the arm
//! still was from its post-transient mean there.

use super::kg;
use crate::study::spec::Study;
use crate::study::tables::ConditionRuns;
use std::fmt::Write as _;

/// The slowest joint decay time of a run, s, and that joint (0-based); `None` without the
/// arm's model in the summary (or with an undamped joint).
fn slowest_decay(s: &pacc_sim::summary::RunSummary) -> Option<(f64, usize)> {
    let arm = s.excitation.as_ref()?.arm.as_ref()?;
    arm.joint_decay_time_s
        .iter()
        .enumerate()
        .filter_map(|(j, t)| t.map(|t| (t, j)))
        .max_by(|a, b| a.0.total_cmp(&b.0))
}

/// One arm configuration at one payload: its slowest decay time over the gaits and its runs.
struct Row {
    arm: String,
    payload_kg: f64,
    decay_s: f64,
    joint: usize,
    runs: usize,
    short: usize,
}

/// The `report.md` section: per arm configuration and payload, the slowest joint decay time
/// (largest over the completed runs) and the runs whose transient is shorter than three of it.
pub fn section(study: &Study, groups: &[ConditionRuns<'_>]) -> Option<String> {
    let transient_s = study.spec.transient_s;
    let mut rows: Vec<Row> = Vec::new();
    let mut flagged = 0usize;
    for g in groups {
        for s in &g.completed {
            let Some((tau, joint)) = slowest_decay(s) else {
                continue;
            };
            let short = transient_s < 3.0 * tau;
            flagged += usize::from(short);
            let arm = g.condition.arm.label();
            let p = g.condition.payload_kg;
            match rows.iter_mut().find(|r| r.arm == arm && r.payload_kg == p) {
                Some(r) => {
                    if tau > r.decay_s {
                        (r.decay_s, r.joint) = (tau, joint);
                    }
                    r.runs += 1;
                    r.short += usize::from(short);
                }
                None => rows.push(Row {
                    arm: arm.to_string(),
                    payload_kg: p,
                    decay_s: tau,
                    joint,
                    runs: 1,
                    short: usize::from(short),
                }),
            }
        }
    }
    if rows.is_empty() {
        return None;
    }
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## How long the arm needs to forget its start\n\nThe slowest joint's decay time \
         constant 1 / (2 pi f zeta) from the arm's linear model at the carrying equilibrium \
         (largest over the gaits), and the runs whose {transient_s} s transient is shorter than \
         three of it (5 % of a start disturbance left). The summaries' RMS about the value at \
         the end of the transient (`rms_end_q*` in `table.csv`) shows how far each joint still \
         was from its post-transient mean there.\n\n\
         | arm | payload | slowest decay time (s) | joint | 3 x decay time (s) | runs with a shorter transient |\n\
         |---|---|---|---|---|---|"
    );
    for r in &rows {
        let _ = writeln!(
            md,
            "| {} | {} | {:.1} | q{} | {:.1} | {} of {} |",
            r.arm,
            kg(r.payload_kg),
            r.decay_s,
            r.joint + 1,
            3.0 * r.decay_s,
            r.short,
            r.runs
        );
    }
    md.push('\n');
    if flagged == 0 {
        let _ = writeln!(md, "Every run's transient is at least three decay times.\n");
    } else {
        let _ = writeln!(
            md,
            "{flagged} runs have a transient shorter than three decay times of their slowest \
             joint: their metrics keep part of their start.\n"
        );
    }
    Some(md)
}
