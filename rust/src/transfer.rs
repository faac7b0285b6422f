//! Single-input single-output transfer functions of any linear model: from one
//! input column (steer torque, lean torque, a disturbance) to one output (a
//! state such as roll, steer or torso lean, the yaw rate, the heading or the
//! lateral position of the rear contact point).
//!
//! Heading and lateral position are not states of the models; they follow from
//! the linearised ground-plane kinematics (docs/models.rst), psi' = r and
//! y' = v psi + u, appended as integrator states when asked for; they need a
//! speed of at least [`MIN_KINEMATIC_SPEED`].

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use crate::closed_loop::augment::{augment, Augmentation};
use crate::eigen::eigenvalues;
use crate::error::{Error, Result};
use crate::models::LinearModel;

/// Outputs that are not states of a model.
pub const KINEMATIC_OUTPUTS: [&str; 3] = ["yaw_rate", "heading", "lateral_position"];

/// Lowest |speed| for the kinematic outputs (yaw rate, heading, lateral
/// position) [m/s]. The yaw rate is r = (v delta + c delta') cos(lambda) / w, so
/// these transfer functions have a zero at about -v / c that reaches the origin
/// as v -> 0 (where it cancels the heading integrator, and the lateral position
/// y' = v psi vanishes altogether). Below 1 mm/s that zero is within rounding of
/// the origin: at v = 0 it came out at +5.96e-8, a spurious right-half-plane
/// zero, and at 1e-6 m/s the lateral-position gain rounded to 0. From 1 mm/s
/// on, the zero is accurate to better than 1e-9 relative.
pub const MIN_KINEMATIC_SPEED: f64 = 1e-3;

/// Relative size below which a Markov parameter c A^k b counts as zero.
const MARKOV_RTOL: f64 = 1e-10;

/// A realisation x' = A x + b u, y = c x of one input–output pair.
#[derive(Debug, Clone, PartialEq)]
pub struct Siso {
    /// System matrix, with heading/lateral-position integrators appended when needed.
    pub a: DMatrix<f64>,
    /// Input column.
    pub b: DVector<f64>,
    /// Output row.
    pub c: DVector<f64>,
}

/// Poles, zeros and high-frequency gain: G(s) = gain prod(s - z) / prod(s - p).
#[derive(Debug, Clone, PartialEq)]
pub struct TransferFunction {
    /// Poles (eigenvalues of the realisation), sorted by real then imaginary part.
    pub poles: Vec<Complex64>,
    /// Finite (invariant) zeros, sorted by real then imaginary part.
    pub zeros: Vec<Complex64>,
    /// The first non-zero Markov parameter c A^(r-1) b; 0 for a zero transfer function.
    pub gain: f64,
    /// Number of poles minus number of zeros.
    pub relative_degree: usize,
}

/// Every output name a model offers: its states, then the kinematic outputs
/// it does not have as states.
pub fn output_names(model: &dyn LinearModel) -> Vec<String> {
    let mut names: Vec<String> = model.state_names().iter().map(|s| s.to_string()).collect();
    for extra in KINEMATIC_OUTPUTS {
        if !names.iter().any(|n| n == extra) {
            names.push(extra.to_string());
        }
    }
    names
}

/// The realisation from `input` to `output` at `speed`; names are checked.
pub fn siso(model: &dyn LinearModel, speed: f64, input: &str, output: &str) -> Result<Siso> {
    let j = model.input_index(input).ok_or_else(|| {
        Error::argument(
            "input",
            input,
            &format!(
                "unknown for the {} model; expected one of {}",
                model.name(),
                model.input_names().join(", ")
            ),
        )
    })?;
    let kinematic = KINEMATIC_OUTPUTS.contains(&output) && model.state_index(output).is_none();
    if kinematic && speed.abs() < MIN_KINEMATIC_SPEED {
        return Err(Error::argument(
            "speed",
            format!("{} m/s", crate::error::fmt_value(speed)),
            &format!(
                "the {output} output needs |speed| >= {MIN_KINEMATIC_SPEED} m/s: below it the \
                 zero near -v/trail merges with the origin within rounding"
            ),
        ));
    }
    let ss = model.state_space(speed)?;
    let n = ss.a.nrows();
    let b = ss.b.column(j).into_owned();
    let unit =
        |k: usize, size: usize| DVector::from_fn(size, |i, _| if i == k { 1.0 } else { 0.0 });
    if let Some(k) = model.state_index(output) {
        return Ok(Siso {
            a: ss.a,
            b,
            c: unit(k, n),
        });
    }
    match output {
        "yaw_rate" => Ok(Siso {
            a: ss.a,
            b,
            c: model.yaw_rate_row(speed)?,
        }),
        "heading" | "lateral_position" => {
            // ψ' = r(x) and y' = v ψ + u(x): the closed loop's augmentation.
            let system = augment(
                model,
                speed,
                &[],
                &[j],
                &[],
                &Augmentation {
                    heading: true,
                    lateral_position: output == "lateral_position",
                    ..Default::default()
                },
            )?;
            let size = system.n_states();
            Ok(Siso {
                b: system.d.column(0).into_owned(),
                a: system.a,
                c: unit(size - 1, size),
            })
        }
        _ => Err(Error::argument(
            "output",
            output,
            &format!(
                "unknown for the {} model; expected one of {}",
                model.name(),
                output_names(model).join(", ")
            ),
        )),
    }
}

impl Siso {
    /// The number of trailing states that are pure integrators: state j counts
    /// when column j of A is exactly zero on and above the diagonal, for it and
    /// every state after it. Then A = [[A11, 0], [A21, N]] with N strictly lower
    /// triangular, so these states put exactly that many poles at the origin
    /// and the others are the eigenvalues of A11. The heading (psi' = r) and the
    /// lateral position (y' = v psi + u) appended by [`siso`] are such a chain;
    /// the test is on exact zeros of the structure, not on rounded values.
    pub fn origin_integrators(&self) -> usize {
        let n = self.a.nrows();
        (0..n)
            .rev()
            .take_while(|&j| (0..=j).all(|i| self.a[(i, j)] == 0.0))
            .count()
    }

    /// The state whose derivative the output is, exactly: a row j of A equal to
    /// c with b_j = 0 makes y = x_j' (a rate state's output), so G = s G_j, a
    /// zero at the origin exactly.
    fn derivative_of(&self) -> Option<usize> {
        let n = self.a.nrows();
        (0..n).find(|&j| {
            self.b[j] == 0.0
                && self.c.iter().any(|&x| x != 0.0)
                && (0..n).all(|i| self.a[(j, i)] == self.c[i])
        })
    }

    /// Poles, zeros and gain.
    ///
    /// Poles: the eigenvalues of A, with the [`Self::origin_integrators`] at
    /// the origin exactly (in floating point a double pole at the origin splits
    /// into +-sqrt(eps |A|), a spurious unstable pole).
    ///
    /// Zeros: an output that is the derivative of a state (roll rate, steer
    /// rate, ...) has a zero at the origin exactly and the zeros of that state.
    /// Otherwise the zeros are the eigenvalues of the output-zeroing closed loop
    /// A_cl = A - b (c A^(r-1) b)^-1 c A^r restricted to the states it keeps at
    /// zero output, the kernel of O_r = [c; c A; ...; c A^(r-1)], which A_cl
    /// leaves invariant (its other r eigenvalues are the chain of integrators
    /// y, y', ..., y^(r-1) at the origin and are not zeros); r is the relative
    /// degree, the first k with c A^(k-1) b != 0.
    pub fn transfer_function(&self) -> Result<TransferFunction> {
        self.transfer_function_within(self.a.nrows())
    }

    /// [`Self::transfer_function`], following at most `derivatives` outputs that
    /// are derivatives of states (a cycle of them, possible in a contrived
    /// uncontrollable realisation, must not recurse for ever).
    fn transfer_function_within(&self, derivatives: usize) -> Result<TransferFunction> {
        let n = self.a.nrows();
        let integrators = self.origin_integrators();
        let dynamic = n - integrators;
        let mut poles = if dynamic > 0 {
            eigenvalues(&self.a.view((0, 0), (dynamic, dynamic)).into_owned())?
        } else {
            Vec::new()
        };
        poles.resize(dynamic + integrators, Complex64::new(0.0, 0.0));
        crate::eigen::sort_eigenvalues(&mut poles);
        if let Some(j) = self.derivative_of().filter(|_| derivatives > 0) {
            let state = Siso {
                a: self.a.clone(),
                b: self.b.clone(),
                c: DVector::from_fn(n, |i, _| if i == j { 1.0 } else { 0.0 }),
            };
            let inner = state.transfer_function_within(derivatives - 1)?;
            if inner.gain == 0.0 {
                return Ok(TransferFunction {
                    poles,
                    zeros: Vec::new(),
                    gain: 0.0,
                    relative_degree: n,
                });
            }
            let mut zeros = inner.zeros;
            zeros.push(Complex64::new(0.0, 0.0));
            crate::eigen::sort_eigenvalues(&mut zeros);
            return Ok(TransferFunction {
                poles,
                zeros,
                gain: inner.gain,
                relative_degree: inner.relative_degree - 1,
            });
        }
        let a_norm = self.a.norm().max(1.0);
        let scale = self.b.norm() * self.c.norm();
        // row_k = c A^k, built up so that c A^(r-1) b and c A^r are at hand;
        // the rows before are kept (normalised) for the kernel of O_r.
        let mut row = self.c.transpose();
        let mut rows: Vec<DVector<f64>> = Vec::new();
        let mut found = None;
        for k in 0..n {
            let markov = (&row * &self.b)[(0, 0)];
            let norm = row.norm();
            rows.push(if norm > 0.0 {
                row.transpose() / norm
            } else {
                row.transpose()
            });
            if markov.abs() > MARKOV_RTOL * scale * a_norm.powi(k as i32) {
                found = Some((k + 1, markov));
                break;
            }
            row = &row * &self.a;
        }
        let Some((relative_degree, gain)) = found else {
            return Ok(TransferFunction {
                poles,
                zeros: Vec::new(),
                gain: 0.0,
                relative_degree: n,
            });
        };
        // row is now c A^(r-1); one more product gives c A^r.
        let row_r = &row * &self.a;
        let closed = &self.a - &self.b * (row_r / gain);
        let r = relative_degree;
        let mut zeros = if r < n {
            // Householder QR of [O_r^T, I]: the last n - r columns of Q are an
            // orthonormal basis of the kernel of O_r (its rows are independent:
            // O_r [b, A b, ..., A^(r-1) b] is triangular with c A^(r-1) b on
            // its anti-diagonal).
            let mut stacked = DMatrix::zeros(n, r + n);
            for (k, v) in rows.iter().enumerate() {
                stacked.set_column(k, v);
            }
            stacked
                .view_mut((0, r), (n, n))
                .copy_from(&DMatrix::identity(n, n));
            let q = stacked.qr().q();
            let kernel = q.columns(r, n - r).into_owned();
            eigenvalues(&(kernel.transpose() * &closed * &kernel))?
        } else {
            Vec::new()
        };
        crate::eigen::sort_eigenvalues(&mut zeros);
        Ok(TransferFunction {
            poles,
            zeros,
            gain,
            relative_degree,
        })
    }

    /// G(i omega) at each angular frequency [rad/s].
    pub fn frequency_response(&self, omegas: &[f64]) -> Result<Vec<Complex64>> {
        let n = self.a.nrows();
        let a = self.a.map(|x| Complex64::new(x, 0.0));
        let b = self.b.map(|x| Complex64::new(x, 0.0));
        let c = self.c.map(|x| Complex64::new(x, 0.0));
        omegas
            .iter()
            .map(|&omega| {
                if !omega.is_finite() {
                    return Err(Error::argument(
                        "frequency",
                        crate::error::fmt_value(omega),
                        "must be finite [rad/s]",
                    ));
                }
                // G = c (i w I - A)^-1 b = c (i (w / k) I - A / k)^-1 b / k with
                // k = max(|w|, 1): the scaled system cannot overflow at huge w (a
                // complex division by k would square it).
                let k = omega.abs().max(1.0);
                let shifted = DMatrix::from_diagonal_element(n, n, Complex64::new(0.0, omega / k))
                    - &a * Complex64::new(1.0 / k, 0.0);
                let x = shifted.lu().solve(&b).ok_or_else(|| {
                    Error::Numerical(format!(
                        "the response is infinite at {} rad/s (a pole)",
                        crate::error::fmt_value(omega)
                    ))
                })?;
                let g = c.dot(&x) / k;
                if g.re.is_finite() && g.im.is_finite() {
                    Ok(g)
                } else {
                    Err(Error::Numerical(format!(
                        "the response is infinite at {} rad/s (a pole)",
                        crate::error::fmt_value(omega)
                    )))
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::WhippleModel;

    #[test]
    fn steer_torque_to_steer_has_the_speed_independent_zeros() {
        let model = WhippleModel::benchmark();
        for speed in [1.0, 3.0, 5.0, 8.0] {
            let tf = siso(&model, speed, "steer_torque", "steer")
                .and_then(|s| s.transfer_function())
                .expect("transfer function");
            assert_eq!(tf.relative_degree, 2);
            assert_eq!(tf.zeros.len(), 2);
            // P11(s) = M11 s^2 + g K0_11: zeros at +-sqrt(-g K0_11 / M11).
            let c = model.canonical();
            let z = (-9.81 * c.k0[(0, 0)] / c.m[(0, 0)]).sqrt();
            assert!((z - 3.1347).abs() < 1e-4);
            assert!((tf.zeros[0].re + z).abs() < 1e-9 && (tf.zeros[1].re - z).abs() < 1e-9);
            assert!(tf.zeros.iter().all(|x| x.im.abs() < 1e-9));
        }
    }

    #[test]
    fn response_matches_poles_zeros_and_gain() {
        let model = WhippleModel::benchmark();
        for output in ["roll", "steer", "yaw_rate", "heading", "lateral_position"] {
            let s = siso(&model, 4.0, "steer_torque", output).expect("siso");
            let tf = s.transfer_function().expect("tf");
            let omega = 2.7;
            let g = s.frequency_response(&[omega]).expect("response")[0];
            let jw = Complex64::new(0.0, omega);
            let num: Complex64 = tf.zeros.iter().map(|z| jw - z).product();
            let den: Complex64 = tf.poles.iter().map(|p| jw - p).product();
            let zpk = num / den * tf.gain;
            assert!((g - zpk).norm() < 1e-8 * g.norm(), "{output}: {g} vs {zpk}");
        }
    }

    #[test]
    fn kinematic_outputs_need_the_minimum_speed() {
        let model = WhippleModel::benchmark();
        for output in KINEMATIC_OUTPUTS {
            for speed in [0.0, 1e-6, -1e-5, 0.5 * MIN_KINEMATIC_SPEED] {
                let error = siso(&model, speed, "steer_torque", output).expect_err("too slow");
                assert!(error.to_string().contains(output), "{error}");
            }
            // At the minimum the zero near -v/c is where the kinematics put it:
            // r = (v delta + c delta') cos(lambda) / w gives -v/c.
            let tf = siso(&model, MIN_KINEMATIC_SPEED, "steer_torque", output)
                .and_then(|s| s.transfer_function())
                .expect("tf");
            let trail = 0.08;
            let slow = tf
                .zeros
                .iter()
                .min_by(|a, b| a.norm().total_cmp(&b.norm()))
                .expect("zero");
            let want = -MIN_KINEMATIC_SPEED / trail;
            assert!(
                (slow.re - want).abs() < 1e-9 * want.abs(),
                "{output}: {slow}"
            );
            assert!(tf.gain != 0.0, "{output}");
        }
        // States have no minimum speed.
        assert!(siso(&model, 0.0, "steer_torque", "roll").is_ok());
    }

    #[test]
    fn response_at_huge_frequencies_is_the_roll_off() {
        let model = WhippleModel::benchmark();
        let s = siso(&model, 4.0, "steer_torque", "steer").expect("siso");
        let tf = s.transfer_function().expect("tf");
        // Relative degree 2: G(i w) ~ -gain / w^2 far above every pole.
        for omega in [1e6, 1e100, 1e150] {
            let g = s.frequency_response(&[omega]).expect("response")[0];
            let want = -tf.gain / (omega * omega);
            assert!((g.re - want).abs() < 1e-6 * want.abs(), "{omega}: {g}");
        }
        let g = s.frequency_response(&[1e308]).expect("response")[0];
        assert!(g.re.is_finite() && g.im.is_finite());
    }

    #[test]
    fn unknown_names_are_named() {
        let model = WhippleModel::benchmark();
        let err = siso(&model, 4.0, "lean_torque", "roll").expect_err("no lean torque");
        assert!(err.to_string().contains("lean_torque"));
        let err = siso(&model, 4.0, "steer_torque", "pitch").expect_err("no pitch");
        assert!(err.to_string().contains("pitch") && err.to_string().contains("heading"));
    }

    // Tests added for the cargo-mutants run (issue 12).

    #[test]
    fn heading_and_lateral_position_integrate_the_yaw_rate() {
        // psi' = r and, without side slip, y' = v psi: G_psi = G_r / s and
        // G_y = v G_r / s^2 at every frequency, one more pole at the origin each.
        let model = WhippleModel::benchmark();
        let speed = 4.0;
        let omegas = [0.3, 2.7, 11.0];
        let response = |output| {
            siso(&model, speed, "steer_torque", output)
                .and_then(|s| s.frequency_response(&omegas))
                .expect(output)
        };
        let (r, psi, y) = (
            response("yaw_rate"),
            response("heading"),
            response("lateral_position"),
        );
        for (k, &omega) in omegas.iter().enumerate() {
            let jw = Complex64::new(0.0, omega);
            assert!(
                (psi[k] - r[k] / jw).norm() < 1e-10 * psi[k].norm(),
                "{omega}"
            );
            let want = r[k] * speed / (jw * jw);
            assert!((y[k] - want).norm() < 1e-10 * want.norm(), "{omega}");
        }
        let degree = |output| {
            siso(&model, speed, "steer_torque", output)
                .and_then(|s| s.transfer_function())
                .expect(output)
                .relative_degree
        };
        let r_degree = degree("yaw_rate");
        assert_eq!(degree("heading"), r_degree + 1);
        assert_eq!(degree("lateral_position"), r_degree + 2);
    }

    #[test]
    fn state_outputs_of_a_model_need_no_minimum_speed() {
        // The detailed model has the yaw rate as a state: below the kinematic
        // outputs' minimum speed it is still an output.
        let model = crate::models::DetailedModel::benchmark_with_rider();
        let speed = 0.5 * MIN_KINEMATIC_SPEED;
        let s = siso(&model, speed, "steer_torque", "yaw_rate").expect("a state");
        let k = model.state_index("yaw_rate").expect("state");
        assert_eq!(s.c[k], 1.0);
        assert_eq!(s.c.sum(), 1.0);
    }

    /// (A, b, c) → (t T A T^T, s_b T b, s_c T c) with an orthogonal T: the same
    /// transfer function in other state coordinates, input and output units and
    /// time unit (poles and zeros times t, gain times s_b s_c t^(r-1)).
    fn transformed(s: &Siso, s_b: f64, s_c: f64, t: f64) -> Siso {
        let n = s.a.nrows();
        let m = DMatrix::from_fn(n, n, |i, j| ((i * 7 + j * 3) as f64).sin() + 0.1 * i as f64);
        let rotation = m.qr().q();
        Siso {
            a: &rotation * &s.a * rotation.transpose() * t,
            b: &rotation * &s.b * s_b,
            c: &rotation * &s.c * s_c,
        }
    }

    #[test]
    fn transfer_function_is_independent_of_coordinates_and_units() {
        // Markov parameters that are zero in exact arithmetic (c b for roll from
        // steer torque; c b and c A b for the lateral position) become rounding
        // noise in rotated coordinates; the relative threshold must still find the
        // relative degree, whatever the scales of b, c and A.
        let model = WhippleModel::benchmark();
        for output in ["roll", "lateral_position"] {
            let base = siso(&model, 4.0, "steer_torque", output).expect("siso");
            let want = base.transfer_function().expect("tf");
            for (s_b, s_c, t) in [
                (1.0, 1.0, 1.0),
                (1e-12, 1e-12, 1.0),
                (1e-12, 1e-6, 1.0),
                (1e6, 1e-7, 1.0),
                (1e-6, 1e6, 1.0),
                (1.0, 1.0, 1e4),
                (1.0, 1.0, 1e-3),
            ] {
                let case = format!("{output} s_b {s_b} s_c {s_c} t {t}");
                let tf = transformed(&base, s_b, s_c, t)
                    .transfer_function()
                    .expect("tf");
                assert_eq!(tf.relative_degree, want.relative_degree, "{case}");
                assert_eq!(tf.zeros.len(), want.zeros.len(), "{case}");
                let r = want.relative_degree as i32;
                let gain = want.gain * s_b * s_c * t.powi(r - 1);
                assert!((tf.gain - gain).abs() < 1e-8 * gain.abs(), "{case}");
                // Nearest match: the double pole at the origin of the lateral
                // position (psi and y integrators) splits by ~sqrt(eps |A|).
                for (got, want) in [(&tf.poles, &want.poles), (&tf.zeros, &want.zeros)] {
                    assert_eq!(got.len(), want.len(), "{case}");
                    for w in want {
                        let nearest = got
                            .iter()
                            .map(|g| (g - w * t).norm())
                            .fold(f64::INFINITY, f64::min);
                        assert!(nearest < 1e-6 * w.norm().max(1.0) * t, "{case}: {w}");
                    }
                }
            }
        }
    }

    /// Every model with every input and output it offers, at `speed`.
    fn every_pair(speed: f64) -> Vec<(String, String, String, Siso)> {
        let models: [Box<dyn LinearModel>; 3] = [
            Box::new(WhippleModel::benchmark()),
            Box::new(crate::models::ExtendedModel::benchmark_with_rider()),
            Box::new(crate::models::DetailedModel::benchmark_with_rider()),
        ];
        let mut out = Vec::new();
        for model in &models {
            for input in model.input_names() {
                for output in output_names(model.as_ref()) {
                    let s = siso(model.as_ref(), speed, input, &output).expect("siso");
                    out.push((model.name().to_string(), input.to_string(), output, s));
                }
            }
        }
        out
    }

    #[test]
    fn integrators_of_heading_and_lateral_position_are_exactly_at_the_origin() {
        // Issue 17: at 4.5 m/s (self-stable) the double pole of the lateral
        // position came out as +-2.5e-8, a spurious unstable pole.
        for speed in [1.0, 4.5, 5.5, 8.0] {
            for (model, input, output, s) in every_pair(speed) {
                let tf = s.transfer_function().expect("tf");
                let want = match output.as_str() {
                    "heading" => 1,
                    "lateral_position" => 2,
                    _ => 0,
                };
                let case = format!("{model} {input} -> {output} at {speed}");
                assert_eq!(s.origin_integrators(), want, "{case}");
                let at_origin = tf.poles.iter().filter(|p| p.norm() == 0.0).count();
                assert_eq!(at_origin, want, "{case}: {:?}", tf.poles);
                // The other poles are the model's own eigenvalues, none near 0.
                assert!(
                    tf.poles.iter().all(|p| p.norm() == 0.0 || p.norm() > 1e-6),
                    "{case}: {:?}",
                    tf.poles
                );
                if (4.5..=5.5).contains(&speed) && model == "whipple" {
                    assert!(tf.poles.iter().all(|p| p.re <= 0.0), "{case}");
                }
            }
        }
    }

    #[test]
    fn rate_outputs_have_a_zero_exactly_at_the_origin() {
        // roll_rate = s roll: the zeros of the roll and one at the origin, the
        // gain of the roll's and a relative degree one lower.
        for (model, input, output, s) in every_pair(4.0) {
            let Some(state) = output.strip_suffix("_rate") else {
                continue;
            };
            let case = format!("{model} {input} -> {output}");
            let tf = s.transfer_function().expect("tf");
            let states = every_pair(4.0);
            let Some((_, _, _, base)) = states
                .iter()
                .find(|(m, i, o, _)| *m == model && *i == input && o == state)
            else {
                // yaw_rate: not the derivative of a state.
                assert!(tf.zeros.iter().all(|z| z.norm() != 0.0), "{case}");
                continue;
            };
            let base = base.transfer_function().expect("tf");
            if base.gain == 0.0 {
                assert_eq!(tf.gain, 0.0, "{case}");
                continue;
            }
            let at_origin = tf.zeros.iter().filter(|z| z.norm() == 0.0).count();
            assert_eq!(at_origin, 1, "{case}: {:?}", tf.zeros);
            assert_eq!(tf.zeros.len(), base.zeros.len() + 1, "{case}");
            assert_eq!(tf.relative_degree + 1, base.relative_degree, "{case}");
            assert_eq!(tf.gain, base.gain, "{case}");
        }
    }

    #[test]
    fn zeros_of_the_kernel_restriction_equal_the_frequency_response() {
        // G(i w) = gain prod(i w - z) / prod(i w - p) for every pair of every
        // model: the zeros and the exact origin roots are the realisation's.
        for (model, input, output, s) in every_pair(4.5) {
            let tf = s.transfer_function().expect("tf");
            if tf.gain == 0.0 {
                continue;
            }
            for omega in [0.37, 3.1, 17.0] {
                let g = s.frequency_response(&[omega]).expect("response")[0];
                let jw = Complex64::new(0.0, omega);
                let num: Complex64 = tf.zeros.iter().map(|z| jw - z).product();
                let den: Complex64 = tf.poles.iter().map(|p| jw - p).product();
                let zpk = num / den * tf.gain;
                assert!(
                    (g - zpk).norm() < 1e-8 * g.norm(),
                    "{model} {input} -> {output} at {omega}: {g} vs {zpk}"
                );
            }
        }
    }

    #[test]
    fn a_cycle_of_derivative_rows_does_not_recurse_for_ever() {
        // x0' = x1, x1' = x0, both unreachable from u (x2' = u): the output x1
        // is the derivative of x0, whose output x0 is the derivative of x1.
        let s = Siso {
            a: DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0]),
            b: DVector::from_column_slice(&[0.0, 0.0, 1.0]),
            c: DVector::from_column_slice(&[0.0, 1.0, 0.0]),
        };
        let tf = s.transfer_function().expect("tf");
        assert_eq!(tf.gain, 0.0);
    }

    #[test]
    fn an_input_that_reaches_nothing_has_a_zero_transfer_function() {
        let model = WhippleModel::benchmark();
        let mut s = siso(&model, 4.0, "steer_torque", "roll").expect("siso");
        s.b.fill(0.0);
        let tf = s.transfer_function().expect("tf");
        assert_eq!((tf.gain, tf.relative_degree), (0.0, 4));
        assert!(tf.zeros.is_empty());
        assert_eq!(tf.poles.len(), 4);
    }
}
