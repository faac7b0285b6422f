//! The detailed bicycle-rider model with laterally slipping tyres (docs/models.rst): the
//! bodies of the extended model, but without the lateral no-slip constraint. The
//! rear frame moves laterally (velocity u of the rear contact point, in the yaw
//! frame) and yaws (rate r) freely; the wheels still roll without longitudinal slip
//! and the front wheel stays on the ground. Each tyre's lateral force F follows
//!
//! (sigma / v) F' + F = Fz (C_alpha alpha + C_gamma gamma),
//!
//! with slip angle alpha = -(lateral slip velocity of the contact) / v (a positive
//! alpha gives a positive, rightward force), camber gamma (the wheel's lean, positive
//! to the right), the static vertical load Fz from the mass distribution (moment
//! balance about the rear contact; Fz_rear + Fz_front = m g), load-normalised
//! stiffnesses and relaxation length sigma. The self-aligning torque is omitted.
//! The lateral disturbance force acts horizontally at the torso's hinge point (the
//! seat: on the hinge axis below the torso's centre of mass), on the rear frame.
//!
//! Mx x' = (A0 + v A1 + v^2 A2) x + B f,
//! x = [u, r, roll, roll rate, lean, lean rate, steer, steer rate, F_rear, F_front],
//! f = [steer torque, lean torque, lateral force].
//!
//! The matrices are generated from the symbolic derivation in
//! `derivation/derive_models.py`.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use super::extended::{to_dmatrix, ExtendedModel, SteerReaction};
use super::generated::detailed_matrices::{detailed_coefficients, DetailedCoefficients};
use super::slipping::{check_slipping_speed, lean_row_by_name, SlipMatrices};
use super::torso::{split_torso, TorsoParameters};
use super::tyres::TyreParameters;
use super::{LinearModel, StateSpace};
use crate::error::Result;
use crate::params::WhippleParameters;

const STATES: [&str; 10] = [
    "lateral_velocity",
    "yaw_rate",
    "roll",
    "roll_rate",
    "lean",
    "lean_rate",
    "steer",
    "steer_rate",
    "rear_lateral_force",
    "front_lateral_force",
];
const INPUTS: [&str; 3] = ["steer_torque", "lean_torque", "lateral_force"];

/// Rows and columns of the generalised accelerations in the state: the mass matrix
/// of the mechanical part is Mx restricted to these.
const MECHANICAL: [usize; 5] = [0, 1, 3, 5, 7];

/// The detailed bicycle-rider model with inputs [steer torque, lean torque,
/// lateral force].
#[derive(Debug, Clone, PartialEq)]
pub struct DetailedModel {
    tyres: TyreParameters,
    /// The same bodies on no-slip wheels: the limit of stiff tyres, and the
    /// reference for naming the modes.
    rigid: ExtendedModel,
    matrices: SlipMatrices,
}

impl DetailedModel {
    /// Builds the model from the rear frame (rear body without the torso), the torso
    /// and the tyres, with the steer torque reacted on the torso.
    pub fn new(
        rear_frame: WhippleParameters,
        torso: TorsoParameters,
        tyres: TyreParameters,
    ) -> Result<Self> {
        Self::with_steer_reaction(rear_frame, torso, tyres, SteerReaction::Torso)
    }

    /// As [`DetailedModel::new`], choosing the body the steer torque is reacted on.
    pub fn with_steer_reaction(
        rear_frame: WhippleParameters,
        torso: TorsoParameters,
        tyres: TyreParameters,
        steer_reaction: SteerReaction,
    ) -> Result<Self> {
        tyres.validate()?;
        let rigid = ExtendedModel::with_steer_reaction(rear_frame, torso, steer_reaction)?;
        let DetailedCoefficients {
            mx,
            a0,
            a1,
            a2,
            b,
            v0,
            v1,
        } = detailed_coefficients(&rear_frame, &torso, &tyres, steer_reaction.on_torso());
        let matrices = SlipMatrices::new(
            to_dmatrix(&mx),
            to_dmatrix(&a0),
            to_dmatrix(&a1),
            to_dmatrix(&a2),
            to_dmatrix(&b),
            to_dmatrix(&v0),
            to_dmatrix(&v1),
            &MECHANICAL,
        )?;
        Ok(DetailedModel {
            tyres,
            rigid,
            matrices,
        })
    }

    /// The benchmark bicycle with the default rider torso split off its rear body and
    /// the default tyres.
    pub fn benchmark_with_rider() -> Self {
        let torso = TorsoParameters::default_rider();
        split_torso(&WhippleParameters::benchmark(), &torso)
            .and_then(|rear| Self::new(rear, torso, TyreParameters::default()))
            .expect("the default detailed model is valid (tested)") // ok: constant input
    }

    /// The tyres.
    pub fn tyres(&self) -> &TyreParameters {
        &self.tyres
    }

    /// The model with the same bodies on wheels that do not slip.
    pub fn rigid(&self) -> &ExtendedModel {
        &self.rigid
    }

    /// Static vertical loads [rear, front] [N].
    pub fn static_loads(&self) -> [f64; 2] {
        let p = self.rigid.rear_frame();
        let t = self.rigid.torso();
        let moment = p.m_b * p.x_b + p.m_h * p.x_h + p.m_f * p.w + t.mass * t.x;
        let front = p.g * moment / p.w;
        let total = p.g * (p.m_r + p.m_b + p.m_h + p.m_f + t.mass);
        [total - front, front]
    }

    /// Lateral slip velocities [rear, front] [m/s] of the contacts as rows acting on
    /// the state, at a speed [m/s]; the slip angle is minus this over the speed.
    pub fn slip_velocity_rows(&self, speed: f64) -> DMatrix<f64> {
        self.matrices.slip_velocity_rows(speed)
    }

    /// Names the modes of the eigenvalues at `speed`: each mode of the no-slip
    /// (extended) model at that speed, in ascending order, takes the nearest unnamed
    /// eigenvalue and its name (lean, weave, capsize, caster); the four left over are
    /// the fast tyre modes, "tyre".
    pub fn mode_names_at(
        &self,
        speed: f64,
        eigenvalues: &[Complex64],
    ) -> Result<Vec<&'static str>> {
        let rigid_values = super::eigenvalues_at(&self.rigid, speed)?;
        let rigid_names = self.rigid.mode_names_at(speed, &rigid_values)?;
        Ok(name_by_nearest(&rigid_values, &rigid_names, eigenvalues))
    }
}

/// Names of `eigenvalues` of a model with slipping tyres from its no-slip model's
/// eigenvalues `rigid_values` and names `rigid_names`: each no-slip mode, in order,
/// takes the nearest unnamed eigenvalue; those left over are "tyre".
pub(crate) fn name_by_nearest(
    rigid_values: &[Complex64],
    rigid_names: &[&'static str],
    eigenvalues: &[Complex64],
) -> Vec<&'static str> {
    let mut names = vec!["tyre"; eigenvalues.len()];
    let mut taken = vec![false; eigenvalues.len()];
    for (z, &name) in rigid_values.iter().zip(rigid_names) {
        let nearest = (0..eigenvalues.len())
            .filter(|&k| !taken[k])
            .min_by(|&a, &b| {
                (eigenvalues[a] - z)
                    .norm()
                    .total_cmp(&(eigenvalues[b] - z).norm())
            });
        if let Some(k) = nearest {
            taken[k] = true;
            names[k] = name;
        }
    }
    names
}

impl LinearModel for DetailedModel {
    fn name(&self) -> &'static str {
        "detailed"
    }

    fn state_names(&self) -> &'static [&'static str] {
        &STATES
    }

    fn input_names(&self) -> &'static [&'static str] {
        &INPUTS
    }

    /// Speeds must be positive and at most [`crate::limits::MAX_SPEED`].
    fn check_speed(&self, speed: f64) -> Result<()> {
        check_slipping_speed(speed)
    }

    fn state_space(&self, speed: f64) -> Result<StateSpace> {
        self.check_speed(speed)?;
        self.matrices.state_space(speed)
    }

    fn whipple_reduction(&self) -> WhippleParameters {
        self.rigid.merged()
    }

    /// The rigid-tyre model's row, placed by state name: the tyre states carry no
    /// gravitational moment.
    fn system_lean_row(&self) -> DVector<f64> {
        lean_row_by_name(&self.rigid, &STATES)
    }

    fn coefficient_matrices(&self) -> Vec<(&'static str, DMatrix<f64>)> {
        self.matrices.by_name()
    }

    /// See [`DetailedModel::mode_names_at`].
    fn mode_names(&self, speed: f64, eigenvalues: &[Complex64]) -> Result<Vec<&'static str>> {
        self.mode_names_at(speed, eigenvalues)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::test_support::{rear_frame, subset_error};
    use crate::models::tyres::Tyre;
    use crate::stability::{critical_speeds, eigenvalues_at, SpeedSearch};
    /// Tyres with cornering stiffness `ca` and relaxation length shrinking as 1/ca.
    /// The camber stiffness is held: were C_gamma / C_alpha held instead, the stiff
    /// tyre would force the slip angle to -(C_gamma / C_alpha) gamma rather than to
    /// zero, and the wheel would not tend to roll without slip.
    fn stiff_tyres(ca: f64) -> TyreParameters {
        TyreParameters::both(Tyre {
            cornering_stiffness: ca,
            camber_stiffness: 0.57,
            relaxation_length: 0.175 * 11.5 / ca,
        })
    }

    #[test]
    fn loads_balance_the_weight() {
        let model = DetailedModel::benchmark_with_rider();
        let [rear, front] = model.static_loads();
        let p = WhippleParameters::benchmark();
        let weight = p.g * (p.m_r + p.m_b + p.m_h + p.m_f);
        assert!((rear + front - weight).abs() < 1e-9);
        assert!((front - 309.3035294117647).abs() < 1e-9, "{front}");
    }

    #[test]
    fn stiff_tyres_converge_to_the_extended_model() {
        let rigid = ExtendedModel::benchmark_with_rider();
        for speed in [2.0, 4.0, 6.0] {
            let want = eigenvalues_at(&rigid, speed).expect("eig");
            let mut previous = f64::INFINITY;
            // The fast tyre roots (-v / sigma) make A badly scaled as the tyres
            // stiffen; the balanced Schur iteration keeps the slow roots to 1e6.
            for exponent in 2..=6 {
                let ca = 10f64.powi(exponent);
                let model = DetailedModel::new(
                    rear_frame(),
                    TorsoParameters::default_rider(),
                    stiff_tyres(ca),
                )
                .expect("model");
                let got = eigenvalues_at(&model, speed).expect("eig");
                let error = subset_error(&want, &got);
                assert!(
                    error < previous,
                    "v {speed} Ca 1e{exponent}: {error} !< {previous}"
                );
                previous = error;
            }
            assert!(previous < 1e-4, "v {speed}: {previous}");
        }
    }

    #[test]
    fn stiff_tyres_give_the_kinematic_yaw_rate() {
        // The weave eigenvector's yaw rate against (v delta + c delta') cos(lam) / w.
        let speed = 5.0;
        let mut previous = f64::INFINITY;
        for exponent in 2..=6 {
            let model = DetailedModel::new(
                rear_frame(),
                TorsoParameters::default_rider(),
                stiff_tyres(10f64.powi(exponent)),
            )
            .expect("model");
            let a = model.state_space(speed).expect("ss").a;
            let e = crate::eigen::eigen(&a).expect("eigen");
            let names = model.mode_names_at(speed, &e.values).expect("names");
            let k = names.iter().position(|&n| n == "weave").expect("weave");
            let x = e.right.column(k);
            let kinematic = model.rigid().kinematic_yaw_rate(speed, 1.0, 0.0) * x[6]
                + model.rigid().kinematic_yaw_rate(0.0, 0.0, 1.0) * x[7];
            let error = (x[1] - kinematic).norm() / x[6].norm();
            assert!(error < previous, "Ca 1e{exponent}: {error}");
            previous = error;
        }
        assert!(previous < 1e-3, "{previous}");
    }

    #[test]
    fn default_modes_are_named_with_tyre_modes() {
        let model = DetailedModel::benchmark_with_rider();
        for speed in [1.0, 2.0, 4.0, 6.0, 8.0] {
            let values = eigenvalues_at(&model, speed).expect("eig");
            let names = model.mode_names(speed, &values).expect("names");
            let count = |n: &str| names.iter().filter(|&&m| m == n).count();
            assert_eq!(count("tyre"), 4, "v {speed}: {names:?}");
            assert_eq!(count("lean"), 2, "v {speed}: {names:?}");
            assert!(count("weave") == 2, "v {speed}: {names:?}");
            // The tyre modes are the fast oscillations on the tyres' lateral stiffness.
            for (z, n) in values.iter().zip(&names) {
                if *n == "tyre" {
                    assert!(z.im.abs() > 40.0, "v {speed}: {z}");
                }
            }
        }
        let speeds = critical_speeds(
            &model,
            &SpeedSearch {
                min: 0.1,
                ..SpeedSearch::default()
            },
        )
        .expect("speeds");
        assert!(speeds.weave.is_some() && speeds.capsize.is_some());
    }

    #[test]
    fn speed_must_be_positive() {
        let model = DetailedModel::benchmark_with_rider();
        for speed in [0.0, -1.0, f64::NAN] {
            let message = model.state_space(speed).expect_err("bad speed").to_string();
            assert!(message.contains("1/v"), "{message}");
        }
    }
}
