//! The passive spring-damper arm as a force sensor.
//!
//! The arm is a serial chain trunk -> link 1 (yaw) -> link 2 (pitch) -> link 3 (pitch) -> hook,
//! with a spring and a damper in every joint and no actuators. The payload hangs at the hook.
//! Knowing the joint angles and rates, the spring, damper and link-gravity torques are known; a
//! quasi-static balance of the arm then gives the force the payload applies at the hook:
//!
//! ```text
//! J_arm(q)^T f_hook + tau_spring + tau_damp + tau_g(q) = 0
//! tau_spring = -k (q - q_ref),  tau_damp = -d dq,  tau_g = sum_j J_cj(q)^T m_j g
//! ```
//!
//! `f_hook` is the force of the payload on the arm. The arm's own mass belongs to the robot
//! (it is part of [`crate::RobotParams::mass_kg`]), so `f_hook` is also the external force the
//! payload applies to the robot, at the hook point. The arm's link inertia is neglected (the
//! balance is quasi-static): during fast arm oscillations the estimate lags the true force by
//! the links' inertial forces.
//!
//! Kinematic convention (MuJoCo's): every link has a body frame placed at a fixed position in
//! its parent's frame; its joint sits at a fixed anchor in the link's own frame; turning the
//! joint by `q` rotates the link frame by `R(axis, q)` about that anchor.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::GRAVITY_MPS2;

/// One link of the arm with the joint that moves it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmLinkParams {
    /// Position of the link's body origin in its parent's frame (the trunk frame for link 1,
    /// where it is the arm's mount position), m.
    pub pos_in_parent_m: Vector3<f64>,
    /// Joint anchor in the link's own frame, m.
    pub joint_pos_link_m: Vector3<f64>,
    /// Joint axis in the link's own frame (unit length).
    pub joint_axis_link: Vector3<f64>,
    /// Link mass, kg.
    pub mass_kg: f64,
    /// Link centre of mass in the link's own frame, m.
    pub com_link_m: Vector3<f64>,
}

/// Kinematics, mass properties and joint impedance of the passive arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmParams {
    /// Orientation of the mount (the parent frame of link 1) relative to the trunk frame.
    pub mount_rot_b: UnitQuaternion<f64>,
    /// Links 1, 2, 3 from the trunk outwards.
    pub links: [ArmLinkParams; 3],
    /// Hook (payload attachment point) in link 3's frame, m.
    pub hook_pos_link3_m: Vector3<f64>,
    /// Mass of the hook body itself (part of the arm, not the payload), at the hook point, kg.
    pub hook_mass_kg: f64,
    /// Joint stiffness k, N m/rad.
    pub stiffness_nm_per_rad: [f64; 3],
    /// Joint damping d, N m s/rad.
    pub damping_nms_per_rad: [f64; 3],
    /// Spring reference q_ref (zero-torque angle of each spring), rad.
    pub spring_ref_rad: [f64; 3],
}

/// A arm parameter out of range (the shared out-of-range error).
pub type ArmParamError = pacc_check::RangeError;

impl ArmParams {
    /// The front-mounted arm of our scene (facts: `docs/robot.md`), in its damped configuration
    /// (k = (10, 5, 10) N m/rad, d = (1, 1.5, 1) N m s/rad, the no-payload / 1 kg k2) and a zero
    /// spring reference: the arm sags to its static equilibrium under the payload.
    ///
    /// Masses: link 1 0.554 kg, link 2 0.554 kg, link 3 0.25 kg, hook body 0.05 kg (arm total
    /// 1.408 kg); the hook 0.04 m ahead of and 0.25 m below joint 3. At q = 0 the hook is at
    /// (0.5565, 0, 0.0985) m in the trunk frame.
    pub fn pacc_default() -> Self {
        Self {
            mount_rot_b: UnitQuaternion::identity(),
            links: [
                ArmLinkParams {
                    pos_in_parent_m: Vector3::new(0.285, 0.0, 0.13),
                    joint_pos_link_m: Vector3::zeros(),
                    joint_axis_link: Vector3::z(),
                    mass_kg: 0.554,
                    com_link_m: Vector3::new(0.0248, 0.0, 0.0169),
                },
                ArmLinkParams {
                    pos_in_parent_m: Vector3::new(0.0498, 0.0, 0.034),
                    joint_pos_link_m: Vector3::new(0.01, 0.0, 0.0),
                    joint_axis_link: Vector3::y(),
                    mass_kg: 0.554,
                    com_link_m: Vector3::new(0.08, 0.0, 0.12),
                },
                ArmLinkParams {
                    pos_in_parent_m: Vector3::new(0.1817, 0.0, 0.1845),
                    joint_pos_link_m: Vector3::zeros(),
                    joint_axis_link: Vector3::y(),
                    mass_kg: 0.25,
                    com_link_m: Vector3::new(0.0194, 0.0, -0.125),
                },
            ],
            hook_pos_link3_m: Vector3::new(0.04, 0.0, -0.25),
            hook_mass_kg: 0.05,
            stiffness_nm_per_rad: [10.0, 5.0, 10.0],
            damping_nms_per_rad: [1.0, 1.5, 1.0],
            spring_ref_rad: [0.0; 3],
        }
    }

    /// Total arm mass (links and hook body), kg.
    pub fn total_mass_kg(&self) -> f64 {
        self.links.iter().map(|l| l.mass_kg).sum::<f64>() + self.hook_mass_kg
    }

    /// Position of arm joint 1's body (the mount) in the trunk frame, m.
    pub fn mount_pos_b_m(&self) -> Vector3<f64> {
        self.links[0].pos_in_parent_m
    }

    /// Checks finiteness, unit axes, non-negative masses, stiffness and damping.
    pub fn validate(&self) -> Result<(), ArmParamError> {
        let err = |field, value, allowed| {
            Err(ArmParamError {
                field,
                value,
                allowed,
            })
        };
        for (i, link) in self.links.iter().enumerate() {
            let names = LINK_FIELD_NAMES[i];
            let vectors = [link.pos_in_parent_m, link.joint_pos_link_m, link.com_link_m];
            for (v, name) in vectors.iter().zip([names[0], names[1], names[2]]) {
                if let Some(bad) = v.iter().find(|c| !c.is_finite()) {
                    return err(name, *bad, "finite");
                }
            }
            let norm = link.joint_axis_link.norm();
            if (norm - 1.0).abs() > 1e-6 || norm.is_nan() {
                return err(names[3], norm, "axis norm 1 (+-1e-6)");
            }
            if !(link.mass_kg >= 0.0 && link.mass_kg.is_finite()) {
                return err(names[4], link.mass_kg, ">= 0 and finite");
            }
        }
        if let Some(bad) = self.hook_pos_link3_m.iter().find(|c| !c.is_finite()) {
            return err("hook_pos_link3_m", *bad, "finite");
        }
        if !(self.hook_mass_kg >= 0.0 && self.hook_mass_kg.is_finite()) {
            return err("hook_mass_kg", self.hook_mass_kg, ">= 0 and finite");
        }
        for i in 0..3 {
            let k = self.stiffness_nm_per_rad[i];
            if !(k >= 0.0 && k.is_finite()) {
                return err("stiffness_nm_per_rad", k, ">= 0 and finite");
            }
            let d = self.damping_nms_per_rad[i];
            if !(d >= 0.0 && d.is_finite()) {
                return err("damping_nms_per_rad", d, ">= 0 and finite");
            }
            if !self.spring_ref_rad[i].is_finite() {
                return err("spring_ref_rad", self.spring_ref_rad[i], "finite");
            }
        }
        Ok(())
    }

    /// Forward kinematics of the arm at joint angles `q_rad`, everything in the trunk frame.
    pub fn kinematics(&self, q_rad: &[f64; 3]) -> ArmKinematics {
        let mut rot = *self.mount_rot_b.to_rotation_matrix().matrix();
        let mut origin = Vector3::zeros();
        let mut anchors = [Vector3::zeros(); 3];
        let mut axes = [Vector3::zeros(); 3];
        let mut coms = [Vector3::zeros(); 3];
        for (i, link) in self.links.iter().enumerate() {
            // Link frame before its own joint turns: fixed offset in the parent frame.
            let origin_pre = origin + rot * link.pos_in_parent_m;
            let anchor = origin_pre + rot * link.joint_pos_link_m;
            let axis = rot * link.joint_axis_link;
            let joint_rot = UnitQuaternion::from_scaled_axis(link.joint_axis_link * q_rad[i]);
            rot *= joint_rot.to_rotation_matrix().matrix();
            origin = anchor - rot * link.joint_pos_link_m;
            anchors[i] = anchor;
            axes[i] = axis;
            coms[i] = origin + rot * link.com_link_m;
        }
        ArmKinematics {
            joint_anchor_b_m: anchors,
            joint_axis_b: axes,
            link_com_b_m: coms,
            hook_b_m: origin + rot * self.hook_pos_link3_m,
        }
    }

    /// Generalised joint torques of the arm's own weight at `q_rad`, with the gravity vector
    /// `gravity_b_mps2` expressed in the trunk frame, N m.
    pub fn gravity_torques_nm(
        &self,
        kin: &ArmKinematics,
        gravity_b_mps2: &Vector3<f64>,
    ) -> [f64; 3] {
        let mut tau = [0.0; 3];
        for (i, tau_i) in tau.iter_mut().enumerate() {
            let lever =
                |p: &Vector3<f64>| kin.joint_axis_b[i].cross(&(p - kin.joint_anchor_b_m[i]));
            let links: f64 = (i..3)
                .map(|j| lever(&kin.link_com_b_m[j]).dot(&(gravity_b_mps2 * self.links[j].mass_kg)))
                .sum();
            *tau_i = links + lever(&kin.hook_b_m).dot(&(gravity_b_mps2 * self.hook_mass_kg));
        }
        tau
    }

    /// The same arm with its spring references preloaded so that `q_rad` is the static
    /// equilibrium while holding `payload_kg` at the hook with the trunk level
    /// (`-k (q - q_ref) + tau_g(q) + J^T m_p g = 0`). The project's scene uses spring
    /// reference 0 instead (the arm sags); this is for robots whose arm is preloaded.
    ///
    /// ```
    /// use pacc_mpc::arm::ArmParams;
    /// let q = [0.0, 0.3, -0.2];
    /// let arm = ArmParams::pacc_default().with_spring_ref_holding(2.0, &q);
    /// assert!(arm.spring_ref_rad[1] < q[1]); // the spring pushes the load up
    /// ```
    pub fn with_spring_ref_holding(mut self, payload_kg: f64, q_rad: &[f64; 3]) -> Self {
        let kin = self.kinematics(q_rad);
        let g_b = Vector3::new(0.0, 0.0, -GRAVITY_MPS2);
        let tau_g = self.gravity_torques_nm(&kin, &g_b);
        let tau_load = kin.hook_jacobian_b().transpose() * (g_b * payload_kg);
        for i in 0..3 {
            self.spring_ref_rad[i] =
                q_rad[i] - (tau_g[i] + tau_load[i]) / self.stiffness_nm_per_rad[i];
        }
        self
    }
}

const LINK_FIELD_NAMES: [[&str; 5]; 3] = [
    [
        "links[0].pos_in_parent_m",
        "links[0].joint_pos_link_m",
        "links[0].com_link_m",
        "links[0].joint_axis_link",
        "links[0].mass_kg",
    ],
    [
        "links[1].pos_in_parent_m",
        "links[1].joint_pos_link_m",
        "links[1].com_link_m",
        "links[1].joint_axis_link",
        "links[1].mass_kg",
    ],
    [
        "links[2].pos_in_parent_m",
        "links[2].joint_pos_link_m",
        "links[2].com_link_m",
        "links[2].joint_axis_link",
        "links[2].mass_kg",
    ],
];

/// Arm geometry at one configuration, in the trunk frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmKinematics {
    /// Joint anchors, m.
    pub joint_anchor_b_m: [Vector3<f64>; 3],
    /// Joint axes (unit).
    pub joint_axis_b: [Vector3<f64>; 3],
    /// Link centres of mass, m.
    pub link_com_b_m: [Vector3<f64>; 3],
    /// Hook point, m.
    pub hook_b_m: Vector3<f64>,
}

impl ArmKinematics {
    /// Positional Jacobian of the hook, d hook_b / d q (columns: joints 1..3), m/rad.
    pub fn hook_jacobian_b(&self) -> Matrix3<f64> {
        let mut jac = Matrix3::zeros();
        for i in 0..3 {
            let col = self.joint_axis_b[i].cross(&(self.hook_b_m - self.joint_anchor_b_m[i]));
            jac.set_column(i, &col);
        }
        jac
    }
}

/// Settings of [`ArmWrenchEstimator`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmEstimatorConfig {
    /// Below this smallest singular value of the hook Jacobian (m/rad: a lever arm) the
    /// inversion is damped. 0.03 m: the arm's regular poses have sigma_min ~ 0.05-0.2 m; at
    /// 0.03 m a 0.1 N m torque error already maps to > 3 N of force error.
    pub singular_value_threshold_m: f64,
    /// Largest damping factor lambda (m), reached when the Jacobian is exactly singular.
    pub max_damping_m: f64,
}

impl Default for ArmEstimatorConfig {
    fn default() -> Self {
        Self {
            singular_value_threshold_m: 0.03,
            max_damping_m: 0.03,
        }
    }
}

/// The estimated payload wrench on the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmWrenchEstimate {
    /// Force of the payload on the robot at the hook, world frame, N.
    pub hook_force_w_n: Vector3<f64>,
    /// Hook position, world frame, m.
    pub hook_pos_w_m: Vector3<f64>,
    /// Smallest singular value of the hook Jacobian at this pose, m/rad.
    pub jacobian_sigma_min_m: f64,
    /// True when the inversion was damped because the Jacobian was near-singular.
    pub near_singular: bool,
}

impl Default for ArmWrenchEstimate {
    fn default() -> Self {
        Self {
            hook_force_w_n: Vector3::zeros(),
            hook_pos_w_m: Vector3::zeros(),
            jacobian_sigma_min_m: 0.0,
            near_singular: false,
        }
    }
}

/// Estimates the payload force at the hook from the arm's encoders.
///
/// ```
/// use nalgebra::{UnitQuaternion, Vector3};
/// use pacc_mpc::arm::{ArmEstimatorConfig, ArmParams, ArmWrenchEstimator};
///
/// let mut est = ArmWrenchEstimator::new(ArmParams::pacc_default(), ArmEstimatorConfig::default()).unwrap();
/// let w = est.estimate(&Vector3::new(0.0, 0.0, 0.35), &UnitQuaternion::identity(), &[0.0, 0.3, -0.2], &[0.0; 3]);
/// assert!(w.hook_force_w_n.iter().all(|f| f.is_finite()));
/// assert!(w.hook_pos_w_m.z > 0.0);
/// ```
#[derive(Debug, Clone)]
pub struct ArmWrenchEstimator {
    params: ArmParams,
    config: ArmEstimatorConfig,
    near_singular_count: u64,
    last: ArmWrenchEstimate,
}

impl ArmWrenchEstimator {
    /// Validates the parameters and builds the estimator.
    pub fn new(params: ArmParams, config: ArmEstimatorConfig) -> Result<Self, ArmParamError> {
        params.validate()?;
        if !(config.singular_value_threshold_m >= 0.0
            && config.singular_value_threshold_m.is_finite())
        {
            return Err(ArmParamError {
                field: "singular_value_threshold_m",
                value: config.singular_value_threshold_m,
                allowed: ">= 0 and finite",
            });
        }
        if !(config.max_damping_m >= 0.0 && config.max_damping_m.is_finite()) {
            return Err(ArmParamError {
                field: "max_damping_m",
                value: config.max_damping_m,
                allowed: ">= 0 and finite",
            });
        }
        Ok(Self {
            params,
            config,
            near_singular_count: 0,
            last: ArmWrenchEstimate::default(),
        })
    }

    /// The arm parameters.
    pub fn params(&self) -> &ArmParams {
        &self.params
    }

    /// Number of estimates so far that needed a damped inversion.
    pub fn near_singular_count(&self) -> u64 {
        self.near_singular_count
    }

    /// The latest estimate.
    pub fn last(&self) -> &ArmWrenchEstimate {
        &self.last
    }

    /// Estimates the payload force at the hook.
    ///
    /// `base_pos_w_m` and `base_rot_w` (trunk -> world) place the trunk; `q_rad`, `dq_radps` are
    /// the arm joint angles and rates. Gravity acts along world -z.
    pub fn estimate(
        &mut self,
        base_pos_w_m: &Vector3<f64>,
        base_rot_w: &UnitQuaternion<f64>,
        q_rad: &[f64; 3],
        dq_radps: &[f64; 3],
    ) -> ArmWrenchEstimate {
        let p = &self.params;
        let kin = p.kinematics(q_rad);
        let gravity_b = base_rot_w.inverse_transform_vector(&Vector3::new(0.0, 0.0, -GRAVITY_MPS2));
        let tau_g = p.gravity_torques_nm(&kin, &gravity_b);
        // Sum of the known joint torques acting on the arm: J^T f_hook = -tau_known.
        let tau_known = Vector3::from_fn(|i, _| {
            -p.stiffness_nm_per_rad[i] * (q_rad[i] - p.spring_ref_rad[i])
                - p.damping_nms_per_rad[i] * dq_radps[i]
                + tau_g[i]
        });
        let jac = kin.hook_jacobian_b();
        let (force_b, sigma_min, near_singular) = self.solve_balance(&jac, &(-tau_known));
        if near_singular {
            self.near_singular_count += 1;
        }
        self.last = ArmWrenchEstimate {
            hook_force_w_n: base_rot_w * force_b,
            hook_pos_w_m: base_pos_w_m + base_rot_w * kin.hook_b_m,
            jacobian_sigma_min_m: sigma_min,
            near_singular,
        };
        self.last
    }

    /// Solves `J^T f = rhs` for `f`, with damped least squares (variable damping) when the
    /// smallest singular value of `J` is below the threshold.
    fn solve_balance(&self, jac: &Matrix3<f64>, rhs: &Vector3<f64>) -> (Vector3<f64>, f64, bool) {
        let svd = jac.svd(true, true);
        let sigma_min = svd.singular_values.min();
        let threshold = self.config.singular_value_threshold_m;
        let ratio = if threshold > 0.0 {
            (sigma_min / threshold).min(1.0)
        } else {
            1.0
        };
        let near_singular = sigma_min < threshold;
        let lambda_sq = if near_singular {
            (1.0 - ratio * ratio) * self.config.max_damping_m.powi(2)
        } else {
            0.0
        };
        // J = U S V^T  =>  J^T f = V S U^T f = rhs  =>  f = U S^-1 V^T rhs (damped: s / (s^2 + l^2)).
        let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
            return (Vector3::zeros(), sigma_min, true);
        };
        let vt_rhs = v_t * rhs;
        let scaled = Vector3::from_fn(|i, _| {
            let s = svd.singular_values[i];
            let denom = s * s + lambda_sq;
            if denom > 0.0 {
                s / denom * vt_rhs[i]
            } else {
                0.0
            }
        });
        (u * scaled, sigma_min, near_singular)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn approx_vec(a: &Vector3<f64>, b: &Vector3<f64>, rel: f64) -> bool {
        (a - b).norm() <= rel * b.norm().max(1e-9)
    }

    fn numeric_grad(f: impl Fn(&[f64; 3]) -> f64, q: &[f64; 3]) -> [f64; 3] {
        let h = 1e-6;
        let mut g = [0.0; 3];
        for i in 0..3 {
            let mut qp = *q;
            let mut qm = *q;
            qp[i] += h;
            qm[i] -= h;
            g[i] = (f(&qp) - f(&qm)) / (2.0 * h);
        }
        g
    }

    #[test]
    fn hook_at_zero_pose_matches_the_scene() {
        let kin = ArmParams::pacc_default().kinematics(&[0.0; 3]);
        assert!((kin.hook_b_m - Vector3::new(0.5565, 0.0, 0.0985)).norm() < 1e-12);
        // Joint 2's anchor: mount + link-2 offset + anchor in link 2.
        assert!((kin.joint_anchor_b_m[1] - Vector3::new(0.3448, 0.0, 0.164)).norm() < 1e-12);
        assert!((ArmParams::pacc_default().total_mass_kg() - 1.408).abs() < 1e-12);
    }

    #[test]
    fn joint_rotates_the_child_about_its_anchor() {
        // Joint 2 at +90 deg about y: the vector anchor2 -> hook (0.2117, 0, -0.0655) turns into
        // (-0.0655, 0, -0.2117) (R_y(90) maps x -> -z and z -> x).
        let p = ArmParams::pacc_default();
        let kin = p.kinematics(&[0.0, std::f64::consts::FRAC_PI_2, 0.0]);
        let rel = kin.hook_b_m - kin.joint_anchor_b_m[1];
        assert!(
            (rel - Vector3::new(-0.0655, 0.0, -0.2117)).norm() < 1e-12,
            "{rel}"
        );
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let p = ArmParams::pacc_default();
        let q = [0.3, -0.4, 0.7];
        let jac = p.kinematics(&q).hook_jacobian_b();
        for i in 0..3 {
            let mut qp = q;
            let mut qm = q;
            qp[i] += 1e-6;
            qm[i] -= 1e-6;
            let fd = (p.kinematics(&qp).hook_b_m - p.kinematics(&qm).hook_b_m) / 2e-6;
            assert!((jac.column(i) - fd).norm() < 1e-8);
        }
    }

    #[test]
    fn gravity_torques_at_zero_pose_by_hand() {
        // Upright trunk, q = 0. Torque about +y of a weight m g (down) at lever r (from the
        // anchor) is r_x * m * g; about +z (joint 1) a vertical weight gives nothing.
        let p = ArmParams::pacc_default();
        let kin = p.kinematics(&[0.0; 3]);
        let tau = p.gravity_torques_nm(&kin, &Vector3::new(0.0, 0.0, -9.81));
        let g = 9.81;
        // Joint 3 (anchor at link-3 origin): link 3 CoM x 0.0194, hook x 0.04.
        let tau3 = (0.25 * 0.0194 + 0.05 * 0.04) * g;
        // Joint 2 (anchor at x 0.3448): link 2 CoM at x 0.285 + 0.0498 + 0.08 = 0.4148,
        // link 3 CoM at 0.5165 + 0.0194 = 0.5359, hook at 0.5565.
        let tau2 =
            (0.554 * (0.4148 - 0.3448) + 0.25 * (0.5359 - 0.3448) + 0.05 * (0.5565 - 0.3448)) * g;
        assert!(tau[0].abs() < 1e-12);
        assert!((tau[1] - tau2).abs() < 1e-9, "{} vs {tau2}", tau[1]);
        assert!((tau[2] - tau3).abs() < 1e-9, "{} vs {tau3}", tau[2]);
    }

    /// Sets the spring reference so that the pose `q` is the static equilibrium with a weight of
    /// `payload_kg` at the hook and the trunk at `rot`; the balance torques come from finite
    /// differences of the potential energy, independent of the estimator's Jacobian.
    fn equilibrium_params(q: &[f64; 3], payload_kg: f64, rot: &UnitQuaternion<f64>) -> ArmParams {
        let mut p = ArmParams::pacc_default();
        let g_b = rot.inverse_transform_vector(&Vector3::new(0.0, 0.0, -9.81));
        let potential = |qq: &[f64; 3]| {
            let kin = p.kinematics(qq);
            let mut v =
                -payload_kg * g_b.dot(&kin.hook_b_m) - p.hook_mass_kg * g_b.dot(&kin.hook_b_m);
            for j in 0..3 {
                v -= p.links[j].mass_kg * g_b.dot(&kin.link_com_b_m[j]);
            }
            v
        };
        let grad = numeric_grad(potential, q);
        // Spring torque must cancel the load torque: -k (q - q_ref) - dV/dq = 0.
        for i in 0..3 {
            p.spring_ref_rad[i] = q[i] + grad[i] / p.stiffness_nm_per_rad[i];
        }
        p
    }

    #[test]
    fn hanging_weight_at_zero_pose() {
        let rot = UnitQuaternion::identity();
        let p = equilibrium_params(&[0.0; 3], 2.0, &rot);
        let mut est = ArmWrenchEstimator::new(p, ArmEstimatorConfig::default()).unwrap();
        let w = est.estimate(&Vector3::new(1.0, 2.0, 0.35), &rot, &[0.0; 3], &[0.0; 3]);
        assert!(
            approx_vec(
                &w.hook_force_w_n,
                &Vector3::new(0.0, 0.0, -2.0 * 9.81),
                0.01
            ),
            "{}",
            w.hook_force_w_n
        );
        assert!((w.hook_pos_w_m - Vector3::new(1.5565, 2.0, 0.4485)).norm() < 1e-12);
        assert!(!w.near_singular);
    }

    #[test]
    fn hanging_weight_at_deflected_pose_with_tilted_trunk() {
        let q = [0.25, 0.5, -0.6];
        let rot = UnitQuaternion::from_euler_angles(0.05, -0.1, 0.8);
        let p = equilibrium_params(&q, 5.0, &rot);
        let mut est = ArmWrenchEstimator::new(p, ArmEstimatorConfig::default()).unwrap();
        let w = est.estimate(&Vector3::zeros(), &rot, &q, &[0.0; 3]);
        assert!(
            approx_vec(
                &w.hook_force_w_n,
                &Vector3::new(0.0, 0.0, -5.0 * 9.81),
                0.01
            ),
            "{}",
            w.hook_force_w_n
        );
    }

    #[test]
    fn hand_computed_hanging_weight_with_zero_link_mass() {
        // Massless links, 1 kg at the hook, q = 0. The weight turns joints 2 and 3 positively
        // (about +y, x towards -z) with torques (0.2117 g, 0.04 g) = J^T f; the springs must
        // hold them: -k (0 - q_ref) = -J^T f, i.e. q_ref2 = -0.2117 g / k2, q_ref3 = -0.04 g / k3.
        let mut p = ArmParams::pacc_default();
        for l in &mut p.links {
            l.mass_kg = 0.0;
        }
        p.hook_mass_kg = 0.0;
        p.spring_ref_rad = [0.0, -0.2117 * 9.81 / 5.0, -0.04 * 9.81 / 10.0];
        let mut est = ArmWrenchEstimator::new(p, ArmEstimatorConfig::default()).unwrap();
        let w = est.estimate(
            &Vector3::zeros(),
            &UnitQuaternion::identity(),
            &[0.0; 3],
            &[0.0; 3],
        );
        assert!(
            approx_vec(&w.hook_force_w_n, &Vector3::new(0.0, 0.0, -9.81), 0.01),
            "{}",
            w.hook_force_w_n
        );
    }

    #[test]
    fn zero_force_when_springs_balance_link_weights() {
        let q = [-0.2, 0.7, -0.9];
        let rot = UnitQuaternion::identity();
        let p = equilibrium_params(&q, 0.0, &rot);
        let mut est = ArmWrenchEstimator::new(p, ArmEstimatorConfig::default()).unwrap();
        let w = est.estimate(&Vector3::zeros(), &rot, &q, &[0.0; 3]);
        assert!(w.hook_force_w_n.norm() < 1e-6, "{}", w.hook_force_w_n);
    }

    #[test]
    fn damper_torque_is_seen_as_force() {
        // Balanced pose, joint 3 moving: the damper torque -d3 dq3 must be balanced by a hook
        // force whose generalised torque is +d3 dq3 on joint 3 and zero on joints 1, 2.
        let q = [0.0, 0.4, -0.5];
        let rot = UnitQuaternion::identity();
        let p = equilibrium_params(&q, 0.0, &rot);
        let mut est = ArmWrenchEstimator::new(p, ArmEstimatorConfig::default()).unwrap();
        let w = est.estimate(&Vector3::zeros(), &rot, &q, &[0.0, 0.0, 2.0]);
        let jac = p.kinematics(&q).hook_jacobian_b();
        let gen = jac.transpose() * w.hook_force_w_n;
        assert!((gen - Vector3::new(0.0, 0.0, 2.0)).norm() < 1e-9, "{gen}");
    }

    #[test]
    fn near_singular_pose_is_damped_and_counted() {
        // Joint 1's column vanishes when the hook is on joint 1's axis: fold the arm so that the
        // hook's horizontal distance to the mount is zero. Search q3 numerically.
        let p = ArmParams::pacc_default();
        let q2 = 0.0;
        let (mut lo, mut hi) = (0.0, 1.6);
        let dist = |q3: f64| p.kinematics(&[0.0, q2, q3]).hook_b_m.x - p.mount_pos_b_m().x;
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if dist(mid).signum() == dist(lo).signum() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let q = [0.0, q2, lo];
        assert!(dist(lo).abs() < 1e-9);
        let mut est = ArmWrenchEstimator::new(p, ArmEstimatorConfig::default()).unwrap();
        let w = est.estimate(
            &Vector3::zeros(),
            &UnitQuaternion::identity(),
            &q,
            &[1.0, 0.0, 0.0],
        );
        assert!(w.near_singular);
        assert!(w.jacobian_sigma_min_m < 1e-6);
        assert!(w.hook_force_w_n.iter().all(|f| f.is_finite()));
        assert!(w.hook_force_w_n.norm() < 1e3);
        assert_eq!(est.near_singular_count(), 1);
        // A regular pose is not counted.
        est.estimate(
            &Vector3::zeros(),
            &UnitQuaternion::identity(),
            &[0.0; 3],
            &[0.0; 3],
        );
        assert_eq!(est.near_singular_count(), 1);
    }

    #[test]
    fn invalid_params_are_rejected() {
        let mut p = ArmParams::pacc_default();
        p.links[1].mass_kg = -1.0;
        let e = ArmWrenchEstimator::new(p, ArmEstimatorConfig::default()).unwrap_err();
        assert_eq!(e.field, "links[1].mass_kg");
        let mut p = ArmParams::pacc_default();
        p.links[2].joint_axis_link = Vector3::new(0.0, 2.0, 0.0);
        assert_eq!(
            ArmWrenchEstimator::new(p, ArmEstimatorConfig::default())
                .unwrap_err()
                .field,
            "links[2].joint_axis_link"
        );
        let mut p = ArmParams::pacc_default();
        p.stiffness_nm_per_rad[0] = f64::NAN;
        assert_eq!(
            ArmWrenchEstimator::new(p, ArmEstimatorConfig::default())
                .unwrap_err()
                .field,
            "stiffness_nm_per_rad"
        );
    }
}
