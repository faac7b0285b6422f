//! Controllability of a linear model from each of its inputs: the Kalman rank
//! test with its conditioning, the finite-horizon controllability Gramian and
//! the least input energy it implies, and the modal controllability angles of
//! Hamdan & Nayfeh (1989).

use nalgebra::{DMatrix, DVector};

use crate::eigen::eigen;
use crate::error::{Error, Result};

/// The Kalman controllability matrix [B, AB, ..., A^(n-1) B] and its rank.
#[derive(Debug, Clone, PartialEq)]
pub struct KalmanRank {
    /// Numerical rank (singular values above n eps sigma_max).
    pub rank: usize,
    /// sigma_max / sigma_min of the controllability matrix (infinite when rank deficient).
    pub condition: f64,
    /// Singular values, descending.
    pub singular_values: Vec<f64>,
}

/// Kalman rank test of (A, B); B may hold one or several input columns.
pub fn kalman_rank(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<KalmanRank> {
    let n = a.nrows();
    let m = b.ncols();
    let mut ctrb = DMatrix::zeros(n, n * m);
    let mut block = b.clone();
    for k in 0..n {
        ctrb.view_mut((0, k * m), (n, m)).copy_from(&block);
        block = a * block;
    }
    let svd = ctrb
        .try_svd(false, false, f64::EPSILON, 10_000)
        .ok_or_else(|| Error::Numerical("the SVD of the controllability matrix failed".into()))?;
    let mut singular_values: Vec<f64> = svd.singular_values.iter().copied().collect();
    singular_values.sort_by(|x, y| y.total_cmp(x));
    let largest = singular_values.first().copied().unwrap_or(0.0);
    let tolerance = (n.max(n * m) as f64) * f64::EPSILON * largest;
    let rank = singular_values.iter().filter(|&&s| s > tolerance).count();
    let smallest = singular_values
        .get(n.saturating_sub(1))
        .copied()
        .unwrap_or(0.0);
    let condition = if rank < n || smallest == 0.0 {
        f64::INFINITY
    } else {
        largest / smallest
    };
    Ok(KalmanRank {
        rank,
        condition,
        singular_values,
    })
}

/// The controllability Gramian W(T) = integral_0^T e^(A t) B B^T e^(A^T t) dt,
/// by Van Loan's block exponential: exp([[-A, B B^T], [0, A^T]] T) =
/// [[F11, F12], [0, F22]] gives W = F22^T F12.
pub fn gramian(a: &DMatrix<f64>, b: &DMatrix<f64>, horizon: f64) -> Result<DMatrix<f64>> {
    if !(horizon.is_finite() && horizon > 0.0) {
        return Err(Error::argument(
            "horizon",
            horizon,
            "must be positive and finite [s]",
        ));
    }
    let n = a.nrows();
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(&(-a * horizon));
    h.view_mut((0, n), (n, n))
        .copy_from(&(b * b.transpose() * horizon));
    h.view_mut((n, n), (n, n))
        .copy_from(&(a.transpose() * horizon));
    let f = h.exp();
    if f.iter().any(|x| !x.is_finite()) {
        return Err(Error::Numerical(format!(
            "the Gramian over {horizon} s overflows; use a shorter horizon"
        )));
    }
    let f12 = f.view((0, n), (n, n)).into_owned();
    let f22 = f.view((n, n), (n, n)).into_owned();
    let w = f22.transpose() * f12;
    // Symmetrise: the two halves differ only by rounding.
    Ok((&w + w.transpose()) * 0.5)
}

/// Least input energy integral_0^T |u|^2 dt that steers the state from rest to
/// `target` in time T: target^T W(T)^-1 target.
pub fn minimum_energy(w: &DMatrix<f64>, target: &DVector<f64>) -> Result<f64> {
    let solved = w.clone().lu().solve(target).ok_or_else(|| {
        Error::Numerical("the Gramian is singular: the target is not reachable".into())
    })?;
    let energy = target.dot(&solved);
    if energy.is_finite() && energy >= 0.0 {
        Ok(energy)
    } else {
        Err(Error::Numerical(format!(
            "the Gramian is too ill-conditioned for a minimum energy (got {energy})"
        )))
    }
}

/// Modal controllability after Hamdan & Nayfeh (1989): for each mode i (left
/// eigenvector q_i) and input column b_j, the angle beta_ij with
/// cos beta_ij = |q_i^H b_j| / (|q_i| |b_j|), in degrees: 0 when the input acts
/// fully along the mode, 90 when the mode cannot be excited by it. The modulus
/// makes the angle independent of the arbitrary complex phase of q_i.
pub struct ModalControllability {
    /// Eigenvalues, sorted by real then imaginary part.
    pub eigenvalues: Vec<num_complex::Complex64>,
    /// angles_deg[i][j] for mode i and input j.
    pub angles_deg: Vec<Vec<f64>>,
    /// |q_i^H b_j| / |q_i|: the modal input gain per unit input (unnormalised by |b_j|).
    pub gains: Vec<Vec<f64>>,
}

/// Modal angles and gains of (A, B).
pub fn modal_controllability(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<ModalControllability> {
    let e = eigen(a)?;
    let n = e.values.len();
    let mut angles_deg = Vec::with_capacity(n);
    let mut gains = Vec::with_capacity(n);
    for i in 0..n {
        let q = e.left.column(i);
        let q_norm = q.norm();
        let mut angle_row = Vec::with_capacity(b.ncols());
        let mut gain_row = Vec::with_capacity(b.ncols());
        for j in 0..b.ncols() {
            let bj = b.column(j);
            let projection: num_complex::Complex64 =
                q.iter().zip(bj.iter()).map(|(qk, bk)| qk.conj() * bk).sum();
            let b_norm = bj.norm();
            let gain = projection.norm() / q_norm;
            let cosine = if b_norm > 0.0 {
                (gain / b_norm).min(1.0)
            } else {
                0.0
            };
            angle_row.push(cosine.acos().to_degrees());
            gain_row.push(gain);
        }
        angles_deg.push(angle_row);
        gains.push(gain_row);
    }
    Ok(ModalControllability {
        eigenvalues: e.values,
        angles_deg,
        gains,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::{LinearModel, WhippleModel};

    #[test]
    fn whipple_is_controllable_from_either_torque() {
        let ss = WhippleModel::benchmark().state_space(4.0).expect("ss");
        for j in 0..2 {
            let k = kalman_rank(&ss.a, &ss.b.columns(j, 1).into_owned()).expect("rank");
            assert_eq!(k.rank, 4);
            assert!(k.condition.is_finite() && k.condition > 1.0);
        }
        // An input that touches nothing is not.
        let zero = DMatrix::zeros(4, 1);
        assert_eq!(kalman_rank(&ss.a, &zero).expect("rank").rank, 0);
    }

    #[test]
    fn gramian_matches_a_quadrature_and_energy_is_positive() {
        let ss = WhippleModel::benchmark().state_space(5.0).expect("ss");
        let b = ss.b.columns(1, 1).into_owned();
        let horizon = 1.0;
        let w = gramian(&ss.a, &b, horizon).expect("gramian");
        // Midpoint rule with fine steps on e^(A t) b b^T e^(A^T t).
        let steps = 4000;
        let dt = horizon / steps as f64;
        let mut quad = DMatrix::zeros(4, 4);
        for k in 0..steps {
            let e = (&ss.a * ((k as f64 + 0.5) * dt)).exp() * &b;
            quad += &e * e.transpose() * dt;
        }
        assert!((&w - &quad).norm() < 1e-6 * quad.norm());
        let target = DVector::from_column_slice(&[1.0, 0.0, 0.0, 0.0]);
        let energy = minimum_energy(&w, &target).expect("energy");
        assert!(energy > 0.0 && energy.is_finite());
        assert!(gramian(&ss.a, &b, -1.0).is_err());
    }

    #[test]
    fn modal_angles_are_zero_for_an_aligned_input() {
        // Diagonal A: mode i is state i; input along state 0 only.
        let a = DMatrix::from_diagonal(&DVector::from_column_slice(&[-1.0, -2.0]));
        let b = DMatrix::from_column_slice(2, 1, &[1.0, 0.0]);
        let m = modal_controllability(&a, &b).expect("modal");
        // eigenvalues sorted: -2 (state 1), -1 (state 0)
        assert!((m.angles_deg[0][0] - 90.0).abs() < 1e-9);
        assert!(m.angles_deg[1][0].abs() < 1e-6);
    }
}
