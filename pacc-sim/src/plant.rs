//! The plant adapter: the MuJoCo scene on one side, plain data on the other.
//!
//! - [`Plant::new`] loads the MJCF, applies the scenario's payload and arm impedance (one MJCF
//!   serves every configuration) and the seeded initial perturbation.
//! - [`Plant::robot_state`] reads what a real robot's estimator would give the controller (base
//!   pose and twist, leg and arm encoders) as the controller's own [`RobotState`], with the
//!   plant's seeded sensor noise.
//! - [`Plant::apply_torques`] + [`Plant::step`] advance the physics and detect divergence.
//! - [`Plant::record`] reads the simulator's ground truth into a step's [`StepRecord`]. After
//!   `mj_step`, MuJoCo's derived quantities (body poses, `cacc`, contact forces, sensors)
//!   describe the state at the *start* of that step, the one the applied torques acted on: the
//!   record reports them with that time stamp, with the joints and the trunk's pose and twist of
//!   that state (read before the step), so every field of the record is of one instant.

use crate::events::Disturbance;
use crate::log::{Body, BodyPose, FixedFrame, Part, RobotModel, Shape};
use crate::noise::Rng;
use crate::scenario::{ArmImpedance, ArmStart, NoiseSpec, Scenario};
use crate::step::StepRecord;
use mujoco_sys::{ActuatorId, BodyId, Data, GeomId, GeomType, JointId, Model, SensorId, SiteId};
use nalgebra::{UnitQuaternion, Vector3};
use pacc_gait::Leg;
use pacc_mpc::RobotState;
use std::path::Path;
use std::sync::Arc;

const LEG_JOINTS: [&str; 3] = Leg::JOINTS;

/// Errors of the plant: loading, configuring and stepping the scene.
#[derive(Debug)]
pub enum PlantError {
    /// MuJoCo refused the scene or a parameter (its message names the object and value).
    Mujoco(mujoco_sys::Error),
    /// The simulation produced a bad state (NaN, MuJoCo warning).
    Diverged(String),
    /// An arm joint's spring cannot hold the payload inside the joint's range: the arm would
    /// rest on its stop (the scenario's stiffness is too low for its payload).
    ArmCannotHold {
        /// The joint, 1..3.
        joint: usize,
        /// Its stiffness, N m/rad.
        stiffness_nm_per_rad: f64,
        /// Its range, rad.
        range_rad: (f64, f64),
        /// The stop the arm would rest on, rad.
        stop_rad: f64,
        /// The smallest stiffness that holds the payload inside the range, N m/rad (`None`
        /// when even 1000 N m/rad more does not).
        smallest_nm_per_rad: Option<f64>,
    },
    /// The model's gravity is not the one the controller and the metrics assume
    /// ([`pacc_mpc::GRAVITY_MPS2`] along -z).
    Gravity {
        /// The model's gravity, world frame, m/s^2.
        model_w_mps2: [f64; 3],
    },
    /// A model parameter (the payload's mass) was to change during the run while another
    /// owner holds the plant's model.
    ModelShared,
}

impl std::fmt::Display for PlantError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlantError::Mujoco(e) => write!(f, "{e}"),
            PlantError::Diverged(s) => write!(f, "simulation diverged: {s}"),
            PlantError::ModelShared => write!(
                f,
                "the payload's mass cannot change during the run: the plant's model is shared \
                 (drop the other `Arc<Model>` clones before stepping)"
            ),
            PlantError::Gravity { model_w_mps2 } => write!(
                f,
                "the scene's gravity (`<option gravity>`) is {model_w_mps2:?} m/s^2; the \
                 controller and the metrics assume (0, 0, -{}) m/s^2, nothing was run",
                pacc_mpc::GRAVITY_MPS2
            ),
            PlantError::ArmCannotHold {
                joint,
                stiffness_nm_per_rad,
                range_rad,
                stop_rad,
                smallest_nm_per_rad,
            } => {
                write!(
                    f,
                    "`arm.k_nm_per_rad[{}]` = {stiffness_nm_per_rad} N m/rad: arm joint {joint} \
                     cannot hold the payload inside its range [{}, {}] rad (the arm would rest \
                     on its stop at {stop_rad} rad); ",
                    joint - 1,
                    range_rad.0,
                    range_rad.1
                )?;
                match smallest_nm_per_rad {
                    Some(k) => write!(
                        f,
                        "the smallest stiffness that holds it is {:.3} N m/rad, nothing was run",
                        (k * 1000.0).ceil() / 1000.0
                    ),
                    None => write!(
                        f,
                        "no stiffness up to 1000 N m/rad holds it, nothing was run"
                    ),
                }
            }
        }
    }
}
impl std::error::Error for PlantError {}
impl From<mujoco_sys::Error> for PlantError {
    fn from(e: mujoco_sys::Error) -> Self {
        PlantError::Mujoco(e)
    }
}

/// Ids the adapter uses, looked up once by name.
#[derive(Debug, Clone)]
struct SceneIds {
    root: JointId,
    leg_joints: [JointId; 12],
    motors: [ActuatorId; 12],
    arm_joints: [JointId; 3],
    trunk: BodyId,
    payload: BodyId,
    feet: [GeomId; 4],
    floor: GeomId,
    payload_geom: GeomId,
    hook_site: SiteId,
    hook_force: SensorId,
    robot_bodies: Vec<BodyId>,
}

impl SceneIds {
    fn look_up(m: &Model) -> Result<SceneIds, mujoco_sys::Error> {
        let mut leg_joints = Vec::with_capacity(12);
        let mut motors = Vec::with_capacity(12);
        let mut feet = Vec::with_capacity(4);
        for leg in Leg::ALL.map(Leg::name) {
            for j in LEG_JOINTS {
                leg_joints.push(m.joint(&format!("{leg}_{j}_joint"))?);
                motors.push(m.actuator(&format!("{leg}_{j}_motor"))?);
            }
            feet.push(m.geom(&format!("{leg}_foot"))?);
        }
        let payload = m.body("payload")?;
        let robot_bodies = (1..m.nbody())
            .filter_map(|i| m.id_from_index::<BodyId>(i))
            .filter(|b| *b != payload)
            .collect();
        Ok(SceneIds {
            root: m.joint("root")?,
            leg_joints: leg_joints.try_into().expect("12 joints"),
            motors: motors.try_into().expect("12 motors"),
            arm_joints: [
                m.joint(ARM_JOINT_NAMES[0])?,
                m.joint(ARM_JOINT_NAMES[1])?,
                m.joint(ARM_JOINT_NAMES[2])?,
            ],
            trunk: m.body("trunk")?,
            payload,
            feet: feet.try_into().expect("4 feet"),
            floor: m.geom("floor")?,
            payload_geom: m.geom("payload_geom")?,
            hook_site: m.site("hook_site")?,
            hook_force: m.sensor("hook_force")?,
            robot_bodies,
        })
    }
}

/// The MuJoCo scene configured for one scenario.
pub struct Plant {
    data: Data,
    ids: SceneIds,
    robot_mass_kg: f64,
    qadr: [usize; 15],
    dadr: [usize; 15],
    root_qadr: usize,
    root_dadr: usize,
    arm_equilibrium_rad: [f64; 3],
    /// The sensor model: noise levels and the run's seeded generator (drawn first for the
    /// initial perturbation, then for every reading).
    noise: NoiseSpec,
    rng: Rng,
    /// The exact state the last [`Plant::step`] started from (`None` before the first step):
    /// the instant of MuJoCo's derived quantities after the step.
    step_start: Option<RobotState>,
}

/// Loads the scene and applies a scenario's payload and arm impedance. The payload is a solid
/// sphere of the scene's `payload_geom` radius.
pub fn configured_model(scene: &Path, scenario: &Scenario) -> Result<Model, PlantError> {
    let mut model = Model::from_xml_path(scene)?;
    set_payload_mass(&mut model, scenario.payload_kg)?;
    apply_arm_impedance(&mut model, &scenario.arm_impedance())?;
    model.set_timestep_s(scenario.sim.timestep_s)?;
    Ok(model)
}

/// Gives the scene's payload the mass `payload_kg` as a solid sphere of the `payload_geom`'s
/// radius (its centre at the hook).
pub fn set_payload_mass(model: &mut Model, payload_kg: f64) -> Result<(), PlantError> {
    let payload = model.body("payload")?;
    let radius_m = model.geom_size_m(model.geom("payload_geom")?)[0];
    let i = 0.4 * payload_kg * radius_m * radius_m;
    model.set_body_mass_inertia(payload, payload_kg, [i, i, i])?;
    Ok(())
}

/// Names of the three arm joints in the scene, joint 1 (yaw) to joint 3.
pub const ARM_JOINT_NAMES: [&str; 3] = ["arm_joint1", "arm_joint2", "arm_joint3"];

/// Gives the scene's arm joints this stiffness and damping, with the spring reference at 0 (the
/// arm sags to its carrying equilibrium under its own and the payload's weight). MuJoCo refuses
/// negative or non-finite values ([`PlantError::Mujoco`], naming the joint).
pub fn apply_arm_impedance(model: &mut Model, impedance: &ArmImpedance) -> Result<(), PlantError> {
    for (k, name) in ARM_JOINT_NAMES.iter().enumerate() {
        let j = model.joint(name)?;
        model.set_joint_stiffness(j, impedance.k_nm_per_rad[k])?;
        model.set_joint_damping(j, impedance.d_nms_per_rad[k])?;
        model.set_joint_springref(j, 0.0)?;
    }
    Ok(())
}

impl Plant {
    /// A plant in the standing keyframe, the arm at `arm_start` (its static equilibrium, or
    /// q = 0), with the initial perturbation of `noise` applied, drawn from a generator seeded
    /// with `seed`; the same generator then draws the sensor noise of [`Plant::robot_state`].
    /// The static equilibrium is computed either way ([`Plant::arm_equilibrium_rad`]).
    pub fn new(
        model: Arc<Model>,
        noise: &NoiseSpec,
        seed: u64,
        arm_start: ArmStart,
    ) -> Result<Plant, PlantError> {
        let gravity = model.gravity_w_mps2();
        let expected = [0.0, 0.0, -pacc_mpc::GRAVITY_MPS2];
        if gravity
            .iter()
            .zip(expected)
            .any(|(g, e)| (g - e).abs() > 1e-9)
        {
            return Err(PlantError::Gravity {
                model_w_mps2: gravity,
            });
        }
        let mut rng = Rng::new(seed);
        let rng = &mut rng;
        let ids = SceneIds::look_up(&model)?;
        let robot_mass_kg = ids
            .robot_bodies
            .iter()
            .map(|b| model.body_mass_kg(*b))
            .sum();
        let mut qadr = [0; 15];
        let mut dadr = [0; 15];
        for (k, j) in ids
            .leg_joints
            .iter()
            .chain(ids.arm_joints.iter())
            .enumerate()
        {
            qadr[k] = model.joint_qpos_adr(*j);
            dadr[k] = model.joint_dof_adr(*j);
        }
        let root_qadr = model.joint_qpos_adr(ids.root);
        let root_dadr = model.joint_dof_adr(ids.root);
        let mut data = Data::new(Arc::clone(&model))?;
        data.reset_to_keyframe_named("stand")?;
        {
            let q = data.qpos_mut();
            q[root_qadr] += noise.init_base_xy_std_m * rng.gaussian();
            q[root_qadr + 1] += noise.init_base_xy_std_m * rng.gaussian();
            let yaw = noise.init_yaw_std_rad * rng.gaussian();
            let q0 = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                q[root_qadr + 3],
                q[root_qadr + 4],
                q[root_qadr + 5],
                q[root_qadr + 6],
            ));
            let q1 = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * q0;
            q[root_qadr + 3] = q1.w;
            q[root_qadr + 4] = q1.i;
            q[root_qadr + 5] = q1.j;
            q[root_qadr + 6] = q1.k;
        }
        let mut plant = Plant {
            data,
            ids,
            robot_mass_kg,
            qadr,
            dadr,
            root_qadr,
            root_dadr,
            arm_equilibrium_rad: [0.0; 3],
            noise: noise.clone(),
            rng: Rng::new(0),
            step_start: None,
        };
        // Start with the arm at rest in its static equilibrium under the payload (springs
        // against link and payload weight), then perturb it: the payload is not dropped
        // from q = 0 at t = 0.
        plant.settle_arm_statically()?;
        plant.arm_equilibrium_rad = plant.arm_q_rad();
        for k in 12..15 {
            let a = plant.qadr[k];
            let start = match arm_start {
                ArmStart::Equilibrium => plant.data.qpos()[a],
                ArmStart::Zero => 0.0,
            };
            plant.data.qpos_mut()[a] = start + noise.init_arm_std_rad * rng.gaussian();
        }
        plant.data.forward();
        plant.rng = rng.clone();
        Ok(plant)
    }

    /// Puts the arm joints at their static equilibrium for the current trunk pose (zero
    /// velocity): damped Newton iterations on the arm rows of `qfrc_passive - qfrc_bias`
    /// (finite-difference Jacobian, backtracking on the residual), kept inside the joints'
    /// ranges. The trunk and legs are not moved.
    ///
    /// When a joint's spring cannot hold the payload inside the joint's range (the arm would
    /// rest on its stop), the error names the joint, its stiffness and the smallest stiffness
    /// that holds it ([`PlantError::ArmCannotHold`]).
    pub fn settle_arm_statically(&mut self) -> Result<(), PlantError> {
        let arm_q: [usize; 3] = [self.qadr[12], self.qadr[13], self.qadr[14]];
        let start = arm_q.map(|a| self.data.qpos()[a]);
        let (settled, r) = self.solve_arm_equilibrium([0.0; 3]);
        if settled {
            return Ok(());
        }
        // Which joint is held by its stop, pushed outwards.
        let model = Arc::clone(self.data.model());
        let joints = self.ids.arm_joints;
        for c in 0..3 {
            let Some((lo, hi)) = model.joint_range(joints[c]) else {
                continue;
            };
            let q = self.data.qpos()[arm_q[c]];
            let at_stop =
                (q - lo).abs() < 1e-6 && r[c] < 0.0 || (hi - q).abs() < 1e-6 && r[c] > 0.0;
            if !at_stop {
                continue;
            }
            let k = model.joint_stiffness(joints[c]);
            // The smallest extra stiffness that settles the arm inside its range (bisection;
            // the equilibrium moves inwards as the spring stiffens).
            let holds = |plant: &mut Plant, extra: f64| {
                for (i, a) in arm_q.iter().enumerate() {
                    plant.data.qpos_mut()[*a] = start[i];
                }
                let mut dk = [0.0; 3];
                dk[c] = extra;
                plant.solve_arm_equilibrium(dk).0
            };
            let (mut lo_k, mut hi_k) = (0.0, 1000.0);
            let smallest = if holds(self, hi_k) {
                for _ in 0..30 {
                    let mid = 0.5 * (lo_k + hi_k);
                    if holds(self, mid) {
                        hi_k = mid;
                    } else {
                        lo_k = mid;
                    }
                }
                Some(k + hi_k)
            } else {
                None
            };
            return Err(PlantError::ArmCannotHold {
                joint: c + 1,
                stiffness_nm_per_rad: k,
                range_rad: (lo, hi),
                stop_rad: if r[c] < 0.0 { lo } else { hi },
                smallest_nm_per_rad: smallest,
            });
        }
        Err(PlantError::Diverged(format!(
            "the arm's static equilibrium was not found (residual {r:?} N m)"
        )))
    }

    /// Damped, range-bounded Newton iterations for the arm's static equilibrium, with
    /// `extra_k` N m/rad added to the joints' springs (about their spring reference). Returns
    /// whether the residual vanished and the last residual (N m).
    fn solve_arm_equilibrium(&mut self, extra_k: [f64; 3]) -> (bool, [f64; 3]) {
        let arm_q: [usize; 3] = [self.qadr[12], self.qadr[13], self.qadr[14]];
        let arm_v: [usize; 3] = [self.dadr[12], self.dadr[13], self.dadr[14]];
        let model = Arc::clone(self.data.model());
        let joints = self.ids.arm_joints;
        let springref = joints.map(|j| model.joint_springref(j));
        let ranges = joints.map(|j| model.joint_range(j));
        self.data.qvel_mut().iter_mut().for_each(|v| *v = 0.0);
        let residual = |data: &mut Data| -> [f64; 3] {
            data.forward();
            let (p, b) = (data.qfrc_passive(), data.qfrc_bias());
            let q = data.qpos();
            std::array::from_fn(|c| {
                p[arm_v[c]] - b[arm_v[c]] - extra_k[c] * (q[arm_q[c]] - springref[c])
            })
        };
        let norm = |r: &[f64; 3]| r.iter().map(|x| x.abs()).fold(0.0, f64::max);
        let clamp = |c: usize, q: f64| match ranges[c] {
            Some((lo, hi)) => q.clamp(lo, hi),
            None => q,
        };
        const H: f64 = 1e-6;
        let mut r0 = residual(&mut self.data);
        for _ in 0..200 {
            if norm(&r0) < 1e-9 {
                break;
            }
            let mut jac = nalgebra::Matrix3::zeros();
            for c in 0..3 {
                self.data.qpos_mut()[arm_q[c]] += H;
                let r = residual(&mut self.data);
                self.data.qpos_mut()[arm_q[c]] -= H;
                for row in 0..3 {
                    jac[(row, c)] = (r[row] - r0[row]) / H;
                }
            }
            // The residual is minus the gradient of the potential energy U (springs and
            // gravity), so the arm's rest pose is a minimum of U reached downhill from the
            // start: a Newton step on U with its Hessian -J (symmetrised) shifted to be
            // positive definite where gravity outweighs the springs (a weak spring under a
            // heavy payload: the pose folds over instead of balancing on a maximum). A joint
            // without stiffness or gravity torque (a yaw joint with k = 0) is neutral: its
            // row is zero and it keeps its position.
            let hess = -(jac + jac.transpose()) * 0.5;
            let eig = nalgebra::SymmetricEigen::new(hess);
            let scale_h = eig.eigenvalues.amax().max(1e-6);
            let lowest = eig.eigenvalues.min();
            let shift = if lowest > 1e-6 * scale_h {
                0.0
            } else {
                1e-3 * scale_h - lowest
            };
            let shifted = hess + nalgebra::Matrix3::identity() * shift;
            let Some(step) = shifted.cholesky().map(|c| c.solve(&Vector3::from(r0))) else {
                return (false, r0);
            };
            // Steps of at most 0.2 rad, halved until U decreases (its change estimated from
            // the residuals at both ends) and the residual with it near the rest pose.
            let q_old = arm_q.map(|a| self.data.qpos()[a]);
            let mut scale = (0.2 / step.amax().max(1e-300)).min(1.0);
            let mut improved = false;
            for _ in 0..30 {
                for c in 0..3 {
                    self.data.qpos_mut()[arm_q[c]] = clamp(c, q_old[c] + scale * step[c]);
                }
                let r = residual(&mut self.data);
                let dq: [f64; 3] = std::array::from_fn(|c| self.data.qpos()[arm_q[c]] - q_old[c]);
                let du: f64 = (0..3).map(|c| -0.5 * (r[c] + r0[c]) * dq[c]).sum();
                if du < 0.0 || norm(&r) < norm(&r0) {
                    r0 = r;
                    improved = true;
                    break;
                }
                scale *= 0.5;
            }
            if !improved {
                for c in 0..3 {
                    self.data.qpos_mut()[arm_q[c]] = q_old[c];
                }
                r0 = residual(&mut self.data);
                break;
            }
        }
        (norm(&r0) <= 1e-6, r0)
    }

    /// The arm's static carrying equilibrium in the standing pose (joints 1..3, rad): where the
    /// arm comes to rest under its payload with this scenario's impedance, before the
    /// initial perturbation.
    pub fn arm_equilibrium_rad(&self) -> [f64; 3] {
        self.arm_equilibrium_rad
    }

    /// Read access to the simulator state (for cross-checks and tools).
    pub fn data(&self) -> &Data {
        &self.data
    }

    /// Joint ids of the 12 leg joints, FL, FR, RL, RR x (hip, thigh, calf).
    pub fn leg_joints(&self) -> [JointId; 12] {
        self.ids.leg_joints
    }

    /// Writes the 12 leg joint angles (rad) and recomputes the kinematics (`mj_forward`).
    pub fn set_leg_joints(&mut self, q_rad: &[f64; 12]) {
        for (a, q) in self.qadr.iter().zip(q_rad) {
            self.data.qpos_mut()[*a] = *q;
        }
        self.data.forward();
    }

    /// The model.
    pub fn model(&self) -> &Arc<Model> {
        self.data.model()
    }

    /// Simulation time of the current state, s.
    pub fn time_s(&self) -> f64 {
        self.data.time_s()
    }

    /// What the controller is given: the current state as the robot's estimator and encoders
    /// would report it, with the scenario's seeded sensor noise.
    pub fn robot_state(&mut self) -> RobotState {
        let mut rng = self.rng.clone();
        let noise = self.noise.clone();
        let state = self.read_state(|std| rng.normal(std), &noise);
        self.rng = rng;
        state
    }

    /// The current state without noise (for logs and checks).
    pub fn exact_state(&self) -> RobotState {
        self.read_state(|_| 0.0, &NoiseSpec::none())
    }

    /// The state with `noise(std)` added to each reading (in a fixed order: leg joints, arm
    /// joints, then the trunk's twist).
    fn read_state(&self, mut noise: impl FnMut(f64) -> f64, spec: &NoiseSpec) -> RobotState {
        let q = self.data.qpos();
        let v = self.data.qvel();
        let da = self.root_dadr;
        let mut joint_q_rad = [0.0; 12];
        let mut joint_dq_radps = [0.0; 12];
        for k in 0..12 {
            joint_q_rad[k] = q[self.qadr[k]] + noise(spec.encoder_std_rad);
            joint_dq_radps[k] = v[self.dadr[k]] + noise(spec.encoder_vel_std_radps);
        }
        let mut arm_q_rad = [0.0; 3];
        let mut arm_dq_radps = [0.0; 3];
        for k in 0..3 {
            arm_q_rad[k] = q[self.qadr[12 + k]] + noise(spec.encoder_std_rad);
            arm_dq_radps[k] = v[self.dadr[12 + k]] + noise(spec.encoder_vel_std_radps);
        }
        let mut lin = [0.0; 3];
        let mut ang = [0.0; 3];
        for i in 0..3 {
            lin[i] = v[da + i] + noise(spec.linvel_std_mps);
            ang[i] = v[da + 3 + i] + noise(spec.gyro_std_radps);
        }
        let (base_pos_w_m, base_quat_w) = self.base_pose_w();
        RobotState {
            time_s: self.data.time_s(),
            base_pos_w_m,
            base_quat_w,
            base_linvel_w_mps: Vector3::from(lin),
            base_angvel_b_radps: Vector3::from(ang),
            joint_q_rad,
            joint_dq_radps,
            arm_q_rad,
            arm_dq_radps,
        }
    }

    /// Exact (noise-free) trunk position and orientation of the current state.
    pub fn base_pose_w(&self) -> (Vector3<f64>, UnitQuaternion<f64>) {
        let q = self.data.qpos();
        let a = self.root_qadr;
        (
            Vector3::new(q[a], q[a + 1], q[a + 2]),
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                q[a + 3],
                q[a + 4],
                q[a + 5],
                q[a + 6],
            )),
        )
    }

    /// Exact arm joint angles q1..q3, rad.
    pub fn arm_q_rad(&self) -> [f64; 3] {
        let q = self.data.qpos();
        [q[self.qadr[12]], q[self.qadr[13]], q[self.qadr[14]]]
    }

    /// Exact trunk origin velocity, world, m/s.
    pub fn base_linvel_w_mps(&self) -> Vector3<f64> {
        let v = self.data.qvel();
        let a = self.root_dadr;
        Vector3::new(v[a], v[a + 1], v[a + 2])
    }

    /// Exact trunk twist (MuJoCo's free-joint `qvel`): linear (trunk origin, world, m/s) and
    /// angular (trunk frame, rad/s).
    pub fn base_twist(&self) -> ([f64; 3], [f64; 3]) {
        let v = self.data.qvel();
        let d = self.root_dadr;
        ([v[d], v[d + 1], v[d + 2]], [v[d + 3], v[d + 4], v[d + 5]])
    }

    /// Writes the 12 leg torques (N m, FL, FR, RL, RR x hip, thigh, calf) to the motors.
    pub fn apply_torques(&mut self, tau_nm: &[f64; 12]) {
        let motors = self.ids.motors;
        let ctrl = self.data.ctrl_mut();
        for (m, t) in motors.iter().zip(tau_nm) {
            ctrl[m.index()] = *t;
        }
    }

    /// Applies what the events do on the next physics step: the push on the trunk (at its
    /// centre of mass) and the hook impulse's force on the payload (at the hook), both world
    /// frame and held until changed, and a new payload mass. Changing the mass needs the
    /// plant to own its model alone ([`PlantError::ModelShared`] otherwise).
    pub fn apply_disturbance(&mut self, d: &Disturbance) -> Result<(), PlantError> {
        let (trunk, payload) = (self.ids.trunk, self.ids.payload);
        self.data
            .set_body_applied_wrench_w(trunk, d.push_force_w_n, [0.0; 3])?;
        self.data
            .set_body_applied_wrench_w(payload, d.hook_force_w_n, [0.0; 3])?;
        if let Some(kg) = d.payload_kg {
            let model = self.data.model_mut().ok_or(PlantError::ModelShared)?;
            set_payload_mass(model, kg)?;
        }
        Ok(())
    }

    /// One physics step; an error when the state diverged (NaN, bad accelerations).
    pub fn step(&mut self) -> Result<(), PlantError> {
        self.step_start = Some(self.exact_state());
        self.data.step();
        self.data
            .check_divergence()
            .map_err(|e| PlantError::Diverged(e.to_string()))
    }

    /// The 3D view's description of this plant's scene ([`robot_model`]).
    pub fn robot_model(&self) -> RobotModel {
        robot_model(
            self.data.model(),
            &self.ids.leg_joints,
            &self.ids.arm_joints,
        )
    }

    /// World poses of every body but the world, in [`Plant::robot_model`]'s order, at the
    /// same instant as [`Plant::record`]'s truth; `out` is cleared first.
    pub fn body_poses_w(&self, out: &mut Vec<BodyPose>) {
        let m = self.data.model();
        out.clear();
        out.extend(
            (1..m.nbody())
                .filter_map(|i| m.id_from_index::<BodyId>(i))
                .map(|b| BodyPose {
                    pos_m: self.data.body_xpos_w_m(b),
                    quat_wxyz: self.data.body_xquat_w(b),
                }),
        );
    }

    /// Mass of the robot without the payload (trunk, legs, arm, hook), kg: a fact of the
    /// scene, read once from the model.
    pub fn robot_mass_kg(&self) -> f64 {
        self.robot_mass_kg
    }

    /// The simulator's part of the step's record: the ground truth of the state the last
    /// [`Plant::step`] started from (or, before any step, of the initial state after
    /// `forward`), one instant for every field (see the [module docs](self)); the
    /// measurements and the controller's fields are left at their defaults.
    pub fn record(&self) -> StepRecord {
        let d = &self.data;
        let ids = &self.ids;
        let m = d.model();
        let mut com = [0.0; 3];
        let mut acc = [0.0; 3];
        for b in &ids.robot_bodies {
            let mb = m.body_mass_kg(*b);
            let c = d.body_com_w_m(*b);
            let a = d.body_com_acc_w(*b);
            for i in 0..3 {
                com[i] += mb * c[i];
                acc[i] += mb * a[3 + i];
            }
        }
        for i in 0..3 {
            com[i] /= self.robot_mass_kg;
            acc[i] /= self.robot_mass_kg;
        }
        // The force sensor gives the force of the hook (parent) on the payload in the site
        // frame; the payload pushes on the robot with the opposite force.
        let f_s = d.sensor(ids.hook_force);
        let r = d.site_xmat_w(ids.hook_site);
        let mut hook_force = [0.0; 3];
        for (i, h) in hook_force.iter_mut().enumerate() {
            *h = -(r[3 * i] * f_s[0] + r[3 * i + 1] * f_s[1] + r[3 * i + 2] * f_s[2]);
        }
        let (push_force_w_n, _) = d.body_applied_wrench_w(ids.trunk);
        // The joints and the trunk's pose and twist of that same state.
        let s = self.step_start.unwrap_or_else(|| self.exact_state());
        let (roll, pitch, yaw) = s.base_quat_w.euler_angles();
        let q = s.base_quat_w;
        let mut t = StepRecord {
            time_s: d.time_s() - m.timestep_s(),
            base_pos_w_m: s.base_pos_w_m.into(),
            base_quat_wxyz: [q.w, q.i, q.j, q.k],
            base_rpy_rad: [roll, pitch, yaw],
            base_linvel_w_mps: s.base_linvel_w_mps.into(),
            base_angvel_b_radps: s.base_angvel_b_radps.into(),
            joint_q_rad: s.joint_q_rad,
            joint_dq_radps: s.joint_dq_radps,
            arm_q_rad: s.arm_q_rad,
            arm_dq_radps: s.arm_dq_radps,
            push_force_w_n,
            push_point_w_m: d.body_com_w_m(ids.trunk),
            com_pos_w_m: com,
            com_acc_w_mps2: acc,
            hook_pos_w_m: d.site_xpos_w_m(ids.hook_site),
            hook_force_w_n: hook_force,
            payload_pos_w_m: d.body_com_w_m(ids.payload),
            payload_mass_kg: m.body_mass_kg(ids.payload),
            payload_acc_w_mps2: {
                let a = d.body_com_acc_w(ids.payload);
                [a[3], a[4], a[5]]
            },
            ..StepRecord::default()
        };
        for leg in 0..4 {
            let p = d.geom_xpos_w_m(ids.feet[leg]);
            t.feet_pos_w_m[leg] = p;
            t.foot_ground_w_m[leg] = [p[0], p[1], 0.0];
        }
        let mut contact_points = [0usize; 4];
        for c in d.contacts() {
            if !c.involves(ids.floor) {
                continue;
            }
            let other = c.other(ids.floor).expect("involves the floor");
            if let Some(leg) = ids.feet.iter().position(|g| *g == other) {
                let f = c.force_on_w_n(other).expect("involves the foot");
                add_to(&mut t.grf_w_n[leg], &f);
                if contact_points[leg] == 0 {
                    t.foot_ground_w_m[leg] = [0.0; 3];
                }
                contact_points[leg] += 1;
                add_to(&mut t.foot_ground_w_m[leg], &c.pos_w_m);
            } else if other == ids.payload_geom {
                t.payload_on_floor = true;
            }
        }
        for (leg, n) in contact_points.into_iter().enumerate() {
            if n > 0 {
                t.foot_ground_w_m[leg] = t.foot_ground_w_m[leg].map(|x| x / n as f64);
                // A contact with no normal force (inside MuJoCo's margin) is no support.
                t.contact[leg] = t.grf_w_n[leg][2] > 1e-3;
            }
        }
        t
    }
}

/// The 3D view's description of a scene: every body but the world (its frame id = the body's
/// name), each sphere geom whose name ends in `foot` as a frame fixed to its body, every geom of
/// those bodies with its shape, local pose and colour (planes, height fields and meshes are not
/// drawn: the shipped scene has none on the robot), and the names of the given joints.
pub fn robot_model(m: &Model, leg_joints: &[JointId; 12], arm_joints: &[JointId; 3]) -> RobotModel {
    let name_of = |b: BodyId| {
        m.name(b)
            .map_or_else(|| format!("body{}", b.index()), str::to_owned)
    };
    // Body i of the model is entry i - 1 (the world is not listed).
    let bodies = (1..m.nbody())
        .filter_map(|i| m.id_from_index::<BodyId>(i))
        .map(|b| Body {
            name: name_of(b),
            parent: m.body_parent(b).index().checked_sub(1),
        })
        .collect();
    let mut parts = Vec::new();
    let mut fixed_frames = Vec::new();
    for g in (0..m.ngeom()).filter_map(|i| m.id_from_index::<GeomId>(i)) {
        let Some(body) = m.geom_body(g).index().checked_sub(1) else {
            continue;
        };
        let pose_b = BodyPose {
            pos_m: m.geom_pos_b_m(g),
            quat_wxyz: m.geom_quat_b(g),
        };
        let [a, b, c] = m.geom_size_m(g);
        let shape = match m.geom_type(g) {
            GeomType::Box => Shape::Box {
                half_sizes_m: [a, b, c],
            },
            GeomType::Sphere => Shape::Sphere { radius_m: a },
            GeomType::Ellipsoid => Shape::Ellipsoid {
                semi_axes_m: [a, b, c],
            },
            GeomType::Cylinder => Shape::Cylinder {
                radius_m: a,
                half_length_m: b,
            },
            GeomType::Capsule => Shape::Capsule {
                radius_m: a,
                half_length_m: b,
            },
            GeomType::Plane | GeomType::HeightField | GeomType::Mesh => continue,
        };
        if let (Shape::Sphere { .. }, Some(name)) = (shape, m.name(g)) {
            if name.ends_with("foot") {
                fixed_frames.push(FixedFrame {
                    name: name.to_owned(),
                    body,
                    pose_b,
                });
            }
        }
        parts.push(Part {
            body,
            pose_b,
            shape,
            rgba: m.geom_rgba(g).map(f64::from),
        });
    }
    let joint_name = |j: &JointId| m.name(*j).unwrap_or("joint").to_owned();
    RobotModel {
        bodies,
        fixed_frames,
        parts,
        leg_joint_names: std::array::from_fn(|k| joint_name(&leg_joints[k])),
        arm_joint_names: std::array::from_fn(|k| joint_name(&arm_joints[k])),
    }
}

fn add_to(acc: &mut [f64; 3], v: &[f64; 3]) {
    for (a, x) in acc.iter_mut().zip(v) {
        *a += x;
    }
}
