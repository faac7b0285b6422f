//! The whole closed loop at one speed as one linear discrete-time system at
//! the rider's sample time Ts, for analysis and export (python-control, SciPy):
//! X_{k+1} = A X_k + B κ_in,k, y_k = C X_k + D κ_in,k.
//!
//! It is the loop [`super::run`] rides, with the path kinematics linearised
//! about the path (e_y' = v e_ψ + u, e_ψ' = r − v κ, see [`super::augment`];
//! the run integrates the nonlinear ground-plane kinematics and projects), the
//! noise off and the torque limit never reached.
//!
//! Time. Sample k is at t_k = k Ts; the rider is then at arc length
//! s_k = s_0 + v k Ts (to first order: the foot point advances at v). κ_j is
//! the curvature at s_j.
//!
//! Input. One signal, `curvature`: κ_in,k = κ_{k+H}, the curvature H samples
//! ahead of the rider, H = max(Np, 1) with Np = Tp/Ts the preview samples (one
//! preview time ahead: one sample beyond the far end of the rider's preview
//! window, which it enters at the next sample). A shift register of N + H
//! samples, κ_{k−N} … κ_{k+H−1}, carries it to the rider's delayed preview
//! and prediction (N = τ/Ts) and to the plant.
//!
//! State, in this order (the first `n_loop` states are the feedback loop; the
//! register is driven by the input alone, so A is block upper triangular with
//! a nilpotent shift block and the register's N + H eigenvalues are exactly 0):
//!
//! 1. the plant augmented as in the run, [e_y, e_ψ, x_p, T_c, T_c' per
//!    channel c], discretised exactly at Ts as one block (plant and
//!    neuromuscular low pass): zero-order hold of the command, first-order
//!    hold of the curvature (κ moves linearly from κ_k to κ_{k+1} over the
//!    sample: exact on straights, arcs and clothoids whose breakpoints fall on
//!    the sample grid, as the curvature along the arc length is then linear in
//!    time within each sample);
//! 2. the rider's efference copy of its neuromuscular states (with a
//!    neuromuscular model), n ← A_nn n + B_n u;
//! 3. the perception-delay buffer, N whole samples, oldest first: per sample
//!    the rider's feedback of that sample's measurement, F x_meas, with
//!    x_meas = [e_y, e_ψ, the internal model's states read from the plant by
//!    name, the efference copy] and F the folded feedback gain
//!    ([`crate::rider::fold_prediction`]; F = K A_dᴺ with prediction, K
//!    without). Storing F x_meas instead of x_meas is the same loop with m
//!    instead of n values per sample;
//! 4. with prediction (and N > 0) the rider's own last N commands, oldest
//!    first, for its internal-model propagation over the delay;
//! 5. the curvature register.
//!
//! Command. u_k = −F x_meas,k−N − P [u_{k−N} … u_{k−1}] − Σ_j W_j κ_{k−N+j}
//! (the folded gains; the preview's weights W_j on the register), as the
//! run's rider computes it sample by sample ([`crate::rider::RiderRuntime`]).
//!
//! Outputs: `lateral_deviation`, `heading_error`, `roll`, `steer`, then per
//! channel `applied_<c>` (after the neuromuscular low pass) and
//! `commanded_<c>`; D = 0 (the input reaches the rider one sample after it
//! enters).

use nalgebra::{Complex, DMatrix};

type Complex64 = Complex<f64>;

use super::augment::{augment, input_column, Augmentation, Neuromuscular};
use super::run::state_row;
use crate::error::{Error, Result};
use crate::limits::{check_size, MAX_LOOP_STATES};
use crate::models::LinearModel;
use crate::numerics::discretise_first_order_hold;
use crate::rider::{fold_prediction, RiderDesign, RiderProperties};

/// The closed loop as a discrete-time linear system at the rider's sample time.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearLoop {
    /// Speed [m/s].
    pub speed: f64,
    /// Sample time Ts [s].
    pub sample_time: f64,
    /// System matrix (n × n).
    pub a: DMatrix<f64>,
    /// Input matrix (n × 1), the curvature H samples ahead.
    pub b: DMatrix<f64>,
    /// Output matrix.
    pub c: DMatrix<f64>,
    /// Feedthrough (zero).
    pub d: DMatrix<f64>,
    /// State names in the order of the module doc.
    pub state_names: Vec<String>,
    /// `curvature`.
    pub input_names: Vec<String>,
    /// Output names.
    pub output_names: Vec<String>,
    /// Number of states of the feedback loop (all but the curvature register).
    pub n_loop: usize,
    /// Samples ahead of the rider of the input curvature, H = max(Np, 1).
    pub lookahead: usize,
    /// Perception delay in samples, N.
    pub delay: usize,
    /// Preview samples Np.
    pub preview: usize,
}

impl LinearLoop {
    /// Eigenvalues of A: those of the feedback loop (the first `n_loop`
    /// states, by [`crate::eigen::eigenvalues`]), then the curvature
    /// register's exact zeros. A delay that the prediction cancels exactly
    /// leaves a defective 0 in the loop, whose computed copies rounding
    /// scatters on a small circle.
    pub fn eigenvalues(&self) -> Result<Vec<Complex64>> {
        let block = self.a.view((0, 0), (self.n_loop, self.n_loop)).into_owned();
        let mut values = crate::eigen::eigenvalues(&block)?;
        values.resize(self.a.nrows(), Complex64::new(0.0, 0.0));
        Ok(values)
    }
}

/// Builds the loop of `plant` ridden by the rider with `properties` and the
/// controller `design` (made with the same properties at `design.speed`, see
/// [`crate::rider::design`]).
pub fn linear_loop(
    plant: &dyn LinearModel,
    design: &RiderDesign,
    properties: &RiderProperties,
) -> Result<LinearLoop> {
    properties.validate()?;
    if design.sample_time != properties.sample_time {
        return Err(Error::argument(
            "rider design",
            format!("Ts {} s", design.sample_time),
            &format!(
                "was made for another sample time ({} s)",
                properties.sample_time
            ),
        ));
    }
    let v = design.speed;
    let ts = properties.sample_time;
    let m = properties.inputs.len();
    let n_delay = properties.delay_samples();
    let predicts = properties.prediction && n_delay > 0;
    let n_preview = properties.preview_samples();
    let lookahead = n_preview.max(1);
    let n_design = design.a_d.nrows();
    let n_sensed = design.n_sensed;
    let n_eff = n_design - n_sensed;

    let measure_rows: Vec<usize> = design.state_names[2..n_sensed]
        .iter()
        .map(|name| state_row(plant, name, "internal-model state"))
        .collect::<Result<_>>()?;
    let commanded = properties
        .inputs
        .iter()
        .map(|name| input_column(plant, name, "plant input", "plant"))
        .collect::<Result<Vec<_>>>()?;
    let system = augment(
        plant,
        v,
        &commanded,
        &[],
        &properties.inputs,
        &Augmentation {
            path_errors: true,
            neuromuscular: Some(Neuromuscular {
                frequency: properties.neuromuscular_frequency,
                damping: properties.neuromuscular_damping,
            }),
            heading: false,
            lateral_position: false,
        },
    )?;
    let n_z = system.n_states();
    let off = system.model_offset;
    let nm = system
        .neuromuscular_offset
        .unwrap_or(off + plant.n_states());
    let roll = off + state_row(plant, "roll", "output state")?;
    let steer = plant.state_index("steer").map(|i| off + i);

    // Layout.
    let eff0 = n_z;
    let buf0 = eff0 + n_eff;
    let past0 = buf0 + n_delay * m;
    let reg0 = past0 + if predicts { n_delay * m } else { 0 };
    let n_reg = n_delay + lookahead;
    let requested = reg0 as f64 + n_reg as f64;
    let n = check_size(
        "closed-loop states",
        requested,
        MAX_LOOP_STATES,
        "shorten the perception delay or the preview time, or lengthen sample_time",
    )?;

    // The plant block at Ts: ZOH of the commands, FOH of the curvature.
    let mut inputs = DMatrix::zeros(n_z, m + 1);
    inputs.view_mut((0, 0), (n_z, m)).copy_from(&system.b);
    inputs.set_column(m, &system.e);
    let (phi, gamma, ramp) = discretise_first_order_hold(&system.a, &inputs, ts);

    // The command row block u_k = G X_k.
    let folded = fold_prediction(design, n_delay, predicts);
    let f = &folded.feedback;
    // F x_meas,k as a row block over the plant and efference states.
    let mut measured_feedback = DMatrix::zeros(m, n);
    for c in 0..m {
        for i in 0..n_sensed {
            let col = match i {
                0 | 1 => off - 2 + i,
                _ => off + measure_rows[i - 2],
            };
            measured_feedback[(c, col)] += f[(c, i)];
        }
        for i in 0..n_eff {
            measured_feedback[(c, eff0 + i)] += f[(c, n_sensed + i)];
        }
    }
    let mut g = DMatrix::zeros(m, n);
    if n_delay == 0 {
        g -= &measured_feedback;
    } else {
        for c in 0..m {
            g[(c, buf0 + c)] -= 1.0;
        }
    }
    if predicts {
        for c in 0..m {
            for j in 0..n_delay * m {
                g[(c, past0 + j)] -= folded.past_commands[(c, j)];
            }
        }
    }
    for (j, row) in folded.curvature.row_iter().enumerate() {
        for c in 0..m {
            g[(c, reg0 + j)] -= row[c];
        }
    }

    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, 1);
    // 1. plant: Φ p + Γ_u u + (Γ_κ − R_κ) κ_k + R_κ κ_{k+1}.
    a.view_mut((0, 0), (n_z, n_z)).copy_from(&phi);
    let gamma_u = gamma.columns(0, m).into_owned();
    let mut plant_rows = a.view_mut((0, 0), (n_z, n));
    plant_rows += &gamma_u * &g;
    let now = reg0 + n_delay;
    for i in 0..n_z {
        a[(i, now)] += gamma[(i, m)] - ramp[(i, m)];
        if lookahead >= 2 {
            a[(i, now + 1)] += ramp[(i, m)];
        } else {
            b[(i, 0)] += ramp[(i, m)];
        }
    }
    // 2. efference copy: A_nn n + B_n u.
    if n_eff > 0 {
        let a_nn = design.a_d.view((n_sensed, n_sensed), (n_eff, n_eff));
        let b_n = design.b_d.view((n_sensed, 0), (n_eff, m)).into_owned();
        let mut block = a.view_mut((eff0, eff0), (n_eff, n_eff));
        block += a_nn;
        let mut rows = a.view_mut((eff0, 0), (n_eff, n));
        rows += &b_n * &g;
    }
    // 3. the delay buffer: shift, the newest F x_meas,k last.
    if n_delay > 0 {
        for j in 0..(n_delay - 1) * m {
            a[(buf0 + j, buf0 + j + m)] = 1.0;
        }
        a.view_mut((buf0 + (n_delay - 1) * m, 0), (m, n))
            .copy_from(&measured_feedback);
    }
    // 4. the past commands: shift, u_k last.
    if predicts {
        for j in 0..(n_delay - 1) * m {
            a[(past0 + j, past0 + j + m)] = 1.0;
        }
        a.view_mut((past0 + (n_delay - 1) * m, 0), (m, n))
            .copy_from(&g);
    }
    // 5. the curvature register: shift, the input last.
    for j in 0..n_reg - 1 {
        a[(reg0 + j, reg0 + j + 1)] = 1.0;
    }
    b[(reg0 + n_reg - 1, 0)] = 1.0;

    // Outputs.
    let mut output_names: Vec<String> = vec!["lateral_deviation".into(), "heading_error".into()];
    let mut rows: Vec<(usize, bool)> = vec![(off - 2, false), (off - 1, false), (roll, false)];
    output_names.push("roll".into());
    if let Some(steer) = steer {
        output_names.push("steer".into());
        rows.push((steer, false));
    }
    for (c, channel) in properties.inputs.iter().enumerate() {
        output_names.push(format!("applied_{channel}"));
        rows.push((nm + 2 * c, false));
        output_names.push(format!("commanded_{channel}"));
        rows.push((c, true));
    }
    let mut cm = DMatrix::zeros(rows.len(), n);
    for (r, &(index, command)) in rows.iter().enumerate() {
        if command {
            cm.row_mut(r).copy_from(&g.row(index));
        } else {
            cm[(r, index)] = 1.0;
        }
    }

    let mut state_names: Vec<String> = system.state_names.clone();
    for name in &design.state_names[n_sensed..] {
        state_names.push(format!("efference_{name}"));
    }
    for age in (1..=n_delay).rev() {
        for channel in &properties.inputs {
            state_names.push(format!("delayed_feedback_{channel}_{age}"));
        }
    }
    if predicts {
        for age in (1..=n_delay).rev() {
            for channel in &properties.inputs {
                state_names.push(format!("past_{channel}_{age}"));
            }
        }
    }
    for j in 0..n_reg {
        let offset = j as isize - n_delay as isize;
        state_names.push(if offset < 0 {
            format!("curvature_behind_{}", -offset)
        } else {
            format!("curvature_ahead_{offset}")
        });
    }
    Ok(LinearLoop {
        speed: v,
        sample_time: ts,
        d: DMatrix::zeros(cm.nrows(), 1),
        a,
        b,
        c: cm,
        state_names,
        input_names: vec!["curvature".into()],
        output_names,
        n_loop: reg0,
        lookahead,
        delay: n_delay,
        preview: n_preview,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closed_loop::{simulate, InternalModel, SimulationConfig};
    use crate::integrate::Integrator;
    use crate::models::{DetailedModel, ExtendedModel, WhippleModel};
    use crate::path::Path;
    use crate::rider::design;

    fn build(plant: &dyn LinearModel, properties: &RiderProperties, speed: f64) -> LinearLoop {
        crate::closed_loop::linear_loop_at(plant, InternalModel::Plant, properties, speed)
            .expect("loop")
    }

    fn loop_eigenvalues(l: &LinearLoop) -> Vec<Complex<f64>> {
        let all = l.eigenvalues().expect("eigenvalues");
        assert!(all[l.n_loop..].iter().all(|z| z.norm() == 0.0));
        all[..l.n_loop].to_vec()
    }

    #[test]
    fn with_exact_prediction_the_loop_keeps_the_design_poles() {
        // The internal model is the plant: prediction undoes the delay, so the
        // loop's eigenvalues are those of A_d − B_d K, those of the rider's
        // neuromuscular block (the efference copy's error), and zeros (a
        // defective 0 that rounding scatters within about eps^(1/N)).
        let plant = WhippleModel::benchmark();
        for delay in [0.0, 0.05, 0.1] {
            let properties = RiderProperties {
                perception_delay: delay,
                ..RiderProperties::default()
            };
            let l = build(&plant, &properties, 4.0);
            let d = design(&plant, &properties, 4.0).expect("design");
            let closed = &d.a_d - &d.b_d * &d.gains.feedback;
            let ns = d.n_sensed;
            let n_nm = d.a_d.nrows() - ns;
            let efference = d.a_d.view((ns, ns), (n_nm, n_nm)).into_owned();
            let mut want = crate::eigen::eigenvalues(&closed).expect("design");
            want.extend(crate::eigen::eigenvalues(&efference).expect("efference"));
            let got = loop_eigenvalues(&l);
            for w in &want {
                let gap = got
                    .iter()
                    .map(|g| (g - w).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(gap < 1e-9, "delay {delay}: {w} missing ({gap})");
            }
            let large = got.iter().filter(|g| g.norm() > 0.2).count();
            assert_eq!(large, want.len(), "delay {delay}: {got:?}");
            assert!(got.iter().all(|g| g.norm() < 1.0));
        }
    }

    #[test]
    fn the_layout_is_the_documented_one() {
        let plant = WhippleModel::benchmark();
        let properties = RiderProperties::default();
        let l = build(&plant, &properties, 5.0);
        let (n_delay, n_preview) = (10, 200);
        assert_eq!(
            (l.delay, l.preview, l.lookahead),
            (n_delay, n_preview, n_preview)
        );
        let n = 2 + 4 + 2 + 2 + n_delay + n_delay + n_delay + n_preview;
        assert_eq!(l.a.shape(), (n, n));
        assert_eq!(l.state_names.len(), n);
        assert_eq!(l.n_loop, n - n_delay - n_preview);
        assert_eq!(l.state_names[8], "efference_applied_steer_torque");
        assert_eq!(l.state_names[10], "delayed_feedback_steer_torque_10");
        assert_eq!(l.state_names[20], "past_steer_torque_10");
        assert_eq!(l.state_names[30], "curvature_behind_10");
        assert_eq!(l.state_names[40], "curvature_ahead_0");
        assert_eq!(l.state_names[n - 1], "curvature_ahead_199");
        assert_eq!(
            l.output_names,
            [
                "lateral_deviation",
                "heading_error",
                "roll",
                "steer",
                "applied_steer_torque",
                "commanded_steer_torque"
            ]
        );
        // The input enters the register's last slot only; the register is a
        // shift driven by nothing else (block triangular: its eigenvalues are 0).
        for i in 0..n {
            assert_eq!(l.b[(i, 0)], if i == n - 1 { 1.0 } else { 0.0 }, "B row {i}");
        }
        for i in l.n_loop..n {
            for j in 0..n {
                let want = if j == i + 1 { 1.0 } else { 0.0 };
                assert_eq!(l.a[(i, j)], want, "A[{i}, {j}]");
            }
        }
        assert!(l.d.iter().all(|&x| x == 0.0));
        // The command's preview weights sit on the register, nothing beyond
        // the window: the last register column is the window's far end (Np − 1
        // samples ahead of the rider at delay N with prediction) ...
        let command = l.c.row(5);
        assert!(command[n - 1] != 0.0);
        // ... and the plant reads the curvature now and one sample on.
        let now = l.n_loop + n_delay;
        assert!(l.a[(1, now)] != 0.0 && l.a[(1, now + 1)] != 0.0);
        // Without delay and preview, the rider reads no curvature and the
        // input is the next sample's: e_psi' = r - v kappa gives -v Ts over
        // the two ends of the first-order hold, half each, to rounding.
        let blind = build(
            &plant,
            &RiderProperties {
                perception_delay: 0.0,
                preview_time: 0.0,
                ..RiderProperties::default()
            },
            5.0,
        );
        assert_eq!(blind.lookahead, 1);
        let now = blind.n_loop;
        assert_eq!(blind.a.nrows(), now + 1);
        let (k_now, k_next) = (blind.a[(1, now)], blind.b[(1, 0)]);
        assert!(
            (k_now + 0.025).abs() < 1e-15 && (k_next + 0.025).abs() < 1e-15,
            "{k_now} {k_next}"
        );
    }

    #[test]
    fn a_small_curvature_step_equals_the_simulated_run() {
        // The Whipple plant at 3 and 7 m/s, predicting with 0.1 s of delay and
        // not predicting with 0.05 s: the run at h = Ts/10 (exact integrator;
        // its Simpson quadrature of the position is then 1e-12 of the
        // response) into a 1000 km curve (kinematic nonlinearity 1e-12).
        let plant = WhippleModel::benchmark();
        let kappa = 1e-6;
        for (speed, delay, prediction) in [(3.0, 0.1, true), (7.0, 0.05, false)] {
            let properties = RiderProperties {
                perception_delay: delay,
                prediction,
                ..RiderProperties::default()
            };
            let l = build(&plant, &properties, speed);
            let ts = properties.sample_time;
            let straight = speed * ts * (l.lookahead + l.delay + 30) as f64;
            let clothoid = speed * ts;
            let duration = 4.0;
            let path = Path::curve_entry(
                straight,
                clothoid,
                1.0 / kappa,
                true,
                speed * (duration + 5.0),
            )
            .expect("path");
            let config = SimulationConfig {
                speed,
                duration,
                plant_step: ts / 10.0,
                integrator: Integrator::Exact,
                ..SimulationConfig::default()
            };
            let run = simulate(
                &plant,
                InternalModel::Plant,
                &properties,
                &path,
                &config,
                10,
                &mut || false,
            )
            .expect("run");
            let h = &run.history;
            let samples = h.len();
            let n = l.a.nrows();
            let mut x = nalgebra::DVector::zeros(n);
            let mut worst = [0.0_f64; 6];
            let mut peak = [0.0_f64; 6];
            for k in 0..samples {
                let y = &l.c * &x;
                let simulated = [
                    h.lateral_deviation[k],
                    h.heading_error[k],
                    h.states[4 * k],
                    h.states[4 * k + 1],
                    h.applied[k],
                    h.commanded[k],
                ];
                for i in 0..6 {
                    worst[i] = worst[i].max((y[i] - simulated[i]).abs());
                    peak[i] = peak[i].max(y[i].abs());
                }
                let s = speed * ts * (k + l.lookahead) as f64;
                let u = kappa * ((s - straight) / clothoid).clamp(0.0, 1.0);
                x = &l.a * &x + &l.b * u;
            }
            for i in 0..6 {
                assert!(peak[i] > 0.0);
                assert!(
                    worst[i] < 1e-10 * peak[i],
                    "{speed} m/s, output {i}: {} of {}",
                    worst[i],
                    peak[i]
                );
            }
        }
    }

    #[test]
    fn the_extended_and_detailed_plants_give_stable_loops_of_their_size() {
        let properties = RiderProperties::default();
        let extended = ExtendedModel::benchmark_with_rider();
        let detailed = DetailedModel::benchmark_with_rider();
        for plant in [&extended as &dyn LinearModel, &detailed] {
            let l = build(plant, &properties, 5.0);
            assert_eq!(l.n_loop, 2 + plant.n_states() + 2 + 2 + 10 + 10);
            assert!(loop_eigenvalues(&l).iter().all(|g| g.norm() < 1.0));
        }
    }

    #[test]
    fn bad_loops_are_refused_with_the_reason() {
        let plant = WhippleModel::benchmark();
        let long = RiderProperties {
            perception_delay: 10.0,
            preview_time: 20.0,
            ..RiderProperties::default()
        };
        let error = build_err(&plant, InternalModel::Plant, &long);
        assert!(error.contains("closed-loop states"), "{error}");
        let torso = ExtendedModel::benchmark_with_rider();
        let error = build_err(
            &plant,
            InternalModel::Given(&torso),
            &RiderProperties::default(),
        );
        assert!(
            error.contains("is not a state of the whipple plant"),
            "{error}"
        );
        let error = crate::closed_loop::linear_loop_at(
            &plant,
            InternalModel::Plant,
            &RiderProperties::default(),
            0.0,
        )
        .expect_err("speed 0")
        .to_string();
        assert!(error.contains("speed"), "{error}");
    }

    fn build_err(
        plant: &dyn LinearModel,
        internal: InternalModel<'_>,
        properties: &RiderProperties,
    ) -> String {
        crate::closed_loop::linear_loop_at(plant, internal, properties, 4.0)
            .expect_err("refused")
            .to_string()
    }
}
