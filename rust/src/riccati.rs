//! Discrete linear-quadratic design: the discrete algebraic Riccati equation
//! (DARE) by the structure-preserving doubling algorithm, and the LQ preview
//! gains of Tomizuka (1975) / Sharp (2007).

use nalgebra::DMatrix;

use crate::error::{Error, Result};
#[cfg(test)]
use crate::numerics::discretise;

/// Most doubling steps of [`solve_dare`]; the algorithm converges quadratically,
/// so a well-posed problem needs 10–30.
const MAX_DOUBLING_STEPS: usize = 100;
/// Relative change of P between doubling steps that ends the iteration.
const DOUBLING_TOLERANCE: f64 = 1e-15;

fn inverse(m: DMatrix<f64>, what: &str) -> Result<DMatrix<f64>> {
    m.try_inverse()
        .ok_or_else(|| Error::Numerical(format!("{what} is singular")))
}

/// The stabilising solution P of the DARE
///
/// P = Aᵀ P A − Aᵀ P B (R + Bᵀ P B)⁻¹ Bᵀ P A + Q
///
/// by the structure-preserving doubling algorithm (Chu, Fan & Lin 2005):
/// A₀ = A, G₀ = B R⁻¹ Bᵀ, H₀ = Q and, with W = I + G H,
/// A ← A W⁻¹ A, G ← G + A W⁻¹ G Aᵀ, H ← H + Aᵀ H W⁻¹ A; H converges
/// quadratically to P. Needs (A, B) stabilisable and (A, Q) detectable; fails
/// with [`Error::Numerical`] otherwise.
pub fn solve_dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>> {
    let n = a.nrows();
    let r_inv = inverse(r.clone(), "the input weight R")?;
    let mut ak = a.clone();
    let mut gk = b * &r_inv * b.transpose();
    gk = (&gk + gk.transpose()) * 0.5;
    let mut hk = (q + q.transpose()) * 0.5;
    let identity = DMatrix::<f64>::identity(n, n);
    for _ in 0..MAX_DOUBLING_STEPS {
        let w = &identity + &gk * &hk;
        let lu = w.lu();
        // One LU of W serves W⁻¹ A and W⁻¹ G.
        let w_inv_a = lu
            .solve(&ak)
            .ok_or_else(|| Error::Numerical("DARE doubling: I + G H is singular".into()))?;
        let w_inv_g = lu
            .solve(&gk)
            .ok_or_else(|| Error::Numerical("DARE doubling: I + G H is singular".into()))?;
        let h_next = &hk + ak.transpose() * &hk * &w_inv_a;
        let g_next = &gk + &ak * &w_inv_g * ak.transpose();
        let a_next = &ak * &w_inv_a;
        let h_next = (&h_next + h_next.transpose()) * 0.5;
        let g_next = (&g_next + g_next.transpose()) * 0.5;
        if !h_next.iter().all(|x| x.is_finite()) {
            break;
        }
        let change = (&h_next - &hk).norm();
        let scale = h_next.norm();
        hk = h_next;
        gk = g_next;
        ak = a_next;
        if change <= DOUBLING_TOLERANCE * scale {
            return check_stabilising(a, b, r, hk);
        }
    }
    Err(Error::Numerical(
        "the discrete Riccati equation has no stabilising solution \
         (is the internal model stabilisable with these inputs and weights?)"
            .into(),
    ))
}

/// Accepts P only if the closed loop A − B K it gives is Schur stable.
fn check_stabilising(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: DMatrix<f64>,
) -> Result<DMatrix<f64>> {
    let bt = b.transpose();
    let s = inverse(r + &bt * &p * b, "R + Bᵀ P B")?;
    let a_cl = a - b * (s * bt * &p * a);
    let radius = a_cl
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max);
    if radius.is_finite() && radius < 1.0 {
        Ok(p)
    } else {
        Err(Error::Numerical(format!(
            "the Riccati solution does not stabilise the model (closed-loop spectral \
             radius {radius}); is it stabilisable with these inputs and weights?"
        )))
    }
}

/// LQ state-feedback and preview gains for x_{k+1} = A x_k + B u_k + E w_k with
/// w known over `horizon` samples ahead (w beyond the horizon taken as zero):
///
/// u_k = −K x_k − Σ_{j=0}^{N−1} K_j w_{k+j},
/// K = (R + BᵀPB)⁻¹ BᵀPA, K_j = (R + BᵀPB)⁻¹ Bᵀ (A_clᵀ)^j P E, A_cl = A − BK.
#[derive(Debug, Clone, PartialEq)]
pub struct PreviewGains {
    /// The DARE solution.
    pub p: DMatrix<f64>,
    /// State-feedback gain, m x n.
    pub feedback: DMatrix<f64>,
    /// Preview gains K_0 .. K_{N-1}, each m x (columns of E).
    pub preview: Vec<DMatrix<f64>>,
}

/// Solves the DARE and forms the feedback and preview gains of [`PreviewGains`].
pub fn preview_gains(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    e: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    horizon: usize,
) -> Result<PreviewGains> {
    let p = solve_dare(a, b, q, r)?;
    let bt = b.transpose();
    let s = inverse(r + &bt * &p * b, "R + Bᵀ P B")?;
    let s_bt = &s * &bt;
    let feedback = &s_bt * &p * a;
    let a_cl_t = (a - b * &feedback).transpose();
    let mut preview = Vec::with_capacity(horizon);
    let mut column = &p * e; // (A_clᵀ)^j P E
    for _ in 0..horizon {
        preview.push(&s_bt * &column);
        column = &a_cl_t * column;
    }
    Ok(PreviewGains {
        p,
        feedback,
        preview,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn residual(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        p: &DMatrix<f64>,
    ) -> f64 {
        let bt = b.transpose();
        let s = (r + &bt * p * b).try_inverse().expect("invertible");
        let rhs = a.transpose() * p * a - a.transpose() * p * b * s * &bt * p * a + q;
        (rhs - p).norm() / p.norm()
    }

    fn double_integrator(dt: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        discretise(&a, &b, dt)
    }

    #[test]
    fn dare_solution_satisfies_the_equation() {
        let (a, b) = double_integrator(0.01);
        let q = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&[100.0, 1.0]));
        let r = DMatrix::from_element(1, 1, 0.01);
        let p = solve_dare(&a, &b, &q, &r).expect("solution");
        assert!(residual(&a, &b, &q, &r, &p) < 1e-12);
    }

    #[test]
    fn preview_gains_equal_the_shift_register_design() {
        let (a, b) = double_integrator(0.05);
        let e = DMatrix::from_row_slice(2, 1, &[0.0, -0.3]);
        let q = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&[10.0, 1.0]));
        let r = DMatrix::from_element(1, 1, 0.1);
        let horizon = 8;
        let gains = preview_gains(&a, &b, &e, &q, &r, horizon).expect("gains");
        // Augmented state [x, w_k, ..., w_{k+N-1}] with a shift register.
        let n = 2 + horizon;
        let mut aa = DMatrix::zeros(n, n);
        aa.view_mut((0, 0), (2, 2)).copy_from(&a);
        aa.view_mut((0, 2), (2, 1)).copy_from(&e);
        for j in 0..horizon - 1 {
            aa[(2 + j, 3 + j)] = 1.0;
        }
        let mut ba = DMatrix::zeros(n, 1);
        ba.view_mut((0, 0), (2, 1)).copy_from(&b);
        let mut qa = DMatrix::zeros(n, n);
        qa.view_mut((0, 0), (2, 2)).copy_from(&q);
        let pa = solve_dare(&aa, &ba, &qa, &r).expect("augmented");
        let s = (&r + ba.transpose() * &pa * &ba)
            .try_inverse()
            .expect("inv");
        let ka = s * ba.transpose() * &pa * &aa;
        for i in 0..2 {
            assert!((ka[(0, i)] - gains.feedback[(0, i)]).abs() < 1e-9);
        }
        for j in 0..horizon {
            assert!(
                (ka[(0, 2 + j)] - gains.preview[j][(0, 0)]).abs() < 1e-9,
                "j = {j}"
            );
        }
    }

    #[test]
    fn unstabilisable_problem_is_an_error() {
        // An unstable mode the input cannot reach.
        let a = DMatrix::from_row_slice(2, 2, &[1.2, 0.0, 0.0, 0.5]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let q = DMatrix::identity(2, 2);
        let r = DMatrix::identity(1, 1);
        assert!(solve_dare(&a, &b, &q, &r).is_err());
    }

    // Tests added for the cargo-mutants run (issue 12).

    #[test]
    fn scalar_dare_has_the_closed_form_solution() {
        // a = 2, b = q = r = 1: P = a²P − a²P²/(1 + P) + 1 gives P² − 4P − 1 = 0,
        // stabilising root 2 + √5, closed-loop pole a/(1 + P) = (3 − √5)/2.
        let one = DMatrix::from_element(1, 1, 1.0);
        let a = DMatrix::from_element(1, 1, 2.0);
        let root5 = 5f64.sqrt();
        let p = solve_dare(&a, &one, &one, &one).expect("solution");
        assert!((p[(0, 0)] - (2.0 + root5)).abs() < 1e-13, "{p}");
        let gains = preview_gains(&a, &one, &one, &one, &one, 1).expect("gains");
        let pole = 2.0 - gains.feedback[(0, 0)];
        assert!((pole - (3.0 - root5) / 2.0).abs() < 1e-13, "{pole}");
        // The other root, 2 − √5, also solves the equation but leaves the pole at
        // a/(1 + P) = (1 + √5)/2 > 1: not stabilising.
        assert!(check_stabilising(&a, &one, &one, p).is_ok());
        let anti = DMatrix::from_element(1, 1, 2.0 - root5);
        assert!(check_stabilising(&a, &one, &one, anti).is_err());
    }

    #[test]
    fn unweighted_integrator_has_no_stabilising_solution() {
        // x' = x + u with q = 0: P = 0 solves the DARE but leaves the closed-loop
        // pole exactly on the unit circle (the mode is undetectable), so there is
        // no stabilising solution.
        let one = DMatrix::from_element(1, 1, 1.0);
        let zero = DMatrix::from_element(1, 1, 0.0);
        assert!(solve_dare(&one, &one, &zero, &one).is_err());
    }

    #[test]
    fn dare_solution_scales_with_the_weights() {
        // Q → s Q, R → s R scales P by s: the iteration must converge to the same
        // relative accuracy whatever the units of the weights.
        let (a, b) = double_integrator(0.01);
        let q = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&[100.0, 1.0]));
        let r = DMatrix::from_element(1, 1, 0.01);
        let p = solve_dare(&a, &b, &q, &r).expect("solution");
        for scale in [1e-12, 1e-6, 1e6] {
            let ps = solve_dare(&a, &b, &(&q * scale), &(&r * scale)).expect("scaled");
            let error = (ps / scale - &p).norm() / p.norm();
            assert!(error < 1e-10, "scale {scale}: {error}");
        }
    }
}
