//! The lab's executed footfall orders against the study text's: `cdc_lab` is the left-right
//! mirror image of `cdc` (LF-RH-LH-RF against LF-RF-LH-RH). The robot and the arm are
//! left-right symmetric up to the trunk's CoM, which sits 4 mm left of the axis (the Aliengo's
//! inertial data), so a gait and its mirror must give the same arm oscillation and ZMP-margin
//! statistics within the seed-to-seed spread and that small asymmetry.
//!
//! Three seeds of 50 s each per gait (2 kg, underdamped arm: the configuration whose arm moves
//! most), metrics after 30 s: three decay times of the arm's slowest joint (about 10 s), so
//! that the two gaits' different first lift-offs (LF then RF in `cdc`, LF then RH in
//! `cdc_lab`) are forgotten. A statistic passes when the two gaits' means differ by at most
//! three standard errors of that difference (from the seeds' sample deviations) plus a floor
//! for the asymmetry: 5 % of the RMS values (the trunk's offset shifts the yaw joint's mean by
//! about 0.02 rad), 1 percentage point, 1 mm.

use pacc_sim::episode::{run_episode, EpisodeOptions};
use pacc_sim::scenario::Scenario;
use pacc_sim::summary::{Outcome, RunSummary};

const SEEDS: [u64; 3] = [11, 12, 13];

fn run(gait: &str, seed: u64) -> RunSummary {
    let text = format!(
        "name = \"{gait}_mirror_s{seed}\"\ngait = \"{gait}\"\npayload_kg = 2.0\n\
         duration_s = 50.0\ntransient_s = 30.0\nseed = {seed}\n[arm]\npreset = \"underdamped\"\n"
    );
    let s = Scenario::from_toml_str(&text, "mirror_orders.rs").unwrap();
    let summary = run_episode(&s, EpisodeOptions::headless(&s)).unwrap();
    assert_eq!(
        summary.outcome,
        Outcome::Completed,
        "{}: {}",
        summary.name,
        summary.outcome_detail
    );
    summary
}

fn mean_var(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var)
}

#[test]
fn a_crawl_and_its_mirror_give_the_same_statistics() {
    let text: Vec<RunSummary> = SEEDS.iter().map(|&s| run("cdc", s)).collect();
    let lab: Vec<RunSummary> = SEEDS.iter().map(|&s| run("cdc_lab", s)).collect();
    type Stat = fn(&RunSummary) -> Option<f64>;
    // (name, statistic, absolute floor, relative floor)
    let stats: [(&str, Stat, f64, f64); 5] = [
        (
            "rms q1 (rad)",
            |s| s.metrics.rms_q_rad.map(|q| q[0]),
            0.0,
            0.05,
        ),
        (
            "rms q3 (rad)",
            |s| s.metrics.rms_q_rad.map(|q| q[2]),
            0.0,
            0.05,
        ),
        (
            "% time margin < 0.04 m",
            |s| s.metrics.pct_time_margin_near_boundary,
            1.0,
            0.0,
        ),
        (
            "margin mean (m)",
            |s| s.metrics.zmp_margin_mean_m,
            1e-3,
            0.0,
        ),
        (
            "cart-table % time margin < 0.04 m",
            |s| s.metrics.cart_zmp_pct_time_margin_near_boundary,
            1.0,
            0.0,
        ),
    ];
    let mut report = String::new();
    let mut failures = Vec::new();
    for (name, stat, floor, relative) in stats {
        let a: Vec<f64> = text.iter().map(|s| stat(s).unwrap()).collect();
        let b: Vec<f64> = lab.iter().map(|s| stat(s).unwrap()).collect();
        let (ma, va) = mean_var(&a);
        let (mb, vb) = mean_var(&b);
        let se = (va / a.len() as f64 + vb / b.len() as f64).sqrt();
        let allowed = 3.0 * se + floor + relative * 0.5 * (ma + mb).abs();
        report += &format!(
            "{name:<36} cdc {ma:.4} cdc_lab {mb:.4} |diff| {:.4} allowed {allowed:.4}\n",
            (ma - mb).abs()
        );
        if (ma - mb).abs() > allowed {
            failures.push(name);
        }
    }
    println!("{report}");
    assert!(failures.is_empty(), "{failures:?}\n{report}");
}
