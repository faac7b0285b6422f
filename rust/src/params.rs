//! The 26 benchmark parameters of the Whipple bicycle (Meijaard et al. 2007) and
//! their validation.
//!
//! Names follow BicycleParameters: `w c lam g rR mR IRxx IRyy xB zB mB IBxx IByy
//! IBzz IBxz xH zH mH IHxx IHyy IHzz IHxz rF mF IFxx IFyy`. Units are SI and the
//! axes are the benchmark axes (x forward, y right, z down, origin at the rear
//! contact point).

use std::collections::BTreeMap;

use crate::error::{Error, Result};

/// Declares the parameter struct once, with its field-to-name table, so the names,
/// the order and the fields cannot drift apart.
macro_rules! whipple_parameters {
    ($( $field:ident => $name:literal, $doc:literal; )*) => {
        /// The benchmark parameter set of the Whipple bicycle model.
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct WhippleParameters {
            $( #[doc = $doc] pub $field: f64, )*
        }

        /// Parameter names in canonical order.
        pub const WHIPPLE_NAMES: [&str; 26] = [$( $name ),*];

        impl WhippleParameters {
            /// Values in the canonical order of [`WHIPPLE_NAMES`].
            pub fn to_array(&self) -> [f64; 26] {
                [$( self.$field ),*]
            }

            /// Builds the set from values in the canonical order of [`WHIPPLE_NAMES`]
            /// (not validated: call [`WhippleParameters::validate`]).
            pub fn from_array(values: [f64; 26]) -> Self {
                let [$( $field ),*] = values;
                WhippleParameters { $( $field ),* }
            }
        }
    };
}

whipple_parameters! {
    w => "w", "Wheel base [m].";
    c => "c", "Trail [m].";
    lam => "lam", "Steer axis tilt, complement of the head angle [rad].";
    g => "g", "Gravitational acceleration [m/s^2].";
    r_r => "rR", "Rear wheel radius [m].";
    m_r => "mR", "Rear wheel mass [kg].";
    i_rxx => "IRxx", "Rear wheel moment of inertia about a diameter [kg m^2].";
    i_ryy => "IRyy", "Rear wheel moment of inertia about its axle [kg m^2].";
    x_b => "xB", "Rear body centre of mass, x [m].";
    z_b => "zB", "Rear body centre of mass, z [m].";
    m_b => "mB", "Rear body mass [kg].";
    i_bxx => "IBxx", "Rear body inertia, xx [kg m^2].";
    i_byy => "IByy", "Rear body inertia, yy [kg m^2].";
    i_bzz => "IBzz", "Rear body inertia, zz [kg m^2].";
    i_bxz => "IBxz", "Rear body inertia product, xz [kg m^2].";
    x_h => "xH", "Front frame centre of mass, x [m].";
    z_h => "zH", "Front frame centre of mass, z [m].";
    m_h => "mH", "Front frame mass [kg].";
    i_hxx => "IHxx", "Front frame inertia, xx [kg m^2].";
    i_hyy => "IHyy", "Front frame inertia, yy [kg m^2].";
    i_hzz => "IHzz", "Front frame inertia, zz [kg m^2].";
    i_hxz => "IHxz", "Front frame inertia product, xz [kg m^2].";
    r_f => "rF", "Front wheel radius [m].";
    m_f => "mF", "Front wheel mass [kg].";
    i_fxx => "IFxx", "Front wheel moment of inertia about a diameter [kg m^2].";
    i_fyy => "IFyy", "Front wheel moment of inertia about its axle [kg m^2].";
}

/// Relative slack allowed in the triangle inequality, so that a thin disc
/// (Iyy = 2 Ixx to the last digit) is accepted.
const TRIANGLE_SLACK: f64 = 1e-9;

impl WhippleParameters {
    /// The published benchmark bicycle (Meijaard et al. 2007, Table 1).
    pub fn benchmark() -> Self {
        WhippleParameters {
            w: 1.02,
            c: 0.08,
            lam: std::f64::consts::PI / 10.0,
            g: 9.81,
            r_r: 0.3,
            m_r: 2.0,
            i_rxx: 0.0603,
            i_ryy: 0.12,
            x_b: 0.3,
            z_b: -0.9,
            m_b: 85.0,
            i_bxx: 9.2,
            i_byy: 11.0,
            i_bzz: 2.8,
            i_bxz: 2.4,
            x_h: 0.9,
            z_h: -0.7,
            m_h: 4.0,
            i_hxx: 0.05892,
            i_hyy: 0.06,
            i_hzz: 0.00708,
            i_hxz: -0.00756,
            r_f: 0.35,
            m_f: 3.0,
            i_fxx: 0.1405,
            i_fyy: 0.28,
        }
    }

    /// Builds and validates a set from a name → value mapping holding exactly the
    /// 26 benchmark names.
    pub fn from_map(map: &BTreeMap<String, f64>) -> Result<Self> {
        let values = values_from_map(map, &WHIPPLE_NAMES)?;
        let mut array = [0.0; 26];
        array.copy_from_slice(&values);
        let parameters = Self::from_array(array);
        parameters.validate()?;
        Ok(parameters)
    }

    /// The set as a name → value mapping.
    pub fn to_map(&self) -> BTreeMap<String, f64> {
        WHIPPLE_NAMES
            .iter()
            .zip(self.to_array())
            .map(|(name, value)| (name.to_string(), value))
            .collect()
    }

    /// Checks that every value is finite and physical: positive lengths, radii
    /// and gravity, non-negative masses, steer axis tilt within (-pi/2, pi/2),
    /// positive definite inertia tensors whose principal moments satisfy the
    /// triangle inequality. The mass matrix is checked when a model is built.
    pub fn validate(&self) -> Result<()> {
        for (name, value) in WHIPPLE_NAMES.iter().zip(self.to_array()) {
            require_finite(name, value)?;
        }
        for (name, value) in [
            ("w", self.w),
            ("g", self.g),
            ("rR", self.r_r),
            ("rF", self.r_f),
        ] {
            require_positive(name, value)?;
        }
        for (name, value) in [
            ("mR", self.m_r),
            ("mB", self.m_b),
            ("mH", self.m_h),
            ("mF", self.m_f),
        ] {
            require_non_negative(name, value)?;
        }
        if self.m_r + self.m_b + self.m_h + self.m_f <= 0.0 {
            return Err(Error::NonPhysical(
                "the total mass mR + mB + mH + mF must be positive".into(),
            ));
        }
        let half_pi = std::f64::consts::FRAC_PI_2;
        if self.lam.abs() >= half_pi {
            return Err(invalid(
                "lam",
                self.lam,
                "must lie within (-pi/2, pi/2) rad",
            ));
        }
        check_wheel_inertia("R", self.i_rxx, self.i_ryy)?;
        check_wheel_inertia("F", self.i_fxx, self.i_fyy)?;
        check_inertia_tensor("IB", self.i_bxx, self.i_byy, self.i_bzz, self.i_bxz)?;
        check_inertia_tensor("IH", self.i_hxx, self.i_hyy, self.i_hzz, self.i_hxz)?;
        Ok(())
    }
}

/// Pulls `names` out of `map` in order; any absent or extra name is an error.
pub fn values_from_map(map: &BTreeMap<String, f64>, names: &[&str]) -> Result<Vec<f64>> {
    if let Some(unknown) = map.keys().find(|key| !names.contains(&key.as_str())) {
        return Err(Error::UnknownParameter(unknown.clone()));
    }
    names
        .iter()
        .map(|name| {
            map.get(*name)
                .copied()
                .ok_or_else(|| Error::MissingParameter(name.to_string()))
        })
        .collect()
}

pub(crate) fn invalid(name: &str, value: f64, reason: &str) -> Error {
    Error::InvalidParameter {
        name: name.to_string(),
        value,
        reason: reason.to_string(),
    }
}

pub(crate) fn require_finite(name: &str, value: f64) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(invalid(name, value, "must be finite"))
    }
}

pub(crate) fn require_positive(name: &str, value: f64) -> Result<()> {
    require_finite(name, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(invalid(name, value, "must be positive"))
    }
}

pub(crate) fn require_non_negative(name: &str, value: f64) -> Result<()> {
    require_finite(name, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(invalid(name, value, "must be non-negative"))
    }
}

/// An axisymmetric wheel has principal moments (Ixx, Iyy, Ixx); positive
/// definiteness and the triangle inequality reduce to 0 < Iyy <= 2 Ixx.
fn check_wheel_inertia(wheel: &str, ixx: f64, iyy: f64) -> Result<()> {
    require_positive(&format!("I{wheel}xx"), ixx)?;
    require_positive(&format!("I{wheel}yy"), iyy)?;
    if iyy > 2.0 * ixx * (1.0 + TRIANGLE_SLACK) {
        return Err(Error::NonPhysical(format!(
            "wheel {wheel} breaks the triangle inequality: I{wheel}yy = {iyy} exceeds \
             2 I{wheel}xx = {}",
            2.0 * ixx
        )));
    }
    Ok(())
}

/// A body inertia tensor [[Ixx, 0, Ixz], [0, Iyy, 0], [Ixz, 0, Izz]] must be
/// positive definite and its principal moments must satisfy the triangle
/// inequality. Shared by every rigid body (the torso of the extended model too);
/// `prefix` names the tensor in messages, e.g. `IB` gives `IBxx`.
pub(crate) fn check_inertia_tensor(
    prefix: &str,
    ixx: f64,
    iyy: f64,
    izz: f64,
    ixz: f64,
) -> Result<()> {
    require_positive(&format!("{prefix}xx"), ixx)?;
    require_positive(&format!("{prefix}yy"), iyy)?;
    require_positive(&format!("{prefix}zz"), izz)?;
    require_finite(&format!("{prefix}xz"), ixz)?;
    let det_xz = ixx * izz - ixz * ixz;
    if det_xz <= 0.0 {
        return Err(Error::NonPhysical(format!(
            "inertia tensor {prefix} is not positive definite: {prefix}xx*{prefix}zz - \
             {prefix}xz^2 = {det_xz}"
        )));
    }
    // Principal moments in the xz plane, then the triangle inequality on all three.
    let mean = 0.5 * (ixx + izz);
    let radius = (0.25 * (ixx - izz).powi(2) + ixz * ixz).sqrt();
    let principal = [mean + radius, iyy, mean - radius];
    let total: f64 = principal.iter().sum();
    for moment in principal {
        if moment > (total - moment) * (1.0 + TRIANGLE_SLACK) {
            return Err(Error::NonPhysical(format!(
                "inertia tensor {prefix} breaks the triangle inequality: principal moments \
                 {:.6}, {:.6}, {:.6}",
                principal[0], principal[1], principal[2]
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn benchmark_is_valid_and_round_trips() {
        let p = WhippleParameters::benchmark();
        p.validate().expect("benchmark is valid");
        let back = WhippleParameters::from_map(&p.to_map()).expect("round trip");
        assert_eq!(p, back);
    }

    #[test]
    fn missing_and_unknown_names_are_named() {
        let mut map = WhippleParameters::benchmark().to_map();
        map.remove("IBxz");
        assert_eq!(
            WhippleParameters::from_map(&map),
            Err(Error::MissingParameter("IBxz".into()))
        );
        map.insert("IBxz".into(), 2.4);
        map.insert("IBxy".into(), 0.0);
        assert_eq!(
            WhippleParameters::from_map(&map),
            Err(Error::UnknownParameter("IBxy".into()))
        );
    }

    #[test]
    fn non_physical_values_are_rejected() {
        let base = WhippleParameters::benchmark();
        let cases: Vec<(WhippleParameters, &str)> = vec![
            (WhippleParameters { m_b: -1.0, ..base }, "mB"),
            (
                WhippleParameters {
                    w: f64::NAN,
                    ..base
                },
                "'w'",
            ),
            (
                WhippleParameters {
                    r_f: f64::INFINITY,
                    ..base
                },
                "rF",
            ),
            (
                WhippleParameters { i_bxz: 6.0, ..base },
                "not positive definite",
            ),
            (
                WhippleParameters {
                    i_byy: 30.0,
                    ..base
                },
                "triangle",
            ),
            (WhippleParameters { i_ryy: 0.2, ..base }, "triangle"),
            (WhippleParameters { lam: 2.0, ..base }, "lam"),
        ];
        for (p, needle) in cases {
            let message = p.validate().expect_err("must fail").to_string();
            assert!(message.contains(needle), "{message} should name {needle}");
        }
    }
}
