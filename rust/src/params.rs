//! The 26 benchmark parameters of the Whipple bicycle (Meijaard et al. 2007) and
//! their validation.
//!
//! Names follow BicycleParameters: `w c lam g rR mR IRxx IRyy xB zB mB IBxx IByy
//! IBzz IBxz xH zH mH IHxx IHyy IHzz IHxz rF mF IFxx IFyy`. Units are SI and the
//! axes are the benchmark axes (x forward, y right, z down, origin at the rear
//! contact point).

use std::collections::BTreeMap;

use crate::error::fmt_value;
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
/// (Iyy = 2 Ixx to the last digit) passes without a warning.
const TRIANGLE_SLACK: f64 = 1e-9;

/// Relative slack allowed in positive semi-definiteness (Ixx Izz - Ixz^2 >= 0), so
/// that a rank-deficient tensor written with rounded digits is not refused.
const PSD_SLACK: f64 = 1e-12;

/// An accepted magnitude range of one kind of quantity, with its unit.
///
/// The ranges are wide enough for any real single-track vehicle, from a toy
/// bicycle a few centimetres long to a loaded motorcycle, and narrow enough that
/// the matrices stay well scaled: values far outside them (a 1e-184 m wheel,
/// g = 1e165 m/s^2) are typing or unit errors, and they drive the eigenvalue
/// solver into overflow and underflow instead of giving an answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Smallest accepted non-zero magnitude (0: no lower bound).
    pub min: f64,
    /// Largest accepted magnitude.
    pub max: f64,
    /// Unit for messages.
    pub unit: &'static str,
}

/// Positive lengths that divide in the equations (wheel base, non-zero wheel
/// radii, tyre relaxation length) [m]: 1 mm (a toy wheel, a very stiff tyre) to
/// 100 m.
pub const LENGTH: Range = Range {
    min: 1e-3,
    max: 1e2,
    unit: "m",
};

/// Signed coordinates and offsets (trail, centres of mass, hinge height) [m]:
/// any magnitude up to 100 m; zero and tiny values are harmless because they
/// are only added to other terms.
pub const COORDINATE: Range = Range {
    min: 0.0,
    max: 1e2,
    unit: "m",
};

/// Masses [kg]: exactly zero (the massless wheels of the two-mass-skate bicycle)
/// or 1 mg to 10 t (a motorcycle with two riders is about 0.5 t).
pub const MASS: Range = Range {
    min: 1e-6,
    max: 1e4,
    unit: "kg",
};

/// Entries of inertia tensors [kg m^2]: magnitudes up to 1e6 (10 t at 10 m); any
/// smaller one, zero included (point masses), is accepted.
pub const INERTIA: Range = Range {
    min: 0.0,
    max: 1e6,
    unit: "kg m^2",
};

/// Gravitational acceleration [m/s^2]: 0.01 (a small moon) to 100 (four times
/// Jupiter's surface gravity).
pub const GRAVITY: Range = Range {
    min: 1e-2,
    max: 1e2,
    unit: "m/s^2",
};

impl Range {
    fn describe(&self, zero_allowed: bool) -> String {
        let zero = if zero_allowed { "0 or " } else { "" };
        if self.min > 0.0 {
            format!(
                "must be {zero}within [{}, {}] {}",
                fmt_value(self.min),
                fmt_value(self.max),
                self.unit
            )
        } else {
            format!(
                "must have a magnitude of at most {} {}",
                fmt_value(self.max),
                self.unit
            )
        }
    }

    /// A finite, positive value within the range.
    pub fn positive(&self, name: &str, value: f64) -> Result<()> {
        require_positive(name, value)?;
        if value < self.min || value > self.max {
            return Err(invalid(name, value, &self.describe(false)));
        }
        Ok(())
    }

    /// A finite value that is exactly zero or positive within the range.
    pub fn zero_or_positive(&self, name: &str, value: f64) -> Result<()> {
        require_non_negative(name, value)?;
        if value != 0.0 && (value < self.min || value > self.max) {
            return Err(invalid(name, value, &self.describe(true)));
        }
        Ok(())
    }

    /// A finite value of either sign whose magnitude is at most the maximum.
    pub fn signed(&self, name: &str, value: f64) -> Result<()> {
        require_finite(name, value)?;
        if value.abs() > self.max {
            return Err(invalid(name, value, &self.describe(false)));
        }
        Ok(())
    }
}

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

    /// Checks that every value is finite and physical, within the accepted
    /// ranges of [`LENGTH`], [`COORDINATE`], [`MASS`], [`INERTIA`] and
    /// [`GRAVITY`]: a positive wheel base, wheel radii positive or exactly zero
    /// with zero spin inertia, non-negative masses with a positive total, steer
    /// axis tilt within (-pi/2, pi/2), positive semi-definite inertia tensors.
    /// The triangle inequality is not required (see [`Self::warnings`]); the mass
    /// matrix is checked when a model is built.
    pub fn validate(&self) -> Result<()> {
        for (name, value) in WHIPPLE_NAMES.iter().zip(self.to_array()) {
            require_finite(name, value)?;
        }
        LENGTH.positive("w", self.w)?;
        GRAVITY.positive("g", self.g)?;
        for (name, value) in [
            ("c", self.c),
            ("xB", self.x_b),
            ("zB", self.z_b),
            ("xH", self.x_h),
            ("zH", self.z_h),
        ] {
            COORDINATE.signed(name, value)?;
        }
        for (name, value) in [
            ("mR", self.m_r),
            ("mB", self.m_b),
            ("mH", self.m_h),
            ("mF", self.m_f),
        ] {
            MASS.zero_or_positive(name, value)?;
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
        check_inertia_tensor("IR", self.i_rxx, self.i_ryy, self.i_rxx, 0.0)?;
        check_inertia_tensor("IF", self.i_fxx, self.i_fyy, self.i_fxx, 0.0)?;
        check_inertia_tensor("IB", self.i_bxx, self.i_byy, self.i_bzz, self.i_bxz)?;
        check_inertia_tensor("IH", self.i_hxx, self.i_hyy, self.i_hzz, self.i_hxz)?;
        check_wheel("rR", self.r_r, "IRyy", self.i_ryy)?;
        check_wheel("rF", self.r_f, "IFyy", self.i_fyy)?;
        Ok(())
    }

    /// Properties of a physical bicycle that the equations of motion do not need:
    /// the triangle inequality of each inertia tensor's principal moments. A
    /// measured tensor can miss it within its measurement error; the model needs a
    /// positive definite mass matrix, not a realisable body. One message per
    /// tensor that breaks it, naming the tensor and the margin.
    pub fn warnings(&self) -> Vec<String> {
        [
            ("IR", self.i_rxx, self.i_ryy, self.i_rxx, 0.0),
            ("IB", self.i_bxx, self.i_byy, self.i_bzz, self.i_bxz),
            ("IH", self.i_hxx, self.i_hyy, self.i_hzz, self.i_hxz),
            ("IF", self.i_fxx, self.i_fyy, self.i_fxx, 0.0),
        ]
        .into_iter()
        .filter_map(|(prefix, ixx, iyy, izz, ixz)| triangle_inequality(prefix, ixx, iyy, izz, ixz))
        .collect()
    }

    /// Fails unless both wheel radii are positive: the models with a torso divide
    /// by them even when the spin inertia is zero. `models` names them in the
    /// message.
    pub fn require_wheel_radii(&self, models: &str) -> Result<()> {
        for (name, value) in [("rR", self.r_r), ("rF", self.r_f)] {
            if value == 0.0 {
                return Err(invalid(
                    name,
                    value,
                    &format!(
                        "must be positive for the {models} (a zero wheel radius is \
                         accepted by the Whipple model only)"
                    ),
                ));
            }
        }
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

/// A wheel of radius `radius` and spin inertia `iyy`: zero radius only with zero
/// spin inertia, where the gyroscopic coefficient Iyy/r tends to zero (the
/// two-mass-skate bicycle, Kooijman et al. 2011); Iyy > 0 at r = 0 would be an
/// infinite gyroscopic coefficient.
fn check_wheel(radius_name: &str, radius: f64, iyy_name: &str, iyy: f64) -> Result<()> {
    LENGTH.zero_or_positive(radius_name, radius)?;
    if radius == 0.0 && iyy != 0.0 {
        return Err(Error::NonPhysical(format!(
            "parameter '{radius_name}' = 0 needs '{iyy_name}' = 0 (a wheel without radius \
             has an infinite gyroscopic coefficient {iyy_name}/{radius_name}), got \
             {iyy_name} = {}",
            fmt_value(iyy)
        )));
    }
    Ok(())
}

/// A body inertia tensor [[Ixx, 0, Ixz], [0, Iyy, 0], [Ixz, 0, Izz]] must be
/// positive semi-definite (zero for a point mass). Shared by every rigid body (the
/// torso of the extended model too); `prefix` names the tensor in messages, e.g.
/// `IB` gives `IBxx`.
pub(crate) fn check_inertia_tensor(
    prefix: &str,
    ixx: f64,
    iyy: f64,
    izz: f64,
    ixz: f64,
) -> Result<()> {
    for (suffix, value) in [("xx", ixx), ("yy", iyy), ("zz", izz)] {
        let name = format!("{prefix}{suffix}");
        require_non_negative(&name, value)?;
        INERTIA.signed(&name, value)?;
    }
    INERTIA.signed(&format!("{prefix}xz"), ixz)?;
    let det_xz = ixx * izz - ixz * ixz;
    if det_xz < -PSD_SLACK * (ixx * izz).max(ixz * ixz) {
        return Err(Error::NonPhysical(format!(
            "inertia tensor {prefix} is not positive semi-definite: {prefix}xx*{prefix}zz - \
             {prefix}xz^2 = {}",
            fmt_value(det_xz)
        )));
    }
    Ok(())
}

/// A message when the principal moments of a tensor of the form checked by
/// [`check_inertia_tensor`] break the triangle inequality (the largest exceeds
/// the sum of the other two), naming the margin; None otherwise.
pub(crate) fn triangle_inequality(
    prefix: &str,
    ixx: f64,
    iyy: f64,
    izz: f64,
    ixz: f64,
) -> Option<String> {
    let mean = 0.5 * (ixx + izz);
    let radius = (0.25 * (ixx - izz).powi(2) + ixz * ixz).sqrt();
    let principal = [mean + radius, iyy, (mean - radius).max(0.0)];
    let total: f64 = principal.iter().sum();
    let largest = principal.iter().copied().fold(0.0, f64::max);
    let others = total - largest;
    if largest <= others * (1.0 + TRIANGLE_SLACK) {
        return None;
    }
    let excess = largest - others;
    let percent = if others > 0.0 {
        format!("{:.3} %", 100.0 * excess / others)
    } else {
        "all".to_string()
    };
    Some(format!(
        "inertia tensor {prefix} breaks the triangle inequality: its largest principal \
         moment exceeds the sum of the other two by {excess:.3e} kg m^2 ({percent} of that \
         sum); principal moments {:.6}, {:.6}, {:.6} kg m^2",
        principal[0], principal[1], principal[2]
    ))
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
                "not positive semi-definite",
            ),
            (WhippleParameters { lam: 2.0, ..base }, "lam"),
            (
                WhippleParameters {
                    r_f: 1e-184,
                    ..base
                },
                "parameter 'rF' = 1e-184 must be 0 or within [0.001, 100] m",
            ),
            (
                WhippleParameters { g: 1e165, ..base },
                "parameter 'g' = 1e+165 must be within [0.01, 100] m/s^2",
            ),
            (
                WhippleParameters { m_b: 1e308, ..base },
                "parameter 'mB' = 1e+308 must be 0 or within",
            ),
            (
                WhippleParameters { r_r: 0.0, ..base },
                "parameter 'rR' = 0 needs 'IRyy' = 0",
            ),
        ];
        for (p, needle) in cases {
            let message = p.validate().expect_err("must fail").to_string();
            assert!(message.contains(needle), "{message} should name {needle}");
        }
    }

    #[test]
    fn triangle_inequality_is_a_warning_naming_tensor_and_margin() {
        let base = WhippleParameters::benchmark();
        assert!(base.warnings().is_empty());
        let p = WhippleParameters {
            i_byy: 13.0,
            ..base
        };
        p.validate()
            .expect("a broken triangle inequality is no error");
        let warnings = p.warnings();
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(warnings[0].contains("IB breaks the triangle inequality"));
        // Principal xz moments of the benchmark IB: 10.1082 and 1.8918; the sum
        // is 12, so IByy = 13 exceeds it by 1 kg m^2.
        assert!(warnings[0].contains("by 1.000e0 kg m^2"), "{}", warnings[0]);
        let wheel = WhippleParameters { i_ryy: 0.2, ..base };
        assert!(wheel.warnings()[0].contains("IR breaks"));
    }

    #[test]
    fn point_masses_and_zero_wheels_are_accepted() {
        // The two-mass-skate bicycle (Kooijman et al. 2011): massless wheels of
        // zero radius, point masses.
        let tms = WhippleParameters {
            w: 1.0,
            c: 0.0,
            lam: 5f64.to_radians(),
            g: 9.81,
            r_r: 0.0,
            m_r: 0.0,
            i_rxx: 0.0,
            i_ryy: 0.0,
            x_b: 1.2,
            z_b: -0.4,
            m_b: 10.0,
            i_bxx: 0.0,
            i_byy: 0.0,
            i_bzz: 0.0,
            i_bxz: 0.0,
            x_h: 1.02,
            z_h: -0.2,
            m_h: 1.0,
            i_hxx: 0.0,
            i_hyy: 0.0,
            i_hzz: 0.0,
            i_hxz: 0.0,
            r_f: 0.0,
            m_f: 0.0,
            i_fxx: 0.0,
            i_fyy: 0.0,
        };
        tms.validate().expect("valid");
        assert!(tms.warnings().is_empty());
        assert!(tms
            .require_wheel_radii("extended and detailed models")
            .is_err());
    }

    #[test]
    fn values_are_printed_compactly() {
        assert_eq!(fmt_value(1e308), "1e+308");
        assert_eq!(fmt_value(-1e-300), "-1e-300");
        assert_eq!(fmt_value(0.35), "0.35");
        assert_eq!(fmt_value(85.0), "85");
        assert_eq!(fmt_value(f64::NAN), "NaN");
        assert_eq!(fmt_value(f64::NEG_INFINITY), "-inf");
        assert_eq!(fmt_value(1.5e20), "1.5e+20");
    }

    // Tests added for the cargo-mutants run (issue 12).

    #[test]
    fn range_ends_are_accepted_and_named_in_the_messages() {
        let base = WhippleParameters::benchmark();
        // The ranges are closed: their ends are valid values.
        for p in [
            WhippleParameters { w: 1e-3, ..base },
            WhippleParameters { w: 1e2, ..base },
            WhippleParameters { g: 1e-2, ..base },
            WhippleParameters { g: 1e2, ..base },
            WhippleParameters { r_f: 1e-3, ..base },
            WhippleParameters { m_b: 1e4, ..base },
            WhippleParameters { c: -1e2, ..base },
            WhippleParameters { i_bzz: 1e6, ..base },
        ] {
            p.validate().expect("a range end is valid");
        }
        // Signed quantities have only a largest magnitude.
        let message = WhippleParameters { c: 150.0, ..base }
            .validate()
            .expect_err("too far")
            .to_string();
        assert!(
            message.contains("'c'") && message.contains("must have a magnitude of at most 100 m"),
            "{message}"
        );
        let message = WhippleParameters { i_byy: 2e6, ..base }
            .validate()
            .expect_err("too large")
            .to_string();
        assert!(
            message.contains("IByy") && message.contains("magnitude of at most"),
            "{message}"
        );
    }

    #[test]
    fn any_one_body_may_carry_the_whole_mass() {
        // The total mass must be positive; which body holds it does not matter.
        let zero = WhippleParameters {
            m_r: 0.0,
            m_b: 0.0,
            m_h: 0.0,
            m_f: 0.0,
            ..WhippleParameters::benchmark()
        };
        let message = zero.validate().expect_err("massless").to_string();
        assert!(message.contains("total mass"), "{message}");
        for p in [
            WhippleParameters { m_r: 2.0, ..zero },
            WhippleParameters { m_b: 2.0, ..zero },
            WhippleParameters { m_h: 2.0, ..zero },
            WhippleParameters { m_f: 2.0, ..zero },
        ] {
            p.validate().expect("one massive body is enough");
        }
    }

    #[test]
    fn inertia_tensors_at_the_edge_of_positive_semi_definiteness() {
        // Ixx Izz − Ixz² = 0 exactly (a rank-deficient tensor), and −2e-14 of
        // Ixx Izz (rounded digits) are accepted; −1e-11 of it, and a clear
        // deficiency, are not. Slack is relative: the same at 1e-2 and 4e2.
        assert!(check_inertia_tensor("T", 4.0, 5.0, 1.0, 2.0).is_ok());
        assert!(check_inertia_tensor("T", 400.0, 500.0, 100.0, 200.0 * (1.0 + 1e-14)).is_ok());
        assert!(check_inertia_tensor("T", 0.01, 0.02, 0.01, 0.01 * (1.0 + 1e-14)).is_ok());
        for (ixx, izz, ixz) in [
            (0.01, 0.01, 0.01 * (1.0 + 5e-12)),
            (400.0, 100.0, 200.0 * (1.0 + 5e-12)),
            (4.0, 1.0, 2.0001),
        ] {
            let message = check_inertia_tensor("T", ixx, ixx + izz, izz, ixz)
                .expect_err("not positive semi-definite")
                .to_string();
            assert!(message.contains("Txx*Tzz - Txz^2"), "{message}");
        }
    }

    #[test]
    fn triangle_inequality_uses_the_principal_moments_of_the_xz_block() {
        // Ixx = 3, Izz = 1, Ixz = 1: principal moments 2 ± √2 = 3.414214 and
        // 0.585786; with Iyy = 0.5 the largest exceeds the other two (1.085786)
        // by 2.328427 (from Ixx, Iyy, Izz alone it would be 1.5).
        let message = triangle_inequality("T", 3.0, 0.5, 1.0, 1.0).expect("broken");
        assert!(message.contains("by 2.328e0 kg m^2"), "{message}");
        assert!(
            message.contains("3.414214, 0.500000, 0.585786"),
            "{message}"
        );
        assert!(message.contains("(214.446 % of that sum)"), "{message}");
        // The principal moments 3.414214, 3, 0.585786 satisfy it.
        assert_eq!(triangle_inequality("T", 3.0, 3.0, 1.0, 1.0), None);
    }

    #[test]
    fn a_non_finite_value_is_named_as_such() {
        for name in ["w", "g", "c", "mB", "IBxx", "rF"] {
            let mut map = WhippleParameters::benchmark().to_map();
            map.insert(name.into(), f64::NAN);
            let message = WhippleParameters::from_map(&map)
                .expect_err("NaN")
                .to_string();
            assert!(
                message.contains(&format!("'{name}'")) && message.contains("must be finite"),
                "{message}"
            );
        }
    }

    #[test]
    fn a_thin_disc_meets_the_triangle_inequality_within_its_slack() {
        // Iyy = 2 Ixx is the thin disc: equality, no warning; 1e-10 over (rounded
        // digits) is within the 1e-9 slack, 1e-8 over is not.
        let ixx = 0.0603;
        for (excess, warns) in [(0.0, false), (1e-10, false), (1e-8, true)] {
            let iyy = 2.0 * ixx * (1.0 + excess);
            let warning = triangle_inequality("IR", ixx, iyy, ixx, 0.0);
            assert_eq!(warning.is_some(), warns, "{excess}: {warning:?}");
        }
    }

    #[test]
    fn a_tensor_with_one_principal_moment_breaks_the_triangle_inequality_entirely() {
        // Only Iyy non-zero: the other two principal moments sum to 0, so the
        // excess is all of that sum, not a percentage of it.
        let message = triangle_inequality("T", 0.0, 1.0, 0.0, 0.0).expect("broken");
        assert!(message.contains("(all of that sum)"), "{message}");
    }
}
