//! The rider's upper torso of the extended and detailed models, and the merge and
//! split of a torso with the rear body of a Whipple bicycle.
//!
//! The torso is an inverted pendulum hinged to the rear frame about an axis parallel
//! to the rear frame's x axis at `hinge_height` above the ground, with a linear
//! torsional spring and damper at the hinge.

use std::collections::BTreeMap;

use crate::error::{fmt_value, Error, Result};
use crate::params::{
    check_inertia_tensor, invalid, require_finite, require_non_negative, require_positive,
    triangle_inequality, values_from_map, Range, WhippleParameters, COORDINATE, INERTIA, MASS,
};

/// Parameter names in files (table "torso"), in the order of
/// [`TorsoParameters::to_array`].
pub const TORSO_NAMES: [&str; 9] = [
    "mass",
    "x",
    "z",
    "Ixx",
    "Ixz",
    "Izz",
    "hinge_height",
    "stiffness",
    "damping",
];

/// The rider's upper torso, in benchmark axes (x forward, y right, z down, origin at
/// the rear contact point) in the upright configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorsoParameters {
    /// Mass [kg].
    pub mass: f64,
    /// Centre of mass, x [m].
    pub x: f64,
    /// Centre of mass, z [m] (negative above the ground).
    pub z: f64,
    /// Inertia about the centre of mass, xx [kg m^2].
    pub i_xx: f64,
    /// Inertia product about the centre of mass, xz [kg m^2]: the tensor entry, with
    /// the sign convention of the benchmark's IBxz.
    pub i_xz: f64,
    /// Inertia about the centre of mass, zz [kg m^2].
    pub i_zz: f64,
    /// Height of the hinge axis above the ground [m].
    pub hinge_height: f64,
    /// Torsional stiffness of the hinge [N m/rad].
    pub stiffness: f64,
    /// Torsional damping of the hinge [N m s/rad].
    pub damping: f64,
}

impl TorsoParameters {
    /// The rider's torso on the benchmark bicycle (docs/models.rst): 51 kg at x 0.27 m,
    /// z -0.99 m, Ixx 4.299, Izz 1.413, Ixz 1.444 kg m^2, hinge 0.9 m above the
    /// ground, 128 N m/rad, 10 N m s/rad. The damping makes the lean mode an
    /// oscillatory, stable mode at every speed, as the paper's Fig. 2 shows
    /// (about -1.3 ± 4.5i at 0 m/s, -1.5 ± 4.1i at 8 m/s); 50 N m s/rad would
    /// overdamp it (damping ratio about 1.3 on a fixed frame).
    pub fn default_rider() -> Self {
        TorsoParameters {
            mass: 51.0,
            x: 0.27,
            z: -0.99,
            i_xx: 4.299,
            i_xz: 1.444,
            i_zz: 1.413,
            hinge_height: 0.9,
            stiffness: 128.0,
            damping: 10.0,
        }
    }

    /// Values in the order of [`TORSO_NAMES`].
    pub fn to_array(&self) -> [f64; 9] {
        [
            self.mass,
            self.x,
            self.z,
            self.i_xx,
            self.i_xz,
            self.i_zz,
            self.hinge_height,
            self.stiffness,
            self.damping,
        ]
    }

    /// Builds the set from values in the order of [`TORSO_NAMES`] (not validated).
    pub fn from_array(values: [f64; 9]) -> Self {
        let [mass, x, z, i_xx, i_xz, i_zz, hinge_height, stiffness, damping] = values;
        TorsoParameters {
            mass,
            x,
            z,
            i_xx,
            i_xz,
            i_zz,
            hinge_height,
            stiffness,
            damping,
        }
    }

    /// Builds and validates a set from a name -> value mapping holding exactly
    /// [`TORSO_NAMES`].
    pub fn from_map(map: &BTreeMap<String, f64>) -> Result<Self> {
        let values = values_from_map(map, &TORSO_NAMES)?;
        let mut array = [0.0; 9];
        array.copy_from_slice(&values);
        let torso = Self::from_array(array);
        torso.validate()?;
        Ok(torso)
    }

    /// The set as a name -> value mapping.
    pub fn to_map(&self) -> BTreeMap<String, f64> {
        TORSO_NAMES
            .iter()
            .zip(self.to_array())
            .map(|(name, value)| (name.to_string(), value))
            .collect()
    }

    /// The pitch moment of inertia used for bookkeeping only: it does not enter the
    /// lateral dynamics, and a planar body in the xz plane has Iyy = Ixx + Izz.
    pub fn i_yy(&self) -> f64 {
        self.i_xx + self.i_zz
    }

    /// Checks that every value is finite and within the accepted ranges of
    /// [`MASS`], [`COORDINATE`] and [`INERTIA`]: the mass positive, the xz
    /// inertia positive definite (Ixx > 0, Izz > 0, Ixx Izz - Ixz^2 > 0), the
    /// hinge height non-negative, the stiffness within [0, 1e9] N m/rad and the
    /// damping within [0, 1e6] N m s/rad.
    pub fn validate(&self) -> Result<()> {
        for (name, value) in TORSO_NAMES.iter().zip(self.to_array()) {
            require_finite(&format!("torso.{name}"), value)?;
        }
        MASS.positive("torso.mass", self.mass)?;
        COORDINATE.signed("torso.x", self.x)?;
        COORDINATE.signed("torso.z", self.z)?;
        require_positive("torso.Ixx", self.i_xx)?;
        require_positive("torso.Izz", self.i_zz)?;
        INERTIA.signed("torso.Ixx", self.i_xx)?;
        INERTIA.signed("torso.Izz", self.i_zz)?;
        INERTIA.signed("torso.Ixz", self.i_xz)?;
        let det = self.i_xx * self.i_zz - self.i_xz * self.i_xz;
        if det <= 0.0 {
            return Err(Error::NonPhysical(format!(
                "torso inertia is not positive definite: Ixx*Izz - Ixz^2 = {}",
                fmt_value(det)
            )));
        }
        require_non_negative("torso.hinge_height", self.hinge_height)?;
        COORDINATE.signed("torso.hinge_height", self.hinge_height)?;
        require_non_negative("torso.stiffness", self.stiffness)?;
        HINGE_STIFFNESS.signed("torso.stiffness", self.stiffness)?;
        require_non_negative("torso.damping", self.damping)?;
        HINGE_DAMPING.signed("torso.damping", self.damping)?;
        Ok(())
    }
}

/// Hinge stiffness [N m/rad]: up to 1e9, a million times a rider's trunk
/// stiffness (about 1e2 to 1e3 N m/rad), far enough to study the rigid-rider
/// limit (the extended model converges to the Whipple model there).
const HINGE_STIFFNESS: Range = Range {
    min: 0.0,
    max: 1e9,
    unit: "N m/rad",
};

/// Hinge damping [N m s/rad]: up to 1e6, far beyond any overdamped hinge.
const HINGE_DAMPING: Range = Range {
    min: 0.0,
    max: 1e6,
    unit: "N m s/rad",
};

/// The Whipple parameters whose rear body B is `rear_frame`'s B (the rear frame
/// without the torso) and the torso merged into one rigid body by the parallel-axis
/// theorem, in the upright configuration. Every other parameter is copied.
pub fn merge_torso(rear_frame: &WhippleParameters, torso: &TorsoParameters) -> WhippleParameters {
    let (m_b, m_t) = (rear_frame.m_b, torso.mass);
    let m = m_b + m_t;
    let x = (m_b * rear_frame.x_b + m_t * torso.x) / m;
    let z = (m_b * rear_frame.z_b + m_t * torso.z) / m;
    let (dxb, dzb) = (rear_frame.x_b - x, rear_frame.z_b - z);
    let (dxt, dzt) = (torso.x - x, torso.z - z);
    WhippleParameters {
        m_b: m,
        x_b: x,
        z_b: z,
        i_bxx: rear_frame.i_bxx + torso.i_xx + m_b * dzb.powi(2) + m_t * dzt.powi(2),
        i_byy: rear_frame.i_byy
            + torso.i_yy()
            + m_b * (dxb.powi(2) + dzb.powi(2))
            + m_t * (dxt.powi(2) + dzt.powi(2)),
        i_bzz: rear_frame.i_bzz + torso.i_zz + m_b * dxb.powi(2) + m_t * dxt.powi(2),
        // Tensor entries carry the minus sign of the product of inertia.
        i_bxz: rear_frame.i_bxz + torso.i_xz - m_b * dxb * dzb - m_t * dxt * dzt,
        ..*rear_frame
    }
}

/// The inverse of [`merge_torso`]: the rear frame left when `torso` is taken out of
/// the rear body of `whipple`. Fails when the torso is at least as heavy as the rear
/// body or when the remaining inertia tensor is not physical.
pub fn split_torso(
    whipple: &WhippleParameters,
    torso: &TorsoParameters,
) -> Result<WhippleParameters> {
    torso.validate()?;
    let (m, m_t) = (whipple.m_b, torso.mass);
    let m_b = m - m_t;
    if m_b <= 0.0 || m_b.is_nan() {
        return Err(invalid(
            "torso.mass",
            m_t,
            &format!("must be less than the rear body mass mB = {m} kg to split it off"),
        ));
    }
    let (x, z) = (whipple.x_b, whipple.z_b);
    let x_b = (m * x - m_t * torso.x) / m_b;
    let z_b = (m * z - m_t * torso.z) / m_b;
    let (dxb, dzb) = (x_b - x, z_b - z);
    let (dxt, dzt) = (torso.x - x, torso.z - z);
    let rear = WhippleParameters {
        m_b,
        x_b,
        z_b,
        i_bxx: whipple.i_bxx - torso.i_xx - m_b * dzb.powi(2) - m_t * dzt.powi(2),
        i_byy: whipple.i_byy
            - torso.i_yy()
            - m_b * (dxb.powi(2) + dzb.powi(2))
            - m_t * (dxt.powi(2) + dzt.powi(2)),
        i_bzz: whipple.i_bzz - torso.i_zz - m_b * dxb.powi(2) - m_t * dxt.powi(2),
        i_bxz: whipple.i_bxz - torso.i_xz + m_b * dxb * dzb + m_t * dxt * dzt,
        ..*whipple
    };
    check_inertia_tensor("IB", rear.i_bxx, rear.i_byy, rear.i_bzz, rear.i_bxz).map_err(|e| {
        Error::NonPhysical(format!(
            "the rear frame left after splitting off the torso is not physical: {e}"
        ))
    })?;
    // A remainder computed here must be a rigid body, whose principal moments
    // obey the triangle inequality (given parameters that break it are only
    // warned about; a split that breaks it is a torso this body cannot carry).
    if let Some(e) = triangle_inequality("IB", rear.i_bxx, rear.i_byy, rear.i_bzz, rear.i_bxz) {
        return Err(Error::NonPhysical(format!(
            "the rear frame left after splitting off the torso is not physical: {e}"
        )));
    }
    Ok(rear)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_split_of_the_benchmark_round_trips() {
        let bench = WhippleParameters::benchmark();
        let torso = TorsoParameters::default_rider();
        let rear = split_torso(&bench, &torso).expect("split");
        rear.validate().expect("rear frame is physical");
        assert!((rear.m_b - 34.0).abs() < 1e-12);
        assert!((rear.x_b - 0.345).abs() < 1e-12);
        assert!((rear.z_b + 0.765).abs() < 1e-12);
        let back = merge_torso(&rear, &torso);
        for (a, b) in back.to_array().iter().zip(bench.to_array()) {
            assert!((a - b).abs() < 1e-12, "{a} != {b}");
        }
    }

    #[test]
    fn bad_torsos_are_rejected_naming_the_value() {
        let base = TorsoParameters::default_rider();
        let cases = [
            (TorsoParameters { mass: 0.0, ..base }, "torso.mass"),
            (TorsoParameters { i_xx: -1.0, ..base }, "torso.Ixx"),
            (TorsoParameters { i_xz: 3.0, ..base }, "positive definite"),
            (
                TorsoParameters {
                    stiffness: -1.0,
                    ..base
                },
                "torso.stiffness",
            ),
            (
                TorsoParameters {
                    damping: f64::NAN,
                    ..base
                },
                "torso.damping",
            ),
            (
                TorsoParameters {
                    hinge_height: -0.1,
                    ..base
                },
                "torso.hinge_height",
            ),
        ];
        for (torso, needle) in cases {
            let message = torso.validate().expect_err("must fail").to_string();
            assert!(message.contains(needle), "{message} should name {needle}");
        }
        let heavy = TorsoParameters { mass: 85.0, ..base };
        let message = split_torso(&WhippleParameters::benchmark(), &heavy)
            .expect_err("too heavy")
            .to_string();
        assert!(message.contains("torso.mass"), "{message}");
        let wide = TorsoParameters { i_xx: 9.0, ..base };
        let message = split_torso(&WhippleParameters::benchmark(), &wide)
            .expect_err("too much inertia")
            .to_string();
        assert!(message.contains("not physical"), "{message}");
    }

    #[test]
    fn map_round_trip_and_names() {
        let torso = TorsoParameters::default_rider();
        assert_eq!(TorsoParameters::from_map(&torso.to_map()), Ok(torso));
        let mut map = torso.to_map();
        map.remove("Ixz");
        assert_eq!(
            TorsoParameters::from_map(&map),
            Err(Error::MissingParameter("Ixz".into()))
        );
    }
}
