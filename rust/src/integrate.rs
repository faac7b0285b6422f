//! Fixed-step integrators for the closed loop: a linear part z' = A z + B w with
//! the input w held constant over each step, plus quadratures X, Y whose rates
//! are a nonlinear function of z (the ground-plane kinematics).
//!
//! One step from t to t + h is, for each method:
//!
//! * `rk4` — classical Runge–Kutta on (z, X, Y): stages z₁ = z, z₂ = z + h/2 k₁,
//!   z₃ = z + h/2 k₂, z₄ = z + h k₃ with k_i = A z_i + B w;
//!   z ← z + h/6 (k₁ + 2k₂ + 2k₃ + k₄) and
//!   (X, Y) ← (X, Y) + h/6 (f(z₁) + 2 f(z₂) + 2 f(z₃) + f(z₄)); order 4.
//! * `trapezoidal` — implicit trapezoidal rule (A-stable), with the LU of
//!   I − h/2 A cached: (I − h/2 A) z⁺ = (I + h/2 A) z + h B w and
//!   (X, Y) ← (X, Y) + h/2 (f(z) + f(z⁺)). Order 2.
//! * `exact` — zero-order-hold discretisation of the linear part, z⁺ = Φ z + Γ w
//!   with Φ = e^{Ah}, Γ = ∫₀ʰ e^{As} ds B (matrix exponential of the block
//!   matrix); (X, Y) by Simpson's rule on f(z), f(z(t + h/2)), f(z⁺) with the
//!   midpoint from the same exact discretisation at h/2. Exact for z, order 4
//!   for X, Y.

use nalgebra::{DMatrix, DVector, LU};

use crate::error::{Error, Result};
use crate::riccati::discretise;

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

enum Method {
    Rk4,
    Trapezoidal {
        lu: LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
        explicit: DMatrix<f64>,
    },
    Exact {
        phi: DMatrix<f64>,
        gamma: DMatrix<f64>,
        phi_half: DMatrix<f64>,
        gamma_half: DMatrix<f64>,
    },
}

/// A prepared integrator for z' = A z + B w at a fixed step.
pub struct Stepper {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    step: f64,
    method: Method,
}

impl Stepper {
    /// Prepares `integrator` for z' = A z + B w at step `step` [s] (factorises or
    /// discretises once).
    pub fn new(
        integrator: Integrator,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        step: f64,
    ) -> Result<Self> {
        let n = a.nrows();
        let method = match integrator {
            Integrator::Rk4 => Method::Rk4,
            Integrator::Trapezoidal => {
                let identity = DMatrix::<f64>::identity(n, n);
                let implicit = &identity - a * (0.5 * step);
                let lu = implicit.lu();
                if !lu.is_invertible() {
                    return Err(Error::Numerical(format!(
                        "I - h/2 A is singular at step {step} s"
                    )));
                }
                Method::Trapezoidal {
                    lu,
                    explicit: &identity + a * (0.5 * step),
                }
            }
            Integrator::Exact => {
                let (phi, gamma) = discretise(a, b, step);
                let (phi_half, gamma_half) = discretise(a, b, 0.5 * step);
                Method::Exact {
                    phi,
                    gamma,
                    phi_half,
                    gamma_half,
                }
            }
        };
        Ok(Stepper {
            a: a.clone(),
            b: b.clone(),
            step,
            method,
        })
    }

    /// Advances z and the quadratures q = (X, Y) by one step with input `w`
    /// held; `rate` gives q' as a function of z.
    pub fn step(
        &self,
        z: &mut DVector<f64>,
        q: &mut (f64, f64),
        w: &DVector<f64>,
        rate: impl Fn(&DVector<f64>) -> (f64, f64),
    ) -> Result<()> {
        let h = self.step;
        match &self.method {
            Method::Rk4 => {
                let bw = &self.b * w;
                let k1 = &self.a * &*z + &bw;
                let z2 = &*z + &k1 * (0.5 * h);
                let k2 = &self.a * &z2 + &bw;
                let z3 = &*z + &k2 * (0.5 * h);
                let k3 = &self.a * &z3 + &bw;
                let z4 = &*z + &k3 * h;
                let k4 = &self.a * &z4 + &bw;
                let (f1, f2, f3, f4) = (rate(z), rate(&z2), rate(&z3), rate(&z4));
                q.0 += h / 6.0 * (f1.0 + 2.0 * f2.0 + 2.0 * f3.0 + f4.0);
                q.1 += h / 6.0 * (f1.1 + 2.0 * f2.1 + 2.0 * f3.1 + f4.1);
                *z += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            }
            Method::Trapezoidal { lu, explicit } => {
                let rhs = explicit * &*z + &self.b * w * h;
                let next = lu
                    .solve(&rhs)
                    .ok_or_else(|| Error::Numerical("trapezoidal solve failed".into()))?;
                let (f0, f1) = (rate(z), rate(&next));
                q.0 += 0.5 * h * (f0.0 + f1.0);
                q.1 += 0.5 * h * (f0.1 + f1.1);
                *z = next;
            }
            Method::Exact {
                phi,
                gamma,
                phi_half,
                gamma_half,
            } => {
                let mid = phi_half * &*z + gamma_half * w;
                let next = phi * &*z + gamma * w;
                let (f0, fm, f1) = (rate(z), rate(&mid), rate(&next));
                q.0 += h / 6.0 * (f0.0 + 4.0 * fm.0 + f1.0);
                q.1 += h / 6.0 * (f0.1 + 4.0 * fm.1 + f1.1);
                *z = next;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator z'' = -z with a quadrature X' = z₀²; error at t = 1
    /// for a step h.
    fn error(integrator: Integrator, h: f64) -> f64 {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let stepper = Stepper::new(integrator, &a, &b, h).expect("stepper");
        let mut z = DVector::from_column_slice(&[1.0, 0.0]);
        let mut q = (0.0, 0.0);
        let w = DVector::from_column_slice(&[0.0]);
        let n = (1.0 / h).round() as usize;
        for _ in 0..n {
            stepper
                .step(&mut z, &mut q, &w, |z| (z[0] * z[0], 0.0))
                .expect("step");
        }
        // z0 = cos t, ∫ cos² = t/2 + sin(2t)/4.
        let exact_q = 0.5 + (2.0f64).sin() / 4.0;
        (z[0] - 1f64.cos()).abs().max((q.0 - exact_q).abs())
    }

    #[test]
    fn orders_of_convergence() {
        for (integrator, order) in [
            (Integrator::Rk4, 4.0),
            (Integrator::Trapezoidal, 2.0),
            (Integrator::Exact, 4.0),
        ] {
            let (e1, e2) = (error(integrator, 0.02), error(integrator, 0.01));
            let measured = (e1 / e2).log2();
            assert!((measured - order).abs() < 0.2, "{integrator:?}: {measured}");
        }
    }

    #[test]
    fn names_round_trip() {
        for name in Integrator::NAMES {
            assert_eq!(Integrator::from_name(name).expect("name").name(), name);
        }
        assert!(Integrator::from_name("euler").is_err());
    }
}
