//! Linear bicycle(-rider) models behind one interface, so that analysis and
//! simulation never branch on the model type.

pub mod default_plant;
pub mod detailed;
pub mod detailed_no_torso;
pub mod extended;
mod generated;
pub mod nonlinear;
mod slipping;
pub mod torso;
pub mod tyres;
pub mod whipple;

/// Helpers shared by the models' unit tests.
#[cfg(test)]
pub(crate) mod test_support {
    use num_complex::Complex64;

    use super::torso::{split_torso, TorsoParameters};
    use crate::params::WhippleParameters;

    /// The benchmark bicycle's rear body less the default rider torso.
    pub(crate) fn rear_frame() -> WhippleParameters {
        split_torso(
            &WhippleParameters::benchmark(),
            &TorsoParameters::default_rider(),
        )
        .expect("split")
    }

    /// The front wheel's ground contact, from the 3-D geometry of a knife-edge wheel of
    /// radius rF steered about an axis tilted back by lam that meets the ground the
    /// trail c ahead of the contact point (w, 0, 0), the whole bicycle rolled by `roll`
    /// about the line through the contact points (benchmark axes: x forward, y right,
    /// z down, rear contact at the origin). Returns the heading of the wheel's ground
    /// line relative to the rear frame [rad] and the lateral position of its lowest
    /// point [m]. Written for the yaw-rate tests without the models' kinematic
    /// formula: cos(lam) and the trail come out of the geometry.
    pub(crate) fn front_contact(p: &WhippleParameters, steer: f64, roll: f64) -> (f64, f64) {
        use nalgebra::{Rotation3, Unit, Vector3};
        let down = Vector3::z();
        let rolled = Rotation3::from_axis_angle(&Vector3::x_axis(), roll);
        // Steer axis, pointing down and forward, through its ground point.
        let axis = Unit::new_normalize(rolled * Vector3::new(p.lam.sin(), 0.0, p.lam.cos()));
        let pivot = rolled * Vector3::new(p.w + p.c, 0.0, 0.0);
        let steered = Rotation3::from_axis_angle(&axis, steer);
        let centre = pivot + steered * (rolled * Vector3::new(p.w, 0.0, -p.r_f) - pivot);
        let normal = steered * (rolled * Vector3::y());
        let lowest = (down - normal * down.dot(&normal)).normalize();
        let contact = centre + lowest * p.r_f;
        let heading = normal.cross(&down);
        (heading.y.atan2(heading.x), contact.y)
    }

    /// The no-slip yaw rate of the rear frame [rad/s] at `speed` for roll, steer and
    /// their rates, from [`front_contact`] by central differences: the rear contact
    /// moves along the rear frame at v, the front contact, w ahead, along its wheel's
    /// ground line, so to first order w r + d(y_c)/dt = v theta_f.
    pub(crate) fn geometric_yaw_rate(
        p: &WhippleParameters,
        speed: f64,
        [roll, steer, roll_rate, steer_rate]: [f64; 4],
    ) -> f64 {
        let h = 1e-6;
        let d = |f: &dyn Fn(f64) -> (f64, f64)| {
            let (plus, minus) = (f(h), f(-h));
            (
                (plus.0 - minus.0) / (2.0 * h),
                (plus.1 - minus.1) / (2.0 * h),
            )
        };
        let (heading_steer, lateral_steer) = d(&|e| front_contact(p, e, 0.0));
        let (heading_roll, lateral_roll) = d(&|e| front_contact(p, 0.0, e));
        let heading = heading_steer * steer + heading_roll * roll;
        let lateral_rate = lateral_steer * steer_rate + lateral_roll * roll_rate;
        (speed * heading - lateral_rate) / p.w
    }

    /// Largest distance from each of `subset` to the nearest of `superset`.
    pub(crate) fn subset_error(subset: &[Complex64], superset: &[Complex64]) -> f64 {
        subset
            .iter()
            .map(|z| {
                superset
                    .iter()
                    .map(|w| (z - w).norm())
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max)
    }
}

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::params::WhippleParameters;

pub use default_plant::{default_plant, PlantChoice, RidingPlant};
pub use detailed::DetailedModel;
pub use detailed_no_torso::DetailedNoTorsoModel;
pub use extended::{ExtendedModel, SteerReaction};
pub use torso::{merge_torso, split_torso, TorsoParameters};
pub use tyres::{Tyre, TyreParameters};
pub use whipple::{CanonicalMatrices, WhippleModel};

/// A continuous-time linear model x' = A x + B u at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// System matrix, n x n.
    pub a: DMatrix<f64>,
    /// Input matrix, n x m.
    pub b: DMatrix<f64>,
}

/// What every model offers: names of its states and inputs, its state space at a
/// speed, and names for the modes of a set of eigenvalues.
pub trait LinearModel: Send + Sync {
    /// Short name, as on the command line (`whipple`, `extended`, `detailed`,
    /// `detailed_no_torso`).
    fn name(&self) -> &'static str;
    /// State names, in state order.
    fn state_names(&self) -> &'static [&'static str];
    /// Input names, in input-column order.
    fn input_names(&self) -> &'static [&'static str];
    /// The linearised state space at forward speed `speed` [m/s].
    fn state_space(&self, speed: f64) -> Result<StateSpace>;
    /// Names the modes of `eigenvalues` of the model at `speed` (sorted by real
    /// part, then imaginary part), one name per eigenvalue.
    fn mode_names(&self, speed: f64, eigenvalues: &[Complex64]) -> Result<Vec<&'static str>>;
    /// Rejects speeds the model cannot represent; by default any speed with
    /// |v| <= [`crate::limits::MAX_SPEED`].
    fn check_speed(&self, speed: f64) -> Result<()> {
        crate::limits::check_speed_magnitude(speed)
    }
    /// The model's coefficient matrices by name (e.g. M, C1, K0, K2), for
    /// inspection and cross-checks.
    fn coefficient_matrices(&self) -> Vec<(&'static str, DMatrix<f64>)>;
    /// Number of states.
    fn n_states(&self) -> usize {
        self.state_names().len()
    }
    /// Position of a state by name.
    fn state_index(&self, name: &str) -> Option<usize> {
        self.state_names().iter().position(|s| *s == name)
    }
    /// Position of an input column by name.
    fn input_index(&self, name: &str) -> Option<usize> {
        self.input_names().iter().position(|s| *s == name)
    }
    /// Yaw rate of the rear frame, linearised, as a row: r = row . x [rad/s]
    /// (ground-plane kinematics, docs/models.rst). By default the state `yaw_rate`;
    /// models without one derive it from their no-slip kinematics.
    fn yaw_rate_row(&self, speed: f64) -> Result<DVector<f64>> {
        self.check_speed(speed)?;
        let index = self
            .state_index("yaw_rate")
            .ok_or_else(|| Error::Numerical(format!("model {} has no yaw rate", self.name())))?;
        Ok(DVector::from_fn(self.n_states(), |i, _| {
            if i == index {
                1.0
            } else {
                0.0
            }
        }))
    }
    /// The Whipple parameters of the same bicycle with any torso locked to the
    /// rear frame and tyres that do not slip: the rider's default internal model
    /// of this plant (the rider of Edelmann, Haudum & Plöchl 2015 plans on the
    /// Whipple model of the bicycle being ridden).
    fn whipple_reduction(&self) -> WhippleParameters;
    /// Gravitational acceleration g [m/s²] of the model.
    fn gravity(&self) -> f64 {
        self.whipple_reduction().g
    }
    /// Row over the states giving, to first order, the lean of the combined
    /// centre of mass of bicycle and rider [rad]: the roll equation's
    /// gravitational moment over its roll coefficient (for the Whipple model
    /// φ + S_A δ / (m_T h_T); with a torso also m_t (h_t − h_hinge) φ_r / (m h)).
    /// In a steady turn this is the lean that atan(v² κ / g) predicts.
    fn system_lean_row(&self) -> DVector<f64>;
    /// Lateral velocity of the rear frame at the rear contact point, as a row:
    /// u = row . x [m/s]; the state `lateral_velocity` where the tyres slip,
    /// zero for models that roll without slip.
    fn lateral_velocity_row(&self) -> DVector<f64> {
        let n = self.n_states();
        match self.state_index("lateral_velocity") {
            Some(index) => DVector::from_fn(n, |i, _| if i == index { 1.0 } else { 0.0 }),
            None => DVector::zeros(n),
        }
    }
}

/// Eigenvalues of `model` at `speed`, sorted by real part, then imaginary part.
/// A numerical failure names the model and the speed.
pub fn eigenvalues_at(model: &dyn LinearModel, speed: f64) -> Result<Vec<Complex64>> {
    let a = model.state_space(speed)?.a;
    crate::eigen::eigenvalues(&a).map_err(|error| match error {
        Error::Numerical(message) => Error::Numerical(format!(
            "{} model at {} m/s: {message}",
            model.name(),
            crate::error::fmt_value(speed)
        )),
        other => other,
    })
}

/// Ratio of the smallest to the largest eigenvalue of a mass matrix below which
/// it counts as singular.
const SINGULAR_MASS_RATIO: f64 = 1e-12;

/// A mass matrix must be symmetric positive definite and not nearly singular.
pub(crate) fn check_mass_matrix(mass: &DMatrix<f64>) -> Result<()> {
    let eigenvalues = mass.clone().symmetric_eigenvalues();
    let largest = eigenvalues.max();
    let smallest = eigenvalues.min();
    if smallest.is_nan() || smallest <= SINGULAR_MASS_RATIO * largest {
        return Err(Error::SingularMassMatrix(format!(
            "eigenvalues of M range from {smallest:e} to {largest:e} (M = {:?})",
            mass.as_slice()
        )));
    }
    Ok(())
}

/// The row of [`LinearModel::system_lean_row`] from the roll row of a gravity
/// stiffness `k0` over the configuration coordinates, which lead the state of
/// `n_states` entries.
pub(crate) fn lean_row_from_gravity(k0: &DMatrix<f64>, n_states: usize) -> DVector<f64> {
    let mut row = DVector::zeros(n_states);
    for j in 0..k0.ncols() {
        row[j] = k0[(0, j)] / k0[(0, 0)];
    }
    row
}

/// State space of M q'' + C q' + K q = F u with x = [q, q'].
// The Whipple model builds its A(v) from cached products; this general form is
// its test oracle and the builder for the models with a torso.
pub(crate) fn second_order_state_space(
    mass: &DMatrix<f64>,
    damping: &DMatrix<f64>,
    stiffness: &DMatrix<f64>,
    input: &DMatrix<f64>,
) -> Result<StateSpace> {
    let n = mass.nrows();
    let m = input.ncols();
    let lu = mass.clone().lu();
    let solve = |rhs: &DMatrix<f64>| {
        lu.solve(rhs)
            .ok_or_else(|| Error::SingularMassMatrix("the mass matrix cannot be inverted".into()))
    };
    let minv_k = solve(stiffness)?;
    let minv_c = solve(damping)?;
    let minv_f = solve(input)?;
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n)).fill_with_identity();
    a.view_mut((n, 0), (n, n)).copy_from(&(-minv_k));
    a.view_mut((n, n), (n, n)).copy_from(&(-minv_c));
    let mut b = DMatrix::zeros(2 * n, m);
    b.view_mut((n, 0), (n, m)).copy_from(&minv_f);
    Ok(StateSpace { a, b })
}
