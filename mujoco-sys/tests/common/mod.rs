//! Shared set-up for the scene tests: scenario parameters, the fixed-base arm rig, statics.
#![allow(dead_code)]

use std::sync::Arc;

use mujoco_sys::{ActuatorId, BodyId, Data, EqualityId, JointId, KeyframeId, Model};

pub const SCENE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/aliengo_arm.xml");
pub const GRAVITY_MPS2: f64 = 9.81;
/// Radius of the payload sphere, m (the inertia of a solid sphere of this radius is used).
pub const PAYLOAD_RADIUS_M: f64 = 0.05;
/// Payload masses of the study, kg.
pub const PAYLOADS_KG: [f64; 4] = [0.0, 1.0, 2.0, 5.0];
pub const LEG_NAMES: [&str; 4] = ["FL", "FR", "RL", "RR"];
pub const STAND_LEG_Q_RAD: [f64; 3] = [0.0, 0.9, -1.8];

/// Passive-arm impedance configurations of the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArmConfig {
    Damped,
    Underdamped,
}

impl ArmConfig {
    pub const ALL: [ArmConfig; 2] = [ArmConfig::Damped, ArmConfig::Underdamped];

    /// Joint-2 stiffness for a payload, N m/rad (5 for no payload, the documented choice).
    pub fn k2_nm_per_rad(payload_kg: f64) -> f64 {
        match payload_kg {
            m if m <= 1.0 => 5.0,
            m if m <= 2.0 => 10.0,
            _ => 25.0,
        }
    }

    pub fn stiffness_nm_per_rad(self, payload_kg: f64) -> [f64; 3] {
        let k2 = Self::k2_nm_per_rad(payload_kg);
        match self {
            ArmConfig::Damped => [10.0, k2, 10.0],
            ArmConfig::Underdamped => [0.5, k2, 0.1],
        }
    }

    pub fn damping_nms_per_rad(self) -> [f64; 3] {
        match self {
            ArmConfig::Damped => [1.0, 1.5, 1.0],
            ArmConfig::Underdamped => [0.05, 1.5, 0.05],
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            ArmConfig::Damped => "D",
            ArmConfig::Underdamped => "UD",
        }
    }
}

/// Ids of the scene objects the tests use.
pub struct Scene {
    pub trunk: BodyId,
    pub payload: BodyId,
    pub arm_link1: BodyId,
    pub arm_joints: [JointId; 3],
    pub arm_holds: [EqualityId; 3],
    pub trunk_hold: EqualityId,
    pub stand: KeyframeId,
    pub leg_joints: [JointId; 12],
    pub leg_motors: [ActuatorId; 12],
}

impl Scene {
    pub fn new(model: &Model) -> Scene {
        let leg_name = |i: usize, suffix: &str| {
            let part = ["hip", "thigh", "calf"][i % 3];
            format!("{}_{part}_{suffix}", LEG_NAMES[i / 3])
        };
        Scene {
            trunk: model.body("trunk").unwrap(),
            payload: model.body("payload").unwrap(),
            arm_link1: model.body("arm_link1").unwrap(),
            arm_joints: [1, 2, 3].map(|i| model.joint(&format!("arm_joint{i}")).unwrap()),
            arm_holds: [1, 2, 3].map(|i| model.equality(&format!("arm_hold{i}")).unwrap()),
            trunk_hold: model.equality("trunk_hold").unwrap(),
            stand: model.keyframe("stand").unwrap(),
            leg_joints: std::array::from_fn(|i| model.joint(&leg_name(i, "joint")).unwrap()),
            leg_motors: std::array::from_fn(|i| model.actuator(&leg_name(i, "motor")).unwrap()),
        }
    }
}

pub fn load() -> (Model, Scene) {
    let model = Model::from_xml_path(SCENE).expect("scene loads");
    let scene = Scene::new(&model);
    (model, scene)
}

/// Sets the payload mass (solid sphere inertia about its centre).
pub fn set_payload(model: &mut Model, scene: &Scene, payload_kg: f64) {
    let i = 0.4 * payload_kg * PAYLOAD_RADIUS_M * PAYLOAD_RADIUS_M;
    model
        .set_body_mass_inertia(scene.payload, payload_kg, [i; 3])
        .unwrap();
}

pub fn set_arm(model: &mut Model, scene: &Scene, stiffness: [f64; 3], damping: [f64; 3]) {
    for (j, (k, d)) in scene.arm_joints.iter().zip(stiffness.iter().zip(damping)) {
        model.set_joint_stiffness(*j, *k).unwrap();
        model.set_joint_damping(*j, d).unwrap();
        model.set_joint_springref(*j, 0.0).unwrap();
    }
}

/// Joint-space PD on the legs towards the standing posture (torques clamped by ctrlrange).
pub fn leg_pd(data: &mut Data, scene: &Scene, kp: f64, kd: f64) {
    let mut tau = [0.0; 12];
    for (i, t) in tau.iter_mut().enumerate() {
        let j = scene.leg_joints[i];
        let q = data.joint_qpos(j)[0];
        let dq = data.joint_qvel(j)[0];
        *t = kp * (STAND_LEG_Q_RAD[i % 3] - q) - kd * dq;
    }
    let ctrl = data.ctrl_mut();
    for (i, t) in tau.iter().enumerate() {
        ctrl[scene.leg_motors[i].index()] = *t;
    }
}

/// Fixed-base state: keyframe `stand`, arm at `q_arm`, zero velocity, forward.
pub fn pose_fixed_base(data: &mut Data, scene: &Scene, q_arm: [f64; 3]) {
    data.reset_to_keyframe(scene.stand);
    let model = Arc::clone(data.model());
    for (j, q) in scene.arm_joints.iter().zip(q_arm) {
        data.qpos_mut()[model.joint_qpos_adr(*j)] = q;
    }
    data.forward();
}

/// Generalised gravity + spring residual of the arm dofs at zero velocity:
/// r = qfrc_passive - qfrc_bias (zero at a static equilibrium).
pub fn arm_static_residual(data: &mut Data, scene: &Scene, q_arm: [f64; 3]) -> [f64; 3] {
    pose_fixed_base(data, scene, q_arm);
    let model = Arc::clone(data.model());
    scene.arm_joints.map(|j| {
        let dof = model.joint_dof_adr(j);
        data.qfrc_passive()[dof] - data.qfrc_bias()[dof]
    })
}

fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> [f64; 3] {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    std::array::from_fn(|c| {
        let mut m = a;
        for r in 0..3 {
            m[r][c] = b[r];
        }
        det(m) / d
    })
}

/// Static equilibrium of the arm with the trunk in the standing pose (Newton from q = 0).
pub fn arm_static_equilibrium(data: &mut Data, scene: &Scene) -> [f64; 3] {
    let mut q = [0.0; 3];
    for _ in 0..50 {
        let r = arm_static_residual(data, scene, q);
        if r.iter().map(|x| x.abs()).fold(0.0, f64::max) < 1e-11 {
            return q;
        }
        let h = 1e-6;
        let mut jac = [[0.0; 3]; 3];
        for c in 0..3 {
            let mut qp = q;
            qp[c] += h;
            let rp = arm_static_residual(data, scene, qp);
            for r_i in 0..3 {
                jac[r_i][c] = (rp[r_i] - r[r_i]) / h;
            }
        }
        let dq = solve3(jac, r);
        for i in 0..3 {
            q[i] -= dq[i];
        }
    }
    panic!("arm static equilibrium did not converge: q = {q:?}");
}

/// Linearised single-joint oscillator about `q_eq` (other arm joints held):
/// (I_eff from the mass matrix incl. armature, k_total = k + k_grav), k_grav = d(qfrc_bias)/dq.
pub fn linearised_joint(
    data: &mut Data,
    scene: &Scene,
    q_eq: [f64; 3],
    joint: usize,
) -> (f64, f64) {
    let model = Arc::clone(data.model());
    let dof = model.joint_dof_adr(scene.arm_joints[joint]);
    let nv = model.nv();
    pose_fixed_base(data, scene, q_eq);
    let mut m = vec![0.0; nv * nv];
    data.mass_matrix(&mut m).unwrap();
    let i_eff = m[dof * nv + dof];
    let h = 1e-6;
    let bias_at = |data: &mut Data, dq: f64| {
        let mut q = q_eq;
        q[joint] += dq;
        pose_fixed_base(data, scene, q);
        data.qfrc_bias()[dof]
    };
    let k_grav = (bias_at(data, h) - bias_at(data, -h)) / (2.0 * h);
    let k = model.joint_stiffness(scene.arm_joints[joint]);
    (i_eff, k + k_grav)
}

/// A model with the trunk welded in the standing pose (the fixed-base variant).
pub fn fixed_base_model(payload_kg: f64, config: ArmConfig) -> (Model, Scene) {
    let (mut model, scene) = load();
    set_payload(&mut model, &scene, payload_kg);
    set_arm(
        &mut model,
        &scene,
        config.stiffness_nm_per_rad(payload_kg),
        config.damping_nms_per_rad(),
    );
    model.set_equality_active(scene.trunk_hold, true);
    (model, scene)
}
