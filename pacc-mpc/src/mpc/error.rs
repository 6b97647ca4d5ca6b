//! The MPC's errors: a rejected configuration and a rejected input.

use std::fmt;

pub use pacc_check::RangeError;

/// `value` of `field` checked against its allowed range (`allowed` in words).
pub(crate) fn check_range(
    field: &'static str,
    value: f64,
    allowed: &'static str,
    ok: impl Fn(f64) -> bool,
) -> Result<(), MpcConfigError> {
    pacc_check::check(field, value, allowed, ok)
        .map(|_| ())
        .map_err(MpcConfigError::OutOfRange)
}

/// A rejected [`super::SrbdParams`] or [`super::MpcConfig`].
#[derive(Debug, Clone, PartialEq)]
pub enum MpcConfigError {
    /// A scalar parameter is outside its allowed range (or not finite).
    OutOfRange(RangeError),
    /// A setting outside its allowed values.
    Setting(pacc_check::SettingError),
    /// `srbd.inertia_b_kgm2` is not symmetric.
    InertiaNotSymmetric {
        /// Largest |I_ij - I_ji| \[kg m^2\].
        max_asymmetry: f64,
    },
    /// `srbd.inertia_b_kgm2` is not positive definite (or not finite).
    InertiaNotPositiveDefinite {
        /// Smallest eigenvalue \[kg m^2\] (NaN if the matrix is not finite).
        min_eigenvalue: f64,
    },
    /// Clarabel rejected the problem set-up (a defect of this module, not of the input).
    SolverSetup(String),
}

impl fmt::Display for MpcConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::OutOfRange(e) => write!(f, "MPC config: {e}"),
            Self::Setting(e) => write!(f, "MPC config: {e}"),
            Self::InertiaNotSymmetric { max_asymmetry } => write!(
                f,
                "MPC config: srbd.inertia_b_kgm2 is not symmetric (max |I_ij - I_ji| = {max_asymmetry} kg m^2)"
            ),
            Self::InertiaNotPositiveDefinite { min_eigenvalue } => write!(
                f,
                "MPC config: srbd.inertia_b_kgm2 must be positive definite (smallest eigenvalue {min_eigenvalue} kg m^2, allowed > 0)"
            ),
            Self::SolverSetup(msg) => write!(f, "MPC config: the QP solver rejected the set-up: {msg}"),
        }
    }
}

impl std::error::Error for MpcConfigError {}

impl From<pacc_check::SettingError> for MpcConfigError {
    fn from(e: pacc_check::SettingError) -> Self {
        Self::Setting(e)
    }
}

/// A rejected [`crate::mpc::MpcInput`]. The MPC state is unchanged.
#[derive(Debug, Clone, PartialEq)]
pub enum MpcInputError {
    /// A vector or scalar field holds NaN or infinity.
    NonFinite {
        /// Name of the field.
        field: &'static str,
    },
    /// A planned foot position holds NaN or infinity.
    NonFiniteFoot {
        /// Horizon step.
        step: usize,
        /// Leg index (FL, FR, RL, RR).
        leg: usize,
    },
    /// A per-step slice is shorter than the horizon.
    PlanTooShort {
        /// Name of the field.
        field: &'static str,
        /// Its length.
        len: usize,
        /// The horizon length (minimum length).
        required: usize,
    },
}

impl fmt::Display for MpcInputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite { field } => {
                write!(f, "MPC input: {field} is not finite (NaN or infinite)")
            }
            Self::NonFiniteFoot { step, leg } => write!(
                f,
                "MPC input: foot_pos_w_m[{step}][{leg}] is not finite (NaN or infinite)"
            ),
            Self::PlanTooShort {
                field,
                len,
                required,
            } => write!(
                f,
                "MPC input: {field} has {len} steps, the horizon needs at least {required}"
            ),
        }
    }
}

impl std::error::Error for MpcInputError {}
