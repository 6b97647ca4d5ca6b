//! Studies with disturbances: push-recovery envelopes (the bisection finds a known survival
//! threshold per direction, resumes from the probes already in the folder, and the report reads
//! its table) and `events.csv` for studies whose runs share an event.

mod study_support;

use pacc_runner::study::envelope::{sweep_envelope, ENVELOPE_FILE};
use pacc_runner::study::{report, Study};
use pacc_sim::events::EventSpec;
use pacc_sim::summary::{Outcome, RunSummary};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use study_support::fake_summary;

const STUDY: &str = r#"
name = "envelope-test"
gaits = ["cdc"]
payloads_kg = [2.0]
arms = ["damped", "underdamped"]
repetitions = 1
duration_s = 8.0
transient_s = 2.0

[push_envelope]
directions = 4
start_s = 4.0
duration_s = 0.1
max_force_n = 400.0
resolution_n = 10.0
after_s = 2.0
"#;

/// The synthetic robot survives a push below 130 N ahead and behind, below 70 N to the sides;
/// the underdamped arm's condition half of that.
fn threshold_n(name: &str, force_w_n: [f64; 3]) -> f64 {
    let sideways = force_w_n[1].abs() > force_w_n[0].abs();
    let base = if sideways { 70.0 } else { 130.0 };
    if name.contains("_UD_") {
        base / 2.0
    } else {
        base
    }
}

#[test]
fn bisection_brackets_the_threshold_resumes_and_reports() {
    let study = Study::from_toml_str(STUDY, "envelope.toml").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("envelope");
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    let calls = &CALLS;
    let episode = |s: &pacc_sim::scenario::Scenario, run_dir: &Path| {
        CALLS.fetch_add(1, Ordering::Relaxed);
        let [EventSpec::Push { force_w_n, .. }] = s.events[..] else {
            panic!("a probe has one push: {:?}", s.events);
        };
        let f = force_w_n[0].hypot(force_w_n[1]);
        let outcome = if f < threshold_n(&s.name, force_w_n) {
            Outcome::Completed
        } else {
            Outcome::Fell
        };
        let summary: RunSummary = fake_summary(s, outcome, [0.1, 0.02, 0.05], None, None);
        std::fs::create_dir_all(run_dir).unwrap();
        summary.write(&run_dir.join("summary.json")).unwrap();
        Ok(summary)
    };
    let report1 = sweep_envelope(&study, &out, 2, &episode, &mut |_, _, _| {}).unwrap();
    assert_eq!(report1.points.len(), 8);
    for p in &report1.points {
        let side = (p.direction_deg - 90.0).abs() < 1e-9 || (p.direction_deg - 270.0).abs() < 1e-9;
        let mut want = if side { 70.0 } else { 130.0 };
        if p.run.scenario.name.contains("_UD_") {
            want /= 2.0;
        }
        let failed = p.failed_n.unwrap();
        assert!(p.survived_n < want && failed >= want, "{p:?}");
        assert!(failed - p.survived_n <= 10.0 + 1e-9, "{p:?}");
        assert_eq!(p.failed_outcome, Some(Outcome::Fell));
        assert!(p.probes <= 7 && p.problems.is_empty(), "{p:?}");
    }
    let first = calls.load(Ordering::Relaxed);
    assert_eq!(
        first,
        report1
            .points
            .iter()
            .map(|p| p.probes as usize)
            .sum::<usize>()
    );
    // Again: every probe is read from the folder, none is run.
    let report2 = sweep_envelope(&study, &out, 2, &episode, &mut |_, _, _| {}).unwrap();
    assert_eq!(calls.load(Ordering::Relaxed), first);
    assert_eq!(
        report2
            .points
            .iter()
            .map(|p| p.survived_n)
            .collect::<Vec<_>>(),
        report1
            .points
            .iter()
            .map(|p| p.survived_n)
            .collect::<Vec<_>>()
    );
    let table = std::fs::read_to_string(out.join(ENVELOPE_FILE)).unwrap();
    assert_eq!(table.lines().count(), 9, "{table}");
    assert!(table.contains("cdc,2,UD,pacc,90,"), "{table}");
    let r = report(&out).unwrap();
    assert_eq!(r.completed, 8);
    assert!(r.dir.join("push_envelope.svg").exists());
    let md = std::fs::read_to_string(r.dir.join("report.md")).unwrap();
    assert!(md.contains("| cdc | 2 | D | pacc | 90 |"), "{md}");
}

#[test]
fn envelope_tables_are_validated_by_name() {
    let err = |from: &str, to: &str| {
        Study::from_toml_str(&STUDY.replace(from, to), "envelope.toml")
            .unwrap_err()
            .to_string()
    };
    assert!(err("start_s = 4.0", "start_s = 1.0").contains("push_envelope.start_s"));
    assert!(err("after_s = 2.0", "after_s = 5.0").contains("push_envelope.after_s"));
    assert!(err("repetitions = 1", "repetitions = 2").contains("repetitions"));
    assert!(err("directions = 4", "directions = 100").contains("push_envelope.directions"));
}

/// A study whose runs share a push (`[[base.events]]`) gets `events.csv`: one row per event of
/// each finished run, with the summary's event metrics.
#[test]
fn a_study_with_events_writes_one_row_per_event() {
    let text = r#"
name = "events-test"
gaits = ["cdc", "trot"]
payloads_kg = [2.0]
arms = ["damped"]
repetitions = 2
duration_s = 8.0
transient_s = 2.0

[[base.events]]
kind = "push"
start_s = 4.0
duration_s = 0.1
force_w_n = [0.0, 50.0, 0.0]
"#;
    let study = Study::from_toml_str(text, "events.toml").unwrap();
    assert!(study.runs().iter().all(|r| r.scenario.events.len() == 1));
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("events");
    let episode = |s: &pacc_sim::scenario::Scenario, run_dir: &Path| {
        let mut summary = fake_summary(s, Outcome::Completed, [0.1, 0.02, 0.05], None, None);
        let mut metrics = pacc_metrics::events::EventMetrics {
            recovery_time_s: Some(1.25),
            recovered: true,
            arm_peak_excursion_rad: Some([0.2, 0.01, 0.1]),
            ..Default::default()
        };
        metrics.zmp.min_m = Some(0.012);
        summary.events = vec![pacc_sim::summary::EventSummary {
            kind: "push".into(),
            start_s: 4.0,
            duration_s: 0.1,
            metrics,
        }];
        std::fs::create_dir_all(run_dir).unwrap();
        summary.write(&run_dir.join("summary.json")).unwrap();
        Ok(summary)
    };
    let options = pacc_runner::study::SweepOptions {
        jobs: 1,
        shard: pacc_runner::study::Shard::ALL,
    };
    pacc_runner::study::sweep_with(&study, &out, options, &episode, &mut |_| {}, &mut |_| {})
        .unwrap();
    let table = std::fs::read_to_string(out.join("events.csv")).unwrap();
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 1 + 4, "{table}");
    assert!(lines[0].starts_with("name,gait,payload_kg,arm,controller,repetition,event,kind"));
    assert!(
        lines[1].starts_with("cdc_2kg_D_r0,cdc,2,D,pacc,0,0,push,4,0.1,0.012,"),
        "{}",
        lines[1]
    );
    assert!(
        lines[1].contains(",1.25,true,0.2,0.01,0.1,false,0,completed"),
        "{}",
        lines[1]
    );
    // The report's section: per condition, the means over the repetitions.
    let r = report(&out);
    let md = std::fs::read_to_string(out.join("report/report.md"))
        .unwrap_or_else(|e| panic!("{e}: {r:?}"));
    assert!(md.contains("## Disturbance events"), "{md}");
    assert!(
        md.contains("| cdc | 2 | D | pacc | push 4 s | 0.012 m | - | 2/2 | 1.250 s | 0.200 rad | 0.100 rad |"),
        "{md}"
    );
}
