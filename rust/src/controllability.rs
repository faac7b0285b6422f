//! Controllability of a linear model from each of its inputs: the Kalman rank
//! test with its conditioning, the finite-horizon controllability Gramian and
//! the least input energy it implies, and the modal controllability angles of
//! Hamdan & Nayfeh (1989).

use nalgebra::{DMatrix, DVector};

use crate::eigen::{eigen, eigenvalues};
use crate::error::fmt_value;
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
    if ctrb.iter().any(|x| !x.is_finite()) {
        return Err(Error::Numerical(format!(
            "the controllability matrix overflows (largest entry of A {:.3e})",
            a.amax()
        )));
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

/// Largest value of |A| tau for the Van Loan block exponential of the first
/// step: on so short a step the exponential of the block matrix holds no
/// cancellation, whatever the horizon.
const BASE_STEP_NORM: f64 = 0.5;

/// Most doublings of the first step: 2^200 steps cover any finite horizon that
/// does not overflow.
const MAX_DOUBLINGS: u32 = 200;

/// Largest exponent 2 Re(lambda_max) T accepted: W grows as e^(2 Re(lambda) T)
/// for an unstable mode, and e^700 is near the largest f64.
const MAX_GROWTH_EXPONENT: f64 = 700.0;

/// The controllability Gramian W(T) = integral_0^T e^(A t) B B^T e^(A^T t) dt.
///
/// Van Loan's block exponential (exp([[-A, B B^T], [0, A^T]] tau) =
/// [[F11, F12], [0, F22]], W(tau) = F22^T F12) is taken only over a first step
/// tau = T / 2^k with |A| tau <= 1/2; the horizon is then reached by doubling,
/// W(2t) = W(t) + e^(A t) W(t) e^(A^T t) and e^(2 A t) = (e^(A t))^2. Over a long
/// horizon the block exponential of an unstable system subtracts numbers of
/// size e^(|A| T) to form W and loses every digit; the doubling only adds
/// positive semi-definite terms. A horizon over which the fastest-growing mode
/// overflows is refused with its growth rate.
pub fn gramian(a: &DMatrix<f64>, b: &DMatrix<f64>, horizon: f64) -> Result<DMatrix<f64>> {
    if !(horizon.is_finite() && horizon > 0.0) {
        return Err(Error::argument(
            "horizon",
            fmt_value(horizon),
            "must be positive and finite [s]",
        ));
    }
    if a.iter().chain(b.iter()).any(|x| !x.is_finite()) {
        return Err(Error::Numerical(
            "the Gramian's A or B has non-finite entries".into(),
        ));
    }
    let growth = eigenvalues(a)?
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max);
    if growth > 0.0 && 2.0 * growth * horizon > MAX_GROWTH_EXPONENT {
        return Err(Error::argument(
            "horizon",
            format!("{} s", fmt_value(horizon)),
            &format!(
                "too long for the fastest-growing mode (growth rate {growth:.4} 1/s): its \
                 Gramian grows as e^(2 {growth:.4} T) and overflows; use a horizon of at \
                 most {:.4} s",
                MAX_GROWTH_EXPONENT / (2.0 * growth)
            ),
        ));
    }
    let n = a.nrows();
    let a_norm = a.norm();
    let mut doublings = 0;
    let mut tau = horizon;
    while a_norm * tau > BASE_STEP_NORM && doublings < MAX_DOUBLINGS {
        tau *= 0.5;
        doublings += 1;
    }
    if a_norm * tau > BASE_STEP_NORM {
        return Err(Error::argument(
            "horizon",
            format!("{} s", fmt_value(horizon)),
            "is too long to integrate (more than 2^200 steps of the system's time scale)",
        ));
    }
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(&(-a * tau));
    h.view_mut((0, n), (n, n))
        .copy_from(&(b * b.transpose() * tau));
    h.view_mut((n, n), (n, n)).copy_from(&(a.transpose() * tau));
    let f = h.exp();
    let f12 = f.view((0, n), (n, n)).into_owned();
    let f22 = f.view((n, n), (n, n)).into_owned();
    let mut phi = f22.transpose();
    let mut w = f22.transpose() * f12;
    for _ in 0..doublings {
        w = &w + &phi * &w * phi.transpose();
        phi = &phi * &phi;
    }
    if w.iter().any(|x| !x.is_finite()) {
        return Err(Error::Numerical(format!(
            "the Gramian over {} s overflows (growth rate {growth:.4} 1/s); use a shorter horizon",
            fmt_value(horizon)
        )));
    }
    // Symmetrise: the two halves differ only by rounding.
    Ok((&w + w.transpose()) * 0.5)
}

/// Reciprocal condition number below which the Gramian counts as singular for
/// the minimum energy: its inverse would carry no correct digit.
const ENERGY_RCOND: f64 = 1e-13;

/// Least input energy integral_0^T |u|^2 dt that steers the state from rest to
/// `target` in time T: target^T W(T)^-1 target. W is equilibrated (scaled to a
/// unit diagonal) and factorised by Cholesky; a Gramian too ill-conditioned for
/// a correct energy is refused rather than answered with a wrong number.
pub fn minimum_energy(w: &DMatrix<f64>, target: &DVector<f64>) -> Result<f64> {
    let n = w.nrows();
    if target.iter().any(|x| !x.is_finite()) {
        return Err(Error::argument("target", "non-finite", "must be finite"));
    }
    let diagonal: Vec<f64> = (0..n).map(|i| w[(i, i)]).collect();
    if diagonal.iter().any(|&d| !(d.is_finite() && d > 0.0)) {
        return Err(Error::Numerical(
            "the Gramian is singular: a state is not reachable".into(),
        ));
    }
    let scale: Vec<f64> = diagonal.iter().map(|d| 1.0 / d.sqrt()).collect();
    let equilibrated = DMatrix::from_fn(n, n, |i, j| w[(i, j)] * scale[i] * scale[j]);
    let rcond = nalgebra::SymmetricEigen::new(equilibrated.clone())
        .eigenvalues
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
    let rcond = rcond.0 / rcond.1;
    if rcond.is_nan() || rcond <= ENERGY_RCOND {
        return Err(Error::Numerical(format!(
            "the Gramian is too ill-conditioned for a minimum energy (reciprocal condition \
             {rcond:.2e}); use a shorter horizon or another target"
        )));
    }
    let scaled_target = DVector::from_fn(n, |i, _| target[i] * scale[i]);
    let cholesky = equilibrated.cholesky().ok_or_else(|| {
        Error::Numerical("the Gramian is not positive definite: the target is not reachable".into())
    })?;
    let solved = cholesky.solve(&scaled_target);
    let energy = scaled_target.dot(&solved);
    if energy.is_finite() && energy >= 0.0 {
        Ok(energy)
    } else {
        Err(Error::Numerical(format!(
            "the Gramian is too ill-conditioned for a minimum energy (got {energy:e})"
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
        // Powers of a huge A overflow: an error, not a NaN rank.
        let huge = DMatrix::from_element(4, 4, 1e200);
        let b = DMatrix::from_element(4, 1, 1.0);
        assert!(matches!(kalman_rank(&huge, &b), Err(Error::Numerical(_))));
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

    /// W(T) by composite 8-point Gauss–Legendre quadrature of
    /// e^(A t) b b^T e^(A^T t), with e^(A t) from nalgebra's exponential at each
    /// node: independent of the doubling.
    fn quadrature(a: &DMatrix<f64>, b: &DMatrix<f64>, horizon: f64) -> DMatrix<f64> {
        const NODES: [f64; 8] = [
            -0.960_289_856_497_536_3,
            -0.796_666_477_413_626_7,
            -0.525_532_409_916_329,
            -0.183_434_642_495_649_8,
            0.183_434_642_495_649_8,
            0.525_532_409_916_329,
            0.796_666_477_413_626_7,
            0.960_289_856_497_536_3,
        ];
        const WEIGHTS: [f64; 8] = [
            0.101_228_536_290_376_26,
            0.222_381_034_453_374_47,
            0.313_706_645_877_887_3,
            0.362_683_783_378_362,
            0.362_683_783_378_362,
            0.313_706_645_877_887_3,
            0.222_381_034_453_374_47,
            0.101_228_536_290_376_26,
        ];
        let cells = (horizon / 0.05).ceil() as usize;
        let h = horizon / cells as f64;
        let mut sum = DMatrix::zeros(a.nrows(), a.nrows());
        for c in 0..cells {
            let mid = (c as f64 + 0.5) * h;
            for (x, w) in NODES.iter().zip(WEIGHTS.iter()) {
                let e = (a * (mid + 0.5 * h * x)).exp() * b;
                sum += &e * e.transpose() * (0.5 * h * w);
            }
        }
        sum
    }

    #[test]
    fn gramian_matches_quadrature_over_long_horizons() {
        // At 4 m/s the weave mode of the benchmark bicycle is unstable: the Van
        // Loan exponential over the whole horizon gave W_rr = 1.3e36 at 10 s.
        let ss = WhippleModel::benchmark().state_space(4.0).expect("ss");
        for j in 0..2 {
            let b = ss.b.columns(j, 1).into_owned();
            for horizon in [1.0, 5.0, 10.0, 30.0] {
                let w = gramian(&ss.a, &b, horizon).expect("gramian");
                let quad = quadrature(&ss.a, &b, horizon);
                let error = (&w - &quad).norm() / quad.norm();
                assert!(error < 1e-8, "input {j}, T = {horizon}: {error:e}");
                let roll = (w[(0, 0)] - quad[(0, 0)]).abs() / quad[(0, 0)];
                assert!(roll < 1e-8, "input {j}, T = {horizon}: W_rr {roll:e}");
            }
        }
        // At 10 s from the steer torque W_rr is about 570.7 (the figure).
        let b = ss.b.columns(1, 1).into_owned();
        let w = gramian(&ss.a, &b, 10.0).expect("gramian");
        assert!((w[(0, 0)] - 570.7).abs() < 0.5, "{}", w[(0, 0)]);
    }

    #[test]
    fn a_horizon_the_growth_overflows_is_refused_with_the_rate() {
        let ss = WhippleModel::benchmark().state_space(1.0).expect("ss");
        let b = ss.b.columns(1, 1).into_owned();
        let message = gramian(&ss.a, &b, 1e4).expect_err("overflows").to_string();
        assert!(message.contains("growth rate"), "{message}");
        // A stable system has a Gramian over any horizon.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, -0.4]);
        let b = DMatrix::from_column_slice(2, 1, &[0.0, 1.0]);
        let w = gramian(&a, &b, 1e12).expect("stable");
        assert!(w.iter().all(|x| x.is_finite()));
        // The steady Gramian of x'' + 0.4 x' + 4 x = u solves A W + W A^T = -b b^T.
        let residual = &a * &w + &w * a.transpose() + &b * b.transpose();
        assert!(residual.norm() < 1e-10 * w.norm(), "{residual}");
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

    // Tests added for the cargo-mutants run (issue 12).

    #[test]
    fn kalman_rank_of_a_two_input_system_has_the_known_singular_values() {
        // A = diag(-1, -2, -3), B = [[1, 0], [0, 1], [1, 1]]: [B, AB, A²B] written
        // out by hand; three distinct modes, each reached, so rank 3.
        let a = DMatrix::from_diagonal(&DVector::from_column_slice(&[-1.0, -2.0, -3.0]));
        let b = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
        #[rustfmt::skip]
        let by_hand = DMatrix::from_row_slice(3, 6, &[
            1.0, 0.0, -1.0, 0.0, 1.0, 0.0,
            0.0, 1.0, 0.0, -2.0, 0.0, 4.0,
            1.0, 1.0, -3.0, -3.0, 9.0, 9.0,
        ]);
        let mut want: Vec<f64> = by_hand.singular_values().iter().copied().collect();
        want.sort_by(|x, y| y.total_cmp(x));
        let k = kalman_rank(&a, &b).expect("rank");
        assert_eq!(k.rank, 3);
        assert_eq!(k.singular_values.len(), 3);
        for (got, w) in k.singular_values.iter().zip(&want) {
            assert!((got - w).abs() < 1e-12 * want[0], "{got} {w}");
        }
        assert!((k.condition - want[0] / want[2]).abs() < 1e-9 * k.condition);
        // One input: x'' = 3 u/2 as A = [[0, 3], [0, 0]], b = [0, 2] gives
        // [b, Ab] = [[0, 6], [2, 0]]: singular values 6 and 2, condition 3.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 3.0, 0.0, 0.0]);
        let b = DMatrix::from_column_slice(2, 1, &[0.0, 2.0]);
        let k = kalman_rank(&a, &b).expect("rank");
        assert_eq!((k.rank, k.singular_values.len()), (2, 2));
        assert!((k.singular_values[0] - 6.0).abs() < 1e-14);
        assert!((k.singular_values[1] - 2.0).abs() < 1e-14);
        assert!((k.condition - 3.0).abs() < 1e-14, "{}", k.condition);
    }

    #[test]
    fn nearly_repeated_modes_with_one_input_are_rank_deficient() {
        // Modes at -0.5 and -0.5 - 1e-14 cannot be told apart by one input within
        // rounding: numerical rank 2 of 3 (singular values above n eps sigma_max),
        // infinite condition. In rotated coordinates and scaled by 1e6 the third
        // singular value of the computed Kalman matrix is 9e-9 = 1.8e-16 sigma_max,
        // not 0 (unscaled, the SVD returns exactly 0): the rank must come from the
        // relative tolerance, and the condition from the rank.
        let d = DMatrix::from_diagonal(&DVector::from_column_slice(&[-0.5, -0.5 - 1e-14, -7.0]));
        let m = DMatrix::from_fn(3, 3, |i, j| ((i * 5 + j * 2) as f64).cos() + 0.2 * j as f64);
        let t = m.qr().q();
        let a = &t * d * t.transpose();
        for scale in [1.0, 1e6] {
            let b = &t * DMatrix::from_column_slice(3, 1, &[1.0, 2.0, 1.0]) * scale;
            let k = kalman_rank(&a, &b).expect("rank");
            assert_eq!(k.rank, 2, "scale {scale}: {:?}", k.singular_values);
            assert_eq!(k.condition, f64::INFINITY, "scale {scale}");
        }
    }

    #[test]
    fn gramian_horizons_are_refused_with_their_reasons() {
        let ss = WhippleModel::benchmark().state_space(1.0).expect("ss");
        let b = ss.b.columns(1, 1).into_owned();
        // A zero horizon is no horizon.
        assert!(gramian(&ss.a, &b, 0.0).is_err());
        // W grows as e^(2 g T) for the fastest growth rate g: refused, with the
        // longest horizon 700 / (2 g), just above that horizon; accepted at half.
        let growth = eigenvalues(&ss.a)
            .expect("eig")
            .iter()
            .map(|z| z.re)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(growth > 1.0, "{growth}");
        let longest = MAX_GROWTH_EXPONENT / (2.0 * growth);
        let message = gramian(&ss.a, &b, 1.001 * longest)
            .expect_err("too long")
            .to_string();
        assert!(
            message.contains(&format!("at most {longest:.4} s")),
            "{message}"
        );
        let w = gramian(&ss.a, &b, 0.5 * longest).expect("half the longest");
        assert!(w.iter().all(|x| x.is_finite()));
        // A stable system over more than 2^200 of its time scales.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, -0.4]);
        let b = DMatrix::from_column_slice(2, 1, &[0.0, 1.0]);
        let message = gramian(&a, &b, 1e70).expect_err("too long").to_string();
        assert!(message.contains("too long to integrate"), "{message}");
    }

    #[test]
    fn minimum_energy_of_the_double_integrator_is_12_over_t_cubed() {
        // x'' = u from rest to (x, x') = (1, 0) in time T: the least integral of u²
        // is 12 / T³ (u linear in t); to (0, 1) it is 4 / T. Through the Gramian
        // W = [[T³/3, T²/2], [T²/2, T]] and the energy t^T W^-1 t.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_column_slice(2, 1, &[0.0, 1.0]);
        for horizon in [0.5, 2.0, 7.0] {
            let w = gramian(&a, &b, horizon).expect("gramian");
            let position = DVector::from_column_slice(&[1.0, 0.0]);
            let energy = minimum_energy(&w, &position).expect("energy");
            let want = 12.0 / horizon.powi(3);
            assert!(
                (energy - want).abs() < 1e-10 * want,
                "T {horizon}: {energy}"
            );
            let velocity = DVector::from_column_slice(&[0.0, 1.0]);
            let energy = minimum_energy(&w, &velocity).expect("energy");
            let want = 4.0 / horizon;
            assert!(
                (energy - want).abs() < 1e-10 * want,
                "T {horizon}: {energy}"
            );
        }
    }

    #[test]
    fn minimum_energy_is_independent_of_the_state_units() {
        // W = diag(1e-8, 1e8) is a well-posed Gramian in badly matched units: the
        // equilibration makes it the identity; the energy is t^T W^-1 t exactly.
        let w = DMatrix::from_diagonal(&DVector::from_column_slice(&[1e-8, 1e8]));
        let target = DVector::from_column_slice(&[2e-4, 3e4]);
        let energy = minimum_energy(&w, &target).expect("energy");
        assert!((energy - 13.0).abs() < 1e-12 * 13.0, "{energy}");
        // A coupled one: W = [[2, 1], [1, 2]], W^-1 = [[2, -1], [-1, 2]] / 3.
        let w = DMatrix::from_row_slice(2, 2, &[2.0, 1.0, 1.0, 2.0]);
        let target = DVector::from_column_slice(&[1.0, 1.0]);
        let energy = minimum_energy(&w, &target).expect("energy");
        assert!((energy - 2.0 / 3.0).abs() < 1e-15, "{energy}");
    }

    #[test]
    fn minimum_energy_refuses_what_it_cannot_answer() {
        // A state the input never reaches: a zero on the diagonal.
        let w = DMatrix::from_diagonal(&DVector::from_column_slice(&[1.0, 0.0]));
        let target = DVector::from_column_slice(&[1.0, 1.0]);
        let message = minimum_energy(&w, &target)
            .expect_err("singular")
            .to_string();
        assert!(message.contains("not reachable"), "{message}");
        // Two states reached only together (reciprocal condition 5e-16): refused
        // rather than answered with an energy of 1e15 with no correct digit.
        let c = 1.0 - 1e-15;
        let w = DMatrix::from_row_slice(2, 2, &[1.0, c, c, 1.0]);
        let message = minimum_energy(&w, &target)
            .expect_err("ill-conditioned")
            .to_string();
        assert!(message.contains("ill-conditioned"), "{message}");
        // An energy beyond the largest f64 is an error, not infinity.
        let w = DMatrix::identity(2, 2);
        let huge = DVector::from_column_slice(&[1e200, 0.0]);
        assert!(minimum_energy(&w, &huge).is_err());
    }

    #[test]
    fn modal_angles_and_gains_for_an_unnormalised_input() {
        // Diagonal A: the left eigenvectors are the unit vectors, so for b = (3, 4)
        // the modal gains are 4 (mode -2) and 3 (mode -1), cos beta = 4/5 and 3/5.
        let a = DMatrix::from_diagonal(&DVector::from_column_slice(&[-1.0, -2.0]));
        let b = DMatrix::from_row_slice(2, 2, &[3.0, 0.0, 4.0, 0.0]);
        let m = modal_controllability(&a, &b).expect("modal");
        assert!((m.gains[0][0] - 4.0).abs() < 1e-12 && (m.gains[1][0] - 3.0).abs() < 1e-12);
        assert!((m.angles_deg[0][0] - 0.8f64.acos().to_degrees()).abs() < 1e-9);
        assert!((m.angles_deg[1][0] - 0.6f64.acos().to_degrees()).abs() < 1e-9);
        // The zero second column excites nothing: 90 degrees, gain 0.
        for i in 0..2 {
            assert_eq!(m.gains[i][1], 0.0);
            assert!(
                (m.angles_deg[i][1] - 90.0).abs() < 1e-12,
                "{:?}",
                m.angles_deg
            );
        }
    }
}
