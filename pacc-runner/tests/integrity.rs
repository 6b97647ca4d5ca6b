//! Output integrity, each fault provoked for real on the built binary: two writers on one
//! folder, names that would escape `--out`, SIGTERM and SIGINT mid-run, a full file system, a
//! closed stdout, stale files of an earlier run and symbolic links where the files go.

mod study_support;

use pacc_sim::summary::{Outcome, RunSummary};
use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};
use study_support::*;

/// Waits until the log `partial` being written by `child` holds `bytes` (the run is then
/// well under way).
fn wait_for_log(partial: &Path, bytes: u64, child: &mut Child) {
    wait_for(partial, child);
    while std::fs::metadata(partial).map_or(0, |m| m.len()) < bytes {
        assert!(
            child.try_wait().unwrap().is_none(),
            "ended before the signal"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The message count of a finished MCAP file, read with the mcap crate (summary section,
/// footer and every message).
fn mcap_messages(path: &Path) -> u64 {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .unwrap_or_else(|| panic!("{}: no summary section", path.display()));
    let streamed = mcap::MessageStream::new(&bytes)
        .unwrap()
        .collect::<Result<Vec<_>, _>>()
        .unwrap()
        .len() as u64;
    let counted = summary.stats.unwrap().message_count;
    assert_eq!(streamed, counted, "{}", path.display());
    counted
}

#[test]
fn a_second_writer_on_a_run_folder_is_refused_and_the_first_log_stays_readable() {
    let dir = tempfile::tempdir().unwrap();
    // Long enough (about 1 s) for the second writer to start while the first writes.
    let file = scenario(dir.path(), "twice", 30.0);
    let out = dir.path().join("out");
    let mut first = single(&file, &out, &[])
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    wait_for(&out.join("twice/.run.mcap.partial"), &mut first);
    let second = single(&file, &out, &[]).output().unwrap();
    let stderr = text(&second.stderr);
    assert_eq!(second.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!("is being written by process {}", first.id()))
            && stderr.contains("nothing was changed"),
        "{stderr}"
    );
    assert!(first.wait().unwrap().success());
    let s = RunSummary::read(&out.join("twice/summary.json")).unwrap();
    assert_eq!(s.outcome, Outcome::Completed);
    assert!(mcap_messages(&out.join("twice/run.mcap")) > 1000);
    assert_eq!(
        names(&out.join("twice")),
        [".lock", "run.mcap", "summary.json"]
    );
}

#[test]
fn a_second_sweep_on_a_study_folder_is_refused_and_disjoint_shards_may_share_it() {
    let dir = tempfile::tempdir().unwrap();
    let study = write(
        dir.path(),
        "s.toml",
        &tiny_study("busy", &["cc"], 1, 20.0, true),
    );
    let out = dir.path().join("out");
    let sweep = |extra: &[&str]| {
        let mut c = runner();
        c.args([
            "sweep",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--jobs", "1"])
        .args(extra);
        c
    };
    let mut first = sweep(&[]).stdout(Stdio::null()).spawn().unwrap();
    wait_for(&out.join("runs/cc_2kg_D_r0/.run.mcap.partial"), &mut first);
    let t0 = Instant::now();
    let second = sweep(&[]).output().unwrap();
    let stderr = text(&second.stderr);
    assert_eq!(second.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!("is being written by process {}", first.id())),
        "{stderr}"
    );
    assert!(t0.elapsed() < Duration::from_secs(5), "refused at once");
    assert!(first.wait().unwrap().success());
    assert_eq!(finished_runs(&out), ["cc_2kg_D_r0", "cc_2kg_UD_r0"]);
    for run in finished_runs(&out) {
        assert!(mcap_messages(&out.join("runs").join(run).join("run.mcap")) > 0);
    }

    // Two shards of one study write into one folder at the same time.
    let shared = dir.path().join("shared");
    let shard = |i: &str| {
        let mut c = runner();
        c.args([
            "sweep",
            study.to_str().unwrap(),
            "--out",
            shared.to_str().unwrap(),
        ])
        .args(["--jobs", "1", "--shard", i])
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
        c.spawn().unwrap()
    };
    let (a, b) = (shard("1/2"), shard("2/2"));
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    assert!(a.status.success(), "{}", text(&a.stderr));
    assert!(b.status.success(), "{}", text(&b.stderr));
    assert_eq!(finished_runs(&shared).len(), 2);
}

#[test]
fn names_that_would_leave_the_output_folder_are_refused_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let work = dir.path().join("work");
    std::fs::create_dir(&work).unwrap();
    let long = "n".repeat(600_000);
    let names = [
        "../../x", "/tmp/abs", "..", ".", "a/b", "a\u{1}b", ".hidden", &long,
    ];
    for (i, name) in names.iter().enumerate() {
        let file = write(
            dir.path(),
            &format!("n{i}.toml"),
            &format!("gait = \"cdc\"\npayload_kg = 1\nduration_s = 1\nname = {name:?}\n"),
        );
        let before = snapshot(dir.path());
        let r = single(&file, &work.join("out"), &["--no-mcap"])
            .current_dir(&work)
            .output()
            .unwrap();
        let stderr = text(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "case {i}: {stderr}");
        assert!(stderr.contains("`name`"), "case {i}: {stderr}");
        assert!(
            stderr.len() < 400,
            "case {i}: {} bytes echoed",
            stderr.len()
        );
        assert_eq!(
            snapshot(dir.path()),
            before,
            "case {i}: something was written"
        );
    }
    // A 50 MB file is refused for its size before it is parsed.
    let file = write(
        dir.path(),
        "huge.toml",
        &format!("name = \"{}\"\n", "n".repeat(50_000_000)),
    );
    let r = single(&file, &work.join("out"), &[]).output().unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(text(&r.stderr).contains("larger than 1048576 bytes"));
    assert!(!work.join("out").exists());
}

/// A run stopped by `signal` finishes its log and summary and exits with `code`.
fn stop_a_run_with(signal: i32, code: i32, name: &str) {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario(dir.path(), name, 60.0);
    let out = dir.path().join("out");
    let mut child = single(&file, &out, &[])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let partial = out.join(name).join(".run.mcap.partial");
    wait_for_log(&partial, 100_000, &mut child);
    send(&child, signal);
    let r = child.wait_with_output().unwrap();
    let stdout = text(&r.stdout);
    assert_eq!(r.status.code(), Some(code), "{stdout}{}", text(&r.stderr));
    assert!(stdout.contains("outcome        interrupted"), "{stdout}");
    let s = RunSummary::read(&out.join(name).join("summary.json")).unwrap();
    assert_eq!(s.outcome, Outcome::Interrupted);
    let sig_name = if signal == libc::SIGINT {
        "SIGINT"
    } else {
        "SIGTERM"
    };
    assert!(
        s.outcome_detail.starts_with(sig_name),
        "{}",
        s.outcome_detail
    );
    assert!(
        s.sim_time_s > 0.0 && s.sim_time_s < 60.0,
        "{}",
        s.sim_time_s
    );
    // The log is complete up to the stop: summary section, footer, every message.
    let messages = mcap_messages(&out.join(name).join("run.mcap"));
    assert!(messages > 100, "{messages}");
    assert!(!partial.exists());
}

#[test]
fn sigterm_mid_run_finishes_the_log_and_the_summary_and_exits_143() {
    stop_a_run_with(libc::SIGTERM, 143, "term");
}

#[test]
fn sigint_mid_run_finishes_the_log_and_the_summary_and_exits_130() {
    stop_a_run_with(libc::SIGINT, 130, "int");
}

#[test]
fn a_sweep_stopped_by_sigterm_marks_its_run_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let study = write(
        dir.path(),
        "s.toml",
        &tiny_study("stop", &["cc", "trot"], 1, 20.0, true),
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
    let mut child = runner().args(args).stdout(Stdio::piped()).spawn().unwrap();
    // Signalled while the first run (about 1 s) writes its log.
    let partial = out.join("runs/cc_2kg_D_r0/.run.mcap.partial");
    wait_for_log(&partial, 100_000, &mut child);
    send(&child, libc::SIGTERM);
    let r = child.wait_with_output().unwrap();
    let stdout = text(&r.stdout);
    assert_eq!(r.status.code(), Some(143), "{stdout}");
    assert!(
        stdout.contains("stopped by SIGTERM: 1 run(s) interrupted, 3 not started"),
        "{stdout}"
    );
    let rows = runs_csv(&out);
    assert_eq!(rows[0], ("cc_2kg_D_r0".into(), "interrupted".into()));
    assert!(rows[1..].iter().all(|r| r.1 == "missing"), "{rows:?}");
    assert!(mcap_messages(&out.join("runs/cc_2kg_D_r0/run.mcap")) > 0);
    // The next sweep redoes the interrupted run and the others.
    let again = run(&args);
    let stdout = text(&again.stdout);
    assert_eq!(again.status.code(), Some(0), "{stdout}");
    assert!(
        stdout.contains("0 already finished (skipped), 4 to run"),
        "{stdout}"
    );
    assert!(runs_csv(&out).iter().all(|r| r.1 == "completed"));
}

#[test]
fn a_full_disk_gets_its_own_exit_code_the_path_and_the_summary_first() {
    let Some(fs) = Tmpfs::mount("2m") else { return };
    let dir = tempfile::tempdir().unwrap();
    let file = scenario(dir.path(), "full", 60.0);
    let out = fs.path().join("out");

    // The 11 MB log does not fit: the run goes on, the summary is written, the log removed.
    let r = single(&file, &out, &[]).output().unwrap();
    let (stdout, stderr) = (text(&r.stdout), text(&r.stderr));
    assert_eq!(r.status.code(), Some(3), "{stdout}{stderr}");
    assert!(stdout.contains("outcome        completed"), "{stdout}");
    let partial = out.join("full/.run.mcap.partial");
    assert!(
        stderr.contains(&partial.display().to_string())
            && stderr.contains("No space left on device"),
        "{stderr}"
    );
    let s = RunSummary::read(&out.join("full/summary.json")).unwrap();
    assert!(s.output_error.unwrap().contains("No space left on device"));
    assert_eq!(names(&out.join("full")), [".lock", "summary.json"]);

    // Not even the summary of a rerun fits: the message names it, nothing half-written
    // stays, and the earlier run's summary is kept whole.
    let earlier = std::fs::read(out.join("full/summary.json")).unwrap();
    let filler = fs.path().join("filler");
    let chunk = vec![0u8; 64 * 1024];
    let mut f = std::fs::File::create(&filler).unwrap();
    while std::io::Write::write_all(&mut f, &chunk).is_ok() {}
    drop(f);
    let r = single(&file, &out, &["--no-mcap", "--duration", "1"])
        .output()
        .unwrap();
    let (stdout, stderr) = (text(&r.stdout), text(&r.stderr));
    assert_eq!(r.status.code(), Some(3), "{stdout}{stderr}");
    assert!(stdout.contains("outcome        completed"), "{stdout}");
    assert!(
        stderr.contains(&format!(
            "{}: cannot write: No space left on device",
            out.join("full/summary.json").display()
        )) && stderr.contains("the earlier run's files were kept"),
        "{stderr}"
    );
    assert_eq!(names(&out.join("full")), [".lock", "summary.json"]);
    assert_eq!(
        std::fs::read(out.join("full/summary.json")).unwrap(),
        earlier
    );
}

/// Runs `command` with its stdout closed before it prints anything.
fn with_closed_stdout(mut command: Command) -> Output {
    let mut child = command
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    child.wait_with_output().unwrap()
}

#[test]
fn a_closed_stdout_ends_quietly_after_the_work_is_done() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario(dir.path(), "pipe", 1.0);
    let out = dir.path().join("out");
    let r = with_closed_stdout(single(&file, &out, &["--no-mcap"]));
    assert_eq!(r.status.code(), Some(0), "{}", text(&r.stderr));
    assert!(r.stderr.is_empty(), "{}", text(&r.stderr));
    assert!(out.join("pipe/summary.json").exists());

    let study = write(
        dir.path(),
        "s.toml",
        &tiny_study("pipe", &["cc"], 1, 1.0, false),
    );
    let sout = dir.path().join("study");
    let mut sweep = runner();
    sweep.args([
        "sweep",
        study.to_str().unwrap(),
        "--out",
        sout.to_str().unwrap(),
    ]);
    let r = with_closed_stdout(sweep);
    assert_eq!(r.status.code(), Some(0), "{}", text(&r.stderr));
    assert!(!text(&r.stderr).contains("panicked"), "{}", text(&r.stderr));
    assert_eq!(runs_csv(&sout).len(), 2);
    assert!(sout.join("table.csv").exists());
    if pacc_runner::study::report::font_path().is_ok() {
        let mut report = runner();
        report.args(["report", sout.to_str().unwrap()]);
        let r = with_closed_stdout(report);
        assert_eq!(r.status.code(), Some(0), "{}", text(&r.stderr));
        assert!(sout.join("report/report.md").exists());
    }
}

#[test]
fn a_rerun_replaces_the_earlier_files_and_a_killed_one_leaves_them_whole() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario(dir.path(), "stale", 1.0);
    let out = dir.path().join("out");
    let run_dir = out.join("stale");
    assert!(single(&file, &out, &[]).output().unwrap().status.success());
    let (summary, log) = (
        std::fs::read(run_dir.join("summary.json")).unwrap(),
        std::fs::read(run_dir.join("run.mcap")).unwrap(),
    );
    // A rerun killed midway: the earlier run's files stay, whole and together.
    let mut killed = single(&file, &out, &["--duration", "60", "--seed", "9"])
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    wait_for(&run_dir.join(".run.mcap.partial"), &mut killed);
    killed.kill().unwrap();
    killed.wait().unwrap();
    assert_eq!(
        std::fs::read(run_dir.join("summary.json")).unwrap(),
        summary
    );
    assert_eq!(std::fs::read(run_dir.join("run.mcap")).unwrap(), log);
    // A rerun without a log removes the earlier log (and the killed run's partial file).
    assert!(single(&file, &out, &["--no-mcap", "--seed", "3"])
        .output()
        .unwrap()
        .status
        .success());
    assert_eq!(names(&run_dir), [".lock", "summary.json"]);
    let s = RunSummary::read(&run_dir.join("summary.json")).unwrap();
    assert_eq!(s.scenario.seed, 3);
}

#[test]
fn symbolic_links_where_the_files_go_are_never_followed() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario(dir.path(), "link", 1.0);
    let out = dir.path().join("out");
    let victim = dir.path().join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    std::fs::create_dir_all(out.join("link")).unwrap();
    std::os::unix::fs::symlink(&victim, out.join("link/run.mcap")).unwrap();
    std::os::unix::fs::symlink(&victim, out.join("link/summary.json")).unwrap();
    assert!(single(&file, &out, &[]).output().unwrap().status.success());
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    assert!(!std::fs::symlink_metadata(out.join("link/run.mcap"))
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(mcap_messages(&out.join("link/run.mcap")) > 0);
    assert!(RunSummary::read(&out.join("link/summary.json")).is_ok());

    // A run folder that is a link elsewhere is refused, the elsewhere untouched.
    let elsewhere = dir.path().join("elsewhere");
    std::fs::create_dir(&elsewhere).unwrap();
    let out2 = dir.path().join("out2");
    std::fs::create_dir(&out2).unwrap();
    std::os::unix::fs::symlink(&elsewhere, out2.join("link")).unwrap();
    let r = single(&file, &out2, &[]).output().unwrap();
    assert_eq!(r.status.code(), Some(2), "{}", text(&r.stderr));
    assert!(text(&r.stderr).contains("is a symbolic link"));
    assert_eq!(std::fs::read_dir(&elsewhere).unwrap().count(), 0);

    // `--out` itself may be a link (the user's choice): the run goes where it points.
    let out3 = dir.path().join("out3");
    std::os::unix::fs::symlink(&elsewhere, &out3).unwrap();
    let r = single(&file, &out3, &["--no-mcap"]).output().unwrap();
    assert!(r.status.success(), "{}", text(&r.stderr));
    assert!(elsewhere.join("link/summary.json").is_file());
}
