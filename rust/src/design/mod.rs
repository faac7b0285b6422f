//! Design variables in a designer's units, for design studies: the geometry of a Whipple
//! bicycle and how a change of it moves the bodies ([`geometry`]), moves of a
//! body's mass centre and scalings of its mass and inertia, and a design space
//! of named variables with absolute bounds over a base parameter set
//! ([`variables`]). Every candidate is validated like any parameter set; an
//! invalid one is an [`crate::Error`] naming the variable values.

pub mod geometry;
pub mod variables;

pub use geometry::{fork_offset, geometry, trail, with_geometry, Geometry, GeometryChange};
pub use variables::{DesignSpace, DesignVariable, Variable};
