//! Closed loop against a single-rigid-body plant, in pure Rust.
//!
//! The plant is the SRBD the MPC assumes, with massless legs: stance feet are pinned to the
//! ground where they landed, and the forces they apply are recovered from the controller's
//! stance torques (f_w = -R J^-T tau, so clamping and the torque mapping are exercised);
//! swing feet follow the controller's swing target exactly (but stop on the ground). The
//! payload hangs at the hook of an arm whose spring reference makes the encoder pose its
//! static equilibrium. Joint angles come from the legs' inverse kinematics, rates from
//! finite differences.
//!
//! This checks the plumbing of the whole loop (frames, signs, CoM offset, contact plan,
//! footholds, the wrench feed-forward), not the MuJoCo behaviour.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use pacc_gait::GaitParams;
use pacc_mpc::arm::ArmParams;
use pacc_mpc::{Command, Controller, ControllerConfig, RobotParams, RobotState, GRAVITY_MPS2};

const DT_S: f64 = 0.002;

/// The arm with its spring reference set so that `q` is the static pose holding `payload_kg`.
fn arm_holding(payload_kg: f64, q: &[f64; 3]) -> ArmParams {
    ArmParams::pacc_default().with_spring_ref_holding(payload_kg, q)
}

struct Plant {
    robot: RobotParams,
    com_w: Vector3<f64>,
    vel_w: Vector3<f64>,
    rot_w: UnitQuaternion<f64>,
    angvel_w: Vector3<f64>,
    foot_w: [Vector3<f64>; 4],
    q: [f64; 12],
    payload_kg: f64,
    arm_q: [f64; 3],
}

impl Plant {
    fn new(robot: RobotParams, payload_kg: f64, arm_q: [f64; 3]) -> Self {
        let state = RobotState::standing(&robot).unwrap();
        let rot_w = state.base_quat_w;
        let foot_w = std::array::from_fn(|leg| {
            let q = state.leg_q_rad(leg);
            state.base_pos_w + rot_w * robot.legs.foot_kinematics_b(leg, &q).0
        });
        Self {
            com_w: state.base_pos_w + rot_w * robot.com_offset_b_m,
            vel_w: Vector3::zeros(),
            rot_w,
            angvel_w: Vector3::zeros(),
            foot_w,
            q: state.joint_q_rad,
            robot,
            payload_kg,
            arm_q,
        }
    }

    fn base_pos_w(&self) -> Vector3<f64> {
        self.com_w - self.rot_w * self.robot.com_offset_b_m
    }

    /// Joint angles for the current foot positions (None: a foot is out of reach).
    fn joint_angles(&self) -> Option<[f64; 12]> {
        let base = self.base_pos_w();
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

    fn state(&self, time_s: f64, dq: [f64; 12]) -> RobotState {
        let offset_w = self.rot_w * self.robot.com_offset_b_m;
        RobotState {
            time_s,
            base_pos_w: self.base_pos_w(),
            base_quat_w: self.rot_w,
            base_linvel_w: self.vel_w - self.angvel_w.cross(&offset_w),
            base_angvel_b: self.rot_w.inverse_transform_vector(&self.angvel_w),
            joint_q_rad: self.q,
            joint_dq_radps: dq,
            arm_q_rad: self.arm_q,
            arm_dq_radps: [0.0; 3],
        }
    }

    /// Integrates one step with the stance torques; swing feet jump to their targets.
    fn step(&mut self, controller: &Controller, torques: &[f64; 12]) -> Option<[f64; 12]> {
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
        let hook_w =
            self.base_pos_w() + self.rot_w * self.robot.arm.kinematics(&self.arm_q).hook_b_m;
        let payload_w = Vector3::new(0.0, 0.0, -self.payload_kg * GRAVITY_MPS2);
        force_w += payload_w;
        moment_w += (hook_w - self.com_w).cross(&payload_w);
        let r = self.rot_w.to_rotation_matrix();
        let inertia_w: Matrix3<f64> =
            r.matrix() * self.robot.inertia_b_kgm2 * r.matrix().transpose();
        let angacc_w = inertia_w.try_inverse()?
            * (moment_w - self.angvel_w.cross(&(inertia_w * self.angvel_w)));
        self.vel_w += force_w / self.robot.mass_kg * DT_S;
        self.com_w += self.vel_w * DT_S;
        self.angvel_w += angacc_w * DT_S;
        self.rot_w = UnitQuaternion::from_scaled_axis(self.angvel_w * DT_S) * self.rot_w;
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

/// What a walk measured.
#[derive(Debug)]
struct Walk {
    /// Forward distance from one second after the gait start to the end, m.
    distance_m: f64,
    /// Lowest and highest trunk height, m.
    z_min_m: f64,
    z_max_m: f64,
    /// Largest |roll| or |pitch|, rad.
    tilt_max_rad: f64,
}

/// Walks `gait` at 0.1 m/s with a payload (and the wrench estimate fed to the MPC or not)
/// for `duration_s`. Err when the robot falls (a foot out of reach or the trunk below 0.2 m).
fn walk(
    gait: &str,
    payload_kg: f64,
    use_arm_wrench: bool,
    duration_s: f64,
) -> Result<Walk, String> {
    let arm_q = [0.0, 0.4, -0.3];
    let robot = RobotParams {
        arm: arm_holding(payload_kg, &arm_q),
        ..RobotParams::aliengo_with_arm()
    };
    let config = ControllerConfig {
        gait: GaitParams::from_name(gait).unwrap(),
        use_arm_wrench,
        ..ControllerConfig::default()
    };
    let stand_time_s = config.stand_time_s;
    let mut controller = Controller::new(robot.clone(), config).unwrap();
    let mut plant = Plant::new(robot, payload_kg, arm_q);
    let mut dq = [0.0; 12];
    let ticks = (duration_s / DT_S) as usize;
    let (mut z_min_m, mut z_max_m, mut tilt_max_rad) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    let mut x_at_start = None;
    for tick in 0..ticks {
        let time_s = tick as f64 * DT_S;
        let state = plant.state(time_s, dq);
        if time_s >= stand_time_s + 1.0 && x_at_start.is_none() {
            x_at_start = Some(state.base_pos_w.x);
        }
        let torques = controller
            .tick(DT_S, &state, &Command::walk_forward(0.1))
            .unwrap();
        assert_eq!(controller.mpc_stats().failures, 0, "{gait}: MPC failures");
        dq = plant
            .step(&controller, &torques)
            .ok_or(format!("a foot went out of reach at {time_s} s"))?;
        let (roll, pitch, _) = plant.rot_w.euler_angles();
        let z = plant.base_pos_w().z;
        if z < 0.2 {
            return Err(format!("trunk at {z} m at {time_s} s"));
        }
        z_min_m = z_min_m.min(z);
        z_max_m = z_max_m.max(z);
        tilt_max_rad = tilt_max_rad.max(roll.abs()).max(pitch.abs());
    }
    let distance_m = plant.base_pos_w().x - x_at_start.unwrap();
    let walk = Walk {
        distance_m,
        z_min_m,
        z_max_m,
        tilt_max_rad,
    };
    eprintln!("{gait}, {payload_kg} kg, wrench used {use_arm_wrench}: {walk:?}");
    Ok(walk)
}

/// Walking at 0.1 m/s for `duration_s`: the distance after the first second of gait within
/// 25 %, the trunk within 1.5 cm of 0.35 m, level within 0.03 rad.
fn assert_walks_level(gait: &str, payload_kg: f64, duration_s: f64) {
    let w = walk(gait, payload_kg, true, duration_s)
        .unwrap_or_else(|e| panic!("{gait}, {payload_kg} kg: fell: {e}"));
    let expected_m = 0.1 * (duration_s - ControllerConfig::default().stand_time_s - 1.0);
    assert!(
        (w.distance_m - expected_m).abs() < 0.25 * expected_m,
        "{gait}: {w:?} vs {expected_m} m"
    );
    assert!(w.z_min_m > 0.335 && w.z_max_m < 0.365, "{gait}: {w:?}");
    assert!(w.tilt_max_rad < 0.03, "{gait}: {w:?}");
}

#[test]
fn crawls_with_a_light_payload_walk_forward_level() {
    assert_walks_level("bdc", 2.0, 9.5);
    assert_walks_level("cdc", 1.0, 6.0);
    assert_walks_level("cc", 2.0, 6.0);
}

#[test]
fn trot_with_payload_walks_forward_level() {
    assert_walks_level("trot", 2.0, 5.5);
}

#[test]
fn five_kg_needs_the_wrench_feedforward() {
    // Back-diagonal crawl with 5 kg at the hook: level with the estimate in the MPC, a fall
    // without it (the payload's moment, ~27 N m, is then an unmodelled disturbance).
    assert_walks_level("bdc", 5.0, 6.0);
    assert!(walk("bdc", 5.0, false, 6.0).is_err());
}
