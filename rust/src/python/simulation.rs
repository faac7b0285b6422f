//! Python bindings of the paths, the rider design and the closed-loop simulation.
//! Long runs release the GIL and poll Python's signals (Ctrl-C) now and then.

use std::collections::BTreeMap;

use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyInt, PyString};

use super::convert::{real, shown};
use super::crossover::{crossover_properties_from_dict, gains_to_py};
use super::models::{matrix_to_array, Model};
use super::nonlinear::NonlinearModel;
use crate::closed_loop::{self, Disturbance, InternalModel, Metrics, Plant, SimulationConfig};
use crate::error::fmt_value;
use crate::error::Error;
use crate::integrate::Integrator;
use crate::limits::MAX_COORDINATE;
use crate::montecarlo::study::PlantKind;
use crate::path::{Path, Pose, Segment};
use crate::rider::{design, PropertyValue, RiderProperties};

/// A reference path of the core.
#[pyclass(name = "Path", module = "bikerider._core", frozen)]
pub(crate) struct PyPath {
    inner: Path,
}

impl PyPath {
    /// Wraps a path of the core.
    pub(crate) fn new(inner: Path) -> Self {
        PyPath { inner }
    }
}

type PoseArrays<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

#[pymethods]
impl PyPath {
    /// A path from a start pose (x, y, heading) and segments
    /// (kind, length, start curvature, end curvature), kind one of
    /// `straight`, `arc`, `clothoid`.
    #[staticmethod]
    fn from_segments(
        start: (f64, f64, f64),
        segments: Vec<(String, f64, f64, f64)>,
    ) -> PyResult<Self> {
        let segments = segments
            .into_iter()
            .map(|(kind, length, k0, k1)| match kind.as_str() {
                "straight" => Ok(Segment::Straight { length }),
                "arc" => Ok(Segment::Arc {
                    length,
                    curvature: k0,
                }),
                "clothoid" => Ok(Segment::Clothoid {
                    length,
                    start_curvature: k0,
                    end_curvature: k1,
                }),
                other => Err(Error::argument(
                    "segment kind",
                    format!("'{other}'"),
                    "must be straight, arc or clothoid",
                )),
            })
            .collect::<Result<Vec<_>, _>>()?;
        let start = Pose {
            x: start.0,
            y: start.1,
            heading: start.2,
        };
        Ok(PyPath {
            inner: Path::from_segments(start, &segments)?,
        })
    }

    /// A smooth path through waypoints (x, y), curvature sampled every `spacing` m.
    #[staticmethod]
    fn from_waypoints(points: Vec<(f64, f64)>, spacing: f64) -> PyResult<Self> {
        Ok(PyPath {
            inner: Path::from_waypoints(&points, spacing)?,
        })
    }

    #[getter]
    fn length(&self) -> f64 {
        self.inner.length()
    }

    /// The segments the path was built from, in order, as (kind, start arc
    /// length [m], length [m]); kind one of `straight`, `clothoid`, `arc`, or
    /// `spline` for a whole path through waypoints.
    fn sections(&self) -> Vec<(&'static str, f64, f64)> {
        self.inner
            .sections()
            .iter()
            .map(|s| (s.kind.name(), s.start, s.length))
            .collect()
    }

    /// Curvature [1/m] at each arc length [m]; arc lengths outside the path
    /// are clamped to it, NaN is refused.
    fn curvature<'py>(
        &self,
        py: Python<'py>,
        s: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = s.as_array();
        check_arc_lengths(s.iter())?;
        Ok(Array1::from_iter(s.iter().map(|&s| self.inner.curvature(s))).into_pyarray(py))
    }

    /// (x, y, heading) at each arc length [m]; arc lengths outside the path are
    /// clamped to it, NaN is refused.
    fn pose<'py>(
        &self,
        py: Python<'py>,
        s: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<PoseArrays<'py>> {
        let s = s.as_array();
        check_arc_lengths(s.iter())?;
        let poses: Vec<Pose> = s.iter().map(|&s| self.inner.pose(s)).collect();
        Ok((
            Array1::from_iter(poses.iter().map(|p| p.x)).into_pyarray(py),
            Array1::from_iter(poses.iter().map(|p| p.y)).into_pyarray(py),
            Array1::from_iter(poses.iter().map(|p| p.heading)).into_pyarray(py),
        ))
    }

    /// (arc length, lateral deviation, heading error, reference x, reference y, curvature).
    /// x and y must be finite and within the coordinate limit, the heading
    /// finite; the hint is clamped to the path (NaN is refused).
    fn project(
        &self,
        x: f64,
        y: f64,
        heading: f64,
        hint: f64,
    ) -> PyResult<(f64, f64, f64, f64, f64, f64)> {
        for (name, value) in [("x", x), ("y", y)] {
            if !(value.is_finite() && value.abs() <= MAX_COORDINATE) {
                return Err(Error::argument(
                    name,
                    fmt_value(value),
                    &format!("must be finite with |{name}| <= {MAX_COORDINATE:e} m"),
                )
                .into());
            }
        }
        if !(heading.is_finite() && heading.abs() <= 1e6) {
            return Err(Error::argument(
                "heading",
                fmt_value(heading),
                "must be finite with |heading| <= 1e6 rad",
            )
            .into());
        }
        if hint.is_nan() {
            return Err(Error::argument("hint", hint, "must be an arc length [m]").into());
        }
        let hint = hint.clamp(0.0, self.inner.length());
        let p = self.inner.project(x, y, heading, hint);
        Ok((
            p.arc_length,
            p.lateral_deviation,
            p.heading_error,
            p.reference.x,
            p.reference.y,
            p.curvature,
        ))
    }
}

/// Refuses NaN arc lengths (infinite ones clamp to the path's ends like any other).
fn check_arc_lengths<'a>(values: impl Iterator<Item = &'a f64>) -> Result<(), Error> {
    for (index, &s) in values.enumerate() {
        if s.is_nan() {
            return Err(Error::argument(
                "arc length",
                format!("nan (at index {index})"),
                "must be a number [m]; values outside the path are clamped to its ends",
            ));
        }
    }
    Ok(())
}

/// Converts a Python value to the kind of property `name` has, without coercion.
fn property_value(
    name: &str,
    like: &PropertyValue,
    value: &Bound<'_, PyAny>,
) -> PyResult<PropertyValue> {
    let bad = |reason: &str| -> PyErr { Error::argument(name, shown(value), reason).into() };
    Ok(match like {
        PropertyValue::Real(_) => PropertyValue::Real(real(name, value)?),
        PropertyValue::Switch(_) => {
            if !value.is_instance_of::<PyBool>() {
                return Err(bad("must be True or False"));
            }
            PropertyValue::Switch(value.extract()?)
        }
        PropertyValue::Seed(_) => {
            if value.is_instance_of::<PyBool>() || !value.is_instance_of::<PyInt>() {
                return Err(bad("must be an integer"));
            }
            PropertyValue::Seed(
                value
                    .extract::<u64>()
                    .map_err(|_| bad("must be an integer from 0 to 2**64 - 1"))?,
            )
        }
        PropertyValue::Names(_) => {
            if value.is_instance_of::<PyString>() {
                return Err(bad(
                    "must be a sequence of input names, e.g. ('steer_torque',), not a string",
                ));
            }
            PropertyValue::Names(
                value
                    .extract::<Vec<String>>()
                    .map_err(|_| bad("must be a sequence of input names"))?,
            )
        }
        PropertyValue::Scales(_) => {
            let dict = value
                .cast::<PyDict>()
                .map_err(|_| bad("must be a mapping of state names to scales"))?;
            let mut scales = BTreeMap::new();
            for (key, scale) in dict.iter() {
                let key: String = key
                    .extract()
                    .map_err(|_| bad("must have state names (strings) as keys"))?;
                let scale = real(&format!("state_scales['{key}']"), &scale)?;
                scales.insert(key, scale);
            }
            PropertyValue::Scales(scales)
        }
        PropertyValue::MaybeReal(_) => {
            if value.is_none() {
                PropertyValue::MaybeReal(None)
            } else {
                PropertyValue::MaybeReal(Some(real(name, value)?))
            }
        }
    })
}

fn properties_from_dict(dict: &Bound<'_, PyDict>) -> PyResult<RiderProperties> {
    let mut p = RiderProperties::default();
    let defaults = RiderProperties::default().values();
    for (key, value) in dict.iter() {
        let key: String = key.extract()?;
        let like = defaults
            .iter()
            .find(|(name, _)| *name == key)
            .map(|(_, v)| v)
            .ok_or_else(|| {
                Error::argument(
                    "rider property",
                    format!("'{key}'"),
                    &format!(
                        "is unknown (properties: {})",
                        RiderProperties::NAMES.join(", ")
                    ),
                )
            })?;
        let value = property_value(&key, like, &value)?;
        p.set(&key, value)?;
    }
    p.validate()?;
    Ok(p)
}

fn value_to_py<'py>(py: Python<'py>, value: PropertyValue) -> PyResult<Bound<'py, PyAny>> {
    Ok(match value {
        PropertyValue::Real(x) => x.into_pyobject(py)?.into_any(),
        PropertyValue::Switch(x) => PyBool::new(py, x).to_owned().into_any(),
        PropertyValue::Seed(x) => x.into_pyobject(py)?.into_any(),
        PropertyValue::Names(x) => x.into_pyobject(py)?.into_any(),
        PropertyValue::Scales(x) => x.into_pyobject(py)?.into_any(),
        PropertyValue::MaybeReal(x) => x.into_pyobject(py)?.into_any(),
    })
}

/// The default rider properties, by name (the one definition of each default).
#[pyfunction]
fn rider_defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    for (name, value) in RiderProperties::default().values() {
        d.set_item(name, value_to_py(py, value)?)?;
    }
    Ok(d)
}

/// Checks rider properties (a dict of some or all of them); raises ValueError
/// or TypeError naming the bad value.
#[pyfunction]
fn validate_rider_properties(properties: &Bound<'_, PyDict>) -> PyResult<()> {
    properties_from_dict(properties).map(|_| ())
}

/// The rider's LQ preview design at a speed, as a dict of arrays.
#[pyfunction]
fn rider_design<'py>(
    py: Python<'py>,
    internal: &Model,
    properties: &Bound<'py, PyDict>,
    speed: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let properties = properties_from_dict(properties)?;
    let model = &*internal.inner;
    let d = py.detach(|| design(model, &properties, speed))?;
    let out = PyDict::new(py);
    out.set_item("speed", d.speed)?;
    out.set_item("sample_time", d.sample_time)?;
    out.set_item("state_names", d.state_names.clone())?;
    out.set_item("n_sensed", d.n_sensed)?;
    for (name, m) in [
        ("A", &d.a),
        ("B", &d.b),
        ("E", &d.e),
        ("A_d", &d.a_d),
        ("B_d", &d.b_d),
        ("E_d", &d.e_d),
        ("Q", &d.q),
        ("R", &d.r),
        ("P", &d.gains.p),
        ("K", &d.gains.feedback),
    ] {
        out.set_item(name, matrix_to_array(m).into_pyarray(py))?;
    }
    let m = d.b.ncols();
    let horizon = d.gains.preview.len();
    let preview = Array2::from_shape_fn((horizon, m), |(j, i)| d.gains.preview[j][(i, 0)]);
    out.set_item("preview_gains", preview.into_pyarray(py))?;
    Ok(out)
}

/// The whole closed loop of `plant` ridden by the rider at `speed` as one
/// discrete-time linear system at the rider's sample time, as a dict of arrays
/// and names (see `closed_loop::linear_loop`).
#[pyfunction]
fn closed_loop_system<'py>(
    py: Python<'py>,
    plant: &Model,
    internal: Option<&Model>,
    properties: &Bound<'py, PyDict>,
    speed: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let properties = properties_from_dict(properties)?;
    let plant = &*plant.inner;
    let internal = match internal {
        Some(model) => InternalModel::Given(&*model.inner),
        None => InternalModel::Plant,
    };
    let l = py.detach(|| closed_loop::linear_loop_at(plant, internal, &properties, speed))?;
    let out = PyDict::new(py);
    out.set_item("speed", l.speed)?;
    out.set_item("dt", l.sample_time)?;
    for (name, m) in [("A", &l.a), ("B", &l.b), ("C", &l.c), ("D", &l.d)] {
        out.set_item(name, matrix_to_array(m).into_pyarray(py))?;
    }
    out.set_item("state_names", l.state_names)?;
    out.set_item("input_names", l.input_names)?;
    out.set_item("output_names", l.output_names)?;
    out.set_item("n_loop", l.n_loop)?;
    out.set_item("lookahead", l.lookahead)?;
    out.set_item("delay_samples", l.delay)?;
    out.set_item("preview_samples", l.preview)?;
    Ok(out)
}

/// The Whipple parameters of `model`'s bicycle with any torso locked and rigid
/// tyres: the rider's default internal model of it.
#[pyfunction]
fn whipple_reduction(model: &Model) -> BTreeMap<String, f64> {
    model.inner.whipple_reduction().to_map()
}

/// The row over `model`'s states giving the lean of the combined centre of mass.
#[pyfunction]
fn system_lean_row<'py>(py: Python<'py>, model: &Model) -> Bound<'py, PyArray1<f64>> {
    Array1::from_iter(model.inner.system_lean_row().iter().copied()).into_pyarray(py)
}

fn rows(values: Vec<f64>, n: usize, width: usize) -> Array2<f64> {
    Array2::from_shape_vec((n, width), values).unwrap_or_else(|_| Array2::zeros((n, width)))
}

fn metrics_to_dict<'py>(py: Python<'py>, m: &Metrics) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("status", m.status.name())?;
    d.set_item("fell", m.fell)?;
    d.set_item("fall_time", m.fall_time)?;
    d.set_item("max_lateral_deviation", m.max_lateral_deviation)?;
    d.set_item("rms_lateral_deviation", m.rms_lateral_deviation)?;
    d.set_item("peak_steer_torque", m.peak_steer_torque)?;
    d.set_item("peak_lean_torque", m.peak_lean_torque)?;
    d.set_item("peak_roll", m.peak_roll)?;
    d.set_item("peak_steer", m.peak_steer)?;
    d.set_item("within_linear_range", m.within_linear_range)?;
    d.set_item("steady_roll", m.steady_roll)?;
    d.set_item("expected_steady_roll", m.expected_steady_roll)?;
    d.set_item("turn_direction", m.turn_direction)?;
    d.set_item("counter_steer", m.counter_steer)?;
    d.set_item("counter_steer_angle", m.counter_steer_angle)?;
    d.set_item("outward_excursion", m.outward_excursion)?;
    d.set_item("counter_steer_torque", m.counter_steer_torque)?;
    d.set_item("steady_steer_torque", m.steady_steer_torque)?;
    Ok(d)
}

/// Whether Python has a pending signal (Ctrl-C): asked from inside a run that
/// released the GIL.
fn python_interrupted() -> bool {
    Python::attach(|py| py.check_signals().is_err())
}

/// The core plant behind a Python model object: a linear [`Model`] or a
/// [`NonlinearModel`].
pub(crate) fn plant_of<'a>(plant: &'a Bound<'_, PyAny>) -> PyResult<Plant<'a>> {
    if let Ok(model) = plant.cast::<Model>() {
        return Ok(Plant::Linear(&*model.get().inner));
    }
    if let Ok(model) = plant.cast::<NonlinearModel>() {
        return Ok(Plant::Nonlinear(&model.get().inner));
    }
    Err(Error::argument(
        "plant",
        shown(plant),
        "must be a linear or nonlinear model of the core",
    )
    .into())
}

/// One closed-loop run; returns a dict of arrays (empty with `record_every` 0,
/// which keeps only the metrics) and a dict of metrics. `plant` is a linear
/// `Model` or a `NonlinearModel`; `properties` None rides no rider (an
/// uncontrolled run). `internal` None rides with the plant's own Whipple
/// reduction as the internal model. `impulse` is a lateral force pulse at the
/// seat: (start, duration, force, height). `crossover` (the properties of the
/// crossover rider of Hess, Moore & Hubbard 2012, instead of `properties`)
/// rides that rider; the arrays then hold its `crossover_gains`, and with
/// histories its `front_lateral_deviation` and `roll_command`.
#[pyfunction]
#[pyo3(signature = (plant, internal, properties, path, speed, duration, plant_step, integrator,
    fall_limit, steer_limit, impulse=None, initial_state=None, system_lean=None,
    record_every=1, path_limit=None, crossover=None))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    plant: &Bound<'py, PyAny>,
    internal: Option<&Model>,
    properties: Option<&Bound<'py, PyDict>>,
    path: &PyPath,
    speed: f64,
    duration: f64,
    plant_step: f64,
    integrator: &str,
    fall_limit: f64,
    steer_limit: f64,
    impulse: Option<(f64, f64, f64, f64)>,
    initial_state: Option<Vec<f64>>,
    system_lean: Option<Vec<f64>>,
    record_every: usize,
    path_limit: Option<f64>,
    crossover: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let plant = plant_of(plant)?;
    let properties = properties.map(properties_from_dict).transpose()?;
    let crossover = crossover.map(crossover_properties_from_dict).transpose()?;
    if crossover.is_some() && (properties.is_some() || internal.is_some()) {
        return Err(Error::argument(
            "rider",
            "both the paper's rider and the crossover rider",
            "ride one rider at a time",
        )
        .into());
    }
    let disturbance = match impulse {
        Some((start, length, force, height)) => Some(Disturbance::lateral_impulse(
            plant, start, length, force, height,
        )?),
        None => None,
    };
    let config = SimulationConfig {
        speed,
        duration,
        plant_step,
        integrator: Integrator::from_name(integrator)?,
        fall_limit,
        steer_limit,
        path_limit: path_limit.unwrap_or(SimulationConfig::default().path_limit),
        disturbance,
        initial_state,
        system_lean,
    };
    let internal = match internal {
        Some(model) => InternalModel::Given(&*model.inner),
        None => InternalModel::Plant,
    };
    let path = &path.inner;
    let arrays = PyDict::new(py);
    arrays.set_item(
        "disturbance_input",
        config.disturbance.as_ref().map_or("", |d| d.input.as_str()),
    )?;
    if record_every == 0 {
        let metrics = match &crossover {
            Some(rider) => {
                let (metrics, gains) = py.detach(|| {
                    closed_loop::simulate_crossover_metrics(plant, rider, path, &config)
                })?;
                arrays.set_item("crossover_gains", gains_to_py(py, &gains)?)?;
                metrics
            }
            None => py.detach(|| {
                closed_loop::simulate_plant_metrics(
                    plant,
                    internal,
                    properties.as_ref(),
                    path,
                    &config,
                )
            })?,
        };
        return Ok((arrays, metrics_to_dict(py, &metrics)?));
    }
    let r = match &crossover {
        Some(rider) => {
            let (r, gains) = py.detach(|| {
                closed_loop::simulate_crossover(
                    plant,
                    rider,
                    path,
                    &config,
                    record_every,
                    &mut python_interrupted,
                )
            })?;
            arrays.set_item("crossover_gains", gains_to_py(py, &gains)?)?;
            r
        }
        None => py.detach(|| {
            closed_loop::simulate_plant(
                plant,
                internal,
                properties.as_ref(),
                path,
                &config,
                record_every,
                &mut python_interrupted,
            )
        })?,
    };
    let h = r.history;
    let n = h.time.len();
    arrays.set_item("state_names", r.state_names.clone())?;
    arrays.set_item("input_names", r.input_names.clone())?;
    let n_p = r.state_names.len();
    let m = r.input_names.len();
    arrays.set_item("states", rows(h.states, n, n_p).into_pyarray(py))?;
    arrays.set_item("commanded", rows(h.commanded, n, m).into_pyarray(py))?;
    arrays.set_item("applied", rows(h.applied, n, m).into_pyarray(py))?;
    for (name, values) in [
        ("time", h.time),
        ("disturbance", h.disturbance),
        ("x", h.x),
        ("y", h.y),
        ("heading", h.heading),
        ("lateral_deviation", h.lateral_deviation),
        ("heading_error", h.heading_error),
        ("arc_length", h.arc_length),
        ("reference_x", h.reference_x),
        ("reference_y", h.reference_y),
        ("curvature", h.curvature),
        ("system_lean", h.system_lean),
        ("front_lateral_deviation", h.front_lateral_deviation),
        ("roll_command", h.roll_command),
    ] {
        arrays.set_item(name, Array1::from_vec(values).into_pyarray(py))?;
    }
    Ok((arrays, metrics_to_dict(py, &r.metrics)?))
}

/// Whether the rider's internal model (the plant's own Whipple reduction when
/// None) is an exact copy of the plant at `speed`.
#[pyfunction]
fn internal_model_is_exact(
    plant: &Bound<'_, PyAny>,
    internal: Option<&Model>,
    speed: f64,
) -> PyResult<bool> {
    let Ok(plant) = plant.cast::<Model>() else {
        // A nonlinear plant is never a copy of a linear model.
        return Ok(false);
    };
    let internal = match internal {
        Some(model) => InternalModel::Given(&*model.inner),
        None => InternalModel::Plant,
    };
    Ok(closed_loop::internal_model_is_exact(
        &*plant.get().inner,
        internal,
        speed,
    )?)
}

/// `value` rounded to the nearest whole number of rider samples of `sample_time`.
#[pyfunction]
fn nearest_sample(value: f64, sample_time: f64) -> f64 {
    crate::numerics::nearest_multiple(value, sample_time)
}

/// Registers the classes and functions of this file.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("INTEGRATORS", Integrator::NAMES.to_vec())?;
    m.add("RIDER_PROPERTIES", RiderProperties::NAMES.to_vec())?;
    let defaults = SimulationConfig::default();
    m.add("FALL_LIMIT", defaults.fall_limit)?;
    m.add("STEER_LIMIT", defaults.steer_limit)?;
    m.add("DEFAULT_PLANT", PlantKind::DEFAULT.name())?;
    m.add("PATH_LIMIT", defaults.path_limit)?;
    m.add("PLANT_STEP", defaults.plant_step)?;
    m.add(
        "NONLINEAR_PLANT_STEP",
        crate::closed_loop::config::NONLINEAR_PLANT_STEP,
    )?;
    m.add(
        "SMALL_ANGLE_LIMIT",
        crate::closed_loop::metrics::SMALL_ANGLE_LIMIT,
    )?;
    m.add_class::<PyPath>()?;
    m.add_function(wrap_pyfunction!(rider_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(validate_rider_properties, m)?)?;
    m.add_function(wrap_pyfunction!(rider_design, m)?)?;
    m.add_function(wrap_pyfunction!(closed_loop_system, m)?)?;
    m.add_function(wrap_pyfunction!(whipple_reduction, m)?)?;
    m.add_function(wrap_pyfunction!(system_lean_row, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(internal_model_is_exact, m)?)?;
    m.add_function(wrap_pyfunction!(nearest_sample, m)?)?;
    Ok(())
}
