//! pacc-mpc: single-rigid-body MPC that accounts for the passive arm's end-effector wrench,
//! leg control, and the embeddable [`Controller`].

pub mod arm;
pub mod controller;
pub mod leg;
pub mod mpc;

pub use controller::*;
