//! The log's frame of one physics step, assembled from the step's observation, the plant's
//! exact state and the controller's telemetry.

use super::observation::Observation;
use crate::log::{LogFrame, MpcSolveLog};
use crate::plant::Plant;
use pacc_metrics::{ZmpConfig, ZmpInput};
use pacc_mpc::mpc::SolveStatus;
use pacc_mpc::Controller;

/// The frame of `obs`, with the torques `tau_nm` applied in the step; `ticked`: the
/// controller ran in this step (its MPC statistics are logged only then).
pub fn log_frame(
    obs: &Observation,
    plant: &Plant,
    controller: &Controller,
    tau_nm: &[f64; 12],
    ticked: bool,
) -> LogFrame {
    let t = &obs.truth;
    let tel = controller.telemetry();
    let s = plant.exact_state();
    let est = &tel.wrench;
    // ZMP with the controller's hook-force estimate (the centroidal motion stays the
    // simulator's): isolates the effect of the wrench estimator on the metric.
    let zmp_est = pacc_metrics::zmp_on_ground(
        &ZmpInput {
            hook_force_on_robot_w_n: est.force_w_n.into(),
            hook_w_m: est.hook_pos_w_m.into(),
            ..t.zmp_input()
        },
        &ZmpConfig::default(),
    )
    .ok()
    .and_then(|z| z.xy_w());
    let mut support_polygon_w = [[0.0; 2]; 4];
    let verts = obs.support.vertices_w_m();
    support_polygon_w[..verts.len()].copy_from_slice(verts);
    let solution = controller.mpc_solution();
    LogFrame {
        time_s: t.time_s,
        base_pos_w: obs.base_pos_w_m,
        base_quat_wxyz: obs.base_quat_wxyz,
        base_linvel_w: s.base_linvel_w.into(),
        base_angvel_b: s.base_angvel_b.into(),
        com_w: t.com_w_m,
        joint_q_rad: s.joint_q_rad,
        joint_dq_radps: s.joint_dq_radps,
        joint_tau_nm: *tau_nm,
        arm_q_rad: s.arm_q_rad,
        arm_dq_radps: s.arm_dq_radps,
        ee_force_est_w: est.force_w_n.into(),
        ee_force_true_w: t.hook_force_on_robot_w_n,
        hook_pos_w: t.hook_w_m,
        payload_pos_w: t.payload_w_m,
        zmp_w: obs.zmp.as_ref().and_then(|z| z.xy_w()),
        zmp_est_w: zmp_est,
        zmp_margin_m: obs.margin.margin_m,
        support_kind: obs.margin.kind,
        support_polygon_w,
        support_count: verts.len(),
        feet_pos_w: t.feet_w_m,
        contact_true: t.foot_contact,
        contact_planned: tel.contact,
        grf_true_w: t.grf_w_n,
        grf_mpc_w: tel.forces_w.map(|f| f.into()),
        mpc: (ticked && tel.mpc_solved).then_some(MpcSolveLog {
            solve_time_us: solution.solve_time_s * 1e6,
            iterations: solution.iterations,
            status: match solution.status {
                SolveStatus::Solved => "solved",
                SolveStatus::AlmostSolved => "almost_solved",
                SolveStatus::Failed(why) => why,
            },
        }),
        mpc_failures_total: controller.mpc_stats().failures,
    }
}
