//! The nonlinear bicycle: the Carvallo–Whipple bicycle at any lean, with
//! knife-edge wheels rolling without slip on flat level ground.
//!
//! This folder owns the plant's equations and their numerical solution, nothing of
//! the closed loop:
//!
//! - `generated.rs`: the equations over all eight coordinate rates from
//!   `derivation/derive_nonlinear.py` (Kane's equations without the contact
//!   forces, the contact constraints and their bias, the front contact's height,
//!   the total energy); never edited by hand.
//! - `plant.rs`: [`NonlinearPlant`], what the closed loop needs of any nonlinear
//!   plant.
//! - `whipple.rs`: [`NonlinearWhipple`], the state, pitch from the front contact by
//!   Newton's method, the dependent rates from the constraints, the equations
//!   projected onto the independent rates (roll, steer, rear wheel), the held or
//!   free speed, and the linearisation about upright straight running.

mod generated;
pub mod plant;
pub mod whipple;

pub use plant::NonlinearPlant;

pub use whipple::{
    Evaluation, NonlinearWhipple, SpeedMode, NONLINEAR_INPUT_NAMES, NONLINEAR_STATE_NAMES,
};
