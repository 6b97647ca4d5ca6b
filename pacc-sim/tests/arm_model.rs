//! The arm's linearisation at its carrying equilibrium and the impedance design, on the shipped
//! scene.

use std::f64::consts::PI;
use std::path::PathBuf;
use std::sync::Arc;

use pacc_metrics::{ArmLinearModel, ArmMatrices, InputChannel, OutputMatrices};
use pacc_sim::arm_model::{
    impedance_for_settings, linearise_arm, ArmLinearisation, ImpedanceDesignError, JointSetting,
};
use pacc_sim::episode::resolve_scene;
use pacc_sim::plant::{apply_arm_impedance, configured_model};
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
    (0.0, [0.0, 0.2581, -0.0063], [0.5280, 0.0, 0.0017]),
    (1.0, [0.0, 0.5807, -0.1115], [0.4963, 0.0, -0.0594]),
    (2.0, [0.0, 0.4907, -0.1330], [0.5221, 0.0, -0.0463]),
    (5.0, [0.0, 0.4499, -0.1802], [0.5444, 0.0, -0.0408]),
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
