//! Numerical helpers shared by the rider's design, the integrators and the
//! closed loop: zero-order- and first-order-hold discretisation and whole
//! multiples of a time step.

use nalgebra::DMatrix;

/// Relative slack when checking that one time is a whole multiple of another.
pub const MULTIPLE_TOLERANCE: f64 = 1e-9;

/// How many whole `unit`s make `value`, or None if it is not a whole multiple
/// (within [`MULTIPLE_TOLERANCE`] relative) or the ratio is not a finite,
/// non-negative number that fits a `usize`.
pub fn whole_multiple(value: f64, unit: f64) -> Option<usize> {
    let ratio = value / unit;
    let rounded = ratio.round();
    if !(rounded.is_finite() && rounded >= 0.0 && rounded < usize::MAX as f64) {
        return None;
    }
    if (ratio - rounded).abs() <= MULTIPLE_TOLERANCE * rounded.max(1.0) {
        Some(rounded as usize)
    } else {
        None
    }
}

/// `value` rounded to the nearest whole multiple of `unit` (half-way cases away
/// from zero): how a perception delay or preview time that is not a whole number
/// of rider samples is read, by the rider and by a Monte Carlo draw alike.
pub fn nearest_multiple(value: f64, unit: f64) -> f64 {
    (value / unit).round() * unit
}

/// Largest |x| for [`small_sin_cos`] and the series of [`arc_offsets`].
pub const SMALL_ANGLE: f64 = 0.05;

/// Taylor coefficients 1/k! with alternating signs, for the series below.
const S3: f64 = -1.0 / 6.0;
const S5: f64 = 1.0 / 120.0;
const S7: f64 = -1.0 / 5040.0;
const S9: f64 = 1.0 / 362_880.0;
const C2: f64 = -1.0 / 2.0;
const C4: f64 = 1.0 / 24.0;
const C6: f64 = -1.0 / 720.0;
const C8: f64 = 1.0 / 40_320.0;
const C10: f64 = -1.0 / 3_628_800.0;

/// sin x and cos x by their Taylor series for |x| ≤ [`SMALL_ANGLE`]: exact to
/// rounding there (the first omitted terms, x¹¹/11! and x¹²/12!, are below
/// 1e-22 of the result), and several times cheaper than `sin_cos`.
#[inline]
pub fn small_sin_cos(x: f64) -> (f64, f64) {
    let x2 = x * x;
    let sin = x + x * x2 * (S3 + x2 * (S5 + x2 * (S7 + x2 * S9)));
    let cos = 1.0 + x2 * (C2 + x2 * (C4 + x2 * (C6 + x2 * (C8 + x2 * C10))));
    (sin, cos)
}

/// sin x and cos x: [`small_sin_cos`] near zero, `sin_cos` elsewhere.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() <= SMALL_ANGLE {
        small_sin_cos(x)
    } else {
        x.sin_cos()
    }
}

/// sin θ / θ and (1 − cos θ) / θ, the offsets of an arc of unit length turning
/// by θ: by their Taylor series for |θ| ≤ [`SMALL_ANGLE`] (exact to rounding,
/// no division), else in closed form with 1 − cos θ = sin²θ / (1 + cos θ),
/// which has no cancellation for |θ| < π.
#[inline]
pub fn arc_offsets(theta: f64) -> (f64, f64) {
    if theta.abs() <= SMALL_ANGLE {
        // sin θ / θ and −(cos θ − 1) / θ term by term.
        let t2 = theta * theta;
        let along = 1.0 + t2 * (S3 + t2 * (S5 + t2 * (S7 + t2 * S9)));
        let across = -theta * (C2 + t2 * (C4 + t2 * (C6 + t2 * (C8 + t2 * C10))));
        (along, across)
    } else {
        let (sin, cos) = theta.sin_cos();
        (sin / theta, sin * sin / ((1.0 + cos) * theta))
    }
}

/// Zero-order-hold discretisation at step `dt` of x' = A x + B u (B may hold
/// several input blocks side by side): returns (Phi, Gamma) with
/// Phi = e^{A dt}, Gamma = ∫_0^dt e^{A s} ds B, from the exponential of the block
/// matrix [[A, B], [0, 0]] dt (Van Loan 1978).
pub fn discretise(a: &DMatrix<f64>, b: &DMatrix<f64>, dt: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let m = b.ncols();
    let mut block = DMatrix::zeros(n + m, n + m);
    block.view_mut((0, 0), (n, n)).copy_from(&(a * dt));
    block.view_mut((0, n), (n, m)).copy_from(&(b * dt));
    let e = block.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

/// Discretisation at step `dt` of x' = A x + B w for an input that moves
/// linearly over the step, w(t_k + τ) = w_k + (w_{k+1} − w_k) τ/dt (a
/// first-order hold, exact for a piecewise-linear input with its breakpoints on
/// the grid): returns (Phi, Gamma, Ramp) with
/// x_{k+1} = Phi x_k + (Gamma − Ramp) w_k + Ramp w_{k+1}, Gamma the
/// zero-order-hold input matrix of [`discretise`] and
/// Ramp = ∫_0^dt e^{A (dt − τ)} (τ/dt) dτ B, from the exponential of
/// [[A, B, 0], [0, 0, I], [0, 0, 0]] dt (Franklin, Powell & Workman,
/// *Digital Control of Dynamic Systems*, 3rd ed., §6.3).
pub fn discretise_first_order_hold(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    dt: f64,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let m = b.ncols();
    let mut block = DMatrix::zeros(n + 2 * m, n + 2 * m);
    block.view_mut((0, 0), (n, n)).copy_from(&(a * dt));
    block.view_mut((0, n), (n, m)).copy_from(&(b * dt));
    block
        .view_mut((n, n + m), (m, m))
        .copy_from(&DMatrix::identity(m, m));
    let e = block.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
        e.view((0, n + m), (n, m)).into_owned(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_order_hold_is_exact_for_a_ramp_input() {
        // x' = -2 x + w with w(t) = w0 + (w1 - w0) t / h from x(0) = x0:
        // x(h) in closed form against Phi x0 + (Gamma - Ramp) w0 + Ramp w1.
        let (lambda, h, x0, w0, w1) = (-2.0_f64, 0.3_f64, 0.7_f64, 1.5_f64, -0.4_f64);
        let a = DMatrix::from_element(1, 1, lambda);
        let b = DMatrix::from_element(1, 1, 1.0);
        let (phi, gamma, ramp) = discretise_first_order_hold(&a, &b, h);
        let e = (lambda * h).exp();
        let slope = (w1 - w0) / h;
        // x(h) = e x0 + w0 (e - 1)/λ + slope ((e - 1)/λ² - h/λ).
        let want =
            e * x0 + w0 * (e - 1.0) / lambda + slope * ((e - 1.0) / (lambda * lambda) - h / lambda);
        let got = phi[(0, 0)] * x0 + (gamma[(0, 0)] - ramp[(0, 0)]) * w0 + ramp[(0, 0)] * w1;
        assert!((got - want).abs() < 1e-15, "{got} vs {want}");
        // The zero-order-hold part is discretise's.
        let (phi_z, gamma_z) = discretise(&a, &b, h);
        assert!((phi[(0, 0)] - phi_z[(0, 0)]).abs() < 1e-15);
        assert!((gamma[(0, 0)] - gamma_z[(0, 0)]).abs() < 1e-15);
    }

    #[test]
    fn whole_multiples() {
        assert_eq!(whole_multiple(0.1, 0.01), Some(10));
        assert_eq!(whole_multiple(0.0, 0.01), Some(0));
        assert_eq!(whole_multiple(0.105, 0.01), None);
        assert_eq!(whole_multiple(-0.1, 0.01), None);
        assert_eq!(whole_multiple(1e300, 1e-300), None);
        assert_eq!(whole_multiple(f64::NAN, 0.01), None);
    }

    #[test]
    fn nearest_multiples() {
        assert_eq!(nearest_multiple(0.1, 0.01), 0.1);
        assert_eq!(
            whole_multiple(nearest_multiple(0.107, 0.01), 0.01),
            Some(11)
        );
        assert_eq!(
            whole_multiple(nearest_multiple(0.1049, 0.01), 0.01),
            Some(10)
        );
        assert_eq!(whole_multiple(nearest_multiple(0.0, 0.01), 0.01), Some(0));
        assert!(nearest_multiple(-0.1, 0.01) < 0.0);
        assert!(nearest_multiple(f64::NAN, 0.01).is_nan());
    }

    #[test]
    fn small_angle_series_matches_sin_cos() {
        for i in -100..=100 {
            let x = SMALL_ANGLE * i as f64 / 100.0;
            let (s, c) = small_sin_cos(x);
            assert!((s - x.sin()).abs() <= 2.0 * f64::EPSILON * x.abs(), "{x}");
            assert!((c - x.cos()).abs() <= 2.0 * f64::EPSILON, "{x}");
        }
    }

    #[test]
    fn arc_offsets_match_their_closed_form() {
        for theta in [1e-9, 1e-4, 0.01, 0.049, 0.05, 0.051, 0.3, 2.0, -0.02, -1.0] {
            let (along, across) = arc_offsets(theta);
            let (sin, cos) = theta.sin_cos();
            assert!((along - sin / theta).abs() <= 4.0 * f64::EPSILON, "{theta}");
            let want = (1.0 - cos) / theta;
            // The direct form cancels for small θ; compare relative to θ.
            // The direct form cancels for small θ: compare with the cancellation-free
            // sin²θ / ((1 + cos θ) θ).
            let stable = sin * sin / ((1.0 + cos) * theta);
            assert!(
                (across - stable).abs() <= 4.0 * f64::EPSILON * stable.abs(),
                "{theta}: {across} vs {stable} (direct {want})"
            );
        }
    }

    #[test]
    fn discretisation_of_a_double_integrator() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let (phi, gamma) = discretise(&a, &b, 0.1);
        assert!((phi[(0, 1)] - 0.1).abs() < 1e-15);
        assert!((gamma[(0, 0)] - 0.005).abs() < 1e-15);
        assert!((gamma[(1, 0)] - 0.1).abs() < 1e-15);
    }

    // Tests added for the cargo-mutants run (issue 12).

    #[test]
    fn whole_multiples_are_relative_to_the_count() {
        // 1000 s at 1 ms: 1000 / 0.001 is a rounding away from 1e6; the slack is
        // 1e-9 of the count, so 1e-10 off is a whole multiple, 1e-8 off is not.
        assert_eq!(whole_multiple(1000.0, 0.001), Some(1_000_000));
        assert_eq!(
            whole_multiple(1000.0 * (1.0 + 1e-10), 0.001),
            Some(1_000_000)
        );
        assert_eq!(whole_multiple(1000.0 * (1.0 + 1e-8), 0.001), None);
        // Below one unit the slack is 1e-9 of the unit.
        assert_eq!(whole_multiple(0.5e-9 * 0.01, 0.01), Some(0));
        assert_eq!(whole_multiple(2e-9 * 0.01, 0.01), None);
        // Counts that do not fit a usize are none: 2^64 is one past the
        // largest (usize::MAX rounds up to it as f64), 2^63 fits.
        assert_eq!(whole_multiple(2f64.powi(64), 1.0), None);
        assert_eq!(whole_multiple(2f64.powi(63), 1.0), Some(1 << 63));
        for bad in [f64::NAN, f64::INFINITY, -1.0] {
            assert_eq!(whole_multiple(bad, 1.0), None, "{bad}");
        }
        assert_eq!(whole_multiple(1.0, 0.0), None);
    }

    #[test]
    fn sin_cos_is_the_library_sine_and_cosine_everywhere() {
        // The series near zero and the library elsewhere: the same values to
        // an ulp or two over a range of angles, on both sides of the switch.
        let mut x = -20.0;
        while x <= 20.0 {
            let (sin, cos) = sin_cos(x);
            let (want_sin, want_cos) = x.sin_cos();
            assert!(
                (sin - want_sin).abs() <= 4e-16 * want_sin.abs().max(1e-300) + 1e-300,
                "{x}"
            );
            assert!((cos - want_cos).abs() <= 2.3e-16, "{x}");
            x += 0.0137;
        }
        for x in [
            SMALL_ANGLE,
            -SMALL_ANGLE,
            1.0001 * SMALL_ANGLE,
            0.9999 * SMALL_ANGLE,
        ] {
            let (sin, cos) = sin_cos(x);
            assert!(
                (sin / x.sin() - 1.0).abs() < 4e-16 && (cos - x.cos()).abs() < 2.3e-16,
                "{x}"
            );
        }
    }
}
