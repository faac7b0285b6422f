//! The crossover rider of Hess, Moore & Hubbard, "Modeling the Manually
//! Controlled Bicycle" (IEEE Trans. SMC-A 42(3), 2012), as its companion code
//! HumanControl states it: five nested loops closed around a linear bicycle,
//! steer-torque (or roll-torque) input,
//!
//! ```text
//! U_nm = kδ (kφ̇ (kφ (kψ (kY (y_c − y_Q) − ψ) − φ) − φ̇) − δ)
//! T_δ  = G_nm(s) U_nm,   G_nm = ω²/(s² + 2ζω s + ω²)
//! ```
//!
//! with δ the steer angle, φ̇ the roll rate, φ the roll angle, ψ the heading,
//! y_Q the lateral position of the front wheel contact and y_c the commanded
//! lateral position (the path previewed and filtered). With roll-torque input
//! the δ loop is absent.
//!
//! * [`properties`]: what a crossover rider is, with the defaults;
//! * [`loops`]: the loop plant, its outputs and its loops;
//! * [`design`]: the gains by successive loop closure at one speed;
//! * [`handling`]: the handling-quality metric;
//! * [`system`]: the whole closed loop and each loop's open and closed loop.

pub mod design;
pub mod handling;
pub mod loops;
pub mod properties;
pub mod system;

pub use design::{design_gains, design_on};
pub use handling::{handling_quality, HandlingQuality};
pub use loops::LoopPlant;
pub use properties::{ControlInput, CrossoverFrame, CrossoverGains, CrossoverProperties};
pub use system::{closed_loop, loop_systems, ClosedLoopSystem, LoopSystem};
