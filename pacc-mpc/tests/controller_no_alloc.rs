//! `Controller::tick` must not allocate after construction: a counting global allocator
//! watches a run through standing, the gait start, lift-offs, touchdowns and MPC solves.
//!
//! The one exception is inside Clarabel 0.11: its internal timers re-create one hash-map
//! table per solve (`clarabel::timers`, not avoidable through its API; see
//! `tests/mpc_no_alloc.rs`). Ticks without an MPC solve must not allocate at all, ticks with
//! one at most that many times (the very first solve once more: Clarabel creates its root
//! timer map lazily).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use pacc_mpc::{Command, Controller, ControllerConfig, RobotParams, RobotState};

struct CountingAllocator;

thread_local! {
    /// Counting is per thread: the test harness's own threads allocate at any time.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

fn count_allocation() {
    if COUNTING.try_with(Cell::get).unwrap_or(false) {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
    }
}

/// Allocations Clarabel's timers make in each solve.
const CLARABEL_TIMER_ALLOCATIONS_PER_SOLVE: usize = 1;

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
    for gait in ["bdc", "trot"] {
        let config = ControllerConfig {
            gait: pacc_gait::GaitParams::from_name(gait).unwrap(),
            stand_time_s: 0.1,
            ..ControllerConfig::default()
        };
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
            let before = ALLOCATIONS.load(Ordering::SeqCst);
            let torques = controller.tick(dt_s, &state, &command).unwrap();
            let allocations = ALLOCATIONS.load(Ordering::SeqCst) - before;
            let allowed = match (tick, controller.telemetry().mpc_solved) {
                (0, _) => CLARABEL_TIMER_ALLOCATIONS_PER_SOLVE + 1,
                (_, true) => CLARABEL_TIMER_ALLOCATIONS_PER_SOLVE,
                (_, false) => 0,
            };
            assert!(
                allocations <= allowed,
                "{gait}: tick {tick} allocated {allocations} times (allowed {allowed})"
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
        assert!(controller.mpc_stats().solves >= ticks / 5);
    }
}
