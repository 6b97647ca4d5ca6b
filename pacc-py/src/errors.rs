//! The Python exceptions, raised with the messages the CLI prints (after its `error: `).
//!
//! The classes live in `pacc/_errors.py` (so that `ScenarioError` can be both a `PaccError`
//! and a `ValueError`); the bindings look them up when they raise one.

use pacc_sim::episode::EpisodeError;
use pacc_sim::scenario::{printable, ScenarioError};
use pyo3::prelude::*;

/// The longest message, in characters, as the CLI cuts it.
const MAX_MESSAGE_CHARS: usize = 2000;

/// An instance of `pacc._errors.<class>` with `message` (control characters escaped, cut as
/// the CLI cuts it) and the attributes `attrs`.
pub fn raise(py: Python<'_>, class: &str, message: &str, attrs: &[(&str, &str)]) -> PyErr {
    let message = printable(message, MAX_MESSAGE_CHARS);
    let made = (|| -> PyResult<PyErr> {
        let cls = py.import("pacc._errors")?.getattr(class)?;
        let err = cls.call1((message,))?;
        for (name, value) in attrs {
            err.setattr(*name, *value)?;
        }
        Ok(PyErr::from_value(err))
    })();
    made.unwrap_or_else(|e| e)
}

/// A scenario that does not validate: `pacc.ScenarioError` with `file` and `key`.
pub fn scenario_error(py: Python<'_>, e: &ScenarioError) -> PyErr {
    raise(
        py,
        "ScenarioError",
        &e.to_string(),
        &[("file", &e.file), ("key", &e.key)],
    )
}

/// An episode that could not start, as the CLI reports it: a `[controller]` key, the scene,
/// the arm (its linear model for `arm_aware` included) or the metrics' settings are
/// `ScenarioError`s; a controller that refuses its
/// configuration a `ControllerError`; the run folder or the log an `OutputError`.
pub fn episode_error(py: Python<'_>, file: &str, e: &EpisodeError) -> PyErr {
    let text = e.to_string();
    match e {
        EpisodeError::ControllerTable { key, .. } => raise(
            py,
            "ScenarioError",
            &text,
            &[("file", file), ("key", &format!("controller.{key}"))],
        ),
        EpisodeError::Plant(_) | EpisodeError::Metrics(_) | EpisodeError::ArmModel(_) => {
            raise(py, "ScenarioError", &text, &[("file", file), ("key", "")])
        }
        EpisodeError::Controller(_) => raise(py, "ControllerError", &text, &[]),
        EpisodeError::Output(_) | EpisodeError::Log(_) => raise(py, "OutputError", &text, &[]),
    }
}
