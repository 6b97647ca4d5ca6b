//! Property tests of the ZMP against the centre of pressure of the contact forces that would
//! produce the same motion.
//!
//! Construction: random foot forces `R_i` (with tangential parts) at random ground points, a
//! random hook force `F` at a random hook point and a random robot mass. Newton gives the CoM
//! acceleration, `m a = m g + F + sum R_i`; the CoM's horizontal position is then chosen so that
//! the horizontal moment about the CoM vanishes (the study's ZMP neglects the angular-momentum
//! rate: `docs/protocol.md`). For such a motion the ZMP must be the feet's centre of pressure
//! `sum(p_i R_iz) / sum(R_iz)`.

use pacc_metrics::{zmp_on_ground, ZmpConfig, ZmpInput, GRAVITY_W_MPS2};
use proptest::prelude::*;

type V = [f64; 3];

fn cross(u: V, v: V) -> V {
    [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ]
}

fn contact() -> impl Strategy<Value = ([f64; 2], V)> {
    (
        (-0.4f64..0.4, -0.3f64..0.3),
        (-15.0f64..15.0, -15.0f64..15.0, 20.0f64..120.0),
    )
        .prop_map(|((x, y), (fx, fy, fz))| ([x, y], [fx, fy, fz]))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn zmp_equals_centre_of_pressure_of_consistent_contact_forces(
        contacts in prop::collection::vec(contact(), 1..=4),
        hook_force_w_n in (-10.0f64..10.0, -10.0f64..10.0, -60.0f64..5.0)
            .prop_map(|(x, y, z)| [x, y, z]),
        hook_w_m in (0.3f64..0.7, -0.2f64..0.2, 0.2f64..0.6).prop_map(|(x, y, z)| [x, y, z]),
        robot_mass_kg in 15.0f64..30.0,
        com_z_m in 0.3f64..0.5,
    ) {
        // Resultant A = sum R_i + F and moment M0 = sum r_i x f_i about the origin.
        let mut resultant = hook_force_w_n;
        let mut moment = cross(hook_w_m, hook_force_w_n);
        let (mut cop_num, mut normal_n) = ([0.0; 2], 0.0);
        for ([x, y], f) in &contacts {
            let m = cross([*x, *y, 0.0], *f);
            for i in 0..3 {
                resultant[i] += f[i];
                moment[i] += m[i];
            }
            cop_num[0] += x * f[2];
            cop_num[1] += y * f[2];
            normal_n += f[2];
        }
        let expected_cop = [cop_num[0] / normal_n, cop_num[1] / normal_n];
        let com_acc_w_mps2: V =
            std::array::from_fn(|i| resultant[i] / robot_mass_kg + GRAVITY_W_MPS2[i]);
        // Zero horizontal moment about the CoM: M0 - c x A = 0 (x and y components).
        let a = resultant;
        let com_w_m = [
            (com_z_m * a[0] - moment[1]) / a[2],
            (moment[0] + com_z_m * a[1]) / a[2],
            com_z_m,
        ];
        let zmp = zmp_on_ground(
            &ZmpInput { robot_mass_kg, com_w_m, com_acc_w_mps2, hook_force_w_n, hook_w_m, push_force_w_n: [0.0; 3], push_point_w_m: [0.0; 3] },
            &ZmpConfig::default(),
        )
        .unwrap();
        let [px, py] = zmp.xy_w().expect("feet carry at least 20 N");
        prop_assert!((px - expected_cop[0]).abs() < 1e-9, "{} vs {}", px, expected_cop[0]);
        prop_assert!((py - expected_cop[1]).abs() < 1e-9, "{} vs {}", py, expected_cop[1]);
        prop_assert!((zmp.normal_load_n() - normal_n).abs() < 1e-9);
    }

    #[test]
    fn zmp_is_undefined_exactly_when_the_normal_load_is_below_threshold(
        acc_z_mps2 in -12.0f64..2.0,
        hook_force_z_n in -20.0f64..20.0,
        threshold_n in 0.5f64..50.0,
    ) {
        let robot_mass_kg = 20.0;
        let input = ZmpInput {
            robot_mass_kg,
            com_w_m: [0.0, 0.0, 0.4],
            com_acc_w_mps2: [0.5, 0.0, acc_z_mps2],
            hook_force_w_n: [0.0, 0.0, hook_force_z_n],
            hook_w_m: [0.5, 0.0, 0.4],
            push_force_w_n: [0.0; 3],
            push_point_w_m: [0.0; 3],
        };
        let zmp = zmp_on_ground(&input, &ZmpConfig::new(0.0, threshold_n).unwrap()).unwrap();
        let load_n = robot_mass_kg * (acc_z_mps2 - GRAVITY_W_MPS2[2]) - hook_force_z_n;
        prop_assert!((zmp.normal_load_n() - load_n).abs() < 1e-9);
        prop_assert_eq!(zmp.is_defined(), zmp.normal_load_n() >= threshold_n);
        if let Some([x, y]) = zmp.xy_w() {
            prop_assert!(x.is_finite() && y.is_finite());
        }
    }
}
