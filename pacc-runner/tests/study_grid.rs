//! Impedance grids: the shipped grid studies expand into their matrices, target axes are
//! converted into springs and dampers that give the arm's joints, linearised at their carrying
//! equilibrium, the targets back, and conversion problems name the key, the value and the range.

use pacc_runner::study::{ArmLevel, Study, StudyError};
use pacc_sim::arm_model::linearise_arm;
use pacc_sim::episode::resolve_scene;
use pacc_sim::plant::configured_model;
use pacc_sim::scenario::{ArmPreset, Scenario};
use std::collections::BTreeSet;
use std::path::Path;
use std::sync::Arc;

fn shipped(file: &str) -> Study {
    Study::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../scenarios")
            .join(file),
    )
    .unwrap()
}

fn err(text: &str) -> (String, String) {
    match Study::from_toml_str(text, "g.toml").unwrap_err() {
        StudyError::File { key, message, .. } => (key, message),
        e => panic!("unexpected {e}"),
    }
}

#[test]
fn the_shipped_grid_is_300_runs_of_custom_arms_beside_the_presets() {
    let study = shipped("impedance_grid.toml");
    // 4 gaits x 3 payloads x (D, UD and 25 grid points).
    assert_eq!(study.runs().len(), 4 * 3 * 27);
    assert_eq!(study.conditions().len(), 324);
    let (presets, runs): (Vec<_>, Vec<_>) = study
        .runs()
        .iter()
        .partition(|r| r.condition.arm.preset().is_some());
    assert_eq!(presets.len(), 24);
    assert_eq!(runs.len(), 4 * 3 * 25);
    let names: BTreeSet<&str> = runs.iter().map(|r| r.scenario.name.as_str()).collect();
    assert_eq!(names.len(), 300, "names are unique");
    for name in [
        "bdc_1kg_fr0.2_z0.01_r0",
        "cdc_2kg_fr1_z0.1_r0",
        "cc_5kg_fr2.24_z0.316_r0",
        "trot_5kg_fr5_z1_r0",
    ] {
        assert!(names.contains(name), "{name} missing");
    }
    let seeds: BTreeSet<u64> = runs.iter().map(|r| r.scenario.seed).collect();
    assert_eq!(seeds.len(), 300);
    let labels: BTreeSet<&str> = runs.iter().map(|r| r.condition.arm.label()).collect();
    assert_eq!(labels.len(), 25);
    for r in &runs {
        let s = &r.scenario;
        assert_eq!(s.arm.preset, ArmPreset::Custom);
        assert_eq!((s.duration_s, s.transient_s), (60.0, 10.0));
        assert_eq!(s.controller.profile, pacc_mpc::ControllerProfile::Pacc);
        let imp = s.arm_impedance();
        // Joint 2 keeps the payload rule and the damped preset's damper.
        let k2 = match s.payload_kg {
            1.0 => 5.0,
            2.0 => 10.0,
            _ => 25.0,
        };
        assert_eq!((imp.k_nm_per_rad[1], imp.d_nms_per_rad[1]), (k2, 1.5));
        assert_eq!(imp.k_nm_per_rad, r.condition.k_nm_per_rad);
        let g = r.condition.arm.grid_point().unwrap();
        let f = r.condition.stride_frequency_hz;
        assert_eq!(f, if s.gait == "trot" { 1.4 } else { 0.4 }); // pacc's crawl timing
        assert!([0.2, 0.447214, 1.0, 2.23607, 5.0].contains(&g.frequency_ratio(f).unwrap()));
        // Joint 3's gravity floor (about 0.95 Hz: a ratio of about 2.4 in the 0.4 Hz crawls,
        // 0.7 in the trot).
        let ratio = g.frequency_ratio(f).unwrap();
        let floor = if s.gait == "trot" { 0.7 } else { 2.3 };
        assert_eq!(r.condition.clamped_joints[2], ratio < floor, "{}", s.name);
        assert!(!r.condition.clamped_joints[0] && !r.condition.clamped_joints[1]);
    }
    assert_eq!(
        study.fingerprint(),
        shipped("impedance_grid.toml").fingerprint()
    );
}

#[test]
fn the_grid_smoke_study_is_small_and_short() {
    let study = shipped("impedance_grid_smoke.toml");
    // 2 gaits x 1 payload x (D, UD and a 2 x 2 grid).
    assert_eq!(study.runs().len(), 12);
    assert!(study.runs().iter().all(|r| r.scenario.duration_s <= 4.0));
    assert_eq!(study.runs()[0].scenario.name, "cc_2kg_D_r0");
    assert_eq!(study.runs()[2].scenario.name, "cc_2kg_fr3_z0.05_r0");
}

#[test]
fn targets_convert_into_springs_that_give_them_back() {
    let text = "name = \"t\"\ngaits = [\"cc\", \"trot\"]\npayloads_kg = [2, 5]\n\
        repetitions = 1\nduration_s = 4\ntransient_s = 2\n[impedance]\n\
        frequency_ratio = [0.5, 2.5]\ndamping_ratio = [0.02, 0.4]\ngravity_floor = \"clamp\"\n";
    let study = Study::from_toml_str(text, "t.toml").unwrap();
    assert_eq!(study.runs().len(), 2 * 2 * 4);
    let mut clamped = 0;
    for r in study.runs() {
        let s = &r.scenario;
        let c = &r.condition;
        let ArmLevel::Grid(g) = &c.arm else {
            panic!("a grid run")
        };
        let model = Arc::new(configured_model(&resolve_scene(&s.sim.scene), s).unwrap());
        let lin = linearise_arm(&model).unwrap();
        let f = g.frequency_hz(c.stride_frequency_hz).unwrap();
        let zeta = g.damping_ratio().unwrap();
        for j in [0, 2] {
            let (f_got, z_got) = (lin.joint_frequency_hz[j], lin.joint_damping_ratio[j]);
            if c.clamped_joints[j] {
                // No spring: the lowest frequency the joint can have, above the target.
                clamped += 1;
                assert_eq!(s.arm_impedance().k_nm_per_rad[j], 0.0);
                assert!(f_got > f, "{}: joint {} at {f_got} Hz", s.name, j + 1);
            } else {
                assert!(
                    (f_got / f - 1.0).abs() < 2e-5,
                    "{}: {f_got} Hz vs {f}",
                    s.name
                );
            }
            assert!(
                (z_got / zeta - 1.0).abs() < 2e-5,
                "{}: zeta {z_got} vs {zeta}",
                s.name
            );
        }
        // The run's scenario is self-contained: k and d are written into it.
        let back = Scenario::from_toml_str(&s.to_toml(), "back").unwrap();
        assert_eq!(back.arm_impedance(), s.arm_impedance());
    }
    // Ratio 0.5 is below joint 3's gravity floor in both gaits (1 and 0.7 Hz < 0.87 Hz).
    assert_eq!(clamped, 2 * 2 * 2);
}

#[test]
fn unreachable_targets_name_the_key_the_value_and_the_condition() {
    let base = "name = \"t\"\ngaits = [\"cc\"]\npayloads_kg = [2]\nrepetitions = 1\n[impedance]\n";
    // Below joint 3's gravity floor without `gravity_floor = "clamp"`.
    let (key, msg) = err(&format!(
        "{base}frequency_ratio = [0.5]\ndamping_ratio = [0.1]\n"
    ));
    assert_eq!(key, "impedance.frequency_ratio");
    assert!(
        msg.contains("value 0.5 (with damping_ratio = 0.1) for cc at 2 kg")
            && msg.contains("arm joint 3")
            && msg.contains("needs a negative spring"),
        "{msg}"
    );
    // Too stiff for the scenario's range of springs.
    let (key, msg) = err(&format!(
        "{base}frequency_hz = [15]\ndamping_ratio = [0.1]\n"
    ));
    assert_eq!(key, "impedance.frequency_hz");
    assert!(
        msg.contains("value 15 (with damping_ratio = 0.1) for cc at 2 kg gives k1 = ")
            && msg.contains("out of range, expected [0, 1000]"),
        "{msg}"
    );
    let (key, msg) = err(&format!(
        "{base}frequency_hz = [25]\ndamping_ratio = [0.1]\n"
    ));
    assert_eq!(key, "impedance.frequency_hz[0]");
    assert!(
        msg.contains("value 25 is out of range, expected (0, 20]"),
        "{msg}"
    );
    let (key, msg) = err(&format!(
        "{base}k_nm_per_rad = [1]\nd_nms_per_rad = [1]\ngravity_floor = \"clamp\"\n"
    ));
    assert_eq!(key, "impedance.gravity_floor");
    assert!(msg.contains("target axes only"), "{msg}");
}

#[test]
fn a_folder_records_its_target_designs_and_reads_them_back() {
    use pacc_runner::study::folder::DESIGNS_FILE;
    use pacc_runner::study::StudyFolder;
    let text = "name = \"d\"\ngaits = [\"cc\"]\npayloads_kg = [2]\nrepetitions = 1\n\
        duration_s = 4\ntransient_s = 2\n[impedance]\njoints = [1]\n\
        frequency_ratio = [3.0]\ndamping_ratio = [0.1, 0.5]\n";
    let study = Study::from_toml_str(text, "d.toml").unwrap();
    let dir = tempfile::tempdir().unwrap();
    StudyFolder::prepare(dir.path(), &study).unwrap();
    let designs = dir.path().join(DESIGNS_FILE);
    let recorded = std::fs::read_to_string(&designs).unwrap();
    // One design (one frequency at one payload) serves both damping ratios.
    let parsed: serde_json::Value = serde_json::from_str(&recorded).unwrap();
    assert_eq!(parsed.as_array().unwrap().len(), 1, "{recorded}");
    let opened = StudyFolder::open(dir.path()).unwrap();
    assert_eq!(opened.study.runs(), study.runs());
    // Reading the folder takes the recorded design: an edited one no longer gives the runs the
    // folder was made for, which the fingerprint refuses.
    let k = parsed[0][1]["k_nm_per_rad"][0].as_f64().unwrap();
    let mut edited = parsed.clone();
    edited[0][1]["k_nm_per_rad"][0] = (2.0 * k).into();
    std::fs::write(&designs, edited.to_string()).unwrap();
    let refused = StudyFolder::open(dir.path())
        .err()
        .expect("a fingerprint mismatch");
    assert!(refused.to_string().contains("fingerprint"), "{refused}");
    // Without the file (a folder of an older version) the designs are made again.
    std::fs::remove_file(&designs).unwrap();
    assert_eq!(
        StudyFolder::open(dir.path()).unwrap().study.runs(),
        study.runs()
    );
}
