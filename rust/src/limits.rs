//! The size and range budget of the core: every allocation that grows with a
//! number a user chooses (path cells, sweep lengths, simulation steps, preview
//! samples) and every iterative routine is checked against a limit here before
//! any work is done, so that no input makes the process allocate without bound,
//! abort or hang. Each limit is far above what a bicycle study needs and far
//! below what exhausts a laptop's memory; the Python package reads them from
//! `bikerider._core.LIMITS`.

use crate::error::fmt_value;
use crate::error::{Error, Result};

/// Highest forward speed any model accepts [m/s]. The linear models describe
/// small motions about upright running at a few m/s; far beyond the speed of
/// sound the matrices still have finite entries but mean nothing, and at about
/// 1e154 m/s the v² terms overflow.
pub const MAX_SPEED: f64 = 1e3;

/// Most speeds (or frequencies) one sweep may evaluate: eigenvalue, mode and
/// controllability sweeps, Bode frequencies and the critical-speed search grid.
pub const MAX_SWEEP_POINTS: usize = 100_000;

/// Most cells (pieces of at most 0.25 m) one path may hold: 250 km of path,
/// about 56 MB.
pub const MAX_PATH_CELLS: usize = 1_000_000;

/// Largest path curvature [1/m], i.e. the smallest radius is 0.1 m: far tighter
/// than a bicycle can turn (its wheelbase is about 1 m), and it keeps headings
/// and positions of every cell finite.
pub const MAX_PATH_CURVATURE: f64 = 10.0;

/// Shortest non-zero path segment (straight, clothoid, arc, or the piece of a
/// waypoint spline between two samples) [m]. A millimetre is far below the
/// scale a rider steers by (a tyre's contact patch is centimetres long, the
/// path cells 0.25 m), and far above the lengths at which a clothoid's
/// curvature rate (k1 − k0) / length overflows: a clothoid of 1e-320 m (a
/// denormal) gave NaN path points. A segment is 0 (dropped) or at least this.
pub const MIN_SEGMENT_LENGTH: f64 = 1e-3;

/// Largest ground-plane coordinate of a path's start, its waypoints or a
/// projected point [m]: a million kilometres, beyond which positions lose
/// their millimetre resolution and sums of them overflow.
pub const MAX_COORDINATE: f64 = 1e9;

/// Most points `Path.points` returns for plotting.
pub const MAX_PATH_POINTS: usize = 10_000_000;

/// Most plant steps of one closed-loop run: 2.8 hours at the default 1 ms
/// step. A run keeps its metrics in constant memory; its histories have a
/// budget of their own ([`MAX_HISTORY_VALUES`]).
pub const MAX_SIMULATION_STEPS: usize = 10_000_000;

/// Most values the histories of one run may hold (recorded times × channels),
/// about 400 MB; record every k-th step for longer runs.
pub const MAX_HISTORY_VALUES: usize = 50_000_000;

/// Most rider samples in the preview horizon or in the perception delay: 20 s
/// at the default 10 ms sample time. The preview gains and the delay buffers
/// grow with this number, the prediction's folding of the delay with its
/// square.
pub const MAX_PREVIEW_SAMPLES: usize = 2_000;

/// Most states of the closed loop exported as one linear system (the plant,
/// the delay buffers and the curvature register; see
/// [`crate::closed_loop::linear_loop`]): a dense 4000 × 4000 matrix is 128 MB
/// and its eigenvalues take seconds.
pub const MAX_LOOP_STATES: usize = 4_000;

/// Iterations per matrix dimension of the Schur (QR) iteration; LAPACK's
/// `dhseqr` allows 30, so 100 is a wide margin that still ends in milliseconds.
pub const SCHUR_ITERATIONS_PER_DIMENSION: usize = 100;

/// Sweeps of the diagonal balancing before it is stopped; each sweep changes a
/// scale factor by at least a factor of 2, so a few dozen suffice for any
/// finite matrix.
pub const BALANCING_SWEEPS: usize = 100;

/// Refuses a size that exceeds its budget, naming what was asked for, the
/// limit and the option that changes it, before anything is allocated.
/// `requested` is an `f64` so that sizes computed from user numbers (which may
/// be infinite or NaN) are checked before they are converted to `usize`.
pub fn check_size(what: &str, requested: f64, limit: usize, hint: &str) -> Result<usize> {
    if requested.is_finite() && requested >= 0.0 && requested <= limit as f64 {
        // Exact: requested is a non-negative number no larger than a usize.
        Ok(requested.ceil() as usize)
    } else {
        Err(Error::argument(
            what,
            format_size(requested),
            &format!("exceeds the limit of {limit}; {hint}"),
        ))
    }
}

/// A size as a short number: integers below 1e15 in full, others in
/// scientific notation (no 300-digit integers in messages).
fn format_size(value: f64) -> String {
    if value.is_finite() && value.abs() < 1e15 && value.fract() == 0.0 {
        format!("{value:.0}")
    } else {
        format!("{value:.3e}")
    }
}

/// Refuses a speed above [`MAX_SPEED`] (or a non-finite one), naming it.
pub fn check_speed_magnitude(speed: f64) -> Result<()> {
    if !speed.is_finite() {
        Err(Error::InvalidSpeed {
            value: speed,
            reason: "must be finite".into(),
        })
    } else if speed.abs() <= MAX_SPEED {
        Ok(())
    } else {
        Err(Error::argument(
            "speed",
            format!("{} m/s", fmt_value(speed)),
            &format!("outside the range a linear bicycle model describes, |v| <= {MAX_SPEED} m/s"),
        ))
    }
}

/// Every limit by name, for the Python package.
pub fn all() -> Vec<(&'static str, f64)> {
    vec![
        ("MAX_SPEED", MAX_SPEED),
        ("MAX_SWEEP_POINTS", MAX_SWEEP_POINTS as f64),
        ("MAX_PATH_CELLS", MAX_PATH_CELLS as f64),
        ("MAX_PATH_CURVATURE", MAX_PATH_CURVATURE),
        ("MIN_SEGMENT_LENGTH", MIN_SEGMENT_LENGTH),
        ("MAX_PATH_POINTS", MAX_PATH_POINTS as f64),
        ("MAX_COORDINATE", MAX_COORDINATE),
        ("MAX_SIMULATION_STEPS", MAX_SIMULATION_STEPS as f64),
        ("MAX_PREVIEW_SAMPLES", MAX_PREVIEW_SAMPLES as f64),
        ("MAX_LOOP_STATES", MAX_LOOP_STATES as f64),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_within_the_budget_pass_and_others_are_named() {
        assert_eq!(check_size("steps", 10.0, 10, "raise dt").expect("fits"), 10);
        assert_eq!(check_size("steps", 2.5, 10, "raise dt").expect("fits"), 3);
        for bad in [11.0, 1e300, f64::INFINITY, f64::NAN, -1.0] {
            let message = check_size("steps", bad, 10, "raise dt")
                .expect_err("over budget")
                .to_string();
            assert!(
                message.contains("steps") && message.contains("10") && message.contains("raise dt"),
                "{message}"
            );
            assert!(message.len() < 120, "{message}");
        }
    }

    #[test]
    fn speeds_beyond_the_maximum_are_refused() {
        assert!(check_speed_magnitude(MAX_SPEED).is_ok());
        assert!(check_speed_magnitude(-4.0).is_ok());
        for bad in [1e160, -1e4, f64::NAN, f64::INFINITY] {
            assert!(check_speed_magnitude(bad).is_err(), "{bad}");
        }
        let message = check_speed_magnitude(1e308).expect_err("fast").to_string();
        assert!(
            message.contains("1e+308") && message.len() < 120,
            "{message}"
        );
    }
}
