//! The closed loop of SPEC §6: a rider (see [`crate::rider`]) riding any linear
//! plant along a path at constant speed.
//!
//! State. z = [x_p, n, ψ]: the plant's states x_p, two neuromuscular states
//! (applied torque T and its rate) per rider channel with
//! T'' = ω² (u − T) − 2 ζ ω T', and the heading ψ' = r(x_p) (the plant's
//! yaw-rate row). The rear contact point X, Y follows the nonlinear ground-plane
//! kinematics X' = v cos ψ − u sin ψ, Y' = v sin ψ + u cos ψ (SPEC §3.4), u the
//! plant's lateral-velocity row. The applied torques drive the plant's inputs of
//! the same names; an optional disturbance pulse drives one more named input.
//!
//! Time. Fixed plant step h; the rider samples every Ts = n h (n whole) and its
//! command is held; the disturbance is evaluated at the start of each step and
//! held over it. Per step k: (1) at a rider sample, project (X, Y, ψ) onto the
//! path, measure and update the command; (2) record; (3) integrate to t_{k+1}
//! (see [`crate::integrate`]); (4) |roll| > `fall_limit` ends the run with status
//! `Fell` (the state beyond the limit is recorded), a non-finite state with
//! `Diverged`.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};
use crate::integrate::{Integrator, Stepper};
use crate::models::LinearModel;
use crate::path::Path;
use crate::rider::{design, whole_multiple, RiderProperties, RiderRuntime};

/// Smallest plant step accepted [s].
pub const MIN_PLANT_STEP: f64 = 1e-6;
/// Most plant steps of one run.
pub const MAX_STEPS: usize = 100_000_000;
/// Fraction of the peak steer torque (or angle) above which a steer torque
/// counts as "significant" for the counter-steer metric.
pub const COUNTER_STEER_SIGNIFICANCE: f64 = 0.1;
/// Length of the final stretch over which the steady roll is averaged [s].
pub const STEADY_WINDOW: f64 = 3.0;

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
    /// Optional disturbance pulse.
    pub disturbance: Option<Disturbance>,
    /// Initial plant state (default zero: upright, straight, on the path).
    pub initial_state: Option<Vec<f64>>,
    /// Row over the plant states giving the lean of the whole bicycle–rider
    /// system [rad] for the steady-roll metric; default the `roll` state.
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
            disturbance: None,
            initial_state: None,
            system_lean: None,
        }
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
}

impl Status {
    /// `completed`, `fell` or `diverged`.
    pub fn name(&self) -> &'static str {
        match self {
            Status::Completed => "completed",
            Status::Fell => "fell",
            Status::Diverged => "diverged",
        }
    }
}

/// Summary of a run (SPEC §6). Angles in rad, torques in N m, lengths in m.
#[derive(Debug, Clone, PartialEq)]
pub struct Metrics {
    /// How the run ended.
    pub status: Status,
    /// True when the bicycle fell (or the run diverged).
    pub fell: bool,
    /// Time of the fall or divergence [s].
    pub fall_time: Option<f64>,
    /// max |e_y| [m].
    pub max_lateral_deviation: f64,
    /// RMS of e_y over the run [m].
    pub rms_lateral_deviation: f64,
    /// max |applied steer torque| [N m] (0 when the rider does not steer).
    pub peak_steer_torque: f64,
    /// max |applied lean torque| [N m] (0 without a lean channel).
    pub peak_lean_torque: f64,
    /// max |roll| [rad].
    pub peak_roll: f64,
    /// Mean lean of the whole system over the last [`STEADY_WINDOW`] s [rad], signed.
    pub steady_roll: f64,
    /// Direction of the turn: +1 right, −1 left, 0 for a straight path (sign of
    /// the first non-zero curvature met).
    pub turn_direction: f64,
    /// Whether the first significant applied steer torque opposes the turn
    /// (None without a turn or a steer channel).
    pub counter_steer: Option<bool>,
    /// The extreme steer torque opposite to the turn before the torque first
    /// becomes significant in the turn direction [N m] (signed, 0 if none).
    pub counter_steer_torque: f64,
    /// Whether the first significant steer angle opposes the turn.
    pub counter_steer_angle: Option<bool>,
}

/// Histories of a run, row-major (one row per recorded time).
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationResult {
    /// Time [s], length N.
    pub time: Vec<f64>,
    /// Plant state names.
    pub state_names: Vec<String>,
    /// Plant states, N x n_p.
    pub states: Vec<f64>,
    /// Rider channel names.
    pub input_names: Vec<String>,
    /// Commanded torques, N x m [N m].
    pub commanded: Vec<f64>,
    /// Applied (neuromuscular) torques, N x m [N m].
    pub applied: Vec<f64>,
    /// Disturbance input, N.
    pub disturbance: Vec<f64>,
    /// Rear contact point X [m].
    pub x: Vec<f64>,
    /// Rear contact point Y [m].
    pub y: Vec<f64>,
    /// Heading ψ [rad].
    pub heading: Vec<f64>,
    /// Lateral deviation e_y [m].
    pub lateral_deviation: Vec<f64>,
    /// Heading error e_ψ [rad].
    pub heading_error: Vec<f64>,
    /// Arc length of the projection [m].
    pub arc_length: Vec<f64>,
    /// Reference point X on the path [m].
    pub reference_x: Vec<f64>,
    /// Reference point Y on the path [m].
    pub reference_y: Vec<f64>,
    /// Path curvature at the projection [1/m].
    pub curvature: Vec<f64>,
    /// Lean of the whole system [rad].
    pub system_lean: Vec<f64>,
    /// Summary.
    pub metrics: Metrics,
}

fn state_row(model: &dyn LinearModel, name: &str, what: &str) -> Result<usize> {
    model.state_index(name).ok_or_else(|| {
        Error::argument(
            what,
            format!("'{name}'"),
            &format!(
                "is not a state of the {} plant (states: {})",
                model.name(),
                model.state_names().join(", ")
            ),
        )
    })
}

fn input_column(model: &dyn LinearModel, name: &str) -> Result<usize> {
    model.input_index(name).ok_or_else(|| {
        Error::argument(
            "plant input",
            format!("'{name}'"),
            &format!(
                "is not an input of the {} plant (inputs: {})",
                model.name(),
                model.input_names().join(", ")
            ),
        )
    })
}

fn check_config(config: &SimulationConfig, properties: &RiderProperties) -> Result<usize> {
    if !(config.speed.is_finite() && config.speed > 0.0) {
        return Err(Error::InvalidSpeed {
            value: config.speed,
            reason: "must be positive and finite".into(),
        });
    }
    let h = config.plant_step;
    if !(h.is_finite() && h >= MIN_PLANT_STEP) {
        return Err(Error::argument(
            "plant step",
            h,
            &format!("must be at least {MIN_PLANT_STEP} s"),
        ));
    }
    if h > properties.sample_time * (1.0 + 1e-12) {
        return Err(Error::argument(
            "plant step",
            h,
            &format!(
                "must not exceed the rider sample time {} s",
                properties.sample_time
            ),
        ));
    }
    if !(config.duration.is_finite() && config.duration > 0.0) {
        return Err(Error::argument(
            "duration",
            config.duration,
            "must be positive and finite",
        ));
    }
    let steps = (config.duration / h).round();
    if steps < 1.0 || steps > MAX_STEPS as f64 {
        return Err(Error::argument(
            "duration",
            config.duration,
            &format!("needs between 1 and {MAX_STEPS} plant steps of {h} s"),
        ));
    }
    if config.fall_limit.is_nan() || config.fall_limit <= 0.0 {
        return Err(Error::argument(
            "fall_limit",
            config.fall_limit,
            "must be positive",
        ));
    }
    if let Some(d) = &config.disturbance {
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
    }
    Ok(steps as usize)
}

/// Runs the closed loop: `rider` with internal model `internal` rides `plant`
/// along `path` (starting at its start pose, upright, on the path).
pub fn simulate(
    plant: &dyn LinearModel,
    internal: &dyn LinearModel,
    properties: &RiderProperties,
    path: &Path,
    config: &SimulationConfig,
) -> Result<SimulationResult> {
    properties.validate()?;
    let steps = check_config(config, properties)?;
    let h = config.plant_step;
    let v = config.speed;
    let per_sample = whole_multiple(properties.sample_time, h)
        .filter(|&n| n >= 1)
        .ok_or_else(|| {
            Error::argument(
                "sample_time",
                properties.sample_time,
                &format!("must be a whole multiple of the plant step {h} s"),
            )
        })?;
    let needed = v * (steps as f64 * h + properties.perception_delay + properties.preview_time);
    if path.length() < needed * (1.0 - 1e-12) {
        return Err(Error::argument(
            "path length",
            format!("{:.3} m", path.length()),
            &format!(
                "is shorter than the distance ridden plus delay and preview, \
                 v (duration + delay + preview) = {needed:.3} m"
            ),
        ));
    }

    let rider_design = design(internal, properties, v)?;
    let plant_ss = plant.state_space(v)?;
    let n_p = plant.n_states();
    let m = properties.inputs.len();
    let n_z = n_p + 2 * m + 1;
    let psi_index = n_p + 2 * m;

    // Rider measurements: internal states by name from the plant.
    let measure_rows: Vec<usize> = internal
        .state_names()
        .iter()
        .map(|name| state_row(plant, name, "internal-model state"))
        .collect::<Result<_>>()?;
    let plant_columns: Vec<usize> = properties
        .inputs
        .iter()
        .map(|name| input_column(plant, name))
        .collect::<Result<_>>()?;
    let disturbance_column = match &config.disturbance {
        Some(d) => Some(input_column(plant, &d.input)?),
        None => None,
    };
    let roll_index = state_row(plant, "roll", "fall detection state")?;
    let steer_index = plant.state_index("steer");
    let lean_row: DVector<f64> = match &config.system_lean {
        Some(row) => {
            if row.len() != n_p || row.iter().any(|x| !x.is_finite()) {
                return Err(Error::argument(
                    "system_lean",
                    format!("{row:?}"),
                    &format!("must hold {n_p} finite values, one per plant state"),
                ));
            }
            DVector::from_column_slice(row)
        }
        None => DVector::from_fn(n_p, |i, _| if i == roll_index { 1.0 } else { 0.0 }),
    };

    // Linear part z' = A z + B w, w = [commanded torques, disturbance].
    let n_w = m + usize::from(disturbance_column.is_some());
    let mut a = DMatrix::zeros(n_z, n_z);
    let mut b = DMatrix::zeros(n_z, n_w);
    a.view_mut((0, 0), (n_p, n_p)).copy_from(&plant_ss.a);
    let omega = properties.neuromuscular_frequency;
    let zeta = properties.neuromuscular_damping;
    for (k, &column) in plant_columns.iter().enumerate() {
        let t = n_p + 2 * k;
        for i in 0..n_p {
            a[(i, t)] += plant_ss.b[(i, column)];
        }
        a[(t, t + 1)] = 1.0;
        a[(t + 1, t)] = -omega * omega;
        a[(t + 1, t + 1)] = -2.0 * zeta * omega;
        b[(t + 1, k)] = omega * omega;
    }
    if let Some(column) = disturbance_column {
        for i in 0..n_p {
            b[(i, m)] = plant_ss.b[(i, column)];
        }
    }
    let yaw = plant.yaw_rate_row(v)?;
    let lateral = plant.lateral_velocity_row();
    for i in 0..n_p {
        a[(psi_index, i)] = yaw[i];
    }
    let stepper = Stepper::new(config.integrator, &a, &b, h)?;
    let rate = |z: &DVector<f64>| {
        let psi = z[psi_index];
        let u: f64 = (0..n_p).map(|i| lateral[i] * z[i]).sum();
        let (sin, cos) = psi.sin_cos();
        (v * cos - u * sin, v * sin + u * cos)
    };

    let start = path.start();
    let mut z = DVector::zeros(n_z);
    if let Some(initial) = &config.initial_state {
        if initial.len() != n_p || initial.iter().any(|x| !x.is_finite()) {
            return Err(Error::argument(
                "initial_state",
                format!("{initial:?}"),
                &format!("must hold {n_p} finite values"),
            ));
        }
        for (i, &x) in initial.iter().enumerate() {
            z[i] = x;
        }
    }
    z[psi_index] = start.heading;
    let mut position = (start.x, start.y);

    let measure = |z: &DVector<f64>, e_y: f64, e_psi: f64| {
        let mut x = DVector::zeros(measure_rows.len() + 2);
        x[0] = e_y;
        x[1] = e_psi;
        for (j, &row) in measure_rows.iter().enumerate() {
            x[2 + j] = z[row];
        }
        x
    };
    let first = path.project(position.0, position.1, z[psi_index], 0.0);
    let mut rider = RiderRuntime::new(
        rider_design,
        properties,
        (
            measure(&z, first.lateral_deviation, first.heading_error),
            first.arc_length,
        ),
    );

    let capacity = steps + 1;
    let mut out = Recorder::new(capacity, n_p, m);
    let mut w = DVector::zeros(n_w);
    let mut hint = 0.0;
    let mut status = Status::Completed;
    let mut fall_time = None;
    for k in 0..=steps {
        let t = k as f64 * h;
        let projection = path.project(position.0, position.1, z[psi_index], hint);
        hint = projection.arc_length;
        if k % per_sample == 0 && status == Status::Completed {
            let measured = measure(&z, projection.lateral_deviation, projection.heading_error);
            let command = rider.sample(measured, projection.arc_length, |s| path.curvature(s));
            for j in 0..m {
                w[j] = command[j];
            }
        }
        if let (Some(d), true) = (&config.disturbance, disturbance_column.is_some()) {
            w[m] = if t >= d.start && t < d.start + d.duration {
                d.amplitude
            } else {
                0.0
            };
        }
        out.record(
            t,
            &z,
            &w,
            m,
            n_p,
            position,
            &projection,
            lean_row.dot(&z.rows(0, n_p)),
        );
        if status != Status::Completed || k == steps {
            break;
        }
        stepper.step(&mut z, &mut position, &w, rate)?;
        hint += v * h;
        if !(z.iter().all(|x| x.is_finite()) && position.0.is_finite() && position.1.is_finite()) {
            status = Status::Diverged;
            fall_time = Some(t + h);
            // Nothing finite to record or project: end here.
            break;
        }
        if z[roll_index].abs() > config.fall_limit {
            status = Status::Fell;
            fall_time = Some(t + h);
        }
    }

    let metrics = out.metrics(status, fall_time, properties, roll_index, steer_index);
    Ok(SimulationResult {
        time: out.time,
        state_names: plant.state_names().iter().map(|s| s.to_string()).collect(),
        states: out.states,
        input_names: properties.inputs.clone(),
        commanded: out.commanded,
        applied: out.applied,
        disturbance: out.disturbance,
        x: out.x,
        y: out.y,
        heading: out.heading,
        lateral_deviation: out.lateral_deviation,
        heading_error: out.heading_error,
        arc_length: out.arc_length,
        reference_x: out.reference_x,
        reference_y: out.reference_y,
        curvature: out.curvature,
        system_lean: out.system_lean,
        metrics,
    })
}

#[derive(Default)]
struct Recorder {
    n_p: usize,
    m: usize,
    time: Vec<f64>,
    states: Vec<f64>,
    commanded: Vec<f64>,
    applied: Vec<f64>,
    disturbance: Vec<f64>,
    x: Vec<f64>,
    y: Vec<f64>,
    heading: Vec<f64>,
    lateral_deviation: Vec<f64>,
    heading_error: Vec<f64>,
    arc_length: Vec<f64>,
    reference_x: Vec<f64>,
    reference_y: Vec<f64>,
    curvature: Vec<f64>,
    system_lean: Vec<f64>,
}

impl Recorder {
    fn new(capacity: usize, n_p: usize, m: usize) -> Self {
        let v = || Vec::with_capacity(capacity);
        Recorder {
            n_p,
            m,
            time: v(),
            states: Vec::with_capacity(capacity * n_p),
            commanded: Vec::with_capacity(capacity * m),
            applied: Vec::with_capacity(capacity * m),
            disturbance: v(),
            x: v(),
            y: v(),
            heading: v(),
            lateral_deviation: v(),
            heading_error: v(),
            arc_length: v(),
            reference_x: v(),
            reference_y: v(),
            curvature: v(),
            system_lean: v(),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn record(
        &mut self,
        t: f64,
        z: &DVector<f64>,
        w: &DVector<f64>,
        m: usize,
        n_p: usize,
        position: (f64, f64),
        p: &crate::path::Projection,
        lean: f64,
    ) {
        self.time.push(t);
        self.states.extend(z.iter().take(n_p));
        for j in 0..m {
            self.commanded.push(w[j]);
            self.applied.push(z[n_p + 2 * j]);
        }
        self.disturbance.push(if w.len() > m { w[m] } else { 0.0 });
        self.x.push(position.0);
        self.y.push(position.1);
        self.heading.push(z[n_p + 2 * m]);
        self.lateral_deviation.push(p.lateral_deviation);
        self.heading_error.push(p.heading_error);
        self.arc_length.push(p.arc_length);
        self.reference_x.push(p.reference.x);
        self.reference_y.push(p.reference.y);
        self.curvature.push(p.curvature);
        self.system_lean.push(lean);
    }

    fn channel(&self, properties: &RiderProperties, name: &str) -> Option<Vec<f64>> {
        let j = properties.inputs.iter().position(|s| s == name)?;
        Some(
            self.applied
                .iter()
                .skip(j)
                .step_by(self.m)
                .copied()
                .collect(),
        )
    }

    fn metrics(
        &self,
        status: Status,
        fall_time: Option<f64>,
        properties: &RiderProperties,
        roll_index: usize,
        steer_index: Option<usize>,
    ) -> Metrics {
        let abs_max = |values: &[f64]| values.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
        let n = self.time.len();
        let max_lateral_deviation = abs_max(&self.lateral_deviation);
        let rms_lateral_deviation = if n > 0 {
            (self.lateral_deviation.iter().map(|e| e * e).sum::<f64>() / n as f64).sqrt()
        } else {
            0.0
        };
        let roll: Vec<f64> = self
            .states
            .iter()
            .skip(roll_index)
            .step_by(self.n_p)
            .copied()
            .collect();
        let steer_torque = self.channel(properties, "steer_torque");
        let lean_torque = self.channel(properties, "lean_torque");
        let t_end = self.time.last().copied().unwrap_or(0.0);
        let window: Vec<f64> = self
            .time
            .iter()
            .zip(&self.system_lean)
            .filter(|(t, _)| **t >= t_end - STEADY_WINDOW - 1e-12)
            .map(|(_, l)| *l)
            .collect();
        let steady_roll = if window.is_empty() {
            0.0
        } else {
            window.iter().sum::<f64>() / window.len() as f64
        };
        let turn_direction = self
            .curvature
            .iter()
            .find(|k| k.abs() > 1e-12)
            .map_or(0.0, |k| k.signum());
        let (steer_counter, counter_steer_torque) = match (&steer_torque, turn_direction != 0.0) {
            (Some(torque), true) => counter_steer(torque, turn_direction),
            _ => (None, 0.0),
        };
        let counter_steer_angle = match (steer_index, turn_direction != 0.0) {
            (Some(i), true) => {
                let steer: Vec<f64> = self
                    .states
                    .iter()
                    .skip(i)
                    .step_by(self.n_p)
                    .copied()
                    .collect();
                counter_steer(&steer, turn_direction).0
            }
            _ => None,
        };
        Metrics {
            status,
            fell: status != Status::Completed,
            fall_time,
            max_lateral_deviation,
            rms_lateral_deviation,
            peak_steer_torque: steer_torque.as_deref().map_or(0.0, abs_max),
            peak_lean_torque: lean_torque.as_deref().map_or(0.0, abs_max),
            peak_roll: abs_max(&roll),
            steady_roll,
            turn_direction,
            counter_steer: steer_counter,
            counter_steer_torque,
            counter_steer_angle,
        }
    }
}

/// Whether the first value beyond [`COUNTER_STEER_SIGNIFICANCE`] of the peak
/// opposes `direction`, and the extreme opposing value before the signal first
/// becomes significant in `direction`.
fn counter_steer(signal: &[f64], direction: f64) -> (Option<bool>, f64) {
    let peak = signal.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
    if peak == 0.0 {
        return (None, 0.0);
    }
    let threshold = COUNTER_STEER_SIGNIFICANCE * peak;
    let Some(first) = signal.iter().position(|x| x.abs() > threshold) else {
        return (None, 0.0);
    };
    let opposes = signal[first] * direction < 0.0;
    let mut extreme = 0.0_f64;
    if opposes {
        for &x in &signal[first..] {
            if x * direction > threshold {
                break;
            }
            if x * direction < 0.0 && x.abs() > extreme.abs() {
                extreme = x;
            }
        }
    }
    (Some(opposes), extreme)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::WhippleModel;

    fn curve(speed: f64) -> Path {
        Path::curve_entry(20.0, 10.0, 15.0, false, speed * 20.0).expect("path")
    }

    fn run(integrator: Integrator, h: f64, duration: f64) -> SimulationResult {
        let plant = WhippleModel::benchmark();
        let config = SimulationConfig {
            speed: 4.0,
            duration,
            plant_step: h,
            integrator,
            ..Default::default()
        };
        simulate(
            &plant,
            &plant,
            &RiderProperties::default(),
            &curve(4.0),
            &config,
        )
        .expect("run")
    }

    #[test]
    fn curve_entry_with_defaults_stays_upright_and_counter_steers() {
        let r = run(Integrator::Rk4, 0.001, 17.5);
        let m = &r.metrics;
        assert_eq!(m.status, Status::Completed, "{m:?}");
        assert_eq!(m.counter_steer, Some(true), "{m:?}");
        assert!(m.max_lateral_deviation < 0.15, "{m:?}");
        let expected = (16.0f64 / (9.81 * 15.0)).atan();
        assert!(
            (m.steady_roll.abs() - expected).abs() < 0.1 * expected,
            "{m:?} vs {expected}"
        );
        assert!(m.steady_roll < 0.0, "a left turn leans left");
    }

    #[test]
    fn integrators_agree() {
        let a = run(Integrator::Rk4, 0.001, 5.0);
        for integrator in [Integrator::Exact, Integrator::Trapezoidal] {
            let b = run(integrator, 0.001, 5.0);
            let diff = a
                .lateral_deviation
                .iter()
                .zip(&b.lateral_deviation)
                .fold(0.0_f64, |d, (x, y)| d.max((x - y).abs()));
            assert!(diff < 1e-4, "{integrator:?}: {diff}");
        }
    }

    #[test]
    fn bad_configuration_is_rejected() {
        let plant = WhippleModel::benchmark();
        let p = RiderProperties::default();
        let path = curve(4.0);
        let bad = [
            SimulationConfig {
                plant_step: 0.0,
                ..Default::default()
            },
            SimulationConfig {
                plant_step: 0.003,
                ..Default::default()
            },
            SimulationConfig {
                plant_step: 0.02,
                ..Default::default()
            },
            SimulationConfig {
                duration: 100.0,
                ..Default::default()
            },
            SimulationConfig {
                speed: -1.0,
                ..Default::default()
            },
        ];
        for config in bad {
            assert!(
                simulate(&plant, &plant, &p, &path, &config).is_err(),
                "{config:?}"
            );
        }
    }

    #[test]
    fn a_rider_without_gains_falls() {
        let plant = WhippleModel::benchmark();
        let p = RiderProperties {
            torque_limit: 1e-9,
            ..Default::default()
        };
        let config = SimulationConfig {
            initial_state: Some(vec![0.05, 0.0, 0.0, 0.0]),
            duration: 20.0,
            speed: 2.0,
            ..Default::default()
        };
        let path = curve(2.0);
        let r = simulate(&plant, &plant, &p, &path, &config).expect("run");
        assert_eq!(r.metrics.status, Status::Fell);
        assert!(r.metrics.fall_time.is_some());
        assert_eq!(r.time.len(), r.x.len());
    }

    #[test]
    fn counter_steer_detection() {
        let signal = [0.0, -0.5, -1.0, -0.2, 2.0, 3.0, 1.0];
        let (opposes, extreme) = counter_steer(&signal, 1.0);
        assert_eq!(opposes, Some(true));
        assert_eq!(extreme, -1.0);
        assert_eq!(counter_steer(&[0.0, 1.0, 2.0], 1.0).0, Some(false));
    }
}
