//! The closed loop: a rider (see [`crate::rider`]) riding any linear plant
//! along a path at constant speed.
//!
//! * [`augment`]: the augmented linear system (path errors, neuromuscular low
//!   pass, heading) that the rider's design, the loop and the transfer
//!   functions share;
//! * [`config`]: the settings of a run and how it can end;
//! * [`crossover`]: the crossover rider of Hess, Moore & Hubbard (2012) at run
//!   time, the second rider the loop rides;
//! * [`preview`]: windowed sums of the path curvature for preview and prediction;
//! * [`run`]: the loop itself, prepared once and run without allocating;
//! * [`linear_loop`]: the whole loop at one speed as one linear discrete-time
//!   system at the rider's sample time, for analysis and export;
//! * [`metrics`]: the summary of a run, in constant memory;
//! * [`history`]: histories kept every k-th step.

pub mod augment;
pub mod config;
pub mod crossover;
pub mod history;
pub mod linear_loop;
pub mod metrics;
pub mod nonlinear_step;
pub mod plant;
pub mod preview;
pub mod run;

pub use config::{Disturbance, SimulationConfig, Status};
pub use history::{History, MetricsOnly, Observer, SimulationResult};
pub use linear_loop::LinearLoop;
pub use metrics::Metrics;
pub use plant::Plant;
pub use run::ClosedLoop;

use crate::crossover::{design_gains, CrossoverGains, CrossoverProperties};
use crate::error::Result;
use crate::models::{LinearModel, WhippleModel};
use crate::path::Path;
use crate::rider::{design, RiderProperties};

/// The rider's internal model: by default the Whipple reduction of the plant
/// being ridden (its own bicycle, torso locked, tyres rigid), or another model
/// (a rider who does not know the bicycle).
pub enum InternalModel<'a> {
    /// The plant's own Whipple reduction ([`LinearModel::whipple_reduction`]).
    Plant,
    /// A given model.
    Given(&'a dyn LinearModel),
}

/// The model `internal` stands for when riding `plant` (its Whipple reduction
/// is built into `own`).
fn resolve<'a>(
    plant: Plant<'_>,
    internal: InternalModel<'a>,
    own: &'a mut Option<WhippleModel>,
) -> Result<&'a dyn LinearModel> {
    Ok(match internal {
        InternalModel::Plant => own.insert(WhippleModel::new(plant.whipple_reduction())?),
        InternalModel::Given(model) => model,
    })
}

/// The whole loop of `plant` ridden by the rider with `properties` (and the
/// internal model `internal`) at `speed`, as one linear system at the rider's
/// sample time (see [`linear_loop`]).
pub fn linear_loop_at(
    plant: &dyn LinearModel,
    internal: InternalModel<'_>,
    properties: &RiderProperties,
    speed: f64,
) -> Result<LinearLoop> {
    let mut own = None;
    let internal = resolve(Plant::Linear(plant), internal, &mut own)?;
    properties.validate()?;
    let d = design(internal, properties, speed)?;
    linear_loop::linear_loop(plant, &d, properties)
}

/// Resolves `internal` for `plant` and designs the rider at `config.speed`
/// (no rider: an uncontrolled run).
fn prepare(
    plant: Plant<'_>,
    internal: InternalModel<'_>,
    properties: Option<&RiderProperties>,
    path: &Path,
    config: &SimulationConfig,
) -> Result<ClosedLoop> {
    let Some(properties) = properties else {
        return ClosedLoop::build(plant, None, path, config);
    };
    let mut own = None;
    let internal = resolve(plant, internal, &mut own)?;
    properties.validate()?;
    config.check(properties.sample_time)?;
    let d = design(internal, properties, config.speed)?;
    ClosedLoop::build(plant, Some((&d, properties)), path, config)
}

/// Runs the closed loop once with histories of every `record_every`-th step.
/// `interrupted` is asked now and then whether to stop.
pub fn simulate(
    plant: &dyn LinearModel,
    internal: InternalModel<'_>,
    properties: &RiderProperties,
    path: &Path,
    config: &SimulationConfig,
    record_every: usize,
    interrupted: &mut dyn FnMut() -> bool,
) -> Result<SimulationResult> {
    simulate_plant(
        Plant::Linear(plant),
        internal,
        Some(properties),
        path,
        config,
        record_every,
        interrupted,
    )
}

/// As [`simulate`] on any plant, linear or nonlinear, and with or without a
/// rider (`None`: the plant from its initial state under the disturbance alone).
pub fn simulate_plant(
    plant: Plant<'_>,
    internal: InternalModel<'_>,
    properties: Option<&RiderProperties>,
    path: &Path,
    config: &SimulationConfig,
    record_every: usize,
    interrupted: &mut dyn FnMut() -> bool,
) -> Result<SimulationResult> {
    let run = prepare(plant, internal, properties, path, config)?;
    let mut history = run.history(record_every)?;
    let metrics = run.run(&mut history, interrupted)?;
    Ok(SimulationResult {
        state_names: run.state_names().to_vec(),
        input_names: run.input_names().to_vec(),
        history,
        metrics,
    })
}

/// Runs the closed loop once keeping only the metrics.
pub fn simulate_metrics(
    plant: &dyn LinearModel,
    internal: InternalModel<'_>,
    properties: &RiderProperties,
    path: &Path,
    config: &SimulationConfig,
) -> Result<Metrics> {
    simulate_plant_metrics(
        Plant::Linear(plant),
        internal,
        Some(properties),
        path,
        config,
    )
}

/// As [`simulate_metrics`] on any plant, with or without a rider.
pub fn simulate_plant_metrics(
    plant: Plant<'_>,
    internal: InternalModel<'_>,
    properties: Option<&RiderProperties>,
    path: &Path,
    config: &SimulationConfig,
) -> Result<Metrics> {
    prepare(plant, internal, properties, path, config)?.run_metrics()
}

/// The gains the crossover rider with `properties` rides `plant` with at
/// `speed`: the properties' own when they give them, else designed by
/// [`design_gains`] on the plant itself (a nonlinear plant: on its
/// linearisation, [`crate::models::nonlinear::NonlinearPlant::linear_model`]).
pub fn crossover_gains(
    plant: Plant<'_>,
    properties: &CrossoverProperties,
    speed: f64,
) -> Result<CrossoverGains> {
    properties.validate()?;
    if let Some(gains) = properties.gains {
        crossover::check_gains(&gains)?;
        return Ok(gains);
    }
    match plant {
        Plant::Linear(model) => design_gains(model, speed, properties),
        Plant::Nonlinear(model) => design_gains(&*model.linear_model()?, speed, properties),
    }
}

/// Runs `plant` ridden by the crossover rider with `properties` along `path`
/// once, with histories of every `record_every`-th step; returns the run and
/// the gains it rode with ([`crossover_gains`]).
pub fn simulate_crossover(
    plant: Plant<'_>,
    properties: &CrossoverProperties,
    path: &Path,
    config: &SimulationConfig,
    record_every: usize,
    interrupted: &mut dyn FnMut() -> bool,
) -> Result<(SimulationResult, CrossoverGains)> {
    let gains = crossover_gains(plant, properties, config.speed)?;
    let run = ClosedLoop::build_crossover(plant, properties, gains, path, config)?;
    let mut history = run.history(record_every)?;
    let metrics = run.run(&mut history, interrupted)?;
    let result = SimulationResult {
        state_names: run.state_names().to_vec(),
        input_names: run.input_names().to_vec(),
        history,
        metrics,
    };
    Ok((result, gains))
}

/// As [`simulate_crossover`] keeping only the metrics.
pub fn simulate_crossover_metrics(
    plant: Plant<'_>,
    properties: &CrossoverProperties,
    path: &Path,
    config: &SimulationConfig,
) -> Result<(Metrics, CrossoverGains)> {
    let gains = crossover_gains(plant, properties, config.speed)?;
    let run = ClosedLoop::build_crossover(plant, properties, gains, path, config)?;
    Ok((run.run_metrics()?, gains))
}

/// Whether the rider's internal model is an exact copy of `plant` at `speed`:
/// the same model with the same states, inputs and state space. Such a rider,
/// predicting over its delay without noise, cancels the delay exactly (its
/// prediction of the current state is the current state), so studies of delay
/// on it show nothing; the paper's setting rides a plant (torso, slipping
/// tyres) that the rider's Whipple model only approximates.
pub fn internal_model_is_exact(
    plant: &dyn LinearModel,
    internal: InternalModel<'_>,
    speed: f64,
) -> Result<bool> {
    let own;
    let internal: &dyn LinearModel = match internal {
        InternalModel::Plant => {
            own = WhippleModel::new(plant.whipple_reduction())?;
            &own
        }
        InternalModel::Given(model) => model,
    };
    if internal.name() != plant.name()
        || internal.state_names() != plant.state_names()
        || internal.input_names() != plant.input_names()
    {
        return Ok(false);
    }
    Ok(internal.state_space(speed)? == plant.state_space(speed)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::DetailedModel;
    use crate::params::WhippleParameters;

    #[test]
    fn only_a_copy_of_the_plant_is_an_exact_internal_model() {
        let whipple = WhippleModel::new(WhippleParameters::benchmark()).expect("model");
        let exact = |plant: &dyn LinearModel, internal| {
            internal_model_is_exact(plant, internal, 4.0).expect("check")
        };
        assert!(exact(&whipple, InternalModel::Plant));
        assert!(exact(&whipple, InternalModel::Given(&whipple)));
        let heavier = WhippleModel::new(WhippleParameters {
            m_b: 90.0,
            ..WhippleParameters::benchmark()
        })
        .expect("model");
        assert!(!exact(&whipple, InternalModel::Given(&heavier)));
        assert!(!exact(&heavier, InternalModel::Given(&whipple)));
        // The paper's setting: the Whipple reduction of a plant with a torso and
        // slipping tyres is not the plant.
        let detailed = DetailedModel::benchmark_with_rider();
        assert!(!exact(&detailed, InternalModel::Plant));
    }
}
