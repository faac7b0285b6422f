//! The nonlinear bicycle: the Carvallo–Whipple bicycle at any lean (with a rigid
//! rider or with the rider's upper torso on a hinge), with
//! knife-edge wheels rolling without slip on flat level ground.
//!
//! This folder owns the plant's equations and their numerical solution, nothing of
//! the closed loop:
//!
//! - `generated.rs`, `generated_extended.rs`: the Whipple bicycle's and the
//!   extended plant's equations over all their coordinate rates from
//!   `derivation/derive_nonlinear.py` (Kane's equations without the contact
//!   forces, the contact constraints and their bias, the front contact's height,
//!   the total energy); never edited by hand.
//! - `plant.rs`: [`NonlinearPlant`], what the closed loop needs of any nonlinear
//!   plant.
//! - `constrained.rs`: what both plants do with their equations: pitch from the
//!   front contact by Newton's method, the dependent rates from the constraints,
//!   the equations projected onto the independent rates with the speed held or
//!   free, the linearisation's central differences.
//! - `whipple.rs`: [`NonlinearWhipple`], the rigid rider: state, inputs and the
//!   linearisation to the Whipple model about upright straight running.
//! - `extended.rs`: [`NonlinearExtended`], the rider's upper torso hinged on the
//!   rear frame: state, inputs and the linearisation to the extended model.

mod constrained;
pub mod extended;
mod generated;
mod generated_extended;
pub mod plant;
pub mod whipple;

pub use extended::{NonlinearExtended, EXTENDED_INPUT_NAMES, EXTENDED_STATE_NAMES};
pub use plant::NonlinearPlant;

pub use whipple::{
    Evaluation, NonlinearWhipple, SpeedMode, NONLINEAR_INPUT_NAMES, NONLINEAR_STATE_NAMES,
};
