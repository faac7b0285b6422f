//! The PyO3 bindings: the only module that knows about Python. Compiled with the
//! `python` feature, which maturin enables. Every core error becomes a Python
//! exception here, in one place (`From<Error> for PyErr`); long computations
//! release the GIL. One file per area of the API, each with a `register`.

use pyo3::exceptions::{PyArithmeticError, PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;

use crate::error::Error;

mod convert;
mod crossover;
mod design;
mod models;
mod montecarlo;
mod nonlinear;
mod simulation;
mod steady;

impl From<Error> for PyErr {
    fn from(error: Error) -> PyErr {
        match error {
            Error::Numerical(_) => PyArithmeticError::new_err(error.to_string()),
            Error::Interrupted => PyKeyboardInterrupt::new_err(error.to_string()),
            _ => PyValueError::new_err(error.to_string()),
        }
    }
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    models::register(m)?;
    crossover::register(m)?;
    design::register(m)?;
    simulation::register(m)?;
    montecarlo::register(m)?;
    nonlinear::register(m)?;
    steady::register(m)?;
    Ok(())
}
