//! The crossover rider's properties, each with its default: the one definition
//! of every default, which the Python `CrossoverRider` reads.
//!
//! The defaults are HumanControl's (Hess, Moore & Hubbard 2012): the
//! neuromuscular low pass ω = 30 rad/s, ζ = 0.707; the inner loops' resonant
//! peak 10 dB above the flat part below it; the outer loops' crossovers 2, 1 and
//! 0.5 rad/s with steer input, 1.5, 0.75 and 0.375 rad/s with roll input; the
//! path previewed 2.75 s (steer) or 3.5 s (roll) ahead through the critically
//! damped filter 2.4²/(s² + 2·2.4 s + 2.4²).

use crate::error::{fmt_value, Error, Result};
use crate::rider::properties::within;

/// Range of the neuromuscular natural frequency accepted [rad/s]: human
/// neuromuscular dynamics lie near 10–100 rad/s. Below 0.1 rad/s the low pass
/// sits under the outer crossovers and no inner-loop peak above them exists;
/// above 1e4 rad/s it is far beyond any bicycle mode (the same range as the
/// LQ rider's, [`crate::rider::properties::NEUROMUSCULAR_FREQUENCY_RANGE`]).
pub const NEUROMUSCULAR_FREQUENCY_RANGE: (f64, f64) = (0.1, 1e4);
/// Range of the crossover frequencies and of the path filter's frequency
/// accepted [rad/s].
pub const FREQUENCY_RANGE: (f64, f64) = (1e-3, 1e3);
/// Largest preview time accepted [s] (the closed loop represents the preview as
/// a delay line; a minute ahead is no human preview).
pub const MAX_PREVIEW_TIME: f64 = 60.0;
/// Largest inner-loop peak ratio accepted (40 dB).
pub const MAX_PEAK_RATIO: f64 = 100.0;

/// The channel the crossover rider acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControlInput {
    /// Steer torque, five loops (δ, φ̇, φ, ψ, y).
    Steer,
    /// Roll torque (hands-free riding), four loops (φ̇, φ, ψ, y): no δ loop.
    Roll,
}

impl ControlInput {
    /// Every input, in the order of their names.
    pub const ALL: [ControlInput; 2] = [ControlInput::Steer, ControlInput::Roll];

    /// The input's name: `"steer"` or `"roll"`.
    pub fn name(self) -> &'static str {
        match self {
            ControlInput::Steer => "steer",
            ControlInput::Roll => "roll",
        }
    }

    /// The input named `name` (`"steer"` or `"roll"`); an error names anything else.
    pub fn from_name(name: &str) -> Result<ControlInput> {
        ControlInput::ALL
            .into_iter()
            .find(|input| input.name() == name)
            .ok_or_else(|| {
                Error::argument(
                    "input",
                    format!("'{name}'"),
                    "is unknown (inputs: steer, roll)",
                )
            })
    }

    /// The linear models' inputs this channel may drive, the first a model has
    /// being used: the steer torque; the roll torque on the rear frame (the
    /// Whipple model's `roll_torque`, HumanControl's T_φ) or, for the models with
    /// a torso, the rider's `lean_torque`.
    pub fn model_inputs(self) -> &'static [&'static str] {
        match self {
            ControlInput::Steer => &["steer_torque"],
            ControlInput::Roll => &["roll_torque", "lean_torque"],
        }
    }

    /// HumanControl's crossover frequencies of the φ, ψ and y loops [rad/s].
    pub fn default_crossovers(self) -> [f64; 3] {
        match self {
            ControlInput::Steer => [2.0, 1.0, 0.5],
            ControlInput::Roll => [1.5, 0.75, 0.375],
        }
    }

    /// HumanControl's preview time [s].
    pub fn default_preview(self) -> f64 {
        match self {
            ControlInput::Steer => 2.75,
            ControlInput::Roll => 3.5,
        }
    }
}

/// The frame the outer loops measure their signals in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CrossoverFrame {
    /// The path's frame at the front contact Q (tangent at Q's projection):
    /// rides every path, holds any straight line whatever its direction.
    Path,
    /// HumanControl's ground frame: the path's starting pose, X along its
    /// initial heading, Y to the right; the previewed point is the path point
    /// v τ_p ahead of Q along that X. Needs a path whose longitudinal
    /// coordinate increases over the run.
    Start,
}

impl CrossoverFrame {
    /// Every frame, in the order of their names.
    pub const ALL: [CrossoverFrame; 2] = [CrossoverFrame::Path, CrossoverFrame::Start];

    /// The frame's name: `"path"` or `"start"`.
    pub fn name(self) -> &'static str {
        match self {
            CrossoverFrame::Path => "path",
            CrossoverFrame::Start => "start",
        }
    }

    /// The frame named `name` (`"path"` or `"start"`); an error names anything else.
    pub fn from_name(name: &str) -> Result<CrossoverFrame> {
        CrossoverFrame::ALL
            .into_iter()
            .find(|frame| frame.name() == name)
            .ok_or_else(|| {
                Error::argument(
                    "frame",
                    format!("'{name}'"),
                    "is unknown (frames: path, start)",
                )
            })
    }
}

/// The five loop gains, innermost first (units: N m/rad for δ with steer
/// input; then rad/(rad/s), rad/rad, rad/rad, rad/m: each loop's command is the
/// next inner loop's reference).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrossoverGains {
    /// kδ, the steer-angle loop [N m/rad] (unused with roll input).
    pub delta: f64,
    /// kφ̇, the roll-rate loop (negative for the benchmark bicycle with steer input).
    pub roll_rate: f64,
    /// kφ, the roll loop.
    pub roll: f64,
    /// kψ, the heading loop.
    pub heading: f64,
    /// kY, the lateral-position loop [rad/m].
    pub lateral: f64,
}

impl CrossoverGains {
    /// The gain names, innermost first.
    pub const NAMES: [&'static str; 5] = ["delta", "roll_rate", "roll", "heading", "lateral"];

    /// The gains in the order of [`CrossoverGains::NAMES`].
    pub fn values(&self) -> [f64; 5] {
        [
            self.delta,
            self.roll_rate,
            self.roll,
            self.heading,
            self.lateral,
        ]
    }

    /// Gains from the values in the order of [`CrossoverGains::NAMES`].
    pub fn from_values(values: [f64; 5]) -> CrossoverGains {
        let [delta, roll_rate, roll, heading, lateral] = values;
        CrossoverGains {
            delta,
            roll_rate,
            roll,
            heading,
            lateral,
        }
    }
}

/// What a crossover rider is (Hess, Moore & Hubbard 2012; HumanControl).
#[derive(Debug, Clone, PartialEq)]
pub struct CrossoverProperties {
    /// The channel the rider acts on (default [`ControlInput::Steer`]).
    pub input: ControlInput,
    /// Natural frequency ω of the neuromuscular low pass G_nm [rad/s] (default 30).
    pub neuromuscular_frequency: f64,
    /// Damping ratio ζ of G_nm [-] (default 0.707).
    pub neuromuscular_damping: f64,
    /// Ratio of the inner loops' resonant peak to the flat part below it
    /// (default 10^(10/20) = √10, 10 dB).
    pub peak_ratio: f64,
    /// Crossover frequencies of the φ, ψ and y loops [rad/s]; `None` (default):
    /// [2, 1, 0.5] with steer input, [1.5, 0.75, 0.375] with roll input.
    pub crossover_frequencies: Option<[f64; 3]>,
    /// How far ahead the rider previews the path [s]; `None` (default): 2.75 s
    /// with steer input, 3.5 s with roll input.
    pub preview_time: Option<f64>,
    /// Natural frequency of the path filter on the previewed lateral position
    /// [rad/s] (default 2.4).
    pub path_filter_frequency: f64,
    /// Damping ratio of the path filter [-] (default 1).
    pub path_filter_damping: f64,
    /// Gains used as given, without a design (default `None`: designed).
    pub gains: Option<CrossoverGains>,
    /// The frame of the outer loops' signals (default [`CrossoverFrame::Path`]).
    pub frame: CrossoverFrame,
}

impl Default for CrossoverProperties {
    fn default() -> Self {
        CrossoverProperties {
            input: ControlInput::Steer,
            neuromuscular_frequency: 30.0,
            neuromuscular_damping: 0.707,
            peak_ratio: 10f64.powf(10.0 / 20.0),
            crossover_frequencies: None,
            preview_time: None,
            path_filter_frequency: 2.4,
            path_filter_damping: 1.0,
            gains: None,
            frame: CrossoverFrame::Path,
        }
    }
}

fn positive(name: &str, value: f64) -> Result<()> {
    if !(value > 0.0 && value.is_finite()) {
        return Err(Error::argument(
            name,
            fmt_value(value),
            "must be positive and finite",
        ));
    }
    Ok(())
}

impl CrossoverProperties {
    /// The property names, in the order the bindings present them.
    pub const NAMES: [&'static str; 10] = [
        "input",
        "neuromuscular_frequency",
        "neuromuscular_damping",
        "peak_ratio",
        "crossover_frequencies",
        "preview_time",
        "path_filter_frequency",
        "path_filter_damping",
        "gains",
        "frame",
    ];

    /// Checks every property; errors name the bad value.
    pub fn validate(&self) -> Result<()> {
        within(
            "neuromuscular_frequency",
            self.neuromuscular_frequency,
            NEUROMUSCULAR_FREQUENCY_RANGE,
            "rad/s",
        )?;
        positive("neuromuscular_damping", self.neuromuscular_damping)?;
        if !(self.peak_ratio > 1.0 && self.peak_ratio <= MAX_PEAK_RATIO) {
            return Err(Error::argument(
                "peak_ratio",
                fmt_value(self.peak_ratio),
                &format!(
                    "must be above 1 (a resonant peak above the flat part) and at most \
                     {MAX_PEAK_RATIO}"
                ),
            ));
        }
        if let Some(crossovers) = self.crossover_frequencies {
            for (name, value) in ["roll", "heading", "lateral"].iter().zip(crossovers) {
                within(
                    &format!("crossover_frequencies['{name}']"),
                    value,
                    FREQUENCY_RANGE,
                    "rad/s",
                )?;
            }
        }
        if let Some(preview) = self.preview_time {
            if !(0.0..=MAX_PREVIEW_TIME).contains(&preview) {
                return Err(Error::argument(
                    "preview_time",
                    fmt_value(preview),
                    &format!("must lie between 0 and {MAX_PREVIEW_TIME} s"),
                ));
            }
        }
        within(
            "path_filter_frequency",
            self.path_filter_frequency,
            FREQUENCY_RANGE,
            "rad/s",
        )?;
        positive("path_filter_damping", self.path_filter_damping)?;
        if let Some(gains) = self.gains {
            for (name, value) in CrossoverGains::NAMES.iter().zip(gains.values()) {
                if !value.is_finite() {
                    return Err(Error::argument(
                        &format!("gains['{name}']"),
                        fmt_value(value),
                        "must be finite",
                    ));
                }
            }
        }
        Ok(())
    }

    /// The crossover frequencies of the φ, ψ and y loops [rad/s], given or default.
    pub fn crossovers(&self) -> [f64; 3] {
        self.crossover_frequencies
            .unwrap_or_else(|| self.input.default_crossovers())
    }

    /// The preview time [s], given or default.
    pub fn preview(&self) -> f64 {
        self.preview_time
            .unwrap_or_else(|| self.input.default_preview())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_humancontrols() {
        let p = CrossoverProperties::default();
        p.validate().expect("defaults");
        assert_eq!(p.crossovers(), [2.0, 1.0, 0.5]);
        assert_eq!(p.preview(), 2.75);
        assert!((p.peak_ratio - 10f64.sqrt()).abs() < 1e-15);
        let roll = CrossoverProperties {
            input: ControlInput::Roll,
            ..Default::default()
        };
        assert_eq!(roll.crossovers(), [1.5, 0.75, 0.375]);
        assert_eq!(roll.preview(), 3.5);
    }

    #[test]
    fn names_round_trip_and_unknown_names_are_refused() {
        for input in ControlInput::ALL {
            assert_eq!(ControlInput::from_name(input.name()), Ok(input));
        }
        let err = ControlInput::from_name("lean").expect_err("unknown");
        assert!(err.to_string().starts_with("input = 'lean'"), "{err}");
        for frame in CrossoverFrame::ALL {
            assert_eq!(CrossoverFrame::from_name(frame.name()), Ok(frame));
        }
        let err = CrossoverFrame::from_name("ground").expect_err("unknown");
        assert!(err.to_string().starts_with("frame = 'ground'"), "{err}");
    }

    #[test]
    fn bad_values_are_named() {
        for (name, p) in [
            (
                "neuromuscular_damping",
                CrossoverProperties {
                    neuromuscular_damping: 0.0,
                    ..Default::default()
                },
            ),
            (
                "neuromuscular_frequency",
                CrossoverProperties {
                    neuromuscular_frequency: f64::NAN,
                    ..Default::default()
                },
            ),
            (
                "crossover_frequencies['heading']",
                CrossoverProperties {
                    crossover_frequencies: Some([2.0, -1.0, 0.5]),
                    ..Default::default()
                },
            ),
            (
                "peak_ratio",
                CrossoverProperties {
                    peak_ratio: 1.0,
                    ..Default::default()
                },
            ),
            (
                "preview_time",
                CrossoverProperties {
                    preview_time: Some(-0.1),
                    ..Default::default()
                },
            ),
            (
                "gains['lateral']",
                CrossoverProperties {
                    gains: Some(CrossoverGains::from_values([
                        1.0,
                        1.0,
                        1.0,
                        1.0,
                        f64::INFINITY,
                    ])),
                    ..Default::default()
                },
            ),
        ] {
            let err = p.validate().expect_err(name);
            assert!(err.to_string().starts_with(name), "{err}");
        }
    }
}
