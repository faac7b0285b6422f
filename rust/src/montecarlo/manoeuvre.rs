//! The manoeuvres of `bikerider.paths`, built from their parameters: the one
//! construction of each, used by `bikerider.paths` (through
//! `_core.build_manoeuvre`) and by the studies, which draw a path per sample
//! (radius, direction, the lane change's offset...) without a round trip to
//! Python. The parameters' defaults are defined here too.

use crate::error::{fmt_value, Error, Result};
use crate::limits::{MAX_PATH_CELLS, MAX_PATH_CURVATURE, MIN_SEGMENT_LENGTH};
use crate::path::{check_length, Path, Pose, Segment, MAX_CELL_LENGTH};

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
    /// HumanControl's single lane change (`lane_change.m`, 'single'): a ramp
    /// to the offset lane, held to the end of the path; corners blended by
    /// clothoids.
    SingleLaneChange,
    /// HumanControl's double lane change (`lane_change.m`, 'double'): a ramp
    /// to the offset lane, along it, a ramp back; corners blended by
    /// clothoids.
    DoubleLaneChange,
}

impl Kind {
    /// Names as in `bikerider.paths`.
    pub const NAMES: [&'static str; 6] = [
        "curve_entry",
        "lane_change",
        "s_bend",
        "straight_with_impulse",
        "single_lane_change",
        "double_lane_change",
    ];

    /// The manoeuvre named `name` (a dash may replace the underscore).
    pub fn from_name(name: &str) -> Result<Self> {
        match name.replace('-', "_").as_str() {
            "curve_entry" => Ok(Kind::CurveEntry),
            "lane_change" => Ok(Kind::LaneChange),
            "s_bend" => Ok(Kind::SBend),
            "straight_with_impulse" => Ok(Kind::StraightWithImpulse),
            "single_lane_change" => Ok(Kind::SingleLaneChange),
            "double_lane_change" => Ok(Kind::DoubleLaneChange),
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
            // HumanControl's generate_data.m: lane_change(35, 2, 0.2, 250,
            // speed, 500, laneType, 60), to the right (its positive y).
            Kind::SingleLaneChange => &[
                ("direction", 1.0),
                ("length", 250.0),
                ("rounding", 5.0),
                ("slope", 0.2),
                ("start", 35.0),
                ("width", 2.0),
            ],
            Kind::DoubleLaneChange => &[
                ("direction", 1.0),
                ("lane_length", 60.0),
                ("length", 250.0),
                ("rounding", 5.0),
                ("slope", 0.2),
                ("start", 35.0),
                ("width", 2.0),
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
        Kind::SingleLaneChange => {
            let (direction, length, rounding, slope, start, width) =
                (p[0], p[1], p[2], p[3], p[4], p[5]);
            let shape = LaneChange {
                width,
                slope,
                start,
                lane_length: None,
                rounding,
            };
            shape.build(speed, turn(direction)?, length)
        }
        Kind::DoubleLaneChange => {
            let (direction, lane_length, length, rounding, slope, start, width) =
                (p[0], p[1], p[2], p[3], p[4], p[5], p[6]);
            let shape = LaneChange {
                width,
                slope,
                start,
                lane_length: Some(lane_length),
                rounding,
            };
            shape.build(speed, turn(direction)?, length)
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

/// HumanControl's lane change (`lane_change.m`, called by `generate_data.m` as
/// `lane_change(35, 2, 0.2, 250, speed, 500, laneType, 60)`): the lateral
/// offset y(x) is 0 up to `start`, rises at `slope` to `width` (reached at
/// x = start + width/slope), and then either stays there (single) or, for a
/// lane of `lane_length` measured from `start`, falls back at the same slope
/// from x = start + lane_length − width/slope to 0 at x = start + lane_length
/// (double).
///
/// As a path: each corner of that piecewise-linear profile is blended by a
/// symmetric pair of clothoids (curvature 0 → κ → 0) of total length
/// `rounding`, turning the heading by atan(slope), so κ = 2 atan(slope) /
/// rounding; the corners are joined by straights along the profile, whose
/// lengths are solved so that each blend begins and ends on the profile's
/// lines at the tangent length T from the sharp corner (see
/// [`corner_tangent`]). Outside the blends the path is therefore exactly on
/// the profile. Inside a blend, its height above the profile's incoming line
/// at the corner's midpoint is ∫ sin θ ≤ ∫ θ = atan(slope)·rounding/12 over
/// the first clothoid, which bounds its perpendicular distance from the
/// profile; its offset in y at the same x is at most that divided by
/// cos atan(slope) (the point above the corner is on the second half, whose
/// distance from the outgoing line is no more than the midpoint's).
struct LaneChange {
    width: f64,
    slope: f64,
    start: f64,
    /// `None` for the single lane change.
    lane_length: Option<f64>,
    rounding: f64,
}

/// The tangent length T of a corner turning the heading by `turn` [rad]
/// through a symmetric pair of clothoids of total length `rounding`: the
/// distance from the sharp corner back along the incoming line to where the
/// blend begins, and on along the outgoing line to where it ends. By symmetry
/// the blend's end lies at (T + T cos turn, T sin turn) from its start in the
/// incoming line's frame, so T = Y / sin(turn) with Y its lateral end offset,
/// from the path's own integration of the two clothoids.
fn corner_tangent(turn: f64, rounding: f64) -> Result<f64> {
    let kappa = 2.0 * turn / rounding;
    let corner = Path::from_segments(
        Pose::default(),
        &[
            Segment::Clothoid {
                length: 0.5 * rounding,
                start_curvature: 0.0,
                end_curvature: kappa,
            },
            Segment::Clothoid {
                length: 0.5 * rounding,
                start_curvature: kappa,
                end_curvature: 0.0,
            },
        ],
    )?;
    Ok(corner.pose(corner.length()).y / turn.sin())
}

impl LaneChange {
    /// The path and duration at `speed`, to the right (`sign` = +1) or left
    /// (−1), on a path that ends at x = `length`. The run lasts until the
    /// rider is speed × [`PATH_MARGIN_TIME`] from the path's end, the margin
    /// the loop's delay and preview need; the manoeuvre must be over by then.
    fn build(&self, speed: f64, sign: f64, length: f64) -> Result<Built> {
        let width = positive("manoeuvre.width", self.width)?;
        let slope = positive("manoeuvre.slope", self.slope)?;
        let start = positive("manoeuvre.start", self.start)?;
        let rounding = positive("manoeuvre.rounding", self.rounding)?;
        let length = positive("manoeuvre.length", length)?;
        let lane_length = self
            .lane_length
            .map(|l| positive("manoeuvre.lane_length", l))
            .transpose()?;
        let m = |x: f64| format!("{} m", fmt_value(x));
        // The ramp's extent in x and its length along the path.
        let run = width / slope;
        let ramp = width.hypot(run);
        let longest_path = MAX_PATH_CELLS as f64 * MAX_CELL_LENGTH;
        if ramp > longest_path {
            // Long because shallow (a width that would fit at slope 1), or
            // because wide.
            let (name, value) = if width.hypot(width) <= longest_path {
                ("manoeuvre.slope", fmt_value(slope))
            } else {
                ("manoeuvre.width", m(width))
            };
            return Err(Error::argument(
                name,
                value,
                &format!(
                    "makes ramps of {} (width {} at slope {}), longer than a path may be \
                     ({})",
                    m(ramp),
                    m(width),
                    fmt_value(slope),
                    m(longest_path)
                ),
            ));
        }
        let turn = slope.atan();
        if 0.5 * rounding < MIN_SEGMENT_LENGTH {
            return Err(Error::argument(
                "manoeuvre.rounding",
                m(rounding),
                &format!(
                    "must be at least {} m: each corner is two clothoids of rounding/2",
                    2.0 * MIN_SEGMENT_LENGTH
                ),
            ));
        }
        let kappa = 2.0 * turn / rounding;
        if kappa > MAX_PATH_CURVATURE {
            return Err(Error::argument(
                "manoeuvre.rounding",
                m(rounding),
                &format!(
                    "bends the corners with a peak curvature 2 atan(slope)/rounding = {} 1/m, \
                     beyond {MAX_PATH_CURVATURE} 1/m (at this slope the rounding must be at \
                     least {})",
                    fmt_value(kappa),
                    m(2.0 * turn / MAX_PATH_CURVATURE)
                ),
            ));
        }
        // T is proportional to the rounding at a given turn (the blend scales
        // with it), so it is found once per metre of rounding, without building
        // a blend as long as any rounding asked for; and the longest rounding
        // that leaves `room` metres of straight between two corners follows.
        let ratio = corner_tangent(turn, 1.0)?;
        let tangent = ratio * rounding;
        let longest = |room: f64| (room - MIN_SEGMENT_LENGTH) / (2.0 * ratio);
        let first = start - tangent;
        if first < MIN_SEGMENT_LENGTH {
            return Err(Error::argument(
                "manoeuvre.start",
                m(start),
                &format!(
                    "leaves no straight before the first corner's blend, which begins {} \
                     before it (rounding = {}): start must be at least {}, or round less",
                    m(tangent),
                    m(rounding),
                    m(tangent + MIN_SEGMENT_LENGTH)
                ),
            ));
        }
        let ramp_straight = ramp - 2.0 * tangent;
        if ramp_straight < MIN_SEGMENT_LENGTH {
            return Err(Error::argument(
                "manoeuvre.rounding",
                m(rounding),
                &format!(
                    "is too long for a ramp of {} (width {} at slope {}): the blends at its \
                     two ends would overlap; at most {}",
                    m(ramp),
                    m(width),
                    fmt_value(slope),
                    m(longest(ramp))
                ),
            ));
        }
        let (straights, turns, end) = match lane_length {
            None => (vec![first, ramp_straight], vec![1.0, -1.0], start + run),
            Some(lane) => {
                if lane < 2.0 * run {
                    return Err(Error::argument(
                        "manoeuvre.lane_length",
                        m(lane),
                        &format!(
                            "is shorter than its two ramps, 2 width/slope = {}",
                            m(2.0 * run)
                        ),
                    ));
                }
                let flat = lane - 2.0 * run;
                if flat - 2.0 * tangent < MIN_SEGMENT_LENGTH {
                    return Err(Error::argument(
                        "manoeuvre.rounding",
                        m(rounding),
                        &format!(
                            "is too long for a lane of {} between its ramps (lane_length {}): \
                             the blends at its two ends would overlap; at most {}",
                            m(flat),
                            m(lane),
                            m(longest(flat))
                        ),
                    ));
                }
                (
                    vec![first, ramp_straight, flat - 2.0 * tangent, ramp_straight],
                    vec![1.0, -1.0, -1.0, 1.0],
                    start + lane,
                )
            }
        };
        // The last corner's blend ends T beyond it; the rider must be past it
        // before the run ends, speed x PATH_MARGIN_TIME before the path does.
        let margin = speed * PATH_MARGIN_TIME;
        let last = length - (end + tangent);
        if last < margin {
            return Err(Error::argument(
                "manoeuvre.length",
                m(length),
                &format!(
                    "is too short for the manoeuvre at {} m/s: its last blend ends at x = {}, \
                     and the path must run on speed x {PATH_MARGIN_TIME} s = {} beyond the \
                     run for the rider's preview (length at least {})",
                    fmt_value(speed),
                    m(end + tangent),
                    m(margin),
                    m(end + tangent + margin)
                ),
            ));
        }
        let mut segments = Vec::with_capacity(3 * turns.len() + 1);
        for (&straight, &corner) in straights.iter().zip(turns.iter()) {
            let k = sign * corner * kappa;
            segments.push(Segment::Straight { length: straight });
            segments.push(Segment::Clothoid {
                length: 0.5 * rounding,
                start_curvature: 0.0,
                end_curvature: k,
            });
            segments.push(Segment::Clothoid {
                length: 0.5 * rounding,
                start_curvature: k,
                end_curvature: 0.0,
            });
        }
        segments.push(Segment::Straight { length: last });
        let path = Path::from_segments(Pose::default(), &segments)?;
        let duration = (path.length() - margin) / speed;
        Ok(Built {
            path,
            duration,
            impulse: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::path::SectionKind;

    /// `lane_change.m`'s profile y(x), double when `lane` is given.
    fn profile(x: f64, start: f64, width: f64, slope: f64, lane: Option<f64>) -> f64 {
        let up = (slope * (x - start)).clamp(0.0, width);
        match lane {
            None => up,
            Some(l) => up.min((slope * (start + l - x)).clamp(0.0, width)),
        }
    }

    fn named(kind: Kind, pairs: &[(&str, f64)]) -> Result<Built> {
        let pairs: Vec<(String, f64)> = pairs.iter().map(|(k, v)| (k.to_string(), *v)).collect();
        build_named(kind, 5.0, &pairs)
    }

    #[test]
    fn the_defaults_are_humancontrols() {
        // generate_data.m: lane_change(35, 2, 0.2, 250, speed, 500, laneType, 60).
        let want = [
            ("direction", 1.0),
            ("lane_length", 60.0),
            ("length", 250.0),
            ("rounding", 5.0),
            ("slope", 0.2),
            ("start", 35.0),
            ("width", 2.0),
        ];
        assert_eq!(Kind::DoubleLaneChange.parameters(), &want);
        let single: Vec<_> = want.iter().filter(|(k, _)| *k != "lane_length").collect();
        assert_eq!(
            Kind::SingleLaneChange
                .parameters()
                .iter()
                .collect::<Vec<_>>(),
            single
        );
        for kind in [Kind::SingleLaneChange, Kind::DoubleLaneChange] {
            assert_eq!(Kind::from_name(kind.name()).ok(), Some(kind));
        }
    }

    #[test]
    fn the_straights_lie_on_lane_change_m_and_the_path_ends_at_length() {
        for (kind, lane) in [
            (Kind::SingleLaneChange, None),
            (Kind::DoubleLaneChange, Some(60.0)),
        ] {
            for sign in [1.0, -1.0] {
                let built = named(kind, &[("direction", sign)]).unwrap();
                let path = &built.path;
                let mut straights = 0;
                for section in path.sections() {
                    if section.kind != SectionKind::Straight {
                        continue;
                    }
                    straights += 1;
                    for t in [0.0, 0.25, 0.5, 0.75, 1.0] {
                        let pose = path.pose(section.start + t * section.length);
                        let y = sign * profile(pose.x, 35.0, 2.0, 0.2, lane);
                        assert!((pose.y - y).abs() < 1e-9, "{kind:?} {sign} {pose:?} {y}");
                    }
                }
                assert_eq!(straights, if lane.is_some() { 5 } else { 3 });
                let end = path.pose(path.length());
                assert!((end.x - 250.0).abs() < 1e-9, "{end:?}");
                let peak = path
                    .curvature_cells()
                    .map(|(_, _, k0, k1)| k0.abs().max(k1.abs()))
                    .fold(0.0, f64::max);
                assert!((peak - 2.0 * 0.2f64.atan() / 5.0).abs() < 1e-12);
                let margin = 5.0 * PATH_MARGIN_TIME;
                assert!((built.duration - (path.length() - margin) / 5.0).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn bad_lane_changes_are_refused_by_name() {
        let double = Kind::DoubleLaneChange;
        for (pairs, name) in [
            (vec![("width", 0.0)], "manoeuvre.width"),
            (vec![("slope", -0.2)], "manoeuvre.slope"),
            (vec![("start", f64::NAN)], "manoeuvre.start"),
            (vec![("rounding", 0.0)], "manoeuvre.rounding"),
            (vec![("length", -1.0)], "manoeuvre.length"),
            (vec![("lane_length", 0.0)], "manoeuvre.lane_length"),
            (vec![("direction", 0.5)], "manoeuvre.direction"),
            // The lane, 19 m, is shorter than its two 10 m ramps.
            (vec![("lane_length", 19.0)], "manoeuvre.lane_length"),
            // Blends of 12 m overlap on a ramp of 10.2 m.
            (vec![("rounding", 12.0)], "manoeuvre.rounding"),
            // A lane of 21 m with two 10 m ramps: 1 m between them.
            (vec![("lane_length", 21.0)], "manoeuvre.rounding"),
            (vec![("start", 2.0)], "manoeuvre.start"),
            (vec![("length", 120.0)], "manoeuvre.length"),
            // Peak curvature 2 atan(0.2) / 0.01 = 39 1/m.
            (vec![("rounding", 0.01)], "manoeuvre.rounding"),
        ] {
            let err = named(double, &pairs).err().map(|e| e.to_string());
            assert!(
                err.as_deref()
                    .is_some_and(|e| e.starts_with(&format!("{name} = "))),
                "{pairs:?}: {err:?}"
            );
        }
        // 95 + 2.51 + 5 m/s x 6 s = 127.5 m is the shortest path.
        assert!(named(double, &[("length", 127.6)]).is_ok());
        assert!(named(double, &[("length", 127.4)]).is_err());
    }
}
