//! The extension module `ibrod._ibrod`: the library's scene, simulation and
//! run behind Python classes, numpy arrays in and out. The package `ibrod`
//! (pysrc/ibrod) re-exports it with the docstrings' stub beside it.
//!
//! - `scene`: `Scene`, a validated scene and its keys by path.
//! - `simulation`: `Simulation`, its rods and the arrays they give.
//! - `convert`: Python values ↔ the scene's JSON record, and array shapes.
//! - `signals`: running steps with the GIL released and Ctrl-C honoured.

mod convert;
mod scene;
mod signals;
mod simulation;

use pyo3::prelude::*;

pyo3::create_exception!(
    ibrod,
    SceneError,
    pyo3::exceptions::PyValueError,
    "A scene, or a value given for one, is invalid: the message names every problem and the key."
);
pyo3::create_exception!(
    ibrod,
    SimulationError,
    pyo3::exceptions::PyRuntimeError,
    "A run could not go on: the state stopped being finite, a backend failed, or an output could not be written."
);

/// A library error as the Python exception of its kind: a scene's problems
/// as `SceneError`, anything else as `SimulationError`; the message is the
/// one the command line prints.
pub(crate) fn error(e: anyhow::Error) -> PyErr {
    if e.downcast_ref::<ibrod::scene::SceneError>().is_some() {
        SceneError::new_err(format!("{e:#}"))
    } else {
        SimulationError::new_err(format!("{e:#}"))
    }
}

#[pymodule]
mod _ibrod {
    #[pymodule_export]
    use super::SceneError;
    #[pymodule_export]
    use super::SimulationError;
    #[pymodule_export]
    use super::scene::Scene;
    #[pymodule_export]
    use super::scene::builtins;
    #[pymodule_export]
    use super::simulation::{Rod, Rods, Simulation, adapters, run};
    use pyo3::prelude::*;

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        // The library's log records (warnings about a scene, a backend's
        // choice) go to Python's `logging`, under the logger "ibrod".
        pyo3_log::init();
        m.add("__version__", env!("CARGO_PKG_VERSION"))?;
        Ok(())
    }
}
