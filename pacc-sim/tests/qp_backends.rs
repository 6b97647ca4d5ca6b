//! The MPC's QP backends give the same answers on the QPs of real MuJoCo episodes.
//!
//! Twelve short closed-loop episodes (the study text's four gaits x the three horizons:
//! 10 x 0.05 s at 50 Hz, 12 x 0.02 s and 20 x 0.04 s at 100 Hz; 0 and 5 kg, both arm presets
//! and the support constraint on and off alternate so that every gait sees both of each). The
//! 20-step episodes run the `pacc` profile (dynamic-ZMP support rows, three-foot phases), the others
//! the `robust` profile (static-ZMP rows). The controller runs
//! with the default backend at a tight tolerance; after every fourth MPC solve the same QP
//! is solved again with every backend ([`pacc_mpc::Controller::compare_mpc_backends`]):
//! planned forces within 0.05 N of Clarabel's and objectives within 1e-6 (relative), see
//! [`BackendComparison::verdict`]. Four more episodes run the `arm_aware` profile (the arm's
//! states in the MPC) in the four gaits.

use pacc_mpc::mpc::{BackendComparison, BackendVerdict, SupportMode};
use pacc_sim::episode::{run_episode_with, EpisodeHooks, EpisodeOptions};
use pacc_sim::scenario::{GaitName, Scenario};
use pacc_sim::summary::Outcome;

const DURATION_S: f64 = 3.0;
const TIGHT_TOL: f64 = 1e-10;
const COMPARE_EVERY: u64 = 4;
// 2e-4 of a stance foot's 250 N: a tight-tolerance Riccati solve that stops `AlmostSolved`
// on the elliptic-cone scene's QPs lands within 0.03 N of Clarabel's forces.
const FORCE_TOL_N: f64 = 0.05;
const OBJECTIVE_REL_TOL: f64 = 1e-6;
const REFERENCE_VIOLATION_MAX: f64 = 1e-8;

/// (steps, dt_s, MPC rate Hz).
const HORIZONS: [(usize, f64, f64); 3] = [(10, 0.05, 50.0), (12, 0.02, 100.0), (20, 0.04, 100.0)];

#[test]
fn backends_agree_on_mujoco_episodes() {
    let mut table = String::new();
    let mut failures = Vec::new();
    let text_gaits = GaitName::ALL.into_iter().filter(|g| !g.is_lab_order());
    for (g, gait) in text_gaits.enumerate() {
        for (h, &(steps, dt_s, rate_hz)) in HORIZONS.iter().enumerate() {
            // The 12-step horizon (0.24 s) is shorter than a crawl swing: its crawls carry no
            // payload (with 5 kg they fall within the 3 s).
            let payload_kg = if steps == 12 && gait.is_crawl() {
                0.0
            } else {
                [0.0, 5.0][(g + h) % 2]
            };
            let preset = ["damped", "underdamped"][(h + g / 2) % 2];
            // The robust profile's static rows never meet 5 kg (a combination it does not walk).
            let support = [Some(0.02), None][(h / 2 + g + h) % 2];
            let support_label = if support.is_some() { "on" } else { "off" };
            // The pacc profile (dynamic-ZMP support rows) at its own horizon; the robust one
            // (static-ZMP rows) at the shorter horizons, which the pacc weights do not walk
            // with 5 kg.
            let profile = if steps == 20 { "pacc" } else { "robust" };
            let name =
                format!("{gait}_{payload_kg}kg_{preset}_{steps}x{dt_s}_support_{support_label}");
            let text = format!(
                "name = \"{name}\"\ngait = \"{gait}\"\npayload_kg = {payload_kg}\n\
                 duration_s = {DURATION_S}\ntransient_s = 1.0\nseed = 5\n\
                 [arm]\npreset = \"{preset}\"\n[controller]\nprofile = \"{profile}\"\n\
                 mpc_rate_hz = {rate_hz}\n"
            );
            let (row, mut errs) = compare_on_episode(&name, &text, steps, dt_s, support);
            table += &row;
            failures.append(&mut errs);
        }
    }
    println!("{table}");
    assert!(failures.is_empty(), "{}\n{table}", failures.join("\n"));
}

/// Runs one episode of `text` with the MPC at `steps` x `dt_s` and `support`, comparing the
/// backends on every fourth QP: the table row and the failures.
fn compare_on_episode(
    name: &str,
    text: &str,
    steps: usize,
    dt_s: f64,
    support: Option<f64>,
) -> (String, Vec<String>) {
    let mut failures = Vec::new();
    let scenario = Scenario::from_toml_str(text, "qp_backends.rs").unwrap();
    let configure = |c: &mut pacc_mpc::ControllerConfig| {
        c.mpc.horizon_steps = steps;
        c.mpc.step_s = dt_s;
        // The profile's ZMP (the static one where the profile has none) with this margin.
        let s = &mut c.mpc.support;
        s.mode = match (support, s.mode) {
            (None, _) => SupportMode::Off,
            (Some(_), SupportMode::Off) => SupportMode::Static,
            (Some(_), on) => on,
        };
        s.margin_m = support.unwrap_or(s.margin_m);
        c.mpc.tolerance = TIGHT_TOL;
    };
    let (mut solves, mut compared, mut inaccurate) = (0u64, 0usize, 0usize);
    let (mut worst_force, mut worst_obj) = (0.0f64, 0.0f64);
    let mut disagreements = Vec::new();
    let mut compare = |c: &mut pacc_mpc::Controller| {
        solves += 1;
        if solves % COMPARE_EVERY != 0 {
            return;
        }
        let cmp: BackendComparison = c.compare_mpc_backends();
        compared += 1;
        worst_obj = worst_obj.max(cmp.objective_rel_diff());
        match cmp.verdict(FORCE_TOL_N, OBJECTIVE_REL_TOL, REFERENCE_VIOLATION_MAX) {
            BackendVerdict::Agree => worst_force = worst_force.max(cmp.max_force_diff_n),
            BackendVerdict::ReferenceInaccurate => inaccurate += 1,
            BackendVerdict::Disagree(why) => disagreements.push(format!("solve {solves}: {why}")),
        }
    };
    let hooks = EpisodeHooks {
        configure: Some(&configure),
        after_mpc_solve: Some(&mut compare),
        after_step: None,
    };
    let summary = run_episode_with(&scenario, EpisodeOptions::headless(&scenario), hooks).unwrap();
    let row = format!(
        "{name:<58} {:<10} {compared:>4} QPs, max force diff {worst_force:.2e} N, \
                 max objective diff {worst_obj:.2e}, {inaccurate} without accurate reference\n",
        summary.outcome.as_str()
    );
    if summary.outcome != Outcome::Completed {
        failures.push(format!("{name}: {}", summary.outcome.as_str()));
    }
    if compared < 20 || inaccurate * 10 > compared {
        failures.push(format!(
            "{name}: {compared} QPs compared, {inaccurate} without an accurate reference"
        ));
    }
    failures.extend(
        disagreements
            .into_iter()
            .take(3)
            .map(|d| format!("{name}: {d}")),
    );
    (row, failures)
}

/// The arm-aware profile's QPs (18 states per stage, dense dynamics and support rows): the four
/// gaits at the profile's own horizon, 2 and 5 kg, both arms, support rows on.
#[test]
fn backends_agree_on_arm_aware_mujoco_episodes() {
    let mut table = String::new();
    let mut failures = Vec::new();
    let text_gaits = GaitName::ALL.into_iter().filter(|g| !g.is_lab_order());
    for (g, gait) in text_gaits.enumerate() {
        let payload_kg = [2.0, 5.0][g % 2];
        let preset = ["damped", "underdamped"][(g / 2) % 2];
        let name = format!("arm_aware_{gait}_{payload_kg}kg_{preset}");
        let text = format!(
            "name = \"{name}\"\ngait = \"{gait}\"\npayload_kg = {payload_kg}\n\
             duration_s = {DURATION_S}\ntransient_s = 1.0\nseed = 5\n\
             [arm]\npreset = \"{preset}\"\n[controller]\nprofile = \"arm_aware\"\n"
        );
        let (row, mut errs) = compare_on_episode(&name, &text, 20, 0.04, Some(0.02));
        table += &row;
        failures.append(&mut errs);
    }
    println!("{table}");
    assert!(failures.is_empty(), "{}\n{table}", failures.join("\n"));
}
