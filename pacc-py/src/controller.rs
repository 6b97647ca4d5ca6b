//! `pacc.Controller`: the embeddable locomotion controller alone, for a user's own simulator
//! (the `pacc-mpc` API that `pacc-mpc/examples/other_robot.rs` uses): state in, 12 joint
//! torques out.

use crate::convert::{bool_array, f64_array};
use crate::errors::raise;
use pacc_gait::GaitParams;
use pacc_mpc::leg::LegParams;
use pacc_mpc::mpc::ArmPrediction;
use pacc_mpc::nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector2, Vector3};
use pacc_mpc::{
    Command, Controller as MpcController, ControllerConfig, ControllerProfile, RobotParams,
    RobotState,
};
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The keys of a robot dict (every one required).
const ROBOT_KEYS: [&str; 11] = [
    "mass_kg",
    "inertia_b_kgm2",
    "com_offset_b_m",
    "hip_pos_b_m",
    "thigh_offset_m",
    "thigh_length_m",
    "calf_length_m",
    "foot_radius_m",
    "torque_limit_nm",
    "thigh_calf_mass_kg",
    "nominal_trunk_height_m",
];

/// The keys of a state dict (`time_s`, `arm_q_rad` and `arm_dq_radps` optional).
const STATE_KEYS: [&str; 9] = [
    "time_s",
    "base_pos_w_m",
    "base_quat_wxyz",
    "base_linvel_w_mps",
    "base_angvel_b_radps",
    "joint_q_rad",
    "joint_dq_radps",
    "arm_q_rad",
    "arm_dq_radps",
];

/// `N` floats from a sequence or a NumPy array of that length; the error names `key`.
fn floats<const N: usize>(value: &Bound<'_, PyAny>, key: &str) -> PyResult<[f64; N]> {
    let list = if value.hasattr("tolist")? {
        value.call_method0("tolist")?
    } else {
        value.clone()
    };
    let v: Vec<f64> = list
        .extract()
        .map_err(|_| PyValueError::new_err(format!("`{key}`: expected {N} numbers")))?;
    <[f64; N]>::try_from(v.as_slice()).map_err(|_| {
        PyValueError::new_err(format!("`{key}`: expected {N} numbers, got {}", v.len()))
    })
}

/// `R` rows of `C` floats (a nested sequence or a 2-D NumPy array).
fn rows<const R: usize, const C: usize>(
    value: &Bound<'_, PyAny>,
    key: &str,
) -> PyResult<[[f64; C]; R]> {
    let list = if value.hasattr("tolist")? {
        value.call_method0("tolist")?
    } else {
        value.clone()
    };
    let v: Vec<Vec<f64>> = list
        .extract()
        .map_err(|_| PyValueError::new_err(format!("`{key}`: expected {R} x {C} numbers")))?;
    if v.len() != R || v.iter().any(|r| r.len() != C) {
        return Err(PyValueError::new_err(format!(
            "`{key}`: expected {R} x {C} numbers"
        )));
    }
    Ok(std::array::from_fn(|i| std::array::from_fn(|j| v[i][j])))
}

/// Refuses keys of `d` that are not in `allowed`, naming the key and the allowed ones.
fn check_keys(d: &Bound<'_, PyDict>, allowed: &[&str], what: &str) -> PyResult<()> {
    for k in d.keys() {
        let k: String = k.extract()?;
        if !allowed.contains(&k.as_str()) {
            return Err(PyKeyError::new_err(format!(
                "unknown {what} key `{k}`, expected one of {}",
                allowed.join(", ")
            )));
        }
    }
    Ok(())
}

fn required<'py>(d: &Bound<'py, PyDict>, key: &str, what: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?
        .ok_or_else(|| PyKeyError::new_err(format!("the {what} lacks `{key}`")))
}

/// A robot described by a dict with [`ROBOT_KEYS`] (no arm).
fn robot_from_dict(d: &Bound<'_, PyDict>) -> PyResult<RobotParams> {
    check_keys(d, &ROBOT_KEYS, "robot")?;
    let f = |k: &str| -> PyResult<f64> { required(d, k, "robot")?.extract() };
    let v3 = |k: &str| -> PyResult<Vector3<f64>> {
        Ok(Vector3::from(floats::<3>(&required(d, k, "robot")?, k)?))
    };
    let inertia = rows::<3, 3>(&required(d, "inertia_b_kgm2", "robot")?, "inertia_b_kgm2")?;
    let hips = rows::<4, 3>(&required(d, "hip_pos_b_m", "robot")?, "hip_pos_b_m")?;
    Ok(RobotParams {
        mass_kg: f("mass_kg")?,
        inertia_b_kgm2: Matrix3::from_fn(|i, j| inertia[i][j]),
        com_offset_b_m: v3("com_offset_b_m")?,
        legs: LegParams {
            hip_pos_b_m: hips.map(Vector3::from),
            thigh_offset_m: f("thigh_offset_m")?,
            thigh_length_m: f("thigh_length_m")?,
            calf_length_m: f("calf_length_m")?,
            foot_radius_m: f("foot_radius_m")?,
            torque_limit_nm: floats::<3>(
                &required(d, "torque_limit_nm", "robot")?,
                "torque_limit_nm",
            )?,
            thigh_calf_mass_kg: floats::<2>(
                &required(d, "thigh_calf_mass_kg", "robot")?,
                "thigh_calf_mass_kg",
            )?,
        },
        arm: None,
        nominal_trunk_height_m: f("nominal_trunk_height_m")?,
    })
}

/// A state dict with [`STATE_KEYS`].
fn state_from_dict(d: &Bound<'_, PyDict>) -> PyResult<RobotState> {
    check_keys(d, &STATE_KEYS, "state")?;
    let v3 = |k: &str| -> PyResult<Vector3<f64>> {
        Ok(Vector3::from(floats::<3>(&required(d, k, "state")?, k)?))
    };
    let optional3 = |k: &str| -> PyResult<[f64; 3]> {
        match d.get_item(k)? {
            Some(v) => floats::<3>(&v, k),
            None => Ok([0.0; 3]),
        }
    };
    let q = floats::<4>(&required(d, "base_quat_wxyz", "state")?, "base_quat_wxyz")?;
    let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !(norm > 1e-9 && norm.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "`base_quat_wxyz`: {q:?} is not a rotation (its norm is {norm})"
        )));
    }
    Ok(RobotState {
        time_s: match d.get_item("time_s")? {
            Some(t) => t.extract()?,
            None => 0.0,
        },
        base_pos_w_m: v3("base_pos_w_m")?,
        base_quat_w: UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3])),
        base_linvel_w_mps: v3("base_linvel_w_mps")?,
        base_angvel_b_radps: v3("base_angvel_b_radps")?,
        joint_q_rad: floats::<12>(&required(d, "joint_q_rad", "state")?, "joint_q_rad")?,
        joint_dq_radps: floats::<12>(&required(d, "joint_dq_radps", "state")?, "joint_dq_radps")?,
        arm_q_rad: optional3("arm_q_rad")?,
        arm_dq_radps: optional3("arm_dq_radps")?,
    })
}

/// The embeddable locomotion controller (SRBD convex MPC, gait scheduler, footholds, swing
/// and stance control) without MuJoCo: give it the robot's state every control tick and
/// apply the 12 joint torques it returns in your own simulator or robot.
///
/// `Controller(robot=None, *, profile="pacc", gait="trot")`: `robot` is `None` for the
/// Unitree Aliengo with the passive arm (pacc's own parameters), or a dict describing
/// another quadruped without an arm: `mass_kg`, `inertia_b_kgm2` (3 x 3, trunk frame, about
/// the CoM), `com_offset_b_m` (3), `hip_pos_b_m` (4 x 3, FL, FR, RL, RR), `thigh_offset_m`,
/// `thigh_length_m`, `calf_length_m`, `foot_radius_m`, `torque_limit_nm` (hip, thigh, calf),
/// `thigh_calf_mass_kg` (2), `nominal_trunk_height_m`. Every robot-dependent setting
/// (normal-force cap, foothold offset, swing feed-forward) is derived from these
/// (`ControllerConfig::for_robot`). `profile`: `pacc`, `pacc_upstream` or `robust`;
/// `gait`: `bdc`, `cdc`, `cc`, `trot`, `bdc_lab`, `cdc_lab`, `cc_lab`. Bad parameters raise
/// `pacc.ControllerError` (a `ValueError`) naming the field; unknown or missing keys a
/// `KeyError`.
#[pyclass(module = "pacc")]
pub struct Controller {
    inner: MpcController,
}

#[pymethods]
impl Controller {
    #[new]
    #[pyo3(signature = (robot=None, *, profile="pacc", gait="trot", payload_kg=None))]
    fn new(
        py: Python<'_>,
        robot: Option<&Bound<'_, PyDict>>,
        profile: &str,
        gait: &str,
        payload_kg: Option<f64>,
    ) -> PyResult<Self> {
        let robot = match robot {
            Some(d) => robot_from_dict(d)?,
            None => RobotParams::aliengo_with_arm(),
        };
        let profile_value = ControllerProfile::from_name(profile).ok_or_else(|| {
            let names: Vec<&str> = ControllerProfile::ALL.iter().map(|p| p.name()).collect();
            raise(
                py,
                "ControllerError",
                &format!(
                    "unknown profile {profile:?}, expected one of {}",
                    names.join(", ")
                ),
                &[],
            )
        })?;
        let mut config = ControllerConfig::for_robot(&robot, profile_value);
        if profile_value.needs_arm_prediction() {
            // The arm model from the robot's arm description, every link a point mass.
            let error = |message: &str| raise(py, "ControllerError", message, &[]);
            let payload_kg = payload_kg.ok_or_else(|| {
                error(&format!(
                    "profile {profile:?} needs payload_kg, the payload the arm carries (kg): its \
                     arm model is made from the robot's arm and that payload"
                ))
            })?;
            let arm = robot
                .arm
                .as_ref()
                .ok_or_else(|| error(&format!("profile {profile:?} needs a robot with an arm")))?;
            let prediction = ArmPrediction::of_point_masses(arm, payload_kg)
                .map_err(|e| error(&format!("arm model: {e}")))?;
            config.mpc.arm_prediction = Some(prediction);
        }
        let named = GaitParams::from_name(gait)
            .map_err(|e| raise(py, "ControllerError", &format!("gait: {e}"), &[]))?;
        config.gait = profile_value.gait(named);
        let inner = MpcController::new(robot, config)
            .map_err(|e| raise(py, "ControllerError", &format!("controller: {e}"), &[]))?;
        Ok(Controller { inner })
    }

    /// A standing state at rest for this robot (trunk level at its nominal height, feet on
    /// flat ground at z = 0 under the thighs, arm at 0), as a dict of NumPy arrays with the
    /// keys `tick` takes.
    fn standing_state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = RobotState::standing(self.inner.robot_params()).ok_or_else(|| {
            PyValueError::new_err("the legs cannot reach the ground at the nominal trunk height")
        })?;
        let d = PyDict::new(py);
        let q = s.base_quat_w;
        d.set_item("time_s", s.time_s)?;
        d.set_item("base_pos_w_m", f64_array(py, s.base_pos_w_m.as_slice())?)?;
        d.set_item("base_quat_wxyz", f64_array(py, &[q.w, q.i, q.j, q.k])?)?;
        d.set_item(
            "base_linvel_w_mps",
            f64_array(py, s.base_linvel_w_mps.as_slice())?,
        )?;
        d.set_item(
            "base_angvel_b_radps",
            f64_array(py, s.base_angvel_b_radps.as_slice())?,
        )?;
        d.set_item("joint_q_rad", f64_array(py, &s.joint_q_rad)?)?;
        d.set_item("joint_dq_radps", f64_array(py, &s.joint_dq_radps)?)?;
        d.set_item("arm_q_rad", f64_array(py, &s.arm_q_rad)?)?;
        d.set_item("arm_dq_radps", f64_array(py, &s.arm_dq_radps)?)?;
        Ok(d)
    }

    /// One control tick of `dt_s` seconds: `state` is a dict with `base_pos_w_m` (3, world,
    /// m), `base_quat_wxyz` (4, trunk to world), `base_linvel_w_mps` (3, world, m/s),
    /// `base_angvel_b_radps` (3, trunk frame, rad/s), `joint_q_rad` (12), `joint_dq_radps`
    /// (12), and optionally `time_s`, `arm_q_rad` (3), `arm_dq_radps` (3). The command:
    /// `forward_mps`, `lateral_mps` (heading frame), `yaw_rate_radps`, `walk` (False: stand
    /// with all feet down). Returns the 12 joint torques, N m (FL, FR, RL, RR x hip, thigh,
    /// calf), clamped to the torque limits. The GIL is released while it computes. A
    /// non-finite state or command raises `pacc.ControllerError` naming the field.
    #[pyo3(signature = (dt_s, state, *, forward_mps=0.0, lateral_mps=0.0, yaw_rate_radps=0.0, walk=true))]
    fn tick<'py>(
        &mut self,
        py: Python<'py>,
        dt_s: f64,
        state: &Bound<'py, PyDict>,
        forward_mps: f64,
        lateral_mps: f64,
        yaw_rate_radps: f64,
        walk: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let state = state_from_dict(state)?;
        let command = Command {
            vel_b_mps: Vector2::new(forward_mps, lateral_mps),
            yaw_rate_radps,
            walk,
        };
        let inner = &mut self.inner;
        let torques = py
            .allow_threads(move || inner.tick(dt_s, &state, &command))
            .map_err(|e| raise(py, "ControllerError", &format!("controller: {e}"), &[]))?;
        f64_array(py, &torques)
    }

    /// Scheduled contact per leg after the last tick (FL, FR, RL, RR; True = stance).
    #[getter]
    fn contact<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        bool_array(py, &self.inner.telemetry().contact)
    }

    /// Whether the last tick solved the MPC.
    #[getter]
    fn mpc_solved(&self) -> bool {
        self.inner.telemetry().mpc_solved
    }

    /// MPC solves so far.
    #[getter]
    fn mpc_solves(&self) -> u64 {
        self.inner.mpc_stats().solves
    }

    /// MPC solves that failed so far (the previous plan was kept).
    #[getter]
    fn mpc_failures(&self) -> u64 {
        self.inner.mpc_stats().failures
    }

    /// Wall time of the last MPC solve, s.
    #[getter]
    fn mpc_solve_time_s(&self) -> f64 {
        self.inner.mpc_stats().last_solve_time_s
    }

    /// Robot mass without the payload, kg.
    #[getter]
    fn mass_kg(&self) -> f64 {
        self.inner.robot_params().mass_kg
    }
}
