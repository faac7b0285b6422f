//! A Monte Carlo study: the manoeuvre, the plant, what is drawn and how, parsed
//! from a plain data tree ([`Value`]) and checked once, up front.
//!
//! Keys of a study (all optional):
//! - `manoeuvre`: a name (`curve_entry`, `lane_change`, `s_bend`,
//!   `straight_with_impulse`) or a mapping `{kind: name, <parameter>: dist...}`
//!   with the parameters of `bikerider.paths` (radius, direction, offset...);
//! - `plant`: `whipple` (default), `extended` or `detailed`;
//! - `speed`: a distribution [m/s] (default 4);
//! - `rider`: rider properties, each a distribution (perception_delay,
//!   preview_time, neuromuscular_frequency, ...), or fixed settings
//!   (prediction, neuromuscular_model, inputs, sample_time, state_scales);
//! - `bicycle`, `torso`, `tyres`: relative perturbations, value = nominal ×
//!   (1 + draw), of the named parameters; `bicycle.mass` scales every mass and
//!   moment of inertia of the bicycle together (same geometry and mass
//!   distribution); tyre names are `rear.<name>`, `front.<name>` or `<name>`
//!   for both tyres;
//! - `internal_model`: `follow` (default: the rider's internal model is the
//!   Whipple reduction of each drawn bicycle) or `fixed` (the nominal bicycle);
//! - `simulation`: `dt` [s], `integrator`, `fall_limit` and `steer_limit`
//!   [rad] (the run falls when |roll| or |steer| exceeds them), `path_limit`
//!   [m] (the rider has lost the path when |lateral deviation| exceeds it),
//!   `duration` [s];
//! - `parameters`: the nominal `bicycle` (26 benchmark names; for the extended
//!   and detailed plants the rear frame without the torso), `torso` and `tyres`;
//! - `n`: the number of samples (checked here, used by the caller).
//!
//! Snapping. A drawn perception delay or preview time is rounded to the nearest
//! whole number of rider samples (`f64::round` of value / sample_time); the
//! table holds the snapped values. Negative draws stay negative and make the
//! draw invalid.
//!
//! Grids. All grid distributions together span a grid (their Cartesian
//! product, the last one varying fastest); sample i rides cell i mod (number of
//! cells), so n samples cover the grid evenly, round after round.

use std::collections::BTreeMap;

use crate::closed_loop::config::{SimulationConfig, MIN_PLANT_STEP};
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
}

impl PlantKind {
    /// The plant named `name`.
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "whipple" => Ok(PlantKind::Whipple),
            "extended" => Ok(PlantKind::Extended),
            "detailed" => Ok(PlantKind::Detailed),
            _ => Err(Error::argument(
                "plant",
                format!("'{name}'"),
                "must be whipple, extended or detailed",
            )),
        }
    }

    /// The name.
    pub fn name(&self) -> &'static str {
        match self {
            PlantKind::Whipple => "whipple",
            PlantKind::Extended => "extended",
            PlantKind::Detailed => "detailed",
        }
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
        "torque_scale" => p.torque_scale = x,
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
    /// The default study: a curve entry at 4 m/s on the Whipple plant, delay
    /// uniform on 0.05–0.4 s, neuromuscular frequency uniform on 15–40 rad/s,
    /// the bicycle's masses and inertias perturbed uniformly by ±10 %.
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
            ("plant", Value::Str("whipple".into())),
            ("speed", Value::Num(4.0)),
            (
                "rider",
                map(vec![
                    ("perception_delay", uniform(0.05, 0.4)),
                    ("neuromuscular_frequency", uniform(15.0, 40.0)),
                ]),
            ),
            ("bicycle", map(vec![("mass", uniform(-0.1, 0.1))])),
        ])
    }

    /// Parses and checks a study; every error names the bad key or value.
    pub fn parse(value: &Value) -> Result<Self> {
        let top = value.map("study")?;
        check_keys(top, "study", &TOP_KEYS)?;
        let plant = match top.get("plant") {
            Some(v) => PlantKind::from_name(v.string("plant")?)?,
            None => PlantKind::Whipple,
        };
        let n = top
            .get("n")
            .map(|v| v.count("n", 1, MAX_SAMPLES))
            .transpose()?;

        // Nominal parameters.
        let torso_default = TorsoParameters::default_rider();
        let mut bicycle = match plant {
            PlantKind::Whipple => WhippleParameters::benchmark(),
            _ => split_torso(&WhippleParameters::benchmark(), &torso_default)?,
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
            if let Some(b) = p.get("bicycle") {
                bicycle = WhippleParameters::from_map(&numbers(b, "parameters.bicycle")?)?;
            }
            if let Some(t) = p.get("torso") {
                if plant == PlantKind::Whipple {
                    return Err(no_torso("parameters.torso"));
                }
                torso = TorsoParameters::from_map(&numbers(t, "parameters.torso")?)?;
            }
            if let Some(t) = p.get("tyres") {
                if plant != PlantKind::Detailed {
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
            });
        }

        // Rider.
        let mut rider = RiderProperties::default();
        if let Some(r) = top.get("rider") {
            let r = r.map("rider")?;
            let mut allowed: Vec<&str> = RIDER_DRAWN.to_vec();
            allowed.extend(RIDER_SETTINGS);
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
                        });
                    }
                }
            }
        }

        // Bicycle, torso, tyres: relative perturbations.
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
                columns.push(Column {
                    distribution: Distribution::parse(v, &full, &no_label)?,
                    name: full,
                    target: Target::Bicycle(indices),
                });
            }
        }
        if let Some(t) = top.get("torso") {
            if plant == PlantKind::Whipple {
                return Err(no_torso("torso"));
            }
            let t = t.map("torso")?;
            check_keys(t, "torso parameter", &crate::models::torso::TORSO_NAMES)?;
            for (name, v) in t {
                let full = format!("torso.{name}");
                let i = crate::models::torso::TORSO_NAMES
                    .iter()
                    .position(|n| n == name)
                    .expect("checked"); // ok: check_keys above
                columns.push(Column {
                    distribution: Distribution::parse(v, &full, &no_label)?,
                    name: full,
                    target: Target::Torso(i),
                });
            }
        }
        if let Some(t) = top.get("tyres") {
            if plant != PlantKind::Detailed {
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
                columns.push(Column {
                    distribution: Distribution::parse(v, &full, &no_label)?,
                    name: full,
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
            dt: defaults.plant_step,
            integrator: defaults.integrator,
            fall_limit: defaults.fall_limit,
            steer_limit: defaults.steer_limit,
            path_limit: defaults.path_limit,
            duration: None,
        };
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
        if h > sample.properties.sample_time * (1.0 + 1e-12) {
            return Err(Error::argument(
                "simulation.dt",
                h,
                &format!(
                    "must not exceed the rider sample time {} s",
                    sample.properties.sample_time
                ),
            ));
        }
        Ok(())
    }

    fn snap(&self, mut values: Vec<f64>) -> Vec<f64> {
        let ts = self.rider.sample_time;
        for (c, x) in self.columns.iter().zip(values.iter_mut()) {
            if matches!(c.target, Target::Rider("perception_delay" | "preview_time")) {
                *x = (*x / ts).round() * ts;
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
        let mut bicycle = self.bicycle.to_array();
        let mut torso = self.torso.to_array();
        let mut rear = tyre_array(&self.tyres.rear);
        let mut front = tyre_array(&self.tyres.front);
        for (column, &x) in self.columns.iter().zip(values) {
            match &column.target {
                Target::Speed => speed = x,
                Target::Manoeuvre(i) => manoeuvre[*i] = x,
                Target::Rider(name) => set_rider(&mut properties, name, x),
                Target::Bicycle(indices) => {
                    for &i in indices {
                        bicycle[i] *= 1.0 + x;
                    }
                }
                Target::Torso(i) => torso[*i] *= 1.0 + x,
                Target::Tyre(r, f, i) => {
                    if *r {
                        rear[*i] *= 1.0 + x;
                    }
                    if *f {
                        front[*i] *= 1.0 + x;
                    }
                }
            }
        }
        properties.validate()?;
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
        if self.plant != PlantKind::Whipple {
            torso.validate()?;
        }
        if self.plant == PlantKind::Detailed {
            tyres.validate()?;
        }
        // Manoeuvre parameters are validated when the path is built.
        Ok(SampleSetup {
            speed,
            manoeuvre,
            properties,
            bicycle,
            torso,
            tyres,
        })
    }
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

fn no_torso(what: &str) -> Error {
    Error::argument(
        what,
        "given",
        "the whipple plant has no torso: use plant extended or detailed",
    )
}

fn no_tyres(plant: PlantKind, what: &str) -> Error {
    Error::argument(
        what,
        "given",
        &format!(
            "the {} plant has rigid tyres: use plant detailed",
            plant.name()
        ),
    )
}
