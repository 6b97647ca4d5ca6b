//! `render`: videos (MP4, GIF) and stills (PNG) of runs, drawn from their MCAP logs.
//!
//! Each frame shows the robot (the `/robot` shapes on the `/tf` frames), a side view that
//! follows the trunk and a top view, with the support polygon, the ZMP and the hook force
//! (arrow) overlaid, and the time and the ZMP margin printed; two runs go side by side, each
//! panel headed by its run's name ([`draw`]). Videos are encoded by the system's `ffmpeg`
//! ([`encode`]): a system package, so no video encoder is built into the program.
//!
//! ```no_run
//! use pacc_runner::render::{render_video, VideoOptions};
//! use std::path::Path;
//! let options = VideoOptions { from_s: Some(10.0), to_s: Some(20.0), ..VideoOptions::default() };
//! let done = render_video(&[Path::new("out/cdc_2kg")], Path::new("cdc.mp4"), &options, &mut |_, _| {})?;
//! println!("{} frames", done.frames);
//! # Ok::<(), pacc_runner::render::RenderError>(())
//! ```

pub mod draw;
pub mod encode;
pub mod log;

pub use draw::{draw_frame, Extent};
pub use encode::{Format, FFMPEG_ENV, FFMPEG_INSTALL};
pub use log::RunLog;

use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Smallest and largest frame side (pixels).
pub const SIZE_RANGE_PX: (u32, u32) = (160, 7680);
/// Largest frame rate (frames per second).
pub const MAX_FPS: u32 = 120;
/// Slack on the log's time range when checking a window (s): the frames' times are sums of
/// 1/fps steps.
const TIME_SLACK_S: f64 = 1e-6;

/// Why a video or a still was not made.
#[derive(Debug, Clone, PartialEq)]
pub enum RenderError {
    /// The arguments or the logs cannot make it (an unknown extension, a window outside a log,
    /// a log without the needed channels, ...); nothing was written.
    Refused(String),
    /// ffmpeg is not installed (or [`FFMPEG_ENV`] names no program); nothing was written.
    FfmpegMissing {
        /// The program looked for.
        program: String,
    },
    /// The output could not be written (ffmpeg failed, the rename failed); no file was left
    /// under the output's name.
    Output {
        /// The output asked for.
        path: PathBuf,
        /// What failed, with ffmpeg's own message.
        message: String,
    },
}

impl std::fmt::Display for RenderError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RenderError::Refused(m) => write!(f, "{m}"),
            RenderError::FfmpegMissing { program } => write!(
                f,
                "ffmpeg not found (looked for `{program}`): videos are encoded by the system's \
                 ffmpeg; {FFMPEG_INSTALL}"
            ),
            RenderError::Output { path, message } => write!(
                f,
                "{}: could not be written: {message}; nothing was left under that name",
                path.display()
            ),
        }
    }
}

impl std::error::Error for RenderError {}

/// Options of a video.
#[derive(Debug, Clone, PartialEq)]
pub struct VideoOptions {
    /// Start of the window, simulation time (s) [default: the logs' first instant].
    pub from_s: Option<f64>,
    /// End of the window, simulation time (s) [default: the logs' last instant].
    pub to_s: Option<f64>,
    /// Frame width (pixels; even for MP4).
    pub width_px: u32,
    /// Frame height (pixels; even for MP4).
    pub height_px: u32,
    /// Frames per second of simulation time (the video plays at real time).
    pub fps: u32,
}

impl Default for VideoOptions {
    fn default() -> Self {
        Self {
            from_s: None,
            to_s: None,
            width_px: 1280,
            height_px: 720,
            fps: 30,
        }
    }
}

/// What was made.
#[derive(Debug, Clone, PartialEq)]
pub struct Rendered {
    /// The file written.
    pub path: PathBuf,
    /// Frames written (1 for a still).
    pub frames: usize,
    /// The window drawn, simulation time (s) (a still: its instant twice).
    pub window_s: (f64, f64),
    /// Frame size (pixels).
    pub size_px: (u32, u32),
}

fn refused<T>(message: String) -> Result<T, RenderError> {
    Err(RenderError::Refused(message))
}

/// Checks the frame size for `format`.
fn check_size(width_px: u32, height_px: u32, format: Format) -> Result<(), RenderError> {
    let (lo, hi) = SIZE_RANGE_PX;
    for (name, v) in [("--width", width_px), ("--height", height_px)] {
        if !(lo..=hi).contains(&v) {
            return refused(format!("{name} {v}: must be in [{lo}, {hi}] pixels"));
        }
        if format == Format::Mp4 && v % 2 == 1 {
            return refused(format!(
                "{name} {v}: an MP4 (H.264, yuv420p) needs even sizes: use {} or {}",
                v - 1,
                v + 1
            ));
        }
    }
    Ok(())
}

/// Checks that the output can be created: its folder exists and it is not a folder.
fn check_out(out: &Path) -> Result<(), RenderError> {
    if out.is_dir() {
        return refused(format!(
            "--out {}: is a folder; give a file name",
            out.display()
        ));
    }
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !parent.is_dir() {
        return refused(format!(
            "--out {}: the folder {} does not exist",
            out.display(),
            parent.display()
        ));
    }
    Ok(())
}

/// The time range every log covers (the intersection), refused when they share none.
fn common_range(logs: &[RunLog]) -> Result<(f64, f64), RenderError> {
    let lo = logs
        .iter()
        .map(|l| l.range_s.0)
        .fold(f64::NEG_INFINITY, f64::max);
    let hi = logs
        .iter()
        .map(|l| l.range_s.1)
        .fold(f64::INFINITY, f64::min);
    if lo > hi {
        return refused(format!("the logs share no time: {}", ranges(logs)));
    }
    Ok((lo, hi))
}

/// Each log's time range, for messages.
fn ranges(logs: &[RunLog]) -> String {
    logs.iter()
        .map(|l| {
            format!(
                "{} covers {:.3}..{:.3} s",
                l.path.display(),
                l.range_s.0,
                l.range_s.1
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Checks that `[from, to]` lies inside every log.
fn check_window(logs: &[RunLog], from_s: f64, to_s: f64) -> Result<(), RenderError> {
    if !(from_s.is_finite() && to_s.is_finite()) {
        return refused(format!("the window {from_s}..{to_s} s is not finite"));
    }
    if from_s >= to_s {
        return refused(format!("--from {from_s} s is not before --to {to_s} s"));
    }
    for log in logs {
        let (lo, hi) = log.range_s;
        if from_s < lo - TIME_SLACK_S || to_s > hi + TIME_SLACK_S {
            return refused(format!(
                "the window {from_s}..{to_s} s is outside the log's time range {lo:.3}..{hi:.3} s \
                 ({})",
                log.path.display()
            ));
        }
    }
    Ok(())
}

/// The views' extent for `logs` over `[from, to]`: one for all runs, so that two runs beside
/// each other are drawn at the same scale.
fn extent_of(logs: &[RunLog], from_s: f64, to_s: f64) -> Extent {
    // Two instants a second (24 to 240), so that a swinging payload stays in the picture.
    let samples = ((to_s - from_s) * 2.0).clamp(24.0, 240.0) as usize;
    let times: Vec<f64> = (0..samples)
        .map(|k| from_s + (to_s - from_s) * k as f64 / (samples - 1) as f64)
        .collect();
    logs.iter()
        .map(|l| Extent::of_run(l, &times))
        .reduce(|a, b| a.union(&b))
        .expect("at least one log")
}

fn read_logs(runs: &[&Path]) -> Result<Vec<RunLog>, RenderError> {
    if runs.is_empty() || runs.len() > 2 {
        return refused(format!("one or two runs are drawn, not {}", runs.len()));
    }
    let logs = runs
        .iter()
        .map(|r| RunLog::read(r))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(logs)
}

/// Draws one frame of `logs` at `t_s` into an RGB buffer of `size` pixels.
fn draw_rgb(
    logs: &[RunLog],
    t_s: f64,
    extent: &Extent,
    size: (u32, u32),
    rgb: &mut [u8],
) -> Result<(), RenderError> {
    let refs: Vec<&RunLog> = logs.iter().collect();
    let root = BitMapBackend::with_buffer(rgb, size).into_drawing_area();
    draw_frame(&root, &refs, t_s, extent)
        .and_then(|()| root.present().map_err(crate::study::report::DrawError::new))
        .map_err(|e| RenderError::Refused(format!("drawing the frame at {t_s:.3} s: {e}")))
}

fn font() -> Result<(), RenderError> {
    crate::study::report::ensure_font()
        .map(|_| ())
        .map_err(|e| RenderError::Refused(e.to_string()))
}

/// Renders a video of one run, or of two runs side by side (`runs`: run folders holding
/// `run.mcap`, or `.mcap` files), into `out` (`.mp4` or `.gif`, by its extension), calling
/// `progress(done, total)` after each frame.
///
/// The window is checked against every log (refused, naming the log's range, when outside);
/// the video has `round((to - from) * fps)` frames, frame k at `from + k / fps`.
pub fn render_video(
    runs: &[&Path],
    out: &Path,
    options: &VideoOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Rendered, RenderError> {
    let format = Format::of(out)?;
    if format == Format::Png {
        return refused(format!(
            "--out {}: a .png is a still: give --still T (a video is .mp4 or .gif)",
            out.display()
        ));
    }
    check_size(options.width_px, options.height_px, format)?;
    if !(1..=MAX_FPS).contains(&options.fps) {
        return refused(format!("--fps {}: must be in [1, {MAX_FPS}]", options.fps));
    }
    check_out(out)?;
    font()?;
    let logs = read_logs(runs)?;
    let range = common_range(&logs)?;
    let from_s = options.from_s.unwrap_or(range.0);
    let to_s = options.to_s.unwrap_or(range.1);
    check_window(&logs, from_s, to_s)?;
    let n_frames = ((to_s - from_s) * options.fps as f64).round() as usize;
    if n_frames == 0 {
        return refused(format!(
            "the window {from_s}..{to_s} s is shorter than one frame at {} fps",
            options.fps
        ));
    }
    let extent = extent_of(&logs, from_s, to_s);
    let size = (options.width_px, options.height_px);
    let fps = options.fps as f64;
    let mut frame =
        |k: usize, rgb: &mut [u8]| draw_rgb(&logs, from_s + k as f64 / fps, &extent, size, rgb);
    encode::encode(
        out,
        format,
        size,
        options.fps,
        n_frames,
        &mut frame,
        &mut |k| progress(k, n_frames),
    )?;
    Ok(Rendered {
        path: out.to_path_buf(),
        frames: n_frames,
        window_s: (from_s, to_s),
        size_px: size,
    })
}

/// Renders one frame of one or two runs at `t_s` into the PNG `out` (written beside it and
/// renamed into place). No ffmpeg is needed.
pub fn render_still(
    runs: &[&Path],
    t_s: f64,
    out: &Path,
    size_px: (u32, u32),
) -> Result<Rendered, RenderError> {
    if Format::of(out)? != Format::Png {
        return refused(format!(
            "--out {}: a still (--still) is a .png",
            out.display()
        ));
    }
    check_size(size_px.0, size_px.1, Format::Png)?;
    check_out(out)?;
    font()?;
    let logs = read_logs(runs)?;
    for log in &logs {
        let (lo, hi) = log.range_s;
        if !(t_s.is_finite() && t_s >= lo - TIME_SLACK_S && t_s <= hi + TIME_SLACK_S) {
            return refused(format!(
                "--still {t_s}: outside the log's time range {lo:.3}..{hi:.3} s ({})",
                log.path.display()
            ));
        }
    }
    let extent = extent_of(&logs, t_s, t_s);
    let name = out
        .file_name()
        .map_or("still".into(), |n| n.to_string_lossy().into_owned());
    // The bitmap backend picks the format by the extension: the hidden file ends in .png.
    let partial = out.with_file_name(format!(".{name}.partial.png"));
    let result = (|| {
        let refs: Vec<&RunLog> = logs.iter().collect();
        let root = BitMapBackend::new(&partial, size_px).into_drawing_area();
        draw_frame(&root, &refs, t_s, &extent).map_err(|e| RenderError::Refused(e.to_string()))?;
        root.present().map_err(|e| RenderError::Output {
            path: out.to_path_buf(),
            message: e.to_string(),
        })?;
        drop(root);
        std::fs::rename(&partial, out).map_err(|e| RenderError::Output {
            path: out.to_path_buf(),
            message: format!("cannot rename into place: {e}"),
        })
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    result?;
    Ok(Rendered {
        path: out.to_path_buf(),
        frames: 1,
        window_s: (t_s, t_s),
        size_px,
    })
}
