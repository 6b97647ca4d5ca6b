//! pacc-mpc: a quadruped locomotion controller that carries a payload through a passive
//! spring-damper arm, in pure Rust (nalgebra, Clarabel), without a simulator inside.
//!
//! A robot owns one [`Controller`]: it passes the measured [`RobotState`] (base pose and
//! twist, 12 leg joint angles and rates, the 3 arm encoders) and a [`Command`] each control
//! tick and gets 12 joint torques back. Inside, per tick:
//!
//! 1. the gait clock (`pacc-gait`) advances and gives the contact plan over the horizon;
//! 2. [`arm::ArmWrenchEstimator`] turns the arm encoders into the payload force at the hook
//!    (spring, damper and link-weight torques through the arm Jacobian);
//! 3. swing legs get Raibert footholds and swing curves (`pacc-gait`);
//! 4. the SRBD convex [`mpc::Mpc`] plans the ground reaction forces with the payload wrench as
//!    a known external force and moment (QP backends: a stage-wise Riccati interior point, the
//!    default, or Clarabel);
//! 5. [`leg`]: stance legs `tau = -J^T R^T f`, swing legs Cartesian PD + feed-forward,
//!    torques clamped to a fraction of the actuator limits.
//!
//! Modules: [`controller`] (the pipeline, its parameters, state, command, errors),
//! [`mpc`] (the QP), [`arm`] (the wrench estimator), [`leg`] (kinematics and leg control).
//!
//! Frames: world `_w` (z up), trunk/body `_b` (x forward, y left, z up); SI units in names.
//! Legs FL, FR, RL, RR (index 0..3), joints per leg hip (x), thigh (y), calf (y).
//!
//! # Settings
//! Three named profiles ([`ControllerProfile`]): `Pacc`, the study's controller
//! ([`ControllerConfig::pacc`], with its own crawl timing: [`ControllerProfile::gait`]),
//! `PaccUpstream`, the same with the upstream timing and swing height
//! ([`ControllerConfig::pacc_upstream`]), and `Robust`, a tuning for robustness in every gait,
//! payload and arm configuration ([`ControllerConfig::robust`], also
//! [`ControllerConfig::default`]).
//! [`ControllerConfig::for_robot`] adapts either to another robot. Every value, where it comes
//! from and the measurements behind it: `docs/controller.md`. The MPC's own defaults are on
//! [`mpc::MpcConfig::default`]. Robot parameters: [`RobotParams::aliengo_with_arm`] (mass
//! properties computed from `docs/robot.md`), [`arm::ArmParams::pacc_default`].
//!
//! # Measurements
//! Walking quality in MuJoCo and against the crate's pure-Rust plant: `docs/controller.md`
//! ("Profile `robust`"); MPC solve times and episode cost: `docs/benchmarks.md`. The commands:
//! - `cargo test -p pacc-mpc --test controller_closed_loop -- --nocapture`: closed loop
//!   against a single-rigid-body plant with massless legs;
//! - `cargo run --release -p pacc-mpc --example tick_timing`: the time of a control tick (ticks
//!   without an MPC solve take about 1 us);
//! - `cargo run --release -p pacc-mpc --example solve_stats`: MPC solve times of both QP
//!   backends.
//!
//! ```
//! use pacc_mpc::{Command, Controller, ControllerConfig, RobotParams, RobotState};
//!
//! let robot = RobotParams::aliengo_with_arm();
//! let state = RobotState::standing(&robot).expect("reachable");
//! let mut controller = Controller::new(robot, ControllerConfig::default())?;
//! let torques = controller.tick(0.002, &state, &Command::stand())?;
//! assert_eq!(torques.len(), 12);
//! # Ok::<(), pacc_mpc::ControllerError>(())
//! ```

pub mod arm;
pub mod controller;
pub mod leg;
pub mod mpc;

pub use controller::*;
/// The linear-algebra crate of the public API (re-exported so that users need not match its
/// version by hand).
pub use nalgebra;
pub use pacc_check::RangeError;

/// Magnitude of gravity, m/s^2 (acting along world -z), shared by every stage.
pub use mpc::GRAVITY_MPS2;
