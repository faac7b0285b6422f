//! The nonlinear Carvallo–Whipple bicycle: four rigid bodies (rear wheel, rear
//! frame with the rigid rider, front frame, front wheel), knife-edge wheels rolling
//! without slip on flat level ground, the benchmark's 25 parameters plus g
//! (Meijaard et al. 2007); checked against the nonlinear benchmark of Basu-Mandal,
//! Chatterjee & Papadopoulos (2007), Table 1.
//!
//! State, 11 entries ([`NONLINEAR_STATE_NAMES`]): the eight coordinates
//! `[x, y, yaw, roll, pitch, steer, rear_wheel, front_wheel]` and the three
//! independent rates `[roll_rate, steer_rate, rear_wheel_rate]` [m, rad, rad/s].
//! Benchmark axes: x forward, y right, z down; (x, y) is the rear contact point;
//! pitch is the rear frame's, zero in the benchmark's reference configuration; the
//! wheel angles are about the axles, relative to their frames, so rolling forward
//! upright at speed v the rear wheel turns at −v/rR.
//!
//! Inputs, 4 entries ([`NONLINEAR_INPUT_NAMES`]): roll torque on the rear frame
//! (about the yaw frame's x, reacted by the ground) [N m], steer torque between the
//! rear and front frames [N m], drive torque on the rear wheel, reacted on the rear
//! frame, positive forward [N m], and a horizontal lateral force at the rear frame's
//! mass centre along the yaw frame's y [N].
//!
//! One evaluation, in order:
//! 1. pitch from the front contact's height h(roll, pitch, steer) = 0 by Newton's
//!    method from the state's pitch (bounded iterations; failure is an error);
//! 2. the dependent rates (x', y', yaw rate, pitch rate, front wheel rate) from the
//!    five contact constraints A(q) u = 0 (A's dependent columns factored once per
//!    evaluation, by blocks, and used for u, C and d below); the generated
//!    equations are written at yaw zero, so x' and y' are the yaw frame's here and
//!    are turned to the ground's only in the result;
//! 3. Kane's equations over all eight rates, M u' = f + Aᵀλ, projected onto the
//!    independent rates with u = C u_i, u' = C u_i' + d (A d = −b), which removes
//!    the contact forces λ: (Cᵀ M C) u_i' = Cᵀ (f − M d), from C's dependent rows
//!    (its others are the identity);
//! 4. held speed: the rear wheel's rate is constant and the drive torque is the
//!    unknown of the third equation (the drive torque's generalised force is −1 per
//!    N m on the rear wheel's rate and nothing else, so it enters that equation
//!    only); free speed: the drive torque is the input's.

use super::generated as gen;
use super::plant::NonlinearPlant;
use crate::error::{fmt_value, Error, Result};
use crate::models::{LinearModel, StateSpace, WhippleModel};
use crate::params::WhippleParameters;

/// State names of [`NonlinearWhipple`], in state order.
pub const NONLINEAR_STATE_NAMES: [&str; 11] = [
    "x",
    "y",
    "yaw",
    "roll",
    "pitch",
    "steer",
    "rear_wheel",
    "front_wheel",
    "roll_rate",
    "steer_rate",
    "rear_wheel_rate",
];

/// Input names of [`NonlinearWhipple`], in input order.
pub const NONLINEAR_INPUT_NAMES: [&str; 4] = [
    "roll_torque",
    "steer_torque",
    "drive_torque",
    "lateral_force",
];

/// Positions of the independent rates (roll, steer, rear wheel) among the eight.
const INDEPENDENT: [usize; 3] = [3, 5, 6];
/// Positions of the dependent rates (x, y, yaw, pitch, front wheel) among the eight.
const DEPENDENT: [usize; 5] = [0, 1, 2, 4, 7];
/// Newton iterations for pitch before the solve counts as failed; from a nearby
/// pitch it converges quadratically in 3–5.
const PITCH_ITERATIONS: usize = 50;
/// The pitch solve stops when a step is below this [rad].
const PITCH_STEP_TOLERANCE: f64 = 1e-15;
/// A converged pitch leaves the front contact this close to the ground at most [m].
const PITCH_HEIGHT_TOLERANCE: f64 = 1e-12;
/// A state given from outside may leave the front contact this far from the
/// ground [m] (a pitch rounded to about 1e-10 rad).
pub const STATE_HEIGHT_TOLERANCE: f64 = 1e-9;
/// The physical branch of the pitch solution lies within ±this [rad].
const PITCH_LIMIT: f64 = std::f64::consts::FRAC_PI_2;
/// Step of the central differences of [`NonlinearWhipple::linearised`] [rad, rad/s,
/// N m]: with the fourth-order stencil the truncation error is of order h⁴, the
/// rounding error of order 1e-16/h, both below 1e-11 relative.
const LINEARISATION_STEP: f64 = 1e-3;

/// Whether the speed is held (the drive torque that keeps the rear wheel's rate
/// constant is computed) or free (the drive torque is the input's).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpeedMode {
    /// The rear wheel's rate is constant; the drive torque is an output.
    Held,
    /// The rear wheel's rate follows the dynamics; the drive torque is an input.
    Free,
}

impl SpeedMode {
    /// From its name, `held` or `free`.
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "held" => Ok(SpeedMode::Held),
            "free" => Ok(SpeedMode::Free),
            _ => Err(Error::argument(
                "speed",
                format!("'{name}'"),
                "must be 'held' or 'free'",
            )),
        }
    }
}

/// One evaluation of the equations of motion (of a plant with `N` states: 11 for
/// [`NonlinearWhipple`], 13 for [`super::NonlinearExtended`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation<const N: usize = 11> {
    /// Time derivative of the state (state order): the coordinates' rates, then
    /// the independent rates' accelerations (roll, steer, [lean,] rear wheel).
    pub derivative: [f64; N],
    /// The pitch that satisfies the front contact [rad] (the state's pitch is only
    /// the solve's starting point).
    pub pitch: f64,
    /// The drive torque on the rear wheel [N m]: computed when the speed is held,
    /// the input's when free.
    pub drive_torque: f64,
}

/// The nonlinear Carvallo–Whipple bicycle (see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct NonlinearWhipple {
    parameters: WhippleParameters,
    speed: SpeedMode,
    /// The Whipple model's system-lean coefficient of steer, S_A / (m_T h_T)
    /// ([`LinearModel::system_lean_row`]).
    lean_per_steer: f64,
    /// The generated equations' parameter-only subexpressions, computed once.
    constants: gen::Constants,
}

impl NonlinearWhipple {
    /// The bicycle from validated benchmark parameters; wheel radii must be
    /// positive (a wheel of radius zero cannot roll).
    pub fn new(parameters: WhippleParameters, speed: SpeedMode) -> Result<Self> {
        parameters.validate()?;
        for (name, value) in [("rR", parameters.r_r), ("rF", parameters.r_f)] {
            if value <= 0.0 {
                return Err(Error::InvalidParameter {
                    name: name.into(),
                    value,
                    reason: "must be positive for the nonlinear bicycle (its wheels roll)".into(),
                });
            }
        }
        let lean_per_steer = WhippleModel::new(parameters)?.system_lean_row()[1];
        Ok(Self {
            parameters,
            speed,
            lean_per_steer,
            constants: gen::Constants::new(&parameters),
        })
    }

    /// The benchmark bicycle of Meijaard et al. (2007) with the speed held.
    pub fn benchmark() -> Self {
        let parameters = WhippleParameters::benchmark();
        Self {
            parameters,
            speed: SpeedMode::Held,
            lean_per_steer: WhippleModel::benchmark().system_lean_row()[1],
            constants: gen::Constants::new(&parameters),
        }
    }

    /// The benchmark parameters.
    pub fn parameters(&self) -> &WhippleParameters {
        &self.parameters
    }

    /// Held or free speed.
    pub fn speed_mode(&self) -> SpeedMode {
        self.speed
    }

    /// The front contact's height above the ground [m] (positive down) for the
    /// coordinates `q` (8 entries); zero where the constraint holds.
    pub fn contact_height(&self, q: &[f64; 8]) -> f64 {
        gen::height(&self.constants, &gen::Angles::new(q), q)[0]
    }

    /// The pitch [rad] at which the front wheel touches the ground at `roll` and
    /// `steer`, by Newton's method from `guess`.
    pub fn solve_pitch(&self, roll: f64, steer: f64, guess: f64) -> Result<f64> {
        for (name, value) in [("roll", roll), ("steer", steer), ("pitch", guess)] {
            if !value.is_finite() {
                return Err(Error::argument(name, fmt_value(value), "must be finite"));
            }
        }
        let mut q = [0.0; 8];
        q[3] = roll;
        q[4] = guess;
        q[5] = steer;
        let mut angles = gen::Angles::new(&q);
        self.newton_pitch(&mut q, &mut angles)?;
        Ok(q[4])
    }

    /// Pitch `q[4]` solved in place by Newton's method from its value, `angles`
    /// (those of `q`) kept in step.
    fn newton_pitch(&self, q: &mut [f64; 8], angles: &mut gen::Angles) -> Result<()> {
        let (roll, steer) = (q[3], q[5]);
        let failed = || {
            Error::Numerical(format!(
                "no pitch puts the front wheel on the ground at roll = {} rad, steer = {} rad",
                fmt_value(roll),
                fmt_value(steer)
            ))
        };
        // The previous iterate's step and height slope, for the curvature of h.
        let mut previous: Option<(f64, f64)> = None;
        for _ in 0..PITCH_ITERATIONS {
            let [h, dh] = gen::height(&self.constants, angles, q);
            let step = h / dh;
            if !step.is_finite() {
                return Err(failed());
            }
            q[4] -= step;
            if q[4].abs() > PITCH_LIMIT {
                return Err(failed());
            }
            angles.set(4, q[4]);
            let tolerance = PITCH_STEP_TOLERANCE * q[4].abs().max(1.0);
            // Converged when this step is below the tolerance, or when the step
            // after it would be: Newton's next step is (h''/2h') step² to leading
            // order, with h'' from the change of the slope over the previous step
            // (from a pitch 1e-6 rad off, two evaluations). The height after the
            // step is bounded without evaluating it again: by the height before
            // it, |h| (Newton reduces it), or by |h'| times the next step.
            let next = match previous {
                Some((previous_step, previous_dh)) if step.abs() < previous_step.abs() => {
                    ((previous_dh - dh) / previous_step / (2.0 * dh)).abs() * step * step
                }
                _ => f64::INFINITY,
            };
            if step.abs() <= tolerance || next <= tolerance {
                let height = if step.abs() <= tolerance {
                    h.abs()
                } else {
                    (dh * next).abs()
                };
                if height > PITCH_HEIGHT_TOLERANCE {
                    return Err(failed());
                }
                return Ok(());
            }
            previous = Some((step, dh));
        }
        // Not converged in the iterations: accept only a pitch on the ground.
        if gen::height(&self.constants, angles, q)[0].abs() > PITCH_HEIGHT_TOLERANCE {
            return Err(failed());
        }
        Ok(())
    }

    /// Checks a state given from outside (an initial state): every entry finite and
    /// the front wheel on the ground at the state's own pitch, within
    /// [`STATE_HEIGHT_TOLERANCE`]; the error names the pitch that would satisfy it.
    pub fn check_state(&self, state: &[f64; 11]) -> Result<()> {
        for (name, value) in NONLINEAR_STATE_NAMES.iter().zip(state) {
            if !value.is_finite() {
                return Err(Error::argument(name, fmt_value(*value), "must be finite"));
            }
        }
        let mut q = [0.0; 8];
        q.copy_from_slice(&state[..8]);
        let height = self.contact_height(&q);
        if height.abs() > STATE_HEIGHT_TOLERANCE {
            let reason = match self.solve_pitch(q[3], q[5], q[4]) {
                Ok(pitch) => format!(
                    "puts the front wheel {} m off the ground (the contact needs pitch = {} rad at this roll and steer)",
                    fmt_value(-height),
                    fmt_value(pitch)
                ),
                Err(_) => format!(
                    "puts the front wheel {} m off the ground, and no pitch puts it on the ground at this roll and steer",
                    fmt_value(-height)
                ),
            };
            return Err(Error::argument("pitch", fmt_value(q[4]), &reason));
        }
        Ok(())
    }

    /// All eight coordinate rates at coordinates `q` (on the constraint) from the
    /// independent ones `[roll_rate, steer_rate, rear_wheel_rate]`.
    pub fn rates(&self, q: &[f64; 8], independent: &[f64; 3]) -> Result<[f64; 8]> {
        let a = gen::constraint(&self.constants, &gen::Angles::new(q), q);
        Ok(from_yaw_frame(
            q[2],
            Constraints::new(&a)?.rates(independent),
        ))
    }

    fn singular() -> Error {
        Error::Numerical(
            "the contact constraints do not determine the dependent rates (singular configuration)"
                .into(),
        )
    }

    /// The state's coordinates with pitch solved and their angles, the factored
    /// constraints there and all eight rates.
    fn configuration(&self, state: &[f64; 11]) -> Result<Configuration> {
        for (name, value) in NONLINEAR_STATE_NAMES.iter().zip(state) {
            if !value.is_finite() {
                return Err(Error::argument(name, fmt_value(*value), "must be finite"));
            }
        }
        let mut q = [0.0; 8];
        q.copy_from_slice(&state[..8]);
        let mut angles = gen::Angles::new(&q);
        self.newton_pitch(&mut q, &mut angles)?;
        let constraints = Constraints::new(&gen::constraint(&self.constants, &angles, &q))?;
        let u = constraints.rates(&[state[8], state[9], state[10]]);
        Ok(Configuration {
            q,
            angles,
            constraints,
            u,
        })
    }

    /// The equations of motion at `state` under `inputs` (see the module doc).
    pub fn evaluate(&self, state: &[f64; 11], inputs: &[f64; 4]) -> Result<Evaluation> {
        for (name, value) in NONLINEAR_INPUT_NAMES.iter().zip(inputs) {
            if !value.is_finite() {
                return Err(Error::argument(name, fmt_value(*value), "must be finite"));
            }
        }
        let Configuration {
            q,
            angles,
            constraints,
            u,
        } = self.configuration(state)?;
        // C's dependent rows, −A_dep⁻¹ A_ind (C's independent rows are the
        // identity), and d's dependent entries, −A_dep⁻¹ b (its independent ones
        // are zero).
        let c_dep = constraints.c_dependent();
        let mut forces = *inputs;
        if self.speed == SpeedMode::Held {
            forces[2] = 0.0;
        }
        let k = &self.constants;
        let b = gen::bias(k, &angles, &q, &u);
        let d_dep = constraints.solve(&b.map(|v| -v));
        let m = gen::mass(k, &angles, &q);
        let f = gen::forcing(k, &angles, &q, &u, &forces);
        let (reduced_mass, rhs) = project(&m, &f, &c_dep, &d_dep);
        let singular_mass = || Error::SingularMassMatrix("the reduced mass matrix".into());
        let (accelerations, drive_torque) = match self.speed {
            SpeedMode::Free => (
                Lu::new(reduced_mass).ok_or_else(singular_mass)?.solve(&rhs),
                inputs[2],
            ),
            SpeedMode::Held => {
                let m2 = [
                    [reduced_mass[0][0], reduced_mass[0][1]],
                    [reduced_mass[1][0], reduced_mass[1][1]],
                ];
                let solved = Lu::new(m2)
                    .ok_or_else(singular_mass)?
                    .solve(&[rhs[0], rhs[1]]);
                // Third equation: M_r[2, :] u_i' = rhs[2] − T with the rear wheel's
                // acceleration zero.
                let torque =
                    rhs[2] - reduced_mass[2][0] * solved[0] - reduced_mass[2][1] * solved[1];
                ([solved[0], solved[1], 0.0], torque)
            }
        };
        let mut derivative = [0.0; 11];
        derivative[..8].copy_from_slice(&from_yaw_frame(q[2], u));
        derivative[8..].copy_from_slice(&accelerations);
        if derivative.iter().any(|v| !v.is_finite()) || !drive_torque.is_finite() {
            return Err(Error::Numerical(format!(
                "the nonlinear bicycle's equations gave a non-finite result at {state:?}"
            )));
        }
        Ok(Evaluation {
            derivative,
            pitch: q[4],
            drive_torque,
        })
    }

    /// All eight coordinates' second derivatives at `state` (the three independent
    /// ones from [`Self::evaluate`], the others from A u' + b = 0).
    pub fn coordinate_accelerations(
        &self,
        state: &[f64; 11],
        inputs: &[f64; 4],
    ) -> Result<[f64; 8]> {
        let evaluation = self.evaluate(state, inputs)?;
        let Configuration {
            q,
            angles,
            constraints,
            u,
        } = self.configuration(state)?;
        let b = gen::bias(&self.constants, &angles, &q, &u);
        let mut udot = [0.0; 8];
        for (k, &i) in INDEPENDENT.iter().enumerate() {
            udot[i] = evaluation.derivative[8 + k];
        }
        let rhs: [f64; 5] = std::array::from_fn(|r| {
            -b[r]
                - (0..3)
                    .map(|k| constraints.independent[r][k] * udot[INDEPENDENT[k]])
                    .sum::<f64>()
        });
        let solved = constraints.solve(&rhs);
        for (k, &i) in DEPENDENT.iter().enumerate() {
            udot[i] = solved[k];
        }
        // The yaw is constant in the rotation: the yaw frame's accelerations
        // rotate as its rates do.
        Ok(from_yaw_frame(q[2], udot))
    }

    /// Total mechanical energy of `state` [J]: kinetic plus gravitational, the
    /// ground at zero (pitch and dependent rates solved first).
    pub fn energy(&self, state: &[f64; 11]) -> Result<f64> {
        let c = self.configuration(state)?;
        Ok(gen::energy(&self.constants, &c.angles, &c.q, &c.u)[0])
    }

    /// Upright straight running at `speed` [m/s]: all zero but the rear wheel's
    /// rate, −speed/rR.
    pub fn upright_state(&self, speed: f64) -> [f64; 11] {
        let mut state = [0.0; 11];
        state[10] = -speed / self.parameters.r_r;
        state
    }

    /// The linearisation about upright straight running at `speed` [m/s] with the
    /// speed held, in the order of the Whipple model's state space: states [roll,
    /// steer, roll rate, steer rate], inputs [roll torque, steer torque]. Fourth-order
    /// central differences of [`Self::evaluate`].
    pub fn linearised(&self, speed: f64) -> Result<StateSpace> {
        crate::limits::check_speed_magnitude(speed)?;
        let held = Self {
            speed: SpeedMode::Held,
            ..self.clone()
        };
        let base = self.upright_state(speed);
        const INDEX: [usize; 4] = [3, 5, 8, 9];
        let f = |x: [f64; 4], torques: [f64; 2]| -> Result<[f64; 4]> {
            let mut state = base;
            for (k, &i) in INDEX.iter().enumerate() {
                state[i] = x[k];
            }
            let e = held.evaluate(&state, &[torques[0], torques[1], 0.0, 0.0])?;
            Ok(INDEX.map(|i| e.derivative[i]))
        };
        let h = LINEARISATION_STEP;
        let stencil = |g: &dyn Fn(f64) -> Result<[f64; 4]>| -> Result<[f64; 4]> {
            let (p2, p1, m1, m2) = (g(2.0 * h)?, g(h)?, g(-h)?, g(-2.0 * h)?);
            Ok(std::array::from_fn(|r| {
                (-p2[r] + 8.0 * p1[r] - 8.0 * m1[r] + m2[r]) / (12.0 * h)
            }))
        };
        let mut a = nalgebra::DMatrix::zeros(4, 4);
        for j in 0..4 {
            let column = stencil(&|s| {
                let mut x = [0.0; 4];
                x[j] = s;
                f(x, [0.0; 2])
            })?;
            for r in 0..4 {
                a[(r, j)] = column[r];
            }
        }
        let mut b = nalgebra::DMatrix::zeros(4, 2);
        for j in 0..2 {
            let column = stencil(&|s| {
                let mut t = [0.0; 2];
                t[j] = s;
                f([0.0; 4], t)
            })?;
            for r in 0..4 {
                b[(r, j)] = column[r];
            }
        }
        Ok(StateSpace { a, b })
    }
}

/// A state's configuration, solved once per evaluation.
struct Configuration {
    /// The coordinates, pitch solved.
    q: [f64; 8],
    /// Their sines and cosines.
    angles: gen::Angles,
    /// The contact constraints at `q`, factored.
    constraints: Constraints,
    /// All eight rates, x' and y' along the yaw frame's axes as the generated
    /// equations take them ([`from_yaw_frame`]).
    u: [f64; 8],
}

/// `v` (eight rates or accelerations) with its first two entries, along the yaw
/// frame's x and y axes, turned to the ground's by the `yaw` [rad]. The generated
/// equations are printed at yaw zero: a bicycle on flat level ground turned about
/// the vertical moves the same in its own yaw frame.
fn from_yaw_frame(yaw: f64, mut v: [f64; 8]) -> [f64; 8] {
    let (sin, cos) = yaw.sin_cos();
    let (along, across) = (v[0], v[1]);
    v[0] = cos * along - sin * across;
    v[1] = sin * along + cos * across;
    v
}

/// The contact constraints A(q) u = 0 at one configuration: the columns of the
/// dependent rates factored, the columns of the independent ones.
struct Constraints {
    dependent: DependentSolve,
    independent: [[f64; 3]; 5],
}

/// How A_dep is solved. At yaw zero (how the equations are generated) the rear
/// contact's two rows read x' + … = 0 and y' + … = 0: A_dep = [[I, E], [F, G]]
/// with the identity on x', y'. Eliminating them leaves the 3 × 3 Schur
/// complement S = G − F E for yaw rate, pitch rate and front wheel rate, whose
/// inverse (its adjugate over its determinant: no sequence of pivots to wait on)
/// is cheaper than factoring the 5 × 5. Any other A_dep is factored whole.
enum DependentSolve {
    /// E (2 × 3), F (3 × 2) and S⁻¹.
    Block {
        e: [[f64; 3]; 2],
        f: [[f64; 2]; 3],
        schur_inverse: [[f64; 3]; 3],
    },
    /// The factors of A_dep.
    Whole(Lu<5>),
}

impl Constraints {
    fn new(a: &[[f64; 8]; 5]) -> Result<Self> {
        let dependent: [[f64; 5]; 5] =
            std::array::from_fn(|r| std::array::from_fn(|k| a[r][DEPENDENT[k]]));
        let independent = std::array::from_fn(|r| std::array::from_fn(|k| a[r][INDEPENDENT[k]]));
        let d = &dependent;
        let identity = d[0][0] == 1.0 && d[0][1] == 0.0 && d[1][0] == 0.0 && d[1][1] == 1.0;
        let dependent = if identity {
            let e: [[f64; 3]; 2] = std::array::from_fn(|r| std::array::from_fn(|c| d[r][2 + c]));
            let f: [[f64; 2]; 3] = std::array::from_fn(|r| std::array::from_fn(|c| d[2 + r][c]));
            let schur = std::array::from_fn(|r| {
                std::array::from_fn(|c| d[2 + r][2 + c] - f[r][0] * e[0][c] - f[r][1] * e[1][c])
            });
            let schur_inverse = inverse3(&schur).ok_or_else(NonlinearWhipple::singular)?;
            DependentSolve::Block {
                e,
                f,
                schur_inverse,
            }
        } else {
            DependentSolve::Whole(Lu::new(dependent).ok_or_else(NonlinearWhipple::singular)?)
        };
        Ok(Self {
            dependent,
            independent,
        })
    }

    /// x with A_dep x = rhs.
    fn solve(&self, rhs: &[f64; 5]) -> [f64; 5] {
        match &self.dependent {
            DependentSolve::Block {
                e,
                f,
                schur_inverse,
            } => {
                let reduced: [f64; 3] =
                    std::array::from_fn(|r| rhs[2 + r] - f[r][0] * rhs[0] - f[r][1] * rhs[1]);
                let bottom: [f64; 3] =
                    std::array::from_fn(|r| (0..3).map(|c| schur_inverse[r][c] * reduced[c]).sum());
                let top: [f64; 2] = std::array::from_fn(|r| {
                    rhs[r] - e[r][0] * bottom[0] - e[r][1] * bottom[1] - e[r][2] * bottom[2]
                });
                [top[0], top[1], bottom[0], bottom[1], bottom[2]]
            }
            DependentSolve::Whole(lu) => lu.solve(rhs),
        }
    }

    /// All eight rates from the independent ones (A u = 0).
    fn rates(&self, independent: &[f64; 3]) -> [f64; 8] {
        let rhs: [f64; 5] = std::array::from_fn(|r| {
            -(0..3)
                .map(|k| self.independent[r][k] * independent[k])
                .sum::<f64>()
        });
        let solved = self.solve(&rhs);
        let mut u = [0.0; 8];
        for (k, &i) in INDEPENDENT.iter().enumerate() {
            u[i] = independent[k];
        }
        for (k, &i) in DEPENDENT.iter().enumerate() {
            u[i] = solved[k];
        }
        u
    }

    /// C's dependent rows, −A_dep⁻¹ A_ind (5 × 3), with u = C u_ind.
    fn c_dependent(&self) -> [[f64; 3]; 5] {
        let columns: [[f64; 5]; 3] =
            std::array::from_fn(|k| self.solve(&std::array::from_fn(|r| -self.independent[r][k])));
        std::array::from_fn(|r| std::array::from_fn(|k| columns[k][r]))
    }
}

/// The inverse of a 3 × 3 matrix, its adjugate over its determinant; None when
/// the determinant is zero or not finite (singular).
fn inverse3(m: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let cofactor = |r: usize, c: usize| {
        let (r1, r2) = ((r + 1) % 3, (r + 2) % 3);
        let (c1, c2) = ((c + 1) % 3, (c + 2) % 3);
        m[r1][c1] * m[r2][c2] - m[r1][c2] * m[r2][c1]
    };
    let det = m[0][0] * cofactor(0, 0) + m[0][1] * cofactor(0, 1) + m[0][2] * cofactor(0, 2);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let scale = det.recip();
    // The inverse's (r, c) entry is the cofactor of (c, r) over the determinant.
    Some(std::array::from_fn(|r| {
        std::array::from_fn(|c| cofactor(c, r) * scale)
    }))
}

/// Kane's equations over all eight rates, M u' = f + Aᵀλ, projected onto the
/// independent rates with u' = C u_i' + d: the reduced mass matrix Cᵀ M C and the
/// right-hand side Cᵀ (f − M d), from C's and d's dependent parts (C's independent
/// rows are the identity, d's independent entries zero, so the dense 8 × 8
/// products are not needed).
fn project(
    m: &[[f64; 8]; 8],
    f: &[f64; 8],
    c_dep: &[[f64; 3]; 5],
    d_dep: &[f64; 5],
) -> ([[f64; 3]; 3], [f64; 3]) {
    // G = M C (8 × 3) and g = f − M d.
    let mut g = [[0.0; 3]; 8];
    let mut residual = [0.0; 8];
    for r in 0..8 {
        for j in 0..3 {
            g[r][j] = m[r][INDEPENDENT[j]];
        }
        residual[r] = f[r];
        for (k, &i) in DEPENDENT.iter().enumerate() {
            for j in 0..3 {
                g[r][j] += m[r][i] * c_dep[k][j];
            }
            residual[r] -= m[r][i] * d_dep[k];
        }
    }
    // Cᵀ G and Cᵀ g.
    let mut reduced = [[0.0; 3]; 3];
    let mut rhs = [0.0; 3];
    for (i, &row) in INDEPENDENT.iter().enumerate() {
        reduced[i] = g[row];
        rhs[i] = residual[row];
        for (k, &dependent) in DEPENDENT.iter().enumerate() {
            for j in 0..3 {
                reduced[i][j] += c_dep[k][i] * g[dependent][j];
            }
            rhs[i] += c_dep[k][i] * residual[dependent];
        }
    }
    (reduced, rhs)
}

/// LU factors of a small square matrix with partial (row) pivoting, on fixed-size
/// arrays: the factorisation is computed once and used for several right-hand
/// sides, without allocation.
struct Lu<const N: usize> {
    /// U above the diagonal, L's multipliers below it (L's diagonal is one).
    factors: [[f64; N]; N],
    /// The reciprocals of U's diagonal (the pivots).
    inverse_pivots: [f64; N],
    /// Row `k` of the factors is row `pivots[k]` of the matrix.
    pivots: [usize; N],
}

// Index loops read as the textbook elimination they are.
#[allow(clippy::needless_range_loop)]
impl<const N: usize> Lu<N> {
    /// The factors, or None when a pivot is zero or not finite (singular).
    fn new(mut a: [[f64; N]; N]) -> Option<Self> {
        let mut pivots: [usize; N] = std::array::from_fn(|k| k);
        let mut inverse_pivots = [0.0; N];
        for k in 0..N {
            let mut best = k;
            for r in k + 1..N {
                if a[r][k].abs() > a[best][k].abs() {
                    best = r;
                }
            }
            let pivot = a[best][k];
            if pivot == 0.0 || !pivot.is_finite() {
                return None;
            }
            a.swap(k, best);
            pivots.swap(k, best);
            inverse_pivots[k] = pivot.recip();
            for r in k + 1..N {
                let factor = a[r][k] * inverse_pivots[k];
                a[r][k] = factor;
                for c in k + 1..N {
                    a[r][c] -= factor * a[k][c];
                }
            }
        }
        Some(Self {
            factors: a,
            inverse_pivots,
            pivots,
        })
    }

    /// x with A x = rhs.
    fn solve(&self, rhs: &[f64; N]) -> [f64; N] {
        let a = &self.factors;
        let mut x: [f64; N] = std::array::from_fn(|k| rhs[self.pivots[k]]);
        for r in 1..N {
            for c in 0..r {
                x[r] -= a[r][c] * x[c];
            }
        }
        for r in (0..N).rev() {
            for c in r + 1..N {
                x[r] -= a[r][c] * x[c];
            }
            x[r] *= self.inverse_pivots[r];
        }
        x
    }
}

impl NonlinearPlant for NonlinearWhipple {
    fn name(&self) -> &'static str {
        "nonlinear_whipple"
    }

    fn description(&self) -> &'static str {
        "nonlinear Whipple (any lean, rigid rider, knife-edge wheels)"
    }

    fn state_names(&self) -> &'static [&'static str] {
        &NONLINEAR_STATE_NAMES
    }

    fn input_names(&self) -> &'static [&'static str] {
        &NONLINEAR_INPUT_NAMES
    }

    fn speed_mode(&self) -> SpeedMode {
        self.speed
    }

    fn gravity(&self) -> f64 {
        self.parameters.g
    }

    fn whipple_reduction(&self) -> WhippleParameters {
        self.parameters
    }

    fn linear_model(&self) -> Result<Box<dyn LinearModel>> {
        Ok(Box::new(WhippleModel::new(self.parameters)?))
    }

    fn upright_state(&self, speed: f64) -> Vec<f64> {
        NonlinearWhipple::upright_state(self, speed).to_vec()
    }

    fn check_state(&self, state: &[f64]) -> Result<()> {
        NonlinearWhipple::check_state(self, &fixed_state(state)?)
    }

    fn derivative(&self, state: &[f64], inputs: &[f64], derivative: &mut [f64]) -> Result<f64> {
        let inputs: [f64; 4] = inputs.try_into().map_err(|_| {
            Error::argument(
                "inputs",
                format!("{} entries", inputs.len()),
                "must have 4 entries",
            )
        })?;
        let e = self.evaluate(&fixed_state(state)?, &inputs)?;
        derivative.copy_from_slice(&e.derivative);
        Ok(e.drive_torque)
    }

    fn project(&self, state: &mut [f64]) -> Result<()> {
        let n = state.len();
        let state: &mut [f64; 11] = state.try_into().map_err(|_| {
            Error::argument("state", format!("{n} entries"), "must have 11 entries")
        })?;
        state[4] = self.solve_pitch(state[3], state[5], state[4])?;
        Ok(())
    }

    fn energy(&self, state: &[f64]) -> Result<f64> {
        NonlinearWhipple::energy(self, &fixed_state(state)?)
    }

    fn system_lean(&self, state: &[f64]) -> f64 {
        // The Whipple model's row, φ + S_A δ / (m_T h_T), on the nonlinear roll
        // and steer.
        state[3] + self.lean_per_steer * state[5]
    }

    fn linearised(&self, speed: f64) -> Result<StateSpace> {
        NonlinearWhipple::linearised(self, speed)
    }
}

/// An 11-entry state from a slice, or an error naming its length.
fn fixed_state(state: &[f64]) -> Result<[f64; 11]> {
    state.try_into().map_err(|_| {
        Error::argument(
            "state",
            format!("{} entries", state.len()),
            "must have 11 entries (x, y, yaw, roll, pitch, steer, rear_wheel, front_wheel, roll_rate, steer_rate, rear_wheel_rate)",
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::{LinearModel, WhippleModel};
    use std::f64::consts::PI;

    /// The published table (tests/data), read without a JSON library: the number
    /// after `"key":`.
    const BASU: &str = include_str!("../../../../tests/data/basu_mandal_2007.json");

    fn basu(key: &str) -> f64 {
        let pattern = format!("\"{key}\":");
        let start = BASU.find(&pattern).expect("key in the table") + pattern.len();
        let rest = &BASU[start..];
        let end = rest.find([',', '}', '\n']).expect("end of the number");
        rest[..end].trim().parse().expect("a number")
    }

    fn close(actual: f64, expected: f64, relative: f64, what: &str) {
        assert!(
            (actual - expected).abs() <= relative * expected.abs().max(1e-3),
            "{what}: {actual} vs {expected}"
        );
    }

    /// Basu-Mandal et al. (2007), Table 1, converted to bikerider's coordinates
    /// (tests/data/basu_mandal_2007.json, "conversion").
    fn basu_state() -> [f64; 11] {
        let mut state = [0.0; 11];
        state[2] = -basu("theta");
        state[3] = PI / 2.0 - basu("psi");
        state[4] = PI - basu("phi");
        state[5] = -basu("psif");
        state[6] = -basu("betar");
        state[7] = -basu("betaf");
        state[8] = -basu("psid");
        state[9] = -basu("psifd");
        state[10] = -basu("betard");
        state
    }

    #[test]
    fn basu_mandal_table_one_accelerations_to_ten_digits() {
        let bike = NonlinearWhipple::new(WhippleParameters::benchmark(), SpeedMode::Free)
            .expect("benchmark");
        let state = basu_state();
        let e = bike.evaluate(&state, &[0.0; 4]).expect("evaluation");
        // The table's pitch and dependent rates follow from its roll, steer and rates.
        close(e.pitch, PI - basu("phi"), 1e-11, "pitch");
        close(e.derivative[2], -basu("thetad"), 1e-11, "yaw rate");
        close(e.derivative[4], -basu("phid"), 1e-10, "pitch rate");
        close(e.derivative[7], -basu("betafd"), 1e-11, "front wheel rate");
        let udot = bike
            .coordinate_accelerations(&state, &[0.0; 4])
            .expect("accelerations");
        close(udot[2], -basu("thetadd"), 1e-10, "yaw acceleration");
        close(udot[3], -basu("psidd"), 1e-10, "roll acceleration");
        close(udot[4], -basu("phidd"), 1e-10, "pitch acceleration");
        close(udot[5], -basu("psifdd"), 1e-10, "steer acceleration");
        close(udot[6], -basu("betardd"), 1e-10, "rear wheel acceleration");
        close(udot[7], -basu("betafdd"), 1e-10, "front wheel acceleration");
        // The rear wheel's centre: the rear contact plus rR sin(roll) along the yaw
        // frame's y and rR cos(roll) up; Basu-Mandal's x points backwards.
        let r = bike.parameters().r_r;
        let (yaw, roll) = (state[2], state[3]);
        let (yaw_rate, roll_rate) = (e.derivative[2], e.derivative[3]);
        let (yaw_acc, roll_acc) = (udot[2], udot[3]);
        let (s_roll, c_roll, s_yaw, c_yaw) = (roll.sin(), roll.cos(), yaw.sin(), yaw.cos());
        let roll_sin_acc = -s_roll * roll_rate.powi(2) + c_roll * roll_acc;
        let d2_sin_sin = roll_sin_acc * s_yaw
            + 2.0 * c_roll * roll_rate * c_yaw * yaw_rate
            + s_roll * (-s_yaw * yaw_rate.powi(2) + c_yaw * yaw_acc);
        let d2_sin_cos = roll_sin_acc * c_yaw - 2.0 * c_roll * roll_rate * s_yaw * yaw_rate
            + s_roll * (-c_yaw * yaw_rate.powi(2) - s_yaw * yaw_acc);
        let centre_x = udot[0] - r * d2_sin_sin;
        let centre_y = udot[1] + r * d2_sin_cos;
        let centre_z = r * (-c_roll * roll_rate.powi(2) - s_roll * roll_acc);
        close(-centre_x, basu("xdd"), 1e-10, "x acceleration");
        close(centre_y, basu("ydd"), 1e-10, "y acceleration");
        close(centre_z, basu("zdd"), 1e-10, "z acceleration");
    }

    /// The equations as first written, kept to check the structured evaluation
    /// against: pitch by Newton's method to a step below 1e-15 rad, nalgebra's LU
    /// of the constraints' dependent columns and the dense products Cᵀ M C and
    /// Cᵀ (f − M d). (The generated equations at yaw zero and the rotation by the
    /// yaw are shared; tests/test_nonlinear_whipple.py checks them against the
    /// NumPy reference's at any yaw.)
    fn dense_evaluate(bike: &NonlinearWhipple, state: &[f64; 11], inputs: &[f64; 4]) -> [f64; 12] {
        use nalgebra::{SMatrix, Vector2};
        let k = &bike.constants;
        let mut q = [0.0; 8];
        q.copy_from_slice(&state[..8]);
        for _ in 0..PITCH_ITERATIONS {
            let [h, dh] = gen::height(k, &gen::Angles::new(&q), &q);
            q[4] -= h / dh;
            if (h / dh).abs() <= 1e-15 {
                break;
            }
        }
        let angles = gen::Angles::new(&q);
        let a = gen::constraint(k, &angles, &q);
        let a_dep = SMatrix::<f64, 5, 5>::from_fn(|r, k| a[r][DEPENDENT[k]]);
        let a_ind = SMatrix::<f64, 5, 3>::from_fn(|r, k| a[r][INDEPENDENT[k]]);
        let lu = a_dep.lu();
        let u_ind = SMatrix::<f64, 3, 1>::new(state[8], state[9], state[10]);
        let c_dep = lu.solve(&(-a_ind)).expect("regular");
        let u_dep = lu.solve(&(-a_ind * u_ind)).expect("regular");
        let mut u = [0.0; 8];
        let mut c = SMatrix::<f64, 8, 3>::zeros();
        for (k, &i) in INDEPENDENT.iter().enumerate() {
            u[i] = u_ind[k];
            c[(i, k)] = 1.0;
        }
        for (k, &i) in DEPENDENT.iter().enumerate() {
            u[i] = u_dep[k];
            c.set_row(i, &c_dep.row(k));
        }
        let mut forces = *inputs;
        forces[2] = 0.0;
        let b = gen::bias(k, &angles, &q, &u);
        let d_dep = lu
            .solve(&SMatrix::<f64, 5, 1>::from_fn(|r, _| -b[r]))
            .expect("regular");
        let mut d = SMatrix::<f64, 8, 1>::zeros();
        for (k, &i) in DEPENDENT.iter().enumerate() {
            d[i] = d_dep[k];
        }
        let mass = gen::mass(k, &angles, &q);
        let m = SMatrix::<f64, 8, 8>::from_fn(|r, c| mass[r][c]);
        let f = SMatrix::<f64, 8, 1>::from_row_slice(&gen::forcing(k, &angles, &q, &u, &forces));
        let reduced = c.transpose() * m * c;
        let rhs = c.transpose() * (f - m * d);
        let m2 = reduced.fixed_view::<2, 2>(0, 0).into_owned();
        let solved = m2
            .lu()
            .solve(&Vector2::new(rhs[0], rhs[1]))
            .expect("regular");
        let torque = rhs[2] - reduced[(2, 0)] * solved[0] - reduced[(2, 1)] * solved[1];
        let mut out = [0.0; 12];
        out[..8].copy_from_slice(&from_yaw_frame(q[2], u));
        out[8] = solved[0];
        out[9] = solved[1];
        out[10] = q[4];
        out[11] = torque;
        out
    }

    #[test]
    fn the_structured_evaluation_equals_the_dense_one() {
        // Deterministic pseudo-random leaned, steered, turning states with the
        // pitch 1e-6 rad off the contact (as an integrator's stages give it).
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut uniform = |lo: f64, hi: f64| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            lo + (hi - lo) * (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst: f64 = 0.0;
        for p in parameter_sets() {
            let bike = NonlinearWhipple::new(p, SpeedMode::Held).expect("valid");
            for _ in 0..50 {
                let mut state = bike.upright_state(uniform(0.5, 10.0));
                state[0] = uniform(-10.0, 10.0);
                state[1] = uniform(-10.0, 10.0);
                state[2] = uniform(-PI, PI);
                state[3] = uniform(-1.0, 1.0);
                state[5] = uniform(-1.0, 1.0);
                state[6] = uniform(-PI, PI);
                state[7] = uniform(-PI, PI);
                state[8] = uniform(-2.0, 2.0);
                state[9] = uniform(-2.0, 2.0);
                state[4] = bike.solve_pitch(state[3], state[5], 0.0).expect("pitch")
                    + uniform(-1e-6, 1e-6);
                let inputs = [
                    uniform(-5.0, 5.0),
                    uniform(-5.0, 5.0),
                    uniform(-5.0, 5.0),
                    uniform(-50.0, 50.0),
                ];
                let e = bike.evaluate(&state, &inputs).expect("evaluation");
                let dense = dense_evaluate(&bike, &state, &inputs);
                let mut structured = [0.0; 12];
                structured[..10].copy_from_slice(&e.derivative[..10]);
                structured[10] = e.pitch;
                structured[11] = e.drive_torque;
                assert_eq!(e.derivative[10], 0.0);
                let scale = dense.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
                for (k, (a, b)) in structured.iter().zip(&dense).enumerate() {
                    let error = (a - b).abs() / scale;
                    worst = worst.max(error);
                    assert!(error <= 1e-12, "entry {k}: {a} vs {b} at {state:?}");
                }
            }
        }
        println!("largest difference from the dense evaluation {worst:e} of the largest entry");
    }

    #[test]
    fn the_constraints_solve_by_blocks_or_whole() {
        // The generated constraints at yaw zero take the block elimination; a
        // matrix without the identity block the whole LU. Both solve A_dep x = b.
        let bike = NonlinearWhipple::benchmark();
        let mut q = [0.0; 8];
        q[3] = 0.4;
        q[5] = -0.3;
        q[4] = bike.solve_pitch(q[3], q[5], 0.0).expect("pitch");
        let generated = gen::constraint(&bike.constants, &gen::Angles::new(&q), &q);
        let mut other = generated;
        other[0][0] = 0.7;
        other[1][0] = 0.2;
        for (a, block) in [(generated, true), (other, false)] {
            let constraints = Constraints::new(&a).expect("regular");
            assert_eq!(
                matches!(constraints.dependent, DependentSolve::Block { .. }),
                block
            );
            let x = [0.3, -1.2, 0.8, 0.05, -2.0];
            let rhs: [f64; 5] =
                std::array::from_fn(|r| (0..5).map(|k| a[r][DEPENDENT[k]] * x[k]).sum());
            let solved = constraints.solve(&rhs);
            for k in 0..5 {
                assert!((solved[k] - x[k]).abs() < 1e-13, "{solved:?} vs {x:?}");
            }
        }
    }

    #[test]
    fn the_three_by_three_inverse() {
        let m = [[2.0, -1.0, 0.5], [0.0, 3.0, 1.0], [4.0, 1.0, -2.0]];
        let inverse = inverse3(&m).expect("regular");
        for (r, row) in m.iter().enumerate() {
            for c in 0..3 {
                let product: f64 = row.iter().zip(&inverse).map(|(a, i)| a * i[c]).sum();
                let identity = if r == c { 1.0 } else { 0.0 };
                assert!((product - identity).abs() < 1e-15, "{r} {c}: {product}");
            }
        }
        assert!(inverse3(&[[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]]).is_none());
    }

    #[test]
    fn the_small_lu_solves_with_pivoting() {
        // A zero leading entry needs the row exchange.
        let a = [[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]];
        let x = [1.0, -2.0, 0.5];
        let rhs: [f64; 3] = std::array::from_fn(|r| (0..3).map(|c| a[r][c] * x[c]).sum());
        let solved = Lu::new(a).expect("regular").solve(&rhs);
        for k in 0..3 {
            assert!((solved[k] - x[k]).abs() < 1e-15, "{solved:?}");
        }
        assert!(Lu::new([[1.0, 2.0], [2.0, 4.0]]).is_none());
        assert!(Lu::new([[f64::NAN, 0.0], [0.0, 1.0]]).is_none());
    }

    #[test]
    fn newton_for_pitch_stops_at_the_converged_pitch() {
        // From guesses up to 0.1 rad off, the pitch equals the one iterated until
        // the step is below 1e-16 rad, and the front contact is on the ground.
        let bike = NonlinearWhipple::benchmark();
        for (roll, steer) in [(0.0, 0.0), (0.3, 0.1), (-0.9, 0.8), (1.2, -0.5)] {
            let mut q = [0.0; 8];
            q[3] = roll;
            q[5] = steer;
            for _ in 0..60 {
                let [h, dh] = gen::height(&bike.constants, &gen::Angles::new(&q), &q);
                q[4] -= h / dh;
            }
            for offset in [0.0, 1e-12, -1e-9, 1e-6, -1e-4, 1e-2, -0.1] {
                let pitch = bike.solve_pitch(roll, steer, q[4] + offset).expect("pitch");
                assert!(
                    (pitch - q[4]).abs() <= 1e-15,
                    "{pitch} vs {} from {offset}",
                    q[4]
                );
                let mut on = q;
                on[4] = pitch;
                assert!(bike.contact_height(&on).abs() <= PITCH_HEIGHT_TOLERANCE);
            }
        }
    }

    /// Benchmark parameters and deterministic variations of them (each value scaled
    /// by a factor in [0.8, 1.2) from a fixed sequence), all valid.
    fn parameter_sets() -> Vec<WhippleParameters> {
        let mut sets = vec![WhippleParameters::benchmark()];
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        for _ in 0..4 {
            let mut values = WhippleParameters::benchmark().to_array();
            for value in values.iter_mut() {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                *value *= 0.8 + 0.4 * (seed >> 11) as f64 / (1u64 << 53) as f64;
            }
            let p = WhippleParameters::from_array(values);
            if p.validate().is_ok() {
                sets.push(p);
            }
        }
        assert!(sets.len() >= 4, "too few valid variations");
        sets
    }

    #[test]
    fn linearisation_equals_the_whipple_state_space() {
        let mut worst: f64 = 0.0;
        for p in parameter_sets() {
            let bike = NonlinearWhipple::new(p, SpeedMode::Free).expect("valid");
            let linear = WhippleModel::new(p).expect("valid");
            for speed in [0.5, 2.0, 4.0, 6.5, 10.0] {
                let nl = bike.linearised(speed).expect("linearised");
                let lin = linear.state_space(speed).expect("state space");
                for (what, a, b) in [("A", &nl.a, &lin.a), ("B", &nl.b, &lin.b)] {
                    let scale = b.amax();
                    let error = (a - b).amax();
                    worst = worst.max(error / scale);
                    assert!(
                        error <= 1e-9 * scale,
                        "{what} at {speed} m/s: error {error:e} of {scale} ({p:?})"
                    );
                }
            }
        }
        println!("largest relative error of the linearisation {worst:e}");
    }

    #[test]
    fn torque_free_energy_is_conserved_and_the_contact_kept() {
        let bike = NonlinearWhipple::new(WhippleParameters::benchmark(), SpeedMode::Free)
            .expect("benchmark");
        let mut state = bike.upright_state(5.0);
        state[3] = 0.2;
        state[4] = bike.solve_pitch(0.2, 0.0, 0.0).expect("pitch");
        let energy0 = bike.energy(&state).expect("energy");
        let f = |s: &[f64; 11]| bike.evaluate(s, &[0.0; 4]).expect("evaluation").derivative;
        let add = |s: &[f64; 11], k: &[f64; 11], h: f64| -> [f64; 11] {
            std::array::from_fn(|i| s[i] + h * k[i])
        };
        let dt = 1e-3;
        let mut worst_energy: f64 = 0.0;
        let mut worst_height: f64 = 0.0;
        for _ in 0..10_000 {
            let k1 = f(&state);
            let k2 = f(&add(&state, &k1, dt / 2.0));
            let k3 = f(&add(&state, &k2, dt / 2.0));
            let k4 = f(&add(&state, &k3, dt));
            state = std::array::from_fn(|i| {
                state[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
            // The integrated pitch, not re-solved: the drift from the constraint.
            let mut q = [0.0; 8];
            q.copy_from_slice(&state[..8]);
            worst_height = worst_height.max(bike.contact_height(&q).abs());
            let energy = bike.energy(&state).expect("energy");
            worst_energy = worst_energy.max(((energy - energy0) / energy0).abs());
        }
        println!("relative energy drift {worst_energy:e}, front contact height {worst_height:e} m");
        assert!(
            worst_energy < 1e-9,
            "relative energy drift {worst_energy:e}"
        );
        assert!(
            worst_height < 1e-10,
            "front contact height {worst_height:e} m"
        );
        // The motion did something: the roll is no longer 0.2.
        assert!((state[3] - 0.2).abs() > 0.01, "roll {}", state[3]);
    }

    #[test]
    fn held_speed_keeps_the_rear_wheel_rate_with_a_drive_torque() {
        let bike = NonlinearWhipple::benchmark();
        let mut state = bike.upright_state(4.0);
        state[3] = 0.3;
        state[5] = 0.1;
        state[8] = 0.5;
        let e = bike
            .evaluate(&state, &[0.0, 1.0, 123.0, 5.0])
            .expect("held");
        assert_eq!(e.derivative[10], 0.0);
        // The same torque applied with the speed free gives zero rear wheel
        // acceleration and the same roll and steer accelerations.
        let free = NonlinearWhipple::new(*bike.parameters(), SpeedMode::Free).expect("free");
        let f = free
            .evaluate(&state, &[0.0, 1.0, e.drive_torque, 5.0])
            .expect("free");
        assert!(f.derivative[10].abs() < 1e-10, "{}", f.derivative[10]);
        for i in [8, 9] {
            close(f.derivative[i], e.derivative[i], 1e-10, "acceleration");
        }
        // Upright straight running needs no drive torque.
        let upright = bike
            .evaluate(&bike.upright_state(4.0), &[0.0; 4])
            .expect("upright");
        assert!(upright.drive_torque.abs() < 1e-12);
        assert!(upright.derivative[8..].iter().all(|a| a.abs() < 1e-12));
    }

    #[test]
    fn bad_input_is_an_error() {
        let bike = NonlinearWhipple::benchmark();
        let mut state = bike.upright_state(4.0);
        state[9] = f64::NAN;
        let message = bike.evaluate(&state, &[0.0; 4]).unwrap_err().to_string();
        assert!(message.contains("steer_rate"), "{message}");
        // Lying on the ground: no pitch puts the front wheel on it with the frame
        // upright-ish.
        let mut state = bike.upright_state(4.0);
        state[3] = 1.9;
        state[5] = 1.4;
        let error = bike.evaluate(&state, &[0.0; 4]).unwrap_err();
        assert!(matches!(error, Error::Numerical(_)), "{error}");
        let mut p = WhippleParameters::benchmark();
        p.r_f = 0.0;
        p.i_fyy = 0.0;
        let message = NonlinearWhipple::new(p, SpeedMode::Held)
            .unwrap_err()
            .to_string();
        assert!(message.contains("rF"), "{message}");
        assert!(SpeedMode::from_name("fast").is_err());
        // A state off the contact constraint is named by its pitch.
        // (Rolled with the steer straight, the frame keeps pitch 0; steered, not.)
        let mut state = bike.upright_state(4.0);
        state[3] = 0.3;
        state[5] = 0.3;
        let message = bike.check_state(&state).unwrap_err().to_string();
        assert!(message.starts_with("pitch = 0:"), "{message}");
        state[4] = bike.solve_pitch(0.3, 0.3, 0.0).expect("pitch");
        assert!(state[4] != 0.0);
        bike.check_state(&state).expect("on the ground");
    }
}
