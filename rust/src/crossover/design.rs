//! The crossover rider's gains by successive loop closure (Hess, Moore &
//! Hubbard 2012; HumanControl's `exact_gains`, tag `dissertation`), innermost
//! loop first, each with the inner loops closed.
//!
//! * δ and φ̇ loops: the gain at which the closed loop T = s_j / c_j has a
//!   resonant peak (the neuromuscular mode) `peak_ratio` (√10, 10 dB) above the
//!   flat part below it. HumanControl's `delta_mag_closed` finds that on a grid
//!   by differences; here it is continuous: on ω ∈ [0.01, 100] rad/s the peak is
//!   the global maximum of |T|, refined to the zero of d|T|/d ln ω; the flat point
//!   is the local minimum of d|T|/d ln ω below it — from the largest
//!   d²|T|/d ln ω² below the peak, the nearest crossing of d²|T|/d ln ω² from
//!   negative to positive further down — refined to that zero. Without such a
//!   crossing the δ loop takes the steepest descent of |T| below the peak (the
//!   minimum of d|T|/d ln ω) and the φ̇ loop |T| at 3 rad/s, as HumanControl does.
//! * the resonance the criterion shapes reaches the imaginary axis at the
//!   highest phase crossover ω* of the unit-gain open loop L below the
//!   neuromuscular frequency, at the gain k* = −1/L(jω*): that fixes the gain's
//!   sign (kδ > 0; kφ̇ < 0 with steer input, > 0 with roll input) and bounds its
//!   magnitude. The magnitude is scanned over eight decades around 1/|L(j ω_nm)|
//!   (ten per decade); the ratio rises with the gain to a pole at k* and only
//!   falls beyond (the loop then unstable at that mode). The gain is the
//!   crossing of the target with the ratio rising at the largest scanned gain
//!   below |k*| — the one just below that pole — bracketed by the scan and
//!   narrowed by Brent's method. That is the root HumanControl's `fzero` finds
//!   from its gains file: at 3.6 m/s a second, spurious crossing exists at
//!   kδ ≈ 2, on the weave's peak; near the weave speed (4.3 m/s) the lightly
//!   damped weave makes the ratio huge at small gains; on slipping tyres (the
//!   detailed model) the steer torque's high-frequency effect on the roll rate
//!   has the other sign and a tyre mode near 55 rad/s peaks at larger gains;
//!   this rule takes none of them.
//! * φ, ψ, y loops: k = 1/|L(j ω_c)|, L the loop's open loop at unit gain with
//!   the inner loops closed, ω_c the loop's crossover.
//!
//! The δ and φ̇ closed loops are unstable on their own (a steer servo and roll
//! rate damping do not hold the roll angle); from the φ loop on, every closed
//! loop must be stable, else the design fails naming the speed and the loop.

use super::loops::{
    closed_response, magnitude, unit_open_response, LoopPlant, ResponseAt, Responses, LOOP_NAMES,
};
use super::properties::{CrossoverGains, CrossoverProperties};
use crate::error::{fmt_value, Error, Result};
use crate::models::LinearModel;
use crate::roots::brent;

/// The grid locating the inner loops' peak and flat point: 10^(−2..2) rad/s,
/// 100 points a decade (HumanControl's range; its 1000-point grid differs in
/// density only, and the refinement makes the result independent of it).
pub const GRID_DECADES: (f64, f64) = (-2.0, 2.0);
/// Points of the locating grid.
pub const GRID_POINTS: usize = 401;
/// The φ̇ loop's flat point when |T| has no local slope minimum below its peak
/// [rad/s] (HumanControl's `wMid`).
pub const ROLL_RATE_FALLBACK: f64 = 3.0;
/// The gain scan: |k| from 10^−4 to 10^4 times 1/|L(j ω_nm)|.
pub const SCAN_DECADES: f64 = 4.0;
/// Scanned gains per decade.
pub const SCAN_PER_DECADE: usize = 10;
/// Tolerance of the frequency refinements, in ln ω.
const LOG_OMEGA_TOL: f64 = 1e-12;
/// Relative tolerance of the gain.
const GAIN_RTOL: f64 = 1e-14;
/// Largest relative miss of the peak ratio at the converged gain; a continuous
/// crossing misses by about GAIN_RTOL, a jump across the target by far more.
const JUMP_TOLERANCE: f64 = 1e-6;

/// The locating grid [rad/s].
pub fn grid() -> Vec<f64> {
    let (lo, hi) = GRID_DECADES;
    (0..GRID_POINTS)
        .map(|i| 10f64.powf(lo + (hi - lo) * i as f64 / (GRID_POINTS - 1) as f64))
        .collect()
}

/// The open plant's responses on the locating grid.
pub(crate) struct GridResponses {
    log_omega: Vec<f64>,
    at: Vec<ResponseAt>,
}

impl GridResponses {
    pub(crate) fn new(responses: &Responses) -> Result<GridResponses> {
        let omegas = grid();
        let at = omegas
            .iter()
            .map(|&w| responses.at(w))
            .collect::<Result<Vec<_>>>()?;
        Ok(GridResponses {
            log_omega: omegas.iter().map(|w| w.ln()).collect(),
            at,
        })
    }
}

enum Flat {
    /// A crossing of the second derivative from negative to positive between
    /// grid points i − 1 and i.
    Crossing(usize),
    /// The steepest descent at grid point i (δ loop without a crossing).
    Steepest(usize),
    /// |T| at [`ROLL_RATE_FALLBACK`] (φ̇ loop without a crossing).
    Fixed,
}

/// The ratio of the closed loop's resonant peak to its flat part, or None when
/// |T| has no interior peak on the grid (or, for the φ̇ loop without a slope
/// minimum, a peak below 3 rad/s). `refine` off keeps the grid's points (the
/// scan); on, refines the peak and the flat point.
fn peak_ratio(
    plant: &LoopPlant,
    responses: &Responses,
    grid: &GridResponses,
    gains: &[f64; 5],
    j: usize,
    refine: bool,
) -> Result<Option<f64>> {
    let mags: Vec<[f64; 3]> = grid
        .at
        .iter()
        .map(|h| magnitude(&closed_response(plant, gains, j, h)))
        .collect();
    let u = &grid.log_omega;
    let last = mags.len() - 1;
    let mut ip = 0;
    for (i, m) in mags.iter().enumerate() {
        if m[0] > mags[ip][0] {
            ip = i;
        }
    }
    if ip == 0 || ip == last || mags.iter().any(|m| !m.iter().all(|x| x.is_finite())) {
        return Ok(None);
    }
    let mut imax = 0;
    for i in 0..=ip {
        if mags[i][2] > mags[imax][2] {
            imax = i;
        }
    }
    let mut flat = None;
    for i in (1..=imax).rev() {
        if mags[i - 1][2] < 0.0 && mags[i][2] > 0.0 {
            flat = Some(Flat::Crossing(i));
            break;
        }
    }
    let flat = match flat {
        Some(f) => f,
        None if j == 0 => {
            let mut i_min = 0;
            for i in 0..=ip {
                if mags[i][1] < mags[i_min][1] {
                    i_min = i;
                }
            }
            Flat::Steepest(i_min)
        }
        None if ROLL_RATE_FALLBACK.ln() < u[ip] => Flat::Fixed,
        None => return Ok(None),
    };
    let at = |x: f64| -> Result<[f64; 3]> {
        let h = responses.at(x.exp())?;
        Ok(magnitude(&closed_response(plant, gains, j, &h)))
    };
    if !refine {
        let low = match flat {
            Flat::Crossing(i) | Flat::Steepest(i) => mags[i][0],
            Flat::Fixed => at(ROLL_RATE_FALLBACK.ln())?[0],
        };
        return Ok(Some(mags[ip][0] / low));
    }
    let root = |k: usize, lo: f64, hi: f64| -> Result<f64> {
        let mut failure = None;
        let x = brent(
            |x| match at(x) {
                Ok(m) => m[k],
                Err(e) => {
                    failure.get_or_insert(e);
                    f64::NAN
                }
            },
            lo,
            hi,
            LOG_OMEGA_TOL,
        );
        if let Some(e) = failure {
            return Err(e);
        }
        x.map_err(|e| {
            Error::Numerical(format!(
                "refining the {} loop's peak at speed = {} m/s: {e}",
                LOOP_NAMES[j],
                fmt_value(plant.speed)
            ))
        })
    };
    let top = if mags[ip - 1][1] > 0.0 && mags[ip + 1][1] < 0.0 {
        at(root(1, u[ip - 1], u[ip + 1])?)?[0]
    } else {
        mags[ip][0]
    };
    let low = match flat {
        Flat::Crossing(i) => at(root(2, u[i - 1], u[i])?)?[0],
        Flat::Steepest(i) => {
            if i > 0 && i < ip && mags[i - 1][2] < 0.0 && mags[i + 1][2] > 0.0 {
                at(root(2, u[i - 1], u[i + 1])?)?[0]
            } else {
                mags[i][0]
            }
        }
        Flat::Fixed => at(ROLL_RATE_FALLBACK.ln())?[0],
    };
    Ok(Some(top / low))
}

/// The sign and magnitude of the gain at which the loop's neuromuscular
/// resonance reaches the imaginary axis: at the highest phase crossover of the
/// unit-gain open loop L below the neuromuscular frequency (Im L changes sign
/// between grid points, interpolated linearly), 1 + k L = 0 for k = −1/L.
fn resonance(
    plant: &LoopPlant,
    grid: &GridResponses,
    gains: &[f64; 5],
    j: usize,
    neuromuscular_frequency: f64,
) -> Option<(f64, f64)> {
    let unit: Vec<_> = grid
        .at
        .iter()
        .map(|h| unit_open_response(plant, gains, j, h))
        .collect();
    let limit = neuromuscular_frequency.ln();
    let i = (0..unit.len() - 1)
        .rev()
        .find(|&i| grid.log_omega[i + 1] < limit && (unit[i].im < 0.0) != (unit[i + 1].im < 0.0))?;
    let t = unit[i].im / (unit[i].im - unit[i + 1].im);
    let at = unit[i] + (unit[i + 1] - unit[i]) * t;
    let critical = 1.0 / at.re.abs();
    critical.is_finite().then(|| (-at.re.signum(), critical))
}

fn no_gain(plant: &LoopPlant, j: usize, why: &str) -> Error {
    Error::InvalidSpeed {
        value: plant.speed,
        reason: format!("admits no crossover-rider {} gain: {why}", LOOP_NAMES[j]),
    }
}

/// The δ or φ̇ loop's gain.
fn inner_gain(
    plant: &LoopPlant,
    responses: &Responses,
    grid: &GridResponses,
    gains: &[f64; 5],
    j: usize,
    target: f64,
    neuromuscular_frequency: f64,
) -> Result<f64> {
    let (sign, critical) =
        resonance(plant, grid, gains, j, neuromuscular_frequency).ok_or_else(|| {
            no_gain(
                plant,
                j,
                "its open loop has no phase crossover below the neuromuscular frequency \
                 (no resonance for the criterion to shape)",
            )
        })?;
    let at_nm = unit_open_response(plant, gains, j, &responses.at(neuromuscular_frequency)?);
    let scale = 1.0 / at_nm.norm();
    if !(scale.is_finite() && scale > 0.0) {
        return Err(no_gain(
            plant,
            j,
            "its open loop vanishes at the neuromuscular frequency",
        ));
    }
    let excess = |k: f64, refine: bool| -> Result<f64> {
        let mut g = *gains;
        g[j] = k;
        Ok(match peak_ratio(plant, responses, grid, &g, j, refine)? {
            Some(r) => r - target,
            None => -1.0,
        })
    };
    let steps = (2.0 * SCAN_DECADES * SCAN_PER_DECADE as f64).round() as usize;
    let candidates: Vec<f64> = (0..=steps)
        .map(|i| {
            let e = -SCAN_DECADES + i as f64 / SCAN_PER_DECADE as f64;
            sign * scale * 10f64.powf(e)
        })
        .collect();
    let values = candidates
        .iter()
        .map(|&k| excess(k, false))
        .collect::<Result<Vec<f64>>>()?;
    let i = (0..steps)
        .rev()
        .find(|&i| values[i] < 0.0 && values[i + 1] >= 0.0 && candidates[i].abs() < critical)
        .ok_or_else(|| {
            let largest = values.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v));
            no_gain(
                plant,
                j,
                &if largest < 0.0 {
                    format!(
                        "no gain from {} to {} gives a resonant peak {} times the flat part",
                        fmt_value(candidates[0]),
                        fmt_value(candidates[steps]),
                        fmt_value(target)
                    )
                } else {
                    "the resonant peak exceeds the target already at the smallest gain scanned"
                        .to_string()
                },
            )
        })?;
    // The refined ratio differs from the grid's by the refinement, so its
    // crossing can lie just outside the scan's bracket: widen it, below
    // towards the smallest gain and above towards the scan's largest ratio,
    // until the refined ratio changes sign across it.
    let (mut i_lo, mut i_hi) = (i, i + 1);
    while excess(candidates[i_lo], true)? >= 0.0 {
        if i_lo == 0 {
            return Err(no_gain(
                plant,
                j,
                "the refined peak ratio exceeds the target at the smallest gain scanned",
            ));
        }
        i_lo -= 1;
    }
    while excess(candidates[i_hi], true)? < 0.0 {
        if i_hi >= steps {
            return Err(no_gain(
                plant,
                j,
                "the refined peak ratio stays below the target up to the largest gain scanned",
            ));
        }
        i_hi += 1;
    }
    let (lo, hi) = (candidates[i_lo], candidates[i_hi]);
    let mut failure = None;
    let k = brent(
        |k| match excess(k, true) {
            Ok(v) => v,
            Err(e) => {
                failure.get_or_insert(e);
                f64::NAN
            }
        },
        lo,
        hi,
        GAIN_RTOL * hi.abs(),
    );
    if let Some(e) = failure {
        return Err(e);
    }
    let k = k.map_err(|e| no_gain(plant, j, &e.to_string()))?;
    // Brent's method also converges onto a jump of the ratio across the target
    // (where the peak stops being interior, or the flat point switches between
    // two minima of the slope): that gain meets no criterion, so it is refused.
    let residual = excess(k, true)?;
    if residual.is_nan() || residual.abs() > JUMP_TOLERANCE * target {
        return Err(no_gain(
            plant,
            j,
            &format!(
                "the peak ratio jumps across {} at the gain {} instead of reaching it \
                 (it is {} there)",
                fmt_value(target),
                fmt_value(k),
                if residual == -1.0 {
                    "undefined: the peak is not interior".to_string()
                } else {
                    fmt_value(residual + target)
                }
            ),
        ));
    }
    Ok(k)
}

/// The gains on a loop plant already built (for the bindings and the loop
/// systems, which need the plant too).
pub fn design_on(plant: &LoopPlant, p: &CrossoverProperties) -> Result<CrossoverGains> {
    if let Some(gains) = p.gains {
        return Ok(gains);
    }
    let responses = Responses::new(plant);
    let grid = GridResponses::new(&responses)?;
    let crossovers = p.crossovers();
    let mut gains = [1.0; 5];
    for &j in plant.loops() {
        if j <= 1 {
            gains[j] = inner_gain(
                plant,
                &responses,
                &grid,
                &gains,
                j,
                p.peak_ratio,
                p.neuromuscular_frequency,
            )?;
            continue;
        }
        let omega = crossovers[j - 2];
        let open = unit_open_response(plant, &gains, j, &responses.at(omega)?).norm();
        if !(open.is_finite() && open > 0.0) {
            return Err(no_gain(
                plant,
                j,
                &format!(
                    "its open loop vanishes at the crossover {} rad/s",
                    fmt_value(omega)
                ),
            ));
        }
        gains[j] = 1.0 / open;
        if !plant.closed_stable(&gains, j)? {
            return Err(no_gain(
                plant,
                j,
                &format!(
                    "with a crossover at {} rad/s the closed loop up to the {} loop is unstable",
                    fmt_value(omega),
                    LOOP_NAMES[j]
                ),
            ));
        }
    }
    Ok(CrossoverGains::from_values(gains))
}

/// The five loop gains of the crossover rider on `model` at `speed` (the
/// given gains if `p.gains` is set). With roll input the δ loop is absent and
/// `delta` is 1 (HumanControl's `BenchmarkRollGains.txt` value, a unit forward
/// gain the roll rider does not use).
pub fn design_gains(
    model: &dyn LinearModel,
    speed: f64,
    p: &CrossoverProperties,
) -> Result<CrossoverGains> {
    p.validate()?;
    let plant = LoopPlant::new(model, speed, p)?;
    design_on(&plant, p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::crossover::properties::ControlInput;
    use crate::models::WhippleModel;

    /// HumanControl's `gains/BenchmarkSteerGains.txt` (tag `dissertation`), the
    /// rows its procedure computed: speed, kδ, kφ̇, kφ, kψ, kY.
    const HUMANCONTROL: [[f64; 6]; 4] = [
        [3.6, 33.1311, -0.0535, 19.8266, 0.1056, 0.1338],
        [4.8, 44.6406, -0.0529, 13.2253, 0.1720, 0.1001],
        [5.0, 46.5457, -0.0522, 12.6611, 0.1849, 0.0959],
        [8.34, 78.2238, -0.0388, 9.2493, 0.4676, 0.0571],
    ];

    #[test]
    fn benchmark_gains_are_humancontrols_within_one_percent() {
        let model = WhippleModel::benchmark();
        for row in HUMANCONTROL {
            let gains = design_gains(&model, row[0], &CrossoverProperties::default())
                .expect("design")
                .values();
            for (k, (&ours, &theirs)) in gains.iter().zip(&row[1..]).enumerate() {
                let error = (ours / theirs - 1.0).abs();
                assert!(
                    error < 0.01,
                    "{} m/s {}: {ours} vs {theirs}",
                    row[0],
                    LOOP_NAMES[k]
                );
            }
        }
    }

    #[test]
    fn every_closed_loop_from_the_roll_loop_on_is_stable() {
        let model = WhippleModel::benchmark();
        let p = CrossoverProperties::default();
        for speed in [2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0] {
            let plant = LoopPlant::new(&model, speed, &p).expect("plant");
            let gains = design_on(&plant, &p).expect("design").values();
            for upto in 2..5 {
                assert!(
                    plant.closed_stable(&gains, upto).expect("eig"),
                    "{speed} {upto}"
                );
            }
        }
    }

    #[test]
    fn the_roll_rider_designs_its_four_loops() {
        let model = WhippleModel::benchmark();
        let p = CrossoverProperties {
            input: ControlInput::Roll,
            ..Default::default()
        };
        let gains = design_gains(&model, 6.0, &p).expect("roll design");
        assert_eq!(gains.delta, 1.0);
        assert!(gains.roll_rate > 0.0, "{gains:?}");
    }

    #[test]
    fn a_speed_without_a_roll_rate_gain_is_named() {
        // At 2 m/s the δ loop's 10 dB peak already puts φ̇/δ_c's peak 3.27 times
        // above its flat part, and a roll-rate gain only raises it: no gain
        // meets the criterion (HumanControl warns that its φ̇ loop "often has a
        // hard time converging" below 2.5 m/s).
        let err = design_gains(
            &WhippleModel::benchmark(),
            2.0,
            &CrossoverProperties::default(),
        )
        .expect_err("no gain");
        let text = err.to_string();
        assert!(text.starts_with("speed = 2 m/s"), "{text}");
        assert!(text.contains("roll_rate"), "{text}");
    }

    #[test]
    fn grid_spans_humancontrols_range() {
        let g = grid();
        assert_eq!(g.len(), GRID_POINTS);
        assert!((g[0] - 0.01).abs() < 1e-15 && (g[GRID_POINTS - 1] - 100.0).abs() < 1e-12);
    }
}
