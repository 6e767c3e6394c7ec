//! `esosmc._native`: the Python extension module of the `esosmc` package.
//!
//! Thin over the `esosmc` library: scenarios, runs, sweeps (by shard) and Bode
//! analyses (`scenario.rs`), tunes, Monte Carlo studies (by shard) and models
//! (`studies.rs`), the controllers for a user's own loop
//! (`control.rs`), and the exceptions (`errors.rs`). The Python package
//! (`python/esosmc/`) adds the Pythonic layer: results as numpy arrays and
//! DataFrames, and the executors.

mod control;
mod errors;
mod reference;
mod scenario;
mod studies;

use pyo3::prelude::*;

/// The extension module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("InputError", py.get_type::<errors::InputError>())?;
    m.add("RunError", py.get_type::<errors::RunError>())?;
    m.add("ControlFault", py.get_type::<errors::ControlFault>())?;
    m.add_class::<scenario::NativeScenario>()?;
    m.add_class::<control::SlidingMode>()?;
    m.add_class::<control::Pid>()?;
    m.add_class::<control::Adrc>()?;
    m.add_function(wrap_pyfunction!(scenario::sweep_points, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::sweep_shard, m)?)?;
    m.add_function(wrap_pyfunction!(studies::tune_document, m)?)?;
    m.add_function(wrap_pyfunction!(studies::montecarlo_runs, m)?)?;
    m.add_function(wrap_pyfunction!(studies::montecarlo_shard, m)?)?;
    m.add_function(wrap_pyfunction!(studies::montecarlo_merge, m)?)?;
    m.add_function(wrap_pyfunction!(studies::model_file, m)?)?;
    m.add_function(wrap_pyfunction!(studies::model_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(reference::core_sequence, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
