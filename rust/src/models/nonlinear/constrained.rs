//! The numerical part every nonlinear plant of this folder shares: a bicycle whose
//! generated equations are Kane's over all its coordinate rates, M u' = f + Aᵀλ,
//! with the five contact constraints A u = 0 (A u' + b = 0) and pitch fixed by the
//! front contact's height h(roll, pitch, steer) = 0.
//!
//! - [`solve_pitch`]: pitch by Newton's method from a guess;
//! - [`Layout`]: which rates are independent (roll, steer, ..., rear wheel last)
//!   and which dependent (x, y, yaw, pitch, front wheel): the dependent rates from
//!   the independent ones, the equations projected onto the independent rates
//!   (which removes the contact forces), with the speed held or free;
//! - [`contact_error`]: the error for a state from outside that is off the contact;
//! - [`central_differences`]: the linearisation's fourth-order stencil.

use nalgebra::{Const, DimMin, SMatrix};

use super::whipple::SpeedMode;
use crate::error::{fmt_value, Error, Result};
use crate::models::StateSpace;
use crate::params::WhippleParameters;

/// Newton iterations for pitch before the solve counts as failed; from a nearby
/// pitch it converges quadratically in 3–5.
const PITCH_ITERATIONS: usize = 50;
/// The pitch solve stops when a step is below this [rad].
const PITCH_STEP_TOLERANCE: f64 = 1e-15;
/// A converged pitch leaves the front contact this close to the ground at most [m].
const PITCH_HEIGHT_TOLERANCE: f64 = 1e-12;
/// The physical branch of the pitch solution lies within ±this [rad].
const PITCH_LIMIT: f64 = std::f64::consts::FRAC_PI_2;
/// Step of the central differences of the linearisations [rad, rad/s, N m]: with
/// the fourth-order stencil the truncation error is of order h⁴, the rounding
/// error of order 1e-16/h, both below 1e-11 relative.
const LINEARISATION_STEP: f64 = 1e-3;

/// LU factors of the constraints' columns of the dependent rates.
pub(crate) type DependentLu = nalgebra::LU<f64, nalgebra::U5, nalgebra::U5>;

/// The pitch [rad] at which `height` (pitch ↦ [h, dh/dpitch] at fixed roll and
/// steer) is zero, by Newton's method from `guess`; the error names `roll` and
/// `steer` when no pitch within ±π/2 is found.
pub(crate) fn solve_pitch(
    height: impl Fn(f64) -> [f64; 2],
    roll: f64,
    steer: f64,
    guess: f64,
) -> Result<f64> {
    for (name, value) in [("roll", roll), ("steer", steer), ("pitch", guess)] {
        if !value.is_finite() {
            return Err(Error::argument(name, fmt_value(value), "must be finite"));
        }
    }
    let failed = || {
        Error::Numerical(format!(
            "no pitch puts the front wheel on the ground at roll = {} rad, steer = {} rad",
            fmt_value(roll),
            fmt_value(steer)
        ))
    };
    let mut pitch = guess;
    for _ in 0..PITCH_ITERATIONS {
        let [h, dh] = height(pitch);
        let step = h / dh;
        if !step.is_finite() {
            return Err(failed());
        }
        pitch -= step;
        if pitch.abs() > PITCH_LIMIT {
            return Err(failed());
        }
        if step.abs() <= PITCH_STEP_TOLERANCE * pitch.abs().max(1.0) {
            break;
        }
    }
    if height(pitch)[0].abs() > PITCH_HEIGHT_TOLERANCE {
        return Err(failed());
    }
    Ok(pitch)
}

/// The error for a state from outside whose front wheel is `height` [m] from the
/// ground (positive down) at its own `pitch`; `solved` is the pitch that would put
/// it on the ground, if any.
pub(crate) fn contact_error(height: f64, pitch: f64, solved: Result<f64>) -> Error {
    let reason = match solved {
        Ok(solved) => format!(
            "puts the front wheel {} m off the ground (the contact needs pitch = {} rad at this roll and steer)",
            fmt_value(-height),
            fmt_value(solved)
        ),
        Err(_) => format!(
            "puts the front wheel {} m off the ground, and no pitch puts it on the ground at this roll and steer",
            fmt_value(-height)
        ),
    };
    Error::argument("pitch", fmt_value(pitch), &reason)
}

/// An error unless both wheel radii are positive (a wheel of radius zero cannot
/// roll), naming the radius.
pub(crate) fn require_rolling_wheels(parameters: &WhippleParameters) -> Result<()> {
    for (name, value) in [("rR", parameters.r_r), ("rF", parameters.r_f)] {
        if value <= 0.0 {
            return Err(Error::InvalidParameter {
                name: name.into(),
                value,
                reason: "must be positive for the nonlinear bicycle (its wheels roll)".into(),
            });
        }
    }
    Ok(())
}

/// A fixed-length array from a slice, or an error naming `name`, its length and
/// the entries it must have.
pub(crate) fn fixed<const N: usize>(
    name: &str,
    values: &[f64],
    names: &[&str; N],
) -> Result<[f64; N]> {
    values.try_into().map_err(|_| {
        Error::argument(
            name,
            format!("{} entries", values.len()),
            &format!("must have {N} entries ({})", names.join(", ")),
        )
    })
}

/// An error unless every value is finite, naming the first that is not.
pub(crate) fn require_finite(names: &[&str], values: &[f64]) -> Result<()> {
    for (name, value) in names.iter().zip(values) {
        if !value.is_finite() {
            return Err(Error::argument(name, fmt_value(*value), "must be finite"));
        }
    }
    Ok(())
}

/// Which of a plant's coordinate rates are independent (`NI` of them, the rear
/// wheel's last) and which five the contact constraints make dependent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Layout<const NI: usize> {
    /// Positions of the independent rates among all rates; the rear wheel's last.
    pub independent: [usize; NI],
    /// Positions of the dependent rates (x, y, yaw, pitch, front wheel).
    pub dependent: [usize; 5],
}

/// The projected equations' solution at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Projected<const NI: usize> {
    /// The independent rates' accelerations (the rear wheel's zero when held).
    pub accelerations: [f64; NI],
    /// The drive torque [N m]: computed when held, the input's when free.
    pub drive_torque: f64,
}

impl<const NI: usize> Layout<NI>
where
    Const<NI>: DimMin<Const<NI>, Output = Const<NI>>,
{
    /// The LU factors of the constraints' dependent columns and the independent
    /// columns.
    pub(crate) fn split<const N: usize>(
        &self,
        a: &[[f64; N]; 5],
    ) -> Result<(DependentLu, SMatrix<f64, 5, NI>)> {
        let dependent = SMatrix::<f64, 5, 5>::from_fn(|r, k| a[r][self.dependent[k]]);
        if !dependent.iter().all(|v| v.is_finite()) {
            return Err(singular());
        }
        let independent = SMatrix::<f64, 5, NI>::from_fn(|r, k| a[r][self.independent[k]]);
        Ok((dependent.lu(), independent))
    }

    /// All rates from the independent ones, on the constraints `a` (A u = 0).
    pub(crate) fn rates<const N: usize>(
        &self,
        a: &[[f64; N]; 5],
        independent: &[f64; NI],
    ) -> Result<[f64; N]> {
        self.complete(a, &[0.0; 5], independent)
    }

    /// All accelerations from the independent ones: A u' + b = 0 for the dependent.
    pub(crate) fn accelerations<const N: usize>(
        &self,
        a: &[[f64; N]; 5],
        b: &[f64; 5],
        independent: &[f64; NI],
    ) -> Result<[f64; N]> {
        self.complete(a, b, independent)
    }

    /// The vector x with the independent entries given and the dependent ones
    /// from A x + b = 0.
    fn complete<const N: usize>(
        &self,
        a: &[[f64; N]; 5],
        b: &[f64; 5],
        independent: &[f64; NI],
    ) -> Result<[f64; N]> {
        let (dependent, _) = self.split(a)?;
        let mut x = [0.0; N];
        for (k, &i) in self.independent.iter().enumerate() {
            x[i] = independent[k];
        }
        let rhs = SMatrix::<f64, 5, 1>::from_fn(|r, _| {
            -b[r]
                - self
                    .independent
                    .iter()
                    .map(|&i| a[r][i] * x[i])
                    .sum::<f64>()
        });
        let solved = dependent.solve(&rhs).ok_or_else(singular)?;
        for (k, &i) in self.dependent.iter().enumerate() {
            x[i] = solved[k];
        }
        Ok(x)
    }

    /// Kane's equations `mass` u' = `forcing` + Aᵀλ projected onto the independent
    /// rates with u = C u_i, u' = C u_i' + d (A d = −b), which removes the contact
    /// forces λ: (Cᵀ M C) u_i' = Cᵀ (f − M d). Held speed: the rear wheel's
    /// acceleration is zero and the drive torque, whose generalised force is −1 per
    /// N m on the rear wheel's rate alone, the last equation's unknown (`forcing`
    /// must then be without it); free: `drive_torque` is the input's.
    pub(crate) fn project<const N: usize>(
        &self,
        constraint: &[[f64; N]; 5],
        bias: &[f64; 5],
        mass: &[[f64; N]; N],
        forcing: &[f64; N],
        speed: SpeedMode,
        drive_torque: f64,
    ) -> Result<Projected<NI>> {
        let (dependent, independent) = self.split(constraint)?;
        // C's dependent rows: −A_dep⁻¹ A_ind; d's dependent entries: −A_dep⁻¹ b.
        let c_dep = dependent.solve(&(-independent)).ok_or_else(singular)?;
        let d_dep = dependent
            .solve(&SMatrix::<f64, 5, 1>::from_fn(|r, _| -bias[r]))
            .ok_or_else(singular)?;
        let mut c = SMatrix::<f64, N, NI>::zeros();
        let mut d = SMatrix::<f64, N, 1>::zeros();
        for (k, &i) in self.independent.iter().enumerate() {
            c[(i, k)] = 1.0;
        }
        for (k, &i) in self.dependent.iter().enumerate() {
            c.set_row(i, &c_dep.row(k));
            d[i] = d_dep[k];
        }
        let m = SMatrix::<f64, N, N>::from_fn(|r, k| mass[r][k]);
        let f = SMatrix::<f64, N, 1>::from_column_slice(forcing);
        let reduced_mass = c.transpose() * m * c;
        let rhs = c.transpose() * (f - m * d);
        let last = NI - 1;
        let reduced_singular = || Error::SingularMassMatrix("the reduced mass matrix".into());
        let (accelerations, drive_torque) = match speed {
            SpeedMode::Free => {
                let solved = reduced_mass.lu().solve(&rhs).ok_or_else(reduced_singular)?;
                (std::array::from_fn(|k| solved[k]), drive_torque)
            }
            SpeedMode::Held => {
                // The first NI − 1 equations with the rear wheel's acceleration
                // zero: the block system, with the last row and column made the
                // identity's (the solve then leaves the rear wheel at zero).
                let mut block = reduced_mass;
                let mut block_rhs = rhs;
                for k in 0..NI {
                    block[(last, k)] = 0.0;
                    block[(k, last)] = 0.0;
                }
                block[(last, last)] = 1.0;
                block_rhs[last] = 0.0;
                let solved = block.lu().solve(&block_rhs).ok_or_else(reduced_singular)?;
                // The last equation: M_r[last, :] u_i' = rhs[last] − T.
                let torque = rhs[last]
                    - (0..last)
                        .map(|k| reduced_mass[(last, k)] * solved[k])
                        .sum::<f64>();
                let mut accelerations: [f64; NI] = std::array::from_fn(|k| solved[k]);
                accelerations[last] = 0.0;
                (accelerations, torque)
            }
        };
        Ok(Projected {
            accelerations,
            drive_torque,
        })
    }
}

fn singular() -> Error {
    Error::Numerical(
        "the contact constraints do not determine the dependent rates (singular configuration)"
            .into(),
    )
}

/// States and inputs ↦ the states' derivative.
pub(crate) type Dynamics<'a> = dyn Fn(&[f64], &[f64]) -> Result<Vec<f64>> + 'a;

/// (A, B) of `f` (states, inputs ↦ state derivative, `nx` and `nu` entries) at
/// zero, by fourth-order central differences with [`LINEARISATION_STEP`].
pub(crate) fn central_differences(nx: usize, nu: usize, f: &Dynamics) -> Result<StateSpace> {
    let h = LINEARISATION_STEP;
    let column = |j: usize, of_input: bool| -> Result<Vec<f64>> {
        let g = |s: f64| -> Result<Vec<f64>> {
            let mut x = vec![0.0; nx];
            let mut u = vec![0.0; nu];
            if of_input {
                u[j] = s;
            } else {
                x[j] = s;
            }
            f(&x, &u)
        };
        let (p2, p1, m1, m2) = (g(2.0 * h)?, g(h)?, g(-h)?, g(-2.0 * h)?);
        Ok((0..nx)
            .map(|r| (-p2[r] + 8.0 * p1[r] - 8.0 * m1[r] + m2[r]) / (12.0 * h))
            .collect())
    };
    let mut a = nalgebra::DMatrix::zeros(nx, nx);
    for j in 0..nx {
        a.set_column(j, &nalgebra::DVector::from_vec(column(j, false)?));
    }
    let mut b = nalgebra::DMatrix::zeros(nx, nu);
    for j in 0..nu {
        b.set_column(j, &nalgebra::DVector::from_vec(column(j, true)?));
    }
    Ok(StateSpace { a, b })
}
