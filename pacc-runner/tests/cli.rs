//! The `pacc-runner` command line: bad scenarios are refused before anything runs, a good one
//! writes a summary and a readable MCAP log, and a seed reproduces a run exactly.

use pacc_runner::episode::{run_episode, EpisodeOptions};
use pacc_runner::scenario::Scenario;
use pacc_runner::summary::RunSummary;
use std::path::Path;
use std::process::Command;

fn runner(args: &[&str], cwd: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pacc-runner"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("runs")
}

#[test]
fn bad_scenarios_exit_nonzero_with_one_clear_message_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "gait = \"gallop\"\npayload_kg = 1\n",
            "unknown gait \"gallop\"",
        ),
        (
            "gait = \"cdc\"\npayload_kg = -2\n",
            "`payload_kg`: value -2 is out of range",
        ),
        (
            "gait = \"cdc\"\npayload_kg = 1\nduration_s = 0\n",
            "`duration_s`",
        ),
        (
            "gait = \"cdc\"\npayload_kg = 1\ncolour = \"red\"\n",
            "unknown field `colour`",
        ),
        (
            "gait = \"cdc\"\npayload_kg = 1\n[arm]\npreset = \"dampd\"\n",
            "unknown variant `dampd`",
        ),
        (
            "gait = \"cdc\"\npayload_kg = 1\n[sim]\nscene = \"nope.xml\"\n",
            "nope.xml not found",
        ),
        ("gait = \"cdc\"\npayload_kg = \n", "line 2"),
    ];
    for (i, (text, expected)) in cases.iter().enumerate() {
        let file = dir.path().join(format!("bad{i}.toml"));
        std::fs::write(&file, text).unwrap();
        let out_dir = dir.path().join(format!("out{i}"));
        let out = runner(
            &[file.to_str().unwrap(), "--out", out_dir.to_str().unwrap()],
            dir.path(),
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "case {i}: {stderr}");
        assert!(
            stderr.contains(expected),
            "case {i}: {stderr:?} lacks {expected:?}"
        );
        assert!(
            stderr.contains(&format!("bad{i}.toml")),
            "case {i}: {stderr}"
        );
        assert_eq!(stderr.trim().lines().count(), 1, "case {i}: {stderr}");
        assert!(!out_dir.exists(), "case {i}: output written");
    }
    let out = runner(&["missing.toml"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.toml: cannot read"));
}

#[test]
fn a_short_run_writes_summary_and_log() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/cdc_2kg.toml");
    let out = runner(
        &[
            scenario.to_str().unwrap(),
            "--out",
            dir.path().to_str().unwrap(),
            "--duration",
            "3",
            "--seed",
            "5",
        ],
        dir.path(),
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("outcome        completed"), "{stdout}");
    let run = dir.path().join("cdc_2kg");
    let s = RunSummary::read(&run.join("summary.json")).unwrap();
    assert_eq!(s.scenario.seed, 5);
    assert_eq!(s.scenario.duration_s, 3.0);
    assert!((s.sim_time_s - 3.0).abs() < 1e-6, "{}", s.sim_time_s);
    assert!(s.metrics.samples_used > 0);

    // The log reads back with the mcap crate: channels, schemas, metadata, counts, a value.
    let bytes = std::fs::read(run.join("run.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("finished file has a summary");
    let topics: Vec<String> = summary.channels.values().map(|c| c.topic.clone()).collect();
    for t in [
        "/tf",
        "/robot",
        "/scene",
        "/joint_states",
        "/base",
        "/arm",
        "/ee_force",
        "/zmp",
        "/contacts",
        "/mpc",
    ] {
        assert!(topics.iter().any(|x| x == t), "{t} missing in {topics:?}");
    }
    let schema_of = |topic: &str| {
        let c = summary
            .channels
            .values()
            .find(|c| c.topic == topic)
            .unwrap();
        c.schema.as_ref().unwrap().name.clone()
    };
    assert_eq!(schema_of("/tf"), "foxglove.FrameTransforms");
    assert_eq!(schema_of("/scene"), "foxglove.SceneUpdate");
    assert_eq!(schema_of("/robot"), "foxglove.SceneUpdate");
    assert_eq!(schema_of("/joint_states"), "foxglove.JointStates");
    let stats = summary.stats.as_ref().unwrap();
    // 3 s at 500 Hz, scalar channels every 5th step: 300 messages each.
    let arm_id = summary
        .channels
        .values()
        .find(|c| c.topic == "/arm")
        .unwrap()
        .id;
    assert_eq!(stats.channel_message_counts[&arm_id], 300);
    let mut last_arm = None;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/arm" {
            last_arm = Some(serde_json::from_slice::<serde_json::Value>(&m.data).unwrap());
        }
    }
    let q2 = last_arm.unwrap()["arm_q_rad"][1].as_f64().unwrap();
    // 2 kg on k2 = 10 N m/rad sags the second joint by about 0.5 rad.
    assert!(q2 > 0.3 && q2 < 0.7, "q2 {q2}");
}

#[test]
fn the_same_seed_reproduces_the_metrics_and_another_seed_differs() {
    let run = |seed: u64| {
        let text = format!(
            "gait = \"trot\"\npayload_kg = 2\nduration_s = 3\ntransient_s = 1\nseed = {seed}\n"
        );
        let s = Scenario::from_toml_str(&text, "t").unwrap();
        run_episode(&s, EpisodeOptions::headless(&s)).unwrap()
    };
    let (a, b, c) = (run(7), run(7), run(8));
    assert_eq!(
        serde_json::to_value(&a.metrics).unwrap(),
        serde_json::to_value(&b.metrics).unwrap()
    );
    assert_eq!(a.mean_forward_velocity_mps, b.mean_forward_velocity_mps);
    assert_eq!(a.max_abs_roll_rad, b.max_abs_roll_rad);
    assert_ne!(a.metrics.rms_q_rad, c.metrics.rms_q_rad);
}

#[test]
fn a_fall_ends_the_run_cleanly_with_its_summary_and_a_complete_log() {
    // A controller ticking at 50 Hz cannot hold the trot: the robot falls within seconds.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("falls.toml");
    std::fs::write(
        &file,
        "gait = \"trot\"\npayload_kg = 5\nduration_s = 10\ntransient_s = 2\n\
         [controller]\ncontrol_every_n_steps = 10\n",
    )
    .unwrap();
    let out_dir = dir.path().join("out");
    let out = runner(
        &[file.to_str().unwrap(), "--out", out_dir.to_str().unwrap()],
        dir.path(),
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    let s = RunSummary::read(&out_dir.join("falls/summary.json")).unwrap();
    assert_eq!(s.outcome.as_str(), "fell");
    assert!(s.outcome_detail.contains("rad") || s.outcome_detail.contains("height"));
    assert!(
        s.sim_time_s > 0.0 && s.sim_time_s < 10.0,
        "{}",
        s.sim_time_s
    );
    assert!(stdout.contains("outcome        fell"), "{stdout}");
    let bytes = std::fs::read(out_dir.join("falls/run.mcap")).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("finished file");
    assert!(summary.stats.unwrap().message_count > 0);
}
