//! The out-of-range error and the value checks shared by the project's crates.
//!
//! A rejected number is reported as a [`RangeError`]: the field's name (with the component
//! index for vectors, e.g. `"hip_pos_b_m[2]"`), the value and the allowed range in words. The
//! checks here return the value when it is accepted, so that validation reads as assignment:
//!
//! ```
//! use pacc_check::{in_range, positive, RangeError};
//!
//! let duty = in_range("duty_factor", 0.8, 0.0, 1.0, "[0, 1]")?;
//! assert_eq!(duty, 0.8);
//! let e = positive("mass_kg", -1.0).unwrap_err();
//! assert_eq!(e.to_string(), "`mass_kg` = -1 is out of range (allowed: > 0)");
//! assert!(positive("mass_kg", f64::NAN).is_err()); // NaN is never in range
//! # Ok::<(), RangeError>(())
//! ```

use std::fmt;

#[cfg(feature = "serde")]
pub mod fixed_array;
pub mod names;
pub mod settings;

pub use settings::{check_setting, show_number, Allowed, Setting, SettingError, SettingValue};

/// Gravity the controller, the gait planner and the metrics assume, m/s^2, acting along -z of
/// the world frame. A simulation whose model has another gravity is refused rather than
/// measured with this one (`pacc_sim`'s plant checks it).
pub const GRAVITY_MPS2: f64 = 9.81;

/// A number outside its allowed range (or not finite).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeError {
    /// Name of the field or argument (with the index for vector components).
    pub field: &'static str,
    /// The rejected value.
    pub value: f64,
    /// The allowed range, in words (e.g. `"(0, 1)"`, `"> 0"`, `"a finite number"`).
    pub allowed: &'static str,
}

impl RangeError {
    /// The error for `field = value`, allowed `allowed`.
    pub const fn new(field: &'static str, value: f64, allowed: &'static str) -> Self {
        RangeError {
            field,
            value,
            allowed,
        }
    }
}

impl fmt::Display for RangeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "`{}` = {} is out of range (allowed: {})",
            self.field, self.value, self.allowed
        )
    }
}

impl std::error::Error for RangeError {}

/// `value` when it is finite and `ok(value)` holds, else the error naming `field` and
/// `allowed`.
pub fn check(
    field: &'static str,
    value: f64,
    allowed: &'static str,
    ok: impl Fn(f64) -> bool,
) -> Result<f64, RangeError> {
    if value.is_finite() && ok(value) {
        Ok(value)
    } else {
        Err(RangeError::new(field, value, allowed))
    }
}

/// `value` when finite.
pub fn finite(field: &'static str, value: f64) -> Result<f64, RangeError> {
    check(field, value, "a finite number", |_| true)
}

/// `value` when finite and `> 0`.
pub fn positive(field: &'static str, value: f64) -> Result<f64, RangeError> {
    check(field, value, "> 0", |v| v > 0.0)
}

/// `value` when finite and `>= 0`.
pub fn non_negative(field: &'static str, value: f64) -> Result<f64, RangeError> {
    check(field, value, ">= 0", |v| v >= 0.0)
}

/// `value` when finite and in `[lo, hi]`; `allowed` says so in words (e.g. `"[0, 1]"`).
pub fn in_range(
    field: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    allowed: &'static str,
) -> Result<f64, RangeError> {
    check(field, value, allowed, |v| (lo..=hi).contains(&v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_accept_their_range_and_reject_the_rest() {
        assert_eq!(finite("x", 1.5), Ok(1.5));
        assert!(finite("x", f64::INFINITY).is_err());
        assert_eq!(positive("x", 1e-300), Ok(1e-300));
        assert!(positive("x", 0.0).is_err());
        assert_eq!(non_negative("x", 0.0), Ok(0.0));
        assert!(non_negative("x", -0.0 - 1e-300).is_err());
        assert_eq!(in_range("x", 1.0, 0.0, 1.0, "[0, 1]"), Ok(1.0));
        let e = in_range("duty_factor", 1.2, 0.0, 1.0, "(0, 1)").unwrap_err();
        assert_eq!(e, RangeError::new("duty_factor", 1.2, "(0, 1)"));
        assert_eq!(
            e.to_string(),
            "`duty_factor` = 1.2 is out of range (allowed: (0, 1))"
        );
        assert!(in_range("x", f64::NAN, 0.0, 1.0, "[0, 1]").is_err());
    }
}
