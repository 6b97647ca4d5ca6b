//! The vocabulary of checked input: a key's error ([`KeyError`]) and the values a key accepts
//! ([`Allowed`], the libraries' own), shared by the scenario file, its events and the
//! `[controller]` table, so that every range reads and is checked one way.

use std::fmt;

use pacc_check::SettingError;
pub use pacc_check::{show_number, Allowed};

/// A problem with one key of a scenario or study file: the dotted key (empty when the problem
/// is not at one key) and what is wrong with its value.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeyError {
    /// Dotted key, e.g. `controller.support.margin_m`.
    pub key: String,
    /// The problem and the allowed values.
    pub message: String,
}

impl KeyError {
    /// The problem `message` at `key`.
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for KeyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.key.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "`{}`: {}", self.key, self.message)
        }
    }
}

impl std::error::Error for KeyError {}

/// Checks that `v` lies in `[lo, hi]` (`(lo, hi]` with `lo_open`); the error names `key`.
pub(crate) fn range(key: &str, v: f64, lo: f64, hi: f64, lo_open: bool) -> Result<(), KeyError> {
    let allowed = if lo_open {
        Allowed::AboveUpTo(lo, hi)
    } else {
        Allowed::Closed(lo, hi)
    };
    check(key, v, allowed).map(|_| ())
}

/// `v` if `allowed`, else an error naming `key` and the allowed values.
pub fn check(key: &str, v: f64, allowed: Allowed) -> Result<f64, KeyError> {
    if allowed.contains(v) {
        Ok(v)
    } else {
        Err(out_of_range(key, v, allowed))
    }
}

fn out_of_range(key: &str, v: f64, allowed: Allowed) -> KeyError {
    KeyError::new(
        key,
        format!("value {v} is out of range, expected {}", allowed.text()),
    )
}

/// A library setting's error as the error at key `table.key` of the file.
pub fn setting_error(table: &str, e: SettingError) -> KeyError {
    out_of_range(
        &format!("{table}.{}", e.key_with_index()),
        e.value,
        e.allowed,
    )
}
