//! Eigenvalues and left/right eigenvectors of real square matrices.

use nalgebra::{DMatrix, Schur, SVD};
use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::limits::{BALANCING_SWEEPS, SCHUR_ITERATIONS_PER_DIMENSION};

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
/// The balancing and the QR iteration are both bounded, so every finite matrix
/// ends in a result or a [`Error::Numerical`] within milliseconds.
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex64>> {
    eigenvalues_with_limit(a, SCHUR_ITERATIONS_PER_DIMENSION * a.nrows().max(1))
}

/// [`eigenvalues`] with an explicit limit on the total number of QR iterations.
pub fn eigenvalues_with_limit(a: &DMatrix<f64>, max_iterations: usize) -> Result<Vec<Complex64>> {
    check_square_finite(a)?;
    // Balancing (a diagonal similarity) leaves the eigenvalues unchanged and keeps
    // the small ones accurate when rows differ in scale by orders of magnitude,
    // as with stiff tyres next to the slow bicycle modes. On some balanced
    // matrices with a multiple eigenvalue at the origin (the output-zeroing
    // loops of the transfer-function zeros, for one) nalgebra's Schur iteration
    // breaks down with non-finite values while the matrix as given is
    // harmless; then the matrix as given is tried, and its transpose (the same
    // eigenvalues, the other side of the iteration).
    let mut balanced = a.clone();
    balance(&mut balanced);
    let mut failure = None;
    for candidate in [balanced, a.clone(), a.transpose()] {
        // nalgebra treats a limit of 0 as "no limit"; 1 is the smallest real one.
        match Schur::try_new(candidate, f64::EPSILON, max_iterations.max(1)) {
            None => {
                failure.get_or_insert_with(|| {
                    format!(
                        "the Schur iteration of a {n}x{n} matrix (largest entry {big:.3e}) \
                         did not converge in {max_iterations} iterations",
                        n = a.nrows(),
                        big = a.amax()
                    )
                });
            }
            Some(schur) => {
                let mut values: Vec<Complex64> =
                    schur.complex_eigenvalues().iter().copied().collect();
                if values.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
                    sort_eigenvalues(&mut values);
                    return Ok(values);
                }
                failure.get_or_insert_with(|| {
                    format!(
                        "the eigenvalues of a {n}x{n} matrix (largest entry {big:.3e}) overflow",
                        n = a.nrows(),
                        big = a.amax()
                    )
                });
            }
        }
    }
    Err(Error::Numerical(failure.unwrap_or_default()))
}

/// Diagonal balancing after Parlett & Reinsch (1969) as in LAPACK's `dgebal`
/// (scaling only): row and column i are scaled by a power of 2 (exact in
/// floating point) until their off-diagonal 1-norms are within a factor of 2.
/// Unlike nalgebra's `balance_parlett_reinsch`, the sweeps are bounded and the
/// norms cannot overflow into an endless loop for entries near 1e308.
fn balance(m: &mut DMatrix<f64>) {
    let n = m.nrows();
    // Scale factors stay within 2^+-500 so that no scaled entry over- or underflows
    // merely by balancing.
    const FACTOR_LIMIT: f64 = 3.273_390_607_896_142e150; // 2^500
    for _ in 0..BALANCING_SWEEPS {
        let mut changed = false;
        for i in 0..n {
            let mut column = 0.0;
            let mut row = 0.0;
            for k in 0..n {
                if k != i {
                    column += m[(k, i)].abs();
                    row += m[(i, k)].abs();
                }
            }
            if !(column.is_finite() && row.is_finite()) || column == 0.0 || row == 0.0 {
                continue;
            }
            let total = column + row;
            let mut f = 1.0;
            let (mut c, mut r) = (column, row);
            while c < r / 2.0 && f < FACTOR_LIMIT {
                c *= 2.0;
                r /= 2.0;
                f *= 2.0;
            }
            while c >= r * 2.0 && f > 1.0 / FACTOR_LIMIT {
                c /= 2.0;
                r *= 2.0;
                f /= 2.0;
            }
            if c + r < 0.95 * total {
                changed = true;
                // The diagonal entry is unchanged by the similarity (and scaling it
                // up and down again could overflow).
                for k in (0..n).filter(|&k| k != i) {
                    m[(k, i)] *= f;
                    m[(i, k)] /= f;
                }
            }
        }
        if !changed {
            return;
        }
    }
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

    #[test]
    fn an_iteration_limit_ends_in_an_error_not_a_hang() {
        // A rotation-like 4x4 matrix needs several QR sweeps; one is not enough.
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0, 1.0, 0.0, 0.0, -2.0, 0.1, 1.0, 0.0, 0.0, -1.0, 0.0, 3.0, 0.5, 0.0, -3.0, 0.2,
            ],
        );
        assert!(eigenvalues(&a).is_ok());
        let error = eigenvalues_with_limit(&a, 1).expect_err("one iteration is too few");
        assert!(error.to_string().contains("did not converge"), "{error}");
    }

    #[test]
    fn huge_and_tiny_entries_end_promptly() {
        // Entries near the ends of the floating-point range: nalgebra's own
        // balancing loops forever on matrices like these.
        let cases = [
            [0.0, 1.0, -1e300, 1e-300],
            [1e308, -1e308, 1e308, 1e308],
            [0.0, 1e-300, -1e300, 0.0],
            [1e-320, 1.0, 1.0, 1e200],
        ];
        for entries in cases {
            let a = DMatrix::from_row_slice(2, 2, &entries);
            match eigenvalues(&a) {
                Ok(values) => assert!(values.iter().all(|z| z.re.is_finite() && z.im.is_finite())),
                Err(error) => assert!(matches!(error, Error::Numerical(_)), "{error}"),
            }
        }
        let mut big = DMatrix::from_fn(6, 6, |i, j| ((i * 7 + j * 3) % 5) as f64 - 2.0);
        big[(0, 5)] = 1e305;
        big[(5, 0)] = -1e-305;
        big[(2, 3)] = 1e250;
        let result = eigenvalues(&big);
        assert!(result.is_ok() || matches!(result, Err(Error::Numerical(_))));
    }

    // Tests added for the cargo-mutants run (issue 12).

    #[test]
    fn a_non_square_matrix_is_an_argument_error() {
        let error = eigenvalues(&DMatrix::zeros(2, 3)).expect_err("not square");
        assert!(error.to_string().contains("must be square"), "{error}");
        assert!(eigen(&DMatrix::zeros(3, 2)).is_err());
    }

    #[test]
    fn badly_scaled_similar_matrices_keep_accurate_eigenvalues() {
        // D A D^-1 has the eigenvalues of A for any diagonal D. With rows and
        // columns scaled apart by up to 1e16, the QR iteration alone resolves
        // eigenvalues only to ~eps |D A D^-1| ~ 1e-4 of these; balancing (powers of 2)
        // undoes the scaling to within a factor 2 and keeps them to ~1e-14.
        let t = DMatrix::from_row_slice(
            4,
            4,
            &[
                1.0, 2.0, 0.0, 1.0, 0.0, 1.0, 3.0, 0.0, 1.0, 0.0, 1.0, 2.0, 2.0, 1.0, 0.0, 1.0,
            ],
        );
        let lambda = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&[
            -1.0, -2.0, -3.0, -4.0,
        ]));
        let a = &t * lambda * t.clone().try_inverse().expect("invertible");
        let d = [1.0, 1e5, 1e-5, 1e8];
        let scaled = DMatrix::from_fn(4, 4, |i, j| a[(i, j)] * d[i] / d[j]);
        let values = eigenvalues(&scaled).expect("eigenvalues");
        for (k, z) in values.iter().enumerate() {
            let want = -4.0 + k as f64;
            assert!((z.re - want).abs() < 1e-10 && z.im == 0.0, "{values:?}");
        }
        // The eigenvectors follow the scaling: x of D A D^-1 is D x of A.
        let e = eigen(&scaled).expect("eigen");
        let ac = scaled.map(|x| Complex64::new(x, 0.0));
        for k in 0..4 {
            let x = e.right.column(k);
            let residual = (&ac * x - x * e.values[k]).norm() / ac.norm();
            assert!(residual < 1e-12, "{k}: {residual}");
        }
    }

    #[test]
    fn eigenvectors_are_unit_with_their_largest_component_real_positive() {
        // The documented normalisation of `Eigen`, which makes the vectors unique.
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, -2.0, -0.3, 1.0, 0.5, 0.0, -1.0]);
        let e = eigen(&a).expect("eigen");
        assert!(e.values.iter().any(|z| z.im != 0.0), "a complex pair");
        for vectors in [&e.right, &e.left] {
            for x in vectors.column_iter() {
                assert!((x.norm() - 1.0).abs() < 1e-14, "{x}");
                let pivot = x
                    .iter()
                    .max_by(|p, q| p.norm().total_cmp(&q.norm()))
                    .expect("non-empty");
                assert!(pivot.re > 0.0 && pivot.im.abs() < 1e-14, "{x}");
            }
        }
    }

    #[test]
    fn balancing_meets_its_contract_on_a_badly_scaled_matrix() {
        // After `balance`, each index's off-diagonal column and row 1-norms are
        // within the factor the sweeps converge to (a 5 % gain is needed to scale,
        // so the ratio ends within about [0.4, 2.5]); every entry is the original
        // times a power of two (exact), and the diagonal is untouched.
        let base = DMatrix::from_fn(5, 5, |i, j| {
            ((i * 5 + j * 3) % 7) as f64 - 3.0 + 0.25 * j as f64
        });
        let d = [1.0, 3e6, 2e-7, 5e9, 1e-3];
        let a = DMatrix::from_fn(5, 5, |i, j| base[(i, j)] * d[i] / d[j]);
        let mut m = a.clone();
        balance(&mut m);
        for i in 0..5 {
            assert_eq!(m[(i, i)], a[(i, i)]);
            let column: f64 = (0..5).filter(|&k| k != i).map(|k| m[(k, i)].abs()).sum();
            let row: f64 = (0..5).filter(|&k| k != i).map(|k| m[(i, k)].abs()).sum();
            let ratio = column / row;
            assert!((0.35..=2.9).contains(&ratio), "{i}: {ratio}\n{m}");
            for k in 0..5 {
                if a[(i, k)] != 0.0 {
                    let factor = (m[(i, k)] / a[(i, k)]).log2();
                    assert_eq!(factor, factor.round(), "({i}, {k}): {factor}");
                }
            }
        }
    }

    #[test]
    fn a_balanced_matrix_that_breaks_the_schur_iteration_is_solved_as_given() {
        // The output-zeroing loop A − b (c A b)⁻¹ c A² of the heading of a
        // detailed model at 0.89 m/s (random valid parameters): two
        // eigenvalues at the origin, entries up to 1.7e4. Balanced, nalgebra's
        // Schur iteration returned non-finite eigenvalues for it.
        #[rustfmt::skip]
        let entries: [f64; 121] = [
            0.0, -0.7555278161307954, -64.61034201924885, -0.08375055983569872, -11.679367292981675, 0.18546636720516987, -0.9214643903981049, 0.05176085878393922, 0.09204482151914183, 0.03095936764471533, 0.0,
            0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            0.0, -0.19913661506668665, 86.21633735680422, -0.06751248180190475, 23.69579772469463, 0.02191739079844967, 1.3318831195958345, -0.07883696121748034, -0.054181093397597746, -0.10392929729814943, 0.0,
            0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            0.0, -0.011783592442271866, 36.33286392130669, 0.30457419771802824, -28.019202471262417, -1.2531196335893124, 0.08203455620820807, 0.0018455501795606407, -0.12764553550462485, 0.09220637559102314, 0.0,
            0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0,
            0.0, 0.1584694735696387, -53.01478763877087, -2.4107500054623303, -33.547706011082504, -0.6438106055388466, -1.0582804575684568, 0.010738314463084988, 0.8222616875486263, -0.959818969211623, 0.0,
            -16738.208782652546, 0.0, 2100.09126025871, 0.0, 0.0, 0.0, 0.0, 0.0, -2.5309764913456214, 0.0, 0.0,
            -9417.129452052037, -11907.440588570222, 1092.926368862419, -5.22325973818337e-13, 0.0, 0.0, 8458.472182708534, 888.0180437146483, 0.0, -2.715687735434018, 0.0,
            0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ];
        let a = DMatrix::from_row_slice(11, 11, &entries);
        let values = eigenvalues(&a).expect("eigenvalues");
        assert_eq!(values.len(), 11);
        // Each is an eigenvalue: A − λI is singular to rounding of ‖A‖.
        let norm = a.norm();
        for &z in &values {
            let shifted =
                a.map(|x| Complex64::new(x, 0.0)) - DMatrix::<Complex64>::identity(11, 11) * z;
            let smallest = shifted.singular_values().min();
            assert!(smallest < 1e-9 * norm, "{z}: σ_min {smallest:e}");
        }
        // Their sum is the trace, and two lie at the origin.
        let sum: Complex64 = values.iter().sum();
        assert!((sum.re - a.trace()).abs() < 1e-9 * norm && sum.im.abs() < 1e-9 * norm);
        assert_eq!(
            values.iter().filter(|z| z.norm() < 1e-6).count(),
            2,
            "{values:?}"
        );
    }
}
