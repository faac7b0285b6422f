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
//!    five contact constraints A(q) u = 0;
//! 3. Kane's equations over all eight rates, M u' = f + Aᵀλ, projected onto the
//!    independent rates with u = C u_i, u' = C u_i' + d (A d = −b), which removes
//!    the contact forces λ: (Cᵀ M C) u_i' = Cᵀ (f − M d);
//! 4. held speed: the rear wheel's rate is constant and the drive torque is the
//!    unknown of the third equation (the drive torque's generalised force is −1 per
//!    N m on the rear wheel's rate and nothing else, so it enters that equation
//!    only); free speed: the drive torque is the input's.

use super::constrained::{self, Layout};
use super::generated as gen;
use super::plant::NonlinearPlant;
use crate::error::{Error, Result};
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

/// The independent rates (roll, steer, rear wheel) and the dependent ones (x, y,
/// yaw, pitch, front wheel), by position among the eight.
const LAYOUT: Layout<3> = Layout {
    independent: [3, 5, 6],
    dependent: [0, 1, 2, 4, 7],
};
/// A state given from outside may leave the front contact this far from the
/// ground [m] (a pitch rounded to about 1e-10 rad).
pub const STATE_HEIGHT_TOLERANCE: f64 = 1e-9;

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
}

impl NonlinearWhipple {
    /// The bicycle from validated benchmark parameters; wheel radii must be
    /// positive (a wheel of radius zero cannot roll).
    pub fn new(parameters: WhippleParameters, speed: SpeedMode) -> Result<Self> {
        parameters.validate()?;
        constrained::require_rolling_wheels(&parameters)?;
        let lean_per_steer = WhippleModel::new(parameters)?.system_lean_row()[1];
        Ok(Self {
            parameters,
            speed,
            lean_per_steer,
        })
    }

    /// The benchmark bicycle of Meijaard et al. (2007) with the speed held.
    pub fn benchmark() -> Self {
        let parameters = WhippleParameters::benchmark();
        Self {
            parameters,
            speed: SpeedMode::Held,
            lean_per_steer: WhippleModel::benchmark().system_lean_row()[1],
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
        gen::height(&self.parameters, q)[0]
    }

    /// The pitch [rad] at which the front wheel touches the ground at `roll` and
    /// `steer`, by Newton's method from `guess`.
    pub fn solve_pitch(&self, roll: f64, steer: f64, guess: f64) -> Result<f64> {
        let mut q = [0.0; 8];
        q[3] = roll;
        q[5] = steer;
        let height = |pitch: f64| {
            let mut q = q;
            q[4] = pitch;
            gen::height(&self.parameters, &q)
        };
        constrained::solve_pitch(height, roll, steer, guess)
    }

    /// Checks a state given from outside (an initial state): every entry finite and
    /// the front wheel on the ground at the state's own pitch, within
    /// [`STATE_HEIGHT_TOLERANCE`]; the error names the pitch that would satisfy it.
    pub fn check_state(&self, state: &[f64; 11]) -> Result<()> {
        constrained::require_finite(&NONLINEAR_STATE_NAMES, state)?;
        let mut q = [0.0; 8];
        q.copy_from_slice(&state[..8]);
        let height = self.contact_height(&q);
        if height.abs() > STATE_HEIGHT_TOLERANCE {
            let solved = self.solve_pitch(q[3], q[5], q[4]);
            return Err(constrained::contact_error(height, q[4], solved));
        }
        Ok(())
    }

    /// All eight coordinate rates at coordinates `q` (on the constraint) from the
    /// independent ones `[roll_rate, steer_rate, rear_wheel_rate]`.
    pub fn rates(&self, q: &[f64; 8], independent: &[f64; 3]) -> Result<[f64; 8]> {
        LAYOUT.rates(&gen::constraint(&self.parameters, q), independent)
    }

    /// The state's coordinates with pitch solved, and all eight rates.
    fn configuration(&self, state: &[f64; 11]) -> Result<([f64; 8], [f64; 8])> {
        constrained::require_finite(&NONLINEAR_STATE_NAMES, state)?;
        let mut q = [0.0; 8];
        q.copy_from_slice(&state[..8]);
        q[4] = self.solve_pitch(q[3], q[5], q[4])?;
        let u = self.rates(&q, &[state[8], state[9], state[10]])?;
        Ok((q, u))
    }

    /// The equations of motion at `state` under `inputs` (see the module doc).
    pub fn evaluate(&self, state: &[f64; 11], inputs: &[f64; 4]) -> Result<Evaluation> {
        constrained::require_finite(&NONLINEAR_INPUT_NAMES, inputs)?;
        let p = &self.parameters;
        let (q, u) = self.configuration(state)?;
        let mut forces = *inputs;
        if self.speed == SpeedMode::Held {
            forces[2] = 0.0;
        }
        let projected = LAYOUT.project(
            &gen::constraint(p, &q),
            &gen::bias(p, &q, &u),
            &gen::mass(p, &q),
            &gen::forcing(p, &q, &u, &forces),
            self.speed,
            inputs[2],
        )?;
        let mut derivative = [0.0; 11];
        derivative[..8].copy_from_slice(&u);
        derivative[8..].copy_from_slice(&projected.accelerations);
        if derivative.iter().any(|v| !v.is_finite()) || !projected.drive_torque.is_finite() {
            return Err(Error::Numerical(format!(
                "the nonlinear bicycle's equations gave a non-finite result at {state:?}"
            )));
        }
        Ok(Evaluation {
            derivative,
            pitch: q[4],
            drive_torque: projected.drive_torque,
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
        let p = &self.parameters;
        let mut q = [0.0; 8];
        q.copy_from_slice(&state[..8]);
        q[4] = evaluation.pitch;
        let mut u = [0.0; 8];
        u.copy_from_slice(&evaluation.derivative[..8]);
        let independent = [
            evaluation.derivative[8],
            evaluation.derivative[9],
            evaluation.derivative[10],
        ];
        LAYOUT.accelerations(&gen::constraint(p, &q), &gen::bias(p, &q, &u), &independent)
    }

    /// Total mechanical energy of `state` [J]: kinetic plus gravitational, the
    /// ground at zero (pitch and dependent rates solved first).
    pub fn energy(&self, state: &[f64; 11]) -> Result<f64> {
        let (q, u) = self.configuration(state)?;
        Ok(gen::energy(&self.parameters, &q, &u)[0])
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
        constrained::central_differences(4, 2, &|x, torques| {
            let mut state = base;
            for (k, &i) in INDEX.iter().enumerate() {
                state[i] = x[k];
            }
            let e = held.evaluate(&state, &[torques[0], torques[1], 0.0, 0.0])?;
            Ok(INDEX.iter().map(|&i| e.derivative[i]).collect())
        })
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
        let inputs = constrained::fixed("inputs", inputs, &NONLINEAR_INPUT_NAMES)?;
        let e = self.evaluate(&fixed_state(state)?, &inputs)?;
        derivative.copy_from_slice(&e.derivative);
        Ok(e.drive_torque)
    }

    fn project(&self, state: &mut [f64]) -> Result<()> {
        let [_, _, _, roll, pitch, steer, ..] = fixed_state(state)?;
        state[4] = self.solve_pitch(roll, steer, pitch)?;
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
    constrained::fixed("state", state, &NONLINEAR_STATE_NAMES)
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
