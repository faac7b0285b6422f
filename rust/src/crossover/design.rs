//! The crossover rider's gains by successive loop closure (Hess, Moore &
//! Hubbard 2012; HumanControl's `exact_gains`).

use super::properties::{CrossoverGains, CrossoverProperties};
use crate::error::{Error, Result};
use crate::models::LinearModel;

/// The five loop gains of the crossover rider on `model` at `speed`.
pub fn design_gains(
    model: &dyn LinearModel,
    speed: f64,
    p: &CrossoverProperties,
) -> Result<CrossoverGains> {
    p.validate()?;
    let _ = model;
    Err(Error::argument(
        "speed",
        speed,
        "the crossover gain design is not built yet",
    ))
}
