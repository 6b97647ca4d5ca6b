//! The study's error type.

use std::fmt;
use std::path::PathBuf;

/// Why a study command cannot go on. Every variant names the file or folder concerned.
#[derive(Debug)]
pub enum StudyError {
    /// The study file is wrong: `key` (dotted, empty for the whole file) and what is allowed.
    File {
        /// The study file (or a label for inline text).
        file: String,
        /// Dotted key path, e.g. `payloads_kg[2]` or `base.command.forward_mps`.
        key: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// An output folder cannot be used (it holds another study, or is not a study folder).
    Folder {
        /// The folder.
        dir: PathBuf,
        /// Why it is refused.
        message: String,
    },
    /// Another process is writing into the output folder (the message names it).
    Locked(String),
    /// `--shard` (or the Slurm array variables) is malformed or out of range.
    Shard {
        /// The value as given.
        value: String,
        /// What is allowed.
        message: String,
    },
    /// Reading or writing a file failed.
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A figure could not be drawn or a log could not be read.
    Report {
        /// The figure or file concerned.
        what: String,
        /// The reason.
        message: String,
    },
}

impl StudyError {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> StudyError {
        StudyError::Io {
            path: path.into(),
            source,
        }
    }
}

impl fmt::Display for StudyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StudyError::File { file, key, message } if key.is_empty() => {
                write!(f, "{file}: {message}")
            }
            StudyError::File { file, key, message } => write!(f, "{file}: `{key}`: {message}"),
            StudyError::Folder { dir, message } => write!(f, "{}: {message}", dir.display()),
            StudyError::Locked(message) => write!(f, "{message}"),
            StudyError::Shard { value, message } => write!(f, "shard {value:?}: {message}"),
            StudyError::Io { path, source } => write!(f, "{}: {source}", path.display()),
            StudyError::Report { what, message } => write!(f, "report: {what}: {message}"),
        }
    }
}

impl std::error::Error for StudyError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            StudyError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}
