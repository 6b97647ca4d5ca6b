//! `pacc-runner render`: videos of two real 2 s runs (damped and underdamped arm), decoded
//! back with `ffprobe -count_frames` (frame count and size), a still, and the refusals, each
//! naming its problem and leaving no file behind.
//!
//! ffmpeg and ffprobe are required (`scripts/setup.sh` installs them): without them these
//! tests fail, saying so, rather than pass unchecked.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

const BIN: &str = env!("CARGO_BIN_EXE_pacc-runner");

/// The repository root (the scenarios are there).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Two runs of 2 s, made once for every test of this file: `cdc_2kg` (damped arm) and
/// `cdc_2kg_UD` (underdamped), in a temporary folder that lives as long as the process.
fn runs() -> &'static (tempfile::TempDir, PathBuf, PathBuf) {
    static RUNS: OnceLock<(tempfile::TempDir, PathBuf, PathBuf)> = OnceLock::new();
    RUNS.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let base = std::fs::read_to_string(root().join("scenarios/cdc_2kg.toml")).unwrap();
        // The UD run is pushed to the left from 1.2 s to 1.5 s (drawn as the push arrow).
        let ud = base
            .replace("name = \"cdc_2kg\"", "name = \"cdc_2kg_UD\"")
            .replace("preset = \"damped\"", "preset = \"underdamped\"")
            + "\n[[events]]\nkind = \"push\"\nstart_s = 1.2\nduration_s = 0.3\nforce_w_n = [0.0, 40.0, 0.0]\n";
        assert_ne!(ud, base, "the scenario's name and arm preset lines changed");
        let ud_file = dir.path().join("cdc_2kg_UD.toml");
        std::fs::write(&ud_file, ud).unwrap();
        let out = dir.path().join("out");
        for scenario in [root().join("scenarios/cdc_2kg.toml"), ud_file] {
            let o = Command::new(BIN)
                .arg(&scenario)
                .args(["--duration", "2", "--out"])
                .arg(&out)
                .output()
                .unwrap();
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        }
        (dir, out.join("cdc_2kg"), out.join("cdc_2kg_UD"))
    })
}

fn render(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(BIN);
    c.arg("render").args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// (frames decoded, width, height) of the first video stream, by ffprobe.
fn probe(file: &Path) -> (usize, u32, u32) {
    let o = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=nb_read_frames,width,height",
            "-of",
            "csv=p=0",
        ])
        .arg(file)
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "ffprobe: {e}: the render tests need ffmpeg and ffprobe (Debian: apt-get \
                 install --no-install-recommends ffmpeg, or bash scripts/setup.sh)"
            )
        });
    assert!(
        o.status.success(),
        "ffprobe {}: {}",
        file.display(),
        text(&o)
    );
    let line = String::from_utf8_lossy(&o.stdout).trim().to_string();
    let v: Vec<&str> = line.split(',').collect();
    assert_eq!(v.len(), 3, "ffprobe printed {line:?}");
    (
        v[2].parse().unwrap(),
        v[0].parse().unwrap(),
        v[1].parse().unwrap(),
    )
}

/// Asserts that `file` decodes to `duration_s * fps` frames (within one) of `size`.
fn check_video(file: &Path, duration_s: f64, fps: u32, size: (u32, u32)) {
    let (frames, w, h) = probe(file);
    let want = duration_s * fps as f64;
    assert!(
        (frames as f64 - want).abs() <= 1.0,
        "{}: {frames} frames, expected {want} +- 1",
        file.display()
    );
    assert_eq!((w, h), size, "{}", file.display());
}

/// The names in `dir` (hidden ones too).
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn mp4_and_gif_have_the_frames_and_size_asked_for() {
    let (_, d, _) = runs();
    let out = tempfile::tempdir().unwrap();
    let d = d.to_str().unwrap();
    let mp4 = out.path().join("d.mp4");
    let o = render(
        &[
            d,
            "--from",
            "1.0",
            "--to",
            "1.9",
            "--fps",
            "10",
            "--width",
            "320",
            "--height",
            "240",
            "--out",
            mp4.to_str().unwrap(),
        ],
        &[],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("9 frame(s), 320x240 px"), "{}", text(&o));
    check_video(&mp4, 0.9, 10, (320, 240));
    // The .mcap file itself, a GIF with odd sizes (allowed for GIF).
    let gif = out.path().join("d.gif");
    let log = format!("{d}/run.mcap");
    let o = render(
        &[
            &log,
            "--from",
            "0.5",
            "--to",
            "1.5",
            "--fps",
            "12",
            "--width",
            "321",
            "--height",
            "181",
            "--out",
            gif.to_str().unwrap(),
        ],
        &[],
    );
    assert!(o.status.success(), "{}", text(&o));
    check_video(&gif, 1.0, 12, (321, 181));
    assert_eq!(
        names(out.path()),
        ["d.gif", "d.mp4"],
        "no temporary file stays"
    );
}

#[test]
fn beside_draws_two_runs_in_one_video() {
    let (_, d, ud) = runs();
    let out = tempfile::tempdir().unwrap();
    let mp4 = out.path().join("d_vs_ud.mp4");
    let o = render(
        &[
            d.to_str().unwrap(),
            "--beside",
            ud.to_str().unwrap(),
            "--from",
            "1.2",
            "--to",
            "1.8",
            "--fps",
            "10",
            "--width",
            "480",
            "--height",
            "200",
            "--out",
            mp4.to_str().unwrap(),
        ],
        &[],
    );
    assert!(o.status.success(), "{}", text(&o));
    check_video(&mp4, 0.6, 10, (480, 200));
}

#[test]
fn still_is_a_png_of_the_size_asked_for() {
    let (_, d, ud) = runs();
    let out = tempfile::tempdir().unwrap();
    let png = out.path().join("still.png");
    let o = render(
        &[
            d.to_str().unwrap(),
            "--beside",
            ud.to_str().unwrap(),
            "--still",
            "1.5",
            "--width",
            "400",
            "--height",
            "300",
            "--out",
            png.to_str().unwrap(),
        ],
        // A still needs no ffmpeg.
        &[("PACC_FFMPEG", "/nonexistent/ffmpeg")],
    );
    assert!(o.status.success(), "{}", text(&o));
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    assert_eq!((be(16), be(20)), (400, 300), "IHDR width, height");
    assert_eq!(names(out.path()), ["still.png"]);
}

#[test]
fn refusals_name_the_problem_and_write_nothing() {
    let (dir, d, _) = runs();
    let d = d.to_str().unwrap();
    let out = tempfile::tempdir().unwrap();
    let mp4 = out.path().join("x.mp4");
    let mp4 = mp4.to_str().unwrap();
    // A log without the drawing's channels (one JSON channel only).
    let bare = out.path().join("bare.mcap");
    {
        let mut w = mcap::Writer::new(std::fs::File::create(&bare).unwrap()).unwrap();
        let ch = w
            .add_channel(0, "/base", "json", &Default::default())
            .unwrap();
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: ch,
                sequence: 0,
                log_time: 0,
                publish_time: 0,
            },
            b"{}",
        )
        .unwrap();
        w.finish().unwrap();
    }
    let bare = bare.to_str().unwrap();
    let no_log = dir.path().join("no_log");
    std::fs::create_dir_all(&no_log).unwrap();
    let cases: [(Vec<&str>, &str); 8] = [
        (vec![d, "--out", "/tmp/x.avi"], "unknown extension `.avi`"),
        (
            vec![d, "--from", "1", "--to", "5", "--out", mp4],
            "outside the log's time range 0.000..1.980 s",
        ),
        (
            vec![d, "--width", "641", "--out", mp4],
            "needs even sizes: use 640 or 642",
        ),
        (vec![d, "--fps", "0", "--out", mp4], "--fps 0"),
        (
            vec![d, "--from", "1.5", "--to", "1.2", "--out", mp4],
            "is not before",
        ),
        (vec![bare, "--out", mp4], "lacks the channel(s) /robot"),
        (
            vec![no_log.to_str().unwrap(), "--out", mp4],
            "holds no run.mcap",
        ),
        (
            vec![d, "--still", "9", "--out", "/tmp/x.png"],
            "outside the log's time range",
        ),
    ];
    for (args, expected) in cases {
        let o = render(&args, &[]);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(
            text(&o).contains(expected),
            "{args:?}: {:?} lacks {expected:?}",
            text(&o)
        );
    }
    // ffmpeg missing: the message says how to install it.
    let o = render(
        &[d, "--out", mp4],
        &[("PACC_FFMPEG", "/nonexistent/ffmpeg")],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("ffmpeg not found"), "{}", text(&o));
    assert!(
        text(&o).contains("apt-get install --no-install-recommends ffmpeg"),
        "{}",
        text(&o)
    );
    assert_eq!(names(out.path()), ["bare.mcap"]);
}

#[test]
fn a_failing_ffmpeg_leaves_no_file_under_the_final_name() {
    let (_, d, _) = runs();
    let out = tempfile::tempdir().unwrap();
    // An "ffmpeg" that writes half a file where it was told to, then fails.
    let fake = out.path().join("fake-ffmpeg");
    std::fs::write(
        &fake,
        "#!/bin/sh\nfor a; do last=\"$a\"; done\necho half > \"$last\"\necho 'disk full' >&2\nexit 1\n",
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    let videos = out.path().join("videos");
    std::fs::create_dir(&videos).unwrap();
    for name in ["x.mp4", "x.gif"] {
        let target = videos.join(name);
        let o = render(
            &[
                d.to_str().unwrap(),
                "--from",
                "1",
                "--to",
                "1.5",
                "--width",
                "320",
                "--height",
                "240",
                "--out",
                target.to_str().unwrap(),
            ],
            &[("PACC_FFMPEG", fake.to_str().unwrap())],
        );
        assert_eq!(o.status.code(), Some(3), "{}", text(&o));
        assert!(
            text(&o).contains("disk full"),
            "ffmpeg's message is shown: {}",
            text(&o)
        );
        assert!(text(&o).contains(name), "{}", text(&o));
        assert!(names(&videos).is_empty(), "{name}: {:?}", names(&videos));
    }
}

/// The log's `/disturbance` channel gives the push the video draws on the trunk, while it acts.
#[test]
fn a_runs_push_is_read_from_its_log() {
    let (_, d, ud) = runs();
    let pushed = pacc_runner::render::RunLog::read(&ud.join("run.mcap")).unwrap();
    assert_eq!(pushed.push_at(1.0), [0.0; 3]);
    assert_eq!(pushed.push_at(1.3), [0.0, 40.0, 0.0]);
    assert_eq!(pushed.push_at(1.7), [0.0; 3]);
    let calm = pacc_runner::render::RunLog::read(&d.join("run.mcap")).unwrap();
    assert_eq!(calm.push_at(1.3), [0.0; 3]);
}
