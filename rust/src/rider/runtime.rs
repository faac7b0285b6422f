//! The rider at run time: perception delay, prediction, the command and the
//! noise, sample by sample, without allocating once a run is set up.
//!
//! [`RiderController`] holds what does not change during a run (built once from
//! a design; shareable between runs and threads), [`RiderRuntime`] the state of
//! one run (delay buffers, efference copy, noise generator).
//!
//! Prediction is folded into the gains: with N = τ/Ts delayed samples,
//! x̂ = A_dᴺ x_meas + Σ_j A_d^{N−1−j}(B_d u_{k−N+j} + E_d κ_j), so
//! K x̂ = (K A_dᴺ) x_meas + Σ_j (K A_d^{N−1−j} B_d) u_{k−N+j} + Σ_j (K A_d^{N−1−j} E_d) κ_j,
//! one m × n product and 2 N small ones per sample instead of N n × n products.

use nalgebra::DMatrix;

use super::design::RiderDesign;
use super::properties::RiderProperties;
use crate::closed_loop::preview::{CurvatureProfile, WeightedWindow};
use crate::rng::Rng;

/// m × n row-major copy of a matrix.
fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    let mut out = Vec::with_capacity(m.len());
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            out.push(m[(i, j)]);
        }
    }
    out
}

/// out += M x for a row-major `rows` × x.len() matrix.
#[inline]
pub(crate) fn mat_vec_add(out: &mut [f64], matrix: &[f64], x: &[f64]) {
    let cols = x.len();
    for (o, row) in out.iter_mut().zip(matrix.chunks_exact(cols)) {
        let mut sum = 0.0;
        for (a, b) in row.iter().zip(x) {
            sum += a * b;
        }
        *o += sum;
    }
}

/// The rider's gains with the prediction over the delay folded in (see the
/// module doc): the command is u_k = −F x_meas − P [u_{k−N}; …; u_{k−1}]
/// − Σ_j W_j κ(s_meas + v Ts j), x_meas the measurement of N samples ago and
/// s_meas its arc length. Shared by the run ([`RiderController`]) and the
/// linear loop ([`crate::closed_loop::linear_loop`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FoldedGains {
    /// F: K A_dᴺ with prediction, else K (m × n).
    pub feedback: DMatrix<f64>,
    /// P: [K A_d^{N−1} B_d, …, K B_d] side by side (m × N m), oldest command
    /// first; m × 0 without prediction.
    pub past_commands: DMatrix<f64>,
    /// W: one row per curvature point (m columns): with prediction
    /// K A_d^{N−1−j} E_d for j < N, then the preview gains; without, the
    /// preview gains alone.
    pub curvature: DMatrix<f64>,
}

/// Folds the prediction over `delay` samples into the gains of `design`
/// (`predicts`: the rider predicts, and `delay` > 0).
pub fn fold_prediction(design: &RiderDesign, delay: usize, predicts: bool) -> FoldedGains {
    let m = design.b_d.ncols();
    let k = &design.gains.feedback;
    let horizon = design.gains.preview.len();
    let ahead = if predicts { delay } else { 0 };
    let mut curvature = DMatrix::zeros(ahead + horizon, m);
    let (feedback, past_commands) = if predicts {
        // powers[j] = K A_d^j for j = 0..=N.
        let mut powers = Vec::with_capacity(delay + 1);
        powers.push(k.clone());
        for j in 0..delay {
            let next = &powers[j] * &design.a_d;
            powers.push(next);
        }
        let mut past = DMatrix::zeros(m, delay * m);
        for j in 0..delay {
            let power = &powers[delay - 1 - j];
            past.view_mut((0, j * m), (m, m))
                .copy_from(&(power * &design.b_d));
            let weight = power * &design.e_d;
            for c in 0..m {
                curvature[(j, c)] = weight[(c, 0)];
            }
        }
        let feedback = powers.swap_remove(delay);
        (feedback, past)
    } else {
        (k.clone(), DMatrix::zeros(m, 0))
    };
    for (j, gain) in design.gains.preview.iter().enumerate() {
        for c in 0..m {
            curvature[(ahead + j, c)] = gain[(c, 0)];
        }
    }
    FoldedGains {
        feedback,
        past_commands,
        curvature,
    }
}

/// The parts of the rider that stay fixed during a run.
#[derive(Debug, Clone)]
pub struct RiderController {
    /// The design it was built from.
    pub design: RiderDesign,
    n: usize,
    n_sensed: usize,
    m: usize,
    delay: usize,
    predicts: bool,
    /// K, or K A_dᴺ with prediction (m × n).
    feedback: Vec<f64>,
    /// [K A_d^{N−1} B_d, …, K B_d] side by side (m × N m), with prediction:
    /// the weights of the last N commands, oldest first.
    past_commands: Vec<f64>,
    /// The weights of the curvature at s_meas + v Ts j: with prediction
    /// K A_d^{N−1−j} E_d for j < N (over the delay), then the preview gains
    /// K_{j−N} over the horizon; without, the preview gains alone.
    curvature: WeightedWindow,
    /// Efference copy: n ← A_nn n + B_n u (the neuromuscular block of the design).
    efference_a: Vec<f64>,
    efference_b: Vec<f64>,
    /// Distance the rider advances in one sample, v Ts [m].
    sample_distance: f64,
    torque_limit: f64,
    sensory_noise: f64,
    motor_noise: f64,
    seed: u64,
}

impl RiderController {
    /// Folds the prediction over the delay into the gains of `design` for the
    /// rider `properties` (which must be the design's, bar delay, prediction,
    /// torque limit and noise).
    pub fn new(design: RiderDesign, properties: &RiderProperties) -> Self {
        let n = design.a_d.nrows();
        let m = design.b_d.ncols();
        let n_sensed = design.n_sensed;
        let delay = properties.delay_samples();
        let predicts = properties.prediction && delay > 0;
        let folded = fold_prediction(&design, delay, predicts);
        let feedback = row_major(&folded.feedback);
        let past_commands = row_major(&folded.past_commands);
        let curvature = folded.curvature;
        let n_nm = n - n_sensed;
        let efference_a = row_major(
            &design
                .a_d
                .view((n_sensed, n_sensed), (n_nm, n_nm))
                .into_owned(),
        );
        let efference_b = row_major(&design.b_d.view((n_sensed, 0), (n_nm, m)).into_owned());
        RiderController {
            n,
            n_sensed,
            m,
            delay,
            predicts,
            feedback,
            past_commands,
            curvature: WeightedWindow::new(&curvature),
            efference_a,
            efference_b,
            sample_distance: design.speed * design.sample_time,
            torque_limit: properties.torque_limit,
            sensory_noise: properties.sensory_noise,
            motor_noise: properties.motor_noise,
            seed: properties.seed,
            design,
        }
    }

    /// Number of sensed internal states (path errors and internal-model states).
    pub fn sensed(&self) -> usize {
        self.n_sensed
    }
}

/// The state of the rider during one run.
#[derive(Debug, Clone)]
pub struct RiderRuntime {
    /// Delayed measurements (internal state with the efference copy), a ring
    /// of N entries of n values; `head` is the oldest.
    measurements: Vec<f64>,
    arc_lengths: Vec<f64>,
    /// The rider's intended commands of the last N samples: a ring with the
    /// same head, stored twice over (entry i also at i + N) so that the N
    /// commands from the head on, oldest first, are contiguous.
    commands: Vec<f64>,
    head: usize,
    efference: Vec<f64>,
    /// Scratch: the current measurement with the efference copy (without
    /// delay), the command, and the next efference copy.
    current: Vec<f64>,
    command: Vec<f64>,
    next_efference: Vec<f64>,
    rng: Rng,
}

impl RiderRuntime {
    /// A rider that has sensed `initial` (the n_sensed sensed states) at
    /// `arc_length` since forever and commanded nothing.
    pub fn new(controller: &RiderController, initial: &[f64], arc_length: f64) -> Self {
        let (n, m, delay) = (controller.n, controller.m, controller.delay);
        let n_nm = n - controller.n_sensed;
        let mut first = vec![0.0; n];
        first[..controller.n_sensed].copy_from_slice(initial);
        let mut measurements = Vec::with_capacity(delay * n);
        for _ in 0..delay {
            measurements.extend_from_slice(&first);
        }
        RiderRuntime {
            measurements,
            arc_lengths: vec![arc_length; delay],
            commands: vec![0.0; 2 * delay * m],
            head: 0,
            efference: vec![0.0; n_nm],
            current: vec![0.0; n],
            command: vec![0.0; m],
            next_efference: vec![0.0; n_nm],
            rng: Rng::new(controller.seed),
        }
    }

    /// One rider sample: `measured` holds the sensed internal state (path errors
    /// and internal-model states, from the plant) and `arc_length` the current
    /// projection on the path, whose curvature `profile` gives. Returns the
    /// command (intended command plus motor noise) to hold until the next sample.
    ///
    /// Order of operations, which the NumPy reference reproduces:
    /// 1. sensory noise (one normal deviate per sensed state, in state order) is
    ///    added to the sensed state; with the efference copy of the neuromuscular
    ///    states appended it enters the delay buffer, and the measurement of τ/Ts
    ///    samples ago leaves it;
    /// 2. with prediction, x̂ = A_dᴺ x_meas + Σ A_d^{N−1−j}(B_d u_{k−N+j} +
    ///    E_d κ(s_meas + v Ts j)), N = τ/Ts, and the preview starts at
    ///    s_meas + v τ; without, x̂ = x_meas and the preview starts at s_meas;
    /// 3. u = clamp(−K x̂ − Σ_j K_j κ(s₀ + v Ts j), ±torque_limit) is the intended
    ///    command (remembered for prediction, and driving the efference copy
    ///    n ← A_d,nn n + B_d,n u); motor noise (one deviate per channel) is added
    ///    to give the command.
    pub fn sample(
        &mut self,
        controller: &RiderController,
        measured: &[f64],
        arc_length: f64,
        profile: &CurvatureProfile,
    ) -> &[f64] {
        let c = controller;
        let (n, m, n_sensed) = (c.n, c.m, c.n_sensed);
        // The sensed state (with noise) and the efference copy, written where
        // the delay buffer's oldest entry was once −u = K x̂ has read it.
        let u = &mut self.command;
        u.fill(0.0);
        let slot = self.head * n;
        let current = if c.delay > 0 {
            mat_vec_add(u, &c.feedback, &self.measurements[slot..slot + n]);
            &mut self.measurements[slot..slot + n]
        } else {
            &mut self.current[..]
        };
        for (value, &x) in current.iter_mut().zip(measured) {
            *value = x;
        }
        if c.sensory_noise > 0.0 {
            for value in &mut current[..n_sensed] {
                *value += c.sensory_noise * self.rng.next_normal();
            }
        }
        for (value, &x) in current[n_sensed..].iter_mut().zip(&self.efference) {
            *value = x;
        }
        let s_meas = if c.delay > 0 {
            std::mem::replace(&mut self.arc_lengths[self.head], arc_length)
        } else {
            mat_vec_add(u, &c.feedback, current);
            arc_length
        };

        if c.predicts {
            let oldest = self.head * m;
            mat_vec_add(
                u,
                &c.past_commands,
                &self.commands[oldest..oldest + c.delay * m],
            );
        }
        // The curvature over the delay (with prediction) and over the preview,
        // one window from s_meas.
        profile.weighted_sum(s_meas, c.sample_distance, &c.curvature, u);
        for value in u.iter_mut() {
            *value = (-*value).clamp(-c.torque_limit, c.torque_limit);
        }

        if !self.efference.is_empty() {
            self.next_efference.fill(0.0);
            mat_vec_add(&mut self.next_efference, &c.efference_a, &self.efference);
            mat_vec_add(&mut self.next_efference, &c.efference_b, u);
            std::mem::swap(&mut self.efference, &mut self.next_efference);
        }
        if c.delay > 0 {
            let slot = self.head * m;
            let twin = slot + c.delay * m;
            self.commands[slot..slot + m].copy_from_slice(u);
            self.commands[twin..twin + m].copy_from_slice(u);
            self.head = if self.head + 1 == c.delay {
                0
            } else {
                self.head + 1
            };
        }
        if c.motor_noise > 0.0 {
            for value in u.iter_mut() {
                *value += c.motor_noise * self.rng.next_normal();
            }
        }
        u
    }
}
