//! Python bindings of the Monte Carlo batch runner. A study crosses as plain
//! Python data (dicts, lists, numbers, strings), is parsed and checked by the
//! core, and each batch returns flat NumPy columns.

use std::collections::BTreeMap;

use numpy::ndarray::Array1;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use super::simulation::PyPath;
use crate::error::Error;
use crate::montecarlo::value::Budget;
use crate::montecarlo::{
    manoeuvre, run_batch, PlantKind, SampleStatus, Study, Value, METRIC_NAMES,
};

/// The study as a [`Value`] tree, within the [`Budget`] of one study: every
/// node reached counts, so a structure that shares one list many times (a
/// YAML alias bomb) is refused once it has spent the budget, never expanded.
fn to_value(obj: &Bound<'_, PyAny>, depth: usize, budget: &mut Budget) -> PyResult<Value> {
    budget.spend(depth, 0)?;
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if obj.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(obj.extract()?));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        let text = s.to_str()?;
        budget.spend(depth, text.len())?;
        return Ok(Value::Str(text.to_string()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut map = BTreeMap::new();
        for (k, v) in d.iter() {
            let Ok(key) = k.cast::<PyString>() else {
                return Err(Error::argument(
                    "study key",
                    k.repr()
                        .map_or_else(|_| "?".into(), |r| short(&r.to_string())),
                    "must be a string",
                )
                .into());
            };
            let key = key.to_str()?;
            budget.spend(depth + 1, key.len())?;
            map.insert(key.to_string(), to_value(&v, depth + 1, budget)?);
        }
        return Ok(Value::Map(map));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for x in obj.try_iter()? {
            items.push(to_value(&x?, depth + 1, budget)?);
        }
        return Ok(Value::List(items));
    }
    // Numbers only: a string, bytes or any other object that merely converts to
    // a float is refused (Python's float() would read '5' and b'5').
    if obj.is_instance_of::<PyFloat>() || obj.is_instance_of::<PyInt>() || is_numpy_real(obj)? {
        return match obj.extract::<f64>() {
            Ok(x) => Ok(Value::Num(x)),
            Err(_) => Err(Error::argument(
                "study value",
                obj.repr()
                    .map_or_else(|_| "?".into(), |r| short(&r.to_string())),
                "must be a number within the float range",
            )
            .into()),
        };
    }
    Err(Error::argument(
        "study value",
        obj.repr()
            .map_or_else(|_| "?".into(), |r| short(&r.to_string())),
        "must be a number, string, boolean, list or mapping",
    )
    .into())
}

/// A NumPy integer or floating scalar (not bool, complex or a string).
fn is_numpy_real(obj: &Bound<'_, PyAny>) -> PyResult<bool> {
    let ty = obj.get_type();
    let module = ty.module()?.to_string();
    if module != "numpy" {
        return Ok(false);
    }
    let np = obj.py().import("numpy")?;
    Ok(obj.is_instance(&np.getattr("integer")?)? || obj.is_instance(&np.getattr("floating")?)?)
}

/// The first 80 characters of a text, for messages.
fn short(text: &str) -> String {
    if text.chars().count() <= 80 {
        return text.to_string();
    }
    let head: String = text.chars().take(77).collect();
    format!("{head}...")
}

fn from_value<'py>(py: Python<'py>, value: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match value {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Num(x) => x.into_pyobject(py)?.into_any(),
        Value::Str(s) => PyString::new(py, s).into_any(),
        Value::List(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(from_value(py, item)?)?;
            }
            list.into_any()
        }
        Value::Map(map) => {
            let d = PyDict::new(py);
            for (k, v) in map {
                d.set_item(k, from_value(py, v)?)?;
            }
            d.into_any()
        }
    })
}

fn parse(study: &Bound<'_, PyAny>) -> PyResult<Study> {
    let value = to_value(study, 0, &mut Budget::default())?;
    Ok(Study::parse(&value)?)
}

/// The default study as plain data.
#[pyfunction]
fn montecarlo_default_study(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    from_value(py, &Study::default_value())
}

/// Parses and checks a study; returns its plant, manoeuvre, drawn column names,
/// grid (column name, values) and number of grid cells.
#[pyfunction]
fn montecarlo_check<'py>(
    py: Python<'py>,
    study: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let s = parse(study)?;
    let out = PyDict::new(py);
    out.set_item("plant", s.plant.name())?;
    out.set_item("manoeuvre", s.kind.name())?;
    out.set_item("columns", s.column_names())?;
    let varies: Vec<String> = s
        .columns
        .iter()
        .filter(|c| c.distribution.varies())
        .map(|c| c.name.clone())
        .collect();
    out.set_item("varying", varies)?;
    let grid: Vec<(String, Vec<f64>)> = s
        .grid
        .iter()
        .map(|&(c, _)| {
            (
                s.columns[c].name.clone(),
                s.columns[c]
                    .distribution
                    .grid()
                    .map(<[f64]>::to_vec)
                    .unwrap_or_default(),
            )
        })
        .collect();
    out.set_item("grid", grid)?;
    out.set_item("cells", s.cells)?;
    out.set_item("n", s.n)?;
    out.set_item("sample_time", s.rider.sample_time)?;
    out.set_item(
        "rider_model",
        if s.crossover.is_some() {
            "crossover"
        } else {
            "lq_preview"
        },
    )?;
    let absolute: Vec<String> = s
        .columns
        .iter()
        .filter(|c| c.absolute)
        .map(|c| c.name.clone())
        .collect();
    out.set_item("absolute", absolute)?;
    out.set_item("integrator", s.settings.integrator.name())?;
    out.set_item("dt", s.settings.dt)?;
    out.set_item(
        "internal_model",
        if s.internal_follows {
            "follow"
        } else {
            "fixed"
        },
    )?;
    Ok(out)
}

/// Runs samples start..stop of `study` under `root_seed`; returns a dict of
/// columns (index, status codes, metrics, drawn inputs, noise_seed), the
/// invalid samples' reasons as (index, reason) and the requested histories.
#[pyfunction]
#[pyo3(signature = (study, root_seed, start, stop, threads=None, histories=Vec::new(), decimate=10))]
#[allow(clippy::too_many_arguments)]
fn montecarlo_batch<'py>(
    py: Python<'py>,
    study: &Bound<'py, PyAny>,
    root_seed: u64,
    start: u64,
    stop: u64,
    threads: Option<usize>,
    histories: Vec<u64>,
    decimate: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let s = parse(study)?;
    let batch =
        py.detach(|| run_batch(&s, root_seed, start, stop, threads, &histories, decimate))?;
    let n = batch.outcomes.len();
    let out = PyDict::new(py);
    out.set_item(
        "index",
        Array1::from_iter(start..start + n as u64).into_pyarray(py),
    )?;
    out.set_item(
        "status",
        Array1::from_iter(batch.outcomes.iter().map(|o| o.status.code())).into_pyarray(py),
    )?;
    for (j, name) in METRIC_NAMES.iter().enumerate() {
        out.set_item(
            *name,
            Array1::from_iter(batch.outcomes.iter().map(|o| o.metrics[j])).into_pyarray(py),
        )?;
    }
    for (j, name) in s.column_names().iter().enumerate() {
        out.set_item(
            name,
            Array1::from_iter(batch.draws.iter().map(|d| d.values[j])).into_pyarray(py),
        )?;
    }
    out.set_item(
        "noise_seed",
        Array1::from_iter(batch.draws.iter().map(|d| d.noise_seed)).into_pyarray(py),
    )?;
    let reasons: Vec<(u64, String)> = batch
        .outcomes
        .iter()
        .enumerate()
        .filter_map(|(k, o)| o.reason.clone().map(|r| (start + k as u64, r)))
        .collect();
    out.set_item("invalid_reasons", reasons)?;
    let hist = PyDict::new(py);
    for (index, h) in batch.histories {
        let d = PyDict::new(py);
        for (name, values) in [
            ("time", h.time),
            ("lateral_deviation", h.lateral_deviation),
            ("roll", h.roll),
            ("applied_torque", h.applied_torque),
            ("x", h.x),
            ("y", h.y),
        ] {
            d.set_item(name, Array1::from_vec(values).into_pyarray(py))?;
        }
        hist.set_item(index, d)?;
    }
    out.set_item("histories", hist)?;
    Ok(out)
}

/// Manoeuvre `kind` of `bikerider.paths` at `speed` [m/s] from its
/// `parameters` (missing ones at their defaults; `direction` −1 left, +1
/// right): (path, duration [s], lateral impulse (force, height, start,
/// duration) or None). The one construction of the manoeuvres, shared with
/// the studies.
#[pyfunction]
#[allow(clippy::type_complexity)]
fn build_manoeuvre(
    kind: &str,
    speed: f64,
    parameters: BTreeMap<String, f64>,
) -> PyResult<(PyPath, f64, Option<(f64, f64, f64, f64)>)> {
    let kind = manoeuvre::Kind::from_name(kind)?;
    let named: Vec<(String, f64)> = parameters.into_iter().collect();
    let built = manoeuvre::build_named(kind, speed, &named)?;
    Ok((PyPath::new(built.path), built.duration, built.impulse))
}

/// The parameters of manoeuvre `kind` with their defaults (`direction` −1
/// left, +1 right).
#[pyfunction]
fn manoeuvre_defaults(kind: &str) -> PyResult<BTreeMap<String, f64>> {
    let kind = manoeuvre::Kind::from_name(kind)?;
    Ok(kind
        .parameters()
        .iter()
        .map(|(k, v)| (k.to_string(), *v))
        .collect())
}

/// Registers the functions and constants of this file.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("MONTECARLO_METRICS", METRIC_NAMES.to_vec())?;
    m.add("MONTECARLO_STATUSES", SampleStatus::NAMES.to_vec())?;
    m.add("MONTECARLO_PLANTS", PlantKind::NAMES.to_vec())?;
    m.add(
        "MONTECARLO_MAX_SAMPLES",
        crate::montecarlo::study::MAX_SAMPLES,
    )?;
    m.add("MONTECARLO_MAX_BATCH", crate::montecarlo::MAX_BATCH)?;
    m.add("MONTECARLO_MAX_THREADS", crate::montecarlo::MAX_THREADS)?;
    m.add("MONTECARLO_MAX_HISTORIES", crate::montecarlo::MAX_HISTORIES)?;
    m.add_function(wrap_pyfunction!(montecarlo_default_study, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo_check, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo_batch, m)?)?;
    m.add_function(wrap_pyfunction!(build_manoeuvre, m)?)?;
    m.add_function(wrap_pyfunction!(manoeuvre_defaults, m)?)?;
    m.add("PATH_MARGIN_TIME", manoeuvre::PATH_MARGIN_TIME)?;
    Ok(())
}
