//! Python bindings of the paths, the rider design and the closed-loop simulation.

use std::collections::BTreeMap;

use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::models::{matrix_to_array, Model};
use crate::error::Error;
use crate::integrate::Integrator;
use crate::limits::{short, MAX_COORDINATE};
use crate::path::{Path, Pose, Segment};
use crate::rider::{design, RiderProperties};
use crate::simulate::{simulate as run, Disturbance, SimulationConfig};

/// A reference path of the core.
#[pyclass(name = "Path", module = "bikerider._core", frozen)]
pub(crate) struct PyPath {
    inner: Path,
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
                    short(value),
                    &format!("must be finite with |{name}| <= {MAX_COORDINATE:e} m"),
                )
                .into());
            }
        }
        if !(heading.is_finite() && heading.abs() <= 1e6) {
            return Err(Error::argument(
                "heading",
                short(heading),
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

fn properties_from_dict(dict: &Bound<'_, PyDict>) -> PyResult<RiderProperties> {
    let mut p = RiderProperties::default();
    for (key, value) in dict.iter() {
        let key: String = key.extract()?;
        match key.as_str() {
            "perception_delay" => p.perception_delay = value.extract()?,
            "prediction" => p.prediction = value.extract()?,
            "neuromuscular_frequency" => p.neuromuscular_frequency = value.extract()?,
            "neuromuscular_damping" => p.neuromuscular_damping = value.extract()?,
            "neuromuscular_model" => p.neuromuscular_model = value.extract()?,
            "preview_time" => p.preview_time = value.extract()?,
            "sample_time" => p.sample_time = value.extract()?,
            "torque_limit" => p.torque_limit = value.extract()?,
            "sensory_noise" => p.sensory_noise = value.extract()?,
            "motor_noise" => p.motor_noise = value.extract()?,
            "seed" => p.seed = value.extract()?,
            "inputs" => p.inputs = value.extract()?,
            "lateral_deviation_scale" => p.lateral_deviation_scale = value.extract()?,
            "heading_error_scale" => p.heading_error_scale = value.extract()?,
            "state_scales" => {
                let scales: BTreeMap<String, f64> = value.extract()?;
                p.state_scales = scales;
            }
            "torque_scale" => p.torque_scale = value.extract()?,
            other => {
                return Err(
                    Error::argument("rider property", format!("'{other}'"), "is unknown").into(),
                )
            }
        }
    }
    Ok(p)
}

/// The default rider properties as a dict.
#[pyfunction]
fn default_rider_properties(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let p = RiderProperties::default();
    let d = PyDict::new(py);
    d.set_item("perception_delay", p.perception_delay)?;
    d.set_item("prediction", p.prediction)?;
    d.set_item("neuromuscular_frequency", p.neuromuscular_frequency)?;
    d.set_item("neuromuscular_damping", p.neuromuscular_damping)?;
    d.set_item("neuromuscular_model", p.neuromuscular_model)?;
    d.set_item("preview_time", p.preview_time)?;
    d.set_item("sample_time", p.sample_time)?;
    d.set_item("torque_limit", p.torque_limit)?;
    d.set_item("sensory_noise", p.sensory_noise)?;
    d.set_item("motor_noise", p.motor_noise)?;
    d.set_item("seed", p.seed)?;
    d.set_item("inputs", p.inputs.clone())?;
    d.set_item("lateral_deviation_scale", p.lateral_deviation_scale)?;
    d.set_item("heading_error_scale", p.heading_error_scale)?;
    d.set_item("state_scales", p.state_scales.clone())?;
    d.set_item("torque_scale", p.torque_scale)?;
    Ok(d)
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

fn rows(values: Vec<f64>, n: usize, width: usize) -> Array2<f64> {
    Array2::from_shape_vec((n, width), values).unwrap_or_else(|_| Array2::zeros((n, width)))
}

/// One closed-loop run; returns a dict of arrays and a dict of metrics.
#[pyfunction]
#[pyo3(signature = (plant, internal, properties, path, speed, duration, plant_step, integrator,
    fall_limit, disturbance=None, initial_state=None, system_lean=None))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    plant: &Model,
    internal: &Model,
    properties: &Bound<'py, PyDict>,
    path: &PyPath,
    speed: f64,
    duration: f64,
    plant_step: f64,
    integrator: &str,
    fall_limit: f64,
    disturbance: Option<(String, f64, f64, f64)>,
    initial_state: Option<Vec<f64>>,
    system_lean: Option<Vec<f64>>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let properties = properties_from_dict(properties)?;
    let config = SimulationConfig {
        speed,
        duration,
        plant_step,
        integrator: Integrator::from_name(integrator)?,
        fall_limit,
        disturbance: disturbance.map(|(input, start, duration, amplitude)| Disturbance {
            input,
            start,
            duration,
            amplitude,
        }),
        initial_state,
        system_lean,
    };
    let (plant, internal, path) = (&*plant.inner, &*internal.inner, &path.inner);
    let r = py.detach(|| run(plant, internal, &properties, path, &config))?;
    let n = r.time.len();
    let arrays = PyDict::new(py);
    arrays.set_item("state_names", r.state_names.clone())?;
    arrays.set_item("input_names", r.input_names.clone())?;
    let n_p = r.state_names.len();
    let m = r.input_names.len();
    arrays.set_item("states", rows(r.states, n, n_p).into_pyarray(py))?;
    arrays.set_item("commanded", rows(r.commanded, n, m).into_pyarray(py))?;
    arrays.set_item("applied", rows(r.applied, n, m).into_pyarray(py))?;
    for (name, values) in [
        ("time", r.time),
        ("disturbance", r.disturbance),
        ("x", r.x),
        ("y", r.y),
        ("heading", r.heading),
        ("lateral_deviation", r.lateral_deviation),
        ("heading_error", r.heading_error),
        ("arc_length", r.arc_length),
        ("reference_x", r.reference_x),
        ("reference_y", r.reference_y),
        ("curvature", r.curvature),
        ("system_lean", r.system_lean),
    ] {
        arrays.set_item(name, Array1::from_vec(values).into_pyarray(py))?;
    }
    let m = &r.metrics;
    let metrics = PyDict::new(py);
    metrics.set_item("status", m.status.name())?;
    metrics.set_item("fell", m.fell)?;
    metrics.set_item("fall_time", m.fall_time)?;
    metrics.set_item("max_lateral_deviation", m.max_lateral_deviation)?;
    metrics.set_item("rms_lateral_deviation", m.rms_lateral_deviation)?;
    metrics.set_item("peak_steer_torque", m.peak_steer_torque)?;
    metrics.set_item("peak_lean_torque", m.peak_lean_torque)?;
    metrics.set_item("peak_roll", m.peak_roll)?;
    metrics.set_item("steady_roll", m.steady_roll)?;
    metrics.set_item("turn_direction", m.turn_direction)?;
    metrics.set_item("counter_steer", m.counter_steer)?;
    metrics.set_item("counter_steer_torque", m.counter_steer_torque)?;
    metrics.set_item("counter_steer_angle", m.counter_steer_angle)?;
    Ok((arrays, metrics))
}

/// Registers the classes and functions of this file.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("INTEGRATORS", Integrator::NAMES.to_vec())?;
    m.add_class::<PyPath>()?;
    m.add_function(wrap_pyfunction!(default_rider_properties, m)?)?;
    m.add_function(wrap_pyfunction!(rider_design, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    Ok(())
}
