//! Fixed-step integrators for the closed loop: a linear part z' = A z + B w with
//! the input w held constant over each step, plus quadratures X, Y whose rates
//! are a nonlinear function of the heading ψ and the lateral velocity u, both
//! linear in z (the ground-plane kinematics X' = v cos ψ − u sin ψ,
//! Y' = v sin ψ + u cos ψ).
//!
//! With the input held, one step of each method is itself a fixed linear map
//! z⁺ = Φ z + Γ w, and each stage state it evaluates the quadrature at is one
//! too, z_s = S_s z + T_s w. [`Stepper::new`] forms these maps once, so a step
//! costs one matrix–vector product plus, per stage, the two rows of S_s and T_s
//! that give ψ_s and u_s:
//!
//! * `rk4` — classical Runge–Kutta on (z, X, Y): stages z₁ = z, z₂ = z + h/2 k₁,
//!   z₃ = z + h/2 k₂, z₄ = z + h k₃ with k_i = A z_i + B w;
//!   z⁺ = z + h/6 (k₁ + 2k₂ + 2k₃ + k₄) and
//!   (X, Y) += h/6 (f(z₁) + 2 f(z₂) + 2 f(z₃) + f(z₄)); order 4. Explicit: a step
//!   beyond RK4's stability region for a stable mode of A is refused.
//! * `trapezoidal` — implicit trapezoidal rule (A-stable):
//!   (I − h/2 A) z⁺ = (I + h/2 A) z + h B w and (X, Y) += h/2 (f(z) + f(z⁺)). Order 2.
//! * `exact` — zero-order-hold discretisation of the linear part, z⁺ = Φ z + Γ w
//!   with Φ = e^{Ah}, Γ = ∫₀ʰ e^{As} ds B; (X, Y) by Simpson's rule on f(z),
//!   f(z(t + h/2)), f(z⁺) with the midpoint from the same discretisation at h/2.
//!   Exact for z, order 4 for X, Y.

use nalgebra::{Complex, DMatrix};

use crate::error::{Error, Result};
use crate::numerics::{discretise, small_sin_cos, SMALL_ANGLE};

/// The integration method of the plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// Classical fourth-order Runge–Kutta.
    Rk4,
    /// Implicit trapezoidal rule.
    Trapezoidal,
    /// Zero-order-hold discretisation of the linear part.
    Exact,
}

impl Integrator {
    /// Names as on the command line.
    pub const NAMES: [&'static str; 3] = ["rk4", "trapezoidal", "exact"];

    /// The integrator named `name` (`rk4`, `trapezoidal`, `exact`).
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "rk4" => Ok(Integrator::Rk4),
            "trapezoidal" => Ok(Integrator::Trapezoidal),
            "exact" => Ok(Integrator::Exact),
            _ => Err(Error::argument(
                "integrator",
                format!("'{name}'"),
                "must be one of rk4, trapezoidal, exact",
            )),
        }
    }

    /// The integrator's name.
    pub fn name(&self) -> &'static str {
        match self {
            Integrator::Rk4 => "rk4",
            Integrator::Trapezoidal => "trapezoidal",
            Integrator::Exact => "exact",
        }
    }
}

/// |R(z)| of RK4's stability function R(z) = 1 + z + z²/2 + z³/6 + z⁴/24.
fn rk4_amplification(z: Complex<f64>) -> f64 {
    let r = Complex::new(1.0, 0.0) + z * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)));
    r.norm()
}

/// The largest step h for which every stable eigenvalue λ of A (Re λ < 0) keeps
/// h λ inside RK4's stability region, |R(h λ)| ≤ 1; infinite when A has no
/// stable eigenvalue. Unstable and marginal modes grow under any integrator and
/// set no limit.
pub fn rk4_stable_step(a: &DMatrix<f64>) -> f64 {
    let mut limit = f64::INFINITY;
    for lambda in a.complex_eigenvalues().iter() {
        if lambda.re >= 0.0 || lambda.re.is_nan() {
            continue;
        }
        // |R(hλ)| < 1 for small h > 0 along a ray into the left half-plane
        // (R(z) ≈ e^z); find the first crossing of 1 by doubling then bisection.
        // The region reaches |z| < 2.9 on every ray, so 4 / |λ| brackets it.
        let (mut lo, mut hi) = (0.0, 4.0 / lambda.norm());
        if rk4_amplification(*lambda * hi) <= 1.0 {
            // Near the imaginary axis the region bulges out to |z| ≈ 2.83.
            continue;
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if rk4_amplification(*lambda * mid) <= 1.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        limit = limit.min(lo);
    }
    limit
}

/// sin and cos of the heading at the start of the next step, carried from step
/// to step by the angle-addition formulas so that most steps call no `sin_cos`;
/// recomputed every [`TRIG_REFRESH`] steps so that rounding cannot accumulate.
#[derive(Debug, Clone, Copy)]
pub struct HeadingTrig {
    heading: f64,
    sin: f64,
    cos: f64,
    age: u32,
}

impl Default for HeadingTrig {
    fn default() -> Self {
        HeadingTrig {
            heading: f64::NAN,
            sin: 0.0,
            cos: 1.0,
            age: 0,
        }
    }
}

/// Steps after which [`HeadingTrig`] is recomputed exactly.
const TRIG_REFRESH: u32 = 32;

/// Most quadrature stages of a step (RK4's four).
const MAX_STAGES: usize = 4;

/// A stage's weight and the maps (S, T) of its state z_s = S z + T w.
type StageMap = (f64, DMatrix<f64>, DMatrix<f64>);

/// One stage of the quadrature: weight (times h) and the rows giving the
/// stage's heading and lateral velocity from (z, w).
#[derive(Debug, Clone)]
struct Stage {
    weight: f64,
    heading_z: Vec<f64>,
    heading_w: Vec<f64>,
    lateral_z: Vec<f64>,
    lateral_w: Vec<f64>,
}

/// A prepared integrator for z' = A z + B w at a fixed step (see the module
/// documentation).
#[derive(Debug, Clone)]
pub struct Stepper {
    n: usize,
    m: usize,
    /// Φ, n × n row-major.
    phi: Vec<f64>,
    /// Γ, n × m row-major.
    gamma: Vec<f64>,
    /// Φ and Γ column-major, for the fixed-size products.
    phi_columns: Vec<f64>,
    gamma_columns: Vec<f64>,
    /// The stages' heading rows over [z, w], column by column: entry
    /// (n + m) × 4 (at most four stages, unused ones zero); likewise lateral.
    heading_columns: Vec<f64>,
    lateral_columns: Vec<f64>,
    stages: Vec<Stage>,
    /// Whether the lateral-velocity rows are all zero (no-slip plants).
    no_lateral: bool,
    /// Index of the heading in z, when the heading row is a unit row.
    heading_index: Option<usize>,
}

impl Stepper {
    /// Prepares `integrator` for z' = A z + B w at step `step` [s]: forms the
    /// step's linear map and stage rows once. `heading` and `lateral` are the
    /// rows of z giving ψ and u. RK4 refuses a step beyond its stability region.
    pub fn new(
        integrator: Integrator,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        step: f64,
        heading: &[f64],
        lateral: &[f64],
    ) -> Result<Self> {
        let n = a.nrows();
        let m = b.ncols();
        let h = step;
        let identity = DMatrix::<f64>::identity(n, n);
        // (S, T) pairs of each stage state, and the step map (Φ, Γ).
        let (stages, phi, gamma): (Vec<StageMap>, _, _) = match integrator {
            Integrator::Rk4 => {
                let limit = rk4_stable_step(a);
                if step > limit {
                    return Err(Error::argument(
                        "plant step",
                        step,
                        &format!(
                            "is beyond RK4's stability limit {limit:.3e} s for the \
                                 fastest stable mode of the closed loop; use a step of at \
                                 most {limit:.3e} s, or the 'trapezoidal' or 'exact' \
                                 integrator"
                        ),
                    ));
                }
                let s1 = identity.clone();
                let t1 = DMatrix::zeros(n, m);
                let (k1, l1) = (a * &s1, a * &t1 + b);
                let s2 = &identity + &k1 * (0.5 * h);
                let t2 = &l1 * (0.5 * h);
                let (k2, l2) = (a * &s2, a * &t2 + b);
                let s3 = &identity + &k2 * (0.5 * h);
                let t3 = &l2 * (0.5 * h);
                let (k3, l3) = (a * &s3, a * &t3 + b);
                let s4 = &identity + &k3 * h;
                let t4 = &l3 * h;
                let (k4, l4) = (a * &s4, a * &t4 + b);
                let phi = &identity + (&k1 + &k2 * 2.0 + &k3 * 2.0 + &k4) * (h / 6.0);
                let gamma = (&l1 + &l2 * 2.0 + &l3 * 2.0 + &l4) * (h / 6.0);
                let w = h / 6.0;
                (
                    vec![
                        (w, s1, t1),
                        (2.0 * w, s2, t2),
                        (2.0 * w, s3, t3),
                        (w, s4, t4),
                    ],
                    phi,
                    gamma,
                )
            }
            Integrator::Trapezoidal => {
                let lu = (&identity - a * (0.5 * h)).lu();
                let singular =
                    || Error::Numerical(format!("I - h/2 A is singular at step {step} s"));
                let explicit = &identity + a * (0.5 * h);
                let phi = lu.solve(&explicit).ok_or_else(singular)?;
                let gamma = lu.solve(&(b * h)).ok_or_else(singular)?;
                (
                    vec![
                        (0.5 * h, identity.clone(), DMatrix::zeros(n, m)),
                        (0.5 * h, phi.clone(), gamma.clone()),
                    ],
                    phi,
                    gamma,
                )
            }
            Integrator::Exact => {
                let (phi, gamma) = discretise(a, b, step);
                let (phi_half, gamma_half) = discretise(a, b, 0.5 * step);
                (
                    vec![
                        (h / 6.0, identity.clone(), DMatrix::zeros(n, m)),
                        (4.0 * h / 6.0, phi_half, gamma_half),
                        (h / 6.0, phi.clone(), gamma.clone()),
                    ],
                    phi,
                    gamma,
                )
            }
        };
        if !(phi.iter().chain(gamma.iter()).all(|x| x.is_finite())) {
            return Err(Error::Numerical(format!(
                "the {} step map at h = {step} s is not finite",
                integrator.name()
            )));
        }
        let row_of = |row: &[f64], s: &DMatrix<f64>| -> Vec<f64> {
            (0..s.ncols())
                .map(|j| (0..n).map(|i| row[i] * s[(i, j)]).sum())
                .collect()
        };
        let stages: Vec<Stage> = stages
            .iter()
            .map(|(weight, s, t)| Stage {
                weight: *weight,
                heading_z: row_of(heading, s),
                heading_w: row_of(heading, t),
                lateral_z: row_of(lateral, s),
                lateral_w: row_of(lateral, t),
            })
            .collect();
        let row_major = |m: &DMatrix<f64>| -> Vec<f64> {
            (0..m.nrows())
                .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
                .collect()
        };
        let column_major = |m: &DMatrix<f64>| -> Vec<f64> { m.as_slice().to_vec() };
        let stacked = |heading: bool| -> Vec<f64> {
            let mut out = vec![0.0; (n + m) * MAX_STAGES];
            for (k, stage) in stages.iter().enumerate() {
                let (rz, rw) = if heading {
                    (&stage.heading_z, &stage.heading_w)
                } else {
                    (&stage.lateral_z, &stage.lateral_w)
                };
                for (j, value) in rz.iter().chain(rw.iter()).enumerate() {
                    out[j * MAX_STAGES + k] = *value;
                }
            }
            out
        };
        let heading_columns = stacked(true);
        let lateral_columns = stacked(false);
        Ok(Stepper {
            n,
            m,
            phi: row_major(&phi),
            gamma: row_major(&gamma),
            phi_columns: column_major(&phi),
            gamma_columns: column_major(&gamma),
            heading_columns,
            lateral_columns,
            stages,
            no_lateral: lateral.iter().all(|&x| x == 0.0),
            heading_index: heading
                .iter()
                .position(|&x| x == 1.0)
                .filter(|_| heading.iter().filter(|&&x| x != 0.0).count() == 1),
        })
    }

    /// Advances the position q = (X, Y) by one step from z with input `w` held,
    /// at forward speed `speed`, and writes the state after the step to `next`.
    #[inline]
    pub fn step(
        &self,
        z: &[f64],
        next: &mut [f64],
        q: &mut (f64, f64),
        w: &[f64],
        speed: f64,
        trig: &mut HeadingTrig,
    ) {
        // Fixed sizes for the common loops let the compiler unroll the products.
        match (self.n, self.m) {
            (7, 1) => self.step_fixed::<7, 1>(z, next, q, w, speed, trig),
            (7, 2) => self.step_fixed::<7, 2>(z, next, q, w, speed, trig),
            (9, 1) => self.step_fixed::<9, 1>(z, next, q, w, speed, trig),
            (9, 2) => self.step_fixed::<9, 2>(z, next, q, w, speed, trig),
            (11, 2) => self.step_fixed::<11, 2>(z, next, q, w, speed, trig),
            (13, 1) => self.step_fixed::<13, 1>(z, next, q, w, speed, trig),
            (13, 2) => self.step_fixed::<13, 2>(z, next, q, w, speed, trig),
            _ => self.step_any(z, next, q, w, speed, trig),
        }
    }

    #[inline(always)]
    fn step_fixed<const N: usize, const M: usize>(
        &self,
        z: &[f64],
        next: &mut [f64],
        q: &mut (f64, f64),
        w: &[f64],
        speed: f64,
        trig: &mut HeadingTrig,
    ) {
        let z: &[f64; N] = z.try_into().expect("state size");
        let w: &[f64; M] = w.try_into().expect("input size");
        // All stages' headings (and lateral velocities) at once, column by
        // column: the same sums as row by row, in the same order.
        let headings = stage_values::<N, M>(&self.heading_columns, z, w);
        let laterals = if self.no_lateral {
            [0.0; MAX_STAGES]
        } else {
            stage_values::<N, M>(&self.lateral_columns, z, w)
        };
        let base = self.quadrature(q, speed, trig, |k| (headings[k], laterals[k]));
        step_map::<N, M>(&self.phi_columns, &self.gamma_columns, z, w, next);
        self.carry(base, next, trig);
    }

    fn step_any(
        &self,
        z: &[f64],
        next: &mut [f64],
        q: &mut (f64, f64),
        w: &[f64],
        speed: f64,
        trig: &mut HeadingTrig,
    ) {
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let base = self.quadrature(q, speed, trig, |k| {
            let stage = &self.stages[k];
            let psi = dot(&stage.heading_z, z) + dot(&stage.heading_w, w);
            let u = dot(&stage.lateral_z, z) + dot(&stage.lateral_w, w);
            (psi, u)
        });
        step_map_dyn(self.n, self.m, &self.phi, &self.gamma, z, w, next);
        self.carry(base, next, trig);
    }

    /// Carries sin and cos of the heading from the step's start (`base`) to the
    /// state after it.
    #[inline(always)]
    fn carry(&self, base: HeadingTrig, next: &[f64], trig: &mut HeadingTrig) {
        *trig = match self.heading_index {
            Some(i) if base.age < TRIG_REFRESH => {
                let delta = next[i] - base.heading;
                if delta.abs() <= SMALL_ANGLE {
                    let (sd, cd) = small_sin_cos(delta);
                    HeadingTrig {
                        heading: next[i],
                        sin: base.sin * cd + base.cos * sd,
                        cos: base.cos * cd - base.sin * sd,
                        age: base.age + 1,
                    }
                } else {
                    HeadingTrig::default()
                }
            }
            _ => HeadingTrig::default(),
        };
    }

    /// Adds the step's quadrature of the ground-plane rates to q; `stage`
    /// gives each stage's heading and lateral velocity.
    #[inline(always)]
    fn quadrature(
        &self,
        q: &mut (f64, f64),
        speed: f64,
        trig: &HeadingTrig,
        stage_values: impl Fn(usize) -> (f64, f64),
    ) -> HeadingTrig {
        let (mut dx, mut dy) = (0.0, 0.0);
        let mut base = (0.0, 0.0, 1.0);
        let mut start = HeadingTrig::default();
        for (index, stage) in self.stages.iter().enumerate() {
            let (psi, u) = stage_values(index);
            // At most one sin_cos per step (none when the last step carried
            // the heading's): the stage headings differ from the first by about
            // r h, so theirs follow by the angle-addition formulas.
            let (sin, cos) = if index == 0 {
                start = if trig.heading == psi {
                    *trig
                } else {
                    let (s, c) = psi.sin_cos();
                    HeadingTrig {
                        heading: psi,
                        sin: s,
                        cos: c,
                        age: 0,
                    }
                };
                base = (psi, start.sin, start.cos);
                (start.sin, start.cos)
            } else {
                let (psi0, s0, c0) = base;
                let delta = psi - psi0;
                if delta.abs() <= SMALL_ANGLE {
                    let (sd, cd) = small_sin_cos(delta);
                    (s0 * cd + c0 * sd, c0 * cd - s0 * sd)
                } else {
                    psi.sin_cos()
                }
            };
            dx += stage.weight * (speed * cos - u * sin);
            dy += stage.weight * (speed * sin + u * cos);
        }
        q.0 += dx;
        q.1 += dy;
        start
    }
}

/// All stages' values of one row (heading or lateral velocity) over (z, w),
/// column by column: the same sums as row by row, in the same order.
#[inline(always)]
fn stage_values<const N: usize, const M: usize>(
    columns: &[f64],
    z: &[f64; N],
    w: &[f64; M],
) -> [f64; MAX_STAGES] {
    let mut acc = [0.0; MAX_STAGES];
    let (on_z, on_w) = columns.split_at(N * MAX_STAGES);
    for (column, &x) in on_z.chunks_exact(MAX_STAGES).zip(z) {
        for k in 0..MAX_STAGES {
            acc[k] += column[k] * x;
        }
    }
    for (column, &x) in on_w.chunks_exact(MAX_STAGES).zip(w) {
        for k in 0..MAX_STAGES {
            acc[k] += column[k] * x;
        }
    }
    acc
}

/// next = Φ z + Γ w with n × n and n × m column-major maps, sizes fixed:
/// column by column, so that the rows accumulate side by side (the same sums,
/// in the same order, as row by row).
#[inline]
fn step_map<const N: usize, const M: usize>(
    phi: &[f64],
    gamma: &[f64],
    z: &[f64; N],
    w: &[f64; M],
    next: &mut [f64],
) {
    let next: &mut [f64; N] = next.try_into().expect("state size");
    let mut acc = [0.0; N];
    for (column, &x) in phi.chunks_exact(N).zip(z) {
        for i in 0..N {
            acc[i] += column[i] * x;
        }
    }
    for (column, &x) in gamma.chunks_exact(N).zip(w) {
        for i in 0..N {
            acc[i] += column[i] * x;
        }
    }
    *next = acc;
}

/// next = Φ z + Γ w for any sizes.
fn step_map_dyn(
    n: usize,
    m: usize,
    phi: &[f64],
    gamma: &[f64],
    z: &[f64],
    w: &[f64],
    next: &mut [f64],
) {
    for i in 0..n {
        let mut sum = 0.0;
        for (a, b) in phi[i * n..(i + 1) * n].iter().zip(z) {
            sum += a * b;
        }
        for (a, b) in gamma[i * m..(i + 1) * m].iter().zip(w) {
            sum += a * b;
        }
        next[i] = sum;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator z'' = -z with ψ = z₀ and u = 0: X' = v cos z₀, whose
    /// integral over one second is checked against quadrature of the exact
    /// solution; error at t = 1 for a step h.
    fn error(integrator: Integrator, h: f64) -> f64 {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let stepper =
            Stepper::new(integrator, &a, &b, h, &[1.0, 0.0], &[0.0, 0.0]).expect("stepper");
        let mut z = [1.0, 0.0];
        let mut next = [0.0; 2];
        let mut q = (0.0, 0.0);
        let n = (1.0 / h).round() as usize;
        for _ in 0..n {
            stepper.step(
                &z,
                &mut next,
                &mut q,
                &[0.0],
                1.0,
                &mut HeadingTrig::default(),
            );
            z = next;
        }
        // ∫₀¹ cos(cos t) dt by composite Simpson on 20,000 intervals.
        let k = 20_000;
        let exact_q: f64 = (0..=k)
            .map(|i| {
                let t = i as f64 / k as f64;
                let w = if i == 0 || i == k {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                w * t.cos().cos()
            })
            .sum::<f64>()
            / (3.0 * k as f64);
        (z[0] - 1f64.cos()).abs().max((q.0 - exact_q).abs())
    }

    #[test]
    fn orders_of_convergence() {
        for (integrator, order) in [
            (Integrator::Rk4, 4.0),
            (Integrator::Trapezoidal, 2.0),
            (Integrator::Exact, 4.0),
        ] {
            let (e1, e2) = (error(integrator, 0.04), error(integrator, 0.02));
            let measured = (e1 / e2).log2();
            assert!((measured - order).abs() < 0.3, "{integrator:?}: {measured}");
        }
    }

    #[test]
    fn rk4_stability_limit_on_the_real_axis() {
        // RK4's region meets the negative real axis at z ≈ −2.7853.
        let a = DMatrix::from_row_slice(1, 1, &[-1000.0]);
        let limit = rk4_stable_step(&a);
        assert!((limit * 1000.0 - 2.785_293_563).abs() < 1e-6, "{limit}");
        let b = DMatrix::from_row_slice(1, 1, &[1.0]);
        assert!(Stepper::new(Integrator::Rk4, &a, &b, 0.003, &[0.0], &[0.0]).is_err());
        assert!(Stepper::new(Integrator::Rk4, &a, &b, 0.002, &[0.0], &[0.0]).is_ok());
        assert!(Stepper::new(Integrator::Trapezoidal, &a, &b, 0.003, &[0.0], &[0.0]).is_ok());
        // Unstable modes set no limit.
        assert!(rk4_stable_step(&DMatrix::from_row_slice(1, 1, &[5.0])).is_infinite());
    }

    #[test]
    fn names_round_trip() {
        for name in Integrator::NAMES {
            assert_eq!(Integrator::from_name(name).expect("name").name(), name);
        }
        assert!(Integrator::from_name("euler").is_err());
    }

    // Tests added for the cargo-mutants run (issue 12).

    /// A stable n-state system with a heading state ψ = z₀ (ψ' = z₁), a
    /// lateral velocity u = l·z and m inputs, held at `w`.
    fn test_system(n: usize, m: usize) -> (DMatrix<f64>, DMatrix<f64>, Vec<f64>, Vec<f64>) {
        let mut a = DMatrix::zeros(n, n);
        a[(0, 1)] = 1.0;
        for i in 1..n {
            a[(i, i)] = -0.5 - 0.1 * i as f64;
            if i + 1 < n {
                a[(i, i + 1)] = 0.8;
                a[(i + 1, i)] = -0.8;
            }
        }
        let b = DMatrix::from_fn(n, m, |i, j| {
            if i == 0 {
                0.0
            } else {
                ((i + 3 * j) as f64).sin()
            }
        });
        let lateral: Vec<f64> = (0..n)
            .map(|i| if i == 0 { 0.0 } else { 0.1 * (i as f64).cos() })
            .collect();
        let w: Vec<f64> = (0..m).map(|j| 0.7 - 0.4 * j as f64).collect();
        (a, b, lateral, w)
    }

    /// z(t) for z' = A z + B w from z0, by the exponential of the augmented
    /// matrix [[A, B w], [0, 0]] (nalgebra's, not the crate's discretisation).
    fn exact_state(a: &DMatrix<f64>, b: &DMatrix<f64>, w: &[f64], z0: &[f64], t: f64) -> Vec<f64> {
        let n = a.nrows();
        let bw = b * nalgebra::DVector::from_column_slice(w);
        let mut big = DMatrix::zeros(n + 1, n + 1);
        big.view_mut((0, 0), (n, n)).copy_from(a);
        big.view_mut((0, n), (n, 1)).copy_from(&bw);
        let e = (big * t).exp();
        (0..n)
            .map(|i| (0..n).map(|j| e[(i, j)] * z0[j]).sum::<f64>() + e[(i, n)])
            .collect()
    }

    #[test]
    fn every_state_size_follows_the_exact_solution() {
        // Each fixed-size path (and the generic one, n = 5), with the heading's
        // sine and cosine carried from step to step and a lateral velocity,
        // against the exact z(t) and a fine Simpson quadrature of
        // X' = v cos ψ − u sin ψ, Y' = v sin ψ + u cos ψ over 1 s; and the same
        // steps with fresh trigonometry every step.
        let speed = 3.0;
        let h = 0.01;
        let steps = 100;
        for (n, m) in [
            (5, 1),
            (5, 2),
            (7, 1),
            (7, 2),
            (9, 1),
            (9, 2),
            (11, 2),
            (13, 1),
            (13, 2),
        ] {
            let (a, b, lateral, w) = test_system(n, m);
            let z0: Vec<f64> = (0..n).map(|i| 0.3 * (i as f64 + 1.0).cos()).collect();
            let mut heading = vec![0.0; n];
            heading[0] = 1.0;
            // Reference: z at the end, and (X, Y) by Simpson on 2000 intervals.
            let z_end = exact_state(&a, &b, &w, &z0, 1.0);
            let k = 2000;
            let (mut x_ref, mut y_ref) = (0.0, 0.0);
            for i in 0..=k {
                let t = i as f64 / k as f64;
                let z = exact_state(&a, &b, &w, &z0, t);
                let psi = z[0];
                let u: f64 = lateral.iter().zip(&z).map(|(l, x)| l * x).sum();
                let weight = if i == 0 || i == k {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                x_ref += weight * (speed * psi.cos() - u * psi.sin());
                y_ref += weight * (speed * psi.sin() + u * psi.cos());
            }
            let (x_ref, y_ref) = (x_ref / (3.0 * k as f64), y_ref / (3.0 * k as f64));
            // Tolerances about 3x the errors measured at h = 0.01: RK4 3e-10, the
            // trapezoidal rule 1.2e-5 (order 2), exact 2e-15 for z (exact) and
            // 9e-12 for X, Y (Simpson, order 4).
            for (integrator, z_tolerance, q_tolerance) in [
                (Integrator::Rk4, 1e-9, 3e-10),
                (Integrator::Trapezoidal, 3e-5, 4e-5),
                (Integrator::Exact, 1e-14, 3e-11),
            ] {
                let stepper =
                    Stepper::new(integrator, &a, &b, h, &heading, &lateral).expect("stepper");
                let run = |carry: bool| {
                    let mut z = z0.clone();
                    let mut next = vec![0.0; n];
                    let mut q = (0.0, 0.0);
                    let mut trig = HeadingTrig::default();
                    for _ in 0..steps {
                        if !carry {
                            trig = HeadingTrig::default();
                        }
                        stepper.step(&z, &mut next, &mut q, &w, speed, &mut trig);
                        std::mem::swap(&mut z, &mut next);
                    }
                    (z, q)
                };
                let (z, q) = run(true);
                let case = format!("{integrator:?} n {n} m {m}");
                let z_error = z
                    .iter()
                    .zip(&z_end)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max);
                assert!(z_error < z_tolerance, "{case}: z error {z_error:e}");
                let q_error = (q.0 - x_ref).abs().max((q.1 - y_ref).abs());
                assert!(q_error < q_tolerance, "{case}: position error {q_error:e}");
                let (z_fresh, q_fresh) = run(false);
                let carried = z
                    .iter()
                    .zip(&z_fresh)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max);
                assert!(carried < 1e-13, "{case}: {carried:e}");
                assert!(
                    (q.0 - q_fresh.0).abs().max((q.1 - q_fresh.1).abs()) < 1e-12,
                    "{case}"
                );
            }
        }
    }

    #[test]
    fn rk4_stability_limit_for_slow_fast_and_oscillatory_modes() {
        // Real modes: h |λ| = 2.785293563 wherever λ is (slow modes have long
        // limits). A lightly damped pair λ = −0.2 ± 5i: the limit h* is where
        // |R(h λ)| first reaches 1, checked by scanning |R| below and above it.
        for lambda in [-0.5, -3.0, -40.0] {
            let limit = rk4_stable_step(&DMatrix::from_row_slice(1, 1, &[lambda]));
            assert!(
                (limit * -lambda - 2.785_293_563).abs() < 1e-6,
                "{lambda}: {limit}"
            );
        }
        let a = DMatrix::from_row_slice(2, 2, &[-0.2, 5.0, -5.0, -0.2]);
        let limit = rk4_stable_step(&a);
        let lambda = Complex::new(-0.2, 5.0);
        assert!(limit.is_finite() && limit > 0.0);
        for k in 1..=1000 {
            let h = limit * k as f64 / 1000.0;
            assert!(rk4_amplification(lambda * h) <= 1.0 + 1e-12, "{h}");
        }
        assert!(rk4_amplification(lambda * (limit * (1.0 + 1e-6))) > 1.0);
        // The slowest mode sets no tighter limit than the fastest.
        let mixed = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&[-0.5, -40.0]));
        assert!((rk4_stable_step(&mixed) * 40.0 - 2.785_293_563).abs() < 1e-6);
    }
}
