//! The controller's part of a step's record: the torques applied, its hook-force estimate and
//! the ZMP with it, the planned contacts and forces, the MPC's statistics and what the events
//! applied.

use crate::events::Disturbance;
use crate::step::StepRecord;
use pacc_metrics::ZmpConfig;
use pacc_mpc::mpc::SolveStatus;
use pacc_mpc::Controller;

/// Fills the controller's fields of `record` (whose truth is measured): the torques `tau_nm`
/// applied in the step; `ticked`: the controller solved its MPC in this step (its MPC
/// statistics are recorded only then); `disturbance`: what the events applied in the step
/// (`None`: the run has no events); `robot_mass_kg`: the robot without the payload.
pub fn add_controller_fields(
    record: &mut StepRecord,
    controller: &Controller,
    tau_nm: &[f64; 12],
    ticked: bool,
    disturbance: Option<&Disturbance>,
    robot_mass_kg: f64,
) {
    let tel = controller.telemetry();
    let est = &tel.wrench;
    // ZMP with the controller's hook-force estimate (the centroidal motion stays the
    // simulator's): isolates the effect of the wrench estimator on the metric.
    let with_estimate = pacc_metrics::ZmpInput {
        hook_force_w_n: est.hook_force_w_n.into(),
        hook_w_m: est.hook_pos_w_m.into(),
        ..record.zmp_input(robot_mass_kg)
    };
    record.zmp_estimate_w_m = pacc_metrics::zmp_on_ground(&with_estimate, &ZmpConfig::default())
        .ok()
        .and_then(|z| z.xy_w());
    let solution = controller.mpc_solution();
    let mpc_solved = ticked && tel.mpc_solved;
    record.joint_tau_nm = *tau_nm;
    record.hook_force_estimate_w_n = est.hook_force_w_n.into();
    record.contact_planned = tel.contact;
    record.grf_mpc_w_n = tel.grf_w_n.map(|f| f.into());
    record.mpc_solved = mpc_solved;
    record.mpc_solve_time_us = if mpc_solved {
        solution.solve_time_s * 1e6
    } else {
        0.0
    };
    record.mpc_iterations = if mpc_solved { solution.iterations } else { 0 };
    record.mpc_status = match (mpc_solved, solution.status) {
        (false, _) => "none",
        (true, SolveStatus::Solved) => "solved",
        (true, SolveStatus::AlmostSolved) => "almost_solved",
        (true, SolveStatus::Failed(why)) => why,
    };
    record.mpc_failures_total = controller.mpc_stats().failures;
    record.has_events = disturbance.is_some();
    record.hook_impulse_force_w_n = disturbance.map_or([0.0; 3], |d| d.hook_force_w_n);
    record.event_active = disturbance.is_some_and(|d| d.active);
}
