//! Times the SRBD MPC along a crawl with the arm's payload wrench.
//!
//! ```text
//! cargo run --release -p pacc-mpc --example solve_stats             # backends, default and 2x horizon
//! cargo run --release -p pacc-mpc --example solve_stats -- --sweep  # + settings sweep
//! cargo run --release -p pacc-mpc --example solve_stats -- --backends-only [--repeats R]
//! cargo run --release -p pacc-mpc --example solve_stats -- --backends-only --dump DIR [--dump-every N]
//! cargo run --release -p pacc-mpc --example solve_stats -- --backends-only --no-warm-start
//! cargo run --release -p pacc-mpc --example solve_stats -- --riccati-only [--repeats R]
//! ```
//!
//! `--riccati-only` is `--backends-only` with the Riccati backend alone (the recording still
//! uses Clarabel). `--no-warm-start` solves every QP of the Riccati backend from the cold start
//! (`MpcConfig::warm_start` off); `warm_starts` and `warm_retries` count the solves that
//! converged from the previous answer and those repeated cold.
//!
//! Backends: the closed loop below (driven by Clarabel) is recorded once per horizon
//! (10 x 0.05 s, 12 x 0.02 s, 25 x 0.02 s) and the same sequence of MPC inputs is then solved
//! with every backend in this process, `--repeats` times (default 3, the per-solve median and
//! 99th percentile over all repeats). One line per backend,
//! `backend=NAME solve_us_median=X solve_us_p99=Y iterations_median=Z`, then
//! `speedup_median=R` (Clarabel's median over the Riccati backend's) and the largest force
//! difference between the backends' step-0 forces. `solver_us_median` is the time in the QP
//! backend alone (`MpcSolution::solver_time_s`), `solve_us_*` all of `Mpc::solve`.
//!
//! `--dump DIR` also writes every `N`th QP of each recorded sequence (`--dump-every N`, default
//! 10: 300 QPs per horizon, about 40 MB in all) to `DIR/<steps>x<dt>/qps.jsonl`, one JSON object
//! a line with the QP in Clarabel's form (`pacc_mpc::mpc::QpData`) and both backends' answers
//! and per-QP median times over the repeats; the format is described in `docs/benchmarks.md`
//! ("Against the public solvers") and read by `scripts/peer_bench.py`.
//!
//! A closed loop on the MPC's own model: a 0.5 Hz crawl (duty 0.8, lift-off order FL, RR, FR,
//! RL, 0.25 cycle apart, after 1 s of standing) at 0.1 m/s with a 2 kg payload at the hook,
//! (0, 0, -35) N at (0.55, 0, 0.05) m from the CoM. The MPC is solved every 20 ms (50 Hz) and
//! its step-0 forces drive a 1 ms rigid-body integration until the next solve. Each block
//! prints `key=value` lines, the default horizon first, then twice the default horizon.
//! `--sweep` adds variants of the settings (tolerance, equilibration, support constraint,
//! step length) and a condensed formulation of the same QP for comparison.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT};
use nalgebra::{DMatrix, Matrix3, Rotation3, Vector3};
use pacc_mpc::mpc::{
    Mpc, MpcConfig, MpcInput, QpBackend, QpData, SrbdParams, SupportConfig, SupportMode,
    GRAVITY_MPS2,
};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Solves per run.
const SOLVES: usize = 3000;
/// MPC period [s].
const MPC_PERIOD_S: f64 = 0.02;
/// Integration step of the plant [s].
const PLANT_DT_S: f64 = 0.001;
/// Commanded forward speed [m/s].
const SPEED_MPS: f64 = 0.1;
const HEIGHT_M: f64 = 0.35;
/// Nominal foot positions relative to the CoM (xy), FL, FR, RL, RR [m].
const NOMINAL_FOOT_XY_M: [[f64; 2]; 4] = [
    [0.2399, 0.134],
    [0.2399, -0.134],
    [-0.2399, 0.134],
    [-0.2399, -0.134],
];

/// Crawl clock: leg `i` swings during cycle phase [lift_off[i], lift_off[i] + 1 - duty).
struct Crawl {
    freq_hz: f64,
    duty: f64,
    lift_off_phase: [f64; 4],
    start_s: f64,
}

impl Crawl {
    fn new() -> Self {
        // FL, FR, RL, RR lift off at phases 0, 0.5, 0.75, 0.25: order FL, RR, FR, RL.
        Self {
            freq_hz: 0.5,
            duty: 0.8,
            lift_off_phase: [0.0, 0.5, 0.75, 0.25],
            start_s: 1.0,
        }
    }

    fn in_stance(&self, leg: usize, t_s: f64) -> bool {
        if t_s < self.start_s {
            return true;
        }
        let phase =
            ((t_s - self.start_s) * self.freq_hz - self.lift_off_phase[leg]).rem_euclid(1.0);
        phase >= 1.0 - self.duty
    }

    /// Next touchdown time of `leg` after `t_s` (if in swing: the end of this swing).
    fn next_touchdown_s(&self, leg: usize, t_s: f64) -> f64 {
        let t = t_s.max(self.start_s);
        let cycle = 1.0 / self.freq_hz;
        let phase = ((t - self.start_s) * self.freq_hz - self.lift_off_phase[leg]).rem_euclid(1.0);
        let to_touchdown = (1.0 - self.duty - phase).rem_euclid(1.0);
        t + to_touchdown * cycle
    }

    fn stance_duration_s(&self) -> f64 {
        self.duty / self.freq_hz
    }
}

/// Rigid-body plant state (small-angle attitude, as in the MPC model).
#[derive(Clone, Copy)]
struct Body {
    rpy_rad: Vector3<f64>,
    com_pos_w_m: Vector3<f64>,
    angvel_w_radps: Vector3<f64>,
    com_vel_w_mps: Vector3<f64>,
}

/// An owned copy of one MPC input (the replayed sequence).
struct RecordedInput {
    input: MpcInput<'static>,
    contact_plan: Vec<[bool; 4]>,
    foot_pos_w_m: Vec<[Vector3<f64>; 4]>,
}

impl RecordedInput {
    fn of(input: &MpcInput) -> Self {
        Self {
            input: MpcInput {
                com_pos_w_m: input.com_pos_w_m,
                com_vel_w_mps: input.com_vel_w_mps,
                rpy_rad: input.rpy_rad,
                angvel_w_radps: input.angvel_w_radps,
                com_vel_ref_w_mps: input.com_vel_ref_w_mps,
                yaw_rate_ref_radps: input.yaw_rate_ref_radps,
                com_height_ref_m: input.com_height_ref_m,
                rpy_ref_rad: input.rpy_ref_rad,
                contact_plan: &[],
                foot_pos_w_m: &[],
                hook_force_w_n: input.hook_force_w_n,
                hook_pos_w_m: input.hook_pos_w_m,
                ext_torque_w_nm: input.ext_torque_w_nm,
                arm_q_rad: input.arm_q_rad,
                arm_dq_radps: input.arm_dq_radps,
            },
            contact_plan: input.contact_plan.to_vec(),
            foot_pos_w_m: input.foot_pos_w_m.to_vec(),
        }
    }

    fn input(&self) -> MpcInput<'_> {
        MpcInput {
            contact_plan: &self.contact_plan,
            foot_pos_w_m: &self.foot_pos_w_m,
            ..self.input
        }
    }
}

struct RunStats {
    inputs: Vec<RecordedInput>,
    solve_us: Vec<f64>,
    solver_us: Vec<f64>,
    iterations: Vec<u32>,
    failures: u64,
    mean_speed_mps: f64,
    max_slack_m: f64,
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let idx = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[idx]
}

fn touchdown_point(
    crawl: &Crawl,
    leg: usize,
    com_pos_w_m: &Vector3<f64>,
    now_s: f64,
    t_td_s: f64,
) -> Vector3<f64> {
    let ahead = SPEED_MPS * (t_td_s - now_s) + SPEED_MPS * crawl.stance_duration_s() / 2.0;
    Vector3::new(
        com_pos_w_m.x + NOMINAL_FOOT_XY_M[leg][0] + ahead,
        com_pos_w_m.y + NOMINAL_FOOT_XY_M[leg][1],
        0.0,
    )
}

fn run(srbd: &SrbdParams, config: MpcConfig) -> RunStats {
    let crawl = Crawl::new();
    let n = config.horizon_steps;
    let dt = config.step_s;
    let mut mpc = Mpc::new(srbd.clone(), config).expect("valid config");
    let inertia_inv_b = srbd.inertia_b_kgm2.try_inverse().unwrap();
    let mut body = Body {
        rpy_rad: Vector3::zeros(),
        com_pos_w_m: Vector3::new(0.0, 0.0, HEIGHT_M),
        angvel_w_radps: Vector3::zeros(),
        com_vel_w_mps: Vector3::zeros(),
    };
    let mut feet_w: [Vector3<f64>; 4] = std::array::from_fn(|i| {
        Vector3::new(NOMINAL_FOOT_XY_M[i][0], NOMINAL_FOOT_XY_M[i][1], 0.0)
    });
    let mut was_stance = [true; 4];
    let mut contact_plan = vec![[true; 4]; n];
    let mut foot_pos_w_m = vec![feet_w; n];
    let payload_force_w = Vector3::new(0.0, 0.0, -35.0);
    let hook_offset_b = Vector3::new(0.55, 0.0, 0.05);
    let mut stats = RunStats {
        inputs: Vec::with_capacity(SOLVES),
        solve_us: Vec::with_capacity(SOLVES),
        solver_us: Vec::with_capacity(SOLVES),
        iterations: Vec::with_capacity(SOLVES),
        failures: 0,
        mean_speed_mps: 0.0,
        max_slack_m: 0.0,
    };
    let x_start = body.com_pos_w_m.x;
    let mut t = 0.0;
    for _ in 0..SOLVES {
        // Touchdowns since the last solve move the foot to its planned point.
        for leg in 0..4 {
            let stance = crawl.in_stance(leg, t);
            if stance && !was_stance[leg] {
                feet_w[leg] = touchdown_point(&crawl, leg, &body.com_pos_w_m, t, t);
            }
            was_stance[leg] = stance;
        }
        for k in 0..n {
            for leg in 0..4 {
                contact_plan[k][leg] = crawl.in_stance(leg, t + k as f64 * dt);
                // The first swing sample in steps 0..=k decides the foot's planned point.
                let first_swing = (0..=k).find(|&j| !crawl.in_stance(leg, t + j as f64 * dt));
                foot_pos_w_m[k][leg] = match first_swing {
                    None => feet_w[leg],
                    Some(j) => {
                        let t_td = crawl.next_touchdown_s(leg, t + j as f64 * dt);
                        touchdown_point(&crawl, leg, &body.com_pos_w_m, t, t_td)
                    }
                };
            }
        }
        let yaw = body.rpy_rad.z;
        let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
        let hook_pos_w_m = body.com_pos_w_m + rz * hook_offset_b;
        let input = MpcInput {
            com_pos_w_m: body.com_pos_w_m,
            com_vel_w_mps: body.com_vel_w_mps,
            rpy_rad: body.rpy_rad,
            angvel_w_radps: body.angvel_w_radps,
            com_vel_ref_w_mps: rz * Vector3::new(SPEED_MPS, 0.0, 0.0),
            yaw_rate_ref_radps: 0.0,
            com_height_ref_m: HEIGHT_M,
            rpy_ref_rad: Vector3::new(0.0, 0.0, yaw),
            contact_plan: &contact_plan,
            foot_pos_w_m: &foot_pos_w_m,
            hook_force_w_n: payload_force_w,
            hook_pos_w_m,
            ext_torque_w_nm: Vector3::zeros(),
            arm_q_rad: [0.0; 3],
            arm_dq_radps: [0.0; 3],
        };
        stats.inputs.push(RecordedInput::of(&input));
        let sol = mpc.solve(&input).expect("finite input");
        stats.solve_us.push(sol.solve_time_s * 1e6);
        stats.solver_us.push(sol.solver_time_s * 1e6);
        stats.iterations.push(sol.iterations);
        stats.max_slack_m = stats.max_slack_m.max(sol.support_slack_max_m);
        let forces = sol.grf_w_n;
        // Plant: the same rigid body, forces held until the next solve.
        let steps = (MPC_PERIOD_S / PLANT_DT_S).round() as usize;
        for _ in 0..steps {
            let rz = *Rotation3::from_axis_angle(&Vector3::z_axis(), body.rpy_rad.z).matrix();
            let iw_inv = rz * inertia_inv_b * rz.transpose();
            let mut force = payload_force_w + Vector3::new(0.0, 0.0, -srbd.mass_kg * GRAVITY_MPS2);
            let mut moment = (hook_pos_w_m - body.com_pos_w_m).cross(&payload_force_w);
            for leg in 0..4 {
                if crawl.in_stance(leg, t) {
                    force += forces[leg];
                    moment += (feet_w[leg] - body.com_pos_w_m).cross(&forces[leg]);
                }
            }
            body.com_vel_w_mps += force / srbd.mass_kg * PLANT_DT_S;
            body.com_pos_w_m += body.com_vel_w_mps * PLANT_DT_S;
            body.angvel_w_radps += iw_inv * moment * PLANT_DT_S;
            body.rpy_rad += rz.transpose() * body.angvel_w_radps * PLANT_DT_S;
            t += PLANT_DT_S;
        }
    }
    stats.failures = mpc.stats().failures;
    stats.mean_speed_mps = (body.com_pos_w_m.x - x_start) / (t - crawl.start_s);
    stats
}

fn report(label: &str, config: &MpcConfig, s: &RunStats) {
    let mut us = s.solve_us.clone();
    us.sort_by(f64::total_cmp);
    let mut solver = s.solver_us.clone();
    solver.sort_by(f64::total_cmp);
    let mut it = s.iterations.clone();
    it.sort_unstable();
    println!("run={label}");
    println!("horizon_steps={}", config.horizon_steps);
    println!("dt_s={}", config.step_s);
    println!("solve_us_median={:.1}", percentile(&us, 0.5));
    println!("solve_us_p99={:.1}", percentile(&us, 0.99));
    println!("solve_us_max={:.1}", us[us.len() - 1]);
    println!("iterations_median={}", it[it.len() / 2]);
    println!("iterations_max={}", it[it.len() - 1]);
    println!("backend={}", config.backend.name());
    println!("solver_wall_us_median={:.1}", percentile(&solver, 0.5));
    println!("failures={}", s.failures);
    println!("mean_speed_mps={:.4}", s.mean_speed_mps);
    println!("support_slack_max_m={:.4}", s.max_slack_m);
    println!();
}

/// Condensed form of the same MPC (inputs only, states eliminated) for a standing four-foot
/// snapshot: dense P (12N x 12N) and the force rows. Returns (median Clarabel solve time
/// [us], median iterations, time to form P [us]). The condensing itself is timed separately.
fn condensed_snapshot(srbd: &SrbdParams, config: &MpcConfig) -> (f64, u32, f64) {
    let n = config.horizon_steps;
    let dt = config.step_s;
    let m = srbd.mass_kg;
    let iw_inv = srbd.inertia_b_kgm2.try_inverse().unwrap();
    // Discrete A (12x12) and B (12x12) at yaw 0, standing.
    let mut a = DMatrix::<f64>::identity(12, 12);
    for j in 0..3 {
        a[(j, 6 + j)] = dt;
        a[(3 + j, 9 + j)] = dt;
    }
    let mut b = DMatrix::<f64>::zeros(12, 12);
    for (leg, xy) in NOMINAL_FOOT_XY_M.iter().enumerate() {
        let lever = Vector3::new(xy[0], xy[1], -HEIGHT_M);
        let ang: Matrix3<f64> = iw_inv * lever.cross_matrix();
        for r in 0..3 {
            for c in 0..3 {
                b[(r, leg * 3 + c)] = 0.5 * dt * dt * ang[(r, c)];
                b[(6 + r, leg * 3 + c)] = dt * ang[(r, c)];
            }
            b[(3 + r, leg * 3 + r)] = 0.5 * dt * dt / m;
            b[(9 + r, leg * 3 + r)] = dt / m;
        }
    }
    let w = &config.weights;
    let mut qd = [0.0; 12];
    for j in 0..3 {
        qd[j] = w.attitude_per_rad2[j];
        qd[3 + j] = w.position_per_m2[j];
        qd[6 + j] = w.angular_velocity_s2_per_rad2[j];
        qd[9 + j] = w.velocity_s2_per_m2[j];
    }
    let start = Instant::now();
    // Su: block (k, j) = A^(k-j) B for j <= k.
    let nu = 12 * n;
    let mut su = DMatrix::<f64>::zeros(12 * n, nu);
    let mut apow_b = vec![b.clone()];
    for i in 1..n {
        apow_b.push(&a * &apow_b[i - 1]);
    }
    for k in 0..n {
        for j in 0..=k {
            su.view_mut((12 * k, 12 * j), (12, 12))
                .copy_from(&apow_b[k - j]);
        }
    }
    let qbar = DMatrix::from_diagonal(&nalgebra::DVector::from_fn(12 * n, |i, _| qd[i % 12]));
    let mut p = 2.0 * su.transpose() * &qbar * &su;
    for i in 0..nu {
        p[(i, i)] += 2.0 * w.force_per_n2;
    }
    let condense_us = start.elapsed().as_secs_f64() * 1e6;
    // Upper-triangular CSC of P.
    let mut colptr = vec![0];
    let mut rowval = vec![];
    let mut nzval = vec![];
    for c in 0..nu {
        for r in 0..=c {
            rowval.push(r);
            nzval.push(p[(r, c)]);
        }
        colptr.push(rowval.len());
    }
    let p_csc = CscMatrix::new(nu, nu, colptr, rowval, nzval);
    // Gradient: hold the weight against gravity (q from the gravity drift).
    let q: Vec<f64> = (0..nu)
        .map(|i| {
            if i % 3 == 2 {
                -2.0 * w.force_per_n2 * m * GRAVITY_MPS2 / 4.0 - 50.0
            } else {
                0.0
            }
        })
        .collect();
    let mu = config.forces.friction_coefficient;
    let mut trip = vec![];
    let mut bvec = vec![];
    for leg in 0..(4 * n) {
        let (fx, fy, fz) = (3 * leg, 3 * leg + 1, 3 * leg + 2);
        let r0 = bvec.len();
        for (r, (col, sign)) in [(fx, 1.0), (fx, -1.0), (fy, 1.0), (fy, -1.0)]
            .iter()
            .enumerate()
        {
            trip.push((r0 + r, *col, *sign));
            trip.push((r0 + r, fz, -mu));
            bvec.push(0.0);
        }
        trip.push((r0 + 4, fz, -1.0));
        bvec.push(-config.forces.min_normal_n);
        trip.push((r0 + 5, fz, 1.0));
        bvec.push(config.forces.max_normal_n);
    }
    let rows = bvec.len();
    let a_csc = CscMatrix::new_from_triplets(
        rows,
        nu,
        trip.iter().map(|t| t.0).collect(),
        trip.iter().map(|t| t.1).collect(),
        trip.iter().map(|t| t.2).collect(),
    );
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .max_iter(config.max_iterations)
        .tol_gap_abs(config.tolerance)
        .tol_gap_rel(config.tolerance)
        .tol_feas(config.tolerance)
        .build()
        .unwrap();
    let cones = [SupportedConeT::NonnegativeConeT(rows)];
    let mut solver = DefaultSolver::new(&p_csc, &q, &a_csc, &bvec, &cones, settings).unwrap();
    let mut times = vec![];
    let mut iters = vec![];
    for i in 0..200 {
        let qi: Vec<f64> = q
            .iter()
            .map(|v| v * (1.0 + 1e-3 * (i % 7) as f64))
            .collect();
        solver.update_q(&qi).unwrap();
        let t0 = Instant::now();
        solver.solve();
        times.push(t0.elapsed().as_secs_f64() * 1e6);
        iters.push(solver.solution.iterations);
    }
    times.sort_by(f64::total_cmp);
    iters.sort_unstable();
    (percentile(&times, 0.5), iters[iters.len() / 2], condense_us)
}

/// Per-backend solve times [us], iterations and step-0 forces of a recorded sequence.
struct Replay {
    /// `Mpc::solve` wall times, repeat after repeat (`repeats * inputs` entries).
    solve_us: Vec<f64>,
    /// Time in the QP backend alone, in the same order.
    solver_us: Vec<f64>,
    iterations: Vec<u32>,
    failures: u64,
    /// Warm solves that converged, and warm solves repeated cold (first repeat).
    warm_starts: u64,
    warm_retries: u64,
    forces: Vec<[Vector3<f64>; 4]>,
}

fn replay(
    srbd: &SrbdParams,
    config: &MpcConfig,
    inputs: &[RecordedInput],
    repeats: usize,
) -> Replay {
    let mut out = Replay {
        solve_us: Vec::with_capacity(inputs.len() * repeats),
        solver_us: Vec::with_capacity(inputs.len() * repeats),
        iterations: Vec::with_capacity(inputs.len()),
        failures: 0,
        warm_starts: 0,
        warm_retries: 0,
        forces: Vec::with_capacity(inputs.len()),
    };
    for r in 0..repeats {
        // A fresh MPC per repeat: every repeat sees the sequence from its start.
        let mut mpc = Mpc::new(srbd.clone(), config.clone()).expect("valid config");
        for rec in inputs {
            let sol = mpc.solve(&rec.input()).expect("finite input");
            out.solve_us.push(sol.solve_time_s * 1e6);
            out.solver_us.push(sol.solver_time_s * 1e6);
            if r == 0 {
                out.iterations.push(sol.iterations);
                out.forces.push(sol.grf_w_n);
            }
        }
        if r == 0 {
            out.failures = mpc.stats().failures;
            out.warm_starts = mpc.stats().warm_starts;
            out.warm_retries = mpc.stats().warm_retries;
        }
    }
    out
}

impl Replay {
    /// Median over the repeats of input `i`'s entries of `times` (`solve_us` or `solver_us`).
    fn median_of_input(&self, times: &[f64], i: usize) -> f64 {
        let len = self.iterations.len();
        let mut v: Vec<f64> = times.iter().skip(i).step_by(len).copied().collect();
        v.sort_by(f64::total_cmp);
        percentile(&v, 0.5)
    }
}

/// Solves the recorded sequence of `config` with every backend and prints one line each;
/// returns the replays in `QpBackend::ALL` order (times in solve order, unsorted).
fn compare_backends(
    label: &str,
    srbd: &SrbdParams,
    config: &MpcConfig,
    inputs: &[RecordedInput],
    repeats: usize,
    backends: &[QpBackend],
) -> Vec<Replay> {
    println!(
        "run={label} horizon_steps={} dt_s={} solves={} repeats={repeats}",
        config.horizon_steps,
        config.step_s,
        inputs.len()
    );
    let mut medians = Vec::new();
    let mut forces = Vec::new();
    let mut replays = Vec::new();
    for &backend in backends {
        let c = MpcConfig {
            backend,
            ..config.clone()
        };
        let r = replay(srbd, &c, inputs, repeats);
        let mut solve_us = r.solve_us.clone();
        solve_us.sort_by(f64::total_cmp);
        let mut solver_us = r.solver_us.clone();
        solver_us.sort_by(f64::total_cmp);
        let mut iterations = r.iterations.clone();
        iterations.sort_unstable();
        let median = percentile(&solve_us, 0.5);
        println!(
            "backend={} solve_us_median={median:.1} solve_us_p99={:.1} iterations_median={} \
             iterations_max={} iterations_mean={:.2} failures={} solver_us_median={:.1} \
             warm_starts={} warm_retries={}",
            backend.name(),
            percentile(&solve_us, 0.99),
            iterations[iterations.len() / 2],
            iterations[iterations.len() - 1],
            iterations.iter().map(|&i| i as f64).sum::<f64>() / iterations.len() as f64,
            r.failures,
            percentile(&solver_us, 0.5),
            r.warm_starts,
            r.warm_retries,
        );
        medians.push(median);
        forces.push(r.forces.clone());
        replays.push(r);
    }
    if replays.len() < 2 {
        println!();
        return replays;
    }
    let max_diff = forces[0]
        .iter()
        .zip(&forces[1])
        .flat_map(|(a, b)| a.iter().zip(b).map(|(fa, fb)| (fa - fb).amax()))
        .fold(0.0, f64::max);
    println!(
        "speedup_median={:.2} step0_force_max_diff_n={max_diff:.2e}",
        medians[0] / medians[1]
    );
    println!();
    replays
}

/// Appends `[v0,v1,...]` to `out`; floats in Rust's shortest round-trip form (valid JSON).
fn json_array<T: std::fmt::Debug>(out: &mut String, values: &[T]) {
    out.push('[');
    for (i, v) in values.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        let _ = write!(out, "{v:?}");
    }
    out.push(']');
}

/// A CSC matrix as `{"colptr":[..],"rowval":[..],"nzval":[..]}`.
fn json_csc(out: &mut String, colptr: &[usize], rowval: &[usize], nzval: &[f64]) {
    out.push_str("{\"colptr\":");
    json_array(out, colptr);
    out.push_str(",\"rowval\":");
    json_array(out, rowval);
    out.push_str(",\"nzval\":");
    json_array(out, nzval);
    out.push('}');
}

/// One dumped QP as a JSON object on one line (the format of `docs/benchmarks.md`).
fn qp_json(
    horizon: &str,
    config: &MpcConfig,
    index: usize,
    qp: &QpData,
    backends: &[(&str, &pacc_mpc::mpc::BackendResult, f64, f64)],
    repeats: usize,
) -> String {
    let mut s = String::with_capacity(64 * 1024);
    let _ = write!(
        s,
        "{{\"format\":\"pacc-mpc-qp/1\",\"horizon\":\"{horizon}\",\"horizon_steps\":{},\
         \"dt_s\":{:?},\"tol\":{:?},\"index\":{index},\"n\":{},\"m\":{},\"n_eq\":{},\
         \"n_ineq\":{},\"P\":",
        qp.horizon_steps, config.step_s, config.tolerance, qp.n, qp.m, qp.n_eq, qp.n_ineq
    );
    json_csc(&mut s, qp.p_colptr, qp.p_rowval, qp.p_nzval);
    s.push_str(",\"q\":");
    json_array(&mut s, qp.q);
    s.push_str(",\"A\":");
    json_csc(&mut s, qp.a_colptr, qp.a_rowval, qp.a_nzval);
    s.push_str(",\"b\":");
    json_array(&mut s, qp.b);
    for (key, result, solve_us, solver_us) in backends {
        let status = match result.status {
            pacc_mpc::mpc::SolveStatus::Solved => "solved",
            pacc_mpc::mpc::SolveStatus::AlmostSolved => "almost_solved",
            pacc_mpc::mpc::SolveStatus::Failed(_) => "failed",
        };
        let _ = write!(
            s,
            ",\"{key}\":{{\"backend\":\"{}\",\"status\":\"{status}\",\"iterations\":{},\
             \"objective\":{:?},\"max_violation\":{:?},\"solver_us_median\":{solver_us:?},\
             \"solve_us_median\":{solve_us:?},\"repeats\":{repeats}}}",
            result.backend.name(),
            result.iterations,
            result.objective,
            result.max_violation,
        );
    }
    s.push('}');
    s
}

/// Writes every `every`th QP of the recorded sequence to `dir/<horizon>/qps.jsonl`, with both
/// backends' answers (re-solved once by `Mpc::compare_backends`) and the per-QP median times
/// of `replays` (in `QpBackend::ALL` order). Returns the file and the number of QPs.
fn dump_qps(
    dir: &Path,
    srbd: &SrbdParams,
    config: &MpcConfig,
    inputs: &[RecordedInput],
    replays: &[Replay],
    every: usize,
    repeats: usize,
) -> std::io::Result<(PathBuf, usize)> {
    let horizon = format!("{}x{}", config.horizon_steps, config.step_s);
    let sub = dir.join(&horizon);
    std::fs::create_dir_all(&sub)?;
    let path = sub.join("qps.jsonl");
    let mut file = std::io::BufWriter::new(std::fs::File::create(&path)?);
    let c = MpcConfig {
        backend: QpBackend::Riccati,
        ..config.clone()
    };
    let mut mpc = Mpc::new(srbd.clone(), c).expect("valid config");
    let clarabel = QpBackend::ALL
        .iter()
        .position(|b| *b == QpBackend::Clarabel)
        .expect("Clarabel backend");
    let riccati = QpBackend::ALL
        .iter()
        .position(|b| *b == QpBackend::Riccati)
        .expect("Riccati backend");
    let mut count = 0;
    for (i, rec) in inputs.iter().enumerate() {
        mpc.solve(&rec.input()).expect("finite input");
        if i % every != 0 {
            continue;
        }
        let cmp = mpc.compare_backends();
        let time = |b: usize| {
            let r = &replays[b];
            (
                r.median_of_input(&r.solve_us, i),
                r.median_of_input(&r.solver_us, i),
            )
        };
        let (ours_solve, ours_solver) = time(riccati);
        let (cl_solve, cl_solver) = time(clarabel);
        let line = qp_json(
            &horizon,
            config,
            i,
            &mpc.qp_data(),
            &[
                ("ours", &cmp.results[riccati], ours_solve, ours_solver),
                ("clarabel_rs", &cmp.results[clarabel], cl_solve, cl_solver),
            ],
            repeats,
        );
        writeln!(file, "{line}")?;
        count += 1;
    }
    file.flush()?;
    Ok((path, count))
}

/// The integer >= 1 after `flag`, or `default` without the flag; exits with 2 on a bad value.
fn count_arg(args: &[String], flag: &str, default: usize) -> usize {
    match args.iter().position(|a| a == flag) {
        Some(i) => args
            .get(i + 1)
            .and_then(|v| v.parse::<usize>().ok())
            .filter(|&r| r >= 1)
            .unwrap_or_else(|| {
                eprintln!("{flag} needs an integer >= 1");
                std::process::exit(2)
            }),
        None => default,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let sweep = args.iter().any(|a| a == "--sweep");
    let riccati_only = args.iter().any(|a| a == "--riccati-only");
    let backends_only = riccati_only || args.iter().any(|a| a == "--backends-only");
    if riccati_only && args.iter().any(|a| a == "--dump") {
        eprintln!("--dump needs both backends (not with --riccati-only)");
        std::process::exit(2)
    }
    let repeats = count_arg(&args, "--repeats", 3);
    let dump_dir = args
        .iter()
        .position(|a| a == "--dump")
        .map(|i| match args.get(i + 1) {
            Some(d) if !d.starts_with("--") => PathBuf::from(d),
            _ => {
                eprintln!("--dump needs a directory");
                std::process::exit(2)
            }
        });
    let dump_every = count_arg(&args, "--dump-every", 10);
    let srbd = SrbdParams::aliengo_with_arm();
    let default = MpcConfig {
        warm_start: !args.iter().any(|a| a == "--no-warm-start"),
        ..MpcConfig::default()
    };
    for (label, steps, dt_s) in [
        ("backends_10x0.05", 10, 0.05),
        ("backends_12x0.02", 12, 0.02),
        ("backends_25x0.02", 25, 0.02),
    ] {
        let config = MpcConfig {
            horizon_steps: steps,
            step_s: dt_s,
            backend: QpBackend::Clarabel,
            ..default.clone()
        };
        let recorded = run(&srbd, config.clone());
        let backends: &[QpBackend] = if riccati_only {
            &[QpBackend::Riccati]
        } else {
            &QpBackend::ALL
        };
        let replays = compare_backends(label, &srbd, &config, &recorded.inputs, repeats, backends);
        if let Some(dir) = &dump_dir {
            match dump_qps(
                dir,
                &srbd,
                &config,
                &recorded.inputs,
                &replays,
                dump_every,
                repeats,
            ) {
                Ok((path, count)) => println!("dump={} qps={count}\n", path.display()),
                Err(e) => {
                    eprintln!("cannot write the dump under {}: {e}", dir.display());
                    std::process::exit(1)
                }
            }
        }
    }
    if backends_only {
        return;
    }
    let runs: Vec<(String, MpcConfig)> = {
        let mut v = vec![
            ("default".to_string(), default.clone()),
            (
                "horizon_2x".to_string(),
                MpcConfig {
                    horizon_steps: 2 * default.horizon_steps,
                    ..default.clone()
                },
            ),
        ];
        if sweep {
            let variant = |label: &str, c: MpcConfig| (label.to_string(), c);
            v.push(variant(
                "no_equilibration",
                MpcConfig {
                    equilibrate: false,
                    ..default.clone()
                },
            ));
            v.push(variant(
                "tol_1e-6",
                MpcConfig {
                    tolerance: 1e-6,
                    ..default.clone()
                },
            ));
            v.push(variant(
                "tol_1e-8",
                MpcConfig {
                    tolerance: 1e-8,
                    ..default.clone()
                },
            ));
            v.push(variant(
                "no_support",
                MpcConfig {
                    support: SupportConfig {
                        mode: SupportMode::Off,
                        ..default.support.clone()
                    },
                    ..default.clone()
                },
            ));
            v.push(variant(
                "no_support_tol_1e-4",
                MpcConfig {
                    support: SupportConfig {
                        mode: SupportMode::Off,
                        ..default.support.clone()
                    },
                    tolerance: 1e-4,
                    ..default.clone()
                },
            ));
            v.push(variant(
                "no_support_8x0.0625",
                MpcConfig {
                    support: SupportConfig {
                        mode: SupportMode::Off,
                        ..default.support.clone()
                    },
                    horizon_steps: 8,
                    step_s: 0.0625,
                    ..default.clone()
                },
            ));
            v.push(variant(
                "margin_0.04",
                MpcConfig {
                    support: SupportConfig {
                        margin_m: 0.04,
                        ..default.support.clone()
                    },
                    ..default.clone()
                },
            ));
            v.push(variant(
                "horizon_12x0.04",
                MpcConfig {
                    horizon_steps: 12,
                    step_s: 0.04,
                    ..default.clone()
                },
            ));
            v.push(variant(
                "horizon_24x0.02",
                MpcConfig {
                    horizon_steps: 24,
                    step_s: 0.02,
                    ..default.clone()
                },
            ));
        }
        v
    };
    for (label, config) in &runs {
        let stats = run(&srbd, config.clone());
        report(label, config, &stats);
    }
    if sweep {
        let (us, it, condense_us) = condensed_snapshot(&srbd, &default);
        println!("run=condensed_snapshot");
        println!("horizon_steps={}", default.horizon_steps);
        println!("condensed_clarabel_us_median={us:.1}");
        println!("condensed_iterations_median={it}");
        println!("condensed_forming_p_us={condense_us:.1}");
    }
}
