//! The detailed model without the torso degree of freedom (docs/models.rst): the
//! bodies of the Whipple model (rear wheel, rear body B with any rider rigid on it,
//! front frame, front wheel) on laterally slipping tyres with first-order lag, the
//! tyre law and contact treatment of the detailed model
//! ([`super::detailed::DetailedModel`]):
//!
//! (sigma / v) F' + F = Fz (C_alpha alpha + C_gamma gamma),
//!
//! with slip angle alpha = -(lateral slip velocity of the contact) / v, camber gamma
//! (the wheel's lean, right positive) and the static vertical loads Fz. The rear
//! body moves laterally (velocity u of the rear contact point) and yaws (rate r)
//! freely; the wheels roll without longitudinal slip, the front wheel stays on the
//! ground. It is the riding plant of a parameter set that carries no rider to split
//! a torso off (a bare bicycle), derived as its own model: the full detailed model
//! with a massless torso would have a singular mass matrix.
//!
//! There is no hinge, so the lateral disturbance force acts horizontally at the rear
//! body's centre of mass (xB, zB): for a rear body that carries a rigid rider (the
//! benchmark's, at 0.3 m, 0.9 m high) that is the rider's seat region, 3 cm from the
//! default hinge point where the detailed model applies it. The steer torque is
//! reacted on the rear body.
//!
//! Mx x' = (A0 + v A1 + v^2 A2) x + B f,
//! x = [u, r, roll, roll rate, steer, steer rate, F_rear, F_front],
//! f = [steer torque, lateral force].
//!
//! The matrices are generated from the symbolic derivation in
//! `derivation/derive_models.py`.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use super::extended::to_dmatrix;
use super::generated::detailed_no_torso_matrices::{
    detailed_no_torso_coefficients, DetailedNoTorsoCoefficients,
};
use super::slipping::{check_slipping_speed, lean_row_by_name, SlipMatrices};
use super::tyres::TyreParameters;
use super::whipple::WhippleModel;
use super::{LinearModel, StateSpace};
use crate::error::Result;
use crate::params::WhippleParameters;

const STATES: [&str; 8] = [
    "lateral_velocity",
    "yaw_rate",
    "roll",
    "roll_rate",
    "steer",
    "steer_rate",
    "rear_lateral_force",
    "front_lateral_force",
];
const INPUTS: [&str; 2] = ["steer_torque", "lateral_force"];

/// Rows and columns of the generalised accelerations in the state: the mass matrix
/// of the mechanical part is Mx restricted to these.
const MECHANICAL: [usize; 4] = [0, 1, 3, 5];

/// The detailed model without a torso, inputs [steer torque, lateral force].
#[derive(Debug, Clone, PartialEq)]
pub struct DetailedNoTorsoModel {
    tyres: TyreParameters,
    /// The same bicycle on no-slip wheels: the limit of stiff tyres, the reference
    /// for naming the modes, and the rider's internal model.
    rigid: WhippleModel,
    matrices: SlipMatrices,
}

impl DetailedNoTorsoModel {
    /// Builds the model of the bicycle `parameters` (rear body B as it is, rider
    /// included if it carries one) on `tyres`.
    pub fn new(parameters: WhippleParameters, tyres: TyreParameters) -> Result<Self> {
        tyres.validate()?;
        let rigid = WhippleModel::new(parameters)?;
        let DetailedNoTorsoCoefficients {
            mx,
            a0,
            a1,
            a2,
            b,
            v0,
            v1,
        } = detailed_no_torso_coefficients(&parameters, &tyres);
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
        Ok(DetailedNoTorsoModel {
            tyres,
            rigid,
            matrices,
        })
    }

    /// The benchmark bicycle (rider rigid on the rear body) on the default tyres.
    pub fn benchmark() -> Self {
        Self::new(WhippleParameters::benchmark(), TyreParameters::default())
            .expect("the benchmark bicycle on default tyres is valid (tested)") // ok: constant input
    }

    /// The bicycle's benchmark parameters.
    pub fn parameters(&self) -> &WhippleParameters {
        self.rigid.parameters()
    }

    /// The tyres.
    pub fn tyres(&self) -> &TyreParameters {
        &self.tyres
    }

    /// The same bicycle on wheels that do not slip.
    pub fn rigid(&self) -> &WhippleModel {
        &self.rigid
    }

    /// Static vertical loads [rear, front] [N].
    pub fn static_loads(&self) -> [f64; 2] {
        let p = self.rigid.parameters();
        let front = p.g * (p.m_b * p.x_b + p.m_h * p.x_h + p.m_f * p.w) / p.w;
        let total = p.g * (p.m_r + p.m_b + p.m_h + p.m_f);
        [total - front, front]
    }

    /// Lateral slip velocities [rear, front] [m/s] of the contacts as rows acting on
    /// the state, at a speed [m/s]; the slip angle is minus this over the speed.
    pub fn slip_velocity_rows(&self, speed: f64) -> DMatrix<f64> {
        self.matrices.slip_velocity_rows(speed)
    }

    /// Names the modes of the eigenvalues at `speed`: the four modes of the no-slip
    /// (Whipple) model at that speed take the four eigenvalues nearest to them in
    /// total (the assignment with the least sum of distances) and their names
    /// (weave, capsize, caster); the four left over are the fast tyre modes,
    /// "tyre". (Taking the nearest one mode at a time would, on a light bicycle at
    /// 10 m/s, give the caster name to the capsize root: the slipping caster root
    /// lies far below the no-slip one.)
    pub fn mode_names_at(
        &self,
        speed: f64,
        eigenvalues: &[Complex64],
    ) -> Result<Vec<&'static str>> {
        let rigid_values = super::eigenvalues_at(&self.rigid, speed)?;
        let rigid_names = self.rigid.mode_names(speed, &rigid_values)?;
        let mut best = (f64::INFINITY, Vec::new());
        assign(&rigid_values, eigenvalues, &mut Vec::new(), 0.0, &mut best);
        let mut names = vec!["tyre"; eigenvalues.len()];
        for (&k, &name) in best.1.iter().zip(&rigid_names) {
            names[k] = name;
        }
        Ok(names)
    }
}

/// The injective map of `rigid` onto `values` with the least sum of distances, by
/// exhaustive search (4 of 8 here: 1680 maps), into `best` as (sum, indices).
fn assign(
    rigid: &[Complex64],
    values: &[Complex64],
    chosen: &mut Vec<usize>,
    cost: f64,
    best: &mut (f64, Vec<usize>),
) {
    // Partial maps already as costly as the best are pruned; with NaN distances
    // nothing compares and the first complete map is kept.
    if !best.1.is_empty() && cost >= best.0 {
        return;
    }
    let Some(z) = rigid.get(chosen.len()) else {
        if best.1.is_empty() || cost < best.0 {
            *best = (cost, chosen.clone());
        }
        return;
    };
    for k in 0..values.len() {
        if !chosen.contains(&k) {
            chosen.push(k);
            assign(rigid, values, chosen, cost + (values[k] - z).norm(), best);
            chosen.pop();
        }
    }
}

impl LinearModel for DetailedNoTorsoModel {
    fn name(&self) -> &'static str {
        "detailed_no_torso"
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

    /// The bicycle itself: there is no torso to lock.
    fn whipple_reduction(&self) -> WhippleParameters {
        *self.rigid.parameters()
    }

    /// The Whipple model's row, placed by state name: the tyre states and the
    /// lateral motion carry no gravitational moment.
    fn system_lean_row(&self) -> DVector<f64> {
        lean_row_by_name(&self.rigid, &STATES)
    }

    fn coefficient_matrices(&self) -> Vec<(&'static str, DMatrix<f64>)> {
        self.matrices.by_name()
    }

    /// See [`DetailedNoTorsoModel::mode_names_at`].
    fn mode_names(&self, speed: f64, eigenvalues: &[Complex64]) -> Result<Vec<&'static str>> {
        self.mode_names_at(speed, eigenvalues)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::test_support::{geometric_yaw_rate, subset_error};
    use crate::models::tyres::Tyre;
    use crate::stability::{critical_speeds, eigenvalues_at, SpeedSearch};

    /// Tyres with cornering stiffness `ca` and relaxation length shrinking as 1/ca,
    /// camber stiffness held (as in the detailed model's tests: the stiff tyre then
    /// forces the slip angle to zero).
    fn stiff_tyres(ca: f64) -> TyreParameters {
        TyreParameters::both(Tyre {
            cornering_stiffness: ca,
            camber_stiffness: 0.57,
            relaxation_length: 0.175 * 11.5 / ca,
        })
    }

    /// A bare bicycle: the benchmark's frame without its rider (rear body 22.5 kg
    /// with its centre of mass low and forward), as a second geometry.
    fn bare_bicycle() -> WhippleParameters {
        WhippleParameters {
            m_b: 22.5,
            x_b: 0.4,
            z_b: -0.6,
            i_bxx: 1.2,
            i_byy: 1.9,
            i_bzz: 0.9,
            i_bxz: 0.3,
            ..WhippleParameters::benchmark()
        }
    }

    #[test]
    fn loads_balance_the_weight() {
        let model = DetailedNoTorsoModel::benchmark();
        let [rear, front] = model.static_loads();
        let p = WhippleParameters::benchmark();
        let weight = p.g * (p.m_r + p.m_b + p.m_h + p.m_f);
        assert!((rear + front - weight).abs() < 1e-9);
        // Moment about the rear contact: g (85 * 0.3 + 4 * 0.9 + 3 * 1.02) / 1.02.
        let want = 9.81 * (85.0 * 0.3 + 4.0 * 0.9 + 3.0 * 1.02) / 1.02;
        assert!((front - want).abs() < 1e-9, "{front} {want}");
    }

    #[test]
    fn stiff_tyres_converge_to_the_whipple_model() {
        for p in [WhippleParameters::benchmark(), bare_bicycle()] {
            let rigid = WhippleModel::new(p).expect("whipple");
            for speed in [2.0, 4.0, 6.0] {
                let want = eigenvalues_at(&rigid, speed).expect("eig");
                let mut previous = f64::INFINITY;
                for exponent in 2..=6 {
                    let model = DetailedNoTorsoModel::new(p, stiff_tyres(10f64.powi(exponent)))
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
    }

    #[test]
    fn stiff_tyres_give_the_kinematic_yaw_rate() {
        // The weave eigenvector's yaw rate against the no-slip yaw rate of the 3-D
        // wheel geometry (test_support), which is (v delta + c delta') cos(lam) / w.
        let p = WhippleParameters::benchmark();
        let speed = 5.0;
        let mut previous = f64::INFINITY;
        for exponent in 2..=6 {
            let model =
                DetailedNoTorsoModel::new(p, stiff_tyres(10f64.powi(exponent))).expect("model");
            let a = model.state_space(speed).expect("ss").a;
            let e = crate::eigen::eigen(&a).expect("eigen");
            let names = model.mode_names_at(speed, &e.values).expect("names");
            let k = names.iter().position(|&n| n == "weave").expect("weave");
            let x = e.right.column(k);
            // The geometric yaw rate is linear in the states: apply it to the real
            // and imaginary parts separately.
            let part = |f: fn(&Complex64) -> f64| {
                geometric_yaw_rate(&p, speed, [f(&x[2]), f(&x[4]), f(&x[3]), f(&x[5])])
            };
            let kinematic = Complex64::new(part(|z| z.re), part(|z| z.im));
            let error = (x[1] - kinematic).norm() / x[4].norm();
            assert!(error < previous, "Ca 1e{exponent}: {error}");
            previous = error;
        }
        assert!(previous < 1e-3, "{previous}");
    }

    #[test]
    fn default_modes_are_named_with_tyre_modes() {
        let model = DetailedNoTorsoModel::benchmark();
        for speed in [1.0, 2.0, 4.0, 6.0, 8.0] {
            let values = eigenvalues_at(&model, speed).expect("eig");
            let names = model.mode_names(speed, &values).expect("names");
            let count = |n: &str| names.iter().filter(|&&m| m == n).count();
            assert_eq!(count("tyre"), 4, "v {speed}: {names:?}");
            assert_eq!(count("weave"), 2, "v {speed}: {names:?}");
            assert_eq!(count("lean"), 0, "v {speed}: {names:?}");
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
        // The tyres move the benchmark's weave (4.29 m/s) and capsize (6.02 m/s)
        // speeds by little.
        let weave = speeds.weave.expect("weave");
        let capsize = speeds.capsize.expect("capsize");
        assert!((weave - 4.292).abs() < 0.2, "{weave}");
        assert!((capsize - 6.024).abs() < 0.2, "{capsize}");
    }

    #[test]
    fn a_light_bicycle_keeps_its_capsize_name_at_speed() {
        // A bare bicycle at speed: the slipping caster root lies far below the
        // no-slip one, and taking the nearest root one mode at a time gave the
        // capsize name to a tyre root at 12 m/s.
        let model =
            DetailedNoTorsoModel::new(bare_bicycle(), TyreParameters::default()).expect("model");
        for speed in [6.0, 8.0, 10.0, 12.0] {
            let values = eigenvalues_at(&model, speed).expect("eig");
            let names = model.mode_names(speed, &values).expect("names");
            let rigid = eigenvalues_at(model.rigid(), speed).expect("eig");
            let rigid_names = model.rigid().mode_names(speed, &rigid).expect("names");
            for name in ["capsize", "caster"] {
                let want = rigid[rigid_names.iter().position(|&n| n == name).expect("rigid")];
                let got = values[names.iter().position(|&n| n == name).expect(name)];
                assert!(got.im == 0.0, "v {speed}: {name} {got}");
                // Same side of the imaginary axis, and the capsize root within 0.1/s.
                assert_eq!(
                    got.re < 0.0,
                    want.re < 0.0,
                    "v {speed}: {name} {got} {want}"
                );
                if name == "capsize" {
                    assert!((got - want).norm() < 0.1, "v {speed}: {got} {want}");
                }
            }
        }
    }

    #[test]
    fn the_lean_row_and_reduction_are_the_whipple_models() {
        let model = DetailedNoTorsoModel::benchmark();
        let whipple = WhippleModel::benchmark();
        assert_eq!(model.whipple_reduction(), *whipple.parameters());
        let row = model.system_lean_row();
        let w = whipple.system_lean_row();
        assert_eq!(row.len(), 8);
        assert_eq!((row[2], row[4]), (w[0], w[1]));
        assert_eq!(row.iter().filter(|x| **x != 0.0).count(), 2);
    }

    #[test]
    fn the_disturbance_acts_at_the_rear_bodys_centre_of_mass() {
        // A force at (xB, zB) on B: its work on a virtual roll is F (-zB) (a roll
        // rate moves the point rightward by -zB times it, z down) and on a virtual
        // lateral displacement and yaw of the rear frame F and F xB. The generalised
        // forces of a unit lateral_force must be those of the same point force on
        // the Whipple bodies' Mx-weighted accelerations: compare the B column with
        // the one of the benchmark's rear body moved (xB, zB) -> force point.
        let p = WhippleParameters::benchmark();
        let model = DetailedNoTorsoModel::new(p, TyreParameters::default()).expect("model");
        let b = &model
            .coefficient_matrices()
            .into_iter()
            .find(|(name, _)| *name == "B")
            .expect("B")
            .1;
        // Rows of the lateral, yaw and roll equations (x order: u, r, phi, phi').
        assert!((b[(0, 1)] - 1.0).abs() < 1e-12, "{}", b[(0, 1)]);
        assert!((b[(1, 1)] - p.x_b).abs() < 1e-12, "{}", b[(1, 1)]);
        assert!((b[(3, 1)] + p.z_b).abs() < 1e-12, "{}", b[(3, 1)]);
        // The steer equation gets nothing from a force on the rear body, and the
        // steer torque nothing in the lateral and yaw equations.
        assert_eq!(b[(5, 1)], 0.0);
        assert_eq!((b[(0, 0)], b[(1, 0)]), (0.0, 0.0));
    }

    #[test]
    fn bad_input_is_rejected() {
        let model = DetailedNoTorsoModel::benchmark();
        for speed in [0.0, -1.0, f64::NAN] {
            let message = model.state_space(speed).expect_err("bad speed").to_string();
            assert!(message.contains("1/v"), "{message}");
        }
        let bad = WhippleParameters {
            m_b: -1.0,
            ..WhippleParameters::benchmark()
        };
        assert!(DetailedNoTorsoModel::new(bad, TyreParameters::default()).is_err());
        let tyres = TyreParameters::both(Tyre {
            cornering_stiffness: -1.0,
            ..Tyre::default()
        });
        let message = DetailedNoTorsoModel::new(WhippleParameters::benchmark(), tyres)
            .expect_err("bad tyre")
            .to_string();
        assert!(message.contains("cornering_stiffness"), "{message}");
    }

    #[test]
    fn yaw_rate_and_lateral_velocity_rows_are_the_states() {
        let model = DetailedNoTorsoModel::benchmark();
        let r = model.yaw_rate_row(4.0).expect("row");
        let u = model.lateral_velocity_row();
        assert_eq!((r[1], r.sum()), (1.0, 1.0));
        assert_eq!((u[0], u.sum()), (1.0, 1.0));
    }
}
