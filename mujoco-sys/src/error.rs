//! The error type of the safe layer.

use std::fmt;
use std::path::PathBuf;

use crate::ids::ObjectKind;

/// Why a simulation is considered diverged (see [`Data::check_divergence`](crate::Data::check_divergence)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DivergenceCause {
    /// MuJoCo raised `mjWARN_BADQPOS` (non-finite or huge qpos; it then reset the state).
    BadQpos,
    /// MuJoCo raised `mjWARN_BADQVEL` (non-finite or huge qvel; it then reset the state).
    BadQvel,
    /// MuJoCo raised `mjWARN_BADQACC` (non-finite qacc; it then reset the state).
    BadQacc,
    /// A non-finite value is present in qpos, qvel or qacc.
    NonFiniteState,
}

impl fmt::Display for DivergenceCause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            DivergenceCause::BadQpos => "MuJoCo warning mjWARN_BADQPOS (bad qpos, state was reset)",
            DivergenceCause::BadQvel => "MuJoCo warning mjWARN_BADQVEL (bad qvel, state was reset)",
            DivergenceCause::BadQacc => "MuJoCo warning mjWARN_BADQACC (bad qacc, state was reset)",
            DivergenceCause::NonFiniteState => "non-finite value in qpos, qvel or qacc",
        })
    }
}

/// Errors of the safe MuJoCo layer. Every variant names the offending item.
///
/// ```
/// use mujoco_sys::{Error, Model};
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/aliengo_arm.xml");
/// let mut model = Model::from_xml_path(path)?;
/// let arm2 = model.joint("arm_joint2")?;
/// let err = model.set_joint_stiffness(arm2, -1.0).unwrap_err();
/// assert_eq!(
///     err.to_string(),
///     "jnt_stiffness of joint \"arm_joint2\" = -1 is out of range (allowed: finite and >= 0)"
/// );
/// assert!(matches!(model.body("nope"), Err(Error::UnknownName { .. })));
/// # Ok::<(), mujoco_sys::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// The loaded library is not the version the bindings were generated for.
    VersionMismatch {
        /// `mjVERSION_HEADER` of the header used at build time.
        header: i32,
        /// `mj_version()` of the library loaded at run time.
        library: i32,
    },
    /// The model path cannot be used (missing file, or not representable as a C string).
    InvalidPath {
        /// The path as given.
        path: PathBuf,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// MuJoCo's compiler rejected the model; `message` is MuJoCo's own text.
    Load {
        /// The model file.
        path: PathBuf,
        /// MuJoCo's error message.
        message: String,
    },
    /// No object of this kind has this name.
    UnknownName {
        /// Object kind that was searched.
        kind: ObjectKind,
        /// The name that was not found.
        name: String,
    },
    /// A parameter value is outside its allowed range.
    OutOfRange {
        /// The MuJoCo model field being edited (e.g. `body_mass`).
        field: &'static str,
        /// The object whose field is edited.
        object: String,
        /// The rejected value.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// The operation does not apply to this kind of joint or constraint.
    Unsupported {
        /// The object concerned.
        object: String,
        /// What is required.
        requirement: &'static str,
    },
    /// A caller-provided buffer has the wrong length.
    BufferLength {
        /// What the buffer is for.
        buffer: &'static str,
        /// The required length.
        expected: usize,
        /// The provided length.
        actual: usize,
    },
    /// MuJoCo could not allocate a structure.
    Allocation {
        /// What could not be allocated.
        what: &'static str,
    },
    /// The simulation diverged.
    Diverged {
        /// Simulation time when detected, s (MuJoCo resets time on a bad state).
        time_s: f64,
        /// The first cause found.
        cause: DivergenceCause,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::VersionMismatch { header, library } => write!(
                f,
                "MuJoCo library version {library} does not match the header version {header} \
                 the bindings were built with"
            ),
            Error::InvalidPath { path, reason } => {
                write!(f, "model path {}: {reason}", path.display())
            }
            Error::Load { path, message } => {
                write!(f, "MuJoCo could not load {}: {message}", path.display())
            }
            Error::UnknownName { kind, name } => write!(f, "no {kind} named {name:?} in the model"),
            Error::OutOfRange {
                field,
                object,
                value,
                allowed,
            } => write!(
                f,
                "{field} of {object} = {value} is out of range (allowed: {allowed})"
            ),
            Error::Unsupported {
                object,
                requirement,
            } => {
                write!(f, "{object}: {requirement}")
            }
            Error::BufferLength {
                buffer,
                expected,
                actual,
            } => write!(
                f,
                "buffer {buffer} has length {actual}, expected {expected}"
            ),
            Error::Allocation { what } => write!(f, "MuJoCo could not allocate {what}"),
            Error::Diverged { time_s, cause } => {
                write!(f, "simulation diverged at t = {time_s} s: {cause}")
            }
        }
    }
}

impl std::error::Error for Error {}

/// Result alias of the safe layer.
pub type Result<T> = std::result::Result<T, Error>;
