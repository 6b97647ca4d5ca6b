//! Disturbance events in closed loop: a push, a hook impulse, a payload drop and a mis-known
//! payload, each checked against the physics it must show.

use pacc_metrics::{zmp_on_ground, ZmpConfig, ZmpInput};
use pacc_sim::episode::{Episode, EpisodeOptions};
use pacc_sim::scenario::{NoiseSpec, Scenario};
use pacc_sim::summary::Outcome;

fn scenario(extra: &str) -> Scenario {
    let text = format!(
        "gait = \"cdc\"\npayload_kg = 2.0\nduration_s = 5.0\ntransient_s = 1.0\nseed = 3\n{extra}"
    );
    let mut s = Scenario::from_toml_str(&text, "events.toml").unwrap();
    s.noise = NoiseSpec::none();
    s
}

/// Ends the episode, which must have completed.
fn finish_completed(episode: Episode<'_>) -> pacc_sim::summary::RunSummary {
    let summary = episode.finish();
    assert_eq!(
        summary.outcome,
        Outcome::Completed,
        "{}",
        summary.outcome_detail
    );
    summary
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// During a sideways push (50 N for 0.2 s) the ZMP agrees with the centre of pressure of the feet's contact
/// forces only when the push is in its moment balance; the push moves the CoP towards the
/// pushed side's feet by about F h / (m g).
#[test]
fn a_push_enters_the_zmp_as_the_centre_of_pressure_shows() {
    let s = scenario(
        "[[events]]\nkind = \"push\"\nstart_s = 3.0\nduration_s = 0.2\nforce_w_n = [0.0, 50.0, 0.0]\nafter_s = 1.5\n",
    );
    let mut episode = Episode::new(&s, EpisodeOptions::headless(&s), &|_| {}).unwrap();
    let (mut with, mut without, mut n) = (0.0, 0.0, 0);
    let mut quiet = (0.0, 0);
    while episode.step().is_none() {
        let record = *episode.record().unwrap();
        let mass_kg = episode.plant().robot_mass_kg();
        let t = record.time_s;
        let (Some(zmp), Some(cop)) = (record.zmp_w_m, record.cop_w_m) else {
            continue;
        };
        if (3.02..3.2).contains(&t) {
            assert!((record.push_force_w_n[1] - 50.0).abs() < 1e-12, "{t}");
            let unpushed = ZmpInput {
                push_force_w_n: [0.0; 3],
                ..record.zmp_input(mass_kg)
            };
            let blind = zmp_on_ground(&unpushed, &ZmpConfig::default())
                .unwrap()
                .xy_w()
                .unwrap();
            with += distance(zmp, cop);
            without += distance(blind, cop);
            n += 1;
        } else if (2.0..2.9).contains(&t) {
            assert_eq!(record.push_force_w_n, [0.0; 3]);
            quiet.0 += distance(zmp, cop);
            quiet.1 += 1;
        }
    }
    let (with, without, quiet) = (
        with / n as f64,
        without / n as f64,
        quiet.0 / quiet.1 as f64,
    );
    // The push's moment, 50 N at the trunk's CoM (about 0.36 m up) over about 245 N of load.
    assert!(
        without > 0.05,
        "ZMP without the push: {without} m from the CoP"
    );
    assert!(
        with < 0.5 * quiet + 0.02,
        "ZMP with the push: {with} m (walking: {quiet} m)"
    );
    let summary = finish_completed(episode);
    let event = &summary.events[0];
    assert_eq!(event.kind, "push");
    assert!(event.metrics.samples > 800, "{:?}", event.metrics);
    let peak = event.metrics.arm_peak_excursion_rad.unwrap();
    assert!(
        peak[0] > 0.02,
        "the arm's yaw swings with the trunk: {peak:?}"
    );
    assert!(event.metrics.recovery_time_s.is_some());
}

/// A payload dropped at 2 s: from then on the model carries no payload, and the hook force on
/// the robot dies out (the arm's own links are on the robot's side of the sensor).
#[test]
fn a_dropped_payload_leaves_the_hook_unloaded() {
    let s = scenario(
        "[[events]]\nkind = \"payload_mass\"\nstart_s = 2.0\npayload_kg = 0.0\nafter_s = 2.0\n",
    );
    let mut episode = Episode::new(&s, EpisodeOptions::headless(&s), &|_| {}).unwrap();
    let mut before_n = 0.0;
    while episode.step().is_none() {
        let t = *episode.record().unwrap();
        if (1.9..2.0).contains(&t.time_s) {
            assert_eq!(t.payload_mass_kg, 2.0);
            before_n = -t.hook_force_w_n[2];
        }
        if t.time_s > 2.01 {
            assert_eq!(t.payload_mass_kg, 0.0);
            assert!(t.hook_force_w_n.iter().all(|f| f.abs() < 1e-6), "{t:?}");
        }
    }
    assert!(
        (before_n - 2.0 * 9.81).abs() < 3.0,
        "hook force before: {before_n} N"
    );
    let summary = finish_completed(episode);
    // The arm springs up when its load goes: its pitch joints move far from their mean.
    let peak = summary.events[0].metrics.arm_peak_excursion_rad.unwrap();
    assert!(peak[1] > 0.1, "{peak:?}");
}

/// An impulse at the hook reaches the robot through the hook force sensor (the payload is
/// between the impulse and the robot) and swings the arm.
#[test]
fn a_hook_impulse_swings_the_arm() {
    let s = scenario(
        "[arm]\npreset = \"underdamped\"\n[[events]]\nkind = \"hook_impulse\"\nstart_s = 2.5\n\
         duration_s = 0.02\nimpulse_w_ns = [0.0, 0.8, 0.0]\nafter_s = 2.0\n",
    );
    let mut episode = Episode::new(&s, EpisodeOptions::headless(&s), &|_| {}).unwrap();
    let mut peak_lateral_n: f64 = 0.0;
    while episode.step().is_none() {
        let t = *episode.record().unwrap();
        if (2.5..2.52).contains(&t.time_s) {
            peak_lateral_n = peak_lateral_n.max(t.hook_force_w_n[1]);
        }
    }
    // 0.8 N s over 0.02 s is 40 N on the payload; part of it accelerates the payload itself.
    assert!(
        peak_lateral_n > 5.0,
        "lateral hook force {peak_lateral_n} N"
    );
    let summary = episode.finish();
    let m = &summary.events[0].metrics;
    assert!(m.arm_peak_excursion_rad.unwrap()[0] > 0.05, "{m:?}");
}

/// `arm_wrench.payload_offset_kg`: the force the MPC uses is the estimate plus the weight of
/// the offset, the true payload unchanged.
#[test]
fn a_mis_known_payload_shifts_the_controllers_force_by_its_weight() {
    let s = scenario("[controller.arm_wrench]\npayload_offset_kg = 1.5\n");
    let mut episode = Episode::new(&s, EpisodeOptions::headless(&s), &|_| {}).unwrap();
    for _ in 0..1000 {
        assert!(episode.step().is_none());
    }
    let tel = episode.controller().telemetry();
    let shift_n = tel.hook_force_filtered_w_n.z - tel.wrench.hook_force_w_n.z;
    assert!(
        (shift_n + 1.5 * pacc_mpc::GRAVITY_MPS2).abs() < 1e-9,
        "{shift_n}"
    );
    assert_eq!(episode.record().unwrap().payload_mass_kg, 2.0);
}

#[test]
fn event_tables_are_validated_by_name() {
    let err = |extra: &str| {
        let text = format!(
            "gait = \"cdc\"\npayload_kg = 2.0\nduration_s = 5.0\ntransient_s = 1.0\n{extra}"
        );
        Scenario::from_toml_str(&text, "events.toml").unwrap_err()
    };
    let e = err("[[events]]\nkind = \"shove\"\nstart_s = 1.0\n");
    assert_eq!(e.key, "events[0].kind", "{e}");
    assert!(e.message.contains("push"), "{e}");
    let e = err("[[events]]\nkind = \"push\"\nstart_s = 1.0\nduration_s = 0.1\n");
    assert!(e.to_string().contains("force_w_n"), "{e}");
    let e = err(
        "[[events]]\nkind = \"push\"\nstart_s = 9.0\nduration_s = 0.1\nforce_w_n = [1.0, 0.0, 0.0]\n",
    );
    assert_eq!(e.key, "events[0].start_s", "{e}");
    let e = err(
        "[[events]]\nkind = \"payload_mass\"\nstart_s = 1.0\npayload_kg = 1.0\nforce_w_n = [1.0, 0.0, 0.0]\n",
    );
    assert!(e.to_string().contains("force_w_n"), "{e}");
    let e = err("[controller.arm_wrench]\npayload_offset_kg = 11.0\n");
    assert_eq!(e.key, "controller.arm_wrench.payload_offset_kg", "{e}");
}

/// The shipped example: a push during a 2 kg UD crawl, measured for 10 s after it.
#[test]
fn the_shipped_push_example_is_a_push_during_a_ud_crawl() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/push_cdc_2kg_ud.toml");
    let s = Scenario::from_file(&path).unwrap();
    assert_eq!(s.arm.preset, pacc_sim::scenario::ArmPreset::Underdamped);
    assert_eq!(s.payload_kg, 2.0);
    assert_eq!(s.events.len(), 1);
    assert_eq!(s.events[0].kind_name(), "push");
    let t = s.events[0].times();
    assert!(
        t.start_s >= s.transient_s && t.window_end_s() <= s.duration_s,
        "{t:?}"
    );
}
