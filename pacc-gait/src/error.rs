//! The crate's error type.

use core::fmt;

pub use pacc_check::RangeError;

use crate::Leg;

/// Why a gait, foothold or swing parameter was rejected.
///
/// Every variant names the offending field, its value and what would have
/// been accepted.
#[derive(Clone, Debug, PartialEq)]
pub enum GaitError {
    /// A scalar parameter is outside its allowed range (or not finite).
    OutOfRange(RangeError),
    /// A setting of [`FootholdParams`](crate::FootholdParams) outside its allowed values.
    Setting(pacc_check::SettingError),
    /// The per-leg phase offsets do not have one entry per leg.
    OffsetCount {
        /// Number of offsets given.
        count: usize,
    },
    /// One leg's phase offset is outside `[0, 1)` or not finite.
    OffsetOutOfRange {
        /// The leg whose offset was rejected.
        leg: Leg,
        /// The rejected offset (fraction of a cycle).
        value: f64,
    },
    /// The required minimum number of stance feet is not in `1..=4`.
    MinStanceFeetOutOfRange {
        /// The rejected requirement.
        value: usize,
    },
    /// The schedule would leave fewer feet on the ground than the gait requires
    /// (for a crawl: three).
    TooFewStanceFeet {
        /// Feet in stance the gait requires at all times.
        required: usize,
        /// Fewest feet in stance that the schedule produces.
        found: usize,
        /// A cycle phase (fraction of a cycle, offsets' clock) where that happens.
        at_cycle_phase: f64,
        /// The duty factor of the rejected gait.
        duty_factor: f64,
    },
    /// A lift-off sequence names no leg, a leg twice, or not every leg.
    InvalidSequence {
        /// What is wrong with it.
        reason: &'static str,
    },
    /// [`GaitParams::from_name`](crate::GaitParams::from_name) got a name that
    /// is not in the gait table.
    UnknownGait {
        /// The name that was looked up.
        name: String,
    },
}

impl fmt::Display for GaitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GaitError::OutOfRange(e) => e.fmt(f),
            GaitError::Setting(e) => e.fmt(f),
            GaitError::OffsetCount { count } => write!(
                f,
                "phase_offsets has {count} entries, expected 4 (FL, FR, RL, RR)"
            ),
            GaitError::OffsetOutOfRange { leg, value } => write!(
                f,
                "phase_offsets[{leg}] = {value} is outside the allowed range [0, 1)"
            ),
            GaitError::MinStanceFeetOutOfRange { value } => write!(
                f,
                "min_stance_feet = {value} is outside the allowed range 1..=4"
            ),
            GaitError::TooFewStanceFeet {
                required,
                found,
                at_cycle_phase,
                duty_factor,
            } => write!(
                f,
                "the gait needs at least {required} feet in stance, but with duty_factor = \
                 {duty_factor} and these phase_offsets only {found} are down at cycle phase \
                 {at_cycle_phase:.4} (raise duty_factor or spread the lift-offs further apart)"
            ),
            GaitError::InvalidSequence { reason } => {
                write!(f, "invalid lift-off sequence: {reason}")
            }
            GaitError::UnknownGait { name } => {
                write!(f, "unknown gait name {name:?}; expected one of ")?;
                crate::table::write_gait_names(f)
            }
        }
    }
}

impl From<RangeError> for GaitError {
    fn from(e: RangeError) -> Self {
        GaitError::OutOfRange(e)
    }
}

impl std::error::Error for GaitError {}

/// `Ok(value)` if `value` is finite and strictly positive.
pub(crate) fn require_positive(field: &'static str, value: f64) -> Result<f64, GaitError> {
    Ok(pacc_check::positive(field, value)?)
}

/// `Ok(value)` if `value` is finite and non-negative.
pub(crate) fn require_non_negative(field: &'static str, value: f64) -> Result<f64, GaitError> {
    Ok(pacc_check::non_negative(field, value)?)
}

/// `Ok(value)` if `value` is finite.
pub(crate) fn require_finite(field: &'static str, value: f64) -> Result<f64, GaitError> {
    Ok(pacc_check::finite(field, value)?)
}
