//! A Monte Carlo study: the manoeuvre, the plant, what is drawn and how, parsed
//! from a plain data tree ([`Value`]) and checked once, up front.
//!
//! Keys of a study (all optional):
//! - `manoeuvre`: a name (`curve_entry`, `lane_change`, `s_bend`,
//!   `straight_with_impulse`, `single_lane_change`, `double_lane_change`; the
//!   names and parameters of [`Kind`]) or a mapping `{kind: name, <parameter>: dist...}`
//!   with the parameters of `bikerider.paths` (radius, direction, offset...);
//! - `plant`: `whipple`, `extended`, `detailed` or `detailed_no_torso` (the
//!   detailed model without the torso: the bicycle's rear body as given). By
//!   default ([`PlantKind::DEFAULT`]) the paper's setting: the default riding plant
//!   of the study's bicycle (`models::default_plant`), the detailed model (torso,
//!   slipping tyres) when it carries a rider, the torso-free one when it does not,
//!   ridden by a rider who plans on the Whipple reduction;
//! - `speed`: a distribution [m/s] (default 4);
//! - `rider`: rider properties, each a distribution (perception_delay,
//!   preview_time, neuromuscular_frequency, ...), or fixed settings
//!   (prediction, neuromuscular_model, inputs, sample_time, state_scales);
//!   `model` chooses the rider: `lq_preview` (default, the paper's) or
//!   `crossover` (Hess, Moore & Hubbard 2012), whose properties
//!   ([`CROSSOVER_DRAWN`]: neuromuscular frequency and damping, the three
//!   crossover frequencies `crossover_roll`, `crossover_heading`,
//!   `crossover_lateral`, preview time, path filter, peak ratio) are drawn the
//!   same way, with the settings `input` (steer, roll), `frame` (path, start: the
//!   frame of the outer loops' signals) and `gains` (the five, used as given); a property of the one rider under the other's model is
//!   refused by name. The crossover rider's gains are designed on each sample's
//!   plant at its speed, once per distinct plant, speed and design property
//!   (cached), and it has no internal model (`internal_model` is refused);
//! - `bicycle`, `torso`, `tyres`: relative perturbations, value = nominal ×
//!   (1 + draw), of the named parameters, or `{absolute: <distribution>}` to
//!   draw the value itself in the parameter's unit (trail `c` in m, a mass in
//!   kg); `bicycle.mass` scales every mass and moment of inertia of the bicycle
//!   together (same geometry and mass distribution, relative only); tyre names
//!   are `rear.<name>`, `front.<name>` or `<name>` for both tyres. For the
//!   extended and detailed plants the bicycle's rear body is the rear frame
//!   without the torso;
//! - `internal_model`: `follow` (default: the rider's internal model is the
//!   Whipple reduction of each drawn bicycle) or `fixed` (the nominal bicycle);
//! - `simulation`: `dt` [s], `integrator`, `fall_limit` and `steer_limit`
//!   [rad] (the run falls when |roll| or |steer| exceeds them), `path_limit`
//!   [m] (the rider has lost the path when |lateral deviation| exceeds it),
//!   `duration` [s]. The integrator defaults to `exact` (the zero-order-hold
//!   step map of the linear plant) and `dt` to the rider's sample time with it
//!   (the plant's default step, 1 ms, with any other integrator): on these
//!   linear plants the metrics are then those of a fine RK4 run to about 1e-4
//!   relative, at a fifth of the cost (docs/delay.rst);
//! - `parameters`: the nominal `bicycle` (26 benchmark names), `torso` (only
//!   for plants with one) and `tyres` (only for plants with slipping tyres).
//!   With `plant` given as `extended` or `detailed` the bicycle is the rear frame
//!   without the torso; with `plant` left to its default it is the whole bicycle
//!   with its rider, as for `whipple` and `detailed_no_torso`: the default torso
//!   (or the study's `torso`) is split off it when it carries a rider;
//! - `n`: the number of samples (checked here, used by the caller).
//!
//! Snapping. A drawn perception delay or preview time is rounded to the nearest
//! whole number of rider samples ([`crate::numerics::nearest_multiple`], the
//! rule `bikerider.rider.Rider` follows too); the table holds the snapped values. Negative draws stay negative and make the
//! draw invalid.
//!
//! Grids. All grid distributions together span a grid (their Cartesian
//! product, the last one varying fastest); sample i rides cell i mod (number of
//! cells), so n samples cover the grid evenly, round after round.

use std::collections::BTreeMap;

use crate::closed_loop::config::{SimulationConfig, MIN_PLANT_STEP};
use crate::crossover::{ControlInput, CrossoverFrame, CrossoverGains, CrossoverProperties};
use crate::error::{Error, Result};
use crate::integrate::Integrator;
use crate::models::tyres::TYRE_NAMES;
use crate::models::{split_torso, TorsoParameters, TyreParameters};
use crate::params::{WhippleParameters, WHIPPLE_NAMES};
use crate::rider::RiderProperties;
use crate::rng::Rng;

use super::distribution::{sample_seed, Distribution, MAX_GRID};
use super::manoeuvre::{self, Kind};
use super::value::{check_keys, Value};

/// The integrator of a study that names none: the zero-order-hold step map,
/// exact for the linear plants, at the rider's sample time.
pub const STUDY_INTEGRATOR: Integrator = Integrator::Exact;

/// Largest number of samples of a study.
pub const MAX_SAMPLES: u64 = 1_000_000_000;

/// The simulated plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PlantKind {
    /// Whipple benchmark bicycle, rider rigid on the rear frame.
    Whipple,
    /// With the upper torso leaning.
    Extended,
    /// With the upper torso leaning and slipping tyres.
    Detailed,
    /// With slipping tyres, the rider (if any) rigid on the rear body.
    DetailedNoTorso,
    /// The nonlinear Whipple bicycle (any lean), rider rigid on the rear frame.
    NonlinearWhipple,
    /// The nonlinear bicycle with the upper torso leaning.
    NonlinearExtended,
}

impl PlantKind {
    /// The plant a study rides unless it names one: the paper's setting.
    pub const DEFAULT: PlantKind = PlantKind::Detailed;

    /// Every plant's name.
    pub const NAMES: [&'static str; 6] = [
        "whipple",
        "extended",
        "detailed",
        "detailed_no_torso",
        "nonlinear_whipple",
        "nonlinear_extended",
    ];

    /// The plant named `name`.
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "whipple" => Ok(PlantKind::Whipple),
            "extended" => Ok(PlantKind::Extended),
            "detailed" => Ok(PlantKind::Detailed),
            "detailed_no_torso" => Ok(PlantKind::DetailedNoTorso),
            "nonlinear_whipple" => Ok(PlantKind::NonlinearWhipple),
            "nonlinear_extended" => Ok(PlantKind::NonlinearExtended),
            _ => Err(Error::argument(
                "plant",
                format!("'{name}'"),
                &format!("must be one of {}", PlantKind::NAMES.join(", ")),
            )),
        }
    }

    /// The name.
    pub fn name(&self) -> &'static str {
        match self {
            PlantKind::Whipple => "whipple",
            PlantKind::Extended => "extended",
            PlantKind::Detailed => "detailed",
            PlantKind::DetailedNoTorso => "detailed_no_torso",
            PlantKind::NonlinearWhipple => "nonlinear_whipple",
            PlantKind::NonlinearExtended => "nonlinear_extended",
        }
    }

    /// Whether the plant is nonlinear (integrated by RK4 at
    /// [`crate::closed_loop::config::NONLINEAR_PLANT_STEP`] by default).
    pub fn is_nonlinear(&self) -> bool {
        matches!(
            self,
            PlantKind::NonlinearWhipple | PlantKind::NonlinearExtended
        )
    }

    /// Whether the plant has the rider's torso as a body of its own.
    pub fn has_torso(&self) -> bool {
        matches!(
            self,
            PlantKind::Extended | PlantKind::Detailed | PlantKind::NonlinearExtended
        )
    }

    /// Whether the plant's tyres slip.
    pub fn has_tyres(&self) -> bool {
        matches!(self, PlantKind::Detailed | PlantKind::DetailedNoTorso)
    }
}

/// Rider properties a study can draw, in the table's order.
pub const RIDER_DRAWN: [&str; 10] = [
    "heading_error_scale",
    "lateral_deviation_scale",
    "motor_noise",
    "neuromuscular_damping",
    "neuromuscular_frequency",
    "perception_delay",
    "preview_time",
    "sensory_noise",
    "torque_limit",
    "torque_scale",
];
/// Rider settings a study can fix (not drawn).
pub const RIDER_SETTINGS: [&str; 5] = [
    "inputs",
    "neuromuscular_model",
    "prediction",
    "sample_time",
    "state_scales",
];

/// Crossover-rider properties a study can draw (`rider: {model: crossover}`),
/// in the table's order; `crossover_roll`, `crossover_heading` and
/// `crossover_lateral` are the three crossover frequencies (the others keep
/// their defaults or given values).
pub const CROSSOVER_DRAWN: [&str; 9] = [
    "crossover_heading",
    "crossover_lateral",
    "crossover_roll",
    "neuromuscular_damping",
    "neuromuscular_frequency",
    "path_filter_damping",
    "path_filter_frequency",
    "peak_ratio",
    "preview_time",
];
/// Crossover-rider settings a study can fix (not drawn).
pub const CROSSOVER_SETTINGS: [&str; 3] = ["frame", "gains", "input"];
/// The riders a study can name under `rider.model`.
pub const RIDER_MODELS: [&str; 2] = ["lq_preview", "crossover"];

fn set_crossover(p: &mut CrossoverProperties, name: &str, x: f64) {
    let mut crossovers = p.crossovers();
    match name {
        "crossover_roll" => crossovers[0] = x,
        "crossover_heading" => crossovers[1] = x,
        "crossover_lateral" => crossovers[2] = x,
        "neuromuscular_damping" => p.neuromuscular_damping = x,
        "neuromuscular_frequency" => p.neuromuscular_frequency = x,
        "path_filter_damping" => p.path_filter_damping = x,
        "path_filter_frequency" => p.path_filter_frequency = x,
        "peak_ratio" => p.peak_ratio = x,
        "preview_time" => p.preview_time = Some(x),
        _ => unreachable!("names are checked against CROSSOVER_DRAWN"), // ok: checked at parse
    }
    if name.starts_with("crossover_") {
        p.crossover_frequencies = Some(crossovers);
    }
}

fn set_rider(p: &mut RiderProperties, name: &str, x: f64) {
    match name {
        "heading_error_scale" => p.heading_error_scale = x,
        "lateral_deviation_scale" => p.lateral_deviation_scale = x,
        "motor_noise" => p.motor_noise = x,
        "neuromuscular_damping" => p.neuromuscular_damping = x,
        "neuromuscular_frequency" => p.neuromuscular_frequency = x,
        "perception_delay" => p.perception_delay = x,
        "preview_time" => p.preview_time = x,
        "sensory_noise" => p.sensory_noise = x,
        "torque_limit" => p.torque_limit = x,
        "torque_scale" => p.torque_scale = Some(x),
        _ => unreachable!("names are checked against RIDER_DRAWN"), // ok: checked at parse
    }
}

/// Where a drawn column goes.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// Forward speed.
    Speed,
    /// Manoeuvre parameter, by position in [`Kind::parameters`].
    Manoeuvre(usize),
    /// Rider property (one of [`RIDER_DRAWN`]).
    Rider(&'static str),
    /// Crossover-rider property (one of [`CROSSOVER_DRAWN`]).
    Crossover(&'static str),
    /// Relative perturbation of bicycle parameters (indices into the 26).
    Bicycle(Vec<usize>),
    /// Relative perturbation of a torso parameter (index into the 9).
    Torso(usize),
    /// Relative perturbation of tyre parameters: (rear?, front?, index into the 3).
    Tyre(bool, bool, usize),
}

/// One drawn quantity: a column of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Name, e.g. `rider.perception_delay`, `bicycle.mass`.
    pub name: String,
    /// Where the value goes.
    pub target: Target,
    /// How it is drawn.
    pub distribution: Distribution,
    /// Whether a bicycle, torso or tyre column is drawn in the parameter's own
    /// unit (the value itself) rather than as a relative perturbation; false for
    /// every other column (which always holds the value itself).
    pub absolute: bool,
}

/// Settings of each run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSettings {
    /// Plant step [s].
    pub dt: f64,
    /// Integrator.
    pub integrator: Integrator,
    /// Fall limit on |roll| [rad].
    pub fall_limit: f64,
    /// Fall limit on |steer| [rad].
    pub steer_limit: f64,
    /// Lost-path limit on |lateral deviation| [m].
    pub path_limit: f64,
    /// Run length [s]; None: the manoeuvre's own.
    pub duration: Option<f64>,
}

/// A parsed, checked study.
#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    /// Manoeuvre.
    pub kind: Kind,
    /// Plant.
    pub plant: PlantKind,
    /// Drawn columns, in draw order.
    pub columns: Vec<Column>,
    /// Rider settings and the defaults of undrawn properties.
    pub rider: RiderProperties,
    /// The crossover rider's settings and undrawn properties, when the study
    /// rides it (`rider.model: crossover`) instead of the paper's.
    pub crossover: Option<CrossoverProperties>,
    /// Nominal bicycle (rear frame without the torso for extended/detailed).
    pub bicycle: WhippleParameters,
    /// Nominal torso (extended/detailed).
    pub torso: TorsoParameters,
    /// Nominal tyres (detailed).
    pub tyres: TyreParameters,
    /// Whether the internal model follows each drawn bicycle.
    pub internal_follows: bool,
    /// Run settings.
    pub settings: RunSettings,
    /// Number of samples, if the study gives it.
    pub n: Option<u64>,
    /// (column, number of values) of each grid column, in column order.
    pub grid: Vec<(usize, usize)>,
    /// Number of grid cells (1 without grids).
    pub cells: usize,
}

/// The draws of one sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Draw {
    /// One value per column (snapped where the study snaps).
    pub values: Vec<f64>,
    /// Seed of the rider's sensory and motor noise.
    pub noise_seed: u64,
    /// Why the draw itself failed (a truncated normal that kept rejecting).
    pub failure: Option<String>,
}

const TOP_KEYS: [&str; 11] = [
    "bicycle",
    "internal_model",
    "manoeuvre",
    "n",
    "parameters",
    "plant",
    "rider",
    "simulation",
    "speed",
    "torso",
    "tyres",
];

fn no_label(_: &str) -> Option<f64> {
    None
}

fn direction_label(s: &str) -> Option<f64> {
    match s {
        "left" => Some(-1.0),
        "right" => Some(1.0),
        _ => None,
    }
}

impl Study {
    /// The default study, one where the rider's human properties matter: the
    /// paper's setting (the detailed plant, ridden by a rider who plans on its
    /// Whipple reduction) through the curve entry at 2, 3, 4 and 5 m/s (a grid),
    /// perception delay uniform on 0.05–0.5 s, neuromuscular frequency uniform
    /// on 15–40 rad/s, and an imperfect internal model: the bicycle's masses and
    /// inertias are drawn uniformly within ±10 % of the benchmark's while the
    /// rider plans on the nominal bicycle (`internal_model: fixed`).
    pub fn default_value() -> Value {
        let uniform = |lo: f64, hi: f64| {
            Value::Map(BTreeMap::from([(
                "uniform".to_string(),
                Value::List(vec![Value::Num(lo), Value::Num(hi)]),
            )]))
        };
        let map = |entries: Vec<(&str, Value)>| {
            Value::Map(
                entries
                    .into_iter()
                    .map(|(k, v)| (k.to_string(), v))
                    .collect(),
            )
        };
        map(vec![
            ("manoeuvre", Value::Str("curve_entry".into())),
            ("plant", Value::Str(PlantKind::DEFAULT.name().into())),
            (
                "speed",
                Value::List([2.0, 3.0, 4.0, 5.0].map(Value::Num).to_vec()),
            ),
            (
                "rider",
                map(vec![
                    ("perception_delay", uniform(0.05, 0.5)),
                    ("neuromuscular_frequency", uniform(15.0, 40.0)),
                ]),
            ),
            ("bicycle", map(vec![("mass", uniform(-0.1, 0.1))])),
            ("internal_model", Value::Str("fixed".into())),
        ])
    }

    /// Parses and checks a study; every error names the bad key or value.
    pub fn parse(value: &Value) -> Result<Self> {
        let top = value.map("study")?;
        check_keys(top, "study", &TOP_KEYS)?;
        let mut plant = match top.get("plant") {
            Some(v) => PlantKind::from_name(v.string("plant")?)?,
            None => PlantKind::DEFAULT,
        };
        // A study that leaves the plant to its default describes the whole
        // bicycle, rider included, as for the Whipple plant, and rides the
        // default plant of that bicycle (models::default_plant).
        let default_plant = top.get("plant").is_none();
        let n = top
            .get("n")
            .map(|v| v.count("n", 1, MAX_SAMPLES))
            .transpose()?;

        // Nominal parameters.
        let torso_default = TorsoParameters::default_rider();
        let mut bicycle = if plant.has_torso() {
            split_torso(&WhippleParameters::benchmark(), &torso_default)?
        } else {
            WhippleParameters::benchmark()
        };
        let mut torso = torso_default;
        let mut tyres = TyreParameters::default();
        if let Some(p) = top.get("parameters") {
            let p = p.map("parameters")?;
            check_keys(p, "parameters", &["bicycle", "torso", "tyres"])?;
            let numbers = |v: &Value, what: &str| -> Result<BTreeMap<String, f64>> {
                v.map(what)?
                    .iter()
                    .map(|(k, x)| Ok((k.clone(), x.finite(&format!("{what}.{k}"))?)))
                    .collect()
            };
            if let Some(t) = p.get("torso") {
                if !plant.has_torso() {
                    return Err(no_torso(plant, "parameters.torso"));
                }
                torso = TorsoParameters::from_map(&numbers(t, "parameters.torso")?)?;
            }
            if let Some(b) = p.get("bicycle") {
                bicycle = WhippleParameters::from_map(&numbers(b, "parameters.bicycle")?)?;
                if default_plant {
                    if p.get("torso").is_some() {
                        // The study names the rider to split off the bicycle.
                        bicycle = split_torso(&bicycle, &torso)?;
                    } else {
                        let choice = crate::models::default_plant(&bicycle, None)?;
                        plant = PlantKind::from_name(choice.name())?;
                        if plant.has_torso() {
                            bicycle = split_torso(&bicycle, &torso)?;
                        }
                    }
                }
            }
            if let Some(t) = p.get("tyres") {
                if !plant.has_tyres() {
                    return Err(no_tyres(plant, "parameters.tyres"));
                }
                let tyre = crate::models::Tyre::from_map(&numbers(t, "parameters.tyres")?, "both")?;
                tyres = TyreParameters::both(tyre);
            }
        }

        // Manoeuvre.
        let (kind, manoeuvre_map) = match top.get("manoeuvre") {
            None => (Kind::CurveEntry, BTreeMap::new()),
            Some(Value::Str(name)) => (Kind::from_name(name)?, BTreeMap::new()),
            Some(v) => {
                let m = v.map("manoeuvre")?;
                let kind = match m.get("kind") {
                    Some(k) => Kind::from_name(k.string("manoeuvre.kind")?)?,
                    None => Kind::CurveEntry,
                };
                let mut rest = m.clone();
                rest.remove("kind");
                (kind, rest)
            }
        };
        let mut columns = Vec::new();
        let speed = match top.get("speed") {
            Some(v) => Distribution::parse(v, "speed", &no_label)?,
            None => Distribution::Fixed(4.0),
        };
        columns.push(Column {
            name: "speed".into(),
            target: Target::Speed,
            distribution: speed,
            absolute: false,
        });
        let names: Vec<&str> = kind.parameters().iter().map(|(n, _)| *n).collect();
        let mut allowed = names.clone();
        allowed.push("kind");
        check_keys(
            &manoeuvre_map,
            &format!("manoeuvre ({})", kind.name()),
            &allowed,
        )?;
        for (i, (name, default)) in kind.parameters().iter().enumerate() {
            let full = format!("manoeuvre.{name}");
            let label: &dyn Fn(&str) -> Option<f64> = if *name == "direction" {
                &direction_label
            } else {
                &no_label
            };
            let distribution = match manoeuvre_map.get(*name) {
                Some(v) => Distribution::parse(v, &full, label)?,
                None => Distribution::Fixed(*default),
            };
            columns.push(Column {
                name: full,
                target: Target::Manoeuvre(i),
                distribution,
                absolute: false,
            });
        }

        // Rider.
        let mut rider = RiderProperties::default();
        let model = match top.get("rider") {
            Some(r) => match r.map("rider")?.get("model") {
                Some(m) => {
                    let name = m.string("rider.model")?;
                    if !RIDER_MODELS.contains(&name) {
                        return Err(Error::argument(
                            "rider.model",
                            format!("'{name}'"),
                            &format!("must be one of {}", RIDER_MODELS.join(", ")),
                        ));
                    }
                    name
                }
                None => RIDER_MODELS[0],
            },
            None => RIDER_MODELS[0],
        };
        let crossover = if model == "crossover" {
            let r = top.get("rider").map(|r| r.map("rider")).transpose()?;
            let mut p = CrossoverProperties::default();
            if let Some(r) = r {
                parse_crossover(r, &mut p, &mut columns)?;
            }
            if top.get("internal_model").is_some() {
                return Err(Error::argument(
                    "internal_model",
                    "given",
                    "the crossover rider has no internal model (its gains are designed \
                     on each sample's plant)",
                ));
            }
            p.validate()?;
            Some(p)
        } else {
            None
        };
        if let (Some(r), None) = (top.get("rider"), &crossover) {
            let mut r = r.map("rider")?.clone();
            r.remove("model");
            let r = &r;
            let mut allowed: Vec<&str> = RIDER_DRAWN.to_vec();
            allowed.extend(RIDER_SETTINGS);
            if let Some(name) = r.keys().find(|k| {
                !allowed.contains(&k.as_str())
                    && (CROSSOVER_DRAWN.contains(&k.as_str())
                        || CROSSOVER_SETTINGS.contains(&k.as_str()))
            }) {
                return Err(Error::argument(
                    "rider property",
                    format!("'{name}'"),
                    "is the crossover rider's (rider.model: crossover), not the paper's \
                     lq_preview rider's",
                ));
            }
            check_keys(r, "rider property", &allowed)?;
            for (name, v) in r {
                let full = format!("rider.{name}");
                match name.as_str() {
                    "prediction" => rider.prediction = v.boolean(&full)?,
                    "neuromuscular_model" => rider.neuromuscular_model = v.boolean(&full)?,
                    "sample_time" => rider.sample_time = v.finite(&full)?,
                    "inputs" => {
                        let Value::List(items) = v else {
                            return Err(Error::argument(
                                &full,
                                v.describe(),
                                "must be a list of input names",
                            ));
                        };
                        rider.inputs = items
                            .iter()
                            .map(|x| x.string(&full).map(str::to_string))
                            .collect::<Result<_>>()?;
                    }
                    "state_scales" => {
                        let m = v.map(&full)?;
                        rider.state_scales = m
                            .iter()
                            .map(|(k, x)| Ok((k.clone(), x.number(&format!("{full}.{k}"))?)))
                            .collect::<Result<_>>()?;
                    }
                    _ => {
                        let key = RIDER_DRAWN
                            .iter()
                            .find(|k| **k == name.as_str())
                            .expect("checked"); // ok: check_keys above
                        columns.push(Column {
                            name: full.clone(),
                            target: Target::Rider(key),
                            distribution: Distribution::parse(v, &full, &no_label)?,
                            absolute: false,
                        });
                    }
                }
            }
        }

        // Bicycle, torso, tyres: relative perturbations or absolute values.
        if let Some(b) = top.get("bicycle") {
            let b = b.map("bicycle")?;
            let mut allowed: Vec<&str> = WHIPPLE_NAMES.to_vec();
            allowed.push("mass");
            check_keys(b, "bicycle parameter", &allowed)?;
            for (name, v) in b {
                let full = format!("bicycle.{name}");
                let indices = if name == "mass" {
                    WHIPPLE_NAMES
                        .iter()
                        .enumerate()
                        .filter(|(_, n)| n.starts_with('m') || n.starts_with('I'))
                        .map(|(i, _)| i)
                        .collect()
                } else {
                    vec![WHIPPLE_NAMES
                        .iter()
                        .position(|n| n == name)
                        .expect("checked")]
                    // ok: check_keys above
                };
                let (distribution, absolute) = parameter_distribution(v, &full)?;
                if absolute && name == "mass" {
                    return Err(Error::argument(
                        &full,
                        "{absolute: ...}",
                        "scales every mass and inertia together and is relative only; \
                         draw single masses (bicycle.mB ...) in kg",
                    ));
                }
                columns.push(Column {
                    distribution,
                    name: full,
                    target: Target::Bicycle(indices),
                    absolute,
                });
            }
        }
        if let Some(t) = top.get("torso") {
            if !plant.has_torso() {
                return Err(no_torso(plant, "torso"));
            }
            let t = t.map("torso")?;
            check_keys(t, "torso parameter", &crate::models::torso::TORSO_NAMES)?;
            for (name, v) in t {
                let full = format!("torso.{name}");
                let i = crate::models::torso::TORSO_NAMES
                    .iter()
                    .position(|n| n == name)
                    .expect("checked"); // ok: check_keys above
                let (distribution, absolute) = parameter_distribution(v, &full)?;
                columns.push(Column {
                    distribution,
                    name: full,
                    target: Target::Torso(i),
                    absolute,
                });
            }
        }
        if let Some(t) = top.get("tyres") {
            if !plant.has_tyres() {
                return Err(no_tyres(plant, "tyres"));
            }
            let t = t.map("tyres")?;
            let mut allowed = Vec::new();
            for name in TYRE_NAMES {
                allowed.push(name.to_string());
                allowed.push(format!("rear.{name}"));
                allowed.push(format!("front.{name}"));
            }
            let allowed_ref: Vec<&str> = allowed.iter().map(String::as_str).collect();
            check_keys(t, "tyre parameter", &allowed_ref)?;
            for (name, v) in t {
                let full = format!("tyres.{name}");
                let (rear, front, base) = match name.split_once('.') {
                    Some(("rear", base)) => (true, false, base),
                    Some(("front", base)) => (false, true, base),
                    _ => (true, true, name.as_str()),
                };
                let i = TYRE_NAMES.iter().position(|n| *n == base).expect("checked"); // ok
                let (distribution, absolute) = parameter_distribution(v, &full)?;
                columns.push(Column {
                    distribution,
                    name: full,
                    absolute,
                    target: Target::Tyre(rear, front, i),
                });
            }
        }

        let internal_follows = match top.get("internal_model") {
            None => true,
            Some(v) => match v.string("internal_model")? {
                "follow" => true,
                "fixed" => false,
                other => {
                    return Err(Error::argument(
                        "internal_model",
                        format!("'{other}'"),
                        "must be follow or fixed",
                    ))
                }
            },
        };

        let defaults = SimulationConfig::default();
        let mut settings = RunSettings {
            dt: defaults.plant_step, // until the integrator is known, below
            integrator: STUDY_INTEGRATOR,
            fall_limit: defaults.fall_limit,
            steer_limit: defaults.steer_limit,
            path_limit: defaults.path_limit,
            duration: None,
        };
        let mut dt_given = false;
        if let Some(s) = top.get("simulation") {
            let s = s.map("simulation")?;
            check_keys(
                s,
                "simulation",
                &[
                    "dt",
                    "duration",
                    "fall_limit",
                    "integrator",
                    "path_limit",
                    "steer_limit",
                ],
            )?;
            if let Some(v) = s.get("dt") {
                dt_given = true;
                settings.dt = v.finite("simulation.dt")?;
                if settings.dt < MIN_PLANT_STEP {
                    return Err(Error::argument(
                        "simulation.dt",
                        settings.dt,
                        &format!("must be at least {MIN_PLANT_STEP} s"),
                    ));
                }
            }
            if let Some(v) = s.get("integrator") {
                settings.integrator = Integrator::from_name(v.string("simulation.integrator")?)?;
            }
            for (key, limit) in [
                ("fall_limit", &mut settings.fall_limit),
                ("steer_limit", &mut settings.steer_limit),
                ("path_limit", &mut settings.path_limit),
            ] {
                if let Some(v) = s.get(key) {
                    let name = format!("simulation.{key}");
                    *limit = v.finite(&name)?;
                    if *limit <= 0.0 {
                        return Err(Error::argument(&name, *limit, "must be positive"));
                    }
                }
            }
            if let Some(v) = s.get("duration") {
                let d = v.finite("simulation.duration")?;
                if d <= 0.0 {
                    return Err(Error::argument(
                        "simulation.duration",
                        d,
                        "must be positive",
                    ));
                }
                settings.duration = Some(d);
            }
        }
        if plant.is_nonlinear() {
            let integrator_given = top
                .get("simulation")
                .and_then(|s| s.map("simulation").ok())
                .is_some_and(|s| s.get("integrator").is_some());
            if !integrator_given {
                settings.integrator = Integrator::Rk4;
            } else if settings.integrator != Integrator::Rk4 {
                return Err(Error::argument(
                    "simulation.integrator",
                    format!("'{}'", settings.integrator.name()),
                    &format!(
                        "the {} plant is integrated by rk4 only (exact and trapezoidal \
                         are maps of a linear plant)",
                        plant.name()
                    ),
                ));
            }
            if !dt_given {
                settings.dt = crate::closed_loop::config::NONLINEAR_PLANT_STEP;
            }
        } else if !dt_given && settings.integrator == Integrator::Exact && crossover.is_none() {
            // The crossover rider samples its outer loops at the plant step:
            // it keeps the plant's default step (docs/crossover_loop.rst).
            settings.dt = rider.sample_time;
        }

        let mut grid = Vec::new();
        let mut cells: usize = 1;
        for (i, c) in columns.iter().enumerate() {
            if let Some(values) = c.distribution.grid() {
                grid.push((i, values.len()));
                cells = cells.saturating_mul(values.len());
                if cells > MAX_GRID {
                    return Err(Error::argument(
                        "grid",
                        format!("{cells}+ cells"),
                        &format!("the swept values span more than {MAX_GRID} cells"),
                    ));
                }
            }
        }
        let study = Study {
            kind,
            plant,
            columns,
            rider,
            crossover,
            bicycle,
            torso,
            tyres,
            internal_follows,
            settings,
            n,
            grid,
            cells,
        };
        study.check_nominal()?;
        Ok(study)
    }

    /// The nominal sample (every distribution at its nominal value) must be a
    /// valid run, so that a study that cannot work fails at once with the reason
    /// instead of yielding nothing but invalid draws.
    fn check_nominal(&self) -> Result<()> {
        let values: Vec<f64> = self
            .columns
            .iter()
            .map(|c| c.distribution.nominal())
            .collect();
        let values = self.snap(values);
        let sample = self.sample_setup(&values, 0)?;
        manoeuvre::build(self.kind, sample.speed, &sample.manoeuvre)?;
        let h = self.settings.dt;
        if self.crossover.is_none() && h > sample.properties.sample_time * (1.0 + 1e-12) {
            return Err(Error::argument(
                "simulation.dt",
                h,
                &format!(
                    "must not exceed the rider sample time {} s",
                    sample.properties.sample_time
                ),
            ));
        }
        // Then the whole set-up of the nominal run, short of riding it: the
        // plant, the rider's design, the path and the run's own checks (its
        // number of steps, the inputs the plant has).
        super::check_runnable(self, &values).map_err(|e| {
            Error::argument(
                "study",
                "its nominal sample (every quantity at its nominal value)",
                &format!("cannot run: {e}"),
            )
        })
    }

    fn snap(&self, mut values: Vec<f64>) -> Vec<f64> {
        let ts = self.rider.sample_time;
        for (c, x) in self.columns.iter().zip(values.iter_mut()) {
            if matches!(c.target, Target::Rider("perception_delay" | "preview_time")) {
                *x = crate::numerics::nearest_multiple(*x, ts);
            }
        }
        values
    }

    /// Names of the columns.
    pub fn column_names(&self) -> Vec<String> {
        self.columns.iter().map(|c| c.name.clone()).collect()
    }

    /// The draws of sample `index` under root seed `root`.
    pub fn draw(&self, root: u64, index: u64) -> Draw {
        let mut rng = Rng::new(sample_seed(root, index));
        let mut cell = (index % self.cells as u64) as usize;
        let mut cell_of = vec![0usize; self.columns.len()];
        for &(column, len) in self.grid.iter().rev() {
            cell_of[column] = cell % len;
            cell /= len;
        }
        let mut failure = None;
        let mut values = Vec::with_capacity(self.columns.len());
        for (c, column) in self.columns.iter().enumerate() {
            match column.distribution.draw(&mut rng, cell_of[c]) {
                Some(x) => values.push(x),
                None => {
                    failure.get_or_insert_with(|| {
                        format!(
                            "{}: the truncated normal rejected {} draws",
                            column.name,
                            super::distribution::MAX_REJECTIONS
                        )
                    });
                    values.push(f64::NAN);
                }
            }
        }
        let noise_seed = rng.next_u64();
        Draw {
            values: self.snap(values),
            noise_seed,
            failure,
        }
    }

    /// Everything one sample needs but the models, from its column values.
    pub fn sample_setup(&self, values: &[f64], noise_seed: u64) -> Result<SampleSetup> {
        let mut speed = 4.0;
        let mut manoeuvre: Vec<f64> = self.kind.parameters().iter().map(|(_, d)| *d).collect();
        let mut properties = self.rider.clone();
        properties.seed = noise_seed;
        let mut crossover = self.crossover.clone();
        let mut bicycle = self.bicycle.to_array();
        let mut torso = self.torso.to_array();
        let mut rear = tyre_array(&self.tyres.rear);
        let mut front = tyre_array(&self.tyres.front);
        for (column, &x) in self.columns.iter().zip(values) {
            match &column.target {
                Target::Speed => speed = x,
                Target::Manoeuvre(i) => manoeuvre[*i] = x,
                Target::Rider(name) => set_rider(&mut properties, name, x),
                Target::Crossover(name) => {
                    if let Some(p) = crossover.as_mut() {
                        set_crossover(p, name, x);
                    }
                }
                Target::Bicycle(indices) => {
                    for &i in indices {
                        perturb(&mut bicycle[i], x, column.absolute);
                    }
                }
                Target::Torso(i) => perturb(&mut torso[*i], x, column.absolute),
                Target::Tyre(r, f, i) => {
                    if *r {
                        perturb(&mut rear[*i], x, column.absolute);
                    }
                    if *f {
                        perturb(&mut front[*i], x, column.absolute);
                    }
                }
            }
        }
        properties.validate()?;
        if let Some(p) = &crossover {
            p.validate()?;
        }
        if !(speed.is_finite() && speed > 0.0) {
            return Err(Error::InvalidSpeed {
                value: speed,
                reason: "must be positive and finite".into(),
            });
        }
        let bicycle = WhippleParameters::from_array(bicycle);
        bicycle.validate()?;
        let torso = TorsoParameters::from_array(torso);
        let tyres = TyreParameters {
            rear: tyre_from(rear),
            front: tyre_from(front),
        };
        if self.plant.has_torso() {
            torso.validate()?;
        }
        if self.plant.has_tyres() {
            tyres.validate()?;
        }
        // Manoeuvre parameters are validated when the path is built.
        Ok(SampleSetup {
            speed,
            manoeuvre,
            properties,
            crossover,
            bicycle,
            torso,
            tyres,
        })
    }
}

/// The crossover rider's entries of `rider` (`model: crossover`): drawn
/// properties become columns, `input` and `gains` are set on `p`; a property of
/// the paper's rider is refused by name.
fn parse_crossover(
    r: &BTreeMap<String, Value>,
    p: &mut CrossoverProperties,
    columns: &mut Vec<Column>,
) -> Result<()> {
    let mut allowed: Vec<&str> = CROSSOVER_DRAWN.to_vec();
    allowed.extend(CROSSOVER_SETTINGS);
    allowed.push("model");
    if let Some(name) = r.keys().find(|k| {
        !allowed.contains(&k.as_str())
            && (RIDER_DRAWN.contains(&k.as_str()) || RIDER_SETTINGS.contains(&k.as_str()))
    }) {
        return Err(Error::argument(
            "rider property",
            format!("'{name}'"),
            "is the paper's lq_preview rider's, not the crossover rider's (rider.model: \
             crossover)",
        ));
    }
    check_keys(r, "crossover rider property", &allowed)?;
    // Settings first: the input decides the default crossovers the drawn
    // ones replace.
    if let Some(v) = r.get("input") {
        p.input = ControlInput::from_name(v.string("rider.input")?)?;
    }
    if let Some(v) = r.get("frame") {
        p.frame = CrossoverFrame::from_name(v.string("rider.frame")?)?;
    }
    if let Some(v) = r.get("gains") {
        let m = v.map("rider.gains")?;
        check_keys(m, "rider.gains", &CrossoverGains::NAMES)?;
        let mut values = [0.0; 5];
        for (slot, name) in values.iter_mut().zip(CrossoverGains::NAMES) {
            let full = format!("rider.gains.{name}");
            *slot = m
                .get(name)
                .ok_or_else(|| Error::argument(&full, "missing", "all five gains are needed"))?
                .finite(&full)?;
        }
        p.gains = Some(CrossoverGains::from_values(values));
    }
    for (name, v) in r {
        if let Some(key) = CROSSOVER_DRAWN.iter().find(|k| **k == name.as_str()) {
            let full = format!("rider.{name}");
            columns.push(Column {
                name: full.clone(),
                target: Target::Crossover(key),
                distribution: Distribution::parse(v, &full, &no_label)?,
                absolute: false,
            });
        }
    }
    Ok(())
}

/// A drawn value applied to a nominal parameter: the value itself when drawn
/// in the parameter's unit, the nominal times (1 + draw) when relative.
fn perturb(parameter: &mut f64, draw: f64, absolute: bool) {
    if absolute {
        *parameter = draw;
    } else {
        *parameter *= 1.0 + draw;
    }
}

/// The distribution of a bicycle, torso or tyre entry: `{absolute: <dist>}`
/// draws the parameter's value in its own unit, anything else is a relative
/// perturbation. Returns the distribution and whether it is absolute.
fn parameter_distribution(v: &Value, name: &str) -> Result<(Distribution, bool)> {
    if let Value::Map(m) = v {
        if let Some(inner) = m.get("absolute") {
            check_keys(m, name, &["absolute"])?;
            return Ok((Distribution::parse(inner, name, &no_label)?, true));
        }
    }
    Ok((Distribution::parse(v, name, &no_label)?, false))
}

/// A sample's plant parameters, rider and manoeuvre, before the models are built.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleSetup {
    /// Speed [m/s].
    pub speed: f64,
    /// Manoeuvre parameters, in [`Kind::parameters`] order.
    pub manoeuvre: Vec<f64>,
    /// Rider properties (noise seed included).
    pub properties: RiderProperties,
    /// The crossover rider's properties, when the study rides it.
    pub crossover: Option<CrossoverProperties>,
    /// Bicycle (rear frame for extended/detailed).
    pub bicycle: WhippleParameters,
    /// Torso.
    pub torso: TorsoParameters,
    /// Tyres.
    pub tyres: TyreParameters,
}

fn tyre_array(t: &crate::models::Tyre) -> [f64; 3] {
    [
        t.cornering_stiffness,
        t.camber_stiffness,
        t.relaxation_length,
    ]
}

fn tyre_from(a: [f64; 3]) -> crate::models::Tyre {
    crate::models::Tyre {
        cornering_stiffness: a[0],
        camber_stiffness: a[1],
        relaxation_length: a[2],
    }
}

fn no_torso(plant: PlantKind, what: &str) -> Error {
    Error::argument(
        what,
        "given",
        &format!(
            "the {} plant has no torso: use plant extended or detailed",
            plant.name()
        ),
    )
}

fn no_tyres(plant: PlantKind, what: &str) -> Error {
    Error::argument(
        what,
        "given",
        &format!(
            "the {} plant has rigid tyres: use plant detailed or detailed_no_torso",
            plant.name()
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn num(x: f64) -> Value {
        Value::Num(x)
    }

    fn map(entries: Vec<(&str, Value)>) -> Value {
        Value::Map(
            entries
                .into_iter()
                .map(|(k, v)| (k.to_string(), v))
                .collect(),
        )
    }

    fn uniform(lo: f64, hi: f64) -> Value {
        map(vec![("uniform", Value::List(vec![num(lo), num(hi)]))])
    }

    fn parse(entries: Vec<(&str, Value)>) -> Result<Study> {
        Study::parse(&map(entries))
    }

    #[test]
    fn an_absolute_draw_is_the_parameter_itself_a_relative_one_scales_it() {
        let study = parse(vec![
            ("plant", Value::Str("whipple".into())),
            (
                "bicycle",
                map(vec![
                    ("c", map(vec![("absolute", uniform(0.06, 0.1))])),
                    ("w", uniform(-0.1, 0.1)),
                ]),
            ),
        ])
        .expect("study");
        let nominal = WhippleParameters::benchmark();
        for index in 0..20 {
            let draw = study.draw(5, index);
            let setup = study.sample_setup(&draw.values, 0).expect("setup");
            let at = |name: &str| {
                study
                    .column_names()
                    .iter()
                    .position(|c| c == name)
                    .expect("column")
            };
            let (c, w) = (draw.values[at("bicycle.c")], draw.values[at("bicycle.w")]);
            assert!((0.06..=0.1).contains(&c), "{c}");
            assert_eq!(setup.bicycle.c, c);
            assert_eq!(setup.bicycle.w, nominal.w * (1.0 + w));
        }
        let names = study.column_names();
        let last: Vec<(&str, bool)> = study.columns[names.len() - 2..]
            .iter()
            .map(|c| (c.name.as_str(), c.absolute))
            .collect();
        assert_eq!(last, [("bicycle.c", true), ("bicycle.w", false)]);
    }

    #[test]
    fn absolute_torso_and_tyre_draws_replace_their_parameters() {
        let study = parse(vec![
            ("plant", Value::Str("detailed".into())),
            (
                "torso",
                map(vec![("mass", map(vec![("absolute", num(60.0))]))]),
            ),
            (
                "tyres",
                map(vec![(
                    "front.relaxation_length",
                    map(vec![("absolute", num(0.3))]),
                )]),
            ),
        ])
        .expect("study");
        let draw = study.draw(1, 0);
        let setup = study.sample_setup(&draw.values, 0).expect("setup");
        assert_eq!(setup.torso.mass, 60.0);
        assert_eq!(setup.tyres.front.relaxation_length, 0.3);
        assert_eq!(
            setup.tyres.rear.relaxation_length,
            TyreParameters::default().rear.relaxation_length
        );
    }

    #[test]
    fn bad_absolute_entries_are_named() {
        let mass = parse(vec![(
            "bicycle",
            map(vec![("mass", map(vec![("absolute", num(80.0))]))]),
        )])
        .unwrap_err()
        .to_string();
        assert!(
            mass.contains("bicycle.mass") && mass.contains("relative only"),
            "{mass}"
        );
        let extra = parse(vec![(
            "bicycle",
            map(vec![(
                "c",
                map(vec![("absolute", num(0.08)), ("uniform", num(1.0))]),
            )]),
        )])
        .unwrap_err()
        .to_string();
        assert!(
            extra.contains("bicycle.c") && extra.contains("uniform"),
            "{extra}"
        );
        // An absolute value the model cannot take makes the nominal sample fail.
        let negative = parse(vec![(
            "bicycle",
            map(vec![("w", map(vec![("absolute", num(-1.0))]))]),
        )])
        .unwrap_err()
        .to_string();
        assert!(negative.contains('w'), "{negative}");
    }

    #[test]
    fn a_study_rides_the_paper_setting_exact_at_the_rider_sample_time_by_default() {
        let study = parse(vec![]).expect("study");
        assert_eq!(study.plant, PlantKind::Detailed);
        assert_eq!(study.settings.integrator, Integrator::Exact);
        assert_eq!(study.settings.dt, study.rider.sample_time);
        let rk4 = parse(vec![(
            "simulation",
            map(vec![("integrator", Value::Str("rk4".into()))]),
        )])
        .expect("study");
        assert_eq!(rk4.settings.dt, SimulationConfig::default().plant_step);
        let slower_rider =
            parse(vec![("rider", map(vec![("sample_time", num(0.02))]))]).expect("study");
        assert_eq!(slower_rider.settings.dt, 0.02);
    }

    #[test]
    fn without_a_plant_the_bicycle_is_the_whole_bicycle_and_its_rider_is_split_off() {
        let bench: BTreeMap<String, Value> = WHIPPLE_NAMES
            .iter()
            .zip(WhippleParameters::benchmark().to_array())
            .map(|(n, x)| (n.to_string(), num(x)))
            .collect();
        let given = parse(vec![(
            "parameters",
            map(vec![("bicycle", Value::Map(bench.clone()))]),
        )])
        .expect("study");
        let nominal = parse(vec![]).expect("study");
        assert_eq!(given.bicycle, nominal.bicycle);
        assert!(given.bicycle.m_b < WhippleParameters::benchmark().m_b);
        // Named explicitly, the detailed plant's bicycle is its rear frame.
        let explicit = parse(vec![
            ("plant", Value::Str("detailed".into())),
            ("parameters", map(vec![("bicycle", Value::Map(bench))])),
        ])
        .expect("study");
        assert_eq!(explicit.bicycle, WhippleParameters::benchmark());
    }
}
