//! The `pacc-runner` command line: bad scenarios are refused before anything runs, a good one
//! writes a summary and a readable MCAP log, and a seed reproduces a run exactly.

use pacc_sim::episode::{run_episode, EpisodeOptions};
use pacc_sim::scenario::Scenario;
use pacc_sim::summary::RunSummary;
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
            "unknown gait name \"gallop\"",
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
        (
            "gait = \"cdc\"\npayload_kg = 1\n[controller]\nhorizon = 10\n",
            "unknown field `horizon`",
        ),
        (
            "gait = \"cdc\"\npayload_kg = 1\n[controller.swing]\napex_m = 0.1\n",
            "unknown field `apex_m`",
        ),
        (
            "gait = \"cdc\"\npayload_kg = 1\n[controller]\nprofile = \"paccc\"\n",
            "`controller.profile`: unknown profile \"paccc\", expected one of pacc, pacc_upstream, robust, arm_aware",
        ),
        (
            "gait = \"cdc\"\npayload_kg = 1\n[controller.support]\nmargin_m = 0.3\n",
            "`controller.support.margin_m`: value 0.3 is out of range, expected [0, 0.2]",
        ),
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
    // The shipped scenario runs the study's controller, recorded in full.
    assert_eq!(s.controller_profile, "pacc");
    assert_eq!(s.controller_config.mpc.horizon_steps, Some(20));
    assert_eq!(s.controller_config.mpc_rate_hz, Some(100.0));
    assert_eq!(
        s.controller_config.support.mode,
        Some(pacc_sim::controller_spec::SupportMode::Dynamic)
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["controller_profile"], "pacc");
    assert_eq!(
        json["controller_config"]["weights"]["attitude_per_rad2"][1],
        1200.0
    );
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
        "/hook_force",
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
    assert_eq!(
        a.locomotion.mean_forward_velocity_mps,
        b.locomotion.mean_forward_velocity_mps
    );
    assert_eq!(a.locomotion.max_abs_roll_rad, b.locomotion.max_abs_roll_rad);
    assert_ne!(a.metrics.rms_q_rad, c.metrics.rms_q_rad);
}

#[test]
fn a_fall_ends_the_run_cleanly_with_its_summary_and_a_complete_log() {
    // A controller ticking at 50 Hz with a 5 Hz MPC cannot hold the trot: the robot falls
    // within seconds.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("falls.toml");
    std::fs::write(
        &file,
        "gait = \"trot\"\npayload_kg = 5\nduration_s = 10\ntransient_s = 2\n\
         [controller]\nprofile = \"robust\"\ncontrol_every_n_steps = 10\nmpc_rate_hz = 5\n",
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

#[test]
fn an_arm_without_yaw_stiffness_runs_as_the_readme_allows() {
    let s = Scenario::from_toml_str(
        "gait = \"cdc\"\npayload_kg = 1\nduration_s = 2\ntransient_s = 1\n[arm]\n\
         preset = \"custom\"\nk_nm_per_rad = [0, 10, 10]\nd_nms_per_rad = [1, 1.5, 1]\n",
        "free_yaw.toml",
    )
    .unwrap();
    let summary = run_episode(&s, EpisodeOptions::headless(&s)).unwrap();
    assert_eq!(summary.outcome.as_str(), "completed");
    assert_eq!(summary.steps, 1000);
}

#[test]
fn a_seed_beyond_the_toml_range_is_refused_on_the_command_line_as_in_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("s.toml");
    std::fs::write(&file, "gait = \"cdc\"\npayload_kg = 1\n").unwrap();
    let out = runner(
        &[file.to_str().unwrap(), "--seed", "9223372036854775808"],
        dir.path(),
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(
            "--seed: value 9223372036854775808 is out of range, expected [0, 9223372036854775807]"
        ),
        "{stderr}"
    );
    std::fs::write(&file, "gait = \"cdc\"\npayload_kg = 1\nseed = -5\n").unwrap();
    let out = runner(&[file.to_str().unwrap()], dir.path());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("`seed`") && stderr.contains("[0, 9223372036854775807]"),
        "{stderr}"
    );
    assert!(!dir.path().join("out").exists());
}

#[test]
fn every_help_has_examples_and_names_the_environment_it_reads() {
    let dir = tempfile::tempdir().unwrap();
    for (args, needles) in [
        (vec!["--help"], vec!["Examples:", "--live", "Environment:"]),
        (
            vec!["sweep", "--help"],
            vec![
                "Examples:",
                "--dry-run",
                "SLURM_ARRAY_TASK_ID",
                "SLURM_ARRAY_TASK_COUNT",
                "SLURM_ARRAY_TASK_MIN",
            ],
        ),
        (vec!["merge", "--help"], vec!["Examples:", "Environment:"]),
        (
            vec!["report", "--help"],
            vec!["Examples:", "PACC_REPORT_FONT"],
        ),
        (
            vec!["render", "--help"],
            vec![
                "Examples:",
                "--beside",
                "--still",
                "PACC_FFMPEG",
                "PACC_REPORT_FONT",
            ],
        ),
    ] {
        let out = runner(&args, dir.path());
        assert!(out.status.success(), "{args:?}");
        let text = String::from_utf8_lossy(&out.stdout);
        for needle in needles {
            assert!(text.contains(needle), "{args:?}: no {needle:?} in\n{text}");
        }
    }
}

#[test]
fn sweep_dry_run_lists_runs_seeds_and_states_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let study_path = dir.path().join("tiny.toml");
    std::fs::write(
        &study_path,
        "name = \"tiny\"\ngaits = [\"cc\"]\npayloads_kg = [0.0]\nrepetitions = 1\n\
         duration_s = 0.4\ntransient_s = 0.2\n[base.output]\nmcap = false\n",
    )
    .unwrap();
    let study = pacc_runner::study::Study::from_file(&study_path).unwrap();
    let out = dir.path().join("out");
    let study_arg = study_path.to_str().unwrap();
    let out_arg = out.to_str().unwrap();
    let dry = |dir: &Path| {
        let o = runner(&["sweep", study_arg, "--out", out_arg, "--dry-run"], dir);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let text = dry(dir.path());
    assert!(!out.exists(), "a dry run creates nothing");
    assert_eq!(study.runs().len(), 2);
    for run in study.runs() {
        let line = text
            .lines()
            .find(|l| l.contains(&run.scenario.name))
            .unwrap_or_else(|| panic!("{} not listed in\n{text}", run.scenario.name));
        assert!(line.contains(&run.scenario.seed.to_string()), "{line}");
        assert!(line.ends_with("to run"), "{line}");
    }
    assert!(text.contains("0 finished (skipped), 2 to run"), "{text}");

    // Run the first half, then the dry run shows it finished.
    let o = runner(
        &["sweep", study_arg, "--out", out_arg, "--shard", "1/2"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = dry(dir.path());
    let first = &study.runs()[0].scenario.name;
    let line = text.lines().find(|l| l.contains(first.as_str())).unwrap();
    assert!(line.ends_with("finished (completed)"), "{line}");
    assert!(text.contains("1 finished (skipped), 1 to run"), "{text}");
    // Only the shard's runs are listed with --shard.
    let o = runner(
        &[
            "sweep",
            study_arg,
            "--out",
            out_arg,
            "--dry-run",
            "--shard",
            "2/2",
        ],
        dir.path(),
    );
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(!text.contains(first.as_str()), "{text}");
    assert!(text.contains("1 of 2 runs in this shard"), "{text}");
}
