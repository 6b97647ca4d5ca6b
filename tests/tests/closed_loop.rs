//! Headless closed-loop episodes through the same entry point as the CLI (`run_episode`), 20 s
//! each: the study's controller (profile `pacc`) in every gait x payload x arm configuration
//! (with the reference QP backend at 0 and 5 kg), and in the lab's executed crawl orders
//! without and with 5 kg; the `robust` profile and the `pacc_upstream` profile with a 0.04 m support margin in the
//! hardest conditions (5 kg); the `arm_aware` profile (the arm's motion and the hook force
//! predicted over the MPC's horizon) in every gait at 0, 2 and 5 kg with both arms.
//!
//! Pass criteria per episode (after the start-up interval of 8 s: 1 s standing, the gait's
//! start and the arm's settling):
//! - no fall, no divergence, payload never on the floor, no controller error;
//! - mean forward velocity within [0.08, 0.12] m/s (command 0.1 m/s);
//! - |roll| and |pitch| below 0.15 rad;
//! - crawls: never fewer than three feet in contact for longer than a touchdown instant
//!   (`MAX_BELOW_THREE_S`).

use pacc_sim::episode::{run_episode, EpisodeOptions};
use pacc_sim::scenario::Scenario;
use pacc_sim::summary::{Outcome, RunSummary};

const DURATION_S: f64 = 20.0;
const TRANSIENT_S: f64 = 8.0;
/// Longest tolerated interval with fewer than three feet in contact in a crawl, s: a foot may
/// unload for a few steps around its neighbour's touchdown, never for a swing.
const MAX_BELOW_THREE_S: f64 = 0.05;

/// The `[controller]` table of the profile runs.
const PACC: &str = "profile = \"pacc\"";
const ROBUST: &str = "profile = \"robust\"";
/// The previous study profile (crawls at 0.5 Hz, 25 x 0.02 s) with the 0.04 m margin of the lab's
/// collaborative configuration. (`pacc` itself with 0.04 m lets the cross-diagonal crawl with
/// 5 kg and the damped arm fall: docs/controller.md.)
const UPSTREAM_MARGIN_0_04: &str = "profile = \"pacc_upstream\"\nsupport.margin_m = 0.04";
/// The study's controller with the reference QP backend.
const PACC_CLARABEL: &str = "profile = \"pacc\"\nmpc.backend = \"clarabel\"";
/// The study's controller with the arm-aware prediction.
const ARM_AWARE: &str = "profile = \"arm_aware\"";

fn run(gait: &str, payload_kg: f64, preset: &str, controller: &str) -> RunSummary {
    let text = format!(
        "name = \"{gait}_{payload_kg}kg_{preset}\"\ngait = \"{gait}\"\npayload_kg = {payload_kg}\n\
         duration_s = {DURATION_S}\ntransient_s = {TRANSIENT_S}\nseed = 3\n\
         [arm]\npreset = \"{preset}\"\n[controller]\n{controller}\n"
    );
    let s = Scenario::from_toml_str(&text, "closed_loop.rs").unwrap();
    run_episode(&s, EpisodeOptions::headless(&s)).unwrap()
}

fn check(gait: &str, payloads_kg: &[f64], controller: &str) {
    let mut failures = Vec::new();
    let mut table = String::new();
    for &payload_kg in payloads_kg {
        for preset in ["damped", "underdamped"] {
            let s = run(gait, payload_kg, preset, controller);
            let v = s.locomotion.mean_forward_velocity_mps.unwrap_or(f64::NAN);
            let roll = s.locomotion.max_abs_roll_rad.unwrap_or(f64::NAN);
            let pitch = s.locomotion.max_abs_pitch_rad.unwrap_or(f64::NAN);
            table += &format!(
                "{:<24} {:<16} v {v:.4} roll {roll:.3} pitch {pitch:.3} below3 {:.3} s margin mean {:?}\n",
                s.name,
                s.outcome.as_str(),
                s.locomotion.max_time_below_three_feet_s,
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
            if gait != "trot" && s.locomotion.max_time_below_three_feet_s > MAX_BELOW_THREE_S {
                why.push(format!(
                    "fewer than three feet for {:.3} s",
                    s.locomotion.max_time_below_three_feet_s
                ));
            }
            if !why.is_empty() {
                failures.push(format!("{}: {}", s.name, why.join(", ")));
            }
        }
    }
    println!("{table}");
    assert!(failures.is_empty(), "{}\n{table}", failures.join("\n"));
}

const ALL_PAYLOADS_KG: [f64; 4] = [0.0, 1.0, 2.0, 5.0];
/// The reference backend walks with the lightest and the heaviest payload (the two backends'
/// answers to the same QPs are compared on MuJoCo episodes in `pacc-sim`'s `qp_backends`).
const CLARABEL_PAYLOADS_KG: [f64; 2] = [0.0, 5.0];

#[test]
fn bdc_walks_with_every_payload_and_arm() {
    check("bdc", &ALL_PAYLOADS_KG, PACC);
}

#[test]
fn bdc_walks_with_0_and_5kg_and_both_arms_clarabel() {
    check("bdc", &CLARABEL_PAYLOADS_KG, PACC_CLARABEL);
}

#[test]
fn cdc_walks_with_every_payload_and_arm() {
    check("cdc", &ALL_PAYLOADS_KG, PACC);
}

#[test]
fn cdc_walks_with_0_and_5kg_and_both_arms_clarabel() {
    check("cdc", &CLARABEL_PAYLOADS_KG, PACC_CLARABEL);
}

#[test]
fn cc_walks_with_every_payload_and_arm() {
    check("cc", &ALL_PAYLOADS_KG, PACC);
}

#[test]
fn cc_walks_with_0_and_5kg_and_both_arms_clarabel() {
    check("cc", &CLARABEL_PAYLOADS_KG, PACC_CLARABEL);
}

#[test]
fn trot_walks_with_every_payload_and_arm() {
    check("trot", &ALL_PAYLOADS_KG, PACC);
}

#[test]
fn trot_walks_with_0_and_5kg_and_both_arms_clarabel() {
    check("trot", &CLARABEL_PAYLOADS_KG, PACC_CLARABEL);
}

#[test]
fn robust_profile_walks_every_gait_with_5kg() {
    for gait in ["bdc", "cdc", "cc", "trot"] {
        check(gait, &[5.0], ROBUST);
    }
}

#[test]
fn support_margin_0_04_walks_every_crawl_with_5kg() {
    for gait in ["bdc", "cdc", "cc"] {
        check(gait, &[5.0], UPSTREAM_MARGIN_0_04);
    }
}

/// The crawls in the orders the lab's gait generator executes, under the study's controller.
#[test]
fn lab_orders_walk_without_and_with_5kg() {
    for gait in ["bdc_lab", "cdc_lab", "cc_lab"] {
        check(gait, &[0.0, 5.0], PACC);
    }
}

const ARM_AWARE_PAYLOADS_KG: [f64; 3] = [0.0, 2.0, 5.0];

#[test]
fn arm_aware_bdc_walks_with_0_2_5kg_and_both_arms() {
    check("bdc", &ARM_AWARE_PAYLOADS_KG, ARM_AWARE);
}

#[test]
fn arm_aware_cdc_walks_with_0_2_5kg_and_both_arms() {
    check("cdc", &ARM_AWARE_PAYLOADS_KG, ARM_AWARE);
}

#[test]
fn arm_aware_cc_walks_with_0_2_5kg_and_both_arms() {
    check("cc", &ARM_AWARE_PAYLOADS_KG, ARM_AWARE);
}

#[test]
fn arm_aware_trot_walks_with_0_2_5kg_and_both_arms() {
    check("trot", &ARM_AWARE_PAYLOADS_KG, ARM_AWARE);
}
