//! The embeddable locomotion controller: robot state in, 12 joint torques out.
//!
//! One [`Controller::tick`] runs the pipeline of `docs/controller.md`:
//!
//! ```text
//! gait advance -> arm wrench estimate -> footholds and swing curves
//!   -> SRBD MPC (every `mpc_period_ticks`, and at contact changes)
//!   -> stance legs tau = -J^T R^T f, swing legs Cartesian PD + feed-forward -> clamp
//! ```
//!
//! (The wrench estimate comes before the footholds because [`FootholdCentre::LoadedCom`]
//! centres them on the CoM of robot and payload.)
//!
//! Frames and conventions: world z up, trunk frame x forward, y left. The SRBD CoM is the
//! trunk origin plus the rotated [`RobotParams::com_offset_b_m`]. Feet are tracked at the
//! centre of the foot sphere; the MPC is given their ground points (centre minus the radius).
//! The ground height is the mean ground point of the feet in stance (flat-ground assumption
//! for the footholds).
//!
//! Start-up: the controller starts standing on four feet; once [`Command::walk`] is set and
//! [`ControllerConfig::stand_time_s`] has passed since construction, the gait starts (the
//! scheduler keeps legs whose start phase falls into a swing window down until their next
//! lift-off). Clearing `walk` stops the gait at a safe point (swinging legs land first).
//!
//! After [`Controller::new`], `tick` does not allocate, except inside Clarabel 0.11, whose
//! internal timers re-create one hash-map table per MPC solve (not avoidable through its API;
//! `tests/no_allocation.rs` pins this down).
//!
//! The forces applied between MPC solves are those of the last solve's first step; a leg that
//! has lifted off since gets none, and a lift-off or touchdown triggers a new solve
//! ([`MpcConfig::solve_on_contact_change`](crate::mpc::MpcConfig::solve_on_contact_change)).
//!
//! ```
//! use pacc_mpc::{Command, Controller, ControllerConfig, RobotParams, RobotState};
//!
//! let robot = RobotParams::aliengo_with_arm();
//! // A made-up state: standing at 0.35 m, level, at rest, the arm at q = 0, moving its
//! // first joint at 0.1 rad/s.
//! let mut state = RobotState::standing(&robot).expect("reachable");
//! state.arm_dq_radps = [0.1, 0.0, 0.0];
//! let mut controller = Controller::new(robot, ControllerConfig::default())?;
//! let torques = controller.tick(0.002, &state, &Command::walk_forward(0.1))?;
//! assert!(torques.iter().all(|t| t.is_finite()));
//! // Standing: all four feet carry the weight (about m g = 256 N in total).
//! let fz: f64 = controller.telemetry().grf_w_n.iter().map(|f| f.z).sum();
//! assert!(fz > 200.0 && fz < 320.0, "{fz}");
//! assert_eq!(controller.mpc_stats().solves, 1);
//! # Ok::<(), pacc_mpc::ControllerError>(())
//! ```

mod config;
mod error;
mod foot_plan;
mod state;

pub use crate::leg::{SwingConfig, SwingConfigPatch};
pub use config::{
    ArmWrenchConfig, ArmWrenchConfigPatch, ControllerConfig, ControllerProfile, FootholdCentre,
    RobotParams, VelocityIntegralConfig, VelocityIntegralConfigPatch, MAX_PAYLOAD_OFFSET_KG,
};
pub use error::ControllerError;
pub use state::{Command, JointTorques, RobotState, NUM_LEG_JOINTS};

use nalgebra::{Matrix3, UnitQuaternion, Vector2, Vector3};
use pacc_gait::{
    FlatGround, FootholdInput, FootholdPlanner, GaitMode, GaitScheduler, Leg, LegTransition,
    SwingSample, SwingTrajectory,
};

use crate::arm::{ArmWrenchEstimate, ArmWrenchEstimator};
use crate::leg::{stance_torques_nm, swing_torques_nm, FootTargetB};
use crate::mpc::{BackendComparison, Mpc, MpcInput, MpcSolution, MpcStats, SrbdState};
use crate::GRAVITY_MPS2;

/// What the controller computed in its last tick, for logging.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Telemetry {
    /// Controller time (sum of the tick steps since construction), s.
    pub elapsed_s: f64,
    /// Scheduled contact per leg (FL, FR, RL, RR), `true` = stance.
    pub contact: [bool; Leg::COUNT],
    /// Measured foot centres (forward kinematics), world, m.
    pub foot_pos_w_m: [Vector3<f64>; Leg::COUNT],
    /// Planned touchdown of each swing leg (foot centre), world, m; the current foot centre
    /// for legs in stance.
    pub footholds_w_m: [Vector3<f64>; Leg::COUNT],
    /// Desired swing foot motion this tick (None in stance), world.
    pub swing_targets_w: [Option<SwingSample>; Leg::COUNT],
    /// Ground reaction forces applied this tick (on the robot), world, N.
    pub grf_w_n: [Vector3<f64>; Leg::COUNT],
    /// The payload wrench estimate of this tick (before the low-pass filter).
    pub wrench: ArmWrenchEstimate,
    /// The low-pass filtered hook force the controller uses, world, N.
    pub hook_force_filtered_w_n: Vector3<f64>,
    /// Payload mass implied by the filtered vertical hook force, kg (`-f_z / g`, >= 0).
    pub payload_mass_estimate_kg: f64,
    /// CoM of the robot plus the payload as a point mass at the hook, world, m.
    pub loaded_com_pos_w_m: Vector3<f64>,
    /// Whether the estimate was passed to the MPC.
    pub wrench_used: bool,
    /// SRBD CoM, world, m.
    pub com_pos_w_m: Vector3<f64>,
    /// SRBD CoM velocity, world, m/s.
    pub com_vel_w_mps: Vector3<f64>,
    /// Commanded CoM velocity, world, m/s (zero unless walking).
    pub com_vel_ref_w_mps: Vector3<f64>,
    /// Velocity reference given to the MPC: the command plus the integral correction, world,
    /// m/s.
    pub mpc_vel_ref_w_mps: Vector3<f64>,
    /// Estimated ground height, m.
    pub ground_height_m: f64,
    /// Whether the MPC was solved in this tick.
    pub mpc_solved: bool,
    /// Per leg: whether a joint torque hit the clamp.
    pub torque_clamped: [bool; Leg::COUNT],
}

impl Default for Telemetry {
    fn default() -> Self {
        Self {
            elapsed_s: 0.0,
            contact: [true; Leg::COUNT],
            foot_pos_w_m: [Vector3::zeros(); Leg::COUNT],
            footholds_w_m: [Vector3::zeros(); Leg::COUNT],
            swing_targets_w: [None; Leg::COUNT],
            grf_w_n: [Vector3::zeros(); Leg::COUNT],
            wrench: ArmWrenchEstimate::default(),
            hook_force_filtered_w_n: Vector3::zeros(),
            payload_mass_estimate_kg: 0.0,
            loaded_com_pos_w_m: Vector3::zeros(),
            wrench_used: false,
            com_pos_w_m: Vector3::zeros(),
            com_vel_w_mps: Vector3::zeros(),
            com_vel_ref_w_mps: Vector3::zeros(),
            mpc_vel_ref_w_mps: Vector3::zeros(),
            ground_height_m: 0.0,
            mpc_solved: false,
            torque_clamped: [false; Leg::COUNT],
        }
    }
}

/// Refuses a configuration whose normal-force cap cannot carry the robot's weight on the
/// fewest feet its gait stands on (the MPC would otherwise report solved plans that sag).
fn check_weight_support(
    robot: &RobotParams,
    config: &ControllerConfig,
) -> Result<(), ControllerError> {
    let feet = config.gait.min_stance_feet().max(1) as f64;
    let weight_n = robot.mass_kg * GRAVITY_MPS2;
    let capacity_n = feet * config.mpc.forces.max_normal_n;
    if capacity_n < weight_n {
        return Err(ControllerError::CannotCarryWeight {
            weight_n,
            min_stance_feet: config.gait.min_stance_feet(),
            f_max_n: config.mpc.forces.max_normal_n,
        });
    }
    Ok(())
}

/// Geometry of one tick, computed once from the state.
struct TickKinematics {
    rot_w: UnitQuaternion<f64>,
    yaw_rad: f64,
    rpy_rad: Vector3<f64>,
    angvel_w_radps: Vector3<f64>,
    foot_b: [Vector3<f64>; Leg::COUNT],
    jac_b: [Matrix3<f64>; Leg::COUNT],
    foot_w: [Vector3<f64>; Leg::COUNT],
    com_pos_w_m: Vector3<f64>,
    com_vel_w_mps: Vector3<f64>,
}

/// The locomotion controller a robot owns (see the [module documentation](self)).
#[derive(Debug)]
pub struct Controller {
    robot: RobotParams,
    config: ControllerConfig,
    gait: GaitScheduler,
    footholds: FootholdPlanner,
    /// The wrench estimator of the robot's passive arm (None: a robot without an arm).
    arm: Option<ArmWrenchEstimator>,
    /// The estimate reported without an arm: no force, hook at the trunk origin.
    no_arm: ArmWrenchEstimate,
    mpc: Mpc,
    contact_plan: Vec<[bool; Leg::COUNT]>,
    foot_plan_w: Vec<[Vector3<f64>; Leg::COUNT]>,
    swings: [Option<SwingTrajectory>; Leg::COUNT],
    ground_height_m: Option<f64>,
    /// Low-pass filtered hook force (None before the first tick), world, N.
    hook_force_filtered_w_n: Option<Vector3<f64>>,
    /// Integral velocity correction in the heading frame (forward, lateral), m/s.
    velocity_integral_h_mps: Vector2<f64>,
    elapsed_s: f64,
    ticks_since_solve: u32,
    grf_w_n: [Vector3<f64>; Leg::COUNT],
    telemetry: Telemetry,
}

impl Controller {
    /// Validates the parameters and builds every stage (allocates the MPC and the plan buffers).
    pub fn new(robot: RobotParams, config: ControllerConfig) -> Result<Self, ControllerError> {
        robot.validate()?;
        config.validate()?;
        let gait = GaitScheduler::new(config.gait.clone())?;
        let footholds = FootholdPlanner::new(config.footholds)?;
        let arm = match robot.arm {
            Some(params) => Some(
                ArmWrenchEstimator::new(params, config.arm_estimator)
                    .map_err(ControllerError::Arm)?,
            ),
            None => None,
        };
        check_weight_support(&robot, &config)?;
        let mpc = Mpc::new(robot.srbd(), config.mpc.clone())?;
        let n = config.mpc.horizon_steps;
        Ok(Self {
            gait,
            footholds,
            arm,
            no_arm: ArmWrenchEstimate::default(),
            mpc,
            contact_plan: vec![[true; Leg::COUNT]; n],
            foot_plan_w: vec![[Vector3::zeros(); Leg::COUNT]; n],
            swings: [None; Leg::COUNT],
            ground_height_m: None,
            hook_force_filtered_w_n: None,
            velocity_integral_h_mps: Vector2::zeros(),
            elapsed_s: 0.0,
            ticks_since_solve: 0,
            grf_w_n: [Vector3::zeros(); Leg::COUNT],
            telemetry: Telemetry::default(),
            robot,
            config,
        })
    }

    /// One control tick of `dt_s` seconds: returns the 12 leg joint torques (clamped).
    ///
    /// `dt_s`, the state and the command are checked before anything changes: a non-positive
    /// `dt_s` or a non-finite field (named in the error) leaves the controller untouched. The
    /// remaining errors ([`ControllerError::MpcInput`], [`ControllerError::NonFiniteTorque`])
    /// would be defects; no torques are returned then either.
    pub fn tick(
        &mut self,
        dt_s: f64,
        state: &RobotState,
        command: &Command,
    ) -> Result<JointTorques, ControllerError> {
        if !(dt_s > 0.0 && dt_s.is_finite()) {
            return Err(ControllerError::InvalidTimeStep { dt_s });
        }
        state.validate()?;
        command.validate()?;
        let kin = self.kinematics(state);
        self.advance_gait(dt_s, command);
        self.update_ground_height(&kin);
        let raw_wrench = match self.arm.as_mut() {
            Some(arm) => arm.estimate(
                &state.base_pos_w_m,
                &kin.rot_w,
                &state.arm_q_rad,
                &state.arm_dq_radps,
            ),
            None => {
                self.no_arm.hook_pos_w_m = state.base_pos_w_m;
                self.no_arm
            }
        };
        let wrench = self.filter_wrench(dt_s, &raw_wrench);
        let com_vel_ref_w_mps = self.com_vel_ref_w_mps(&kin, command);
        let mpc_vel_ref_w_mps = self.integrate_velocity_error(dt_s, &kin, &com_vel_ref_w_mps);
        let footholds = self.foothold_rule(&kin, state, &wrench, &com_vel_ref_w_mps);
        let contact_changed = self.update_swings(&kin, &footholds)?;
        let solve_now = self.mpc_due(contact_changed);
        if solve_now {
            self.solve_mpc(
                &kin,
                state,
                &footholds,
                &mpc_vel_ref_w_mps,
                command,
                &wrench,
            )?;
        }
        let torques = self.leg_torques(&kin, state)?;
        self.telemetry.mpc_vel_ref_w_mps = mpc_vel_ref_w_mps;
        self.record_telemetry(&kin, &com_vel_ref_w_mps, &raw_wrench, &wrench, solve_now);
        Ok(torques)
    }

    /// Replaces the configuration between two ticks, keeping the controller's state (gait
    /// phase, swings, estimates, solve statistics). `config` is validated as [`Controller::new`]
    /// validates it; on an error nothing changes.
    ///
    /// Every setting may change except the gait ([`ControllerConfig::gait`]: its phase would
    /// jump), the arm estimator's ([`ControllerConfig::arm_estimator`]) and the standing time
    /// ([`ControllerConfig::stand_time_s`]): they are refused with
    /// [`ControllerError::NotChangeable`]. A change of the MPC's settings rebuilds the MPC
    /// (it allocates: call this outside a hard real-time loop) and solves it at the next tick.
    ///
    /// ```
    /// use pacc_mpc::{Controller, ControllerConfig, RobotParams};
    /// let mut c = Controller::new(RobotParams::aliengo_with_arm(), ControllerConfig::pacc()).unwrap();
    /// let mut wider = c.config().clone();
    /// wider.mpc.support.margin_m = 0.04;
    /// c.reconfigure(wider).unwrap();
    /// assert_eq!(c.config().mpc.support.margin_if_on_m(), Some(0.04));
    /// let mut other_gait = c.config().clone();
    /// other_gait.gait = pacc_gait::GaitParams::trot();
    /// assert!(c.reconfigure(other_gait).is_err());
    /// ```
    pub fn reconfigure(&mut self, config: ControllerConfig) -> Result<(), ControllerError> {
        config.validate()?;
        if config.gait != self.config.gait {
            return Err(ControllerError::NotChangeable { setting: "gait" });
        }
        if config.arm_estimator != self.config.arm_estimator {
            return Err(ControllerError::NotChangeable {
                setting: "arm_estimator",
            });
        }
        if config.stand_time_s != self.config.stand_time_s {
            return Err(ControllerError::NotChangeable {
                setting: "stand_time_s",
            });
        }
        check_weight_support(&self.robot, &config)?;
        let footholds = FootholdPlanner::new(config.footholds)?;
        if config.mpc != self.config.mpc {
            let mut mpc = Mpc::new(self.robot.srbd(), config.mpc.clone())?;
            mpc.continue_stats_of(&self.mpc);
            let n = config.mpc.horizon_steps;
            self.contact_plan.resize(n, [true; Leg::COUNT]);
            self.foot_plan_w.resize(n, [Vector3::zeros(); Leg::COUNT]);
            self.mpc = mpc;
            // The new MPC has no plan yet: solve at the next tick.
            self.ticks_since_solve = config.mpc_period_ticks;
        }
        self.footholds = footholds;
        self.config = config;
        Ok(())
    }

    /// The robot description in use.
    pub fn robot_params(&self) -> &RobotParams {
        &self.robot
    }

    /// The configuration in use.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// What the last tick computed.
    pub fn telemetry(&self) -> &Telemetry {
        &self.telemetry
    }

    /// The gait scheduler (phases, contact, mode).
    pub fn gait(&self) -> &GaitScheduler {
        &self.gait
    }

    /// The contact plan of the last MPC solve, one row per MPC step.
    pub fn contact_plan(&self) -> &[[bool; Leg::COUNT]] {
        &self.contact_plan
    }

    /// The planned foot ground points of the last MPC solve, one row per MPC step, world, m.
    pub fn foot_plan_w(&self) -> &[[Vector3<f64>; Leg::COUNT]] {
        &self.foot_plan_w
    }

    /// The swing curve of each leg in swing.
    pub fn swings(&self) -> &[Option<SwingTrajectory>; Leg::COUNT] {
        &self.swings
    }

    /// The latest payload wrench estimate (before the low-pass filter).
    /// (Zero force for a robot without an arm.)
    pub fn wrench_estimate(&self) -> &ArmWrenchEstimate {
        match &self.arm {
            Some(arm) => arm.last(),
            None => &self.no_arm,
        }
    }

    /// The wrench estimator (for its near-singular count); `None` without an arm.
    pub fn arm_estimator(&self) -> Option<&ArmWrenchEstimator> {
        self.arm.as_ref()
    }

    /// The MPC's solve statistics (solves, failures, timing, iterations).
    pub fn mpc_stats(&self) -> &MpcStats {
        self.mpc.stats()
    }

    /// The last MPC solution (force plan, status, iterations, time).
    pub fn mpc_solution(&self) -> &MpcSolution {
        self.mpc.solution()
    }

    /// Solves the last MPC QP again with every QP backend and compares the answers (for
    /// cross-checks on closed-loop data; see [`Mpc::compare_backends`]). Allocates.
    pub fn compare_mpc_backends(&mut self) -> BackendComparison {
        self.mpc.compare_backends()
    }

    /// The SRBD states the last MPC solve predicted (x_0 .. x_N); CoM positions are
    /// `com_pos_w_m` of each.
    pub fn predicted_states(&self) -> &[SrbdState] {
        self.mpc.solution().predicted_states()
    }

    /// Forward kinematics, CoM and orientation for this tick.
    fn kinematics(&self, state: &RobotState) -> TickKinematics {
        let rot_w = state.base_quat_w;
        let (roll, pitch, yaw) = rot_w.euler_angles();
        let angvel_w_radps = rot_w * state.base_angvel_b_radps;
        let mut foot_b = [Vector3::zeros(); Leg::COUNT];
        let mut jac_b = [Matrix3::zeros(); Leg::COUNT];
        let mut foot_w = [Vector3::zeros(); Leg::COUNT];
        for leg in 0..Leg::COUNT {
            let (p, j) = self
                .robot
                .legs
                .foot_kinematics_b(leg, &state.leg_q_rad(leg));
            foot_b[leg] = p;
            jac_b[leg] = j;
            foot_w[leg] = state.base_pos_w_m + rot_w * p;
        }
        let com_offset_w = rot_w * self.robot.com_offset_b_m;
        TickKinematics {
            rot_w,
            yaw_rad: yaw,
            rpy_rad: Vector3::new(roll, pitch, yaw),
            angvel_w_radps,
            foot_b,
            jac_b,
            foot_w,
            com_pos_w_m: state.base_pos_w_m + com_offset_w,
            com_vel_w_mps: state.base_linvel_w_mps + angvel_w_radps.cross(&com_offset_w),
        }
    }

    /// Starts the gait after the stand time when walking is commanded, stops it otherwise,
    /// then advances the clock.
    fn advance_gait(&mut self, dt_s: f64, command: &Command) {
        self.elapsed_s += dt_s;
        if command.walk {
            if self.elapsed_s >= self.config.stand_time_s {
                self.gait.start();
            }
        } else {
            self.gait.stop();
        }
        self.gait.advance(dt_s);
    }

    /// Mean ground point height of the feet in stance (kept while none is).
    fn update_ground_height(&mut self, kin: &TickKinematics) {
        let contact = self.gait.contact();
        let (sum, count) = (0..Leg::COUNT)
            .filter(|&leg| contact[leg])
            .fold((0.0, 0usize), |(s, c), leg| (s + kin.foot_w[leg].z, c + 1));
        if count > 0 {
            self.ground_height_m = Some(sum / count as f64 - self.robot.legs.foot_radius_m);
        }
    }

    fn ground_height_m(&self) -> f64 {
        self.ground_height_m.unwrap_or(0.0)
    }

    /// The commanded velocity in the world frame (zero unless the gait is walking).
    fn com_vel_ref_w_mps(&self, kin: &TickKinematics, command: &Command) -> Vector3<f64> {
        if self.gait.mode() != GaitMode::Walking {
            return Vector3::zeros();
        }
        let (s, c) = kin.yaw_rad.sin_cos();
        let v = command.vel_b_mps;
        Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, 0.0)
    }

    /// Integrates the velocity error (heading frame, clamped) while walking and returns the
    /// MPC's velocity reference: the command plus the correction. The SRBD model knows no
    /// joint friction or damping; they drag the stance legs, and the integral removes the
    /// resulting steady speed shortfall. Reset whenever the gait is not walking.
    fn integrate_velocity_error(
        &mut self,
        dt_s: f64,
        kin: &TickKinematics,
        com_vel_ref_w_mps: &Vector3<f64>,
    ) -> Vector3<f64> {
        let gain = self.config.velocity_integral.gain_per_s;
        if self.gait.mode() != GaitMode::Walking || gain == 0.0 {
            self.velocity_integral_h_mps = Vector2::zeros();
            return *com_vel_ref_w_mps;
        }
        let (s, c) = kin.yaw_rad.sin_cos();
        let error_w = com_vel_ref_w_mps - kin.com_vel_w_mps;
        let error_h = Vector2::new(
            c * error_w.x + s * error_w.y,
            -s * error_w.x + c * error_w.y,
        );
        let limit = self.config.velocity_integral.limit_mps;
        self.velocity_integral_h_mps = (self.velocity_integral_h_mps + error_h * (gain * dt_s))
            .map(|v| v.clamp(-limit, limit));
        let i = self.velocity_integral_h_mps;
        com_vel_ref_w_mps + Vector3::new(c * i.x - s * i.y, s * i.x + c * i.y, 0.0)
    }

    /// First-order low-pass of the hook force
    /// ([`ArmWrenchConfig::filter_time_constant_s`]; the hook position is not
    /// filtered), plus the weight of [`ArmWrenchConfig::payload_offset_kg`].
    fn filter_wrench(&mut self, dt_s: f64, raw: &ArmWrenchEstimate) -> ArmWrenchEstimate {
        let tau_s = self.config.arm_wrench.filter_time_constant_s;
        let filtered = match self.hook_force_filtered_w_n {
            Some(previous) if tau_s > 0.0 => {
                previous + (raw.hook_force_w_n - previous) * (dt_s / (tau_s + dt_s))
            }
            _ => raw.hook_force_w_n,
        };
        self.hook_force_filtered_w_n = Some(filtered);
        // A mis-known payload: its weight error is added to what the controller believes.
        let offset_w_n = Vector3::new(
            0.0,
            0.0,
            -self.config.arm_wrench.payload_offset_kg * GRAVITY_MPS2,
        );
        ArmWrenchEstimate {
            hook_force_w_n: filtered + offset_w_n,
            ..*raw
        }
    }

    /// Payload mass implied by the vertical hook force and the CoM of robot and payload.
    fn loaded_com(&self, kin: &TickKinematics, wrench: &ArmWrenchEstimate) -> (f64, Vector3<f64>) {
        let load_kg = (-wrench.hook_force_w_n.z / GRAVITY_MPS2).max(0.0);
        let m = self.robot.mass_kg;
        (
            load_kg,
            (kin.com_pos_w_m * m + wrench.hook_pos_w_m * load_kg) / (m + load_kg),
        )
    }

    /// This tick's foothold rule: the planner, the ground, the heading and the centre of the
    /// hip pattern.
    fn foothold_rule(
        &self,
        kin: &TickKinematics,
        state: &RobotState,
        wrench: &ArmWrenchEstimate,
        com_vel_ref_w_mps: &Vector3<f64>,
    ) -> FootholdRule {
        let centre_w = match self.config.footholds.centre {
            FootholdCentre::Trunk => state.base_pos_w_m,
            // The hip pattern (given about the trunk origin) is centred on the loaded CoM.
            FootholdCentre::LoadedCom if self.config.arm_wrench.enabled => {
                self.loaded_com(kin, wrench).1
            }
            FootholdCentre::LoadedCom => kin.com_pos_w_m,
        };
        FootholdRule {
            planner: self.footholds,
            stance_duration_s: self.gait.params().stance_duration_s(),
            ground_height_m: self.ground_height_m(),
            nominal_height_m: self.robot.nominal_trunk_height_m,
            yaw_rad: kin.yaw_rad,
            centre_w,
            base_vel_w: state.base_linvel_w_mps,
            com_vel_ref_w_mps: *com_vel_ref_w_mps,
            hip_pos_b_m: self.robot.legs.hip_pos_b_m,
        }
    }

    /// Lift-off: record the foot and build its swing curve to the foothold; during the swing:
    /// follow the foothold; touchdown: drop the curve. Returns whether any leg changed contact.
    fn update_swings(
        &mut self,
        kin: &TickKinematics,
        footholds: &FootholdRule,
    ) -> Result<bool, ControllerError> {
        let mut changed = false;
        for leg in Leg::ALL {
            let i = leg.index();
            let phase = self.gait.leg_phase(leg);
            match self.gait.transition(leg) {
                Some(LegTransition::TouchDown) => {
                    self.swings[i] = None;
                    changed = true;
                }
                Some(LegTransition::LiftOff) => changed = true,
                None => {}
            }
            if phase.in_stance {
                self.swings[i] = None;
                continue;
            }
            // The curve aims slightly below the ground so that the tracking lag of the PD does
            // not leave the foot in the air at the scheduled touchdown.
            let target_w = footholds.touchdown_w(leg, phase.time_remaining_s)
                - Vector3::new(0.0, 0.0, self.config.swing.touchdown_depth_m);
            match &mut self.swings[i] {
                None => {
                    // Lift-off (the scheduler never starts a leg mid-swing): the curve starts
                    // at the foot's current position.
                    let duration_s = phase.phase_duration_s.max(f64::EPSILON);
                    self.swings[i] = Some(SwingTrajectory::new(
                        kin.foot_w[i],
                        target_w,
                        self.config.swing.height_m,
                        duration_s,
                    )?);
                }
                Some(swing) => {
                    let t_s = phase.time_in_phase_s;
                    if t_s < self.config.swing.retarget_until_phase * swing.duration_s() {
                        swing.retarget(t_s, target_w)?;
                    }
                }
            }
        }
        Ok(changed)
    }

    fn mpc_due(&mut self, contact_changed: bool) -> bool {
        let first = self.mpc.stats().solves == 0;
        let due = first
            || self.ticks_since_solve + 1 >= self.config.mpc_period_ticks
            || (contact_changed && self.config.mpc.solve_on_contact_change);
        self.ticks_since_solve = if due { 0 } else { self.ticks_since_solve + 1 };
        due
    }

    /// Plans contacts and feet over the horizon and solves the MPC.
    fn solve_mpc(
        &mut self,
        kin: &TickKinematics,
        state: &RobotState,
        footholds: &FootholdRule,
        mpc_vel_ref_w_mps: &Vector3<f64>,
        command: &Command,
        wrench: &ArmWrenchEstimate,
    ) -> Result<(), ControllerError> {
        let dt_s = self.config.mpc.step_s;
        self.gait.contact_plan(dt_s, dt_s, &mut self.contact_plan);
        let radius = self.robot.legs.foot_radius_m;
        let down = Vector3::new(0.0, 0.0, radius);
        let depth = Vector3::new(0.0, 0.0, self.config.swing.touchdown_depth_m);
        let current_w = kin.foot_w.map(|p| p - down);
        let swing_target_w: [Vector3<f64>; Leg::COUNT] = std::array::from_fn(|i| {
            self.swings[i].map_or(kin.foot_w[i], |s| s.target_w() + depth) - down
        });
        let predict = |leg: usize, t_s: f64| footholds.touchdown_w(Leg::ALL[leg], t_s) - down;
        foot_plan::fill_foot_plan(
            &self.contact_plan,
            dt_s,
            dt_s,
            &current_w,
            &swing_target_w,
            predict,
            &mut self.foot_plan_w,
        );
        let (hook_force_w_n, hook_pos_w_m) = if self.config.arm_wrench.enabled {
            (wrench.hook_force_w_n, wrench.hook_pos_w_m)
        } else {
            (Vector3::zeros(), kin.com_pos_w_m)
        };
        let input = MpcInput {
            com_pos_w_m: kin.com_pos_w_m,
            com_vel_w_mps: kin.com_vel_w_mps,
            rpy_rad: kin.rpy_rad,
            angvel_w_radps: kin.angvel_w_radps,
            com_vel_ref_w_mps: *mpc_vel_ref_w_mps,
            yaw_rate_ref_radps: if self.gait.mode() == GaitMode::Walking {
                command.yaw_rate_radps
            } else {
                0.0
            },
            com_height_ref_m: self.robot.nominal_trunk_height_m + self.robot.com_offset_b_m.z,
            rpy_ref_rad: Vector3::new(0.0, 0.0, kin.yaw_rad),
            contact_plan: &self.contact_plan,
            foot_pos_w_m: &self.foot_plan_w,
            hook_force_w_n,
            hook_pos_w_m,
            ext_torque_w_nm: Vector3::zeros(),
            arm_q_rad: state.arm_q_rad,
            arm_dq_radps: state.arm_dq_radps,
        };
        let solution = self.mpc.solve(&input)?;
        self.grf_w_n = solution.grf_w_n;
        Ok(())
    }

    /// Stance and swing torques for all legs, clamped.
    fn leg_torques(
        &mut self,
        kin: &TickKinematics,
        state: &RobotState,
    ) -> Result<JointTorques, ControllerError> {
        let gravity_b = kin
            .rot_w
            .inverse_transform_vector(&Vector3::new(0.0, 0.0, -GRAVITY_MPS2));
        let mut torques = [0.0; NUM_LEG_JOINTS];
        for leg in Leg::ALL {
            let i = leg.index();
            let phase = self.gait.leg_phase(leg);
            let mut tau = match (&self.swings[i], phase.in_stance) {
                (Some(swing), false) => {
                    let sample = swing.sample(phase.time_in_phase_s);
                    self.telemetry.swing_targets_w[i] = Some(sample);
                    let target_b = FootTargetB::from_world(
                        &sample.pos_w,
                        &sample.vel_w,
                        &sample.acc_w,
                        &state.base_pos_w_m,
                        &kin.rot_w,
                        &state.base_linvel_w_mps,
                        &state.base_angvel_b_radps,
                    );
                    swing_torques_nm(
                        &kin.jac_b[i],
                        &kin.foot_b[i],
                        &state.leg_dq_radps(i),
                        &target_b,
                        &gravity_b,
                        &self.config.swing,
                    )
                }
                _ => {
                    self.telemetry.swing_targets_w[i] = None;
                    // The force of the last solve, unless the leg has lifted off since.
                    if !phase.in_stance {
                        self.grf_w_n[i] = Vector3::zeros();
                    }
                    stance_torques_nm(&kin.jac_b[i], &kin.rot_w, &self.grf_w_n[i])
                }
            };
            if let Some(j) = tau.iter().position(|t| !t.is_finite()) {
                return Err(ControllerError::NonFiniteTorque { joint: 3 * i + j });
            }
            self.telemetry.torque_clamped[i] = self
                .robot
                .legs
                .clamp_torques(&mut tau, self.config.torque_limit_ratio);
            torques[3 * i..3 * i + 3].copy_from_slice(&tau);
        }
        Ok(torques)
    }

    fn record_telemetry(
        &mut self,
        kin: &TickKinematics,
        com_vel_ref_w_mps: &Vector3<f64>,
        raw_wrench: &ArmWrenchEstimate,
        wrench: &ArmWrenchEstimate,
        mpc_solved: bool,
    ) {
        let (payload_mass_estimate_kg, loaded_com_pos_w_m) = self.loaded_com(kin, wrench);
        let contact = self.gait.contact();
        let depth = Vector3::new(0.0, 0.0, self.config.swing.touchdown_depth_m);
        let t = &mut self.telemetry;
        t.elapsed_s = self.elapsed_s;
        t.contact = contact;
        t.foot_pos_w_m = kin.foot_w;
        t.footholds_w_m =
            std::array::from_fn(|i| self.swings[i].map_or(kin.foot_w[i], |s| s.target_w() + depth));
        t.grf_w_n = std::array::from_fn(|i| {
            if contact[i] {
                self.grf_w_n[i]
            } else {
                Vector3::zeros()
            }
        });
        t.wrench = *raw_wrench;
        t.hook_force_filtered_w_n = wrench.hook_force_w_n;
        t.payload_mass_estimate_kg = payload_mass_estimate_kg;
        t.loaded_com_pos_w_m = loaded_com_pos_w_m;
        t.wrench_used = self.config.arm_wrench.enabled;
        t.com_pos_w_m = kin.com_pos_w_m;
        t.com_vel_w_mps = kin.com_vel_w_mps;
        t.com_vel_ref_w_mps = *com_vel_ref_w_mps;
        t.ground_height_m = self.ground_height_m.unwrap_or(0.0);
        t.mpc_solved = mpc_solved;
    }
}

/// The foothold rule of one tick (a small copy, so that it can be used while the plan
/// buffers are borrowed).
struct FootholdRule {
    planner: FootholdPlanner,
    stance_duration_s: f64,
    ground_height_m: f64,
    nominal_height_m: f64,
    yaw_rad: f64,
    /// The point the hip pattern is centred on (trunk origin or loaded CoM), world, m.
    centre_w: Vector3<f64>,
    base_vel_w: Vector3<f64>,
    com_vel_ref_w_mps: Vector3<f64>,
    hip_pos_b_m: [Vector3<f64>; Leg::COUNT],
}

impl FootholdRule {
    /// Touchdown (foot centre) of `leg` if it lands `t_s` from now: the Raibert rule around
    /// where its hip will be by then, moving at the commanded velocity (yaw-only heading
    /// frame).
    fn touchdown_w(&self, leg: Leg, t_s: f64) -> Vector3<f64> {
        let hip_b = self.hip_pos_b_m[leg.index()];
        let (s, c) = self.yaw_rad.sin_cos();
        let t_s = if t_s.is_finite() { t_s } else { 0.0 };
        let hip_w = Vector3::new(c * hip_b.x - s * hip_b.y, s * hip_b.x + c * hip_b.y, 0.0);
        let input = FootholdInput {
            reference_w: self.centre_w + hip_w + self.com_vel_ref_w_mps * t_s,
            yaw_rad: self.yaw_rad,
            v_cmd_w: self.com_vel_ref_w_mps.xy(),
            v_meas_w: self.base_vel_w.xy(),
            stance_duration_s: self.stance_duration_s,
            nominal_height_m: self.nominal_height_m,
        };
        self.planner.touchdown_w(
            leg,
            &input,
            &FlatGround {
                height_m: self.ground_height_m,
            },
        )
    }
}

/// The controller can move to another thread (e.g. a robot's control thread).
const _: () = {
    const fn assert_send<T: Send>() {}
    assert_send::<Controller>();
};
