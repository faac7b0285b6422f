//! Eigenvalues and left/right eigenvectors of real square matrices.

use nalgebra::linalg::balancing::balance_parlett_reinsch;
use nalgebra::{DMatrix, Schur, SVD};
use num_complex::Complex64;

use crate::error::{Error, Result};

/// Eigenvalues with right and left eigenvectors: column i of `right` satisfies
/// A x = lambda_i x, column i of `left` satisfies q^H A = lambda_i q^H; both unit
/// 2-norm, with their largest component real and positive.
#[derive(Debug, Clone, PartialEq)]
pub struct Eigen {
    /// Eigenvalues sorted by real part, then imaginary part.
    pub values: Vec<Complex64>,
    /// Right eigenvectors, one column per eigenvalue.
    pub right: DMatrix<Complex64>,
    /// Left eigenvectors, one column per eigenvalue.
    pub left: DMatrix<Complex64>,
}

/// Sorts by real part, then imaginary part (the order of the CLI's JSON).
pub fn sort_eigenvalues(values: &mut [Complex64]) {
    values.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
}

fn check_square_finite(a: &DMatrix<f64>) -> Result<()> {
    if !a.is_square() {
        return Err(Error::argument(
            "matrix shape",
            format!("{}x{}", a.nrows(), a.ncols()),
            "must be square",
        ));
    }
    if a.iter().any(|x| !x.is_finite()) {
        return Err(Error::Numerical("matrix has non-finite entries".into()));
    }
    Ok(())
}

/// Eigenvalues of a real square matrix by the real Schur form, sorted by real
/// part, then imaginary part. Real eigenvalues have an imaginary part of exactly 0.
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex64>> {
    check_square_finite(a)?;
    let max_iterations = 1000 * a.nrows().max(1);
    // Balancing (a diagonal similarity) leaves the eigenvalues unchanged and keeps
    // the small ones accurate when rows differ in scale by orders of magnitude,
    // as with stiff tyres next to the slow bicycle modes.
    let mut balanced = a.clone();
    balance_parlett_reinsch(&mut balanced);
    let schur = Schur::try_new(balanced, f64::EPSILON, max_iterations)
        .ok_or_else(|| Error::Numerical("the Schur iteration did not converge".into()))?;
    let mut values: Vec<Complex64> = schur.complex_eigenvalues().iter().copied().collect();
    sort_eigenvalues(&mut values);
    Ok(values)
}

/// Eigenvalues with right and left eigenvectors. Each vector pair is the right
/// and left singular vector of the smallest singular value of A - lambda I.
pub fn eigen(a: &DMatrix<f64>) -> Result<Eigen> {
    let values = eigenvalues(a)?;
    let n = a.nrows();
    let ac: DMatrix<Complex64> = a.map(|x| Complex64::new(x, 0.0));
    let mut right = DMatrix::zeros(n, n);
    let mut left = DMatrix::zeros(n, n);
    let a_norm = a.norm().max(1.0);
    for (k, &lambda) in values.iter().enumerate() {
        let shifted = &ac - DMatrix::from_diagonal_element(n, n, lambda);
        let svd = SVD::try_new(shifted, true, true, f64::EPSILON, 10_000)
            .ok_or_else(|| Error::Numerical("the SVD did not converge".into()))?;
        let (u, v_t) = match (svd.u, svd.v_t) {
            (Some(u), Some(v_t)) => (u, v_t),
            _ => return Err(Error::Numerical("the SVD returned no vectors".into())),
        };
        let smallest = svd.singular_values.imin();
        let x: Vec<Complex64> = v_t.row(smallest).iter().map(|z| z.conj()).collect();
        let q: Vec<Complex64> = u.column(smallest).iter().copied().collect();
        // The SVD's null vectors can be off by sqrt(eps) when the smallest singular
        // value is at rounding level; inverse iteration with a shift a hair away
        // from lambda converges to the eigenvector in one or two steps.
        let shift = lambda + Complex64::new(INVERSE_ITERATION_SHIFT * a_norm, 0.0);
        let shifted = &ac - DMatrix::from_diagonal_element(n, n, shift);
        let x = inverse_iteration(&shifted, normalise(&x));
        let q = inverse_iteration(&shifted.adjoint(), normalise(&q));
        right.set_column(k, &x);
        left.set_column(k, &q);
    }
    Ok(Eigen {
        values,
        right,
        left,
    })
}

/// Relative distance of the inverse-iteration shift from the eigenvalue.
const INVERSE_ITERATION_SHIFT: f64 = 1e-10;

/// Two steps of inverse iteration with a fixed, nearly singular matrix; keeps
/// the start vector if a solve fails.
fn inverse_iteration(
    shifted: &DMatrix<Complex64>,
    start: nalgebra::DVector<Complex64>,
) -> nalgebra::DVector<Complex64> {
    let lu = shifted.clone().lu();
    let mut x = start;
    for _ in 0..2 {
        match lu.solve(&x) {
            Some(y) if y.iter().all(|z| z.re.is_finite() && z.im.is_finite()) => {
                let values: Vec<Complex64> = y.iter().copied().collect();
                x = normalise(&values);
            }
            _ => break,
        }
    }
    x
}

/// Unit 2-norm, with the largest-magnitude component rotated onto the positive
/// real axis so that the vector is unique.
fn normalise(x: &[Complex64]) -> nalgebra::DVector<Complex64> {
    let norm = x.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    let pivot = x
        .iter()
        .copied()
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        .unwrap_or(Complex64::new(1.0, 0.0));
    let phase = if pivot.norm() > 0.0 {
        pivot.conj() / pivot.norm()
    } else {
        Complex64::new(1.0, 0.0)
    };
    nalgebra::DVector::from_iterator(x.len(), x.iter().map(|z| z * phase / norm))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigenpairs_satisfy_their_equations() {
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, -2.0, -0.3, 1.0, 0.5, 0.0, -1.0]);
        let e = eigen(&a).expect("eigen");
        let ac = a.map(|x| Complex64::new(x, 0.0));
        for k in 0..3 {
            let x = e.right.column(k);
            let q = e.left.column(k);
            let residual = (&ac * x - x * e.values[k]).norm();
            let left_residual = (q.adjoint() * &ac - q.adjoint() * e.values[k]).norm();
            assert!(residual < 1e-12, "right residual {residual}");
            assert!(left_residual < 1e-12, "left residual {left_residual}");
        }
        assert!(eigenvalues(&DMatrix::from_element(2, 2, f64::NAN)).is_err());
    }
}
