//! The log's frame of one physics step, assembled from the step's observation, the plant's
//! exact state and the controller's telemetry.

use super::observation::Observation;
use crate::events::Disturbance;
use crate::log::{LogFrame, SupportPolygon, SupportShape};
use crate::plant::Plant;
use pacc_metrics::{ZmpConfig, ZmpInput};
use pacc_mpc::mpc::SolveStatus;
use pacc_mpc::Controller;

/// The frame of `obs`, with the torques `tau_nm` applied in the step; `ticked`: the
/// controller ran in this step (its MPC statistics are logged only then); `disturbance`: what
/// the events applied in the step (`None`: the run has no events).
pub fn log_frame(
    obs: &Observation,
    plant: &Plant,
    controller: &Controller,
    tau_nm: &[f64; 12],
    ticked: bool,
    disturbance: Option<&Disturbance>,
) -> LogFrame {
    let t = &obs.truth;
    let tel = controller.telemetry();
    let s = plant.exact_state();
    let est = &tel.wrench;
    // ZMP with the controller's hook-force estimate (the centroidal motion stays the
    // simulator's): isolates the effect of the wrench estimator on the metric.
    let zmp_est = pacc_metrics::zmp_on_ground(
        &ZmpInput {
            hook_force_w_n: est.hook_force_w_n.into(),
            hook_w_m: est.hook_pos_w_m.into(),
            ..t.zmp_input()
        },
        &ZmpConfig::default(),
    )
    .ok()
    .and_then(|z| z.xy_w());
    let solution = controller.mpc_solution();
    let mpc_solved = ticked && tel.mpc_solved;
    LogFrame {
        time_s: t.time_s,
        base_pos_w_m: obs.base_pos_w_m,
        base_quat_wxyz: obs.base_quat_wxyz,
        base_linvel_w_mps: s.base_linvel_w_mps.into(),
        base_angvel_b_radps: s.base_angvel_b_radps.into(),
        com_pos_w_m: t.com_w_m,
        joint_q_rad: s.joint_q_rad,
        joint_dq_radps: s.joint_dq_radps,
        joint_tau_nm: *tau_nm,
        arm_q_rad: s.arm_q_rad,
        arm_dq_radps: s.arm_dq_radps,
        hook_force_w_n: t.hook_force_w_n,
        hook_force_estimate_w_n: est.hook_force_w_n.into(),
        hook_pos_w_m: t.hook_w_m,
        payload_pos_w_m: t.payload_w_m,
        zmp_w_m: obs.zmp.as_ref().and_then(|z| z.xy_w()),
        zmp_estimate_w_m: zmp_est,
        zmp_margin_m: obs.margin.margin_m,
        support_kind: SupportShape(obs.margin.kind),
        support_polygon_w_m: SupportPolygon::new(obs.support.vertices_w_m()),
        feet_pos_w_m: t.feet_w_m,
        contact: t.foot_contact,
        contact_planned: tel.contact,
        grf_w_n: t.grf_w_n,
        grf_mpc_w_n: tel.grf_w_n.map(|f| f.into()),
        mpc_solved,
        mpc_solve_time_us: if mpc_solved {
            solution.solve_time_s * 1e6
        } else {
            0.0
        },
        mpc_iterations: if mpc_solved { solution.iterations } else { 0 },
        mpc_status: match (mpc_solved, solution.status) {
            (false, _) => "none",
            (true, SolveStatus::Solved) => "solved",
            (true, SolveStatus::AlmostSolved) => "almost_solved",
            (true, SolveStatus::Failed(why)) => why,
        },
        mpc_failures_total: controller.mpc_stats().failures,
        has_events: disturbance.is_some(),
        push_force_w_n: t.push_force_w_n,
        hook_impulse_force_w_n: disturbance.map_or([0.0; 3], |d| d.hook_force_w_n),
        payload_mass_kg: t.payload_mass_kg,
        event_active: disturbance.is_some_and(|d| d.active),
    }
}
