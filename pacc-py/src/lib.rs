//! Python bindings of pacc: the native module `pacc._pacc` under the Python package `pacc`
//! (`python/pacc/`), built by maturin as an abi3 wheel.
//!
//! - `scenario`: scenarios from a TOML file or a Python dict, validated as the CLI validates
//!   them;
//! - `episode`: `pacc.Episode`, one MuJoCo episode stepped from Python, and `pacc.run`;
//! - `controller`: `pacc.Controller`, the embeddable controller alone (state in, torques out);
//! - `errors`: the Python exceptions (defined in `pacc/_errors.py`) raised with the CLI's
//!   messages;
//! - `convert`: values between TOML, JSON and Python.
//!
//! The GIL is released while MuJoCo and the controller run (`Python::allow_threads`).

mod controller;
mod convert;
mod episode;
mod errors;
mod scenario;

use pyo3::prelude::*;

/// The native part of the `pacc` package (use `import pacc`).
#[pymodule]
fn _pacc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(scenario::load_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(episode::run, m)?)?;
    m.add_class::<episode::Episode>()?;
    m.add_class::<controller::Controller>()?;
    Ok(())
}
