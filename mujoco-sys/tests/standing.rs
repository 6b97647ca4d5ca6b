//! A joint-space PD on the legs holds the robot standing with every payload: contacts,
//! actuators and gravity are consistent.

mod common;

use std::sync::Arc;

use common::*;
use mujoco_sys::{Data, Warning};

const KP_NM_PER_RAD: f64 = 600.0;
const KD_NMS_PER_RAD: f64 = 6.0;
const DURATION_S: f64 = 5.0;

#[test]
fn leg_pd_holds_the_robot_standing_with_every_payload() {
    for payload_kg in PAYLOADS_KG {
        let (mut model, scene) = load();
        set_payload(&mut model, &scene, payload_kg);
        let config = ArmConfig::Damped;
        set_arm(
            &mut model,
            &scene,
            config.stiffness_nm_per_rad(payload_kg),
            config.damping_nms_per_rad(),
        );
        let model = Arc::new(model);
        let mut data = Data::new(Arc::clone(&model)).unwrap();
        data.reset_to_keyframe(scene.stand);
        let start = data.body_xpos_w_m(scene.trunk);
        let (mut z_min, mut z_max, mut drift_max) = (f64::MAX, f64::MIN, 0.0_f64);
        let steps = (DURATION_S / model.timestep_s()).round() as usize;
        for _ in 0..steps {
            leg_pd(&mut data, &scene, KP_NM_PER_RAD, KD_NMS_PER_RAD);
            data.step();
            data.check_divergence().unwrap();
            let p = data.body_xpos_w_m(scene.trunk);
            z_min = z_min.min(p[2]);
            z_max = z_max.max(p[2]);
            drift_max =
                drift_max.max(((p[0] - start[0]).powi(2) + (p[1] - start[1]).powi(2)).sqrt());
        }
        let feet_in_contact = LEG_NAMES
            .iter()
            .filter(|leg| {
                let foot = model.geom(&format!("{leg}_foot")).unwrap();
                data.contacts().any(|c| c.involves(foot))
            })
            .count();
        println!(
            "payload {payload_kg} kg: trunk z in [{z_min:.4}, {z_max:.4}] m (start {:.4}), \
             xy drift max {drift_max:.4} m, feet in contact {feet_in_contact}",
            start[2]
        );
        assert!(
            start[2] - z_min < 0.02 && z_max - start[2] < 0.02,
            "trunk height left the 2 cm band"
        );
        assert!(drift_max < 0.01, "trunk drifted {drift_max} m");
        assert_eq!(feet_in_contact, 4);
        assert_eq!(data.warning_count(Warning::ContactFull), 0);
        assert_eq!(data.warning_count(Warning::ConstraintFull), 0);
    }
}
