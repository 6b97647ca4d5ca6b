//! Plain-data inputs of the run log: one [`LogFrame`] per control tick and the file's
//! [`LogMetadata`]. The frame is the one declaration of every logged quantity.
//!
//! Nothing here refers to the simulator or to controller types (the support kind is the
//! metrics' own): the episode loop copies what it has into these fields. Units are SI; `_w` is the world frame (x forward, y left, z up, ground
//! at z = 0), `_b` the trunk (base) frame. Per-leg arrays are ordered FL, FR, RL, RR and per-leg
//! joints hip (abduction), thigh, calf.

pub use pacc_metrics::SupportKind;

use super::channel::Topic;
use super::record::log_frame;
pub use super::record::{SupportPolygon, SupportShape, MAX_SUPPORT_POINTS};
use nalgebra::{Quaternion, UnitQuaternion};

/// Number of legs.
pub const N_LEGS: usize = 4;
/// Number of leg joints (4 legs x hip, thigh, calf).
pub const N_LEG_JOINTS: usize = 12;
/// Number of passive-arm joints (yaw, pitch, pitch).
pub const N_ARM_JOINTS: usize = 3;

log_frame! {
    /// Everything logged for one control tick, declared once: the fields below are the frame's,
    /// grouped by the JSON channel that carries them; each channel's message and JSON Schema are
    /// generated from this list (the doc comment of a field is its schema's description).
    ///
    /// The robot's body poses for `/tf` are passed next to the frame
    /// ([`super::RunLogger::log_with_bodies`]); the leg joints go to `/joint_states`.
    ///
    /// [`Default`] is a robot at rest at the world origin with an identity orientation, every
    /// other quantity zero and no support.
    plain {
        /// Simulation time (s), finite and >= 0; it becomes the messages' log time.
        time_s: f64 = 0.0,
        /// Leg joint positions (rad), FL, FR, RL, RR x hip, thigh, calf.
        joint_q_rad: [f64; N_LEG_JOINTS] = [0.0; N_LEG_JOINTS],
        /// Leg joint velocities (rad/s), same order.
        joint_dq_radps: [f64; N_LEG_JOINTS] = [0.0; N_LEG_JOINTS],
        /// Leg joint torques applied (N m), same order.
        joint_tau_nm: [f64; N_LEG_JOINTS] = [0.0; N_LEG_JOINTS],
        /// An MPC solve was done on this tick (then `/mpc` carries the `mpc_*` fields).
        mpc_solved: bool = false,
        /// The run has disturbance events (then `/disturbance` is written).
        has_events: bool = false,
    }

    /// Trunk pose and twist and the robot's centre of mass (payload excluded).
    channel Base Base {
        /// Trunk origin, world frame (m).
        base_pos_w_m: [f64; 3] = [0.0; 3],
        /// Trunk orientation, world from body, as a unit quaternion (w, x, y, z).
        base_quat_wxyz: [f64; 4] = [1.0, 0.0, 0.0, 0.0],
        /// Trunk linear velocity, world frame (m/s).
        base_linvel_w_mps: [f64; 3] = [0.0; 3],
        /// Trunk angular velocity, body frame (rad/s).
        base_angvel_b_radps: [f64; 3] = [0.0; 3],
        /// Centre of mass of the robot without the payload, world frame (m).
        com_pos_w_m: [f64; 3] = [0.0; 3],
    }
    derived {
        /// Roll, pitch, yaw (rad), Z-Y-X Euler angles of base_quat_wxyz.
        base_rpy_rad: [f64; 3] = |f| roll_pitch_yaw_rad(&f.base_quat_wxyz),
    }

    /// Passive arm joint states, hook and payload positions.
    channel Arm Arm {
        /// Passive-arm joint positions (rad): joint 1 (yaw), 2, 3 (pitch).
        arm_q_rad: [f64; N_ARM_JOINTS] = [0.0; N_ARM_JOINTS],
        /// Passive-arm joint velocities (rad/s).
        arm_dq_radps: [f64; N_ARM_JOINTS] = [0.0; N_ARM_JOINTS],
        /// Hook position, world frame (m).
        hook_pos_w_m: [f64; 3] = [0.0; 3],
        /// Payload centre of mass, world frame (m).
        payload_pos_w_m: [f64; 3] = [0.0; 3],
    }

    /// Force on the robot at the hook: the simulator's and the controller's estimate.
    channel HookForce HookForce {
        /// Force on the robot at the hook in the simulator, world frame (N).
        hook_force_w_n: [f64; 3] = [0.0; 3],
        /// Force on the robot at the hook estimated by the controller, world frame (N).
        hook_force_estimate_w_n: [f64; 3] = [0.0; 3],
    }
    derived {
        /// Horizontal magnitude of hook_force_w_n (N).
        hook_force_xy_n: f64 = |f| f.hook_force_w_n[0].hypot(f.hook_force_w_n[1]),
        /// Horizontal magnitude of hook_force_estimate_w_n (N).
        hook_force_estimate_xy_n: f64 =
            |f| f.hook_force_estimate_w_n[0].hypot(f.hook_force_estimate_w_n[1]),
    }

    /// ZMP (simulator and controller estimate), ZMP margin and support polygon.
    channel Zmp Zmp {
        /// ZMP on the ground from the simulator, world frame (m); null when undefined.
        zmp_w_m: Option<[f64; 2]> = None,
        /// ZMP with the controller's hook-force estimate, world frame (m); null when undefined.
        zmp_estimate_w_m: Option<[f64; 2]> = None,
        /// Signed distance from zmp_w_m to the support boundary (m), > 0 inside.
        zmp_margin_m: Option<f64> = None,
        /// Shape of the support region.
        support_kind: SupportShape = SupportShape(SupportKind::None),
        /// Support polygon vertices on the ground, world frame (m).
        support_polygon_w_m: SupportPolygon = SupportPolygon::default(),
    }

    /// Foot contacts, foot positions and ground reaction forces, legs FL, FR, RL, RR.
    channel Contacts Contacts {
        /// Feet in contact in the simulator.
        contact: [bool; N_LEGS] = [false; N_LEGS],
        /// Feet planned in stance by the gait.
        contact_planned: [bool; N_LEGS] = [false; N_LEGS],
        /// Foot centres, world frame (m).
        feet_pos_w_m: [[f64; 3]; N_LEGS] = [[0.0; 3]; N_LEGS],
        /// Ground reaction force on each foot in the simulator, world frame (N).
        grf_w_n: [[f64; 3]; N_LEGS] = [[0.0; 3]; N_LEGS],
        /// Ground reaction force on each foot planned by the MPC, world frame (N).
        grf_mpc_w_n: [[f64; 3]; N_LEGS] = [[0.0; 3]; N_LEGS],
    }

    /// What the scenario's events apply on this step.
    channel Disturbance Disturbance {
        /// Push on the trunk at its centre of mass, world frame (N).
        push_force_w_n: [f64; 3] = [0.0; 3],
        /// Force of a hook impulse on the payload at the hook, world frame (N).
        hook_impulse_force_w_n: [f64; 3] = [0.0; 3],
        /// Payload mass (kg).
        payload_mass_kg: f64 = 0.0,
        /// Some event acts on this step.
        event_active: bool = false,
    }

    /// Statistics of one MPC solve (written on the ticks with a solve, `mpc_solved`).
    channel Mpc Mpc {
        /// Wall-clock solve time (us).
        mpc_solve_time_us: f64 = 0.0,
        /// Solver iterations.
        mpc_iterations: u32 = 0,
        /// Solver status (`solved`, `almost_solved` or the reason of a failure).
        mpc_status: &'static str = "none",
        /// Failed MPC solves since the start of the run.
        mpc_failures_total: u64 = 0,
    }
}

impl LogFrame {
    /// The valid support-polygon vertices (at most [`MAX_SUPPORT_POINTS`]).
    pub fn support_points(&self) -> &[[f64; 2]] {
        self.support_polygon_w_m.points()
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

/// Roll, pitch, yaw (Z-Y-X Euler angles, rad) of a (w, x, y, z) quaternion, normalised first;
/// a non-finite or (near) zero quaternion has no orientation and gives NaN angles.
pub fn roll_pitch_yaw_rad(quat_wxyz: &[f64; 4]) -> [f64; 3] {
    let [w, x, y, z] = *quat_wxyz;
    let q = Quaternion::new(w, x, y, z);
    let norm = q.norm();
    if !(norm.is_finite() && norm > 1e-9) {
        return [f64::NAN; 3];
    }
    let (roll, pitch, yaw) = UnitQuaternion::from_quaternion(q).euler_angles();
    [roll, pitch, yaw]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_of_a_pure_pitch() {
        let half = 0.1_f64;
        let rpy = roll_pitch_yaw_rad(&[half.cos(), 0.0, half.sin(), 0.0]);
        assert!(rpy[0].abs() < 1e-12);
        assert!((rpy[1] - 0.2).abs() < 1e-12);
        assert!(rpy[2].abs() < 1e-12);
        // Not normalised: same angles.
        let scaled = roll_pitch_yaw_rad(&[2.0 * half.cos(), 0.0, 2.0 * half.sin(), 0.0]);
        assert!((scaled[1] - 0.2).abs() < 1e-12);
        for q in [
            [0.0; 4],
            [f64::NAN, 0.0, 0.0, 0.0],
            [f64::INFINITY, 0.0, 0.0, 0.0],
        ] {
            assert!(roll_pitch_yaw_rad(&q).iter().all(|a| a.is_nan()), "{q:?}");
        }
    }
}
