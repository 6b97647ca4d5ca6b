//! `Mpc::solve` does not allocate after construction (counting global allocator), except for
//! the one hash-map table per solve that Clarabel 0.11 creates for its internal timers
//! (`clarabel::timers`, re-created when `solve` resets them; not avoidable through its API).

use nalgebra::Vector3;
use pacc_mpc::mpc::{Mpc, MpcConfig, MpcInput, SrbdParams};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct CountingAllocator;

/// Allocations Clarabel's timers make in each `solve`.
const CLARABEL_TIMER_ALLOCATIONS_PER_SOLVE: usize = 1;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn solve_does_not_allocate() {
    let mut mpc = Mpc::new(SrbdParams::aliengo_with_arm(), MpcConfig::default()).unwrap();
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
    let foot_pos_w = vec![feet; n];
    let mut input = MpcInput {
        com_pos_w: Vector3::new(0.0, 0.0, 0.35),
        com_vel_w: Vector3::zeros(),
        rpy_rad: Vector3::zeros(),
        angvel_w: Vector3::zeros(),
        com_vel_ref_w: Vector3::new(0.1, 0.0, 0.0),
        yaw_rate_ref_radps: 0.0,
        com_height_ref_m: 0.35,
        rpy_ref_rad: Vector3::zeros(),
        contact_plan: &plans[0],
        foot_pos_w: &foot_pos_w,
        ext_force_w: Vector3::new(0.0, 0.0, -35.0),
        ext_point_w: Vector3::new(0.55, 0.0, 0.4),
        ext_torque_w: Vector3::zeros(),
    };
    // Warm-up (any lazily created solver state).
    mpc.solve(&input).unwrap();
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for (i, plan) in plans.iter().enumerate() {
        input.contact_plan = plan;
        input.com_vel_w.x = 0.02 * i as f64;
        let sol = mpc.solve(&input).unwrap();
        assert!(sol.status.is_ok());
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    let solves = plans.len();
    assert!(
        after - before <= CLARABEL_TIMER_ALLOCATIONS_PER_SOLVE * solves,
        "{solves} solves allocated {} times",
        after - before
    );
}
