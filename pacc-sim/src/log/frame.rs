//! Plain-data inputs of the run log: one [`LogFrame`] per control tick and the file's
//! [`LogMetadata`].
//!
//! Nothing here refers to the simulator or to controller types (the support kind is the
//! metrics' own): the episode loop copies what it has into these fields. Units are SI; `_w` is the world frame (x forward, y left, z up, ground
//! at z = 0), `_b` the trunk (base) frame. Per-leg arrays are ordered FL, FR, RL, RR and per-leg
//! joints hip (abduction), thigh, calf.

pub use pacc_metrics::SupportKind;

/// Number of legs.
pub const N_LEGS: usize = 4;
/// Number of leg joints (4 legs x hip, thigh, calf).
pub const N_LEG_JOINTS: usize = 12;
/// Number of passive-arm joints (yaw, pitch, pitch).
pub const N_ARM_JOINTS: usize = 3;
/// Maximum number of vertices of the support polygon (one per stance foot).
pub const MAX_SUPPORT_POINTS: usize = 4;

/// Statistics of one MPC solve, present on the ticks where the MPC ran.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MpcSolveLog {
    /// Wall-clock solve time (us).
    pub solve_time_us: f64,
    /// Solver iterations.
    pub iterations: u32,
    /// Solver status as reported by the MPC (for example `solved`, `max_iterations`).
    pub status: &'static str,
}

/// Everything logged for one control tick.
///
/// The robot's body poses for `/tf` are passed next to the frame
/// ([`super::RunLogger::log_with_bodies`]).
///
/// [`Default`] is a robot at rest at the world origin with an identity orientation, every other
/// quantity zero and no support.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogFrame {
    /// Simulation time (s), finite and >= 0; it becomes the messages' log time.
    pub time_s: f64,
    /// Trunk origin in the world frame (m).
    pub base_pos_w: [f64; 3],
    /// Trunk orientation, world from body, as a unit quaternion (w, x, y, z).
    pub base_quat_wxyz: [f64; 4],
    /// Trunk linear velocity in the world frame (m/s).
    pub base_linvel_w: [f64; 3],
    /// Trunk angular velocity in the body frame (rad/s).
    pub base_angvel_b: [f64; 3],
    /// Centre of mass of the robot without the payload, world frame (m).
    pub com_w: [f64; 3],
    /// Leg joint positions (rad), FL, FR, RL, RR x hip, thigh, calf.
    pub joint_q_rad: [f64; N_LEG_JOINTS],
    /// Leg joint velocities (rad/s), same order.
    pub joint_dq_radps: [f64; N_LEG_JOINTS],
    /// Leg joint torques applied (N m), same order.
    pub joint_tau_nm: [f64; N_LEG_JOINTS],
    /// Passive-arm joint positions (rad), joints 1 (yaw), 2, 3 (pitch).
    pub arm_q_rad: [f64; N_ARM_JOINTS],
    /// Passive-arm joint velocities (rad/s).
    pub arm_dq_radps: [f64; N_ARM_JOINTS],
    /// Force on the robot at the hook estimated by the controller, world frame (N).
    pub ee_force_est_w: [f64; 3],
    /// Force on the robot at the hook measured in the simulator, world frame (N).
    pub ee_force_true_w: [f64; 3],
    /// Hook position, world frame (m).
    pub hook_pos_w: [f64; 3],
    /// Payload centre of mass, world frame (m).
    pub payload_pos_w: [f64; 3],
    /// ZMP on the ground from the simulator's ground truth (m); `None` when undefined.
    pub zmp_w: Option<[f64; 2]>,
    /// ZMP from the controller's own estimates (m); `None` when undefined.
    pub zmp_est_w: Option<[f64; 2]>,
    /// Signed distance from `zmp_w` to the support boundary (m), > 0 inside.
    pub zmp_margin_m: Option<f64>,
    /// Shape of the support region.
    pub support_kind: SupportKind,
    /// Support-polygon vertices on the ground (m); the first `support_count` are valid.
    pub support_polygon_w: [[f64; 2]; MAX_SUPPORT_POINTS],
    /// Number of valid vertices in `support_polygon_w` (0..=4).
    pub support_count: usize,
    /// Foot-centre positions, world frame (m).
    pub feet_pos_w: [[f64; 3]; N_LEGS],
    /// Feet in contact in the simulator.
    pub contact_true: [bool; N_LEGS],
    /// Feet planned in stance by the gait.
    pub contact_planned: [bool; N_LEGS],
    /// Ground reaction force on each foot measured in the simulator, world frame (N).
    pub grf_true_w: [[f64; 3]; N_LEGS],
    /// Ground reaction force on each foot commanded by the MPC, world frame (N).
    pub grf_mpc_w: [[f64; 3]; N_LEGS],
    /// Statistics of the MPC solve done on this tick, if any.
    pub mpc: Option<MpcSolveLog>,
    /// Number of failed MPC solves since the start of the run.
    pub mpc_failures_total: u64,
}

impl Default for LogFrame {
    fn default() -> Self {
        Self {
            time_s: 0.0,
            base_pos_w: [0.0; 3],
            base_quat_wxyz: [1.0, 0.0, 0.0, 0.0],
            base_linvel_w: [0.0; 3],
            base_angvel_b: [0.0; 3],
            com_w: [0.0; 3],
            joint_q_rad: [0.0; N_LEG_JOINTS],
            joint_dq_radps: [0.0; N_LEG_JOINTS],
            joint_tau_nm: [0.0; N_LEG_JOINTS],
            arm_q_rad: [0.0; N_ARM_JOINTS],
            arm_dq_radps: [0.0; N_ARM_JOINTS],
            ee_force_est_w: [0.0; 3],
            ee_force_true_w: [0.0; 3],
            hook_pos_w: [0.0; 3],
            payload_pos_w: [0.0; 3],
            zmp_w: None,
            zmp_est_w: None,
            zmp_margin_m: None,
            support_kind: SupportKind::None,
            support_polygon_w: [[0.0; 2]; MAX_SUPPORT_POINTS],
            support_count: 0,
            feet_pos_w: [[0.0; 3]; N_LEGS],
            contact_true: [false; N_LEGS],
            contact_planned: [false; N_LEGS],
            grf_true_w: [[0.0; 3]; N_LEGS],
            grf_mpc_w: [[0.0; 3]; N_LEGS],
            mpc: None,
            mpc_failures_total: 0,
        }
    }
}

impl LogFrame {
    /// The valid support-polygon vertices (at most [`MAX_SUPPORT_POINTS`]).
    pub fn support_points(&self) -> &[[f64; 2]] {
        &self.support_polygon_w[..self.support_count.min(MAX_SUPPORT_POINTS)]
    }
}

/// What identifies a run, written once into the file as the MCAP metadata records `scenario`
/// (keys `name`, `toml`, `seed`) and `software` (keys `name`, `version`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogMetadata {
    /// Scenario name (for example the file stem `cdc_2kg`).
    pub scenario_name: String,
    /// Full text of the scenario TOML file as run.
    pub scenario_toml: String,
    /// Seed of the run.
    pub seed: u64,
    /// Name of the program that wrote the file.
    pub software_name: String,
    /// Version of the program that wrote the file.
    pub software_version: String,
}

impl LogMetadata {
    /// Metadata for a run of this crate's version.
    ///
    /// ```
    /// use pacc_sim::log::LogMetadata;
    /// let meta = LogMetadata::new("cdc_2kg", "gait = \"crawl\"\n", 7);
    /// assert_eq!(meta.software_name, "pacc-sim");
    /// assert_eq!(meta.seed, 7);
    /// ```
    pub fn new(scenario_name: &str, scenario_toml: &str, seed: u64) -> Self {
        Self {
            scenario_name: scenario_name.to_owned(),
            scenario_toml: scenario_toml.to_owned(),
            seed,
            software_name: env!("CARGO_PKG_NAME").to_owned(),
            software_version: env!("CARGO_PKG_VERSION").to_owned(),
        }
    }
}
