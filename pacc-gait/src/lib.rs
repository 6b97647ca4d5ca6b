//! Gait scheduling, foothold planning and swing-foot trajectories for a
//! quadruped (legs FL, FR, RL, RR; world frame x forward, y left, z up; SI
//! units).
//!
//! - [`GaitParams`]: a validated periodic gait (per-leg phase offsets, step
//!   frequency, duty factor) with the study's named gaits `bdc`, `cdc`, `cc`,
//!   `trot` as a table.
//! - [`GaitScheduler`]: the per-leg clock with standing, start and stop, the
//!   per-leg [`LegPhase`], and the contact plan over an MPC horizon.
//! - [`FootholdPlanner`]: the Raibert-style touchdown rule in the heading frame.
//! - [`SwingTrajectory`]: the swing-foot curve with re-targeting.
//!
//! Nothing here allocates per control tick; construction validates.
//!
//! Driving a back-diagonal crawl for three cycles at 500 Hz, planning a swing
//! at each lift-off:
//!
//! ```
//! use nalgebra::{Vector2, Vector3};
//! use pacc_gait::{
//!     FlatGround, FootholdInput, FootholdParams, FootholdPlanner, GaitParams, GaitScheduler,
//!     Leg, LegTransition, SwingTrajectory,
//! };
//!
//! let params = GaitParams::from_name("bdc")?;
//! let mut gait = GaitScheduler::new(params.clone())?;
//! let planner = FootholdPlanner::new(FootholdParams::default())?;
//! let ground = FlatGround { height_m: 0.0 };
//! let hips_b = [(0.2399, 0.051), (0.2399, -0.051), (-0.2399, 0.051), (-0.2399, -0.051)];
//!
//! let dt_s = 0.002;
//! let mut plan = [[true; 4]; 20];
//! let mut swings: [Option<SwingTrajectory>; 4] = [None; 4];
//! let mut liftoffs = Vec::new();
//! let base_x_m = |t_s: f64| 0.1 * t_s;
//!
//! gait.start();
//! for tick in 0..(3.0 * params.period_s() / dt_s) as usize {
//!     gait.advance(dt_s);
//!     let t_s = (tick + 1) as f64 * dt_s;
//!     assert!(gait.stance_count() >= 3);
//!     gait.contact_plan(dt_s, 0.04, &mut plan);
//!     for leg in Leg::ALL {
//!         if gait.transition(leg) == Some(LegTransition::LiftOff) {
//!             liftoffs.push(leg);
//!             let (hx, hy) = hips_b[leg.index()];
//!             let touchdown_in_s = gait.time_to_touchdown_s(leg);
//!             let input = FootholdInput {
//!                 // Hip where it will be at touchdown (base moving at 0.1 m/s).
//!                 reference_w: Vector3::new(base_x_m(t_s + touchdown_in_s) + hx, hy, 0.35),
//!                 yaw_rad: 0.0,
//!                 v_cmd_w: Vector2::new(0.1, 0.0),
//!                 v_meas_w: Vector2::new(0.1, 0.0),
//!                 stance_duration_s: params.stance_duration_s(),
//!                 nominal_height_m: 0.35,
//!             };
//!             let target_w = planner.touchdown_w(leg, &input, &ground);
//!             let start_w = Vector3::new(base_x_m(t_s) + hx, hy + 0.083 * leg.lateral_sign(), 0.0265);
//!             swings[leg.index()] =
//!                 Some(SwingTrajectory::new(start_w, target_w, 0.08, touchdown_in_s)?);
//!         }
//!     }
//! }
//! assert_eq!(&liftoffs[..4], &[Leg::LF, Leg::RH, Leg::RF, Leg::LH]);
//! assert_eq!(liftoffs.len(), 12);
//! # Ok::<(), pacc_gait::GaitError>(())
//! ```

mod error;
pub mod foothold;
mod leg;
pub mod params;
pub mod scheduler;
pub mod swing;

pub use error::GaitError;
pub use foothold::{FlatGround, FootholdInput, FootholdParams, FootholdPlanner, GroundHeight};
pub use leg::Leg;
pub use params::GaitParams;
pub use scheduler::{GaitMode, GaitScheduler, LegPhase, LegTransition};
pub use swing::{SwingSample, SwingTrajectory};
