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
//! Driving a back-diagonal crawl for three cycles at 500 Hz with the base
//! moving at 0.1 m/s: a foothold and a swing curve are planned at each
//! lift-off, and the swing feet follow their curves.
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
//! let v_cmd_w = Vector2::new(0.1, 0.0);
//! let base_x_m = |t_s: f64| v_cmd_w.x * t_s;
//!
//! // Standing feet under the thighs.
//! let mut feet_w = hips_b.map(|(x, y)| Vector3::new(x, y + 0.083f64.copysign(y), 0.0265));
//! let mut swings: [Option<SwingTrajectory>; 4] = [None; 4];
//! let mut plan = [[true; 4]; 20]; // 20 MPC steps of 0.04 s
//! let mut liftoffs = Vec::new();
//!
//! let dt_s = 0.002;
//! gait.start();
//! for tick in 1..=(3.0 * params.period_s() / dt_s).round() as usize {
//!     gait.advance(dt_s);
//!     let t_s = tick as f64 * dt_s;
//!     assert!(gait.stance_count() >= 3);
//!     gait.contact_plan(dt_s, 0.04, &mut plan);
//!     for leg in Leg::ALL {
//!         let i = leg.index();
//!         match gait.transition(leg) {
//!             Some(LegTransition::LiftOff) => {
//!                 liftoffs.push(leg);
//!                 let swing_s = gait.time_to_touchdown_s(leg);
//!                 let (hx, hy) = hips_b[i];
//!                 let input = FootholdInput {
//!                     // The hip where it will be at touchdown.
//!                     reference_w: Vector3::new(base_x_m(t_s + swing_s) + hx, hy, 0.35),
//!                     yaw_rad: 0.0,
//!                     v_cmd_w,
//!                     v_meas_w: v_cmd_w,
//!                     stance_duration_s: params.stance_duration_s(),
//!                     nominal_height_m: 0.35,
//!                 };
//!                 let target_w = planner.touchdown_w(leg, &input, &ground);
//!                 swings[i] = Some(SwingTrajectory::new(feet_w[i], target_w, 0.08, swing_s)?);
//!             }
//!             Some(LegTransition::TouchDown) => {
//!                 feet_w[i] = swings[i].take().map_or(feet_w[i], |s| s.target_w());
//!             }
//!             None => {}
//!         }
//!         if let Some(swing) = &swings[i] {
//!             let desired = swing.sample(gait.leg_phase(leg).time_in_phase_s);
//!             assert!(desired.pos_w.z >= 0.0265 - 1e-9);
//!         }
//!     }
//! }
//! assert_eq!(&liftoffs[..4], &[Leg::LF, Leg::RH, Leg::RF, Leg::LH]);
//! assert_eq!(liftoffs.len(), 12);
//! // Feet land half a stance (0.08 m) ahead of their hip, so after three
//! // strides every foot is within 0.08 m of its hip.
//! for (foot_w, (hx, _)) in feet_w.iter().zip(hips_b) {
//!     assert!((foot_w.x - (base_x_m(6.0) + hx)).abs() <= 0.08 + 1e-3, "{foot_w}");
//! }
//! # Ok::<(), pacc_gait::GaitError>(())
//! ```

mod error;
pub mod foothold;
mod leg;
mod name;
pub mod params;
pub mod scheduler;
pub mod swing;
mod table;

pub use error::{GaitError, RangeError};
pub use foothold::{
    com_centred_reference_w, FlatGround, FootholdCentre, FootholdInput, FootholdParams,
    FootholdParamsPatch, FootholdPlanner, GroundHeight,
};
pub use leg::Leg;
pub use name::GaitName;
pub use params::{GaitParams, GaitTiming, GaitTimingPatch};
pub use scheduler::{GaitMode, GaitScheduler, LegPhase, LegTransition};
pub use swing::{SwingSample, SwingTrajectory};
