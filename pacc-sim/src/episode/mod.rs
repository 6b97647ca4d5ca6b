//! One closed-loop episode: stand, start the gait, walk; stop cleanly on a fall, a diverging
//! simulation, the payload touching the floor, a controller error or a stop request (SIGINT,
//! SIGTERM: [`crate::output::stop`]); write `summary.json` and `run.mcap`.
//!
//! The files are written under temporary names and renamed into place at the end
//! ([`RunFolder`]): a run folder holds the files of one run, never a mix of two. A write
//! failure does not stop the simulation; it is recorded in the summary's `output_error`, and
//! whatever can still be written is (the summary first).
//!
//! An [`Episode`] is a value that advances one physics step per [`Episode::step`]; data flows
//! one way through a step, each part doing one thing:
//!
//! ```text
//! plant.robot_state() -> controller.tick() -> plant.apply_torques()
//!   -> plant.apply_disturbance()   what the scenario's events do on this step
//!   -> plant.step()
//!   -> plant.record()              the step's record: truth of the state the step started from
//!   -> StepRecord::measure         ZMP, support polygon, margins, centre of pressure
//!   -> add_controller_fields       torques, estimates, plan, MPC statistics
//!   -> RunMetrics, LocomotionStats (after the transient), EventRecorders (event windows),
//!      ExcitationRecorder, RunLogger (when logging), Termination::check: all read the record
//! ```
//!
//! [`run_episode`] runs an episode to its end and returns its [`RunSummary`].

mod controller_fields;
pub(crate) mod excitation;
pub(crate) mod locomotion;
mod termination;

pub use controller_fields::add_controller_fields;
pub use excitation::{
    ArmPrediction, ExcitationRecorder, ExcitationSummary, SignalSpectrum, SIGNALS,
};
pub use locomotion::{LocomotionStats, LocomotionSummary};
pub use termination::{Ending, Termination};

use crate::controller_spec::ControllerSpec;
use crate::events::{Disturbance, EventSchedule};
use crate::keys::KeyError;
use crate::log::{
    BodyPose, LiveOptions, LogError, LogMetadata, LogOptions, LogTarget, Pacer, RunLogger,
};
use crate::output::{error_chain, stop, OutputError, RunFolder};
use crate::plant::{configured_model, Plant, PlantError};
use crate::robot::robot_params;
use crate::scenario::Scenario;
use crate::step::StepRecord;
use crate::summary::{median_p99, EventSummary, Outcome, RunSummary};
use mujoco_sys::Model;
use nalgebra::Vector2;
use pacc_metrics::events::{EventMetricsConfig, EventRecorder};
use pacc_metrics::{MetricsError, RunMetrics, RunMetricsConfig, ZmpConfig};
use pacc_mpc::{Command, Controller, ControllerConfig, ControllerError, RobotParams};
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
    pub progress: Option<&'a mut (dyn FnMut(f64, f64) + Send)>,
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
    /// A key of the scenario's `[controller]` table is out of range or unknown.
    ControllerTable {
        /// The key, as written under `controller.`.
        key: String,
        /// What is wrong with it and what is allowed.
        message: String,
    },
    /// The controller refused its configuration or robot.
    Controller(ControllerError),
    /// The metrics refused their configuration (for example the transient length).
    Metrics(MetricsError),
    /// The run folder could not be prepared (nothing was simulated).
    Output(OutputError),
    /// The log could not be created (nothing was simulated).
    Log(LogError),
    /// The arm-aware profile's arm model could not be made from the scene.
    ArmModel(crate::arm_model::ArmLinearisationError),
}

impl EpisodeError {
    /// True for errors while writing the output files (the scenario itself is fine).
    /// A folder refused before anything was written (a link, foreign files) or a live-view
    /// port that cannot be served is not one: the input or the environment is wrong.
    pub fn is_output(&self) -> bool {
        match self {
            EpisodeError::Output(e) => !e.is_refusal(),
            EpisodeError::Log(crate::log::LogError::Live { .. }) => false,
            EpisodeError::Log(_) => true,
            _ => false,
        }
    }
}

impl std::fmt::Display for EpisodeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EpisodeError::Plant(e) => write!(f, "scene: {e}"),
            EpisodeError::ControllerTable { key, message } => {
                write!(f, "controller.{key}: {message}")
            }
            EpisodeError::Controller(e) => write!(f, "controller: {e}"),
            EpisodeError::Metrics(e) => write!(f, "metrics: {e}"),
            EpisodeError::Output(e) => write!(f, "{e}"),
            EpisodeError::Log(e) => write!(f, "log: {}", error_chain(e)),
            EpisodeError::ArmModel(e) => write!(
                f,
                "controller.profile = \"arm_aware\" needs the arm's linear model: {e}"
            ),
        }
    }
}

impl std::error::Error for EpisodeError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            EpisodeError::Plant(e) => Some(e),
            EpisodeError::ControllerTable { .. } => None,
            EpisodeError::Controller(e) => Some(e),
            EpisodeError::Metrics(e) => Some(e),
            EpisodeError::Output(e) => Some(e),
            EpisodeError::Log(e) => Some(e),
            EpisodeError::ArmModel(e) => Some(e),
        }
    }
}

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

/// Checks that `scene` (as [`resolve_scene`] found it) is a regular file that MuJoCo can
/// read: the error says what is there instead (`not found`, `is a folder, not a file`, `is a
/// device, not a file`).
///
/// ```
/// use pacc_sim::episode::check_scene_file;
/// let why = |path: &str| check_scene_file(path.as_ref()).unwrap_err().to_string();
/// assert!(why("/dev/zero").contains("a device"));
/// assert!(why("/tmp").contains("a folder"));
/// assert!(why("/no/such.xml").contains("not found"));
/// ```
pub fn check_scene_file(scene: &Path) -> Result<(), SceneFileError> {
    let path = scene.to_path_buf();
    match std::fs::metadata(scene) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(SceneFileError::NotFound(path)),
        Err(e) => Err(SceneFileError::Unreadable(path, e)),
        Ok(m) if m.is_file() => Ok(()),
        Ok(m) => Err(SceneFileError::NotAFile(
            path,
            crate::output::read::kind_of(m.file_type()),
        )),
    }
}

/// A scene path that is not a readable MJCF file ([`check_scene_file`]).
#[derive(Debug)]
pub enum SceneFileError {
    /// Nothing at the path.
    NotFound(PathBuf),
    /// The path cannot be examined (permissions, I/O).
    Unreadable(PathBuf, std::io::Error),
    /// Something else than a regular file is there (what it is, in words).
    NotAFile(PathBuf, &'static str),
}

impl std::fmt::Display for SceneFileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SceneFileError::NotFound(p) => write!(f, "file {} not found", p.display()),
            SceneFileError::Unreadable(p, e) => {
                write!(f, "file {} cannot be read: {e}", p.display())
            }
            SceneFileError::NotAFile(p, what) => {
                write!(f, "{} is {what}, not an MJCF file", p.display())
            }
        }
    }
}

impl std::error::Error for SceneFileError {}

/// The controller of a scenario: the robot's parameters read from the scenario's scene (with
/// its arm impedance; the payload stays unknown to the controller) and the `[controller]`
/// table.
pub fn controller_for(scenario: &Scenario) -> Result<Controller, EpisodeError> {
    controller_with(scenario, &|_| {})
}

/// [`controller_for`] with the configuration changed by `configure` before construction.
pub fn controller_with(
    scenario: &Scenario,
    configure: &dyn Fn(&mut ControllerConfig),
) -> Result<Controller, EpisodeError> {
    let scene = resolve_scene(&scenario.sim.scene);
    let model = Arc::new(configured_model(&scene, scenario).map_err(EpisodeError::Plant)?);
    build_controller(scenario, &model, configure).map(|(controller, _)| controller)
}

/// The controller of a scenario and its `[controller]` table resolved (recorded in the
/// summary; `configure` changes are not in it). The robot's parameters are read from the
/// scenario's configured `model` ([`crate::robot::robot_params`]): the arm's actual stiffness
/// and damping included (the estimator needs them; the payload stays unknown).
fn build_controller(
    scenario: &Scenario,
    model: &Arc<Model>,
    configure: &dyn Fn(&mut ControllerConfig),
) -> Result<(Controller, ControllerSpec), EpisodeError> {
    let nominal_trunk_height_m = RobotParams::aliengo_with_arm().nominal_trunk_height_m;
    let robot = robot_params(model, nominal_trunk_height_m).map_err(EpisodeError::Plant)?;
    let (mut config, resolved) = scenario
        .controller
        .build(scenario.gait, scenario.control_tick_s())
        .map_err(|KeyError { key, message }| EpisodeError::ControllerTable { key, message })?;
    config.stand_time_s = scenario.command.stand_s;
    fill_arm_prediction(scenario, &scenario.controller, &mut config)?;
    configure(&mut config);
    let controller = Controller::new(robot, config).map_err(EpisodeError::Controller)?;
    Ok((controller, resolved))
}

/// The arm-aware profile's arm model in `config` when `table` names that profile: the scene's
/// arm linearised at the payload the controller believes (the scenario's plus the table's
/// `arm_wrench.payload_offset_kg`).
fn fill_arm_prediction(
    scenario: &Scenario,
    table: &ControllerSpec,
    config: &mut ControllerConfig,
) -> Result<(), EpisodeError> {
    if table.profile.needs_arm_prediction() {
        let scene = resolve_scene(&scenario.sim.scene);
        let prediction = crate::arm_model::arm_prediction_for(
            &scene,
            scenario,
            config.arm_wrench.payload_offset_kg,
        )
        .map_err(EpisodeError::ArmModel)?;
        config.mpc.arm_prediction = Some(prediction);
    }
    Ok(())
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
    opts: EpisodeOptions<'_>,
    mut hooks: EpisodeHooks<'_>,
) -> Result<RunSummary, EpisodeError> {
    let mut episode = Episode::new(scenario, opts, hooks.configure.unwrap_or(&|_| {}))?;
    while episode.step().is_none() {
        if episode.ticked_mpc() {
            if let Some(f) = hooks.after_mpc_solve.as_mut() {
                f(&mut episode.controller);
            }
        }
        if let Some(f) = hooks.after_step.as_mut() {
            f(&episode.tau_nm, &episode.plant);
        }
    }
    Ok(episode.finish())
}

/// Where an episode's log goes: the run folder's files and the live view, and the first write
/// error (after which the log is dropped and the run goes on).
struct Recorder {
    folder: Option<RunFolder>,
    logger: Option<RunLogger>,
    body_poses: Vec<BodyPose>,
    error: Option<String>,
    writes_file: bool,
}

impl Recorder {
    fn record(&mut self, record: &StepRecord, plant: &Plant) {
        let Some(log) = self.logger.as_mut() else {
            return;
        };
        plant.body_poses_w(&mut self.body_poses);
        if let Err(e) = log.log_with_bodies(record, &self.body_poses) {
            self.error = Some(error_chain(&e));
            self.logger = None;
            if let Some(f) = &self.folder {
                f.discard_log();
            }
        }
    }

    /// Finishes the log; true when a finished MCAP file waits to be renamed into place (a live
    /// view alone writes none).
    fn finish_log(&mut self) -> bool {
        let Some(log) = self.logger.take() else {
            return false;
        };
        match log.finish() {
            Ok(_) => self.writes_file,
            Err(e) => {
                self.error.get_or_insert(error_chain(&e));
                if let Some(f) = &self.folder {
                    f.discard_log();
                }
                false
            }
        }
    }
}

/// One closed-loop episode of a scenario, advanced step by step.
///
/// ```no_run
/// use pacc_sim::episode::{Episode, EpisodeOptions};
/// use pacc_sim::scenario::Scenario;
///
/// let scenario = Scenario::from_file("scenarios/cdc_2kg.toml".as_ref())?;
/// let mut episode = Episode::new(&scenario, EpisodeOptions::headless(&scenario), &|_| {})?;
/// while episode.step().is_none() {
///     let record = episode.record().expect("a step was taken");
///     if record.zmp_margin_m.is_some_and(|m| m < 0.0) {
///         println!("ZMP outside the support at {:.3} s", record.time_s);
///     }
/// }
/// let summary = episode.finish();
/// println!("{:?}", summary.outcome);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Episode<'a> {
    scenario: Scenario,
    plant: Plant,
    controller: Controller,
    controller_config: ControllerSpec,
    command: Command,
    metrics: RunMetrics,
    locomotion: LocomotionStats,
    excitation: ExcitationRecorder,
    termination: Termination,
    events: EventSchedule,
    event_recorders: Vec<EventRecorder>,
    disturbance: Disturbance,
    zmp_config: ZmpConfig,
    recorder: Recorder,
    pacer: Option<Pacer>,
    progress: Option<&'a mut (dyn FnMut(f64, f64) + Send)>,
    control_every_n_steps: u64,
    n_steps: u64,
    steps: u64,
    tau_nm: [f64; 12],
    ticked_mpc: bool,
    solve_us: Vec<f64>,
    record: Option<StepRecord>,
    ending: Option<Ending>,
    started: Instant,
}

impl<'a> Episode<'a> {
    /// Sets up the plant, the controller (its configuration changed by `configure`), the
    /// metrics and the outputs; nothing is simulated yet.
    pub fn new(
        scenario: &Scenario,
        opts: EpisodeOptions<'a>,
        configure: &dyn Fn(&mut ControllerConfig),
    ) -> Result<Self, EpisodeError> {
        let model = Arc::new(configured_model(&opts.scene, scenario).map_err(EpisodeError::Plant)?);
        let plant = Plant::new(
            Arc::clone(&model),
            &scenario.noise,
            scenario.seed,
            scenario.arm.start,
        )
        .map_err(EpisodeError::Plant)?;
        let (controller, controller_config) = build_controller(scenario, &model, configure)?;
        let metrics_cfg = RunMetricsConfig::new(scenario.transient_s)
            .and_then(|c| c.with_arm_equilibrium_rad(plant.arm_equilibrium_rad()))
            .map_err(EpisodeError::Metrics)?;
        let folder = match &opts.run_dir {
            Some(dir) => Some(RunFolder::prepare(dir).map_err(EpisodeError::Output)?),
            None => None,
        };
        let logger = open_logger(scenario, &opts, &plant, folder.as_ref())?;
        if let Some(live) = logger.as_ref().and_then(RunLogger::live) {
            eprintln!(
                "live view: {} (Foxglove: Open connection > Foxglove WebSocket)",
                live.url()
            );
        }
        let event_config = EventMetricsConfig {
            near_boundary_margin_m: metrics_cfg.near_boundary_margin_m(),
            violation_margin_m: metrics_cfg.violation_margin_m(),
            ..EventMetricsConfig::default()
        };
        let event_recorders = scenario
            .events
            .iter()
            .map(|e| EventRecorder::new(e.times(), event_config))
            .collect::<Result<Vec<_>, _>>()
            .map_err(EpisodeError::Metrics)?;
        let dt_s = model.timestep_s();
        // The plant owns its model alone from here on (a payload event edits it).
        drop(model);
        Ok(Episode {
            events: EventSchedule::new(&scenario.events),
            event_recorders,
            disturbance: Disturbance::default(),
            scenario: scenario.clone(),
            command: Command {
                vel_b_mps: Vector2::new(scenario.command.forward_mps, scenario.command.lateral_mps),
                yaw_rate_radps: scenario.command.yaw_rate_radps,
                walk: true,
            },
            metrics: RunMetrics::new(metrics_cfg),
            locomotion: LocomotionStats::new(scenario.transient_s, dt_s),
            excitation: ExcitationRecorder::new(scenario.transient_s, dt_s, scenario.duration_s),
            termination: Termination::default(),
            zmp_config: ZmpConfig::default(),
            recorder: Recorder {
                writes_file: folder.is_some() && scenario.output.mcap,
                folder,
                logger,
                body_poses: Vec::new(),
                error: None,
            },
            pacer: opts.live.map(|l| Pacer::new(l.realtime_factor)),
            progress: opts.progress,
            control_every_n_steps: scenario.controller.control_every_n_steps as u64,
            n_steps: (scenario.duration_s / dt_s).round() as u64,
            steps: 0,
            tau_nm: [0.0; 12],
            ticked_mpc: false,
            solve_us: Vec::with_capacity((scenario.duration_s * 200.0) as usize),
            record: None,
            ending: None,
            started: Instant::now(),
            plant,
            controller,
            controller_config,
        })
    }

    /// Advances one physics step (the controller ticks every `control_every_n_steps` steps).
    /// Returns how the episode ended, once it has (`None` while it runs); further calls
    /// change nothing.
    pub fn step(&mut self) -> Option<&Ending> {
        if self.ending.is_none() {
            self.ending = self.advance();
        }
        self.ending.as_ref()
    }

    fn advance(&mut self) -> Option<Ending> {
        if self.steps >= self.n_steps {
            return Some(Ending::new(Outcome::Completed, ""));
        }
        if let Some(signal) = stop::requested() {
            return Some(Ending::new(
                Outcome::Interrupted,
                format!("{} at t = {:.3} s", signal.name(), self.plant.time_s()),
            ));
        }
        let dt_s = self.plant.model().timestep_s();
        let ticked = self.steps.is_multiple_of(self.control_every_n_steps);
        self.ticked_mpc = false;
        if ticked {
            let state = self.plant.robot_state();
            let tick_s = dt_s * self.control_every_n_steps as f64;
            match self.controller.tick(tick_s, &state, &self.command) {
                Ok(t) => self.tau_nm = t,
                Err(e) => return Some(Ending::new(Outcome::ControllerError, e.to_string())),
            }
            if self.controller.telemetry().mpc_solved {
                self.ticked_mpc = true;
                self.solve_us
                    .push(self.controller.mpc_solution().solve_time_s * 1e6);
            }
        }
        self.plant.apply_torques(&self.tau_nm);
        if !self.events.is_empty() {
            self.disturbance = self.events.at(self.plant.time_s());
            if let Err(e) = self.plant.apply_disturbance(&self.disturbance) {
                return Some(Ending::new(Outcome::Diverged, e.to_string()));
            }
        }
        if let Err(e) = self.plant.step() {
            return Some(Ending::new(Outcome::Diverged, e.to_string()));
        }
        self.steps += 1;

        let mut record = self.plant.record();
        let robot_mass_kg = self.plant.robot_mass_kg();
        record.measure(robot_mass_kg, &self.zmp_config);
        add_controller_fields(
            &mut record,
            &self.controller,
            &self.tau_nm,
            self.ticked_mpc,
            (!self.events.is_empty()).then_some(&self.disturbance),
            robot_mass_kg,
        );
        let sample = record.metrics_sample();
        let _ = self.metrics.push(&sample);
        for recorder in &mut self.event_recorders {
            recorder.push(&sample);
        }
        self.locomotion.push(&record);
        self.excitation.push(&record);
        self.recorder.record(&record, &self.plant);
        let ending = self.termination.check(&record);
        if ending.is_none() {
            if let Some(p) = self.pacer.as_mut() {
                p.wait_for(record.time_s);
            }
            if let Some(p) = self.progress.as_mut() {
                if self.steps % 500 == 1 {
                    p(record.time_s, self.scenario.duration_s);
                }
            }
        }
        self.record = Some(record);
        ending
    }

    /// The last step's record (`None` before the first step).
    pub fn record(&self) -> Option<&StepRecord> {
        self.record.as_ref()
    }

    /// The scenario the episode runs (its `[controller]` table as last set by
    /// [`Episode::reconfigure_controller`]).
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The `[controller]` table resolved: every key with the value the controller runs with
    /// now (what the summary records as `controller_config`).
    pub fn controller_settings(&self) -> &ControllerSpec {
        &self.controller_config
    }

    /// Replaces the controller's `[controller]` table between two steps. The table is checked
    /// as a scenario's is ([`ControllerSpec::build`]: an error names the key below
    /// `controller.` and its allowed range) and applied with
    /// [`pacc_mpc::Controller::reconfigure`]: the gait's timing (including a profile that
    /// changes it) cannot change while the episode runs. On an error nothing changes. The
    /// summary then records the new table. A `configure` function given to [`Episode::new`]
    /// is not applied again.
    ///
    /// ```no_run
    /// use pacc_sim::episode::{Episode, EpisodeOptions};
    /// use pacc_sim::scenario::Scenario;
    ///
    /// let scenario = Scenario::from_file("scenarios/cdc_2kg.toml".as_ref())?;
    /// let mut episode = Episode::new(&scenario, EpisodeOptions::headless(&scenario), &|_| {})?;
    /// for _ in 0..1000 {
    ///     episode.step();
    /// }
    /// let mut table = episode.scenario().controller.clone();
    /// table.support.margin_m = Some(0.04);
    /// episode.reconfigure_controller(&table)?;
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn reconfigure_controller(&mut self, table: &ControllerSpec) -> Result<(), EpisodeError> {
        let tick_s = self.plant.model().timestep_s() * table.control_every_n_steps as f64;
        let (mut config, resolved) = table
            .build(self.scenario.gait, tick_s)
            .map_err(|KeyError { key, message }| EpisodeError::ControllerTable { key, message })?;
        config.stand_time_s = self.scenario.command.stand_s;
        fill_arm_prediction(&self.scenario, table, &mut config)?;
        self.controller
            .reconfigure(config)
            .map_err(EpisodeError::Controller)?;
        self.control_every_n_steps = table.control_every_n_steps as u64;
        self.scenario.controller = table.clone();
        self.controller_config = resolved;
        Ok(())
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The controller.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The joint torques applied in the last step, N m (FL, FR, RL, RR x hip, thigh, calf).
    pub fn torques_nm(&self) -> &[f64; 12] {
        &self.tau_nm
    }

    /// Whether the controller solved its MPC in the last step.
    pub fn ticked_mpc(&self) -> bool {
        self.ticked_mpc
    }

    /// The arm's linear model at the run's carrying equilibrium for the excitation's prediction
    /// (`None` when the arm cannot be linearised, e.g. a statically unstable joint).
    fn excitation_arm_model(&self) -> Option<crate::arm_model::ArmLinearisation> {
        if self.excitation.samples() < excitation::MIN_SAMPLES {
            return None;
        }
        crate::arm_model::linearise_arm(self.plant.model()).ok()
    }

    /// Ends the episode (where it is, if it still runs: outcome `completed` up to the time
    /// reached), writes its files and returns its summary.
    pub fn finish(mut self) -> RunSummary {
        let wall_time_s = self.started.elapsed().as_secs_f64();
        let ending = self
            .ending
            .take()
            .unwrap_or_else(|| Ending::new(Outcome::Completed, ""));
        let has_log = self.recorder.finish_log();
        let stats = self.controller.mpc_stats();
        let (med, p99) = median_p99(&mut self.solve_us);
        let stride_frequency_hz = self.controller.config().gait.frequency_hz();
        let arm = self.excitation_arm_model();
        let excitation = self.excitation.summarise(stride_frequency_hz, arm.as_ref());
        let dt_s = self.plant.model().timestep_s();
        let sim_time_s = self.steps as f64 * dt_s;
        let fell_at_s =
            matches!(ending.outcome, Outcome::Fell | Outcome::PayloadOnFloor).then_some(sim_time_s);
        let events = self
            .scenario
            .events
            .iter()
            .zip(&self.event_recorders)
            .map(|(event, recorder)| EventSummary {
                kind: event.kind_name().to_owned(),
                start_s: event.start_s(),
                duration_s: event.duration_s(),
                metrics: recorder.summary(fell_at_s),
            })
            .collect();
        let mut summary = RunSummary {
            name: self.scenario.name.clone(),
            outcome: ending.outcome,
            outcome_detail: ending.detail,
            sim_time_s,
            wall_time_s,
            steps: self.steps,
            locomotion: self.locomotion.summary(),
            metrics: self.metrics.summary(),
            excitation,
            events,
            mpc_solve_us_median: med,
            mpc_solve_us_p99: p99,
            mpc_solves: stats.solves,
            mpc_failures: stats.failures,
            software: format!("{} {}", env!("CARGO_PKG_NAME"), env!("CARGO_PKG_VERSION")),
            controller_profile: self.scenario.controller.profile.name().to_string(),
            controller_config: self.controller_config,
            output_error: self.recorder.error.take(),
            scenario: self.scenario,
        };
        if let Some(folder) = &self.recorder.folder {
            let incomplete = summary.output_error.is_some();
            if let Err(e) = folder.commit(summary.to_json().as_bytes(), has_log, incomplete) {
                let e = e.to_string();
                summary.output_error = Some(match summary.output_error.take() {
                    Some(first) => format!("{first}; {e}"),
                    None => e,
                });
            }
        }
        summary
    }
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
            Err(EpisodeError::Log(e))
        }
    }
}
