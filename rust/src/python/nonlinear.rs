//! Python bindings of the nonlinear Whipple bicycle's equations of motion, for the
//! cross-checks against the NumPy reference (no public Python class yet).

use std::collections::BTreeMap;

use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;

use super::models::matrix_to_array;
use crate::error::Error;
use crate::models::nonlinear::{
    NonlinearWhipple, SpeedMode, NONLINEAR_INPUT_NAMES, NONLINEAR_STATE_NAMES,
};
use crate::params::WhippleParameters;

/// A pair of matrices handed to Python, (A, B).
type MatrixPair<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

fn plant(parameters: &BTreeMap<String, f64>, speed: &str) -> Result<NonlinearWhipple, Error> {
    NonlinearWhipple::new(
        WhippleParameters::from_map(parameters)?,
        SpeedMode::from_name(speed)?,
    )
}

fn fixed<const N: usize>(name: &str, values: &[f64]) -> Result<[f64; N], Error> {
    values.try_into().map_err(|_| {
        Error::argument(
            name,
            format!("{} entries", values.len()),
            &format!("must have {N} entries"),
        )
    })
}

/// Checks that the parameters and the speed mode make a nonlinear Whipple bicycle.
#[pyfunction]
#[pyo3(signature = (parameters, speed = "held"))]
fn nonlinear_whipple_check(parameters: BTreeMap<String, f64>, speed: &str) -> PyResult<()> {
    plant(&parameters, speed)?;
    Ok(())
}

/// Checks a state from outside: finite, and the front wheel on the ground at its
/// pitch.
#[pyfunction]
fn nonlinear_whipple_check_state(
    parameters: BTreeMap<String, f64>,
    state: Vec<f64>,
) -> PyResult<()> {
    let bike = plant(&parameters, "held")?;
    Ok(bike.check_state(&fixed::<11>("state", &state)?)?)
}

/// The state's time derivative (11 entries), the solved pitch [rad] and the drive
/// torque [N m] of the nonlinear Whipple bicycle.
#[pyfunction]
#[pyo3(signature = (parameters, state, inputs, speed = "held"))]
fn nonlinear_whipple_evaluate(
    parameters: BTreeMap<String, f64>,
    state: Vec<f64>,
    inputs: Vec<f64>,
    speed: &str,
) -> PyResult<(Vec<f64>, f64, f64)> {
    let bike = plant(&parameters, speed)?;
    let e = bike.evaluate(
        &fixed::<11>("state", &state)?,
        &fixed::<4>("inputs", &inputs)?,
    )?;
    Ok((e.derivative.to_vec(), e.pitch, e.drive_torque))
}

/// All eight coordinates' second derivatives.
#[pyfunction]
#[pyo3(signature = (parameters, state, inputs, speed = "held"))]
fn nonlinear_whipple_accelerations(
    parameters: BTreeMap<String, f64>,
    state: Vec<f64>,
    inputs: Vec<f64>,
    speed: &str,
) -> PyResult<Vec<f64>> {
    let bike = plant(&parameters, speed)?;
    let state = fixed::<11>("state", &state)?;
    Ok(bike
        .coordinate_accelerations(&state, &fixed::<4>("inputs", &inputs)?)?
        .to_vec())
}

/// Total mechanical energy [J].
#[pyfunction]
fn nonlinear_whipple_energy(parameters: BTreeMap<String, f64>, state: Vec<f64>) -> PyResult<f64> {
    let bike = plant(&parameters, "free")?;
    Ok(bike.energy(&fixed::<11>("state", &state)?)?)
}

/// (A, B) about upright straight running at `speed` with the speed held, in the
/// Whipple model's state and input order.
#[pyfunction]
fn nonlinear_whipple_linearised<'py>(
    py: Python<'py>,
    parameters: BTreeMap<String, f64>,
    speed: f64,
) -> PyResult<MatrixPair<'py>> {
    let bike = plant(&parameters, "held")?;
    let ss = bike.linearised(speed)?;
    Ok((
        matrix_to_array(&ss.a).into_pyarray(py),
        matrix_to_array(&ss.b).into_pyarray(py),
    ))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("NONLINEAR_STATE_NAMES", NONLINEAR_STATE_NAMES.to_vec())?;
    m.add("NONLINEAR_INPUT_NAMES", NONLINEAR_INPUT_NAMES.to_vec())?;
    m.add_function(wrap_pyfunction!(nonlinear_whipple_check, m)?)?;
    m.add_function(wrap_pyfunction!(nonlinear_whipple_check_state, m)?)?;
    m.add_function(wrap_pyfunction!(nonlinear_whipple_evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(nonlinear_whipple_accelerations, m)?)?;
    m.add_function(wrap_pyfunction!(nonlinear_whipple_energy, m)?)?;
    m.add_function(wrap_pyfunction!(nonlinear_whipple_linearised, m)?)?;
    Ok(())
}
