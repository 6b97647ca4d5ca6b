//! The TrueType font of the figures' text, found at run time so the build links no font library.
//!
//! Search order: the file named by `PACC_REPORT_FONT`, then DejaVu Sans, Liberation Sans or
//! FreeSans at the usual Linux locations (Debian: package `fonts-dejavu-core`), then Arial on
//! macOS. The font is registered with plotters as `sans-serif` for the PNG files; in the SVG
//! files the text is replaced by the same font's glyph outlines (`svg_text`), so that every
//! viewer shows the same glyphs.

use crate::study::error::StudyError;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Environment variable naming a `.ttf`/`.otf` file to use instead of the search.
pub const FONT_ENV: &str = "PACC_REPORT_FONT";

const CANDIDATES: [&str; 7] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/truetype/freefont/FreeSans.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
    "/Library/Fonts/Arial.ttf",
];

/// Why the figures have no font.
#[derive(Debug)]
pub enum FontError {
    /// [`FONT_ENV`] names something that is not a file.
    NotAFile {
        /// The path it names.
        path: PathBuf,
    },
    /// No file of the search was found.
    NotFound,
    /// The font file could not be read.
    Read {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file is not a TrueType font plotters can use.
    NotUsable {
        /// The file.
        path: PathBuf,
    },
}

impl std::fmt::Display for FontError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FontError::NotAFile { path } => {
                write!(f, "{FONT_ENV}={} is not a file", path.display())
            }
            FontError::NotFound => write!(
                f,
                "no TrueType font found (tried {}); install one (Debian: apt-get install \
                 fonts-dejavu-core) or set {FONT_ENV} to a .ttf file",
                CANDIDATES.join(", ")
            ),
            FontError::Read { path, source } => write!(f, "{}: {source}", path.display()),
            FontError::NotUsable { path } => {
                write!(f, "{}: not a usable TrueType font", path.display())
            }
        }
    }
}

impl std::error::Error for FontError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            FontError::Read { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// The font file that the figures use, or why there is none.
pub fn font_path() -> Result<PathBuf, FontError> {
    if let Some(p) = std::env::var_os(FONT_ENV) {
        let p = PathBuf::from(p);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(FontError::NotAFile { path: p })
        };
    }
    CANDIDATES
        .iter()
        .map(Path::new)
        .find(|p| p.is_file())
        .map(Path::to_path_buf)
        .ok_or(FontError::NotFound)
}

/// Registers the font once per process (the bytes live for the rest of the process) and
/// returns its bytes.
pub fn ensure_font() -> Result<&'static [u8], StudyError> {
    static REGISTERED: OnceLock<Result<&'static [u8], FontError>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            let path = font_path()?;
            let bytes = match std::fs::read(&path) {
                Ok(bytes) => bytes,
                Err(source) => return Err(FontError::Read { path, source }),
            };
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, bytes)
                .map_err(|_| FontError::NotUsable { path })?;
            Ok(bytes)
        })
        .as_ref()
        .copied()
        .map_err(|e| StudyError::Report {
            what: "font".into(),
            message: e.to_string(),
        })
}
