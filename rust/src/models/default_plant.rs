//! The default riding plant of a parameter set (docs/models.rst): the paper's
//! detailed bicycle-rider model (Edelmann, Haudum & Plöchl 2015, section 2.1: torso
//! and slipping tyres) when the set carries a rider to split the default torso off,
//! and the detailed model without the torso ([`DetailedNoTorsoModel`]) when it does
//! not: a bare bicycle, whose rear body is lighter than the default torso, or a set
//! the caller says carries no rider.

use super::detailed::DetailedModel;
use super::detailed_no_torso::DetailedNoTorsoModel;
use super::torso::{split_torso, TorsoParameters};
use super::tyres::TyreParameters;
use super::LinearModel;
use crate::error::{fmt_value, Result};
use crate::params::WhippleParameters;

/// The model of [`default_plant`].
#[derive(Debug, Clone, PartialEq)]
pub enum RidingPlant {
    /// The detailed model: the default torso split off the rear body, default tyres.
    Detailed(DetailedModel),
    /// The detailed model without the torso: the rear body as given, default tyres.
    DetailedNoTorso(DetailedNoTorsoModel),
}

/// A default riding plant with the reason it was chosen.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantChoice {
    /// The model.
    pub plant: RidingPlant,
    /// Why, for people: e.g. "detailed (torso, slipping tyres)" or "detailed, no
    /// torso: the parameters carry no rider (rear body mass mB = 22.5 kg is below
    /// the default torso's 51 kg)".
    pub reason: String,
}

impl PlantChoice {
    /// The plant as a [`LinearModel`].
    pub fn model(&self) -> &dyn LinearModel {
        match &self.plant {
            RidingPlant::Detailed(m) => m,
            RidingPlant::DetailedNoTorso(m) => m,
        }
    }

    /// The plant's machine-readable name (`detailed` or `detailed_no_torso`).
    pub fn name(&self) -> &'static str {
        self.model().name()
    }

    /// The plant, boxed.
    pub fn into_model(self) -> Box<dyn LinearModel> {
        match self.plant {
            RidingPlant::Detailed(m) => Box::new(m),
            RidingPlant::DetailedNoTorso(m) => Box::new(m),
        }
    }
}

/// The reason given for the detailed plant.
pub const DETAILED_REASON: &str = "detailed (torso, slipping tyres)";

/// The paper's default riding plant for the bicycle `parameters` (its rear body
/// with any rider rigid on it, as in the benchmark), on the default tyres.
///
/// `carries_rider`: `Some(true)` asks for the detailed model with the default
/// torso split off the rear body (an error, naming the torso's and the rear body's
/// mass, when it cannot be split off); `Some(false)` for the model without the
/// torso; `None` decides by the rear body: a rear body mass mB at or below the
/// default torso's mass carries no rider, and a heavier one whose remainder after
/// the split is not a physical body (e.g. a heavy bare cargo bicycle) is ridden
/// without the torso as well, the reason naming the split's failure.
pub fn default_plant(
    parameters: &WhippleParameters,
    carries_rider: Option<bool>,
) -> Result<PlantChoice> {
    parameters.validate()?;
    let torso = TorsoParameters::default_rider();
    let tyres = TyreParameters::default();
    let detailed = || -> Result<PlantChoice> {
        let rear = split_torso(parameters, &torso)?;
        Ok(PlantChoice {
            plant: RidingPlant::Detailed(DetailedModel::new(rear, torso, tyres)?),
            reason: DETAILED_REASON.into(),
        })
    };
    let without = |why: String| -> Result<PlantChoice> {
        Ok(PlantChoice {
            plant: RidingPlant::DetailedNoTorso(DetailedNoTorsoModel::new(*parameters, tyres)?),
            reason: format!("detailed, no torso: {why}"),
        })
    };
    match carries_rider {
        Some(true) => detailed(),
        Some(false) => without("the parameters carry no rider (carries_rider = false)".into()),
        None if parameters.m_b <= torso.mass => without(format!(
            "the parameters carry no rider (rear body mass mB = {} kg is not above the \
             default torso's {} kg)",
            fmt_value(parameters.m_b),
            fmt_value(torso.mass)
        )),
        None => match split_torso(parameters, &torso) {
            Ok(_) => detailed(),
            Err(error) => without(format!(
                "the default torso cannot be split off the rear body ({error})"
            )),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stability::eigenvalues_at;

    fn bare() -> WhippleParameters {
        WhippleParameters {
            m_b: 22.5,
            x_b: 0.4,
            z_b: -0.6,
            i_bxx: 1.2,
            i_byy: 1.9,
            i_bzz: 0.9,
            i_bxz: 0.3,
            ..WhippleParameters::benchmark()
        }
    }

    #[test]
    fn a_set_with_a_rider_gets_the_detailed_model_of_the_default_split() {
        let choice = default_plant(&WhippleParameters::benchmark(), None).expect("plant");
        assert_eq!(choice.name(), "detailed");
        assert_eq!(choice.reason, DETAILED_REASON);
        let want = DetailedModel::benchmark_with_rider();
        assert_eq!(choice.plant, RidingPlant::Detailed(want));
        let same = default_plant(&WhippleParameters::benchmark(), Some(true)).expect("plant");
        assert_eq!(same, choice);
        // Its rider's internal model is the bicycle as given.
        let merged = choice.model().whipple_reduction();
        assert!((merged.m_b - 85.0).abs() < 1e-12 && (merged.i_bxz - 2.4).abs() < 1e-12);
    }

    #[test]
    fn a_bare_bicycle_gets_the_model_without_the_torso() {
        let choice = default_plant(&bare(), None).expect("plant");
        assert_eq!(choice.name(), "detailed_no_torso");
        assert_eq!(
            choice.reason,
            "detailed, no torso: the parameters carry no rider (rear body mass mB = 22.5 \
             kg is not above the default torso's 51 kg)"
        );
        let want = DetailedNoTorsoModel::new(bare(), TyreParameters::default()).expect("model");
        assert_eq!(choice.plant, RidingPlant::DetailedNoTorso(want));
        assert_eq!(choice.model().whipple_reduction(), bare());
        assert!(eigenvalues_at(choice.model(), 4.0).is_ok());
        assert_eq!(choice.into_model().n_states(), 8);
    }

    #[test]
    fn the_flag_overrides_the_rule() {
        let choice = default_plant(&WhippleParameters::benchmark(), Some(false)).expect("plant");
        assert_eq!(choice.name(), "detailed_no_torso");
        assert!(
            choice.reason.contains("carries_rider = false"),
            "{}",
            choice.reason
        );
        // Asking for a rider on a bare bicycle is the split's error.
        let message = default_plant(&bare(), Some(true))
            .expect_err("no rider")
            .to_string();
        assert!(
            message.contains("torso.mass") && message.contains("mB = 22.5"),
            "{message}"
        );
    }

    #[test]
    fn a_heavy_body_that_cannot_be_split_is_ridden_without_the_torso() {
        // 60 kg, but its roll inertia is below the torso's own.
        let heavy = WhippleParameters {
            m_b: 60.0,
            i_bxx: 3.0,
            ..bare()
        };
        let choice = default_plant(&heavy, None).expect("plant");
        assert_eq!(choice.name(), "detailed_no_torso");
        assert!(
            choice.reason.contains("cannot be split off") && choice.reason.contains("not physical"),
            "{}",
            choice.reason
        );
        assert!(default_plant(&heavy, Some(true)).is_err());
    }

    #[test]
    fn bad_parameters_are_refused() {
        let bad = WhippleParameters {
            m_b: f64::NAN,
            ..WhippleParameters::benchmark()
        };
        for flag in [None, Some(true), Some(false)] {
            let message = default_plant(&bad, flag).expect_err("nan").to_string();
            assert!(message.contains("mB"), "{message}");
        }
    }
}
