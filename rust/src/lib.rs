//! bikerider: linear bicycle–rider models, their stability analysis and a
//! human-like rider that balances the bicycle and tracks a path, after Edelmann,
//! Haudum & Plöchl, "Bicycle Rider Control Modelling for Path Tracking" (2015).
//!
//! The crate is plain Rust; the Python bindings live in [`python`], compiled only
//! with the `python` feature that maturin enables.

pub mod closed_loop;
pub mod controllability;
pub mod crossover;
pub mod design;
pub mod eigen;
pub mod error;
pub mod integrate;
pub mod limits;
pub mod models;
pub mod montecarlo;
pub mod numerics;
pub mod params;
pub mod path;
pub mod riccati;
pub mod rider;
pub mod rng;
pub mod roots;
pub mod stability;
pub mod steady_turn;
pub mod transfer;

#[cfg(feature = "python")]
mod python;

pub use error::{Error, Result};
pub use models::{LinearModel, StateSpace, WhippleModel};
pub use params::WhippleParameters;
