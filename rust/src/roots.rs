//! Scalar root finding on a bracket (Brent–Dekker), and bisection on a predicate.

/// Finds a root of `f` in `[a, b]`, where `f(a)` and `f(b)` differ in sign, to an
/// absolute tolerance `xtol` (plus a few ulps of the root). Returns `None` when the
/// bracket is invalid or `f` returns a non-finite value.
pub fn brent<F: FnMut(f64) -> f64>(mut f: F, a: f64, b: f64, xtol: f64) -> Option<f64> {
    let (mut a, mut b) = (a, b);
    let (mut fa, mut fb) = (f(a), f(b));
    if !(fa.is_finite() && fb.is_finite()) {
        return None;
    }
    if fa == 0.0 {
        return Some(a);
    }
    if fb == 0.0 {
        return Some(b);
    }
    if fa.signum() == fb.signum() {
        return None;
    }
    // c is the previous iterate on the other side of the root from b.
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..200 {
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
            return Some(b);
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
            return None;
        }
    }
    None
}

/// Narrows `[a, b]` to width `xtol` around the point where `predicate` changes
/// value, given that `predicate(a) != predicate(b)`; returns the midpoint.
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
        assert!(brent(|x| x * x + 1.0, -1.0, 1.0, 1e-12).is_none());
        assert!(brent(|_| f64::NAN, -1.0, 1.0, 1e-12).is_none());
    }

    #[test]
    fn bisection_finds_the_switch() {
        let x = bisect_predicate(|x| x > 0.3, 0.0, 1.0, 1e-12);
        assert!((x - 0.3).abs() < 1e-12);
    }
}
