//! The plant a closed loop rides: a linear model (stepped by the maps of
//! [`crate::integrate`]) or a nonlinear one (stepped by
//! [`super::nonlinear_step`]), and what the loop asks of either by name.

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::models::nonlinear::NonlinearPlant;
use crate::models::LinearModel;
use crate::params::WhippleParameters;

/// A plant of the closed loop.
#[derive(Clone, Copy)]
pub enum Plant<'a> {
    /// A linear model about upright straight running.
    Linear(&'a dyn LinearModel),
    /// A nonlinear bicycle at any lean.
    Nonlinear(&'a Arc<dyn NonlinearPlant>),
}

impl<'a> From<&'a dyn LinearModel> for Plant<'a> {
    fn from(model: &'a dyn LinearModel) -> Self {
        Plant::Linear(model)
    }
}

impl Plant<'_> {
    /// Short name (`whipple`, …, `nonlinear_whipple`).
    pub fn name(&self) -> &'static str {
        match self {
            Plant::Linear(m) => m.name(),
            Plant::Nonlinear(p) => p.name(),
        }
    }

    /// State names, in state order.
    pub fn state_names(&self) -> &'static [&'static str] {
        match self {
            Plant::Linear(m) => m.state_names(),
            Plant::Nonlinear(p) => p.state_names(),
        }
    }

    /// Input names, in input order.
    pub fn input_names(&self) -> &'static [&'static str] {
        match self {
            Plant::Linear(m) => m.input_names(),
            Plant::Nonlinear(p) => p.input_names(),
        }
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.state_names().len()
    }

    /// Position of a state by name.
    pub fn state_index(&self, name: &str) -> Option<usize> {
        self.state_names().iter().position(|s| *s == name)
    }

    /// Position of an input by name.
    pub fn input_index(&self, name: &str) -> Option<usize> {
        self.input_names().iter().position(|s| *s == name)
    }

    /// Gravitational acceleration [m/s²].
    pub fn gravity(&self) -> f64 {
        match self {
            Plant::Linear(m) => m.gravity(),
            Plant::Nonlinear(p) => p.gravity(),
        }
    }

    /// The rider's default internal model of the plant.
    pub fn whipple_reduction(&self) -> WhippleParameters {
        match self {
            Plant::Linear(m) => m.whipple_reduction(),
            Plant::Nonlinear(p) => p.whipple_reduction(),
        }
    }

    /// The row of a state named `name`, or an error naming `what` it was
    /// wanted for and the plant's states.
    pub fn state_row(&self, name: &str, what: &str) -> Result<usize> {
        self.state_index(name).ok_or_else(|| {
            Error::argument(
                what,
                format!("'{name}'"),
                &format!(
                    "is not a state of the {} plant (states: {})",
                    self.name(),
                    self.state_names().join(", ")
                ),
            )
        })
    }

    /// The column of an input named `name`, or an error naming `what` it was
    /// wanted for and the plant's inputs.
    pub fn input_column(&self, name: &str, what: &str) -> Result<usize> {
        self.input_index(name).ok_or_else(|| {
            Error::argument(
                what,
                format!("'{name}'"),
                &format!(
                    "is not an input of the plant {} model (inputs: {})",
                    self.name(),
                    self.input_names().join(", ")
                ),
            )
        })
    }
}
