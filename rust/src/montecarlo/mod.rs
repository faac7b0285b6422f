//! Monte Carlo rider studies (Edelmann, Haudum & Plöchl 2015, used the way the
//! design card's third use asks: many riders through one manoeuvre): draw
//! rider properties, bicycles, speeds and paths from a [`Study`], run each
//! sample's closed loop, and collect its metrics.
//!
//! Parallelism and reproducibility. [`run_batch`] runs the samples of an index
//! range on a rayon pool. Sample i's draws come from its own generator seeded by
//! (root seed, i) only (see [`distribution::sample_seed`]) and its run depends
//! on nothing else, so a sample's metrics are bit-identical for any thread count
//! and any split of the index range into chunks, locally or on a cluster.
//!
//! Reuse. The rider's design (DARE and preview gains) depends on the internal
//! model, the speed and the design-relevant rider properties (see
//! [`DesignKey`]); the crossover rider's gains on the plant, the speed and its
//! design properties (see [`GainsKey`]: a study that draws none of them
//! designs once per speed); paths depend on the manoeuvre parameters and the
//! speed. All are cached per batch, up to [`CACHE_LIMIT`] entries each, and
//! shared as `Arc`s.
//!
//! Invalid draws. A draw whose parameters fail validation, whose plant cannot
//! be built or whose plant matrix the eigenvalue solver rejects, whose rider
//! cannot be designed, or whose run is refused is an *invalid* sample with its
//! reason; it is counted, never dropped, and never stops the study.

pub mod distribution;
pub mod manoeuvre;
pub mod study;
pub mod value;

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use rayon::prelude::*;

use crate::closed_loop::{ClosedLoop, Disturbance, Metrics, Plant, SimulationConfig, Status};
use crate::crossover::{CrossoverGains, CrossoverProperties};
use crate::eigen::eigenvalues;
use crate::error::{Error, Result};
use crate::models::nonlinear::{NonlinearExtended, NonlinearPlant, NonlinearWhipple, SpeedMode};
use crate::models::{
    merge_torso, DetailedModel, DetailedNoTorsoModel, ExtendedModel, LinearModel, WhippleModel,
};
use crate::params::WhippleParameters;
use crate::rider::{design, RiderDesign, RiderProperties};

pub use distribution::{sample_seed, Distribution};
pub use study::{Draw, PlantKind, Study};
pub use value::Value;

/// Most entries of each per-batch cache (designs, paths); beyond it values are
/// computed without being kept, so memory stays bounded.
pub const CACHE_LIMIT: usize = 4096;
/// Most samples of one batch call.
pub const MAX_BATCH: u64 = 10_000_000;
/// Most threads of one batch's pool.
pub const MAX_THREADS: usize = 1024;
/// Most samples whose histories one batch keeps.
pub const MAX_HISTORIES: usize = 1000;

/// Number of metric columns.
pub const N_METRICS: usize = 16;

/// Metric columns of the table, in order (see [`metric_values`]).
pub const METRIC_NAMES: [&str; N_METRICS] = [
    "max_lateral_deviation",
    "rms_lateral_deviation",
    "peak_steer_torque",
    "peak_lean_torque",
    "peak_roll",
    "steady_roll",
    "expected_steady_roll",
    "fall_time",
    "counter_steer",
    "counter_steer_angle",
    "outward_excursion",
    "counter_steer_torque",
    "steady_steer_torque",
    "turn_direction",
    "peak_steer",
    "within_linear_range",
];

/// How a sample ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SampleStatus {
    /// Rode the whole manoeuvre.
    Completed,
    /// Fell (|roll| beyond the limit).
    Fell,
    /// A state became non-finite.
    Diverged,
    /// The draw could not be run (see the reason).
    Invalid,
    /// The rider lost the path (|lateral deviation| beyond the path limit).
    LostPath,
    /// A nonlinear plant's contact constraint had no solution.
    ContactLost,
}

impl SampleStatus {
    /// Names, indexed by the status code of [`SampleStatus::code`].
    pub const NAMES: [&'static str; 6] = [
        "completed",
        "fell",
        "diverged",
        "invalid",
        "lost_path",
        "contact_lost",
    ];

    /// 0 completed, 1 fell, 2 diverged, 3 invalid, 4 lost path, 5 contact lost.
    pub fn code(&self) -> u8 {
        *self as u8
    }
}

/// The outcome of one sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Status.
    pub status: SampleStatus,
    /// Metrics in [`METRIC_NAMES`] order (NaN for invalid samples; fall_time NaN
    /// when the bicycle did not fall; counter_steer flags as 1/0, NaN if undefined).
    pub metrics: [f64; N_METRICS],
    /// Why an invalid sample is invalid.
    pub reason: Option<String>,
}

/// Decimated histories of one sample.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct History {
    /// Time [s].
    pub time: Vec<f64>,
    /// Lateral deviation [m].
    pub lateral_deviation: Vec<f64>,
    /// Roll [rad].
    pub roll: Vec<f64>,
    /// Applied torque of the rider's first channel [N m].
    pub applied_torque: Vec<f64>,
    /// Rear contact X [m].
    pub x: Vec<f64>,
    /// Rear contact Y [m].
    pub y: Vec<f64>,
}

/// The samples of one index range.
#[derive(Debug, Clone, PartialEq)]
pub struct Batch {
    /// First index.
    pub start: u64,
    /// Draws, one per sample.
    pub draws: Vec<Draw>,
    /// Outcomes, one per sample.
    pub outcomes: Vec<Outcome>,
    /// (index, history) for the requested samples in the range.
    pub histories: Vec<(u64, History)>,
}

fn flag(x: Option<bool>) -> f64 {
    x.map_or(f64::NAN, |b| if b { 1.0 } else { 0.0 })
}

/// The table row of a run's metrics.
pub fn metric_values(m: &Metrics) -> [f64; N_METRICS] {
    [
        m.max_lateral_deviation,
        m.rms_lateral_deviation,
        m.peak_steer_torque,
        m.peak_lean_torque,
        m.peak_roll,
        m.steady_roll.unwrap_or(f64::NAN),
        m.expected_steady_roll,
        m.fall_time.unwrap_or(f64::NAN),
        flag(m.counter_steer),
        m.counter_steer_angle,
        m.outward_excursion,
        m.counter_steer_torque,
        m.steady_steer_torque.unwrap_or(f64::NAN),
        m.turn_direction,
        m.peak_steer,
        flag(Some(m.within_linear_range)),
    ]
}

/// One sample's closed loop, metrics only, with the rider's design from the
/// cache: the single place where the batch runner runs the loop.
pub fn run_sample<'a>(
    plant: impl Into<Plant<'a>>,
    design: &RiderDesign,
    properties: &RiderProperties,
    path: &crate::path::Path,
    config: &SimulationConfig,
) -> Result<Metrics> {
    ClosedLoop::build(plant.into(), Some((design, properties)), path, config)?.run_metrics()
}

/// What the rider's design depends on: the internal model's parameters, the
/// speed, and the properties `rider::design` reads (neuromuscular frequency,
/// damping and model, preview time, sample time, inputs, Bryson scales). Delay,
/// prediction, torque limit, noise and seed act at run time only.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct DesignKey(Vec<u64>);

impl DesignKey {
    /// The key of a design.
    pub fn new(internal: &WhippleParameters, p: &RiderProperties, speed: f64) -> Self {
        let mut k: Vec<u64> = internal.to_array().iter().map(|x| x.to_bits()).collect();
        k.extend(
            [
                speed,
                p.neuromuscular_frequency,
                p.neuromuscular_damping,
                p.preview_time,
                p.sample_time,
                p.lateral_deviation_scale,
                p.heading_error_scale,
                // None (scaled with the bicycle, whose parameters are in the key)
                // as NaN: one key for it, never equal to a number's.
                p.torque_scale.unwrap_or(f64::NAN),
            ]
            .iter()
            .map(|x| x.to_bits()),
        );
        k.push(u64::from(p.neuromuscular_model));
        fn text(k: &mut Vec<u64>, s: &str) {
            k.push(s.len() as u64);
            k.extend(s.bytes().map(u64::from));
        }
        for name in &p.inputs {
            text(&mut k, name);
        }
        for (name, scale) in &p.state_scales {
            text(&mut k, name);
            k.push(scale.to_bits());
        }
        DesignKey(k)
    }
}

/// What the crossover rider's gains depend on: the plant (its kind and every
/// parameter of bicycle, torso and tyres), the speed, and the properties
/// [`crate::crossover::design_gains`] reads (input, neuromuscular frequency
/// and damping, peak ratio, crossover frequencies, given gains). Preview and
/// path filter act at run time only.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct GainsKey(Vec<u64>);

impl GainsKey {
    /// The key of the gains of `p` on the plant `plant` built from `setup`.
    pub fn new(plant: PlantKind, setup: &study::SampleSetup, p: &CrossoverProperties) -> Self {
        let mut k: Vec<u64> = vec![plant as u64, setup.speed.to_bits(), p.input as u64];
        k.extend(setup.bicycle.to_array().iter().map(|x| x.to_bits()));
        if plant.has_torso() {
            k.extend(setup.torso.to_array().iter().map(|x| x.to_bits()));
        }
        if plant.has_tyres() {
            for t in [&setup.tyres.rear, &setup.tyres.front] {
                k.extend(
                    [
                        t.cornering_stiffness,
                        t.camber_stiffness,
                        t.relaxation_length,
                    ]
                    .iter()
                    .map(|x| x.to_bits()),
                );
            }
        }
        k.extend(
            [
                p.neuromuscular_frequency,
                p.neuromuscular_damping,
                p.peak_ratio,
            ]
            .iter()
            .chain(p.crossovers().iter())
            .map(|x| x.to_bits()),
        );
        match p.gains {
            Some(g) => k.extend(g.values().iter().map(|x| x.to_bits())),
            None => k.push(u64::MAX),
        }
        GainsKey(k)
    }
}

type PathKey = Vec<u64>;

/// Bounded, thread-safe caches of one batch.
#[derive(Default)]
struct Caches {
    designs: Mutex<HashMap<DesignKey, Arc<RiderDesign>>>,
    gains: Mutex<HashMap<GainsKey, Arc<CrossoverGains>>>,
    paths: Mutex<HashMap<PathKey, Arc<manoeuvre::Built>>>,
}

fn cached<K: std::hash::Hash + Eq, V>(
    map: &Mutex<HashMap<K, Arc<V>>>,
    key: K,
    make: impl FnOnce() -> Result<V>,
) -> Result<Arc<V>> {
    if let Some(v) = map.lock().ok().and_then(|m| m.get(&key).cloned()) {
        return Ok(v);
    }
    // Computed outside the lock: two threads may both compute a missing entry;
    // the computation is deterministic, so either copy is the same.
    let v = Arc::new(make()?);
    if let Ok(mut m) = map.lock() {
        if m.len() < CACHE_LIMIT {
            m.insert(key, v.clone());
        }
    }
    Ok(v)
}

/// A sample's plant.
enum SamplePlant {
    Linear(Box<dyn LinearModel>),
    Nonlinear(Arc<dyn NonlinearPlant>),
}

impl SamplePlant {
    fn as_plant(&self) -> Plant<'_> {
        match self {
            SamplePlant::Linear(model) => Plant::Linear(&**model),
            SamplePlant::Nonlinear(model) => Plant::Nonlinear(model),
        }
    }
}

struct Models {
    plant: SamplePlant,
    internal: WhippleModel,
    internal_parameters: WhippleParameters,
}

fn build_models(study: &Study, setup: &study::SampleSetup) -> Result<Models> {
    let nominal_internal = || {
        if study.plant.has_torso() {
            merge_torso(&study.bicycle, &study.torso)
        } else {
            study.bicycle
        }
    };
    let linear = |model: Box<dyn LinearModel>| SamplePlant::Linear(model);
    let plant = match study.plant {
        PlantKind::Whipple => linear(Box::new(WhippleModel::new(setup.bicycle)?)),
        PlantKind::Extended => linear(Box::new(ExtendedModel::new(setup.bicycle, setup.torso)?)),
        PlantKind::Detailed => linear(Box::new(DetailedModel::new(
            setup.bicycle,
            setup.torso,
            setup.tyres,
        )?)),
        PlantKind::DetailedNoTorso => linear(Box::new(DetailedNoTorsoModel::new(
            setup.bicycle,
            setup.tyres,
        )?)),
        PlantKind::NonlinearWhipple => SamplePlant::Nonlinear(Arc::new(NonlinearWhipple::new(
            setup.bicycle,
            SpeedMode::Held,
        )?)),
        PlantKind::NonlinearExtended => SamplePlant::Nonlinear(Arc::new(NonlinearExtended::new(
            setup.bicycle,
            setup.torso,
            SpeedMode::Held,
        )?)),
    };
    let own = plant.as_plant().whipple_reduction();
    let internal_parameters = if study.internal_follows {
        own
    } else {
        nominal_internal()
    };
    Ok(Models {
        plant,
        internal: WhippleModel::new(internal_parameters)?,
        internal_parameters,
    })
}

/// Everything for one sample's run, or the reason it cannot run.
struct Prepared {
    models: Models,
    rider: SampleRider,
    built: Arc<manoeuvre::Built>,
    config: SimulationConfig,
}

/// The rider of one sample, designed.
enum SampleRider {
    /// The paper's rider: its design and properties.
    Paper(Arc<RiderDesign>, RiderProperties),
    /// The crossover rider: its properties and gains.
    Crossover(CrossoverProperties, Arc<CrossoverGains>),
}

impl Prepared {
    /// The sample's closed loop, ready to run.
    fn closed_loop(&self) -> Result<ClosedLoop> {
        let plant = self.models.plant.as_plant();
        match &self.rider {
            SampleRider::Paper(design, properties) => ClosedLoop::build(
                plant,
                Some((design, properties)),
                &self.built.path,
                &self.config,
            ),
            SampleRider::Crossover(properties, gains) => ClosedLoop::build_crossover(
                plant,
                properties,
                **gains,
                &self.built.path,
                &self.config,
            ),
        }
    }
}

fn prepare(study: &Study, caches: &Caches, draw: &Draw) -> Result<Prepared> {
    if let Some(reason) = &draw.failure {
        return Err(Error::argument("draw", "rejected", reason));
    }
    let setup = study.sample_setup(&draw.values, draw.noise_seed)?;
    let models = build_models(study, &setup)?;
    let speed = setup.speed;
    if let SamplePlant::Linear(plant) = &models.plant {
        let ss = plant.state_space(speed)?;
        let values = eigenvalues(&ss.a)?;
        if values
            .iter()
            .any(|z| !(z.re.is_finite() && z.im.is_finite()))
        {
            return Err(Error::Numerical(
                "the plant has non-finite eigenvalues".into(),
            ));
        }
    }
    let rider = match &setup.crossover {
        Some(p) => {
            let gains = cached(&caches.gains, GainsKey::new(study.plant, &setup, p), || {
                crate::closed_loop::crossover_gains(models.plant.as_plant(), p, speed)
            })?;
            SampleRider::Crossover(p.clone(), gains)
        }
        None => {
            let properties = setup.properties.clone();
            let design = cached(
                &caches.designs,
                DesignKey::new(&models.internal_parameters, &properties, speed),
                || design(&models.internal, &properties, speed),
            )?;
            SampleRider::Paper(design, properties)
        }
    };
    let mut path_key: PathKey = vec![study.kind as u64, speed.to_bits()];
    path_key.extend(setup.manoeuvre.iter().map(|x| x.to_bits()));
    let built = cached(&caches.paths, path_key, || {
        manoeuvre::build(study.kind, speed, &setup.manoeuvre)
    })?;
    let disturbance = match built.impulse {
        Some((force, height, start, duration)) => Some(Disturbance::lateral_impulse(
            models.plant.as_plant(),
            start,
            duration,
            force,
            height,
        )?),
        None => None,
    };
    let config = SimulationConfig {
        speed,
        duration: study.settings.duration.unwrap_or(built.duration),
        plant_step: study.settings.dt,
        integrator: study.settings.integrator,
        fall_limit: study.settings.fall_limit,
        steer_limit: study.settings.steer_limit,
        path_limit: study.settings.path_limit,
        disturbance,
        initial_state: None,
        system_lean: None,
    };
    Ok(Prepared {
        models,
        rider,
        built,
        config,
    })
}

/// Sets up, short of running it, the sample whose column values are `values`
/// (a study's nominal sample): everything a run checks before its first step.
pub(crate) fn check_runnable(study: &Study, values: &[f64]) -> Result<()> {
    let draw = Draw {
        values: values.to_vec(),
        noise_seed: 0,
        failure: None,
    };
    prepare(study, &Caches::default(), &draw)?.closed_loop()?;
    Ok(())
}

fn invalid(reason: String) -> Outcome {
    Outcome {
        status: SampleStatus::Invalid,
        metrics: [f64::NAN; N_METRICS],
        reason: Some(reason),
    }
}

fn outcome(metrics: Result<Metrics>) -> Outcome {
    match metrics {
        Ok(m) => Outcome {
            status: match m.status {
                Status::Completed => SampleStatus::Completed,
                Status::Fell => SampleStatus::Fell,
                Status::Diverged => SampleStatus::Diverged,
                Status::LostPath => SampleStatus::LostPath,
                Status::ContactLost => SampleStatus::ContactLost,
            },
            metrics: metric_values(&m),
            reason: None,
        },
        Err(e) => invalid(e.to_string()),
    }
}

fn run_one(
    study: &Study,
    caches: &Caches,
    root: u64,
    index: u64,
    history: Option<usize>,
) -> (Draw, Outcome, Option<History>) {
    let draw = study.draw(root, index);
    let prepared = match prepare(study, caches, &draw) {
        Ok(p) => p,
        Err(e) => {
            let reason = e.to_string();
            return (draw, invalid(reason), None);
        }
    };
    if let Some(every) = history {
        let run = prepared.closed_loop().and_then(|run| {
            let mut h = run.history(every)?;
            let metrics = run.run(&mut h, &mut || false)?;
            let roll = run
                .state_names()
                .iter()
                .position(|s| s == "roll")
                .unwrap_or(0);
            Ok((h, metrics, roll))
        });
        return match run {
            Ok((r, metrics, roll)) => {
                let n_p = r.n_states;
                let m = r.n_channels.max(1);
                let h = History {
                    roll: r.states.iter().skip(roll).step_by(n_p).copied().collect(),
                    applied_torque: r.applied.iter().step_by(m).copied().collect(),
                    time: r.time,
                    lateral_deviation: r.lateral_deviation,
                    x: r.x,
                    y: r.y,
                };
                (draw, outcome(Ok(metrics)), Some(h))
            }
            Err(e) => (draw, invalid(e.to_string()), None),
        };
    }
    let metrics = match &prepared.rider {
        SampleRider::Paper(design, properties) => run_sample(
            prepared.models.plant.as_plant(),
            design,
            properties,
            &prepared.built.path,
            &prepared.config,
        ),
        SampleRider::Crossover(..) => prepared.closed_loop().and_then(|run| run.run_metrics()),
    };
    (draw, outcome(metrics), None)
}

/// The pool of the last batch: (process id, threads, pool).
static POOL: Mutex<Option<(u32, usize, Arc<rayon::ThreadPool>)>> = Mutex::new(None);

/// A pool of `threads` threads, kept from batch to batch (a study of many
/// chunks starts its threads once). Not rayon's global pool, and tied to the
/// process that started it: a process forked after a batch (a fork-based
/// process pool) inherits the pool without its threads, so there it is
/// forgotten, never used or dropped, and a new one is started.
fn pool(threads: usize) -> Result<Arc<rayon::ThreadPool>> {
    let build = || {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map(Arc::new)
            .map_err(|e| Error::Numerical(format!("cannot start {threads} threads: {e}")))
    };
    let pid = std::process::id();
    // try_lock: a lock held by a thread that did not survive a fork is never
    // waited on; such a batch gets a pool of its own.
    let Ok(mut kept) = POOL.try_lock() else {
        return build();
    };
    match kept.take() {
        Some((owner, n, pool)) if owner == pid && n == threads => {
            *kept = Some((owner, n, pool.clone()));
            return Ok(pool);
        }
        Some((owner, _, stale)) if owner != pid => std::mem::forget(stale),
        _ => {}
    }
    let pool = build()?;
    *kept = Some((pid, threads, pool.clone()));
    Ok(pool)
}

/// Runs samples `start..stop` of `study` under root seed `root` on `threads`
/// threads (None: rayon's global pool), keeping histories decimated by
/// `decimate` for the indices in `histories`.
pub fn run_batch(
    study: &Study,
    root: u64,
    start: u64,
    stop: u64,
    threads: Option<usize>,
    histories: &[u64],
    decimate: usize,
) -> Result<Batch> {
    if stop < start || stop - start > MAX_BATCH {
        return Err(Error::argument(
            "sample range",
            format!("{start}..{stop}"),
            &format!("must be increasing and hold at most {MAX_BATCH} samples"),
        ));
    }
    if histories.len() > MAX_HISTORIES {
        return Err(Error::argument(
            "histories",
            format!("{} samples", histories.len()),
            &format!("at most {MAX_HISTORIES} samples keep histories"),
        ));
    }
    if decimate == 0 {
        return Err(Error::argument("decimate", 0, "must be at least 1"));
    }
    let caches = Caches::default();
    let work = || -> Vec<(Draw, Outcome, Option<History>)> {
        (start..stop)
            .into_par_iter()
            .map(|i| {
                let keep = histories.contains(&i).then_some(decimate);
                run_one(study, &caches, root, i, keep)
            })
            .collect()
    };
    let threads = match threads {
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
        Some(t) => t,
    };
    if threads == 0 || threads > MAX_THREADS {
        return Err(Error::argument(
            "threads",
            threads,
            &format!("must be from 1 to {MAX_THREADS}"),
        ));
    }
    let rows = pool(threads)?.install(work);
    let mut batch = Batch {
        start,
        draws: Vec::with_capacity(rows.len()),
        outcomes: Vec::with_capacity(rows.len()),
        histories: Vec::new(),
    };
    for (k, (draw, outcome, history)) in rows.into_iter().enumerate() {
        batch.draws.push(draw);
        batch.outcomes.push(outcome);
        if let Some(h) = history {
            batch.histories.push((start + k as u64, h));
        }
    }
    Ok(batch)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn small_study(extra: Vec<(&str, Value)>) -> Value {
        let mut m = match Study::default_value() {
            Value::Map(m) => m,
            _ => unreachable!(),
        };
        let num = Value::Num;
        m.insert(
            "manoeuvre".into(),
            Value::Map(BTreeMap::from([
                ("kind".to_string(), Value::Str("curve_entry".into())),
                ("straight".to_string(), num(4.0)),
                ("clothoid".to_string(), num(4.0)),
                ("arc_time".to_string(), num(1.0)),
            ])),
        );
        m.insert(
            "simulation".into(),
            Value::Map(BTreeMap::from([
                ("dt".to_string(), num(0.01)),
                ("integrator".to_string(), Value::Str("exact".into())),
            ])),
        );
        for (k, v) in extra {
            m.insert(k.into(), v);
        }
        Value::Map(m)
    }

    #[test]
    fn results_do_not_depend_on_threads_or_chunks() {
        let study = Study::parse(&small_study(vec![])).expect("study");
        let whole = run_batch(&study, 7, 0, 12, Some(2), &[], 1).expect("batch");
        let mut parts = run_batch(&study, 7, 0, 5, Some(1), &[], 1).expect("batch");
        let rest = run_batch(&study, 7, 5, 12, Some(1), &[], 1).expect("batch");
        parts.outcomes.extend(rest.outcomes);
        for (a, b) in whole.outcomes.iter().zip(&parts.outcomes) {
            assert_eq!(a.status, b.status);
            for (x, y) in a.metrics.iter().zip(&b.metrics) {
                assert_eq!(x.to_bits(), y.to_bits());
            }
        }
        assert!(whole
            .outcomes
            .iter()
            .any(|o| o.status != SampleStatus::Invalid));
    }

    #[test]
    fn a_bad_draw_is_invalid_not_an_error() {
        // Half of these masses are negative: invalid draws, counted.
        let bicycle = Value::Map(BTreeMap::from([(
            "mB".to_string(),
            Value::List(vec![Value::Num(0.0), Value::Num(-2.0)]),
        )]));
        let study = Study::parse(&small_study(vec![("bicycle", bicycle)])).expect("study");
        let batch = run_batch(&study, 1, 0, 4, Some(1), &[], 1).expect("batch");
        let invalid = batch
            .outcomes
            .iter()
            .filter(|o| o.status == SampleStatus::Invalid)
            .count();
        assert_eq!(invalid, 2);
        assert!(batch.outcomes[1]
            .reason
            .as_deref()
            .unwrap_or("")
            .contains("mB"));
    }

    #[test]
    fn a_study_whose_nominal_sample_cannot_run_is_refused_with_the_reason() {
        let simulation = |key: &str, v: Value| {
            Value::Map(BTreeMap::from([
                ("dt".to_string(), Value::Num(0.01)),
                ("integrator".to_string(), Value::Str("exact".into())),
                (key.to_string(), v),
            ]))
        };
        let rider = Value::Map(BTreeMap::from([(
            "inputs".to_string(),
            Value::List(vec![Value::Str("lean_torque".into())]),
        )]));
        for (extra, needle) in [
            (
                ("simulation", simulation("duration", Value::Num(1e9))),
                "plant steps",
            ),
            (("rider", rider), "'lean_torque'"),
        ] {
            let err = Study::parse(&small_study(vec![extra])).expect_err(needle);
            let text = err.to_string();
            assert!(text.contains("nominal sample"), "{text}");
            assert!(text.contains(needle), "{text}");
        }
    }

    #[test]
    fn an_impulse_after_the_end_of_the_run_is_refused() {
        let p = [2.0, 50.0, 1.0, 0.1, 5.0]; // duration, force, height, length, start
        let err = match manoeuvre::build(manoeuvre::Kind::StraightWithImpulse, 4.0, &p) {
            Ok(_) => Error::Numerical("a start after the end was accepted".into()),
            Err(err) => err,
        };
        assert!(err.to_string().contains("manoeuvre.start = 5 s"), "{err}");
        let p = [2.0, 50.0, 1.0, 0.1, 1.0];
        assert!(manoeuvre::build(manoeuvre::Kind::StraightWithImpulse, 4.0, &p).is_ok());
    }

    #[test]
    fn design_key_ignores_run_time_properties() {
        let b = WhippleParameters::benchmark();
        let p = RiderProperties::default();
        let q = RiderProperties {
            perception_delay: 0.3,
            torque_limit: 3.0,
            seed: 9,
            ..p.clone()
        };
        assert_eq!(DesignKey::new(&b, &p, 4.0), DesignKey::new(&b, &q, 4.0));
        let r = RiderProperties {
            neuromuscular_frequency: 20.0,
            ..p.clone()
        };
        assert_ne!(DesignKey::new(&b, &p, 4.0), DesignKey::new(&b, &r, 4.0));
    }

    /// A crossover-rider study on the Whipple plant through the lane change at
    /// 5 m/s with HumanControl's 5 m/s gains given (`rider` entries added).
    fn crossover_study(rider: Vec<(&str, Value)>) -> Value {
        let num = Value::Num;
        let gains = BTreeMap::from(
            [
                ("delta", 46.5457),
                ("roll_rate", -0.0522),
                ("roll", 12.6611),
                ("heading", 0.1849),
                ("lateral", 0.0959),
            ]
            .map(|(k, v)| (k.to_string(), num(v))),
        );
        let mut r = BTreeMap::from([
            ("model".to_string(), Value::Str("crossover".into())),
            ("gains".to_string(), Value::Map(gains)),
        ]);
        for (k, v) in rider {
            r.insert(k.into(), v);
        }
        Value::Map(BTreeMap::from([
            ("manoeuvre".to_string(), Value::Str("lane_change".into())),
            ("plant".to_string(), Value::Str("whipple".into())),
            ("speed".to_string(), num(5.0)),
            ("rider".to_string(), Value::Map(r)),
        ]))
    }

    fn uniform(lo: f64, hi: f64) -> Value {
        Value::Map(BTreeMap::from([(
            "uniform".to_string(),
            Value::List(vec![Value::Num(lo), Value::Num(hi)]),
        )]))
    }

    #[test]
    fn a_crossover_study_rides_the_crossover_rider() {
        // Each sample's metrics are those of simulate_crossover_metrics with the
        // drawn preview time, bit for bit.
        let study = Study::parse(&crossover_study(vec![("preview_time", uniform(1.5, 3.0))]))
            .expect("study");
        assert!(study.crossover.is_some());
        // The crossover rider keeps the plant's 1 ms step with the exact map.
        assert_eq!(study.settings.dt, 0.001);
        let batch = run_batch(&study, 3, 0, 3, Some(1), &[], 1).expect("batch");
        let preview = study
            .column_names()
            .iter()
            .position(|c| c == "rider.preview_time")
            .expect("column");
        for (draw, outcome) in batch.draws.iter().zip(&batch.outcomes) {
            assert_eq!(outcome.status, SampleStatus::Completed, "{outcome:?}");
            let p = CrossoverProperties {
                preview_time: Some(draw.values[preview]),
                ..study.crossover.clone().expect("crossover")
            };
            let built =
                manoeuvre::build_named(manoeuvre::Kind::LaneChange, 5.0, &[]).expect("path");
            let plant = WhippleModel::benchmark();
            let config = SimulationConfig {
                speed: 5.0,
                duration: built.duration,
                integrator: crate::integrate::Integrator::Exact,
                ..Default::default()
            };
            let (m, _) = crate::closed_loop::simulate_crossover_metrics(
                Plant::Linear(&plant),
                &p,
                &built.path,
                &config,
            )
            .expect("run");
            assert_eq!(
                metric_values(&m).map(f64::to_bits),
                outcome.metrics.map(f64::to_bits)
            );
        }
    }

    #[test]
    fn a_crossover_study_is_strict_about_its_keys() {
        let refused = |rider: Vec<(&str, Value)>| {
            Study::parse(&crossover_study(rider))
                .expect_err("refused")
                .to_string()
        };
        // A property of the paper's rider under the crossover model, by name.
        let e = refused(vec![("perception_delay", Value::Num(0.1))]);
        assert!(
            e.contains("'perception_delay'") && e.contains("paper"),
            "{e}"
        );
        let e = refused(vec![("prediction", Value::Bool(false))]);
        assert!(e.contains("'prediction'"), "{e}");
        // An unknown key, by name.
        let e = refused(vec![("crossover_yaw", Value::Num(1.0))]);
        assert!(e.contains("crossover_yaw"), "{e}");
        // A bad model, a bad input, a bad drawn value's range.
        let e = refused(vec![("model", Value::Str("pid".into()))]);
        assert!(e.contains("rider.model") && e.contains("'pid'"), "{e}");
        let e = refused(vec![("input", Value::Str("lean".into()))]);
        assert!(e.contains("'lean'"), "{e}");
        // The crossover rider has no internal model to fix.
        let mut with_internal = match crossover_study(vec![]) {
            Value::Map(m) => m,
            _ => unreachable!(),
        };
        with_internal.insert("internal_model".into(), Value::Str("fixed".into()));
        let e = Study::parse(&Value::Map(with_internal))
            .expect_err("refused")
            .to_string();
        assert!(e.contains("internal_model"), "{e}");
        // A crossover property under the paper's rider, by name.
        let paper = Value::Map(BTreeMap::from([(
            "rider".to_string(),
            Value::Map(BTreeMap::from([(
                "crossover_roll".to_string(),
                Value::Num(2.0),
            )])),
        )]));
        let e = Study::parse(&paper).expect_err("refused").to_string();
        assert!(
            e.contains("'crossover_roll'") && e.contains("crossover"),
            "{e}"
        );
        // The three crossovers are drawn one by one.
        let study = Study::parse(&crossover_study(vec![
            ("crossover_roll", uniform(1.5, 2.5)),
            ("crossover_heading", uniform(0.8, 1.2)),
            ("crossover_lateral", uniform(0.4, 0.6)),
            ("neuromuscular_frequency", uniform(20.0, 40.0)),
            ("neuromuscular_damping", uniform(0.5, 0.9)),
        ]))
        .expect("study");
        let names = study.column_names();
        for c in ["crossover_roll", "crossover_heading", "crossover_lateral"] {
            assert!(names.contains(&format!("rider.{c}")), "{names:?}");
        }
        let draw = study.draw(1, 0);
        let setup = study.sample_setup(&draw.values, 0).expect("setup");
        let crossovers = setup.crossover.expect("crossover").crossovers();
        let at = |name: &str| draw.values[names.iter().position(|c| c == name).expect("column")];
        assert_eq!(
            crossovers,
            [
                at("rider.crossover_roll"),
                at("rider.crossover_heading"),
                at("rider.crossover_lateral")
            ]
        );
    }

    #[test]
    fn the_crossover_gains_are_designed_only_where_a_sample_changes_them() {
        // The key of the gains: the plant's parameters, the speed and the
        // design properties; not the preview or the path filter.
        let study = Study::parse(&crossover_study(vec![
            ("preview_time", uniform(1.5, 3.0)),
            ("path_filter_frequency", uniform(2.0, 3.0)),
        ]))
        .expect("study");
        let key = |index: u64| {
            let draw = study.draw(9, index);
            let setup = study.sample_setup(&draw.values, 0).expect("setup");
            let p = setup.crossover.clone().expect("crossover");
            GainsKey::new(study.plant, &setup, &p)
        };
        assert_eq!(key(0), key(1));
        let drawn = Study::parse(&crossover_study(vec![(
            "neuromuscular_frequency",
            uniform(20.0, 40.0),
        )]))
        .expect("study");
        let key = |index: u64| {
            let draw = drawn.draw(9, index);
            let setup = drawn.sample_setup(&draw.values, 0).expect("setup");
            let p = setup.crossover.clone().expect("crossover");
            GainsKey::new(drawn.plant, &setup, &p)
        };
        assert_ne!(key(0), key(1));
    }
}
