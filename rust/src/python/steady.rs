//! Python bindings of the steady turns ([`crate::steady_turn`]): one function for
//! the linear models, one for the nonlinear plants, each over an array of lateral
//! accelerations, and the linear range.

use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::models::Model;
use super::nonlinear::NonlinearModel;
use crate::error::Result;
use crate::steady_turn::{linear_range, linear_steady_turn, nonlinear_steady_turn, SteadyTurn};

/// The fields of the turns as arrays, by name; `lean` is None for a plant
/// without a torso.
fn turns_to_dict<'py>(py: Python<'py>, turns: &[SteadyTurn]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let column = |f: fn(&SteadyTurn) -> f64| turns.iter().map(f).collect::<Vec<f64>>();
    for (name, values) in [
        ("speed", column(|t| t.speed)),
        ("lateral_acceleration", column(|t| t.lateral_acceleration)),
        ("roll", column(|t| t.roll)),
        ("steer", column(|t| t.steer)),
        ("steer_torque", column(|t| t.steer_torque)),
        ("pitch", column(|t| t.pitch)),
        ("yaw_rate", column(|t| t.yaw_rate)),
        ("radius", column(|t| t.radius)),
        ("drive_torque", column(|t| t.drive_torque)),
        ("system_lean", column(|t| t.system_lean)),
    ] {
        d.set_item(name, values.into_pyarray(py))?;
    }
    let lean: Option<Vec<f64>> = turns.iter().map(|t| t.lean).collect();
    match lean {
        Some(values) if !turns.is_empty() => d.set_item("lean", values.into_pyarray(py))?,
        _ => d.set_item("lean", py.None())?,
    }
    Ok(d)
}

/// Steady turns of a linear model at `speed` [m/s], one per lateral acceleration
/// [m/s²]: a dict of arrays.
#[pyfunction]
fn steady_turn_linear<'py>(
    py: Python<'py>,
    model: &Model,
    speed: f64,
    lateral_accelerations: Vec<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let model = &*model.inner;
    let turns = py.detach(|| {
        lateral_accelerations
            .iter()
            .map(|&a| linear_steady_turn(model, speed, a))
            .collect::<Result<Vec<_>>>()
    })?;
    turns_to_dict(py, &turns)
}

/// Steady turns of a nonlinear plant at `speed` [m/s], one per lateral
/// acceleration [m/s²]: a dict of arrays.
#[pyfunction]
fn steady_turn_nonlinear<'py>(
    py: Python<'py>,
    plant: &NonlinearModel,
    speed: f64,
    lateral_accelerations: Vec<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let plant = &*plant.inner;
    let turns = py.detach(|| {
        lateral_accelerations
            .iter()
            .map(|&a| nonlinear_steady_turn(plant, speed, a))
            .collect::<Result<Vec<_>>>()
    })?;
    turns_to_dict(py, &turns)
}

/// One edge of the linear range: (speed, quantity, lateral acceleration or None,
/// nonlinear roll there or None).
type Edge = (f64, &'static str, Option<f64>, Option<f64>);

/// The lean [rad] up to which the linear model of `plant` is within `tolerance`
/// of its steady turns at `speeds`, and each speed's and quantity's edge.
#[pyfunction]
fn steady_linear_range(
    py: Python<'_>,
    plant: &NonlinearModel,
    speeds: Vec<f64>,
    tolerance: f64,
    max_lateral_acceleration: f64,
) -> PyResult<(f64, Vec<Edge>)> {
    let plant = &*plant.inner;
    let range = py.detach(|| linear_range(plant, &speeds, tolerance, max_lateral_acceleration))?;
    let edges = range
        .edges
        .iter()
        .map(|e| (e.speed, e.quantity, e.lateral_acceleration, e.roll))
        .collect();
    Ok((range.roll, edges))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(steady_turn_linear, m)?)?;
    m.add_function(wrap_pyfunction!(steady_turn_nonlinear, m)?)?;
    m.add_function(wrap_pyfunction!(steady_linear_range, m)?)?;
    m.add("STEADY_COMPARED", crate::steady_turn::COMPARED.to_vec())?;
    m.add(
        "STEADY_RANGE_SPEEDS",
        crate::steady_turn::RANGE_SPEEDS.to_vec(),
    )?;
    m.add(
        "STEADY_RANGE_MAX_LATERAL_ACCELERATION",
        crate::steady_turn::RANGE_MAX_LATERAL_ACCELERATION,
    )?;
    m.add(
        "SMALL_ANGLE_ERROR",
        crate::closed_loop::metrics::SMALL_ANGLE_ERROR,
    )?;
    Ok(())
}
