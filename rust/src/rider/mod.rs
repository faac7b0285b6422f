//! The rider control model of Edelmann, Haudum & Plöchl (2015): a discrete LQ
//! preview controller designed on an internal model, with human properties
//! (perception delay with optional prediction, neuromuscular dynamics, a torque
//! limit, sensory and motor noise).
//!
//! * [`properties`]: what a rider is, with the defaults;
//! * [`design`]: the LQ preview design at one speed;
//! * [`runtime`]: the rider at run time, sample by sample.
//!
//! Internal model. Any [`crate::models::LinearModel`] (by default the Whipple
//! reduction of the plant being ridden) augmented with the path errors:
//! x_i = [e_y, e_ψ, x_m] with e_y' = v e_ψ + u(x_m), e_ψ' = r(x_m) − v κ, u and
//! r the model's lateral velocity and yaw-rate rows; for the Whipple model
//! x_i = [e_y, e_ψ, φ, δ, φ', δ'] and r = (v δ + c δ') cos λ / w. Conventions:
//! e_y > 0 right of the path, κ > 0 for a right-hand curve.

pub mod design;
pub mod properties;
pub mod runtime;

pub use design::{design, RiderDesign};
pub use properties::{PropertyValue, RiderProperties, DEFAULT_STATE_SCALES};
pub use runtime::{fold_prediction, FoldedGains, RiderController, RiderRuntime};
