//! One plant step of the closed loop on a nonlinear plant.
//!
//! State z = [x_p, n]: the nonlinear plant's states x_p (its own rear contact
//! point and yaw among them) and two neuromuscular states (applied torque T and
//! its rate) per rider channel, T'' = ω² (u_c − T) − 2 ζ ω T' as in the linear
//! loop's augmentation ([`super::augment`]). The applied torques drive the
//! plant's inputs of the same names; an optional disturbance drives one more
//! input directly; the command u_c and the disturbance are held over the step.
//! With inner loops ([`super::crossover::InnerLoops`], the crossover rider) the
//! one channel's command is not held but a linear function of the stage's own
//! state plus a held reference, u_c = f · z + g w₀, evaluated at every stage.
//!
//! With the crossover rider's outer loops staged ([`NonlinearStepper::with_outer_loops`])
//! z ends with the path filter's state (y_c, y_c'), and every stage asks the
//! run for the commanded roll φ_c and the previewed lateral coordinate p at the
//! stage's own state ([`super::crossover::OuterLoops::stage`]): φ_c replaces the
//! held reference of the inner loops and p drives the filter,
//! y_c'' = ω_f² (p − y_c) − 2 ζ_f ω_f y_c', so nothing of the rider is held
//! over the step and the run is fourth order in it.
//!
//! Classical fourth-order Runge–Kutta on z; each stage's plant rates come from
//! [`NonlinearPlant::derivative`], which solves the dependent coordinate (pitch)
//! from the contact constraint by Newton's method from the stage's own. After the
//! step the new state is put back on the constraint ([`NonlinearPlant::project`]),
//! so the constraint holds at every recorded state to the solve's tolerance
//! (1e-12 m) and does not drift. A stage or projection whose constraint solve
//! fails ends the step with [`StepFailure::Contact`].

use std::sync::Arc;

use super::crossover::InnerLoops;
use crate::error::{Error, Result};
use crate::models::nonlinear::NonlinearPlant;

/// Why a step could not be taken.
#[derive(Debug, Clone, PartialEq)]
pub enum StepFailure {
    /// The contact constraint has no solution near the state (the front wheel
    /// cannot touch the ground, or the configuration is singular).
    Contact(String),
}

/// The fixed parts of a nonlinear plant step.
#[derive(Clone)]
pub struct NonlinearStepper {
    plant: Arc<dyn NonlinearPlant>,
    n_p: usize,
    /// Plant input column of each rider channel.
    commanded: Vec<usize>,
    /// Plant input column of the disturbance, if any.
    direct: Option<usize>,
    n_inputs: usize,
    /// Neuromuscular natural frequency ω [rad/s] and damping ratio ζ.
    omega: f64,
    zeta: f64,
    h: f64,
    /// Inner loops closed inside every stage (the crossover rider), if any.
    inner: Option<InnerLoops>,
    /// The path filter's (ω_f, ζ_f) when the outer loops are staged: its two
    /// states follow the neuromuscular ones.
    outer_filter: Option<(f64, f64)>,
}

/// The stage callback of staged outer loops: at the stage's fraction of the
/// step (0, ½, ½, 1) and its state z, the commanded roll φ_c and the previewed
/// lateral coordinate p.
pub type StageOuter<'a> = &'a mut dyn FnMut(f64, &[f64]) -> (f64, f64);

impl std::fmt::Debug for NonlinearStepper {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NonlinearStepper")
            .field("plant", &self.plant.name())
            .field("commanded", &self.commanded)
            .field("direct", &self.direct)
            .field("h", &self.h)
            .finish()
    }
}

/// Buffers of one run's steps, allocated once (empty for a linear plant, which
/// needs none).
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    k: [Vec<f64>; 4],
    stage: Vec<f64>,
    inputs: Vec<f64>,
}

impl NonlinearStepper {
    /// A stepper of `plant` with the rider's channels on the plant inputs
    /// `commanded`, the disturbance on `direct`, the neuromuscular low pass
    /// (`omega` [rad/s], `zeta`) and the step `h` [s].
    pub fn new(
        plant: Arc<dyn NonlinearPlant>,
        commanded: Vec<usize>,
        direct: Option<usize>,
        omega: f64,
        zeta: f64,
        h: f64,
    ) -> Result<Self> {
        let n_inputs = plant.input_names().len();
        if commanded
            .iter()
            .chain(direct.iter())
            .any(|&c| c >= n_inputs)
        {
            return Err(Error::argument(
                "plant input",
                format!("{commanded:?}, {direct:?}"),
                &format!("must be below the plant's {n_inputs} inputs"),
            ));
        }
        Ok(NonlinearStepper {
            n_p: plant.n_states(),
            plant,
            commanded,
            direct,
            n_inputs,
            omega,
            zeta,
            h,
            inner: None,
            outer_filter: None,
        })
    }

    /// The same stepper with `inner` closed inside every stage: the first
    /// channel's command is `inner`'s U_nm of the stage state under the held
    /// reference w₀. Needs exactly one channel.
    pub fn with_inner_loops(mut self, inner: InnerLoops) -> Result<Self> {
        let n = self.n_z();
        if self.commanded.len() != 1 || inner.terms.iter().any(|&(row, _)| row >= n) {
            return Err(Error::argument(
                "inner loops",
                format!("{:?}", inner.terms),
                &format!("need one rider channel and rows below the loop's {n} states"),
            ));
        }
        self.inner = Some(inner);
        Ok(self)
    }

    /// The same stepper with the outer loops staged: z gains the path filter's
    /// state (y_c, y_c') at rows [`Self::filter_row`] and the next, with natural
    /// frequency `omega` [rad/s] and damping `zeta`; every stage of
    /// [`Self::step_staged`] evaluates φ_c and p. Needs the inner loops.
    pub fn with_outer_loops(mut self, omega: f64, zeta: f64) -> Result<Self> {
        if self.inner.is_none() {
            return Err(Error::argument(
                "outer loops",
                "staged",
                "need the inner loops they command",
            ));
        }
        self.outer_filter = Some((omega, zeta));
        Ok(self)
    }

    /// Row of y_c in z when the outer loops are staged.
    pub fn filter_row(&self) -> Option<usize> {
        self.outer_filter
            .map(|_| self.n_p + 2 * self.commanded.len())
    }

    /// Length of z.
    pub fn n_z(&self) -> usize {
        self.n_p + 2 * self.commanded.len() + if self.outer_filter.is_some() { 2 } else { 0 }
    }

    /// Buffers for [`Self::step`].
    pub fn scratch(&self) -> Scratch {
        let n = self.n_z();
        Scratch {
            k: std::array::from_fn(|_| vec![0.0; n]),
            stage: vec![0.0; n],
            inputs: vec![0.0; self.n_inputs],
        }
    }

    /// The plant inputs at loop state `z` under the held `w` (commands, then
    /// the disturbance), into `inputs`.
    pub fn plant_inputs(&self, z: &[f64], w: &[f64], inputs: &mut [f64]) {
        inputs.fill(0.0);
        for (j, &column) in self.commanded.iter().enumerate() {
            inputs[column] += z[self.n_p + 2 * j];
        }
        if let Some(column) = self.direct {
            inputs[column] += w[self.commanded.len()];
        }
    }

    /// z' at `z` under the held `w`; with staged outer loops φ_c and p from
    /// `stage` at the step fraction `fraction` (without a callback the filter is
    /// held and w₀ commands the inner loops).
    fn rates(
        &self,
        z: &[f64],
        w: &[f64],
        out: &mut [f64],
        inputs: &mut [f64],
        stage: &mut Option<StageOuter<'_>>,
        fraction: f64,
    ) -> std::result::Result<(), StepFailure> {
        self.plant_inputs(z, w, inputs);
        let n_p = self.n_p;
        self.plant
            .derivative(&z[..n_p], inputs, &mut out[..n_p])
            .map_err(|e| StepFailure::Contact(e.to_string()))?;
        let staged = match (self.filter_row(), stage.as_mut()) {
            (Some(row), Some(outer)) => Some((row, outer(fraction, z))),
            _ => None,
        };
        if let Some(row) = self.filter_row() {
            out[row] = 0.0;
            out[row + 1] = 0.0;
        }
        if let (Some((row, (_, preview))), Some((omega, zeta))) = (staged, self.outer_filter) {
            out[row] = z[row + 1];
            out[row + 1] = omega * omega * (preview - z[row]) - 2.0 * zeta * omega * z[row + 1];
        }
        let w2 = self.omega * self.omega;
        let damping = 2.0 * self.zeta * self.omega;
        for (j, held) in w.iter().take(self.commanded.len()).enumerate() {
            let reference = match (j, staged) {
                (0, Some((_, (roll_command, _)))) => roll_command,
                _ => *held,
            };
            let command = match &self.inner {
                Some(inner) => inner.command(z, reference),
                None => reference,
            };
            let t = n_p + 2 * j;
            out[t] = z[t + 1];
            out[t + 1] = w2 * (command - z[t]) - damping * z[t + 1];
        }
        Ok(())
    }

    /// One step from `z` to `next` under the held `w`.
    pub fn step(
        &self,
        z: &[f64],
        next: &mut [f64],
        w: &[f64],
        s: &mut Scratch,
    ) -> std::result::Result<(), StepFailure> {
        self.step_with(z, next, w, s, None)
    }

    /// One step with the outer loops staged: `stage` gives φ_c and p at every
    /// stage's state.
    pub fn step_staged(
        &self,
        z: &[f64],
        next: &mut [f64],
        w: &[f64],
        s: &mut Scratch,
        stage: StageOuter<'_>,
    ) -> std::result::Result<(), StepFailure> {
        self.step_with(z, next, w, s, Some(stage))
    }

    fn step_with(
        &self,
        z: &[f64],
        next: &mut [f64],
        w: &[f64],
        s: &mut Scratch,
        mut stage: Option<StageOuter<'_>>,
    ) -> std::result::Result<(), StepFailure> {
        let h = self.h;
        let [k1, k2, k3, k4] = &mut s.k;
        self.rates(z, w, k1, &mut s.inputs, &mut stage, 0.0)?;
        for (stage, (x, k)) in s.stage.iter_mut().zip(z.iter().zip(k1.iter())) {
            *stage = x + 0.5 * h * k;
        }
        self.rates(&s.stage, w, k2, &mut s.inputs, &mut stage, 0.5)?;
        for (stage, (x, k)) in s.stage.iter_mut().zip(z.iter().zip(k2.iter())) {
            *stage = x + 0.5 * h * k;
        }
        self.rates(&s.stage, w, k3, &mut s.inputs, &mut stage, 0.5)?;
        for (stage, (x, k)) in s.stage.iter_mut().zip(z.iter().zip(k3.iter())) {
            *stage = x + h * k;
        }
        self.rates(&s.stage, w, k4, &mut s.inputs, &mut stage, 1.0)?;
        for i in 0..z.len() {
            next[i] = z[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        if next.iter().any(|x| !x.is_finite()) {
            // Not a contact failure: the loop reports the divergence.
            return Ok(());
        }
        self.plant
            .project(&mut next[..self.n_p])
            .map_err(|e| StepFailure::Contact(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closed_loop::config::NONLINEAR_PLANT_STEP;
    use crate::closed_loop::{
        simulate_metrics, simulate_plant, simulate_plant_metrics, InternalModel, Metrics, Plant,
        SimulationConfig, Status,
    };
    use crate::models::nonlinear::{NonlinearWhipple, SpeedMode};
    use crate::models::WhippleModel;
    use crate::params::WhippleParameters;
    use crate::path::Path;
    use crate::rider::RiderProperties;

    fn curve(speed: f64, radius: f64) -> Path {
        Path::curve_entry(20.0, 10.0, radius, false, speed * 20.0).expect("path")
    }

    fn benchmark() -> Arc<dyn NonlinearPlant> {
        Arc::new(NonlinearWhipple::benchmark())
    }

    fn ride(plant: &Arc<dyn NonlinearPlant>, speed: f64, radius: f64, step: f64) -> Metrics {
        let config = SimulationConfig {
            speed,
            duration: 17.5,
            plant_step: step,
            ..Default::default()
        };
        simulate_plant_metrics(
            Plant::Nonlinear(plant),
            InternalModel::Plant,
            Some(&RiderProperties::default()),
            &curve(speed, radius),
            &config,
        )
        .expect("run")
    }

    /// Every metric as (name, value) pairs (Metrics::named_values).
    fn values(m: &Metrics) -> Vec<(&'static str, f64)> {
        m.named_values()
    }

    fn relative(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    #[test]
    fn the_default_nonlinear_step_is_converged() {
        // Every metric of the curve entry at the default step (the rider's 10 ms)
        // within 1e-4 (m, rad, N m) of a run at a ten times finer step, and within
        // 5e-4 relative: the largest relative differences (1.9e-4, the counter-steer
        // torque at 4 m/s on 15 m) are peaks sampled at the step, not integration
        // error (the steady values agree to 1e-9).
        let plant = benchmark();
        for (speed, radius) in [(4.0, 15.0), (7.0, 15.0), (4.0, 200.0)] {
            let coarse = ride(&plant, speed, radius, NONLINEAR_PLANT_STEP);
            let fine = ride(&plant, speed, radius, NONLINEAR_PLANT_STEP / 10.0);
            assert_eq!(coarse.status, Status::Completed);
            assert_eq!(coarse.counter_steer, fine.counter_steer);
            for ((name, a), (_, b)) in values(&coarse).into_iter().zip(values(&fine)) {
                assert!(
                    (a - b).abs() < 1e-4 && relative(a, b) < 5e-4,
                    "{speed} m/s, {radius} m: {name} {a} vs {b}"
                );
            }
        }
    }

    #[test]
    fn small_motions_agree_with_the_linear_loop() {
        // A 200 m curve at 4 m/s leans the bicycle 0.47°: the nonlinear and linear
        // loops agree to 1 % in every metric but the rms lateral deviation. That one
        // is dominated by the rider's steady offset in the arc (0.42 mm), a residual
        // that absorbs the plants' O(φ²) difference in the steady steer torque
        // (itself a near-cancellation of gravity and centrifugal moments) through
        // the rider's weak lateral gain: 1.35 % at 200 m, and a difference that falls
        // as 1/R² (second order in the lean), 100 times smaller at 2000 m.
        let plant = benchmark();
        let linear = WhippleModel::benchmark();
        let linear_ride = |radius: f64| {
            let config = SimulationConfig {
                speed: 4.0,
                duration: 17.5,
                plant_step: NONLINEAR_PLANT_STEP,
                ..Default::default()
            };
            simulate_metrics(
                &linear,
                InternalModel::Plant,
                &RiderProperties::default(),
                &curve(4.0, radius),
                &config,
            )
            .expect("linear run")
        };
        let mut rms = Vec::new();
        for radius in [200.0, 2000.0] {
            let nonlinear = ride(&plant, 4.0, radius, NONLINEAR_PLANT_STEP);
            let lin = linear_ride(radius);
            assert_eq!(nonlinear.counter_steer, Some(true));
            assert_eq!(lin.counter_steer, Some(true));
            for ((name, a), (_, b)) in values(&nonlinear).into_iter().zip(values(&lin)) {
                if name == "rms_lateral_deviation" {
                    rms.push(relative(a, b));
                } else {
                    assert!(relative(a, b) < 0.01, "{radius} m: {name} {a} vs {b}");
                }
            }
        }
        assert!(rms[0] < 0.015 && rms[1] < 0.015 / 50.0, "{rms:?}");
    }

    #[test]
    fn torque_free_energy_is_conserved_and_the_contact_holds() {
        // Free speed, no rider, 0.2 rad of roll at 5 m/s for 10 s at a tenth of
        // the default step: the energy stays constant to 1e-9 relative (RK4's
        // error; 1.4e-13 measured), the front contact to 1e-10 m.
        let bike = NonlinearWhipple::new(WhippleParameters::benchmark(), SpeedMode::Free)
            .expect("bicycle");
        let plant: Arc<dyn NonlinearPlant> = Arc::new(bike.clone());
        let mut initial = bike.upright_state(5.0);
        initial[3] = 0.2;
        initial[4] = bike.solve_pitch(0.2, 0.0, 0.0).expect("pitch");
        let config = SimulationConfig {
            speed: 5.0,
            duration: 10.0,
            plant_step: NONLINEAR_PLANT_STEP / 10.0,
            initial_state: Some(initial.to_vec()),
            ..Default::default()
        };
        let path = Path::from_segments(
            crate::path::Pose::default(),
            &[crate::path::Segment::Straight { length: 60.0 }],
        )
        .expect("path");
        let r = simulate_plant(
            Plant::Nonlinear(&plant),
            InternalModel::Plant,
            None,
            &path,
            &config,
            10,
            &mut || false,
        )
        .expect("run");
        assert_eq!(r.metrics.status, Status::Completed, "{:?}", r.metrics);
        let n = r.state_names.len();
        let rows = r.history.states.chunks(n);
        let energies: Vec<f64> = rows
            .clone()
            .map(|x| {
                bike.energy(&x.try_into().expect("11 states"))
                    .expect("energy")
            })
            .collect();
        let e0 = energies[0];
        let drift = energies
            .iter()
            .fold(0.0_f64, |d, e| d.max((e - e0).abs() / e0.abs()));
        assert!(drift < 1e-9, "{drift}");
        for x in rows {
            let mut q = [0.0; 8];
            q.copy_from_slice(&x[..8]);
            assert!(bike.contact_height(&q).abs() < 1e-10);
        }
        // The bicycle moved: leaning, it turned through more than a radian.
        assert!(r.history.heading.last().is_some_and(|yaw| yaw.abs() > 1.0));
    }

    #[test]
    fn a_state_off_the_contact_or_at_the_wrong_speed_is_refused() {
        let plant = benchmark();
        let path = curve(4.0, 15.0);
        let run = |initial: Vec<f64>| {
            let config = SimulationConfig {
                speed: 4.0,
                duration: 5.0,
                plant_step: NONLINEAR_PLANT_STEP,
                initial_state: Some(initial),
                ..Default::default()
            };
            simulate_plant_metrics(
                Plant::Nonlinear(&plant),
                InternalModel::Plant,
                Some(&RiderProperties::default()),
                &path,
                &config,
            )
        };
        let mut leaned = plant.upright_state(4.0);
        leaned[3] = 0.3;
        leaned[5] = 0.3;
        let error = run(leaned.clone())
            .expect_err("pitch not solved")
            .to_string();
        assert!(error.contains("pitch"), "{error}");
        plant.project(&mut leaned).expect("projects");
        assert!(run(leaned.clone()).is_ok());
        leaned[10] *= 2.0;
        let error = run(leaned).expect_err("other speed").to_string();
        assert!(error.contains("rear_wheel_rate"), "{error}");
        let error = run(vec![0.0; 4]).expect_err("length").to_string();
        assert!(error.contains("initial_state"), "{error}");
    }

    #[test]
    fn a_contact_that_cannot_be_kept_ends_the_run_with_its_status() {
        // An uncontrolled bicycle released steered far over at a crawl goes over
        // until no pitch puts the front wheel on the ground: its own status, never
        // NaN.
        let plant = benchmark();
        let mut initial = plant.upright_state(0.5);
        initial[3] = 0.9;
        initial[5] = 1.4;
        plant.project(&mut initial).expect("projects");
        let path = curve(0.5, 15.0);
        let config = SimulationConfig {
            speed: 0.5,
            duration: 5.0,
            plant_step: NONLINEAR_PLANT_STEP,
            initial_state: Some(initial),
            fall_limit: 10.0,
            steer_limit: f64::INFINITY,
            ..Default::default()
        };
        let m = simulate_plant_metrics(
            Plant::Nonlinear(&plant),
            InternalModel::Plant,
            None,
            &path,
            &config,
        )
        .expect("run");
        assert_eq!(m.status, Status::ContactLost, "{m:?}");
        assert!(m.peak_roll.is_finite() && m.fall_time.is_some());
    }
}
