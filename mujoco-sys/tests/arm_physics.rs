//! Passive-arm physics with the trunk welded in the standing pose: natural frequencies and
//! damping ratios against the linearised model, static deflection of joint 2, hook force.

mod common;

use std::f64::consts::PI;
use std::sync::Arc;

use common::*;
use mujoco_sys::Data;

/// Leg PD gains that keep the (welded) robot's legs in the standing posture.
const LEG_KP: f64 = 300.0;
const LEG_KD: f64 = 4.0;
/// Initial deflection from equilibrium for the free-oscillation tests, rad.
const KICK_RAD: f64 = 0.02;

/// Free response of x'' + 2 zeta w x' + w^2 x = 0 with x(0) = x0, x'(0) = 0.
fn free_response(x0: f64, omega: f64, zeta: f64, t: f64) -> f64 {
    if (zeta - 1.0).abs() < 1e-6 {
        x0 * (-omega * t).exp() * (1.0 + omega * t)
    } else if zeta < 1.0 {
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        x0 * (-zeta * omega * t).exp() * ((wd * t).cos() + zeta * omega / wd * (wd * t).sin())
    } else {
        let r = (zeta * zeta - 1.0).sqrt();
        let (s1, s2) = (-omega * (zeta - r), -omega * (zeta + r));
        x0 * (s2 * (s1 * t).exp() - s1 * (s2 * t).exp()) / (s2 - s1)
    }
}

/// Golden-section search of the damping ratio that best fits the samples (t, x).
fn fit_damping_ratio(samples: &[(f64, f64)], x0: f64, omega: f64) -> f64 {
    let sse = |zeta: f64| {
        samples
            .iter()
            .map(|&(t, x)| (x - free_response(x0, omega, zeta, t)).powi(2))
            .sum::<f64>()
    };
    let (mut a, mut b) = (0.0_f64, 3.0_f64);
    let g = (5.0_f64.sqrt() - 1.0) / 2.0;
    for _ in 0..100 {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if sse(c) < sse(d) {
            b = d;
        } else {
            a = c;
        }
    }
    0.5 * (a + b)
}

/// A data set up for a single-joint oscillation: other arm joints held at equilibrium,
/// the free joint deflected by `KICK_RAD`.
struct Rig {
    data: Data,
    scene: Scene,
    q_eq: [f64; 3],
    i_eff: f64,
    k_total: f64,
}

fn rig(payload_kg: f64, config: ArmConfig, joint: usize, damping_on: bool) -> Rig {
    let (mut model, scene) = fixed_base_model(payload_kg, config);
    let mut damping = config.damping_nms_per_rad();
    if !damping_on {
        damping = [0.0; 3];
    }
    for (j, d) in scene.arm_joints.iter().zip(damping) {
        model.set_joint_damping(*j, d).unwrap();
    }
    let model = Arc::new(model);
    let q_eq = arm_static_equilibrium(&mut Data::new(Arc::clone(&model)).unwrap(), &scene);
    let mut model = Arc::try_unwrap(model).expect("the probe data is dropped");
    for other in (0..3).filter(|&o| o != joint) {
        model.set_equality_active(scene.arm_holds[other], true);
        model
            .set_joint_equality_offset(scene.arm_holds[other], q_eq[other])
            .unwrap();
    }
    let mut data = Data::new(Arc::new(model)).unwrap();
    let (i_eff, k_total) = linearised_joint(&mut data, &scene, q_eq, joint);
    let mut q0 = q_eq;
    q0[joint] += KICK_RAD;
    pose_fixed_base(&mut data, &scene, q0);
    Rig {
        data,
        scene,
        q_eq,
        i_eff,
        k_total,
    }
}

/// The fixtures really hold: the trunk stays in the standing pose and the held arm joints at
/// their equilibrium values.
fn assert_fixtures_held(rig: &Rig, free_joint: usize) {
    let p = rig.data.body_xpos_w_m(rig.scene.trunk);
    let drift_m = (p[0].powi(2) + p[1].powi(2) + (p[2] - 0.3373).powi(2)).sqrt();
    assert!(drift_m < 1e-3, "welded trunk moved by {drift_m} m");
    for held in (0..3).filter(|&j| j != free_joint) {
        let q = rig.data.joint_qpos(rig.scene.arm_joints[held])[0];
        assert!(
            (q - rig.q_eq[held]).abs() < 1e-3,
            "held joint {} at {q}, expected {}",
            held + 1,
            rig.q_eq[held]
        );
    }
}

fn step_rig(rig: &mut Rig) {
    leg_pd(&mut rig.data, &rig.scene, LEG_KP, LEG_KD);
    rig.data.step();
}

/// Measured period from the zero crossings of the joint velocity (extremes of the motion).
fn measured_period_s(rig: &mut Rig, joint: usize, expected_s: f64) -> f64 {
    let j = rig.scene.arm_joints[joint];
    let max_steps = (8.0 * expected_s / rig.data.model().timestep_s()) as usize;
    let mut crossings = Vec::new();
    let mut prev = (rig.data.time_s(), rig.data.joint_qvel(j)[0]);
    for _ in 0..max_steps {
        step_rig(rig);
        rig.data.check_divergence().unwrap();
        let now = (rig.data.time_s(), rig.data.joint_qvel(j)[0]);
        if prev.1 != 0.0 && prev.1.signum() != now.1.signum() {
            crossings.push(prev.0 + (now.0 - prev.0) * prev.1 / (prev.1 - now.1));
        }
        prev = now;
        if crossings.len() == 9 {
            break;
        }
    }
    assert!(crossings.len() >= 5, "too few oscillations: {crossings:?}");
    let n = crossings.len();
    2.0 * (crossings[n - 1] - crossings[0]) / (n - 1) as f64
}

#[test]
fn arm_natural_frequencies_match_linearised_model() {
    let mut failures = Vec::new();
    for config in ArmConfig::ALL {
        for payload_kg in PAYLOADS_KG {
            for joint in 0..3 {
                let mut r = rig(payload_kg, config, joint, false);
                let analytic_s = 2.0 * PI * (r.i_eff / r.k_total).sqrt();
                let measured_s = measured_period_s(&mut r, joint, analytic_s);
                assert_fixtures_held(&r, joint);
                let rel = measured_s / analytic_s - 1.0;
                println!(
                    "{} payload {payload_kg} kg joint {}: I_eff {:.5} kg m^2, k_total {:.4} N m/rad, \
                     f_analytic {:.4} Hz, f_measured {:.4} Hz ({:+.2} %)",
                    config.label(),
                    joint + 1,
                    r.i_eff,
                    r.k_total,
                    1.0 / analytic_s,
                    1.0 / measured_s,
                    100.0 * rel
                );
                if rel.abs() > 0.05 {
                    failures.push((config, payload_kg, joint + 1, rel));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "periods off by more than 5 %: {failures:?}"
    );
}

#[test]
fn arm_damping_ratios_match_linearised_model() {
    let mut failures = Vec::new();
    for config in ArmConfig::ALL {
        for payload_kg in PAYLOADS_KG {
            for joint in 0..3 {
                let mut r = rig(payload_kg, config, joint, true);
                let omega = (r.k_total / r.i_eff).sqrt();
                let d = config.damping_nms_per_rad()[joint];
                let zeta = d / (2.0 * (r.k_total * r.i_eff).sqrt());
                // Fit over the time the envelope needs to fall to ~1 %, at most 4 periods.
                let duration_s = (4.6 / (zeta * omega)).min(8.0 * PI / omega);
                let steps = (duration_s / r.data.model().timestep_s()) as usize;
                let j = r.scene.arm_joints[joint];
                let t0 = r.data.time_s();
                let mut samples = Vec::with_capacity(steps);
                for _ in 0..steps {
                    step_rig(&mut r);
                    samples.push((
                        r.data.time_s() - t0,
                        r.data.joint_qpos(j)[0] - r.q_eq[joint],
                    ));
                }
                assert_fixtures_held(&r, joint);
                let zeta_fit = fit_damping_ratio(&samples, KICK_RAD, omega);
                let rel = zeta_fit / zeta - 1.0;
                println!(
                    "{} payload {payload_kg} kg joint {}: zeta analytic {zeta:.4}, fitted {zeta_fit:.4} ({:+.2} %)",
                    config.label(),
                    joint + 1,
                    100.0 * rel
                );
                if rel.abs() > 0.10 {
                    failures.push((config, payload_kg, joint + 1, rel));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "damping ratios off by more than 10 %: {failures:?}"
    );
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Gravity torque about joint 2's axis from the CoMs and masses of the bodies it carries
/// (computed from kinematics only, independently of MuJoCo's dynamics), N m.
fn gravity_torque_joint2_nm(data: &Data, scene: &Scene) -> f64 {
    let model = data.model();
    let joint = scene.arm_joints[1];
    let carrier = model.joint_body(joint);
    let anchor = data.joint_anchor_w_m(joint);
    let axis = data.joint_axis_w(joint);
    let g = model.gravity_w_mps2();
    let is_carried = |mut b: mujoco_sys::BodyId| loop {
        if b == carrier {
            return true;
        }
        if b.index() == 0 {
            return false;
        }
        b = model.body_parent(b);
    };
    (1..model.nbody())
        .filter_map(|i| model.id_from_index(i))
        .filter(|&b| is_carried(b))
        .map(|b| {
            let c = data.body_com_w_m(b);
            let r = [c[0] - anchor[0], c[1] - anchor[1], c[2] - anchor[2]];
            let m = model.body_mass_kg(b);
            dot(cross(r, [m * g[0], m * g[1], m * g[2]]), axis)
        })
        .sum()
}

/// Settles the free arm (trunk welded) from q = 0 to rest; returns the rest configuration.
/// The arm damping is set near critical for quick settling (statics do not depend on it).
fn settle_arm(payload_kg: f64, config: ArmConfig) -> (Data, Scene, [f64; 3]) {
    let (model, scene) = fixed_base_model(payload_kg, config);
    let model = Arc::new(model);
    let mut probe = Data::new(Arc::clone(&model)).unwrap();
    let q_eq = arm_static_equilibrium(&mut probe, &scene);
    let critical = [0, 1, 2].map(|j| {
        let (i_eff, k_total) = linearised_joint(&mut probe, &scene, q_eq, j);
        2.0 * (i_eff * k_total).sqrt()
    });
    drop(probe);
    let mut model = Arc::try_unwrap(model).expect("the probe data is dropped");
    for (j, d) in scene.arm_joints.iter().zip(critical) {
        model.set_joint_damping(*j, d).unwrap();
    }
    let mut data = Data::new(Arc::new(model)).unwrap();
    pose_fixed_base(&mut data, &scene, [0.0; 3]);
    let dt = data.model().timestep_s();
    for step in 0..(30.0 / dt) as usize {
        leg_pd(&mut data, &scene, LEG_KP, LEG_KD);
        data.step();
        let v_max = scene
            .arm_joints
            .iter()
            .map(|&j| data.joint_qvel(j)[0].abs())
            .fold(0.0, f64::max);
        if step as f64 * dt > 1.0 && v_max < 1e-7 {
            break;
        }
    }
    data.check_divergence().unwrap();
    data.forward();
    let q_rest = scene.arm_joints.map(|j| data.joint_qpos(j)[0]);
    for k in 0..3 {
        assert!(
            (q_rest[k] - q_eq[k]).abs() < 1e-4,
            "rest {q_rest:?} vs statics {q_eq:?}"
        );
    }
    (data, scene, q_rest)
}

/// The static equilibria recorded in the crate documentation (D configuration): payload kg,
/// (q1, q2, q3) rad, hook position in the trunk frame m.
const DOCUMENTED_EQUILIBRIA_D: [(f64, [f64; 3], [f64; 3]); 4] = [
    (0.0, [0.0, 0.2196, -0.0027], [0.5378, 0.0, 0.0539]),
    (1.0, [0.0, 0.5729, -0.0924], [0.5090, 0.0, -0.0142]),
    (2.0, [0.0, 0.4867, -0.1146], [0.5292, 0.0, -0.0007]),
    (5.0, [0.0, 0.4480, -0.1626], [0.5475, 0.0, 0.0048]),
];

#[test]
fn documented_static_equilibria_hold() {
    for (payload_kg, q_doc, hook_doc) in DOCUMENTED_EQUILIBRIA_D {
        let (data, scene, q_rest) = settle_arm(payload_kg, ArmConfig::Damped);
        let hook = data.site_xpos_w_m(data.model().site("hook_site").unwrap());
        let trunk = data.body_xpos_w_m(scene.trunk); // welded level: trunk frame = world axes
        for k in 0..3 {
            assert!(
                (q_rest[k] - q_doc[k]).abs() < 1e-3,
                "{payload_kg} kg: q {q_rest:?} vs {q_doc:?}"
            );
            let h = hook[k] - trunk[k];
            assert!(
                (h - hook_doc[k]).abs() < 1e-3,
                "{payload_kg} kg: hook {k} {h} vs {}",
                hook_doc[k]
            );
        }
    }
}

#[test]
fn joint2_static_deflection_matches_spring_torque_balance() {
    for config in ArmConfig::ALL {
        for payload_kg in PAYLOADS_KG {
            let (data, scene, q_rest) = settle_arm(payload_kg, config);
            let k2 = data.model().joint_stiffness(scene.arm_joints[1]);
            let predicted_rad = gravity_torque_joint2_nm(&data, &scene) / k2;
            let hook = data.model().site("hook_site").unwrap();
            let p = data.site_xpos_w_m(hook);
            let o = data.body_xpos_w_m(scene.trunk);
            println!(
                "{} payload {payload_kg} kg: rest q = ({:.4}, {:.4}, {:.4}) rad, q2 from torque \
                 balance {predicted_rad:.4} rad, hook in trunk frame ({:.4}, {:.4}, {:.4}) m",
                config.label(),
                q_rest[0],
                q_rest[1],
                q_rest[2],
                p[0] - o[0],
                p[1] - o[1],
                p[2] - o[2]
            );
            assert!(
                q_rest[1] > 0.0,
                "the arm must sag (positive pitch) under gravity"
            );
            assert!(
                (q_rest[1] - predicted_rad).abs() <= 0.05 * predicted_rad.abs(),
                "{} {payload_kg} kg: q2 {} vs torque balance {predicted_rad}",
                config.label(),
                q_rest[1]
            );
        }
    }
}

#[test]
fn hook_force_sensor_reads_payload_weight_at_rest() {
    for payload_kg in PAYLOADS_KG {
        let (data, _scene, _) = settle_arm(payload_kg, ArmConfig::Damped);
        let model = data.model();
        let f_site = data.sensor(model.sensor("hook_force").unwrap());
        let r = data.site_xmat_w(model.site("hook_site").unwrap());
        let f_w = [0, 1, 2]
            .map(|i| r[3 * i] * f_site[0] + r[3 * i + 1] * f_site[1] + r[3 * i + 2] * f_site[2]);
        let weight_n = payload_kg * GRAVITY_MPS2;
        println!("payload {payload_kg} kg: hook force (world) {f_w:?} N, weight {weight_n} N");
        let norm = dot(f_w, f_w).sqrt();
        assert!(
            (norm - weight_n).abs() <= 0.01 * weight_n + 1e-6,
            "|f| {norm} vs {weight_n}"
        );
        // The sensor reports the force the arm (parent) exerts on the payload (child): up.
        assert!(
            (f_w[2] - weight_n).abs() <= 0.01 * weight_n + 1e-6,
            "f_z {} vs {weight_n}",
            f_w[2]
        );
        assert!(
            f_w[0].abs() + f_w[1].abs() <= 0.01 * weight_n + 1e-6,
            "horizontal force at rest {f_w:?}"
        );
    }
}
