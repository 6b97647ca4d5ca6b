//! The arm's linearisation at its carrying equilibrium and the impedance design, on the shipped
//! scene.

use std::f64::consts::PI;
use std::path::PathBuf;
use std::sync::Arc;

use mujoco_sys::{Data, WeldTarget};
use nalgebra::{Complex, Quaternion, UnitQuaternion, Vector3};
use pacc_gait::Leg;
use pacc_metrics::{
    ArmLinearModel, ArmMatrices, InputChannel, OutputMatrices, INPUT_CHANNEL_COUNT,
};
use pacc_sim::arm_model::{
    impedance_for_settings, linearise_arm, ArmLinearisation, ImpedanceDesignError, JointSetting,
};
use pacc_sim::episode::resolve_scene;
use pacc_sim::plant::{apply_arm_impedance, configured_model, ARM_JOINT_NAMES};
use pacc_sim::scenario::{ArmImpedance, Scenario};

/// Payload masses of the study, kg.
const PAYLOADS_KG: [f64; 4] = [0.0, 1.0, 2.0, 5.0];

fn scenario(preset: &str, payload_kg: f64) -> Scenario {
    let text = format!("gait = \"cdc\"\npayload_kg = {payload_kg}\n[arm]\npreset = \"{preset}\"\n");
    Scenario::from_toml_str(&text, "test").unwrap()
}

fn scene(s: &Scenario) -> PathBuf {
    resolve_scene(&s.sim.scene)
}

fn linearised(s: &Scenario, impedance: Option<&ArmImpedance>) -> ArmLinearisation {
    let mut model = configured_model(&scene(s), s).unwrap();
    if let Some(imp) = impedance {
        apply_arm_impedance(&mut model, imp).unwrap();
    }
    linearise_arm(&Arc::new(model)).unwrap()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

/// The arm configurations the single-joint check covers: both presets of the study, and the
/// damped preset's springs with the underdamped preset's dampers.
fn configurations(payload_kg: f64) -> Vec<(&'static str, Scenario, Option<ArmImpedance>)> {
    let damped = scenario("damped", payload_kg);
    let soft_dampers = ArmImpedance {
        k_nm_per_rad: damped.arm_impedance().k_nm_per_rad,
        d_nms_per_rad: [0.05, 1.5, 0.05],
    };
    vec![
        ("D", damped.clone(), None),
        ("UD", scenario("underdamped", payload_kg), None),
        ("D springs, UD dampers", damped, Some(soft_dampers)),
    ]
}

#[test]
fn single_joint_frequencies_are_those_of_the_held_joint_model() {
    for payload_kg in PAYLOADS_KG {
        for (label, s, imp) in configurations(payload_kg) {
            let lin = linearised(&s, imp.as_ref());
            let expected = imp.unwrap_or_else(|| s.arm_impedance());
            assert_eq!(lin.joint_stiffness_nm_per_rad, expected.k_nm_per_rad);
            assert_eq!(lin.joint_damping_nms_per_rad, expected.d_nms_per_rad);
            assert_eq!(lin.payload_mass_kg, payload_kg);
            let arm = lin.model.arm();
            for j in 0..3 {
                let (m, k, d) = (
                    arm.mass_kgm2[j][j],
                    arm.stiffness_nm_per_rad[j][j],
                    arm.damping_nms_per_rad[j][j],
                );
                assert_eq!(m, lin.joint_inertia_kgm2[j]);
                assert!(close(
                    k,
                    lin.joint_stiffness_nm_per_rad[j] + lin.joint_gravity_stiffness_nm_per_rad[j],
                    1e-12
                ));
                let f = (k / m).sqrt() / (2.0 * PI);
                assert!(close(lin.joint_frequency_hz[j], f, 1e-12), "{label} {j}");
                let zeta = d / (2.0 * (k * m).sqrt());
                assert!(
                    close(lin.joint_damping_ratio[j], zeta, 1e-12),
                    "{label} {j}"
                );
            }
            // The other joints held = the diagonal of the coupled model.
            let held = ArmLinearModel::new(
                ArmMatrices::decoupled(
                    lin.joint_inertia_kgm2,
                    std::array::from_fn(|j| arm.stiffness_nm_per_rad[j][j]),
                    lin.joint_damping_nms_per_rad,
                ),
                OutputMatrices::none(),
            )
            .unwrap();
            let mut modal = held.natural_frequencies_hz().unwrap();
            let mut single = lin.joint_frequency_hz;
            modal.sort_by(f64::total_cmp);
            single.sort_by(f64::total_cmp);
            for (a, b) in modal.iter().zip(&single) {
                assert!(close(*a, *b, 1e-9), "{label}: {modal:?} vs {single:?}");
            }
            let coupled = lin.model.natural_frequencies_hz().unwrap();
            println!(
                "{label}, {payload_kg} kg: q_eq = {:.4?} rad, I = {:.5?} kg m^2, k_grav = {:.4?} \
                 N m/rad, single-joint f = {:.4?} Hz, zeta = {:.4?}, coupled modes {:.4?} Hz",
                lin.equilibrium_rad,
                lin.joint_inertia_kgm2,
                lin.joint_gravity_stiffness_nm_per_rad,
                lin.joint_frequency_hz,
                lin.joint_damping_ratio,
                coupled
            );
        }
    }
}

/// The carrying equilibria documented with the scene's physics checks (damped preset): payload
/// kg, joint angles rad, hook in the trunk frame m.
const DOCUMENTED_EQUILIBRIA_D: [(f64, [f64; 3], [f64; 3]); 4] = [
    (0.0, [0.0, 0.2196, -0.0027], [0.5378, 0.0, 0.0539]),
    (1.0, [0.0, 0.5729, -0.0924], [0.5090, 0.0, -0.0142]),
    (2.0, [0.0, 0.4867, -0.1146], [0.5292, 0.0, -0.0007]),
    (5.0, [0.0, 0.4480, -0.1626], [0.5475, 0.0, 0.0048]),
];

#[test]
fn matrices_follow_the_documented_conventions() {
    for (payload_kg, q_doc, hook_b) in DOCUMENTED_EQUILIBRIA_D {
        let s = scenario("damped", payload_kg);
        let lin = linearised(&s, None);
        for j in 0..3 {
            assert!(
                (lin.equilibrium_rad[j] - q_doc[j]).abs() < 1e-3,
                "{payload_kg} kg: {:?} vs {q_doc:?}",
                lin.equilibrium_rad
            );
        }
        let arm = lin.model.arm();
        // Gravity stiffness is the Hessian of a potential: symmetric.
        let scale = arm.stiffness_nm_per_rad[2][2].abs();
        for r in 0..3 {
            for c in 0..3 {
                let (a, b) = (
                    arm.stiffness_nm_per_rad[r][c],
                    arm.stiffness_nm_per_rad[c][r],
                );
                assert!((a - b).abs() < 1e-7 * scale, "K[{r}][{c}] {a} vs {b}");
            }
        }
        // In the sagittal plane the yaw joint decouples from the pitch joints.
        // (Link 3's principal axes are not the link's axes: a tiny inertia product remains.)
        for p in 1..3 {
            assert!(arm.mass_kgm2[0][p].abs() < 1e-3 * arm.mass_kgm2[0][0]);
            assert!(arm.stiffness_nm_per_rad[0][p].abs() < 1e-7 * scale);
            assert!(arm.stiffness_nm_per_rad[p][0].abs() < 1e-7 * scale);
        }
        let lat = InputChannel::AccLinY.index();
        let vert = InputChannel::AccLinZ.index();
        // +y trunk acceleration, arm pointing forward: the yaw joint lags (negative); vertical
        // acceleration does not turn it, but loads the pitch joints.
        assert!(
            arm.base_acc_gain[0][lat] < 0.0,
            "{:?}",
            arm.base_acc_gain[0]
        );
        assert!(arm.base_acc_gain[0][vert].abs() < 1e-12);
        assert!(arm.base_acc_gain[1][vert].abs() > 1e-3);
        assert!(arm.base_acc_gain[1][lat].abs() < 1e-12);
        // Yaw does not change the gravity torques.
        for row in &arm.base_rot_gain_nm_per_rad {
            assert!(row[2].abs() < 1e-7, "{row:?}");
        }
        // Pitching the trunk by theta turns the arm like turning joint 2 by theta: gravity
        // torques on joints 2 and 3 change as for a joint-2 rotation.
        let pitch = InputChannel::RotY.index() - 6;
        for r in 1..3 {
            let k_grav_2 = arm.stiffness_nm_per_rad[r][1]
                - if r == 1 {
                    lin.joint_stiffness_nm_per_rad[1]
                } else {
                    0.0
                };
            assert!(
                close(-arm.base_rot_gain_nm_per_rad[r][pitch], k_grav_2, 1e-6),
                "row {r}: {} vs {k_grav_2}",
                -arm.base_rot_gain_nm_per_rad[r][pitch]
            );
        }
        // Hook force: a rigid trunk translation moves the payload by the same acceleration, a
        // rotation by alpha x r (r from the trunk origin to the payload).
        let out = lin.model.outputs();
        let m = payload_kg;
        for r in 0..3 {
            for c in 0..3 {
                let expected = if r == c { -m } else { 0.0 };
                assert!((out.c_a[r][c] - expected).abs() < 1e-12, "C_a[{r}][{c}]");
            }
            assert_eq!(out.c_x[r], [0.0; 3]);
            assert_eq!(out.c_t[r], [0.0; 3]);
        }
        // Rotation: a_p = alpha x r = -[r]x alpha, so the alpha columns are m [r]x.
        let [rx, ry, rz] = hook_b;
        let skew = [[0.0, -rz, ry], [rz, 0.0, -rx], [-ry, rx, 0.0]];
        for (r, (skew_row, c_a_row)) in skew.iter().zip(&out.c_a).enumerate() {
            for (c, (s, value)) in skew_row.iter().zip(&c_a_row[3..]).enumerate() {
                let expected = m * s;
                assert!(
                    (value - expected).abs() < 1e-3 * m + 1e-12,
                    "{payload_kg} kg: C_a[{r}][{}] = {value} vs {expected}",
                    3 + c
                );
            }
        }
    }
}

fn design_scenario(payload_kg: f64) -> Scenario {
    scenario("damped", payload_kg)
}

#[test]
fn designed_impedance_meets_the_targets() {
    let targets = [
        JointSetting::Target {
            frequency_hz: 1.0,
            damping_ratio: 0.1,
        },
        JointSetting::Target {
            frequency_hz: 1.8,
            damping_ratio: 0.3,
        },
        JointSetting::Target {
            frequency_hz: 2.5,
            damping_ratio: 0.05,
        },
    ];
    for payload_kg in [1.0, 2.0, 5.0] {
        let s = design_scenario(payload_kg);
        let start = std::time::Instant::now();
        let imp = impedance_for_settings(&scene(&s), &s, targets).unwrap();
        let lin = linearised(&s, Some(&imp));
        println!(
            "{payload_kg} kg: k = {:.4?} N m/rad, d = {:.4?} N m s/rad, f = {:.7?} Hz, zeta = {:.7?} ({:?})",
            imp.k_nm_per_rad,
            imp.d_nms_per_rad,
            lin.joint_frequency_hz,
            lin.joint_damping_ratio,
            start.elapsed()
        );
        for (j, t) in targets.iter().enumerate() {
            let JointSetting::Target {
                frequency_hz,
                damping_ratio,
            } = *t
            else {
                unreachable!()
            };
            assert!(
                close(lin.joint_frequency_hz[j], frequency_hz, 1e-6),
                "{payload_kg} kg joint {}",
                j + 1
            );
            assert!(
                close(lin.joint_damping_ratio[j], damping_ratio, 1e-6),
                "{payload_kg} kg joint {}",
                j + 1
            );
        }
    }
}

#[test]
fn explicit_settings_pass_through_unchanged() {
    let s = design_scenario(2.0);
    let explicit = [(7.0, 0.3), (13.0, 1.1), (12.0, 0.4)].map(|(k, d)| JointSetting::Explicit {
        k_nm_per_rad: k,
        d_nms_per_rad: d,
    });
    let imp = impedance_for_settings(&scene(&s), &s, explicit).unwrap();
    assert_eq!(imp.k_nm_per_rad, [7.0, 13.0, 12.0]);
    assert_eq!(imp.d_nms_per_rad, [0.3, 1.1, 0.4]);

    let mixed = [
        explicit[0],
        JointSetting::Target {
            frequency_hz: 1.6,
            damping_ratio: 0.2,
        },
        explicit[2],
    ];
    let imp = impedance_for_settings(&scene(&s), &s, mixed).unwrap();
    assert_eq!((imp.k_nm_per_rad[0], imp.d_nms_per_rad[0]), (7.0, 0.3));
    assert_eq!((imp.k_nm_per_rad[2], imp.d_nms_per_rad[2]), (12.0, 0.4));
    let lin = linearised(&s, Some(&imp));
    assert!(close(lin.joint_frequency_hz[1], 1.6, 1e-6));
    assert!(close(lin.joint_damping_ratio[1], 0.2, 1e-6));
}

#[test]
fn unreachable_or_invalid_targets_are_errors_that_name_the_joint() {
    let s = design_scenario(2.0);
    let lin = linearised(&s, None);
    let gravity_only_hz =
        (lin.joint_gravity_stiffness_nm_per_rad[2] / lin.joint_inertia_kgm2[2]).sqrt() / (2.0 * PI);
    assert!(gravity_only_hz > 0.8, "{gravity_only_hz}");
    let too_low = [
        JointSetting::Explicit {
            k_nm_per_rad: 10.0,
            d_nms_per_rad: 1.0,
        },
        JointSetting::Explicit {
            k_nm_per_rad: 10.0,
            d_nms_per_rad: 1.5,
        },
        JointSetting::Target {
            frequency_hz: 0.5,
            damping_ratio: 0.1,
        },
    ];
    let err = impedance_for_settings(&scene(&s), &s, too_low).unwrap_err();
    let message = err.to_string();
    println!("{message}");
    match &err {
        ImpedanceDesignError::NegativeSpring {
            joint,
            frequency_hz,
            payload_kg,
            min_frequency_hz,
            stiffness_nm_per_rad,
            ..
        } => {
            assert_eq!((*joint, *frequency_hz, *payload_kg), (3, 0.5, 2.0));
            assert!(close(*min_frequency_hz, gravity_only_hz, 1e-9));
            assert!(*stiffness_nm_per_rad < 0.0);
        }
        other => panic!("{other}"),
    }
    for part in [
        "arm joint 3",
        "target 0.5 Hz",
        "payload 2 kg",
        "negative spring",
    ] {
        assert!(message.contains(part), "{part:?} in {message}");
    }
    assert!(std::error::Error::source(&err).is_some());

    let mut invalid = too_low;
    invalid[0] = JointSetting::Target {
        frequency_hz: f64::NAN,
        damping_ratio: 0.1,
    };
    let err = impedance_for_settings(&scene(&s), &s, invalid).unwrap_err();
    assert!(
        matches!(
            err,
            ImpedanceDesignError::InvalidSetting {
                joint: 1,
                field: "frequency_hz",
                ..
            }
        ),
        "{err}"
    );
    assert_eq!(
        err.to_string(),
        "arm joint 1: frequency_hz = NaN is out of range (expected: finite and > 0)"
    );
}

// ----- the linear model against MuJoCo: the trunk shaken on its weld -----

/// How far the weld lifts the trunk above the standing pose, m: the feet hang clear of the floor.
const LIFT_M: f64 = 0.10;
/// Leg PD gains that hold the hanging legs in the standing posture.
const LEG_KP: f64 = 300.0;
const LEG_KD: f64 = 4.0;
const STAND_LEG_Q_RAD: [f64; 3] = [0.0, 0.9, -1.8];
/// Discarded before measuring: this many seconds plus [`WARM_UP_DECAY_TIMES`] decay times
/// `1 / (zeta w)` of the slowest-decaying mode. The arm starts at the linear steady state of the
/// commanded motion, so the start-up transient is only the small mismatch between that and the
/// simulation, but the underdamped preset's modes keep it for tens of seconds.
const WARM_UP_S: f64 = 2.0;
const WARM_UP_DECAY_TIMES: f64 = 4.0;
/// Shortest record, s; the record is a whole number of excitation periods (at least 2).
const MIN_RECORD_S: f64 = 8.0;

/// A sinusoidal motion of the weld's target: `amplitude * sin(2 pi f t)` along or about a world
/// axis (0 x, 1 y, 2 z).
#[derive(Debug, Clone, Copy)]
enum Shake {
    Translate { axis: usize, amplitude_m: f64 },
    Rotate { axis: usize, amplitude_rad: f64 },
}

impl Shake {
    fn label(self) -> String {
        let axis = |a: usize| ["x", "y", "z"][a];
        match self {
            Shake::Translate {
                axis: a,
                amplitude_m,
            } => {
                format!("{} mm along {}", 1000.0 * amplitude_m, axis(a))
            }
            Shake::Rotate {
                axis: a,
                amplitude_rad,
            } => format!("{amplitude_rad} rad about {}", axis(a)),
        }
    }

    /// Complex amplitudes of the 9 input channels for the commanded motion (`sin = Re(-i e^iwt)`).
    fn input_amplitudes(self, omega: f64) -> [Complex<f64>; INPUT_CHANNEL_COUNT] {
        let mut u = [Complex::new(0.0, 0.0); INPUT_CHANNEL_COUNT];
        match self {
            Shake::Translate { axis, amplitude_m } => {
                u[axis] = Complex::new(0.0, amplitude_m * omega * omega);
            }
            Shake::Rotate {
                axis,
                amplitude_rad,
            } => {
                u[3 + axis] = Complex::new(0.0, amplitude_rad * omega * omega);
                u[6 + axis] = Complex::new(0.0, -amplitude_rad);
            }
        }
        u
    }
}

fn rms_about_mean(values: impl Iterator<Item = f64> + Clone) -> f64 {
    let n = values.clone().count() as f64;
    let mean = values.clone().sum::<f64>() / n;
    (values.map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt()
}

struct ShakeOutcome {
    frequency_hz: f64,
    /// Complex amplitude of the trunk's measured motion at the excitation frequency over the
    /// commanded one (the weld is soft).
    trunk_tracking: Complex<f64>,
    rms_x_mujoco_rad: [f64; 3],
    rms_x_model_rad: [f64; 3],
    rms_force_mujoco_n: [f64; 3],
    rms_force_model_n: [f64; 3],
    sim_s: f64,
}

/// Shakes the trunk of the scenario's scene on its weld at `frequency_hz` (rounded to a whole
/// number of steps per period) with the arm free, and compares the steady-state arm and
/// hook-force oscillation with the linear model fed with the trunk's measured motion.
fn shake_on_weld(s: &Scenario, shake: Shake, frequency_hz: f64) -> ShakeOutcome {
    let mut model = configured_model(&scene(s), s).unwrap();
    let lin = linearise_arm(&Arc::new(model.try_clone().unwrap())).unwrap();
    let hold = model.equality("trunk_hold").unwrap();
    model.set_equality_active(hold, true);
    // The compiled weld holds the trunk point that sits on the world origin at qpos0; hold the
    // trunk's origin instead (the trunk is level at qpos0, so its frame has the world's axes),
    // lifted, so that the rotations turn the trunk about its origin.
    let compiled = model.weld_target(hold).unwrap();
    let origin_w: [f64; 3] =
        std::array::from_fn(|k| compiled.anchor_body2_m[k] - compiled.anchor_body1_m[k]);
    let rest = WeldTarget {
        anchor_body2_m: [origin_w[0], origin_w[1], origin_w[2] + LIFT_M],
        anchor_body1_m: [0.0; 3],
        ..compiled
    };
    let root = model.joint("root").unwrap();
    let (root_q, root_v) = (model.joint_qpos_adr(root), model.joint_dof_adr(root));
    let arm: [(usize, usize); 3] = ARM_JOINT_NAMES.map(|n| {
        let j = model.joint(n).unwrap();
        (model.joint_qpos_adr(j), model.joint_dof_adr(j))
    });
    // (qpos address, dof address, motor, standing angle) of the 12 leg joints.
    let legs: Vec<(usize, usize, usize, f64)> = (0..12)
        .map(|i| {
            let name = format!("{}_{}", Leg::ALL[i / 3].name(), Leg::JOINTS[i % 3]);
            let j = model.joint(&format!("{name}_joint")).unwrap();
            let motor = model.actuator(&format!("{name}_motor")).unwrap();
            let qa = model.joint_qpos_adr(j);
            (
                qa,
                model.joint_dof_adr(j),
                motor.index(),
                STAND_LEG_Q_RAD[i % 3],
            )
        })
        .collect();
    let hook_force = model.sensor("hook_force").unwrap();
    let hook_site = model.site("hook_site").unwrap();
    let dt = model.timestep_s();
    let period_steps = (1.0 / (frequency_hz * dt)).round() as usize;
    let frequency_hz = 1.0 / (period_steps as f64 * dt);
    let omega = 2.0 * PI * frequency_hz;
    let periods = ((MIN_RECORD_S * frequency_hz).ceil() as usize).max(2);
    let record_steps = periods * period_steps;
    // What is left of the start-up transient decays with the slowest mode.
    let decay_s = lin
        .model
        .natural_frequencies_hz()
        .unwrap()
        .iter()
        .zip(lin.model.modal_damping_ratios().unwrap())
        .map(|(f, zeta)| 1.0 / (2.0 * PI * f * zeta.unwrap()))
        .fold(0.0_f64, f64::max);
    let warm_steps = ((WARM_UP_S + WARM_UP_DECAY_TIMES * decay_s) / dt).round() as usize;

    // Start at the linear model's steady state for the commanded motion.
    let u0 = shake.input_amplitudes(omega);
    let h = lin.model.frequency_response(frequency_hz).unwrap();
    let x0: [Complex<f64>; 3] =
        std::array::from_fn(|j| (0..INPUT_CHANNEL_COUNT).map(|c| h[(j, c)] * u0[c]).sum());
    let mut data = Data::new(Arc::new(model)).unwrap();
    data.reset_to_keyframe_named("stand").unwrap();
    data.qpos_mut()[root_q + 2] += LIFT_M;
    for (k, (qa, va)) in arm.iter().enumerate() {
        data.qpos_mut()[*qa] = lin.equilibrium_rad[k] + x0[k].re;
        data.qvel_mut()[*va] = -omega * x0[k].im;
    }
    match shake {
        Shake::Translate { axis, amplitude_m } => {
            data.qvel_mut()[root_v + axis] = amplitude_m * omega;
        }
        Shake::Rotate {
            axis,
            amplitude_rad,
        } => data.qvel_mut()[root_v + 3 + axis] = amplitude_rad * omega,
    }
    data.forward();

    // The trunk's measured motion at the excitation frequency, relative to the command.
    let channel = match shake {
        Shake::Translate { axis, .. } => axis,
        Shake::Rotate { axis, .. } => 6 + axis,
    };
    let mut lock_in = Complex::new(0.0, 0.0);
    let mut inputs = Vec::with_capacity(record_steps);
    let mut joints = Vec::with_capacity(record_steps);
    let mut forces = Vec::with_capacity(record_steps);
    for step in 0..warm_steps + record_steps {
        let t = data.time_s();
        let phase = (omega * t).sin();
        let mut target = rest;
        match shake {
            Shake::Translate { axis, amplitude_m } => {
                target.anchor_body2_m[axis] += amplitude_m * phase;
            }
            Shake::Rotate {
                axis,
                amplitude_rad,
            } => {
                let q = UnitQuaternion::from_axis_angle(
                    &Vector3::ith_axis(axis),
                    amplitude_rad * phase,
                );
                let rel = UnitQuaternion::from_quaternion(Quaternion::new(
                    rest.relquat[0],
                    rest.relquat[1],
                    rest.relquat[2],
                    rest.relquat[3],
                )) * q.inverse();
                target.relquat = [rel.w, rel.i, rel.j, rel.k];
            }
        }
        data.model_mut()
            .expect("the shaker's data is the model's only owner")
            .set_weld_target(hold, &target)
            .unwrap();
        for &(qa, va, motor, q_stand) in &legs {
            let tau = LEG_KP * (q_stand - data.qpos()[qa]) - LEG_KD * data.qvel()[va];
            data.ctrl_mut()[motor] = tau;
        }
        let q = data.qpos();
        let quat = UnitQuaternion::from_quaternion(Quaternion::new(
            q[root_q + 3],
            q[root_q + 4],
            q[root_q + 5],
            q[root_q + 6],
        ));
        let theta = quat.scaled_axis();
        let x: [f64; 3] = std::array::from_fn(|k| q[arm[k].0] - lin.equilibrium_rad[k]);
        let v_before: [f64; 6] = std::array::from_fn(|c| data.qvel()[root_v + c]);
        data.step();
        data.check_divergence().unwrap();
        assert_eq!(
            data.contact_count(),
            0,
            "the robot touched the floor at t = {t} s"
        );
        if step < warm_steps {
            continue;
        }
        // The acceleration the integrator applied over this step (MuJoCo's Euler integrates
        // the dampers implicitly, so it differs slightly from qacc).
        let mut u = [0.0; INPUT_CHANNEL_COUNT];
        for c in 0..6 {
            u[c] = (data.qvel()[root_v + c] - v_before[c]) / dt;
        }
        for c in 0..3 {
            u[6 + c] = theta[c];
        }
        lock_in += u[channel] * Complex::from_polar(2.0 / record_steps as f64, -omega * t);
        inputs.push(u);
        joints.push(x);
        // Sensors describe the state the step started from: the force of the arm on the
        // payload in the site frame; the payload pushes on the robot with the opposite force.
        let f_s = data.sensor(hook_force);
        let r = data.site_xmat_w(hook_site);
        forces.push(std::array::from_fn::<f64, 3, _>(|i| {
            -(r[3 * i] * f_s[0] + r[3 * i + 1] * f_s[1] + r[3 * i + 2] * f_s[2])
        }));
    }
    let prediction = lin.model.predict(&inputs, dt).unwrap();
    let rms_y = prediction.rms_y();
    ShakeOutcome {
        frequency_hz,
        trunk_tracking: lock_in / u0[channel],
        rms_x_mujoco_rad: std::array::from_fn(|j| rms_about_mean(joints.iter().map(|x| x[j]))),
        rms_x_model_rad: prediction.rms_x(),
        rms_force_mujoco_n: std::array::from_fn(|i| rms_about_mean(forces.iter().map(|f| f[i]))),
        rms_force_model_n: [rms_y[0], rms_y[1], rms_y[2]],
        sim_s: (warm_steps + record_steps) as f64 * dt,
    }
}

/// Relative agreement required between MuJoCo's steady-state RMS and the model's prediction.
const PREDICTION_TOLERANCE: f64 = 0.03;
/// A joint or force component the model predicts below this fraction of the group's largest
/// (joints in rad, forces in N) is not driven at first order (by symmetry, for example joint 1
/// under a vertical shake): what MuJoCo shows there is second order and not compared.
const DRIVEN_FRACTION: f64 = 0.01;
/// An undriven joint must stay below this fraction of the largest joint RMS in MuJoCo.
const UNDRIVEN_JOINT_FRACTION: f64 = 0.05;

/// One group of RMS values to compare: the 3 joints or the 3 force components.
struct RmsGroup<'a> {
    what: &'a str,
    names: [&'a str; 3],
    unit: &'a str,
    mujoco: [f64; 3],
    model: [f64; 3],
    /// If given, undriven components must stay below this fraction of the largest in MuJoCo.
    undriven_limit: Option<f64>,
}

/// Prints a group and appends its failures: driven components within
/// [`PREDICTION_TOLERANCE`], undriven ones under the group's `undriven_limit`.
fn compare_rms(group: &RmsGroup, case: &str, failures: &mut Vec<String>) {
    let RmsGroup {
        what,
        names,
        unit,
        mujoco,
        model,
        undriven_limit,
    } = *group;
    let largest = |v: [f64; 3]| v.iter().fold(0.0_f64, |m, x| m.max(*x));
    let (largest_model, largest_mujoco) = (largest(model), largest(mujoco));
    for k in 0..3 {
        let ratio = model[k] / mujoco[k];
        let driven = model[k] >= DRIVEN_FRACTION * largest_model;
        println!(
            "  {what} {}: RMS MuJoCo {:.5e} {unit}, model {:.5e} {unit}, model / MuJoCo {ratio:.4}{}",
            names[k],
            mujoco[k],
            model[k],
            if driven { "" } else { " (not driven at first order)" }
        );
        if driven {
            if (ratio - 1.0).abs() > PREDICTION_TOLERANCE {
                failures.push(format!(
                    "{case}: {what} {} RMS model / MuJoCo = {ratio:.4} ({:.5e} / {:.5e} {unit}), \
                     expected within {PREDICTION_TOLERANCE} of 1",
                    names[k], model[k], mujoco[k]
                ));
            }
        } else if let Some(limit) = undriven_limit {
            if mujoco[k] > limit * largest_mujoco {
                failures.push(format!(
                    "{case}: {what} {} is not driven at first order but moves: RMS {:.3e} {unit}, \
                     more than {limit} of the largest ({largest_mujoco:.3e} {unit})",
                    names[k], mujoco[k]
                ));
            }
        }
    }
}

/// Candidate excitation frequencies, as multiples of the lowest single-joint frequency of the
/// driven joints, below and above the resonances; the first one away from them is used.
const BELOW_RESONANCE: [f64; 3] = [0.5, 0.4, 0.3];
const ABOVE_RESONANCE: [f64; 3] = [2.5, 3.0, 2.0];
/// Least relative distance of the excitation (and, where it matters, of its second harmonic)
/// from every mode of the coupled arm.
const RESONANCE_MARGIN: f64 = 0.2;

/// The first candidate `multiple * lowest_hz` whose frequency (and, with `second_harmonic`,
/// twice it) is at least [`RESONANCE_MARGIN`] away from every mode: a lightly damped mode near
/// the second harmonic amplifies the quadratic terms the linear model leaves out.
fn excitation_frequency(
    candidates: &[f64],
    lowest_hz: f64,
    modes_hz: &[f64; 3],
    second_harmonic: bool,
) -> Option<(f64, f64)> {
    let clear = |f: f64| {
        modes_hz
            .iter()
            .all(|m| (f / m - 1.0).abs() > RESONANCE_MARGIN)
    };
    candidates
        .iter()
        .map(|m| (*m, m * lowest_hz))
        .find(|&(_, f)| clear(f) && (!second_harmonic || clear(2.0 * f)))
}

/// The trunk is shaken on its weld, sinusoidally, away from the arm's resonances (below and
/// above the lowest single-joint frequency of the joints the shake drives, see
/// [`excitation_frequency`]); the arm's joints and the hook force oscillate in MuJoCo as the
/// linear model predicts from the trunk's measured motion (2 kg payload, both presets; lateral,
/// vertical and pitching shakes).
#[test]
fn linear_model_predicts_the_arm_shaken_in_mujoco() {
    let start = std::time::Instant::now();
    // (shake, joints it drives at first order, whether its second harmonic reaches them).
    // The lateral shake is antisymmetric about the arm's vertical plane: its even harmonics
    // (quadratic terms) only reach the pitch joints, which it does not drive. The vertical and
    // pitching shakes are symmetric: their second harmonic drives the same joints.
    let shakes = [
        (
            Shake::Translate {
                axis: 1,
                amplitude_m: 0.005,
            },
            &[0usize][..],
            false,
        ),
        (
            Shake::Translate {
                axis: 2,
                amplitude_m: 0.005,
            },
            &[1, 2][..],
            true,
        ),
        (
            Shake::Rotate {
                axis: 1,
                amplitude_rad: 0.01,
            },
            &[1, 2][..],
            true,
        ),
    ];
    let mut failures = Vec::new();
    for preset in ["damped", "underdamped"] {
        let s = scenario(preset, 2.0);
        let lin = linearised(&s, None);
        let modes = lin.model.natural_frequencies_hz().unwrap();
        for (shake, driven, second_harmonic) in shakes {
            let lowest = driven
                .iter()
                .map(|&j| lin.joint_frequency_hz[j])
                .fold(f64::INFINITY, f64::min);
            for candidates in [&BELOW_RESONANCE[..], &ABOVE_RESONANCE[..]] {
                let (multiple, f_hz) =
                    excitation_frequency(candidates, lowest, &modes, second_harmonic)
                        .unwrap_or_else(|| {
                            panic!("no excitation frequency away from the modes {modes:?} Hz")
                        });
                let run = std::time::Instant::now();
                let o = shake_on_weld(&s, shake, f_hz);
                let case = format!("{preset}, {}, {:.3} Hz", shake.label(), o.frequency_hz);
                println!(
                    "{case} ({multiple} x {lowest:.3} Hz; modes {modes:.3?} Hz; trunk motion / \
                     command {:.4} at {:+.4} rad; {:.0} s simulated in {:.2?}):",
                    o.trunk_tracking.norm(),
                    o.trunk_tracking.arg(),
                    o.sim_s,
                    run.elapsed()
                );
                // The weld moves the trunk as commanded; it is soft (a 4 ms time constant), so the
                // trunk lags by up to 0.17 rad at 3.3 Hz.
                if (o.trunk_tracking.norm() - 1.0).abs() > 0.05
                    || o.trunk_tracking.arg().abs() > 0.3
                {
                    failures.push(format!(
                        "{case}: trunk motion / command = {:.4} at {:+.4} rad",
                        o.trunk_tracking.norm(),
                        o.trunk_tracking.arg()
                    ));
                }
                let joints = RmsGroup {
                    what: "joint",
                    names: ["1", "2", "3"],
                    unit: "rad",
                    mujoco: o.rms_x_mujoco_rad,
                    model: o.rms_x_model_rad,
                    undriven_limit: Some(UNDRIVEN_JOINT_FRACTION),
                };
                // Quadratic terms give the undriven force components a visible share (the
                // lateral swing lifts the payload at twice the frequency): not limited.
                let forces = RmsGroup {
                    what: "hook force",
                    names: ["x", "y", "z"],
                    unit: "N",
                    mujoco: o.rms_force_mujoco_n,
                    model: o.rms_force_model_n,
                    undriven_limit: None,
                };
                compare_rms(&joints, &case, &mut failures);
                compare_rms(&forces, &case, &mut failures);
            }
        }
    }
    println!("total {:.2?}", start.elapsed());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The arm model a robot without a physics engine makes from the estimator's description
/// (`ArmPrediction::of_point_masses`, every link a point mass) beside the scene's linearisation:
/// the same carrying equilibrium (the same springs and masses), and coupled modes within the
/// links' rotational inertia and the joints' armature, which the point masses leave out
/// (measured: 2.5-6.9 % higher, the point masses being lighter in rotation).
#[test]
fn point_mass_arm_model_is_near_the_scenes_linearisation() {
    let mut worst_mode: f64 = 0.0;
    for preset in ["damped", "underdamped"] {
        for payload_kg in [2.0, 5.0] {
            let s = scenario(preset, payload_kg);
            let lin = linearised(&s, None);
            let model = Arc::new(configured_model(&scene(&s), &s).unwrap());
            let robot = pacc_sim::robot::robot_params(&model, 0.35).unwrap();
            let arm = robot.arm.expect("the scene has an arm");
            let point = pacc_mpc::mpc::ArmPrediction::of_point_masses(&arm, payload_kg).unwrap();
            let modes = lin.model.natural_frequencies_hz().unwrap();
            let point_modes = point.model.natural_frequencies_hz().unwrap();
            println!(
                "{preset} {payload_kg} kg: equilibrium {:.4?} / scene {:.4?} rad, modes {:.3?} / \
                 scene {:.3?} Hz",
                point.equilibrium_rad, lin.equilibrium_rad, point_modes, modes
            );
            for j in 0..3 {
                let dq = (point.equilibrium_rad[j] - lin.equilibrium_rad[j]).abs();
                assert!(
                    dq < 1e-3,
                    "{preset} {payload_kg} kg joint {}: {dq} rad",
                    j + 1
                );
                let rel = (point_modes[j] / modes[j] - 1.0).abs();
                worst_mode = worst_mode.max(rel);
                assert!(rel < 0.1, "{preset} {payload_kg} kg mode {}: {rel}", j + 1);
            }
        }
    }
    println!("largest relative mode difference {worst_mode:.3}");
}
