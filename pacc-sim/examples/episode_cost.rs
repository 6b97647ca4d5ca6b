//! Cost of a closed-loop episode against the physics floor, measured in the same process.
//!
//! For each gait (default: all four): a 60 s episode at 2 kg with the damped arm and no MCAP
//! log (`episode_s`, the episode loop's wall time), then the physics floor: the same scene
//! driven by the episode's own recorded joint torques, step by step (`physics_s`). MuJoCo is
//! deterministic, so the replay repeats the episode's motion, contacts and step count
//! exactly: `replay_base_diff_m` (the distance between the trunk's final positions, expected
//! 0) checks it. `ratio` = `episode_s / physics_s`, the cost of everything above the physics
//! (controller, MPC, metrics); the MPC solve-time median and 99th percentile come from the
//! run's summary. `--backend NAME` picks the MPC's QP backend (default: the controller's),
//! `--profile NAME` the controller profile (default `pacc`, the scenarios' default).
//! One line of `key=value` pairs per gait:
//!
//! ```text
//! cargo run --release -p pacc-sim --example episode_cost -- [--duration S] [--backend NAME] [--profile NAME] [gait...]
//! ```

use nalgebra::Vector3;
use pacc_mpc::mpc::QpBackend;
use pacc_mpc::ControllerConfig;
use pacc_sim::episode::{resolve_scene, run_episode_with, EpisodeHooks, EpisodeOptions};
use pacc_sim::plant::{configured_model, Plant};
use pacc_sim::scenario::{GaitName, Scenario};
use std::sync::Arc;
use std::time::Instant;

/// Wall time of the scenario's scene stepped with the recorded joint torques (one entry per
/// physics step), s, and the trunk's final position, m.
fn physics_floor_s(
    scenario: &Scenario,
    torques: &[[f64; 12]],
) -> Result<(f64, Vector3<f64>), String> {
    let scene = resolve_scene(&scenario.sim.scene);
    let model = Arc::new(configured_model(&scene, scenario).map_err(|e| e.to_string())?);
    let mut plant = Plant::new(model, &scenario.noise, scenario.seed, scenario.arm.start)
        .map_err(|e| e.to_string())?;
    let started = Instant::now();
    for tau in torques {
        plant.apply_torques(tau);
        plant.step().map_err(|e| e.to_string())?;
    }
    let elapsed_s = started.elapsed().as_secs_f64();
    Ok((elapsed_s, plant.base_pose_w().0))
}

fn main() -> Result<(), String> {
    let mut duration_s: f64 = 60.0;
    let mut gaits = Vec::new();
    let mut backend: Option<QpBackend> = None;
    let mut profile = "pacc".to_string();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--backend" {
            let v = args
                .next()
                .ok_or("--backend needs a name (clarabel, riccati)")?;
            backend = Some(QpBackend::from_name(&v).map_err(|e| e.to_string())?);
        } else if a == "--profile" {
            profile = args.next().ok_or("--profile needs a name (pacc, robust)")?;
        } else if a == "--duration" {
            let v = args.next().ok_or("--duration needs a value in s")?;
            duration_s = v
                .parse()
                .map_err(|_| format!("--duration {v}: not a number"))?;
        } else {
            gaits.push(a);
        }
    }
    if gaits.is_empty() {
        gaits = GaitName::ALL.iter().map(|g| g.to_string()).collect();
    }
    let fmt = |v: Option<f64>| v.map_or("nan".to_string(), |x| format!("{x:.1}"));
    for gait in &gaits {
        let text = format!(
            "name = \"cost_{gait}\"\ngait = \"{gait}\"\npayload_kg = 2.0\nduration_s = \
             {duration_s}\ntransient_s = {}\nseed = 1\n[output]\nmcap = false\n\
             [controller]\nprofile = \"{profile}\"\n",
            (0.5 * duration_s).min(10.0)
        );
        let scenario = Scenario::from_toml_str(&text, "episode_cost").map_err(|e| e.to_string())?;
        let mut torques: Vec<[f64; 12]> =
            Vec::with_capacity((duration_s / scenario.sim.timestep_s) as usize + 1);
        let mut final_base_w = Vector3::zeros();
        let mut record = |tau: &[f64; 12], plant: &Plant| {
            torques.push(*tau);
            final_base_w = plant.base_pose_w().0;
        };
        let configure = |c: &mut ControllerConfig| {
            if let Some(b) = backend {
                c.mpc.backend = b;
            }
        };
        let hooks = EpisodeHooks {
            configure: Some(&configure),
            after_mpc_solve: None,
            after_step: Some(&mut record),
        };
        let summary = run_episode_with(&scenario, EpisodeOptions::headless(&scenario), hooks)
            .map_err(|e| e.to_string())?;
        let (physics_s, replay_base_w) = physics_floor_s(&scenario, &torques)?;
        let backend_name = backend
            .unwrap_or(ControllerConfig::default().mpc.backend)
            .name();
        println!(
            "gait={gait} backend={backend_name} outcome={} sim_s={:.1} steps={} episode_s={:.3} \
             physics_s={:.3} ratio={:.2} replay_base_diff_m={:.1e} mpc_solves={} \
             mpc_solve_us_median={} mpc_solve_us_p99={}",
            summary.outcome.as_str(),
            summary.sim_time_s,
            summary.steps,
            summary.wall_time_s,
            physics_s,
            summary.wall_time_s / physics_s,
            (replay_base_w - final_base_w).norm(),
            summary.mpc_solves,
            fmt(summary.mpc_solve_us_median),
            fmt(summary.mpc_solve_us_p99),
        );
    }
    Ok(())
}
