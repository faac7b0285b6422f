//! Scalar root finding on a bracket (Brent–Dekker), and bisection on a predicate.
//! Both are bounded: Brent stops after [`BRENT_MAX_ITERATIONS`] steps with an
//! error, the bisection after the bracket stops shrinking in floating point.

use std::fmt;

/// Most iterations of [`brent`]; it converges superlinearly and, falling back
/// to bisection, needs at most about 2 x 64 steps for any f64 bracket.
pub const BRENT_MAX_ITERATIONS: usize = 200;

/// Why [`brent`] found no root.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RootFailure {
    /// f(a) and f(b) have the same sign.
    NoSignChange,
    /// f returned NaN or an infinity at `at`.
    NonFinite { at: f64 },
    /// [`BRENT_MAX_ITERATIONS`] steps did not narrow the bracket to the tolerance.
    NoConvergence { low: f64, high: f64 },
}

impl fmt::Display for RootFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            RootFailure::NoSignChange => write!(f, "the bracket holds no sign change"),
            RootFailure::NonFinite { at } => write!(f, "the function is not finite at {at}"),
            RootFailure::NoConvergence { low, high } => write!(
                f,
                "Brent's method did not converge in {BRENT_MAX_ITERATIONS} iterations \
                 (bracket {low}..{high})"
            ),
        }
    }
}

/// Finds a root of `f` in `[a, b]`, where `f(a)` and `f(b)` differ in sign, to an
/// absolute tolerance `xtol` (plus a few ulps of the root).
pub fn brent<F: FnMut(f64) -> f64>(
    mut f: F,
    a: f64,
    b: f64,
    xtol: f64,
) -> Result<f64, RootFailure> {
    let (mut a, mut b) = (a, b);
    let (mut fa, mut fb) = (f(a), f(b));
    if !fa.is_finite() {
        return Err(RootFailure::NonFinite { at: a });
    }
    if !fb.is_finite() {
        return Err(RootFailure::NonFinite { at: b });
    }
    if fa == 0.0 {
        return Ok(a);
    }
    if fb == 0.0 {
        return Ok(b);
    }
    if fa.signum() == fb.signum() {
        return Err(RootFailure::NoSignChange);
    }
    // c is the previous iterate on the other side of the root from b.
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..BRENT_MAX_ITERATIONS {
        if fb.signum() == fc.signum() {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5 * xtol;
        let m = 0.5 * (c - b);
        if m.abs() <= tol || fb == 0.0 {
            return Ok(b);
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            // Inverse quadratic interpolation, or the secant step when a == c.
            let s = fb / fa;
            let (mut p, mut q) = if a == c {
                (2.0 * m * s, 1.0 - s)
            } else {
                let q = fa / fc;
                let r = fb / fc;
                (
                    s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0)),
                    (q - 1.0) * (r - 1.0) * (s - 1.0),
                )
            };
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol.copysign(m) };
        fb = f(b);
        if !fb.is_finite() {
            return Err(RootFailure::NonFinite { at: b });
        }
    }
    Err(RootFailure::NoConvergence {
        low: b.min(c),
        high: b.max(c),
    })
}

/// Narrows `[a, b]` to width `xtol` around the point where `predicate` changes
/// value, given that `predicate(a) != predicate(b)`; returns the midpoint. It
/// ends after at most about 2100 halvings, when the midpoint no longer lies
/// strictly inside the bracket, whatever `xtol` is.
pub fn bisect_predicate<P: FnMut(f64) -> bool>(mut predicate: P, a: f64, b: f64, xtol: f64) -> f64 {
    let (mut lo, mut hi) = (a, b);
    let at_lo = predicate(lo);
    while (hi - lo).abs() > xtol {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if predicate(mid) == at_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brent_finds_roots_to_tolerance() {
        let root = brent(|x| x * x - 2.0, 0.0, 2.0, 1e-14).expect("root");
        assert!((root - 2f64.sqrt()).abs() < 1e-13);
        let root = brent(|x| (x - 1.0).powi(3), -3.0, 4.0, 1e-12).expect("root");
        assert!((root - 1.0).abs() < 1e-4, "triple root {root}");
        assert_eq!(
            brent(|x| x * x + 1.0, -1.0, 1.0, 1e-12),
            Err(RootFailure::NoSignChange)
        );
        assert_eq!(
            brent(|_| f64::NAN, -1.0, 1.0, 1e-12),
            Err(RootFailure::NonFinite { at: -1.0 })
        );
        // A tolerance below the spacing of floats is met within the limit.
        assert!(brent(|x| x - 0.1, 0.0, 1.0, 0.0).is_ok());
        // Discontinuous sign change with a NaN inside the bracket.
        let jump = brent(
            |x| if x == 0.5 { f64::NAN } else { x - 0.5 },
            0.0,
            1.0,
            1e-12,
        );
        assert!(
            matches!(jump, Err(RootFailure::NonFinite { .. })),
            "{jump:?}"
        );
    }

    #[test]
    fn bisection_finds_the_switch() {
        let x = bisect_predicate(|x| x > 0.3, 0.0, 1.0, 1e-12);
        assert!((x - 0.3).abs() < 1e-12);
    }

    // Tests added for the cargo-mutants run (issue 12).

    /// Brent's root of `g` on [a, b] to 1e-14 and the number of evaluations.
    fn counted_brent(g: fn(f64) -> f64, a: f64, b: f64) -> (f64, usize) {
        let mut evaluations = 0;
        let root = brent(
            |x| {
                evaluations += 1;
                g(x)
            },
            a,
            b,
            1e-14,
        )
        .expect("root");
        (root, evaluations)
    }

    #[test]
    fn brent_converges_superlinearly_on_smooth_roots() {
        // Bisection needs about log2(2 / 1e-14) = 47 evaluations for these
        // brackets; Brent's interpolation steps need a handful. A broken
        // interpolation still converges (the bisection fallback keeps the
        // bracket), only as slowly as bisection: count the evaluations.
        // (function, bracket low, bracket high, root)
        type Case = (fn(f64) -> f64, f64, f64, f64);
        let cases: [Case; 4] = [
            (|x| x * x - 2.0, 0.0, 2.0, 2f64.sqrt()),
            (|x| x.cos() - x, 0.0, 1.0, 0.739_085_133_215_160_6),
            (|x| x.exp() - 3.0, -1.0, 2.0, 3f64.ln()),
            (
                |x| x * x * x - 2.0 * x - 5.0,
                2.0,
                3.0,
                2.094_551_481_542_326_5,
            ),
        ];
        for (g, a, b, root) in cases {
            let (found, evaluations) = counted_brent(g, a, b);
            assert!((found - root).abs() < 1e-13, "{found} vs {root}");
            assert!(
                evaluations <= 14,
                "{evaluations} evaluations for the root {root}"
            );
        }
    }

    #[test]
    fn brent_takes_the_steps_of_the_reference_implementation() {
        // Brent's method is a fixed sequence of interpolation and bisection
        // steps: on the same function, bracket and tolerance (xtol 1e-14, plus
        // 4 eps relative) it evaluates f exactly as often as SciPy's brentq,
        // an implementation of Brent (1973). Counts from SciPy 1.17.1
        // (`full_output=True`, `function_calls`). They include a triple root,
        // where the interpolation crawls and the bisection fallback decides
        // (146, three times bisection's 48), a saturated atan and a steep
        // exponential. (x^9 is left out: SciPy's sign test by product
        // underflows there.)
        type Case = (fn(f64) -> f64, f64, f64, usize);
        let cases: [Case; 7] = [
            (|x| x * x - 2.0, 0.0, 2.0, 10),
            (|x| x.cos() - x, 0.0, 1.0, 8),
            (|x| x.exp() - 3.0, -1.0, 2.0, 10),
            (|x| x * x * x - 2.0 * x - 5.0, 2.0, 3.0, 8),
            (|x| (x - 1.0).powi(3), 0.0, 3.0, 146),
            (|x| (10.0 * (x - 0.3)).atan(), -5.0, 10.0, 13),
            (|x| x.exp() - 1e4, 0.0, 20.0, 14),
        ];
        for (g, a, b, calls) in cases {
            let (root, evaluations) = counted_brent(g, a, b);
            assert_eq!(evaluations, calls, "bracket [{a}, {b}], root {root}");
        }
    }

    #[test]
    fn bisection_stops_at_its_width_or_at_the_floating_point_limit() {
        // [0, 1] to a width of 1e-3 takes ceil(log2(1000)) = 10 halvings, each
        // one evaluation, after the one at the low end.
        let switch = 0.123_456_789;
        let counted = |xtol: f64| {
            let mut calls = 0;
            let found = bisect_predicate(
                |x| {
                    calls += 1;
                    x >= switch
                },
                0.0,
                1.0,
                xtol,
            );
            (found, calls)
        };
        let (found, calls) = counted(1e-3);
        assert_eq!(calls, 1 + 10);
        assert!((found - switch).abs() <= 0.5e-3, "{found}");
        // With no width to stop at, it ends when the bracket is two adjacent
        // floats: the switch to within an ulp.
        let (found, calls) = counted(0.0);
        assert!(
            (found - switch).abs() <= 2.0 * f64::EPSILON * switch,
            "{found}"
        );
        assert!(calls < 1100, "{calls}");
    }
}
