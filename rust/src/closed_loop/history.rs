//! Histories of a run, kept every k-th plant step.

use super::metrics::Metrics;
use crate::path::Projection;

/// What the crossover rider ([`super::crossover`]) measures and commands at
/// a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrossoverSignals {
    /// Lateral deviation e_Q of the front contact from the path [m].
    pub front_lateral_deviation: f64,
    /// Commanded roll φ_c held over the step [rad].
    pub roll_command: f64,
}

/// Number of values [`CrossoverSignals`] adds to a recorded time.
pub(crate) const CROSSOVER_CHANNELS: usize = 2;

/// What the loop shows an observer at each plant step.
#[derive(Debug, Clone, Copy)]
pub struct Snapshot<'a> {
    /// Plant step index.
    pub step: usize,
    /// Time [s].
    pub time: f64,
    /// Plant states.
    pub plant: &'a [f64],
    /// Applied (neuromuscular) torque per rider channel [N m].
    pub applied: &'a [f64],
    /// Commanded torque per rider channel [N m].
    pub commanded: &'a [f64],
    /// Disturbance input held over the coming step.
    pub disturbance: f64,
    /// Rear contact point (X, Y) [m].
    pub position: (f64, f64),
    /// Heading ψ [rad].
    pub heading: f64,
    /// Projection of the rear contact point on the path.
    pub projection: &'a Projection,
    /// Lean of the whole system [rad].
    pub system_lean: f64,
    /// The crossover rider's signals (None for another rider or none).
    pub crossover: Option<CrossoverSignals>,
}

/// Something that watches a run step by step.
pub trait Observer {
    /// Whether the observer looks at step `step`; `last` marks the run's final
    /// step. Between rider samples the run projects onto the path in full (arc
    /// length, heading error, reference pose) only at the steps looked at, and
    /// otherwise computes just the lateral deviation the metrics need.
    fn wants(&self, step: usize, last: bool) -> bool;
    /// Called at every step the observer wants (the final step included, and
    /// once more for the state beyond a fall); `last` marks the final call.
    fn observe(&mut self, snapshot: &Snapshot<'_>, last: bool);
}

/// Watches nothing: the run keeps only its metrics.
#[derive(Debug, Clone, Copy, Default)]
pub struct MetricsOnly;

impl Observer for MetricsOnly {
    #[inline]
    fn wants(&self, _: usize, _: bool) -> bool {
        false
    }

    #[inline]
    fn observe(&mut self, _: &Snapshot<'_>, _: bool) {}
}

/// Histories of a run, row-major (one row per recorded time).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct History {
    /// Record every `every`-th plant step (and the last).
    pub every: usize,
    /// Number of plant states.
    pub n_states: usize,
    /// Number of rider channels.
    pub n_channels: usize,
    /// Time [s], length N.
    pub time: Vec<f64>,
    /// Plant states, N x n_states.
    pub states: Vec<f64>,
    /// Commanded torques, N x channels [N m] (the crossover rider's: U_nm, the
    /// input of its neuromuscular low pass).
    pub commanded: Vec<f64>,
    /// Applied (neuromuscular) torques, N x channels [N m].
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
    /// The crossover rider's front-contact lateral deviation e_Q [m], N (empty
    /// for another rider).
    pub front_lateral_deviation: Vec<f64>,
    /// The crossover rider's commanded roll φ_c [rad], N (empty for another
    /// rider).
    pub roll_command: Vec<f64>,
}

/// Number of values a history holds per recorded time, besides the plant
/// states and the channels.
pub(crate) const SCALAR_CHANNELS: usize = 13;

impl History {
    /// An empty history for `rows` recorded times, keeping every `every`-th step.
    pub fn with_capacity(rows: usize, every: usize, n_states: usize, n_channels: usize) -> Self {
        let v = || Vec::with_capacity(rows);
        History {
            every,
            n_states,
            n_channels,
            time: v(),
            states: Vec::with_capacity(rows * n_states),
            commanded: Vec::with_capacity(rows * n_channels),
            applied: Vec::with_capacity(rows * n_channels),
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
            front_lateral_deviation: Vec::new(),
            roll_command: Vec::new(),
        }
    }

    /// Number of recorded times.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }
}

impl Observer for History {
    #[inline]
    fn wants(&self, step: usize, last: bool) -> bool {
        last || step % self.every == 0
    }

    fn observe(&mut self, s: &Snapshot<'_>, _: bool) {
        self.time.push(s.time);
        self.states.extend_from_slice(s.plant);
        self.commanded.extend_from_slice(s.commanded);
        self.applied.extend_from_slice(s.applied);
        self.disturbance.push(s.disturbance);
        self.x.push(s.position.0);
        self.y.push(s.position.1);
        self.heading.push(s.heading);
        self.lateral_deviation.push(s.projection.lateral_deviation);
        self.heading_error.push(s.projection.heading_error);
        self.arc_length.push(s.projection.arc_length);
        self.reference_x.push(s.projection.reference.x);
        self.reference_y.push(s.projection.reference.y);
        self.curvature.push(s.projection.curvature);
        self.system_lean.push(s.system_lean);
        if let Some(c) = s.crossover {
            if self.front_lateral_deviation.capacity() == 0 {
                let rows = self.time.capacity();
                self.front_lateral_deviation.reserve_exact(rows);
                self.roll_command.reserve_exact(rows);
            }
            self.front_lateral_deviation.push(c.front_lateral_deviation);
            self.roll_command.push(c.roll_command);
        }
    }
}

/// A run with its histories.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationResult {
    /// Plant state names.
    pub state_names: Vec<String>,
    /// Rider channel names.
    pub input_names: Vec<String>,
    /// The histories.
    pub history: History,
    /// Summary.
    pub metrics: Metrics,
}

// Tests added for the cargo-mutants run (issue 12).
#[cfg(test)]
mod tests {
    use super::*;
    use crate::path::Pose;

    #[test]
    fn every_kth_step_and_the_last_are_recorded() {
        let projection = Projection {
            arc_length: 1.5,
            lateral_deviation: -0.2,
            heading_error: 0.01,
            reference: Pose {
                x: 1.5,
                y: 0.1,
                heading: 0.05,
            },
            curvature: 0.02,
        };
        let plant = [0.1, -0.2];
        let (applied, commanded) = ([3.0], [4.0]);
        let mut history = History::with_capacity(8, 3, 2, 1);
        assert!(history.is_empty());
        for step in 0..=10 {
            let snapshot = Snapshot {
                step,
                time: 0.001 * step as f64,
                plant: &plant,
                applied: &applied,
                commanded: &commanded,
                disturbance: 0.5,
                position: (step as f64, 2.0),
                heading: 0.3,
                projection: &projection,
                system_lean: -0.1,
                crossover: None,
            };
            if history.wants(step, step == 10) {
                history.observe(&snapshot, step == 10);
            }
        }
        // Steps 0, 3, 6, 9 and the last, 10.
        assert_eq!(history.len(), 5);
        assert!(!history.is_empty());
        assert_eq!(history.x, vec![0.0, 3.0, 6.0, 9.0, 10.0]);
        assert_eq!(history.states.len(), 10);
        assert_eq!((history.applied.len(), history.commanded.len()), (5, 5));
        assert_eq!(history.lateral_deviation[4], -0.2);
        assert_eq!(history.reference_y[0], 0.1);
    }
}
