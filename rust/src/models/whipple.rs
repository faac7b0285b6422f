//! The Carvallo–Whipple bicycle linearised about upright straight running, in the
//! benchmark form of Meijaard et al. (2007):
//!
//! M q'' + v C1 q' + (g K0 + v^2 K2) q = f,   q = [roll, steer],   f = [roll torque, steer torque].
//!
//! In the paper this is the rider's internal model.

use nalgebra::{DMatrix, DVector, Matrix2};
use num_complex::Complex64;

use super::{check_mass_matrix, LinearModel, StateSpace};
use crate::error::Result;
use crate::params::WhippleParameters;

/// The canonical coefficient matrices of the benchmark equations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CanonicalMatrices {
    /// Mass matrix M [kg m^2].
    pub m: Matrix2<f64>,
    /// Velocity-dependent damping C1 (multiplied by v) [kg m].
    pub c1: Matrix2<f64>,
    /// Gravity stiffness K0 (multiplied by g) [kg m].
    pub k0: Matrix2<f64>,
    /// Velocity-dependent stiffness K2 (multiplied by v^2) [kg].
    pub k2: Matrix2<f64>,
}

impl CanonicalMatrices {
    /// The closed-form expressions of Meijaard et al. (2007), Appendix A.
    pub fn from_parameters(p: &WhippleParameters) -> Self {
        let (sin_lam, cos_lam) = p.lam.sin_cos();
        // Wheels are axisymmetric: the zz moment equals the xx moment.
        let (i_rzz, i_fzz) = (p.i_rxx, p.i_fxx);

        // The whole bicycle T.
        let m_t = p.m_r + p.m_b + p.m_h + p.m_f;
        let x_t = (p.x_b * p.m_b + p.x_h * p.m_h + p.w * p.m_f) / m_t;
        let z_t = (-p.r_r * p.m_r + p.z_b * p.m_b + p.z_h * p.m_h - p.r_f * p.m_f) / m_t;
        let i_txx = p.i_rxx
            + p.i_bxx
            + p.i_hxx
            + p.i_fxx
            + p.m_r * p.r_r.powi(2)
            + p.m_b * p.z_b.powi(2)
            + p.m_h * p.z_h.powi(2)
            + p.m_f * p.r_f.powi(2);
        let i_txz =
            p.i_bxz + p.i_hxz - p.m_b * p.x_b * p.z_b - p.m_h * p.x_h * p.z_h + p.m_f * p.w * p.r_f;
        let i_tzz = i_rzz
            + p.i_bzz
            + p.i_hzz
            + i_fzz
            + p.m_b * p.x_b.powi(2)
            + p.m_h * p.x_h.powi(2)
            + p.m_f * p.w.powi(2);

        // The front assembly A = front frame H + front wheel F.
        // A massless front assembly has no centre of mass; every term that uses it is
        // then multiplied by its zero mass, so any finite point will do.
        let m_a = p.m_h + p.m_f;
        let (x_a, z_a) = if m_a > 0.0 {
            (
                (p.x_h * p.m_h + p.w * p.m_f) / m_a,
                (p.z_h * p.m_h - p.r_f * p.m_f) / m_a,
            )
        } else {
            (p.w, 0.0)
        };
        let i_axx =
            p.i_hxx + p.i_fxx + p.m_h * (p.z_h - z_a).powi(2) + p.m_f * (p.r_f + z_a).powi(2);
        let i_axz =
            p.i_hxz - p.m_h * (p.x_h - x_a) * (p.z_h - z_a) + p.m_f * (p.w - x_a) * (p.r_f + z_a);
        let i_azz = p.i_hzz + i_fzz + p.m_h * (p.x_h - x_a).powi(2) + p.m_f * (p.w - x_a).powi(2);

        // Perpendicular distance of the front assembly's centre of mass ahead of the
        // steer axis, and its inertias about the steer axis.
        let u_a = (x_a - p.w - p.c) * cos_lam - z_a * sin_lam;
        let i_all = m_a * u_a.powi(2)
            + i_axx * sin_lam.powi(2)
            + 2.0 * i_axz * sin_lam * cos_lam
            + i_azz * cos_lam.powi(2);
        let i_alx = -m_a * u_a * z_a + i_axx * sin_lam + i_axz * cos_lam;
        let i_alz = m_a * u_a * x_a + i_axz * sin_lam + i_azz * cos_lam;

        let mu = p.c / p.w * cos_lam;
        // Gyrostatic coefficients; a wheel of zero radius has zero spin inertia
        // (validated), and Iyy/r tends to zero with it (Kooijman et al. 2011).
        let gyrostatic = |i_yy: f64, r: f64| if i_yy == 0.0 { 0.0 } else { i_yy / r };
        let s_r = gyrostatic(p.i_ryy, p.r_r);
        let s_f = gyrostatic(p.i_fyy, p.r_f);
        let s_t = s_r + s_f;
        let s_a = m_a * u_a + mu * m_t * x_t;

        let m12 = i_alx + mu * i_txz;
        let m = Matrix2::new(
            i_txx,
            m12,
            m12,
            i_all + 2.0 * mu * i_alz + mu.powi(2) * i_tzz,
        );
        let k0 = Matrix2::new(m_t * z_t, -s_a, -s_a, -s_a * sin_lam);
        let k2 = Matrix2::new(
            0.0,
            (s_t - m_t * z_t) / p.w * cos_lam,
            0.0,
            (s_a + s_f * sin_lam) / p.w * cos_lam,
        );
        let c1 = Matrix2::new(
            0.0,
            mu * s_t + s_f * cos_lam + i_txz / p.w * cos_lam - mu * m_t * z_t,
            -(mu * s_t + s_f * cos_lam),
            i_alz / p.w * cos_lam + mu * (s_a + i_tzz / p.w * cos_lam),
        );
        CanonicalMatrices { m, c1, k0, k2 }
    }
}

/// The Whipple benchmark model with inputs [roll torque, steer torque].
#[derive(Debug, Clone, PartialEq)]
pub struct WhippleModel {
    parameters: WhippleParameters,
    matrices: CanonicalMatrices,
    /// M^-1 and its products with g K0, K2 and C1: A(v) depends on speed only
    /// through v and v^2, so sweeps need no solve per speed.
    m_inv: Matrix2<f64>,
    m_inv_g_k0: Matrix2<f64>,
    m_inv_k2: Matrix2<f64>,
    m_inv_c1: Matrix2<f64>,
}

const STATES: [&str; 4] = ["roll", "steer", "roll_rate", "steer_rate"];
const INPUTS: [&str; 2] = ["roll_torque", "steer_torque"];

impl WhippleModel {
    /// Validates the parameters and builds the canonical matrices; fails when the
    /// mass matrix is singular or not positive definite.
    pub fn new(parameters: WhippleParameters) -> Result<Self> {
        parameters.validate()?;
        let matrices = CanonicalMatrices::from_parameters(&parameters);
        check_mass_matrix(&to_dmatrix(&matrices.m))?;
        Self::from_matrices(parameters, matrices)
    }

    fn from_matrices(parameters: WhippleParameters, matrices: CanonicalMatrices) -> Result<Self> {
        let m_inv = matrices.m.try_inverse().ok_or_else(|| {
            crate::Error::SingularMassMatrix("the mass matrix cannot be inverted".into())
        })?;
        Ok(WhippleModel {
            parameters,
            matrices,
            m_inv,
            m_inv_g_k0: m_inv * matrices.k0 * parameters.g,
            m_inv_k2: m_inv * matrices.k2,
            m_inv_c1: m_inv * matrices.c1,
        })
    }

    /// The published benchmark bicycle.
    pub fn benchmark() -> Self {
        Self::new(WhippleParameters::benchmark())
            .expect("the benchmark parameters are valid (tested)") // ok: constant input
    }

    /// The parameters the model was built from.
    pub fn parameters(&self) -> &WhippleParameters {
        &self.parameters
    }

    /// M, C1, K0, K2.
    pub fn canonical(&self) -> &CanonicalMatrices {
        &self.matrices
    }

    /// Damping v C1 and stiffness g K0 + v^2 K2 at a speed.
    pub fn damping_stiffness(&self, speed: f64) -> (Matrix2<f64>, Matrix2<f64>) {
        let CanonicalMatrices { c1, k0, k2, .. } = self.matrices;
        (c1 * speed, k0 * self.parameters.g + k2 * speed.powi(2))
    }

    /// Yaw rate of the rear frame for a steer angle and rate at a speed, from the
    /// no-slip kinematics: r = (v delta + c delta') cos(lam) / w.
    pub fn kinematic_yaw_rate(&self, speed: f64, steer: f64, steer_rate: f64) -> f64 {
        let p = &self.parameters;
        (speed * steer + p.c * steer_rate) * p.lam.cos() / p.w
    }
}

fn to_dmatrix(m: &Matrix2<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(2, 2, |i, j| m[(i, j)])
}

impl LinearModel for WhippleModel {
    fn name(&self) -> &'static str {
        "whipple"
    }

    fn state_names(&self) -> &'static [&'static str] {
        &STATES
    }

    fn input_names(&self) -> &'static [&'static str] {
        &INPUTS
    }

    fn whipple_reduction(&self) -> WhippleParameters {
        self.parameters
    }

    fn gravity(&self) -> f64 {
        self.parameters.g
    }

    fn system_lean_row(&self) -> DVector<f64> {
        let k0 = &self.matrices.k0;
        DVector::from_column_slice(&[1.0, k0[(0, 1)] / k0[(0, 0)], 0.0, 0.0])
    }

    fn state_space(&self, speed: f64) -> Result<StateSpace> {
        self.check_speed(speed)?;
        let lower_left = -(self.m_inv_g_k0 + self.m_inv_k2 * speed.powi(2));
        let lower_right = -(self.m_inv_c1 * speed);
        let mut a = DMatrix::zeros(4, 4);
        a[(0, 2)] = 1.0;
        a[(1, 3)] = 1.0;
        a.fixed_view_mut::<2, 2>(2, 0).copy_from(&lower_left);
        a.fixed_view_mut::<2, 2>(2, 2).copy_from(&lower_right);
        let mut b = DMatrix::zeros(4, 2);
        b.fixed_view_mut::<2, 2>(2, 0).copy_from(&self.m_inv);
        Ok(StateSpace { a, b })
    }

    fn coefficient_matrices(&self) -> Vec<(&'static str, DMatrix<f64>)> {
        let c = &self.matrices;
        vec![
            ("M", to_dmatrix(&c.m)),
            ("C1", to_dmatrix(&c.c1)),
            ("K0", to_dmatrix(&c.k0)),
            ("K2", to_dmatrix(&c.k2)),
        ]
    }

    /// r = (v delta + c delta') cos(lam) / w.
    fn yaw_rate_row(&self, speed: f64) -> Result<DVector<f64>> {
        self.check_speed(speed)?;
        let p = &self.parameters;
        let scale = p.lam.cos() / p.w;
        Ok(DVector::from_column_slice(&[
            0.0,
            speed * scale,
            0.0,
            p.c * scale,
        ]))
    }

    /// Weave is the oscillatory pair (or, below the speed where it forms, the two
    /// largest real roots that merge into it); of the other two real roots the
    /// more negative is caster, the other capsize.
    fn mode_names(&self, _speed: f64, eigenvalues: &[Complex64]) -> Result<Vec<&'static str>> {
        Ok(name_whipple_modes(eigenvalues))
    }
}

/// Mode names for four eigenvalues sorted by real part, then imaginary part.
pub(crate) fn name_whipple_modes(eigenvalues: &[Complex64]) -> Vec<&'static str> {
    let n = eigenvalues.len();
    let mut names = vec!["caster"; n];
    let complex: Vec<usize> = (0..n).filter(|&i| eigenvalues[i].im != 0.0).collect();
    let real: Vec<usize> = (0..n).filter(|&i| eigenvalues[i].im == 0.0).collect();
    // The oscillatory pair of highest frequency is weave; a second pair (possible
    // for unusual designs) is called "oscillatory". Without any pair, the two
    // largest real roots are the ones that merge into weave as speed grows.
    let top = complex
        .iter()
        .copied()
        .max_by(|&a, &b| eigenvalues[a].im.total_cmp(&eigenvalues[b].im));
    let weave: Vec<usize> = match top {
        None => real.iter().rev().take(2).copied().collect(),
        Some(top) => complex
            .iter()
            .copied()
            .filter(|&i| eigenvalues[i].re == eigenvalues[top].re)
            .filter(|&i| eigenvalues[i].im.abs() == eigenvalues[top].im)
            .collect(),
    };
    for &i in &complex {
        names[i] = "oscillatory";
    }
    for &i in &weave {
        names[i] = "weave";
    }
    let rest: Vec<usize> = real
        .iter()
        .copied()
        .filter(|i| !weave.contains(i))
        .collect();
    // `rest` is ascending in real part: the first is caster, the next capsize.
    for (rank, &i) in rest.iter().enumerate() {
        names[i] = if rank == 0 && rest.len() > 1 {
            "caster"
        } else {
            "capsize"
        };
    }
    names
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn benchmark_matrices_match_meijaard_2007() {
        let m = WhippleModel::benchmark();
        let c = m.canonical();
        let expect_m = Matrix2::new(
            80.81722,
            2.31941332208709,
            2.31941332208709,
            0.29784188199686,
        );
        let expect_c1 = Matrix2::new(0.0, 33.86641391492494, -0.85035641456978, 1.68540397397560);
        let expect_k0 = Matrix2::new(
            -80.95,
            -2.59951685249872,
            -2.59951685249872,
            -0.80329488458618,
        );
        let expect_k2 = Matrix2::new(0.0, 76.59734589573222, 0.0, 2.65431523794604);
        for (got, want) in [
            (c.m, expect_m),
            (c.c1, expect_c1),
            (c.k0, expect_k0),
            (c.k2, expect_k2),
        ] {
            for (g, w) in got.iter().zip(want.iter()) {
                assert_relative_eq!(*g, *w, max_relative = 1e-12, epsilon = 1e-14);
            }
        }
    }

    #[test]
    fn state_space_equals_the_second_order_form() {
        let m = WhippleModel::benchmark();
        for speed in [0.0, 2.5, 7.0] {
            let (damping, stiffness) = m.damping_stiffness(speed);
            let general = super::super::second_order_state_space(
                &to_dmatrix(&m.canonical().m),
                &to_dmatrix(&damping),
                &to_dmatrix(&stiffness),
                &DMatrix::identity(2, 2),
            )
            .expect("state space");
            let fast = m.state_space(speed).expect("state space");
            assert!((general.a - fast.a).norm() < 1e-12);
            assert!((general.b - fast.b).norm() < 1e-14);
        }
    }

    #[test]
    fn yaw_rate_row_follows_from_the_front_wheel_geometry() {
        // Against the no-slip yaw rate of the 3-D wheel geometry (test_support), on
        // the benchmark and on a bicycle with other w, c, lam and rF; the finite
        // differences are good to ~1e-9 of the entries.
        let other = WhippleParameters {
            w: 1.3,
            c: -0.04,
            lam: 0.45,
            r_f: 0.5,
            ..WhippleParameters::benchmark()
        };
        for p in [WhippleParameters::benchmark(), other] {
            let m = WhippleModel::new(p).expect("model");
            for speed in [0.0, 4.0, -2.5] {
                let row = m.yaw_rate_row(speed).expect("row");
                for x in [[0.1, 0.02, -0.3, 0.5], [-0.7, 0.3, 0.9, -0.2]] {
                    let want = crate::models::test_support::geometric_yaw_rate(&p, speed, x);
                    let got = row.dot(&DVector::from_column_slice(&x));
                    assert!((got - want).abs() < 1e-8, "v {speed} {x:?}: {got} {want}");
                    assert!(
                        (m.kinematic_yaw_rate(speed, x[1], x[3]) - want).abs() < 1e-8,
                        "v {speed} {x:?}"
                    );
                }
            }
        }
        let m = WhippleModel::benchmark();
        assert_eq!(m.lateral_velocity_row(), DVector::zeros(4));
    }

    #[test]
    fn singular_mass_matrix_is_rejected() {
        // A massless, inertia-free front assembly with a vertical steer axis through
        // its (absent) centre of mass leaves nothing to resist steer acceleration.
        let p = WhippleParameters {
            c: 0.0,
            m_h: 0.0,
            m_f: 0.0,
            i_hxx: 1e-100,
            i_hyy: 1e-100,
            i_hzz: 1e-100,
            i_hxz: 0.0,
            i_fxx: 1e-100,
            i_fyy: 1e-100,
            ..WhippleParameters::benchmark()
        };
        let err = WhippleModel::new(p).expect_err("singular");
        assert!(matches!(err, crate::Error::SingularMassMatrix(_)), "{err}");
    }
}
