//! The crossover rider's loop plant and its loops.
//!
//! The plant is a linear model at speed v with the neuromuscular low pass on the
//! rider's channel and the heading ψ and lateral position y of the rear contact
//! appended ([`crate::closed_loop::augment`]): z = [x_m, T, T', ψ, y],
//! z' = A z + b u + D f, u the rider's command U_nm, f the model's lateral force
//! (if it has one). Five outputs, innermost first: s = [δ, φ̇, φ, ψ, y_Q], with
//! the front contact's lateral position linearised,
//!
//! ```text
//! y_Q = y + w ψ − c cos λ δ
//! ```
//!
//! (HumanControl's output 18 of `whipple_pull_force_abcd` evaluated for the
//! benchmark: y_P + 1.02 ψ − 0.0760845 δ, no roll term: the bicycle rolls about
//! the line through both contacts).
//!
//! The loops, each one's command the next inner one's reference,
//! c_{j−1} = k_j (c_j − s_j), give u = P_j c_j − Σ_{l ≤ j} P_l s_l with
//! P_l = k_0 k_1 … k_l over the active loops (the δ loop is absent with roll
//! input). With loops 0..=j closed the state matrix is A − b Σ P_l C_l, and the
//! transfer function from c_j to output i is P_j H_i / (1 + Σ_{l ≤ j} P_l H_l),
//! H_l = C_l (sI − A)⁻¹ b the open plant's: the design evaluates the open plant's
//! responses once and closes the loops on them.

use crate::closed_loop::crossover::FrontContact;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use super::properties::{ControlInput, CrossoverGains, CrossoverProperties};
use crate::closed_loop::augment::{augment, input_column, Augmentation, Neuromuscular};
use crate::error::{fmt_value, Error, Result};
use crate::models::LinearModel;

/// The loops by name, innermost first (the order of [`CrossoverGains::NAMES`]).
pub const LOOP_NAMES: [&str; 5] = CrossoverGains::NAMES;
/// The loops' fed-back outputs, innermost first.
pub const OUTPUT_NAMES: [&str; 5] = [
    "steer",
    "roll_rate",
    "roll",
    "heading",
    "front_lateral_position",
];
/// Loops of the steer-torque rider.
pub const STEER_LOOPS: [usize; 5] = [0, 1, 2, 3, 4];
/// Loops of the roll-torque rider (no δ loop).
pub const ROLL_LOOPS: [usize; 4] = [1, 2, 3, 4];

/// The loop plant of one model at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopPlant {
    /// Forward speed [m/s].
    pub speed: f64,
    /// The rider's channel.
    pub input: ControlInput,
    /// The model input the rider's channel drives.
    pub input_name: &'static str,
    /// System matrix of z = [x_m, T, T', ψ, y].
    pub a: DMatrix<f64>,
    /// Column of the rider's command U_nm (into T').
    pub b: DVector<f64>,
    /// Columns of the model's lateral force (none if it has no such input).
    pub d: DMatrix<f64>,
    /// Output rows [δ, φ̇, φ, ψ, y_Q] over z.
    pub c: [DVector<f64>; 5],
    /// State names.
    pub state_names: Vec<String>,
    /// Names of the columns of `d`.
    pub disturbance_names: Vec<String>,
    /// Number of the model's states plus the low pass's two (the block the roll
    /// loop's stability is judged on: ψ and y do not feed back into it).
    pub n_dynamic: usize,
}

fn one_hot(n: usize, index: usize) -> DVector<f64> {
    DVector::from_fn(n, |i, _| if i == index { 1.0 } else { 0.0 })
}

fn state(model: &dyn LinearModel, name: &str) -> Result<usize> {
    model.state_index(name).ok_or_else(|| {
        Error::argument(
            "plant",
            model.name(),
            &format!("has no state '{name}', which the crossover rider feeds back"),
        )
    })
}

impl LoopPlant {
    /// The loop plant of `model` at `speed` with the rider's channel and
    /// neuromuscular low pass from `p`.
    pub fn new(model: &dyn LinearModel, speed: f64, p: &CrossoverProperties) -> Result<LoopPlant> {
        if !(speed > 0.0 && speed.is_finite()) {
            return Err(Error::InvalidSpeed {
                value: speed,
                reason: "must be positive and finite for the crossover rider".into(),
            });
        }
        model.check_speed(speed)?;
        let input_name = p
            .input
            .model_inputs()
            .iter()
            .copied()
            .find(|name| model.input_index(name).is_some())
            .ok_or_else(|| {
                Error::argument(
                    "input",
                    format!("'{}'", p.input.name()),
                    &format!(
                        "needs a {} input, which the {} model lacks (inputs: {})",
                        p.input.model_inputs().join(" or "),
                        model.name(),
                        model.input_names().join(", ")
                    ),
                )
            })?;
        let column = input_column(model, input_name, "input", "plant")?;
        let direct: Vec<usize> = model.input_index("lateral_force").into_iter().collect();
        let aug = augment(
            model,
            speed,
            &[column],
            &direct,
            &["torque".to_string()],
            &Augmentation {
                path_errors: false,
                neuromuscular: Some(Neuromuscular {
                    frequency: p.neuromuscular_frequency,
                    damping: p.neuromuscular_damping,
                }),
                heading: true,
                lateral_position: true,
            },
        )?;
        let n = aug.n_states();
        let (psi, y) = match (aug.heading_index, aug.lateral_index) {
            (Some(psi), Some(y)) => (psi, y),
            _ => return Err(Error::Numerical("augmentation lost ψ or y".into())),
        };
        let steer = aug.model_offset + state(model, "steer")?;
        let roll_rate = aug.model_offset + state(model, "roll_rate")?;
        let roll = aug.model_offset + state(model, "roll")?;
        let bicycle = model.whipple_reduction();
        let contact = FrontContact::of(&bicycle);
        let mut front = one_hot(n, y);
        front[psi] = contact.wheelbase;
        front[steer] = contact.steer_offset;
        let b = aug.b.column(0).into_owned();
        Ok(LoopPlant {
            speed,
            input: p.input,
            input_name,
            a: aug.a,
            b,
            d: aug.d,
            c: [
                one_hot(n, steer),
                one_hot(n, roll_rate),
                one_hot(n, roll),
                one_hot(n, psi),
                front,
            ],
            state_names: aug.state_names,
            disturbance_names: direct
                .iter()
                .map(|&i| model.input_names()[i].to_string())
                .collect(),
            n_dynamic: psi,
        })
    }

    /// The active loops, innermost first.
    pub fn loops(&self) -> &'static [usize] {
        match self.input {
            ControlInput::Steer => &STEER_LOOPS,
            ControlInput::Roll => &ROLL_LOOPS,
        }
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }

    /// P_l = product of the active loops' gains up to loop l (0 for the
    /// inactive δ loop of the roll rider).
    pub fn products(&self, gains: &[f64; 5]) -> [f64; 5] {
        let mut out = [0.0; 5];
        let mut running = 1.0;
        for &l in self.loops() {
            running *= gains[l];
            out[l] = running;
        }
        out
    }

    /// The feedback row Σ_{l ≤ upto} P_l C_l (u = P_upto c_upto − row · z).
    pub fn feedback_row(&self, gains: &[f64; 5], upto: usize) -> DVector<f64> {
        let p = self.products(gains);
        let mut row = DVector::zeros(self.n_states());
        for &l in self.loops().iter().filter(|&&l| l <= upto) {
            row.axpy(p[l], &self.c[l], 1.0);
        }
        row
    }

    /// The state matrix with loops up to `upto` closed.
    pub fn closed_matrix(&self, gains: &[f64; 5], upto: usize) -> DMatrix<f64> {
        &self.a - &self.b * self.feedback_row(gains, upto).transpose()
    }

    /// Whether the closed loop up to loop `upto` (roll or outer) is
    /// asymptotically stable, judged on the states that feed back: without the
    /// heading loop ψ and y are open integrators outside the loop, without the
    /// lateral loop y is.
    pub fn closed_stable(&self, gains: &[f64; 5], upto: usize) -> Result<bool> {
        let a = self.closed_matrix(gains, upto);
        let size = match upto {
            0..=2 => self.n_dynamic,
            3 => self.n_dynamic + 1,
            _ => self.n_states(),
        };
        let block = a.view((0, 0), (size, size)).into_owned();
        let values = crate::eigen::eigenvalues(&block)?;
        Ok(values.iter().all(|z| z.re < 0.0))
    }
}

/// The open plant's responses H_l(jω) from u to the five outputs, with their
/// first and second derivatives with respect to ln ω, from a Hessenberg form
/// A = Q H Qᵀ: each frequency costs O(n²).
#[derive(Debug, Clone)]
pub struct Responses {
    n: usize,
    h: Vec<f64>,
    qb: Vec<f64>,
    cq: [Vec<f64>; 5],
}

/// H_l, dH_l/d ln ω and d²H_l/d ln ω² of the five outputs at one frequency.
pub type ResponseAt = [[Complex64; 3]; 5];

impl Responses {
    /// Prepares the responses of `plant`.
    pub fn new(plant: &LoopPlant) -> Responses {
        let n = plant.n_states();
        let hess = nalgebra::linalg::Hessenberg::new(plant.a.clone());
        let (q, h) = hess.unpack();
        let qb = q.transpose() * &plant.b;
        let cq = std::array::from_fn(|l| (q.transpose() * &plant.c[l]).iter().copied().collect());
        Responses {
            n,
            h: (0..n * n).map(|k| h[(k / n, k % n)]).collect(),
            qb: qb.iter().copied().collect(),
            cq,
        }
    }

    /// The responses at ω [rad/s]; an error at a pole on the imaginary axis.
    pub fn at(&self, omega: f64) -> Result<ResponseAt> {
        let n = self.n;
        let s = Complex64::new(0.0, omega);
        // M = sI − H, upper Hessenberg, eliminated by rows with adjacent pivoting.
        let mut m: Vec<Complex64> = self.h.iter().map(|&x| Complex64::new(-x, 0.0)).collect();
        for i in 0..n {
            m[i * n + i] += s;
        }
        let mut swap = vec![false; n];
        let mut mult = vec![Complex64::new(0.0, 0.0); n];
        for k in 0..n.saturating_sub(1) {
            let (top, below) = (m[k * n + k], m[(k + 1) * n + k]);
            if below.norm() > top.norm() {
                swap[k] = true;
                for j in k..n {
                    m.swap(k * n + j, (k + 1) * n + j);
                }
            }
            let pivot = m[k * n + k];
            if pivot.norm() == 0.0 {
                continue;
            }
            let l = m[(k + 1) * n + k] / pivot;
            mult[k] = l;
            for j in k..n {
                let upper = m[k * n + j];
                m[(k + 1) * n + j] -= l * upper;
            }
        }
        let scale = self
            .h
            .iter()
            .fold(0.0f64, |acc, x| acc.max(x.abs()))
            .max(omega.abs());
        for i in 0..n {
            let pivot = m[i * n + i].norm();
            if pivot.is_nan() || pivot <= 1e-14 * scale {
                return Err(Error::Numerical(format!(
                    "the loop plant has a pole at {} rad/s on the imaginary axis",
                    fmt_value(omega)
                )));
            }
        }
        let solve = |rhs: &[Complex64]| -> Vec<Complex64> {
            let mut x = rhs.to_vec();
            for k in 0..n.saturating_sub(1) {
                if swap[k] {
                    x.swap(k, k + 1);
                }
                let upper = x[k];
                x[k + 1] -= mult[k] * upper;
            }
            for i in (0..n).rev() {
                let mut acc = x[i];
                for j in i + 1..n {
                    acc -= m[i * n + j] * x[j];
                }
                x[i] = acc / m[i * n + i];
            }
            x
        };
        let b: Vec<Complex64> = self.qb.iter().map(|&x| Complex64::new(x, 0.0)).collect();
        let x1 = solve(&b);
        let x2 = solve(&x1);
        let x3 = solve(&x2);
        let dot = |c: &[f64], x: &[Complex64]| -> Complex64 {
            c.iter().zip(x).map(|(&ci, &xi)| xi * ci).sum()
        };
        Ok(std::array::from_fn(|l| {
            let c = &self.cq[l];
            let h = dot(c, &x1);
            let first = -s * dot(c, &x2);
            let second = first + 2.0 * s * s * dot(c, &x3);
            [h, first, second]
        }))
    }
}

/// The closed loop T = s_j / c_j with loops up to `j` closed, and its first and
/// second derivatives with respect to ln ω, from the open plant's responses.
pub fn closed_response(
    plant: &LoopPlant,
    gains: &[f64; 5],
    j: usize,
    h: &ResponseAt,
) -> [Complex64; 3] {
    let p = plant.products(gains);
    let mut num = [Complex64::new(0.0, 0.0); 3];
    let mut den = [Complex64::new(0.0, 0.0); 3];
    den[0] = Complex64::new(1.0, 0.0);
    for k in 0..3 {
        num[k] = h[j][k] * p[j];
        for &l in plant.loops().iter().filter(|&&l| l <= j) {
            den[k] += h[l][k] * p[l];
        }
    }
    let t = num[0] / den[0];
    let dt = (num[1] - t * den[1]) / den[0];
    let ddt = (num[2] - dt * den[1] * 2.0 - t * den[2]) / den[0];
    [t, dt, ddt]
}

/// The open loop of loop `j` at unit gain, inner loops closed:
/// L_j = P_{j−1} H_j / (1 + Σ_{l < j} P_l H_l).
pub fn unit_open_response(
    plant: &LoopPlant,
    gains: &[f64; 5],
    j: usize,
    h: &ResponseAt,
) -> Complex64 {
    let mut unit = *gains;
    unit[j] = 1.0;
    let p = plant.products(&unit);
    let mut den = Complex64::new(1.0, 0.0);
    for &l in plant.loops().iter().filter(|&&l| l < j) {
        den += h[l][0] * p[l];
    }
    h[j][0] * p[j] / den
}

/// |T| and its first and second derivatives with respect to ln ω.
pub fn magnitude(t: &[Complex64; 3]) -> [f64; 3] {
    let m = t[0].norm();
    let dm = (t[0].conj() * t[1]).re / m;
    let ddm = (t[1].norm_sqr() + (t[0].conj() * t[2]).re - dm * dm) / m;
    [m, dm, ddm]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::test_support::front_contact;
    use crate::models::{DetailedModel, WhippleModel};
    use crate::params::WhippleParameters;

    #[test]
    fn the_front_contact_row_is_the_geometry_linearised() {
        // y_Q − y − w ψ from the 3-D knife-edge geometry, by central differences:
        // −c cos λ per radian of steer, nothing per radian of roll.
        let p = WhippleParameters::benchmark();
        let h = 1e-6;
        let steer = (front_contact(&p, h, 0.0).1 - front_contact(&p, -h, 0.0).1) / (2.0 * h);
        let roll = (front_contact(&p, 0.0, h).1 - front_contact(&p, 0.0, -h).1) / (2.0 * h);
        let plant = LoopPlant::new(
            &WhippleModel::benchmark(),
            5.0,
            &CrossoverProperties::default(),
        )
        .expect("plant");
        let row = &plant.c[4];
        assert!((row[1] - steer).abs() < 1e-9, "{} vs {steer}", row[1]);
        assert!(roll.abs() < 1e-9 && row[0] == 0.0, "{roll}");
        // HumanControl's output 18 for the benchmark: −0.076085 δ, 1.02 ψ.
        assert!((row[1] + 0.076085).abs() < 1e-6);
        assert_eq!(row[plant.n_dynamic], 1.02);
        assert_eq!(row[plant.n_dynamic + 1], 1.0);
    }

    #[test]
    fn hessenberg_responses_equal_dense_solves() {
        for model in [
            Box::new(WhippleModel::benchmark()) as Box<dyn LinearModel>,
            Box::new(DetailedModel::benchmark_with_rider()),
        ] {
            let plant =
                LoopPlant::new(&*model, 4.0, &CrossoverProperties::default()).expect("plant");
            let responses = Responses::new(&plant);
            let n = plant.n_states();
            for omega in [0.013, 0.7, 3.0, 29.0, 95.0] {
                let s = Complex64::new(0.0, omega);
                let m = DMatrix::from_fn(n, n, |i, j| {
                    let d = if i == j { s } else { Complex64::new(0.0, 0.0) };
                    d - plant.a[(i, j)]
                });
                let lu = m.lu();
                let b = plant.b.map(|x| Complex64::new(x, 0.0));
                let x1 = lu.solve(&b).expect("x1");
                let x2 = lu.solve(&x1).expect("x2");
                let x3 = lu.solve(&x2).expect("x3");
                let got = responses.at(omega).expect("response");
                // Both are rounding amplified by the condition of sI − A, which
                // grows as ‖A‖/ω² towards the heading and lateral integrators.
                let tol = 1e-12 * plant.a.norm() / omega.min(1.0).powi(2);
                for (l, got_l) in got.iter().enumerate() {
                    let c = plant.c[l].map(|x| Complex64::new(x, 0.0));
                    let h = c.dot(&x1);
                    let first = -s * c.dot(&x2);
                    let second = first + 2.0 * s * s * c.dot(&x3);
                    for (g, want) in got_l.iter().zip([h, first, second]) {
                        assert!(
                            (g - want).norm() <= tol * want.norm().max(1e-300),
                            "{} {omega} {l}: {g} vs {want}",
                            model.name()
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn models_without_the_channel_are_refused() {
        let p = CrossoverProperties {
            input: ControlInput::Roll,
            ..Default::default()
        };
        // The detailed model has a lean torque: the roll rider uses it.
        let plant =
            LoopPlant::new(&DetailedModel::benchmark_with_rider(), 5.0, &p).expect("lean torque");
        assert_eq!(plant.input_name, "lean_torque");
        let err = LoopPlant::new(&WhippleModel::benchmark(), -1.0, &p).expect_err("speed");
        assert!(err.to_string().starts_with("speed = -1 m/s"), "{err}");
    }
}
