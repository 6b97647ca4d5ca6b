//! Video files through the system's `ffmpeg`: raw RGB frames (`-f rawvideo -pix_fmt rgb24`)
//! are written to its standard input; H.264 in MP4 (yuv420p, so even sizes), or GIF with a
//! palette made from a few of the video's own frames.
//!
//! ffmpeg writes a hidden file beside the output (`.<name>.partial`), renamed to the output's
//! name once ffmpeg has finished without an error: a failing or interrupted encoding never
//! leaves a half-written file under the final name (the hidden file is removed on every error;
//! only a process stopped by a signal (Ctrl-C, `kill`) leaves it, and the next render of that
//! name replaces it).

use super::RenderError;
use std::ffi::OsString;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

/// Environment variable naming the ffmpeg program [default: `ffmpeg` on the PATH].
pub const FFMPEG_ENV: &str = "PACC_FFMPEG";

/// How to install ffmpeg, for messages.
pub const FFMPEG_INSTALL: &str = "install it (Debian/Ubuntu: apt-get install \
    --no-install-recommends ffmpeg, or bash scripts/setup.sh; macOS: brew install ffmpeg) or \
    set PACC_FFMPEG to its path";

/// An output format, chosen by the output's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `.mp4`: H.264, yuv420p.
    Mp4,
    /// `.gif`: 256 colours from a palette of the video's frames, looping.
    Gif,
    /// `.png`: one still (no ffmpeg).
    Png,
}

impl Format {
    /// The format of `path` by its extension (case-insensitive); refused for any other.
    pub fn of(path: &Path) -> Result<Format, RenderError> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        match ext.as_deref() {
            Some("mp4") => Ok(Format::Mp4),
            Some("gif") => Ok(Format::Gif),
            Some("png") => Ok(Format::Png),
            other => Err(RenderError::Refused(format!(
                "--out {}: {}: a video is .mp4 (H.264) or .gif, a still (--still) is .png",
                path.display(),
                match other {
                    Some(e) => format!("unknown extension `.{e}`"),
                    None => "no extension".into(),
                }
            ))),
        }
    }
}

/// The ffmpeg program: `PACC_FFMPEG` or `ffmpeg`.
fn program() -> OsString {
    std::env::var_os(FFMPEG_ENV)
        .filter(|p| !p.is_empty())
        .unwrap_or_else(|| "ffmpeg".into())
}

/// A hidden file beside `out` (`.<name>.<suffix>`), removed when dropped unless kept.
struct Temp {
    path: PathBuf,
    keep: bool,
}

impl Temp {
    fn beside(out: &Path, suffix: &str) -> Temp {
        let name = out
            .file_name()
            .map_or("video".into(), |n| n.to_string_lossy().into_owned());
        Temp {
            path: out.with_file_name(format!(".{name}.{suffix}")),
            keep: false,
        }
    }
}

impl Drop for Temp {
    fn drop(&mut self) {
        if !self.keep {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// Why ffmpeg did not encode its input.
#[derive(Debug)]
enum FfmpegFailed {
    /// Waiting for it failed.
    Wait {
        /// The OS error.
        source: std::io::Error,
    },
    /// It exited with an error.
    Exit {
        /// The program.
        program: String,
        /// Its exit status.
        status: std::process::ExitStatus,
        /// The last lines of its standard error, joined by ` | ` (empty: none).
        tail: String,
    },
}

impl std::fmt::Display for FfmpegFailed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FfmpegFailed::Wait { source } => write!(f, "{source}"),
            FfmpegFailed::Exit {
                program,
                status,
                tail,
            } if tail.is_empty() => write!(f, "{program} failed ({status})"),
            FfmpegFailed::Exit {
                program,
                status,
                tail,
            } => write!(f, "{program} failed ({status}): {tail}"),
        }
    }
}

impl std::error::Error for FfmpegFailed {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            FfmpegFailed::Wait { source } => Some(source),
            FfmpegFailed::Exit { .. } => None,
        }
    }
}

/// A running ffmpeg fed with frames.
struct Ffmpeg {
    child: Child,
    stdin: Option<ChildStdin>,
    stderr: Option<std::thread::JoinHandle<String>>,
    program: OsString,
}

impl Ffmpeg {
    /// Starts ffmpeg reading raw RGB frames of `size` at `fps` from its standard input, with
    /// `args` after the input.
    fn start(size: (u32, u32), fps: u32, args: &[OsString]) -> Result<Ffmpeg, RenderError> {
        let program = program();
        let mut command = Command::new(&program);
        command
            .args(["-hide_banner", "-loglevel", "error", "-nostdin", "-y"])
            .args(["-f", "rawvideo", "-pix_fmt", "rgb24"])
            .arg("-video_size")
            .arg(format!("{}x{}", size.0, size.1))
            .arg("-framerate")
            .arg(fps.to_string())
            .args(["-i", "pipe:0"])
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        let mut child = command.spawn().map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                RenderError::FfmpegMissing {
                    program: program.to_string_lossy().into_owned(),
                }
            } else {
                RenderError::Refused(format!(
                    "{}: cannot start it: {e}",
                    program.to_string_lossy()
                ))
            }
        })?;
        let stdin = child.stdin.take();
        let mut err = child.stderr.take().expect("piped");
        let stderr = std::thread::spawn(move || {
            let mut s = String::new();
            let _ = err.read_to_string(&mut s);
            s
        });
        Ok(Ffmpeg {
            child,
            stdin,
            stderr: Some(stderr),
            program,
        })
    }

    /// Writes one frame; `false` when ffmpeg stopped reading (it failed: see [`Self::finish`]).
    fn write(&mut self, rgb: &[u8]) -> bool {
        self.stdin
            .as_mut()
            .is_some_and(|s| s.write_all(rgb).is_ok())
    }

    /// Closes the input and waits: `Err` with ffmpeg's own message when it failed.
    fn finish(mut self) -> Result<(), FfmpegFailed> {
        drop(self.stdin.take());
        let status = self
            .child
            .wait()
            .map_err(|source| FfmpegFailed::Wait { source })?;
        let log = self
            .stderr
            .take()
            .and_then(|h| h.join().ok())
            .unwrap_or_default();
        if status.success() {
            return Ok(());
        }
        let tail: Vec<&str> = log.lines().filter(|l| !l.trim().is_empty()).collect();
        let tail = tail[tail.len().saturating_sub(6)..].join(" | ");
        Err(FfmpegFailed::Exit {
            program: self.program.to_string_lossy().into_owned(),
            status,
            tail,
        })
    }

    /// Stops ffmpeg (after an error of ours).
    fn abort(mut self) {
        drop(self.stdin.take());
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The frame source: fills the RGB buffer (`width * height * 3` bytes, rows top down) with
/// frame `k`.
pub type FrameFn<'a> = dyn FnMut(usize, &mut [u8]) -> Result<(), RenderError> + 'a;

/// Encodes `n_frames` frames of `size` pixels at `fps` into `out` (`format` [`Format::Mp4`]
/// or [`Format::Gif`]), drawn by `frame`; `progress(k)` after each frame.
pub fn encode(
    out: &Path,
    format: Format,
    size: (u32, u32),
    fps: u32,
    n_frames: usize,
    frame: &mut FrameFn<'_>,
    progress: &mut dyn FnMut(usize),
) -> Result<(), RenderError> {
    let failed = |message: String| RenderError::Output {
        path: out.to_path_buf(),
        message,
    };
    let partial = Temp::beside(out, "partial");
    let mut buffer = vec![0u8; size.0 as usize * size.1 as usize * 3];
    let mut args: Vec<OsString> = Vec::new();
    let _palette = match format {
        Format::Mp4 => {
            for a in [
                "-an",
                "-c:v",
                "libx264",
                "-preset",
                "veryfast",
                "-crf",
                "20",
                "-pix_fmt",
                "yuv420p",
                "-movflags",
                "+faststart",
                "-f",
                "mp4",
            ] {
                args.push(a.into());
            }
            None
        }
        Format::Gif => {
            // The palette from up to 8 frames spread over the video: the drawing's colours are
            // the same in every frame, so a few frames hold them all.
            let palette = Temp::beside(out, "palette.png");
            let samples: Vec<usize> = {
                let k = n_frames.min(8);
                let mut s: Vec<usize> = (0..k)
                    .map(|i| i * (n_frames - 1) / (k - 1).max(1))
                    .collect();
                s.dedup();
                s
            };
            let mut ff = Ffmpeg::start(
                size,
                fps,
                &[
                    "-vf".into(),
                    "palettegen=stats_mode=full".into(),
                    "-frames:v".into(),
                    "1".into(),
                    "-update".into(),
                    "1".into(),
                    "-f".into(),
                    "image2".into(),
                    palette.path.clone().into(),
                ],
            )?;
            for &k in &samples {
                if let Err(err) = frame(k, &mut buffer) {
                    ff.abort();
                    return Err(err);
                }
                if !ff.write(&buffer) {
                    break;
                }
            }
            ff.finish().map_err(|e| failed(format!("palette: {e}")))?;
            args.push("-i".into());
            args.push(palette.path.clone().into());
            for a in [
                "-lavfi",
                "[0:v][1:v]paletteuse=dither=bayer:bayer_scale=3",
                "-loop",
                "0",
                "-f",
                "gif",
            ] {
                args.push(a.into());
            }
            Some(palette)
        }
        Format::Png => unreachable!("a still is not encoded by ffmpeg"),
    };
    args.push(partial.path.clone().into());
    let mut ff = Ffmpeg::start(size, fps, &args)?;
    for k in 0..n_frames {
        if let Err(err) = frame(k, &mut buffer) {
            ff.abort();
            return Err(err);
        }
        if !ff.write(&buffer) {
            break;
        }
        progress(k + 1);
    }
    ff.finish().map_err(|e| failed(e.to_string()))?;
    if !std::fs::metadata(&partial.path).is_ok_and(|m| m.is_file() && m.len() > 0) {
        return Err(failed(format!(
            "{} reported success but wrote no file",
            program().to_string_lossy()
        )));
    }
    let mut partial = partial;
    std::fs::rename(&partial.path, out)
        .map_err(|e| failed(format!("cannot rename into place: {e}")))?;
    partial.keep = true;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_by_extension() {
        assert_eq!(Format::of(Path::new("a/run.mp4")).unwrap(), Format::Mp4);
        assert_eq!(Format::of(Path::new("run.GIF")).unwrap(), Format::Gif);
        assert_eq!(Format::of(Path::new("x.png")).unwrap(), Format::Png);
        for bad in ["run.avi", "run"] {
            let RenderError::Refused(m) = Format::of(Path::new(bad)).unwrap_err() else {
                panic!("{bad}")
            };
            assert!(m.contains(".mp4") && m.contains(bad), "{m}");
        }
    }
}
