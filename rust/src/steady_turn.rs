//! Steady turns of the linear and the nonlinear plants, and the range of lean
//! over which the linear models describe them.
//!
//! A steady turn at speed v [m/s] and lateral acceleration a [m/s²] is a motion
//! in which roll, steer (and the torso's lean, where the plant has one) stay
//! constant while the rear contact point runs on a circle at v with yaw rate
//! a / v; positive a is a right turn in benchmark axes (x forward, y right,
//! z down), so roll, steer and yaw rate are positive in it.
//!
//! - Linear ([`linear_steady_turn`]): the equilibrium x' = A x + b T = 0 of a
//!   linear model, with its yaw-rate row giving a / v; unknowns the state and
//!   the steer torque T. It is linear in a; the pitch and the drive torque are
//!   zero to first order.
//! - Nonlinear ([`nonlinear_steady_turn`]): roll, steer and lean constant, their
//!   rates zero and the rear wheel's rate −v/rR (with the pitch constant, the
//!   rear contact point then moves at v exactly); unknowns roll, steer, steer
//!   torque (and lean, the lean torque zero; and the drive torque when the
//!   plant's speed is free), equations the independent accelerations zero and
//!   v × yaw rate = a. Newton's method with a Jacobian by central differences,
//!   from the linear model's steady turn, and when that start does not converge
//!   a continuation in a from upright straight running.
//!
//! The drive torque that holds the speed in a steady turn is zero: nothing
//! dissipates (knife-edge wheels rolling without slip), the energy of a steady
//! turn is constant (every coordinate it depends on and every rate is), the
//! steer torque does no work (the steer rate is zero), so the drive torque's
//! power, its torque times the rear wheel's rate, is zero too. The solver does
//! not assume it: it is computed, and the tests find it zero to rounding.
//!
//! [`linear_range`] compares the two: for a nonlinear plant and its linear
//! model at given speeds, the lateral acceleration at which the linear steady
//! roll, steer angle or steer torque first differs from the nonlinear one by a
//! given fraction, and the nonlinear roll there (docs/nonlinear.rst).

use nalgebra::{DMatrix, DVector};

use crate::error::{fmt_value, Error, Result};
use crate::models::nonlinear::{NonlinearPlant, SpeedMode};
use crate::models::LinearModel;
use crate::roots::brent;

/// A steady turn (see the module doc). Angles in rad, torques in N m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyTurn {
    /// Speed of the rear contact point [m/s].
    pub speed: f64,
    /// Lateral acceleration of the rear contact point, v × yaw rate [m/s²];
    /// positive in a right turn.
    pub lateral_acceleration: f64,
    /// Roll of the rear frame.
    pub roll: f64,
    /// Steer angle.
    pub steer: f64,
    /// The torso's lean relative to the rear frame (None without a torso).
    pub lean: Option<f64>,
    /// The steer torque that holds the turn.
    pub steer_torque: f64,
    /// Pitch of the rear frame (zero in the linear models).
    pub pitch: f64,
    /// Yaw rate of the rear frame [rad/s].
    pub yaw_rate: f64,
    /// Radius of the rear contact point's circle [m], v / yaw rate: signed like
    /// the lateral acceleration, infinite when running straight.
    pub radius: f64,
    /// Drive torque on the rear wheel that holds the speed (zero in the linear
    /// models; see the module doc for why it is zero in the nonlinear ones too).
    pub drive_torque: f64,
    /// Lean of the combined centre of mass of bicycle and rider
    /// ([`LinearModel::system_lean_row`], [`NonlinearPlant::system_lean`]).
    pub system_lean: f64,
}

/// Speeds must be positive (a / v) and within the models' range; the lateral
/// acceleration finite.
fn check_arguments(speed: f64, lateral_acceleration: f64) -> Result<()> {
    crate::limits::check_speed_magnitude(speed)?;
    if speed <= 0.0 {
        return Err(Error::InvalidSpeed {
            value: speed,
            reason: "must be positive for a steady turn (the yaw rate is a / v)".into(),
        });
    }
    if !lateral_acceleration.is_finite() {
        return Err(Error::argument(
            "lateral_acceleration",
            format!("{} m/s²", fmt_value(lateral_acceleration)),
            "must be finite",
        ));
    }
    Ok(())
}

/// v / yaw rate, infinite at a zero yaw rate.
fn radius(speed: f64, yaw_rate: f64) -> f64 {
    if yaw_rate == 0.0 {
        f64::INFINITY
    } else {
        speed / yaw_rate
    }
}

fn missing(what: &str, name: &str, kind: &str) -> Error {
    Error::argument(
        "plant",
        format!("'{name}'"),
        &format!("has no {kind} '{what}', which a steady turn needs"),
    )
}

/// The steady turn of a linear model at `speed` [m/s] and `lateral_acceleration`
/// [m/s²] (see the module doc). The model needs the states `roll` and `steer` and
/// the input `steer_torque`; every other input is zero.
pub fn linear_steady_turn(
    model: &dyn LinearModel,
    speed: f64,
    lateral_acceleration: f64,
) -> Result<SteadyTurn> {
    check_arguments(speed, lateral_acceleration)?;
    let name = model.name();
    let roll = model
        .state_index("roll")
        .ok_or_else(|| missing("roll", name, "state"))?;
    let steer = model
        .state_index("steer")
        .ok_or_else(|| missing("steer", name, "state"))?;
    let torque = model
        .input_index("steer_torque")
        .ok_or_else(|| missing("steer_torque", name, "input"))?;
    let ss = model.state_space(speed)?;
    let yaw = model.yaw_rate_row(speed)?;
    let n = model.n_states();
    // [A b_T; yaw_row 0] [x; T] = [0; a / v].
    let mut m = DMatrix::zeros(n + 1, n + 1);
    m.view_mut((0, 0), (n, n)).copy_from(&ss.a);
    m.view_mut((0, n), (n, 1)).copy_from(&ss.b.column(torque));
    for j in 0..n {
        m[(n, j)] = yaw[j];
    }
    let yaw_rate = lateral_acceleration / speed;
    let mut rhs = DVector::zeros(n + 1);
    rhs[n] = yaw_rate;
    let x = m
        .lu()
        .solve(&rhs)
        .filter(|x| x.iter().all(|v| v.is_finite()))
        .ok_or_else(|| {
            Error::Numerical(format!(
                "the {name} model has no steady turn at speed = {} m/s (its equilibrium \
                 equations are singular)",
                fmt_value(speed)
            ))
        })?;
    let state = x.rows(0, n);
    Ok(SteadyTurn {
        speed,
        lateral_acceleration,
        roll: x[roll],
        steer: x[steer],
        lean: model.state_index("lean").map(|i| x[i]),
        steer_torque: x[n],
        pitch: 0.0,
        yaw_rate,
        radius: radius(speed, yaw_rate),
        drive_torque: 0.0,
        system_lean: model.system_lean_row().dot(&state),
    })
}

/// Most Newton iterations from one start.
const NEWTON_ITERATIONS: usize = 40;
/// A steady turn is converged when every residual (accelerations [rad/s²], yaw
/// rate [rad/s]) is below this: about a hundred times the rounding of one
/// evaluation of the equations.
const RESIDUAL_TOLERANCE: f64 = 1e-11;
/// Relative step of the central differences of the Jacobian: their truncation
/// error (h²) and rounding error (1e-16 / h) are both near 1e-10 relative, far
/// below what Newton's method needs to converge in a few steps.
const JACOBIAN_STEP: f64 = 1e-6;
/// Roll, steer and lean of a steady turn lie within ±this [rad]: at a right
/// angle the bicycle lies on the ground or its front wheel runs across it.
const ANGLE_LIMIT: f64 = std::f64::consts::FRAC_PI_2;
/// The continuation in a starts with this many steps to the target...
const CONTINUATION_STEPS: f64 = 8.0;
/// ...and gives up when a step must be smaller than this fraction of the target.
const CONTINUATION_MIN_STEP: f64 = 1e-4;

/// Positions of what a steady turn needs in a nonlinear plant's state and inputs.
struct Layout {
    roll: usize,
    steer: usize,
    pitch: usize,
    yaw: usize,
    lean: Option<usize>,
    roll_rate: usize,
    steer_rate: usize,
    lean_rate: Option<usize>,
    rear_wheel_rate: usize,
    steer_torque: usize,
    drive_torque: usize,
    free: bool,
}

impl Layout {
    fn of(plant: &dyn NonlinearPlant) -> Result<Self> {
        let name = plant.name();
        let state = |s: &str| {
            plant
                .state_index(s)
                .ok_or_else(|| missing(s, name, "state"))
        };
        let input = |s: &str| {
            plant
                .input_index(s)
                .ok_or_else(|| missing(s, name, "input"))
        };
        let lean = plant.state_index("lean");
        let lean_rate = match lean {
            Some(_) => Some(state("lean_rate")?),
            None => None,
        };
        Ok(Self {
            roll: state("roll")?,
            steer: state("steer")?,
            pitch: state("pitch")?,
            yaw: state("yaw")?,
            lean,
            roll_rate: state("roll_rate")?,
            steer_rate: state("steer_rate")?,
            lean_rate,
            rear_wheel_rate: state("rear_wheel_rate")?,
            steer_torque: input("steer_torque")?,
            drive_torque: input("drive_torque")?,
            free: plant.speed_mode() == SpeedMode::Free,
        })
    }

    /// Unknowns: [roll, steer, steer torque, (lean), (drive torque when free)].
    fn n_unknowns(&self) -> usize {
        3 + usize::from(self.lean.is_some()) + usize::from(self.free)
    }
}

/// One plant, speed and lateral acceleration: the equations of a steady turn.
struct Problem<'a> {
    plant: &'a dyn NonlinearPlant,
    layout: Layout,
    speed: f64,
    /// The state of upright straight running at the speed (the rear wheel's rate).
    upright: Vec<f64>,
}

/// The state, inputs and derivative of one evaluation, and the drive torque.
struct Evaluated {
    state: Vec<f64>,
    derivative: Vec<f64>,
    drive_torque: f64,
}

impl<'a> Problem<'a> {
    fn new(plant: &'a dyn NonlinearPlant, speed: f64) -> Result<Self> {
        let layout = Layout::of(plant)?;
        Ok(Self {
            plant,
            layout,
            speed,
            upright: plant.upright_state(speed),
        })
    }

    /// The equations at the unknowns `z`, the pitch solved from `pitch` on.
    fn evaluate(&self, z: &DVector<f64>, pitch: f64) -> Result<Evaluated> {
        let l = &self.layout;
        let mut state = self.upright.clone();
        state[l.roll] = z[0];
        state[l.steer] = z[1];
        state[l.pitch] = pitch;
        if let Some(i) = l.lean {
            state[i] = z[3];
        }
        self.plant.project(&mut state)?;
        let mut inputs = vec![0.0; self.plant.input_names().len()];
        inputs[l.steer_torque] = z[2];
        if l.free {
            inputs[l.drive_torque] = z[z.len() - 1];
        }
        let mut derivative = vec![0.0; state.len()];
        let drive_torque = self.plant.derivative(&state, &inputs, &mut derivative)?;
        Ok(Evaluated {
            state,
            derivative,
            drive_torque,
        })
    }

    /// Residuals: roll and steer accelerations, yaw rate − a / v, (lean
    /// acceleration), (the rear wheel's acceleration when the speed is free).
    fn residual(&self, e: &Evaluated, lateral_acceleration: f64) -> DVector<f64> {
        let l = &self.layout;
        let mut r = DVector::zeros(l.n_unknowns());
        r[0] = e.derivative[l.roll_rate];
        r[1] = e.derivative[l.steer_rate];
        r[2] = e.derivative[l.yaw] - lateral_acceleration / self.speed;
        if let Some(i) = l.lean_rate {
            r[3] = e.derivative[i];
        }
        if l.free {
            r[l.n_unknowns() - 1] = e.derivative[l.rear_wheel_rate];
        }
        r
    }

    fn within_limits(&self, z: &DVector<f64>) -> bool {
        let angles = [Some(z[0]), Some(z[1]), self.layout.lean.map(|_| z[3])];
        z.iter().all(|v| v.is_finite()) && angles.iter().flatten().all(|v| v.abs() < ANGLE_LIMIT)
    }

    /// Newton's method from `z` with a backtracking line search; None when it
    /// does not converge within the angle limits.
    fn newton(
        &self,
        mut z: DVector<f64>,
        lateral_acceleration: f64,
    ) -> Option<(DVector<f64>, Evaluated)> {
        let mut pitch = 0.0;
        let mut e = self.evaluate(&z, pitch).ok()?;
        let mut r = self.residual(&e, lateral_acceleration);
        for _ in 0..NEWTON_ITERATIONS {
            if r.amax() <= RESIDUAL_TOLERANCE {
                return Some((z, e));
            }
            pitch = e.state[self.layout.pitch];
            let n = z.len();
            let mut jacobian = DMatrix::zeros(n, n);
            for j in 0..n {
                let h = JACOBIAN_STEP * z[j].abs().max(1.0);
                let mut plus = z.clone();
                plus[j] += h;
                let mut minus = z.clone();
                minus[j] -= h;
                let rp = self.residual(&self.evaluate(&plus, pitch).ok()?, lateral_acceleration);
                let rm = self.residual(&self.evaluate(&minus, pitch).ok()?, lateral_acceleration);
                jacobian.set_column(j, &((rp - rm) / (2.0 * h)));
            }
            let step = jacobian.lu().solve(&(-&r))?;
            // Backtracking: halve the step until the residual falls.
            let mut t = 1.0;
            let mut accepted = None;
            while t >= 1.0 / 64.0 {
                let candidate = &z + &step * t;
                if self.within_limits(&candidate) {
                    if let Ok(ec) = self.evaluate(&candidate, pitch) {
                        let rc = self.residual(&ec, lateral_acceleration);
                        if rc.amax() < r.amax() {
                            accepted = Some((candidate, ec, rc));
                            break;
                        }
                    }
                }
                t *= 0.5;
            }
            let (zc, ec, rc) = accepted?;
            z = zc;
            e = ec;
            r = rc;
        }
        (r.amax() <= RESIDUAL_TOLERANCE).then_some((z, e))
    }

    /// The start from the linear model's steady turn.
    fn linear_start(&self, lateral_acceleration: f64) -> Result<DVector<f64>> {
        let model = self.plant.linear_model()?;
        let turn = linear_steady_turn(&*model, self.speed, lateral_acceleration)?;
        let mut z = DVector::zeros(self.layout.n_unknowns());
        z[0] = turn.roll;
        z[1] = turn.steer;
        z[2] = turn.steer_torque;
        if self.layout.lean.is_some() {
            z[3] = turn.lean.unwrap_or(0.0);
        }
        Ok(z)
    }

    fn solve(&self, lateral_acceleration: f64) -> Result<SteadyTurn> {
        let start = self.linear_start(lateral_acceleration)?;
        let solved = match self.newton(start, lateral_acceleration) {
            Some(solved) => solved,
            None => self.continuation(lateral_acceleration)?,
        };
        Ok(self.turn(lateral_acceleration, &solved.0, &solved.1))
    }

    /// From upright straight running (a = 0, every unknown zero) to the target,
    /// each step's Newton start extrapolated from the last two solutions; a step
    /// that fails is halved.
    fn continuation(&self, target: f64) -> Result<(DVector<f64>, Evaluated)> {
        let n = self.layout.n_unknowns();
        let (mut done, mut z_done) = (0.0, DVector::zeros(n));
        let mut previous: Option<(f64, DVector<f64>)> = None;
        let mut step = target / CONTINUATION_STEPS;
        loop {
            let next = if (target - done).abs() <= step.abs() {
                target
            } else {
                done + step
            };
            let guess = match &previous {
                Some((a0, z0)) => &z_done + (&z_done - z0) * ((next - done) / (done - a0)),
                None => z_done.clone(),
            };
            match self.newton(guess, next) {
                Some((z, e)) => {
                    if next == target {
                        return Ok((z, e));
                    }
                    previous = Some((done, std::mem::replace(&mut z_done, z)));
                    done = next;
                    step *= 1.5;
                }
                None => {
                    step *= 0.5;
                    if step.abs() < CONTINUATION_MIN_STEP * target.abs() {
                        return Err(self.no_turn(target, done, &z_done));
                    }
                }
            }
        }
    }

    fn no_turn(&self, target: f64, reached: f64, z: &DVector<f64>) -> Error {
        Error::argument(
            "lateral_acceleration",
            format!("{} m/s²", fmt_value(target)),
            &format!(
                "the {} has no steady turn at speed = {} m/s and this lateral acceleration \
                 (followed from upright, the steady turns end at {} m/s², roll {} rad, steer \
                 {} rad): beyond what the bicycle can hold",
                self.plant.name(),
                fmt_value(self.speed),
                fmt_value(reached),
                fmt_value(z[0]),
                fmt_value(z[1]),
            ),
        )
    }

    fn turn(&self, lateral_acceleration: f64, z: &DVector<f64>, e: &Evaluated) -> SteadyTurn {
        let l = &self.layout;
        let yaw_rate = e.derivative[l.yaw];
        SteadyTurn {
            speed: self.speed,
            lateral_acceleration,
            roll: z[0],
            steer: z[1],
            lean: l.lean.map(|_| z[3]),
            steer_torque: z[2],
            pitch: e.state[l.pitch],
            yaw_rate,
            radius: radius(self.speed, yaw_rate),
            drive_torque: if l.free {
                z[z.len() - 1]
            } else {
                e.drive_torque
            },
            system_lean: self.plant.system_lean(&e.state),
        }
    }
}

/// The steady turn of a nonlinear plant at `speed` [m/s] and
/// `lateral_acceleration` [m/s²] (see the module doc). The plant needs the states
/// `roll`, `steer`, `pitch`, `yaw`, their rates and `rear_wheel_rate` (and `lean`,
/// `lean_rate` where it has a torso) and the inputs `steer_torque` and
/// `drive_torque`; every other input is zero. An error names the speed and the
/// lateral acceleration when no steady turn is found.
pub fn nonlinear_steady_turn(
    plant: &dyn NonlinearPlant,
    speed: f64,
    lateral_acceleration: f64,
) -> Result<SteadyTurn> {
    check_arguments(speed, lateral_acceleration)?;
    Problem::new(plant, speed)?.solve(lateral_acceleration)
}

/// The quantities [`linear_range`] compares, in its order.
pub const COMPARED: [&str; 3] = ["roll", "steer", "steer_torque"];

fn compared(turn: &SteadyTurn) -> [f64; 3] {
    [turn.roll, turn.steer, turn.steer_torque]
}

/// Where the linear steady turn of one quantity at one speed first leaves the
/// tolerance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeEdge {
    /// Speed [m/s].
    pub speed: f64,
    /// The quantity, one of [`COMPARED`].
    pub quantity: &'static str,
    /// Lateral acceleration [m/s²] at which |linear − nonlinear| = tolerance ×
    /// |nonlinear| first; None when it stays within up to the largest searched.
    pub lateral_acceleration: Option<f64>,
    /// The nonlinear steady roll there [rad] (None with the acceleration).
    pub roll: Option<f64>,
}

/// The outcome of [`linear_range`].
#[derive(Debug, Clone, PartialEq)]
pub struct LinearRange {
    /// The smallest nonlinear steady roll [rad] over the edges found: up to it the
    /// linear steady roll, steer angle and steer torque at each speed are within
    /// the tolerance of the nonlinear ones.
    pub roll: f64,
    /// Each speed's and quantity's edge, speed by speed in [`COMPARED`] order.
    pub edges: Vec<RangeEdge>,
}

/// The speeds [m/s] at which the small-angle limit compares the steady turns
/// (as the paper's curve entries: 4 m/s, and 7 m/s, above the weave and the
/// capsize speeds of the benchmark bicycle).
pub const RANGE_SPEEDS: [f64; 2] = [4.0, 7.0];
/// The largest lateral acceleration the comparison searches, in g.
pub const RANGE_MAX_LATERAL_ACCELERATION: f64 = 1.0;

/// Steps of lateral acceleration in which [`linear_range`] searches, as a
/// fraction of g; the edge is then found within a step by Brent's method.
const RANGE_SEARCH_STEP: f64 = 0.01;
/// Brent's tolerance on the edge's lateral acceleration [m/s²].
const RANGE_TOLERANCE: f64 = 1e-9;

/// The lean up to which the linear model of `plant` describes its steady turns:
/// at each of `speeds` [m/s], for each of roll, steer angle and steer torque, the
/// smallest lateral acceleration (searched from 0 to `max_lateral_acceleration`
/// [m/s²]) at which the linear value differs from the nonlinear one by
/// `tolerance` of the nonlinear, and the nonlinear roll there; the range is the
/// smallest of those rolls. An error when no quantity leaves the tolerance.
pub fn linear_range(
    plant: &dyn NonlinearPlant,
    speeds: &[f64],
    tolerance: f64,
    max_lateral_acceleration: f64,
) -> Result<LinearRange> {
    if !(tolerance > 0.0 && tolerance < 1.0) {
        return Err(Error::argument(
            "tolerance",
            fmt_value(tolerance),
            "must lie strictly between 0 and 1",
        ));
    }
    if !(max_lateral_acceleration.is_finite() && max_lateral_acceleration > 0.0) {
        return Err(Error::argument(
            "max_lateral_acceleration",
            format!("{} m/s²", fmt_value(max_lateral_acceleration)),
            "must be positive and finite",
        ));
    }
    if speeds.is_empty() {
        return Err(Error::argument(
            "speeds",
            "[]",
            "must hold at least one speed",
        ));
    }
    let model = plant.linear_model()?;
    let step = RANGE_SEARCH_STEP * plant.gravity();
    let mut edges = Vec::with_capacity(speeds.len() * COMPARED.len());
    for &speed in speeds {
        let problem = Problem::new(plant, speed)?;
        // The linear turn is linear in a: its value per m/s².
        let unit = compared(&linear_steady_turn(&*model, speed, 1.0)?);
        let excess = |a: f64| -> Result<[f64; 3]> {
            let nonlinear = compared(&problem.solve(a)?);
            Ok(std::array::from_fn(|k| {
                (unit[k] * a - nonlinear[k]).abs() - tolerance * nonlinear[k].abs()
            }))
        };
        let mut found: [Option<f64>; 3] = [None; 3];
        let mut low = 0.0;
        while low < max_lateral_acceleration && found.iter().any(Option::is_none) {
            let high = (low + step).min(max_lateral_acceleration);
            let at_high = excess(high)?;
            for k in 0..3 {
                if found[k].is_none() && at_high[k] > 0.0 {
                    // Within tolerance at `low` (or at a → 0, where the ratio → 1).
                    let start = if low == 0.0 { 1e-6 * step } else { low };
                    let edge = brent(
                        |a| excess(a).map(|e| e[k]).unwrap_or(f64::NAN),
                        start,
                        high,
                        RANGE_TOLERANCE,
                    )
                    .map_err(|failure| {
                        Error::Numerical(format!(
                            "the edge of the linear range of {} at {} m/s: {failure}",
                            COMPARED[k],
                            fmt_value(speed)
                        ))
                    })?;
                    found[k] = Some(edge);
                }
            }
            low = high;
        }
        for (k, quantity) in COMPARED.iter().enumerate() {
            let roll = match found[k] {
                Some(a) => Some(problem.solve(a)?.roll.abs()),
                None => None,
            };
            edges.push(RangeEdge {
                speed,
                quantity,
                lateral_acceleration: found[k],
                roll,
            });
        }
    }
    let roll = edges
        .iter()
        .filter_map(|e| e.roll)
        .fold(f64::INFINITY, f64::min);
    if !roll.is_finite() {
        return Err(Error::argument(
            "max_lateral_acceleration",
            format!("{} m/s²", fmt_value(max_lateral_acceleration)),
            &format!(
                "the linear steady turns stay within {} of the nonlinear ones up to it: search further",
                fmt_value(tolerance)
            ),
        ));
    }
    Ok(LinearRange { roll, edges })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closed_loop::metrics::{SMALL_ANGLE_ERROR, SMALL_ANGLE_LIMIT};
    use crate::models::nonlinear::NonlinearWhipple;
    use crate::models::{DetailedModel, ExtendedModel, WhippleModel};
    use crate::params::WhippleParameters;
    use crate::stability::{critical_speeds, SpeedSearch};

    fn g() -> f64 {
        WhippleParameters::benchmark().g
    }

    fn quantities(t: &SteadyTurn) -> [f64; 5] {
        [t.roll, t.steer, t.steer_torque, t.system_lean, t.radius]
    }

    #[test]
    fn the_linear_turn_is_the_nonlinear_one_to_second_order() {
        let bike = NonlinearWhipple::benchmark();
        let linear = WhippleModel::benchmark();
        for v in [3.0, 4.0, 5.0, 7.0] {
            // e(a) = |nonlinear / linear - 1| for each quantity at a and 2a.
            let error = |a: f64| -> [f64; 5] {
                let nl = quantities(&nonlinear_steady_turn(&bike, v, a).expect("nonlinear"));
                let lin = quantities(&linear_steady_turn(&linear, v, a).expect("linear"));
                std::array::from_fn(|k| (nl[k] / lin[k] - 1.0).abs())
            };
            let a = 0.01 * g();
            let (small, double) = (error(a), error(2.0 * a));
            for k in 0..4 {
                let order = (double[k] / small[k]).log2();
                assert!(
                    (order - 2.0).abs() < 0.05,
                    "v {v}, quantity {k}: errors {} and {}, order {order}",
                    small[k],
                    double[k]
                );
                assert!(small[k] < 2e-3, "v {v}, quantity {k}: {}", small[k]);
            }
            // Radius and yaw rate are the turn's definition in both (to the
            // residual's tolerance, 1e-11 rad/s of a yaw rate of 0.01-0.07 rad/s).
            assert!(small[4] < 1e-9 && double[4] < 1e-9, "radius {small:?}");
            // The nonlinear turn is odd in a (a left turn mirrors a right one),
            // its pitch even and of second order.
            let right = nonlinear_steady_turn(&bike, v, 2.0 * a).expect("right");
            let left = nonlinear_steady_turn(&bike, v, -2.0 * a).expect("left");
            for (r, l) in quantities(&right).iter().zip(quantities(&left)) {
                assert!((r + l).abs() <= 1e-10 * r.abs(), "{r} {l}");
            }
            assert!((right.pitch - left.pitch).abs() < 1e-13);
            let half = nonlinear_steady_turn(&bike, v, a).expect("half");
            let order = (right.pitch / half.pitch).log2();
            assert!((order - 2.0).abs() < 0.05, "pitch order {order}");
        }
    }

    #[test]
    fn the_linear_whipple_turn_solves_the_canonical_equations() {
        // K(v) q = [0, T] with the yaw rate v δ cos(λ) / w (the roll takes no
        // part in the Whipple bicycle's yaw rate), solved by hand.
        let model = WhippleModel::benchmark();
        let p = WhippleParameters::benchmark();
        let m = crate::models::CanonicalMatrices::from_parameters(&p);
        for (v, a) in [(2.0, 1.0), (4.0, -3.0), (7.0, 5.0)] {
            let k = |i: usize, j: usize| p.g * m.k0[(i, j)] + v * v * m.k2[(i, j)];
            let steer = a * p.w / (v * v * p.lam.cos());
            let roll = -k(0, 1) * steer / k(0, 0);
            let torque = k(1, 0) * roll + k(1, 1) * steer;
            let t = linear_steady_turn(&model, v, a).expect("turn");
            for (got, want) in [(t.roll, roll), (t.steer, steer), (t.steer_torque, torque)] {
                assert!((got - want).abs() <= 1e-12 * want.abs(), "{got} {want}");
            }
            assert_eq!((t.pitch, t.drive_torque, t.lean), (0.0, 0.0, None));
            assert!((t.radius - v * v / a).abs() <= 1e-12 * t.radius.abs());
        }
        // At the capsize speed K(v) is singular: the bicycle holds a steady turn
        // with no steer torque.
        let speeds = critical_speeds(&model, &SpeedSearch::default()).expect("speeds");
        let capsize = speeds.capsize.expect("capsize speed");
        let at = linear_steady_turn(&model, capsize, 1.0).expect("turn");
        let below = linear_steady_turn(&model, capsize - 1.0, 1.0).expect("turn");
        assert!(
            at.steer_torque.abs() < 1e-8 * below.steer_torque.abs(),
            "{} vs {}",
            at.steer_torque,
            below.steer_torque
        );
        let straight = linear_steady_turn(&model, 4.0, 0.0).expect("straight");
        assert_eq!((straight.roll, straight.steer_torque), (0.0, 0.0));
        assert_eq!(straight.radius, f64::INFINITY);
    }

    #[test]
    fn every_linear_model_has_its_equilibrium() {
        let models: Vec<Box<dyn LinearModel>> = vec![
            Box::new(WhippleModel::benchmark()),
            Box::new(ExtendedModel::benchmark_with_rider()),
            Box::new(DetailedModel::benchmark_with_rider()),
            Box::new(crate::models::DetailedNoTorsoModel::benchmark()),
        ];
        let whipple = linear_steady_turn(&*models[0], 5.0, 2.0).expect("whipple");
        for model in &models {
            let (v, a) = (5.0, 2.0);
            let t = linear_steady_turn(&**model, v, a).expect("turn");
            // Rebuild the state: x' = A x + b T is zero and the yaw rate a / v.
            let ss = model.state_space(v).expect("state space");
            let n = model.n_states();
            let unit = linear_steady_turn(&**model, v, 1.0).expect("unit");
            assert!((t.roll - a * unit.roll).abs() < 1e-12, "linear in a");
            let mut x = DVector::zeros(n);
            // Solve again for the full state to check the residual.
            let mut m = DMatrix::zeros(n + 1, n + 1);
            m.view_mut((0, 0), (n, n)).copy_from(&ss.a);
            let torque = model.input_index("steer_torque").expect("input");
            m.view_mut((0, n), (n, 1)).copy_from(&ss.b.column(torque));
            let yaw = model.yaw_rate_row(v).expect("yaw");
            for j in 0..n {
                m[(n, j)] = yaw[j];
            }
            let mut rhs = DVector::zeros(n + 1);
            rhs[n] = a / v;
            let full = m.lu().solve(&rhs).expect("solve");
            x.copy_from(&full.rows(0, n));
            let residual = &ss.a * &x + ss.b.column(torque) * t.steer_torque;
            assert!(residual.amax() < 1e-12, "{}: {residual}", model.name());
            assert_eq!(t.roll, x[model.state_index("roll").expect("roll")]);
            assert_eq!(t.lean.is_some(), model.state_index("lean").is_some());
            // The torso and the tyres change the turn little: within 10 % of the
            // Whipple bicycle's roll at 5 m/s, 0.2 g.
            assert!(
                (t.roll / whipple.roll - 1.0).abs() < 0.1,
                "{}: roll {} vs {}",
                model.name(),
                t.roll,
                whipple.roll
            );
        }
    }

    #[test]
    fn a_steady_turn_needs_no_drive_torque() {
        // Nothing dissipates and the energy of a steady turn is constant; the
        // steer torque does no work at zero steer rate, so the drive torque's
        // power is zero (see the module doc). Held: the torque the plant
        // computes; free: the torque as an unknown with the rear wheel's
        // acceleration zero. Both zero, and the same turn.
        let held = NonlinearWhipple::benchmark();
        let free =
            NonlinearWhipple::new(WhippleParameters::benchmark(), SpeedMode::Free).expect("free");
        for v in [2.0, 4.0, 7.0] {
            for a in [0.1, 0.4, 0.8].map(|f| f * g()) {
                let h = nonlinear_steady_turn(&held, v, a).expect("held");
                let f = nonlinear_steady_turn(&free, v, a).expect("free");
                assert!(h.drive_torque.abs() < 1e-9, "held {}", h.drive_torque);
                assert!(f.drive_torque.abs() < 1e-9, "free {}", f.drive_torque);
                for (x, y) in quantities(&h).iter().zip(quantities(&f)) {
                    assert!((x - y).abs() <= 1e-9 * x.abs().max(1.0), "{x} {y}");
                }
                // Away from the steady turn (a steer rate) the same channel is not
                // zero: the test can fail.
                let mut state = held.upright_state(v);
                state[3] = h.roll;
                state[5] = h.steer;
                state[4] = h.pitch;
                state[9] = 0.5;
                let e = held
                    .evaluate(&state, &[0.0, h.steer_torque, 0.0, 0.0])
                    .expect("evaluation");
                assert!(e.drive_torque.abs() > 1e-3, "{}", e.drive_torque);
            }
        }
    }

    #[test]
    fn the_steady_lean_is_atan_of_a_over_g_with_the_mass_centre_and_gyroscopic_terms() {
        // For the whole bicycle as one body, tan(lean) = a_cm / g with a_cm the
        // mass centre's centripetal acceleration, a (1 - h sin(lean) / R) (the
        // mass centre, h above the ground, circles h sin(lean) inside the rear
        // contact), plus the wheels' gyroscopic moment yaw rate × spin momentum,
        // (IRyy / rR + IFyy / rF) a / (m h) of g: an approximation (the front
        // frame and the mass centre's distance ahead of the rear contact are left
        // out) that the nonlinear turn follows to 1 % from 4 m/s on, where
        // atan(a / g) alone is off by up to 9 %.
        let bike = NonlinearWhipple::benchmark();
        let p = WhippleParameters::benchmark();
        let mass = p.m_r + p.m_b + p.m_h + p.m_f;
        let moment = p.m_r * p.r_r - p.m_b * p.z_b - p.m_h * p.z_h + p.m_f * p.r_f;
        let height = moment / mass;
        let gyroscopic = (p.i_ryy / p.r_r + p.i_fyy / p.r_f) / moment;
        let mut worst_plain: f64 = 0.0;
        for v in [4.0, 5.0, 7.0, 10.0] {
            for fraction in [0.05, 0.1, 0.2, 0.4, 0.6, 0.8] {
                let a = fraction * p.g;
                let t = nonlinear_steady_turn(&bike, v, a).expect("turn");
                let lean = t.system_lean;
                let predicted = a / p.g * (1.0 - height * lean.sin() / t.radius + gyroscopic);
                let error = lean.tan() / predicted - 1.0;
                assert!(error.abs() < 0.01, "v {v}, a/g {fraction}: {error}");
                worst_plain = worst_plain.max((lean / (a / p.g).atan() - 1.0).abs());
            }
            // As a → 0 the mass-centre term vanishes: tan(lean) / (a / g) → 1 +
            // the gyroscopic term (1.48 % for the benchmark).
            let t = nonlinear_steady_turn(&bike, v, 0.01 * p.g).expect("turn");
            let ratio = t.system_lean.tan() / 0.01;
            assert!((ratio - 1.0 - gyroscopic).abs() < 2e-4, "v {v}: {ratio}");
        }
        assert!(worst_plain > 0.05, "atan alone is off by {worst_plain}");
    }

    /// The nonlinear Whipple bicycle with a stand-in torso: a lean coordinate
    /// after `steer` and its rate after `steer_rate`, driven by the roll through a
    /// spring, lean'' = −k lean − c lean' − 0.1 roll + lean torque, and an extra
    /// `lean_torque` input; the bicycle does not feel it. It has the state and
    /// input names of the nonlinear extended plant, so the solver's bookkeeping of
    /// the lean is tested before that plant exists.
    struct WithLean(NonlinearWhipple);

    const LEAN_STATES: [&str; 13] = [
        "x",
        "y",
        "yaw",
        "roll",
        "pitch",
        "steer",
        "lean",
        "rear_wheel",
        "front_wheel",
        "roll_rate",
        "steer_rate",
        "lean_rate",
        "rear_wheel_rate",
    ];
    const LEAN_INPUTS: [&str; 5] = [
        "roll_torque",
        "steer_torque",
        "lean_torque",
        "drive_torque",
        "lateral_force",
    ];
    const LEAN_STIFFNESS: f64 = 20.0;

    impl WithLean {
        /// The Whipple state from this plant's.
        fn inner(state: &[f64]) -> Vec<f64> {
            let mut s = state.to_vec();
            s.remove(11);
            s.remove(6);
            s
        }
    }

    impl NonlinearPlant for WithLean {
        fn name(&self) -> &'static str {
            "with_lean"
        }
        fn description(&self) -> &'static str {
            "test plant"
        }
        fn state_names(&self) -> &'static [&'static str] {
            &LEAN_STATES
        }
        fn input_names(&self) -> &'static [&'static str] {
            &LEAN_INPUTS
        }
        fn speed_mode(&self) -> SpeedMode {
            SpeedMode::Held
        }
        fn gravity(&self) -> f64 {
            self.0.parameters().g
        }
        fn whipple_reduction(&self) -> WhippleParameters {
            *self.0.parameters()
        }
        fn linear_model(&self) -> Result<Box<dyn LinearModel>> {
            NonlinearPlant::linear_model(&self.0)
        }
        fn upright_state(&self, speed: f64) -> Vec<f64> {
            let mut s = NonlinearPlant::upright_state(&self.0, speed);
            s.insert(6, 0.0);
            s.insert(11, 0.0);
            s
        }
        fn check_state(&self, state: &[f64]) -> Result<()> {
            NonlinearPlant::check_state(&self.0, &Self::inner(state))
        }
        fn derivative(&self, state: &[f64], inputs: &[f64], out: &mut [f64]) -> Result<f64> {
            let whipple_inputs = [inputs[0], inputs[1], inputs[3], inputs[4]];
            let mut d = vec![0.0; 11];
            let torque =
                NonlinearPlant::derivative(&self.0, &Self::inner(state), &whipple_inputs, &mut d)?;
            d.insert(6, state[11]);
            d.insert(
                11,
                -LEAN_STIFFNESS * state[6] - 2.0 * state[11] - 0.1 * state[3] + inputs[2],
            );
            out.copy_from_slice(&d);
            Ok(torque)
        }
        fn project(&self, state: &mut [f64]) -> Result<()> {
            let mut inner = Self::inner(state);
            NonlinearPlant::project(&self.0, &mut inner)?;
            state[4] = inner[4];
            Ok(())
        }
        fn energy(&self, state: &[f64]) -> Result<f64> {
            NonlinearPlant::energy(&self.0, &Self::inner(state))
        }
        fn system_lean(&self, state: &[f64]) -> f64 {
            NonlinearPlant::system_lean(&self.0, &Self::inner(state)) + 0.5 * state[6]
        }
        fn linearised(&self, speed: f64) -> Result<crate::models::StateSpace> {
            NonlinearPlant::linearised(&self.0, speed)
        }
    }

    #[test]
    fn a_plant_with_a_torso_has_its_lean_solved() {
        let whipple = NonlinearWhipple::benchmark();
        let plant = WithLean(NonlinearWhipple::benchmark());
        for (v, a) in [(4.0, 2.0), (7.0, -5.0), (2.0, 7.0)] {
            let bare = nonlinear_steady_turn(&whipple, v, a).expect("whipple");
            let t = nonlinear_steady_turn(&plant, v, a).expect("with lean");
            let lean = t.lean.expect("a lean");
            // The stand-in's lean equation at rest: k lean = −0.1 roll.
            assert!(
                (lean + 0.1 * t.roll / LEAN_STIFFNESS).abs() < 1e-12,
                "{lean} {}",
                t.roll
            );
            // The bicycle does not feel the stand-in: roll, steer, steer torque and
            // radius as without it; the system lean carries its lean.
            let (q_bare, q_lean) = (quantities(&bare), quantities(&t));
            for k in [0, 1, 2, 4] {
                let (x, y) = (q_bare[k], q_lean[k]);
                assert!((x - y).abs() <= 1e-9 * x.abs().max(1.0), "{k}: {x} {y}");
            }
            assert!((t.system_lean - bare.system_lean - 0.5 * lean).abs() < 1e-9);
        }
    }

    #[test]
    fn the_direct_start_and_the_continuation_find_the_same_turn() {
        let bike = NonlinearWhipple::benchmark();
        let mut direct = 0;
        for v in [1.0, 2.0, 4.0, 7.0, 10.0] {
            let problem = Problem::new(&bike, v).expect("problem");
            for k in 1..=15 {
                let a = 0.2 * k as f64 * g();
                let start = problem.linear_start(a).expect("linear");
                let Some((z, _)) = problem.newton(start, a) else {
                    continue;
                };
                direct += 1;
                let (zc, _) = problem.continuation(a).expect("continuation");
                assert!((&z - &zc).amax() < 1e-8, "v {v}, a {a}: {z} vs {zc}");
            }
        }
        // Some starts converge, and not all: both paths were taken.
        assert!(
            direct > 5 && direct < 75,
            "{direct} of 75 converged directly"
        );
    }

    #[test]
    fn no_steady_turn_is_an_error_naming_the_speed_and_the_acceleration() {
        let bike = NonlinearWhipple::benchmark();
        // At 1 m/s and 5 g the rear contact's circle would be 2 cm across: the
        // steer angle reaches a right angle before (near 3 g).
        let error = nonlinear_steady_turn(&bike, 1.0, 5.0 * g()).unwrap_err();
        let message = error.to_string();
        assert!(matches!(error, Error::InvalidArgument { .. }), "{message}");
        assert!(
            message.starts_with("lateral_acceleration = 49.05")
                && message.contains("speed = 1 m/s"),
            "{message}"
        );
        assert!(
            message.contains("beyond what the bicycle can hold"),
            "{message}"
        );
        // Held at 3 g it is found, with the steer angle near a right angle.
        let t = nonlinear_steady_turn(&bike, 1.0, 3.0 * g()).expect("3 g");
        assert!(t.steer > 1.5 && t.steer < ANGLE_LIMIT, "{}", t.steer);
        for (v, a, name) in [
            (0.0, 1.0, "speed"),
            (-2.0, 1.0, "speed"),
            (f64::NAN, 1.0, "speed"),
            (2e3, 1.0, "speed"),
            (4.0, f64::INFINITY, "lateral_acceleration"),
        ] {
            for message in [
                nonlinear_steady_turn(&bike, v, a).unwrap_err().to_string(),
                linear_steady_turn(&WhippleModel::benchmark(), v, a)
                    .unwrap_err()
                    .to_string(),
            ] {
                assert!(message.starts_with(name), "{message}");
            }
        }
        for (tolerance, max) in [(0.0, 9.81), (1.0, 9.81), (f64::NAN, 9.81), (0.02, 0.0)] {
            assert!(linear_range(&bike, &[4.0], tolerance, max).is_err());
        }
        assert!(linear_range(&bike, &[], 0.02, 9.81).is_err());
        let message = linear_range(&bike, &[7.0], 0.02, 0.01)
            .unwrap_err()
            .to_string();
        assert!(message.contains("search further"), "{message}");
    }

    #[test]
    fn the_small_angle_limit_is_the_linear_range_of_the_steady_turns() {
        // SMALL_ANGLE_LIMIT is documented as the steady-turn comparison at 4 and
        // 7 m/s rounded to 6 decimals; recomputed here.
        let bike = NonlinearWhipple::benchmark();
        let range = linear_range(
            &bike,
            &RANGE_SPEEDS,
            SMALL_ANGLE_ERROR,
            RANGE_MAX_LATERAL_ACCELERATION * g(),
        )
        .expect("range");
        for e in &range.edges {
            println!(
                "{} m/s {}: a = {:?} g, roll {:?} deg",
                e.speed,
                e.quantity,
                e.lateral_acceleration.map(|a| a / g()),
                e.roll.map(f64::to_degrees)
            );
        }
        println!("range {} rad", range.roll);
        assert!(
            (range.roll - SMALL_ANGLE_LIMIT).abs() <= 5e-7,
            "recomputed {} rad, the constant {SMALL_ANGLE_LIMIT} rad",
            range.roll
        );
        // Each edge is where the difference reaches the tolerance, and below it
        // every quantity is within it.
        let linear = WhippleModel::benchmark();
        for e in &range.edges {
            let a = e.lateral_acceleration.expect("an edge below 1 g");
            let k = COMPARED
                .iter()
                .position(|q| *q == e.quantity)
                .expect("name");
            let at = |a: f64| {
                let nl = compared(&nonlinear_steady_turn(&bike, e.speed, a).expect("nl"));
                let lin = compared(&linear_steady_turn(&linear, e.speed, a).expect("lin"));
                (lin[k] / nl[k] - 1.0).abs()
            };
            assert!((at(a) - SMALL_ANGLE_ERROR).abs() < 1e-8, "{e:?}: {}", at(a));
            for fraction in [0.1, 0.5, 0.9, 0.99] {
                assert!(at(fraction * a) < SMALL_ANGLE_ERROR, "{e:?} at {fraction}");
            }
            assert!(at(1.01 * a) > SMALL_ANGLE_ERROR, "{e:?} beyond");
        }
    }
}
