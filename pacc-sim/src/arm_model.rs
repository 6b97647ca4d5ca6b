//! The passive arm of a configured scene, linearised at its carrying equilibrium, and the design
//! of its springs and dampers for target frequencies.
//!
//! [`linearise_arm`] evaluates, on the MuJoCo model, the matrices of the linear model of
//! [`pacc_metrics::arm_response`] (read that module for the equations and their meaning):
//!
//! ```text
//! M x'' + D x' + K x = B_a a + B_t theta          y = C_xdd x'' + C_a a
//! ```
//!
//! [`impedance_for_settings`] turns per-joint targets (natural frequency and damping ratio of the
//! joint held alone) into springs and dampers for one scenario's payload.
//!
//! # The operating point
//! The trunk is in the keyframe `"stand"`: upright, yaw 0, at rest, the legs in the standing
//! posture. The arm is at its carrying equilibrium, the static pose in which the springs (spring
//! reference 0) hold the links and the payload against gravity, found by
//! [`Plant::settle_arm_statically`] (the same pose [`Plant::arm_equilibrium_rad`] reports). All
//! velocities are zero, so MuJoCo's `qfrc_bias` holds the gravity forces alone.
//!
//! # Frames and inputs
//! MuJoCo's free joint has the trunk origin's linear velocity in world axes and the trunk's
//! angular velocity in the trunk's own axes. At the standing pose (upright, yaw 0) the trunk's
//! axes are the world axes, so both blocks, and the model's input channels
//! ([`pacc_metrics::InputChannel`]), are in one frame:
//!
//! - channels 0-2, `a_lin` (m/s^2): the linear acceleration of the trunk's origin (the trunk body
//!   frame, not its centre of mass; gravity not included);
//! - channels 3-5, `alpha` (rad/s^2): the trunk's angular acceleration;
//! - channels 6-8, `theta` (rad): the trunk's small rotation from the standing attitude, about
//!   its x (roll), y (pitch) and z (yaw) axes.
//!
//! Gravity is invariant under yaw, so for a trunk at another heading the same model holds with
//! the inputs and outputs expressed in the heading-rotated frame.
//!
//! # The matrices
//! Rows and columns 1-3 are `arm_joint1` (yaw about z) and `arm_joint2`, `arm_joint3` (pitch about
//! y); `x` is the joint angles minus `equilibrium_rad`.
//!
//! - `M` (kg m^2): the arm block of the full joint-space mass matrix (`mj_fullM`), armature
//!   included.
//! - `D` (N m s/rad): the joints' dampers, diagonal.
//! - `K` (N m/rad): the joints' springs (diagonal) plus the gravity stiffness
//!   `d qfrc_bias_arm / d q_arm`, the full 3x3 by central differences with the trunk held.
//! - `B_a` (3x6; kg m, kg m^2): minus the arm-rows, free-joint-columns block of the mass matrix.
//!   Its sign: accelerating the trunk along +y with the arm pointing forward (+x) turns the yaw
//!   joint negative (the payload lags behind).
//! - `B_t` (3x3, N m/rad): minus `d qfrc_bias_arm / d theta`, by central differences of small
//!   rotations of the trunk's quaternion about its own x, y, z axes (`q <- q * exp(theta e_i / 2)`)
//!   with the arm's joint angles held, so the whole arm turns with the trunk. The z column is zero
//!   up to rounding (gravity is invariant under yaw).
//!
//! The finite differences use steps of [`FINITE_DIFFERENCE_STEP_RAD`]: their truncation error
//! (of order `h^2`) and rounding error (of order `1e-16 / h` of the torques) are both near
//! 1e-10 of the entries.
//!
//! # The outputs: the force of the payload on the robot at the hook
//! Three outputs, the x, y, z components (N, world axes) of the fluctuation of the force the
//! payload exerts on the robot at the hook: `F = -m_p (a_p - g)` with `m_p` the payload mass and
//! `a_p` its centre's acceleration (the quantity [`crate::step::StepRecord`] records from the hook
//! force sensor). The payload's centre is at the hook point, so its rotation does not enter.
//! Linearised about the equilibrium,
//!
//! ```text
//! delta F = -m_p (J_arm x'' + J_lin a_lin + J_rot alpha)
//! ```
//!
//! with `J` the Jacobian of the payload's centre (`mj_jacBodyCom`) with respect to the arm's
//! dofs and to the free joint's linear and angular dofs: `C_xdd = -m_p J_arm`,
//! `C_a = -m_p [J_lin | J_rot]`. `C_x = 0`: the force depends on the payload's acceleration, not
//! on where it is. `C_t = 0`: in world axes the weight `m_p g` does not turn with the trunk (in
//! the tilting trunk frame it would, by `m_p g x theta`, which these outputs do not include).
//! The velocity-product (centripetal and Coriolis) terms of `a_p` are quadratic in the
//! velocities and dropped, as they are in the joint equations.
//!
//! # Assumptions
//! Small motions about the equilibrium (the model is the first-order Taylor expansion there);
//! the legs do not move relative to the trunk (they carry no part of the arm and do not enter
//! the arm's equations at this order); no joint limit, contact or equality constraint acts on
//! the arm.
//!
//! # Example
//! ```no_run
//! use std::sync::Arc;
//! use pacc_sim::arm_model::linearise_arm;
//! use pacc_sim::episode::resolve_scene;
//! use pacc_sim::plant::configured_model;
//! use pacc_sim::scenario::Scenario;
//!
//! let scenario = Scenario::from_toml_str("gait = \"cdc\"\npayload_kg = 2.0\n", "inline")?;
//! let model = Arc::new(configured_model(&resolve_scene(&scenario.sim.scene), &scenario)?);
//! let arm = linearise_arm(&model)?;
//! println!("joint 2: {:.3} Hz, damping ratio {:.3}", arm.joint_frequency_hz[1],
//!          arm.joint_damping_ratio[1]);
//! println!("coupled modes: {:?} Hz", arm.model.natural_frequencies_hz()?);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::fmt;
use std::path::Path;
use std::sync::Arc;

use mujoco_sys::{Data, JointType, Model};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use pacc_metrics::{
    impedance_for_target, single_joint_frequency_hz, ArmLinearModel, ArmMatrices, ArmModelError,
    OutputMatrices,
};

use crate::plant::{apply_arm_impedance, configured_model, Plant, PlantError, ARM_JOINT_NAMES};
use crate::scenario::{ArmImpedance, ArmStart, NoiseSpec, Scenario};

/// Step of the central differences in joint angle and trunk rotation, rad.
pub const FINITE_DIFFERENCE_STEP_RAD: f64 = 1e-5;

/// Relative tolerance to which [`impedance_for_settings`] meets each target frequency and
/// damping ratio (absolute for a target damping ratio of 0).
pub const DESIGN_TOLERANCE: f64 = 1e-6;

/// Most linearisations [`impedance_for_settings`] makes before giving up.
pub const MAX_DESIGN_ITERATIONS: usize = 100;

/// Name of the trunk's free joint in the scene.
const ROOT_JOINT: &str = "root";
/// Name of the payload body in the scene.
const PAYLOAD_BODY: &str = "payload";

/// A total single-joint stiffness `|k + k_grav|` at most this times `|k| + |k_grav|` (plus
/// 1e-12 N m/rad) counts as zero: the joint is free (a yaw joint without a spring).
const ZERO_STIFFNESS_TOLERANCE: f64 = 1e-9;

/// The arm of one configured scene, linearised at its carrying equilibrium with the trunk in the
/// standing pose; see the [module documentation](self) for the frames and conventions.
///
/// Per-joint arrays are joints 1..3; the single-joint quantities describe one joint with the
/// other two held at the equilibrium.
#[derive(Debug, Clone)]
pub struct ArmLinearisation {
    /// The carrying equilibrium, rad.
    pub equilibrium_rad: [f64; 3],
    /// Diagonal of the arm block of the mass matrix (armature included), kg m^2.
    pub joint_inertia_kgm2: [f64; 3],
    /// `d qfrc_bias_i / d q_i` at the equilibrium, the other joints held, N m/rad: positive when
    /// gravity pulls the joint back (a hanging load), 0 for the yaw joint.
    pub joint_gravity_stiffness_nm_per_rad: [f64; 3],
    /// The joints' springs, N m/rad.
    pub joint_stiffness_nm_per_rad: [f64; 3],
    /// The joints' dampers, N m s/rad.
    pub joint_damping_nms_per_rad: [f64; 3],
    /// Undamped natural frequency of each joint held alone,
    /// `sqrt((k + k_grav) / I) / (2 pi)`, Hz; 0 for a joint without total stiffness.
    pub joint_frequency_hz: [f64; 3],
    /// Damping ratio of each joint held alone, `d / (2 sqrt((k + k_grav) I))`; infinite for a
    /// joint without total stiffness.
    pub joint_damping_ratio: [f64; 3],
    /// Mass of the payload body, kg.
    pub payload_mass_kg: f64,
    /// The coupled 3-DoF model with the hook-force outputs.
    pub model: ArmLinearModel,
}

/// Why the arm could not be linearised.
#[derive(Debug)]
pub enum ArmLinearisationError {
    /// The scene lacks an object the arm model needs, MuJoCo refused a call, or the carrying
    /// equilibrium was not found.
    Plant(PlantError),
    /// The linear model rejected the matrices (for example a mass matrix that is not positive
    /// definite).
    Model(ArmModelError),
    /// A joint held alone is statically unstable at the equilibrium: gravity pushes it away
    /// harder than its spring pulls it back.
    UnstableJoint {
        /// Joint number, 1..3.
        joint: usize,
        /// The joint's inertia, kg m^2.
        inertia_kgm2: f64,
        /// Its spring, N m/rad.
        stiffness_nm_per_rad: f64,
        /// Its gravity stiffness, N m/rad (negative).
        gravity_stiffness_nm_per_rad: f64,
    },
}

impl fmt::Display for ArmLinearisationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Plant(e) => write!(f, "cannot linearise the arm: {e}"),
            Self::Model(e) => write!(f, "the arm's linear model is invalid: {e}"),
            Self::UnstableJoint {
                joint,
                inertia_kgm2,
                stiffness_nm_per_rad,
                gravity_stiffness_nm_per_rad,
            } => write!(
                f,
                "arm joint {joint} is statically unstable at its carrying equilibrium: spring \
                 {stiffness_nm_per_rad} N m/rad plus gravity stiffness \
                 {gravity_stiffness_nm_per_rad} N m/rad is negative (inertia {inertia_kgm2} kg \
                 m^2; expected a total stiffness >= 0)"
            ),
        }
    }
}

impl std::error::Error for ArmLinearisationError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Plant(e) => Some(e),
            Self::Model(e) => Some(e),
            Self::UnstableJoint { .. } => None,
        }
    }
}

impl From<PlantError> for ArmLinearisationError {
    fn from(e: PlantError) -> Self {
        Self::Plant(e)
    }
}

impl From<mujoco_sys::Error> for ArmLinearisationError {
    fn from(e: mujoco_sys::Error) -> Self {
        Self::Plant(PlantError::Mujoco(e))
    }
}

/// Where the arm's and the trunk's coordinates are in `qpos` and `qvel`.
struct Layout {
    root_qpos: usize,
    root_dof: usize,
    arm_qpos: [usize; 3],
    arm_dof: [usize; 3],
}

impl Layout {
    fn of(model: &Model) -> Result<Layout, mujoco_sys::Error> {
        let root = model.joint(ROOT_JOINT)?;
        if model.joint_type(root) != JointType::Free {
            return Err(mujoco_sys::Error::Unsupported {
                object: format!("joint {ROOT_JOINT:?}"),
                requirement: "must be the trunk's free joint",
            });
        }
        let mut arm_qpos = [0; 3];
        let mut arm_dof = [0; 3];
        for (k, name) in ARM_JOINT_NAMES.iter().enumerate() {
            let j = model.joint(name)?;
            arm_qpos[k] = model.joint_qpos_adr(j);
            arm_dof[k] = model.joint_dof_adr(j);
        }
        Ok(Layout {
            root_qpos: model.joint_qpos_adr(root),
            root_dof: model.joint_dof_adr(root),
            arm_qpos,
            arm_dof,
        })
    }

    fn arm_bias(&self, data: &Data) -> [f64; 3] {
        let bias = data.qfrc_bias();
        self.arm_dof.map(|v| bias[v])
    }

    fn trunk_quaternion(&self, data: &Data) -> UnitQuaternion<f64> {
        let q = &data.qpos()[self.root_qpos + 3..self.root_qpos + 7];
        UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
    }

    fn set_trunk_quaternion(&self, data: &mut Data, quat: &UnitQuaternion<f64>) {
        let q = &mut data.qpos_mut()[self.root_qpos + 3..self.root_qpos + 7];
        q.copy_from_slice(&[quat.w, quat.i, quat.j, quat.k]);
    }
}

/// Central difference of the arm's bias forces along one coordinate: `apply(data, s)` moves
/// the state by `s` (and back with `-s`); the state is restored with `apply(data, 0)`.
fn arm_bias_derivative(
    data: &mut Data,
    layout: &Layout,
    mut apply: impl FnMut(&mut Data, f64),
) -> [f64; 3] {
    let h = FINITE_DIFFERENCE_STEP_RAD;
    apply(data, h);
    data.forward();
    let plus = layout.arm_bias(data);
    apply(data, -h);
    data.forward();
    let minus = layout.arm_bias(data);
    apply(data, 0.0);
    data.forward();
    std::array::from_fn(|r| (plus[r] - minus[r]) / (2.0 * h))
}

/// Linearises the arm of a configured model (payload and impedance already applied, for example
/// by [`configured_model`]) at its carrying equilibrium with the trunk in the standing pose.
///
/// # Errors
/// - [`ArmLinearisationError::Plant`] if the scene lacks the trunk's free joint `root`, an arm
///   joint or the `payload` body, or the carrying equilibrium is not found;
/// - [`ArmLinearisationError::UnstableJoint`] if a joint held alone is statically unstable;
/// - [`ArmLinearisationError::Model`] if the linear model rejects the matrices.
pub fn linearise_arm(model: &Arc<Model>) -> Result<ArmLinearisation, ArmLinearisationError> {
    let layout = Layout::of(model)?;
    let payload = model.body(PAYLOAD_BODY)?;
    // The plant puts the scene in the standing keyframe and the arm at its equilibrium; without
    // noise there is no initial perturbation.
    let plant = Plant::new(
        Arc::clone(model),
        &NoiseSpec::none(),
        0,
        ArmStart::Equilibrium,
    )?;
    let equilibrium_rad = plant.arm_equilibrium_rad();
    let mut data = plant.data().try_clone()?;
    drop(plant);
    for (a, q) in layout.arm_qpos.iter().zip(equilibrium_rad) {
        data.qpos_mut()[*a] = q;
    }
    data.qvel_mut().fill(0.0);
    data.forward();

    let nv = model.nv();
    let mut mass = vec![0.0; nv * nv];
    data.mass_matrix(&mut mass)?;
    let mut jacp = vec![0.0; 3 * nv];
    let mut jacr = vec![0.0; 3 * nv];
    data.jac_body_com(payload, &mut jacp, &mut jacr)?;

    // Gravity stiffness: columns d(bias_arm)/dq_c.
    let gravity_columns: [[f64; 3]; 3] = std::array::from_fn(|c| {
        let (adr, q0) = (layout.arm_qpos[c], equilibrium_rad[c]);
        arm_bias_derivative(&mut data, &layout, |d, s| d.qpos_mut()[adr] = q0 + s)
    });
    let gravity_stiffness: [[f64; 3]; 3] =
        std::array::from_fn(|r| std::array::from_fn(|c| gravity_columns[c][r]));
    // Trunk rotation: columns -d(bias_arm)/d(theta_i), rotations about the trunk's own axes.
    let quat0 = layout.trunk_quaternion(&data);
    let rotation_columns: [[f64; 3]; 3] = std::array::from_fn(|i| {
        let axis = Vector3::ith_axis(i);
        arm_bias_derivative(&mut data, &layout, |d, s| {
            let q = quat0 * UnitQuaternion::from_axis_angle(&axis, s);
            layout.set_trunk_quaternion(d, &q);
        })
    });
    let rot_gain: [[f64; 3]; 3] =
        std::array::from_fn(|r| std::array::from_fn(|i| -rotation_columns[i][r]));

    let mut stiffness = [0.0; 3];
    let mut damping = [0.0; 3];
    for (k, name) in ARM_JOINT_NAMES.iter().enumerate() {
        let j = model.joint(name)?;
        stiffness[k] = model.joint_stiffness(j);
        damping[k] = model.joint_damping(j);
    }
    let m_at = |r: usize, c: usize| mass[r * nv + c];
    let mass_kgm2: [[f64; 3]; 3] = std::array::from_fn(|r| {
        std::array::from_fn(|c| m_at(layout.arm_dof[r], layout.arm_dof[c]))
    });
    let stiffness_nm_per_rad: [[f64; 3]; 3] = std::array::from_fn(|r| {
        std::array::from_fn(|c| gravity_stiffness[r][c] + if r == c { stiffness[r] } else { 0.0 })
    });
    let damping_nms_per_rad: [[f64; 3]; 3] =
        std::array::from_fn(|r| std::array::from_fn(|c| if r == c { damping[r] } else { 0.0 }));
    let base_acc_gain: [[f64; 6]; 3] = std::array::from_fn(|r| {
        std::array::from_fn(|c| -m_at(layout.arm_dof[r], layout.root_dof + c))
    });
    let arm = ArmMatrices {
        mass_kgm2,
        stiffness_nm_per_rad,
        damping_nms_per_rad,
        base_acc_gain,
        base_rot_gain_nm_per_rad: rot_gain,
    };

    let payload_mass_kg = model.body_mass_kg(payload);
    let mut outputs = OutputMatrices::zeros(3);
    for r in 0..3 {
        let row = &jacp[r * nv..(r + 1) * nv];
        for c in 0..3 {
            outputs.c_xdd[r][c] = -payload_mass_kg * row[layout.arm_dof[c]];
        }
        for c in 0..6 {
            outputs.c_a[r][c] = -payload_mass_kg * row[layout.root_dof + c];
        }
    }

    let mut joint_frequency_hz = [0.0; 3];
    let mut joint_damping_ratio = [f64::INFINITY; 3];
    let joint_inertia_kgm2: [f64; 3] = std::array::from_fn(|k| mass_kgm2[k][k]);
    let joint_gravity_stiffness_nm_per_rad: [f64; 3] =
        std::array::from_fn(|k| gravity_stiffness[k][k]);
    for k in 0..3 {
        let (inertia, k_grav) = (joint_inertia_kgm2[k], joint_gravity_stiffness_nm_per_rad[k]);
        let total = stiffness[k] + k_grav;
        let zero = ZERO_STIFFNESS_TOLERANCE * (stiffness[k].abs() + k_grav.abs()) + 1e-12;
        if total < -zero {
            return Err(ArmLinearisationError::UnstableJoint {
                joint: k + 1,
                inertia_kgm2: inertia,
                stiffness_nm_per_rad: stiffness[k],
                gravity_stiffness_nm_per_rad: k_grav,
            });
        }
        if total > zero {
            joint_frequency_hz[k] =
                single_joint_frequency_hz(inertia, total).map_err(ArmLinearisationError::Model)?;
            joint_damping_ratio[k] = damping[k] / (2.0 * (total * inertia).sqrt());
        }
    }

    let model = ArmLinearModel::new(arm, outputs).map_err(ArmLinearisationError::Model)?;
    Ok(ArmLinearisation {
        equilibrium_rad,
        joint_inertia_kgm2,
        joint_gravity_stiffness_nm_per_rad,
        joint_stiffness_nm_per_rad: stiffness,
        joint_damping_nms_per_rad: damping,
        joint_frequency_hz,
        joint_damping_ratio,
        payload_mass_kg,
        model,
    })
}

impl ArmLinearisation {
    /// The arm model of the arm-aware MPC ([`pacc_mpc::mpc::ArmPrediction`]): the linear model
    /// with its hook-force outputs, the equilibrium and the payload mass.
    pub fn prediction(&self) -> pacc_mpc::mpc::ArmPrediction {
        pacc_mpc::mpc::ArmPrediction {
            model: self.model.clone(),
            equilibrium_rad: self.equilibrium_rad,
            payload_mass_kg: self.payload_mass_kg,
        }
    }
}

/// The arm-aware MPC's arm model for `scenario` in `scene`: the arm linearised with the payload
/// the controller believes it carries, the scenario's `payload_kg` plus `payload_offset_kg`
/// (the controller mismatch setting; at least 0), with the scenario's arm impedance.
///
/// # Errors
/// As [`configured_model`] and [`linearise_arm`].
pub fn arm_prediction_for(
    scene: &Path,
    scenario: &Scenario,
    payload_offset_kg: f64,
) -> Result<pacc_mpc::mpc::ArmPrediction, ArmLinearisationError> {
    let mut believed = scenario.clone();
    believed.payload_kg = (scenario.payload_kg + payload_offset_kg).max(0.0);
    let model = configured_model(scene, &believed)?;
    Ok(linearise_arm(&Arc::new(model))?.prediction())
}

/// How one arm joint's spring and damper are chosen by [`impedance_for_settings`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointSetting {
    /// This spring and damper, as given.
    Explicit {
        /// Spring, N m/rad (finite, >= 0).
        k_nm_per_rad: f64,
        /// Damper, N m s/rad (finite, >= 0).
        d_nms_per_rad: f64,
    },
    /// The spring and damper that give the joint, held alone at the carrying equilibrium, this
    /// undamped natural frequency and damping ratio.
    Target {
        /// Natural frequency, Hz (finite, > 0).
        frequency_hz: f64,
        /// Damping ratio (finite, >= 0).
        damping_ratio: f64,
    },
}

/// Why [`impedance_for_settings`] found no impedance.
#[derive(Debug)]
pub enum ImpedanceDesignError {
    /// The scene could not be loaded or configured for the scenario.
    Scene(PlantError),
    /// A setting is out of range.
    InvalidSetting {
        /// Joint number, 1..3.
        joint: usize,
        /// The setting's field.
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// The allowed range.
        expected: &'static str,
    },
    /// The arm could not be linearised with the impedance of some iteration.
    Linearisation {
        /// The scenario's payload, kg.
        payload_kg: f64,
        /// The iteration, from 1.
        iteration: usize,
        /// The impedance that was being linearised.
        impedance: ArmImpedance,
        /// Why.
        source: Box<ArmLinearisationError>,
    },
    /// A target frequency is below what gravity alone gives the joint: it would need a negative
    /// spring.
    NegativeSpring {
        /// Joint number, 1..3.
        joint: usize,
        /// The target frequency, Hz.
        frequency_hz: f64,
        /// The target damping ratio.
        damping_ratio: f64,
        /// The scenario's payload, kg.
        payload_kg: f64,
        /// The lowest frequency a spring >= 0 can give, Hz: `sqrt(k_grav / I) / (2 pi)`.
        min_frequency_hz: f64,
        /// The spring the target would need, N m/rad (negative).
        stiffness_nm_per_rad: f64,
        /// The joint's inertia at the carrying equilibrium, kg m^2.
        inertia_kgm2: f64,
        /// The joint's gravity stiffness there, N m/rad.
        gravity_stiffness_nm_per_rad: f64,
        /// The design function's error.
        source: ArmModelError,
    },
    /// The design function rejected a joint's inertia or gravity stiffness at an iterate.
    Design {
        /// Joint number, 1..3.
        joint: usize,
        /// The scenario's payload, kg.
        payload_kg: f64,
        /// The design function's error.
        source: ArmModelError,
    },
    /// The fixed-point iteration did not meet every target to [`DESIGN_TOLERANCE`] within
    /// [`MAX_DESIGN_ITERATIONS`] linearisations.
    NotConverged {
        /// The scenario's payload, kg.
        payload_kg: f64,
        /// Linearisations made.
        iterations: usize,
        /// The joint furthest from its target, 1..3.
        joint: usize,
        /// Its relative error (frequency or damping ratio, whichever is larger).
        relative_error: f64,
    },
}

impl fmt::Display for ImpedanceDesignError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Scene(e) => write!(f, "cannot configure the scene for the arm design: {e}"),
            Self::InvalidSetting {
                joint,
                field,
                value,
                expected,
            } => write!(
                f,
                "arm joint {joint}: {field} = {value} is out of range (expected: {expected})"
            ),
            Self::Linearisation {
                payload_kg,
                iteration,
                impedance,
                source,
            } => write!(
                f,
                "payload {payload_kg} kg, design iteration {iteration} (k = {:?} N m/rad, d = \
                 {:?} N m s/rad): {source}",
                impedance.k_nm_per_rad, impedance.d_nms_per_rad
            ),
            Self::NegativeSpring {
                joint,
                frequency_hz,
                damping_ratio,
                payload_kg,
                min_frequency_hz,
                stiffness_nm_per_rad,
                inertia_kgm2,
                gravity_stiffness_nm_per_rad,
                ..
            } => write!(
                f,
                "arm joint {joint}: target {frequency_hz} Hz (damping ratio {damping_ratio}) \
                 with payload {payload_kg} kg needs a negative spring ({stiffness_nm_per_rad} \
                 N m/rad): gravity alone gives the joint {min_frequency_hz} Hz at the carrying \
                 equilibrium (inertia {inertia_kgm2} kg m^2, gravity stiffness \
                 {gravity_stiffness_nm_per_rad} N m/rad); expected a target >= \
                 {min_frequency_hz} Hz"
            ),
            Self::Design {
                joint,
                payload_kg,
                source,
            } => write!(
                f,
                "arm joint {joint}, payload {payload_kg} kg: no spring and damper for the \
                 target: {source}"
            ),
            Self::NotConverged {
                payload_kg,
                iterations,
                joint,
                relative_error,
            } => write!(
                f,
                "payload {payload_kg} kg: the arm design did not converge in {iterations} \
                 linearisations (joint {joint} is off its target by a relative {relative_error:e}, \
                 expected <= {DESIGN_TOLERANCE:e})"
            ),
        }
    }
}

impl std::error::Error for ImpedanceDesignError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Scene(e) => Some(e),
            Self::Linearisation { source, .. } => Some(source.as_ref()),
            Self::NegativeSpring { source, .. } | Self::Design { source, .. } => Some(source),
            Self::InvalidSetting { .. } | Self::NotConverged { .. } => None,
        }
    }
}

fn check_setting(joint: usize, setting: &JointSetting) -> Result<(), ImpedanceDesignError> {
    let invalid = |field, value, expected| ImpedanceDesignError::InvalidSetting {
        joint,
        field,
        value,
        expected,
    };
    let (a, b) = match *setting {
        JointSetting::Explicit {
            k_nm_per_rad,
            d_nms_per_rad,
        } => (
            (
                "k_nm_per_rad",
                k_nm_per_rad,
                k_nm_per_rad >= 0.0,
                "finite and >= 0",
            ),
            (
                "d_nms_per_rad",
                d_nms_per_rad,
                d_nms_per_rad >= 0.0,
                "finite and >= 0",
            ),
        ),
        JointSetting::Target {
            frequency_hz,
            damping_ratio,
        } => (
            (
                "frequency_hz",
                frequency_hz,
                frequency_hz > 0.0,
                "finite and > 0",
            ),
            (
                "damping_ratio",
                damping_ratio,
                damping_ratio >= 0.0,
                "finite and >= 0",
            ),
        ),
    };
    for (field, value, ok, expected) in [a, b] {
        if !(value.is_finite() && ok) {
            return Err(invalid(field, value, expected));
        }
    }
    Ok(())
}

/// Relative distance of a linearised joint from its target, the larger of frequency and damping
/// ratio (absolute for a target damping ratio of 0).
fn target_error(
    lin: &ArmLinearisation,
    joint: usize,
    frequency_hz: f64,
    damping_ratio: f64,
) -> f64 {
    let zeta = lin.joint_damping_ratio[joint];
    if !zeta.is_finite() {
        return f64::INFINITY;
    }
    let f_err = (lin.joint_frequency_hz[joint] - frequency_hz).abs() / frequency_hz;
    let zeta_scale = if damping_ratio > 0.0 {
        damping_ratio
    } else {
        1.0
    };
    f_err.max((zeta - damping_ratio).abs() / zeta_scale)
}

/// The arm impedance that realises `settings` (joints 1..3) for `scenario`'s payload in the scene
/// `scene`.
///
/// Explicit settings pass through unchanged. A target is converted with
/// [`pacc_metrics::impedance_for_target`], using the joint's inertia and gravity stiffness at the
/// carrying equilibrium ([`linearise_arm`]). That equilibrium depends on the springs, so the
/// conversion is iterated to its fixed point: configure the scenario's model with the current
/// springs and dampers (starting from the scenario's own impedance for the targeted joints),
/// linearise, convert every target again, until every targeted joint's frequency and damping
/// ratio in the linearisation of the returned impedance are within [`DESIGN_TOLERANCE`] of the
/// target (relative).
///
/// # Errors
/// - [`ImpedanceDesignError::InvalidSetting`] for a non-finite or out-of-range setting;
/// - [`ImpedanceDesignError::Scene`] if the scene cannot be loaded or configured;
/// - [`ImpedanceDesignError::NegativeSpring`] if a target is below the frequency gravity alone
///   gives the joint (naming the joint, the target, the payload and the lowest reachable
///   frequency);
/// - [`ImpedanceDesignError::Linearisation`] if an iterate cannot be linearised;
/// - [`ImpedanceDesignError::NotConverged`] after [`MAX_DESIGN_ITERATIONS`] linearisations.
pub fn impedance_for_settings(
    scene: &Path,
    scenario: &Scenario,
    settings: [JointSetting; 3],
) -> Result<ArmImpedance, ImpedanceDesignError> {
    for (k, s) in settings.iter().enumerate() {
        check_setting(k + 1, s)?;
    }
    let payload_kg = scenario.payload_kg;
    let base = configured_model(scene, scenario).map_err(ImpedanceDesignError::Scene)?;
    let mut impedance = scenario.arm_impedance();
    for (k, s) in settings.iter().enumerate() {
        if let JointSetting::Explicit {
            k_nm_per_rad,
            d_nms_per_rad,
        } = *s
        {
            impedance.k_nm_per_rad[k] = k_nm_per_rad;
            impedance.d_nms_per_rad[k] = d_nms_per_rad;
        }
    }
    let mut worst = (1, f64::INFINITY);
    for iteration in 1..=MAX_DESIGN_ITERATIONS {
        let mut model = base
            .try_clone()
            .map_err(|e| ImpedanceDesignError::Scene(e.into()))?;
        apply_arm_impedance(&mut model, &impedance).map_err(ImpedanceDesignError::Scene)?;
        let lin = linearise_arm(&Arc::new(model)).map_err(|source| {
            ImpedanceDesignError::Linearisation {
                payload_kg,
                iteration,
                impedance,
                source: Box::new(source),
            }
        })?;
        worst = (1, 0.0);
        for (k, s) in settings.iter().enumerate() {
            if let JointSetting::Target {
                frequency_hz,
                damping_ratio,
            } = *s
            {
                let e = target_error(&lin, k, frequency_hz, damping_ratio);
                if e > worst.1 || e.is_nan() {
                    worst = (k + 1, e);
                }
            }
        }
        if worst.1 <= DESIGN_TOLERANCE {
            return Ok(impedance);
        }
        for (k, s) in settings.iter().enumerate() {
            let JointSetting::Target {
                frequency_hz,
                damping_ratio,
            } = *s
            else {
                continue;
            };
            let inertia = lin.joint_inertia_kgm2[k];
            let k_grav = lin.joint_gravity_stiffness_nm_per_rad[k];
            match impedance_for_target(frequency_hz, damping_ratio, inertia, k_grav) {
                Ok((k_new, d_new)) => {
                    impedance.k_nm_per_rad[k] = k_new;
                    impedance.d_nms_per_rad[k] = d_new;
                }
                Err(
                    source @ ArmModelError::TargetNeedsNegativeStiffness {
                        stiffness_nm_per_rad,
                        ..
                    },
                ) => {
                    return Err(ImpedanceDesignError::NegativeSpring {
                        joint: k + 1,
                        frequency_hz,
                        damping_ratio,
                        payload_kg,
                        min_frequency_hz: (k_grav.max(0.0) / inertia).sqrt()
                            / (2.0 * std::f64::consts::PI),
                        stiffness_nm_per_rad,
                        inertia_kgm2: inertia,
                        gravity_stiffness_nm_per_rad: k_grav,
                        source,
                    });
                }
                Err(source) => {
                    return Err(ImpedanceDesignError::Design {
                        joint: k + 1,
                        payload_kg,
                        source,
                    });
                }
            }
        }
    }
    Err(ImpedanceDesignError::NotConverged {
        payload_kg,
        iterations: MAX_DESIGN_ITERATIONS,
        joint: worst.0,
        relative_error: worst.1,
    })
}
