//! The controller's robot description read from the MuJoCo scene equals the controller
//! crate's hand-written preset (the preset serves users without MuJoCo).

use pacc_mpc::RobotParams;
use pacc_sim::episode::resolve_scene;
use pacc_sim::plant::configured_model;
use pacc_sim::robot::robot_params;
use pacc_sim::scenario::Scenario;
use std::sync::Arc;

fn close(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: model {a} vs preset {b}");
}

#[test]
fn robot_params_from_the_model_equal_the_preset() {
    let scenario = Scenario::from_toml_str("gait = \"cdc\"\npayload_kg = 2\n", "t").unwrap();
    let scene = resolve_scene(&scenario.sim.scene);
    let model = Arc::new(configured_model(&scene, &scenario).unwrap());
    let preset = RobotParams::aliengo_with_arm();
    let got = robot_params(&model, preset.nominal_trunk_height_m).unwrap();

    close(got.mass_kg, preset.mass_kg, 1e-9, "mass_kg");
    for i in 0..3 {
        close(
            got.com_offset_b_m[i],
            preset.com_offset_b_m[i],
            1e-4,
            "com_offset_b_m",
        );
        for j in 0..3 {
            let what = format!("inertia_b_kgm2[{i}][{j}]");
            close(
                got.inertia_b_kgm2[(i, j)],
                preset.inertia_b_kgm2[(i, j)],
                1e-3,
                &what,
            );
        }
    }
    let (l, p) = (&got.legs, &preset.legs);
    for leg in 0..4 {
        for i in 0..3 {
            close(
                l.hip_pos_b_m[leg][i],
                p.hip_pos_b_m[leg][i],
                1e-9,
                "hip_pos_b_m",
            );
        }
    }
    close(l.thigh_offset_m, p.thigh_offset_m, 1e-9, "thigh_offset_m");
    close(l.thigh_length_m, p.thigh_length_m, 1e-9, "thigh_length_m");
    close(l.calf_length_m, p.calf_length_m, 1e-9, "calf_length_m");
    close(l.foot_radius_m, p.foot_radius_m, 1e-12, "foot_radius_m");
    for i in 0..3 {
        close(
            l.torque_limit_nm[i],
            p.torque_limit_nm[i],
            1e-9,
            "torque_limit_nm",
        );
    }
    for i in 0..2 {
        close(
            l.thigh_calf_mass_kg[i],
            p.thigh_calf_mass_kg[i],
            1e-9,
            "thigh_calf_mass_kg",
        );
    }

    let (a, b) = (got.arm.unwrap(), preset.arm.unwrap());
    close(
        a.mount_rot_b.angle_to(&b.mount_rot_b),
        0.0,
        1e-12,
        "mount_rot_b",
    );
    for (k, (x, y)) in a.links.iter().zip(&b.links).enumerate() {
        for i in 0..3 {
            close(
                x.pos_in_parent_m[i],
                y.pos_in_parent_m[i],
                1e-9,
                &format!("link {k} pos"),
            );
            close(
                x.joint_pos_link_m[i],
                y.joint_pos_link_m[i],
                1e-9,
                &format!("link {k} joint"),
            );
            close(
                x.joint_axis_link[i],
                y.joint_axis_link[i],
                1e-12,
                &format!("link {k} axis"),
            );
            close(
                x.com_link_m[i],
                y.com_link_m[i],
                1e-9,
                &format!("link {k} com"),
            );
        }
        close(x.mass_kg, y.mass_kg, 1e-12, &format!("link {k} mass"));
    }
    for i in 0..3 {
        close(
            a.hook_pos_link3_m[i],
            b.hook_pos_link3_m[i],
            1e-9,
            "hook_pos_link3_m",
        );
    }
    close(a.hook_mass_kg, b.hook_mass_kg, 1e-12, "hook_mass_kg");
    // The impedance is the scenario's (damped preset, k2 = 10 N m/rad for 2 kg).
    let imp = scenario.arm_impedance();
    for i in 0..3 {
        close(
            a.stiffness_nm_per_rad[i],
            imp.k_nm_per_rad[i],
            1e-12,
            "stiffness",
        );
        close(
            a.damping_nms_per_rad[i],
            imp.d_nms_per_rad[i],
            1e-12,
            "damping",
        );
        close(a.spring_ref_rad[i], 0.0, 0.0, "spring_ref_rad");
    }
}
