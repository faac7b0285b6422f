//! The manoeuvres of `bikerider.paths`, built from their parameters: the one
//! construction of each, used by `bikerider.paths` (through
//! `_core.build_manoeuvre`) and by the studies, which draw a path per sample
//! (radius, direction, the lane change's offset...) without a round trip to
//! Python. The parameters' defaults are defined here too.

use crate::error::{Error, Result};
use crate::limits::MIN_SEGMENT_LENGTH;
use crate::path::{check_length, Path, Pose, Segment};

/// Extra path beyond the end of a run, covering the rider's delay and preview
/// [s] (`bikerider.paths.PATH_MARGIN_TIME`).
pub const PATH_MARGIN_TIME: f64 = 6.0;

/// The manoeuvres a study can ride.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    /// Straight, clothoid, arc (Edelmann et al. 2015).
    CurveEntry,
    /// A cosine lane change between straights.
    LaneChange,
    /// Into an arc, reverse, out.
    SBend,
    /// Straight running with a lateral force pulse at the seat.
    StraightWithImpulse,
}

impl Kind {
    /// Names as in `bikerider.paths`.
    pub const NAMES: [&'static str; 4] = [
        "curve_entry",
        "lane_change",
        "s_bend",
        "straight_with_impulse",
    ];

    /// The manoeuvre named `name` (a dash may replace the underscore).
    pub fn from_name(name: &str) -> Result<Self> {
        match name.replace('-', "_").as_str() {
            "curve_entry" => Ok(Kind::CurveEntry),
            "lane_change" => Ok(Kind::LaneChange),
            "s_bend" => Ok(Kind::SBend),
            "straight_with_impulse" => Ok(Kind::StraightWithImpulse),
            _ => Err(Error::argument(
                "manoeuvre",
                format!("'{name}'"),
                &format!("is unknown (known: {})", Self::NAMES.join(", ")),
            )),
        }
    }

    /// The name.
    pub fn name(&self) -> &'static str {
        Self::NAMES[*self as usize]
    }

    /// Parameter names with their defaults, in the order [`build`] takes them
    /// (the one definition: `bikerider.paths` reads its defaults from here),
    /// `direction` as −1 (left) or +1 (right).
    pub fn parameters(&self) -> &'static [(&'static str, f64)] {
        match self {
            Kind::CurveEntry => &[
                ("arc_time", 10.0),
                ("clothoid", 10.0),
                ("direction", -1.0),
                ("radius", 15.0),
                ("straight", 20.0),
            ],
            Kind::LaneChange => &[
                ("after", 20.0),
                ("direction", -1.0),
                ("length", 20.0),
                ("offset", 2.0),
                ("straight", 20.0),
            ],
            Kind::SBend => &[
                ("after", 20.0),
                ("arc", 10.0),
                ("clothoid", 10.0),
                ("direction", -1.0),
                ("radius", 15.0),
                ("straight", 20.0),
            ],
            Kind::StraightWithImpulse => &[
                ("duration", 10.0),
                ("force", 50.0),
                ("height", 1.0),
                ("impulse_duration", 0.1),
                ("start", 1.0),
            ],
        }
    }
}

/// A built manoeuvre: the path, how long it is ridden, and an optional pulse.
#[derive(Debug, Clone)]
pub struct Built {
    /// The path.
    pub path: Path,
    /// Length of the run [s].
    pub duration: f64,
    /// Lateral impulse (force [N] at `height` [m], start [s], duration [s]).
    pub impulse: Option<(f64, f64, f64, f64)>,
}

fn positive(name: &str, x: f64) -> Result<f64> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(Error::argument(name, x, "must be positive and finite"))
    }
}

fn non_negative(name: &str, x: f64) -> Result<f64> {
    if x.is_finite() && x >= 0.0 {
        Ok(x)
    } else {
        Err(Error::argument(name, x, "must be non-negative and finite"))
    }
}

/// A segment length: 0 or at least [`MIN_SEGMENT_LENGTH`], named.
fn segment_length(name: &str, x: f64) -> Result<f64> {
    check_length(name, x).map(|()| x)
}

fn linspace(start: f64, stop: f64, n: usize, endpoint: bool) -> impl Iterator<Item = f64> {
    let div = if endpoint { n - 1 } else { n } as f64;
    let step = (stop - start) / div;
    (0..n).map(move |i| start + i as f64 * step)
}

/// Builds `kind` at `speed` with parameters `p` in the order of
/// [`Kind::parameters`].
/// [`build`] from named parameters; missing ones take their defaults
/// ([`Kind::parameters`]), unknown names are refused.
pub fn build_named(kind: Kind, speed: f64, named: &[(String, f64)]) -> Result<Built> {
    let defaults = kind.parameters();
    for (name, _) in named {
        if !defaults.iter().any(|(known, _)| known == name) {
            return Err(Error::argument(
                "manoeuvre parameter",
                format!("'{name}'"),
                &format!(
                    "is not one of the {} (known: {})",
                    kind.name(),
                    defaults
                        .iter()
                        .map(|(k, _)| *k)
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ));
        }
    }
    let values: Vec<f64> = defaults
        .iter()
        .map(|(name, default)| {
            named
                .iter()
                .rev()
                .find(|(k, _)| k == name)
                .map_or(*default, |(_, v)| *v)
        })
        .collect();
    build(kind, speed, &values)
}

/// Builds manoeuvre `kind` at `speed` from its parameters `p`, in the order of
/// [`Kind::parameters`].
pub fn build(kind: Kind, speed: f64, p: &[f64]) -> Result<Built> {
    let speed = positive("speed", speed)?;
    // Every path runs on for PATH_MARGIN_TIME beyond the manoeuvre (delay and
    // preview): at a crawl that margin would be a segment below the shortest.
    if speed * PATH_MARGIN_TIME < MIN_SEGMENT_LENGTH {
        return Err(Error::argument(
            "speed",
            crate::error::fmt_value(speed),
            &format!(
                "is too slow for a manoeuvre: the path's margin, speed x {PATH_MARGIN_TIME} s, \
                 would be shorter than {MIN_SEGMENT_LENGTH} m (ride at least {:.3e} m/s)",
                MIN_SEGMENT_LENGTH / PATH_MARGIN_TIME
            ),
        ));
    }
    let turn = |x: f64| -> Result<f64> {
        if x == 1.0 || x == -1.0 {
            Ok(x)
        } else {
            Err(Error::argument(
                "manoeuvre.direction",
                x,
                "must be left (-1) or right (+1)",
            ))
        }
    };
    match kind {
        Kind::CurveEntry => {
            let (arc_time, clothoid, direction, radius, straight) = (p[0], p[1], p[2], p[3], p[4]);
            let kappa = turn(direction)? / positive("manoeuvre.radius", radius)?;
            let arc_time = non_negative("manoeuvre.arc_time", arc_time)?;
            let arc = speed * (arc_time + PATH_MARGIN_TIME);
            let path = Path::from_segments(
                Pose::default(),
                &[
                    Segment::Straight {
                        length: segment_length("manoeuvre.straight", straight)?,
                    },
                    Segment::Clothoid {
                        length: segment_length("manoeuvre.clothoid", clothoid)?,
                        start_curvature: 0.0,
                        end_curvature: kappa,
                    },
                    Segment::Arc {
                        length: arc,
                        curvature: kappa,
                    },
                ],
            )?;
            Ok(Built {
                path,
                duration: (straight + clothoid) / speed + arc_time,
                impulse: None,
            })
        }
        Kind::LaneChange => {
            let (after, direction, length, offset, straight) = (p[0], p[1], p[2], p[3], p[4]);
            let sign = turn(direction)?;
            let length = positive("manoeuvre.length", length)?;
            let straight = segment_length("manoeuvre.straight", straight)?;
            let after = segment_length("manoeuvre.after", after)?;
            let offset = positive("manoeuvre.offset", offset)?;
            let xs: Vec<f64> = linspace(0.0, straight, 5, false)
                .chain(linspace(0.0, length, 21, false).map(|x| straight + x))
                .chain(
                    linspace(0.0, after + speed * PATH_MARGIN_TIME, 10, true)
                        .map(|x| straight + length + x),
                )
                .collect();
            // A short straight would repeat a waypoint: points closer than the
            // spline's shortest waypoint distance to the last one kept are dropped.
            let mut kept: Vec<f64> = Vec::with_capacity(xs.len());
            for &x in &xs {
                if kept
                    .last()
                    .map_or(true, |&last| x - last >= 2.0 * MIN_SEGMENT_LENGTH)
                {
                    kept.push(x);
                }
            }
            let points: Vec<(f64, f64)> = kept
                .iter()
                .map(|&x| {
                    let y = if x <= straight {
                        0.0
                    } else if x >= straight + length {
                        sign * offset
                    } else {
                        sign * offset
                            * 0.5
                            * (1.0 - (std::f64::consts::PI * (x - straight) / length).cos())
                    };
                    (x, y)
                })
                .collect();
            Ok(Built {
                path: Path::from_waypoints(&points, 0.25)?,
                duration: (straight + length + after) / speed,
                impulse: None,
            })
        }
        Kind::SBend => {
            let (after, arc, clothoid, direction, radius, straight) =
                (p[0], p[1], p[2], p[3], p[4], p[5]);
            let kappa = turn(direction)? / positive("manoeuvre.radius", radius)?;
            for (name, x) in [
                ("manoeuvre.after", after),
                ("manoeuvre.arc", arc),
                ("manoeuvre.clothoid", clothoid),
                ("manoeuvre.straight", straight),
            ] {
                segment_length(name, x)?;
            }
            let segments = [
                Segment::Straight { length: straight },
                Segment::Clothoid {
                    length: clothoid,
                    start_curvature: 0.0,
                    end_curvature: kappa,
                },
                Segment::Arc {
                    length: arc,
                    curvature: kappa,
                },
                Segment::Clothoid {
                    length: 2.0 * clothoid,
                    start_curvature: kappa,
                    end_curvature: -kappa,
                },
                Segment::Arc {
                    length: arc,
                    curvature: -kappa,
                },
                Segment::Clothoid {
                    length: clothoid,
                    start_curvature: -kappa,
                    end_curvature: 0.0,
                },
                Segment::Straight {
                    length: after + speed * PATH_MARGIN_TIME,
                },
            ];
            let total = straight + 4.0 * clothoid + 2.0 * arc + after;
            Ok(Built {
                path: Path::from_segments(Pose::default(), &segments)?,
                duration: total / speed,
                impulse: None,
            })
        }
        Kind::StraightWithImpulse => {
            let (duration, force, height, impulse_duration, start) = (p[0], p[1], p[2], p[3], p[4]);
            let duration = positive("manoeuvre.duration", duration)?;
            if !force.is_finite() {
                return Err(Error::argument("manoeuvre.force", force, "must be finite"));
            }
            if start >= duration {
                return Err(Error::argument(
                    "manoeuvre.start",
                    format!("{} s", crate::error::fmt_value(start)),
                    &format!(
                        "must be before the end of the run at duration = {} s",
                        crate::error::fmt_value(duration)
                    ),
                ));
            }
            let path = Path::from_segments(
                Pose::default(),
                &[Segment::Straight {
                    length: speed * (duration + PATH_MARGIN_TIME),
                }],
            )?;
            Ok(Built {
                path,
                duration,
                impulse: Some((
                    force,
                    non_negative("manoeuvre.height", height)?,
                    non_negative("manoeuvre.start", start)?,
                    non_negative("manoeuvre.impulse_duration", impulse_duration)?,
                )),
            })
        }
    }
}
