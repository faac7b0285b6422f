//! Lateral tyre properties of the detailed model: load-normalised cornering and
//! camber stiffness and relaxation length, per tyre.

use std::collections::BTreeMap;

use crate::error::Result;
use crate::params::{require_finite, require_non_negative, require_positive, values_from_map};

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
    /// SPEC 3.3: 11.5 /rad, 0.57 /rad, 0.175 m.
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

    /// Positive cornering stiffness and relaxation length, finite non-negative
    /// camber stiffness.
    pub fn validate(&self, wheel: &str) -> Result<()> {
        require_positive(
            &format!("tyres.{wheel}.cornering_stiffness"),
            self.cornering_stiffness,
        )?;
        require_finite(
            &format!("tyres.{wheel}.camber_stiffness"),
            self.camber_stiffness,
        )?;
        require_non_negative(
            &format!("tyres.{wheel}.camber_stiffness"),
            self.camber_stiffness,
        )?;
        require_positive(
            &format!("tyres.{wheel}.relaxation_length"),
            self.relaxation_length,
        )
    }
}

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
