//! The run: a rider riding a linear plant along a path at constant speed.
//!
//! State. z = [x_p, n, ψ]: the plant's states x_p, two neuromuscular states
//! (applied torque T and its rate) per rider channel, and the heading ψ' = r(x_p)
//! (the augmentation of [`super::augment`]). The rear contact point X, Y follows
//! the nonlinear ground-plane kinematics X' = v cos ψ − u sin ψ,
//! Y' = v sin ψ + u cos ψ, u the plant's lateral-velocity row. The applied torques
//! drive the plant's inputs of the same names; an optional disturbance pulse
//! drives one more plant input directly.
//!
//! Time. Fixed plant step h; the rider samples every Ts = n h and holds its
//! command; the disturbance is evaluated at the start of each step and held over
//! it. Per step k: (1) project (X, Y, ψ) onto the path; at a rider sample, measure
//! and update the command; |e_y| > `path_limit` makes this step the last, with
//! status `LostPath`; (2) record; (3) integrate to t_{k+1} (see
//! [`crate::integrate`]); (4) |roll| > `fall_limit` or |steer| > `steer_limit`
//! ends the run with status `Fell` (the state beyond the limit is recorded), a
//! non-finite state with `Diverged`.
//!
//! Everything that does not change during a run (the step map, the rider's
//! folded gains, the path's curvature profile) is built once by
//! [`ClosedLoop::new`]; [`ClosedLoop::run`] allocates its buffers once and
//! nothing per step.

use std::sync::Arc;

use super::augment::{augment, Augmentation, Neuromuscular};
use super::config::{SimulationConfig, Status, MAX_HISTORY_VALUES};
use super::crossover::{channel, FrontContact, InnerLoops, OuterLoops};
use super::history::{
    CrossoverSignals, History, MetricsOnly, Observer, Snapshot, CROSSOVER_CHANNELS, SCALAR_CHANNELS,
};
use super::metrics::{
    CounterSteerWindow, Metrics, MetricsAccumulator, Sample, TURN_IN_FRACTION, TURN_SIGNIFICANCE,
};
use super::nonlinear_step::{NonlinearStepper, Scratch, StepFailure};
use super::plant::Plant;
use super::preview::CurvatureProfile;
use crate::crossover::{CrossoverGains, CrossoverProperties};
use crate::error::{fmt_value, Error, Result};
use crate::integrate::{HeadingTrig, Stepper};
use crate::models::nonlinear::{NonlinearPlant, SpeedMode};
use crate::models::LinearModel;
use crate::path::{Path, Projection};
use crate::rider::{RiderController, RiderDesign, RiderProperties, RiderRuntime};

/// Plant steps between two calls of the interruption check.
pub const CHECK_EVERY: usize = 100_000;

pub(super) fn state_row(model: &dyn LinearModel, name: &str, what: &str) -> Result<usize> {
    Plant::Linear(model).state_row(name, what)
}

/// The direction d of the path's first turn (+1 right, −1 left, 0 for a
/// straight path) and where to look for counter-steering
/// ([`CounterSteerWindow`]). The first turn is where the path first curves by
/// more than [`TURN_SIGNIFICANCE`] of its largest |curvature|, until its
/// curvature in that direction falls back below that (a curve entry's turn
/// never ends; a lane change's first bend ends before its inflection): a
/// relative threshold, so that the ringing of a waypoint spline on its
/// straights (curvatures of 1e-5 1/m and less) is not a turn. The rider sees
/// the turn `preview_time` [s] before reaching it at `speed` [m/s].
pub fn counter_steer_window(
    path: &Path,
    speed: f64,
    preview_time: f64,
    gravity: f64,
) -> (f64, CounterSteerWindow) {
    let largest = path
        .curvature_cells()
        .fold(0.0_f64, |m, (_, _, k0, k1)| m.max(k0.abs()).max(k1.abs()));
    if largest == 0.0 {
        return (0.0, CounterSteerWindow::NONE);
    }
    let threshold = TURN_SIGNIFICANCE * largest;
    // Where the linear curvature from x0 to x1 over a cell crosses `threshold`.
    let crossing = |s0: f64, length: f64, x0: f64, x1: f64| {
        s0 + length * ((threshold - x0) / (x1 - x0)).clamp(0.0, 1.0)
    };
    let mut direction = 0.0;
    let mut start = 0.0;
    let mut sharpest: f64 = 0.0;
    let mut end = f64::INFINITY;
    for (s0, length, k0, k1) in path.curvature_cells() {
        if direction == 0.0 {
            if k0.abs() <= threshold && k1.abs() <= threshold {
                continue;
            }
            if k0.abs() > threshold {
                direction = k0.signum();
                start = s0;
            } else {
                direction = k1.signum();
                start = crossing(s0, length, k0.abs(), k1.abs());
            }
        }
        let (a, b) = (direction * k0, direction * k1);
        if a <= threshold && b <= threshold && s0 > start {
            end = s0;
            break;
        }
        sharpest = sharpest.max(a).max(b);
        if a > threshold && b <= threshold {
            end = crossing(s0, length, a, b);
            break;
        }
    }
    (
        direction,
        CounterSteerWindow {
            start: (start / speed - preview_time).max(0.0),
            end: end / speed,
            roll_in: TURN_IN_FRACTION * (speed * speed * sharpest / gravity).atan(),
        },
    )
}

/// How the plant's part of the loop state advances over one step.
#[derive(Debug, Clone)]
enum Dynamics {
    /// A linear plant: z = [x_p, n, ψ], the step maps of [`Stepper`], the rear
    /// contact point by quadrature.
    Linear(Stepper),
    /// A nonlinear plant: z = [x_p, n], the rear contact point and yaw among
    /// the plant's own states ([`super::nonlinear_step`]).
    Nonlinear {
        stepper: NonlinearStepper,
        x_index: usize,
        y_index: usize,
    },
}

/// The lean of the whole bicycle–rider system.
#[derive(Clone)]
enum SystemLean {
    /// A row over the plant states.
    Row(Vec<f64>),
    /// The nonlinear plant's own ([`NonlinearPlant::system_lean`]).
    Plant(Arc<dyn NonlinearPlant>),
}

impl std::fmt::Debug for SystemLean {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SystemLean::Row(row) => f.debug_tuple("Row").field(row).finish(),
            SystemLean::Plant(plant) => f.debug_tuple("Plant").field(&plant.name()).finish(),
        }
    }
}

/// The rear wheel's rate of a nonlinear plant's initial `state` must be the one
/// of the run's `speed` (the speed the rider is designed for): held, the rate
/// never changes; free, it starts there (a free bicycle cannot start from rest:
/// the run's speed must be positive).
fn check_initial_speed(plant: &dyn NonlinearPlant, state: &[f64], speed: f64) -> Result<()> {
    let Some(i) = plant.state_index("rear_wheel_rate") else {
        return Ok(());
    };
    let wanted = plant.upright_state(speed)[i];
    if (state[i] - wanted).abs() > 1e-9 * wanted.abs().max(1.0) {
        let mode = match plant.speed_mode() {
            SpeedMode::Held => "the speed is held, so the rate stays what it starts at",
            SpeedMode::Free => "the free bicycle starts at the run's speed",
        };
        return Err(Error::argument(
            "initial_state rear_wheel_rate",
            fmt_value(state[i]),
            &format!(
                "is not the rate of the run's speed {speed} m/s ({} rad/s); {mode}",
                fmt_value(wanted)
            ),
        ));
    }
    Ok(())
}

/// The crossover rider of a run ([`super::crossover`]).
#[derive(Debug, Clone)]
struct CrossoverRun {
    outer: OuterLoops,
    inner: InnerLoops,
    /// Row of the steer angle in the loop state.
    steer: usize,
}

/// The rider of a run being prepared.
#[derive(Clone, Copy)]
enum RiderSpec<'a> {
    /// No rider: an uncontrolled run.
    None,
    /// The rider of Edelmann, Haudum & Plöchl (2015): its design and properties.
    Paper(&'a RiderDesign, &'a RiderProperties),
    /// The crossover rider of Hess, Moore & Hubbard (2012) with its gains.
    Crossover(&'a CrossoverProperties, CrossoverGains),
}

/// A closed loop ready to run: plant, rider (or none: an uncontrolled run) and
/// path at one speed.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    controller: Option<RiderController>,
    crossover: Option<CrossoverRun>,
    dynamics: Dynamics,
    n_z: usize,
    profile: CurvatureProfile,
    path: Path,
    speed: f64,
    step: f64,
    steps: usize,
    per_sample: usize,
    fall_limit: f64,
    steer_limit: f64,
    path_limit: f64,
    n_p: usize,
    m: usize,
    n_w: usize,
    heading_index: usize,
    roll_index: usize,
    steer_index: Option<usize>,
    steer_channel: Option<usize>,
    lean_channel: Option<usize>,
    /// Plant rows of the sensed internal-model states.
    measure_rows: Vec<usize>,
    /// (start, duration, amplitude) of the disturbance pulse.
    disturbance: Option<(f64, f64, f64)>,
    initial_state: Vec<f64>,
    lean: SystemLean,
    direction: f64,
    window: CounterSteerWindow,
    expected_steady_roll: f64,
    state_names: Vec<String>,
    input_names: Vec<String>,
}

impl ClosedLoop {
    /// Prepares `plant` ridden by the rider with `properties` and the controller
    /// `design` (made with the same properties at `config.speed`, see
    /// [`crate::rider::design`]) along `path`.
    pub fn new(
        plant: &dyn LinearModel,
        design: &RiderDesign,
        properties: &RiderProperties,
        path: &Path,
        config: &SimulationConfig,
    ) -> Result<Self> {
        Self::build(
            Plant::Linear(plant),
            Some((design, properties)),
            path,
            config,
        )
    }

    /// Prepares `plant` (linear or nonlinear) ridden by the rider of `rider`
    /// (its design and properties, as for [`Self::new`]) along `path`; `None`
    /// rides no rider (an uncontrolled run: the plant from its initial state
    /// under the disturbance alone, the path only measured against).
    pub fn build(
        plant: Plant<'_>,
        rider: Option<(&RiderDesign, &RiderProperties)>,
        path: &Path,
        config: &SimulationConfig,
    ) -> Result<Self> {
        let spec = match rider {
            Some((design, properties)) => RiderSpec::Paper(design, properties),
            None => RiderSpec::None,
        };
        Self::build_spec(plant, spec, path, config)
    }

    /// Prepares `plant` ridden by the crossover rider of Hess, Moore & Hubbard
    /// (2012) with `properties` and `gains` (designed for `config.speed` or
    /// given) along `path` ([`super::crossover`]). The rider's outer loops are
    /// sampled at every plant step.
    pub fn build_crossover(
        plant: Plant<'_>,
        properties: &CrossoverProperties,
        gains: CrossoverGains,
        path: &Path,
        config: &SimulationConfig,
    ) -> Result<Self> {
        Self::build_spec(plant, RiderSpec::Crossover(properties, gains), path, config)
    }

    fn build_spec(
        plant: Plant<'_>,
        spec: RiderSpec<'_>,
        path: &Path,
        config: &SimulationConfig,
    ) -> Result<Self> {
        let v = config.speed;
        let h = config.plant_step;
        let rider = match spec {
            RiderSpec::Paper(design, properties) => Some((design, properties)),
            _ => None,
        };
        let front = FrontContact::of(&plant.whipple_reduction());
        let (steps, per_sample, lookahead) = match spec {
            RiderSpec::Crossover(properties, _) => {
                properties.validate()?;
                let (steps, _) = config.check(h)?;
                // The front contact runs the wheelbase ahead of the rear, and
                // previews v τ_p beyond it.
                (steps, 1, properties.preview() + front.wheelbase / v)
            }
            RiderSpec::Paper(design, properties) => {
                properties.validate()?;
                let (steps, per_sample) = config.check(properties.sample_time)?;
                if (design.speed - v).abs() > 1e-12 * v
                    || design.sample_time != properties.sample_time
                {
                    return Err(Error::argument(
                        "rider design",
                        format!("at {} m/s, Ts {} s", design.speed, design.sample_time),
                        &format!(
                            "was made for another run (speed {v} m/s, sample time {} s)",
                            properties.sample_time
                        ),
                    ));
                }
                (
                    steps,
                    per_sample,
                    properties.perception_delay + properties.preview_time,
                )
            }
            RiderSpec::None => {
                let (steps, _) = config.check(h)?;
                (steps, 1, 0.0)
            }
        };
        let needed = v * (steps as f64 * h + lookahead);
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
        let n_p = plant.n_states();
        let crossover_inputs: Vec<String> = match spec {
            RiderSpec::Crossover(properties, _) => {
                vec![channel(properties.input, plant)?.to_string()]
            }
            _ => Vec::new(),
        };
        let inputs: &[String] = match rider {
            Some((_, properties)) => &properties.inputs,
            None => &crossover_inputs,
        };
        let m = inputs.len();
        let measure_rows: Vec<usize> = match rider {
            Some((design, _)) => design.state_names[2..design.n_sensed]
                .iter()
                .map(|name| plant.state_row(name, "internal-model state"))
                .collect::<Result<_>>()?,
            None => Vec::new(),
        };
        let commanded = inputs
            .iter()
            .map(|name| plant.input_column(name, "plant input"))
            .collect::<Result<Vec<_>>>()?;
        let direct = match &config.disturbance {
            Some(d) => Some(plant.input_column(&d.input, "plant input")?),
            None => None,
        };
        let roll_index = plant.state_row("roll", "fall detection state")?;
        let lean = match (&config.system_lean, plant) {
            (Some(row), _) => {
                if row.len() != n_p || row.iter().any(|x| !x.is_finite()) {
                    return Err(Error::argument(
                        "system_lean",
                        format!("{row:?}"),
                        &format!("must hold {n_p} finite values, one per plant state"),
                    ));
                }
                SystemLean::Row(row.clone())
            }
            (None, Plant::Linear(model)) => {
                SystemLean::Row(model.system_lean_row().iter().copied().collect())
            }
            (None, Plant::Nonlinear(model)) => SystemLean::Plant(model.clone()),
        };
        let start = path.start();
        let initial_state = match (&config.initial_state, plant) {
            (Some(x), _) if x.len() != n_p || x.iter().any(|x| !x.is_finite()) => {
                return Err(Error::argument(
                    "initial_state",
                    format!("{x:?}"),
                    &format!("must hold {n_p} finite values"),
                ));
            }
            (Some(x), Plant::Linear(_)) => x.clone(),
            (None, Plant::Linear(_)) => vec![0.0; n_p],
            (Some(x), Plant::Nonlinear(model)) => {
                model.check_state(x)?;
                check_initial_speed(&**model, x, v)?;
                x.clone()
            }
            (None, Plant::Nonlinear(model)) => {
                let mut x = model.upright_state(v);
                for (name, value) in [("x", start.x), ("y", start.y), ("yaw", start.heading)] {
                    x[plant.state_row(name, "path start")?] = value;
                }
                x
            }
        };
        let neuromuscular = match spec {
            RiderSpec::Paper(_, properties) => Some(Neuromuscular {
                frequency: properties.neuromuscular_frequency,
                damping: properties.neuromuscular_damping,
            }),
            RiderSpec::Crossover(properties, _) => Some(Neuromuscular {
                frequency: properties.neuromuscular_frequency,
                damping: properties.neuromuscular_damping,
            }),
            RiderSpec::None => None,
        };
        let crossover = match spec {
            RiderSpec::Crossover(properties, gains) => {
                let steer = plant.state_row("steer", "crossover rider's steer")?;
                let inner = InnerLoops::new(
                    &gains,
                    properties.input,
                    plant.state_row("roll", "crossover rider's roll")?,
                    plant.state_row("roll_rate", "crossover rider's roll rate")?,
                    steer,
                );
                let outer = OuterLoops::new(properties, gains, front, v, h, path, needed)?;
                Some(CrossoverRun {
                    outer,
                    inner,
                    steer,
                })
            }
            _ => None,
        };

        let (dynamics, n_z, heading_index) = match plant {
            Plant::Linear(model) => {
                let direct: Vec<usize> = direct.into_iter().collect();
                let system = augment(
                    model,
                    v,
                    &commanded,
                    &direct,
                    inputs,
                    &Augmentation {
                        path_errors: false,
                        neuromuscular,
                        heading: true,
                        lateral_position: false,
                    },
                )?;
                let n_z = system.n_states();
                let heading_index = system.heading_index.unwrap_or(n_z - 1);
                let mut b = nalgebra::DMatrix::zeros(n_z, m + direct.len());
                b.view_mut((0, 0), (n_z, m)).copy_from(&system.b);
                // The crossover rider's inner loops closed: its one channel's
                // command U_nm = f · z + g φ_c, so A + b f and the column b g
                // of φ_c.
                let mut a = system.a.clone();
                if let Some(c) = &crossover {
                    let row = c.inner.row(n_z);
                    for i in 0..n_z {
                        let bi = system.b[(i, 0)];
                        if bi != 0.0 {
                            for (j, f) in row.iter().enumerate() {
                                a[(i, j)] += bi * f;
                            }
                        }
                        b[(i, 0)] = bi * c.inner.gain;
                    }
                }
                if !direct.is_empty() {
                    b.view_mut((0, m), (n_z, direct.len())).copy_from(&system.d);
                }
                let mut heading = vec![0.0; n_z];
                heading[heading_index] = 1.0;
                let mut lateral = vec![0.0; n_z];
                for (i, value) in model.lateral_velocity_row().iter().enumerate() {
                    lateral[i] = *value;
                }
                let stepper = Stepper::new(config.integrator, &a, &b, h, &heading, &lateral)?;
                (Dynamics::Linear(stepper), n_z, heading_index)
            }
            Plant::Nonlinear(model) => {
                if config.integrator != crate::integrate::Integrator::Rk4 {
                    return Err(Error::argument(
                        "integrator",
                        format!("'{}'", config.integrator.name()),
                        &format!(
                            "the nonlinear {} plant is integrated by rk4 only (the others \
                             are maps of a linear plant)",
                            model.name()
                        ),
                    ));
                }
                let low_pass = neuromuscular.unwrap_or(Neuromuscular {
                    frequency: 0.0,
                    damping: 0.0,
                });
                let mut stepper = NonlinearStepper::new(
                    model.clone(),
                    commanded,
                    direct,
                    low_pass.frequency,
                    low_pass.damping,
                    h,
                )?;
                if let (Some(c), RiderSpec::Crossover(properties, _)) = (&crossover, spec) {
                    // Inner and outer loops inside every RK4 stage: φ_c is
                    // not held, the run is fourth order in the step.
                    stepper = stepper
                        .with_inner_loops(c.inner.clone())?
                        .with_outer_loops(
                            properties.path_filter_frequency,
                            properties.path_filter_damping,
                        )?;
                }
                let n_z = stepper.n_z();
                let dynamics = Dynamics::Nonlinear {
                    stepper,
                    x_index: plant.state_row("x", "rear contact point")?,
                    y_index: plant.state_row("y", "rear contact point")?,
                };
                (dynamics, n_z, plant.state_row("yaw", "heading")?)
            }
        };

        let profile = CurvatureProfile::new(path);
        let preview_time = match spec {
            RiderSpec::Paper(_, p) => p.preview_time,
            RiderSpec::Crossover(p, _) => p.preview(),
            RiderSpec::None => 0.0,
        };
        let (direction, window) = counter_steer_window(path, v, preview_time, plant.gravity());
        let final_curvature = path.curvature(path.length());
        let channel = |name: &str| inputs.iter().position(|s| s == name);
        Ok(ClosedLoop {
            controller: rider
                .map(|(design, properties)| RiderController::new(design.clone(), properties)),
            crossover,
            dynamics,
            n_z,
            profile,
            path: path.clone(),
            speed: v,
            step: h,
            steps,
            per_sample,
            fall_limit: config.fall_limit,
            steer_limit: config.steer_limit,
            // Without a rider there is nobody to lose the path: the path is
            // only measured against.
            path_limit: if !matches!(spec, RiderSpec::None) {
                config.path_limit
            } else {
                f64::INFINITY
            },
            n_p,
            m,
            n_w: m + usize::from(config.disturbance.is_some()),
            heading_index,
            roll_index,
            steer_index: plant.state_index("steer"),
            steer_channel: channel("steer_torque"),
            lean_channel: channel("lean_torque"),
            measure_rows,
            disturbance: config
                .disturbance
                .as_ref()
                .map(|d| (d.start, d.duration, d.amplitude)),
            initial_state,
            lean,
            direction,
            window,
            expected_steady_roll: (v * v * final_curvature / plant.gravity()).atan(),
            state_names: plant.state_names().iter().map(|s| s.to_string()).collect(),
            input_names: inputs.to_vec(),
        })
    }

    /// Plant state names.
    pub fn state_names(&self) -> &[String] {
        &self.state_names
    }

    /// Rider channel names.
    pub fn input_names(&self) -> &[String] {
        &self.input_names
    }

    /// A history that keeps every `every`-th step, checked against
    /// [`MAX_HISTORY_VALUES`].
    pub fn history(&self, every: usize) -> Result<History> {
        if every == 0 {
            return Err(Error::argument("record_every", 0, "must be at least 1"));
        }
        let rows = self.steps / every + 2;
        let extra = if self.crossover.is_some() {
            CROSSOVER_CHANNELS
        } else {
            0
        };
        let per_row = self.n_p + 2 * self.m + SCALAR_CHANNELS + extra;
        let values = rows.saturating_mul(per_row);
        if values > MAX_HISTORY_VALUES {
            return Err(Error::argument(
                "history",
                format!("{rows} rows of {per_row} values"),
                &format!(
                    "exceeds {MAX_HISTORY_VALUES} values; record every k-th step \
                     (record_every), shorten the run or lengthen the step"
                ),
            ));
        }
        Ok(History::with_capacity(rows, every, self.n_p, self.m))
    }

    /// Runs the loop, showing every step to `observer`, and returns the metrics.
    /// `interrupted` is asked every [`CHECK_EVERY`] steps whether to stop (then
    /// the run ends with [`Error::Interrupted`]).
    pub fn run<O: Observer + ?Sized>(
        &self,
        observer: &mut O,
        interrupted: &mut dyn FnMut() -> bool,
    ) -> Result<Metrics> {
        let (n_p, m, h, v) = (self.n_p, self.m, self.step, self.speed);
        let n_z = self.n_z;
        let psi = self.heading_index;
        let mut z = vec![0.0; n_z];
        z[..n_p].copy_from_slice(&self.initial_state);
        let mut next = vec![0.0; n_z];
        let mut w = vec![0.0; self.n_w];
        let mut applied = vec![0.0; m];
        let n_sensed = self.controller.as_ref().map_or(0, |c| c.sensed());
        let mut measured = vec![0.0; n_sensed];
        let start = self.path.start();
        let mut position = match &self.dynamics {
            Dynamics::Linear(_) => {
                z[psi] = start.heading;
                (start.x, start.y)
            }
            Dynamics::Nonlinear {
                x_index, y_index, ..
            } => (z[*x_index], z[*y_index]),
        };
        let mut scratch = match &self.dynamics {
            Dynamics::Nonlinear { stepper, .. } => stepper.scratch(),
            Dynamics::Linear(_) => Scratch::default(),
        };

        let first = self.path.project(position.0, position.1, z[psi], 0.0);
        self.measure(&z, &first, &mut measured);
        let mut rider = self
            .controller
            .as_ref()
            .map(|c| RiderRuntime::new(c, &measured, first.arc_length));
        let mut outer = self.crossover.as_ref().map(|c| {
            c.outer
                .start(&self.path, position, z[psi], z[c.steer], first.arc_length)
        });
        // The path filter's state in the loop state when the outer loops are
        // staged (nonlinear plants): at rest on the first previewed point.
        let filter_row = match &self.dynamics {
            Dynamics::Nonlinear { stepper, .. } => stepper.filter_row(),
            Dynamics::Linear(_) => None,
        };
        if let (Some(row), Some(state)) = (filter_row, &outer) {
            z[row] = state.filtered;
            z[row + 1] = state.filtered_rate;
        }
        let mut crossover_command = [0.0];
        let mut metrics =
            MetricsAccumulator::new(self.direction, self.window, self.steps as f64 * h);

        // The path. At each rider sample the full projection, from the foot
        // point extrapolated from the last two samples' (which leaves Newton's
        // projection about one correction to make); between samples only the
        // lateral deviation for the metrics, and the full projection (on its
        // own cell guess, so that it changes nothing else) at the steps the
        // observer wants. The run is the same whatever the observer.
        let mut cell = 0;
        let mut side_cell = 0;
        let mut sample_arc = first.arc_length;
        let mut sample_advance = v * h * self.per_sample as f64;
        let mut since_sample = 0;
        let mut status = Status::Completed;
        let mut fall_time = None;
        let mut heading_trig = HeadingTrig::default();
        for k in 0..=self.steps {
            if k % CHECK_EVERY == 0 && k > 0 && interrupted() {
                return Err(Error::Interrupted);
            }
            let t = k as f64 * h;
            let mut last = status != Status::Completed || k == self.steps;
            let sample = since_sample == 0 && status == Status::Completed;
            // Between samples the foot point's guess: the last sample's advanced
            // by the fraction of a sample since.
            let between_hint =
                sample_arc + sample_advance * (since_sample as f64 / self.per_sample as f64);
            let (x, y) = position;
            let projection = if sample {
                let hint = if k == 0 {
                    0.0
                } else {
                    sample_arc + sample_advance
                };
                let p = self.path.project_near(x, y, z[psi], hint, &mut cell);
                if k > 0 {
                    sample_advance = p.arc_length - sample_arc;
                }
                sample_arc = p.arc_length;
                if let (Some(rider), Some(controller)) = (rider.as_mut(), &self.controller) {
                    self.measure(&z, &p, &mut measured);
                    let command = rider.sample(controller, &measured, p.arc_length, &self.profile);
                    w[..m].copy_from_slice(command);
                }
                if let (Some(state), Some(c)) = (outer.as_mut(), &self.crossover) {
                    w[0] = match filter_row {
                        Some(row) => c
                            .outer
                            .sample_staged(state, &self.path, position, z[psi], z[c.steer], z[row]),
                        None => c
                            .outer
                            .sample(state, &self.path, position, z[psi], z[c.steer]),
                    };
                }
                Some(p)
            } else {
                None
            };
            since_sample = if since_sample + 1 == self.per_sample {
                0
            } else {
                since_sample + 1
            };
            let lateral_deviation = match &projection {
                Some(p) => p.lateral_deviation,
                None => self
                    .path
                    .lateral_deviation_near(x, y, z[psi], between_hint, &mut cell),
            };
            if lateral_deviation.abs() > self.path_limit && status == Status::Completed {
                status = Status::LostPath;
                fall_time = Some(t);
                last = true;
            }
            if let Some((start, duration, amplitude)) = self.disturbance {
                w[m] = if t >= start && t < start + duration {
                    amplitude
                } else {
                    0.0
                };
            }
            for (j, value) in applied.iter_mut().enumerate() {
                *value = z[n_p + 2 * j];
            }
            let wanted = observer.wants(k, last);
            // The system's lean is read in the metrics' steady window only,
            // and by the observer.
            let system_lean: f64 = if wanted || metrics.reads_system_lean(t) {
                self.system_lean(&z[..n_p])
            } else {
                0.0
            };
            metrics.push(&Sample {
                time: t,
                lateral_deviation,
                roll: z[self.roll_index],
                steer: self.steer_index.map(|i| z[i]),
                steer_torque: self.steer_channel.map(|j| applied[j]),
                lean_torque: self.lean_channel.map(|j| applied[j]),
                system_lean,
            });
            if wanted {
                // The crossover rider's command into the low pass is U_nm of
                // the state under φ_c at the step's start (w₀; held over the
                // step on a linear plant).
                let (commanded, crossover_signals) = match (&self.crossover, &outer) {
                    (Some(c), Some(state)) => {
                        crossover_command[0] = c.inner.command(&z, w[0]);
                        (
                            &crossover_command[..],
                            Some(CrossoverSignals {
                                front_lateral_deviation: state.front_deviation,
                                roll_command: w[0],
                            }),
                        )
                    }
                    _ => (&w[..m], None),
                };
                let projection = projection.unwrap_or_else(|| Projection {
                    lateral_deviation,
                    ..self
                        .path
                        .project_near(x, y, z[psi], between_hint, &mut side_cell)
                });
                observer.observe(
                    &Snapshot {
                        step: k,
                        time: t,
                        plant: &z[..n_p],
                        applied: &applied,
                        commanded,
                        disturbance: if self.n_w > m { w[m] } else { 0.0 },
                        position,
                        heading: z[psi],
                        projection: &projection,
                        system_lean,
                        crossover: crossover_signals,
                    },
                    last,
                );
            }
            if last {
                break;
            }
            match &self.dynamics {
                Dynamics::Linear(stepper) => {
                    stepper.step(&z, &mut next, &mut position, &w, v, &mut heading_trig);
                }
                Dynamics::Nonlinear {
                    stepper,
                    x_index,
                    y_index,
                } => match match (filter_row, &self.crossover, &outer) {
                    (Some(row), Some(c), Some(state)) => {
                        let mut cell = state.cell();
                        let (xi, yi, steer) = (*x_index, *y_index, c.steer);
                        let mut stage = |fraction: f64, zs: &[f64]| {
                            c.outer.stage(
                                state,
                                &mut cell,
                                &self.path,
                                (zs[xi], zs[yi]),
                                zs[psi],
                                zs[steer],
                                zs[row],
                                fraction,
                            )
                        };
                        stepper.step_staged(&z, &mut next, &w, &mut scratch, &mut stage)
                    }
                    _ => stepper.step(&z, &mut next, &w, &mut scratch),
                } {
                    Ok(()) => position = (next[*x_index], next[*y_index]),
                    Err(StepFailure::Contact(_)) => {
                        status = Status::ContactLost;
                        fall_time = Some((k + 1) as f64 * h);
                        // No state on the constraint to record: end here.
                        break;
                    }
                },
            }
            std::mem::swap(&mut z, &mut next);
            // One sum tells whether anything is non-finite (a NaN or an
            // infinity carries into it); only an overflowing sum of finite
            // values needs the element-wise check.
            let total = z.iter().sum::<f64>() + position.0 + position.1;
            let finite = || {
                z.iter().all(|x| x.is_finite()) && position.0.is_finite() && position.1.is_finite()
            };
            if !total.is_finite() && !finite() {
                status = Status::Diverged;
                fall_time = Some((k + 1) as f64 * h);
                // Nothing finite to record or project: end here.
                break;
            }
            let steer_beyond = self
                .steer_index
                .is_some_and(|i| z[i].abs() > self.steer_limit);
            if z[self.roll_index].abs() > self.fall_limit || steer_beyond {
                status = Status::Fell;
                fall_time = Some((k + 1) as f64 * h);
            }
        }
        Ok(metrics.finish(
            status,
            fall_time,
            self.expected_steady_roll,
            self.steer_channel.is_some(),
        ))
    }

    /// The lean of the whole system at plant state `x`.
    #[inline]
    fn system_lean(&self, x: &[f64]) -> f64 {
        match &self.lean {
            SystemLean::Row(row) => row.iter().zip(x).map(|(a, b)| a * b).sum(),
            SystemLean::Plant(plant) => plant.system_lean(x),
        }
    }

    /// The rider's sensed state from the plant: path errors, then the
    /// internal-model states by name.
    #[inline]
    fn measure(&self, z: &[f64], projection: &Projection, out: &mut [f64]) {
        if out.len() < 2 {
            // No rider: nothing is sensed.
            return;
        }
        out[0] = projection.lateral_deviation;
        out[1] = projection.heading_error;
        for (slot, &row) in out[2..].iter_mut().zip(&self.measure_rows) {
            *slot = z[row];
        }
    }

    /// Runs the loop keeping only the metrics.
    pub fn run_metrics(&self) -> Result<Metrics> {
        self.run(&mut MetricsOnly, &mut || false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closed_loop::{simulate, InternalModel, SimulationConfig};
    use crate::integrate::Integrator;
    use crate::models::WhippleModel;
    use crate::rider::design;

    /// `simulate` with the plant's own bicycle as the internal model, every
    /// step recorded, never interrupted.
    fn ride(
        plant: &dyn LinearModel,
        properties: &RiderProperties,
        path: &Path,
        config: &SimulationConfig,
    ) -> Result<crate::closed_loop::SimulationResult> {
        simulate(
            plant,
            InternalModel::Plant,
            properties,
            path,
            config,
            1,
            &mut || false,
        )
    }

    fn curve(speed: f64) -> Path {
        Path::curve_entry(20.0, 10.0, 15.0, false, speed * 20.0).expect("path")
    }

    fn run(integrator: Integrator, h: f64, duration: f64) -> crate::closed_loop::SimulationResult {
        let plant = WhippleModel::benchmark();
        let config = SimulationConfig {
            speed: 4.0,
            duration,
            plant_step: h,
            integrator,
            ..Default::default()
        };
        ride(&plant, &RiderProperties::default(), &curve(4.0), &config).expect("run")
    }

    #[test]
    fn curve_entry_with_defaults_stays_upright_and_counter_steers() {
        let r = run(Integrator::Rk4, 0.001, 17.5);
        let m = &r.metrics;
        assert_eq!(m.status, Status::Completed, "{m:?}");
        assert_eq!(m.counter_steer, Some(true), "{m:?}");
        assert!(m.max_lateral_deviation < 0.02, "{m:?}");
        // A left turn leans left, by about the point-mass estimate.
        let steady = m.steady_roll.expect("completed");
        assert!(steady < 0.0 && m.expected_steady_roll < 0.0);
        assert!(
            (steady / m.expected_steady_roll - 1.0).abs() < 0.05,
            "{m:?}"
        );
    }

    #[test]
    fn integrators_agree_to_their_orders() {
        // At h = 1 ms over 5 s: RK4's error (order 4) is below 1e-10 m of lateral
        // deviation, the trapezoidal rule's (order 2) below 1e-7 m.
        let exact = run(Integrator::Exact, 0.001, 5.0);
        for (integrator, bound) in [(Integrator::Rk4, 1e-10), (Integrator::Trapezoidal, 1e-7)] {
            let other = run(integrator, 0.001, 5.0);
            let diff = exact
                .history
                .lateral_deviation
                .iter()
                .zip(&other.history.lateral_deviation)
                .fold(0.0_f64, |d, (x, y)| d.max((x - y).abs()));
            assert!(diff < bound, "{integrator:?}: {diff}");
        }
    }

    #[test]
    fn bad_configuration_is_rejected() {
        let plant = WhippleModel::benchmark();
        let p = RiderProperties::default();
        let d = design(&plant, &p, 4.0).expect("design");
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
                duration: 1e5,
                plant_step: 1e-5,
                ..Default::default()
            },
            SimulationConfig {
                speed: 5.0,
                ..Default::default()
            },
            SimulationConfig {
                steer_limit: 0.0,
                ..Default::default()
            },
            SimulationConfig {
                steer_limit: f64::NAN,
                ..Default::default()
            },
        ];
        for config in bad {
            assert!(
                ClosedLoop::new(&plant, &d, &p, &path, &config).is_err(),
                "{config:?}"
            );
        }
    }

    #[test]
    fn the_counter_steer_window_follows_the_path() {
        use crate::path::{Pose, Segment};
        // A first bend that reverses half way (a lane change): largest |curvature|
        // 0.2, so the turn runs from 0.02 (0.4 m into the first clothoid) until
        // the curvature falls back to 0.02, 1.8 m into the second.
        let path = Path::from_segments(
            Pose::default(),
            &[
                Segment::Straight { length: 10.0 },
                Segment::Clothoid {
                    length: 4.0,
                    start_curvature: 0.0,
                    end_curvature: 0.2,
                },
                Segment::Clothoid {
                    length: 4.0,
                    start_curvature: 0.2,
                    end_curvature: -0.2,
                },
                Segment::Arc {
                    length: 5.0,
                    curvature: -0.2,
                },
            ],
        )
        .expect("path");
        let (d, w) = counter_steer_window(&path, 4.0, 2.0, 9.81);
        assert_eq!(d, 1.0);
        assert!((w.start - (10.4 / 4.0 - 2.0)).abs() < 1e-12, "{w:?}");
        assert!((w.end - 15.8 / 4.0).abs() < 1e-9, "{w:?}");
        assert!((w.roll_in - 0.5 * (16.0 * 0.2 / 9.81_f64).atan()).abs() < 1e-12);
        // A left curve entry never ends its first turn; a straight has none.
        let (d, w) = counter_steer_window(&curve(4.0), 4.0, 2.0, 9.81);
        assert_eq!((d, w.end), (-1.0, f64::INFINITY));
        // 10 % of 1/15 is reached 1 m into the 10 m clothoid.
        assert!((w.start - (21.0 / 4.0 - 2.0)).abs() < 1e-12, "{w:?}");
        let straight = Path::from_segments(Pose::default(), &[Segment::Straight { length: 50.0 }])
            .expect("path");
        assert_eq!(
            counter_steer_window(&straight, 4.0, 2.0, 9.81),
            (0.0, CounterSteerWindow::NONE)
        );
    }

    #[test]
    fn a_run_beyond_the_path_limit_ends_as_lost_path_at_that_step() {
        let plant = WhippleModel::benchmark();
        let config = SimulationConfig {
            path_limit: 0.002,
            duration: 17.5,
            ..Default::default()
        };
        let r = ride(&plant, &RiderProperties::default(), &curve(4.0), &config).expect("run");
        assert_eq!(r.metrics.status, Status::LostPath);
        assert!(r.metrics.fell && r.metrics.steady_roll.is_none());
        let e = &r.history.lateral_deviation;
        let last = *e.last().expect("recorded");
        assert!(last.abs() > 0.002, "{last}");
        assert!(e[..e.len() - 1].iter().all(|x| x.abs() <= 0.002));
        assert_eq!(r.history.time.last().copied(), r.metrics.fall_time);
        // The default limit (5 m) leaves the same run completed.
        let config = SimulationConfig {
            duration: 17.5,
            ..Default::default()
        };
        let r = ride(&plant, &RiderProperties::default(), &curve(4.0), &config).expect("run");
        assert_eq!(r.metrics.status, Status::Completed);
    }

    #[test]
    fn a_rider_without_torque_falls_and_the_fall_is_recorded() {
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
        let r = ride(&plant, &p, &path, &config).expect("run");
        assert_eq!(r.metrics.status, Status::Fell);
        assert!(r.metrics.steady_roll.is_none());
        let fall = r.metrics.fall_time.expect("time of the fall");
        assert_eq!(r.history.time.last().copied(), Some(fall));
        // The recorded last state is beyond a limit: the roll's, or (a free
        // bicycle turning its front wheel into the fall) the steer's.
        let last = &r.history.states[r.history.states.len() - 4..];
        assert!(
            last[0].abs() > 1.0 || last[1].abs() > std::f64::consts::FRAC_PI_2,
            "{last:?}"
        );
    }

    #[test]
    fn a_rider_who_cannot_hold_the_front_frame_falls_by_the_steer_limit() {
        // The detailed plant at 1.5 m/s under the default rider (designed on
        // the rigid-tyre model): the handlebar swings through more than 90
        // degrees while the roll stays far below its limit.
        let plant = crate::models::DetailedModel::benchmark_with_rider();
        let path = curve(1.5);
        let config = SimulationConfig {
            speed: 1.5,
            duration: 30.0 / 1.5 + 10.0,
            ..Default::default()
        };
        let with = |config: &SimulationConfig| {
            ride(&plant, &RiderProperties::default(), &path, config).expect("run")
        };
        let r = with(&config);
        assert_eq!(r.metrics.status, Status::Fell, "{:?}", r.metrics);
        let n = r.history.n_states;
        let steer = plant.state_index("steer").expect("steer");
        let roll = plant.state_index("roll").expect("roll");
        let last = &r.history.states[r.history.states.len() - n..];
        assert!(last[steer].abs() > std::f64::consts::FRAC_PI_2, "{last:?}");
        assert!(last[roll].abs() < config.fall_limit, "{last:?}");
        // Without the limit the same run ends "completed", handlebar flailing.
        let unlimited = with(&SimulationConfig {
            steer_limit: f64::INFINITY,
            ..config.clone()
        });
        assert_eq!(unlimited.metrics.status, Status::Completed);
        let worst = unlimited
            .history
            .states
            .chunks_exact(n)
            .map(|x| x[steer].abs())
            .fold(0.0, f64::max);
        assert!(worst > std::f64::consts::FRAC_PI_2, "{worst}");
    }

    #[test]
    fn an_interrupted_run_stops_with_an_error() {
        let plant = WhippleModel::benchmark();
        let config = SimulationConfig {
            duration: 300.0,
            ..Default::default()
        };
        let path = Path::curve_entry(10.0, 10.0, 15.0, false, 4.0 * 310.0).expect("path");
        let mut asked = 0;
        let result = simulate(
            &plant,
            InternalModel::Plant,
            &RiderProperties::default(),
            &path,
            &config,
            100,
            &mut || {
                asked += 1;
                asked == 2
            },
        );
        assert_eq!(result.expect_err("interrupted"), Error::Interrupted);
        assert_eq!(asked, 2);
    }

    // Tests added for the cargo-mutants run (issue 12).

    #[test]
    fn the_rider_holds_its_command_over_each_sample_and_the_plant_follows_it() {
        // 7 s at 1 ms with the default 10 ms rider (the curve starts at 5 s, 20 m
        // in): the commanded torque changes
        // only at every 10th step (zero-order hold); the applied torque, the
        // neuromuscular low pass of it, agrees with it once both settle.
        let r = run(Integrator::Rk4, 0.001, 7.0);
        let p = RiderProperties::default();
        assert_eq!(r.state_names, ["roll", "steer", "roll_rate", "steer_rate"]);
        assert_eq!(r.input_names, p.inputs);
        let m = r.history.n_channels;
        assert_eq!(m, p.inputs.len());
        let commanded = &r.history.commanded;
        let rows = r.history.len();
        assert_eq!(rows, 7001);
        let mut changes = 0;
        for k in 1..rows {
            for c in 0..m {
                if commanded[k * m + c] != commanded[(k - 1) * m + c] {
                    assert_eq!(k % 10, 0, "the command changed at step {k}");
                    changes += 1;
                }
            }
        }
        assert!(changes > 100, "{changes}");
        // The applied torque is the commanded one through the low pass: their
        // peaks agree to 20 % (a roll angle in its place would not).
        let peak = r.metrics.peak_steer_torque;
        let applied_peak = r
            .history
            .applied
            .iter()
            .fold(0.0_f64, |a, x| a.max(x.abs()));
        assert_eq!(peak, applied_peak);
        let commanded_peak = commanded.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
        assert!(
            (applied_peak / commanded_peak - 1.0).abs() < 0.2,
            "{applied_peak} {commanded_peak}"
        );
    }

    #[test]
    fn a_disturbance_pulse_is_applied_over_its_window_only() {
        let plant = WhippleModel::benchmark();
        let config = SimulationConfig {
            duration: 2.0,
            disturbance: Some(crate::closed_loop::Disturbance {
                input: "roll_torque".into(),
                start: 0.5,
                duration: 0.1,
                amplitude: 7.0,
            }),
            ..Default::default()
        };
        let r = ride(&plant, &RiderProperties::default(), &curve(4.0), &config).expect("run");
        let h = &r.history;
        for (t, d) in h.time.iter().zip(&h.disturbance) {
            if *t < 0.499 || *t > 0.601 {
                assert_eq!(*d, 0.0, "t {t}");
            } else if *t > 0.501 && *t < 0.599 {
                assert_eq!(*d, 7.0, "t {t}");
            }
        }
        let on = h.disturbance.iter().filter(|&&d| d != 0.0).count();
        assert!((99..=101).contains(&on), "{on}");
    }

    #[test]
    fn a_history_too_large_is_refused_before_the_run() {
        // 1e4 s at 1 ms recorded every step: 10000002 rows of 4 + 2 + 13 values.
        let plant = WhippleModel::benchmark();
        let config = SimulationConfig {
            duration: 1e4,
            ..Default::default()
        };
        let path = Path::curve_entry(20.0, 10.0, 15.0, false, 4.0 * 1.001e4).expect("path");
        let error =
            ride(&plant, &RiderProperties::default(), &path, &config).expect_err("too large");
        let message = error.to_string();
        assert!(message.contains("10000002 rows of 19 values"), "{message}");
    }

    #[test]
    fn a_run_that_overflows_ends_as_diverged_after_its_first_step() {
        // States of 1e308 overflow the first step: the run stops there,
        // diverged at t = h, with nothing non-finite recorded.
        let plant = WhippleModel::benchmark();
        let config = SimulationConfig {
            duration: 1.0,
            initial_state: Some(vec![1e308; 4]),
            ..Default::default()
        };
        let r = ride(&plant, &RiderProperties::default(), &curve(4.0), &config).expect("run");
        assert_eq!(r.metrics.status, Status::Diverged);
        assert!(r.metrics.fell);
        assert_eq!(r.metrics.fall_time, Some(0.001));
        assert!(r.history.states.iter().all(|x| x.is_finite()));
    }

    #[test]
    fn metrics_do_not_depend_on_what_is_recorded() {
        // The run keeping only its metrics reads the system's lean in the
        // steady window itself; with histories it is read at every recorded
        // step. Both give the same metrics, bit for bit.
        let path = curve(4.0);
        let config = SimulationConfig {
            speed: 4.0,
            duration: 17.5,
            ..Default::default()
        };
        let properties = RiderProperties::default();
        let whipple = WhippleModel::benchmark();
        let detailed = crate::models::DetailedModel::benchmark_with_rider();
        for plant in [&whipple as &dyn LinearModel, &detailed] {
            let only = crate::closed_loop::simulate_metrics(
                plant,
                InternalModel::Plant,
                &properties,
                &path,
                &config,
            )
            .expect("metrics");
            assert!(only.steady_roll.expect("completed") < -0.05, "{only:?}");
            for every in [1, 7, 100_000] {
                let recorded = simulate(
                    plant,
                    InternalModel::Plant,
                    &properties,
                    &path,
                    &config,
                    every,
                    &mut || false,
                )
                .expect("run");
                assert_eq!(recorded.metrics, only, "{} every {every}", plant.name());
            }
        }
    }

    #[test]
    fn the_history_limit_counts_every_recorded_value() {
        // A recorded time holds the plant's states, the applied and the
        // commanded value of each channel and 13 scalars (time, position,
        // path errors, ...). The estimate, steps / every + 2 rows, is checked
        // against the limit before anything is recorded. Two layouts: the
        // Whipple plant with roll and steer torque commanded, 4 + 2 * 2 + 13 =
        // 21 values a row, and the detailed plant with steer torque, 10 + 2 +
        // 13 = 25, which divides the limit: exactly at it is accepted.
        let whipple = WhippleModel::benchmark();
        let detailed = crate::models::DetailedModel::benchmark_with_rider();
        let two_channels = RiderProperties {
            inputs: vec!["roll_torque".into(), "steer_torque".into()],
            ..RiderProperties::default()
        };
        let one_channel = RiderProperties::default();
        let cases: [(&dyn LinearModel, &RiderProperties, usize); 2] = [
            (&whipple, &two_channels, 4 + 2 * 2 + SCALAR_CHANNELS),
            (&detailed, &one_channel, 10 + 2 + SCALAR_CHANNELS),
        ];
        assert_eq!(MAX_HISTORY_VALUES % 25, 0);
        for (plant, properties, per_row) in cases {
            let widest = MAX_HISTORY_VALUES / per_row;
            let loop_for = |rows: usize, every: usize| {
                let steps = (rows - 2) * every;
                let config = SimulationConfig {
                    duration: steps as f64 * 1e-3,
                    ..Default::default()
                };
                let length = 4.0 * config.duration + 100.0;
                let path = Path::curve_entry(20.0, 10.0, 15.0, false, length).expect("path");
                super::super::prepare(
                    Plant::Linear(plant),
                    InternalModel::Plant,
                    Some(properties),
                    &path,
                    &config,
                )
                .expect("prepare")
            };
            for every in [1, 3] {
                let run = loop_for(widest, every);
                // Reserved, not written: the capacity costs no memory until used.
                let history = run.history(every).expect("at the limit");
                assert!(history.is_empty());
                drop(history);
                if every > 1 {
                    assert!(run.history(1).is_err(), "every step, {every} times as many");
                }
                let error = loop_for(widest + 1, every)
                    .history(every)
                    .expect_err("one row over")
                    .to_string();
                assert!(
                    error.contains(&format!("{} rows of {per_row} values", widest + 1)),
                    "{error}"
                );
            }
        }
    }

    #[test]
    fn a_rider_commanding_roll_and_steer_torque_tracks_the_curve() {
        // Two commanded channels, each through its own neuromuscular low pass:
        // the loop's state holds both, and the rider, free to use a roll
        // torque too, still enters the curve.
        let plant = WhippleModel::benchmark();
        let properties = RiderProperties {
            inputs: vec!["roll_torque".into(), "steer_torque".into()],
            ..RiderProperties::default()
        };
        let config = SimulationConfig {
            speed: 4.0,
            duration: 17.5,
            ..Default::default()
        };
        let r = ride(&plant, &properties, &curve(4.0), &config).expect("run");
        let m = &r.metrics;
        assert_eq!(m.status, Status::Completed, "{m:?}");
        assert!(m.max_lateral_deviation < 0.05, "{m:?}");
        assert_eq!(r.input_names, ["roll_torque", "steer_torque"]);
        let steps = r.history.len();
        assert_eq!(r.history.applied.len(), 2 * steps);
        // Each channel's applied torque is its own command through the
        // low pass T'' = w^2 (u - T) - 2 z w T', with u held over each step:
        // RK4 on that block alone at the run's step gives it to rounding (the
        // block does not depend on the plant, so RK4 on the whole loop
        // restricted to it is RK4 on it).
        let (omega, zeta, h) = (
            properties.neuromuscular_frequency,
            properties.neuromuscular_damping,
            config.plant_step,
        );
        let f =
            |u: f64, x: [f64; 2]| [x[1], omega * omega * (u - x[0]) - 2.0 * zeta * omega * x[1]];
        for channel in 0..2 {
            let (applied, commanded) = (&r.history.applied, &r.history.commanded);
            let peak = (0..steps).fold(0.0_f64, |p, k| p.max(applied[2 * k + channel].abs()));
            assert!(peak > 1e-3, "channel {channel}: {peak}");
            let mut x = [0.0, 0.0];
            for k in 0..steps - 1 {
                let u = commanded[2 * k + channel];
                let k1 = f(u, x);
                let k2 = f(u, [x[0] + 0.5 * h * k1[0], x[1] + 0.5 * h * k1[1]]);
                let k3 = f(u, [x[0] + 0.5 * h * k2[0], x[1] + 0.5 * h * k2[1]]);
                let k4 = f(u, [x[0] + h * k3[0], x[1] + h * k3[1]]);
                for i in 0..2 {
                    x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
                let got = applied[2 * (k + 1) + channel];
                assert!(
                    (got - x[0]).abs() <= 1e-12 * peak,
                    "channel {channel}, step {k}: {got} vs {}",
                    x[0]
                );
            }
        }
    }

    #[test]
    fn the_recorded_system_lean_is_the_lean_row_at_every_step() {
        // Recorded at every step, not only in the metrics' steady window.
        let plant = crate::models::ExtendedModel::benchmark_with_rider();
        let r = ride(
            &plant,
            &RiderProperties::default(),
            &curve(4.0),
            &SimulationConfig::default(),
        )
        .expect("run");
        let row = plant.system_lean_row();
        let n = r.history.n_states;
        assert_eq!(n, row.len());
        for k in 0..r.history.len() {
            let want: f64 = (0..n).map(|i| row[i] * r.history.states[k * n + i]).sum();
            let got = r.history.system_lean[k];
            assert!(
                (got - want).abs() <= 1e-15 + 1e-13 * want.abs(),
                "step {k}: {got} vs {want}"
            );
        }
        assert!(r.history.system_lean[..5000].iter().any(|x| x.abs() > 1e-3));
    }

    #[test]
    fn a_fall_is_the_first_step_beyond_the_roll_limit() {
        // A torque-free bicycle at 2 m/s without the steer limit: it falls at
        // the first step whose roll exceeds the fall limit, for any limit.
        let plant = WhippleModel::benchmark();
        let free = RiderProperties {
            torque_limit: 1e-9,
            ..Default::default()
        };
        for fall_limit in [0.3, 1.0] {
            let config = SimulationConfig {
                initial_state: Some(vec![0.05, 0.0, 0.0, 0.0]),
                duration: 20.0,
                speed: 2.0,
                fall_limit,
                steer_limit: f64::INFINITY,
                ..Default::default()
            };
            let r = ride(&plant, &free, &curve(2.0), &config).expect("run");
            assert_eq!(r.metrics.status, Status::Fell, "{fall_limit}");
            let roll: Vec<f64> = r.history.states.chunks(4).map(|x| x[0]).collect();
            let k = roll.len() - 1;
            assert!(roll[k].abs() > fall_limit, "{fall_limit}: {}", roll[k]);
            assert!(
                roll[..k].iter().all(|x| x.abs() <= fall_limit),
                "{fall_limit}"
            );
            assert_eq!(r.metrics.fall_time, Some(k as f64 * 1e-3));
        }
    }
}
