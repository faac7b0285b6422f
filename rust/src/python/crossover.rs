//! Python bindings of the crossover rider (Hess, Moore & Hubbard 2012): its
//! defaults, the validation of its properties and its gain design.

use numpy::ndarray::Array1;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};

use super::convert::{real, shown};
use super::models::{matrix_to_array, Model};
use crate::crossover::handling::{LEVEL_BOUNDS, PEAK_GRID};
use crate::crossover::loops::OUTPUT_NAMES;
use crate::crossover::{
    closed_loop, design_gains, design_on, handling_quality, loop_systems, ControlInput,
    CrossoverFrame, CrossoverGains, CrossoverProperties, LoopPlant,
};
use crate::error::Error;

fn gains_from_py(value: &Bound<'_, PyAny>) -> PyResult<CrossoverGains> {
    let dict = value.cast::<PyDict>().map_err(|_| {
        Error::argument(
            "gains",
            shown(value),
            "must be a mapping of the five gains (delta, roll_rate, roll, heading, lateral) or None",
        )
    })?;
    for key in dict.keys() {
        let name: String = key.extract().unwrap_or_default();
        if !CrossoverGains::NAMES.contains(&name.as_str()) {
            return Err(Error::argument(
                "gains",
                format!("'{}'", shown(&key)),
                &format!("is no gain (gains: {})", CrossoverGains::NAMES.join(", ")),
            )
            .into());
        }
    }
    let mut values = [0.0; 5];
    for (slot, name) in values.iter_mut().zip(CrossoverGains::NAMES) {
        let item = dict.get_item(name)?.ok_or_else(|| {
            Error::argument(
                "gains",
                shown(value),
                &format!("lacks '{name}' (all five are needed)"),
            )
        })?;
        *slot = real(&format!("gains['{name}']"), &item)?;
    }
    Ok(CrossoverGains::from_values(values))
}

fn crossovers_from_py(value: &Bound<'_, PyAny>) -> PyResult<[f64; 3]> {
    let bad = || -> PyErr {
        Error::argument(
            "crossover_frequencies",
            shown(value),
            "must be three frequencies (roll, heading, lateral) [rad/s] or None",
        )
        .into()
    };
    if !(value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>()) {
        return Err(bad());
    }
    let items: Vec<Bound<'_, PyAny>> = value.try_iter()?.collect::<PyResult<_>>()?;
    if items.len() != 3 {
        return Err(bad());
    }
    let mut out = [0.0; 3];
    for ((slot, item), name) in out
        .iter_mut()
        .zip(&items)
        .zip(["roll", "heading", "lateral"])
    {
        *slot = real(&format!("crossover_frequencies['{name}']"), item)?;
    }
    Ok(out)
}

/// Crossover properties from a dict of some or all of them (the others default).
/// A setting given by name: a Python string, one of `choices` (for the message).
fn name(key: &str, value: &Bound<'_, PyAny>, choices: &str) -> PyResult<String> {
    if !value.is_instance_of::<PyString>() {
        return Err(Error::argument(key, shown(value), &format!("must be {choices}")).into());
    }
    value.extract::<String>()
}

pub(crate) fn crossover_properties_from_dict(
    dict: &Bound<'_, PyDict>,
) -> PyResult<CrossoverProperties> {
    let mut p = CrossoverProperties::default();
    for (key, value) in dict.iter() {
        let key: String = key.extract()?;
        match key.as_str() {
            "input" => {
                p.input = ControlInput::from_name(&name(&key, &value, "'steer' or 'roll'")?)?;
            }
            "frame" => {
                p.frame = CrossoverFrame::from_name(&name(&key, &value, "'path' or 'start'")?)?;
            }
            "neuromuscular_frequency" => p.neuromuscular_frequency = real(&key, &value)?,
            "neuromuscular_damping" => p.neuromuscular_damping = real(&key, &value)?,
            "peak_ratio" => p.peak_ratio = real(&key, &value)?,
            "crossover_frequencies" => {
                p.crossover_frequencies = if value.is_none() {
                    None
                } else {
                    Some(crossovers_from_py(&value)?)
                }
            }
            "preview_time" => {
                p.preview_time = if value.is_none() {
                    None
                } else {
                    Some(real(&key, &value)?)
                }
            }
            "path_filter_frequency" => p.path_filter_frequency = real(&key, &value)?,
            "path_filter_damping" => p.path_filter_damping = real(&key, &value)?,
            "gains" => {
                p.gains = if value.is_none() {
                    None
                } else {
                    Some(gains_from_py(&value)?)
                }
            }
            _ => {
                return Err(Error::argument(
                    "crossover property",
                    format!("'{key}'"),
                    &format!(
                        "is unknown (properties: {})",
                        CrossoverProperties::NAMES.join(", ")
                    ),
                )
                .into())
            }
        }
    }
    p.validate()?;
    Ok(p)
}

pub(crate) fn gains_to_py<'py>(
    py: Python<'py>,
    gains: &CrossoverGains,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, value) in CrossoverGains::NAMES.iter().zip(gains.values()) {
        d.set_item(name, value)?;
    }
    Ok(d)
}

/// The default crossover-rider properties, by name (the one definition of each
/// default); `crossover_frequencies` and `preview_time` are None (by input),
/// with the per-input values under `default_crossover_frequencies` and
/// `default_preview_time`.
#[pyfunction]
fn crossover_defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let p = CrossoverProperties::default();
    let d = PyDict::new(py);
    d.set_item("input", p.input.name())?;
    d.set_item("neuromuscular_frequency", p.neuromuscular_frequency)?;
    d.set_item("neuromuscular_damping", p.neuromuscular_damping)?;
    d.set_item("peak_ratio", p.peak_ratio)?;
    d.set_item("crossover_frequencies", py.None())?;
    d.set_item("preview_time", py.None())?;
    d.set_item("path_filter_frequency", p.path_filter_frequency)?;
    d.set_item("path_filter_damping", p.path_filter_damping)?;
    d.set_item("gains", py.None())?;
    d.set_item("frame", p.frame.name())?;
    let crossovers = PyDict::new(py);
    let previews = PyDict::new(py);
    for input in ControlInput::ALL {
        crossovers.set_item(input.name(), input.default_crossovers().to_vec())?;
        previews.set_item(input.name(), input.default_preview())?;
    }
    d.set_item("default_crossover_frequencies", crossovers)?;
    d.set_item("default_preview_time", previews)?;
    Ok(d)
}

/// Checks crossover-rider properties (a dict of some or all of them); raises
/// ValueError naming the bad value.
#[pyfunction]
fn validate_crossover_properties(properties: &Bound<'_, PyDict>) -> PyResult<()> {
    crossover_properties_from_dict(properties).map(|_| ())
}

/// The crossover rider's five gains on `plant` at `speed`, by name.
#[pyfunction]
fn crossover_gains<'py>(
    py: Python<'py>,
    plant: &Model,
    properties: &Bound<'py, PyDict>,
    speed: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let properties = crossover_properties_from_dict(properties)?;
    let model = &*plant.inner;
    let gains = py.detach(|| design_gains(model, speed, &properties))?;
    gains_to_py(py, &gains)
}

fn vector<'py>(py: Python<'py>, v: &nalgebra::DVector<f64>) -> Bound<'py, PyArray1<f64>> {
    Array1::from(v.iter().copied().collect::<Vec<f64>>()).into_pyarray(py)
}

/// The gains (designed unless given) with the loop plant, the whole closed
/// loop and each loop's open and closed loop, as a dict of arrays.
#[pyfunction]
fn crossover_system<'py>(
    py: Python<'py>,
    plant: &Model,
    properties: &Bound<'py, PyDict>,
    speed: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let properties = crossover_properties_from_dict(properties)?;
    let model = &*plant.inner;
    let (loop_plant, gains, whole, loops) = py.detach(|| -> crate::error::Result<_> {
        let loop_plant = LoopPlant::new(model, speed, &properties)?;
        let gains = design_on(&loop_plant, &properties)?;
        let whole = closed_loop(&loop_plant, &gains);
        let loops = loop_systems(&loop_plant, &gains);
        Ok((loop_plant, gains, whole, loops))
    })?;
    let out = PyDict::new(py);
    out.set_item("speed", speed)?;
    out.set_item("input", loop_plant.input.name())?;
    out.set_item("model_input", loop_plant.input_name)?;
    out.set_item("gains", gains_to_py(py, &gains)?)?;
    out.set_item("state_names", loop_plant.state_names.clone())?;
    out.set_item("A", matrix_to_array(&whole.a).into_pyarray(py))?;
    out.set_item("B", matrix_to_array(&whole.b).into_pyarray(py))?;
    out.set_item("C", matrix_to_array(&whole.c).into_pyarray(py))?;
    out.set_item("D", matrix_to_array(&whole.d).into_pyarray(py))?;
    out.set_item("input_names", whole.input_names.clone())?;
    out.set_item("output_names", whole.output_names.clone())?;
    out.set_item("plant_A", matrix_to_array(&loop_plant.a).into_pyarray(py))?;
    out.set_item("plant_b", vector(py, &loop_plant.b))?;
    let rows = nalgebra::DMatrix::from_fn(5, loop_plant.n_states(), |i, j| loop_plant.c[i][j]);
    out.set_item("plant_C", matrix_to_array(&rows).into_pyarray(py))?;
    out.set_item("plant_outputs", OUTPUT_NAMES.to_vec())?;
    let list = PyList::empty(py);
    for l in &loops {
        let d = PyDict::new(py);
        d.set_item("name", l.name)?;
        d.set_item("output", l.output)?;
        d.set_item("open_A", matrix_to_array(&l.open_a).into_pyarray(py))?;
        d.set_item("closed_A", matrix_to_array(&l.closed_a).into_pyarray(py))?;
        d.set_item("b", vector(py, &l.b))?;
        d.set_item("c", vector(py, &l.c))?;
        list.append(d)?;
    }
    out.set_item("loops", list)?;
    Ok(out)
}

/// The handling-quality metric at `frequencies` (None: HumanControl's grid
/// linspace(0.01, 40, 200)), with its peak, its frequency, its level and the gains.
#[pyfunction]
#[pyo3(signature = (plant, properties, speed, frequencies=None))]
fn crossover_handling<'py>(
    py: Python<'py>,
    plant: &Model,
    properties: &Bound<'py, PyDict>,
    speed: f64,
    frequencies: Option<Vec<f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let properties = crossover_properties_from_dict(properties)?;
    let model = &*plant.inner;
    let frequencies = frequencies.unwrap_or_else(|| {
        let (lo, hi, n) = PEAK_GRID;
        (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect()
    });
    let hq = py.detach(|| -> crate::error::Result<_> {
        let loop_plant = LoopPlant::new(model, speed, &properties)?;
        let gains = design_on(&loop_plant, &properties)?;
        handling_quality(&loop_plant, &gains, &frequencies)
    })?;
    let out = PyDict::new(py);
    out.set_item("speed", speed)?;
    out.set_item("frequencies", Array1::from(hq.frequencies).into_pyarray(py))?;
    out.set_item("magnitude", Array1::from(hq.magnitude).into_pyarray(py))?;
    out.set_item("peak", hq.peak)?;
    out.set_item("peak_frequency", hq.peak_frequency)?;
    out.set_item("level", hq.level)?;
    out.set_item("gains", gains_to_py(py, &hq.gains)?)?;
    Ok(out)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("HANDLING_LEVEL_BOUNDS", LEVEL_BOUNDS)?;
    m.add_function(wrap_pyfunction!(crossover_system, m)?)?;
    m.add_function(wrap_pyfunction!(crossover_handling, m)?)?;
    m.add_function(wrap_pyfunction!(crossover_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(validate_crossover_properties, m)?)?;
    m.add_function(wrap_pyfunction!(crossover_gains, m)?)?;
    Ok(())
}
