//! The controller's error type.

use std::fmt;

use pacc_gait::GaitError;

use crate::arm::ArmParamError;
use crate::leg::LegParamError;
use crate::mpc::{MpcConfigError, MpcInputError};
use pacc_check::RangeError;

/// Why the controller could not be built or could not compute torques.
#[derive(Debug, Clone, PartialEq)]
pub enum ControllerError {
    /// A robot or controller parameter is outside its allowed range.
    InvalidParam(RangeError),
    /// A setting outside its allowed values.
    Setting(pacc_check::SettingError),
    /// The leg parameters were rejected.
    Leg(LegParamError),
    /// The arm parameters were rejected.
    Arm(ArmParamError),
    /// The gait, foothold or swing parameters were rejected.
    Gait(GaitError),
    /// The MPC configuration or the rigid-body parameters were rejected.
    Mpc(MpcConfigError),
    /// A field of the [`crate::RobotState`] is NaN or infinite.
    NonFiniteState {
        /// Name of the field, e.g. `"joint_q_rad"`.
        field: &'static str,
        /// Index of the offending component.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A field of the [`crate::Command`] is NaN or infinite.
    NonFiniteCommand {
        /// Name of the field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// The time step passed to [`crate::Controller::tick`] is not positive and finite.
    InvalidTimeStep {
        /// The rejected value, s.
        dt_s: f64,
    },
    /// The MPC's normal-force cap times the fewest feet the gait stands on is below the
    /// robot's weight: raise `mpc.forces.max_normal_n` (e.g. with [`crate::ControllerConfig::for_robot`]).
    CannotCarryWeight {
        /// m g of the robot, N.
        weight_n: f64,
        /// Fewest feet in stance of the gait.
        min_stance_feet: usize,
        /// The per-foot cap, N.
        f_max_n: f64,
    },
    /// The MPC rejected its input (a defect: the controller validates the state first).
    MpcInput(MpcInputError),
    /// [`crate::Controller::reconfigure`] was given a change of a setting that is fixed once
    /// the controller runs (the gait's timing, the arm estimator).
    NotChangeable {
        /// The setting, as a field of [`crate::ControllerConfig`].
        setting: &'static str,
    },
    /// A computed joint torque was not finite (a defect; no torques are returned).
    NonFiniteTorque {
        /// Joint index 0..12 (FL, FR, RL, RR x hip, thigh, calf).
        joint: usize,
    },
}

impl fmt::Display for ControllerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidParam(e) => write!(f, "controller parameter {e}"),
            Self::Setting(e) => write!(f, "controller setting {e}"),
            Self::Leg(e) => write!(f, "{e}"),
            Self::Arm(e) => write!(f, "{e}"),
            Self::Gait(e) => write!(f, "gait: {e}"),
            Self::Mpc(e) => write!(f, "{e}"),
            Self::NonFiniteState {
                field,
                index,
                value,
            } => write!(f, "robot state `{field}[{index}]` = {value} is not finite"),
            Self::NonFiniteCommand { field, value } => {
                write!(f, "command `{field}` = {value} is not finite")
            }
            Self::InvalidTimeStep { dt_s } => write!(
                f,
                "tick time step dt_s = {dt_s} is invalid (allowed: > 0 and finite)"
            ),
            Self::CannotCarryWeight {
                weight_n,
                min_stance_feet,
                f_max_n,
            } => write!(
                f,
                "the MPC's normal-force cap f_max_n = {f_max_n} N on {min_stance_feet} stance feet \
                 cannot carry the robot's weight {weight_n:.1} N (allowed: f_max_n >= \
                 {:.1} N)",
                weight_n / (*min_stance_feet).max(1) as f64
            ),
            Self::MpcInput(e) => write!(f, "{e}"),
            Self::NotChangeable { setting } => write!(
                f,
                "`{setting}` cannot change while the controller runs (it is fixed when the \
                 controller is built)"
            ),
            Self::NonFiniteTorque { joint } => {
                write!(f, "computed torque of joint {joint} is not finite")
            }
        }
    }
}

impl std::error::Error for ControllerError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Leg(e) => Some(e),
            Self::Arm(e) => Some(e),
            Self::Gait(e) => Some(e),
            Self::Mpc(e) => Some(e),
            Self::MpcInput(e) => Some(e),
            _ => None,
        }
    }
}

impl From<GaitError> for ControllerError {
    fn from(e: GaitError) -> Self {
        Self::Gait(e)
    }
}

impl From<pacc_check::SettingError> for ControllerError {
    fn from(e: pacc_check::SettingError) -> Self {
        Self::Setting(e)
    }
}

impl From<MpcConfigError> for ControllerError {
    fn from(e: MpcConfigError) -> Self {
        Self::Mpc(e)
    }
}

impl From<MpcInputError> for ControllerError {
    fn from(e: MpcInputError) -> Self {
        Self::MpcInput(e)
    }
}
