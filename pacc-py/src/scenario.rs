//! Scenarios from Python (a TOML file or a dict), validated exactly as the CLI validates a
//! scenario file.

use crate::convert::{dict_to_toml, py_to_toml, toml_to_py};
use crate::errors::{raise, scenario_error};
use pacc_sim::episode::{check_scene_file, resolve_scene};
use pacc_sim::scenario::Scenario;
use pyo3::exceptions::PyUserWarning;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::ffi::CString;
use std::path::PathBuf;

/// The label of a scenario given as a dict, in place of a file name in error messages.
pub const DICT_LABEL: &str = "scenario dict";

/// A validated scenario and the label its errors name (the file, or [`DICT_LABEL`]).
pub struct Loaded {
    /// The scenario, overrides applied.
    pub scenario: Scenario,
    /// The file (with ` (with overrides)` when `duration_s` or `seed` were given), or
    /// [`DICT_LABEL`].
    pub label: String,
}

/// Reads `source` (a path to a TOML file, or a dict with the file's keys) and applies the
/// overrides as the CLI's `--duration` and `--seed` do (a transient as long as the shortened
/// run is halved, with a warning).
pub fn load(
    py: Python<'_>,
    source: &Bound<'_, PyAny>,
    duration_s: Option<f64>,
    seed: Option<&Bound<'_, PyAny>>,
) -> PyResult<Loaded> {
    let (mut scenario, mut label) = if let Ok(d) = source.downcast::<PyDict>() {
        let mut table = dict_to_toml(d, "")?;
        // A dict has no file name to take the run's name from.
        table
            .entry("name")
            .or_insert_with(|| toml::Value::String("run".into()));
        let text = toml::to_string(&table).map_err(|e| {
            raise(
                py,
                "ScenarioError",
                &format!("{DICT_LABEL}: {e}"),
                &[("file", DICT_LABEL), ("key", "")],
            )
        })?;
        let s = Scenario::from_toml_str(&text, DICT_LABEL).map_err(|e| scenario_error(py, &e))?;
        (s, DICT_LABEL.to_string())
    } else {
        let path: PathBuf = source.extract().map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err(
                "a scenario is a path to a TOML file (str or os.PathLike) or a dict with its keys",
            )
        })?;
        let s = Scenario::from_file(&path).map_err(|e| scenario_error(py, &e))?;
        (s, path.display().to_string())
    };
    if duration_s.is_some() || seed.is_some() {
        let mut table: toml::Table =
            toml::from_str(&scenario.to_toml()).expect("a scenario's own TOML parses");
        if let Some(d) = duration_s {
            table.insert("duration_s".into(), toml::Value::Float(d));
            if d.is_finite() && d > 0.0 && scenario.transient_s >= d {
                let t = 0.5 * d;
                let note = format!(
                    "transient_s lowered from {} s to {t} s for duration_s = {d}",
                    scenario.transient_s
                );
                let note = CString::new(note).expect("no NUL in a number");
                PyErr::warn(py, &py.get_type::<PyUserWarning>(), &note, 2)?;
                table.insert("transient_s".into(), toml::Value::Float(t));
            }
        }
        if let Some(seed) = seed {
            table.insert("seed".into(), py_to_toml(seed, "seed")?);
        }
        let text = toml::to_string(&table).expect("a table of scenario values serialises");
        if label != DICT_LABEL {
            label = format!("{label} (with overrides)");
        }
        scenario = Scenario::from_toml_str(&text, &label).map_err(|e| scenario_error(py, &e))?;
    }
    check_scene_file(&resolve_scene(&scenario.sim.scene)).map_err(|why| {
        raise(
            py,
            "ScenarioError",
            &format!("{label}: `sim.scene`: {why}"),
            &[("file", &label), ("key", "sim.scene")],
        )
    })?;
    Ok(Loaded { scenario, label })
}

/// Reads and validates a scenario: a path to a TOML file or a dict with the same keys
/// (nested tables as dicts). Returns the scenario with every default filled in, as a dict
/// (it can be passed back to `run` or `Episode`). `duration_s` and `seed` override the
/// file's values as the CLI's `--duration` and `--seed` do. Raises `pacc.ScenarioError` with
/// the message the CLI prints (file, key, value, allowed range).
#[pyfunction]
#[pyo3(signature = (scenario, *, duration_s=None, seed=None))]
pub fn load_scenario<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    duration_s: Option<f64>,
    seed: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let loaded = load(py, scenario, duration_s, seed.as_ref())?;
    let value: toml::Value =
        toml::from_str(&loaded.scenario.to_toml()).expect("a scenario's own TOML parses");
    toml_to_py(py, &value)
}
