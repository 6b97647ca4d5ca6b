//! The shipped study files expand into the protocol's matrix; shards partition it.

use pacc_runner::study::{Shard, Study};
use pacc_sim::scenario::ArmPreset;
use std::collections::BTreeSet;
use std::path::Path;

fn shipped(file: &str) -> Study {
    Study::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../scenarios")
            .join(file),
    )
    .unwrap()
}

#[test]
fn the_shipped_study_is_the_protocols_96_runs() {
    let study = shipped("study.toml");
    let runs = study.runs();
    assert_eq!(runs.len(), 96);
    assert_eq!(study.conditions().len(), 32);
    let names: BTreeSet<&str> = runs.iter().map(|r| r.scenario.name.as_str()).collect();
    assert_eq!(names.len(), 96, "names are unique");
    for name in [
        "bdc_0kg_D_r0",
        "cdc_1kg_UD_r2",
        "cc_5kg_UD_r0",
        "trot_2kg_D_r1",
    ] {
        assert!(names.contains(name), "{name} missing");
    }
    for r in runs {
        let s = &r.scenario;
        assert_eq!(
            s.name,
            format!(
                "{}_{}kg_{}_r{}",
                s.gait,
                s.payload_kg,
                s.arm.preset.label(),
                s.repetition
            )
        );
        assert_eq!((s.duration_s, s.transient_s), (60.0, 10.0));
        // k2 follows the protocol's payload rule, the same for D and UD.
        let k2 = [(0.0, 5.0), (1.0, 5.0), (2.0, 10.0), (5.0, 25.0)]
            .iter()
            .find(|(p, _)| *p == s.payload_kg)
            .unwrap_or_else(|| panic!("unexpected payload {}", s.payload_kg))
            .1;
        let imp = s.arm_impedance();
        assert_eq!(imp.k_nm_per_rad[1], k2, "{}", s.name);
        let (k13, d13) = match s.arm.preset {
            ArmPreset::Damped => ([10.0, 10.0], [1.0, 1.0]),
            ArmPreset::Underdamped => ([0.5, 0.1], [0.05, 0.05]),
            ArmPreset::Custom => panic!("no custom arm in the study"),
        };
        assert_eq!([imp.k_nm_per_rad[0], imp.k_nm_per_rad[2]], k13);
        assert_eq!([imp.d_nms_per_rad[0], imp.d_nms_per_rad[2]], d13);
        assert_eq!(imp.d_nms_per_rad[1], 1.5);
    }
    // Seeds differ between repetitions and between conditions.
    let seeds: BTreeSet<u64> = runs.iter().map(|r| r.scenario.seed).collect();
    assert_eq!(seeds.len(), 96);
    for c in study.conditions() {
        let reps: Vec<_> = runs.iter().filter(|r| &r.condition == c).collect();
        assert_eq!(reps.len(), 3);
        assert_eq!(
            reps.iter().map(|r| r.repetition).collect::<Vec<_>>(),
            [0, 1, 2]
        );
    }
    // Expanding twice gives the same matrix.
    assert_eq!(study.fingerprint(), shipped("study.toml").fingerprint());
    assert_eq!(
        runs[17].scenario.seed,
        shipped("study.toml").runs()[17].scenario.seed
    );
}

#[test]
fn the_smoke_study_is_small_and_short() {
    let study = shipped("study_smoke.toml");
    // 3 gaits x 1 payload x 2 arms x 2 controllers x 2 repetitions.
    assert_eq!(study.runs().len(), 24);
    assert!(study.runs().iter().all(|r| r.scenario.duration_s <= 5.0));
    let profiles: Vec<&str> = study
        .runs()
        .iter()
        .map(|r| r.scenario.controller.profile.name())
        .collect();
    assert_eq!(profiles.iter().filter(|p| **p == "robust").count(), 12);
    // Runs that differ only in their controller share their seed (paired comparison).
    let (a, b) = (&study.runs()[0], &study.runs()[2]);
    assert_eq!(a.scenario.name, "cc_5kg_D_pacc_r0");
    assert_eq!(b.scenario.name, "cc_5kg_D_robust_r0");
    assert_eq!(a.scenario.seed, b.scenario.seed);
    assert_ne!(study.fingerprint(), shipped("study.toml").fingerprint());
}

#[test]
fn shards_partition_the_run_list() {
    let n_runs = shipped("study.toml").runs().len();
    for count in 1..=7 {
        let mut seen = vec![0u32; n_runs];
        for i in 1..=count {
            let shard = Shard::parse(&format!("{i}/{count}")).unwrap();
            for (k, n) in seen.iter_mut().enumerate() {
                if shard.contains(k) {
                    *n += 1;
                }
            }
        }
        assert!(seen.iter().all(|n| *n == 1), "{count} shards: {seen:?}");
    }
}
