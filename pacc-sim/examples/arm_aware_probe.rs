//! The arm-aware MPC's predicted hook force against MuJoCo's, k steps ahead, beside the
//! constant-force assumption of the plain MPC (the wrench estimate held over the horizon).
//!
//! `cargo run --release -p pacc-sim --example arm_aware_probe -- SCENARIO.toml`
use pacc_sim::episode::{Episode, EpisodeOptions};
use pacc_sim::scenario::Scenario;

const AHEAD: [usize; 5] = [0, 1, 3, 6, 10];

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let s = Scenario::from_file(std::path::Path::new(&args[1])).unwrap();
    let mut ep = Episode::new(&s, EpisodeOptions::headless(&s), &|_| {}).unwrap();
    let verbose = std::env::var_os("PROBE_VERBOSE").is_some();
    if verbose {
        let scene = pacc_sim::episode::resolve_scene(&s.sim.scene);
        let model = pacc_sim::plant::configured_model(&scene, &s).unwrap();
        let lin = pacc_sim::arm_model::linearise_arm(&std::sync::Arc::new(model)).unwrap();
        println!(
            "equilibrium {:.3?} rad, joints {:.3?} Hz, damping ratios {:.3?}, modes {:.3?} Hz",
            lin.equilibrium_rad,
            lin.joint_frequency_hz,
            lin.joint_damping_ratio,
            lin.model.natural_frequencies_hz()
        );
    }
    let dt_mpc = ep.controller().config().mpc.step_s;
    let dt = ep.plant().model().timestep_s();
    let steps_per = (dt_mpc / dt).round() as usize;
    // (step index due, ahead slot, predicted xy, held estimate xy)
    let mut pending: Vec<(usize, usize, [f64; 2], [f64; 2])> = Vec::new();
    let mut sq = [[0.0f64; 2]; AHEAD.len()];
    let mut bias = [[0.0f64; 2]; AHEAD.len()];
    let mut count = [0usize; AHEAD.len()];
    let (mut solve_us, mut solver_us) = (Vec::new(), Vec::new());
    let mut truth_sq = 0.0;
    let mut truth_n = 0usize;
    let mut step = 0usize;
    let transient = (s.transient_s / dt) as usize;
    while ep.step().is_none() {
        step += 1;
        let truth = ep.plant().record().hook_force_w_n;
        pending.retain(|&(due, slot, pred, held)| {
            if due != step {
                return due > step;
            }
            let e = |f: [f64; 2]| (f[0] - truth[0]).powi(2) + (f[1] - truth[1]).powi(2);
            sq[slot][0] += e(pred);
            bias[slot][0] += pred[0] - truth[0];
            bias[slot][1] += pred[1] - truth[1];
            sq[slot][1] += e(held);
            count[slot] += 1;
            false
        });
        if step < transient && !verbose {
            continue;
        }
        truth_sq += truth[0] * truth[0] + truth[1] * truth[1];
        truth_n += 1;
        if verbose && ep.ticked_mpc() {
            let sol = ep.controller().mpc_solution();
            let f = sol.hook_force_plan_w_n();
            let q = ep.plant().arm_q_rad();
            let arm = sol.arm_plan_rad();
            println!(
                "t {:.2} truth ({:.1} {:.1} {:.1}) plan0 ({:.1} {:.1} {:.1}) plan10 ({:.1} {:.1}) q {:.3?} q10 {:.3?} {:?}",
                step as f64 * dt, truth[0], truth[1], truth[2], f[0].x, f[0].y, f[0].z,
                f[f.len().min(11) - 1].x, f[f.len().min(11) - 1].y, q,
                arm.get(10), sol.status
            );
        }
        if ep.ticked_mpc() {
            let sol = ep.controller().mpc_solution();
            solve_us.push(sol.solve_time_s * 1e6);
            solver_us.push(sol.solver_time_s * 1e6);
            let plan = ep.controller().mpc_solution().hook_force_plan_w_n();
            let est = ep.controller().wrench_estimate().hook_force_w_n;
            for (slot, &k) in AHEAD.iter().enumerate() {
                if k < plan.len() {
                    // Step k's force acts over [k dt, (k + 1) dt]: compared at its middle.
                    let due = step + k * steps_per + steps_per / 2;
                    pending.push((due, slot, [plan[k].x, plan[k].y], [est.x, est.y]));
                }
            }
        }
    }
    println!(
        "{}: horizontal hook force RMS {:.3} N after the transient",
        s.name,
        (truth_sq / truth_n as f64).sqrt()
    );
    println!("steps ahead | predicted: RMS error N | held estimate: RMS error N");
    for (slot, &k) in AHEAD.iter().enumerate() {
        let n = count[slot].max(1) as f64;
        println!(
            "{k:>11} | {:>22.3} | {:>24.3} | mean error ({:.3}, {:.3}) N",
            (sq[slot][0] / n).sqrt(),
            (sq[slot][1] / n).sqrt(),
            bias[slot][0] / n,
            bias[slot][1] / n
        );
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
    };
    println!(
        "MPC after the transient: solve median {:.0} us, of which in the QP backend {:.0} us",
        median(&mut solve_us),
        median(&mut solver_us)
    );
    let sum = ep.finish();
    println!("outcome {} {}", sum.outcome.as_str(), sum.outcome_detail);
}
