//! `pacc.Episode`: one closed-loop MuJoCo episode stepped from Python, and `pacc.run`: one
//! episode run to its end.

use crate::convert::{dict_to_toml, f64_array, py_to_toml, to_py};
use crate::errors::{episode_error, raise, scenario_error};
use crate::scenario::{load, Loaded};
use pacc_sim::episode::{resolve_scene, Episode as SimEpisode, EpisodeOptions};
use pacc_sim::output::FolderLock;
use pacc_sim::scenario::Scenario;
use pacc_sim::summary::{Outcome, RunSummary};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

/// Steps run with the GIL released before Ctrl-C is looked at (0.2 s of simulated time).
const STEPS_BETWEEN_SIGNAL_CHECKS: u64 = 100;

/// A started episode, its run folder's lock and the label its errors name.
pub struct Running {
    episode: SimEpisode<'static>,
    /// Held while the episode may write its folder.
    _lock: Option<FolderLock>,
    label: String,
}

impl Running {
    /// Sets up the episode of `loaded`; with `out_dir` it writes `<out_dir>/<name>/` (locked
    /// as the CLI locks it), else nothing.
    pub fn start(
        py: Python<'_>,
        loaded: Loaded,
        out_dir: Option<PathBuf>,
        mcap: bool,
    ) -> PyResult<Running> {
        let Loaded {
            mut scenario,
            label,
        } = loaded;
        scenario.output.mcap = scenario.output.mcap && mcap;
        let (run_dir, lock) = match out_dir {
            Some(dir) => {
                scenario.output.dir = dir;
                let run_dir = scenario.output.dir.join(&scenario.name);
                let lock = FolderLock::whole(&run_dir)
                    .map_err(|e| raise(py, "OutputError", &e.to_string(), &[]))?;
                (Some(run_dir), Some(lock))
            }
            None => (None, None),
        };
        let opts = EpisodeOptions {
            scene: resolve_scene(&scenario.sim.scene),
            run_dir,
            progress: None,
            live: None,
        };
        let episode = py
            .allow_threads(|| SimEpisode::new(&scenario, opts, &|_| {}))
            .map_err(|e| episode_error(py, &label, &e))?;
        Ok(Running {
            episode,
            _lock: lock,
            label,
        })
    }

    /// Advances up to `steps` physics steps with the GIL released; returns the outcome once
    /// the episode has ended. Ctrl-C between two batches raises `KeyboardInterrupt`.
    pub fn advance(&mut self, py: Python<'_>, steps: u64) -> PyResult<Option<Outcome>> {
        let mut left = steps;
        loop {
            let batch = left.min(STEPS_BETWEEN_SIGNAL_CHECKS);
            let episode = &mut self.episode;
            let ended = py.allow_threads(move || {
                for _ in 0..batch {
                    if let Some(ending) = episode.step() {
                        return Some(ending.outcome);
                    }
                }
                None
            });
            left -= batch;
            if ended.is_some() || left == 0 {
                return Ok(ended);
            }
            py.check_signals()?;
        }
    }

    /// Ends the episode and writes its files (see [`SimEpisode::finish`]).
    pub fn finish(self) -> RunSummary {
        self.episode.finish()
    }
}

/// One closed-loop episode of a scenario, advanced one physics step (`sim.timestep_s`) at a
/// time: stand, start the gait, walk; it ends on a fall, a diverging simulation, the payload
/// on the floor, a controller error, or at `duration_s`.
///
/// `Episode(scenario, *, out_dir=None, duration_s=None, seed=None, mcap=True)`: `scenario`
/// is a TOML path or a dict with the file's keys; the other arguments as in `pacc.run`.
/// Arrays are NumPy `float64` copies; names carry their frame (`_w` world, `_b` trunk) and
/// unit (`_m`, `_mps`, `_rad`, `_radps`, `_nm`, `_n`). Leg joints are ordered FL, FR, RL, RR x
/// (hip, thigh, calf); arm joints (yaw, pitch, pitch).
#[pyclass(module = "pacc", unsendable)]
pub struct Episode {
    running: Option<Running>,
    outcome: Option<Outcome>,
    detail: String,
}

impl Episode {
    fn running(&self) -> PyResult<&Running> {
        self.running
            .as_ref()
            .ok_or_else(|| PyRuntimeError::new_err("the episode is finished"))
    }

    fn running_mut(&mut self) -> PyResult<&mut Running> {
        self.running
            .as_mut()
            .ok_or_else(|| PyRuntimeError::new_err("the episode is finished"))
    }

    fn sim(&self) -> PyResult<&SimEpisode<'static>> {
        Ok(&self.running()?.episode)
    }
}

#[pymethods]
impl Episode {
    #[new]
    #[pyo3(signature = (scenario, *, out_dir=None, duration_s=None, seed=None, mcap=true))]
    fn new(
        py: Python<'_>,
        scenario: &Bound<'_, PyAny>,
        out_dir: Option<PathBuf>,
        duration_s: Option<f64>,
        seed: Option<Bound<'_, PyAny>>,
        mcap: bool,
    ) -> PyResult<Self> {
        let loaded = load(py, scenario, duration_s, seed.as_ref())?;
        Ok(Episode {
            running: Some(Running::start(py, loaded, out_dir, mcap)?),
            outcome: None,
            detail: String::new(),
        })
    }

    /// Advances `steps` physics steps (1 by default; fewer when the episode ends), with the
    /// GIL released. Returns `None` while the episode runs, else its outcome (`"completed"`,
    /// `"fell"`, `"diverged"`, `"payload_on_floor"`, `"controller_error"`); once ended,
    /// further calls return the same outcome and change nothing. After `finish`, raises
    /// `RuntimeError`.
    #[pyo3(signature = (steps=1))]
    fn step(&mut self, py: Python<'_>, steps: u64) -> PyResult<Option<&'static str>> {
        let running = self
            .running
            .as_mut()
            .ok_or_else(|| PyRuntimeError::new_err("the episode is finished"))?;
        if let Some(o) = self.outcome {
            return Ok(Some(o.as_str()));
        }
        let ended = running.advance(py, steps)?;
        if ended.is_some() {
            // The ending's detail, while the episode still holds it.
            self.detail = running
                .episode
                .step()
                .map(|e| e.detail.clone())
                .unwrap_or_default();
        }
        self.outcome = ended;
        Ok(ended.map(Outcome::as_str))
    }

    /// Runs the episode to its end (GIL released) and returns its outcome.
    fn run_to_end(&mut self, py: Python<'_>) -> PyResult<&'static str> {
        Ok(self.step(py, u64::MAX)?.unwrap_or("completed"))
    }

    /// The outcome once the episode has ended, else `None`.
    #[getter]
    fn outcome(&self) -> Option<&'static str> {
        self.outcome.map(Outcome::as_str)
    }

    /// Why the episode ended, in words (empty while it runs and for a completed one).
    #[getter]
    fn outcome_detail(&self) -> &str {
        &self.detail
    }

    /// Simulated time, s.
    #[getter]
    fn time_s(&self) -> PyResult<f64> {
        Ok(self.sim()?.plant().time_s())
    }

    /// Physics step, s (`sim.timestep_s`).
    #[getter]
    fn timestep_s(&self) -> PyResult<f64> {
        Ok(self.sim()?.plant().model().timestep_s())
    }

    /// The scenario as run (every default filled in), as a dict.
    #[getter]
    fn scenario<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let value: toml::Value = toml::from_str(&self.sim()?.scenario().to_toml())
            .expect("a scenario's own TOML parses");
        crate::convert::toml_to_py(py, &value)
    }

    /// Joint torques applied in the last step, N m, shape (12,).
    #[getter]
    fn torques_nm<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        f64_array(py, self.sim()?.torques_nm())
    }

    /// Trunk origin, world, m, shape (3,).
    #[getter]
    fn base_pos_w_m<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (p, _) = self.sim()?.plant().base_pose_w();
        f64_array(py, p.as_slice())
    }

    /// Trunk orientation (trunk to world) as a quaternion w, x, y, z, shape (4,).
    #[getter]
    fn base_quat_wxyz<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (_, q) = self.sim()?.plant().base_pose_w();
        f64_array(py, &[q.w, q.i, q.j, q.k])
    }

    /// Trunk roll, pitch, yaw (ZYX), rad, shape (3,).
    #[getter]
    fn base_rpy_rad<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (_, q) = self.sim()?.plant().base_pose_w();
        let (r, p, y) = q.euler_angles();
        f64_array(py, &[r, p, y])
    }

    /// Trunk origin velocity, world, m/s, shape (3,).
    #[getter]
    fn base_linvel_w_mps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        f64_array(py, self.sim()?.plant().base_linvel_w_mps().as_slice())
    }

    /// Trunk angular velocity, trunk frame, rad/s, shape (3,).
    #[getter]
    fn base_angvel_b_radps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let s = self.sim()?.plant().exact_state();
        f64_array(py, s.base_angvel_b_radps.as_slice())
    }

    /// Leg joint angles, rad, shape (12,).
    #[getter]
    fn joint_q_rad<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        f64_array(py, &self.sim()?.plant().exact_state().joint_q_rad)
    }

    /// Leg joint rates, rad/s, shape (12,).
    #[getter]
    fn joint_dq_radps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        f64_array(py, &self.sim()?.plant().exact_state().joint_dq_radps)
    }

    /// Arm joint angles (yaw, pitch, pitch), rad, shape (3,).
    #[getter]
    fn arm_q_rad<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        f64_array(py, &self.sim()?.plant().exact_state().arm_q_rad)
    }

    /// Arm joint rates, rad/s, shape (3,).
    #[getter]
    fn arm_dq_radps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        f64_array(py, &self.sim()?.plant().exact_state().arm_dq_radps)
    }

    /// The signed distance of the ZMP (with the hook force) to the support polygon after the
    /// last step, m (positive inside); `None` before the first step or when undefined.
    #[getter]
    fn zmp_margin_m(&self) -> PyResult<Option<f64>> {
        Ok(self.sim()?.record().and_then(|r| r.zmp_margin_m))
    }

    /// The last step's record as a dict (`None` before the first step): every field of the
    /// Rust `StepRecord` under its name (the simulator's truth, the ZMP, support polygon,
    /// margins and centre of pressure, the controller's estimate, plan and MPC statistics), in
    /// SI units with the frame in the name; arrays as NumPy arrays, undefined values `None`.
    fn record<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(record) = self.sim()?.record() else {
            return Ok(None);
        };
        let dict = to_py(py, record)?.downcast_into::<PyDict>()?;
        let numpy = py.import("numpy")?;
        let lists: Vec<Bound<'py, PyAny>> = dict
            .iter()
            .filter(|(_, v)| v.is_instance_of::<PyList>())
            .map(|(k, _)| k)
            .collect();
        for key in lists {
            let list = dict.get_item(&key)?.expect("listed above");
            dict.set_item(&key, numpy.call_method1("array", (list,))?)?;
        }
        Ok(Some(dict))
    }

    /// The `[controller]` table the controller runs with now, every key filled in (as the
    /// summary's `controller_config`), as a dict of dicts.
    fn controller_settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, self.sim()?.controller_settings())
    }

    /// Changes `[controller]` settings between two steps: `set_controller("support.margin_m",
    /// 0.04)` (a dotted key below `controller.`) or `set_controller({"support": {"margin_m":
    /// 0.04}})`. The changed scenario is validated exactly as a scenario file (an unknown
    /// key, a wrong type or an out-of-range value raises `pacc.ScenarioError` with the
    /// message the CLI prints for that file); then the controller takes the settings at the
    /// next step, keeping its state. The gait's timing (`gait.*`, or a `profile` that changes
    /// it) cannot change while the episode runs (`pacc.ControllerError`). On an error nothing
    /// changes.
    #[pyo3(signature = (key, value=None))]
    fn set_controller(
        &mut self,
        py: Python<'_>,
        key: &Bound<'_, PyAny>,
        value: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let running = self.running_mut()?;
        let mut table: toml::Table = toml::from_str(&running.episode.scenario().to_toml())
            .expect("a scenario's own TOML parses");
        let controller = table
            .entry("controller")
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let changes: toml::Table = match (key.downcast::<PyDict>(), value) {
            (Ok(d), None) => dict_to_toml(d, "controller")?,
            (Err(_), Some(v)) => {
                let dotted: String = key.extract()?;
                let mut nested = toml::Table::new();
                let parts: Vec<&str> = dotted.split('.').collect();
                let mut at = &mut nested;
                for part in &parts[..parts.len() - 1] {
                    at = at
                        .entry(part.to_string())
                        .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                        .as_table_mut()
                        .expect("just inserted a table");
                }
                at.insert(
                    parts[parts.len() - 1].to_string(),
                    py_to_toml(v, &format!("controller.{dotted}"))?,
                );
                nested
            }
            _ => {
                return Err(PyValueError::new_err(
                    "set_controller takes a dotted key and a value, or one dict of settings",
                ))
            }
        };
        merge(controller, changes);
        let text = toml::to_string(&table).expect("a table of scenario values serialises");
        let changed =
            Scenario::from_toml_str(&text, &running.label).map_err(|e| scenario_error(py, &e))?;
        let label = running.label.clone();
        running
            .episode
            .reconfigure_controller(&changed.controller)
            .map_err(|e| episode_error(py, &label, &e))
    }

    /// Ends the episode (where it is, if it still runs: outcome `completed` up to the time
    /// reached), writes its files (with `out_dir`) and returns the summary as a dict. The
    /// episode cannot be used afterwards.
    fn finish<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let running = self
            .running
            .take()
            .ok_or_else(|| PyRuntimeError::new_err("the episode is finished"))?;
        let summary = py.allow_threads(move || running.finish());
        to_py(py, &summary)
    }

    fn __repr__(&self) -> String {
        match &self.running {
            Some(r) => format!(
                "<pacc.Episode {} t={:.3} s{}>",
                r.episode.scenario().name,
                r.episode.plant().time_s(),
                self.outcome
                    .map(|o| format!(" {}", o.as_str()))
                    .unwrap_or_default()
            ),
            None => "<pacc.Episode finished>".into(),
        }
    }
}

/// Merges `changes` into the TOML value `into` (tables key by key, other values replaced).
fn merge(into: &mut toml::Value, changes: toml::Table) {
    let Some(table) = into.as_table_mut() else {
        *into = toml::Value::Table(changes);
        return;
    };
    for (k, v) in changes {
        match (table.get_mut(&k), v) {
            (Some(existing @ toml::Value::Table(_)), toml::Value::Table(sub)) => {
                merge(existing, sub)
            }
            (_, v) => {
                table.insert(k, v);
            }
        }
    }
}

/// Runs one headless episode of `scenario` (a TOML path or a dict) to its end and returns
/// its summary (the contents of `summary.json`) as a dict. With `out_dir`, writes
/// `<out_dir>/<name>/summary.json` and (unless `mcap=False`) `run.mcap` as the CLI's `--out`
/// does, holding the run folder's lock; without it nothing is written. The GIL is released
/// while the episode runs; Ctrl-C stops it between steps (`KeyboardInterrupt`, no summary
/// is written). Raises `ScenarioError`, `ControllerError` or `OutputError` with the CLI's
/// messages when the run cannot start.
#[pyfunction]
#[pyo3(signature = (scenario, *, out_dir=None, duration_s=None, seed=None, mcap=true))]
pub fn run<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    out_dir: Option<PathBuf>,
    duration_s: Option<f64>,
    seed: Option<Bound<'py, PyAny>>,
    mcap: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let loaded = load(py, scenario, duration_s, seed.as_ref())?;
    let mut running = Running::start(py, loaded, out_dir, mcap)?;
    running.advance(py, u64::MAX)?;
    let summary = running.finish();
    to_py(py, &summary)
}
