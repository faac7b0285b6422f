//! The one error type of the core. The Python bindings map it onto Python
//! exceptions in a single place (`python.rs`), so every message here is what a
//! user reads: it names the offending value.

use thiserror::Error;

/// Everything that can go wrong in the core, from bad input to a numerical failure.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// A required parameter is absent from a parameter mapping.
    #[error("missing parameter '{0}'")]
    MissingParameter(String),
    /// A parameter mapping holds a name the model does not know.
    #[error("unknown parameter '{0}'")]
    UnknownParameter(String),
    /// One parameter value is out of its physical domain.
    #[error("parameter '{name}' = {} {reason}", fmt_value(*value))]
    InvalidParameter {
        name: String,
        value: f64,
        reason: String,
    },
    /// A combination of values is non-physical (e.g. an inertia tensor).
    #[error("{0}")]
    NonPhysical(String),
    /// The mass matrix is singular or not positive definite.
    #[error("singular mass matrix: {0}")]
    SingularMassMatrix(String),
    /// A speed is outside the domain a model or an analysis accepts.
    #[error("speed = {} m/s {reason}", fmt_value(*value))]
    InvalidSpeed { value: f64, reason: String },
    /// Any other argument (sizes, ranges, names) that is out of its domain.
    #[error("{name} = {value}: {reason}")]
    InvalidArgument {
        name: String,
        value: String,
        reason: String,
    },
    /// A long computation was stopped from outside (Ctrl-C).
    #[error("interrupted")]
    Interrupted,
    /// A numerical algorithm did not converge.
    #[error("numerical failure: {0}")]
    Numerical(String),
}

/// The core's result type.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Shorthand for [`Error::InvalidArgument`].
    pub fn argument(name: &str, value: impl std::fmt::Display, reason: &str) -> Self {
        Error::InvalidArgument {
            name: name.to_string(),
            value: value.to_string(),
            reason: reason.to_string(),
        }
    }
}

/// A compact text of a value for messages: the shortest round-trip form, with an
/// exponent (`1e+308`, `1e-184`) where plain digits would be long.
pub fn fmt_value(value: f64) -> String {
    let magnitude = value.abs();
    if !value.is_finite() || magnitude == 0.0 || (1e-4..1e16).contains(&magnitude) {
        return format!("{value}");
    }
    let text = format!("{value:e}");
    match text.split_once('e') {
        Some((mantissa, exponent)) if !exponent.starts_with('-') => {
            format!("{mantissa}e+{exponent}")
        }
        _ => text,
    }
}
