//! The report's section on disturbance events: per condition and event, what the event did
//! over the completed repetitions (the runs that fell are listed with the runs that did not
//! complete).

use crate::study::tables::ConditionRuns;
use std::fmt::Write as _;

/// Mean of the values, `None` when there is none.
fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (n, sum) = values.fold((0usize, 0.0), |(n, s), v| (n + 1, s + v));
    (n > 0).then(|| sum / n as f64)
}

fn show(v: Option<f64>, unit: &str) -> String {
    v.map_or("-".into(), |v| format!("{v:.3}{unit}"))
}

/// The section, `None` when no completed run has events.
pub fn section(groups: &[ConditionRuns<'_>]) -> Option<String> {
    let mut rows = String::new();
    for g in groups {
        let events = g.completed.first().map_or(0, |s| s.events.len());
        for i in 0..events {
            let of =
                |s: &&pacc_sim::summary::RunSummary| s.events.get(i).map(|e| e.metrics.clone());
            let metrics: Vec<_> = g.completed.iter().filter_map(of).collect();
            let first = &g.completed[0].events[i];
            let recovered: Vec<_> = metrics.iter().filter(|m| m.recovered).collect();
            let c = g.condition;
            let _ = writeln!(
                rows,
                "| {} | {} | {} | {} | {} {} s | {} | {} | {}/{} | {} | {} | {} |",
                c.gait,
                c.payload_kg,
                c.arm.label(),
                c.controller,
                first.kind,
                first.start_s,
                show(mean(metrics.iter().filter_map(|m| m.zmp.min_m)), " m"),
                show(mean(metrics.iter().filter_map(|m| m.cop.min_m)), " m"),
                recovered.len(),
                metrics.len(),
                show(
                    mean(recovered.iter().filter_map(|m| m.recovery_time_s)),
                    " s"
                ),
                show(
                    mean(
                        metrics
                            .iter()
                            .filter_map(|m| m.arm_peak_excursion_rad.map(|p| p[0]))
                    ),
                    " rad"
                ),
                show(
                    mean(
                        metrics
                            .iter()
                            .filter_map(|m| m.arm_peak_excursion_rad.map(|p| p[2]))
                    ),
                    " rad"
                ),
            );
        }
    }
    if rows.is_empty() {
        return None;
    }
    let mut md = String::from("## Disturbance events\n\n");
    md.push_str(
        "Means over the completed repetitions of each condition (`events.csv` has every run's \
         values; runs that fell are listed above). Margins are the smallest in the event's \
         window; recovered: back in the band the run held in the 5 s before the event and held \
         for 1 s; the recovery time is averaged over the recovered runs.\n\n",
    );
    md.push_str(
        "| gait | payload (kg) | arm | controller | event | ZMP margin min | CoP margin min | \
         recovered | recovery time | q1 peak excursion | q3 peak excursion |\n",
    );
    md.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
    md.push_str(&rows);
    md.push('\n');
    Some(md)
}
