//! One closed-loop episode: stand, start the gait, walk; stop cleanly on a fall, a diverging
//! simulation, the payload touching the floor, a controller error or a stop request (SIGINT,
//! SIGTERM: [`crate::output::stop`]); write `summary.json` and `run.mcap`.
//!
//! The files are written under temporary names and renamed into place at the end
//! ([`RunFolder`]): a run folder holds the files of one run, never a mix of two. A write
//! failure does not stop the simulation; it is recorded in the summary's `output_error`, and
//! whatever can still be written is (the summary first).
//!
//! Per physics step (the controller runs every `control_every_n_steps` steps):
//!
//! ```text
//! plant.sensors() -> controller.tick() -> plant.apply_torques() -> plant.step()
//!   -> plant.truth() (state the step started from) -> ZMP, margin -> metrics, log
//! ```

use crate::controller_spec::ControllerSpec;
use crate::log::{
    BodyPose, LiveOptions, LogFrame, LogMetadata, LogOptions, LogTarget, MpcSolveLog, Pacer,
    RunLogger,
};
use crate::noise::Rng;
use crate::output::{error_chain, stop, OutputError, RunFolder};
use crate::plant::{configured_model, Plant, PlantError, Truth};
use crate::scenario::Scenario;
use crate::summary::{median_p99, Outcome, RunSummary};
use nalgebra::Vector2;
use pacc_metrics::{
    MetricsSample, RunMetrics, RunMetricsConfig, SignedMargin, SupportPolygon, ZmpConfig, ZmpInput,
};
use pacc_mpc::mpc::SolveStatus;
use pacc_mpc::{Command, Controller, ControllerConfig, RobotParams, RobotState};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// The trunk lower than this (m) is a fall.
pub const FALL_TRUNK_HEIGHT_M: f64 = 0.20;
/// |roll| or |pitch| larger than this (rad) is a fall.
pub const FALL_TILT_RAD: f64 = 0.7;

/// Where an episode writes and what it reports while running.
pub struct EpisodeOptions<'a> {
    /// MJCF scene file.
    pub scene: PathBuf,
    /// Folder for `summary.json` and `run.mcap`; `None` writes nothing.
    pub run_dir: Option<PathBuf>,
    /// Called now and then with (simulated time, duration), s.
    pub progress: Option<&'a mut dyn FnMut(f64, f64)>,
    /// Serve the log's channels live (Foxglove WebSocket on 127.0.0.1) and pace the run to
    /// the given real-time factor; `None`: as fast as possible, no server.
    pub live: Option<LiveOptions>,
}

impl EpisodeOptions<'_> {
    /// The scenario's own scene ([`resolve_scene`]), no files, no progress reports: for tests,
    /// benchmarks and embedding.
    pub fn headless(scenario: &Scenario) -> Self {
        EpisodeOptions {
            scene: resolve_scene(&scenario.sim.scene),
            run_dir: None,
            progress: None,
            live: None,
        }
    }
}

/// Errors that prevent an episode from starting (a run that starts always yields a summary).
#[derive(Debug)]
pub enum EpisodeError {
    /// The scene could not be loaded or configured.
    Plant(PlantError),
    /// The controller refused its configuration.
    Controller(String),
    /// The run folder could not be prepared (nothing was simulated).
    Output(OutputError),
    /// The log could not be created (nothing was simulated).
    Log(String),
}

impl EpisodeError {
    /// True for errors of the output files (the scenario itself is fine).
    pub fn is_output(&self) -> bool {
        matches!(self, EpisodeError::Output(_) | EpisodeError::Log(_))
    }
}

impl std::fmt::Display for EpisodeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EpisodeError::Plant(e) => write!(f, "scene: {e}"),
            EpisodeError::Controller(e) => write!(f, "controller: {e}"),
            EpisodeError::Output(e) => write!(f, "{e}"),
            EpisodeError::Log(e) => write!(f, "log: {e}"),
        }
    }
}
impl std::error::Error for EpisodeError {}

/// Finds the MJCF scene: absolute paths as given, relative ones in the workspace's `assets/`
/// folder, then relative to the current directory.
pub fn resolve_scene(scene: &Path) -> PathBuf {
    if scene.is_absolute() {
        return scene.to_path_buf();
    }
    let assets = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets")
        .join(scene);
    if assets.exists() {
        assets
    } else {
        scene.to_path_buf()
    }
}

/// The controller's robot description for a scenario: the default Aliengo-with-arm, with the
/// arm's actual stiffness and damping (the estimator needs them; the payload stays unknown).
pub fn controller_for(scenario: &Scenario) -> Result<Controller, EpisodeError> {
    controller_with(scenario, &|_| {})
}

/// [`controller_for`] with the configuration changed by `configure` before construction.
pub fn controller_with(
    scenario: &Scenario,
    configure: &dyn Fn(&mut ControllerConfig),
) -> Result<Controller, EpisodeError> {
    build_controller(scenario, configure).map(|(controller, _)| controller)
}

/// The controller of a scenario and its `[controller]` table resolved (recorded in the
/// summary; `configure` changes are not in it).
fn build_controller(
    scenario: &Scenario,
    configure: &dyn Fn(&mut ControllerConfig),
) -> Result<(Controller, ControllerSpec), EpisodeError> {
    let mut robot = RobotParams::aliengo_with_arm();
    let imp = scenario.arm_impedance();
    if let Some(arm) = robot.arm.as_mut() {
        arm.stiffness_nm_per_rad = imp.k_nm_per_rad;
        arm.damping_nms_per_rad = imp.d_nms_per_rad;
        arm.spring_ref_rad = [0.0; 3];
    }
    let (mut config, resolved) = scenario
        .controller
        .build(&scenario.gait, scenario.control_tick_s())
        .map_err(|(key, message)| {
            EpisodeError::Controller(format!("controller.{key}: {message}"))
        })?;
    config.stand_time_s = scenario.command.stand_s;
    configure(&mut config);
    let controller =
        Controller::new(robot, config).map_err(|e| EpisodeError::Controller(e.to_string()))?;
    Ok((controller, resolved))
}

/// Roll, pitch (ZYX) of a rotation.
fn roll_pitch(q: &nalgebra::UnitQuaternion<f64>) -> (f64, f64) {
    let (r, p, _) = q.euler_angles();
    (r, p)
}

/// Running post-transient locomotion statistics.
#[derive(Default)]
struct Gauges {
    n: u64,
    v_fwd: f64,
    v_lat: f64,
    max_roll: f64,
    max_pitch: f64,
    min_feet: Option<u32>,
    below3_since: Option<f64>,
    max_below3_s: f64,
    z_range: Option<(f64, f64)>,
    est_err2: f64,
}

/// Optional callbacks into an episode, for tests and benchmarks ([`run_episode_with`]).
#[derive(Default)]
pub struct EpisodeHooks<'a> {
    /// Changes the controller's configuration before the episode.
    pub configure: Option<&'a dyn Fn(&mut ControllerConfig)>,
    /// Called after every controller tick that solved the MPC (e.g. to cross-check the
    /// MPC's QP backends on the episode's own QPs). Runs inside the episode's timed loop.
    pub after_mpc_solve: Option<&'a mut dyn FnMut(&mut Controller)>,
    /// Called after every physics step with the joint torques applied in that step and the
    /// plant.
    pub after_step: Option<&'a mut dyn FnMut(&[f64; 12], &Plant)>,
}

/// Runs one episode of `scenario` ([`run_episode_with`] without hooks). A run that starts
/// always returns its summary: a write error of its files is in [`RunSummary::output_error`],
/// not an `Err`.
pub fn run_episode(
    scenario: &Scenario,
    opts: EpisodeOptions<'_>,
) -> Result<RunSummary, EpisodeError> {
    run_episode_with(scenario, opts, EpisodeHooks::default())
}

/// Runs one episode of `scenario` with `hooks`.
pub fn run_episode_with(
    scenario: &Scenario,
    mut opts: EpisodeOptions<'_>,
    mut hooks: EpisodeHooks<'_>,
) -> Result<RunSummary, EpisodeError> {
    let model = Arc::new(configured_model(&opts.scene, scenario).map_err(EpisodeError::Plant)?);
    let mut rng = Rng::new(scenario.seed);
    let mut plant =
        Plant::new(Arc::clone(&model), &scenario.noise, &mut rng).map_err(EpisodeError::Plant)?;
    let (mut controller, controller_config) =
        build_controller(scenario, hooks.configure.unwrap_or(&|_| {}))?;
    let metrics_cfg = RunMetricsConfig::new(scenario.transient_s)
        .and_then(|c| c.with_arm_equilibrium_rad(plant.arm_equilibrium_rad()))
        .map_err(|e| EpisodeError::Controller(e.to_string()))?;
    let mut metrics = RunMetrics::new(metrics_cfg);
    let zmp_cfg = ZmpConfig::default();

    let folder = match &opts.run_dir {
        Some(dir) => Some(RunFolder::prepare(dir).map_err(EpisodeError::Output)?),
        None => None,
    };
    let mut logger = open_logger(scenario, &opts, &plant, folder.as_ref())?;
    if let Some(live) = logger.as_ref().and_then(RunLogger::live) {
        eprintln!(
            "live view: {} (Foxglove: Open connection > Foxglove WebSocket)",
            live.url()
        );
    }
    let mut pacer = opts.live.map(|l| Pacer::new(l.realtime_factor));
    let mut body_poses: Vec<BodyPose> = Vec::new();
    // The first write error of the log; the log is then dropped and the run goes on.
    let mut log_error: Option<String> = None;

    let dt_s = model.timestep_s();
    let every = scenario.controller.control_every_n_steps as u64;
    let n_steps = (scenario.duration_s / dt_s).round() as u64;
    let command = Command {
        vel_b_mps: Vector2::new(scenario.command.forward_mps, scenario.command.lateral_mps),
        yaw_rate_radps: scenario.command.yaw_rate_radps,
        walk: true,
    };
    let mut tau = [0.0; 12];
    let mut outcome = Outcome::Completed;
    let mut detail = String::new();
    let mut g = Gauges::default();
    let mut solve_us: Vec<f64> = Vec::with_capacity((scenario.duration_s * 200.0) as usize);
    let mut last_solves = 0u64;
    let mut solved_this_step;
    let started = Instant::now();
    let mut steps = 0u64;

    for step in 0..n_steps {
        if let Some(signal) = stop::requested() {
            outcome = Outcome::Interrupted;
            detail = format!("{} at t = {:.3} s", signal.name(), plant.time_s());
            break;
        }
        solved_this_step = false;
        if step % every == 0 {
            let s = plant.sensors(&scenario.noise, &mut rng);
            let state = RobotState {
                time_s: plant.time_s(),
                base_pos_w: s.base_pos_w,
                base_quat_w: s.base_quat_w,
                base_linvel_w: s.base_linvel_w,
                base_angvel_b: s.base_angvel_b,
                joint_q_rad: s.joint_q_rad,
                joint_dq_radps: s.joint_dq_radps,
                arm_q_rad: s.arm_q_rad,
                arm_dq_radps: s.arm_dq_radps,
            };
            match controller.tick(dt_s * every as f64, &state, &command) {
                Ok(t) => tau = t,
                Err(e) => {
                    outcome = Outcome::ControllerError;
                    detail = e.to_string();
                    break;
                }
            }
            let stats = controller.mpc_stats();
            if stats.solves > last_solves {
                last_solves = stats.solves;
                solve_us.push(stats.last_solve_time_s * 1e6);
                solved_this_step = true;
                if let Some(f) = hooks.after_mpc_solve.as_mut() {
                    f(&mut controller);
                }
            }
        }
        plant.apply_torques(&tau);
        if let Err(e) = plant.step() {
            outcome = Outcome::Diverged;
            detail = e.to_string();
            break;
        }
        steps += 1;
        if let Some(f) = hooks.after_step.as_mut() {
            f(&tau, &plant);
        }
        let truth = plant.truth();
        let (base_pos, base_quat) = plant.base_pose_w();

        // Ground-truth ZMP and its margin.
        let zmp = pacc_metrics::zmp_on_ground(
            &ZmpInput {
                robot_mass_kg: truth.robot_mass_kg,
                com_w_m: truth.com_w_m,
                com_acc_w_mps2: truth.com_acc_w_mps2,
                hook_force_on_robot_w_n: truth.hook_force_on_robot_w_n,
                hook_w_m: truth.hook_w_m,
            },
            &zmp_cfg,
        );
        let feet_xy = truth.foot_ground_w_m.map(|p| [p[0], p[1]]);
        let support = SupportPolygon::from_stance(feet_xy, truth.foot_contact)
            .unwrap_or_else(|_| SupportPolygon::empty());
        let margin = match &zmp {
            Ok(z) => support.zmp_margin(z),
            Err(_) => SignedMargin::undefined(support.kind()),
        };
        let est_force_w: [f64; 3] = controller.wrench_estimate().force_w_n.into();
        let _ = metrics.push(&MetricsSample {
            time_s: truth.time_s,
            arm_q_rad: plant.arm_q_rad(),
            ee_force_w_n: truth.hook_force_on_robot_w_n,
            zmp_margin: margin,
        });

        // Locomotion gauges after the transient.
        let (roll, pitch) = roll_pitch(&base_quat);
        if truth.time_s >= scenario.transient_s {
            let yaw = base_quat.euler_angles().2;
            let v = plant.base_linvel_w();
            let (s, c) = yaw.sin_cos();
            g.n += 1;
            g.v_fwd += c * v.x + s * v.y;
            g.v_lat += -s * v.x + c * v.y;
            g.max_roll = g.max_roll.max(roll.abs());
            g.max_pitch = g.max_pitch.max(pitch.abs());
            let feet = truth.foot_contact.iter().filter(|c| **c).count() as u32;
            g.min_feet = Some(g.min_feet.map_or(feet, |m| m.min(feet)));
            if feet < 3 {
                let since = *g.below3_since.get_or_insert(truth.time_s);
                g.max_below3_s = g.max_below3_s.max(truth.time_s - since + dt_s);
            } else {
                g.below3_since = None;
            }
            let z = base_pos.z;
            g.z_range = Some(g.z_range.map_or((z, z), |(lo, hi)| (lo.min(z), hi.max(z))));
            g.est_err2 += est_force_w
                .iter()
                .zip(&truth.hook_force_on_robot_w_n)
                .map(|(e, t)| (e - t).powi(2))
                .sum::<f64>();
        }

        if let Some(log) = logger.as_mut() {
            plant.body_poses_w(&mut body_poses);
            let frame = LogInputs {
                plant: &plant,
                controller: &controller,
                truth: &truth,
                zmp: zmp.as_ref().ok(),
                support: &support,
                margin: &margin,
                tau: &tau,
                solved: solved_this_step,
            }
            .frame();
            if let Err(e) = log.log_with_bodies(&frame, &body_poses) {
                log_error = Some(error_chain(&e));
                logger = None;
                if let Some(f) = &folder {
                    f.discard_log();
                }
            }
        }

        if base_pos.z < FALL_TRUNK_HEIGHT_M {
            outcome = Outcome::Fell;
            detail = format!("trunk height {:.3} m < {FALL_TRUNK_HEIGHT_M} m", base_pos.z);
            break;
        }
        if roll.abs() > FALL_TILT_RAD || pitch.abs() > FALL_TILT_RAD {
            outcome = Outcome::Fell;
            detail = format!("roll {roll:.3} rad, pitch {pitch:.3} rad beyond {FALL_TILT_RAD} rad");
            break;
        }
        if truth.payload_on_floor {
            outcome = Outcome::PayloadOnFloor;
            detail = format!("payload touched the floor at t = {:.3} s", truth.time_s);
            break;
        }
        if let Some(p) = pacer.as_mut() {
            p.wait_for(truth.time_s);
        }
        if let Some(p) = opts.progress.as_mut() {
            if step % 500 == 0 {
                p(truth.time_s, scenario.duration_s);
            }
        }
    }
    let wall_time_s = started.elapsed().as_secs_f64();
    // Whether a finished MCAP file waits to be renamed into place (a live view alone writes
    // none).
    let mut has_log = false;
    let writes_file = folder.is_some() && scenario.output.mcap;
    if let Some(log) = logger.take() {
        match log.finish() {
            Ok(_) => has_log = writes_file,
            Err(e) => {
                log_error.get_or_insert(error_chain(&e));
                if let Some(f) = &folder {
                    f.discard_log();
                }
            }
        }
    }
    let stats = controller.mpc_stats();
    let (med, p99) = median_p99(&mut solve_us);
    let n = g.n as f64;
    let mut summary = RunSummary {
        name: scenario.name.clone(),
        outcome,
        outcome_detail: detail,
        sim_time_s: steps as f64 * dt_s,
        wall_time_s,
        steps,
        mean_forward_velocity_mps: (g.n > 0).then(|| g.v_fwd / n),
        mean_lateral_velocity_mps: (g.n > 0).then(|| g.v_lat / n),
        max_abs_roll_rad: (g.n > 0).then_some(g.max_roll),
        max_abs_pitch_rad: (g.n > 0).then_some(g.max_pitch),
        min_stance_feet: g.min_feet,
        max_time_below_three_feet_s: g.max_below3_s,
        trunk_height_range_m: g.z_range,
        metrics: metrics.summary(),
        ee_force_est_error_rms_n: (g.n > 0).then(|| (g.est_err2 / n).sqrt()),
        mpc_solve_us_median: med,
        mpc_solve_us_p99: p99,
        mpc_solves: stats.solves,
        mpc_failures: stats.failures,
        software: format!("{} {}", env!("CARGO_PKG_NAME"), env!("CARGO_PKG_VERSION")),
        controller_profile: scenario.controller.profile.clone(),
        controller_config,
        output_error: log_error,
        scenario: scenario.clone(),
    };
    if let Some(folder) = &folder {
        if let Err(e) = folder.commit(summary.to_json().as_bytes(), has_log) {
            let e = e.to_string();
            summary.output_error = Some(match summary.output_error.take() {
                Some(first) => format!("{first}; {e}"),
                None => e,
            });
        }
    }
    Ok(summary)
}

/// The run's logger: a file when the run has a folder and `output.mcap` is on, the live view
/// when asked for; `None` when neither.
fn open_logger(
    scenario: &Scenario,
    opts: &EpisodeOptions<'_>,
    plant: &Plant,
    folder: Option<&RunFolder>,
) -> Result<Option<RunLogger>, EpisodeError> {
    // The log is written under a temporary name and renamed into place with the summary.
    let mcap_path = match (folder, scenario.output.mcap) {
        (Some(folder), true) => Some(folder.log_partial()),
        _ => None,
    };
    if mcap_path.is_none() && opts.live.is_none() {
        return Ok(None);
    }
    let meta = LogMetadata::new(&scenario.name, &scenario.to_toml(), scenario.seed);
    let options = LogOptions {
        scalar_every_n: scenario.output.scalar_every_n_steps,
        scene_every_n: scenario.output.scene_every_n_steps,
        compress: true,
    };
    let target = LogTarget {
        mcap_path,
        live: opts.live,
    };
    match RunLogger::open(&target, &meta, options, plant.robot_model()) {
        Ok(logger) => Ok(Some(logger)),
        Err(e) => {
            if let Some(folder) = folder {
                folder.discard_log();
            }
            Err(EpisodeError::Log(error_chain(&e)))
        }
    }
}

/// What one log frame is assembled from.
struct LogInputs<'a> {
    plant: &'a Plant,
    controller: &'a Controller,
    truth: &'a Truth,
    zmp: Option<&'a pacc_metrics::Zmp>,
    support: &'a SupportPolygon,
    margin: &'a SignedMargin,
    tau: &'a [f64; 12],
    solved: bool,
}

impl LogInputs<'_> {
    fn frame(&self) -> LogFrame {
        use crate::log::SupportKind as K;
        let (t, c) = (self.truth, self.controller);
        let tel = c.telemetry();
        let (pos, quat) = self.plant.base_pose_w();
        let s = self.plant.exact_sensors();
        let est = &tel.wrench;
        // ZMP with the controller's hook-force estimate (the centroidal motion stays the
        // simulator's): isolates the effect of the wrench estimator on the metric.
        let zmp_est = pacc_metrics::zmp_on_ground(
            &ZmpInput {
                robot_mass_kg: t.robot_mass_kg,
                com_w_m: t.com_w_m,
                com_acc_w_mps2: t.com_acc_w_mps2,
                hook_force_on_robot_w_n: est.force_w_n.into(),
                hook_w_m: est.hook_pos_w_m.into(),
            },
            &ZmpConfig::default(),
        )
        .ok()
        .and_then(|z| z.xy_w());
        let mut support_polygon_w = [[0.0; 2]; 4];
        let verts = self.support.vertices_w_m();
        support_polygon_w[..verts.len()].copy_from_slice(verts);
        let solution = c.mpc_solution();
        LogFrame {
            time_s: t.time_s,
            base_pos_w: pos.into(),
            base_quat_wxyz: [quat.w, quat.i, quat.j, quat.k],
            base_linvel_w: s.base_linvel_w.into(),
            base_angvel_b: s.base_angvel_b.into(),
            com_w: t.com_w_m,
            joint_q_rad: s.joint_q_rad,
            joint_dq_radps: s.joint_dq_radps,
            joint_tau_nm: *self.tau,
            arm_q_rad: s.arm_q_rad,
            arm_dq_radps: s.arm_dq_radps,
            ee_force_est_w: est.force_w_n.into(),
            ee_force_true_w: t.hook_force_on_robot_w_n,
            hook_pos_w: t.hook_w_m,
            payload_pos_w: t.payload_w_m,
            zmp_w: self.zmp.and_then(|z| z.xy_w()),
            zmp_est_w: zmp_est,
            zmp_margin_m: self.margin.margin_m,
            support_kind: match self.margin.kind {
                pacc_metrics::SupportKind::None => K::None,
                pacc_metrics::SupportKind::Point => K::Point,
                pacc_metrics::SupportKind::Line => K::Line,
                pacc_metrics::SupportKind::Polygon => K::Polygon,
            },
            support_polygon_w,
            support_count: verts.len(),
            feet_pos_w: t.feet_w_m,
            contact_true: t.foot_contact,
            contact_planned: tel.contact,
            grf_true_w: t.grf_w_n,
            grf_mpc_w: tel.forces_w.map(|f| f.into()),
            mpc: self.solved.then_some(MpcSolveLog {
                solve_time_us: solution.solve_time_s * 1e6,
                iterations: solution.iterations,
                status: match solution.status {
                    SolveStatus::Solved => "solved",
                    SolveStatus::AlmostSolved => "almost_solved",
                    SolveStatus::Failed(why) => why,
                },
            }),
            mpc_failures_total: c.mpc_stats().failures,
        }
    }
}
