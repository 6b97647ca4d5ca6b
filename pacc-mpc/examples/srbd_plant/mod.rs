//! A single-rigid-body plant in pure Rust, shared by the closed-loop tests and the embedding
//! example.
//!
//! The plant is the SRBD the MPC assumes, with massless legs: stance feet are pinned to the
//! ground where they landed, and the forces they apply are recovered from the controller's
//! stance torques (f_w = -R J^-T tau, so clamping and the torque mapping are exercised);
//! swing feet follow the controller's swing target exactly (but stop on the ground). A payload
//! (if the robot has an arm) hangs at the hook; the arm's encoders read a fixed pose. Joint
//! angles come from the legs' inverse kinematics, rates from finite differences.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use pacc_mpc::{Controller, RobotParams, RobotState, GRAVITY_MPS2};

/// Integration step of the plant (and control period), s.
pub const DT_S: f64 = 0.002;

pub struct Plant {
    robot: RobotParams,
    com_w: Vector3<f64>,
    vel_w: Vector3<f64>,
    /// Trunk orientation, world.
    pub rot_w: UnitQuaternion<f64>,
    angvel_w_radps: Vector3<f64>,
    foot_w: [Vector3<f64>; 4],
    q: [f64; 12],
    payload_kg: f64,
    arm_q: [f64; 3],
}

impl Plant {
    /// Standing at the nominal height; the arm (if any) at `arm_q` holding `payload_kg`.
    pub fn new(robot: RobotParams, payload_kg: f64, arm_q: [f64; 3]) -> Self {
        let state = RobotState::standing(&robot).unwrap();
        let rot_w = state.base_quat_w;
        let foot_w = std::array::from_fn(|leg| {
            let q = state.leg_q_rad(leg);
            state.base_pos_w_m + rot_w * robot.legs.foot_kinematics_b(leg, &q).0
        });
        Self {
            com_w: state.base_pos_w_m + rot_w * robot.com_offset_b_m,
            vel_w: Vector3::zeros(),
            rot_w,
            angvel_w_radps: Vector3::zeros(),
            foot_w,
            q: state.joint_q_rad,
            robot,
            payload_kg,
            arm_q,
        }
    }

    /// Trunk origin, world, m.
    pub fn base_pos_w_m(&self) -> Vector3<f64> {
        self.com_w - self.rot_w * self.robot.com_offset_b_m
    }

    /// Joint angles for the current foot positions (None: a foot is out of reach).
    fn joint_angles(&self) -> Option<[f64; 12]> {
        let base = self.base_pos_w_m();
        let mut q = [0.0; 12];
        for leg in 0..4 {
            let foot_b = self
                .rot_w
                .inverse_transform_vector(&(self.foot_w[leg] - base));
            q[3 * leg..3 * leg + 3]
                .copy_from_slice(&self.robot.legs.inverse_kinematics(leg, &foot_b)?);
        }
        Some(q)
    }

    /// The controller's input at `time_s` with joint rates `dq`.
    pub fn state(&self, time_s: f64, dq: [f64; 12]) -> RobotState {
        let offset_w = self.rot_w * self.robot.com_offset_b_m;
        RobotState {
            time_s,
            base_pos_w_m: self.base_pos_w_m(),
            base_quat_w: self.rot_w,
            base_linvel_w_mps: self.vel_w - self.angvel_w_radps.cross(&offset_w),
            base_angvel_b_radps: self.rot_w.inverse_transform_vector(&self.angvel_w_radps),
            joint_q_rad: self.q,
            joint_dq_radps: dq,
            arm_q_rad: self.arm_q,
            arm_dq_radps: [0.0; 3],
        }
    }

    /// Integrates one step with the stance torques; swing feet jump to their targets.
    pub fn step(&mut self, controller: &Controller, torques: &[f64; 12]) -> Option<[f64; 12]> {
        let t = controller.telemetry();
        let mut force_w = Vector3::new(0.0, 0.0, -self.robot.mass_kg * GRAVITY_MPS2);
        let mut moment_w = Vector3::zeros();
        for leg in 0..4 {
            if !t.contact[leg] {
                continue;
            }
            let q = [self.q[3 * leg], self.q[3 * leg + 1], self.q[3 * leg + 2]];
            let (_, jac_b) = self.robot.legs.foot_kinematics_b(leg, &q);
            let tau = Vector3::new(torques[3 * leg], torques[3 * leg + 1], torques[3 * leg + 2]);
            let f_b = -jac_b.transpose().try_inverse()? * tau;
            let f_w = self.rot_w * f_b;
            force_w += f_w;
            moment_w += (self.foot_w[leg]
                - Vector3::new(0.0, 0.0, self.robot.legs.foot_radius_m)
                - self.com_w)
                .cross(&f_w);
        }
        if let Some(arm) = &self.robot.arm {
            let hook_w = self.base_pos_w_m() + self.rot_w * arm.kinematics(&self.arm_q).hook_b_m;
            let payload_w = Vector3::new(0.0, 0.0, -self.payload_kg * GRAVITY_MPS2);
            force_w += payload_w;
            moment_w += (hook_w - self.com_w).cross(&payload_w);
        }
        let r = self.rot_w.to_rotation_matrix();
        let inertia_w: Matrix3<f64> =
            r.matrix() * self.robot.inertia_b_kgm2 * r.matrix().transpose();
        let angacc_w = inertia_w.try_inverse()?
            * (moment_w
                - self
                    .angvel_w_radps
                    .cross(&(inertia_w * self.angvel_w_radps)));
        self.vel_w += force_w / self.robot.mass_kg * DT_S;
        self.com_w += self.vel_w * DT_S;
        self.angvel_w_radps += angacc_w * DT_S;
        self.rot_w = UnitQuaternion::from_scaled_axis(self.angvel_w_radps * DT_S) * self.rot_w;
        for leg in 0..4 {
            if let Some(target) = t.swing_targets_w[leg] {
                // The swing curve may aim below the ground; the foot stops on it.
                let radius = self.robot.legs.foot_radius_m;
                self.foot_w[leg] =
                    Vector3::new(target.pos_w.x, target.pos_w.y, target.pos_w.z.max(radius));
            }
        }
        let q_new = self.joint_angles()?;
        let dq = std::array::from_fn(|j| (q_new[j] - self.q[j]) / DT_S);
        self.q = q_new;
        Some(dq)
    }
}
