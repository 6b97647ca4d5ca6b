//! The vocabulary of checked input: a key's error ([`KeyError`]) and the values a key accepts
//! ([`Allowed`]), shared by the scenario file, its events and the `[controller]` table, so
//! that every range reads and is checked one way.

use std::fmt;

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
    allowed.check(key, v).map(|_| ())
}

/// The values a key accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Allowed {
    /// `[lo, hi]`.
    Closed(f64, f64),
    /// `(lo, hi]`.
    AboveUpTo(f64, f64),
    /// `[lo, hi)`.
    FromBelow(f64, f64),
    /// `(lo, hi)`.
    Open(f64, f64),
    /// Every value of the key's type; the text lists them (`bool`, names).
    Any(&'static str),
}

impl Allowed {
    /// `v` is finite and allowed.
    pub fn contains(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Allowed::Closed(lo, hi) => v >= lo && v <= hi,
                Allowed::AboveUpTo(lo, hi) => v > lo && v <= hi,
                Allowed::FromBelow(lo, hi) => v >= lo && v < hi,
                Allowed::Open(lo, hi) => v > lo && v < hi,
                Allowed::Any(_) => true,
            }
    }

    /// The range in interval notation (`[1, 100]`, `(0, 1]`), or the listed values.
    pub fn text(self) -> String {
        let n = show_number;
        match self {
            Allowed::Closed(lo, hi) => format!("[{}, {}]", n(lo), n(hi)),
            Allowed::AboveUpTo(lo, hi) => format!("({}, {}]", n(lo), n(hi)),
            Allowed::FromBelow(lo, hi) => format!("[{}, {})", n(lo), n(hi)),
            Allowed::Open(lo, hi) => format!("({}, {})", n(lo), n(hi)),
            Allowed::Any(text) => text.to_string(),
        }
    }

    /// `v` if allowed, else an error naming `key` and the allowed values.
    pub fn check(self, key: &str, v: f64) -> Result<f64, KeyError> {
        if self.contains(v) {
            Ok(v)
        } else {
            Err(KeyError::new(
                key,
                format!("value {v} is out of range, expected {}", self.text()),
            ))
        }
    }
}

/// A number as the error messages and the README write it (exponent form outside [1e-3, 1e5)).
pub(crate) fn show_number(f: f64) -> String {
    if f != 0.0 && (f.abs() < 1e-3 || f.abs() >= 1e5) {
        format!("{f:e}")
    } else {
        format!("{f}")
    }
}
