//! Bad input gives an error naming the problem, never a panic or a process exit.

mod common;

use std::io::Write;

use common::*;
use mujoco_sys::{Error, Model, ObjectKind};

fn temp_file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("mujoco-sys-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::File::create(&path)
        .unwrap()
        .write_all(text.as_bytes())
        .unwrap();
    path
}

#[test]
fn missing_file_is_an_invalid_path_error() {
    let err = Model::from_xml_path("/nonexistent/scene.xml").unwrap_err();
    assert!(matches!(err, Error::InvalidPath { .. }), "{err:?}");
    assert!(err.to_string().contains("/nonexistent/scene.xml"), "{err}");
}

#[test]
fn malformed_xml_carries_mujocos_message() {
    let path = temp_file("malformed.xml", "<mujoco><worldbody><body></mujoco>");
    let err = Model::from_xml_path(&path).unwrap_err();
    let Error::Load { message, .. } = &err else {
        panic!("expected a load error, got {err:?}")
    };
    assert!(!message.is_empty());
    assert!(err.to_string().contains("malformed.xml"), "{err}");
}

#[test]
fn semantically_invalid_model_is_a_load_error() {
    let path = temp_file(
        "unknown_joint.xml",
        r#"<mujoco><worldbody><body><joint name="a"/><geom size="0.1"/></body></worldbody>
           <actuator><motor joint="no_such_joint"/></actuator></mujoco>"#,
    );
    let err = Model::from_xml_path(&path).unwrap_err();
    let Error::Load { message, .. } = &err else {
        panic!("expected a load error, got {err:?}")
    };
    assert!(message.contains("no_such_joint"), "{message}");
}

#[test]
fn unknown_names_are_named_in_the_error() {
    let (model, _) = load();
    let err = model.body("no_such_body").unwrap_err();
    assert_eq!(
        err,
        Error::UnknownName {
            kind: ObjectKind::Body,
            name: "no_such_body".into()
        }
    );
    assert!(
        err.to_string().contains("no body named \"no_such_body\""),
        "{err}"
    );
    assert!(matches!(
        model.sensor("FL_foot"),
        Err(Error::UnknownName {
            kind: ObjectKind::Sensor,
            ..
        })
    ));
    assert!(model.joint("with\0nul").is_err());
}

#[test]
fn out_of_range_parameters_name_the_field() {
    let (mut model, scene) = load();
    let err = model
        .set_body_mass_inertia(scene.payload, -1.0, [0.0; 3])
        .unwrap_err();
    assert!(
        matches!(
            err,
            Error::OutOfRange {
                field: "body_mass",
                ..
            }
        ),
        "{err:?}"
    );
    assert!(
        err.to_string()
            .contains("body_mass of body \"payload\" = -1"),
        "{err}"
    );

    let err = model
        .set_body_mass_inertia(scene.payload, 1.0, [1.0, 0.1, 0.1])
        .unwrap_err();
    assert!(
        matches!(
            err,
            Error::OutOfRange {
                field: "body_inertia",
                ..
            }
        ),
        "{err:?}"
    );

    let err = model
        .set_joint_stiffness(scene.arm_joints[1], -5.0)
        .unwrap_err();
    assert!(
        err.to_string()
            .contains("jnt_stiffness of joint \"arm_joint2\" = -5"),
        "{err}"
    );

    let err = model
        .set_joint_damping(scene.arm_joints[0], f64::NAN)
        .unwrap_err();
    assert!(
        matches!(
            err,
            Error::OutOfRange {
                field: "dof_damping",
                ..
            }
        ),
        "{err:?}"
    );

    let err = model
        .set_joint_springref(scene.arm_joints[2], f64::INFINITY)
        .unwrap_err();
    assert!(
        matches!(
            err,
            Error::OutOfRange {
                field: "qpos_spring",
                ..
            }
        ),
        "{err:?}"
    );

    let root = model.joint("root").unwrap();
    assert!(matches!(
        model.set_joint_stiffness(root, 1.0),
        Err(Error::Unsupported { .. })
    ));
    assert!(matches!(
        model.set_joint_equality_offset(scene.trunk_hold, 0.1),
        Err(Error::Unsupported { .. })
    ));
    // Nothing was changed by the rejected edits.
    assert_eq!(model.body_mass_kg(scene.payload), 0.0);
    assert_eq!(model.joint_stiffness(scene.arm_joints[1]), 5.0);
}

#[test]
fn divergence_is_detected_not_fatal() {
    let (model, scene) = load();
    let model = std::sync::Arc::new(model);
    let mut data = mujoco_sys::Data::new(model).unwrap();
    data.reset_to_keyframe(scene.stand);
    data.step();
    data.check_divergence().unwrap();
    data.qvel_mut()[0] = f64::NAN;
    data.step();
    let err = data.check_divergence().unwrap_err();
    assert!(matches!(err, Error::Diverged { .. }), "{err:?}");
    assert!(data.warning_count(mujoco_sys::Warning::BadQvel) > 0);
    // MuJoCo also reported it through the warning handler.
    assert!(mujoco_sys::take_warnings()
        .iter()
        .any(|w| w.contains("velocity") || w.contains("QVEL")));
}

#[test]
fn wrong_buffer_lengths_are_errors() {
    let (model, scene) = load();
    let model = std::sync::Arc::new(model);
    let data = mujoco_sys::Data::new(std::sync::Arc::clone(&model)).unwrap();
    let site = model.site("hook_site").unwrap();
    let (mut jacp, mut jacr) = (vec![0.0; 3 * model.nv()], vec![0.0; 3]);
    let err = data.jac_site(site, &mut jacp, &mut jacr).unwrap_err();
    assert_eq!(
        err,
        Error::BufferLength {
            buffer: "jacr",
            expected: 63,
            actual: 3
        }
    );
    let mut m = vec![0.0; 4];
    assert!(data.mass_matrix(&mut m).is_err());
    let _ = scene;
}

const FATAL_CHILD_ENV: &str = "MUJOCO_SYS_TEST_FATAL_CHILD";

/// Runs only inside the child process spawned by `mujoco_error_aborts_loudly_never_exits`.
#[test]
fn fatal_error_child() {
    if std::env::var_os(FATAL_CHILD_ENV).is_none() {
        return;
    }
    mujoco_sys::init().unwrap();
    let msg = std::ffi::CString::new("deliberate test error").unwrap();
    // SAFETY: mju_error only reads the NUL-terminated message; the handler does not return.
    unsafe { mujoco_sys::ffi::mju_error(msg.as_ptr()) };
    // Reaching this line would mean the handler returned into MuJoCo.
    std::process::exit(0);
}

#[test]
fn mujoco_error_aborts_loudly_never_exits() {
    use std::os::unix::process::ExitStatusExt;
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "fatal_error_child",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(FATAL_CHILD_ENV, "1")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.signal(),
        Some(6),
        "expected SIGABRT, got {:?}; stderr: {stderr}",
        out.status
    );
    assert!(
        stderr.contains("MuJoCo fatal error: deliberate test error"),
        "{stderr}"
    );
}
