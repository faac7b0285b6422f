//! What the two models on slipping tyres ([`super::DetailedModel`] and
//! [`super::DetailedNoTorsoModel`]) share: the descriptor form
//!
//! Mx x' = (A0 + v A1 + v^2 A2) x + B f,
//!
//! the contacts' lateral slip velocities (V0 + v V1) x, the speeds they take
//! (positive: the tyre lag (sigma / v) F' scales with 1/v) and the system lean row
//! of their no-slip limit placed by state name.

use nalgebra::{DMatrix, DVector};

use super::{check_mass_matrix, LinearModel, StateSpace};
use crate::error::{Error, Result};

/// The coefficient matrices of a model on slipping tyres.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SlipMatrices {
    mx: DMatrix<f64>,
    a0: DMatrix<f64>,
    a1: DMatrix<f64>,
    a2: DMatrix<f64>,
    b: DMatrix<f64>,
    v0: DMatrix<f64>,
    v1: DMatrix<f64>,
}

impl SlipMatrices {
    /// The matrices, checked: the mass matrix of the mechanical part (Mx restricted
    /// to the rows and columns `mechanical` of the generalised accelerations) must
    /// be positive definite.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        mx: DMatrix<f64>,
        a0: DMatrix<f64>,
        a1: DMatrix<f64>,
        a2: DMatrix<f64>,
        b: DMatrix<f64>,
        v0: DMatrix<f64>,
        v1: DMatrix<f64>,
        mechanical: &[usize],
    ) -> Result<Self> {
        check_mass_matrix(&mx.select_rows(mechanical).select_columns(mechanical))?;
        Ok(SlipMatrices {
            mx,
            a0,
            a1,
            a2,
            b,
            v0,
            v1,
        })
    }

    /// x' = A x + B f at `speed` (checked by the caller).
    pub(crate) fn state_space(&self, speed: f64) -> Result<StateSpace> {
        let lu = self.mx.clone().lu();
        let system = &self.a0 + &self.a1 * speed + &self.a2 * speed.powi(2);
        let singular =
            || Error::SingularMassMatrix("the descriptor matrix Mx cannot be inverted".into());
        let a = lu.solve(&system).ok_or_else(singular)?;
        let b = lu.solve(&self.b).ok_or_else(singular)?;
        Ok(StateSpace { a, b })
    }

    /// Lateral slip velocities [rear, front] [m/s] of the contacts as rows acting on
    /// the state at `speed` [m/s].
    pub(crate) fn slip_velocity_rows(&self, speed: f64) -> DMatrix<f64> {
        &self.v0 + &self.v1 * speed
    }

    /// The matrices by name, for [`LinearModel::coefficient_matrices`].
    pub(crate) fn by_name(&self) -> Vec<(&'static str, DMatrix<f64>)> {
        vec![
            ("Mx", self.mx.clone()),
            ("A0", self.a0.clone()),
            ("A1", self.a1.clone()),
            ("A2", self.a2.clone()),
            ("B", self.b.clone()),
            ("V0", self.v0.clone()),
            ("V1", self.v1.clone()),
        ]
    }
}

/// Speeds a model on slipping tyres takes: positive and at most
/// [`crate::limits::MAX_SPEED`].
pub(crate) fn check_slipping_speed(speed: f64) -> Result<()> {
    if speed > 0.0 {
        crate::limits::check_speed_magnitude(speed)
    } else {
        Err(Error::InvalidSpeed {
            value: speed,
            reason: "must be positive for the detailed model: its tyre lag \
                     (sigma / v) F' scales with 1/v"
                .into(),
        })
    }
}

/// The system lean row of the no-slip model `rigid`, placed by state name over
/// `states`: the tyre states and the lateral motion carry no gravitational moment.
pub(crate) fn lean_row_by_name(rigid: &dyn LinearModel, states: &[&str]) -> DVector<f64> {
    let lean = rigid.system_lean_row();
    let mut row = DVector::zeros(states.len());
    for (j, name) in rigid.state_names().iter().enumerate() {
        if let Some(i) = states.iter().position(|s| s == name) {
            row[i] = lean[j];
        }
    }
    row
}
