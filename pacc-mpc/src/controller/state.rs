//! What the robot tells the controller each tick, and what it is asked to do.

use nalgebra::{UnitQuaternion, Vector2, Vector3};

use super::{ControllerError, RobotParams};
use pacc_gait::Leg;

/// Number of leg joints (FL, FR, RL, RR x hip, thigh, calf).
pub const NUM_LEG_JOINTS: usize = 12;

/// Joint torques for the 12 leg joints, N m, order FL, FR, RL, RR x (hip, thigh, calf).
pub type JointTorques = [f64; NUM_LEG_JOINTS];

/// The measured (or estimated) state of the robot at one control tick.
///
/// From MuJoCo: `base_pos_w_m` = qpos[0..3], `base_quat_w` = qpos[3..7] (w, x, y, z),
/// `base_linvel_w_mps` = qvel[0..3] (world frame), `base_angvel_b_radps` = qvel[3..6] (the free joint's
/// angular velocity is in the body frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotState {
    /// Time, s (informational; the controller integrates the tick `dt_s`).
    pub time_s: f64,
    /// Trunk origin position, world frame, m.
    pub base_pos_w_m: Vector3<f64>,
    /// Trunk orientation (trunk -> world).
    pub base_quat_w: UnitQuaternion<f64>,
    /// Trunk origin velocity, world frame, m/s.
    pub base_linvel_w_mps: Vector3<f64>,
    /// Trunk angular velocity, trunk frame, rad/s.
    pub base_angvel_b_radps: Vector3<f64>,
    /// Leg joint angles, rad, order FL, FR, RL, RR x (hip, thigh, calf).
    pub joint_q_rad: [f64; NUM_LEG_JOINTS],
    /// Leg joint rates, rad/s, same order.
    pub joint_dq_radps: [f64; NUM_LEG_JOINTS],
    /// Passive arm joint angles (yaw, pitch, pitch), rad.
    pub arm_q_rad: [f64; 3],
    /// Passive arm joint rates, rad/s.
    pub arm_dq_radps: [f64; 3],
}

impl RobotState {
    /// A standing state at rest: trunk level at `(0, 0, nominal_trunk_height_m)`, every foot
    /// sphere resting on flat ground at z = 0 straight under its thigh joint (joint angles from
    /// the legs' inverse kinematics; about (0, 0.86, -1.72) rad for Aliengo), the arm at q = 0.
    ///
    /// Returns `None` if the legs cannot reach the ground at that height.
    pub fn standing(robot: &RobotParams) -> Option<Self> {
        let legs = &robot.legs;
        let h = robot.nominal_trunk_height_m;
        let mut joint_q_rad = [0.0; NUM_LEG_JOINTS];
        for leg in 0..Leg::COUNT {
            let hip = legs.hip_pos_b_m[leg];
            let foot_b = Vector3::new(
                hip.x,
                hip.y + Leg::ALL[leg].lateral_sign() * legs.thigh_offset_m,
                legs.foot_radius_m - h,
            );
            let q = legs.inverse_kinematics(leg, &foot_b)?;
            joint_q_rad[3 * leg..3 * leg + 3].copy_from_slice(&q);
        }
        Some(Self {
            time_s: 0.0,
            base_pos_w_m: Vector3::new(0.0, 0.0, h),
            base_quat_w: UnitQuaternion::identity(),
            base_linvel_w_mps: Vector3::zeros(),
            base_angvel_b_radps: Vector3::zeros(),
            joint_q_rad,
            joint_dq_radps: [0.0; NUM_LEG_JOINTS],
            arm_q_rad: [0.0; 3],
            arm_dq_radps: [0.0; 3],
        })
    }

    /// Joint angles of leg `leg` (0..3) as (hip, thigh, calf).
    pub fn leg_q_rad(&self, leg: usize) -> [f64; 3] {
        [
            self.joint_q_rad[3 * leg],
            self.joint_q_rad[3 * leg + 1],
            self.joint_q_rad[3 * leg + 2],
        ]
    }

    /// Joint rates of leg `leg` (0..3).
    pub fn leg_dq_radps(&self, leg: usize) -> [f64; 3] {
        [
            self.joint_dq_radps[3 * leg],
            self.joint_dq_radps[3 * leg + 1],
            self.joint_dq_radps[3 * leg + 2],
        ]
    }

    /// Err naming the first non-finite field (the quaternion is checked on its coordinates
    /// w, x, y, z as indices 0..3).
    pub fn validate(&self) -> Result<(), ControllerError> {
        let q = self.base_quat_w.quaternion();
        let fields: [(&'static str, &[f64]); 9] = [
            ("time_s", std::slice::from_ref(&self.time_s)),
            ("base_pos_w_m", self.base_pos_w_m.as_slice()),
            ("base_quat_w", &[q.w, q.i, q.j, q.k]),
            ("base_linvel_w_mps", self.base_linvel_w_mps.as_slice()),
            ("base_angvel_b_radps", self.base_angvel_b_radps.as_slice()),
            ("joint_q_rad", &self.joint_q_rad),
            ("joint_dq_radps", &self.joint_dq_radps),
            ("arm_q_rad", &self.arm_q_rad),
            ("arm_dq_radps", &self.arm_dq_radps),
        ];
        for (field, values) in fields {
            if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(ControllerError::NonFiniteState {
                    field,
                    index,
                    value,
                });
            }
        }
        Ok(())
    }
}

/// What the robot is asked to do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Desired trunk velocity (forward, lateral) in the heading (yaw-only) frame, m/s.
    pub vel_b_mps: Vector2<f64>,
    /// Desired yaw rate, rad/s.
    pub yaw_rate_radps: f64,
    /// Walk (run the gait) or stand (all feet down).
    pub walk: bool,
}

impl Command {
    /// Stand still.
    pub fn stand() -> Self {
        Self {
            vel_b_mps: Vector2::zeros(),
            yaw_rate_radps: 0.0,
            walk: false,
        }
    }

    /// Walk at `forward_mps` straight ahead.
    pub fn walk_forward(forward_mps: f64) -> Self {
        Self {
            vel_b_mps: Vector2::new(forward_mps, 0.0),
            yaw_rate_radps: 0.0,
            walk: true,
        }
    }

    /// Err naming the first non-finite field.
    pub fn validate(&self) -> Result<(), ControllerError> {
        let fields = [
            ("vel_b_mps.x", self.vel_b_mps.x),
            ("vel_b_mps.y", self.vel_b_mps.y),
            ("yaw_rate_radps", self.yaw_rate_radps),
        ];
        for (field, value) in fields {
            if !value.is_finite() {
                return Err(ControllerError::NonFiniteCommand { field, value });
            }
        }
        Ok(())
    }
}

impl Default for Command {
    fn default() -> Self {
        Self::stand()
    }
}
