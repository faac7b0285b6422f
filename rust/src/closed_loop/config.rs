//! Settings of one closed-loop run and how a run can end.

use super::plant::Plant;
use crate::error::{Error, Result};
use crate::integrate::Integrator;

/// Smallest plant step accepted [s].
pub const MIN_PLANT_STEP: f64 = 1e-6;
pub use crate::limits::{MAX_HISTORY_VALUES, MAX_SIMULATION_STEPS as MAX_STEPS};

/// Default lateral deviation beyond which a run has lost the path [m]: 5 m
/// is beyond any lane a path runs in (a traffic lane is 3–3.75 m wide, a cycle
/// lane 1.5–2 m) and about three bicycle lengths, while a rider who tracks the
/// path stays within centimetres of it: with the default rider every completed
/// curve entry, lane change, S-bend and impulse on the three plants at 2–8 m/s
/// stays within 0.15 m (the detailed plant's S-bend at 8 m/s). Beyond it the
/// numbers describe a rider who is not following the path at all (at 1000 m/s
/// a "completed" curve entry ended 9,989 m away).
pub const DEFAULT_PATH_LIMIT: f64 = 5.0;

/// Default plant step of a nonlinear plant [s]: the rider's default sample time,
/// so that the plant steps once per rider sample. Classical RK4 at this step
/// keeps every metric of the curve entry (4 and 7 m/s, 15 and 200 m) within
/// 1e-4 (m, rad, N m) and 5e-4 relative of a run at a ten times finer step (the test
/// `the_default_nonlinear_step_is_converged` and docs/nonlinear.rst); the
/// fastest mode it integrates, the neuromuscular low pass up to 40 rad/s, is at
/// ωh = 0.4, well inside RK4's stability limit (2.78).
pub const NONLINEAR_PLANT_STEP: f64 = 0.01;

/// A rectangular pulse on one plant input.
#[derive(Debug, Clone, PartialEq)]
pub struct Disturbance {
    /// Plant input name (e.g. `roll_torque`, `lateral_force`).
    pub input: String,
    /// Start time [s].
    pub start: f64,
    /// Duration [s].
    pub duration: f64,
    /// Amplitude, in the unit of the input (N m or N).
    pub amplitude: f64,
}

impl Disturbance {
    /// A lateral force `force` [N] at the seat, `height` [m] above the ground, for
    /// `duration` [s] from `start` [s], on the plant's own input for it: the
    /// `lateral_force` input where the plant has one (the detailed model applies
    /// it at the seat, the torso-free detailed model and the nonlinear Whipple
    /// bicycle at the rear body's centre of mass; `height` does not enter), else the roll torque `force · height` it
    /// exerts about the ground line (the no-slip models take the lateral force up
    /// at the wheels). docs/models.rst compares the conventions.
    pub fn lateral_impulse<'a>(
        plant: impl Into<Plant<'a>>,
        start: f64,
        duration: f64,
        force: f64,
        height: f64,
    ) -> Result<Self> {
        let plant = plant.into();
        if !(height.is_finite() && height > 0.0) {
            return Err(Error::argument(
                "impulse height",
                height,
                "must be positive and finite",
            ));
        }
        let (input, amplitude) = if plant.input_index("lateral_force").is_some() {
            ("lateral_force", force)
        } else if plant.input_index("roll_torque").is_some() {
            ("roll_torque", force * height)
        } else {
            return Err(Error::argument(
                "lateral impulse",
                plant.name(),
                "the plant has neither a lateral_force nor a roll_torque input",
            ));
        };
        Ok(Disturbance {
            input: input.into(),
            start,
            duration,
            amplitude,
        })
    }
}

/// Settings of one closed-loop run.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationConfig {
    /// Constant forward speed v [m/s].
    pub speed: f64,
    /// Length of the run [s]; rounded to whole plant steps.
    pub duration: f64,
    /// Plant step h [s] (default 1 ms); the rider sample time must be a whole
    /// multiple of it.
    pub plant_step: f64,
    /// Integration method.
    pub integrator: Integrator,
    /// |roll| beyond which the bicycle has fallen [rad] (default 1).
    pub fall_limit: f64,
    /// |steer| beyond which the bicycle has fallen [rad] (default π/2: the
    /// handlebar turned across the bicycle, far outside the linear models'
    /// small angles); a rider who cannot hold the front frame flails it long
    /// before the roll grows, as on the detailed plant below about 1.6 m/s.
    /// Infinite: no limit.
    pub steer_limit: f64,
    /// |lateral deviation| beyond which the rider has lost the path [m]
    /// (default [`DEFAULT_PATH_LIMIT`]): the run ends with status `LostPath`.
    /// Infinite: no limit.
    pub path_limit: f64,
    /// Optional disturbance pulse.
    pub disturbance: Option<Disturbance>,
    /// Initial plant state (default zero: upright, straight, on the path).
    pub initial_state: Option<Vec<f64>>,
    /// Row over the plant states giving the lean of the whole bicycle–rider
    /// system [rad] for the steady-roll metric; default the plant's own
    /// [`LinearModel::system_lean_row`].
    pub system_lean: Option<Vec<f64>>,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        SimulationConfig {
            speed: 4.0,
            duration: 10.0,
            plant_step: 0.001,
            integrator: Integrator::Rk4,
            fall_limit: 1.0,
            steer_limit: std::f64::consts::FRAC_PI_2,
            path_limit: DEFAULT_PATH_LIMIT,
            disturbance: None,
            initial_state: None,
            system_lean: None,
        }
    }
}

impl SimulationConfig {
    /// Checks the settings against the rider's sample time [s]; returns the
    /// number of plant steps and of plant steps per rider sample.
    pub fn check(&self, sample_time: f64) -> Result<(usize, usize)> {
        if !(self.speed.is_finite() && self.speed > 0.0) {
            return Err(Error::InvalidSpeed {
                value: self.speed,
                reason: "must be positive and finite".into(),
            });
        }
        let h = self.plant_step;
        if !(h.is_finite() && h >= MIN_PLANT_STEP) {
            return Err(Error::argument(
                "plant step",
                h,
                &format!("must be at least {MIN_PLANT_STEP} s"),
            ));
        }
        if h > sample_time * (1.0 + 1e-12) {
            return Err(Error::argument(
                "plant step",
                h,
                &format!("must not exceed the rider sample time {sample_time} s"),
            ));
        }
        let per_sample = crate::numerics::whole_multiple(sample_time, h)
            .filter(|&n| n >= 1)
            .ok_or_else(|| {
                Error::argument(
                    "sample_time",
                    sample_time,
                    &format!("must be a whole multiple of the plant step {h} s"),
                )
            })?;
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(Error::argument(
                "duration",
                self.duration,
                "must be positive and finite",
            ));
        }
        let steps = (self.duration / h).round();
        if !(1.0..=MAX_STEPS as f64).contains(&steps) {
            return Err(Error::argument(
                "duration",
                self.duration,
                &format!(
                    "needs {steps:e} plant steps of {h} s; between 1 and {MAX_STEPS} are \
                     accepted (shorten the run or lengthen the step)"
                ),
            ));
        }
        for (name, limit) in [
            ("fall_limit", self.fall_limit),
            ("steer_limit", self.steer_limit),
            ("path_limit", self.path_limit),
        ] {
            if limit.is_nan() || limit <= 0.0 {
                return Err(Error::argument(name, limit, "must be positive"));
            }
        }
        if let Some(d) = &self.disturbance {
            if !(d.start.is_finite()
                && d.duration.is_finite()
                && d.duration >= 0.0
                && d.amplitude.is_finite())
            {
                return Err(Error::argument(
                    "disturbance",
                    format!(
                        "(start {}, duration {}, amplitude {})",
                        d.start, d.duration, d.amplitude
                    ),
                    "needs finite start and amplitude and a non-negative duration",
                ));
            }
            // A pulse that begins after the last step never acts: a mistake in
            // the set-up (seconds for steps, a run cut short), not a run.
            let end = steps * h;
            if d.start >= end {
                return Err(Error::argument(
                    "disturbance start",
                    format!("{} s", crate::error::fmt_value(d.start)),
                    &format!(
                        "is not before the end of the run at {} s",
                        crate::error::fmt_value(end)
                    ),
                ));
            }
        }
        Ok((steps as usize, per_sample))
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Ran for the whole duration.
    Completed,
    /// |roll| exceeded the fall limit.
    Fell,
    /// A state became non-finite.
    Diverged,
    /// |lateral deviation| exceeded the path limit: the rider lost the path.
    LostPath,
    /// A nonlinear plant's contact constraint had no solution (the front
    /// wheel could not touch the ground): the bicycle has fallen.
    ContactLost,
}

impl Status {
    /// `completed`, `fell`, `diverged`, `lost_path` or `contact_lost`.
    pub fn name(&self) -> &'static str {
        match self {
            Status::Completed => "completed",
            Status::Fell => "fell",
            Status::Diverged => "diverged",
            Status::LostPath => "lost_path",
            Status::ContactLost => "contact_lost",
        }
    }
}

// Tests added for the cargo-mutants run (issue 12).
#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::{DetailedModel, ExtendedModel, LinearModel, WhippleModel};

    #[test]
    fn a_lateral_impulse_is_the_plants_own_input() {
        // The detailed model takes the force at the seat; the Whipple model the
        // roll torque it exerts about the ground line, force times height.
        let detailed = DetailedModel::benchmark_with_rider();
        let d = Disturbance::lateral_impulse(&detailed as &dyn LinearModel, 1.0, 0.1, 50.0, 1.2)
            .expect("force");
        assert_eq!((d.input.as_str(), d.amplitude), ("lateral_force", 50.0));
        let whipple = WhippleModel::benchmark();
        let d = Disturbance::lateral_impulse(&whipple as &dyn LinearModel, 1.0, 0.1, 50.0, 1.2)
            .expect("torque");
        assert_eq!(d.input, "roll_torque");
        assert!((d.amplitude - 60.0).abs() < 1e-12, "{}", d.amplitude);
        assert_eq!((d.start, d.duration), (1.0, 0.1));
        // The extended model has neither input.
        let extended = ExtendedModel::benchmark_with_rider();
        assert!(
            Disturbance::lateral_impulse(&extended as &dyn LinearModel, 1.0, 0.1, 50.0, 1.2)
                .is_err()
        );
        for height in [0.0, -1.2, f64::INFINITY, f64::NAN] {
            assert!(
                Disturbance::lateral_impulse(&whipple as &dyn LinearModel, 1.0, 0.1, 50.0, height)
                    .is_err(),
                "{height}"
            );
        }
    }

    #[test]
    fn disturbances_are_checked_with_the_run() {
        let pulse = |start: f64, duration: f64, amplitude: f64| SimulationConfig {
            disturbance: Some(Disturbance {
                input: "roll_torque".into(),
                start,
                duration,
                amplitude,
            }),
            ..SimulationConfig::default()
        };
        // 10 s at 1 ms, 10 plant steps per 10 ms rider sample.
        for ok in [pulse(1.0, 0.1, 20.0), pulse(0.0, 0.0, -5.0)] {
            assert_eq!(ok.check(0.01).expect("valid"), (10_000, 10));
        }
        for bad in [
            pulse(1.0, -0.1, 20.0),
            pulse(f64::NAN, 0.1, 20.0),
            pulse(1.0, f64::INFINITY, 20.0),
            pulse(1.0, 0.1, f64::NAN),
        ] {
            let message = bad.check(0.01).expect_err("invalid").to_string();
            assert!(message.contains("disturbance"), "{message}");
        }
        // A pulse from the end of the 10 s run on would never act.
        let late = pulse(10.0, 0.1, 20.0).check(0.01).expect_err("late");
        assert!(
            late.to_string()
                .contains("is not before the end of the run at 10 s"),
            "{late}"
        );
        pulse(9.99, 0.1, 20.0)
            .check(0.01)
            .expect("starts in the run");
    }

    #[test]
    fn each_bad_setting_is_refused_for_its_own_reason() {
        let with = |f: &dyn Fn(&mut SimulationConfig)| {
            let mut config = SimulationConfig::default();
            f(&mut config);
            config
        };
        // The argument named and the reason given, for a rider sample of 10 ms;
        // anything else shows as the name, so that the name's assertion fails
        // with it.
        let refusal = |config: SimulationConfig| match config.check(0.01) {
            Err(Error::InvalidArgument { name, reason, .. }) => (name, reason),
            Err(Error::InvalidSpeed { reason, .. }) => ("speed".to_string(), reason),
            other => (format!("no refusal of its own: {other:?}"), String::new()),
        };
        for speed in [0.0, -1.0, f64::INFINITY, f64::NAN] {
            let (name, reason) = refusal(with(&|c| c.speed = speed));
            assert_eq!(name, "speed", "{speed}");
            assert!(reason.contains("positive and finite"), "{reason}");
        }
        // The smallest plant step is accepted (10,000 of them per rider sample).
        let smallest = with(&|c| {
            c.plant_step = MIN_PLANT_STEP;
            c.duration = 0.01;
        });
        assert_eq!(smallest.check(0.01).expect("valid"), (10_000, 10_000));
        for h in [MIN_PLANT_STEP * 0.5, 0.0, f64::INFINITY, f64::NAN] {
            let (name, reason) = refusal(with(&|c| c.plant_step = h));
            assert_eq!(name, "plant step", "{h}");
            assert!(reason.contains("at least"), "{h}: {reason}");
        }
        // A step longer than the rider sample is refused as such, not as a
        // sample that is no whole multiple of it.
        for h in [0.0100001, 0.02, 0.5, 2.0] {
            let (name, reason) = refusal(with(&|c| c.plant_step = h));
            assert_eq!(name, "plant step", "{h}");
            assert!(reason.contains("must not exceed"), "{h}: {reason}");
        }
        let (name, reason) = refusal(with(&|c| c.plant_step = 0.003));
        assert_eq!(name, "sample_time");
        assert!(reason.contains("whole multiple"), "{reason}");
        for duration in [0.0, -1.0, f64::INFINITY, f64::NAN] {
            let (name, reason) = refusal(with(&|c| c.duration = duration));
            assert_eq!(name, "duration", "{duration}");
            assert!(
                reason.contains("positive and finite"),
                "{duration}: {reason}"
            );
        }
        // Rounded to plant steps: under half a step is none, and too many.
        for duration in [0.0004, (MAX_STEPS as f64 + 1.0) * 0.001] {
            let (name, reason) = refusal(with(&|c| c.duration = duration));
            assert_eq!(name, "duration", "{duration}");
            assert!(reason.contains("plant steps"), "{duration}: {reason}");
        }
        assert_eq!(
            with(&|c| c.duration = 0.0006)
                .check(0.01)
                .expect("one step")
                .0,
            1
        );
        for limit in [0.0, -0.5, f64::NAN] {
            assert_eq!(refusal(with(&|c| c.fall_limit = limit)).0, "fall_limit");
            assert_eq!(refusal(with(&|c| c.steer_limit = limit)).0, "steer_limit");
            assert_eq!(refusal(with(&|c| c.path_limit = limit)).0, "path_limit");
        }
        let no_limit = with(&|c| {
            c.fall_limit = f64::INFINITY;
            c.steer_limit = f64::INFINITY;
            c.path_limit = f64::INFINITY;
        });
        assert!(no_limit.check(0.01).is_ok());
    }

    #[test]
    fn statuses_have_the_names_python_reads() {
        let names = [
            Status::Completed,
            Status::Fell,
            Status::Diverged,
            Status::LostPath,
            Status::ContactLost,
        ]
        .map(|s| s.name());
        assert_eq!(
            names,
            ["completed", "fell", "diverged", "lost_path", "contact_lost"]
        );
    }
}
