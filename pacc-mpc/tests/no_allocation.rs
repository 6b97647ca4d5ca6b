//! Neither `Mpc::solve` nor `Controller::tick` allocates after construction: a counting global
//! allocator (counting on the test's own thread only; the harness's threads allocate at any
//! time) watches MPC solves over changing contact plans, and a controller run through standing,
//! the gait start, lift-offs, touchdowns and MPC solves.
//!
//! Both QP backends are checked. The one exception is inside Clarabel 0.11: its internal
//! timers re-create one hash-map table per solve (`clarabel::timers`, not avoidable through
//! its API). Ticks without an MPC solve must not allocate at all, ticks with one at most that
//! many times (the very first solve once more: Clarabel creates its root timer map lazily);
//! with the Riccati backend no tick allocates.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nalgebra::Vector3;
use pacc_mpc::mpc::{Mpc, MpcConfig, MpcInput, QpBackend, SrbdParams};
use pacc_mpc::{Command, Controller, ControllerConfig, RobotParams, RobotState};

struct CountingAllocator;

thread_local! {
    /// Counting is per thread: the test harness's threads and the other test allocate at any
    /// time.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

fn count_allocation() {
    if COUNTING.try_with(Cell::get).unwrap_or(false) {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
    }
}

/// Allocations counted on this thread so far.
fn allocations() -> usize {
    COUNT.with(Cell::get)
}

/// Allocations the backend makes in each solve (Clarabel's timers), and once more in its
/// first solve.
fn allocations_per_solve(backend: QpBackend) -> (usize, usize) {
    match backend {
        QpBackend::Clarabel => (1, 1),
        QpBackend::Riccati => (0, 0),
    }
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_allocation();
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_allocation();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn tick_does_not_allocate() {
    for (gait, backend) in ["bdc", "trot"]
        .into_iter()
        .flat_map(|g| QpBackend::ALL.map(|b| (g, b)))
    {
        let (per_solve, first_extra) = allocations_per_solve(backend);
        let mut config = ControllerConfig {
            gait: pacc_gait::GaitParams::from_name(gait).unwrap(),
            stand_time_s: 0.1,
            ..ControllerConfig::default()
        };
        config.mpc.backend = backend;
        let mut controller = Controller::new(RobotParams::aliengo_with_arm(), config).unwrap();
        let mut state = RobotState::standing(&RobotParams::aliengo_with_arm()).unwrap();
        state.arm_q_rad = [0.05, 0.3, -0.2];
        let command = Command::walk_forward(0.1);
        let dt_s = 0.002;
        // Long enough for every leg to lift off and land at least once.
        let ticks = 1500;
        let mut liftoffs = 0;
        let mut was_stance = [true; 4];
        COUNTING.with(|c| c.set(true));
        for tick in 0..ticks {
            state.time_s = tick as f64 * dt_s;
            let before = allocations();
            let torques = controller.tick(dt_s, &state, &command).unwrap();
            let allocations = allocations() - before;
            let allowed = match (tick, controller.telemetry().mpc_solved) {
                (0, _) => per_solve + first_extra,
                (_, true) => per_solve,
                (_, false) => 0,
            };
            assert!(
                allocations <= allowed,
                "{gait} {backend:?}: tick {tick} allocated {allocations} times (allowed {allowed})"
            );
            assert!(torques.iter().all(|t| t.is_finite()));
            let contact = controller.telemetry().contact;
            for leg in 0..4 {
                if was_stance[leg] && !contact[leg] {
                    liftoffs += 1;
                }
            }
            was_stance = contact;
        }
        COUNTING.with(|c| c.set(false));
        assert!(liftoffs >= 4, "{gait}: only {liftoffs} lift-offs");
        assert!(controller.mpc_stats().solves >= ticks / 10);
    }
}

#[test]
fn solve_does_not_allocate() {
    for backend in QpBackend::ALL {
        solves_do_not_allocate(backend, None);
    }
}

/// The arm-aware prediction (its step models and hook-force maps are fixed-size) allocates no
/// more than the plain MPC.
#[test]
fn arm_aware_solve_does_not_allocate() {
    use pacc_metrics::{ArmLinearModel, ArmMatrices, OutputMatrices};
    let mut arm = ArmMatrices::decoupled([0.6, 0.2, 0.15], [0.5, 14.0, 5.5], [0.1, 1.0, 0.05]);
    arm.base_acc_gain[0][1] = -1.1;
    arm.base_acc_gain[1][0] = 0.6;
    let mut out = OutputMatrices::zeros(3);
    out.c_xdd[0][1] = 0.6;
    out.c_xdd[1][0] = -1.1;
    for i in 0..3 {
        out.c_a[i][i] = -2.0;
    }
    let prediction = pacc_mpc::mpc::ArmPrediction {
        model: ArmLinearModel::new(arm, out).unwrap(),
        equilibrium_rad: [0.0, 0.6, -0.45],
        payload_mass_kg: 2.0,
    };
    for backend in QpBackend::ALL {
        solves_do_not_allocate(backend, Some(prediction.clone()));
    }
}

fn solves_do_not_allocate(backend: QpBackend, arm: Option<pacc_mpc::mpc::ArmPrediction>) {
    let config = MpcConfig {
        backend,
        arm_prediction: arm,
        ..MpcConfig::default()
    };
    let mut mpc = Mpc::new(SrbdParams::aliengo_with_arm(), config).unwrap();
    let n = mpc.config().horizon_steps;
    let feet = [
        Vector3::new(0.24, 0.134, 0.0),
        Vector3::new(0.24, -0.134, 0.0),
        Vector3::new(-0.24, 0.134, 0.0),
        Vector3::new(-0.24, -0.134, 0.0),
    ];
    let plans: Vec<Vec<[bool; 4]>> = (0..4)
        .map(|swing| {
            (0..n)
                .map(|k| {
                    let mut c = [true; 4];
                    if k >= 4 {
                        c[swing] = false;
                    }
                    c
                })
                .collect()
        })
        .collect();
    let foot_pos_w_m = vec![feet; n];
    let mut input = MpcInput {
        com_pos_w_m: Vector3::new(0.0, 0.0, 0.35),
        com_vel_w_mps: Vector3::zeros(),
        rpy_rad: Vector3::zeros(),
        angvel_w_radps: Vector3::zeros(),
        com_vel_ref_w_mps: Vector3::new(0.1, 0.0, 0.0),
        yaw_rate_ref_radps: 0.0,
        com_height_ref_m: 0.35,
        rpy_ref_rad: Vector3::zeros(),
        contact_plan: &plans[0],
        foot_pos_w_m: &foot_pos_w_m,
        hook_force_w_n: Vector3::new(0.0, 0.0, -35.0),
        hook_pos_w_m: Vector3::new(0.55, 0.0, 0.4),
        ext_torque_w_nm: Vector3::zeros(),
        arm_q_rad: [0.01, 0.62, -0.44],
        arm_dq_radps: [0.1, -0.05, 0.02],
    };
    // Warm-up (any lazily created solver state).
    mpc.solve(&input).unwrap();
    COUNTING.with(|c| c.set(true));
    let before = allocations();
    for (i, plan) in plans.iter().enumerate() {
        input.contact_plan = plan;
        input.com_vel_w_mps.x = 0.02 * i as f64;
        let sol = mpc.solve(&input).unwrap();
        assert!(sol.status.is_ok());
    }
    let after = allocations();
    COUNTING.with(|c| c.set(false));
    let solves = plans.len();
    assert!(
        after - before <= allocations_per_solve(backend).0 * solves,
        "{backend:?}: {solves} solves allocated {} times",
        after - before
    );
}
