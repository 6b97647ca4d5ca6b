//! The controller's `[controller]` table changed between the steps of a MuJoCo episode: the new
//! settings take effect, the summary records them, and a refused table changes nothing.

use pacc_sim::episode::{Episode, EpisodeOptions};
use pacc_sim::scenario::Scenario;
use pacc_sim::summary::Outcome;

#[test]
fn controller_table_changes_between_steps() {
    let scenario = Scenario::from_toml_str(
        "gait = \"trot\"\npayload_kg = 1\nduration_s = 2.0\ntransient_s = 1.0\n",
        "t.toml",
    )
    .unwrap();
    let mut episode =
        Episode::new(&scenario, EpisodeOptions::headless(&scenario), &|_| {}).unwrap();
    for _ in 0..300 {
        assert!(episode.step().is_none());
    }
    let mut table = episode.scenario().controller.clone();
    table.swing.height_m = Some(0.09);
    table.mpc.horizon_steps = Some(15);
    episode.reconfigure_controller(&table).unwrap();
    assert_eq!(episode.controller().config().swing.height_m, 0.09);
    assert_eq!(episode.controller().config().mpc.horizon_steps, 15);
    assert_eq!(episode.controller_settings().mpc.horizon_steps, Some(15));

    let mut bad = table.clone();
    bad.support.margin_m = Some(0.5);
    let err = episode
        .reconfigure_controller(&bad)
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("controller.support.margin_m: "), "{err}");
    let mut gait = table.clone();
    gait.gait.frequency_hz = Some(1.0);
    let err = episode
        .reconfigure_controller(&gait)
        .unwrap_err()
        .to_string();
    assert!(err.contains("`gait` cannot change"), "{err}");
    assert_eq!(episode.controller().config().mpc.horizon_steps, 15);

    while episode.step().is_none() {}
    let summary = episode.finish();
    assert_eq!(
        summary.outcome,
        Outcome::Completed,
        "{}",
        summary.outcome_detail
    );
    assert_eq!(summary.controller_config.swing.height_m, Some(0.09));
    assert!(summary.mpc_solves > 150, "{}", summary.mpc_solves);
}

/// A changed table keeps the arm-aware profile's arm model (made again from the scene for the
/// payload the new table believes), and a table naming another profile drops it.
#[test]
fn arm_aware_keeps_its_arm_model_through_a_change() {
    let scenario = Scenario::from_toml_str(
        "gait = \"bdc\"\npayload_kg = 2\nduration_s = 1.0\ntransient_s = 0.5\n\
         [controller]\nprofile = \"arm_aware\"\n",
        "t.toml",
    )
    .unwrap();
    let mut episode =
        Episode::new(&scenario, EpisodeOptions::headless(&scenario), &|_| {}).unwrap();
    for _ in 0..100 {
        assert!(episode.step().is_none());
    }
    let mass = |e: &Episode| {
        e.controller()
            .config()
            .mpc
            .arm_prediction
            .as_ref()
            .map(|a| a.payload_mass_kg)
    };
    assert!((mass(&episode).unwrap() - 2.0).abs() < 1e-9);
    let mut table = episode.scenario().controller.clone();
    table.support.margin_m = Some(0.03);
    table.arm_wrench.payload_offset_kg = Some(1.0);
    episode.reconfigure_controller(&table).unwrap();
    assert!((mass(&episode).unwrap() - 3.0).abs() < 1e-9);
    let mut pacc = table.clone();
    pacc.profile = pacc_mpc::ControllerProfile::Pacc;
    episode.reconfigure_controller(&pacc).unwrap();
    assert_eq!(mass(&episode), None);
    while episode.step().is_none() {}
    assert_eq!(episode.finish().outcome, Outcome::Completed);
}
