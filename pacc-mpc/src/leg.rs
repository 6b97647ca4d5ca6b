//! Leg kinematics and leg control for an Aliengo-type leg.
//!
//! Each leg has a hip abduction joint (about the trunk's x axis, at the hip), a thigh joint
//! (about y, offset laterally from the hip) and a knee (about y, at the end of the thigh). The
//! foot is a sphere at the end of the calf. Leg indices are 0..3 in the order FL, FR, RL, RR;
//! joint order per leg: hip, thigh, calf.
//!
//! All kinematics are in the trunk (body) frame; `foot_pos_b` is the centre of the foot sphere.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use pacc_check::Allowed;
use pacc_gait::Leg;

/// Geometry and actuator limits of the four legs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegParams {
    /// Hip abduction joint positions in the trunk frame, FL, FR, RL, RR, m.
    pub hip_pos_b_m: [Vector3<f64>; Leg::COUNT],
    /// Lateral offset of the thigh joint from the hip joint, m (positive: outward; applied as
    /// +y for left legs, -y for right legs).
    pub thigh_offset_m: f64,
    /// Thigh length (thigh joint to knee), m.
    pub thigh_length_m: f64,
    /// Calf length (knee to foot centre), m.
    pub calf_length_m: f64,
    /// Foot sphere radius, m.
    pub foot_radius_m: f64,
    /// Actuator torque limits (hip, thigh, calf), N m.
    pub torque_limit_nm: [f64; 3],
    /// Masses of the thigh and calf links, kg (for the swing feed-forward; 0 if unknown).
    pub thigh_calf_mass_kg: [f64; 2],
}

/// A leg parameter out of range (the shared out-of-range error).
pub type LegParamError = pacc_check::RangeError;

impl LegParams {
    /// The Unitree Aliengo of our scene (facts: `docs/robot.md`).
    pub fn aliengo() -> Self {
        let (x, y) = (0.2399, 0.051);
        Self {
            hip_pos_b_m: [
                Vector3::new(x, y, 0.0),
                Vector3::new(x, -y, 0.0),
                Vector3::new(-x, y, 0.0),
                Vector3::new(-x, -y, 0.0),
            ],
            thigh_offset_m: 0.083,
            thigh_length_m: 0.25,
            calf_length_m: 0.25,
            foot_radius_m: 0.0265,
            torque_limit_nm: [35.278, 35.278, 44.4],
            thigh_calf_mass_kg: [0.639, 0.267],
        }
    }

    /// Checks that lengths and limits are positive and finite.
    pub fn validate(&self) -> Result<(), LegParamError> {
        let positive = [
            ("thigh_length_m", self.thigh_length_m),
            ("calf_length_m", self.calf_length_m),
        ];
        for (field, value) in positive {
            if !(value > 0.0 && value.is_finite()) {
                return Err(LegParamError {
                    field,
                    value,
                    allowed: "> 0 and finite",
                });
            }
        }
        let non_negative = [
            ("thigh_offset_m", self.thigh_offset_m),
            ("foot_radius_m", self.foot_radius_m),
            ("thigh_calf_mass_kg", self.thigh_calf_mass_kg[0]),
            ("thigh_calf_mass_kg", self.thigh_calf_mass_kg[1]),
        ];
        for (field, value) in non_negative {
            if !(value >= 0.0 && value.is_finite()) {
                return Err(LegParamError {
                    field,
                    value,
                    allowed: ">= 0 and finite",
                });
            }
        }
        for &value in &self.torque_limit_nm {
            if !(value > 0.0 && value.is_finite()) {
                return Err(LegParamError {
                    field: "torque_limit_nm",
                    value,
                    allowed: "> 0 and finite",
                });
            }
        }
        for hip in &self.hip_pos_b_m {
            if let Some(&value) = hip.iter().find(|c| !c.is_finite()) {
                return Err(LegParamError {
                    field: "hip_pos_b_m",
                    value,
                    allowed: "finite",
                });
            }
        }
        Ok(())
    }

    /// Foot centre position in the trunk frame and its Jacobian d foot_b / d q (columns: hip,
    /// thigh, calf), for leg `leg` at joint angles `q_rad`.
    pub fn foot_kinematics_b(&self, leg: usize, q_rad: &[f64; 3]) -> (Vector3<f64>, Matrix3<f64>) {
        let (l1, l2) = (self.thigh_length_m, self.calf_length_m);
        let d = Leg::ALL[leg].lateral_sign() * self.thigh_offset_m;
        let (s0, c0) = q_rad[0].sin_cos();
        let (s1, c1) = q_rad[1].sin_cos();
        let (s12, c12) = (q_rad[1] + q_rad[2]).sin_cos();
        // Foot in the hip frame before abduction (sagittal plane of the leg).
        let x = -l1 * s1 - l2 * s12;
        let z = -l1 * c1 - l2 * c12;
        let pos = self.hip_pos_b_m[leg] + Vector3::new(x, d * c0 - z * s0, d * s0 + z * c0);
        // Partial derivatives of (x, z) w.r.t. thigh and knee angles.
        let (dx1, dz1) = (z, -x);
        let (dx2, dz2) = (-l2 * c12, l2 * s12);
        #[rustfmt::skip]
        let jac = Matrix3::new(
            0.0,               dx1,       dx2,
            -d * s0 - z * c0,  -dz1 * s0, -dz2 * s0,
            d * c0 - z * s0,   dz1 * c0,  dz2 * c0,
        );
        (pos, jac)
    }

    /// Inverse kinematics: joint angles that put the foot centre of `leg` at `foot_b_m` (trunk
    /// frame), with the knee bent backwards (calf angle < 0). `None` when out of reach.
    pub fn inverse_kinematics(&self, leg: usize, foot_b_m: &Vector3<f64>) -> Option<[f64; 3]> {
        let (l1, l2) = (self.thigh_length_m, self.calf_length_m);
        let d = Leg::ALL[leg].lateral_sign() * self.thigh_offset_m;
        let p = foot_b_m - self.hip_pos_b_m[leg];
        // Abduction: (py, pz) = Rx(q0) (d, z) with z < 0 the leg's length below the thigh axis.
        let r_sq = p.y * p.y + p.z * p.z;
        if r_sq < d * d {
            return None;
        }
        let z = -(r_sq - d * d).sqrt();
        let q0 = p.z.atan2(p.y) - z.atan2(d);
        let q0 = (q0 + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
            - std::f64::consts::PI;
        let x = p.x;
        let cos_knee = (x * x + z * z - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        if !(-1.0..=1.0).contains(&cos_knee) {
            return None;
        }
        let q2 = -cos_knee.acos();
        let q1 = (-x).atan2(-z) - (l2 * q2.sin()).atan2(l1 + l2 * q2.cos());
        Some([q0, q1, q2])
    }

    /// Clamps `tau_nm` (hip, thigh, calf) to `ratio` times the actuator limits; returns true
    /// when any joint was clamped. NaN torques become 0 (and count as clamped).
    pub fn clamp_torques(&self, tau_nm: &mut [f64; 3], ratio: f64) -> bool {
        let mut clamped = false;
        for (tau, limit) in tau_nm.iter_mut().zip(self.torque_limit_nm) {
            let max = ratio * limit;
            let bounded = if tau.is_nan() {
                0.0
            } else {
                tau.clamp(-max, max)
            };
            clamped |= bounded != *tau || tau.is_nan();
            *tau = bounded;
        }
        clamped
    }
}

/// Stance leg: joint torques that make the foot apply the ground reaction force `force_w_n`
/// (world frame, acting ON the robot): tau = -J^T R^T f.
pub fn stance_torques_nm(
    jac_b: &Matrix3<f64>,
    base_rot_w: &UnitQuaternion<f64>,
    force_w_n: &Vector3<f64>,
) -> [f64; 3] {
    let force_b = base_rot_w.inverse_transform_vector(force_w_n);
    (-(jac_b.transpose() * force_b)).into()
}

pacc_check::settings! {
    /// The swing legs: their curves and their Cartesian control (a scenario's
    /// `[controller.swing]` table).
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct SwingConfig {
        keys SwingConfigPatch {
            /// Apex above the higher end point, m. Default 0.08, inside the 0.07-0.09 of the
            /// study's controllers.
            pub height_m: f64 = Allowed::Closed(0.0, 0.3);
            /// The swing curve ends this far below the touchdown point, m, so that the swing
            /// PD's tracking lag does not leave the foot in the air when the schedule switches
            /// it to stance (the MPC and the telemetry keep the true touchdown point). Default
            /// 0.03: the depth at which the crawls' feet land on schedule.
            pub touchdown_depth_m: f64 = Allowed::FromBelow(0.0, 0.1);
            /// Swing Cartesian stiffness x, y, z (body frame), N/m. Default 500 on each axis,
            /// the study's controllers' value.
            pub kp_n_per_m: Vector3<f64> as [f64; 3] = Allowed::Closed(0.0, 1e5),
                serde(with = "pacc_check::fixed_array");
            /// Swing Cartesian damping (body frame), N s/m. Default 10 on each axis, the
            /// study's controllers' value.
            pub kd_ns_per_m: Vector3<f64> as [f64; 3] = Allowed::Closed(0.0, 1e4),
                serde(with = "pacc_check::fixed_array");
            /// Lumped leg mass of the swing feed-forward `m (a_des - g)`, kg. Default 0.6:
            /// thigh (0.639) and calf (0.267) seen at the foot, most of the thigh's mass sitting
            /// near the hip.
            pub feedforward_mass_kg: f64 = Allowed::Closed(0.0, 10.0);
            /// Touchdown re-planned until this fraction of the swing, then frozen (late
            /// re-targets demand large accelerations). Default 0.8.
            pub retarget_until_phase: f64 = Allowed::Closed(0.0, 1.0);
        }
    }
}

impl Default for SwingConfig {
    fn default() -> Self {
        Self {
            height_m: 0.08,
            touchdown_depth_m: 0.03,
            kp_n_per_m: Vector3::repeat(500.0),
            kd_ns_per_m: Vector3::repeat(10.0),
            feedforward_mass_kg: 0.6,
            retarget_until_phase: 0.8,
        }
    }
}

/// Desired foot motion relative to the trunk, trunk frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FootTargetB {
    /// Position, m.
    pub pos_b_m: Vector3<f64>,
    /// Velocity relative to the trunk, m/s.
    pub vel_b_mps: Vector3<f64>,
    /// Acceleration, m/s^2.
    pub acc_b_mps2: Vector3<f64>,
}

impl FootTargetB {
    /// Expresses a world-frame foot target relative to the moving trunk. The velocity is the
    /// time derivative of the trunk-frame position: R^T (v_w - v_base) - w_b x p_b. The
    /// acceleration is only rotated (the trunk's own acceleration and the Coriolis terms are
    /// left to the feedback).
    pub fn from_world(
        pos_w_m: &Vector3<f64>,
        vel_w_mps: &Vector3<f64>,
        acc_w_mps2: &Vector3<f64>,
        base_pos_w_m: &Vector3<f64>,
        base_rot_w: &UnitQuaternion<f64>,
        base_linvel_w_mps: &Vector3<f64>,
        base_angvel_b_radps: &Vector3<f64>,
    ) -> Self {
        let pos_b_m = base_rot_w.inverse_transform_vector(&(pos_w_m - base_pos_w_m));
        let vel_b_mps = base_rot_w.inverse_transform_vector(&(vel_w_mps - base_linvel_w_mps))
            - base_angvel_b_radps.cross(&pos_b_m);
        Self {
            pos_b_m,
            vel_b_mps,
            acc_b_mps2: base_rot_w.inverse_transform_vector(acc_w_mps2),
        }
    }
}

/// Swing leg: tau = J^T (Kp (p_des - p) + Kd (v_des - v) + m (a_des - g_b)), all in the trunk
/// frame, with the foot's current position `foot_b_m` and the joint rates `dq_radps`.
pub fn swing_torques_nm(
    jac_b: &Matrix3<f64>,
    foot_b_m: &Vector3<f64>,
    dq_radps: &[f64; 3],
    target: &FootTargetB,
    gravity_b_mps2: &Vector3<f64>,
    gains: &SwingConfig,
) -> [f64; 3] {
    let foot_vel_b = jac_b * Vector3::from(*dq_radps);
    let force_b = gains.kp_n_per_m.component_mul(&(target.pos_b_m - foot_b_m))
        + gains
            .kd_ns_per_m
            .component_mul(&(target.vel_b_mps - foot_vel_b))
        + gains.feedforward_mass_kg * (target.acc_b_mps2 - gravity_b_mps2);
    (jac_b.transpose() * force_b).into()
}

#[cfg(test)]
mod tests {
    use super::*;

    const STAND: [f64; 3] = [0.0, 0.9, -1.8];
    /// Poses of the kinematics tests: standing, and three far from it.
    const POSES: [[f64; 3]; 4] = [
        STAND,
        [0.3, 0.4, -1.2],
        [-0.5, 1.4, -2.3],
        [0.1, -0.6, -0.8],
    ];

    #[test]
    fn standing_pose_feet_match_the_model() {
        let p = LegParams::aliengo();
        for leg in 0..Leg::COUNT {
            let (foot_b, _) = p.foot_kinematics_b(leg, &STAND);
            let foot_w = foot_b + Vector3::new(0.0, 0.0, 0.35);
            let sx = if leg < 2 { 1.0 } else { -1.0 };
            let sy = Leg::ALL[leg].lateral_sign();
            assert!((foot_w.x - sx * 0.2399).abs() < 1e-9, "leg {leg}: {foot_w}");
            assert!((foot_w.y - sy * 0.134).abs() < 1e-9, "leg {leg}: {foot_w}");
            // 0.35 - 2 * 0.25 cos(0.9) = 0.03920
            assert!((foot_w.z - 0.0392).abs() < 1e-4, "leg {leg}: {foot_w}");
        }
    }

    #[test]
    fn abduction_swings_the_foot_sideways() {
        // Straight leg hanging down (z = -0.5), hip abducted by +90 deg about x: the foot moves
        // from (.., d, -0.5) to (.., 0.5, d) relative to the hip for a left leg.
        let p = LegParams::aliengo();
        let (foot_b, _) = p.foot_kinematics_b(0, &[std::f64::consts::FRAC_PI_2, 0.0, 0.0]);
        let rel = foot_b - p.hip_pos_b_m[0];
        assert!(
            (rel - Vector3::new(0.0, 0.5, 0.083)).norm() < 1e-12,
            "{rel}"
        );
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let p = LegParams::aliengo();
        for leg in 0..Leg::COUNT {
            for q in &POSES {
                let (_, jac) = p.foot_kinematics_b(leg, q);
                for i in 0..3 {
                    let (mut qp, mut qm) = (*q, *q);
                    qp[i] += 1e-6;
                    qm[i] -= 1e-6;
                    let fd =
                        (p.foot_kinematics_b(leg, &qp).0 - p.foot_kinematics_b(leg, &qm).0) / 2e-6;
                    assert!(
                        (jac.column(i) - fd).norm() < 1e-8,
                        "leg {leg} q {q:?} col {i}"
                    );
                }
            }
        }
    }

    #[test]
    fn inverse_kinematics_inverts_forward_kinematics() {
        let p = LegParams::aliengo();
        for leg in 0..Leg::COUNT {
            for q in &POSES {
                let (foot, _) = p.foot_kinematics_b(leg, q);
                let q_ik = p.inverse_kinematics(leg, &foot).expect("reachable");
                for i in 0..3 {
                    assert!(
                        (q_ik[i] - q[i]).abs() < 1e-9,
                        "leg {leg}: {q_ik:?} vs {q:?}"
                    );
                }
            }
        }
        assert!(p
            .inverse_kinematics(0, &Vector3::new(0.0, 0.0, -1.0))
            .is_none());
    }

    #[test]
    fn stance_torque_supports_the_body() {
        // Standing pose, upright trunk, 60 N up on the foot: static work balance
        // tau . dq = -f . (J dq) (the leg pushes the ground down with -f).
        let p = LegParams::aliengo();
        let (_, jac) = p.foot_kinematics_b(0, &STAND);
        let f = Vector3::new(5.0, -3.0, 60.0);
        let tau = stance_torques_nm(&jac, &UnitQuaternion::identity(), &f);
        let expected = -(jac.transpose() * f);
        assert!((Vector3::from(tau) - expected).norm() < 1e-12);
        // Vertical load only: the knee torque is -f_z * dz/dq_knee.
        let tau_z = stance_torques_nm(
            &jac,
            &UnitQuaternion::identity(),
            &Vector3::new(0.0, 0.0, 60.0),
        );
        // Knee column z-entry dz2 = l2 sin(q1+q2) = 0.25 sin(-0.9) < 0 -> tau_knee = -60 * dz2 > 0.
        assert!((tau_z[2] - (-60.0 * 0.25 * (-0.9f64).sin())).abs() < 1e-9);
        // Thigh: dz1 = -x = 0 at the standing pose (foot under the thigh joint).
        assert!(tau_z[1].abs() < 1e-9);
    }

    #[test]
    fn stance_torque_uses_the_trunk_orientation() {
        // Trunk yawed 90 deg: a world +x force is a body -y force.
        let p = LegParams::aliengo();
        let (_, jac) = p.foot_kinematics_b(1, &STAND);
        let rot = UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let tau_w = stance_torques_nm(&jac, &rot, &Vector3::new(10.0, 0.0, 0.0));
        let tau_b = stance_torques_nm(
            &jac,
            &UnitQuaternion::identity(),
            &Vector3::new(0.0, -10.0, 0.0),
        );
        for i in 0..3 {
            assert!((tau_w[i] - tau_b[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn swing_pd_pulls_towards_the_target() {
        let p = LegParams::aliengo();
        let (foot, jac) = p.foot_kinematics_b(2, &STAND);
        let gains = SwingConfig {
            feedforward_mass_kg: 0.0,
            ..SwingConfig::default()
        };
        let target = FootTargetB {
            pos_b_m: foot + Vector3::new(0.0, 0.0, 0.01),
            ..Default::default()
        };
        let tau = swing_torques_nm(&jac, &foot, &[0.0; 3], &target, &Vector3::zeros(), &gains);
        // Force (0, 0, 5 N) through J^T.
        let expected = jac.transpose() * Vector3::new(0.0, 0.0, 5.0);
        assert!((Vector3::from(tau) - expected).norm() < 1e-12);
        // Damping opposes the foot velocity: moving joints with zero position error.
        let target = FootTargetB {
            pos_b_m: foot,
            ..Default::default()
        };
        let dq = [0.0, 1.0, 0.0];
        let tau = swing_torques_nm(&jac, &foot, &dq, &target, &Vector3::zeros(), &gains);
        let power = Vector3::from(tau).dot(&Vector3::from(dq));
        assert!(power < 0.0);
    }

    #[test]
    fn swing_feedforward_compensates_gravity() {
        let p = LegParams::aliengo();
        let (foot, jac) = p.foot_kinematics_b(0, &STAND);
        let gains = SwingConfig {
            kp_n_per_m: Vector3::zeros(),
            kd_ns_per_m: Vector3::zeros(),
            feedforward_mass_kg: 0.5,
            ..SwingConfig::default()
        };
        let target = FootTargetB {
            pos_b_m: foot,
            ..Default::default()
        };
        let tau = swing_torques_nm(
            &jac,
            &foot,
            &[0.0; 3],
            &target,
            &Vector3::new(0.0, 0.0, -9.81),
            &gains,
        );
        let expected = jac.transpose() * Vector3::new(0.0, 0.0, 0.5 * 9.81);
        assert!((Vector3::from(tau) - expected).norm() < 1e-12);
    }

    #[test]
    fn relative_target_velocity_accounts_for_trunk_motion() {
        // A world-fixed target seen from a trunk moving at +x 1 m/s appears to move at -x.
        let t = FootTargetB::from_world(
            &Vector3::new(0.2, 0.1, 0.0),
            &Vector3::zeros(),
            &Vector3::zeros(),
            &Vector3::new(0.0, 0.0, 0.35),
            &UnitQuaternion::identity(),
            &Vector3::new(1.0, 0.0, 0.0),
            &Vector3::zeros(),
        );
        assert!((t.vel_b_mps - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-12);
        // And from a trunk yawing at +1 rad/s it moves at -w x p.
        let t = FootTargetB::from_world(
            &Vector3::new(0.2, 0.0, 0.0),
            &Vector3::zeros(),
            &Vector3::zeros(),
            &Vector3::zeros(),
            &UnitQuaternion::identity(),
            &Vector3::zeros(),
            &Vector3::new(0.0, 0.0, 1.0),
        );
        assert!((t.vel_b_mps - Vector3::new(0.0, -0.2, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn clamp_limits_torques_and_removes_nan() {
        let p = LegParams::aliengo();
        let mut tau = [100.0, -10.0, f64::NAN];
        assert!(p.clamp_torques(&mut tau, 0.9));
        assert!((tau[0] - 0.9 * 35.278).abs() < 1e-12);
        assert_eq!(tau[1], -10.0);
        assert_eq!(tau[2], 0.0);
        let mut ok = [1.0, 2.0, -3.0];
        assert!(!p.clamp_torques(&mut ok, 0.9));
    }

    #[test]
    fn invalid_params_are_rejected() {
        let mut p = LegParams::aliengo();
        p.calf_length_m = 0.0;
        assert_eq!(p.validate().unwrap_err().field, "calf_length_m");
        let mut p = LegParams::aliengo();
        p.torque_limit_nm[1] = -1.0;
        assert_eq!(p.validate().unwrap_err().field, "torque_limit_nm");
    }
}
