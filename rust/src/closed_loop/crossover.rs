//! The crossover rider of Hess, Moore & Hubbard, "Modeling the Manually
//! Controlled Bicycle" (IEEE Trans. SMC-A 42(3), 2012), at run time: its gains
//! (designed by [`crate::crossover::design_gains`] or given) closed around any
//! plant of the loop along any path.
//!
//! Five nested loops. With steer-torque input
//!
//! ```text
//! U_nm = kδ (kφ̇ (kφ (φ_c − φ) − φ̇) − δ),   T'' = ω² (U_nm − T) − 2 ζ ω T',
//! φ_c  = kψ (ψ_c − ψ_r),                  ψ_c = kY (y_c − e_Q),
//! ```
//!
//! T the applied steer torque (the neuromuscular low pass of the loop's
//! augmentation, [`super::augment`]); with roll-torque input there is no δ loop,
//! U_nm = kφ̇ (kφ (φ_c − φ) − φ̇), and T drives the plant's `roll_torque`.
//!
//! The outer signals are measured in the path's frame at the front contact, so
//! that the rider rides every path, not only HumanControl's lateral coordinate
//! y(x) about a straight line:
//!
//! * the front contact Q is the rear contact plus the wheelbase w along the
//!   heading ψ plus its lateral offset −c cos λ δ (c the trail, λ the steer
//!   axis tilt; roll does not move it to first order) — HumanControl's output
//!   y_Q = y_P + w ψ − c cos λ δ of `whipple_pull_force_abcd.m`, with the
//!   geometry of the plant's Whipple reduction;
//! * Q projected onto the path gives its station s_Q, the tangent heading θ_Q
//!   and the lateral deviation e_Q (> 0 right of the path); ψ_r = wrap(ψ − θ_Q);
//! * the previewed point is the path's pose at s_Q + v τ_p, and p its lateral
//!   coordinate in the frame at the path point s_Q (x along θ_Q, y to the
//!   right): p = −sin θ_Q ΔX + cos θ_Q ΔY;
//! * y_c is p through the path filter y_c'' = ω_f² (p − y_c) − 2 ζ_f ω_f y_c',
//!   from y_c = p(0), y_c' = 0.
//!
//! On a straight path this is HumanControl's loop exactly.
//!
//! Sampling. The inner loops (δ, φ̇, φ) and the neuromuscular low pass are
//! continuous: U_nm is a linear function of the loop state plus kδ kφ̇ kφ φ_c,
//! evaluated inside every integrator stage from the stage's state. For a linear
//! plant that makes the loop with the inner loops closed LTI with φ_c its input;
//! every integrator of [`crate::integrate`] steps that system with φ_c held
//! over the step (`exact`: its zero-order-hold discretisation, exact). For a
//! nonlinear plant the RK4 stages evaluate U_nm from their own states. On a
//! linear plant the outer loops (ψ and y, crossovers at most 1 rad/s) and the
//! path filter are evaluated once a plant step, at the step's start, and φ_c
//! held over it; the path filter is advanced by its exact zero-order-hold
//! discretisation with p held. On a nonlinear plant every RK4 stage evaluates
//! φ_c and p from its own state ([`OuterLoops::stage`]) and the path filter's
//! state is integrated with the plant's, so nothing is held and the run is
//! fourth order in the step. The published model has no perception delay (HumanControl's "Preview
//! Time" block delays only the plotted path), and this rider has none.

use nalgebra::DMatrix;

use super::plant::Plant;
use crate::crossover::{ControlInput, CrossoverFrame, CrossoverGains, CrossoverProperties};
use crate::error::{Error, Result};
use crate::numerics::discretise;
use crate::params::WhippleParameters;
use crate::path::{wrap_angle, Path, Projection};

/// The front contact's place relative to the rear contact, linearised about
/// upright straight running: the wheelbase w ahead along the heading and the
/// lateral offset −c cos λ δ to the right.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrontContact {
    /// Wheelbase w [m].
    pub wheelbase: f64,
    /// Lateral offset of the front contact per unit steer, −c cos λ [m/rad].
    pub steer_offset: f64,
}

impl FrontContact {
    /// The front contact of the bicycle with parameters `p`.
    pub fn of(p: &WhippleParameters) -> Self {
        FrontContact {
            wheelbase: p.w,
            steer_offset: -p.c * p.lam.cos(),
        }
    }

    /// The front contact Q (x, y) of a bicycle whose rear contact is at
    /// `(x, y)` with heading `heading` and steer angle `steer`.
    #[inline]
    pub fn point(&self, (x, y): (f64, f64), heading: f64, steer: f64) -> (f64, f64) {
        let (sin, cos) = heading.sin_cos();
        let offset = self.steer_offset * steer;
        (
            x + self.wheelbase * cos - offset * sin,
            y + self.wheelbase * sin + offset * cos,
        )
    }
}

/// The plant input the rider's torque drives: the first of
/// [`ControlInput::model_inputs`] the plant has (steer torque; roll torque, or
/// the rider's lean torque on a plant with a torso), or an error naming the
/// plant's inputs.
pub fn channel(input: ControlInput, plant: Plant<'_>) -> Result<&'static str> {
    let wanted = input.model_inputs();
    wanted
        .iter()
        .copied()
        .find(|name| plant.input_index(name).is_some())
        .ok_or_else(|| {
            Error::argument(
                "crossover rider input",
                format!("'{}'", input.name()),
                &format!(
                    "needs one of the plant inputs {} (the {} plant has {})",
                    wanted.join(", "),
                    plant.name(),
                    plant.input_names().join(", ")
                ),
            )
        })
}

/// The inner loops as one linear function of the loop state:
/// U_nm = Σ coefficient · z[row] + gain · φ_c.
#[derive(Debug, Clone, PartialEq)]
pub struct InnerLoops {
    /// (row of the loop state, coefficient).
    pub terms: Vec<(usize, f64)>,
    /// Coefficient of the commanded roll φ_c.
    pub gain: f64,
}

impl InnerLoops {
    /// The inner loops of `gains` for `input`, with the roll, roll rate and
    /// steer at rows `roll`, `roll_rate`, `steer` of the loop state.
    pub fn new(
        gains: &CrossoverGains,
        input: ControlInput,
        roll: usize,
        roll_rate: usize,
        steer: usize,
    ) -> Self {
        let (k_delta, k_rate, k_roll) = (gains.delta, gains.roll_rate, gains.roll);
        match input {
            ControlInput::Steer => InnerLoops {
                terms: vec![
                    (roll, -k_delta * k_rate * k_roll),
                    (roll_rate, -k_delta * k_rate),
                    (steer, -k_delta),
                ],
                gain: k_delta * k_rate * k_roll,
            },
            ControlInput::Roll => InnerLoops {
                terms: vec![(roll, -k_rate * k_roll), (roll_rate, -k_rate)],
                gain: k_rate * k_roll,
            },
        }
    }

    /// U_nm at loop state `z` under the commanded roll `roll_command`.
    #[inline]
    pub fn command(&self, z: &[f64], roll_command: f64) -> f64 {
        self.terms
            .iter()
            .fold(self.gain * roll_command, |u, &(row, k)| u + k * z[row])
    }

    /// The row over an n-state loop state (dense).
    pub fn row(&self, n: usize) -> Vec<f64> {
        let mut row = vec![0.0; n];
        for &(i, k) in &self.terms {
            row[i] += k;
        }
        row
    }
}

/// Refuses gains that are not finite numbers, by name.
pub fn check_gains(gains: &CrossoverGains) -> Result<()> {
    for (name, value) in [
        ("delta", gains.delta),
        ("roll_rate", gains.roll_rate),
        ("roll", gains.roll),
        ("heading", gains.heading),
        ("lateral", gains.lateral),
    ] {
        if !value.is_finite() {
            return Err(Error::argument(
                &format!("crossover gain {name}"),
                value,
                "must be finite",
            ));
        }
    }
    Ok(())
}

/// Largest number of steps of the previewed point's search in the start frame
/// (safeguarded Newton; it converges in 2–3 from the last step's point).
const MAX_PREVIEW_STEPS: usize = 60;
/// Arc-length change that ends the previewed point's search [m].
const PREVIEW_TOLERANCE: f64 = 1e-12;

/// HumanControl's ground frame (Hess, Moore & Hubbard 2012): the path's
/// starting pose, X along its initial heading θ₀, Y to the right.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartFrame {
    /// The path's start pose.
    pub origin: crate::path::Pose,
    sin0: f64,
    cos0: f64,
    /// Arc length up to which the path's longitudinal coordinate increases
    /// (its heading stays within 90° of θ₀) [m].
    pub increasing_until: f64,
}

impl StartFrame {
    /// The frame at the start of `path`.
    pub fn of(path: &Path) -> Self {
        let origin = path.start();
        let (sin0, cos0) = origin.heading.sin_cos();
        StartFrame {
            origin,
            sin0,
            cos0,
            increasing_until: increasing_until(path),
        }
    }

    /// The longitudinal and lateral coordinates of the ground point (x, y).
    #[inline]
    pub fn coordinates(&self, x: f64, y: f64) -> (f64, f64) {
        let (dx, dy) = (x - self.origin.x, y - self.origin.y);
        (
            self.cos0 * dx + self.sin0 * dy,
            -self.sin0 * dx + self.cos0 * dy,
        )
    }

    /// The path point whose longitudinal coordinate is `target`, by a
    /// safeguarded Newton search on arc length over [0, increasing_until] from
    /// `hint`: its arc length and lateral coordinate. A target behind the start
    /// gives the start, one beyond the increasing part its end.
    pub fn point_at(&self, path: &Path, target: f64, hint: f64) -> (f64, f64) {
        let end = self.increasing_until;
        let at = |s: f64| {
            let pose = path.pose(s);
            let (xi, eta) = self.coordinates(pose.x, pose.y);
            (xi, eta, (pose.heading - self.origin.heading).cos())
        };
        // ξ(s) ≤ s (|dξ/ds| ≤ 1, ξ(0) = 0), so the root lies at or beyond the
        // target.
        let mut lo = target.clamp(0.0, end);
        let mut hi = end;
        let (xi_end, eta_end, _) = at(hi);
        if xi_end <= target {
            return (hi, eta_end);
        }
        let (xi_lo, eta_lo, _) = at(lo);
        if xi_lo >= target {
            return (lo, eta_lo);
        }
        let mut s = if hint.is_finite() {
            hint.clamp(lo, hi)
        } else {
            lo
        };
        let (mut xi, mut eta, mut slope) = at(s);
        for _ in 0..MAX_PREVIEW_STEPS {
            let f = xi - target;
            if f > 0.0 {
                hi = s;
            } else {
                lo = s;
            }
            let newton = s - f / slope;
            let next = if slope > 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            let moved = next - s;
            s = next;
            (xi, eta, slope) = at(s);
            if moved.abs() <= PREVIEW_TOLERANCE || hi - lo <= PREVIEW_TOLERANCE {
                break;
            }
        }
        (s, eta)
    }
}

/// The arc length up to which `path`'s longitudinal coordinate along its start
/// heading θ₀ increases: the first s with |θ(s) − θ₀| = 90°, or the path's
/// length. Each cell's heading is a quadratic in the distance into it, so its
/// extremes lie at its ends or where its curvature vanishes; the crossing is
/// found by bisection on the monotone piece that holds it.
pub fn increasing_until(path: &Path) -> f64 {
    let theta0 = path.start().heading;
    let limit = std::f64::consts::FRAC_PI_2;
    for (s0, length, k0, k1) in path.curvature_cells() {
        let start = path.pose(s0).heading - theta0;
        let slope = (k1 - k0) / length;
        let turn = |sigma: f64| start + sigma * (k0 + 0.5 * slope * sigma);
        let mut candidates = [length, length];
        if slope != 0.0 {
            let vertex = -k0 / slope;
            if vertex > 0.0 && vertex < length {
                candidates[0] = vertex;
            }
        }
        let mut good = 0.0;
        for sigma in candidates {
            if turn(sigma).abs() >= limit {
                let mut bad = sigma;
                for _ in 0..64 {
                    let mid = 0.5 * (good + bad);
                    if turn(mid).abs() >= limit {
                        bad = mid;
                    } else {
                        good = mid;
                    }
                }
                return s0 + good;
            }
            good = sigma;
        }
    }
    path.length()
}

/// The outer loops and the path filter, prepared for one run.
#[derive(Debug, Clone, PartialEq)]
pub struct OuterLoops {
    /// The rider's gains.
    pub gains: CrossoverGains,
    /// Where the front contact is.
    pub front: FrontContact,
    /// Preview distance v τ_p [m].
    pub preview_distance: f64,
    /// Distance ridden in one plant step, v h [m].
    pub step_distance: f64,
    /// HumanControl's ground frame, when the rider measures in it
    /// ([`CrossoverFrame::Start`]); `None`: the path's frame at the front
    /// contact.
    pub start_frame: Option<StartFrame>,
    /// The path filter's step map (state y_c, y_c'), row-major, and its input
    /// column.
    filter_phi: [f64; 4],
    filter_gamma: [f64; 2],
}

/// The outer loops' state during a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OuterState {
    /// Filtered previewed path y_c [m] and its rate [m/s].
    pub filtered: f64,
    /// Rate of y_c [m/s].
    pub filtered_rate: f64,
    /// Station of the front contact's projection [m].
    pub station: f64,
    /// Station of the previewed point (the start frame's search) [m].
    pub preview_station: f64,
    /// Cell guess of the front contact's projection.
    cell: usize,
    /// The front contact's lateral deviation e_Q from the path at the last
    /// sample [m].
    pub front_deviation: f64,
    /// The commanded roll φ_c of the last sample [rad].
    pub roll_command: f64,
}

/// What the outer loops measure at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OuterMeasurement {
    /// The front contact's projection on the path.
    pub projection: Projection,
    /// The front contact's lateral coordinate fed back [m]: e_Q in the path
    /// frame, y_Q in the start frame.
    pub lateral: f64,
    /// The heading fed back [rad]: ψ − θ_Q in the path frame, ψ − θ₀ in the
    /// start frame (wrapped).
    pub heading: f64,
    /// The previewed point's lateral coordinate p [m].
    pub preview: f64,
    /// The previewed point's station [m].
    pub preview_station: f64,
}

impl OuterState {
    /// The cell guess of the front contact's projection.
    pub fn cell(&self) -> usize {
        self.cell
    }
}

impl OuterLoops {
    /// The outer loops of `properties` with `gains` on a bicycle whose front
    /// contact is `front`, at `speed` [m/s] and plant step `step` [s], along
    /// `path` of which the run needs `reach` [m] of arc length. In the start
    /// frame a path whose longitudinal coordinate stops increasing within
    /// `reach` is refused.
    pub fn new(
        properties: &CrossoverProperties,
        gains: CrossoverGains,
        front: FrontContact,
        speed: f64,
        step: f64,
        path: &Path,
        reach: f64,
    ) -> Result<Self> {
        check_gains(&gains)?;
        let omega = properties.path_filter_frequency;
        let zeta = properties.path_filter_damping;
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -omega * omega, -2.0 * zeta * omega]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, omega * omega]);
        let (phi, gamma) = discretise(&a, &b, step);
        if !phi.iter().chain(gamma.iter()).all(|x| x.is_finite()) {
            return Err(Error::Numerical(format!(
                "the path filter's step map at h = {step} s is not finite"
            )));
        }
        let start_frame = match properties.frame {
            CrossoverFrame::Path => None,
            CrossoverFrame::Start => {
                let frame = StartFrame::of(path);
                let until = frame.increasing_until;
                if until < reach.min(path.length()) * (1.0 - 1e-12) {
                    return Err(Error::argument(
                        "frame",
                        "'start'",
                        &format!(
                            "needs a path whose longitudinal coordinate (along its start \
                             heading) increases over the run's {reach:.3} m, but the path \
                             turns 90 degrees from its start heading at s = {until:.3} m \
                             (it turns back); frame 'path' rides it"
                        ),
                    ));
                }
                Some(frame)
            }
        };
        Ok(OuterLoops {
            gains,
            front,
            preview_distance: speed * properties.preview(),
            step_distance: speed * step,
            start_frame,
            filter_phi: [phi[(0, 0)], phi[(0, 1)], phi[(1, 0)], phi[(1, 1)]],
            filter_gamma: [gamma[(0, 0)], gamma[(1, 0)]],
        })
    }

    /// The front contact's projection (from the station `hint`), the lateral
    /// coordinate and heading fed back and the previewed lateral coordinate
    /// (its search from `preview_hint` in the start frame), for the rear
    /// contact at `position` with `heading` and `steer`.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn measure(
        &self,
        path: &Path,
        position: (f64, f64),
        heading: f64,
        steer: f64,
        hint: f64,
        preview_hint: f64,
        cell: &mut usize,
    ) -> OuterMeasurement {
        let (qx, qy) = self.front.point(position, heading, steer);
        let projection = path.project_near(qx, qy, heading, hint, cell);
        match &self.start_frame {
            None => {
                let s = projection.arc_length + self.preview_distance;
                let ahead = path.pose(s);
                let foot = projection.reference;
                let (sin, cos) = foot.heading.sin_cos();
                let preview = -sin * (ahead.x - foot.x) + cos * (ahead.y - foot.y);
                OuterMeasurement {
                    projection,
                    lateral: projection.lateral_deviation,
                    heading: projection.heading_error,
                    preview,
                    preview_station: s.min(path.length()),
                }
            }
            Some(frame) => {
                let (xi, eta) = frame.coordinates(qx, qy);
                let (s, preview) = frame.point_at(path, xi + self.preview_distance, preview_hint);
                OuterMeasurement {
                    projection,
                    lateral: eta,
                    heading: wrap_angle(heading - frame.origin.heading),
                    preview,
                    preview_station: s,
                }
            }
        }
    }

    /// The state at the start of a run whose rear contact projects at station
    /// `rear_station`: the filter at rest on the first previewed point.
    pub fn start(
        &self,
        path: &Path,
        position: (f64, f64),
        heading: f64,
        steer: f64,
        rear_station: f64,
    ) -> OuterState {
        let mut cell = 0;
        let station = rear_station + self.front.wheelbase;
        let first = self.measure(
            path,
            position,
            heading,
            steer,
            station,
            station + self.preview_distance,
            &mut cell,
        );
        OuterState {
            filtered: first.preview,
            filtered_rate: 0.0,
            station: first.projection.arc_length,
            preview_station: first.preview_station,
            cell,
            front_deviation: first.projection.lateral_deviation,
            roll_command: 0.0,
        }
    }

    /// φ_c and p at one RK4 stage of a nonlinear plant's step (the outer loops
    /// staged, the path filter's output `filtered` part of the stage state):
    /// the projections start from the step's start (`state`, as
    /// [`OuterLoops::sample_staged`] left it) advanced by `fraction` of a
    /// step, on the cell guess `cell`. Records nothing.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn stage(
        &self,
        state: &OuterState,
        cell: &mut usize,
        path: &Path,
        position: (f64, f64),
        heading: f64,
        steer: f64,
        filtered: f64,
        fraction: f64,
    ) -> (f64, f64) {
        let advance = fraction * self.step_distance;
        let m = self.measure(
            path,
            position,
            heading,
            steer,
            state.station + advance,
            state.preview_station + advance,
            cell,
        );
        (self.roll_command(filtered, &m), m.preview)
    }

    /// The outer loops' command φ_c = kψ (kY (y_c − y_Q) − ψ) from a
    /// measurement and the path filter's output `filtered` (y_c).
    #[inline]
    fn roll_command(&self, filtered: f64, m: &OuterMeasurement) -> f64 {
        let heading_command = self.gains.lateral * (filtered - m.lateral);
        self.gains.heading * (heading_command - m.heading)
    }

    /// Measures at a step's start from the last sample's stations, records the
    /// station, e_Q and φ_c, and returns φ_c with the measurement; `filtered`
    /// is the path filter's output y_c at that instant.
    #[inline]
    fn sample_at(
        &self,
        state: &mut OuterState,
        path: &Path,
        position: (f64, f64),
        heading: f64,
        steer: f64,
        filtered: f64,
    ) -> (f64, OuterMeasurement) {
        let hint = state.station + self.step_distance;
        let preview_hint = state.preview_station + self.step_distance;
        let m = self.measure(
            path,
            position,
            heading,
            steer,
            hint,
            preview_hint,
            &mut state.cell,
        );
        let roll_command = self.roll_command(filtered, &m);
        state.station = m.projection.arc_length;
        state.preview_station = m.preview_station;
        state.front_deviation = m.projection.lateral_deviation;
        state.roll_command = roll_command;
        (roll_command, m)
    }

    /// The outer sample at the start of a nonlinear plant's step with the
    /// outer loops staged: measures at the step's start state (the path
    /// filter's output `filtered` read from it), records the station, e_Q and
    /// φ_c, and returns φ_c; the filter is integrated with the plant.
    #[inline]
    pub fn sample_staged(
        &self,
        state: &mut OuterState,
        path: &Path,
        position: (f64, f64),
        heading: f64,
        steer: f64,
        filtered: f64,
    ) -> f64 {
        state.filtered = filtered;
        self.sample_at(state, path, position, heading, steer, filtered)
            .0
    }

    /// One outer sample at the start of a plant step: measures, returns φ_c to
    /// hold over the step, and advances the path filter over it.
    #[inline]
    pub fn sample(
        &self,
        state: &mut OuterState,
        path: &Path,
        position: (f64, f64),
        heading: f64,
        steer: f64,
    ) -> f64 {
        let (roll_command, m) =
            self.sample_at(state, path, position, heading, steer, state.filtered);
        let [p00, p01, p10, p11] = self.filter_phi;
        let [g0, g1] = self.filter_gamma;
        let (y, r) = (state.filtered, state.filtered_rate);
        state.filtered = p00 * y + p01 * r + g0 * m.preview;
        state.filtered_rate = p10 * y + p11 * r + g1 * m.preview;
        roll_command
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::closed_loop::config::NONLINEAR_PLANT_STEP;
    use crate::closed_loop::{
        simulate_crossover, simulate_crossover_metrics, Metrics, SimulationConfig, Status,
    };
    use crate::integrate::Integrator;
    use crate::models::nonlinear::{NonlinearPlant, NonlinearWhipple};
    use crate::models::{DetailedModel, LinearModel, WhippleModel};
    use crate::montecarlo::manoeuvre::{build_named, Built, Kind};
    use crate::path::{Pose, Segment};

    /// HumanControl's gains for the benchmark bicycle at 5 m/s
    /// (`gains/BenchmarkSteerGains.txt`).
    const BENCHMARK_5: CrossoverGains = CrossoverGains {
        delta: 46.5457,
        roll_rate: -0.0522,
        roll: 12.6611,
        heading: 0.1849,
        lateral: 0.0959,
    };

    fn rider() -> CrossoverProperties {
        CrossoverProperties {
            gains: Some(BENCHMARK_5),
            ..CrossoverProperties::default()
        }
    }

    fn manoeuvre(kind: Kind, speed: f64) -> Built {
        build_named(kind, speed, &[]).expect("manoeuvre")
    }

    fn config(speed: f64, duration: f64) -> SimulationConfig {
        SimulationConfig {
            speed,
            duration,
            ..Default::default()
        }
    }

    fn straight(length: f64) -> Path {
        Path::from_segments(Pose::default(), &[Segment::Straight { length }]).expect("path")
    }

    #[test]
    fn the_front_contact_is_humancontrols_y_q() {
        // whipple_pull_force_abcd.m's output y_Q = y_P + w ψ − c cos λ δ for the
        // benchmark (evaluated from its generated code at 5 m/s: ψ 1.02,
        // δ −0.0760845213, roll 0).
        let front = FrontContact::of(&WhippleParameters::benchmark());
        assert!((front.wheelbase - 1.02).abs() < 1e-15);
        assert!((front.steer_offset + 0.076_084_521_3).abs() < 1e-10);
        // Small heading and steer: y_Q to first order.
        let (psi, delta) = (1e-5, 2e-5);
        let (_, y) = front.point((0.0, 0.3), psi, delta);
        assert!((y - (0.3 + 1.02 * psi - 0.076_084_521_3 * delta)).abs() < 1e-12);
        // Any heading: the point turns with the rear frame.
        let (x, y) = front.point((1.0, 2.0), std::f64::consts::FRAC_PI_2, 0.5);
        let o = front.steer_offset * 0.5;
        assert!((x - (1.0 - o)).abs() < 1e-15 && (y - 3.02).abs() < 1e-15);
    }

    #[test]
    fn the_start_frame_knows_where_the_path_turns_back() {
        // The default curve entry: 20 m straight, a 10 m clothoid into a 15 m
        // left arc (the clothoid turns 1/3 rad), 90° from the start heading
        // at 20 + 10 + 15 (π/2 − 1/3) m.
        let built = manoeuvre(Kind::CurveEntry, 5.0);
        let want = 30.0 + 15.0 * (std::f64::consts::FRAC_PI_2 - 1.0 / 3.0);
        let got = increasing_until(&built.path);
        assert!((got - want).abs() < 1e-9, "{got} vs {want}");
        let start = CrossoverProperties {
            frame: CrossoverFrame::Start,
            ..rider()
        };
        let plant = WhippleModel::benchmark();
        let error = simulate_crossover_metrics(
            Plant::Linear(&plant),
            &start,
            &built.path,
            &config(5.0, built.duration),
        )
        .expect_err("turns back")
        .to_string();
        assert!(error.starts_with("frame = 'start'"), "{error}");
        // A straight at an angle: the previewed point is found to rounding.
        let line = Path::from_segments(
            Pose {
                x: 1.0,
                y: -2.0,
                heading: 0.6,
            },
            &[Segment::Straight { length: 50.0 }],
        )
        .expect("path");
        let frame = StartFrame::of(&line);
        assert_eq!(frame.increasing_until, 50.0);
        let (s, eta) = frame.point_at(&line, 17.5, 0.0);
        assert!((s - 17.5).abs() < 1e-12 && eta.abs() < 1e-12, "{s} {eta}");
        assert_eq!(frame.point_at(&line, 80.0, 3.0).0, 50.0);
        assert_eq!(frame.point_at(&line, -3.0, 3.0).0, 0.0);
    }

    #[test]
    fn a_straight_run_from_a_lean_comes_upright() {
        // 5 m/s on a straight from 0.05 rad of roll: the rider rights the
        // bicycle and returns to the line.
        let plant = WhippleModel::benchmark();
        let run = |x0: Vec<f64>| {
            let config = SimulationConfig {
                initial_state: Some(x0),
                ..config(5.0, 20.0)
            };
            simulate_crossover(
                Plant::Linear(&plant),
                &rider(),
                &straight(5.0 * 30.0),
                &config,
                1,
                &mut || false,
            )
            .expect("run")
            .0
        };
        let r = run(vec![0.05, 0.0, 0.0, 0.0]);
        assert_eq!(r.metrics.status, Status::Completed, "{:?}", r.metrics);
        let n = r.history.len();
        let last = &r.history.states[(n - 1) * 4..];
        assert!(last.iter().all(|x| x.abs() < 2e-3), "{last:?}");
        assert!(r.history.lateral_deviation[n - 1].abs() < 0.05);
        assert!(r.metrics.peak_roll < 0.06, "{:?}", r.metrics);
        // Upright and on the line, nothing happens at all.
        let quiet = run(vec![0.0; 4]);
        assert!(quiet.history.states.iter().all(|x| *x == 0.0));
        assert!(quiet.history.applied.iter().all(|x| *x == 0.0));
        assert_eq!(quiet.metrics.max_lateral_deviation, 0.0);
    }

    #[test]
    fn the_lane_change_and_the_curve_entry_are_tracked() {
        // HumanControl's 5 m/s gains at 5 m/s on the Whipple and the detailed
        // plants: the 2 m cosine lane change within 0.7 m (the lateral loop's
        // crossover is 0.5 rad/s), the 15 m curve entry within 2.5 m (the
        // previewed point 13.75 m ahead lies 5.9 m inside the curve: the rider
        // cuts it, riding a 12.6 m circle, steady roll 0.203 rad against the
        // path's 0.168).
        let whipple = WhippleModel::benchmark();
        let detailed = DetailedModel::benchmark_with_rider();
        for plant in [&whipple as &dyn LinearModel, &detailed] {
            for (kind, bound) in [(Kind::LaneChange, 0.7), (Kind::CurveEntry, 2.5)] {
                let built = manoeuvre(kind, 5.0);
                let (m, gains) = simulate_crossover_metrics(
                    Plant::Linear(plant),
                    &rider(),
                    &built.path,
                    &config(5.0, built.duration),
                )
                .expect("run");
                assert_eq!(gains, BENCHMARK_5);
                let name = plant.name();
                assert_eq!(m.status, Status::Completed, "{name} {kind:?}: {m:?}");
                assert!(m.max_lateral_deviation < bound, "{name} {kind:?}: {m:?}");
                assert!(
                    m.max_lateral_deviation > 0.1 * bound,
                    "{name} {kind:?}: {m:?}"
                );
            }
        }
    }

    /// Every metric as (name, value) pairs (Metrics::named_values).
    fn values(m: &Metrics) -> Vec<(&'static str, f64)> {
        m.named_values()
    }

    fn lane_change_metrics(plant: Plant<'_>, step: f64, integrator: Integrator) -> Metrics {
        let built = manoeuvre(Kind::LaneChange, 5.0);
        let config = SimulationConfig {
            plant_step: step,
            integrator,
            ..config(5.0, built.duration)
        };
        simulate_crossover_metrics(plant, &rider(), &built.path, &config)
            .expect("run")
            .0
    }

    #[test]
    fn the_integrators_agree() {
        // The loop with the inner loops closed is LTI with φ_c held: RK4 and
        // the trapezoidal rule at 1 ms against the exact step map, every metric.
        let plant = WhippleModel::benchmark();
        let exact = lane_change_metrics(Plant::Linear(&plant), 0.001, Integrator::Exact);
        for (integrator, bound) in [(Integrator::Rk4, 1e-9), (Integrator::Trapezoidal, 1e-5)] {
            let other = lane_change_metrics(Plant::Linear(&plant), 0.001, integrator);
            assert_eq!(other.status, exact.status);
            for ((name, a), (_, b)) in values(&exact).into_iter().zip(values(&other)) {
                assert!(
                    (a - b).abs() <= bound * (1.0 + b.abs()),
                    "{integrator:?} {name}: {a} vs {b}"
                );
            }
        }
    }

    #[test]
    fn halving_the_step_changes_no_metric_by_more_than_its_bound() {
        // The outer loops and the path filter are sampled at the plant step
        // with φ_c and p held over it, so the step enters the run to first
        // order beyond the integration error (the exact integrator has none):
        // halving the default 1 ms moves every metric of the 5 m/s lane change
        // by less than 2e-3 relative (measured: at most 1.4e-3, the steady
        // roll; 9.8e-4 the largest deviation), and the differences halve with
        // the step (first order: 1.318, 0.658, 0.329 mm from 2 ms down). On
        // the nonlinear plant the outer loops are evaluated in every RK4 stage
        // and nothing is held: its default 10 ms against 5 ms moves the largest
        // deviation by less than 1e-8 relative (measured 1.0e-9) and every
        // metric by less than 3e-3 (measured at most 2.1e-3, the steady roll,
        // halving with the step: the metrics' own first-order quadrature, the
        // mean of the final window's samples, not the run).
        let plant = WhippleModel::benchmark();
        let at = |h: f64| lane_change_metrics(Plant::Linear(&plant), h, Integrator::Exact);
        let (coarse, fine, finer) = (at(0.001), at(0.0005), at(0.00025));
        for ((name, a), (_, b)) in values(&coarse).into_iter().zip(values(&fine)) {
            assert!((a - b).abs() <= 2e-3 * b.abs(), "{name}: {a} vs {b}");
        }
        let first = coarse.max_lateral_deviation - fine.max_lateral_deviation;
        let second = fine.max_lateral_deviation - finer.max_lateral_deviation;
        assert!((first / second - 2.0).abs() < 0.05, "{first} {second}");
        let nonlinear: Arc<dyn NonlinearPlant> = Arc::new(NonlinearWhipple::benchmark());
        let coarse = lane_change_metrics(
            Plant::Nonlinear(&nonlinear),
            NONLINEAR_PLANT_STEP,
            Integrator::Rk4,
        );
        let fine = lane_change_metrics(
            Plant::Nonlinear(&nonlinear),
            NONLINEAR_PLANT_STEP / 2.0,
            Integrator::Rk4,
        );
        assert_eq!(coarse.status, Status::Completed, "{coarse:?}");
        for ((name, a), (_, b)) in values(&coarse).into_iter().zip(values(&fine)) {
            assert!((a - b).abs() <= 3e-3 * b.abs(), "{name}: {a} vs {b}");
        }
        let (a, b) = (coarse.max_lateral_deviation, fine.max_lateral_deviation);
        assert!((a - b).abs() <= 1e-8 * b, "{a} vs {b}");
    }

    #[test]
    fn the_nonlinear_plant_rides_like_the_linear_one_in_small_motions() {
        // A lane change of 5 mm at 5 m/s: the nonlinear Whipple bicycle and
        // its linearisation under the same gains agree to 1 % in the peaks.
        // The linear plant holds φ_c over a step (2 % of the largest deviation
        // at 10 ms), the nonlinear one evaluates it in every stage: the linear
        // plant at 0.1 ms (hold 2e-4), the nonlinear at its default 10 ms.
        let built = build_named(Kind::LaneChange, 5.0, &[("offset".to_string(), 0.005)])
            .expect("manoeuvre");
        let linear = WhippleModel::benchmark();
        let nonlinear: Arc<dyn NonlinearPlant> = Arc::new(NonlinearWhipple::benchmark());
        let config = SimulationConfig {
            plant_step: NONLINEAR_PLANT_STEP,
            ..config(5.0, built.duration)
        };
        let fine = SimulationConfig {
            plant_step: 1e-4,
            ..config.clone()
        };
        let (a, _) =
            simulate_crossover_metrics(Plant::Linear(&linear), &rider(), &built.path, &fine)
                .expect("linear");
        let (b, _) = simulate_crossover_metrics(
            Plant::Nonlinear(&nonlinear),
            &rider(),
            &built.path,
            &config,
        )
        .expect("nonlinear");
        for (name, x, y) in [
            (
                "max_lateral_deviation",
                a.max_lateral_deviation,
                b.max_lateral_deviation,
            ),
            ("peak_roll", a.peak_roll, b.peak_roll),
            ("peak_steer", a.peak_steer, b.peak_steer),
            (
                "peak_steer_torque",
                a.peak_steer_torque,
                b.peak_steer_torque,
            ),
        ] {
            assert!((x / y - 1.0).abs() < 0.01, "{name}: {x} vs {y}");
        }
    }

    #[test]
    fn every_plant_and_integrator_rides_the_lane_change() {
        // The five plants of the loop, each linear one with every integrator:
        // completed, within 0.8 m of the 2 m lane change.
        use crate::models::nonlinear::NonlinearExtended;
        use crate::models::{split_torso, ExtendedModel, TorsoParameters};
        let whipple = WhippleModel::benchmark();
        let extended = ExtendedModel::benchmark_with_rider();
        let detailed = DetailedModel::benchmark_with_rider();
        for plant in [&whipple as &dyn LinearModel, &extended, &detailed] {
            for integrator in [Integrator::Rk4, Integrator::Trapezoidal, Integrator::Exact] {
                let m = lane_change_metrics(Plant::Linear(plant), 0.001, integrator);
                assert_eq!(
                    m.status,
                    Status::Completed,
                    "{} {integrator:?}",
                    plant.name()
                );
                assert!(m.max_lateral_deviation < 0.8, "{} {m:?}", plant.name());
            }
        }
        let torso = TorsoParameters::default_rider();
        let nonlinear: [Arc<dyn NonlinearPlant>; 2] = [
            Arc::new(NonlinearWhipple::benchmark()),
            Arc::new(
                NonlinearExtended::new(
                    split_torso(&WhippleParameters::benchmark(), &torso).expect("split"),
                    torso,
                    crate::models::nonlinear::SpeedMode::Held,
                )
                .expect("plant"),
            ),
        ];
        for plant in &nonlinear {
            let m = lane_change_metrics(
                Plant::Nonlinear(plant),
                NONLINEAR_PLANT_STEP,
                Integrator::Rk4,
            );
            assert_eq!(m.status, Status::Completed, "{}", plant.name());
            assert!(m.max_lateral_deviation < 0.8, "{} {m:?}", plant.name());
        }
    }

    #[test]
    fn the_roll_input_drives_the_roll_torque() {
        // Roll-torque input on the Whipple plant: the torque goes to
        // roll_torque and the steer is left to the bicycle.
        let plant = WhippleModel::benchmark();
        let properties = CrossoverProperties {
            input: ControlInput::Roll,
            gains: Some(CrossoverGains {
                delta: 0.0,
                roll_rate: 20.0,
                roll: 5.0,
                heading: 0.15,
                lateral: 0.08,
            }),
            ..CrossoverProperties::default()
        };
        let config = SimulationConfig {
            initial_state: Some(vec![0.02, 0.0, 0.0, 0.0]),
            ..config(5.0, 2.0)
        };
        let (r, _) = simulate_crossover(
            Plant::Linear(&plant),
            &properties,
            &straight(60.0),
            &config,
            1,
            &mut || false,
        )
        .expect("run");
        assert_eq!(r.input_names, ["roll_torque"]);
        assert!(r.history.applied.iter().any(|x| x.abs() > 1e-3));
        assert_eq!(r.history.roll_command.len(), r.history.len());
    }

    #[test]
    fn bad_properties_are_errors() {
        let plant = WhippleModel::benchmark();
        let built = manoeuvre(Kind::LaneChange, 5.0);
        let run = |p: CrossoverProperties, config: SimulationConfig| {
            simulate_crossover_metrics(Plant::Linear(&plant), &p, &built.path, &config)
        };
        let ok = config(5.0, built.duration);
        for bad in [f64::NAN, f64::INFINITY] {
            let gains = CrossoverGains {
                heading: bad,
                ..BENCHMARK_5
            };
            let p = CrossoverProperties {
                gains: Some(gains),
                ..rider()
            };
            let error = run(p, ok.clone()).expect_err("bad gain").to_string();
            assert!(error.contains("heading"), "{error}");
        }
        let p = CrossoverProperties {
            neuromuscular_damping: -0.1,
            ..rider()
        };
        assert!(run(p, ok.clone()).is_err());
        // A path too short for the run plus the wheelbase and the preview.
        let short = straight(5.0 * (10.0 + 2.75));
        let error =
            simulate_crossover_metrics(Plant::Linear(&plant), &rider(), &short, &config(5.0, 10.0))
                .expect_err("short")
                .to_string();
        assert!(error.contains("path length"), "{error}");
        // RK4 beyond its stability limit is refused, not run.
        let fast = SimulationConfig {
            plant_step: 0.2,
            ..ok.clone()
        };
        assert!(run(rider(), fast).is_err());
    }
}
