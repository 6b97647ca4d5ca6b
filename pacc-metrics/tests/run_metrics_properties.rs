//! The streaming run metrics against a straightforward two-pass computation over the stored
//! series, on random runs with a transient, line supports, undefined margins and invalid samples.

use pacc_metrics::{
    MetricsSample, RunMetrics, RunMetricsConfig, SampleClass, SignedMargin, SupportKind,
};
use proptest::prelude::*;

const KINDS: [SupportKind; 4] = [
    SupportKind::Polygon,
    SupportKind::Line,
    SupportKind::Point,
    SupportKind::None,
];

#[derive(Debug, Clone)]
struct Step {
    dt_s: f64,
    q_rad: [f64; 3],
    f_n: [f64; 3],
    kind: SupportKind,
    margin_m: Option<f64>,
    nan_at: Option<usize>,
}

fn step() -> impl Strategy<Value = Step> {
    (
        0.001f64..0.05,
        prop::array::uniform3(-1.0f64..1.0),
        prop::array::uniform3(-30.0f64..30.0),
        // Mostly polygon support, as in a crawl.
        prop_oneof![6 => Just(0usize), 1 => 1usize..4],
        prop::option::weighted(0.95, -0.1f64..0.15),
        prop::option::weighted(0.05, 0usize..8),
    )
        .prop_map(|(dt_s, q, f, kind, margin_m, nan_at)| Step {
            dt_s,
            // An offset reference value, as for q2 carrying the load.
            q_rad: [q[0], q[1] - 0.7, 0.2 * q[2]],
            f_n: f,
            kind: KINDS[kind],
            margin_m,
            nan_at,
        })
}

fn sample_of(time_s: f64, s: &Step) -> MetricsSample {
    let mut sample = MetricsSample {
        time_s,
        arm_q_rad: s.q_rad,
        hook_force_w_n: s.f_n,
        pressure: None,
        zmp_margin: SignedMargin {
            kind: s.kind,
            margin_m: s.margin_m,
        },
    };
    match s.nan_at {
        Some(i @ 0..=2) => sample.arm_q_rad[i] = f64::NAN,
        Some(i @ 3..=5) => sample.hook_force_w_n[i - 3] = f64::INFINITY,
        Some(6) => sample.zmp_margin.margin_m = Some(f64::NAN),
        Some(_) => sample.time_s = f64::NAN,
        None => {}
    }
    sample
}

fn mean(xs: &[f64]) -> f64 {
    xs.iter().sum::<f64>() / xs.len() as f64
}

fn rms_about_mean(xs: &[f64]) -> f64 {
    let m = mean(xs);
    (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / xs.len() as f64).sqrt()
}

fn close(a: Option<f64>, b: Option<f64>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => (a - b).abs() < 1e-9,
        (None, None) => true,
        _ => false,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    #[test]
    fn streaming_summary_equals_two_pass_over_the_post_settling_samples(
        steps in prop::collection::vec(step(), 1..400),
        transient_fraction in 0.0f64..0.8,
    ) {
        let duration_s: f64 = steps.iter().map(|s| s.dt_s).sum();
        let transient_s = transient_fraction * duration_s;
        let mut run = RunMetrics::new(RunMetricsConfig::new(transient_s).unwrap());

        let mut time_s = 0.0;
        let (mut q, mut fxy, mut margins) = ([vec![], vec![], vec![]], vec![], vec![]);
        let (mut transient, mut invalid, mut not_polygon, mut undefined) = (0u64, 0u64, 0u64, 0u64);
        for s in &steps {
            time_s += s.dt_s;
            let sample = sample_of(time_s, s);
            let class = run.push(&sample).unwrap();
            // Reference classification and stored series.
            let expected = if s.nan_at.is_some() {
                invalid += 1;
                SampleClass::Invalid
            } else if time_s < transient_s {
                transient += 1;
                SampleClass::Transient
            } else {
                for (series, qi) in q.iter_mut().zip(s.q_rad) {
                    series.push(qi);
                }
                fxy.push((s.f_n[0].powi(2) + s.f_n[1].powi(2)).sqrt());
                match (s.kind, s.margin_m) {
                    (SupportKind::Polygon, Some(m)) => margins.push(m),
                    (SupportKind::Polygon, None) => undefined += 1,
                    _ => not_polygon += 1,
                }
                SampleClass::Used
            };
            prop_assert_eq!(class, expected);
        }

        let summary = run.summary();
        prop_assert_eq!(summary.samples_total, steps.len() as u64);
        prop_assert_eq!(summary.samples_used, fxy.len() as u64);
        prop_assert_eq!(summary.samples_excluded_transient, transient);
        prop_assert_eq!(summary.samples_invalid, invalid);
        prop_assert_eq!(summary.samples_margin_used, margins.len() as u64);
        prop_assert_eq!(summary.samples_margin_not_polygon, not_polygon);
        prop_assert_eq!(summary.samples_margin_undefined, undefined);
        prop_assert_eq!(
            summary.samples_used + summary.samples_excluded_transient + summary.samples_invalid,
            summary.samples_total
        );

        if fxy.is_empty() {
            prop_assert_eq!(summary.rms_q_rad, None);
            prop_assert_eq!(summary.a13_rad, None);
            prop_assert_eq!(summary.hook_force_xy_rms_n, None);
        } else {
            let rms: Vec<f64> = q.iter().map(|qi| rms_about_mean(qi)).collect();
            let got = summary.rms_q_rad.unwrap();
            for i in 0..3 {
                prop_assert!((got[i] - rms[i]).abs() < 1e-9);
                prop_assert!((summary.mean_q_rad.unwrap()[i] - mean(&q[i])).abs() < 1e-9);
            }
            prop_assert!(close(summary.a13_rad, Some((rms[0].powi(2) + rms[2].powi(2)).sqrt())));
            let force_rms = (fxy.iter().map(|f| f * f).sum::<f64>() / fxy.len() as f64).sqrt();
            prop_assert!(close(summary.hook_force_xy_rms_n, Some(force_rms)));
            prop_assert!(close(summary.hook_force_xy_mean_n, Some(mean(&fxy))));
            let peak = fxy.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            prop_assert!(close(summary.hook_force_xy_peak_n, Some(peak)));
        }

        if margins.is_empty() {
            prop_assert_eq!(summary.zmp_margin_mean_m, None);
            prop_assert_eq!(summary.zmp_margin_min_m, None);
            prop_assert_eq!(summary.pct_time_margin_near_boundary, None);
            prop_assert_eq!(summary.pct_time_margin_violation, None);
        } else {
            let n = margins.len() as f64;
            let pct = |t: f64| 100.0 * margins.iter().filter(|&&m| m < t).count() as f64 / n;
            prop_assert!(close(summary.zmp_margin_mean_m, Some(mean(&margins))));
            let min = margins.iter().copied().fold(f64::INFINITY, f64::min);
            prop_assert_eq!(summary.zmp_margin_min_m, Some(min));
            prop_assert!(close(summary.pct_time_margin_near_boundary, Some(pct(0.04))));
            prop_assert!(close(summary.pct_time_margin_violation, Some(pct(0.0))));
            let p = summary.pct_time_margin_near_boundary.unwrap();
            prop_assert!((0.0..=100.0).contains(&p));
        }
    }
}
