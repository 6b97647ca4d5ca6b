//! Headless closed-loop episodes: every gait x every payload x both arm configurations, 20 s
//! each, through the same entry point as the CLI (`run_episode`), with each of the MPC's QP
//! backends.
//!
//! Pass criteria per episode (after the start-up interval of 8 s: 1 s standing, the gait's
//! start and the arm's settling):
//! - no fall, no divergence, payload never on the floor, no controller error;
//! - mean forward velocity within [0.08, 0.12] m/s (command 0.1 m/s);
//! - |roll| and |pitch| below 0.15 rad;
//! - crawls: never fewer than three feet in contact for longer than a touchdown instant
//!   (`MAX_BELOW_THREE_S`).

use pacc_mpc::mpc::QpBackend;
use pacc_mpc::ControllerConfig;
use pacc_runner::episode::{run_episode_with, EpisodeHooks, EpisodeOptions};
use pacc_runner::scenario::Scenario;
use pacc_runner::summary::{Outcome, RunSummary};

const DURATION_S: f64 = 20.0;
const TRANSIENT_S: f64 = 8.0;
/// Longest tolerated interval with fewer than three feet in contact in a crawl, s: a foot may
/// unload for a few steps around its neighbour's touchdown, never for a swing.
const MAX_BELOW_THREE_S: f64 = 0.05;

fn run(gait: &str, payload_kg: f64, preset: &str, backend: QpBackend) -> RunSummary {
    let text = format!(
        "name = \"{gait}_{payload_kg}kg_{preset}\"\ngait = \"{gait}\"\npayload_kg = {payload_kg}\n\
         duration_s = {DURATION_S}\ntransient_s = {TRANSIENT_S}\nseed = 3\n\
         [arm]\npreset = \"{preset}\"\n"
    );
    let s = Scenario::from_toml_str(&text, "closed_loop.rs").unwrap();
    let configure = |c: &mut ControllerConfig| c.mpc.backend = backend;
    let hooks = EpisodeHooks {
        configure: Some(&configure),
        ..EpisodeHooks::default()
    };
    run_episode_with(&s, EpisodeOptions::headless(&s), hooks).unwrap()
}

fn check(gait: &str, backend: QpBackend) {
    let mut failures = Vec::new();
    let mut table = String::new();
    for payload_kg in [0.0, 1.0, 2.0, 5.0] {
        for preset in ["damped", "underdamped"] {
            let s = run(gait, payload_kg, preset, backend);
            let v = s.mean_forward_velocity_mps.unwrap_or(f64::NAN);
            let roll = s.max_abs_roll_rad.unwrap_or(f64::NAN);
            let pitch = s.max_abs_pitch_rad.unwrap_or(f64::NAN);
            table += &format!(
                "{:<24} {:<16} v {v:.4} roll {roll:.3} pitch {pitch:.3} below3 {:.3} s margin mean {:?}\n",
                s.name,
                s.outcome.as_str(),
                s.max_time_below_three_feet_s,
                s.metrics.zmp_margin_mean_m
            );
            let mut why = Vec::new();
            if s.outcome != Outcome::Completed {
                why.push(format!("{} ({})", s.outcome.as_str(), s.outcome_detail));
            }
            if !(0.08..=0.12).contains(&v) {
                why.push(format!("mean forward velocity {v:.4} m/s"));
            }
            if !(roll < 0.15 && pitch < 0.15) {
                why.push(format!("roll {roll:.3} / pitch {pitch:.3} rad"));
            }
            if gait != "trot" && s.max_time_below_three_feet_s > MAX_BELOW_THREE_S {
                why.push(format!(
                    "fewer than three feet for {:.3} s",
                    s.max_time_below_three_feet_s
                ));
            }
            if !why.is_empty() {
                failures.push(format!("{}: {}", s.name, why.join(", ")));
            }
        }
    }
    println!("backend {}\n{table}", backend.name());
    assert!(
        failures.is_empty(),
        "backend {}: {}\n{table}",
        backend.name(),
        failures.join("\n")
    );
}

#[test]
fn bdc_walks_with_every_payload_and_arm_clarabel() {
    check("bdc", QpBackend::Clarabel);
}

#[test]
fn bdc_walks_with_every_payload_and_arm_riccati() {
    check("bdc", QpBackend::Riccati);
}

#[test]
fn cdc_walks_with_every_payload_and_arm_clarabel() {
    check("cdc", QpBackend::Clarabel);
}

#[test]
fn cdc_walks_with_every_payload_and_arm_riccati() {
    check("cdc", QpBackend::Riccati);
}

#[test]
fn cc_walks_with_every_payload_and_arm_clarabel() {
    check("cc", QpBackend::Clarabel);
}

#[test]
fn cc_walks_with_every_payload_and_arm_riccati() {
    check("cc", QpBackend::Riccati);
}

#[test]
fn trot_walks_with_every_payload_and_arm_clarabel() {
    check("trot", QpBackend::Clarabel);
}

#[test]
fn trot_walks_with_every_payload_and_arm_riccati() {
    check("trot", QpBackend::Riccati);
}
