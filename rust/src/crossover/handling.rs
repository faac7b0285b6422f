//! The handling-quality metric of Hess, Moore & Hubbard (2012), as HumanControl
//! computes it (`generate_data.m`, "handling quality"; `handling_vs_speed.m`).
//!
//! With the δ, φ̇ and φ loops closed, the roll command φ_c is driven through
//! F(s) = 400/(s² + 40 s + 400) and the output is (1/kφ)(φ̇ + δ/kφ̇) (roll input:
//! (1/kφ) φ̇) — in HumanControl's Simulink model the handling switch feeds
//! φ̇ + δ/kφ̇ back into the φ̇ loop in place of φ̇ and opens the δ loop, which is
//! the same loop. HQM(ω) is that transfer function's magnitude. Its peak is
//! taken on HumanControl's grid `linspace(0.01, 40, 200)` rad/s and refined to
//! the zero of its slope. With roll input kφ is first rescaled to a 2 rad/s
//! crossover, as HumanControl does. Levels: 1 below 5, 2 from 5 to 8, 3 above 8.

use num_complex::Complex64;

use super::loops::{unit_open_response, LoopPlant, ResponseAt, Responses};
use super::properties::{ControlInput, CrossoverGains};
use crate::error::{fmt_value, Error, Result};
use crate::roots::brent;

/// Natural frequency of the handling-quality filter F(s) [rad/s] (critically
/// damped: 400/(s² + 40 s + 400)).
pub const FILTER_FREQUENCY: f64 = 20.0;
/// The φ loop's crossover the metric is computed at [rad/s].
pub const ROLL_CROSSOVER: f64 = 2.0;
/// HumanControl's grid of the peak: from, to [rad/s] and points.
pub const PEAK_GRID: (f64, f64, usize) = (0.01, 40.0, 200);
/// Upper bounds of levels 1 and 2 (Hess et al. 2012).
pub const LEVEL_BOUNDS: (f64, f64) = (5.0, 8.0);

/// The metric at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct HandlingQuality {
    /// The frequencies asked for [rad/s].
    pub frequencies: Vec<f64>,
    /// HQM at each of them.
    pub magnitude: Vec<f64>,
    /// The peak of HQM over [0.01, 40] rad/s.
    pub peak: f64,
    /// Its frequency [rad/s].
    pub peak_frequency: f64,
    /// The handling level of the peak (1, 2 or 3).
    pub level: u8,
    /// The gains the metric was computed with (kφ as designed, before any
    /// rescaling for roll input).
    pub gains: CrossoverGains,
}

/// The level of a peak value.
pub fn level(peak: f64) -> u8 {
    if peak < LEVEL_BOUNDS.0 {
        1
    } else if peak <= LEVEL_BOUNDS.1 {
        2
    } else {
        3
    }
}

/// HQM(jω) and its derivative with respect to ln ω.
fn metric(plant: &LoopPlant, gains: &[f64; 5], h: &ResponseAt, omega: f64) -> [f64; 2] {
    let p = plant.products(gains);
    let mut den = [Complex64::new(1.0, 0.0), Complex64::new(0.0, 0.0)];
    for &l in plant.loops().iter().filter(|&&l| l <= 2) {
        for k in 0..2 {
            den[k] += h[l][k] * p[l];
        }
    }
    let mut num = [Complex64::new(0.0, 0.0); 2];
    for k in 0..2 {
        num[k] = h[1][k];
        if plant.input == ControlInput::Steer {
            num[k] += h[0][k] / gains[1];
        }
        num[k] *= p[2] / gains[2];
    }
    let s = Complex64::new(0.0, omega);
    let w2 = FILTER_FREQUENCY * FILTER_FREQUENCY;
    let poly = s * s + s * (2.0 * FILTER_FREQUENCY) + w2;
    let f = w2 / poly;
    // dF/d ln ω = s F'(s) = −s F (2 s + 2 ω_f) / poly.
    let df = -s * f * (s * 2.0 + 2.0 * FILTER_FREQUENCY) / poly;
    let x = num[0] / den[0];
    let dx = (num[1] - x * den[1]) / den[0];
    let q = f * x;
    let dq = df * x + f * dx;
    let m = q.norm();
    [m, (q.conj() * dq).re / m]
}

/// The gains the metric uses: as designed, with kφ moved to a 2 rad/s crossover
/// for roll input.
fn metric_gains(
    plant: &LoopPlant,
    responses: &Responses,
    gains: &CrossoverGains,
) -> Result<[f64; 5]> {
    let mut g = gains.values();
    if plant.input == ControlInput::Roll {
        let open = unit_open_response(plant, &g, 2, &responses.at(ROLL_CROSSOVER)?).norm();
        if !(open.is_finite() && open > 0.0) {
            return Err(Error::Numerical(
                "the roll loop's open loop vanishes at 2 rad/s".into(),
            ));
        }
        g[2] = 1.0 / open;
    }
    for (name, value) in CrossoverGains::NAMES.iter().zip(g).skip(1).take(2) {
        if value == 0.0 {
            return Err(Error::argument(
                &format!("gains['{name}']"),
                0,
                "must be non-zero for the handling-quality metric (it divides by it)",
            ));
        }
    }
    Ok(g)
}

/// The handling-quality metric of the rider with `gains` on `plant` at the
/// `frequencies` [rad/s] (each positive and finite), with its peak.
pub fn handling_quality(
    plant: &LoopPlant,
    gains: &CrossoverGains,
    frequencies: &[f64],
) -> Result<HandlingQuality> {
    for &w in frequencies {
        if !(w > 0.0 && w.is_finite()) {
            return Err(Error::argument(
                "frequency",
                fmt_value(w),
                "must be positive and finite [rad/s]",
            ));
        }
    }
    let responses = Responses::new(plant);
    let g = metric_gains(plant, &responses, gains)?;
    let at = |w: f64| -> Result<[f64; 2]> { Ok(metric(plant, &g, &responses.at(w)?, w)) };
    let magnitude = frequencies
        .iter()
        .map(|&w| at(w).map(|m| m[0]))
        .collect::<Result<Vec<f64>>>()?;
    let (lo, hi, count) = PEAK_GRID;
    let grid: Vec<f64> = (0..count)
        .map(|i| lo + (hi - lo) * i as f64 / (count - 1) as f64)
        .collect();
    let values = grid.iter().map(|&w| at(w)).collect::<Result<Vec<_>>>()?;
    let mut ip = 0;
    for (i, v) in values.iter().enumerate() {
        if v[0] > values[ip][0] {
            ip = i;
        }
    }
    let (mut peak, mut peak_frequency) = (values[ip][0], grid[ip]);
    if ip > 0 && ip + 1 < count && values[ip - 1][1] > 0.0 && values[ip + 1][1] < 0.0 {
        let mut failure = None;
        let root = brent(
            |u| match at(u.exp()) {
                Ok(m) => m[1],
                Err(e) => {
                    failure.get_or_insert(e);
                    f64::NAN
                }
            },
            grid[ip - 1].ln(),
            grid[ip + 1].ln(),
            1e-12,
        );
        if let Some(e) = failure {
            return Err(e);
        }
        let w = root
            .map_err(|e| Error::Numerical(format!("refining the handling-quality peak: {e}")))?
            .exp();
        let m = at(w)?[0];
        if m >= peak {
            peak = m;
            peak_frequency = w;
        }
    }
    if !peak.is_finite() {
        return Err(Error::Numerical(
            "the handling-quality metric is not finite".into(),
        ));
    }
    Ok(HandlingQuality {
        frequencies: frequencies.to_vec(),
        magnitude,
        peak,
        peak_frequency,
        level: level(peak),
        gains: *gains,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::crossover::{design_on, CrossoverProperties};
    use crate::models::WhippleModel;

    #[test]
    fn levels_follow_the_bounds() {
        assert_eq!(level(4.999), 1);
        assert_eq!(level(5.0), 2);
        assert_eq!(level(8.0), 2);
        assert_eq!(level(8.001), 3);
    }

    #[test]
    fn the_peak_falls_with_speed_for_the_benchmark() {
        let model = WhippleModel::benchmark();
        let p = CrossoverProperties::default();
        let mut last = f64::INFINITY;
        for speed in [3.0, 4.0, 5.0, 6.0, 8.0, 10.0] {
            let plant = LoopPlant::new(&model, speed, &p).expect("plant");
            let gains = design_on(&plant, &p).expect("gains");
            let hq = handling_quality(&plant, &gains, &[1.0]).expect("hqm");
            assert!(hq.peak < last, "{speed}: {} after {last}", hq.peak);
            last = hq.peak;
        }
    }
}
