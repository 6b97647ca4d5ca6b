//! Construction-time validation of the MPC's parameters and configuration.

use nalgebra::{Matrix3, Vector3};
use pacc_check::SettingError;
use pacc_mpc::mpc::{Mpc, MpcConfig, MpcConfigError, SrbdParams};
use pacc_mpc::RangeError;

fn out_of_range_field(srbd: SrbdParams, config: MpcConfig) -> &'static str {
    match Mpc::new(srbd, config) {
        Err(MpcConfigError::OutOfRange(RangeError { field, .. })) => field,
        Err(MpcConfigError::Setting(SettingError { key, .. })) => key,
        other => panic!("expected OutOfRange or Setting, got {other:?}"),
    }
}

#[test]
fn defaults_are_accepted() {
    let mpc = Mpc::new(SrbdParams::aliengo_with_arm(), MpcConfig::default()).unwrap();
    assert!((mpc.config().horizon_s() - 0.5).abs() < 1e-12);
}

#[test]
fn bad_scalars_are_rejected_naming_the_field() {
    let ok = SrbdParams::aliengo_with_arm;
    let cases: [(SrbdParams, MpcConfig, &str); 10] = [
        (
            SrbdParams {
                mass_kg: 0.0,
                ..ok()
            },
            MpcConfig::default(),
            "srbd.mass_kg",
        ),
        (
            SrbdParams {
                mass_kg: -26.0,
                ..ok()
            },
            MpcConfig::default(),
            "srbd.mass_kg",
        ),
        (
            ok(),
            MpcConfig {
                horizon_steps: 0,
                ..MpcConfig::default()
            },
            "horizon_steps",
        ),
        (
            ok(),
            {
                let mut c = MpcConfig::default();
                c.forces.friction_coefficient = 0.0;
                c
            },
            "friction_coefficient",
        ),
        (
            ok(),
            {
                let mut c = MpcConfig::default();
                c.forces.friction_coefficient = -0.5;
                c
            },
            "friction_coefficient",
        ),
        (
            ok(),
            MpcConfig {
                step_s: 0.0,
                ..MpcConfig::default()
            },
            "step_s",
        ),
        (
            ok(),
            MpcConfig {
                step_s: f64::NAN,
                ..MpcConfig::default()
            },
            "step_s",
        ),
        (
            ok(),
            {
                let mut c = MpcConfig::default();
                c.forces.max_normal_n = 0.0;
                c
            },
            "max_normal_n",
        ),
        (
            ok(),
            MpcConfig {
                max_iterations: 0,
                ..MpcConfig::default()
            },
            "max_iterations",
        ),
        (
            ok(),
            {
                let mut c = MpcConfig::default();
                c.support.margin_m = -0.01;
                c
            },
            "margin_m",
        ),
    ];
    for (srbd, config, expected) in cases {
        assert_eq!(out_of_range_field(srbd, config), expected);
    }
}

#[test]
fn error_message_names_field_value_and_range() {
    let err = Mpc::new(SrbdParams::aliengo_with_arm(), {
        let mut c = MpcConfig::default();
        c.forces.friction_coefficient = -0.5;
        c
    })
    .unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("friction_coefficient") && msg.contains("-0.5") && msg.contains("(0, 2]"),
        "{msg}"
    );
}

#[test]
fn non_positive_definite_inertia_is_rejected() {
    let srbd = SrbdParams {
        mass_kg: 26.138,
        inertia_b_kgm2: Matrix3::from_diagonal(&Vector3::new(0.25, -1.5, 1.55)),
    };
    match Mpc::new(srbd, MpcConfig::default()) {
        Err(MpcConfigError::InertiaNotPositiveDefinite { min_eigenvalue }) => {
            assert!((min_eigenvalue + 1.5).abs() < 1e-9)
        }
        other => panic!("{other:?}"),
    }
    // Symmetric with positive diagonal but indefinite.
    let mut inertia = Matrix3::from_diagonal(&Vector3::new(0.25, 1.5, 1.55));
    inertia[(0, 1)] = 1.0;
    inertia[(1, 0)] = 1.0;
    let srbd = SrbdParams {
        mass_kg: 26.138,
        inertia_b_kgm2: inertia,
    };
    assert!(matches!(
        Mpc::new(srbd, MpcConfig::default()),
        Err(MpcConfigError::InertiaNotPositiveDefinite { .. })
    ));
    // Not symmetric.
    let mut inertia = Matrix3::from_diagonal(&Vector3::new(0.25, 1.5, 1.55));
    inertia[(0, 2)] = 0.1;
    let srbd = SrbdParams {
        mass_kg: 26.138,
        inertia_b_kgm2: inertia,
    };
    assert!(matches!(
        Mpc::new(srbd, MpcConfig::default()),
        Err(MpcConfigError::InertiaNotSymmetric { .. })
    ));
}

#[test]
fn mpc_is_send() {
    fn assert_send<T: Send>() {}
    assert_send::<Mpc>();
}
