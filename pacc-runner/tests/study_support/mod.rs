//! Shared helpers of the study tests: tiny study files, the built binary, folder snapshots.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::time::SystemTime;
use std::time::{Duration, Instant};

/// A study of `gaits` x one payload x D/UD x `reps` runs of `duration_s`, without MCAP logs
/// unless `mcap`.
pub fn tiny_study(name: &str, gaits: &[&str], reps: u32, duration_s: f64, mcap: bool) -> String {
    let gaits: Vec<String> = gaits.iter().map(|g| format!("{g:?}")).collect();
    format!(
        "name = \"{name}\"\ngaits = [{}]\npayloads_kg = [2.0]\narms = [\"damped\", \
         \"underdamped\"]\nrepetitions = {reps}\nbase_seed = 5\nduration_s = {duration_s}\n\
         transient_s = {}\n[base.output]\nmcap = {mcap}\n",
        gaits.join(", "),
        duration_s / 2.0
    )
}

/// Writes `text` to `dir/file` and returns the path.
pub fn write(dir: &Path, file: &str, text: &str) -> PathBuf {
    let path = dir.join(file);
    std::fs::write(&path, text).unwrap();
    path
}

/// The `pacc-runner` binary.
pub fn runner() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_pacc-runner"));
    for var in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
    ] {
        c.env_remove(var);
    }
    c
}

/// Runs `pacc-runner args...` to completion.
pub fn run(args: &[&str]) -> Output {
    runner().args(args).output().unwrap()
}

/// Every file under `dir` with its size and modification time.
pub fn snapshot(dir: &Path) -> BTreeMap<PathBuf, (u64, SystemTime)> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let m = std::fs::metadata(&p).unwrap();
                out.insert(p, (m.len(), m.modified().unwrap()));
            }
        }
    }
    out
}

/// Run folders under `<out>/runs` that hold a summary.
pub fn finished_runs(out: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(out.join("runs"))
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .filter(|e| e.path().join("summary.json").exists())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

/// The `name` and `outcome` columns of `<out>/runs.csv`.
pub fn runs_csv(out: &Path) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let outcome = header.iter().position(|h| *h == "outcome").unwrap();
    lines
        .map(|l| {
            let cols: Vec<&str> = l.split(',').collect();
            (cols[0].to_string(), cols[outcome].to_string())
        })
        .collect()
}

use pacc_metrics::RunSummaryMetrics;
use pacc_sim::scenario::Scenario;
use pacc_sim::summary::{Outcome, RunSummary};

/// A summary of `scenario` with the given metrics (A13 from q1 and q3), as a run would write.
pub fn fake_summary(
    scenario: &Scenario,
    outcome: Outcome,
    rms_q_rad: [f64; 3],
    pct_below_0_04: Option<f64>,
    pct_below_0: Option<f64>,
) -> RunSummary {
    let metrics: RunSummaryMetrics = serde_json::from_value(serde_json::json!({
        "transient_s": scenario.transient_s,
        "first_used_time_s": scenario.transient_s,
        "last_used_time_s": scenario.duration_s,
        "samples_total": 100, "samples_used": 50, "samples_excluded_transient": 50,
        "samples_invalid": 0,
        "mean_q_rad": [0.0, 0.4, -0.2],
        "rms_q_rad": rms_q_rad,
        "a13_rad": rms_q_rad[0].hypot(rms_q_rad[2]),
        "hook_force_xy_rms_n": 2.0, "hook_force_xy_peak_n": 5.0, "hook_force_xy_mean_n": 1.5,
        "zmp_margin_mean_m": pct_below_0_04.map(|_| 0.05),
        "zmp_margin_min_m": pct_below_0_04.map(|_| -0.01),
        "pct_time_margin_near_boundary": pct_below_0_04,
        "pct_time_margin_violation": pct_below_0,
        "margin_near_boundary_threshold_m": 0.04, "margin_violation_threshold_m": 0.0,
        "samples_margin_used": 50, "samples_margin_not_polygon": 0,
        "samples_margin_undefined": 0
    }))
    .unwrap();
    RunSummary {
        name: scenario.name.clone(),
        outcome,
        outcome_detail: if outcome == Outcome::Completed {
            String::new()
        } else {
            "synthetic".into()
        },
        sim_time_s: scenario.duration_s,
        wall_time_s: 0.1,
        steps: 100,
        locomotion: pacc_sim::episode::LocomotionSummary {
            mean_forward_velocity_mps: Some(0.1),
            mean_lateral_velocity_mps: Some(0.0),
            max_abs_roll_rad: Some(0.01),
            max_abs_pitch_rad: Some(0.01),
            min_stance_feet: Some(3),
            max_time_below_three_feet_s: 0.0,
            trunk_height_range_m: Some((0.35, 0.37)),
            hook_force_estimate_error_rms_n: Some(0.5),
        },
        metrics,
        excitation: None,
        events: Vec::new(),
        mpc_solve_us_median: Some(500.0),
        mpc_solve_us_p99: Some(900.0),
        mpc_solves: 10,
        mpc_failures: 0,
        software: "test".into(),
        controller_profile: scenario.controller.profile.name().to_string(),
        controller_config: scenario
            .controller
            .resolved(scenario.gait, scenario.control_tick_s())
            .unwrap(),
        output_error: None,
        scenario: scenario.clone(),
    }
}

/// A scenario file `dir/<name>.toml` walking the cross-diagonal crawl with 2 kg.
pub fn scenario(dir: &Path, name: &str, duration_s: f64) -> PathBuf {
    write(
        dir,
        &format!("{name}.toml"),
        &format!("gait = \"cdc\"\npayload_kg = 2\nduration_s = {duration_s}\ntransient_s = 0.5\n"),
    )
}

/// `pacc-runner <file> --out <out> extra...` as a command.
pub fn single(file: &Path, out: &Path, extra: &[&str]) -> Command {
    let mut c = runner();
    c.arg(file).arg("--out").arg(out).args(extra);
    c
}

/// Waits until `path` exists (and `child` still runs), at most 120 s.
pub fn wait_for(path: &Path, child: &mut Child) {
    let t0 = Instant::now();
    while !path.exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "{} never appeared: the process ended first",
            path.display()
        );
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "{}",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The names in a folder, sorted.
pub fn names(dir: &Path) -> Vec<String> {
    let mut n: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    n.sort();
    n
}

/// A tmpfs of `size` mounted on a fresh folder, unmounted when dropped.
pub struct Tmpfs {
    dir: tempfile::TempDir,
}

impl Tmpfs {
    /// `None` (with the reason printed) where mounting is not possible: not root, or no
    /// permission to mount (a container without CAP_SYS_ADMIN).
    pub fn mount(size: &str) -> Option<Tmpfs> {
        // SAFETY: geteuid has no preconditions.
        if unsafe { libc::geteuid() } != 0 {
            eprintln!("skipped: the full-disk test mounts a tmpfs and needs root");
            return None;
        }
        let dir = tempfile::tempdir().unwrap();
        let r = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir.path())
            .output();
        match r {
            Ok(o) if o.status.success() => Some(Tmpfs { dir }),
            Ok(o) => {
                eprintln!("skipped: cannot mount a tmpfs: {}", text(&o.stderr).trim());
                None
            }
            Err(e) => {
                eprintln!("skipped: cannot run mount: {e}");
                None
            }
        }
    }

    pub fn path(&self) -> &Path {
        self.dir.path()
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(self.dir.path()).status();
    }
}

/// Sends `signal` to the child process.
pub fn send(child: &Child, signal: i32) {
    // SAFETY: kill(2) on the pid of our own child process.
    assert_eq!(unsafe { libc::kill(child.id() as i32, signal) }, 0);
}
