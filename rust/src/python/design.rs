//! Python bindings of the design variables ([`crate::design`]): the geometry of
//! a parameter set, a geometry change, and a design space.

use std::collections::BTreeMap;

use pyo3::prelude::*;

use crate::design::{self, DesignSpace, DesignVariable, GeometryChange};
use crate::error::Error;
use crate::params::WhippleParameters;

/// The geometry of a parameter set: (head_angle, fork_offset, trail,
/// front_wheel_radius, rear_wheel_radius, wheelbase).
#[pyfunction]
fn design_geometry(parameters: BTreeMap<String, f64>) -> PyResult<(f64, f64, f64, f64, f64, f64)> {
    let p = WhippleParameters::from_map(&parameters)?;
    let g = design::geometry(&p);
    Ok((
        g.head_angle,
        g.fork_offset,
        g.trail,
        g.front_wheel_radius,
        g.rear_wheel_radius,
        g.wheelbase,
    ))
}

/// The parameter set with its geometry changed (names of
/// `crate::design::geometry::GEOMETRY_NAMES`), the front frame carried with
/// the steer axis.
#[pyfunction]
fn design_with_geometry(
    parameters: BTreeMap<String, f64>,
    changes: BTreeMap<String, f64>,
) -> PyResult<BTreeMap<String, f64>> {
    let p = WhippleParameters::from_map(&parameters)?;
    let mut change = GeometryChange::default();
    for (name, &value) in &changes {
        let slot = match name.as_str() {
            "head_angle" => &mut change.head_angle,
            "fork_offset" => &mut change.fork_offset,
            "front_wheel_radius" => &mut change.front_wheel_radius,
            "rear_wheel_radius" => &mut change.rear_wheel_radius,
            "wheelbase" => &mut change.wheelbase,
            "trail" => {
                return Err(Error::argument(
                    "trail",
                    value,
                    "is derived from the front wheel radius, the head angle and the fork \
                     offset: change those",
                )
                .into())
            }
            _ => {
                return Err(Error::argument(
                    "geometry change",
                    name,
                    &format!(
                        "is unknown: expected one of {}",
                        design::geometry::GEOMETRY_NAMES.join(" ")
                    ),
                )
                .into())
            }
        };
        *slot = Some(value);
    }
    Ok(design::with_geometry(&p, &change)?.to_map())
}

/// A base parameter set and named variables with absolute bounds.
#[pyclass(name = "DesignSpace", module = "bikerider._core", frozen)]
struct PyDesignSpace {
    inner: DesignSpace,
}

#[pymethods]
impl PyDesignSpace {
    #[new]
    fn new(base: BTreeMap<String, f64>, variables: Vec<(String, f64, f64)>) -> PyResult<Self> {
        let base = WhippleParameters::from_map(&base)?;
        let variables = variables
            .iter()
            .map(|(name, lower, upper)| DesignVariable::new(name, *lower, *upper))
            .collect::<crate::error::Result<Vec<_>>>()?;
        Ok(PyDesignSpace {
            inner: DesignSpace::new(base, variables)?,
        })
    }

    /// The variables' names, in order.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner
            .variables
            .iter()
            .map(|v| v.name.clone())
            .collect()
    }

    /// The lower bounds, in order.
    #[getter]
    fn lower(&self) -> Vec<f64> {
        self.inner.variables.iter().map(|v| v.lower).collect()
    }

    /// The upper bounds, in order.
    #[getter]
    fn upper(&self) -> Vec<f64> {
        self.inner.variables.iter().map(|v| v.upper).collect()
    }

    /// The base parameter set.
    #[getter]
    fn base(&self) -> BTreeMap<String, f64> {
        self.inner.base.to_map()
    }

    /// The candidate of values `x`, validated.
    fn apply(&self, x: Vec<f64>) -> PyResult<BTreeMap<String, f64>> {
        Ok(self.inner.apply(&x)?.to_map())
    }

    /// None for a feasible candidate, else the reason it is not; a wrong number
    /// of values is a ValueError.
    fn infeasibility(&self, x: Vec<f64>) -> PyResult<Option<String>> {
        if x.len() != self.inner.variables.len() {
            self.inner.apply(&x)?;
        }
        Ok(self.inner.infeasibility(&x))
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(design_geometry, m)?)?;
    m.add_function(wrap_pyfunction!(design_with_geometry, m)?)?;
    m.add_class::<PyDesignSpace>()?;
    m.add(
        "DESIGN_GEOMETRY_NAMES",
        design::geometry::GEOMETRY_NAMES.to_vec(),
    )?;
    m.add("DESIGN_BODIES", design::variables::BODIES.to_vec())?;
    m.add("DESIGN_MOVES", design::variables::MOVES.to_vec())?;
    Ok(())
}
