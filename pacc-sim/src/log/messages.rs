//! JSON bodies of the project channels (`/base`, `/arm`, `/ee_force`, `/zmp`, `/contacts`,
//! `/mpc`), borrowed from a [`LogFrame`] so that encoding does not copy or allocate.
//! `serde_json` writes non-finite numbers as `null`. Also the `/joint_states` message
//! (`foxglove.JointStates`).

use foxglove::messages::{JointState, JointStates, Timestamp};
use nalgebra::{Quaternion, UnitQuaternion};
use serde::Serialize;

use super::frame::{LogFrame, MpcSolveLog};
use super::robot::RobotModel;

/// `/joint_states`: the 12 leg joints (position, velocity, applied torque) then the 3 passive
/// arm joints (position, velocity; no actuator, so no effort), named after `robot`.
pub fn joint_states(robot: &RobotModel, f: &LogFrame, stamp: Timestamp) -> JointStates {
    let legs = (0..f.joint_q_rad.len()).map(|j| JointState {
        name: robot.leg_joint_names[j].clone(),
        position: Some(f.joint_q_rad[j]),
        velocity: Some(f.joint_dq_radps[j]),
        acceleration: None,
        effort: Some(f.joint_tau_nm[j]),
    });
    let arm = (0..f.arm_q_rad.len()).map(|j| JointState {
        name: robot.arm_joint_names[j].clone(),
        position: Some(f.arm_q_rad[j]),
        velocity: Some(f.arm_dq_radps[j]),
        acceleration: None,
        effort: None,
    });
    JointStates {
        timestamp: Some(stamp),
        joints: legs.chain(arm).collect(),
    }
}

#[derive(Serialize)]
pub struct Base<'a> {
    time_s: f64,
    base_pos_w: &'a [f64; 3],
    base_quat_wxyz: &'a [f64; 4],
    base_rpy_rad: [f64; 3],
    base_linvel_w: &'a [f64; 3],
    base_angvel_b: &'a [f64; 3],
    com_w: &'a [f64; 3],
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

impl<'a> Base<'a> {
    pub fn new(f: &'a LogFrame) -> Self {
        Self {
            time_s: f.time_s,
            base_pos_w: &f.base_pos_w,
            base_quat_wxyz: &f.base_quat_wxyz,
            base_rpy_rad: roll_pitch_yaw_rad(&f.base_quat_wxyz),
            base_linvel_w: &f.base_linvel_w,
            base_angvel_b: &f.base_angvel_b,
            com_w: &f.com_w,
        }
    }
}

#[derive(Serialize)]
pub struct Arm<'a> {
    time_s: f64,
    arm_q_rad: &'a [f64; 3],
    arm_dq_radps: &'a [f64; 3],
    hook_pos_w: &'a [f64; 3],
    payload_pos_w: &'a [f64; 3],
}

impl<'a> Arm<'a> {
    pub fn new(f: &'a LogFrame) -> Self {
        Self {
            time_s: f.time_s,
            arm_q_rad: &f.arm_q_rad,
            arm_dq_radps: &f.arm_dq_radps,
            hook_pos_w: &f.hook_pos_w,
            payload_pos_w: &f.payload_pos_w,
        }
    }
}

#[derive(Serialize)]
pub struct EeForce<'a> {
    time_s: f64,
    ee_force_est_w: &'a [f64; 3],
    ee_force_true_w: &'a [f64; 3],
    ee_force_est_xy_n: f64,
    ee_force_true_xy_n: f64,
}

impl<'a> EeForce<'a> {
    pub fn new(f: &'a LogFrame) -> Self {
        let xy = |v: &[f64; 3]| v[0].hypot(v[1]);
        Self {
            time_s: f.time_s,
            ee_force_est_w: &f.ee_force_est_w,
            ee_force_true_w: &f.ee_force_true_w,
            ee_force_est_xy_n: xy(&f.ee_force_est_w),
            ee_force_true_xy_n: xy(&f.ee_force_true_w),
        }
    }
}

#[derive(Serialize)]
pub struct Zmp<'a> {
    time_s: f64,
    zmp_w: &'a Option<[f64; 2]>,
    zmp_est_w: &'a Option<[f64; 2]>,
    zmp_margin_m: &'a Option<f64>,
    support_kind: &'static str,
    support_polygon_w: &'a [[f64; 2]],
}

impl<'a> Zmp<'a> {
    pub fn new(f: &'a LogFrame) -> Self {
        Self {
            time_s: f.time_s,
            zmp_w: &f.zmp_w,
            zmp_est_w: &f.zmp_est_w,
            zmp_margin_m: &f.zmp_margin_m,
            support_kind: f.support_kind.as_str(),
            support_polygon_w: f.support_points(),
        }
    }
}

#[derive(Serialize)]
pub struct Contacts<'a> {
    time_s: f64,
    contact_true: &'a [bool; 4],
    contact_planned: &'a [bool; 4],
    feet_pos_w: &'a [[f64; 3]; 4],
    grf_true_w: &'a [[f64; 3]; 4],
    grf_mpc_w: &'a [[f64; 3]; 4],
}

impl<'a> Contacts<'a> {
    pub fn new(f: &'a LogFrame) -> Self {
        Self {
            time_s: f.time_s,
            contact_true: &f.contact_true,
            contact_planned: &f.contact_planned,
            feet_pos_w: &f.feet_pos_w,
            grf_true_w: &f.grf_true_w,
            grf_mpc_w: &f.grf_mpc_w,
        }
    }
}

#[derive(Serialize)]
pub struct Mpc {
    time_s: f64,
    solve_time_us: f64,
    iterations: u32,
    status: &'static str,
    failures_total: u64,
}

impl Mpc {
    pub fn new(f: &LogFrame, solve: &MpcSolveLog) -> Self {
        Self {
            time_s: f.time_s,
            solve_time_us: solve.solve_time_us,
            iterations: solve.iterations,
            status: solve.status,
            failures_total: f.mpc_failures_total,
        }
    }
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

    #[test]
    fn non_finite_numbers_encode_as_null() {
        let frame = LogFrame {
            arm_q_rad: [f64::NAN; 3],
            arm_dq_radps: [f64::INFINITY; 3],
            ..LogFrame::default()
        };
        let text = serde_json::to_string(&Arm::new(&frame)).unwrap();
        let value: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert!(value["arm_q_rad"][0].is_null());
        assert!(value["arm_dq_radps"][2].is_null());
        assert_eq!(value["hook_pos_w"][1], 0.0);
    }

    #[test]
    fn joint_states_name_legs_then_arm() {
        let mut frame = LogFrame::default();
        frame.joint_q_rad[4] = 0.9;
        frame.joint_tau_nm[4] = -3.0;
        frame.arm_q_rad[2] = -0.2;
        let robot = RobotModel::default();
        let js = joint_states(&robot, &frame, Timestamp::new(1, 0));
        assert_eq!(js.joints.len(), 15);
        assert_eq!(js.joints[4].name, "FR_thigh_joint");
        assert_eq!(js.joints[4].position, Some(0.9));
        assert_eq!(js.joints[4].effort, Some(-3.0));
        assert_eq!(js.joints[14].name, "arm_joint3");
        assert_eq!(js.joints[14].position, Some(-0.2));
        assert_eq!(js.joints[14].effort, None);
    }
}
