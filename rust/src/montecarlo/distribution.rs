//! Distributions of the quantities a study draws, and the per-sample random
//! streams they are drawn from.
//!
//! Seeding. A study has one root seed; sample i draws from its own generator,
//! seeded with a hash of (root, i) ([`sample_seed`]). A sample's inputs therefore
//! depend on nothing but the root seed and its index: the same for any thread
//! count, any chunking and on any machine of a cluster.

use crate::error::{Error, Result};
use crate::rng::Rng;

use super::value::Value;

/// Most values of one grid list, and most cells of a study's whole grid.
pub const MAX_GRID: usize = 1_000_000;
/// Rejection attempts of a truncated normal before the draw counts as invalid.
pub const MAX_REJECTIONS: usize = 1000;

/// The SplitMix64 output function (Steele, Lea & Flood 2014): a bijective
/// 64-bit mixer.
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Seed of sample `index`'s generator under `root`: two rounds of the
/// SplitMix64 mixer, so neighbouring indices and roots give unrelated streams.
pub fn sample_seed(root: u64, index: u64) -> u64 {
    mix64(mix64(root ^ 0x6A09_E667_F3BC_C908).wrapping_add(mix64(index.wrapping_add(1))))
}

/// Uniform on [0, 1) from the top 53 bits.
pub(crate) fn unit(rng: &mut Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// A distribution of one scalar.
#[derive(Debug, Clone, PartialEq)]
pub enum Distribution {
    /// Always the same value.
    Fixed(f64),
    /// Uniform on [low, high).
    Uniform { low: f64, high: f64 },
    /// Normal with mean and standard deviation.
    Normal { mean: f64, sd: f64 },
    /// exp(N(mu, sigma)): mu and sigma of the logarithm.
    LogNormal { mu: f64, sigma: f64 },
    /// Normal(mean, sd) restricted to [low, high] (by rejection).
    TruncatedNormal {
        mean: f64,
        sd: f64,
        low: f64,
        high: f64,
    },
    /// One of the values, each equally likely.
    Choice(Vec<f64>),
    /// Every value in turn: the study sweeps the grid of all grid distributions.
    Grid(Vec<f64>),
}

/// Random numbers each distribution consumes are documented in [`Distribution::draw`].
impl Distribution {
    /// Parses a distribution: a number (fixed), a list (grid), or a one-key
    /// mapping `{uniform: [low, high]}`, `{normal: [mean, sd]}`,
    /// `{lognormal: [mu, sigma]}`, `{truncated_normal: [mean, sd, low, high]}`,
    /// `{choice: [...]}`, `{fixed: x}`, `{grid: [...]}`. `label` maps strings
    /// (e.g. `left`/`right`) onto numbers where the quantity allows them.
    pub fn parse(value: &Value, name: &str, label: &dyn Fn(&str) -> Option<f64>) -> Result<Self> {
        let scalar = |v: &Value| -> Result<f64> {
            match v {
                Value::Str(s) => label(s).ok_or_else(|| {
                    Error::argument(name, format!("'{s}'"), "is not a value this quantity takes")
                }),
                other => other.finite(name),
            }
        };
        let list = |v: &Value, what: &str| -> Result<Vec<f64>> {
            let Value::List(items) = v else {
                return Err(Error::argument(
                    name,
                    v.describe(),
                    &format!("{what} needs a list"),
                ));
            };
            if items.is_empty() {
                return Err(Error::argument(name, "[]", &format!("{what} needs values")));
            }
            if items.len() > MAX_GRID {
                return Err(Error::argument(
                    name,
                    format!("{} values", items.len()),
                    &format!("{what} takes at most {MAX_GRID} values"),
                ));
            }
            items.iter().map(scalar).collect()
        };
        let params = |v: &Value, kind: &str, k: usize, names: &str| -> Result<Vec<f64>> {
            let numbers = match v {
                Value::List(items) if items.len() == k => items
                    .iter()
                    .map(|x| x.finite(name))
                    .collect::<Result<Vec<_>>>()?,
                _ => {
                    return Err(Error::argument(
                        name,
                        format!("{{{kind}: {}}}", v.describe()),
                        &format!("needs a list [{names}]"),
                    ))
                }
            };
            Ok(numbers)
        };
        let bounds = |low: f64, high: f64, kind: &str| -> Result<()> {
            if low >= high {
                let what = if low == high { "empty" } else { "inverted" };
                return Err(Error::argument(
                    name,
                    format!("{{{kind}: [{low}, {high}]}}"),
                    &format!("has {what} bounds: low must be below high"),
                ));
            }
            Ok(())
        };
        let sd = |s: f64, kind: &str, text: &str| -> Result<()> {
            if s < 0.0 {
                return Err(Error::argument(
                    name,
                    format!("{{{kind}: {text}}}"),
                    "has a negative standard deviation",
                ));
            }
            Ok(())
        };
        match value {
            Value::Num(_) | Value::Str(_) => Ok(Distribution::Fixed(scalar(value)?)),
            Value::List(_) => Ok(Distribution::Grid(list(value, "a grid")?)),
            Value::Map(map) if map.len() == 1 => {
                let (kind, spec) = map.iter().next().expect("one entry"); // ok: len checked
                match kind.as_str() {
                    "fixed" => Ok(Distribution::Fixed(scalar(spec)?)),
                    "grid" => Ok(Distribution::Grid(list(spec, "a grid")?)),
                    "choice" => Ok(Distribution::Choice(list(spec, "a choice")?)),
                    "uniform" => {
                        let p = params(spec, kind, 2, "low, high")?;
                        bounds(p[0], p[1], kind)?;
                        Ok(Distribution::Uniform {
                            low: p[0],
                            high: p[1],
                        })
                    }
                    "normal" => {
                        let p = params(spec, kind, 2, "mean, sd")?;
                        sd(p[1], kind, &format!("[{}, {}]", p[0], p[1]))?;
                        Ok(Distribution::Normal {
                            mean: p[0],
                            sd: p[1],
                        })
                    }
                    "lognormal" => {
                        let p = params(spec, kind, 2, "mu, sigma of the logarithm")?;
                        sd(p[1], kind, &format!("[{}, {}]", p[0], p[1]))?;
                        Ok(Distribution::LogNormal {
                            mu: p[0],
                            sigma: p[1],
                        })
                    }
                    "truncated_normal" => {
                        let p = params(spec, kind, 4, "mean, sd, low, high")?;
                        let text = format!("[{}, {}, {}, {}]", p[0], p[1], p[2], p[3]);
                        sd(p[1], kind, &text)?;
                        if p[1] == 0.0 {
                            return Err(Error::argument(
                                name,
                                format!("{{{kind}: {text}}}"),
                                "needs a positive standard deviation",
                            ));
                        }
                        bounds(p[2], p[3], kind)?;
                        Ok(Distribution::TruncatedNormal {
                            mean: p[0],
                            sd: p[1],
                            low: p[2],
                            high: p[3],
                        })
                    }
                    other => Err(Error::argument(
                        name,
                        format!("'{other}'"),
                        "is not a distribution (fixed, uniform, normal, lognormal, \
                         truncated_normal, choice, grid, or a list to sweep)",
                    )),
                }
            }
            other => Err(Error::argument(
                name,
                other.describe(),
                "must be a number, a list of values to sweep, or a one-key mapping \
                 such as {uniform: [low, high]}",
            )),
        }
    }

    /// The grid values, if this is a grid.
    pub fn grid(&self) -> Option<&[f64]> {
        match self {
            Distribution::Grid(values) => Some(values),
            _ => None,
        }
    }

    /// Whether the value varies from sample to sample.
    pub fn varies(&self) -> bool {
        match self {
            Distribution::Fixed(_) => false,
            Distribution::Grid(v) | Distribution::Choice(v) => v.len() > 1,
            Distribution::Normal { sd, .. } => *sd > 0.0,
            Distribution::LogNormal { sigma, .. } => *sigma > 0.0,
            _ => true,
        }
    }

    /// The nominal value (for a rider who does not know the drawn bicycle, and
    /// for reports): the fixed value, the midpoint, the mean or median, the
    /// first value of a grid or choice.
    pub fn nominal(&self) -> f64 {
        match self {
            Distribution::Fixed(x) => *x,
            Distribution::Uniform { low, high } => 0.5 * (low + high),
            Distribution::Normal { mean, .. } => *mean,
            Distribution::LogNormal { mu, .. } => mu.exp(),
            Distribution::TruncatedNormal {
                mean, low, high, ..
            } => mean.clamp(*low, *high),
            Distribution::Choice(v) | Distribution::Grid(v) => v[0],
        }
    }

    /// One draw. Fixed and grid values consume nothing (a grid value comes from
    /// the sample's grid cell, `cell`); uniform and choice one 64-bit word;
    /// normal and log-normal two (one Box–Muller deviate); a truncated normal two
    /// per attempt. None when a truncated normal rejected [`MAX_REJECTIONS`] times.
    pub fn draw(&self, rng: &mut Rng, cell: usize) -> Option<f64> {
        match self {
            Distribution::Fixed(x) => Some(*x),
            Distribution::Grid(v) => Some(v[cell]),
            Distribution::Uniform { low, high } => Some(low + (high - low) * unit(rng)),
            Distribution::Normal { mean, sd } => Some(mean + sd * rng.next_normal()),
            Distribution::LogNormal { mu, sigma } => Some((mu + sigma * rng.next_normal()).exp()),
            Distribution::TruncatedNormal {
                mean,
                sd,
                low,
                high,
            } => (0..MAX_REJECTIONS)
                .map(|_| mean + sd * rng.next_normal())
                .find(|x| x >= low && x <= high),
            Distribution::Choice(v) => {
                let i = ((unit(rng) * v.len() as f64) as usize).min(v.len() - 1);
                Some(v[i])
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn parse(v: Value) -> Result<Distribution> {
        Distribution::parse(&v, "x", &|_| None)
    }

    fn one(kind: &str, numbers: &[f64]) -> Value {
        let mut m = BTreeMap::new();
        m.insert(
            kind.to_string(),
            Value::List(numbers.iter().map(|&x| Value::Num(x)).collect()),
        );
        Value::Map(m)
    }

    #[test]
    fn bad_specs_name_the_problem() {
        for (v, text) in [
            (one("uniform", &[1.0, 1.0]), "empty"),
            (one("uniform", &[2.0, 1.0]), "inverted"),
            (one("normal", &[0.0, -1.0]), "negative standard deviation"),
            (one("truncated_normal", &[0.0, 1.0, 3.0, 2.0]), "inverted"),
            (one("gamma", &[1.0, 1.0]), "not a distribution"),
            (Value::List(vec![]), "needs values"),
        ] {
            let message = parse(v).expect_err("bad").to_string();
            assert!(
                message.contains(text) && message.starts_with("x"),
                "{message}"
            );
        }
    }

    #[test]
    fn draws_stay_in_their_support_and_have_the_right_moments() {
        let mut rng = Rng::new(sample_seed(1, 2));
        let u = parse(one("uniform", &[2.0, 3.0])).expect("u");
        let t = parse(one("truncated_normal", &[0.0, 1.0, -0.5, 0.5])).expect("t");
        let n = 20_000;
        let mut sum = 0.0;
        for _ in 0..n {
            let x = u.draw(&mut rng, 0).expect("u");
            assert!((2.0..3.0).contains(&x));
            sum += x;
            let y = t.draw(&mut rng, 0).expect("t");
            assert!((-0.5..=0.5).contains(&y));
        }
        assert!((sum / n as f64 - 2.5).abs() < 0.01);
    }

    #[test]
    fn sample_seeds_differ_and_repeat() {
        assert_eq!(sample_seed(3, 4), sample_seed(3, 4));
        assert_ne!(sample_seed(3, 4), sample_seed(3, 5));
        assert_ne!(sample_seed(3, 4), sample_seed(4, 4));
    }
}
