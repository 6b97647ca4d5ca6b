//! The crate's error type.

use std::fmt;

pub use pacc_check::RangeError;

/// Why an input or a configuration value was rejected.
///
/// Every variant names the offending field and, where it applies, the value and the allowed
/// range, so that the message alone identifies the problem.
#[derive(Debug, Clone, PartialEq)]
pub enum MetricsError {
    /// A value that must be finite is NaN or infinite.
    NonFinite {
        /// Field name, with the component index for vectors (for example `"com_w[2]"`).
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A finite value lies outside its allowed range.
    OutOfRange(RangeError),
    /// More points were given than a fixed-capacity container holds.
    TooManyPoints {
        /// Field name.
        field: &'static str,
        /// Number of points given.
        count: usize,
        /// Maximum number of points accepted.
        max: usize,
    },
    /// A sample's time is not later than the previous sample's time.
    TimeNotIncreasing {
        /// Time of the previous accepted sample, in seconds.
        previous_s: f64,
        /// Time of the rejected sample, in seconds.
        time_s: f64,
    },
    /// A statistic over repetitions was requested but no repetition has a defined value.
    NoDefinedValues {
        /// Name of the quantity.
        field: &'static str,
        /// Number of values given, all undefined.
        count: usize,
    },
}

impl fmt::Display for MetricsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite { field, value } => {
                write!(
                    f,
                    "{field} = {value} is not finite (allowed: a finite number)"
                )
            }
            Self::OutOfRange(e) => e.fmt(f),
            Self::TooManyPoints { field, count, max } => {
                write!(f, "{field} has {count} points (allowed: at most {max})")
            }
            Self::TimeNotIncreasing { previous_s, time_s } => write!(
                f,
                "time_s = {time_s} is not later than the previous sample's {previous_s} \
                 (allowed: strictly increasing)"
            ),
            Self::NoDefinedValues { field, count } => write!(
                f,
                "{field}: none of the {count} values is defined (allowed: at least one)"
            ),
        }
    }
}

impl std::error::Error for MetricsError {}

/// Rejects a non-finite `value` named `field`.
pub(crate) fn ensure_finite(field: &'static str, value: f64) -> Result<f64, MetricsError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(MetricsError::NonFinite { field, value })
    }
}

/// Rejects a vector with a non-finite component; `fields` names each component.
pub(crate) fn ensure_finite_vec<const N: usize>(
    fields: [&'static str; N],
    value: [f64; N],
) -> Result<[f64; N], MetricsError> {
    for (field, component) in fields.into_iter().zip(value) {
        ensure_finite(field, component)?;
    }
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_field_value_and_range() {
        let e = MetricsError::OutOfRange(RangeError {
            field: "robot_mass_kg",
            value: -1.0,
            allowed: "> 0",
        });
        assert_eq!(
            e.to_string(),
            "`robot_mass_kg` = -1 is out of range (allowed: > 0)"
        );
        let e = MetricsError::NonFinite {
            field: "com_w[2]",
            value: f64::NAN,
        };
        assert_eq!(
            e.to_string(),
            "com_w[2] = NaN is not finite (allowed: a finite number)"
        );
    }

    #[test]
    fn finite_vector_check_names_the_component() {
        let err = ensure_finite_vec(["v[0]", "v[1]"], [0.0, f64::INFINITY]).unwrap_err();
        assert_eq!(
            err,
            MetricsError::NonFinite {
                field: "v[1]",
                value: f64::INFINITY
            }
        );
        assert!(ensure_finite_vec(["v[0]", "v[1]"], [0.0, 1.0]).is_ok());
    }
}
