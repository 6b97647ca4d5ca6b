//! The shipped scene: sizes, names, masses, forward kinematics, sensors, contacts.

mod common;

use std::sync::Arc;

use common::*;
use mujoco_sys::{Data, GeomType, JointType, Model};

fn assert_close(what: &str, actual: f64, expected: f64, tol: f64) {
    assert!(
        (actual - expected).abs() <= tol,
        "{what}: {actual} vs {expected} (tol {tol})"
    );
}

#[test]
fn sizes_and_names_are_those_of_the_scene() {
    let (model, scene) = load();
    assert_eq!(model.load_warning(), None);
    // free joint (7 / 6) + 12 leg hinges + 3 arm hinges; 12 leg motors.
    assert_eq!((model.nq(), model.nv(), model.nu()), (22, 21, 12));
    assert_eq!(
        model.joint_type(model.joint("root").unwrap()),
        JointType::Free
    );
    assert_close("timestep", model.timestep_s(), 0.002, 0.0);
    for (i, act) in scene.leg_motors.iter().enumerate() {
        assert_eq!(
            act.index(),
            i,
            "actuators in order FL, FR, RL, RR x (hip, thigh, calf)"
        );
        assert_eq!(model.actuator_joint(*act), Some(scene.leg_joints[i]));
        let limit = if i % 3 == 2 { 44.4 } else { 35.278 };
        assert_eq!(model.actuator_ctrl_range(*act), Some((-limit, limit)));
    }
    for leg in LEG_NAMES {
        model.site(&format!("{leg}_foot_site")).unwrap();
        let foot = model.geom(&format!("{leg}_foot")).unwrap();
        assert_close("foot radius", model.geom_size_m(foot)[0], 0.0265, 0.0);
        assert_eq!(
            model.geom_body(foot),
            model.body(&format!("{leg}_calf")).unwrap()
        );
    }
    for name in ["floor", "payload_geom"] {
        model.geom(name).unwrap();
    }
    for (name, dim) in [
        ("imu_acc", 3),
        ("imu_gyro", 3),
        ("trunk_pos", 3),
        ("trunk_quat", 4),
        ("trunk_linvel", 3),
        ("arm_q1", 1),
        ("arm_q2", 1),
        ("arm_q3", 1),
        ("arm_dq1", 1),
        ("arm_dq2", 1),
        ("arm_dq3", 1),
        ("hook_force", 3),
        ("hook_torque", 3),
    ] {
        assert_eq!(
            model.sensor_dim(model.sensor(name).unwrap()),
            dim,
            "sensor {name}"
        );
    }
    for j in scene.arm_joints {
        assert_close("arm armature", model.joint_armature(j), 0.01, 1e-12);
        assert_close("arm springref", model.joint_springref(j), 0.0, 0.0);
    }
    assert!(!model.equality_active(scene.trunk_hold));
}

#[test]
fn masses_robot_arm_payload() {
    let (mut model, scene) = load();
    let arm_and_payload = model.body_subtree_mass_kg(scene.arm_link1);
    let robot = model.body_subtree_mass_kg(scene.trunk) - arm_and_payload;
    assert_close("robot without arm", robot, 24.638, 0.01);
    assert_close(
        "arm",
        arm_and_payload - model.body_subtree_mass_kg(scene.payload),
        1.408,
        1e-9,
    );
    assert_close(
        "shipped payload",
        model.body_mass_kg(scene.payload),
        0.0,
        0.0,
    );
    for payload_kg in PAYLOADS_KG {
        set_payload(&mut model, &scene, payload_kg);
        assert_close(
            "payload",
            model.body_subtree_mass_kg(scene.payload),
            payload_kg,
            1e-12,
        );
        assert_close(
            "total",
            model.total_mass_kg(),
            24.638 + 1.408 + payload_kg,
            1e-9,
        );
        // subtree masses are recomputed by mj_setConst after the edit
        assert_close(
            "arm subtree",
            model.body_subtree_mass_kg(scene.arm_link1),
            1.408 + payload_kg,
            1e-9,
        );
    }
}

#[test]
fn standing_pose_forward_kinematics() {
    let (model, scene) = load();
    let model = Arc::new(model);
    let mut data = Data::new(Arc::clone(&model)).unwrap();
    data.reset_to_keyframe(scene.stand);
    assert_close(
        "keyframe trunk z",
        data.body_xpos_w_m(scene.trunk)[2],
        0.3373,
        1e-12,
    );
    // Feet just touch the floor in the keyframe.
    for leg in LEG_NAMES {
        let foot = model.geom(&format!("{leg}_foot")).unwrap();
        assert_close(
            "foot bottom z",
            data.geom_xpos_w_m(foot)[2] - 0.0265,
            0.0,
            1e-4,
        );
    }
    // The documented check: trunk at z 0.35.
    data.qpos_mut()[2] = 0.35;
    data.forward();
    for (leg, sx, sy) in [
        ("FL", 1.0, 1.0),
        ("FR", 1.0, -1.0),
        ("RL", -1.0, 1.0),
        ("RR", -1.0, -1.0),
    ] {
        let p = data.site_xpos_w_m(model.site(&format!("{leg}_foot_site")).unwrap());
        assert_close("foot x", p[0], sx * 0.2399, 1e-3);
        assert_close("foot y", p[1], sy * 0.134, 1e-3);
        assert_close("foot z", p[2], 0.039, 1e-3);
    }
    // Hook at q = 0 in the trunk frame (documented: (0.5565, 0, 0.0985)).
    let hook = data.site_xpos_w_m(model.site("hook_site").unwrap());
    let trunk = data.body_xpos_w_m(scene.trunk);
    for (k, expected) in [0.5565, 0.0, 0.0985].into_iter().enumerate() {
        assert_close("hook in trunk frame", hook[k] - trunk[k], expected, 1e-3);
    }
    // The imu site and the frame sensors sit at the trunk origin.
    let pos = data.sensor(model.sensor("trunk_pos").unwrap());
    for k in 0..3 {
        assert_close("trunk_pos sensor", pos[k], trunk[k], 1e-12);
    }
}

#[test]
fn arm_and_payload_collide_with_the_floor_only() {
    let (mut model, scene) = load();
    set_payload(&mut model, &scene, 5.0);
    let model = Arc::new(model);
    let mut data = Data::new(Arc::clone(&model)).unwrap();
    // Drop the whole robot: everything ends up on the floor, nothing touches anything else.
    data.reset_to_keyframe(scene.stand);
    let floor = model.geom("floor").unwrap();
    let payload = model.geom("payload_geom").unwrap();
    let mut payload_touched = false;
    for _ in 0..1500 {
        data.step();
        for c in data.contacts() {
            assert!(
                c.involves(floor),
                "non-floor contact {:?} - {:?}",
                model.name(c.geom1),
                model.name(c.geom2)
            );
            payload_touched |= c.involves(payload);
        }
    }
    data.check_divergence().unwrap();
    assert!(
        payload_touched,
        "with zero control and 5 kg the payload reaches the floor"
    );
}

#[test]
fn contact_forces_balance_the_weight_at_rest() {
    let (model, scene) = load();
    let model = Arc::new(model);
    let mut data = Data::new(Arc::clone(&model)).unwrap();
    data.reset_to_keyframe(scene.stand);
    for _ in 0..1500 {
        leg_pd(&mut data, &scene, 300.0, 4.0);
        data.step();
    }
    let floor = model.geom("floor").unwrap();
    let mut total_n = [0.0; 3];
    for c in data.contacts() {
        let f = c.force_on_w_n(c.other(floor).unwrap()).unwrap();
        for k in 0..3 {
            total_n[k] += f[k];
        }
    }
    let weight_n = model.total_mass_kg() * GRAVITY_MPS2;
    assert_close(
        "vertical contact force",
        total_n[2],
        weight_n,
        0.01 * weight_n,
    );
    assert!(total_n[0].abs() < 0.01 * weight_n && total_n[1].abs() < 0.01 * weight_n);
}

#[test]
fn keyframe_and_reset() {
    let (model, scene) = load();
    let model: Arc<Model> = Arc::new(model);
    let mut data = Data::new(Arc::clone(&model)).unwrap();
    data.reset_to_keyframe_named("stand").unwrap();
    for (i, j) in scene.leg_joints.iter().enumerate() {
        assert_close("leg q", data.joint_qpos(*j)[0], STAND_LEG_Q_RAD[i % 3], 0.0);
    }
    for _ in 0..10 {
        data.step();
    }
    assert_close("time", data.time_s(), 0.02, 1e-12);
    data.reset();
    assert_close("time after reset", data.time_s(), 0.0, 0.0);
    assert!(data.qvel().iter().all(|v| *v == 0.0));
}

#[test]
fn body_com_velocity_and_acceleration_match_finite_differences() {
    let (mut model, scene) = load();
    set_payload(&mut model, &scene, 2.0);
    model.set_equality_active(scene.trunk_hold, true);
    let model = Arc::new(model);
    let mut data = Data::new(Arc::clone(&model)).unwrap();
    data.reset_to_keyframe(scene.stand);
    // Swing the arm: large joint-2 deflection, then compare with second differences.
    data.qpos_mut()[model.joint_qpos_adr(scene.arm_joints[1])] = 1.0;
    data.forward();
    let dt = model.timestep_s();
    let mut com = Vec::new();
    let mut acc = Vec::new();
    let mut vel = Vec::new();
    for _ in 0..200 {
        data.step();
        // after a step, xipos, cvel and cacc all belong to the state before integration
        com.push(data.body_com_w_m(scene.payload));
        vel.push(data.body_com_vel_w(scene.payload));
        acc.push(data.body_com_acc_w(scene.payload));
    }
    let mut max_err = 0.0_f64;
    let mut max_acc = 0.0_f64;
    let (mut max_verr, mut max_vel) = (0.0_f64, 0.0_f64);
    for i in 50..199 {
        for k in 0..3 {
            let fd_v = (com[i + 1][k] - com[i - 1][k]) / (2.0 * dt);
            max_verr = max_verr.max((fd_v - vel[i][3 + k]).abs());
            max_vel = max_vel.max(vel[i][3 + k].abs());
            let fd = (com[i + 1][k] - 2.0 * com[i][k] + com[i - 1][k]) / (dt * dt);
            max_err = max_err.max((fd - acc[i][3 + k]).abs());
            max_acc = max_acc.max(acc[i][3 + k].abs());
        }
    }
    assert!(
        max_acc > 1.0,
        "the payload must accelerate noticeably ({max_acc})"
    );
    assert!(
        max_err < 0.02 * max_acc,
        "acceleration vs finite differences: {max_err} of {max_acc}"
    );
}

#[test]
fn body_com_acceleration_is_zero_at_rest() {
    let (mut model, scene) = load();
    model.set_equality_active(scene.trunk_hold, true);
    for j in scene.arm_joints {
        model.set_joint_stiffness(j, 1e3).unwrap(); // stiff arm: rests at q ~ 0 quickly
        model.set_joint_damping(j, 5.0).unwrap();
    }
    let model = Arc::new(model);
    let mut data = Data::new(Arc::clone(&model)).unwrap();
    data.reset_to_keyframe(scene.stand);
    for _ in 0..1000 {
        leg_pd(&mut data, &scene, 300.0, 4.0);
        data.step();
    }
    let a = data.body_com_acc_w(model.body("hook").unwrap());
    assert!(a.iter().all(|x| x.abs() < 1e-3), "{a:?}");
    let imu = data.sensor(model.sensor("imu_acc").unwrap());
    assert!(
        (imu[2] - GRAVITY_MPS2).abs() < 1e-2,
        "accelerometer reads +g at rest: {imu:?}"
    );
}

/// Rotates `v` by the unit quaternion `q` (w, x, y, z).
fn rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let [w, x, y, z] = q;
    let u = [x, y, z];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let t = cross(u, v).map(|c| 2.0 * c);
    let ut = cross(u, t);
    std::array::from_fn(|i| v[i] + w * t[i] + ut[i])
}

#[test]
fn geom_shapes_and_local_poses_match_the_xml_and_the_world_poses() {
    let (model, _) = load();
    let geom = |name: &str| model.geom(name).unwrap();
    assert_eq!(model.geom_type(geom("floor")), GeomType::Plane);
    assert_eq!(model.geom_type(geom("trunk_geom")), GeomType::Box);
    assert_eq!(model.geom_size_m(geom("trunk_geom")), [0.18, 0.075, 0.056]);
    assert_eq!(model.geom_type(geom("FL_hip_geom")), GeomType::Capsule);
    assert_eq!(model.geom_type(geom("FL_foot")), GeomType::Sphere);
    assert_eq!(model.geom_type(geom("payload_geom")), GeomType::Sphere);
    assert_eq!(model.geom_pos_b_m(geom("FL_foot")), [0.0, 0.0, -0.25]);
    assert_eq!(model.geom_rgba(geom("payload_geom")), [0.2, 0.5, 0.9, 1.0]);
    // `fromto="0 0 0 0.04 0 -0.25"`: a capsule centred half way, its z axis along the segment.
    let link3 = geom("arm_link3_geom");
    assert_eq!(model.geom_type(link3), GeomType::Capsule);
    let half_length = 0.5 * 0.04_f64.hypot(0.25);
    assert_close(
        "half length",
        model.geom_size_m(link3)[1],
        half_length,
        1e-12,
    );
    let pos = model.geom_pos_b_m(link3);
    assert_close("centre x", pos[0], 0.02, 1e-12);
    assert_close("centre z", pos[2], -0.125, 1e-12);
    // The capsule's z axis lies along the segment (MuJoCo points it from `to` to `from`; a
    // capsule is symmetric).
    let axis = rotate(model.geom_quat_b(link3), [0.0, 0.0, 1.0]);
    let along = [0.04, 0.0, -0.25].map(|c| c / (2.0 * half_length));
    let dot: f64 = axis.iter().zip(along).map(|(a, b)| a * b).sum();
    assert_close("|axis . segment|", dot.abs(), 1.0, 1e-9);

    // Every geom's world pose is its body's pose composed with the local pose.
    let model = Arc::new(model);
    let mut data = Data::new(Arc::clone(&model)).unwrap();
    data.qpos_mut()[7..]
        .iter_mut()
        .enumerate()
        .for_each(|(i, q)| *q = 0.1 * i as f64 - 0.5);
    data.forward();
    for index in 0..model.ngeom() {
        let g: mujoco_sys::GeomId = model.id_from_index(index).unwrap();
        let body = model.geom_body(g);
        let q_body = data.body_xquat_w(body);
        let offset = rotate(q_body, model.geom_pos_b_m(g));
        let expected: [f64; 3] = std::array::from_fn(|i| data.body_xpos_w_m(body)[i] + offset[i]);
        let actual = data.geom_xpos_w_m(g);
        for i in 0..3 {
            assert_close("geom centre", actual[i], expected[i], 1e-9);
        }
        let q = model.geom_quat_b(g);
        let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
        assert_close("unit quaternion", norm, 1.0, 1e-9);
    }
}

#[test]
fn weld_target_moves_the_welded_trunk() {
    let (mut model, scene) = load();
    // The compiled trunk weld holds the trunk point on the world origin at qpos0.
    let compiled = model.weld_target(scene.trunk_hold).unwrap();
    assert_eq!(compiled.anchor_body2_m, [0.0; 3]);
    for (a, e) in compiled.anchor_body1_m.iter().zip([0.0, 0.0, -0.3373]) {
        assert_close("trunk point held", *a, e, 1e-12);
    }
    assert_eq!(compiled.relquat, [1.0, 0.0, 0.0, 0.0]);
    assert_eq!(compiled.torquescale, 1.0);
    model.set_equality_active(scene.trunk_hold, true);

    let mut data = Data::new(Arc::new(model)).unwrap();
    // Another owner of the model: no mutable access.
    let other = Arc::clone(data.model());
    assert!(data.model_mut().is_none());
    drop(other);

    // Hold the trunk origin 0.1 m above the standing pose, turned by 0.2 rad of yaw.
    let yaw = 0.2_f64;
    let target = mujoco_sys::WeldTarget {
        anchor_body2_m: [0.0, 0.0, 0.4373],
        anchor_body1_m: [0.0; 3],
        // The weld holds q_trunk = conj(relquat); the setter normalises.
        relquat: [2.0 * (yaw / 2.0).cos(), 0.0, 0.0, -2.0 * (yaw / 2.0).sin()],
        torquescale: 1.0,
    };
    data.model_mut()
        .expect("the data is the only owner")
        .set_weld_target(scene.trunk_hold, &target)
        .unwrap();
    let stored = data.model().weld_target(scene.trunk_hold).unwrap();
    assert_close("normalised w", stored.relquat[0], (yaw / 2.0).cos(), 1e-15);
    data.reset_to_keyframe(scene.stand);
    for _ in 0..1000 {
        leg_pd(&mut data, &scene, 300.0, 4.0);
        data.step();
    }
    data.check_divergence().unwrap();
    let p = data.body_xpos_w_m(scene.trunk);
    assert_close("lifted trunk z", p[2], 0.4373, 2e-3);
    let q = data.body_xquat_w(scene.trunk);
    assert_close("trunk yaw", 2.0 * q[3].atan2(q[0]), yaw, 2e-3);
    assert_eq!(data.contact_count(), 0, "the lifted feet hang clear");
}

#[test]
fn weld_target_rejects_other_equalities_and_bad_values() {
    let (mut model, scene) = load();
    let err = model.weld_target(scene.arm_holds[0]).unwrap_err();
    assert_eq!(
        err.to_string(),
        "equality \"arm_hold1\": must be a weld equality"
    );
    let mut target = model.weld_target(scene.trunk_hold).unwrap();
    assert!(matches!(
        model.set_weld_target(scene.arm_holds[0], &target),
        Err(mujoco_sys::Error::Unsupported { .. })
    ));
    target.anchor_body2_m[1] = f64::NAN;
    assert!(matches!(
        model.set_weld_target(scene.trunk_hold, &target),
        Err(mujoco_sys::Error::OutOfRange {
            field: "eq_data",
            ..
        })
    ));
    target.anchor_body2_m[1] = 0.0;
    target.relquat = [0.0; 4];
    assert!(matches!(
        model.set_weld_target(scene.trunk_hold, &target),
        Err(mujoco_sys::Error::OutOfRange { .. })
    ));
    target.relquat = [1.0, 0.0, 0.0, 0.0];
    target.torquescale = -1.0;
    assert!(model.set_weld_target(scene.trunk_hold, &target).is_err());
    // Nothing was written by the refused calls.
    assert_eq!(
        model.weld_target(scene.trunk_hold).unwrap().anchor_body1_m[2],
        -0.3373
    );
}
