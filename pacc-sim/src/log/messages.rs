//! The `/joint_states` message (`foxglove.JointStates`) of a [`StepRecord`]. The JSON messages of the time series are generated with the frame
//! (`frame.rs`); `serde_json` writes non-finite numbers as `null`.

use super::robot::RobotModel;
use crate::step::StepRecord;
use foxglove::messages::{JointState, JointStates, Timestamp};

/// `/joint_states`: the 12 leg joints (position, velocity, applied torque) then the 3 passive
/// arm joints (position, velocity; no actuator, so no effort), named after `robot`.
pub fn joint_states(robot: &RobotModel, f: &StepRecord, stamp: Timestamp) -> JointStates {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_numbers_encode_as_null() {
        let frame = StepRecord {
            arm_q_rad: [f64::NAN; 3],
            arm_dq_radps: [f64::INFINITY; 3],
            ..StepRecord::default()
        };
        let text = serde_json::to_string(&crate::step::json::Arm::new(&frame)).unwrap();
        let value: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert!(value["arm_q_rad"][0].is_null());
        assert!(value["arm_dq_radps"][2].is_null());
        assert_eq!(value["hook_pos_w_m"][1], 0.0);
    }

    #[test]
    fn joint_states_name_legs_then_arm() {
        let mut frame = StepRecord::default();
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
