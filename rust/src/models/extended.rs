//! The extended benchmark model (Edelmann et al. 2015, eq. 2-3): the Whipple bicycle
//! whose rear body is split into the rear frame (bicycle + rider's lower body) and
//! the rider's upper torso, an inverted pendulum hinged to the rear frame about a
//! longitudinal axis with a torsional spring and damper:
//!
//! M q'' + (C0 + v C1) q' + (K0 + v^2 K2) q = E f,
//! q = [roll, lean, steer],   f = [lean torque, steer torque].
//!
//! Unlike the Whipple canonical form, gravity is *inside* K0 (K0 is multiplied by
//! nothing), together with the hinge stiffness; C0 holds the hinge damping. Lean is
//! the torso's roll relative to the rear frame, positive to the right. The lean
//! torque acts on the torso and is reacted on the rear frame; the steer torque acts
//! on the front frame about the steer axis and is reacted on the torso (hands on the
//! handlebar, the paper's model) or, optionally, on the rear frame.
//!
//! The matrices are generated from the symbolic derivation in
//! `derivation/derive_models.py` (module [`super::generated`]).

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use super::generated::extended_matrices::{extended_coefficients, ExtendedCoefficients};
use super::torso::{merge_torso, split_torso, TorsoParameters};
use super::whipple::name_whipple_modes;
use super::{check_mass_matrix, second_order_state_space, LinearModel, StateSpace};
use crate::eigen::eigen;
use crate::error::Result;
use crate::params::WhippleParameters;

/// The body on which the rider's steer torque is reacted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SteerReaction {
    /// The rider's upper torso (hands on the handlebar), as in the paper.
    #[default]
    Torso,
    /// The rear frame, as for the Whipple model's steer torque.
    RearFrame,
}

impl SteerReaction {
    /// 1 when the torso takes the reaction, 0 for the rear frame: the factor the
    /// generated coefficients take.
    pub(crate) fn on_torso(self) -> f64 {
        match self {
            SteerReaction::Torso => 1.0,
            SteerReaction::RearFrame => 0.0,
        }
    }
}

pub(crate) fn to_dmatrix<const R: usize, const C: usize>(a: &[[f64; C]; R]) -> DMatrix<f64> {
    DMatrix::from_fn(R, C, |i, j| a[i][j])
}

/// The extended benchmark model with inputs [lean torque, steer torque].
#[derive(Debug, Clone, PartialEq)]
pub struct ExtendedModel {
    rear_frame: WhippleParameters,
    torso: TorsoParameters,
    steer_reaction: SteerReaction,
    m: DMatrix<f64>,
    c0: DMatrix<f64>,
    c1: DMatrix<f64>,
    k0: DMatrix<f64>,
    k2: DMatrix<f64>,
    e: DMatrix<f64>,
}

const STATES: [&str; 6] = [
    "roll",
    "lean",
    "steer",
    "roll_rate",
    "lean_rate",
    "steer_rate",
];
const INPUTS: [&str; 2] = ["lean_torque", "steer_torque"];

impl ExtendedModel {
    /// Builds the model from the rear frame (the Whipple parameters whose rear body B
    /// is the rear frame *without* the torso) and the torso, with the steer torque
    /// reacted on the torso. Fails on invalid parameters or a singular mass matrix.
    pub fn new(rear_frame: WhippleParameters, torso: TorsoParameters) -> Result<Self> {
        Self::with_steer_reaction(rear_frame, torso, SteerReaction::Torso)
    }

    /// As [`ExtendedModel::new`], choosing the body the steer torque is reacted on.
    pub fn with_steer_reaction(
        rear_frame: WhippleParameters,
        torso: TorsoParameters,
        steer_reaction: SteerReaction,
    ) -> Result<Self> {
        rear_frame.validate()?;
        rear_frame.require_wheel_radii("extended and detailed models")?;
        torso.validate()?;
        let ExtendedCoefficients {
            m,
            c0,
            c1,
            k0,
            k2,
            e,
        } = extended_coefficients(&rear_frame, &torso, steer_reaction.on_torso());
        let m = to_dmatrix(&m);
        check_mass_matrix(&m)?;
        Ok(ExtendedModel {
            rear_frame,
            torso,
            steer_reaction,
            m,
            c0: to_dmatrix(&c0),
            c1: to_dmatrix(&c1),
            k0: to_dmatrix(&k0),
            k2: to_dmatrix(&k2),
            e: to_dmatrix(&e),
        })
    }

    /// The benchmark bicycle whose rear body is split into the rear frame and the
    /// default rider torso ([`TorsoParameters::default_rider`]).
    pub fn benchmark_with_rider() -> Self {
        let torso = TorsoParameters::default_rider();
        split_torso(&WhippleParameters::benchmark(), &torso)
            .and_then(|rear| Self::new(rear, torso))
            .expect("the default split of the benchmark is valid (tested)") // ok: constant input
    }

    /// The rear frame parameters (rear body without the torso).
    pub fn rear_frame(&self) -> &WhippleParameters {
        &self.rear_frame
    }

    /// The torso parameters.
    pub fn torso(&self) -> &TorsoParameters {
        &self.torso
    }

    /// Where the steer torque is reacted.
    pub fn steer_reaction(&self) -> SteerReaction {
        self.steer_reaction
    }

    /// The Whipple parameters of the rear frame and the torso merged (the torso locked).
    pub fn merged(&self) -> WhippleParameters {
        merge_torso(&self.rear_frame, &self.torso)
    }

    /// Damping C0 + v C1 [N m s/rad] and stiffness K0 + v^2 K2 [N m/rad] at a speed [m/s].
    pub fn damping_stiffness(&self, speed: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        (
            &self.c0 + &self.c1 * speed,
            &self.k0 + &self.k2 * speed.powi(2),
        )
    }

    /// Mass matrix M [kg m^2].
    pub fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.m
    }

    /// Input matrix E (columns: lean torque, steer torque) [-].
    pub fn input_matrix(&self) -> &DMatrix<f64> {
        &self.e
    }

    /// Yaw rate of the rear frame [rad/s] from the no-slip kinematics:
    /// r = (v delta + c delta') cos(lam) / w.
    pub fn kinematic_yaw_rate(&self, speed: f64, steer: f64, steer_rate: f64) -> f64 {
        let p = &self.rear_frame;
        (speed * steer + p.c * steer_rate) * p.lam.cos() / p.w
    }

    /// Names the modes of the eigenvalues at `speed` (sorted by real then imaginary
    /// part). "lean" goes to the two eigenvalues (a complex pair, or two real roots)
    /// whose eigenvectors have the largest torso content |lean| / (|roll| + |lean| +
    /// |steer|), maximising the smaller of the two contents; the other four are named
    /// as in the Whipple model (weave, capsize, caster).
    ///
    /// With the default hinge (overdamped on its own) the lean mode is two real roots
    /// at most speeds; near 4 m/s its slow root and capsize coalesce into a weakly
    /// oscillatory pair, which this rule names "lean".
    pub fn mode_names_at(
        &self,
        speed: f64,
        eigenvalues: &[Complex64],
    ) -> Result<Vec<&'static str>> {
        let a = self.state_space(speed)?.a;
        let decomposition = eigen(&a)?;
        let content: Vec<f64> = (0..decomposition.values.len())
            .map(|k| {
                let x = decomposition.right.column(k);
                let total = x[0].norm() + x[1].norm() + x[2].norm();
                if total > 0.0 {
                    x[1].norm() / total
                } else {
                    0.0
                }
            })
            .collect();
        // Torso content of each given eigenvalue: that of the nearest computed one.
        let given: Vec<f64> = eigenvalues
            .iter()
            .map(|z| {
                let nearest = decomposition
                    .values
                    .iter()
                    .enumerate()
                    .min_by(|(_, a), (_, b)| (*a - z).norm().total_cmp(&(*b - z).norm()))
                    .map_or(0, |(k, _)| k);
                content.get(nearest).copied().unwrap_or(0.0)
            })
            .collect();
        Ok(name_with_lean(eigenvalues, &given))
    }
}

/// "lean" for the pair of eigenvalues (complex conjugates, or two real roots) with the
/// largest smaller torso content; Whipple names for the rest.
fn name_with_lean(eigenvalues: &[Complex64], content: &[f64]) -> Vec<&'static str> {
    let n = eigenvalues.len();
    let mut best: Option<(f64, usize, usize)> = None;
    for i in 0..n {
        for j in i + 1..n {
            let (a, b) = (eigenvalues[i], eigenvalues[j]);
            let conjugate = a.im != 0.0 && (a.conj() - b).norm() <= 1e-9 * a.norm().max(1.0);
            let both_real = a.im == 0.0 && b.im == 0.0;
            if !(conjugate || both_real) {
                continue;
            }
            let score = content[i].min(content[j]);
            if best.map_or(true, |(s, _, _)| score > s) {
                best = Some((score, i, j));
            }
        }
    }
    let Some((_, i, j)) = best else {
        return name_whipple_modes(eigenvalues);
    };
    let rest: Vec<usize> = (0..n).filter(|&k| k != i && k != j).collect();
    let rest_values: Vec<Complex64> = rest.iter().map(|&k| eigenvalues[k]).collect();
    let rest_names = name_whipple_modes(&rest_values);
    let mut names = vec!["lean"; n];
    for (k, name) in rest.into_iter().zip(rest_names) {
        names[k] = name;
    }
    names
}

impl LinearModel for ExtendedModel {
    fn name(&self) -> &'static str {
        "extended"
    }

    fn state_names(&self) -> &'static [&'static str] {
        &STATES
    }

    fn input_names(&self) -> &'static [&'static str] {
        &INPUTS
    }

    fn state_space(&self, speed: f64) -> Result<StateSpace> {
        self.check_speed(speed)?;
        let (damping, stiffness) = self.damping_stiffness(speed);
        second_order_state_space(&self.m, &damping, &stiffness, &self.e)
    }

    fn whipple_reduction(&self) -> WhippleParameters {
        self.merged()
    }

    /// The hinge spring acts on the lean coordinate only: the roll row of K0
    /// holds gravity alone.
    fn system_lean_row(&self) -> DVector<f64> {
        super::lean_row_from_gravity(&self.k0, STATES.len())
    }

    fn coefficient_matrices(&self) -> Vec<(&'static str, DMatrix<f64>)> {
        vec![
            ("M", self.m.clone()),
            ("C0", self.c0.clone()),
            ("C1", self.c1.clone()),
            ("K0", self.k0.clone()),
            ("K2", self.k2.clone()),
            ("E", self.e.clone()),
        ]
    }

    /// See [`ExtendedModel::mode_names_at`].
    fn mode_names(&self, speed: f64, eigenvalues: &[Complex64]) -> Result<Vec<&'static str>> {
        self.mode_names_at(speed, eigenvalues)
    }

    /// No-slip kinematics of the rear frame: r = (v delta + c delta') cos(lam) / w.
    fn yaw_rate_row(&self, speed: f64) -> Result<nalgebra::DVector<f64>> {
        self.check_speed(speed)?;
        let p = &self.rear_frame;
        let scale = p.lam.cos() / p.w;
        let mut row = nalgebra::DVector::zeros(STATES.len());
        row[2] = speed * scale;
        row[5] = p.c * scale;
        Ok(row)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::test_support::{rear_frame, subset_error};
    use crate::models::whipple::CanonicalMatrices;
    use crate::models::WhippleModel;
    use crate::stability::{critical_speeds, eigenvalues_at, SpeedSearch};
    #[test]
    fn locked_torso_is_exactly_the_whipple_model_of_the_merged_body() {
        // Locking the hinge (deleting the lean row and column) leaves the Whipple
        // equations of the merged rear body: an independent check of the symbolic
        // derivation against the hand-written Meijaard (2007) expressions.
        let model = ExtendedModel::benchmark_with_rider();
        let w = CanonicalMatrices::from_parameters(&model.merged());
        let g = model.rear_frame().g;
        let idx = [0, 2];
        for (i, &a) in idx.iter().enumerate() {
            for (j, &b) in idx.iter().enumerate() {
                assert!((model.m[(a, b)] - w.m[(i, j)]).abs() < 1e-12);
                assert!((model.c1[(a, b)] - w.c1[(i, j)]).abs() < 1e-12);
                assert!((model.k0[(a, b)] - g * w.k0[(i, j)]).abs() < 1e-11);
                assert!((model.k2[(a, b)] - w.k2[(i, j)]).abs() < 1e-12);
                assert!(model.c0[(a, b)].abs() < 1e-12);
            }
        }
        // The merged body of the default split is the benchmark's.
        let bench = WhippleParameters::benchmark();
        for (a, b) in model.merged().to_array().iter().zip(bench.to_array()) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn stiff_hinge_converges_to_the_whipple_benchmark() {
        let bench = WhippleModel::benchmark();
        for speed in [0.0, 2.0, 4.0, 6.0] {
            let want = eigenvalues_at(&bench, speed).expect("eig");
            let mut previous = f64::INFINITY;
            for exponent in 3..=9 {
                let torso = TorsoParameters {
                    stiffness: 10f64.powi(exponent),
                    ..TorsoParameters::default_rider()
                };
                let model = ExtendedModel::new(rear_frame(), torso).expect("model");
                let got = eigenvalues_at(&model, speed).expect("eig");
                let error = subset_error(&want, &got);
                // Monotone down to the rounding floor of eigenvalues next to a pair
                // of magnitude sqrt(k / I).
                assert!(
                    error < previous || error < 1e-7,
                    "v {speed} k 1e{exponent}: {error} !< {previous}"
                );
                previous = error;
                // The extra torso pair runs off along the imaginary axis.
                let top = got.iter().map(|z| z.im.abs()).fold(0.0, f64::max);
                assert!(top > 0.9 * (10f64.powi(exponent) / 4.7).sqrt(), "{top}");
            }
            assert!(previous < 1e-5, "v {speed}: {previous}");
        }
    }

    #[test]
    fn massless_torso_leaves_the_rear_frame_and_a_decoupled_hinge() {
        let rear = rear_frame();
        let whipple = WhippleModel::new(rear).expect("whipple");
        let base = TorsoParameters::default_rider();
        for speed in [0.0, 3.0, 6.0] {
            let want = eigenvalues_at(&whipple, speed).expect("eig");
            let mut previous = f64::INFINITY;
            for exponent in 1..=6 {
                let scale = 10f64.powi(-exponent);
                let torso = TorsoParameters {
                    mass: base.mass * scale,
                    i_xx: base.i_xx * scale,
                    i_xz: base.i_xz * scale,
                    i_zz: base.i_zz * scale,
                    ..base
                };
                let model = ExtendedModel::new(rear, torso).expect("model");
                let got = eigenvalues_at(&model, speed).expect("eig");
                let error = subset_error(&want, &got);
                assert!(error < previous, "v {speed} 1e-{exponent}: {error}");
                previous = error;
                // The decoupled hinge I θ'' + c θ' + k θ = 0 has a slow root -k/c
                // and a fast one -c/I once strongly overdamped, I k / c² << 1.
                if torso.i_xx * base.stiffness / base.damping.powi(2) < 1e-2 {
                    let slow = -base.stiffness / base.damping;
                    assert!(got.iter().any(|z| (z - slow).norm() < 0.5), "{got:?}");
                }
            }
            assert!(previous < 1e-4, "{previous}");
        }
    }

    #[test]
    fn free_torso_is_an_unstable_pendulum_at_every_speed() {
        let torso = TorsoParameters {
            stiffness: 0.0,
            damping: 0.0,
            ..TorsoParameters::default_rider()
        };
        let model = ExtendedModel::new(rear_frame(), torso).expect("model");
        for i in 0..=20 {
            let speed = 0.5 * i as f64;
            let values = eigenvalues_at(&model, speed).expect("eig");
            let names = model.mode_names_at(speed, &values).expect("names");
            let unstable_lean = values
                .iter()
                .zip(&names)
                .any(|(z, &n)| n == "lean" && z.im == 0.0 && z.re > 1.0);
            assert!(unstable_lean, "v {speed}: {values:?} {names:?}");
        }
    }

    #[test]
    fn default_lean_mode_is_stable_and_a_lighter_damper_makes_it_oscillate() {
        let model = ExtendedModel::benchmark_with_rider();
        let light = ExtendedModel::new(
            rear_frame(),
            TorsoParameters {
                damping: 10.0,
                ..TorsoParameters::default_rider()
            },
        )
        .expect("model");
        for i in 0..=20 {
            let speed = 0.5 * i as f64;
            for (m, oscillatory) in [(&model, false), (&light, true)] {
                let values = eigenvalues_at(m, speed).expect("eig");
                let names = m.mode_names(speed, &values).expect("names");
                let lean: Vec<_> = values
                    .iter()
                    .zip(&names)
                    .filter(|(_, &n)| n == "lean")
                    .map(|(z, _)| *z)
                    .collect();
                assert_eq!(lean.len(), 2, "{names:?}");
                assert!(lean.iter().all(|z| z.re < 0.0), "v {speed}: {lean:?}");
                if oscillatory {
                    assert!(lean[0].im.abs() > 3.0, "v {speed}: {lean:?}");
                }
            }
        }
    }

    #[test]
    fn yaw_rate_row_follows_from_the_front_wheel_geometry() {
        // Against the no-slip yaw rate of the 3-D wheel geometry (test_support): the
        // torso's lean and lean rate take no part, the rear frame's roll and steer
        // enter as in the Whipple bicycle.
        let model = ExtendedModel::benchmark_with_rider();
        let p = rear_frame();
        for speed in [0.0, 3.0, 7.5] {
            let row = model.yaw_rate_row(speed).expect("row");
            let x = [0.1, -0.2, 0.03, 0.4, 0.5, -0.6];
            let whipple_states = [x[0], x[2], x[3], x[5]];
            let want = crate::models::test_support::geometric_yaw_rate(&p, speed, whipple_states);
            let got = row.dot(&nalgebra::DVector::from_column_slice(&x));
            assert!((got - want).abs() < 1e-8, "v {speed}: {got} {want}");
            assert!((model.kinematic_yaw_rate(speed, x[2], x[5]) - want).abs() < 1e-8);
            assert_eq!((row[1], row[4]), (0.0, 0.0));
        }
    }

    #[test]
    fn names_cover_every_mode_and_the_critical_speeds_are_found() {
        let model = ExtendedModel::benchmark_with_rider();
        let values = eigenvalues_at(&model, 6.0).expect("eig");
        let mut names = model.mode_names(6.0, &values).expect("names");
        names.sort_unstable();
        assert_eq!(
            names,
            ["capsize", "caster", "lean", "lean", "weave", "weave"]
        );
        let speeds = critical_speeds(&model, &SpeedSearch::default()).expect("speeds");
        let (weave, capsize) = (
            speeds.weave.expect("weave"),
            speeds.capsize.expect("capsize"),
        );
        assert!(weave > 3.5 && weave < 5.0 && capsize > 5.0 && capsize < 7.0);
    }

    #[test]
    fn steer_torque_reaction_sets_the_lean_entry_of_its_column() {
        let rear = rear_frame();
        let torso = TorsoParameters::default_rider();
        let on_torso = ExtendedModel::new(rear, torso).expect("model");
        let on_frame = ExtendedModel::with_steer_reaction(rear, torso, SteerReaction::RearFrame)
            .expect("model");
        let lam = rear.lam;
        // Lean torque: on the torso, reacted on the rear frame.
        for m in [&on_torso, &on_frame] {
            assert_eq!(m.e.column(0).as_slice(), &[0.0, 1.0, 0.0]);
            assert_eq!(m.e[(2, 1)], 1.0);
            assert_eq!(m.e[(0, 1)], 0.0);
        }
        // The torso takes the reaction about the hinge axis: -sin(lam) of the torque.
        assert!((on_torso.e[(1, 1)] + lam.sin()).abs() < 1e-15);
        assert_eq!(on_frame.e[(1, 1)], 0.0);
        assert_eq!(on_torso.m, on_frame.m);
    }

    #[test]
    fn bad_input_is_rejected() {
        let torso = TorsoParameters {
            mass: -1.0,
            ..TorsoParameters::default_rider()
        };
        let message = ExtendedModel::new(rear_frame(), torso)
            .expect_err("invalid")
            .to_string();
        assert!(message.contains("torso.mass"), "{message}");
        let model = ExtendedModel::benchmark_with_rider();
        assert!(model.state_space(f64::NAN).is_err());
    }
}
