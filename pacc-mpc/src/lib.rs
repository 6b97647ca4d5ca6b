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
//! 4. the SRBD convex [`mpc::Mpc`] (Clarabel) plans the ground reaction forces with the
//!    payload wrench as a known external force and moment;
//! 5. [`leg`]: stance legs `tau = -J^T R^T f`, swing legs Cartesian PD + feed-forward,
//!    torques clamped to a fraction of the actuator limits.
//!
//! Modules: [`controller`] (the pipeline, its parameters, state, command, errors),
//! [`mpc`] (the QP), [`arm`] (the wrench estimator), [`leg`] (kinematics and leg control).
//!
//! Frames: world `_w` (z up), trunk/body `_b` (x forward, y left, z up); SI units in names.
//! Legs FL, FR, RL, RR (index 0..3), joints per leg hip (x), thigh (y), calf (y).
//!
//! # Defaults (and why)
//! Controller level ([`ControllerConfig::default`]): back-diagonal crawl; MPC every 10 ticks
//! (50 Hz at 500 Hz; 100 Hz walks the same at twice the cost) plus a solve at every
//! lift-off/touchdown; swing
//! apex 0.08 m (reference 0.07-0.09), Cartesian Kp 500 N/m, Kd 10 N s/m (reference), 0.6 kg
//! lumped feed-forward mass; footholds follow the planner until 80 % of the swing; torques
//! clamped at 0.9 x the limits (reference); 0.5 s of standing before the first lift-off.
//! Chosen by MuJoCo runs (reasons and numbers on each field): footholds centred on the CoM
//! of robot and estimated payload; the MPC's soft support constraint off and its roll
//! weight 3000 ([`ControllerConfig::mpc`]); an integral velocity correction of 0.3 /s
//! ([`ControllerConfig::velocity_integral_gain_per_s`]); swing curves ending 0.03 m below
//! the touchdown point ([`ControllerConfig::swing_touchdown_depth_m`]). The other MPC
//! defaults (horizon, step, weights, tolerances) are documented on
//! [`mpc::MpcConfig::default`]. Robot parameters: [`RobotParams::aliengo_with_arm`] (mass
//! properties computed from the model tables), [`arm::ArmParams::pacc_default`].
//!
//! # Measured
//! - In MuJoCo (`pacc-runner <scenario> --duration 30 --no-mcap`, 0.1 m/s, statistics after
//!   the 10 s transient; MPC at 100 Hz: the 50 Hz default walks every one of these as well, see
//!   the study results in the README), damped arm:
//!
//!   | gait, payload | speed m/s | max roll, pitch rad | ZMP margin mean, min m; time < 0 |
//!   |---|---|---|---|
//!   | BDC 2 kg / 5 kg | 0.0997 / 0.0998 | 0.035, 0.045 / 0.037, 0.049 | 0.056, 0.021; 0 % / 0.059, 0.022; 0 % |
//!   | CDC 2 kg / 5 kg | 0.0997 / 0.0997 | 0.028, 0.046 / 0.033, 0.050 | 0.055, 0.020; 0 % / 0.052, 0.017; 0 % |
//!   | CC 2 kg / 5 kg | 0.0997 / 0.0997 | 0.037, 0.047 / 0.039, 0.051 | 0.050, 0.017; 0 % / 0.052, 0.015; 0 % |
//!   | trot 2 kg / 5 kg | 0.0999 / 0.1000 | 0.008, 0.037 / 0.011, 0.041 | 0.114, -0.004; 0.1 % / 0.113, 0.002; 0 % |
//!
//!   Underdamped arm: all eight complete too, max roll 0.028-0.065 rad, time with a negative
//!   ZMP margin <= 0.08 % in the crawls and <= 1.2 % in trot.
//! - Closed loop against a pure-Rust SRBD plant with massless legs
//!   (`cargo test -p pacc-mpc --test controller_closed_loop -- --nocapture`): at 0.1 m/s
//!   the crawls (BDC 2 kg, CDC 1 kg, CC 2 kg) and trot (2 kg) hold the trunk within 6 mm of
//!   0.35 m and level within 0.012 rad; BDC with 5 kg walks level (0.019 rad) with the
//!   wrench estimate in the MPC and falls without it.
//! - Tick time: `cargo run --release -p pacc-mpc --example tick_timing` (numbers in the
//!   example's output; ticks without an MPC solve take about 1 us).
//! - MPC solve times: `cargo run --release -p pacc-mpc --example solve_stats`.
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
