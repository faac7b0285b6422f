//! Python bindings of the linear models and their stability analysis.

use std::collections::BTreeMap;

use nalgebra::DMatrix;
use nalgebra::DVector;
use num_complex::Complex64;
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::controllability::{gramian, kalman_rank, minimum_energy, modal_controllability};
use crate::eigen::eigen;
use crate::error::Error;
use crate::models::torso::TORSO_NAMES;
use crate::models::tyres::{Tyre, TYRE_NAMES};
use crate::models::{
    default_plant, merge_torso, split_torso, DetailedModel, DetailedNoTorsoModel, ExtendedModel,
    LinearModel, RidingPlant, SteerReaction, TorsoParameters, TyreParameters, WhippleModel,
};
use crate::params::{WhippleParameters, WHIPPLE_NAMES};
use crate::stability::{self, CriticalSpeeds, Direction, SpeedSearch};
use crate::transfer::{output_names, siso};

pub(crate) fn matrix_to_array(m: &DMatrix<f64>) -> Array2<f64> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)])
}

fn complex_matrix_to_array(m: &DMatrix<Complex64>) -> Array2<Complex64> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)])
}

/// A pair of matrices handed to Python, e.g. (A, B).
type ArrayPair<'py, A> = (Bound<'py, A>, Bound<'py, A>);

/// A linear bicycle(-rider) model of the core.
#[pyclass(module = "bikerider._core", frozen)]
pub(crate) struct Model {
    pub(crate) inner: Box<dyn LinearModel>,
}

#[pymethods]
impl Model {
    /// The Whipple benchmark model from a mapping of the 26 benchmark names.
    #[staticmethod]
    fn whipple(parameters: BTreeMap<String, f64>) -> PyResult<Self> {
        let parameters = WhippleParameters::from_map(&parameters)?;
        Ok(Model {
            inner: Box::new(WhippleModel::new(parameters)?),
        })
    }

    /// The extended model (upper-torso lean) from the rear frame's benchmark
    /// parameters (rear body without the torso) and the torso's.
    #[staticmethod]
    fn extended(
        rear_frame: BTreeMap<String, f64>,
        torso: BTreeMap<String, f64>,
        steer_reaction: &str,
    ) -> PyResult<Self> {
        Ok(Model {
            inner: Box::new(ExtendedModel::with_steer_reaction(
                WhippleParameters::from_map(&rear_frame)?,
                TorsoParameters::from_map(&torso)?,
                parse_steer_reaction(steer_reaction)?,
            )?),
        })
    }

    /// The detailed model (slipping tyres) from the rear frame, torso and tyres.
    #[staticmethod]
    fn detailed(
        rear_frame: BTreeMap<String, f64>,
        torso: BTreeMap<String, f64>,
        rear_tyre: BTreeMap<String, f64>,
        front_tyre: BTreeMap<String, f64>,
        steer_reaction: &str,
    ) -> PyResult<Self> {
        let tyres = TyreParameters {
            rear: Tyre::from_map(&rear_tyre, "rear")?,
            front: Tyre::from_map(&front_tyre, "front")?,
        };
        Ok(Model {
            inner: Box::new(DetailedModel::with_steer_reaction(
                WhippleParameters::from_map(&rear_frame)?,
                TorsoParameters::from_map(&torso)?,
                tyres,
                parse_steer_reaction(steer_reaction)?,
            )?),
        })
    }

    /// The detailed model without the torso from the bicycle's benchmark parameters
    /// (rear body as given) and the tyres.
    #[staticmethod]
    fn detailed_no_torso(
        parameters: BTreeMap<String, f64>,
        rear_tyre: BTreeMap<String, f64>,
        front_tyre: BTreeMap<String, f64>,
    ) -> PyResult<Self> {
        let tyres = TyreParameters {
            rear: Tyre::from_map(&rear_tyre, "rear")?,
            front: Tyre::from_map(&front_tyre, "front")?,
        };
        Ok(Model {
            inner: Box::new(DetailedNoTorsoModel::new(
                WhippleParameters::from_map(&parameters)?,
                tyres,
            )?),
        })
    }

    #[getter]
    fn name(&self) -> &'static str {
        self.inner.name()
    }

    #[getter]
    fn state_names(&self) -> Vec<&'static str> {
        self.inner.state_names().to_vec()
    }

    #[getter]
    fn input_names(&self) -> Vec<&'static str> {
        self.inner.input_names().to_vec()
    }

    fn coefficient_matrices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        for (name, matrix) in self.inner.coefficient_matrices() {
            dict.set_item(name, matrix_to_array(&matrix).into_pyarray(py))?;
        }
        Ok(dict)
    }

    fn state_space<'py>(
        &self,
        py: Python<'py>,
        speed: f64,
    ) -> PyResult<ArrayPair<'py, PyArray2<f64>>> {
        let ss = self.inner.state_space(speed)?;
        Ok((
            matrix_to_array(&ss.a).into_pyarray(py),
            matrix_to_array(&ss.b).into_pyarray(py),
        ))
    }

    fn state_space_many<'py>(
        &self,
        py: Python<'py>,
        speeds: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<ArrayPair<'py, PyArray3<f64>>> {
        let speeds = speeds.as_array().to_vec();
        let model = &*self.inner;
        let (n, m) = (model.n_states(), model.input_names().len());
        let systems = sweep(py, &speeds, |v| model.state_space(v))?;
        let a = Array3::from_shape_fn((speeds.len(), n, n), |(k, i, j)| systems[k].a[(i, j)]);
        let b = Array3::from_shape_fn((speeds.len(), n, m), |(k, i, j)| systems[k].b[(i, j)]);
        Ok((a.into_pyarray(py), b.into_pyarray(py)))
    }

    fn eigenvalues<'py>(
        &self,
        py: Python<'py>,
        speeds: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<Complex64>>> {
        let speeds = speeds.as_array().to_vec();
        let model = &*self.inner;
        let n = model.n_states();
        let rows = sweep(py, &speeds, |v| stability::eigenvalues_at(model, v))?;
        let out = Array2::from_shape_fn((rows.len(), n), |(i, j)| rows[i][j]);
        Ok(out.into_pyarray(py))
    }

    #[allow(clippy::type_complexity)]
    fn eigen<'py>(
        &self,
        py: Python<'py>,
        speed: f64,
    ) -> PyResult<(
        Bound<'py, PyArray1<Complex64>>,
        Bound<'py, PyArray2<Complex64>>,
        Bound<'py, PyArray2<Complex64>>,
    )> {
        let e = eigen(&self.inner.state_space(speed)?.a)
            .map_err(|error| at_speed(&*self.inner, speed, error))?;
        Ok((
            Array1::from_vec(e.values).into_pyarray(py),
            complex_matrix_to_array(&e.right).into_pyarray(py),
            complex_matrix_to_array(&e.left).into_pyarray(py),
        ))
    }

    /// Eigenvalues (n_speeds, n) and a mode name for each.
    #[allow(clippy::type_complexity)]
    fn modes<'py>(
        &self,
        py: Python<'py>,
        speeds: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray2<Complex64>>, Vec<Vec<&'static str>>)> {
        let speeds = speeds.as_array().to_vec();
        let model = &*self.inner;
        let n = model.n_states();
        let pairs = sweep(py, &speeds, |v| {
            let row = stability::eigenvalues_at(model, v)?;
            let names = model.mode_names(v, &row)?;
            Ok((row, names))
        })?;
        let (rows, names): (Vec<_>, Vec<_>) = pairs.into_iter().unzip();
        let out = Array2::from_shape_fn((rows.len(), n), |(i, j)| rows[i][j]);
        Ok((out.into_pyarray(py), names))
    }

    fn critical_speeds<'py>(
        &self,
        py: Python<'py>,
        min_speed: f64,
        max_speed: f64,
        step: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let search = SpeedSearch {
            min: min_speed,
            max: max_speed,
            step,
        };
        let model = &*self.inner;
        // The search runs without the GIL and takes it back between chunks of
        // the grid to let Python handle a pending Ctrl-C.
        let mut pending: Option<PyErr> = None;
        let found = py.detach(|| {
            let mut poll = || {
                Python::attach(|py| py.check_signals()).map_err(|error| {
                    pending = Some(error);
                    Error::Numerical("interrupted".into())
                })
            };
            stability::critical_speeds_polled(model, &search, &mut poll)
        });
        if let Some(error) = pending {
            return Err(error);
        }
        critical_speeds_to_dict(py, &found?)
    }

    // Transfer functions and controllability.

    /// Every output a transfer function can go to.
    fn output_names(&self) -> Vec<String> {
        output_names(&*self.inner)
    }

    /// The realisation (A, b, c) from `input` to `output` at `speed`.
    #[allow(clippy::type_complexity)]
    fn siso<'py>(
        &self,
        py: Python<'py>,
        input: &str,
        output: &str,
        speed: f64,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        let s = siso(&*self.inner, speed, input, output)?;
        Ok((
            matrix_to_array(&s.a).into_pyarray(py),
            Array1::from_iter(s.b.iter().copied()).into_pyarray(py),
            Array1::from_iter(s.c.iter().copied()).into_pyarray(py),
        ))
    }

    /// Poles, zeros, gain and relative degree from `input` to `output` at `speed`.
    fn transfer_function<'py>(
        &self,
        py: Python<'py>,
        input: &str,
        output: &str,
        speed: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let tf = siso(&*self.inner, speed, input, output)?
            .transfer_function()
            .map_err(|error| at_speed(&*self.inner, speed, error))?;
        let dict = PyDict::new(py);
        dict.set_item("poles", Array1::from_vec(tf.poles).into_pyarray(py))?;
        dict.set_item("zeros", Array1::from_vec(tf.zeros).into_pyarray(py))?;
        dict.set_item("gain", tf.gain)?;
        dict.set_item("relative_degree", tf.relative_degree)?;
        Ok(dict)
    }

    /// G(i omega) at each angular frequency [rad/s].
    fn frequency_response<'py>(
        &self,
        py: Python<'py>,
        input: &str,
        output: &str,
        speed: f64,
        omegas: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
        let s = siso(&*self.inner, speed, input, output)?;
        let omegas = omegas.as_array().to_vec();
        stability::check_sweep("number of frequencies", omegas.len())?;
        let mut response = Vec::with_capacity(omegas.len());
        for chunk in omegas.chunks(stability::POLL_CHUNK) {
            response.extend(
                py.detach(|| s.frequency_response(chunk))
                    .map_err(|error| at_speed(&*self.inner, speed, error))?,
            );
            py.check_signals()?;
        }
        Ok(Array1::from_vec(response).into_pyarray(py))
    }

    /// Kalman rank, condition number and singular values for the named inputs.
    fn kalman_rank<'py>(
        &self,
        py: Python<'py>,
        speed: f64,
        inputs: Vec<String>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let ss = self.inner.state_space(speed)?;
        let b = self.input_columns(&ss.b, &inputs)?;
        let k = kalman_rank(&ss.a, &b).map_err(|error| at_speed(&*self.inner, speed, error))?;
        let dict = PyDict::new(py);
        dict.set_item("rank", k.rank)?;
        dict.set_item("condition", k.condition)?;
        dict.set_item("singular_values", k.singular_values)?;
        Ok(dict)
    }

    /// The controllability Gramian of one input over `horizon` [s], and the least
    /// energy to reach `target` from rest within it [N^2 m^2 s] — or None when
    /// the Gramian, accurate as it is, is too ill-conditioned for that energy
    /// (an unstable mode over a long horizon). A horizon too long for the
    /// Gramian itself raises ValueError naming the growth rate.
    fn gramian<'py>(
        &self,
        py: Python<'py>,
        speed: f64,
        input: String,
        horizon: f64,
        target: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Option<f64>)> {
        let ss = self.inner.state_space(speed)?;
        let b = self.input_columns(&ss.b, &[input])?;
        let target = DVector::from_iterator(target.len()?, target.as_array().iter().copied());
        if target.len() != ss.a.nrows() {
            return Err(Error::argument(
                "target",
                format!("{} values", target.len()),
                &format!("needs one value per state ({})", ss.a.nrows()),
            )
            .into());
        }
        let w = gramian(&ss.a, &b, horizon).map_err(|e| at_speed(&*self.inner, speed, e))?;
        let energy = match minimum_energy(&w, &target) {
            Ok(energy) => Some(energy),
            Err(Error::Numerical(_)) => None,
            Err(other) => return Err(other.into()),
        };
        Ok((matrix_to_array(&w).into_pyarray(py), energy))
    }

    /// Modal controllability over speeds: eigenvalues (n_speeds, n), angles in
    /// degrees and modal gains (n_speeds, n, n_inputs), for all input columns.
    #[allow(clippy::type_complexity)]
    fn modal_controllability<'py>(
        &self,
        py: Python<'py>,
        speeds: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(
        Bound<'py, PyArray2<Complex64>>,
        Bound<'py, PyArray3<f64>>,
        Bound<'py, PyArray3<f64>>,
    )> {
        let speeds = speeds.as_array().to_vec();
        let model = &*self.inner;
        let (n, m) = (model.n_states(), model.input_names().len());
        let rows = sweep(py, &speeds, |v| {
            let ss = model.state_space(v)?;
            modal_controllability(&ss.a, &ss.b).map_err(|error| at_speed(model, v, error))
        })?;
        let values = Array2::from_shape_fn((rows.len(), n), |(k, i)| rows[k].eigenvalues[i]);
        let angles =
            Array3::from_shape_fn((rows.len(), n, m), |(k, i, j)| rows[k].angles_deg[i][j]);
        let gains = Array3::from_shape_fn((rows.len(), n, m), |(k, i, j)| rows[k].gains[i][j]);
        Ok((
            values.into_pyarray(py),
            angles.into_pyarray(py),
            gains.into_pyarray(py),
        ))
    }
}

impl Model {
    /// The columns of B for the named inputs, in the given order.
    fn input_columns(&self, b: &DMatrix<f64>, inputs: &[String]) -> Result<DMatrix<f64>, Error> {
        let mut out = DMatrix::zeros(b.nrows(), inputs.len());
        for (k, name) in inputs.iter().enumerate() {
            let j = self.inner.input_index(name).ok_or_else(|| {
                Error::argument(
                    "input",
                    name,
                    &format!(
                        "unknown for the {} model; expected one of {}",
                        self.inner.name(),
                        self.inner.input_names().join(", ")
                    ),
                )
            })?;
            out.set_column(k, &b.column(j));
        }
        Ok(out)
    }
}

/// Evaluates `f` at each speed without the GIL, in chunks, checking Python's
/// signals between chunks so that Ctrl-C stops a long sweep with
/// KeyboardInterrupt. The number of speeds is checked against the budget first.
fn sweep<T, F>(py: Python<'_>, speeds: &[f64], f: F) -> PyResult<Vec<T>>
where
    T: Send,
    F: Fn(f64) -> Result<T, Error> + Sync,
{
    stability::check_sweep("number of speeds", speeds.len())?;
    let mut out = Vec::with_capacity(speeds.len());
    for chunk in speeds.chunks(stability::POLL_CHUNK) {
        let part = py.detach(|| {
            chunk
                .iter()
                .map(|&v| f(v))
                .collect::<Result<Vec<T>, Error>>()
        })?;
        out.extend(part);
        py.check_signals()?;
    }
    Ok(out)
}

/// Adds the model and the speed to a numerical failure.
fn at_speed(model: &dyn LinearModel, speed: f64, error: Error) -> Error {
    match error {
        Error::Numerical(message) => Error::Numerical(format!(
            "{} model at {} m/s: {message}",
            model.name(),
            crate::error::fmt_value(speed)
        )),
        other => other,
    }
}

/// Refuses a size beyond its budget (see `bikerider._core.LIMITS`): raises
/// ValueError naming `what`, the requested size, the limit and `hint`.
#[pyfunction]
fn check_size(what: &str, requested: f64, limit: usize, hint: &str) -> PyResult<usize> {
    Ok(crate::limits::check_size(what, requested, limit, hint)?)
}

fn critical_speeds_to_dict<'py>(
    py: Python<'py>,
    found: &CriticalSpeeds,
) -> PyResult<Bound<'py, PyDict>> {
    let crossings = |list: &[stability::Crossing]| -> Vec<(f64, f64, &'static str)> {
        list.iter()
            .map(|c| {
                let direction = match c.direction {
                    Direction::Stabilising => "stabilising",
                    Direction::Destabilising => "destabilising",
                };
                (c.speed, c.frequency, direction)
            })
            .collect()
    };
    let dict = PyDict::new(py);
    dict.set_item("weave_speed", found.weave)?;
    dict.set_item("capsize_speed", found.capsize)?;
    dict.set_item(
        "oscillatory_crossings",
        crossings(&found.oscillatory_crossings),
    )?;
    dict.set_item("real_crossings", crossings(&found.real_crossings))?;
    let merges: Vec<(f64, f64, bool)> = found
        .merges
        .iter()
        .map(|m| (m.speed, m.eigenvalue, m.forms_pair))
        .collect();
    dict.set_item("merges", merges)?;
    let ranges: Vec<(f64, Option<f64>)> =
        found.stable_ranges.iter().map(|r| (r.from, r.to)).collect();
    dict.set_item("stable_ranges", ranges)?;
    Ok(dict)
}

fn parse_steer_reaction(name: &str) -> Result<SteerReaction, Error> {
    match name {
        "torso" => Ok(SteerReaction::Torso),
        "rear_frame" => Ok(SteerReaction::RearFrame),
        _ => Err(Error::argument(
            "steer_reaction",
            name,
            "must be 'torso' (the paper's) or 'rear_frame'",
        )),
    }
}

/// The default riding plant of a bicycle: (name, reason, bicycle or rear-frame
/// parameters, torso parameters or None); the Python layer builds its model class
/// from these (the default tyres apply).
#[pyfunction]
#[pyo3(signature = (parameters, carries_rider=None))]
#[allow(clippy::type_complexity)]
fn default_plant_choice(
    parameters: BTreeMap<String, f64>,
    carries_rider: Option<bool>,
) -> PyResult<(
    &'static str,
    String,
    BTreeMap<String, f64>,
    Option<BTreeMap<String, f64>>,
)> {
    let choice = default_plant(&WhippleParameters::from_map(&parameters)?, carries_rider)?;
    let name = choice.name();
    let (body, torso) = match &choice.plant {
        RidingPlant::Detailed(m) => (*m.rigid().rear_frame(), Some(m.rigid().torso().to_map())),
        RidingPlant::DetailedNoTorso(m) => (*m.parameters(), None),
    };
    Ok((name, choice.reason, body.to_map(), torso))
}

/// Rear body of `bicycle` and `torso` merged into one rigid rear body.
#[pyfunction]
fn merge_torso_parameters(
    bicycle: BTreeMap<String, f64>,
    torso: BTreeMap<String, f64>,
) -> PyResult<BTreeMap<String, f64>> {
    let rear = WhippleParameters::from_map(&bicycle)?;
    let torso = TorsoParameters::from_map(&torso)?;
    let merged = merge_torso(&rear, &torso);
    merged.validate()?;
    Ok(merged.to_map())
}

/// The rear frame left when `torso` is split off the rear body of `bicycle`.
#[pyfunction]
fn split_torso_parameters(
    bicycle: BTreeMap<String, f64>,
    torso: BTreeMap<String, f64>,
) -> PyResult<BTreeMap<String, f64>> {
    let whole = WhippleParameters::from_map(&bicycle)?;
    let torso = TorsoParameters::from_map(&torso)?;
    Ok(split_torso(&whole, &torso)?.to_map())
}

/// Checks a torso mapping; raises ValueError naming the bad value.
#[pyfunction]
fn validate_torso_parameters(torso: BTreeMap<String, f64>) -> PyResult<()> {
    TorsoParameters::from_map(&torso)?;
    Ok(())
}

/// Checks one tyre mapping; raises ValueError naming the bad value.
#[pyfunction]
fn validate_tyre_parameters(tyre: BTreeMap<String, f64>, wheel: &str) -> PyResult<()> {
    Tyre::from_map(&tyre, wheel)?;
    Ok(())
}

/// The default rider torso (docs/models.rst).
#[pyfunction]
fn default_torso_parameters() -> BTreeMap<String, f64> {
    TorsoParameters::default_rider().to_map()
}

/// The default tyre (docs/models.rst).
#[pyfunction]
fn default_tyre_parameters() -> BTreeMap<String, f64> {
    let t = Tyre::default();
    BTreeMap::from([
        ("cornering_stiffness".to_string(), t.cornering_stiffness),
        ("camber_stiffness".to_string(), t.camber_stiffness),
        ("relaxation_length".to_string(), t.relaxation_length),
    ])
}

/// Checks a mapping of the 26 benchmark names and that the model can be built
/// from it; raises ValueError naming the bad value. Returns the warnings (inertia
/// tensors that break the triangle inequality), one message each.
#[pyfunction]
fn validate_whipple_parameters(parameters: BTreeMap<String, f64>) -> PyResult<Vec<String>> {
    let parameters = WhippleParameters::from_map(&parameters)?;
    WhippleModel::new(parameters)?;
    Ok(parameters.warnings())
}

/// The published benchmark bicycle as a name → value mapping.
#[pyfunction]
fn benchmark_parameters() -> BTreeMap<String, f64> {
    WhippleParameters::benchmark().to_map()
}

/// Registers the classes and functions of this file.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("WHIPPLE_PARAMETER_NAMES", WHIPPLE_NAMES.to_vec())?;
    m.add("TORSO_PARAMETER_NAMES", TORSO_NAMES.to_vec())?;
    m.add("TYRE_PARAMETER_NAMES", TYRE_NAMES.to_vec())?;
    m.add_function(wrap_pyfunction!(merge_torso_parameters, m)?)?;
    m.add_function(wrap_pyfunction!(default_plant_choice, m)?)?;
    m.add(
        "DETAILED_PLANT_REASON",
        crate::models::default_plant::DETAILED_REASON,
    )?;
    m.add_function(wrap_pyfunction!(split_torso_parameters, m)?)?;
    m.add_function(wrap_pyfunction!(validate_torso_parameters, m)?)?;
    m.add_function(wrap_pyfunction!(validate_tyre_parameters, m)?)?;
    m.add_function(wrap_pyfunction!(default_torso_parameters, m)?)?;
    m.add_function(wrap_pyfunction!(default_tyre_parameters, m)?)?;
    m.add_class::<Model>()?;
    m.add("LIMITS", BTreeMap::from_iter(crate::limits::all()))?;
    m.add_function(wrap_pyfunction!(check_size, m)?)?;
    m.add_function(wrap_pyfunction!(validate_whipple_parameters, m)?)?;
    m.add_function(wrap_pyfunction!(benchmark_parameters, m)?)?;
    Ok(())
}
