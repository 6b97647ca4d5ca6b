//! pacc-mpc: single-rigid-body MPC that accounts for the passive arm's end-effector wrench,
//! leg control, and the embeddable [`Controller`].

pub mod arm;
pub mod controller;
pub mod leg;
pub mod mpc;

pub use controller::*;

/// Magnitude of gravity, m/s^2 (acting along world -z), shared by every stage.
pub use mpc::GRAVITY_MPS2;
