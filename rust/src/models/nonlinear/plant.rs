//! What the closed loop and the analyses need of a nonlinear bicycle: the
//! [`NonlinearPlant`] trait, implemented by [`super::NonlinearWhipple`] (and by
//! the nonlinear extended plant with the rider's torso).
//!
//! A nonlinear plant's state holds the rear contact point and yaw (`x`, `y`,
//! `yaw`, benchmark axes: x forward, y right, z down), the other coordinates and
//! the independent rates, by name: the closed loop finds `x`, `y`, `yaw`, `roll`,
//! `steer` and the rider's sensed states (`roll_rate`, `steer_rate`, ...) in
//! [`NonlinearPlant::state_names`], and its commanded and disturbance inputs in
//! [`NonlinearPlant::input_names`].

use super::whipple::SpeedMode;
use crate::error::Result;
use crate::models::{LinearModel, StateSpace};
use crate::params::WhippleParameters;

/// A nonlinear bicycle(-rider) plant ridden in the closed loop.
pub trait NonlinearPlant: Send + Sync {
    /// Short name, as in a study file (`nonlinear_whipple`, `nonlinear_extended`).
    fn name(&self) -> &'static str;
    /// One line for the user: what is simulated.
    fn description(&self) -> &'static str;
    /// State names, in state order.
    fn state_names(&self) -> &'static [&'static str];
    /// Input names, in input order.
    fn input_names(&self) -> &'static [&'static str];
    /// Number of states.
    fn n_states(&self) -> usize {
        self.state_names().len()
    }
    /// Position of a state by name.
    fn state_index(&self, name: &str) -> Option<usize> {
        self.state_names().iter().position(|s| *s == name)
    }
    /// Position of an input by name.
    fn input_index(&self, name: &str) -> Option<usize> {
        self.input_names().iter().position(|s| *s == name)
    }
    /// Held or free speed.
    fn speed_mode(&self) -> SpeedMode;
    /// Gravitational acceleration g [m/s²].
    fn gravity(&self) -> f64;
    /// The Whipple parameters of the same bicycle with any torso locked to the
    /// rear frame: the rider's default internal model of this plant.
    fn whipple_reduction(&self) -> WhippleParameters;
    /// The linear model this plant linearises to about upright straight running
    /// (its [`LinearModel::state_space`] equals [`Self::linearised`]).
    fn linear_model(&self) -> Result<Box<dyn LinearModel>>;
    /// Upright straight running at `speed` [m/s] at the origin, heading along x.
    fn upright_state(&self, speed: f64) -> Vec<f64>;
    /// Checks a state given from outside: the right length, finite, and the
    /// contact constraints satisfied at its own coordinates; the error names the
    /// value.
    fn check_state(&self, state: &[f64]) -> Result<()>;
    /// The state's time derivative under `inputs` into `derivative` (both of
    /// this plant's lengths); returns the drive torque on the rear wheel [N m]
    /// (computed with the speed held, the input's when free). An error when the
    /// contact constraint has no solution near the state's coordinates.
    fn derivative(&self, state: &[f64], inputs: &[f64], derivative: &mut [f64]) -> Result<f64>;
    /// Puts `state` back on the holonomic contact constraint: its dependent
    /// coordinate (pitch) solved from the others, by Newton's method from the
    /// state's own; an error when no solution is near. The integrator calls it
    /// after each step, so that the state it carries (and records) satisfies
    /// the constraint to the solve's tolerance.
    fn project(&self, state: &mut [f64]) -> Result<()>;
    /// Total mechanical energy of `state` [J], kinetic plus gravitational.
    fn energy(&self, state: &[f64]) -> Result<f64>;
    /// The lean of the combined centre of mass of bicycle and rider [rad] at
    /// `state`, as the linear model's [`LinearModel::system_lean_row`] gives it to
    /// first order.
    fn system_lean(&self, state: &[f64]) -> f64;
    /// The linearisation about upright straight running at `speed` [m/s] with
    /// the speed held, in the state and input order of [`Self::linear_model`].
    fn linearised(&self, speed: f64) -> Result<StateSpace>;
}
