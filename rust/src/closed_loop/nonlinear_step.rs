//! One plant step of the closed loop on a nonlinear plant.
//!
//! State z = [x_p, n]: the nonlinear plant's states x_p (its own rear contact
//! point and yaw among them) and two neuromuscular states (applied torque T and
//! its rate) per rider channel, T'' = ω² (u_c − T) − 2 ζ ω T' as in the linear
//! loop's augmentation ([`super::augment`]). The applied torques drive the
//! plant's inputs of the same names; an optional disturbance drives one more
//! input directly; the command u_c and the disturbance are held over the step.
//!
//! Classical fourth-order Runge–Kutta on z; each stage's plant rates come from
//! [`NonlinearPlant::derivative`], which solves the dependent coordinate (pitch)
//! from the contact constraint by Newton's method from the stage's own. After the
//! step the new state is put back on the constraint ([`NonlinearPlant::project`]),
//! so the constraint holds at every recorded state to the solve's tolerance
//! (1e-12 m) and does not drift. A stage or projection whose constraint solve
//! fails ends the step with [`StepFailure::Contact`].

use std::sync::Arc;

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
}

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

/// Buffers of one run's steps, allocated once.
#[derive(Debug, Clone)]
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
        })
    }

    /// Length of z.
    pub fn n_z(&self) -> usize {
        self.n_p + 2 * self.commanded.len()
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

    /// z' at `z` under the held `w`.
    fn rates(
        &self,
        z: &[f64],
        w: &[f64],
        out: &mut [f64],
        inputs: &mut [f64],
    ) -> std::result::Result<(), StepFailure> {
        self.plant_inputs(z, w, inputs);
        let n_p = self.n_p;
        self.plant
            .derivative(&z[..n_p], inputs, &mut out[..n_p])
            .map_err(|e| StepFailure::Contact(e.to_string()))?;
        let w2 = self.omega * self.omega;
        let damping = 2.0 * self.zeta * self.omega;
        for (j, command) in w.iter().take(self.commanded.len()).enumerate() {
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
        let h = self.h;
        let [k1, k2, k3, k4] = &mut s.k;
        self.rates(z, w, k1, &mut s.inputs)?;
        for (stage, (x, k)) in s.stage.iter_mut().zip(z.iter().zip(k1.iter())) {
            *stage = x + 0.5 * h * k;
        }
        self.rates(&s.stage, w, k2, &mut s.inputs)?;
        for (stage, (x, k)) in s.stage.iter_mut().zip(z.iter().zip(k2.iter())) {
            *stage = x + 0.5 * h * k;
        }
        self.rates(&s.stage, w, k3, &mut s.inputs)?;
        for (stage, (x, k)) in s.stage.iter_mut().zip(z.iter().zip(k3.iter())) {
            *stage = x + h * k;
        }
        self.rates(&s.stage, w, k4, &mut s.inputs)?;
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

    /// The plant.
    pub fn plant(&self) -> &Arc<dyn NonlinearPlant> {
        &self.plant
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closed_loop::{
        simulate_plant_metrics, InternalModel, Plant, SimulationConfig, Status,
    };
    use crate::models::nonlinear::NonlinearWhipple;
    use crate::models::{LinearModel, WhippleModel};
    use crate::path::Path;
    use crate::rider::RiderProperties;

    fn curve(speed: f64, radius: f64) -> Path {
        Path::curve_entry(20.0, 10.0, radius, false, speed * 20.0).expect("path")
    }

    #[test]
    fn explore() {
        let plant: Arc<dyn NonlinearPlant> = Arc::new(NonlinearWhipple::benchmark());
        let linear = WhippleModel::benchmark();
        for (v, r) in [(4.0, 200.0), (4.0, 2000.0), (4.0, 20000.0)] {
            for h in [0.001] {
                let config = SimulationConfig {
                    speed: v,
                    duration: 17.5,
                    plant_step: h,
                    ..Default::default()
                };
                let t = std::time::Instant::now();
                let m = simulate_plant_metrics(
                    Plant::Nonlinear(&plant),
                    InternalModel::Plant,
                    Some(&RiderProperties::default()),
                    &curve(v, r),
                    &config,
                )
                .expect("run");
                println!(
                    "v {v} R {r} h {h} {:?} max {:.6e} rms {:.6e} cst {:.6e}",
                    t.elapsed(),
                    m.max_lateral_deviation,
                    m.rms_lateral_deviation,
                    m.counter_steer_torque
                );
            }
            let config = SimulationConfig {
                speed: v,
                duration: 17.5,
                ..Default::default()
            };
            let m = crate::closed_loop::simulate_metrics(
                &linear as &dyn LinearModel,
                InternalModel::Plant,
                &RiderProperties::default(),
                &curve(v, r),
                &config,
            )
            .expect("run");
            println!(
                "linear v {v} R {r}                  max {:.6e} rms {:.6e} cst {:.6e}",
                m.max_lateral_deviation, m.rms_lateral_deviation, m.counter_steer_torque
            );
        }
        let _ = Status::Completed;
    }
}
