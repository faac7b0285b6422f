//! The nonlinear extended plant: the Carvallo–Whipple bicycle at any lean with the
//! rider's upper torso as an inverted pendulum hinged on the rear frame (the
//! linear [`ExtendedModel`]'s bodies and hinge, without linearising). Five rigid
//! bodies: rear wheel, rear frame (bicycle and the rider's lower body, without the
//! torso), torso, front frame, front wheel; knife-edge wheels rolling without slip
//! on flat level ground; the rear frame's 25 benchmark parameters plus g and the
//! torso's [`TorsoParameters`].
//!
//! The torso turns relative to the rear frame about an axis parallel to the rear
//! frame's x axis, `hinge_height` above the ground in the upright reference
//! configuration, below the torso's mass centre; the hinge has the torso's linear
//! spring (`stiffness`) and damper (`damping`). Its pitch inertia is Ixx + Izz, as
//! [`merge_torso`] counts it, so that the torso locked is the merged rear body.
//!
//! State, 13 entries ([`EXTENDED_STATE_NAMES`]): the nine coordinates `[x, y, yaw,
//! roll, pitch, steer, lean, rear_wheel, front_wheel]` and the four independent
//! rates `[roll_rate, steer_rate, lean_rate, rear_wheel_rate]` [m, rad, rad/s]; lean
//! is the torso's relative to the rear frame, positive to the right, as in
//! [`ExtendedModel`]; the rest as in [`super::NonlinearWhipple`].
//!
//! Inputs, 5 entries ([`EXTENDED_INPUT_NAMES`]): roll torque on the rear frame
//! (about the yaw frame's x, reacted by the ground) [N m]; steer torque on the
//! front frame about the steer axis, reacted on the torso (the hands on the
//! handlebar, [`ExtendedModel`]'s default) [N m]; lean torque on the torso about
//! the hinge, reacted on the rear frame [N m]; drive torque on the rear wheel,
//! reacted on the rear frame, positive forward [N m]; a horizontal lateral force
//! along the yaw frame's y at the seat (the hinge's point on the rear frame's
//! plane, where the linear detailed model applies its lateral force) [N].
//!
//! One evaluation is the Whipple plant's (pitch by Newton's method, the dependent
//! rates from the constraints, the equations projected onto the independent rates,
//! speed held or free: [`super::constrained`]) on the generated equations of
//! `derivation/derive_nonlinear.py`.

use super::constrained::{self, Layout};
use super::generated_extended as gen;
use super::plant::NonlinearPlant;
use super::whipple::{Evaluation, SpeedMode, STATE_HEIGHT_TOLERANCE};
use crate::error::{Error, Result};
use crate::models::torso::{merge_torso, TorsoParameters};
use crate::models::{ExtendedModel, LinearModel, StateSpace};
use crate::params::WhippleParameters;

/// State names of [`NonlinearExtended`], in state order.
pub const EXTENDED_STATE_NAMES: [&str; 13] = [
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

/// Input names of [`NonlinearExtended`], in input order.
pub const EXTENDED_INPUT_NAMES: [&str; 5] = [
    "roll_torque",
    "steer_torque",
    "lean_torque",
    "drive_torque",
    "lateral_force",
];

/// The independent rates (roll, steer, lean, rear wheel) and the dependent ones (x,
/// y, yaw, pitch, front wheel), by position among the nine.
const LAYOUT: Layout<4> = Layout {
    independent: [3, 5, 6, 7],
    dependent: [0, 1, 2, 4, 8],
};
/// The drive torque's position among the inputs.
const DRIVE: usize = 3;

/// The nonlinear extended plant (see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct NonlinearExtended {
    rear_frame: WhippleParameters,
    torso: TorsoParameters,
    speed: SpeedMode,
    /// [`ExtendedModel`]'s system-lean row's coefficients of roll, lean and steer.
    lean_row: [f64; 3],
    /// The equations' parameter-only subexpressions, computed once.
    constants: gen::Constants,
}

impl NonlinearExtended {
    /// The plant from the rear frame (the Whipple parameters whose rear body is the
    /// rear frame *without* the torso) and the torso, both validated as
    /// [`ExtendedModel::new`] validates them; both wheel radii must be positive.
    pub fn new(
        rear_frame: WhippleParameters,
        torso: TorsoParameters,
        speed: SpeedMode,
    ) -> Result<Self> {
        rear_frame.validate()?;
        constrained::require_rolling_wheels(&rear_frame)?;
        let row = ExtendedModel::new(rear_frame, torso)?.system_lean_row();
        Ok(Self {
            rear_frame,
            torso,
            speed,
            lean_row: [row[0], row[1], row[2]],
            constants: gen::Constants::new(&rear_frame, &torso),
        })
    }

    /// The rear frame's parameters (the rear body without the torso).
    pub fn rear_frame(&self) -> &WhippleParameters {
        &self.rear_frame
    }

    /// The torso's parameters.
    pub fn torso(&self) -> &TorsoParameters {
        &self.torso
    }

    /// The front contact's height above the ground [m] (positive down) for the
    /// coordinates `q` (9 entries); zero where the constraint holds.
    pub fn contact_height(&self, q: &[f64; 9]) -> f64 {
        gen::height(&self.constants, &gen::Angles::new(q), q)[0]
    }

    /// The pitch [rad] at which the front wheel touches the ground at `roll` and
    /// `steer`, by Newton's method from `guess` (the torso does not enter).
    pub fn solve_pitch(&self, roll: f64, steer: f64, guess: f64) -> Result<f64> {
        let mut q = [0.0; 9];
        q[3] = roll;
        q[5] = steer;
        let angles = gen::Angles::new(&q);
        let height = |pitch: f64| {
            let mut q = q;
            q[4] = pitch;
            let mut angles = angles;
            angles.set(4, pitch);
            gen::height(&self.constants, &angles, &q)
        };
        constrained::solve_pitch(height, roll, steer, guess)
    }

    /// Checks a state given from outside: every entry finite and the front wheel
    /// on the ground at the state's own pitch, within [`STATE_HEIGHT_TOLERANCE`];
    /// the error names the pitch that would satisfy it.
    pub fn check_state(&self, state: &[f64; 13]) -> Result<()> {
        constrained::require_finite(&EXTENDED_STATE_NAMES, state)?;
        let q = coordinates(state);
        let height = self.contact_height(&q);
        if height.abs() > STATE_HEIGHT_TOLERANCE {
            let solved = self.solve_pitch(q[3], q[5], q[4]);
            return Err(constrained::contact_error(height, q[4], solved));
        }
        Ok(())
    }

    /// The state's coordinates with pitch solved, and all nine rates.
    fn configuration(&self, state: &[f64; 13]) -> Result<([f64; 9], [f64; 9])> {
        constrained::require_finite(&EXTENDED_STATE_NAMES, state)?;
        let mut q = coordinates(state);
        q[4] = self.solve_pitch(q[3], q[5], q[4])?;
        let a = gen::constraint(&self.constants, &gen::Angles::new(&q), &q);
        let u = LAYOUT.rates(&a, &[state[9], state[10], state[11], state[12]])?;
        Ok((q, u))
    }

    /// The equations of motion at `state` under `inputs`: the state's derivative,
    /// the solved pitch and the drive torque (computed when held).
    pub fn evaluate(&self, state: &[f64; 13], inputs: &[f64; 5]) -> Result<Evaluation<13>> {
        constrained::require_finite(&EXTENDED_INPUT_NAMES, inputs)?;
        let k = &self.constants;
        let (q, u) = self.configuration(state)?;
        let a = gen::Angles::new(&q);
        let mut forces = *inputs;
        if self.speed == SpeedMode::Held {
            forces[DRIVE] = 0.0;
        }
        let projected = LAYOUT.project(
            &gen::constraint(k, &a, &q),
            &gen::bias(k, &a, &q, &u),
            &gen::mass(k, &a, &q),
            &gen::forcing(k, &a, &q, &u, &forces),
            self.speed,
            inputs[DRIVE],
        )?;
        let mut derivative = [0.0; 13];
        derivative[..9].copy_from_slice(&u);
        derivative[9..].copy_from_slice(&projected.accelerations);
        if derivative.iter().any(|v| !v.is_finite()) || !projected.drive_torque.is_finite() {
            return Err(Error::Numerical(format!(
                "the nonlinear extended plant's equations gave a non-finite result at {state:?}"
            )));
        }
        Ok(Evaluation {
            derivative,
            pitch: q[4],
            drive_torque: projected.drive_torque,
        })
    }

    /// All nine coordinates' second derivatives at `state`.
    pub fn coordinate_accelerations(
        &self,
        state: &[f64; 13],
        inputs: &[f64; 5],
    ) -> Result<[f64; 9]> {
        let e = self.evaluate(state, inputs)?;
        let k = &self.constants;
        let mut q = coordinates(state);
        q[4] = e.pitch;
        let mut u = [0.0; 9];
        u.copy_from_slice(&e.derivative[..9]);
        let independent = [
            e.derivative[9],
            e.derivative[10],
            e.derivative[11],
            e.derivative[12],
        ];
        let a = gen::Angles::new(&q);
        LAYOUT.accelerations(
            &gen::constraint(k, &a, &q),
            &gen::bias(k, &a, &q, &u),
            &independent,
        )
    }

    /// Total mechanical energy of `state` [J]: kinetic, gravitational (the ground
    /// at zero) and the hinge spring's (pitch and dependent rates solved first).
    pub fn energy(&self, state: &[f64; 13]) -> Result<f64> {
        let (q, u) = self.configuration(state)?;
        Ok(gen::energy(&self.constants, &gen::Angles::new(&q), &q, &u)[0])
    }

    /// Upright straight running at `speed` [m/s]: all zero but the rear wheel's
    /// rate, −speed/rR.
    pub fn upright_state(&self, speed: f64) -> [f64; 13] {
        let mut state = [0.0; 13];
        state[12] = -speed / self.rear_frame.r_r;
        state
    }

    /// The linearisation about upright straight running at `speed` [m/s] with the
    /// speed held, in the order of [`ExtendedModel`]'s state space: states [roll,
    /// lean, steer, roll rate, lean rate, steer rate], inputs [lean torque, steer
    /// torque]. Fourth-order central differences of [`Self::evaluate`].
    pub fn linearised(&self, speed: f64) -> Result<StateSpace> {
        crate::limits::check_speed_magnitude(speed)?;
        let held = Self {
            speed: SpeedMode::Held,
            ..self.clone()
        };
        let base = self.upright_state(speed);
        const INDEX: [usize; 6] = [3, 6, 5, 9, 11, 10];
        constrained::central_differences(6, 2, &|x, torques| {
            let mut state = base;
            for (k, &i) in INDEX.iter().enumerate() {
                state[i] = x[k];
            }
            let inputs = [0.0, torques[1], torques[0], 0.0, 0.0];
            let e = held.evaluate(&state, &inputs)?;
            Ok(INDEX.iter().map(|&i| e.derivative[i]).collect())
        })
    }
}

/// The nine coordinates of a state.
fn coordinates(state: &[f64; 13]) -> [f64; 9] {
    let mut q = [0.0; 9];
    q.copy_from_slice(&state[..9]);
    q
}

/// A 13-entry state from a slice, or an error naming its length.
fn fixed_state(state: &[f64]) -> Result<[f64; 13]> {
    constrained::fixed("state", state, &EXTENDED_STATE_NAMES)
}

impl NonlinearPlant for NonlinearExtended {
    fn name(&self) -> &'static str {
        "nonlinear_extended"
    }

    fn description(&self) -> &'static str {
        "nonlinear extended (any lean, torso hinged on the rear frame, knife-edge wheels)"
    }

    fn state_names(&self) -> &'static [&'static str] {
        &EXTENDED_STATE_NAMES
    }

    fn input_names(&self) -> &'static [&'static str] {
        &EXTENDED_INPUT_NAMES
    }

    fn speed_mode(&self) -> SpeedMode {
        self.speed
    }

    fn gravity(&self) -> f64 {
        self.rear_frame.g
    }

    fn whipple_reduction(&self) -> WhippleParameters {
        merge_torso(&self.rear_frame, &self.torso)
    }

    fn linear_model(&self) -> Result<Box<dyn LinearModel>> {
        Ok(Box::new(ExtendedModel::new(self.rear_frame, self.torso)?))
    }

    fn upright_state(&self, speed: f64) -> Vec<f64> {
        NonlinearExtended::upright_state(self, speed).to_vec()
    }

    fn check_state(&self, state: &[f64]) -> Result<()> {
        NonlinearExtended::check_state(self, &fixed_state(state)?)
    }

    fn derivative(&self, state: &[f64], inputs: &[f64], derivative: &mut [f64]) -> Result<f64> {
        let inputs = constrained::fixed("inputs", inputs, &EXTENDED_INPUT_NAMES)?;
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
        NonlinearExtended::energy(self, &fixed_state(state)?)
    }

    fn system_lean(&self, state: &[f64]) -> f64 {
        // ExtendedModel's row on the nonlinear roll, lean and steer.
        let [roll, lean, steer] = self.lean_row;
        roll * state[3] + lean * state[6] + steer * state[5]
    }

    fn linearised(&self, speed: f64) -> Result<StateSpace> {
        NonlinearExtended::linearised(self, speed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::nonlinear::NonlinearWhipple;
    use crate::models::torso::split_torso;

    fn benchmark_split(speed: SpeedMode) -> NonlinearExtended {
        let torso = TorsoParameters::default_rider();
        let rear = split_torso(&WhippleParameters::benchmark(), &torso).expect("split");
        NonlinearExtended::new(rear, torso, speed).expect("valid")
    }

    /// A leaned, steered, turning state at 4 m/s with the torso leaned and moving,
    /// its pitch on the contact.
    fn leaned_state(plant: &NonlinearExtended) -> [f64; 13] {
        let mut state = plant.upright_state(4.0);
        state[2] = 0.4;
        state[3] = 0.3;
        state[5] = 0.2;
        state[6] = -0.1;
        state[9] = 0.2;
        state[10] = -0.3;
        state[11] = 0.4;
        state[4] = plant.solve_pitch(0.3, 0.2, 0.0).expect("pitch");
        state
    }

    /// The nonlinear Whipple bicycle's state of the same bicycle with the torso
    /// locked (lean and its rate dropped).
    fn whipple_state(state: &[f64; 13]) -> [f64; 11] {
        let mut w = [0.0; 11];
        w[..6].copy_from_slice(&state[..6]);
        w[6..8].copy_from_slice(&state[7..9]);
        w[8] = state[9];
        w[9] = state[10];
        w[10] = state[12];
        w
    }

    /// The default split and deterministic variations of rear frame and torso
    /// (each value scaled by a factor in [0.8, 1.2) from a fixed sequence), all valid.
    fn plants() -> Vec<NonlinearExtended> {
        let mut plants = vec![benchmark_split(SpeedMode::Free)];
        let base = benchmark_split(SpeedMode::Free);
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut factor = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            0.8 + 0.4 * (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..6 {
            let rear =
                WhippleParameters::from_array(base.rear_frame.to_array().map(|v| v * factor()));
            let torso = TorsoParameters::from_array(base.torso.to_array().map(|v| v * factor()));
            if let Ok(plant) = NonlinearExtended::new(rear, torso, SpeedMode::Free) {
                plants.push(plant);
            }
        }
        assert!(plants.len() >= 4, "too few valid variations");
        plants
    }

    #[test]
    fn linearisation_equals_the_extended_state_space() {
        let mut worst: f64 = 0.0;
        for plant in plants() {
            let linear = ExtendedModel::new(plant.rear_frame, plant.torso).expect("valid");
            for speed in [0.5, 2.0, 4.0, 6.5, 10.0] {
                let nl = plant.linearised(speed).expect("linearised");
                let lin = linear.state_space(speed).expect("state space");
                for (what, a, b) in [("A", &nl.a, &lin.a), ("B", &nl.b, &lin.b)] {
                    let scale = b.amax();
                    let error = (a - b).amax();
                    worst = worst.max(error / scale);
                    assert!(
                        error <= 1e-9 * scale,
                        "{what} at {speed} m/s: error {error:e} of {scale}"
                    );
                }
            }
        }
        println!("largest relative error of the linearisation {worst:e}");
    }

    #[test]
    fn torque_free_undamped_energy_is_conserved_and_the_contact_kept() {
        let base = benchmark_split(SpeedMode::Free);
        let torso = TorsoParameters {
            damping: 0.0,
            ..*base.torso()
        };
        let plant =
            NonlinearExtended::new(*base.rear_frame(), torso, SpeedMode::Free).expect("valid");
        let mut state = plant.upright_state(5.0);
        state[3] = 0.2;
        state[4] = plant.solve_pitch(0.2, 0.0, 0.0).expect("pitch");
        let energy0 = plant.energy(&state).expect("energy");
        let f = |s: &[f64; 13]| plant.evaluate(s, &[0.0; 5]).expect("evaluation").derivative;
        let add = |s: &[f64; 13], k: &[f64; 13], h: f64| -> [f64; 13] {
            std::array::from_fn(|i| s[i] + h * k[i])
        };
        let dt = 1e-3;
        let (mut worst_energy, mut worst_height, mut largest_lean) = (0.0_f64, 0.0_f64, 0.0_f64);
        for _ in 0..10_000 {
            let k1 = f(&state);
            let k2 = f(&add(&state, &k1, dt / 2.0));
            let k3 = f(&add(&state, &k2, dt / 2.0));
            let k4 = f(&add(&state, &k3, dt));
            state = std::array::from_fn(|i| {
                state[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
            worst_height = worst_height.max(plant.contact_height(&coordinates(&state)).abs());
            let energy = plant.energy(&state).expect("energy");
            worst_energy = worst_energy.max(((energy - energy0) / energy0).abs());
            largest_lean = largest_lean.max(state[6].abs());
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
        // The torso took part: it leaned.
        assert!(largest_lean > 1e-3, "lean {largest_lean}");
    }

    #[test]
    fn torso_locked_by_its_constraint_torque_is_the_merged_whipple_bicycle() {
        // At lean 0 and lean rate 0, the lean torque that makes the lean
        // acceleration zero is the locked hinge's constraint torque: roll, steer and
        // the held drive torque are then the merged rigid rider's.
        let plant = benchmark_split(SpeedMode::Held);
        let whipple =
            NonlinearWhipple::new(plant.whipple_reduction(), SpeedMode::Held).expect("valid");
        let mut state = leaned_state(&plant);
        state[6] = 0.0;
        state[11] = 0.0;
        let lean_acc = |lean_torque: f64| {
            plant
                .evaluate(&state, &[0.5, 1.0, lean_torque, 0.0, 0.0])
                .expect("evaluation")
                .derivative[11]
        };
        // The lean acceleration is affine in the lean torque.
        let (a0, a1) = (lean_acc(0.0), lean_acc(1.0));
        let locking = -a0 / (a1 - a0);
        let e = plant
            .evaluate(&state, &[0.5, 1.0, locking, 0.0, 0.0])
            .expect("evaluation");
        assert!(e.derivative[11].abs() < 1e-10, "{}", e.derivative[11]);
        let w_state = whipple_state(&state);
        let w = whipple
            .evaluate(&w_state, &[0.5, 1.0, 0.0, 0.0])
            .expect("whipple");
        for (got, want, what) in [
            (e.derivative[9], w.derivative[8], "roll acceleration"),
            (e.derivative[10], w.derivative[9], "steer acceleration"),
            (e.drive_torque, w.drive_torque, "drive torque"),
            (e.derivative[2], w.derivative[2], "yaw rate"),
        ] {
            assert!(
                (got - want).abs() < 1e-9 * want.abs().max(1.0),
                "{what}: {got} vs {want}"
            );
        }
        // Every coordinate's acceleration, the dependent ones from the constraints.
        let udot = plant
            .coordinate_accelerations(&state, &[0.5, 1.0, locking, 0.0, 0.0])
            .expect("accelerations");
        let w_udot = whipple
            .coordinate_accelerations(&w_state, &[0.5, 1.0, 0.0, 0.0])
            .expect("whipple accelerations");
        assert!(udot[6].abs() < 1e-10, "lean acceleration {}", udot[6]);
        let others = [0, 1, 2, 3, 4, 5, 7, 8].map(|i| udot[i]);
        for (k, (got, want)) in others.iter().zip(w_udot).enumerate() {
            assert!(
                (got - want).abs() < 1e-9 * want.abs().max(1.0),
                "coordinate {k}: {got} vs {want}"
            );
        }
    }

    #[test]
    fn stiff_hinge_approaches_the_merged_whipple_bicycle() {
        // With the lean at its quasi-static deflection (lean acceleration zero at
        // zero lean rate), the deflection and the difference from the rigid rider
        // shrink as 1/stiffness.
        let base = benchmark_split(SpeedMode::Held);
        let whipple =
            NonlinearWhipple::new(base.whipple_reduction(), SpeedMode::Held).expect("valid");
        let mut state = leaned_state(&base);
        state[11] = 0.0;
        let w_state = whipple_state(&state);
        let inputs = [0.0, 1.0, 0.0, 0.0, 0.0];
        let w = whipple
            .evaluate(&w_state, &[0.0, 1.0, 0.0, 0.0])
            .expect("whipple");
        let mut previous = f64::INFINITY;
        for exponent in [4, 6, 8] {
            let torso = TorsoParameters {
                stiffness: 10f64.powi(exponent),
                ..*base.torso()
            };
            let plant =
                NonlinearExtended::new(*base.rear_frame(), torso, SpeedMode::Held).expect("valid");
            let lean_acc = |lean: f64| {
                let mut s = state;
                s[6] = lean;
                plant.evaluate(&s, &inputs).expect("evaluation").derivative[11]
            };
            // Secant iterations on the lean (nearly affine in it).
            let (mut x0, mut x1) = (0.0, 1e-6);
            for _ in 0..8 {
                let (f0, f1) = (lean_acc(x0), lean_acc(x1));
                if f1 == f0 {
                    break;
                }
                (x0, x1) = (x1, x1 - f1 * (x1 - x0) / (f1 - f0));
            }
            state[6] = x1;
            let e = plant.evaluate(&state, &inputs).expect("evaluation");
            let error = (e.derivative[9] - w.derivative[8])
                .abs()
                .max((e.derivative[10] - w.derivative[9]).abs());
            println!("stiffness 1e{exponent}: lean {x1:e} rad, acceleration difference {error:e}");
            assert!(
                error < previous / 50.0,
                "1e{exponent}: {error:e} !< {previous:e} / 50"
            );
            previous = error;
        }
        assert!(previous < 1e-5, "{previous:e}");
    }

    #[test]
    fn held_speed_keeps_the_rear_wheel_rate_with_a_drive_torque() {
        let plant = benchmark_split(SpeedMode::Held);
        let state = leaned_state(&plant);
        let inputs = [0.2, 1.0, -3.0, 123.0, 5.0];
        let e = plant.evaluate(&state, &inputs).expect("held");
        assert_eq!(e.derivative[12], 0.0);
        let free =
            NonlinearExtended::new(plant.rear_frame, plant.torso, SpeedMode::Free).expect("free");
        let mut with_torque = inputs;
        with_torque[DRIVE] = e.drive_torque;
        let f = free.evaluate(&state, &with_torque).expect("free");
        assert!(f.derivative[12].abs() < 1e-10, "{}", f.derivative[12]);
        for i in 9..12 {
            assert!(
                (f.derivative[i] - e.derivative[i]).abs() < 1e-10 * e.derivative[i].abs().max(1.0)
            );
        }
        let upright = plant
            .evaluate(&plant.upright_state(4.0), &[0.0; 5])
            .expect("upright");
        assert!(upright.drive_torque.abs() < 1e-12);
        assert!(upright.derivative[9..].iter().all(|a| a.abs() < 1e-12));
    }

    #[test]
    fn plant_interface_names_reduction_and_system_lean() {
        let plant = benchmark_split(SpeedMode::Held);
        assert_eq!(NonlinearPlant::name(&plant), "nonlinear_extended");
        assert_eq!(plant.n_states(), 13);
        assert_eq!(plant.state_index("lean_rate"), Some(11));
        assert_eq!(plant.input_index("lean_torque"), Some(2));
        // The default split merges back to the benchmark bicycle.
        let merged = plant.whipple_reduction().to_array();
        for (a, b) in merged.iter().zip(WhippleParameters::benchmark().to_array()) {
            assert!((a - b).abs() < 1e-12);
        }
        let linear = plant.linear_model().expect("linear");
        assert_eq!(linear.name(), "extended");
        let row = linear.system_lean_row();
        let state = leaned_state(&plant);
        let want = row[0] * state[3] + row[1] * state[6] + row[2] * state[5];
        assert!((plant.system_lean(&state) - want).abs() < 1e-15);
        // The derivative through the trait is the evaluation's.
        let mut out = vec![0.0; 13];
        let torque = NonlinearPlant::derivative(&plant, &state, &[0.0; 5], &mut out).expect("ok");
        let e = plant.evaluate(&state, &[0.0; 5]).expect("ok");
        assert_eq!(out, e.derivative.to_vec());
        assert_eq!(torque, e.drive_torque);
        // Projecting a state off the contact puts it back on.
        let mut off = state.to_vec();
        off[4] += 0.01;
        plant.project(&mut off).expect("project");
        assert!((off[4] - state[4]).abs() < 1e-12);
    }

    #[test]
    fn bad_input_is_an_error_naming_the_value() {
        let plant = benchmark_split(SpeedMode::Held);
        let mut state = plant.upright_state(4.0);
        state[11] = f64::NAN;
        let message = plant.evaluate(&state, &[0.0; 5]).unwrap_err().to_string();
        assert!(message.contains("lean_rate"), "{message}");
        let message = plant
            .evaluate(
                &plant.upright_state(4.0),
                &[0.0, 0.0, f64::INFINITY, 0.0, 0.0],
            )
            .unwrap_err()
            .to_string();
        assert!(message.contains("lean_torque"), "{message}");
        let message = NonlinearPlant::check_state(&plant, &[0.0; 11])
            .unwrap_err()
            .to_string();
        assert!(message.contains("13 entries"), "{message}");
        let message = NonlinearPlant::derivative(&plant, &[0.0; 13], &[0.0; 4], &mut [0.0; 13])
            .unwrap_err()
            .to_string();
        assert!(message.contains("5 entries"), "{message}");
        let mut state = plant.upright_state(4.0);
        state[3] = 0.3;
        state[5] = 0.3;
        let message = plant.check_state(&state).unwrap_err().to_string();
        assert!(message.starts_with("pitch = 0:"), "{message}");
        state[4] = plant.solve_pitch(0.3, 0.3, 0.0).expect("pitch");
        plant.check_state(&state).expect("on the ground");
        let torso = TorsoParameters {
            damping: -1.0,
            ..*plant.torso()
        };
        let message = NonlinearExtended::new(*plant.rear_frame(), torso, SpeedMode::Held)
            .unwrap_err()
            .to_string();
        assert!(message.contains("torso.damping"), "{message}");
        let mut rear = *plant.rear_frame();
        rear.r_r = 0.0;
        rear.i_ryy = 0.0;
        let message = NonlinearExtended::new(rear, *plant.torso(), SpeedMode::Held)
            .unwrap_err()
            .to_string();
        assert!(message.contains("rR"), "{message}");
    }
}
