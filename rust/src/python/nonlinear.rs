//! Python bindings of the nonlinear plants: [`NonlinearModel`], any nonlinear
//! plant of the core as one class (what `simulate` rides), and the nonlinear
//! Whipple bicycle's equations as functions, for the cross-checks against the
//! NumPy reference.

use std::collections::BTreeMap;
use std::sync::Arc;

use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;

use super::models::matrix_to_array;
use crate::error::{fmt_value, Error};
use crate::models::nonlinear::{
    NonlinearExtended, NonlinearPlant, NonlinearWhipple, SpeedMode, EXTENDED_INPUT_NAMES,
    EXTENDED_STATE_NAMES, NONLINEAR_INPUT_NAMES, NONLINEAR_STATE_NAMES,
};
use crate::models::torso::TorsoParameters;
use crate::params::WhippleParameters;

/// A pair of vectors handed to Python.
type VectorPair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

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

/// A nonlinear plant of the core.
#[pyclass(module = "bikerider._core", frozen)]
pub(crate) struct NonlinearModel {
    pub(crate) inner: Arc<dyn NonlinearPlant>,
}

#[pymethods]
impl NonlinearModel {
    /// The plant `kind` (`nonlinear_whipple`, `nonlinear_extended`) from the
    /// benchmark parameters (of the rear frame without the torso where the plant
    /// has one), the torso's (None for a plant without, required with) and the
    /// speed mode (`held`, `free`).
    #[new]
    #[pyo3(signature = (kind, parameters, torso = None, speed = "held"))]
    fn new(
        kind: &str,
        parameters: BTreeMap<String, f64>,
        torso: Option<BTreeMap<String, f64>>,
        speed: &str,
    ) -> PyResult<Self> {
        let mode = SpeedMode::from_name(speed)?;
        let parameters = WhippleParameters::from_map(&parameters)?;
        let inner: Arc<dyn NonlinearPlant> = match (kind, torso) {
            ("nonlinear_whipple", None) => Arc::new(NonlinearWhipple::new(parameters, mode)?),
            ("nonlinear_whipple", Some(_)) => {
                return Err(Error::argument(
                    "torso",
                    "a torso",
                    "the nonlinear Whipple bicycle has no torso (its rider is rigid)",
                )
                .into())
            }
            ("nonlinear_extended", Some(torso)) => Arc::new(NonlinearExtended::new(
                parameters,
                TorsoParameters::from_map(&torso)?,
                mode,
            )?),
            ("nonlinear_extended", None) => {
                return Err(Error::argument(
                    "torso",
                    "None",
                    "the nonlinear extended plant needs the torso's parameters",
                )
                .into())
            }
            (other, _) => {
                return Err(Error::argument(
                    "nonlinear plant",
                    format!("'{other}'"),
                    "must be nonlinear_whipple or nonlinear_extended",
                )
                .into())
            }
        };
        Ok(NonlinearModel { inner })
    }

    /// Short name (`nonlinear_whipple`, `nonlinear_extended`).
    #[getter]
    fn name(&self) -> &'static str {
        self.inner.name()
    }

    /// One line: what is simulated.
    #[getter]
    fn description(&self) -> &'static str {
        self.inner.description()
    }

    /// State names, in state order.
    #[getter]
    fn state_names(&self) -> Vec<&'static str> {
        self.inner.state_names().to_vec()
    }

    /// Input names, in input order.
    #[getter]
    fn input_names(&self) -> Vec<&'static str> {
        self.inner.input_names().to_vec()
    }

    /// Gravitational acceleration [m/s²].
    #[getter]
    fn gravity(&self) -> f64 {
        self.inner.gravity()
    }

    /// Upright straight running at `speed` [m/s].
    fn upright_state(&self, speed: f64) -> Vec<f64> {
        self.inner.upright_state(speed)
    }

    /// `state` with its dependent coordinate (pitch) solved from the contact.
    fn project(&self, state: Vec<f64>) -> PyResult<Vec<f64>> {
        check_length("state", &state, self.inner.n_states())?;
        let mut state = state;
        for (name, value) in self.inner.state_names().iter().zip(&state) {
            if !value.is_finite() {
                return Err(Error::argument(name, fmt_value(*value), "must be finite").into());
            }
        }
        self.inner.project(&mut state).map_err(|e| match e {
            Error::Numerical(message) => Error::argument("state", "its roll and steer", &message),
            other => other,
        })?;
        Ok(state)
    }

    /// Raises ValueError unless `state` is finite and on the contact constraints.
    fn check_state(&self, state: Vec<f64>) -> PyResult<()> {
        Ok(self.inner.check_state(&state)?)
    }

    /// The state's time derivative under `inputs` and the drive torque [N m].
    fn derivative(&self, state: Vec<f64>, inputs: Vec<f64>) -> PyResult<(Vec<f64>, f64)> {
        check_length("state", &state, self.inner.n_states())?;
        check_length("inputs", &inputs, self.inner.input_names().len())?;
        let mut out = vec![0.0; state.len()];
        let torque = self.inner.derivative(&state, &inputs, &mut out)?;
        Ok((out, torque))
    }

    /// Total mechanical energy [J].
    fn energy(&self, state: Vec<f64>) -> PyResult<f64> {
        check_length("state", &state, self.inner.n_states())?;
        Ok(self.inner.energy(&state)?)
    }

    /// The total energy [J] and the drive torque [N m] at each row of `states`
    /// (rows of the plant's states) under the plant inputs of the same row of
    /// `inputs`: the output channels of a recorded run.
    fn channels<'py>(
        &self,
        py: Python<'py>,
        states: PyReadonlyArray2<'py, f64>,
        inputs: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<VectorPair<'py>> {
        let (states, inputs) = (states.as_array(), inputs.as_array());
        let (n, m) = (self.inner.n_states(), self.inner.input_names().len());
        if states.ncols() != n || inputs.ncols() != m || states.nrows() != inputs.nrows() {
            return Err(Error::argument(
                "channels",
                format!("states {:?}, inputs {:?}", states.shape(), inputs.shape()),
                &format!("need rows of {n} states and of {m} inputs, as many of each"),
            )
            .into());
        }
        let rows: Vec<(Vec<f64>, Vec<f64>)> = states
            .rows()
            .into_iter()
            .zip(inputs.rows())
            .map(|(x, u)| (x.to_vec(), u.to_vec()))
            .collect();
        let plant = &self.inner;
        let (energy, torque) = py.detach(|| -> Result<(Vec<f64>, Vec<f64>), Error> {
            let mut derivative = vec![0.0; n];
            let mut energy = Vec::with_capacity(rows.len());
            let mut torque = Vec::with_capacity(rows.len());
            for (x, u) in &rows {
                energy.push(plant.energy(x)?);
                torque.push(plant.derivative(x, u, &mut derivative)?);
            }
            Ok((energy, torque))
        })?;
        Ok((energy.into_pyarray(py), torque.into_pyarray(py)))
    }

    /// (A, B) about upright straight running at `speed`, speed held, in the
    /// corresponding linear model's state and input order.
    fn linearised<'py>(&self, py: Python<'py>, speed: f64) -> PyResult<MatrixPair<'py>> {
        let ss = self.inner.linearised(speed)?;
        Ok((
            matrix_to_array(&ss.a).into_pyarray(py),
            matrix_to_array(&ss.b).into_pyarray(py),
        ))
    }
}

fn check_length(name: &str, values: &[f64], n: usize) -> Result<(), Error> {
    if values.len() == n {
        Ok(())
    } else {
        Err(Error::argument(
            name,
            format!("{} entries", values.len()),
            &format!("must have {n} entries"),
        ))
    }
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
    m.add_class::<NonlinearModel>()?;
    m.add("NONLINEAR_STATE_NAMES", NONLINEAR_STATE_NAMES.to_vec())?;
    m.add("NONLINEAR_INPUT_NAMES", NONLINEAR_INPUT_NAMES.to_vec())?;
    m.add("EXTENDED_STATE_NAMES", EXTENDED_STATE_NAMES.to_vec())?;
    m.add("EXTENDED_INPUT_NAMES", EXTENDED_INPUT_NAMES.to_vec())?;
    m.add_function(wrap_pyfunction!(nonlinear_whipple_check_state, m)?)?;
    m.add_function(wrap_pyfunction!(nonlinear_whipple_evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(nonlinear_whipple_accelerations, m)?)?;
    m.add_function(wrap_pyfunction!(nonlinear_whipple_energy, m)?)?;
    m.add_function(wrap_pyfunction!(nonlinear_whipple_linearised, m)?)?;
    Ok(())
}
