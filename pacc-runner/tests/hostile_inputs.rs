//! Hostile input, round two: each case provoked for real on the built binary (a FIFO, a link,
//! a device, a second writer, a full or read-only file system where the test runs as root),
//! with the outcome the README's exit table promises.

mod study_support;

use std::os::unix::fs::symlink;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};
use study_support::*;

/// Runs `command` to its end, failing the test if it takes longer than `limit` (a reader
/// blocked on a FIFO would hang forever).
fn within(mut command: Command, limit: Duration) -> Output {
    let mut child = command
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > limit {
            let _ = child.kill();
            panic!("still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn mkfifo(path: &Path) {
    let c = std::ffi::CString::new(path.to_str().unwrap()).unwrap();
    // SAFETY: mkfifo with a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
}

/// A one-run study (cdc, 2 kg, damped) of `duration_s`, with its log.
fn one_run_study(dir: &Path, duration_s: f64) -> std::path::PathBuf {
    let text = tiny_study("one", &["cdc"], 1, duration_s, true).replace(
        "arms = [\"damped\", \"underdamped\"]",
        "arms = [\"damped\"]",
    );
    write(dir, "one.toml", &text)
}

/// A finished one-run study folder `dir/<name>` (0.4 s run).
fn finished_study(dir: &Path, name: &str) -> std::path::PathBuf {
    let file = one_run_study(dir, 0.4);
    let out = dir.join(name);
    let r = cmd(&[&"sweep", &file, &"--out", &out]);
    assert!(r.status.success(), "{}", text(&r.stderr));
    out
}

const RUN: &str = "cdc_2kg_D_r0";

/// `pacc-runner args...` to its end, the arguments paths or words.
fn cmd(args: &[&dyn AsRef<std::ffi::OsStr>]) -> Output {
    runner()
        .args(args.iter().map(|a| a.as_ref()))
        .output()
        .unwrap()
}

fn code(o: &Output) -> Option<i32> {
    o.status.code()
}

// 1. Arrays with extra elements.
#[test]
fn arrays_of_another_length_are_refused_and_nothing_runs() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "a.toml",
        "gait = \"cdc\"\npayload_kg = 2\n[arm]\npreset = \"custom\"\n\
         k_nm_per_rad = [10, 10, 10, -5]\nd_nms_per_rad = [1, 1.5, 1]\n",
    );
    let out = dir.path().join("out");
    let r = single(&file, &out, &[]).output().unwrap();
    assert_eq!(code(&r), Some(2), "{}", text(&r.stderr));
    assert!(
        text(&r.stderr)
            .contains("`arm.k_nm_per_rad`: expected an array of exactly 3 numbers, found 4"),
        "{}",
        text(&r.stderr)
    );
    assert!(!out.exists());
}

// 2. The study lock and the run lock see each other.
#[test]
fn a_single_run_into_a_running_study_is_refused_and_the_other_way_round() {
    let dir = tempfile::tempdir().unwrap();
    let study = one_run_study(dir.path(), 30.0);
    let st = dir.path().join("st");
    let mut sweep = runner()
        .args([
            "sweep",
            study.to_str().unwrap(),
            "--out",
            st.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for(
        &st.join("runs").join(RUN).join(".run.mcap.partial"),
        &mut sweep,
    );
    // The intruder: a single run named as the study's run, into the study's runs folder.
    let intruder = write(
        dir.path(),
        "intruder.toml",
        &format!(
            "name = \"{RUN}\"\ngait = \"cdc\"\npayload_kg = 2\nduration_s = 1\ntransient_s = 0.5\n"
        ),
    );
    let r = single(&intruder, &st.join("runs"), &[]).output().unwrap();
    let stderr = text(&r.stderr);
    assert_eq!(code(&r), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!("process {}", sweep.id())),
        "{stderr}"
    );
    send(&sweep, libc::SIGTERM);
    let status = sweep.wait().unwrap();
    assert_eq!(status.code(), Some(143));
    // The sweep's own files are whole: an interrupted summary and a readable log.
    let s = pacc_sim::summary::RunSummary::read(&st.join("runs").join(RUN).join("summary.json"));
    assert_eq!(s.unwrap().outcome, pacc_sim::summary::Outcome::Interrupted);

    // The other way round: a single run writing into the study's run folder keeps a sweep out.
    let mut single_run = single(&intruder, &st.join("runs"), &["--duration", "30"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for(
        &st.join("runs").join(RUN).join(".run.mcap.partial"),
        &mut single_run,
    );
    let r = cmd(&[&"sweep", &study, &"--out", &st]);
    let stderr = text(&r.stderr);
    assert_eq!(code(&r), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!("process {}", single_run.id())),
        "{stderr}"
    );
    single_run.kill().unwrap();
    single_run.wait().unwrap();
}

// 3. A bound on the run matrix.
#[test]
fn a_study_beyond_the_bound_is_refused_at_once_naming_its_factors() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "huge.toml",
        "name = \"huge\"\ngaits = [\"bdc\", \"cdc\", \"cc\", \"trot\"]\n\
         payloads_kg = [0, 1, 2, 5]\nrepetitions = 1000\n[impedance]\n\
         k_nm_per_rad = { from = 1, to = 100, n = 100 }\n\
         d_nms_per_rad = { from = 0.1, to = 10, n = 100 }\n",
    );
    for dry in [true, false] {
        let mut c = runner();
        c.args(["sweep", file.to_str().unwrap(), "--out"])
            .arg(dir.path().join("out"));
        if dry {
            c.arg("--dry-run");
        }
        let r = within(c, Duration::from_secs(10));
        let stderr = text(&r.stderr);
        assert_eq!(code(&r), Some(2), "{stderr}");
        assert!(
            stderr.contains(
                "160000000 runs (4 gaits x 4 payloads x 10000 arm levels x 1 \
                             controllers x 1000 repetitions), more than the 100000"
            ),
            "{stderr}"
        );
        assert!(!dir.path().join("out").exists());
    }
}

// 4. Summaries read without a size cap and through links; 14. a FIFO scenario.
#[test]
fn fifos_devices_and_links_are_refused_at_once_never_read() {
    let dir = tempfile::tempdir().unwrap();
    let st = finished_study(dir.path(), "st");
    let study = dir.path().join("one.toml");
    let summary = st.join("runs").join(RUN).join("summary.json");
    for hostile in ["fifo", "zero"] {
        std::fs::remove_file(&summary).unwrap();
        match hostile {
            "fifo" => mkfifo(&summary),
            _ => symlink("/dev/zero", &summary).unwrap(),
        }
        let mut dry = runner();
        dry.args([
            "sweep",
            study.to_str().unwrap(),
            "--dry-run",
            "--out",
            st.to_str().unwrap(),
        ]);
        let r = within(dry, Duration::from_secs(30));
        assert_eq!(code(&r), Some(0), "{}", text(&r.stderr));
        assert!(
            text(&r.stdout).contains("damaged summary, to rerun"),
            "{}",
            text(&r.stdout)
        );
        let mut report = runner();
        report.args(["report", st.to_str().unwrap()]);
        let r = within(report, Duration::from_secs(60));
        assert_eq!(code(&r), Some(1), "{}", text(&r.stderr));
        assert!(
            text(&r.stdout).contains("unreadable"),
            "{}",
            text(&r.stdout)
        );
    }
    // A scenario that is a FIFO nobody writes: refused at once, exit 2 (SIGTERM needs no reader).
    let fifo = dir.path().join("s.toml");
    mkfifo(&fifo);
    let r = within(
        single(&fifo, &dir.path().join("o"), &[]),
        Duration::from_secs(10),
    );
    assert_eq!(code(&r), Some(2), "{}", text(&r.stderr));
    assert!(text(&r.stderr).contains("is a FIFO (named pipe), not a regular file"));
}

// 5. Writes outside --out through symlinked folders; 8. such a sweep exits 2 before running.
#[test]
fn symbolic_links_below_the_output_folder_are_refused_and_elsewhere_stays_empty() {
    let dir = tempfile::tempdir().unwrap();
    let st = finished_study(dir.path(), "st");
    let study = dir.path().join("one.toml");
    let elsewhere = dir.path().join("elsewhere");
    std::fs::create_dir(&elsewhere).unwrap();
    // `runs` as a link: the sweep is refused before any run, exit 2.
    let st2 = dir.path().join("st2");
    std::fs::create_dir(&st2).unwrap();
    for f in ["study.toml", "fingerprint"] {
        std::fs::copy(st.join(f), st2.join(f)).unwrap();
    }
    symlink(&elsewhere, st2.join("runs")).unwrap();
    let r = cmd(&[&"sweep", &study, &"--out", &st2]);
    assert_eq!(code(&r), Some(2), "{}", text(&r.stderr));
    assert!(
        text(&r.stderr).contains("is a symbolic link"),
        "{}",
        text(&r.stderr)
    );
    // A run folder as a link: refused the same way.
    std::fs::remove_file(st2.join("runs")).unwrap();
    std::fs::create_dir(st2.join("runs")).unwrap();
    symlink(&elsewhere, st2.join("runs").join(RUN)).unwrap();
    let r = cmd(&[&"sweep", &study, &"--out", &st2]);
    assert_eq!(code(&r), Some(2), "{}", text(&r.stderr));
    // `merge` into a target whose run folder is a link: refused.
    let r = cmd(&[&"merge", &st, &"--out", &st2]);
    assert_eq!(code(&r), Some(2), "{}", text(&r.stderr));
    // `report` as a link: refused.
    symlink(&elsewhere, st.join("report")).unwrap();
    let r = cmd(&[&"report", &st]);
    assert_eq!(code(&r), Some(2), "{}", text(&r.stderr));
    assert!(
        text(&r.stderr).contains("is a symbolic link"),
        "{}",
        text(&r.stderr)
    );
    assert_eq!(std::fs::read_dir(&elsewhere).unwrap().count(), 0);
}

// 7. A physically valid arm.
#[test]
fn a_weak_spring_finds_its_rest_pose_or_names_the_stiffness_that_holds() {
    let dir = tempfile::tempdir().unwrap();
    let custom = |k: &str| {
        format!(
            "gait = \"cdc\"\npayload_kg = 2\nduration_s = 0.3\ntransient_s = 0.1\n[arm]\n\
             preset = \"custom\"\nk_nm_per_rad = [{k}]\nd_nms_per_rad = [1, 1.5, 1]\n\
             [output]\nmcap = false\n"
        )
    };
    // k2 = 2 N m/rad folds the arm over: its rest pose exists and the run starts there.
    let file = write(dir.path(), "weak.toml", &custom("2, 2, 2"));
    let r = single(&file, &dir.path().join("o"), &[]).output().unwrap();
    assert!(r.status.success(), "{}", text(&r.stderr));
    let s = pacc_sim::summary::RunSummary::read(&dir.path().join("o/weak/summary.json")).unwrap();
    assert!(s.scenario.arm_impedance().k_nm_per_rad == [2.0; 3]);
    // No spring at joint 2: the arm would rest on its stop; the message says which joint and
    // the smallest stiffness that holds the payload, and nothing is written.
    let file = write(dir.path(), "none.toml", &custom("0, 0, 0"));
    let r = single(&file, &dir.path().join("n"), &[]).output().unwrap();
    let stderr = text(&r.stderr);
    assert_eq!(code(&r), Some(2), "{stderr}");
    assert!(
        stderr.contains("`arm.k_nm_per_rad[1]` = 0 N m/rad: arm joint 2 cannot hold the payload")
            && stderr.contains("the smallest stiffness that holds it is"),
        "{stderr}"
    );
    assert!(!dir.path().join("n/none/summary.json").exists());
}

// 8. Exit codes that agree with the README.
#[test]
fn exit_codes_are_the_readme_s_for_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario(dir.path(), "e", 1.0);
    let study = one_run_study(dir.path(), 0.3);
    // `--out` that is a file: 2, for a run, a sweep and a dry run.
    let a_file = write(dir.path(), "a_file", "x");
    let r = single(&file, &a_file, &[]).output().unwrap();
    assert_eq!(code(&r), Some(2), "{}", text(&r.stderr));
    for extra in [&[][..], &["--dry-run"][..]] {
        let mut c = runner();
        c.args(["sweep", study.to_str().unwrap(), "--out"])
            .arg(&a_file)
            .args(extra);
        let r = c.output().unwrap();
        assert_eq!(code(&r), Some(2), "{extra:?}: {}", text(&r.stderr));
        assert!(text(&r.stderr).contains("exists and is not a folder"));
    }
    // A `.lock` that is a link: 2.
    let out = dir.path().join("l");
    std::fs::create_dir_all(out.join("e")).unwrap();
    symlink(dir.path().join("victim"), out.join("e/.lock")).unwrap();
    let r = single(&file, &out, &[]).output().unwrap();
    assert_eq!(code(&r), Some(2), "{}", text(&r.stderr));
    assert!(!dir.path().join("victim").exists());
    // `--live` on a port in use: 2.
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port().to_string();
    let r = single(
        &file,
        &dir.path().join("p"),
        &["--live", "--live-port", &port],
    )
    .output()
    .unwrap();
    assert_eq!(code(&r), Some(2), "{}", text(&r.stderr));
    // A read-only file system: 3 for a run, a sweep and a merge (root only: it mounts one).
    let Some(fs) = Tmpfs::mount("1m") else { return };
    let st = finished_study(dir.path(), "st");
    let remount = Command::new("mount")
        .args(["-o", "remount,ro"])
        .arg(fs.path())
        .status()
        .unwrap();
    assert!(remount.success());
    let ro = fs.path().join("out");
    let r = single(&file, &ro, &[]).output().unwrap();
    assert_eq!(code(&r), Some(3), "run: {}", text(&r.stderr));
    let r = cmd(&[&"sweep", &study, &"--out", &ro]);
    assert_eq!(code(&r), Some(3), "sweep: {}", text(&r.stderr));
    let r = cmd(&[&"merge", &st, &"--out", &ro]);
    assert_eq!(code(&r), Some(3), "merge: {}", text(&r.stderr));
}

// 9. `merge` counts what it copied.
#[test]
fn merge_does_not_count_a_run_whose_summary_is_a_link() {
    let dir = tempfile::tempdir().unwrap();
    let st = finished_study(dir.path(), "st");
    let summary = st.join("runs").join(RUN).join("summary.json");
    let kept = dir.path().join("kept.json");
    std::fs::rename(&summary, &kept).unwrap();
    symlink(&kept, &summary).unwrap();
    let target = dir.path().join("merged");
    let r = cmd(&[&"merge", &st, &"--out", &target]);
    let stdout = text(&r.stdout);
    assert!(r.status.success(), "{}", text(&r.stderr));
    assert!(
        stdout.contains("0 runs copied") && stdout.contains("1 without a summary"),
        "{stdout}"
    );
    let dry = cmd(&[
        &"sweep",
        &dir.path().join("one.toml"),
        &"--dry-run",
        &"--out",
        &target,
    ]);
    assert!(
        text(&dry.stdout).contains("1 to run"),
        "{}",
        text(&dry.stdout)
    );
}

// 10. Raw terminal escapes; 11. spreadsheet formulas.
#[test]
fn text_from_files_is_escaped_and_formulas_are_quoted_as_text() {
    let dir = tempfile::tempdir().unwrap();
    let st = finished_study(dir.path(), "st");
    let run_dir = st.join("runs").join(RUN);
    std::fs::remove_file(run_dir.join("summary.json")).unwrap();
    std::fs::write(
        run_dir.join("failure.txt"),
        "boom\u{1b}[2J\u{1b}]0;owned\u{7}\nline 2\n",
    )
    .unwrap();
    let study = dir.path().join("one.toml");
    let dry = cmd(&[&"sweep", &study, &"--dry-run", &"--out", &st]);
    let report = cmd(&[&"report", &st]);
    let md = std::fs::read_to_string(st.join("report/report.md")).unwrap();
    for (what, out) in [
        ("dry run", text(&dry.stdout)),
        ("report", text(&report.stdout)),
        ("report.md", md),
    ] {
        assert!(
            !out.contains('\u{1b}') && !out.contains('\u{7}'),
            "{what}: {out:?}"
        );
        assert!(out.contains("boom\\u{1b}[2J"), "{what}: {out}");
    }
    // An `--out` path with a line break and an escape is printed escaped.
    let odd = dir.path().join("o\n\u{1b}[31mx");
    let file = scenario(dir.path(), "p", 1.0);
    let r = single(&file, &odd, &["--no-mcap"]).output().unwrap();
    assert!(r.status.success(), "{}", text(&r.stderr));
    assert!(!text(&r.stdout).contains('\u{1b}'), "{:?}", text(&r.stdout));

    // A controller label that a spreadsheet would run is written as text and read back.
    let labelled = write(
        dir.path(),
        "lab.toml",
        "name = \"lab\"\ngaits = [\"cdc\"]\npayloads_kg = [2]\narms = [\"damped\"]\n\
         repetitions = 1\nduration_s = 0.3\ntransient_s = 0.1\n\
         controllers = [{ name = \"-A1-B1\", profile = \"pacc\" }]\n[base.output]\nmcap = false\n",
    );
    let out = dir.path().join("lab");
    let r = cmd(&[&"sweep", &labelled, &"--out", &out]);
    assert!(r.status.success(), "{}", text(&r.stderr));
    for table in ["runs.csv", "table.csv"] {
        let csv = std::fs::read_to_string(out.join(table)).unwrap();
        let row = csv.lines().nth(1).unwrap();
        assert!(row.contains(",\"'-A1-B1\","), "{table}: {row}");
        assert!(!row.contains(",-A1-B1,"), "{table}: {row}");
        let field = row.split(',').find(|f| f.contains("A1-B1")).unwrap();
        assert_eq!(pacc_runner::study::csv::read_field(field), "-A1-B1");
    }
}

// 12. Scene errors that say what is there.
#[test]
fn a_scene_that_is_a_device_or_a_folder_is_named_as_such() {
    let dir = tempfile::tempdir().unwrap();
    for (scene, expected) in [
        ("/dev/zero", "is a device, not an MJCF file"),
        ("/tmp", "is a folder"),
    ] {
        let file = write(
            dir.path(),
            "s.toml",
            &format!("gait = \"cdc\"\npayload_kg = 2\n[sim]\nscene = \"{scene}\"\n"),
        );
        let r = within(
            single(&file, &dir.path().join("o"), &[]),
            Duration::from_secs(10),
        );
        assert_eq!(code(&r), Some(2), "{}", text(&r.stderr));
        assert!(text(&r.stderr).contains(expected), "{}", text(&r.stderr));
    }
}

// 13. A single run deletes nothing it did not write.
#[test]
fn a_run_folder_with_foreign_files_is_refused_and_they_stay() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario(dir.path(), "f", 1.0);
    for foreign in [
        "failure.txt",
        "summary.json.tmp",
        ".notes.partial",
        "notes.txt",
    ] {
        let out = dir
            .path()
            .join(format!("out_{}", foreign.trim_start_matches('.')));
        std::fs::create_dir_all(out.join("f")).unwrap();
        std::fs::write(out.join("f").join(foreign), "mine").unwrap();
        let r = single(&file, &out, &[]).output().unwrap();
        assert_eq!(code(&r), Some(2), "{foreign}: {}", text(&r.stderr));
        assert_eq!(
            std::fs::read_to_string(out.join("f").join(foreign)).unwrap(),
            "mine"
        );
        assert!(!out.join("f/summary.json").exists());
    }
}
