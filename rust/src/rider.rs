//! The rider control model of Edelmann, Haudum & Plöchl (2015), SPEC §5: a
//! discrete LQ preview controller designed on an internal model, with human
//! properties (perception delay with optional prediction, neuromuscular
//! dynamics, a torque limit, sensory and motor noise).
//!
//! Internal model. Any [`LinearModel`] (the Whipple benchmark by default, built
//! from the rider's own, possibly mis-estimated, bicycle parameters) augmented
//! with the path errors: x_i = [e_y, e_ψ, x_m] with
//!
//! e_y' = v e_ψ + u(x_m),   e_ψ' = r(x_m) − v κ,
//!
//! u and r the model's lateral velocity and yaw-rate rows; for the Whipple model
//! x_i = [e_y, e_ψ, φ, δ, φ', δ'] and r = (v δ + c δ') cos λ / w. Conventions
//! of SPEC §2: e_y > 0 right of the path, κ > 0 for a right-hand curve.
//!
//! Design. The augmented model x' = A x + B u + E κ is discretised exactly at the
//! sample time Ts; Q and R are Bryson weights, Q_ii = 1/s_i² for the state scale
//! s_i (the deviation that costs as much as a torque of `torque_scale`),
//! R = I/torque_scale²; the gains come from the DARE (see [`crate::riccati`]).

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};
use crate::models::LinearModel;
use crate::riccati::{discretise, preview_gains, PreviewGains};

/// Names of the two path-error states that lead the internal state.
pub const PATH_ERROR_STATES: [&str; 2] = ["lateral_deviation", "heading_error"];

/// Relative slack when checking that one time is a whole multiple of another.
pub(crate) const MULTIPLE_TOLERANCE: f64 = 1e-9;

/// How many whole `unit`s make `value`, or None if it is not a whole multiple.
pub(crate) fn whole_multiple(value: f64, unit: f64) -> Option<usize> {
    let ratio = value / unit;
    let rounded = ratio.round();
    if (ratio - rounded).abs() <= MULTIPLE_TOLERANCE * rounded.max(1.0) && rounded >= 0.0 {
        Some(rounded as usize)
    } else {
        None
    }
}

/// The rider's human and control properties, each with the default of SPEC §5.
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
    /// With false the design uses x_i = [e_y, e_ψ, x_m] alone, as SPEC §5 writes
    /// it; that rider does not account for the lag of its muscles and, with the
    /// default weights, cannot balance at low speed.
    pub neuromuscular_model: bool,
    /// Preview time Tp [s] (default 2); a whole multiple of `sample_time`.
    pub preview_time: f64,
    /// Rider sample time Ts [s] (default 0.01); the command is held between samples.
    pub sample_time: f64,
    /// Largest torque the rider commands on each channel [N m] (default 50).
    pub torque_limit: f64,
    /// Standard deviation of the white sensory noise added to every delayed
    /// measured signal at each sample, in its SI unit (m, rad, rad/s) (default 0).
    pub sensory_noise: f64,
    /// Standard deviation of the white motor noise added to every commanded
    /// torque at each sample [N m] (default 0).
    pub motor_noise: f64,
    /// Seed of the noise generator.
    pub seed: u64,
    /// Input channels the rider uses, by the internal model's input names
    /// (default `["steer_torque"]`; `["lean_torque"]` is hands-free riding).
    pub inputs: Vec<String>,
    /// Bryson scale of the lateral deviation [m] (default 0.1).
    pub lateral_deviation_scale: f64,
    /// Bryson scale of the heading error [rad] (default 0.1).
    pub heading_error_scale: f64,
    /// Bryson scales of internal-model states by name, in their units; states
    /// not listed have no weight. Default: roll 0.1 rad, steer 0.1 rad,
    /// roll_rate 0.5 rad/s, steer_rate 1 rad/s, lean 0.1 rad, lean_rate 0.5 rad/s.
    pub state_scales: BTreeMap<String, f64>,
    /// Bryson scale of every torque input [N m] (default 5).
    pub torque_scale: f64,
}

impl Default for RiderProperties {
    fn default() -> Self {
        let state_scales = [
            ("roll", 0.1),
            ("steer", 0.1),
            ("roll_rate", 0.5),
            ("steer_rate", 1.0),
            ("lean", 0.1),
            ("lean_rate", 0.5),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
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
            state_scales,
            torque_scale: 5.0,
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

impl RiderProperties {
    /// Checks every property; errors name the bad value.
    pub fn validate(&self) -> Result<()> {
        positive("sample_time", self.sample_time)?;
        if self.sample_time > 1.0 {
            return Err(Error::argument(
                "sample_time",
                self.sample_time,
                "must be at most 1 s",
            ));
        }
        non_negative("perception_delay", self.perception_delay)?;
        if whole_multiple(self.perception_delay, self.sample_time).is_none() {
            return Err(Error::argument(
                "perception_delay",
                self.perception_delay,
                &format!(
                    "must be a whole multiple of sample_time = {} s",
                    self.sample_time
                ),
            ));
        }
        non_negative("preview_time", self.preview_time)?;
        if whole_multiple(self.preview_time, self.sample_time).is_none() {
            return Err(Error::argument(
                "preview_time",
                self.preview_time,
                &format!(
                    "must be a whole multiple of sample_time = {} s",
                    self.sample_time
                ),
            ));
        }
        positive("neuromuscular_frequency", self.neuromuscular_frequency)?;
        positive("neuromuscular_damping", self.neuromuscular_damping)?;
        positive_or_infinite("torque_limit", self.torque_limit)?;
        non_negative("sensory_noise", self.sensory_noise)?;
        non_negative("motor_noise", self.motor_noise)?;
        positive_or_infinite("lateral_deviation_scale", self.lateral_deviation_scale)?;
        positive_or_infinite("heading_error_scale", self.heading_error_scale)?;
        positive("torque_scale", self.torque_scale)?;
        for (name, &scale) in &self.state_scales {
            positive_or_infinite(&format!("state_scales['{name}']"), scale)?;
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
                    format!("'{name}'"),
                    "is listed twice",
                ));
            }
        }
        Ok(())
    }

    /// Delay in rider samples.
    pub fn delay_samples(&self) -> usize {
        whole_multiple(self.perception_delay, self.sample_time).unwrap_or(0)
    }

    /// Preview horizon in rider samples.
    pub fn preview_samples(&self) -> usize {
        whole_multiple(self.preview_time, self.sample_time).unwrap_or(0)
    }
}

/// The rider's controller at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct RiderDesign {
    /// Speed of the design [m/s].
    pub speed: f64,
    /// Internal state names: `lateral_deviation`, `heading_error`, then the
    /// internal model's states.
    pub state_names: Vec<String>,
    /// Number of sensed internal states (path errors and internal-model states);
    /// the remaining states are the neuromuscular ones.
    pub n_sensed: usize,
    /// Internal-model indices of the rider's input channels.
    pub input_columns: Vec<usize>,
    /// Continuous augmented model x' = A x + B u + E κ.
    pub a: DMatrix<f64>,
    /// Continuous input matrix, one column per rider input.
    pub b: DMatrix<f64>,
    /// Continuous curvature input (one column).
    pub e: DMatrix<f64>,
    /// Discrete model at Ts.
    pub a_d: DMatrix<f64>,
    /// Discrete input matrix.
    pub b_d: DMatrix<f64>,
    /// Discrete curvature input.
    pub e_d: DMatrix<f64>,
    /// State weight Q (diagonal).
    pub q: DMatrix<f64>,
    /// Input weight R (diagonal).
    pub r: DMatrix<f64>,
    /// DARE solution, feedback gain K and preview gains K_j.
    pub gains: PreviewGains,
}

/// Designs the rider's controller on `internal` at `speed` (SPEC §5).
pub fn design(
    internal: &dyn LinearModel,
    properties: &RiderProperties,
    speed: f64,
) -> Result<RiderDesign> {
    properties.validate()?;
    if !(speed.is_finite() && speed > 0.0) {
        return Err(Error::InvalidSpeed {
            value: speed,
            reason: "must be positive for the rider's path-error model".into(),
        });
    }
    let ss = internal.state_space(speed)?;
    let yaw = internal.yaw_rate_row(speed)?;
    let lateral = internal.lateral_velocity_row();
    let n_m = internal.n_states();
    let mut input_columns = Vec::with_capacity(properties.inputs.len());
    for name in &properties.inputs {
        let column = internal.input_index(name).ok_or_else(|| {
            Error::argument(
                "inputs",
                format!("'{name}'"),
                &format!(
                    "is not an input of the internal {} model (inputs: {})",
                    internal.name(),
                    internal.input_names().join(", ")
                ),
            )
        })?;
        input_columns.push(column);
    }
    let m = input_columns.len();
    let n_sensed = n_m + 2;
    let n = if properties.neuromuscular_model {
        n_sensed + 2 * m
    } else {
        n_sensed
    };
    let mut a = DMatrix::zeros(n, n);
    a[(0, 1)] = speed;
    for j in 0..n_m {
        a[(0, 2 + j)] = lateral[j];
        a[(1, 2 + j)] = yaw[j];
    }
    a.view_mut((2, 2), (n_m, n_m)).copy_from(&ss.a);
    let mut b = DMatrix::zeros(n, m);
    let omega = properties.neuromuscular_frequency;
    let zeta = properties.neuromuscular_damping;
    for (k, &column) in input_columns.iter().enumerate() {
        if properties.neuromuscular_model {
            // Torque T_k drives the model; T_k'' = ω² (u_k − T_k) − 2 ζ ω T_k'.
            let t = n_sensed + 2 * k;
            for i in 0..n_m {
                a[(2 + i, t)] = ss.b[(i, column)];
            }
            a[(t, t + 1)] = 1.0;
            a[(t + 1, t)] = -omega * omega;
            a[(t + 1, t + 1)] = -2.0 * zeta * omega;
            b[(t + 1, k)] = omega * omega;
        } else {
            for i in 0..n_m {
                b[(2 + i, k)] = ss.b[(i, column)];
            }
        }
    }
    let mut e = DMatrix::zeros(n, 1);
    e[(1, 0)] = -speed;

    let mut be = DMatrix::zeros(n, m + 1);
    be.view_mut((0, 0), (n, m)).copy_from(&b);
    be.view_mut((0, m), (n, 1)).copy_from(&e);
    let (a_d, be_d) = discretise(&a, &be, properties.sample_time);
    let b_d = be_d.view((0, 0), (n, m)).into_owned();
    let e_d = be_d.view((0, m), (n, 1)).into_owned();

    let mut state_names: Vec<String> = PATH_ERROR_STATES.iter().map(|s| s.to_string()).collect();
    state_names.extend(internal.state_names().iter().map(|s| s.to_string()));
    if properties.neuromuscular_model {
        for name in &properties.inputs {
            state_names.push(format!("applied_{name}"));
            state_names.push(format!("applied_{name}_rate"));
        }
    }
    let weight = |scale: f64| {
        if scale.is_infinite() {
            0.0
        } else {
            1.0 / (scale * scale)
        }
    };
    let mut q = DMatrix::zeros(n, n);
    q[(0, 0)] = weight(properties.lateral_deviation_scale);
    q[(1, 1)] = weight(properties.heading_error_scale);
    for (j, name) in state_names.iter().enumerate().skip(2) {
        if let Some(&scale) = properties.state_scales.get(name) {
            q[(j, j)] = weight(scale);
        }
    }
    let r = DMatrix::identity(m, m) * weight(properties.torque_scale);
    let gains = preview_gains(&a_d, &b_d, &e_d, &q, &r, properties.preview_samples())?;
    Ok(RiderDesign {
        speed,
        state_names,
        n_sensed,
        input_columns,
        a,
        b,
        e,
        a_d,
        b_d,
        e_d,
        q,
        r,
        gains,
    })
}

/// Feedback and preview gains designed on a grid of speeds and interpolated
/// linearly in between (clamped at the ends): the rider's gain scheduling.
#[derive(Debug, Clone, PartialEq)]
pub struct GainSchedule {
    designs: Vec<RiderDesign>,
}

impl GainSchedule {
    /// Designs at each of `speeds` (strictly increasing, positive).
    pub fn new(
        internal: &dyn LinearModel,
        properties: &RiderProperties,
        speeds: &[f64],
    ) -> Result<Self> {
        if speeds.is_empty() {
            return Err(Error::argument("speeds", "[]", "need at least one speed"));
        }
        if speeds.windows(2).any(|w| w[1] <= w[0]) {
            return Err(Error::argument(
                "speeds",
                format!("{speeds:?}"),
                "must be strictly increasing",
            ));
        }
        let designs = speeds
            .iter()
            .map(|&v| design(internal, properties, v))
            .collect::<Result<Vec<_>>>()?;
        Ok(GainSchedule { designs })
    }

    /// Feedback gain and preview gains at `speed`.
    pub fn gains_at(&self, speed: f64) -> (DMatrix<f64>, Vec<DMatrix<f64>>) {
        let d = &self.designs;
        let last = d.len() - 1;
        if speed <= d[0].speed || last == 0 {
            return (d[0].gains.feedback.clone(), d[0].gains.preview.clone());
        }
        if speed >= d[last].speed {
            return (
                d[last].gains.feedback.clone(),
                d[last].gains.preview.clone(),
            );
        }
        let i = d.partition_point(|x| x.speed <= speed) - 1;
        let t = (speed - d[i].speed) / (d[i + 1].speed - d[i].speed);
        let (g0, g1) = (&d[i].gains, &d[i + 1].gains);
        let feedback = &g0.feedback * (1.0 - t) + &g1.feedback * t;
        let preview = g0
            .preview
            .iter()
            .zip(&g1.preview)
            .map(|(a, b)| a * (1.0 - t) + b * t)
            .collect();
        (feedback, preview)
    }
}

/// The rider at run time: delay buffers, prediction, command and noise.
pub(crate) struct RiderRuntime {
    pub design: RiderDesign,
    delay_samples: usize,
    sample_time: f64,
    prediction: bool,
    torque_limit: f64,
    sensory_noise: f64,
    motor_noise: f64,
    rng: crate::rng::Rng,
    /// Measurements (internal state, arc length) of the last τ/Ts + 1 samples.
    measurements: std::collections::VecDeque<(DVector<f64>, f64)>,
    /// The rider's intended commands of the last τ/Ts samples (efference copy).
    commands: std::collections::VecDeque<DVector<f64>>,
    /// Preview curvature samples, reused.
    curvature: Vec<f64>,
    /// The rider's copy of its neuromuscular states (empty without a
    /// neuromuscular model), driven by its intended commands.
    efference: DVector<f64>,
}

impl RiderRuntime {
    /// A rider that has seen `initial` (internal state, arc length) since forever
    /// and commanded nothing.
    pub fn new(
        design: RiderDesign,
        properties: &RiderProperties,
        initial: (DVector<f64>, f64),
    ) -> Self {
        let delay_samples = properties.delay_samples();
        let m = design.b.ncols();
        let n_nm = design.a.nrows() - design.n_sensed;
        let efference = DVector::zeros(n_nm);
        let initial = (
            DVector::from_iterator(
                design.a.nrows(),
                initial.0.iter().copied().chain(efference.iter().copied()),
            ),
            initial.1,
        );
        let measurements = std::iter::repeat(initial).take(delay_samples).collect();
        let commands = std::iter::repeat(DVector::zeros(m))
            .take(delay_samples)
            .collect();
        RiderRuntime {
            design,
            delay_samples,
            sample_time: properties.sample_time,
            prediction: properties.prediction,
            torque_limit: properties.torque_limit,
            sensory_noise: properties.sensory_noise,
            motor_noise: properties.motor_noise,
            rng: crate::rng::Rng::new(properties.seed),
            measurements,
            commands,
            curvature: Vec::new(),
            efference,
        }
    }

    /// One rider sample. `measured` is the current sensed internal state (path
    /// errors and internal-model states, from the plant) and `arc_length` the
    /// current projection; `curvature_at` reads the path.
    /// Returns the command (intended command plus motor noise) to hold.
    ///
    /// Order of operations, which the NumPy reference reproduces:
    /// 1. sensory noise (one normal deviate per internal state, in state order)
    ///    is added to the current sensed state; with the efference copy of the
    ///    neuromuscular states appended it enters the delay buffer, and the
    ///    measurement of τ/Ts samples ago leaves it;
    /// 2. with prediction, x̂ = A_dᴺ x_meas + Σ A_d^{N−1−j}(B_d u_{k−N+j} +
    ///    E_d κ(s_meas + v Ts j)), N = τ/Ts, and the preview starts at
    ///    s_meas + v τ; without, x̂ = x_meas and the preview starts at s_meas;
    /// 3. u = clamp(−K x̂ − Σ_j K_j κ(s₀ + v Ts j), ±torque_limit) is the intended
    ///    command (remembered for prediction, and driving the efference copy
    ///    n ← A_d,nn n + B_d,n u); motor noise (one deviate per channel) is
    ///    added to give the command.
    pub fn sample(
        &mut self,
        mut measured: DVector<f64>,
        arc_length: f64,
        curvature_at: impl Fn(f64) -> f64,
    ) -> DVector<f64> {
        if self.sensory_noise > 0.0 {
            for value in measured.iter_mut() {
                *value += self.sensory_noise * self.rng.next_normal();
            }
        }
        let full = DVector::from_iterator(
            self.design.a.nrows(),
            measured
                .iter()
                .copied()
                .chain(self.efference.iter().copied()),
        );
        self.measurements.push_back((full, arc_length));
        let (delayed, s_meas) = self
            .measurements
            .pop_front()
            .unwrap_or_else(|| (DVector::zeros(self.design.a.nrows()), 0.0));
        let d = &self.design;
        let ds = d.speed * self.sample_time;
        let (estimate, preview_start) = if self.prediction && self.delay_samples > 0 {
            let mut x = delayed;
            for (j, u) in self.commands.iter().enumerate() {
                let kappa = curvature_at(s_meas + ds * j as f64);
                x = &d.a_d * x + &d.b_d * u + &d.e_d * kappa;
            }
            (x, s_meas + ds * self.delay_samples as f64)
        } else {
            (delayed, s_meas)
        };
        let horizon = d.gains.preview.len();
        self.curvature.clear();
        self.curvature
            .extend((0..horizon).map(|j| curvature_at(preview_start + ds * j as f64)));
        let mut u = -(&d.gains.feedback * &estimate);
        for (gain, &kappa) in d.gains.preview.iter().zip(&self.curvature) {
            u -= gain * kappa;
        }
        for value in u.iter_mut() {
            *value = value.clamp(-self.torque_limit, self.torque_limit);
        }
        let n_nm = self.efference.len();
        if n_nm > 0 {
            let ns = d.n_sensed;
            let a_nn = d.a_d.view((ns, ns), (n_nm, n_nm));
            let b_n = d.b_d.view((ns, 0), (n_nm, u.len()));
            self.efference = a_nn * &self.efference + b_n * &u;
        }
        if self.delay_samples > 0 {
            self.commands.push_back(u.clone());
            self.commands.pop_front();
        }
        if self.motor_noise > 0.0 {
            for value in u.iter_mut() {
                *value += self.motor_noise * self.rng.next_normal();
            }
        }
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::WhippleModel;

    #[test]
    fn default_design_stabilises_the_internal_model() {
        let model = WhippleModel::benchmark();
        for speed in [2.0, 4.0, 6.0, 8.0] {
            let d = design(&model, &RiderProperties::default(), speed).expect("design");
            let a_cl = &d.a_d - &d.b_d * &d.gains.feedback;
            let radius = a_cl
                .complex_eigenvalues()
                .iter()
                .map(|z| z.norm())
                .fold(0.0, f64::max);
            assert!(radius < 1.0, "{speed}: spectral radius {radius}");
            assert_eq!(d.gains.preview.len(), 200);
            assert_eq!(d.state_names[0], "lateral_deviation");
        }
    }

    #[test]
    fn bad_properties_are_rejected() {
        let model = WhippleModel::benchmark();
        let bad = [
            RiderProperties {
                perception_delay: -0.1,
                ..Default::default()
            },
            RiderProperties {
                perception_delay: 0.105,
                ..Default::default()
            },
            RiderProperties {
                sample_time: 0.0,
                ..Default::default()
            },
            RiderProperties {
                inputs: vec!["lean_torque".into()],
                ..Default::default()
            },
        ];
        for p in bad {
            let err = design(&model, &p, 4.0).expect_err("bad");
            assert!(matches!(err, Error::InvalidArgument { .. }), "{err}");
        }
        assert!(design(&model, &RiderProperties::default(), 0.0).is_err());
    }

    #[test]
    fn schedule_interpolates_between_designs() {
        let model = WhippleModel::benchmark();
        let p = RiderProperties::default();
        let schedule = GainSchedule::new(&model, &p, &[3.0, 5.0]).expect("schedule");
        let (k, _) = schedule.gains_at(4.0);
        let k3 = design(&model, &p, 3.0).expect("d").gains.feedback;
        let k5 = design(&model, &p, 5.0).expect("d").gains.feedback;
        assert!((k - (k3 + k5) * 0.5).norm() < 1e-12);
    }
}
