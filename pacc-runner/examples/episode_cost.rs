//! Cost of a closed-loop episode against the physics floor, measured in the same process.
//!
//! For each gait (default: all four): a 60 s episode at 2 kg with the damped arm and no MCAP
//! log (`episode_s`, the episode loop's wall time), then the same scene stepped with zero
//! joint torques for the same number of physics steps (`physics_s`). `ratio` =
//! `episode_s / physics_s`; the MPC solve-time median and 99th percentile come from the run's
//! summary. One line of `key=value` pairs per gait:
//!
//! ```text
//! cargo run --release -p pacc-runner --example episode_cost -- [--duration S] [gait...]
//! ```

use pacc_runner::episode::{resolve_scene, run_episode, EpisodeOptions};
use pacc_runner::noise::Rng;
use pacc_runner::plant::{configured_model, Plant};
use pacc_runner::scenario::{Scenario, GAIT_NAMES};
use std::sync::Arc;
use std::time::Instant;

/// Wall time of `steps` physics steps of the scenario's scene with zero joint torques, s.
fn physics_floor_s(scenario: &Scenario, steps: u64) -> Result<f64, String> {
    let scene = resolve_scene(&scenario.sim.scene);
    let model = Arc::new(configured_model(&scene, scenario).map_err(|e| e.to_string())?);
    let mut rng = Rng::new(scenario.seed);
    let mut plant = Plant::new(model, &scenario.noise, &mut rng).map_err(|e| e.to_string())?;
    let zero = [0.0; 12];
    let started = Instant::now();
    for _ in 0..steps {
        plant.apply_torques(&zero);
        plant.step().map_err(|e| e.to_string())?;
    }
    Ok(started.elapsed().as_secs_f64())
}

fn main() -> Result<(), String> {
    let mut duration_s: f64 = 60.0;
    let mut gaits = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--duration" {
            let v = args.next().ok_or("--duration needs a value in s")?;
            duration_s = v
                .parse()
                .map_err(|_| format!("--duration {v}: not a number"))?;
        } else {
            gaits.push(a);
        }
    }
    if gaits.is_empty() {
        gaits = GAIT_NAMES.iter().map(|g| g.to_string()).collect();
    }
    let fmt = |v: Option<f64>| v.map_or("nan".to_string(), |x| format!("{x:.1}"));
    for gait in &gaits {
        let text = format!(
            "name = \"cost_{gait}\"\ngait = \"{gait}\"\npayload_kg = 2.0\nduration_s = \
             {duration_s}\ntransient_s = {}\nseed = 1\n[output]\nmcap = false\n",
            (0.5 * duration_s).min(10.0)
        );
        let scenario = Scenario::from_toml_str(&text, "episode_cost").map_err(|e| e.to_string())?;
        let summary = run_episode(&scenario, EpisodeOptions::headless(&scenario))
            .map_err(|e| e.to_string())?;
        let physics_s = physics_floor_s(&scenario, summary.steps)?;
        println!(
            "gait={gait} outcome={} sim_s={:.1} steps={} episode_s={:.3} physics_s={:.3} \
             ratio={:.2} mpc_solves={} mpc_solve_us_median={} mpc_solve_us_p99={}",
            summary.outcome.as_str(),
            summary.sim_time_s,
            summary.steps,
            summary.wall_time_s,
            physics_s,
            summary.wall_time_s / physics_s,
            summary.mpc_solves,
            fmt(summary.mpc_solve_us_median),
            fmt(summary.mpc_solve_us_p99),
        );
    }
    Ok(())
}
