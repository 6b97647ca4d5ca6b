//! Sweeps: resumed after a kill without redoing finished runs, sharded and merged, a failing
//! run recorded without stopping the others, and foreign output folders refused untouched.

mod study_support;

use pacc_runner::study::{
    sweep_with, RunResult, RunState, Shard, Study, StudyFolder, SweepOptions,
};
use pacc_sim::summary::Outcome;
use std::path::Path;
use std::time::{Duration, Instant};
use study_support::*;

#[test]
fn a_killed_sweep_resumes_without_redoing_finished_runs() {
    let dir = tempfile::tempdir().unwrap();
    let study = write(
        dir.path(),
        "s.toml",
        &tiny_study("resume", &["cdc", "trot"], 2, 2.0, true),
    );
    let out = dir.path().join("out");
    let args = [
        "sweep",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "1",
    ];
    let mut child = runner()
        .args(args)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while finished_runs(&out).is_empty() {
        assert!(t0.elapsed() < Duration::from_secs(120), "no run finished");
        assert!(
            child.try_wait().unwrap().is_none(),
            "the sweep ended before the kill"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = finished_runs(&out);
    assert!(
        !before.is_empty() && before.len() < 8,
        "killed midway: {before:?}"
    );
    let stamps: Vec<_> = before
        .iter()
        .map(|n| {
            std::fs::metadata(out.join("runs").join(n).join("summary.json"))
                .unwrap()
                .modified()
                .unwrap()
        })
        .collect();

    let again = run(&args);
    let stdout = String::from_utf8_lossy(&again.stdout);
    assert_eq!(again.status.code(), Some(0), "{stdout}");
    assert!(
        stdout.contains(&format!(
            "{} already finished (skipped), {} to run",
            before.len(),
            8 - before.len()
        )),
        "{stdout}"
    );
    for (n, t) in before.iter().zip(&stamps) {
        let now = std::fs::metadata(out.join("runs").join(n).join("summary.json"))
            .unwrap()
            .modified()
            .unwrap();
        assert_eq!(now, *t, "{n} was redone");
    }
    let rows = runs_csv(&out);
    assert_eq!(rows.len(), 8);
    let mut names: Vec<&str> = rows.iter().map(|r| r.0.as_str()).collect();
    names.sort();
    names.dedup();
    assert_eq!(names.len(), 8, "every run exactly once");
    assert!(rows.iter().all(|r| r.1 == "completed"), "{rows:?}");
    assert_eq!(finished_runs(&out).len(), 8);
    // A third sweep has nothing to do.
    let third = run(&args);
    assert!(
        String::from_utf8_lossy(&third.stdout).contains("8 already finished (skipped), 0 to run")
    );
    // The table has one row a condition with both repetitions.
    let table = std::fs::read_to_string(out.join("table.csv")).unwrap();
    assert_eq!(table.lines().count(), 1 + 4);
    assert!(
        table
            .lines()
            .nth(1)
            .unwrap()
            .starts_with("cdc,2,D,10,10,10,1,1.5,1,0.4,,,,,,,pacc,2,0,"),
        "{table}"
    );
}

#[test]
fn shards_cover_the_matrix_once_and_merge() {
    let dir = tempfile::tempdir().unwrap();
    let text = tiny_study("shards", &["cc"], 2, 1.0, false);
    let study = write(dir.path(), "s.toml", &text);
    let s = study.to_str().unwrap();
    let (a, b, merged) = (
        dir.path().join("a"),
        dir.path().join("b"),
        dir.path().join("m"),
    );
    let out_a = run(&[
        "sweep",
        s,
        "--out",
        a.to_str().unwrap(),
        "--shard",
        "1/2",
        "--jobs",
        "2",
    ]);
    assert_eq!(
        out_a.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out_a.stderr)
    );
    // The second shard from a Slurm job array's variables (1-based array).
    let out_b = runner()
        .args(["sweep", s, "--out", b.to_str().unwrap()])
        .env("SLURM_ARRAY_TASK_ID", "2")
        .env("SLURM_ARRAY_TASK_COUNT", "2")
        .env("SLURM_ARRAY_TASK_MIN", "1")
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out_b.stdout).contains("in shard 2/2"));
    let (ra, rb) = (finished_runs(&a), finished_runs(&b));
    assert_eq!(ra, ["cc_2kg_D_r0", "cc_2kg_UD_r0"]);
    assert_eq!(rb, ["cc_2kg_D_r1", "cc_2kg_UD_r1"]);
    // Each shard's runs.csv lists the whole matrix, the other shard's runs as missing.
    assert_eq!(runs_csv(&a).iter().filter(|r| r.1 == "missing").count(), 2);

    let m = run(&[
        "merge",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&m.stdout);
    assert_eq!(m.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("4 runs copied"), "{stdout}");
    assert_eq!(finished_runs(&merged).len(), 4);
    assert!(runs_csv(&merged).iter().all(|r| r.1 == "completed"));
    let folder = StudyFolder::open(&merged).unwrap();
    assert!(folder
        .states()
        .iter()
        .all(|(_, s)| matches!(s, RunState::Finished(_))));
    // Merging again copies nothing.
    let m2 = run(&[
        "merge",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&m2.stdout).contains("0 runs copied, 4 already there"));

    // Another study (other seed) is refused into the same folder and in a merge, untouched.
    let other = write(
        dir.path(),
        "o.toml",
        &text.replace("base_seed = 5", "base_seed = 6"),
    );
    let before = snapshot(&merged);
    let r = run(&[
        "sweep",
        other.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("different study") && stderr.contains("nothing was changed"),
        "{stderr}"
    );
    assert_eq!(snapshot(&merged), before);
    let c = dir.path().join("c");
    run(&[
        "sweep",
        other.to_str().unwrap(),
        "--out",
        c.to_str().unwrap(),
        "--shard",
        "1/4",
    ]);
    let r = run(&[
        "merge",
        a.to_str().unwrap(),
        c.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("only shards of one study"));
    assert_eq!(snapshot(&merged), before);
    // A folder that is not a study folder is refused too.
    let junk = dir.path().join("junk");
    std::fs::create_dir(&junk).unwrap();
    write(&junk, "notes.txt", "mine");
    let r = run(&["sweep", s, "--out", junk.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(2));
    assert_eq!(std::fs::read_dir(&junk).unwrap().count(), 1);
}

#[test]
fn bad_study_files_and_arguments_are_refused_with_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let good = tiny_study("bad", &["cc"], 1, 1.0, false);
    let cases = [
        (
            good.replace("\"cc\"", "\"gallop\""),
            "unknown gait name \"gallop\"",
        ),
        (
            good.replace("[2.0]", "[12.0]"),
            "`payloads_kg[0]`: value 12 is out of range, expected [0, 10]",
        ),
        (format!("{good}colour = 1\n"), "unknown field `colour`"),
        (
            format!("{good}[base.command]\nforward_mps = 2.0\n"),
            "`base.command.forward_mps`",
        ),
        (
            format!("{good}[base.sim]\nscene = \"nope.xml\"\n"),
            "nope.xml not found",
        ),
    ];
    for (i, (text, expected)) in cases.iter().enumerate() {
        let file = write(dir.path(), &format!("bad{i}.toml"), text);
        let out = dir.path().join(format!("out{i}"));
        let r = run(&[
            "sweep",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "case {i}: {stderr}");
        assert!(
            stderr.contains(expected) && stderr.contains(&format!("bad{i}.toml")),
            "case {i}: {stderr}"
        );
        assert!(!out.exists(), "case {i}: output written");
    }
    let file = write(dir.path(), "good.toml", &good);
    for shard in ["0/2", "3/2", "x"] {
        let r = run(&["sweep", file.to_str().unwrap(), "--shard", shard]);
        assert_eq!(r.status.code(), Some(2), "--shard {shard}");
        assert!(String::from_utf8_lossy(&r.stderr).contains("1-based") || shard == "x");
    }
}

#[test]
fn a_panicking_run_is_recorded_and_the_sweep_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let study =
        Study::from_toml_str(&tiny_study("panic", &["cc"], 2, 1.0, false), "p.toml").unwrap();
    let out = dir.path().join("out");
    let episode = |s: &pacc_sim::scenario::Scenario, run_dir: &Path| {
        if s.name == "cc_2kg_UD_r0" {
            panic!("synthetic failure");
        }
        let summary = fake_summary(
            s,
            Outcome::Completed,
            [0.1, 0.02, 0.05],
            Some(10.0),
            Some(0.0),
        );
        std::fs::create_dir_all(run_dir).unwrap();
        summary.write(&run_dir.join("summary.json")).unwrap();
        Ok(summary)
    };
    let mut events = Vec::new();
    let options = SweepOptions {
        jobs: 2,
        shard: Shard::ALL,
    };
    let report = sweep_with(&study, &out, options, &episode, &mut |_| {}, &mut |e| {
        events.push((e.name.clone(), e.result.clone()))
    })
    .unwrap();
    assert_eq!(report.completed, 3);
    assert_eq!(report.failed.len(), 1);
    assert!(report.failed[0].1.contains("synthetic failure"));
    assert_eq!(events.len(), 4);
    assert!(events
        .iter()
        .any(|(n, r)| n == "cc_2kg_UD_r0" && matches!(r, RunResult::Failed(_))));
    let rows = runs_csv(&out);
    assert_eq!(rows.iter().filter(|r| r.1 == "failed").count(), 1);
    assert_eq!(rows.iter().filter(|r| r.1 == "completed").count(), 3);
    // Failed runs are redone by the next sweep; finished ones are not.
    let mut redone = Vec::new();
    sweep_with(&study, &out, options, &episode, &mut |_| {}, &mut |e| {
        redone.push(e.name.clone())
    })
    .unwrap();
    assert_eq!(redone, ["cc_2kg_UD_r0"]);
}

/// Sweeps `study` into `out` with a fake episode writing a completed summary whose arm RMS is
/// `rms_q1`; returns the names of the runs executed.
fn fake_sweep(study: &Study, out: &Path, rms_q1: f64) -> Vec<String> {
    fake_sweep_shard(study, out, rms_q1, Shard::ALL)
}

/// As [`fake_sweep`], for one shard.
fn fake_sweep_shard(study: &Study, out: &Path, rms_q1: f64, shard: Shard) -> Vec<String> {
    let episode = move |s: &pacc_sim::scenario::Scenario, run_dir: &Path| {
        let summary = fake_summary(
            s,
            Outcome::Completed,
            [rms_q1, 0.02, 0.05],
            Some(10.0),
            Some(0.0),
        );
        std::fs::create_dir_all(run_dir).unwrap();
        summary.write(&run_dir.join("summary.json")).unwrap();
        Ok(summary)
    };
    let options = SweepOptions { jobs: 1, shard };
    let mut names = Vec::new();
    sweep_with(study, out, options, &episode, &mut |_| {}, &mut |e| {
        names.push(e.name.clone())
    })
    .unwrap();
    names
}

#[test]
fn a_damaged_summary_is_named_and_redone_and_a_lost_fingerprint_is_rebuilt() {
    let dir = tempfile::tempdir().unwrap();
    let text = tiny_study("damaged", &["cc"], 2, 1.0, false);
    let study = Study::from_toml_str(&text, "d.toml").unwrap();
    let out = dir.path().join("out");
    assert_eq!(fake_sweep(&study, &out, 0.1).len(), 4);
    let damaged = out.join("runs/cc_2kg_D_r0/summary.json");
    std::fs::write(&damaged, "{\"name\": \"cc_2kg_D_r0\", \"outc").unwrap();
    let folder = StudyFolder::open(&out).unwrap();
    let state = folder.state(&study.runs()[0]);
    assert!(
        matches!(&state, RunState::Unreadable(why) if why.contains("summary.json")),
        "{state:?}"
    );
    if pacc_runner::study::report::font_path().is_ok() {
        let r = run(&["report", out.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{stderr}");
        assert!(stderr.contains("1 summaries damaged"), "{stderr}");
        let md = std::fs::read_to_string(out.join("report/report.md")).unwrap();
        assert!(
            md.contains("cc_2kg_D_r0") && md.contains("unreadable"),
            "{md}"
        );
    }
    // The next sweep redoes the damaged run only; without its fingerprint file the folder
    // still resumes (its study file says what it holds) and gets the file back.
    std::fs::remove_file(out.join("fingerprint")).unwrap();
    assert_eq!(fake_sweep(&study, &out, 0.1), ["cc_2kg_D_r0"]);
    assert_eq!(
        std::fs::read_to_string(out.join("fingerprint"))
            .unwrap()
            .trim(),
        study.fingerprint()
    );
    assert!(runs_csv(&out).iter().all(|r| r.1 == "completed"));
}

#[test]
fn merge_refuses_two_sources_with_other_results_for_one_run() {
    let dir = tempfile::tempdir().unwrap();
    let text = tiny_study("disagree", &["cc"], 1, 1.0, false);
    let study = Study::from_toml_str(&text, "d.toml").unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    fake_sweep(&study, &a, 0.1);
    fake_sweep(&study, &b, 0.3);
    let merged = dir.path().join("m");
    let r = run(&[
        "merge",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("holds run cc_2kg_D_r0 with other results than")
            && stderr.contains("nothing was changed"),
        "{stderr}"
    );
    assert!(!merged.exists());
    // Identical copies merge (timings aside).
    let c = dir.path().join("c");
    fake_sweep(&study, &c, 0.1);
    let r = run(&[
        "merge",
        a.to_str().unwrap(),
        c.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(
        r.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert_eq!(finished_runs(&merged).len(), 2);
}

/// A grid study: D and a 2 x 2 stiffness x damping grid over joints 1 and 3.
const GRID_STUDY: &str = "name = \"grid\"\ngaits = [\"cc\"]\npayloads_kg = [2.0]\n\
    arms = [\"damped\"]\nrepetitions = 1\nbase_seed = 5\nduration_s = 1.0\ntransient_s = 0.5\n\
    [base.output]\nmcap = false\n[impedance]\nk_nm_per_rad = [1, 10]\nd_nms_per_rad = [0.1, 1]\n";

/// The column `name` of `row` in a CSV `text` with a header line.
fn csv_cell<'a>(text: &'a str, row: usize, name: &str) -> &'a str {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("no {name}"));
    lines.nth(row).unwrap().split(',').nth(col).unwrap()
}

#[test]
fn an_impedance_grid_is_listed_sharded_merged_and_tabulated() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "grid.toml", GRID_STUDY);
    let study = Study::from_file(&file).unwrap();
    assert_eq!(study.runs().len(), 5);
    let (a, b, merged) = (
        dir.path().join("a"),
        dir.path().join("b"),
        dir.path().join("m"),
    );
    // The dry run lists the grid's runs with their seeds.
    let r = run(&[
        "sweep",
        file.to_str().unwrap(),
        "--out",
        a.to_str().unwrap(),
        "--dry-run",
    ]);
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert_eq!(r.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("5 of 5 runs"), "{stdout}");
    for (run, name) in study.runs().iter().zip([
        "cc_2kg_D_r0",
        "cc_2kg_k1_d0.1_r0",
        "cc_2kg_k1_d1_r0",
        "cc_2kg_k10_d0.1_r0",
        "cc_2kg_k10_d1_r0",
    ]) {
        assert_eq!(run.scenario.name, name);
        let seed = run.scenario.seed.to_string();
        assert!(
            stdout.lines().any(|l| {
                let cols: Vec<&str> = l.split_whitespace().collect();
                cols.get(1..4) == Some(&[name, seed.as_str(), "to"][..])
            }),
            "{stdout}"
        );
    }
    assert!(!a.exists());
    // Two shards, merged, hold every run once; the merged folder resumes with nothing to do.
    let shard = |text: &str| Shard::parse(text).unwrap();
    assert_eq!(fake_sweep_shard(&study, &a, 0.1, shard("1/2")).len(), 3);
    assert_eq!(fake_sweep_shard(&study, &b, 0.1, shard("2/2")).len(), 2);
    let m = run(&[
        "merge",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(
        m.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&m.stderr)
    );
    assert_eq!(finished_runs(&merged).len(), 5);
    assert!(fake_sweep(&study, &merged, 0.1).is_empty());
    // Every run folder is self-contained: its summary's scenario has the custom arm.
    let summary =
        pacc_sim::summary::RunSummary::read(&merged.join("runs/cc_2kg_k10_d0.1_r0/summary.json"))
            .unwrap();
    assert_eq!(
        summary.scenario.arm.preset,
        pacc_sim::scenario::ArmPreset::Custom
    );
    assert_eq!(summary.scenario.arm.k_nm_per_rad, Some([10.0, 10.0, 10.0]));
    assert_eq!(summary.scenario.arm.d_nms_per_rad, Some([0.1, 1.5, 0.1]));
    // Tables: the arm's label, springs, dampers, stride frequency and grid coordinates.
    let runs = std::fs::read_to_string(merged.join("runs.csv")).unwrap();
    let header = runs.lines().next().unwrap();
    assert!(
        header.starts_with(
            "name,gait,payload_kg,arm,k1_nm_per_rad,k2_nm_per_rad,k3_nm_per_rad,d1_nms_per_rad,\
             d2_nms_per_rad,d3_nms_per_rad,stride_frequency_hz,grid_k_nm_per_rad,\
             grid_d_nms_per_rad,grid_frequency_hz,grid_frequency_ratio,grid_damping_ratio,\
             grid_clamped_joints,controller,repetition,seed,outcome,"
        ),
        "{header}"
    );
    for (row, arm, k1, d3, grid_k, grid_d) in [
        (0, "D", "10", "1", "", ""),
        (3, "k10_d0.1", "10", "0.1", "10", "0.1"),
        (2, "k1_d1", "1", "1", "1", "1"),
    ] {
        assert_eq!(csv_cell(&runs, row, "arm"), arm);
        assert_eq!(csv_cell(&runs, row, "k1_nm_per_rad"), k1);
        assert_eq!(csv_cell(&runs, row, "k2_nm_per_rad"), "10");
        assert_eq!(csv_cell(&runs, row, "d3_nms_per_rad"), d3);
        assert_eq!(csv_cell(&runs, row, "d2_nms_per_rad"), "1.5");
        assert_eq!(csv_cell(&runs, row, "stride_frequency_hz"), "0.4"); // pacc's crawl timing
        assert_eq!(csv_cell(&runs, row, "grid_k_nm_per_rad"), grid_k);
        assert_eq!(csv_cell(&runs, row, "grid_d_nms_per_rad"), grid_d);
        assert_eq!(csv_cell(&runs, row, "grid_damping_ratio"), "");
        assert_eq!(csv_cell(&runs, row, "outcome"), "completed");
    }
    let table = std::fs::read_to_string(merged.join("table.csv")).unwrap();
    assert_eq!(table.lines().count(), 1 + 5);
    assert_eq!(csv_cell(&table, 4, "arm"), "k10_d1");
    assert_eq!(csv_cell(&table, 4, "grid_d_nms_per_rad"), "1");
    assert_eq!(csv_cell(&table, 4, "n_completed"), "1");
    assert_eq!(csv_cell(&table, 4, "rms_q1_rad_mean"), "0.1");
}
