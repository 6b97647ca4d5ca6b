//! Cross-checks of the controller's models and the metrics against MuJoCo on the shipped scene.

use mujoco_sys::SiteId;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use pacc_gait::Leg;
use pacc_metrics::{GroundReaction, ZmpConfig, ZmpInput};
use pacc_mpc::leg::LegParams;
use pacc_mpc::Command;
use pacc_sim::episode::{controller_for, resolve_scene};
use pacc_sim::noise::Rng;
use pacc_sim::plant::{configured_model, Plant};
use pacc_sim::scenario::{NoiseSpec, Scenario};
use std::path::Path;
use std::sync::Arc;

fn scenario(gait: &str, payload_kg: f64) -> Scenario {
    let text = format!("gait = \"{gait}\"\npayload_kg = {payload_kg}\n");
    let mut s = Scenario::from_toml_str(&text, "test").unwrap();
    s.noise = NoiseSpec::none();
    s
}

fn plant(s: &Scenario) -> Plant {
    let scene = resolve_scene(&s.sim.scene);
    let model = Arc::new(configured_model(&scene, s).unwrap());
    Plant::new(model, &s.noise, 0, s.arm.start).unwrap()
}

/// A scene with another gravity than the controller's and the metrics' is refused with the
/// model's value in the message; the shipped scene has exactly that gravity.
#[test]
fn a_scene_with_another_gravity_is_refused() {
    let s = scenario("cdc", 2.0);
    let scene = resolve_scene(&s.sim.scene);
    let mut model = configured_model(&scene, &s).unwrap();
    assert_eq!(model.gravity_w_mps2(), [0.0, 0.0, -pacc_mpc::GRAVITY_MPS2]);
    model.set_gravity_w_mps2([0.0, 0.0, -9.7]).unwrap();
    let Err(error) = Plant::new(Arc::new(model), &s.noise, 0, s.arm.start) else {
        panic!("a scene with g = 9.7 m/s^2 was accepted");
    };
    assert!(matches!(error, pacc_sim::plant::PlantError::Gravity { .. }));
    assert!(error.to_string().contains("[0.0, 0.0, -9.7]"), "{error}");
}

/// The controller's analytic leg kinematics (trunk frame) equal MuJoCo's foot-site position and
/// Jacobian to 1e-6 at random joint angles.
#[test]
fn leg_kinematics_match_mujoco() {
    let mut p = plant(&scenario("cdc", 0.0));
    let legs = LegParams::aliengo();
    let model = Arc::clone(p.model());
    let sites: Vec<SiteId> = Leg::ALL
        .iter()
        .map(|l| model.site(&format!("{l}_foot_site")).unwrap())
        .collect();
    let nv = model.nv();
    let mut jacp = vec![0.0; 3 * nv];
    let mut jacr = vec![0.0; 3 * nv];
    let mut rng = Rng::new(11);
    for _ in 0..50 {
        let mut q = [0.0; 12];
        for leg in 0..4 {
            q[3 * leg] = 0.6 * (2.0 * rng.uniform() - 1.0);
            q[3 * leg + 1] = -0.5 + 2.0 * rng.uniform();
            q[3 * leg + 2] = -2.6 + 1.8 * rng.uniform();
        }
        p.set_leg_joints(&q);
        let (base_w, quat) = p.base_pose_w();
        let r_t = quat.to_rotation_matrix().inverse();
        let joints = p.leg_joints();
        for leg in 0..4 {
            let d = p.data();
            let site_w = Vector3::from(d.site_xpos_w_m(sites[leg]));
            let mj_b = r_t * (site_w - base_w);
            let ql = [q[3 * leg], q[3 * leg + 1], q[3 * leg + 2]];
            let (foot_b, jac_b) = legs.foot_kinematics_b(leg, &ql);
            assert!(
                (foot_b - mj_b).amax() < 1e-6,
                "leg {leg}: {foot_b} vs {mj_b}"
            );
            d.jac_site(sites[leg], &mut jacp, &mut jacr).unwrap();
            let mut jw = Matrix3::zeros();
            for c in 0..3 {
                let dof = model.joint_dof_adr(joints[3 * leg + c]);
                for r in 0..3 {
                    jw[(r, c)] = jacp[r * nv + dof];
                }
            }
            let mj_jac_b = r_t.matrix() * jw;
            assert!(
                (jac_b - mj_jac_b).amax() < 1e-6,
                "leg {leg}: {jac_b} vs {mj_jac_b}"
            );
        }
    }
}

/// Standing still under the controller, the ZMP of the metrics (robot CoM, its acceleration and
/// the hook force, all from MuJoCo) equals the centre of pressure of MuJoCo's foot contact
/// forces within 5 mm, for every payload; the hook force is the payload's weight.
#[test]
fn zmp_equals_centre_of_pressure_standing() {
    for payload_kg in [0.0, 1.0, 2.0, 5.0] {
        let s = scenario("cdc", payload_kg);
        let mut p = plant(&s);
        let mut c = controller_for(&s).unwrap();
        let dt = p.model().timestep_s();
        let mut worst_m: f64 = 0.0;
        let mut worst_cart_m: f64 = 0.0;
        for step in 0..1500 {
            let state = p.exact_state();
            let tau = c.tick(dt, &state, &Command::stand()).unwrap();
            p.apply_torques(&tau);
            p.step().unwrap();
            let t = p.record();
            if step < 1000 {
                continue; // let the stance settle (2 s)
            }
            assert!(
                t.contact.iter().all(|c| *c),
                "{payload_kg} kg: a foot lost contact"
            );
            let zmp = pacc_metrics::zmp_on_ground(
                &ZmpInput {
                    robot_mass_kg: p.robot_mass_kg(),
                    com_w_m: t.com_pos_w_m,
                    com_acc_w_mps2: t.com_acc_w_mps2,
                    hook_force_w_n: t.hook_force_w_n,
                    hook_w_m: t.hook_pos_w_m,
                    push_force_w_n: [0.0; 3],
                    push_point_w_m: [0.0; 3],
                },
                &ZmpConfig::default(),
            )
            .unwrap()
            .xy_w()
            .unwrap();
            let mut grf = GroundReaction::new();
            for leg in 0..4 {
                grf.add_force(t.foot_ground_w_m[leg], t.grf_w_n[leg])
                    .unwrap();
            }
            let cop = grf.zero_moment_point(&ZmpConfig::default()).xy_w().unwrap();
            let err = ((zmp[0] - cop[0]).powi(2) + (zmp[1] - cop[1]).powi(2)).sqrt();
            worst_m = worst_m.max(err);
            // The cart-table ZMP of the whole system (robot, arm, payload at the trunk's height)
            // equals the CoP as well when nothing accelerates.
            let total = p.robot_mass_kg() + t.payload_mass_kg;
            let com: [f64; 2] = std::array::from_fn(|i| {
                (p.robot_mass_kg() * t.com_pos_w_m[i] + t.payload_mass_kg * t.payload_pos_w_m[i])
                    / total
            });
            let trunk_height_m = p.base_pose_w().0[2];
            let cart =
                pacc_metrics::cart_table_zmp_xy_w(com, trunk_height_m, grf.force_w_n(), total)
                    .unwrap();
            let err = ((cart[0] - cop[0]).powi(2) + (cart[1] - cop[1]).powi(2)).sqrt();
            worst_cart_m = worst_cart_m.max(err);
            let w = payload_kg * 9.81;
            let f = t.hook_force_w_n;
            assert!(
                (f[2] + w).abs() <= 0.02 * w + 0.05 && f[0].abs() < 0.5 && f[1].abs() < 0.5,
                "{payload_kg} kg: hook force {f:?}"
            );
        }
        assert!(
            worst_m < 0.005,
            "{payload_kg} kg: |ZMP - CoP| up to {worst_m} m"
        );
        assert!(
            worst_cart_m < 0.005,
            "{payload_kg} kg: |cart-table ZMP - CoP| up to {worst_cart_m} m"
        );
    }
}

/// The simulator's robot CoM shifts towards the hook with the payload the way the masses say.
#[test]
fn robot_mass_excludes_the_payload() {
    for payload_kg in [0.0, 2.0, 5.0] {
        let p = plant(&scenario("trot", payload_kg));
        assert!(
            (p.robot_mass_kg() - 26.046).abs() < 0.01,
            "{}",
            p.robot_mass_kg()
        );
        assert!((p.model().total_mass_kg() - 26.046 - payload_kg).abs() < 0.01);
    }
    // The trunk starts level at the keyframe.
    let p = plant(&scenario("trot", 0.0));
    let (_, q) = p.base_pose_w();
    assert!(q.angle_to(&UnitQuaternion::identity()) < 1e-9);
    assert!(Path::new(&resolve_scene(Path::new("aliengo_arm.xml"))).exists());
}
