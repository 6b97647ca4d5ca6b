//! Known-answer tests of the SRBD MPC: static balance, moment balance, constraints, swing legs,
//! the model's own dynamics, the soft support constraint and failure handling.

use nalgebra::{Matrix3, Rotation3, Vector3};
use pacc_mpc::mpc::{
    Mpc, MpcConfig, MpcInput, MpcInputError, SolveStatus, SrbdParams, SrbdState, SupportConfig,
    SupportMode, SupportPhases, GRAVITY_MPS2,
};

const FOOT_X_M: f64 = 0.2399;
const FOOT_Y_M: f64 = 0.134;
const HEIGHT_M: f64 = 0.35;

/// A scenario that owns the per-step slices an [`MpcInput`] borrows.
struct Scenario {
    com_pos_w_m: Vector3<f64>,
    com_vel_w_mps: Vector3<f64>,
    rpy_rad: Vector3<f64>,
    angvel_w_radps: Vector3<f64>,
    com_vel_ref_w_mps: Vector3<f64>,
    yaw_rate_ref_radps: f64,
    contact_plan: Vec<[bool; 4]>,
    foot_pos_w_m: Vec<[Vector3<f64>; 4]>,
    hook_force_w_n: Vector3<f64>,
    hook_pos_w_m: Vector3<f64>,
}

impl Scenario {
    /// Standing at rest on four feet at the nominal pose, CoM above the origin.
    fn standing(n: usize) -> Self {
        let feet = [
            Vector3::new(FOOT_X_M, FOOT_Y_M, 0.0),
            Vector3::new(FOOT_X_M, -FOOT_Y_M, 0.0),
            Vector3::new(-FOOT_X_M, FOOT_Y_M, 0.0),
            Vector3::new(-FOOT_X_M, -FOOT_Y_M, 0.0),
        ];
        Self {
            com_pos_w_m: Vector3::new(0.0, 0.0, HEIGHT_M),
            com_vel_w_mps: Vector3::zeros(),
            rpy_rad: Vector3::zeros(),
            angvel_w_radps: Vector3::zeros(),
            com_vel_ref_w_mps: Vector3::zeros(),
            yaw_rate_ref_radps: 0.0,
            contact_plan: vec![[true; 4]; n],
            foot_pos_w_m: vec![feet; n],
            hook_force_w_n: Vector3::zeros(),
            hook_pos_w_m: Vector3::new(0.0, 0.0, HEIGHT_M),
        }
    }

    fn input(&self) -> MpcInput<'_> {
        MpcInput {
            com_pos_w_m: self.com_pos_w_m,
            com_vel_w_mps: self.com_vel_w_mps,
            rpy_rad: self.rpy_rad,
            angvel_w_radps: self.angvel_w_radps,
            com_vel_ref_w_mps: self.com_vel_ref_w_mps,
            yaw_rate_ref_radps: self.yaw_rate_ref_radps,
            com_height_ref_m: HEIGHT_M,
            rpy_ref_rad: Vector3::new(0.0, 0.0, self.rpy_rad.z),
            contact_plan: &self.contact_plan,
            foot_pos_w_m: &self.foot_pos_w_m,
            hook_force_w_n: self.hook_force_w_n,
            hook_pos_w_m: self.hook_pos_w_m,
            ext_torque_w_nm: Vector3::zeros(),
            arm_q_rad: [0.0; 3],
            arm_dq_radps: [0.0; 3],
        }
    }
}

fn mpc_with(config: MpcConfig) -> Mpc {
    Mpc::new(SrbdParams::aliengo_with_arm(), config).expect("valid config")
}

fn weight_n() -> f64 {
    SrbdParams::aliengo_with_arm().mass_kg * GRAVITY_MPS2
}

#[test]
fn standing_forces_carry_the_weight() {
    let mut mpc = mpc_with(MpcConfig::default());
    let sc = Scenario::standing(mpc.config().horizon_steps);
    let sol = mpc.solve(&sc.input()).unwrap();
    assert_eq!(sol.status, SolveStatus::Solved);
    let sum: Vector3<f64> = sol.grf_w_n.iter().sum();
    let w = weight_n();
    assert!((sum.z - w).abs() < 0.01 * w, "sum f_z {} vs m g {w}", sum.z);
    assert!(sum.xy().norm() < 0.5, "horizontal sum {:?}", sum.xy());
    for f in &sol.grf_w_n {
        assert!((f.z - w / 4.0).abs() < 0.01 * w / 4.0, "leg share {}", f.z);
    }
    // The body is held: the predicted height stays at the reference.
    for x in sol.predicted_states() {
        assert!(
            (x.com_pos_w_m.z - HEIGHT_M).abs() < 1e-3,
            "{}",
            x.com_pos_w_m.z
        );
    }
}

#[test]
fn load_ahead_of_the_com_goes_to_the_front_legs() {
    let mut mpc = mpc_with(MpcConfig::default());
    let mut sc = Scenario::standing(mpc.config().horizon_steps);
    let load_n = 35.0;
    let lever_x_m = 0.55;
    sc.hook_force_w_n = Vector3::new(0.0, 0.0, -load_n);
    sc.hook_pos_w_m = sc.com_pos_w_m + Vector3::new(lever_x_m, 0.0, 0.05);
    let sol = mpc.solve(&sc.input()).unwrap();
    assert!(sol.status.is_ok());
    let f = &sol.grf_w_n;
    let front = f[0].z + f[1].z;
    let rear = f[2].z + f[3].z;
    // Static balance: front + rear = m g + F, FOOT_X (front - rear) = lever F.
    let total = weight_n() + load_n;
    let diff = lever_x_m * load_n / FOOT_X_M;
    let front_expected = 0.5 * (total + diff);
    let rear_expected = 0.5 * (total - diff);
    assert!(
        (front - front_expected).abs() < 0.02 * front_expected,
        "front {front} vs {front_expected}"
    );
    assert!(
        (rear - rear_expected).abs() < 0.02 * rear_expected,
        "rear {rear} vs {rear_expected}"
    );
    // The extra load is mostly carried by the front legs.
    assert!(front - weight_n() / 2.0 > 0.95 * (front_expected - weight_n() / 2.0));
}

#[test]
fn forces_respect_the_friction_pyramid_and_bounds() {
    let mut config = MpcConfig::default();
    config.forces.max_normal_n = 90.0;
    let (mu, f_min, f_max) = (
        config.forces.friction_coefficient,
        config.forces.min_normal_n,
        config.forces.max_normal_n,
    );
    let mut mpc = mpc_with(config);
    let mut sc = Scenario::standing(mpc.config().horizon_steps);
    // A demanding command from rest: a sideways lunge with a yaw rate.
    sc.com_vel_ref_w_mps = Vector3::new(1.5, 1.0, 0.0);
    sc.yaw_rate_ref_radps = 1.0;
    sc.com_vel_w_mps = Vector3::new(-0.3, 0.0, -0.2);
    let sol = mpc.solve(&sc.input()).unwrap();
    assert!(sol.status.is_ok(), "{:?}", sol.status);
    let tol = 1e-3;
    let mut max_ratio: f64 = 0.0;
    let mut max_fz: f64 = 0.0;
    for forces in sol.force_plan_w() {
        for f in forces {
            assert!(f.x.abs() <= mu * f.z + tol, "{f:?}");
            assert!(f.y.abs() <= mu * f.z + tol, "{f:?}");
            assert!(f.z >= f_min - tol && f.z <= f_max + tol, "{f:?}");
            if f.z > 1.0 {
                max_ratio = max_ratio.max(f.x.abs().max(f.y.abs()) / f.z);
            }
            max_fz = max_fz.max(f.z);
        }
    }
    // The constraints are active (otherwise this test would not test them).
    assert!(max_ratio > 0.99 * mu, "max tangential ratio {max_ratio}");
    assert!(max_fz > 0.99 * f_max, "max f_z {max_fz}");
}

/// Crawl-like plan: four feet for `four_foot_steps`, then `swing_leg` in the air.
fn one_swing_plan(n: usize, four_foot_steps: usize, swing_leg: usize) -> Vec<[bool; 4]> {
    (0..n)
        .map(|k| {
            let mut c = [true; 4];
            if k >= four_foot_steps {
                c[swing_leg] = false;
            }
            c
        })
        .collect()
}

#[test]
fn swing_legs_get_exactly_zero_force() {
    // Without the support constraint: it would push the CoM off the diagonal (tested below).
    let mut mpc = mpc_with(MpcConfig {
        support: SupportConfig::with_margin(SupportMode::Static, None),
        ..MpcConfig::default()
    });
    let n = mpc.config().horizon_steps;
    let mut sc = Scenario::standing(n);
    sc.contact_plan = one_swing_plan(n, 0, 1);
    sc.contact_plan[n - 1] = [true, true, false, true];
    sc.com_vel_ref_w_mps = Vector3::new(0.1, 0.0, 0.0);
    let sol = mpc.solve(&sc.input()).unwrap();
    assert!(sol.status.is_ok());
    assert_eq!(sol.grf_w_n[1], Vector3::zeros());
    for (k, forces) in sol.force_plan_w().iter().enumerate() {
        let mut loaded = 0;
        for (leg, (f, in_contact)) in forces.iter().zip(sc.contact_plan[k]).enumerate() {
            if in_contact {
                loaded += usize::from(f.z > 20.0);
            } else {
                assert_eq!(*f, Vector3::zeros(), "swing leg {leg} step {k}");
            }
        }
        // At least the two legs of the diagonal opposite the swing leg carry the body.
        assert!(loaded >= 2, "step {k}: {forces:?}");
    }
    let sum_z: f64 = sol.grf_w_n.iter().map(|f| f.z).sum();
    assert!((sum_z - weight_n()).abs() < 0.03 * weight_n(), "{sum_z}");
}

/// Continuous-time SRBD model linearised as documented, integrated with RK4.
fn integrate_plan(
    srbd: &SrbdParams,
    sc: &Scenario,
    dt_s: f64,
    forces: &[[Vector3<f64>; 4]],
) -> Vec<SrbdState> {
    let inertia_inv_b = srbd.inertia_b_kgm2.try_inverse().unwrap();
    let lever_e = sc.hook_pos_w_m - sc.com_pos_w_m;
    let moment_e = lever_e.cross(&sc.hook_force_w_n);
    let vel_xy = Vector3::new(sc.com_vel_ref_w_mps.x, sc.com_vel_ref_w_mps.y, 0.0);
    let mut x = SrbdState {
        rpy_rad: sc.rpy_rad,
        com_pos_w_m: sc.com_pos_w_m,
        angvel_w_radps: sc.angvel_w_radps,
        com_vel_w_mps: sc.com_vel_w_mps,
    };
    let mut out = vec![x];
    for (k, f_k) in forces.iter().enumerate() {
        let t_k = k as f64 * dt_s;
        let yaw = sc.rpy_rad.z + sc.yaw_rate_ref_radps * t_k;
        let rz: Matrix3<f64> = *Rotation3::from_axis_angle(&Vector3::z_axis(), yaw).matrix();
        let iw_inv = rz * inertia_inv_b * rz.transpose();
        let com_ref = sc.com_pos_w_m + vel_xy * t_k;
        let mut force = sc.hook_force_w_n + Vector3::new(0.0, 0.0, -GRAVITY_MPS2 * srbd.mass_kg);
        let mut moment = moment_e;
        for ((f, foot), in_contact) in f_k.iter().zip(&sc.foot_pos_w_m[k]).zip(sc.contact_plan[k]) {
            if in_contact {
                force += f;
                moment += (foot - com_ref).cross(f);
            }
        }
        let accel = force / srbd.mass_kg;
        let angaccel = iw_inv * moment;
        let deriv = |s: &SrbdState| SrbdState {
            rpy_rad: rz.transpose() * s.angvel_w_radps,
            com_pos_w_m: s.com_vel_w_mps,
            angvel_w_radps: angaccel,
            com_vel_w_mps: accel,
        };
        let axpy = |s: &SrbdState, h: f64, d: &SrbdState| SrbdState {
            rpy_rad: s.rpy_rad + d.rpy_rad * h,
            com_pos_w_m: s.com_pos_w_m + d.com_pos_w_m * h,
            angvel_w_radps: s.angvel_w_radps + d.angvel_w_radps * h,
            com_vel_w_mps: s.com_vel_w_mps + d.com_vel_w_mps * h,
        };
        let substeps = 10;
        let h = dt_s / substeps as f64;
        for _ in 0..substeps {
            let k1 = deriv(&x);
            let k2 = deriv(&axpy(&x, h / 2.0, &k1));
            let k3 = deriv(&axpy(&x, h / 2.0, &k2));
            let k4 = deriv(&axpy(&x, h, &k3));
            let d = SrbdState {
                rpy_rad: (k1.rpy_rad + 2.0 * k2.rpy_rad + 2.0 * k3.rpy_rad + k4.rpy_rad) / 6.0,
                com_pos_w_m: (k1.com_pos_w_m
                    + 2.0 * k2.com_pos_w_m
                    + 2.0 * k3.com_pos_w_m
                    + k4.com_pos_w_m)
                    / 6.0,
                angvel_w_radps: (k1.angvel_w_radps
                    + 2.0 * k2.angvel_w_radps
                    + 2.0 * k3.angvel_w_radps
                    + k4.angvel_w_radps)
                    / 6.0,
                com_vel_w_mps: (k1.com_vel_w_mps
                    + 2.0 * k2.com_vel_w_mps
                    + 2.0 * k3.com_vel_w_mps
                    + k4.com_vel_w_mps)
                    / 6.0,
            };
            x = axpy(&x, h, &d);
        }
        out.push(x);
    }
    out
}

#[test]
fn predicted_trajectory_obeys_the_model() {
    let config = MpcConfig::default();
    let dt = config.step_s;
    let mut mpc = mpc_with(config);
    let n = mpc.config().horizon_steps;
    let mut sc = Scenario::standing(n);
    sc.contact_plan = one_swing_plan(n, 3, 0);
    for k in 3..n {
        sc.foot_pos_w_m[k][0] = Vector3::new(FOOT_X_M + 0.08, FOOT_Y_M, 0.0);
    }
    sc.com_vel_w_mps = Vector3::new(0.05, -0.02, 0.01);
    sc.rpy_rad = Vector3::new(0.03, -0.02, 0.4);
    sc.angvel_w_radps = Vector3::new(0.1, -0.2, 0.05);
    sc.com_vel_ref_w_mps = Vector3::new(0.1, 0.0, 0.0);
    sc.yaw_rate_ref_radps = 0.3;
    sc.hook_force_w_n = Vector3::new(2.0, -1.0, -35.0);
    sc.hook_pos_w_m = sc.com_pos_w_m + Vector3::new(0.55, 0.02, 0.05);
    let sol = mpc.solve(&sc.input()).unwrap().clone();
    assert!(sol.status.is_ok());
    let integrated = integrate_plan(mpc.srbd(), &sc, dt, sol.force_plan_w());
    let predicted = sol.predicted_states();
    assert_eq!(predicted.len(), n + 1);
    for (k, (p, q)) in predicted.iter().zip(&integrated).enumerate() {
        let err = [
            (p.rpy_rad - q.rpy_rad).amax(),
            (p.com_pos_w_m - q.com_pos_w_m).amax(),
            (p.angvel_w_radps - q.angvel_w_radps).amax(),
            (p.com_vel_w_mps - q.com_vel_w_mps).amax(),
        ];
        for e in err {
            assert!(e < 1e-5, "step {k}: predicted {p:?} vs integrated {q:?}");
        }
    }
    // Something happened (otherwise the comparison would be trivial).
    let last = predicted[n];
    assert!(
        (last.rpy_rad.z - sc.rpy_rad.z).abs() > 0.05,
        "{:?}",
        last.rpy_rad
    );
}

/// Signed distance of `p` from the FL-RR diagonal, positive towards RL (inside the triangle
/// FL, RL, RR).
fn depth_in_fr_swing_triangle(p: &Vector3<f64>) -> f64 {
    let a = Vector3::new(FOOT_X_M, FOOT_Y_M, 0.0);
    let b = Vector3::new(-FOOT_X_M, -FOOT_Y_M, 0.0);
    let d = (b - a).xy().normalize();
    let inward = nalgebra::Vector2::new(d.y, -d.x); // right of FL->RR points to RL
    inward.dot(&(p.xy() - a.xy()))
}

#[test]
fn support_constraint_moves_the_com_into_the_triangle() {
    let margin = 0.03;
    let four_foot_steps = 5;
    let run = |support_margin_m: Option<f64>| {
        let mut mpc = mpc_with(MpcConfig {
            support: SupportConfig::with_margin(SupportMode::Static, support_margin_m),
            ..MpcConfig::default()
        });
        let n = mpc.config().horizon_steps;
        let mut sc = Scenario::standing(n);
        sc.contact_plan = one_swing_plan(n, four_foot_steps, 1);
        let sol = mpc.solve(&sc.input()).unwrap().clone();
        assert!(sol.status.is_ok());
        (sol, n)
    };
    let (with, n) = run(Some(margin));
    let (without, _) = run(None);
    for k in four_foot_steps..=n {
        let d_with = depth_in_fr_swing_triangle(&with.predicted_states()[k].com_pos_w_m);
        let d_without = depth_in_fr_swing_triangle(&without.predicted_states()[k].com_pos_w_m);
        assert!(
            d_with > margin - 0.005,
            "step {k}: depth {d_with} with the constraint"
        );
        assert!(
            d_without < margin - 0.01,
            "step {k}: depth {d_without} without the constraint"
        );
    }
    assert!(
        with.support_slack_max_m < 0.005,
        "{}",
        with.support_slack_max_m
    );
}

/// With a payload force ahead of the CoM, the constraint holds the static ZMP (the CoM shifted
/// towards the hook by the force's moment), not the bare CoM, inside the triangle.
#[test]
fn support_constraint_keeps_the_static_zmp_with_the_payload_inside() {
    let margin = 0.03;
    let four_foot_steps = 5;
    let mut mpc = mpc_with(MpcConfig {
        support: SupportConfig::with_margin(SupportMode::Static, Some(margin)),
        ..MpcConfig::default()
    });
    let n = mpc.config().horizon_steps;
    let mut sc = Scenario::standing(n);
    sc.contact_plan = one_swing_plan(n, four_foot_steps, 1);
    sc.hook_force_w_n = Vector3::new(0.0, 0.0, -5.0 * 9.81);
    sc.hook_pos_w_m = sc.com_pos_w_m + Vector3::new(0.55, 0.0, 0.05);
    let weight_n = mpc.srbd().mass_kg * 9.81 - sc.hook_force_w_n.z;
    let sol = mpc.solve(&sc.input()).unwrap().clone();
    assert!(sol.status.is_ok());
    for k in four_foot_steps..=n {
        let c = sol.predicted_states()[k].com_pos_w_m;
        // F_xy = 0: shift = (c - e)_xy F_z / (m g - F_z), 0.55 m x 49 N / 305 N ahead.
        let shift = (sc.com_pos_w_m - sc.hook_pos_w_m) * sc.hook_force_w_n.z / weight_n;
        let zmp = Vector3::new(c.x + shift.x, c.y + shift.y, 0.0);
        let depth_zmp = depth_in_fr_swing_triangle(&zmp);
        assert!(
            depth_zmp > margin - 0.005,
            "step {k}: static ZMP depth {depth_zmp}"
        );
        // The bare CoM is held further back than the margin alone would ask.
        assert!(
            depth_in_fr_swing_triangle(&c) > depth_zmp + 0.02,
            "step {k}"
        );
    }
}

#[test]
fn forced_failure_keeps_the_shifted_plan_and_is_counted() {
    let mut mpc = mpc_with(MpcConfig::default());
    let n = mpc.config().horizon_steps;
    let mut sc = Scenario::standing(n);
    sc.com_vel_ref_w_mps = Vector3::new(0.3, 0.0, 0.0);
    sc.hook_force_w_n = Vector3::new(0.0, 0.0, -35.0);
    sc.hook_pos_w_m = sc.com_pos_w_m + Vector3::new(0.55, 0.0, 0.05);
    let good = mpc.solve(&sc.input()).unwrap().clone();
    assert!(good.status.is_ok());

    mpc.set_max_iter(1).unwrap();
    let failed = mpc.solve(&sc.input()).unwrap().clone();
    assert_eq!(failed.status, SolveStatus::Failed("iteration limit"));
    assert_eq!(failed.grf_w_n, good.force_plan_w()[1]);
    assert_eq!(failed.force_plan_w()[..n - 1], good.force_plan_w()[1..]);
    assert_eq!(failed.predicted_states()[..n], good.predicted_states()[1..]);
    assert_eq!(mpc.stats().failures, 1);
    assert_eq!(mpc.stats().consecutive_failures, 1);
    assert!(failed
        .grf_w_n
        .iter()
        .all(|f| f.iter().all(|v| v.is_finite())));

    mpc.set_max_iter(40).unwrap();
    assert!(mpc.solve(&sc.input()).unwrap().status.is_ok());
    assert_eq!(mpc.stats().solves, 3);
    assert_eq!(mpc.stats().failures, 1);
    assert_eq!(mpc.stats().consecutive_failures, 0);
}

#[test]
fn failure_before_any_solve_falls_back_to_the_static_share() {
    let mut mpc = mpc_with(MpcConfig {
        max_iterations: 1,
        ..MpcConfig::default()
    });
    let n = mpc.config().horizon_steps;
    let mut sc = Scenario::standing(n);
    sc.contact_plan[0] = [false, true, true, true];
    let sol = mpc.solve(&sc.input()).unwrap();
    assert!(!sol.status.is_ok());
    // The initial plan (static share) shifted, with FL now planned in swing.
    assert_eq!(sol.grf_w_n[0], Vector3::zeros());
    for f in &sol.grf_w_n[1..] {
        assert!((f.z - weight_n() / 4.0).abs() < 1e-9);
    }
    assert_eq!(mpc.stats().failures, 1);
}

#[test]
fn non_finite_input_is_rejected_with_the_field_name() {
    let mut mpc = mpc_with(MpcConfig::default());
    let n = mpc.config().horizon_steps;
    let mut sc = Scenario::standing(n);
    sc.com_vel_w_mps.y = f64::NAN;
    let err = mpc.solve(&sc.input()).unwrap_err();
    assert_eq!(
        err,
        MpcInputError::NonFinite {
            field: "com_vel_w_mps"
        }
    );
    assert!(err.to_string().contains("com_vel_w_mps"));

    let mut sc = Scenario::standing(n);
    sc.foot_pos_w_m[4][2].z = f64::INFINITY;
    let err = mpc.solve(&sc.input()).unwrap_err();
    assert_eq!(err, MpcInputError::NonFiniteFoot { step: 4, leg: 2 });

    let mut sc = Scenario::standing(n);
    sc.hook_force_w_n.x = f64::NAN;
    assert_eq!(
        mpc.solve(&sc.input()).unwrap_err(),
        MpcInputError::NonFinite {
            field: "hook_force_w_n"
        }
    );

    let mut sc = Scenario::standing(n);
    sc.contact_plan.truncate(n - 1);
    assert_eq!(
        mpc.solve(&sc.input()).unwrap_err(),
        MpcInputError::PlanTooShort {
            field: "contact_plan",
            len: n - 1,
            required: n
        }
    );
    assert_eq!(mpc.stats().solves, 0);
    // Still usable afterwards.
    assert!(mpc
        .solve(&Scenario::standing(n).input())
        .unwrap()
        .status
        .is_ok());
}

#[test]
fn support_constraint_is_inactive_on_two_feet() {
    // Trot-like plan: diagonal pairs only, CoM well off the diagonals' crossing point.
    let run = |support_margin_m: Option<f64>| {
        let mut mpc = mpc_with(MpcConfig {
            support: SupportConfig::with_margin(SupportMode::Static, support_margin_m),
            ..MpcConfig::default()
        });
        let n = mpc.config().horizon_steps;
        let mut sc = Scenario::standing(n);
        sc.com_pos_w_m.x = 0.05;
        sc.com_vel_ref_w_mps = Vector3::new(0.3, 0.0, 0.0);
        sc.contact_plan = (0..n)
            .map(|k| {
                if (k / 3) % 2 == 0 {
                    [true, false, false, true]
                } else {
                    [false, true, true, false]
                }
            })
            .collect();
        let sol = mpc.solve(&sc.input()).unwrap().clone();
        assert!(sol.status.is_ok());
        sol
    };
    let with = run(Some(0.03));
    let without = run(None);
    assert!(
        with.support_slack_max_m < 1e-4,
        "{}",
        with.support_slack_max_m
    );
    for (a, b) in with.force_plan_w().iter().zip(without.force_plan_w()) {
        for (fa, fb) in a.iter().zip(b) {
            assert!((fa - fb).amax() < 0.05, "{fa:?} vs {fb:?}");
        }
    }
}

#[test]
fn time_limit_counts_as_failure() {
    let mut mpc = mpc_with(MpcConfig {
        time_limit_s: Some(1e-9),
        ..MpcConfig::default()
    });
    let n = mpc.config().horizon_steps;
    let sol = mpc.solve(&Scenario::standing(n).input()).unwrap();
    assert_eq!(sol.status, SolveStatus::Failed("time limit"));
    assert_eq!(mpc.stats().failures, 1);
}

#[test]
fn default_tolerance_forces_match_a_tight_solve() {
    let solve = |tol: f64| {
        let mut mpc = mpc_with(MpcConfig {
            tolerance: tol,
            ..MpcConfig::default()
        });
        let n = mpc.config().horizon_steps;
        let mut sc = Scenario::standing(n);
        sc.contact_plan = one_swing_plan(n, 2, 3);
        sc.com_vel_ref_w_mps = Vector3::new(0.1, 0.0, 0.0);
        sc.hook_force_w_n = Vector3::new(0.0, 0.0, -35.0);
        sc.hook_pos_w_m = sc.com_pos_w_m + Vector3::new(0.55, 0.0, 0.05);
        let sol = mpc.solve(&sc.input()).unwrap().clone();
        assert_eq!(sol.status, SolveStatus::Solved);
        sol
    };
    let default = solve(MpcConfig::default().tolerance);
    let tight = solve(1e-9);
    let mut max_diff: f64 = 0.0;
    for (a, b) in default.force_plan_w().iter().zip(tight.force_plan_w()) {
        for (fa, fb) in a.iter().zip(b) {
            max_diff = max_diff.max((fa - fb).amax());
        }
    }
    // Measured 0.008 N; the defaults' docs promise 0.01 N.
    assert!(max_diff < 0.02, "{max_diff} N");
}

/// The dynamic ZMP of plan step k: the CoM of x_k shifted by the payload force's moment and
/// by the horizontal ground forces of step k, `-h sum f_xy / (m g - F_z)` (the linearisation
/// the MPC's rows use, with h the commanded CoM height).
fn dynamic_zmp(
    sol: &pacc_mpc::mpc::MpcSolution,
    sc: &Scenario,
    k: usize,
    weight_n: f64,
) -> Vector3<f64> {
    let c = sol.predicted_states()[k].com_pos_w_m;
    let f_sum: Vector3<f64> = sol.force_plan_w()[k].iter().sum();
    let f = sc.hook_force_w_n;
    let h = HEIGHT_M; // feet on z = 0
    let e_h = sc.hook_pos_w_m.z - h;
    let shift_x =
        ((sc.com_pos_w_m.x - sc.hook_pos_w_m.x) * f.z + e_h * f.x - h * f_sum.x) / weight_n;
    let shift_y =
        ((sc.com_pos_w_m.y - sc.hook_pos_w_m.y) * f.z + e_h * f.y - h * f_sum.y) / weight_n;
    Vector3::new(c.x + shift_x, c.y + shift_y, 0.0)
}

/// The dynamic-ZMP constraint holds the CoM-plus-acceleration point (with the payload force)
/// inside the three-foot triangle at the margin, including step 0, whose forces are applied now.
#[test]
fn dynamic_support_constraint_keeps_the_dynamic_zmp_inside() {
    let margin = 0.03;
    let four_foot_steps = 5;
    let mut mpc = mpc_with(MpcConfig {
        support: SupportConfig {
            phases: SupportPhases::ThreeFeet,
            ..SupportConfig::with_margin(SupportMode::Dynamic, Some(margin))
        },
        ..MpcConfig::default()
    });
    let n = mpc.config().horizon_steps;
    let mut sc = Scenario::standing(n);
    sc.contact_plan = one_swing_plan(n, four_foot_steps, 1);
    sc.hook_force_w_n = Vector3::new(-3.0, 2.0, -5.0 * 9.81);
    sc.hook_pos_w_m = sc.com_pos_w_m + Vector3::new(0.55, 0.0, 0.05);
    let weight_n = mpc.srbd().mass_kg * 9.81 - sc.hook_force_w_n.z;
    let sol = mpc.solve(&sc.input()).unwrap().clone();
    assert!(sol.status.is_ok());
    assert!(
        sol.support_slack_max_m < 1e-3,
        "{}",
        sol.support_slack_max_m
    );
    let mut moved = false;
    for k in four_foot_steps..n {
        let zmp = dynamic_zmp(&sol, &sc, k, weight_n);
        let depth = depth_in_fr_swing_triangle(&zmp);
        assert!(depth > margin - 2e-3, "step {k}: dynamic ZMP depth {depth}");
        // The ground forces do shift the ZMP away from the static one.
        let f_sum: Vector3<f64> = sol.force_plan_w()[k].iter().sum();
        moved |= (f_sum.xy() + sc.hook_force_w_n.xy()).norm() > 1.0;
    }
    assert!(moved, "the plan never accelerates the body sideways");
    // Four-foot steps are left free by the three-feet-only rule: the same plan with the
    // constraint on three or four feet differs in the four-foot phase.
    let mut both = mpc_with(MpcConfig {
        support: SupportConfig {
            phases: SupportPhases::ThreeOrFourFeet,
            ..SupportConfig::with_margin(SupportMode::Dynamic, Some(0.12))
        },
        ..MpcConfig::default()
    });
    let mut three = mpc_with(MpcConfig {
        support: SupportConfig {
            phases: SupportPhases::ThreeFeet,
            ..SupportConfig::with_margin(SupportMode::Dynamic, Some(0.12))
        },
        ..MpcConfig::default()
    });
    let mut sc4 = Scenario::standing(n);
    sc4.com_pos_w_m.y = 0.05; // 0.084 m from the left edge: inside a 0.12 m margin only when moved
    let free = three.solve(&sc4.input()).unwrap().clone();
    let held = both.solve(&sc4.input()).unwrap().clone();
    assert!(
        free.support_slack_max_m < 1e-6,
        "{}",
        free.support_slack_max_m
    );
    // Step 0's dynamic ZMP (its forces are applied now): free near the CoM (y = 0.05), held
    // within the rectangle shrunk by 0.12 m (|y| <= 0.014) up to the slack.
    let weight_n = mpc.srbd().mass_kg * 9.81;
    let y_free = dynamic_zmp(&free, &sc4, 0, weight_n).y;
    let y_held = dynamic_zmp(&held, &sc4, 0, weight_n).y;
    assert!(y_free > 0.04, "unconstrained ZMP at y = {y_free}");
    assert!(
        y_held < FOOT_Y_M - 0.12 + held.support_slack_max_m + 1e-3,
        "four-foot constraint left the ZMP at y = {y_held} (slack {})",
        held.support_slack_max_m
    );
}

/// An arm model without coupling (no payload mass in its outputs, no trunk input): the
/// arm-aware MPC must plan the plain MPC's forces, with the measured hook force held.
fn uncoupled_arm(payload_kg: f64) -> pacc_mpc::mpc::ArmPrediction {
    use pacc_metrics::{ArmLinearModel, ArmMatrices, OutputMatrices};
    let arm = ArmMatrices::decoupled([0.3, 0.2, 0.1], [10.0, 12.0, 10.0], [1.0, 1.0, 1.0]);
    pacc_mpc::mpc::ArmPrediction {
        model: ArmLinearModel::new(arm, OutputMatrices::zeros(3)).unwrap(),
        equilibrium_rad: [0.0, 0.3, -0.2],
        payload_mass_kg: payload_kg,
    }
}

#[test]
fn arm_aware_without_coupling_plans_the_plain_forces() {
    for (zmp, phases) in [
        (SupportMode::Dynamic, SupportPhases::ThreeFeet),
        (SupportMode::Static, SupportPhases::ThreeOrFourFeet),
    ] {
        let plain = MpcConfig {
            horizon_steps: 20,
            step_s: 0.04,
            support: SupportConfig {
                mode: zmp,
                phases,
                ..SupportConfig::default()
            },
            tolerance: 1e-9,
            ..MpcConfig::default()
        };
        let aware = MpcConfig {
            arm_prediction: Some(uncoupled_arm(3.0)),
            ..plain.clone()
        };
        let n = plain.horizon_steps;
        let mut sc = Scenario::standing(n);
        for k in 4..10 {
            sc.contact_plan[k][1] = false;
        }
        sc.com_vel_w_mps = Vector3::new(0.08, 0.01, 0.0);
        sc.com_vel_ref_w_mps = Vector3::new(0.1, 0.0, 0.0);
        sc.rpy_rad = Vector3::new(0.02, -0.01, 0.05);
        sc.hook_force_w_n = Vector3::new(1.5, -0.5, -30.0);
        sc.hook_pos_w_m = Vector3::new(0.5, 0.0, HEIGHT_M + 0.05);
        let mut a = mpc_with(plain);
        let mut b = mpc_with(aware);
        let pa = a.solve(&sc.input()).unwrap().clone();
        let pb = b.solve(&sc.input()).unwrap().clone();
        assert!(
            pa.status.is_ok() && pb.status.is_ok(),
            "{:?} {:?}",
            pa.status,
            pb.status
        );
        let worst = pa
            .force_plan_w()
            .iter()
            .zip(pb.force_plan_w())
            .flat_map(|(x, y)| x.iter().zip(y).map(|(f, g)| (f - g).norm()))
            .fold(0.0, f64::max);
        assert!(worst < 1e-3, "{zmp:?}: forces differ by {worst} N");
        for f in pb.hook_force_plan_w_n() {
            assert!((f - sc.hook_force_w_n).norm() < 1e-9, "held force {f:?}");
        }
    }
}
