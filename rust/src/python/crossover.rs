//! Python bindings of the crossover rider (Hess, Moore & Hubbard 2012): its
//! defaults, the validation of its properties and its gain design.

use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use super::models::Model;
use crate::crossover::{design_gains, ControlInput, CrossoverGains, CrossoverProperties};
use crate::error::Error;

/// Cuts a value's text for a message.
fn shown(value: &Bound<'_, PyAny>) -> String {
    let text = value
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "?".into());
    if text.chars().count() > 80 {
        format!("{}...", text.chars().take(77).collect::<String>())
    } else {
        text
    }
}

/// A real number: a Python float or int, never a bool or a string.
fn real(name: &str, value: &Bound<'_, PyAny>) -> PyResult<f64> {
    if value.is_instance_of::<PyBool>()
        || !(value.is_instance_of::<PyFloat>() || value.is_instance_of::<PyInt>())
    {
        return Err(Error::argument(name, shown(value), "must be a real number").into());
    }
    value.extract::<f64>()
}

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
pub(crate) fn crossover_properties_from_dict(
    dict: &Bound<'_, PyDict>,
) -> PyResult<CrossoverProperties> {
    let mut p = CrossoverProperties::default();
    for (key, value) in dict.iter() {
        let key: String = key.extract()?;
        match key.as_str() {
            "input" => {
                if !value.is_instance_of::<PyString>() {
                    return Err(Error::argument(
                        "input",
                        shown(&value),
                        "must be 'steer' or 'roll'",
                    )
                    .into());
                }
                p.input = ControlInput::from_name(&value.extract::<String>()?)?;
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

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(crossover_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(validate_crossover_properties, m)?)?;
    m.add_function(wrap_pyfunction!(crossover_gains, m)?)?;
    Ok(())
}
