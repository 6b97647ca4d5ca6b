//! Times `Controller::tick` at 500 Hz on a made-up standing state while the crawl runs
//! (open loop: the state does not move), with the arm holding a 2 kg payload.
//!
//! `cargo run --release -p pacc-mpc --example tick_timing` prints `key=value` lines: tick
//! times (all ticks, and those with / without an MPC solve) in microseconds.

use std::time::Instant;

use pacc_mpc::{Command, Controller, ControllerConfig, RobotParams, RobotState};

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut robot = RobotParams::aliengo_with_arm();
    // Spring reference so that q = (0, 0.3, -0.3) holds 2 kg at the hook.
    let q = [0.0, 0.3, -0.3];
    robot.arm = Some(pacc_mpc::arm::ArmParams::pacc_default().with_spring_ref_holding(2.0, &q));
    let mut state = RobotState::standing(&robot).ok_or("standing pose out of reach")?;
    state.arm_q_rad = q;
    let mut controller = Controller::new(robot, ControllerConfig::default())?;
    let dt_s = 0.002;
    let ticks = 10_000;
    let (mut with_solve, mut without_solve) =
        (Vec::with_capacity(ticks), Vec::with_capacity(ticks));
    for tick in 0..ticks {
        state.time_s = tick as f64 * dt_s;
        let start = Instant::now();
        controller.tick(dt_s, &state, &Command::walk_forward(0.1))?;
        let us = start.elapsed().as_secs_f64() * 1e6;
        if controller.telemetry().mpc_solved {
            with_solve.push(us);
        } else {
            without_solve.push(us);
        }
    }
    let mut all: Vec<f64> = with_solve.iter().chain(&without_solve).copied().collect();
    for v in [&mut all, &mut with_solve, &mut without_solve] {
        v.sort_by(f64::total_cmp);
    }
    println!("ticks={ticks}");
    println!("tick_us_median={:.1}", percentile(&all, 0.5));
    println!("tick_us_p99={:.1}", percentile(&all, 0.99));
    println!("tick_us_max={:.1}", all.last().copied().unwrap_or(f64::NAN));
    println!("solve_ticks={}", with_solve.len());
    println!("solve_tick_us_median={:.1}", percentile(&with_solve, 0.5));
    println!("solve_tick_us_p99={:.1}", percentile(&with_solve, 0.99));
    println!(
        "plain_tick_us_median={:.1}",
        percentile(&without_solve, 0.5)
    );
    println!("plain_tick_us_p99={:.1}", percentile(&without_solve, 0.99));
    println!("mpc_failures={}", controller.mpc_stats().failures);
    Ok(())
}
