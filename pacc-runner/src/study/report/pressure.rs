//! `report.md`'s section on the ZMP model and the hook force: per crawl and payload, over every
//! completed run of the study (all arm configurations), the time near an edge seen by the
//! study's ZMP, by the true contact forces' centre of pressure and by a ZMP whose hook force is
//! held at the payload's static weight, how much of its variation over the arm configurations
//! the hook force's dynamic part explains, and the distance between the ZMP and the CoP.

use std::fmt::Write as _;

use pacc_metrics::{RunningStats, SummaryMetric};

use crate::study::tables::ConditionRuns;

/// The values' statistics (every value is a finite metric of a completed run).
fn stats(v: &[f64]) -> RunningStats {
    let mut s = RunningStats::new();
    for &x in v {
        let _ = s.push(x);
    }
    s
}

fn mean(v: &[f64]) -> f64 {
    stats(v).mean().unwrap_or(f64::NAN)
}

fn std_pop(v: &[f64]) -> f64 {
    stats(v).rms_about_mean().unwrap_or(f64::NAN)
}

/// Share of the variance of `y` explained by a straight line in `x` (R^2); `None` without
/// variation.
fn r_squared(x: &[f64], y: &[f64]) -> Option<f64> {
    let (mx, my) = (mean(x), mean(y));
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let syy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    (sxx > 0.0 && syy > 0.0).then(|| sxy * sxy / (sxx * syy))
}

/// The section, or `None` when no crawl run carries the centre-of-pressure metrics.
pub fn section(
    groups: &[ConditionRuns<'_>],
    gaits: &[&str],
    payloads_kg: &[f64],
) -> Option<String> {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## The ZMP model, the centre of pressure and the hook force\n\n\
         Crawls, per payload, over every completed run (all arm configurations). % < 0.04 m: \
         mean time with the margin below 0.04 m of the study's ZMP, of the centre of pressure \
         (CoP) of the feet's true contact forces, and of the ZMP with the hook force held at the \
         payload's static weight. Spread: standard deviation over the runs of the ZMP's value, of \
         the static-hook value and of their difference (the hook force's dynamic part); R^2: the \
         share of the ZMP value's variance a line in that difference explains. ZMP-CoP: the \
         horizontal distance between the two points, RMS per run (mean over runs) and the \
         largest of any run.\n"
    );
    let _ = writeln!(
        md,
        "| gait | payload | runs | % < 0.04 m: ZMP | CoP | static hook | spread: ZMP | static hook \
         | force part | R^2 | ZMP-CoP RMS (mm) | ZMP-CoP max (mm) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    let mut rows = 0;
    for gait in gaits {
        for &p in payloads_kg {
            let runs: Vec<_> = groups
                .iter()
                .filter(|g| g.condition.gait == *gait && g.condition.payload_kg == p)
                .flat_map(|g| g.completed.iter())
                .collect();
            let value = |m: SummaryMetric| -> Option<Vec<f64>> {
                runs.iter().map(|s| m.value(&s.metrics)).collect()
            };
            let (Some(zmp), Some(cop), Some(stat), Some(d_rms), Some(d_max)) = (
                value(SummaryMetric::PctTimeMarginNearBoundary),
                value(SummaryMetric::PctTimeCopMarginNearBoundary),
                value(SummaryMetric::PctTimeStaticHookMarginNearBoundary),
                value(SummaryMetric::ZmpCopDistanceRmsM),
                value(SummaryMetric::ZmpCopDistanceMaxM),
            ) else {
                continue;
            };
            if zmp.is_empty() {
                continue;
            }
            let force: Vec<f64> = zmp.iter().zip(&stat).map(|(a, b)| a - b).collect();
            let r2 = r_squared(&force, &zmp).map_or("-".into(), |r| format!("{r:.2}"));
            let _ = writeln!(
                md,
                "| {gait} | {p} kg | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {r2} | \
                 {:.1} | {:.1} |",
                zmp.len(),
                mean(&zmp),
                mean(&cop),
                mean(&stat),
                std_pop(&zmp),
                std_pop(&stat),
                std_pop(&force),
                1e3 * mean(&d_rms),
                1e3 * stats(&d_max).max().unwrap_or(f64::NAN),
            );
            rows += 1;
        }
    }
    md.push('\n');
    (rows > 0).then_some(md)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn r_squared_has_known_values() {
        assert!((r_squared(&[0.0, 1.0, 2.0], &[1.0, 3.0, 5.0]).unwrap() - 1.0).abs() < 1e-12);
        let r = r_squared(&[0.0, 1.0, 2.0, 3.0], &[0.0, 1.0, 0.0, 1.0]).unwrap();
        assert!((r - 0.2).abs() < 1e-12);
        assert_eq!(r_squared(&[1.0, 1.0], &[0.0, 2.0]), None);
        assert!((std_pop(&[1.0, 3.0]) - 1.0).abs() < 1e-12);
    }
}
