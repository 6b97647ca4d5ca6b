//! Embedding the controller in another quadruped: a 12 kg robot with 0.21 m legs and no arm,
//! walking a trot and a crawl at 0.1 m/s against the pure-Rust rigid-body plant of
//! `examples/srbd_plant`. Exits with an error when the robot does not walk.
//!
//! ```sh
//! cargo run --release -p pacc-mpc --example other_robot
//! ```

mod srbd_plant;

use pacc_mpc::leg::LegParams;
use pacc_mpc::nalgebra::{Matrix3, Vector3};
use pacc_mpc::{Command, Controller, ControllerConfig, ControllerProfile, RobotParams};
use srbd_plant::{Plant, DT_S};

/// The robot: everything the controller needs to know about it (the set-up of an embedding).
fn small_robot() -> RobotParams {
    let (x, y) = (0.19, 0.045);
    RobotParams {
        mass_kg: 12.0,
        inertia_b_kgm2: Matrix3::from_diagonal(&Vector3::new(0.05, 0.2, 0.22)),
        com_offset_b_m: Vector3::zeros(),
        legs: LegParams {
            hip_pos_b_m: [
                Vector3::new(x, y, 0.0),
                Vector3::new(x, -y, 0.0),
                Vector3::new(-x, y, 0.0),
                Vector3::new(-x, -y, 0.0),
            ],
            thigh_offset_m: 0.06,
            thigh_length_m: 0.21,
            calf_length_m: 0.21,
            foot_radius_m: 0.02,
            torque_limit_nm: [17.0, 17.0, 24.0],
            thigh_calf_mass_kg: [0.4, 0.15],
        },
        arm: None,
        nominal_trunk_height_m: 0.28,
    }
}

/// Walks `gait` for `duration_s` and returns (forward distance after the first second of
/// gait, lowest and highest trunk height, largest tilt), or why it fell.
fn walk(gait: &str, duration_s: f64) -> Result<(f64, f64, f64, f64), String> {
    let robot = small_robot();
    let mut config = ControllerConfig::for_robot(&robot, ControllerProfile::Pacc);
    config.gait = pacc_gait::GaitParams::from_name(gait).map_err(|e| e.to_string())?;
    let start_s = config.stand_time_s + 1.0;
    let mut controller = Controller::new(robot.clone(), config).map_err(|e| e.to_string())?;
    let mut plant = Plant::new(robot, 0.0, [0.0; 3]);
    let (mut dq, mut x0, mut z_min, mut z_max, mut tilt) = ([0.0; 12], None, 1e9, 0.0, 0.0f64);
    for tick in 0..(duration_s / DT_S) as usize {
        let time_s = tick as f64 * DT_S;
        let state = plant.state(time_s, dq);
        if time_s >= start_s && x0.is_none() {
            x0 = Some(state.base_pos_w_m.x);
        }
        let torques = controller
            .tick(DT_S, &state, &Command::walk_forward(0.1))
            .map_err(|e| e.to_string())?;
        dq = plant
            .step(&controller, &torques)
            .ok_or(format!("a foot went out of reach at {time_s:.2} s"))?;
        let z = plant.base_pos_w_m().z;
        let (roll, pitch, _) = plant.rot_w.euler_angles();
        (z_min, z_max) = (z.min(z_min), z.max(z_max));
        tilt = tilt.max(roll.abs()).max(pitch.abs());
    }
    let distance_m = plant.base_pos_w_m().x - x0.unwrap_or(0.0);
    Ok((distance_m, z_min, z_max, tilt))
}

fn main() -> Result<(), String> {
    let duration_s = 8.0;
    for gait in ["trot", "cdc"] {
        let (d, z_min, z_max, tilt) = walk(gait, duration_s)?;
        let expected_m = 0.1 * (duration_s - 1.5);
        println!(
            "gait={gait} distance_m={d:.3} expected_m={expected_m:.3} trunk_z_m={z_min:.3}..{z_max:.3} \
             max_tilt_rad={tilt:.4}"
        );
        if (d - expected_m).abs() > 0.25 * expected_m || z_min < 0.26 || z_max > 0.30 || tilt > 0.05
        {
            return Err(format!(
                "{gait}: the small robot did not walk level at 0.1 m/s"
            ));
        }
    }
    // A configuration that cannot carry the robot is refused, not run.
    let robot = small_robot();
    let mut weak = ControllerConfig::for_robot(&robot, ControllerProfile::Pacc);
    weak.gait = pacc_gait::GaitParams::trot();
    weak.mpc.forces.max_normal_n = 50.0;
    match Controller::new(robot, weak) {
        Err(e) => println!("refused as expected: {e}"),
        Ok(_) => return Err("a 50 N force cap was accepted for a 118 N trot".into()),
    }
    Ok(())
}
