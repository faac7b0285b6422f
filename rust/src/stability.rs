//! Stability of a linear model over speed: eigenvalue sweeps, named modes, the
//! speeds where a mode crosses the imaginary axis (weave, capsize) or where two
//! real roots merge into an oscillatory pair, and the stable speed ranges.

use num_complex::Complex64;

use crate::error::fmt_value;
use crate::error::{Error, Result};
use crate::limits::{check_size, MAX_SPEED, MAX_SWEEP_POINTS};
use crate::models::LinearModel;
use crate::roots::{bisect_predicate, brent, RootFailure};

/// Absolute tolerance of every critical speed [m/s].
pub const SPEED_TOLERANCE: f64 = 1e-12;

/// How far a refined root may be from zero before it counts as a jump of the
/// tracked quantity (a mode changing type) rather than a crossing [1/s].
const CONTINUITY_TOLERANCE: f64 = 1e-6;

/// Relative size (to the largest eigenvalue magnitude) below which a real part
/// at the start of the search counts as zero: a mode that is marginal there
/// (e.g. an undamped steer oscillation at v = 0 without trail) is not a crossing.
const MARGINAL_RTOL: f64 = 1e-9;

/// Distance from a merge speed at which the two sides are sampled [m/s]: well
/// above the bisection tolerance, well below any grid step.
const MERGE_OFFSET: f64 = 1e-9;

pub use crate::models::eigenvalues_at;

/// Refuses a sweep of more than [`MAX_SWEEP_POINTS`] speeds.
pub fn check_sweep(what: &str, count: usize) -> Result<()> {
    check_size(
        what,
        count as f64,
        MAX_SWEEP_POINTS,
        "sweep fewer speeds, or split the sweep",
    )
    .map(|_| ())
}

/// Eigenvalues at each speed, one sorted row per speed.
pub fn eigenvalue_sweep(model: &dyn LinearModel, speeds: &[f64]) -> Result<Vec<Vec<Complex64>>> {
    check_sweep("number of speeds", speeds.len())?;
    speeds.iter().map(|&v| eigenvalues_at(model, v)).collect()
}

/// Called between pieces of a long computation; an error (e.g. a pending
/// Ctrl-C in the Python bindings) stops it.
pub type Poll<'a> = &'a mut dyn FnMut() -> Result<()>;

/// Grid points evaluated between two polls.
pub const POLL_CHUNK: usize = 256;

/// The grid on which crossings are bracketed before they are refined.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedSearch {
    /// Lowest speed searched [m/s].
    pub min: f64,
    /// Highest speed searched [m/s].
    pub max: f64,
    /// Grid step [m/s]; two crossings closer than this may be missed.
    pub step: f64,
}

impl Default for SpeedSearch {
    fn default() -> Self {
        SpeedSearch {
            min: 0.0,
            max: 20.0,
            step: 0.01,
        }
    }
}

impl SpeedSearch {
    /// Checks the range: forward speeds only, 0 <= min < max <= [`MAX_SPEED`],
    /// and at most [`MAX_SWEEP_POINTS`] grid points. Negative speeds are refused
    /// rather than searched: riding backwards is another system (the trail
    /// changes sign), and a "weave speed" below zero would mislead.
    fn validate(&self) -> Result<()> {
        if !(self.min.is_finite() && self.max.is_finite() && self.min < self.max) {
            return Err(Error::argument(
                "speed search range",
                format!("{}..{}", fmt_value(self.min), fmt_value(self.max)),
                "needs finite bounds with min < max",
            ));
        }
        if self.min < 0.0 {
            return Err(Error::argument(
                "min_speed",
                fmt_value(self.min),
                "must be >= 0 m/s: critical speeds are searched over forward speeds",
            ));
        }
        if self.max > MAX_SPEED {
            return Err(Error::argument(
                "max_speed",
                fmt_value(self.max),
                &format!("must be <= {MAX_SPEED} m/s"),
            ));
        }
        if !(self.step.is_finite() && self.step > 0.0) {
            return Err(Error::argument(
                "speed search step",
                fmt_value(self.step),
                "must be positive and finite [m/s]",
            ));
        }
        check_size(
            "speed search grid points",
            (self.max - self.min) / self.step + 1.0,
            MAX_SWEEP_POINTS,
            "raise the step or narrow the range",
        )?;
        Ok(())
    }

    fn grid(&self) -> Vec<f64> {
        let n = ((self.max - self.min) / self.step).ceil() as usize;
        (0..=n)
            .map(|i| (self.min + i as f64 * self.step).min(self.max))
            .collect()
    }
}

/// Whether a crossing makes the motion stable or unstable as speed grows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// The mode turns stable with increasing speed.
    Stabilising,
    /// The mode turns unstable with increasing speed.
    Destabilising,
}

/// A speed where an eigenvalue (or a pair) crosses the imaginary axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// Speed of the crossing [m/s].
    pub speed: f64,
    /// Imaginary part at the crossing (0 for a real root) [rad/s].
    pub frequency: f64,
    /// Stabilising or destabilising with increasing speed.
    pub direction: Direction,
}

/// A speed where two real eigenvalues meet and leave as a complex pair (or the
/// reverse).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Merge {
    /// Speed of the double root [m/s].
    pub speed: f64,
    /// The double root [1/s].
    pub eigenvalue: f64,
    /// True when, with increasing speed, two real roots become a complex pair;
    /// false when a pair splits into two real roots.
    pub forms_pair: bool,
}

/// A speed interval in which every eigenvalue has a negative real part.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StableRange {
    /// Lower end [m/s].
    pub from: f64,
    /// Upper end [m/s]; `None` when still stable at the top of the search.
    pub to: Option<f64>,
}

/// The characteristic speeds of a model.
#[derive(Debug, Clone, PartialEq)]
pub struct CriticalSpeeds {
    /// First speed at which an oscillatory mode turns stable (weave) [m/s].
    pub weave: Option<f64>,
    /// First speed at which a real mode turns unstable (capsize) [m/s].
    pub capsize: Option<f64>,
    /// Every crossing of an oscillatory pair.
    pub oscillatory_crossings: Vec<Crossing>,
    /// Every crossing of a real root.
    pub real_crossings: Vec<Crossing>,
    /// Every speed where two real roots merge into a complex pair or split.
    pub merges: Vec<Merge>,
    /// Speed ranges of asymptotic stability.
    pub stable_ranges: Vec<StableRange>,
}

/// Largest real part among eigenvalues that are oscillatory (`true`) or real.
fn max_real_part(values: &[Complex64], oscillatory: bool) -> Option<f64> {
    values
        .iter()
        .filter(|z| (z.im != 0.0) == oscillatory)
        .map(|z| z.re)
        .max_by(f64::total_cmp)
}

fn count_real(values: &[Complex64]) -> usize {
    values.iter().filter(|z| z.im == 0.0).count()
}

fn max_real(values: &[Complex64]) -> f64 {
    values
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Refines a sign change of `quantity` between `a` and `b`; keeps it only when
/// the quantity really passes through zero there (not a jump from one mode to
/// another).
/// A quantity that is undefined inside the bracket (the mode it tracks has
/// merged or split there) is no crossing either; Brent's method running out of
/// iterations is an error.
fn refine<Q>(model: &dyn LinearModel, quantity: Q, a: f64, b: f64) -> Result<Option<f64>>
where
    Q: Fn(&[Complex64]) -> Option<f64>,
{
    let f = |v: f64| {
        eigenvalues_at(model, v)
            .ok()
            .and_then(|values| quantity(&values))
            .unwrap_or(f64::NAN)
    };
    match brent(f, a, b, SPEED_TOLERANCE) {
        Ok(root) => Ok((f(root).abs() < CONTINUITY_TOLERANCE).then_some(root)),
        Err(RootFailure::NoSignChange | RootFailure::NonFinite { .. }) => Ok(None),
        Err(failure) => Err(refine_error(model, a, b, failure)),
    }
}

fn refine_error(model: &dyn LinearModel, a: f64, b: f64, failure: RootFailure) -> Error {
    Error::Numerical(format!(
        "{} model: refining a crossing between {} and {} m/s: {failure}",
        model.name(),
        fmt_value(a),
        fmt_value(b)
    ))
}

/// Finds weave and capsize speeds, all crossings, merges and stable ranges on
/// `search`, each bracketed on the grid and refined to [`SPEED_TOLERANCE`].
pub fn critical_speeds(model: &dyn LinearModel, search: &SpeedSearch) -> Result<CriticalSpeeds> {
    critical_speeds_polled(model, search, &mut || Ok(()))
}

/// [`critical_speeds`], calling `poll` every [`POLL_CHUNK`] grid points and
/// before each refinement; an error from `poll` stops the search with it.
pub fn critical_speeds_polled(
    model: &dyn LinearModel,
    search: &SpeedSearch,
    poll: Poll<'_>,
) -> Result<CriticalSpeeds> {
    search.validate()?;
    model.check_speed(search.min)?;
    model.check_speed(search.max)?;
    let grid = search.grid();
    let mut grid_values = Vec::with_capacity(grid.len());
    for chunk in grid.chunks(POLL_CHUNK) {
        poll()?;
        for &v in chunk {
            grid_values.push(eigenvalues_at(model, v)?);
        }
    }

    // Where two real roots merge into a pair (or a pair splits), the tracked
    // quantities jump; sampling just either side of each merge lets a crossing
    // that lies between a grid point and a merge still be bracketed.
    let mut merges = Vec::new();
    let mut speeds = vec![grid[0]];
    let mut samples = vec![grid_values[0].clone()];
    for i in 1..grid.len() {
        let (a, b) = (grid[i - 1], grid[i]);
        let n_left = count_real(&grid_values[i - 1]);
        let n_right = count_real(&grid_values[i]);
        if n_left != n_right {
            poll()?;
            let predicate = |v: f64| {
                eigenvalues_at(model, v)
                    .map(|values| count_real(&values) == n_left)
                    .unwrap_or(false)
            };
            let speed = bisect_predicate(predicate, a, b, SPEED_TOLERANCE);
            let eigenvalue = closest_pair_mean(&eigenvalues_at(model, speed)?);
            merges.push(Merge {
                speed,
                eigenvalue,
                forms_pair: n_right < n_left,
            });
            for side in [speed - MERGE_OFFSET, speed + MERGE_OFFSET] {
                if side > a && side < b {
                    speeds.push(side);
                    samples.push(eigenvalues_at(model, side)?);
                }
            }
        }
        speeds.push(b);
        samples.push(grid_values[i].clone());
    }

    let mut oscillatory_crossings = Vec::new();
    let mut real_crossings = Vec::new();
    let mut stable_ranges = Vec::new();
    let mut stable_from = (max_real(&samples[0]) < 0.0).then_some(speeds[0]);

    for i in 1..speeds.len() {
        if i % POLL_CHUNK == 0 {
            poll()?;
        }
        let (a, b) = (speeds[i - 1], speeds[i]);
        let (left, right) = (&samples[i - 1], &samples[i]);
        for oscillatory in [true, false] {
            let (Some(fa), Some(fb)) = (
                max_real_part(left, oscillatory),
                max_real_part(right, oscillatory),
            ) else {
                continue;
            };
            if (fa < 0.0) == (fb < 0.0) {
                continue;
            }
            let scale = left.iter().map(|z| z.norm()).fold(1.0, f64::max);
            if i == 1 && fa.abs() <= MARGINAL_RTOL * scale {
                continue;
            }
            poll()?;
            let quantity = move |values: &[Complex64]| max_real_part(values, oscillatory);
            if let Some(speed) = refine(model, quantity, a, b)? {
                let at_root = eigenvalues_at(model, speed)?;
                let frequency = if oscillatory {
                    at_root
                        .iter()
                        .filter(|z| z.im != 0.0)
                        .max_by(|x, y| x.re.total_cmp(&y.re))
                        .map_or(0.0, |z| z.im.abs())
                } else {
                    0.0
                };
                let direction = if fa > 0.0 {
                    Direction::Stabilising
                } else {
                    Direction::Destabilising
                };
                let crossing = Crossing {
                    speed,
                    frequency,
                    direction,
                };
                if oscillatory {
                    oscillatory_crossings.push(crossing);
                } else {
                    real_crossings.push(crossing);
                }
            }
        }
        let (ga, gb) = (max_real(left), max_real(right));
        if (ga < 0.0) != (gb < 0.0) {
            // The largest real part is defined at every speed: any failure to
            // refine it is an error, not a guess at the midpoint.
            let root = brent(
                |v| eigenvalues_at(model, v).map_or(f64::NAN, |values| max_real(&values)),
                a,
                b,
                SPEED_TOLERANCE,
            )
            .map_err(|failure| refine_error(model, a, b, failure))?;
            match stable_from.take() {
                Some(from) => stable_ranges.push(StableRange {
                    from,
                    to: Some(root),
                }),
                None => stable_from = Some(root),
            }
        }
    }
    if let Some(from) = stable_from {
        stable_ranges.push(StableRange { from, to: None });
    }
    let first = |crossings: &[Crossing], direction| {
        crossings
            .iter()
            .find(|c| c.direction == direction)
            .map(|c| c.speed)
    };
    Ok(CriticalSpeeds {
        weave: first(&oscillatory_crossings, Direction::Stabilising),
        capsize: first(&real_crossings, Direction::Destabilising),
        oscillatory_crossings,
        real_crossings,
        merges,
        stable_ranges,
    })
}

/// Mean of the two eigenvalues closest to each other: the double root at a merge.
fn closest_pair_mean(values: &[Complex64]) -> f64 {
    let mut best = (f64::INFINITY, 0.0);
    for (i, x) in values.iter().enumerate() {
        for y in &values[i + 1..] {
            let distance = (x - y).norm();
            if distance < best.0 {
                best = (distance, 0.5 * (x.re + y.re));
            }
        }
    }
    best.1
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::WhippleModel;

    #[test]
    fn benchmark_critical_speeds_match_meijaard_2007() {
        let model = WhippleModel::benchmark();
        let speeds = critical_speeds(&model, &SpeedSearch::default()).expect("speeds");
        let weave = speeds.weave.expect("weave");
        let capsize = speeds.capsize.expect("capsize");
        assert!((weave - 4.29238253634111).abs() < 1e-9, "weave {weave}");
        assert!(
            (capsize - 6.02426201538837).abs() < 1e-9,
            "capsize {capsize}"
        );
        assert_eq!(speeds.merges.len(), 1);
        assert!((speeds.merges[0].speed - 0.68428307889246).abs() < 1e-9);
        assert!((speeds.merges[0].eigenvalue - 3.78290405129320).abs() < 1e-6);
        assert!(speeds.merges[0].forms_pair);
        assert_eq!(
            speeds.stable_ranges,
            vec![StableRange {
                from: weave,
                to: Some(capsize)
            }]
        );
        let weave_crossing = speeds.oscillatory_crossings[0];
        assert!((weave_crossing.frequency - 3.43503384866144).abs() < 1e-8);
    }

    #[test]
    fn a_mode_marginal_at_the_start_is_no_crossing() {
        // A trail-free design (found by the property tests) whose steer
        // oscillation is undamped at standstill and damped as soon as it moves:
        // that is no weave speed of 0.
        let p = crate::WhippleParameters::from_array([
            1.0, 0.0, 0.25, 9.81, 0.25, 1.0, 0.03125, 0.03125, 0.5, -1.0, 30.0, 10.0, 10.0, 10.0,
            0.0, 0.75, -0.5, 1.0, 0.2, 0.2, 0.2, 0.0, 0.25, 1.0, 0.03125, 0.03125,
        ]);
        let model = WhippleModel::new(p).expect("model");
        let at_rest = eigenvalues_at(&model, 0.0).expect("eigenvalues");
        assert!(
            at_rest.iter().any(|z| z.im != 0.0 && z.re.abs() < 1e-9),
            "precondition: a marginal pair at v = 0, got {at_rest:?}"
        );
        let speeds = critical_speeds(&model, &SpeedSearch::default()).expect("speeds");
        assert!(speeds.oscillatory_crossings.iter().all(|c| c.speed > 1e-6));
        assert_eq!(speeds.weave, None);
    }

    #[test]
    fn a_crossing_next_to_a_merge_is_found() {
        // A design (found by the property tests) whose weave pair turns stable at
        // 4.3807 m/s and splits into two real roots at 4.3888 m/s, both within
        // one grid step; the reference (Hurwitz determinant) puts weave at
        // 4.380676573852627 m/s.
        let p = crate::WhippleParameters::from_array([
            1.0625,
            0.0,
            0.40625,
            9.81,
            0.25,
            1.25,
            0.0390625,
            0.078125,
            0.1015625,
            -1.296875,
            73.0,
            10.0,
            10.0,
            10.0,
            0.0,
            1.09375,
            -0.875,
            5.0,
            0.15,
            0.2,
            0.15,
            0.0,
            0.44009269838947024,
            4.9453125,
            0.3591809828620139,
            0.7183619657240278,
        ]);
        let model = WhippleModel::new(p).expect("model");
        let speeds = critical_speeds(&model, &SpeedSearch::default()).expect("speeds");
        let weave = speeds.weave.expect("weave speed");
        assert!((weave - 4.380676573852627).abs() < 1e-9, "weave {weave}");
        assert!(speeds
            .merges
            .iter()
            .any(|m| !m.forms_pair && (m.speed - 4.3888).abs() < 1e-3));
    }

    #[test]
    fn bad_searches_are_rejected() {
        let model = WhippleModel::benchmark();
        for search in [
            SpeedSearch {
                min: 5.0,
                max: 1.0,
                step: 0.1,
            },
            SpeedSearch {
                min: 0.0,
                max: 1.0,
                step: 0.0,
            },
            SpeedSearch {
                min: 0.0,
                max: f64::NAN,
                step: 0.1,
            },
            SpeedSearch {
                min: -20.0,
                max: 10.0,
                step: 0.01,
            },
            SpeedSearch {
                min: 0.0,
                max: 1e6,
                step: 1.0,
            },
            SpeedSearch {
                min: 0.0,
                max: 10.0,
                step: 1e-9,
            },
        ] {
            assert!(critical_speeds(&model, &search).is_err(), "{search:?}");
        }
    }

    #[test]
    fn a_poll_error_stops_the_search() {
        let model = WhippleModel::benchmark();
        let mut calls = 0;
        let mut poll = || {
            calls += 1;
            if calls > 2 {
                Err(Error::Numerical("interrupted".into()))
            } else {
                Ok(())
            }
        };
        let result = critical_speeds_polled(&model, &SpeedSearch::default(), &mut poll);
        assert_eq!(result, Err(Error::Numerical("interrupted".into())));
    }

    #[test]
    fn a_failed_eigenvalue_names_the_model_and_speed() {
        let model = WhippleModel::benchmark();
        let error = eigenvalues_at(&model, 1e160).expect_err("too fast");
        assert!(error.to_string().contains("1e+160"), "{error}");
    }

    // Tests added for the cargo-mutants run (issue 12).

    #[test]
    fn eigenvalue_sweep_gives_the_published_benchmark_eigenvalues() {
        // Meijaard et al. (2007): at v = 0 the eigenvalues are +-3.13164324790656
        // and +-5.53094371765393; at 5 m/s weave -0.77534188219585 +-
        // 4.46486771378823i, capsize -0.32286642900409, castering
        // -14.07838969279822.
        let model = WhippleModel::benchmark();
        let rows = eigenvalue_sweep(&model, &[0.0, 5.0]).expect("sweep");
        assert_eq!(rows.len(), 2);
        let want = [
            [
                Complex64::new(-5.53094371765393, 0.0),
                Complex64::new(-3.13164324790656, 0.0),
                Complex64::new(3.13164324790656, 0.0),
                Complex64::new(5.53094371765393, 0.0),
            ],
            [
                Complex64::new(-14.07838969279822, 0.0),
                Complex64::new(-0.77534188219585, -4.46486771378823),
                Complex64::new(-0.77534188219585, 4.46486771378823),
                Complex64::new(-0.32286642900409, 0.0),
            ],
        ];
        for (row, want) in rows.iter().zip(&want) {
            assert_eq!(row.len(), 4);
            for (z, w) in row.iter().zip(want) {
                assert!((z - w).norm() < 1e-10, "{row:?}");
            }
        }
        // More speeds than a sweep may hold are refused before any is evaluated.
        let too_many = vec![1.0; MAX_SWEEP_POINTS + 1];
        let error = eigenvalue_sweep(&model, &too_many).expect_err("too many");
        assert!(error.to_string().contains("number of speeds"), "{error}");
        assert!(check_sweep("points", MAX_SWEEP_POINTS).is_ok());
    }

    #[test]
    fn each_bad_search_is_refused_for_its_own_reason() {
        let search = |min: f64, max: f64, step: f64| SpeedSearch { min, max, step }.validate();
        let reason = |min, max, step| search(min, max, step).expect_err("bad").to_string();
        for (min, max) in [(0.0, f64::INFINITY), (f64::NAN, 10.0), (3.0, 3.0)] {
            assert!(
                reason(min, max, 0.1).contains("speed search range"),
                "{min}..{max}"
            );
        }
        assert!(reason(0.0, 2.0 * MAX_SPEED, 1.0).contains("max_speed"));
        for step in [f64::INFINITY, -0.1, 0.0, f64::NAN] {
            assert!(reason(0.0, 10.0, step).contains("step"), "{step}");
        }
        // The limits themselves are accepted: max = MAX_SPEED, and a grid of
        // 50001 points over a narrow range at high speed (the count is of the
        // points in the range, not from zero).
        assert!(search(0.0, MAX_SPEED, 10.0).is_ok());
        assert!(search(10.0, 15.0, 1e-4).is_ok());
        assert!(search(0.0, 10.0, 10.0 / (MAX_SWEEP_POINTS as f64 - 1.0)).is_ok());
        // One point more (both ends count) is refused.
        let step = 10.0 / MAX_SWEEP_POINTS as f64;
        assert!(reason(0.0, 10.0, step).contains("grid points"));
    }

    /// A 2-state model with eigenvalues alpha ± sqrt(v − merge): a complex pair
    /// below `merge` that splits into two real roots above it, the larger of
    /// which crosses zero at merge + alpha² (alpha < 0).
    struct SplitThenCrossing {
        merge: f64,
        alpha: f64,
    }

    impl LinearModel for SplitThenCrossing {
        fn name(&self) -> &'static str {
            "split-then-crossing"
        }
        fn state_names(&self) -> &'static [&'static str] {
            &["x", "y"]
        }
        fn input_names(&self) -> &'static [&'static str] {
            &["u"]
        }
        fn state_space(&self, speed: f64) -> Result<crate::models::StateSpace> {
            let a = nalgebra::DMatrix::from_row_slice(
                2,
                2,
                &[self.alpha, 1.0, speed - self.merge, self.alpha],
            );
            let b = nalgebra::DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
            Ok(crate::models::StateSpace { a, b })
        }
        fn mode_names(&self, _speed: f64, values: &[Complex64]) -> Result<Vec<&'static str>> {
            Ok(vec!["mode"; values.len()])
        }
        fn coefficient_matrices(&self) -> Vec<(&'static str, nalgebra::DMatrix<f64>)> {
            Vec::new()
        }
        fn whipple_reduction(&self) -> crate::WhippleParameters {
            crate::WhippleParameters::benchmark()
        }
        fn system_lean_row(&self) -> nalgebra::DVector<f64> {
            nalgebra::DVector::zeros(2)
        }
    }

    #[test]
    fn a_real_crossing_just_after_a_split_is_found() {
        // Split at 1.003, crossing at 1.003 + 0.05² = 1.0055, both inside the grid
        // cell [1.00, 1.01]: at 1.00 there is no real root to bracket with, so
        // the crossing is bracketed only by the sample just after the split.
        let model = SplitThenCrossing {
            merge: 1.003,
            alpha: -0.05,
        };
        let search = SpeedSearch {
            min: 0.0,
            max: 2.0,
            step: 0.01,
        };
        let speeds = critical_speeds(&model, &search).expect("speeds");
        assert_eq!(speeds.merges.len(), 1);
        assert!((speeds.merges[0].speed - 1.003).abs() < 1e-9);
        assert!(!speeds.merges[0].forms_pair);
        let capsize = speeds.capsize.expect("the real root's crossing");
        assert!((capsize - 1.0055).abs() < 1e-9, "{capsize}");
        assert_eq!(speeds.real_crossings.len(), 1);
        assert_eq!(
            speeds.stable_ranges,
            vec![StableRange {
                from: 0.0,
                to: Some(capsize)
            }]
        );
    }

    #[test]
    fn a_search_may_start_stable_or_next_to_a_crossing() {
        let model = WhippleModel::benchmark();
        // Between weave (4.2924 m/s) and capsize (6.0243 m/s) the benchmark is
        // stable: a search from 5 m/s starts in a stable range.
        let from_five = SpeedSearch {
            min: 5.0,
            max: 8.0,
            step: 0.01,
        };
        let speeds = critical_speeds(&model, &from_five).expect("speeds");
        let capsize = speeds.capsize.expect("capsize");
        assert!((capsize - 6.02426201538837).abs() < 1e-9);
        assert_eq!(
            speeds.stable_ranges,
            vec![StableRange {
                from: 5.0,
                to: Some(capsize)
            }]
        );
        // The weave crossing in the search's first grid cell is a crossing (only a
        // mode marginal at the start itself is not).
        let next_to_weave = SpeedSearch {
            min: 4.285,
            max: 5.0,
            step: 0.01,
        };
        let speeds = critical_speeds(&model, &next_to_weave).expect("speeds");
        let weave = speeds.weave.expect("weave in the first cell");
        assert!((weave - 4.29238253634111).abs() < 1e-9, "{weave}");
    }
}
