//! The QP backends give the same answers on the same data: forces within 0.01 N of each other
//! and objectives within 1e-6 (relative), over plans with every swing leg, payloads, moving
//! and tilted states, with and without the support constraint, at the three horizons the
//! controller uses. Closed-loop data from MuJoCo episodes is checked in pacc-runner's tests.

use nalgebra::Vector3;
use pacc_metrics::{ArmLinearModel, ArmMatrices, OutputMatrices};
use pacc_mpc::mpc::{
    ArmPrediction, BackendComparison, BackendVerdict, Mpc, MpcConfig, MpcInput, QpBackend,
    SolveStatus, SrbdParams, SupportConfig, SupportMode,
};

const HEIGHT_M: f64 = 0.35;

/// The test's own single rigid body (26.138 kg, diag (0.25, 1.5, 1.55) kg m^2): the QPs are the
/// test's data, fixed whatever the robot presets become.
fn srbd() -> SrbdParams {
    SrbdParams {
        mass_kg: 26.138,
        inertia_b_kgm2: nalgebra::Matrix3::from_diagonal(&Vector3::new(0.25, 1.5, 1.55)),
    }
}
/// Tolerance of both backends for the comparison.
const TIGHT_TOL: f64 = 1e-10;
const FORCE_TOL_N: f64 = 0.01;
const OBJECTIVE_REL_TOL: f64 = 1e-6;
/// Largest constraint violation of a full-accuracy reference answer.
const REFERENCE_VIOLATION_MAX: f64 = 1e-8;

/// Nominal feet, shifted by `dx` along x.
fn feet(dx: f64) -> [Vector3<f64>; 4] {
    [
        Vector3::new(0.2399 + dx, 0.134, 0.0),
        Vector3::new(0.2399 + dx, -0.134, 0.0),
        Vector3::new(-0.2399 + dx, 0.134, 0.0),
        Vector3::new(-0.2399 + dx, -0.134, 0.0),
    ]
}

/// Case `i` of a deterministic family: a crawl-like plan (leg `i % 4` swings from step
/// `i % 3`, a second leg near the end in odd cases, none every fifth case), a payload of
/// 0-50 N ahead of the CoM, a moving and slightly tilted state.
fn case_input(
    i: usize,
    n: usize,
    plan: &mut Vec<[bool; 4]>,
    foot_pos: &mut Vec<[Vector3<f64>; 4]>,
) {
    plan.clear();
    foot_pos.clear();
    let swing = i % 4;
    for k in 0..n {
        let mut c = [true; 4];
        if !i.is_multiple_of(5) && k >= i % 3 && k < n - 1 {
            c[swing] = false;
        }
        if i % 2 == 1 && k + 2 >= n {
            c[(swing + 2) % 4] = false;
        }
        plan.push(c);
        let mut f = feet(0.0);
        if !c[swing] {
            f[swing].x += 0.08;
        }
        foot_pos.push(f);
    }
}

fn input_for<'a>(
    i: usize,
    plan: &'a [[bool; 4]],
    foot_pos: &'a [[Vector3<f64>; 4]],
) -> MpcInput<'a> {
    let s = i as f64;
    let com = Vector3::new(
        0.01 * (s * 0.7).sin(),
        0.005 * (s * 1.3).cos(),
        HEIGHT_M - 0.01,
    );
    MpcInput {
        com_pos_w_m: com,
        com_vel_w_mps: Vector3::new(0.1 + 0.05 * (s * 0.9).sin(), 0.02 * s.cos(), 0.01),
        rpy_rad: Vector3::new(0.02 * s.sin(), -0.03 * (0.5 * s).cos(), 0.1 * s.sin()),
        angvel_w_radps: Vector3::new(0.1 * (2.0 * s).sin(), 0.05, -0.1 * s.cos()),
        com_vel_ref_w_mps: Vector3::new(0.1, 0.0, 0.0),
        yaw_rate_ref_radps: if i.is_multiple_of(3) { 0.2 } else { 0.0 },
        com_height_ref_m: HEIGHT_M,
        rpy_ref_rad: Vector3::new(0.0, 0.0, 0.1 * s.sin()),
        contact_plan: plan,
        foot_pos_w_m: foot_pos,
        hook_force_w_n: Vector3::new(0.0, 0.0, -10.0 * (i % 6) as f64),
        hook_pos_w_m: com + Vector3::new(0.55, 0.0, 0.05),
        ext_torque_w_nm: Vector3::zeros(),
        // Read by the arm-aware prediction only.
        arm_q_rad: [0.05 * s.sin(), 0.25 + 0.03 * s.cos(), -0.02],
        arm_dq_radps: [0.1 * (2.0 * s).sin(), -0.2 * s.cos(), 0.05],
    }
}

/// A 3-joint arm carrying `payload_kg` 0.5 m ahead of the yaw joint and 0.3 m below pitch
/// joint 2 (the test's own data): joints couple to the trunk's lateral, forward and pitching
/// motion.
fn arm_prediction(payload_kg: f64) -> ArmPrediction {
    let (ahead, below) = (0.5, 0.3);
    let mut arm = ArmMatrices::decoupled(
        [
            0.02 + payload_kg * ahead * ahead,
            0.02 + payload_kg * below * below,
            0.01,
        ],
        [10.0, 12.0, 10.0],
        [1.0, 0.5, 1.0],
    );
    arm.mass_kgm2[1][2] = 0.005;
    arm.mass_kgm2[2][1] = 0.005;
    arm.base_acc_gain[0][1] = -payload_kg * ahead;
    arm.base_acc_gain[1][0] = payload_kg * below;
    arm.base_acc_gain[1][4] = payload_kg * below * ahead;
    arm.base_rot_gain_nm_per_rad[1][1] = 2.0;
    let mut out = OutputMatrices::zeros(3);
    out.c_xdd[0][1] = payload_kg * below;
    out.c_xdd[1][0] = -payload_kg * ahead;
    out.c_xdd[2][1] = -payload_kg * 0.1;
    for i in 0..3 {
        out.c_a[i][i] = -payload_kg;
    }
    out.c_a[2][4] = payload_kg * ahead;
    ArmPrediction {
        model: ArmLinearModel::new(arm, out).unwrap(),
        equilibrium_rad: [0.0, 0.25, -0.1],
        payload_mass_kg: payload_kg,
    }
}

/// Running comparison of Clarabel (reference) and the Riccati backend.
#[derive(Default)]
struct Agreement {
    worst_force_n: f64,
    worst_objective: f64,
    /// Cases where Clarabel's answer is not a full-accuracy reference (measured: constraint
    /// violations up to 3e-7 after 39 iterations, its objective then below the feasible
    /// optimum): only the objectives are compared.
    reference_inaccurate: usize,
}

impl Agreement {
    fn add(&mut self, what: &str, cmp: &BackendComparison) {
        assert_eq!(cmp.results[0].backend, QpBackend::Clarabel);
        match cmp.verdict(FORCE_TOL_N, OBJECTIVE_REL_TOL, REFERENCE_VIOLATION_MAX) {
            BackendVerdict::Agree => {
                self.worst_force_n = self.worst_force_n.max(cmp.max_force_diff_n)
            }
            BackendVerdict::ReferenceInaccurate => self.reference_inaccurate += 1,
            BackendVerdict::Disagree(why) => panic!("{what}: {why}"),
        }
        self.worst_objective = self.worst_objective.max(cmp.objective_rel_diff());
    }

    /// Prints the worst differences; at most a tenth of the cases may lack a full-accuracy
    /// reference.
    fn finish(&self, label: &str, cases: usize) {
        println!(
            "{label}: {cases} QPs, max force difference {:.2e} N, max objective difference \
             {:.2e}, {} without a full-accuracy reference",
            self.worst_force_n, self.worst_objective, self.reference_inaccurate
        );
        assert!(
            self.reference_inaccurate * 10 <= cases,
            "{label}: Clarabel reached full accuracy in only {} of {cases} QPs",
            cases - self.reference_inaccurate
        );
    }
}

fn check_config(label: &str, config: MpcConfig, cases: usize) {
    let mut mpc = Mpc::new(srbd(), config).unwrap();
    let n = mpc.config().horizon_steps;
    let (mut plan, mut foot_pos) = (Vec::new(), Vec::new());
    let mut check = Agreement::default();
    for i in 0..cases {
        case_input(i, n, &mut plan, &mut foot_pos);
        mpc.solve(&input_for(i, &plan, &foot_pos)).unwrap();
        check.add(&format!("{label} case {i}"), &mpc.compare_backends());
    }
    check.finish(label, cases);
}

#[test]
fn backends_agree_at_every_horizon_with_and_without_support() {
    for (steps, dt_s) in [(10, 0.05), (12, 0.02), (25, 0.02)] {
        for support in [Some(0.02), None] {
            let config = MpcConfig {
                horizon_steps: steps,
                step_s: dt_s,
                support: SupportConfig::with_margin(SupportMode::Static, support),
                tolerance: TIGHT_TOL,
                ..MpcConfig::default()
            };
            check_config(&format!("{steps}x{dt_s} support {support:?}"), config, 24);
        }
    }
}

#[test]
fn backends_agree_with_the_arm_aware_prediction() {
    // The pacc horizon with dynamic-ZMP rows, the default one with static rows; 2 and 5 kg.
    for (steps, dt_s, zmp, payload_kg) in [
        (20, 0.04, SupportMode::Dynamic, 2.0),
        (20, 0.04, SupportMode::Dynamic, 5.0),
        (10, 0.05, SupportMode::Static, 5.0),
    ] {
        for support in [Some(0.02), None] {
            let config = MpcConfig {
                horizon_steps: steps,
                step_s: dt_s,
                support: SupportConfig::with_margin(zmp, support),
                tolerance: TIGHT_TOL,
                arm_prediction: Some(arm_prediction(payload_kg)),
                ..MpcConfig::default()
            };
            let label = format!("arm-aware {payload_kg} kg {steps}x{dt_s} {zmp:?} {support:?}");
            check_config(&label, config, 24);
        }
    }
}

#[test]
fn backends_agree_with_a_lower_force_bound() {
    // f_min > 0 adds the sixth force row per leg.
    let mut config = MpcConfig {
        tolerance: TIGHT_TOL,
        ..MpcConfig::default()
    };
    config.forces.min_normal_n = 5.0;
    check_config("f_min 5 N", config, 12);
}

#[test]
fn riccati_iteration_limit_fails_cleanly_with_the_shifted_plan() {
    let config = MpcConfig {
        backend: QpBackend::Riccati,
        ..MpcConfig::default()
    };
    let mut mpc = Mpc::new(srbd(), config).unwrap();
    let n = mpc.config().horizon_steps;
    let (mut plan, mut foot_pos) = (Vec::new(), Vec::new());
    case_input(1, n, &mut plan, &mut foot_pos);
    let first = mpc.solve(&input_for(1, &plan, &foot_pos)).unwrap().clone();
    assert_eq!(first.status, SolveStatus::Solved);
    mpc.set_max_iter(1).unwrap();
    let failed = mpc.solve(&input_for(1, &plan, &foot_pos)).unwrap().clone();
    assert_eq!(failed.status, SolveStatus::Failed("iteration limit"));
    assert_eq!(mpc.stats().failures, 1);
    // The previous plan advanced by one step (legs in swing now zeroed).
    for (leg, f) in failed.grf_w_n.iter().enumerate() {
        let expected = if plan[0][leg] {
            first.force_plan_w()[1][leg]
        } else {
            Vector3::zeros()
        };
        assert_eq!(*f, expected, "leg {leg}");
    }
}

/// A sequence of related QPs, as the controller solves them: the state advances one step of
/// the horizon between solves and a crawl's legs lift off and land, so the Riccati backend
/// starts from its previous answer (`MpcConfig::warm_start`). Its warm-started answers agree
/// with Clarabel's as the cold ones do, and most solves converge from the warm start.
#[test]
fn warm_started_sequences_agree() {
    for (steps, dt_s, zmp, arm) in [
        (12, 0.02, SupportMode::Static, None),
        (25, 0.02, SupportMode::Dynamic, None),
        (10, 0.04, SupportMode::Dynamic, Some(arm_prediction(2.0))),
    ] {
        let config = MpcConfig {
            horizon_steps: steps,
            step_s: dt_s,
            support: SupportConfig::with_margin(zmp, Some(0.02)),
            tolerance: TIGHT_TOL,
            arm_prediction: arm,
            ..MpcConfig::default()
        };
        assert!(config.warm_start);
        let mut mpc = Mpc::new(srbd(), config).unwrap();
        let label = format!("warm {steps}x{dt_s} {zmp:?}");
        let cases = 30;
        let mut check = Agreement::default();
        let (mut plan, mut foot_pos) = (Vec::new(), Vec::new());
        for i in 0..cases {
            // A leg swings for 8 steps of every 12, one leg after the other.
            plan.clear();
            foot_pos.clear();
            for k in 0..steps {
                let t = i + k;
                let mut c = [true; 4];
                if t % 12 < 8 {
                    c[(t / 12) % 4] = false;
                }
                plan.push(c);
                foot_pos.push(feet(0.1 * dt_s * i as f64));
            }
            let s = i as f64 * dt_s;
            let com = Vector3::new(0.1 * s, 0.005 * (3.0 * s).sin(), HEIGHT_M - 0.01);
            let input = MpcInput {
                com_pos_w_m: com,
                com_vel_w_mps: Vector3::new(0.1, 0.015 * (3.0 * s).cos(), 0.0),
                rpy_rad: Vector3::new(0.01 * (2.0 * s).sin(), -0.01, 0.0),
                angvel_w_radps: Vector3::new(0.02 * (2.0 * s).cos(), 0.0, 0.0),
                com_vel_ref_w_mps: Vector3::new(0.1, 0.0, 0.0),
                yaw_rate_ref_radps: 0.0,
                com_height_ref_m: HEIGHT_M,
                rpy_ref_rad: Vector3::zeros(),
                contact_plan: &plan,
                foot_pos_w_m: &foot_pos,
                hook_force_w_n: Vector3::new(0.0, 0.0, -20.0),
                hook_pos_w_m: com + Vector3::new(0.55, 0.0, 0.05),
                ext_torque_w_nm: Vector3::zeros(),
                arm_q_rad: [0.0, 0.25 + 0.01 * s.sin(), -0.1],
                arm_dq_radps: [0.0, 0.01 * s.cos(), 0.0],
            };
            mpc.solve(&input).unwrap();
            check.add(&format!("{label} case {i}"), &mpc.compare_backends());
        }
        check.finish(&label, cases);
        let stats = mpc.stats();
        println!(
            "{label}: {} warm solves, {} repeated cold",
            stats.warm_starts, stats.warm_retries
        );
        assert!(
            stats.warm_starts * 2 >= cases as u64,
            "{label}: only {} of {cases} solves converged from the warm start",
            stats.warm_starts
        );
    }
}
