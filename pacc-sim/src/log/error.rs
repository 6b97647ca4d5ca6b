//! Errors of the run log.

use std::fmt;
use std::path::PathBuf;

/// Why creating, writing or finishing a run log failed.
#[derive(Debug)]
pub enum LogError {
    /// The output file could not be created or flushed.
    Io {
        /// Path of the log file.
        path: PathBuf,
        /// What was being done.
        action: &'static str,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The MCAP writer reported an error.
    Mcap {
        /// Path of the log file.
        path: PathBuf,
        /// What was being written.
        action: &'static str,
        /// Underlying error.
        source: mcap::McapError,
    },
    /// A message could not be encoded (JSON or protobuf).
    Encode {
        /// Channel of the message.
        topic: &'static str,
        /// Underlying error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The live-view server could not start.
    Live {
        /// The host served on (the loopback address).
        host: &'static str,
        /// Port asked for.
        port: u16,
        /// What the server reported.
        message: String,
    },
    /// A logging option is out of range.
    InvalidOption {
        /// Option name.
        field: &'static str,
        /// Value given.
        value: String,
        /// Allowed range.
        allowed: &'static str,
    },
    /// A frame field is out of range (the frame is not logged).
    InvalidFrame {
        /// Field name.
        field: &'static str,
        /// Value given.
        value: String,
        /// Allowed range.
        allowed: &'static str,
    },
}

impl fmt::Display for LogError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LogError::Io {
                path,
                action,
                source,
            } => write!(f, "run log {}: {action}: {source}", path.display()),
            LogError::Mcap {
                path,
                action,
                source,
            } => write!(f, "run log {}: {action}: {source}", path.display()),
            LogError::Encode { topic, source } => {
                write!(f, "run log: cannot encode a {topic} message: {source}")
            }
            LogError::Live {
                host,
                port,
                message,
            } => write!(f, "live view: cannot serve on {host}:{port}: {message}"),
            LogError::InvalidOption {
                field,
                value,
                allowed,
            } => write!(
                f,
                "run log option `{field}` = {value} is out of range (allowed: {allowed})"
            ),
            LogError::InvalidFrame {
                field,
                value,
                allowed,
            } => write!(
                f,
                "run log frame field `{field}` = {value} is out of range (allowed: {allowed})"
            ),
        }
    }
}

impl std::error::Error for LogError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            LogError::Io { source, .. } => Some(source),
            LogError::Mcap { source, .. } => Some(source),
            LogError::Encode { source, .. } => Some(source.as_ref()),
            LogError::Live { .. }
            | LogError::InvalidOption { .. }
            | LogError::InvalidFrame { .. } => None,
        }
    }
}
