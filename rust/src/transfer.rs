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
    /// Poles, zeros and gain. The zeros are the eigenvalues of the output-zeroing
    /// closed loop A - b (c A^(r-1) b)^-1 c A^r, less the r eigenvalues it has
    /// at the origin (the chain of integrators y, y', ..., y^(r-1)); r is the
    /// relative degree, the first k with c A^(k-1) b != 0.
    pub fn transfer_function(&self) -> Result<TransferFunction> {
        let n = self.a.nrows();
        let poles = eigenvalues(&self.a)?;
        let a_norm = self.a.norm().max(1.0);
        let scale = self.b.norm() * self.c.norm();
        // row_k = c A^k, built up so that c A^(r-1) b and c A^r are at hand.
        let mut row = self.c.transpose();
        let mut found = None;
        for k in 0..n {
            let markov = (&row * &self.b)[(0, 0)];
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
        let mut candidates = eigenvalues(&closed)?;
        candidates.sort_by(|x, y| x.norm().total_cmp(&y.norm()));
        let mut zeros: Vec<Complex64> = candidates.into_iter().skip(relative_degree).collect();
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
