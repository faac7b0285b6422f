//! The rider's human and control properties, each with its default: the one
//! definition of every default, which the Python `Rider` reads.

use std::collections::BTreeMap;

use crate::error::{fmt_value, Error, Result};
use crate::numerics::whole_multiple;

/// Bryson scales of the internal-model states by default (rad, rad/s): the
/// deviation of each that costs as much as `torque_scale` of torque. `lean`
/// and `lean_rate` apply only to an internal model with a torso.
pub const DEFAULT_STATE_SCALES: [(&str, f64); 6] = [
    ("roll", 0.1),
    ("steer", 0.1),
    ("roll_rate", 0.5),
    ("steer_rate", 1.0),
    ("lean", 0.1),
    ("lean_rate", 0.5),
];

/// Shortest rider sample time accepted [s] (a rider sampling faster than this
/// is no human, and the preview horizon Tp / Ts would grow without bound).
pub const MIN_SAMPLE_TIME: f64 = 1e-4;
/// Longest rider sample time accepted [s].
pub const MAX_SAMPLE_TIME: f64 = 1.0;
/// Range of the neuromuscular natural frequency accepted [rad/s]. Human
/// neuromuscular dynamics lie near 10–100 rad/s; below 0.1 rad/s the rider's
/// torque barely moves within a run and the Riccati equation has no
/// stabilising solution at low speed (measured: 1e-3 rad/s fails at 0.5 m/s),
/// and 1e4 rad/s is already beyond RK4's stability limit at a 1 ms step.
pub const NEUROMUSCULAR_FREQUENCY_RANGE: (f64, f64) = (0.1, 1e4);
/// Range of the Bryson scales of the lateral deviation [m] and of the torque
/// [N m] accepted. They set the weights 1/scale² of the LQ design; six decades
/// either side of the defaults leave the Riccati equation solvable with every
/// other weight at its default (measured from 0.5 to 20 m/s), where 1e-10 or
/// 1e10 leave it singular or without a stabilising solution. The lateral
/// deviation is the one path error that must be weighted (an unweighted path
/// integrator cannot be stabilised by the design), so its scale is finite.
pub const BRYSON_SCALE_RANGE: (f64, f64) = (1e-3, 1e3);
/// Smallest Bryson scale of the heading error and of the internal-model
/// states [their units]; these may be infinite (no weight).
pub const MIN_STATE_SCALE: f64 = 1e-3;
use crate::limits::MAX_PREVIEW_SAMPLES as MAX_HORIZON_SAMPLES;

/// The rider's human and control properties (Edelmann, Haudum & Plöchl 2015).
#[derive(Debug, Clone, PartialEq)]
pub struct RiderProperties {
    /// Perception delay τ on every measured signal [s] (default 0.1); a whole
    /// multiple of `sample_time`.
    pub perception_delay: f64,
    /// Whether the rider propagates the delayed measurement over τ with its
    /// internal model and its own past commands (default true).
    pub prediction: bool,
    /// Natural frequency ω of the neuromuscular low pass from commanded to
    /// applied torque [rad/s] (default 30).
    pub neuromuscular_frequency: f64,
    /// Damping ratio ζ of the neuromuscular low pass [-] (default 0.707).
    pub neuromuscular_damping: f64,
    /// Whether the rider's design and prediction model includes its own
    /// neuromuscular low pass (default true), whose state it knows from an
    /// efference copy of its commands: x_i = [e_y, e_ψ, x_m, T, T'] per channel.
    /// With false the design uses x_i = [e_y, e_ψ, x_m] alone; that rider does
    /// not account for the lag of its muscles and, with the default weights,
    /// cannot balance at low speed.
    pub neuromuscular_model: bool,
    /// Preview time Tp [s] (default 2); a whole multiple of `sample_time`.
    pub preview_time: f64,
    /// Rider sample time Ts [s] (default 0.01); the command is held between samples.
    pub sample_time: f64,
    /// Largest torque the rider commands on each channel [N m] (default 50).
    pub torque_limit: f64,
    /// Standard deviation of the white sensory noise added to every measured
    /// signal at each sample, in its SI unit (m, rad, rad/s) (default 0).
    pub sensory_noise: f64,
    /// Standard deviation of the white motor noise added to every commanded
    /// torque at each sample [N m] (default 0).
    pub motor_noise: f64,
    /// Seed of the noise generator (default 0).
    pub seed: u64,
    /// Input channels the rider uses, by the internal model's input names
    /// (default `["steer_torque"]`; `["lean_torque"]` is hands-free riding).
    pub inputs: Vec<String>,
    /// Bryson scale of the lateral deviation [m] (default 0.1).
    pub lateral_deviation_scale: f64,
    /// Bryson scale of the heading error [rad] (default 0.1).
    pub heading_error_scale: f64,
    /// Bryson scales of internal-model states by name, in their units; states
    /// not listed have no weight. Default [`DEFAULT_STATE_SCALES`].
    pub state_scales: BTreeMap<String, f64>,
    /// Bryson scale of every torque input [N m]; `None` (the default) scales
    /// [`DEFAULT_TORQUE_SCALE`], sized for the benchmark bicycle with its rider,
    /// with the gravitational roll stiffness of the rider's internal bicycle
    /// (see [`crate::rider::design`]), so that one rider suits a 10 kg frame and
    /// a 94 kg bicycle with rider alike.
    pub torque_scale: Option<f64>,
}

/// The Bryson torque scale of the benchmark bicycle with its rider [N m]. 5 N m
/// gives a stiffer loop that, on slipping tyres below about 3.5 m/s, goes
/// unstable at the tyre modes (about 60 rad/s) and rides a 10 Hz limit cycle held
/// only by the torque limit; 2 N m rides the detailed plant from 2 m/s with the
/// same centimetre tracking on every plant.
pub const DEFAULT_TORQUE_SCALE: f64 = 2.0;

impl Default for RiderProperties {
    fn default() -> Self {
        RiderProperties {
            perception_delay: 0.1,
            prediction: true,
            neuromuscular_frequency: 30.0,
            neuromuscular_damping: 0.707,
            neuromuscular_model: true,
            preview_time: 2.0,
            sample_time: 0.01,
            torque_limit: 50.0,
            sensory_noise: 0.0,
            motor_noise: 0.0,
            seed: 0,
            inputs: vec!["steer_torque".to_string()],
            // 0.05 m / 0.05 rad track the path to millimetres on the no-slip
            // plants but give a high-gain loop that oscillates on slipping tyres at
            // 2 m/s; 0.1 keeps centimetre tracking and is robust on all plants.
            lateral_deviation_scale: 0.1,
            heading_error_scale: 0.1,
            state_scales: DEFAULT_STATE_SCALES
                .iter()
                .map(|&(k, v)| (k.to_string(), v))
                .collect(),
            torque_scale: None,
        }
    }
}

/// One property's value, for the bindings: every property by name, in a form
/// any front end can convert without knowing the struct.
#[derive(Debug, Clone, PartialEq)]
pub enum PropertyValue {
    /// A real number.
    Real(f64),
    /// A switch.
    Switch(bool),
    /// A seed.
    Seed(u64),
    /// A list of names.
    Names(Vec<String>),
    /// Scales by name.
    Scales(BTreeMap<String, f64>),
    /// A real number, or none (a default the design works out).
    MaybeReal(Option<f64>),
}

impl PropertyValue {
    fn kind(&self) -> &'static str {
        match self {
            PropertyValue::Real(_) => "a real number",
            PropertyValue::Switch(_) => "a bool",
            PropertyValue::Seed(_) => "a non-negative integer",
            PropertyValue::Names(_) => "a list of input names",
            PropertyValue::Scales(_) => "a mapping of state names to scales",
            PropertyValue::MaybeReal(_) => "a real number or None",
        }
    }
}

fn positive(name: &str, value: f64) -> Result<()> {
    if !(value > 0.0 && value.is_finite()) {
        return Err(Error::argument(name, value, "must be positive and finite"));
    }
    Ok(())
}

fn non_negative(name: &str, value: f64) -> Result<()> {
    if !(value >= 0.0 && value.is_finite()) {
        return Err(Error::argument(
            name,
            value,
            "must be non-negative and finite",
        ));
    }
    Ok(())
}

/// Positive, possibly infinite (an infinite scale means no weight, an infinite
/// limit no limit).
fn positive_or_infinite(name: &str, value: f64) -> Result<()> {
    if value.is_nan() || value <= 0.0 {
        return Err(Error::argument(
            name,
            value,
            "must be positive (inf allowed)",
        ));
    }
    Ok(())
}

/// Within `range`, inclusive; the message names the range and the unit.
pub(crate) fn within(name: &str, value: f64, range: (f64, f64), unit: &str) -> Result<()> {
    if !(range.0..=range.1).contains(&value) {
        return Err(Error::argument(
            name,
            fmt_value(value),
            &format!("must lie between {} and {} {unit}", range.0, range.1),
        ));
    }
    Ok(())
}

/// At least `low`, possibly infinite (no weight).
fn at_least_or_infinite(name: &str, value: f64, low: f64, unit: &str) -> Result<()> {
    if value.is_nan() || value < low {
        return Err(Error::argument(
            name,
            fmt_value(value),
            &format!("must be at least {low} {unit} (inf allowed: no weight)"),
        ));
    }
    Ok(())
}

/// A whole number of rider samples of at most [`MAX_HORIZON_SAMPLES`].
fn samples(name: &str, value: f64, sample_time: f64) -> Result<usize> {
    non_negative(name, value)?;
    let n = whole_multiple(value, sample_time).ok_or_else(|| {
        Error::argument(
            name,
            value,
            &format!("must be a whole multiple of sample_time = {sample_time} s"),
        )
    })?;
    if n > MAX_HORIZON_SAMPLES {
        return Err(Error::argument(
            name,
            value,
            &format!(
                "is {n} rider samples of {sample_time} s; at most {MAX_HORIZON_SAMPLES} \
                 are accepted (shorten it or lengthen sample_time)"
            ),
        ));
    }
    Ok(n)
}

impl RiderProperties {
    /// The property names, in the order of [`RiderProperties::values`].
    pub const NAMES: [&'static str; 16] = [
        "perception_delay",
        "prediction",
        "neuromuscular_frequency",
        "neuromuscular_damping",
        "neuromuscular_model",
        "preview_time",
        "sample_time",
        "torque_limit",
        "sensory_noise",
        "motor_noise",
        "seed",
        "inputs",
        "lateral_deviation_scale",
        "heading_error_scale",
        "state_scales",
        "torque_scale",
    ];

    /// Every property by name, in the order of [`RiderProperties::NAMES`].
    pub fn values(&self) -> Vec<(&'static str, PropertyValue)> {
        use PropertyValue::*;
        vec![
            ("perception_delay", Real(self.perception_delay)),
            ("prediction", Switch(self.prediction)),
            (
                "neuromuscular_frequency",
                Real(self.neuromuscular_frequency),
            ),
            ("neuromuscular_damping", Real(self.neuromuscular_damping)),
            ("neuromuscular_model", Switch(self.neuromuscular_model)),
            ("preview_time", Real(self.preview_time)),
            ("sample_time", Real(self.sample_time)),
            ("torque_limit", Real(self.torque_limit)),
            ("sensory_noise", Real(self.sensory_noise)),
            ("motor_noise", Real(self.motor_noise)),
            ("seed", Seed(self.seed)),
            ("inputs", Names(self.inputs.clone())),
            (
                "lateral_deviation_scale",
                Real(self.lateral_deviation_scale),
            ),
            ("heading_error_scale", Real(self.heading_error_scale)),
            ("state_scales", Scales(self.state_scales.clone())),
            ("torque_scale", MaybeReal(self.torque_scale)),
        ]
    }

    /// Sets the property `name`; the value must be of the property's kind
    /// (no coercion). Ranges are checked by [`RiderProperties::validate`].
    pub fn set(&mut self, name: &str, value: PropertyValue) -> Result<()> {
        use PropertyValue::*;
        let expected = Self::default()
            .values()
            .into_iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| v.kind())
            .ok_or_else(|| {
                Error::argument(
                    "rider property",
                    format!("'{name}'"),
                    &format!("is unknown (properties: {})", Self::NAMES.join(", ")),
                )
            })?;
        let mismatch = |value: &PropertyValue| {
            Error::argument(name, format!("{value:?}"), &format!("must be {expected}"))
        };
        match (name, value) {
            ("perception_delay", Real(x)) => self.perception_delay = x,
            ("prediction", Switch(x)) => self.prediction = x,
            ("neuromuscular_frequency", Real(x)) => self.neuromuscular_frequency = x,
            ("neuromuscular_damping", Real(x)) => self.neuromuscular_damping = x,
            ("neuromuscular_model", Switch(x)) => self.neuromuscular_model = x,
            ("preview_time", Real(x)) => self.preview_time = x,
            ("sample_time", Real(x)) => self.sample_time = x,
            ("torque_limit", Real(x)) => self.torque_limit = x,
            ("sensory_noise", Real(x)) => self.sensory_noise = x,
            ("motor_noise", Real(x)) => self.motor_noise = x,
            ("seed", Seed(x)) => self.seed = x,
            ("inputs", Names(x)) => self.inputs = x,
            ("lateral_deviation_scale", Real(x)) => self.lateral_deviation_scale = x,
            ("heading_error_scale", Real(x)) => self.heading_error_scale = x,
            ("state_scales", Scales(x)) => self.state_scales = x,
            ("torque_scale", MaybeReal(x)) => self.torque_scale = x,
            (_, other) => return Err(mismatch(&other)),
        }
        Ok(())
    }

    /// Checks every property; errors name the bad value.
    pub fn validate(&self) -> Result<()> {
        positive("sample_time", self.sample_time)?;
        if !(MIN_SAMPLE_TIME..=MAX_SAMPLE_TIME).contains(&self.sample_time) {
            return Err(Error::argument(
                "sample_time",
                self.sample_time,
                &format!("must be between {MIN_SAMPLE_TIME} and {MAX_SAMPLE_TIME} s"),
            ));
        }
        samples("perception_delay", self.perception_delay, self.sample_time)?;
        samples("preview_time", self.preview_time, self.sample_time)?;
        within(
            "neuromuscular_frequency",
            self.neuromuscular_frequency,
            NEUROMUSCULAR_FREQUENCY_RANGE,
            "rad/s",
        )?;
        positive("neuromuscular_damping", self.neuromuscular_damping)?;
        positive_or_infinite("torque_limit", self.torque_limit)?;
        non_negative("sensory_noise", self.sensory_noise)?;
        non_negative("motor_noise", self.motor_noise)?;
        within(
            "lateral_deviation_scale",
            self.lateral_deviation_scale,
            BRYSON_SCALE_RANGE,
            "m",
        )?;
        at_least_or_infinite(
            "heading_error_scale",
            self.heading_error_scale,
            MIN_STATE_SCALE,
            "rad",
        )?;
        if let Some(scale) = self.torque_scale {
            within("torque_scale", scale, BRYSON_SCALE_RANGE, "N m")?;
        }
        for (name, &scale) in &self.state_scales {
            at_least_or_infinite(
                &format!("state_scales['{name}']"),
                scale,
                MIN_STATE_SCALE,
                "(rad or rad/s)",
            )?;
        }
        if self.inputs.is_empty() {
            return Err(Error::argument(
                "inputs",
                "[]",
                "the rider needs at least one input",
            ));
        }
        for (i, name) in self.inputs.iter().enumerate() {
            if self.inputs[..i].contains(name) {
                return Err(Error::argument(
                    "inputs",
                    format!("{:?}", self.inputs),
                    &format!("lists '{name}' twice"),
                ));
            }
        }
        Ok(())
    }

    /// Delay in rider samples (0 for an invalid delay: validate first).
    pub fn delay_samples(&self) -> usize {
        whole_multiple(self.perception_delay, self.sample_time).unwrap_or(0)
    }

    /// Preview horizon in rider samples (0 for an invalid horizon: validate first).
    pub fn preview_samples(&self) -> usize {
        whole_multiple(self.preview_time, self.sample_time).unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_property_round_trips_by_name() {
        let defaults = RiderProperties::default();
        let mut p = RiderProperties {
            perception_delay: 0.2,
            seed: 7,
            ..Default::default()
        };
        for (name, value) in defaults.values() {
            p.set(name, value).expect("set");
        }
        assert_eq!(p, defaults);
        let names: Vec<&str> = defaults.values().iter().map(|(n, _)| *n).collect();
        assert_eq!(names, RiderProperties::NAMES);
    }

    #[test]
    fn kinds_are_not_coerced_and_unknown_names_are_refused() {
        let mut p = RiderProperties::default();
        let err = p
            .set("prediction", PropertyValue::Real(1.0))
            .expect_err("a number is no bool");
        assert!(err.to_string().contains("must be a bool"), "{err}");
        let err = p
            .set("predicton", PropertyValue::Switch(true))
            .expect_err("typo");
        assert!(err.to_string().contains("'predicton'"), "{err}");
    }

    #[test]
    fn weights_and_muscles_that_leave_the_riccati_equation_unsolvable_are_refused() {
        // Each of these made the design fail with a numerical error (no
        // stabilising solution, a singular input weight) instead of naming the
        // property.
        for (name, p) in [
            (
                "lateral_deviation_scale",
                RiderProperties {
                    lateral_deviation_scale: f64::INFINITY,
                    ..Default::default()
                },
            ),
            (
                "neuromuscular_frequency",
                RiderProperties {
                    neuromuscular_frequency: 1e-9,
                    ..Default::default()
                },
            ),
            (
                "torque_scale",
                RiderProperties {
                    torque_scale: Some(1e308),
                    ..Default::default()
                },
            ),
            (
                "heading_error_scale",
                RiderProperties {
                    heading_error_scale: 1e-10,
                    ..Default::default()
                },
            ),
        ] {
            let err = p.validate().expect_err(name);
            assert!(err.to_string().starts_with(name), "{err}");
        }
        // The ends of the ranges are accepted.
        let ends = RiderProperties {
            neuromuscular_frequency: NEUROMUSCULAR_FREQUENCY_RANGE.0,
            lateral_deviation_scale: BRYSON_SCALE_RANGE.1,
            torque_scale: Some(BRYSON_SCALE_RANGE.0),
            heading_error_scale: f64::INFINITY,
            ..Default::default()
        };
        ends.validate().expect("range ends");
    }

    #[test]
    fn horizons_are_bounded() {
        for p in [
            RiderProperties {
                preview_time: 1e6,
                ..Default::default()
            },
            RiderProperties {
                sample_time: 1e-9,
                ..Default::default()
            },
            RiderProperties {
                perception_delay: 0.105,
                ..Default::default()
            },
        ] {
            assert!(p.validate().is_err(), "{p:?}");
        }
    }
}
