//! Lateral tyre properties of the detailed model: load-normalised cornering and
//! camber stiffness and relaxation length, per tyre.

use std::collections::BTreeMap;

use crate::error::Result;
use crate::params::{values_from_map, Range};

/// Parameter names of one tyre in files (table "tyres", flat or per `rear`/`front`).
pub const TYRE_NAMES: [&str; 3] = [
    "cornering_stiffness",
    "camber_stiffness",
    "relaxation_length",
];

/// One tyre's lateral force law (sigma / v) F' + F = Fz (C_alpha alpha + C_gamma gamma).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tyre {
    /// Load-normalised cornering stiffness C_alpha [1/rad].
    pub cornering_stiffness: f64,
    /// Load-normalised camber stiffness C_gamma [1/rad].
    pub camber_stiffness: f64,
    /// Relaxation length sigma [m].
    pub relaxation_length: f64,
}

impl Default for Tyre {
    /// The defaults of docs/models.rst: 11.5 /rad, 0.57 /rad, 0.175 m.
    fn default() -> Self {
        Tyre {
            cornering_stiffness: 11.5,
            camber_stiffness: 0.57,
            relaxation_length: 0.175,
        }
    }
}

impl Tyre {
    /// Builds and validates a tyre from a mapping holding exactly [`TYRE_NAMES`];
    /// `wheel` ("rear" or "front") prefixes the names in messages.
    pub fn from_map(map: &BTreeMap<String, f64>, wheel: &str) -> Result<Self> {
        let v = values_from_map(map, &TYRE_NAMES)?;
        let tyre = Tyre {
            cornering_stiffness: v[0],
            camber_stiffness: v[1],
            relaxation_length: v[2],
        };
        tyre.validate(wheel)?;
        Ok(tyre)
    }

    /// Cornering and camber stiffness within [1e-3, 1e6] /rad (camber also
    /// exactly 0), relaxation length within [1e-6, 1e2] m. Measured bicycle tyres
    /// have load-normalised stiffnesses of about 0.1 to 30 /rad and relaxation
    /// lengths of a few centimetres; the ranges leave orders of magnitude on
    /// either side, up to the rigid-tyre limit (the detailed model converges to
    /// the extended model as the stiffness grows).
    pub fn validate(&self, wheel: &str) -> Result<()> {
        TYRE_STIFFNESS.positive(
            &format!("tyres.{wheel}.cornering_stiffness"),
            self.cornering_stiffness,
        )?;
        TYRE_STIFFNESS.zero_or_positive(
            &format!("tyres.{wheel}.camber_stiffness"),
            self.camber_stiffness,
        )?;
        RELAXATION_LENGTH.positive(
            &format!("tyres.{wheel}.relaxation_length"),
            self.relaxation_length,
        )
    }
}

/// Tyre relaxation length [m]: down to 1 um, for studies of the rigid-tyre limit
/// (stiffness 1e6 /rad with the lag scaled alike, sigma = 0.175 m * 11.5 / 1e6);
/// a far smaller one (1e-300 m) only makes the tyre roots -v/sigma overflow.
const RELAXATION_LENGTH: Range = Range {
    min: 1e-6,
    max: 1e2,
    unit: "m",
};

/// Load-normalised tyre stiffness [1/rad].
const TYRE_STIFFNESS: Range = Range {
    min: 1e-3,
    max: 1e6,
    unit: "/rad",
};

/// The rear and front tyre.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TyreParameters {
    /// Rear tyre.
    pub rear: Tyre,
    /// Front tyre.
    pub front: Tyre,
}

impl TyreParameters {
    /// The same tyre front and rear.
    pub fn both(tyre: Tyre) -> Self {
        TyreParameters {
            rear: tyre,
            front: tyre,
        }
    }

    /// Validates both tyres.
    pub fn validate(&self) -> Result<()> {
        self.rear.validate("rear")?;
        self.front.validate("front")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() {
        TyreParameters::default().validate().expect("valid");
        let bad = TyreParameters {
            front: Tyre {
                relaxation_length: 0.0,
                ..Tyre::default()
            },
            ..TyreParameters::default()
        };
        let message = bad.validate().expect_err("invalid").to_string();
        assert!(
            message.contains("tyres.front.relaxation_length"),
            "{message}"
        );
        let tiny = Tyre {
            relaxation_length: 1e-300,
            ..Tyre::default()
        };
        let message = tiny.validate("rear").expect_err("invalid").to_string();
        assert!(
            message.contains("relaxation_length' = 1e-300 must be within [1e-6, 100] m"),
            "{message}"
        );
        let map: BTreeMap<String, f64> = [
            ("cornering_stiffness".to_string(), 12.0),
            ("camber_stiffness".to_string(), 0.5),
            ("relaxation_length".to_string(), 0.2),
        ]
        .into_iter()
        .collect();
        let tyre = Tyre::from_map(&map, "rear").expect("tyre");
        assert_eq!(tyre.cornering_stiffness, 12.0);
    }
}
