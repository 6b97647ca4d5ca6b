//! Closed loop against a single-rigid-body plant, in pure Rust (`examples/srbd_plant`). The
//! payload hangs at the hook of an arm whose spring reference makes the encoder pose its
//! static equilibrium.
//!
//! This checks the plumbing of the whole loop (frames, signs, CoM offset, contact plan,
//! footholds, the wrench feed-forward), not the MuJoCo behaviour.

#[path = "../examples/srbd_plant/mod.rs"]
mod srbd_plant;

use pacc_gait::GaitParams;
use pacc_mpc::arm::ArmParams;
use pacc_mpc::{Command, Controller, ControllerConfig, RobotParams};
use srbd_plant::{Plant, DT_S};

/// The arm with its spring reference set so that `q` is the static pose holding `payload_kg`.
fn arm_holding(payload_kg: f64, q: &[f64; 3]) -> ArmParams {
    ArmParams::pacc_default().with_spring_ref_holding(payload_kg, q)
}

/// What a walk measured.
#[derive(Debug)]
struct Walk {
    /// Forward distance from one second after the gait start to the end, m.
    distance_m: f64,
    /// Lowest and highest trunk height, m.
    z_min_m: f64,
    z_max_m: f64,
    /// Largest |roll| or |pitch|, rad.
    tilt_max_rad: f64,
}

/// Walks `gait` at 0.1 m/s with a payload (and the wrench estimate fed to the MPC or not)
/// for `duration_s`. Err when the robot falls (a foot out of reach or the trunk below 0.2 m).
fn walk(
    gait: &str,
    payload_kg: f64,
    use_arm_wrench: bool,
    duration_s: f64,
) -> Result<Walk, String> {
    let arm_q = [0.0, 0.4, -0.3];
    let robot = RobotParams {
        arm: Some(arm_holding(payload_kg, &arm_q)),
        ..RobotParams::aliengo_with_arm()
    };
    let mut config = ControllerConfig {
        gait: GaitParams::from_name(gait).unwrap(),
        ..ControllerConfig::default()
    };
    config.arm_wrench.enabled = use_arm_wrench;
    let stand_time_s = config.stand_time_s;
    let mut controller = Controller::new(robot.clone(), config).unwrap();
    let mut plant = Plant::new(robot, payload_kg, arm_q);
    let mut dq = [0.0; 12];
    let ticks = (duration_s / DT_S) as usize;
    let (mut z_min_m, mut z_max_m, mut tilt_max_rad) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    let mut x_at_start = None;
    for tick in 0..ticks {
        let time_s = tick as f64 * DT_S;
        let state = plant.state(time_s, dq);
        if time_s >= stand_time_s + 1.0 && x_at_start.is_none() {
            x_at_start = Some(state.base_pos_w_m.x);
        }
        let torques = controller
            .tick(DT_S, &state, &Command::walk_forward(0.1))
            .unwrap();
        assert_eq!(controller.mpc_stats().failures, 0, "{gait}: MPC failures");
        dq = plant
            .step(&controller, &torques)
            .ok_or(format!("a foot went out of reach at {time_s} s"))?;
        let (roll, pitch, _) = plant.rot_w.euler_angles();
        let z = plant.base_pos_w_m().z;
        if z < 0.2 {
            return Err(format!("trunk at {z} m at {time_s} s"));
        }
        z_min_m = z_min_m.min(z);
        z_max_m = z_max_m.max(z);
        tilt_max_rad = tilt_max_rad.max(roll.abs()).max(pitch.abs());
    }
    let distance_m = plant.base_pos_w_m().x - x_at_start.unwrap();
    let walk = Walk {
        distance_m,
        z_min_m,
        z_max_m,
        tilt_max_rad,
    };
    eprintln!("{gait}, {payload_kg} kg, wrench used {use_arm_wrench}: {walk:?}");
    Ok(walk)
}

/// Walking at 0.1 m/s for `duration_s`: the distance after the first second of gait within
/// 25 %, the trunk within 1.5 cm of 0.35 m, level within 0.03 rad.
fn assert_walks_level(gait: &str, payload_kg: f64, duration_s: f64) {
    let w = walk(gait, payload_kg, true, duration_s)
        .unwrap_or_else(|e| panic!("{gait}, {payload_kg} kg: fell: {e}"));
    let expected_m = 0.1 * (duration_s - ControllerConfig::default().stand_time_s - 1.0);
    assert!(
        (w.distance_m - expected_m).abs() < 0.25 * expected_m,
        "{gait}: {w:?} vs {expected_m} m"
    );
    assert!(w.z_min_m > 0.335 && w.z_max_m < 0.365, "{gait}: {w:?}");
    assert!(w.tilt_max_rad < 0.03, "{gait}: {w:?}");
}

#[test]
fn crawls_with_a_light_payload_walk_forward_level() {
    assert_walks_level("bdc", 2.0, 9.5);
    assert_walks_level("cdc", 1.0, 6.0);
    assert_walks_level("cc", 2.0, 6.0);
}

#[test]
fn trot_with_payload_walks_forward_level() {
    assert_walks_level("trot", 2.0, 5.5);
}

#[test]
fn five_kg_needs_the_wrench_feedforward() {
    // Back-diagonal crawl with 5 kg at the hook: level with the estimate in the MPC, a fall
    // without it (the payload's moment, ~27 N m, is then an unmodelled disturbance).
    assert_walks_level("bdc", 5.0, 6.0);
    assert!(walk("bdc", 5.0, false, 6.0).is_err());
}
