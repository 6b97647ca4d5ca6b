//! The per-sample path (ZMP, support polygon, margin, run accumulation) never allocates.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use pacc_metrics::{
    zmp_on_ground, MetricsSample, RunMetrics, RunMetricsConfig, SupportPolygon, ZmpConfig, ZmpInput,
};

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

/// Counts the allocations made by the current thread.
struct CountingAllocator;

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        System.alloc(layout)
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn allocations() -> u64 {
    ALLOCATIONS.with(|n| n.get())
}

#[test]
fn per_sample_path_does_not_allocate() {
    let zmp_config = ZmpConfig::default();
    let mut run = RunMetrics::new(RunMetricsConfig::new(1.0).unwrap());
    let feet_xy_w_m = [[0.24, 0.13], [0.24, -0.13], [-0.24, 0.13], [-0.24, -0.13]];
    let before = allocations();
    for i in 0..10_000 {
        let time_s = i as f64 * 1e-3;
        let phase = (time_s * 3.0).sin();
        // Cycle through 4, 3 and 2 stance feet.
        let mut in_stance = [true; 4];
        in_stance[i % 4] = i % 3 != 0;
        in_stance[(i + 1) % 4] = i % 5 != 0;
        let support = SupportPolygon::from_stance(feet_xy_w_m, in_stance).unwrap();
        let zmp = zmp_on_ground(
            &ZmpInput {
                robot_mass_kg: 24.0,
                com_w_m: [0.02 * phase, 0.01, 0.42],
                com_acc_w_mps2: [0.3 * phase, 0.0, 0.1],
                hook_force_w_n: [2.0 * phase, 0.5, -19.6],
                hook_w_m: [0.52, 0.0, 0.45],
                push_force_w_n: [0.0; 3],
                push_point_w_m: [0.0; 3],
            },
            &zmp_config,
        )
        .unwrap();
        run.push(&MetricsSample {
            time_s,
            arm_q_rad: [0.1 * phase, -0.6, 0.05 * phase],
            hook_force_w_n: [2.0 * phase, 0.5, -19.6],
            pressure: None,
            zmp_margin: support.zmp_margin(&zmp),
        })
        .unwrap();
    }
    let summary = run.summary();
    assert_eq!(allocations() - before, 0);
    assert_eq!(summary.samples_used, 9_000);
    assert!(summary.samples_margin_used > 0 && summary.samples_margin_not_polygon > 0);
    // The counter does see this thread's allocations.
    let probe = std::hint::black_box(vec![0u8; 16]);
    assert!(allocations() > before);
    drop(probe);
}
