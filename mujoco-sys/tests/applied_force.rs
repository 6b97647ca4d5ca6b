//! An applied body wrench (`xfrc_applied`) acts at the body's centre of mass, in the world
//! frame: Newton's and Euler's laws on a free body without gravity.

use std::sync::Arc;

use mujoco_sys::{Data, Error, Model};

const BOX: &str = r#"<mujoco>
  <option gravity="0 0 0" timestep="0.001" integrator="Euler"/>
  <worldbody>
    <body name="box" pos="0 0 1">
      <freejoint/>
      <inertial pos="0 0 0" mass="2" diaginertia="0.1 0.2 0.3"/>
      <geom type="box" size="0.1 0.1 0.1" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
</mujoco>"#;

fn free_box() -> (Arc<Model>, Data) {
    let dir = std::env::temp_dir().join(format!("mujoco-sys-force-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("box.xml");
    std::fs::write(&path, BOX).unwrap();
    let model = Arc::new(Model::from_xml_path(&path).unwrap());
    let data = Data::new(Arc::clone(&model)).unwrap();
    (model, data)
}

#[test]
fn applied_force_and_torque_accelerate_a_free_body() {
    let (model, mut data) = free_box();
    let body = model.body("box").unwrap();
    data.set_body_applied_wrench_w(body, [4.0, -6.0, 2.0], [0.0, 0.0, 0.9])
        .unwrap();
    assert_eq!(
        data.body_applied_wrench_w(body),
        ([4.0, -6.0, 2.0], [0.0, 0.0, 0.9])
    );
    let steps = 100;
    for _ in 0..steps {
        data.step();
    }
    let t_s = steps as f64 * model.timestep_s();
    // The free joint's velocity: linear (world) then angular (body frame; the box turns
    // about z only, so body z = world z).
    let v = data.qvel().to_vec();
    // Linear: a = F / m = (2, -3, 1) m/s^2; angular about z: 0.9 / 0.3 = 3 rad/s^2.
    for (got, want) in v[..3].iter().zip([2.0, -3.0, 1.0]) {
        assert!((got - want * t_s).abs() < 1e-9, "{v:?}");
    }
    assert!((v[5] - 3.0 * t_s).abs() < 1e-9, "{v:?}");
    assert!(v[3].abs() < 1e-9 && v[4].abs() < 1e-9, "{v:?}");
    // Off again: the velocity stays.
    data.set_body_applied_wrench_w(body, [0.0; 3], [0.0; 3])
        .unwrap();
    data.step();
    assert!((data.qvel()[0] - v[0]).abs() < 1e-12);
}

#[test]
fn non_finite_applied_force_is_refused_naming_the_body() {
    let (model, mut data) = free_box();
    let body = model.body("box").unwrap();
    let err = data
        .set_body_applied_wrench_w(body, [f64::NAN, 0.0, 0.0], [0.0; 3])
        .unwrap_err();
    assert!(matches!(
        err,
        Error::OutOfRange {
            field: "xfrc_applied",
            ..
        }
    ));
    assert!(err.to_string().contains("box"), "{err}");
    assert_eq!(data.body_applied_wrench_w(body), ([0.0; 3], [0.0; 3]));
}
