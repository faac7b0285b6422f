//! Reference paths in the ground plane: chains of straight, clothoid and arc
//! segments, or smooth splines through waypoints; pose and curvature by arc
//! length, and the projection of a bicycle position onto the path.
//!
//! Conventions (docs/models.rst): ground axes X forward, Y to the right (z down), heading
//! ψ from X towards Y, positive to the right. Curvature κ = dψ/ds is positive for
//! a right-hand curve, so a left turn has κ < 0. The lateral deviation of a point
//! is positive when it lies to the right of the path.

use crate::error::fmt_value;
use crate::error::{Error, Result};
use crate::limits::{
    check_size, MAX_COORDINATE, MAX_PATH_CELLS, MAX_PATH_CURVATURE, MIN_SEGMENT_LENGTH,
};
use crate::numerics::{arc_offsets, sin_cos};

/// Longest piece of path integrated in one Gauss–Legendre cell [m]; the heading
/// changes by at most κ·0.25 m over a cell, so the 8-point rule is exact to
/// rounding for any curvature a bicycle can ride.
pub const MAX_CELL_LENGTH: f64 = 0.25;
/// Newton steps of the projection; it converges in 2–4 from a good hint.
const MAX_PROJECTION_STEPS: usize = 50;
/// Arc-length change that ends the projection [m].
const PROJECTION_TOLERANCE: f64 = 1e-12;
/// Newton steps up to this length [m] end the projection with a second-order
/// update of the pose instead of a new evaluation (its neglected terms, of
/// order κ δ², are below 1e-16 m for any curvature a bicycle rides).
const TAYLOR_STEP: f64 = 1e-7;

/// 8-point Gauss–Legendre nodes and weights on [0, 1].
const GAUSS_NODES: [f64; 8] = [
    0.019_855_071_751_231_856,
    0.101_666_761_293_186_63,
    0.237_233_795_041_835_5,
    0.408_282_678_752_175_1,
    0.591_717_321_247_825,
    0.762_766_204_958_164_5,
    0.898_333_238_706_813_4,
    0.980_144_928_248_768_1,
];
const GAUSS_WEIGHTS: [f64; 8] = [
    0.050_614_268_145_188_13,
    0.111_190_517_226_687_24,
    0.156_853_322_938_943_64,
    0.181_341_891_689_181,
    0.181_341_891_689_181,
    0.156_853_322_938_943_64,
    0.111_190_517_226_687_24,
    0.050_614_268_145_188_13,
];

/// One piece of a path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Segment {
    /// A straight line of `length` [m].
    Straight { length: f64 },
    /// A circular arc of `length` [m] and constant `curvature` [1/m] (κ > 0 turns right).
    Arc { length: f64, curvature: f64 },
    /// A clothoid of `length` [m] whose curvature changes linearly from
    /// `start_curvature` to `end_curvature` [1/m].
    Clothoid {
        length: f64,
        start_curvature: f64,
        end_curvature: f64,
    },
}

impl Segment {
    fn length(&self) -> f64 {
        match *self {
            Segment::Straight { length }
            | Segment::Arc { length, .. }
            | Segment::Clothoid { length, .. } => length,
        }
    }

    fn curvatures(&self) -> (f64, f64) {
        match *self {
            Segment::Straight { .. } => (0.0, 0.0),
            Segment::Arc { curvature, .. } => (curvature, curvature),
            Segment::Clothoid {
                start_curvature,
                end_curvature,
                ..
            } => (start_curvature, end_curvature),
        }
    }
}

/// What a stretch of path is: one of the [`Segment`] kinds it was built from,
/// or the spline of [`Path::from_waypoints`] as a whole.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SectionKind {
    /// A straight line.
    Straight,
    /// A clothoid (curvature linear in arc length).
    Clothoid,
    /// A circular arc.
    Arc,
    /// A spline through waypoints (its many short clothoids as one section).
    Spline,
}

impl SectionKind {
    /// The kind's name, as `bikerider.paths` spells it.
    pub fn name(&self) -> &'static str {
        match self {
            SectionKind::Straight => "straight",
            SectionKind::Clothoid => "clothoid",
            SectionKind::Arc => "arc",
            SectionKind::Spline => "spline",
        }
    }
}

/// A piece of a path as it was built: its kind, where it starts and how long
/// it is, in arc length [m]. Figures mark where the clothoid and the arc of a
/// manoeuvre begin from these.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// The kind of segment.
    pub kind: SectionKind,
    /// Arc length at its start [m].
    pub start: f64,
    /// Its length [m].
    pub length: f64,
}

/// A position and heading in the ground plane.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// X [m], forward.
    pub x: f64,
    /// Y [m], to the right.
    pub y: f64,
    /// Heading ψ [rad], positive to the right.
    pub heading: f64,
}

/// A stretch of path with linear curvature and its start pose.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Cell {
    s0: f64,
    length: f64,
    k0: f64,
    k1: f64,
    start: Pose,
    /// sin and cos of the start heading.
    sin0: f64,
    cos0: f64,
    /// dκ/ds over the cell.
    slope: f64,
}

impl Cell {
    fn new(s0: f64, length: f64, k0: f64, k1: f64, start: Pose) -> Self {
        let (sin0, cos0) = start.heading.sin_cos();
        Cell {
            s0,
            length,
            k0,
            k1,
            start,
            sin0,
            cos0,
            slope: (k1 - k0) / length,
        }
    }

    fn curvature(&self, sigma: f64) -> f64 {
        self.k0 + self.slope * sigma
    }

    /// Pose at `sigma` into the cell with the sine and cosine of its heading.
    /// The displacement is the start pose's rotation of the local one: for
    /// constant curvature (straights and arcs) in closed form, ∫(cos kσ, sin kσ)
    /// = (sin θ, sin²θ / (1 + cos θ)) / k with θ = kσ (no cancellation for
    /// small θ); on a clothoid, whose local heading is a quadratic in σ, by
    /// 8-point Gauss–Legendre.
    #[inline]
    fn pose_with_tangent(&self, sigma: f64) -> (Pose, f64, f64) {
        let (sin0, cos0) = (self.sin0, self.cos0);
        let local_heading = |t: f64| t * (self.k0 + 0.5 * self.slope * t);
        let (dx, dy) = if self.k0 == self.k1 {
            let theta = self.k0 * sigma;
            if theta == 0.0 {
                (sigma, 0.0)
            } else {
                let (along, across) = arc_offsets(theta);
                (sigma * along, sigma * across)
            }
        } else {
            let (mut dx, mut dy) = (0.0, 0.0);
            for (node, weight) in GAUSS_NODES.iter().zip(GAUSS_WEIGHTS.iter()) {
                let (sin, cos) = sin_cos(local_heading(node * sigma));
                dx += weight * cos;
                dy += weight * sin;
            }
            (sigma * dx, sigma * dy)
        };
        let turn = local_heading(sigma);
        let (sin_t, cos_t) = sin_cos(turn);
        let pose = Pose {
            x: self.start.x + cos0 * dx - sin0 * dy,
            y: self.start.y + sin0 * dx + cos0 * dy,
            heading: self.start.heading + turn,
        };
        (
            pose,
            sin0 * cos_t + cos0 * sin_t,
            cos0 * cos_t - sin0 * sin_t,
        )
    }

    fn pose(&self, sigma: f64) -> Pose {
        self.pose_with_tangent(sigma).0
    }
}

/// Where a point lies relative to the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Arc length of the foot point [m], clamped to [0, length].
    pub arc_length: f64,
    /// Signed lateral deviation e_y [m], positive right of the path.
    pub lateral_deviation: f64,
    /// Heading error e_ψ = ψ − ψ_path [rad], wrapped to (−π, π].
    pub heading_error: f64,
    /// The foot point on the path.
    pub reference: Pose,
    /// Path curvature at the foot point [1/m].
    pub curvature: f64,
}

/// A path: a start pose and a curvature profile κ(s) that is linear on each
/// cell, from segments or from a waypoint spline.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    cells: Vec<Cell>,
    length: f64,
    /// The segments it was built from, zero-length ones dropped.
    sections: Vec<Section>,
}

/// A segment length: finite, and 0 (the segment is dropped) or at least
/// [`MIN_SEGMENT_LENGTH`] (a denormal clothoid made NaN path points).
pub fn check_length(name: &str, value: f64) -> Result<()> {
    if !(value.is_finite() && (value == 0.0 || value >= MIN_SEGMENT_LENGTH)) {
        return Err(Error::argument(
            name,
            format!("{} m", fmt_value(value)),
            &format!("must be 0 or a finite length of at least {MIN_SEGMENT_LENGTH} m"),
        ));
    }
    Ok(())
}

fn check_curvature(name: &str, value: f64) -> Result<()> {
    if !(value.is_finite() && value.abs() <= MAX_PATH_CURVATURE) {
        return Err(Error::argument(
            name,
            format!("{} 1/m", fmt_value(value)),
            &format!(
                "must be finite with |curvature| <= {MAX_PATH_CURVATURE} 1/m \
                 (a radius of at least {} m)",
                1.0 / MAX_PATH_CURVATURE
            ),
        ));
    }
    Ok(())
}

fn check_coordinate(name: &str, value: f64) -> Result<()> {
    if !(value.is_finite() && value.abs() <= MAX_COORDINATE) {
        return Err(Error::argument(
            name,
            fmt_value(value),
            &format!("must be finite with |value| <= {MAX_COORDINATE:e} m"),
        ));
    }
    Ok(())
}

/// The number of cells of a path, checked against [`MAX_PATH_CELLS`] before
/// any is allocated.
fn check_cells(cells: f64, length: f64) -> Result<usize> {
    check_size(
        "path cells",
        cells,
        MAX_PATH_CELLS,
        &format!(
            "a path of {} m needs one cell per {MAX_CELL_LENGTH} m; shorten the path \
             (at most {} m)",
            fmt_value(length),
            MAX_PATH_CELLS as f64 * MAX_CELL_LENGTH
        ),
    )
}

/// Wraps an angle to (−π, π].
pub fn wrap_angle(angle: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if angle > -PI && angle <= PI {
        return angle;
    }
    let wrapped = angle - TAU * (angle / TAU).round();
    if wrapped <= -PI {
        wrapped + TAU
    } else {
        wrapped
    }
}

impl Path {
    /// A path from `start` through `segments` in order; zero-length segments are
    /// dropped. Fails if a length is negative or not finite, a curvature beyond
    /// [`MAX_PATH_CURVATURE`], a start coordinate beyond [`MAX_COORDINATE`], the
    /// path needs more than [`MAX_PATH_CELLS`] cells, or it has zero length.
    pub fn from_segments(start: Pose, segments: &[Segment]) -> Result<Self> {
        check_coordinate("start x", start.x)?;
        check_coordinate("start y", start.y)?;
        if !(start.heading.is_finite() && start.heading.abs() <= 1e6) {
            return Err(Error::argument(
                "start heading",
                fmt_value(start.heading),
                "must be finite with |heading| <= 1e6 rad",
            ));
        }
        let mut total_cells = 0.0;
        let mut total_length = 0.0;
        for segment in segments {
            let length = segment.length();
            check_length("segment length", length)?;
            let (k0, k1) = segment.curvatures();
            check_curvature("segment curvature", k0)?;
            check_curvature("segment curvature", k1)?;
            total_length += length;
            total_cells += (length / MAX_CELL_LENGTH).ceil();
        }
        let mut cells = Vec::with_capacity(check_cells(total_cells, total_length)?);
        let mut sections = Vec::with_capacity(segments.len());
        let mut pose = start;
        let mut s0 = 0.0;
        for segment in segments {
            let length = segment.length();
            let (k0, k1) = segment.curvatures();
            if length == 0.0 {
                continue;
            }
            let kind = match segment {
                Segment::Straight { .. } => SectionKind::Straight,
                Segment::Clothoid { .. } => SectionKind::Clothoid,
                Segment::Arc { .. } => SectionKind::Arc,
            };
            let first = s0;
            let pieces = (length / MAX_CELL_LENGTH).ceil().max(1.0) as usize;
            let piece = length / pieces as f64;
            for i in 0..pieces {
                let a = k0 + (k1 - k0) * (i as f64) / pieces as f64;
                let b = k0 + (k1 - k0) * ((i + 1) as f64) / pieces as f64;
                let cell = Cell::new(s0, piece, a, b, pose);
                pose = cell.pose(piece);
                cells.push(cell);
                s0 += piece;
            }
            // The section spans its cells exactly, so that its end is the next
            // one's start (the cell lengths' rounding included).
            sections.push(Section {
                kind,
                start: first,
                length: s0 - first,
            });
        }
        if cells.is_empty() {
            return Err(Error::argument("path length", 0.0, "must be positive"));
        }
        Ok(Path {
            cells,
            length: s0,
            sections,
        })
    }

    /// A smooth path through `waypoints` (X, Y) [m]: a natural cubic spline in
    /// chord length defines the curvature profile, sampled about every
    /// `spacing` metres of arc; the path is the chain of clothoids between those
    /// samples from the first waypoint at the spline's initial heading, so it is
    /// exactly consistent with its curvature and follows the spline to within
    /// millimetres for smooth waypoints.
    pub fn from_waypoints(waypoints: &[(f64, f64)], spacing: f64) -> Result<Self> {
        if waypoints.len() < 2 {
            return Err(Error::argument(
                "number of waypoints",
                waypoints.len(),
                "must be at least 2",
            ));
        }
        // Waypoints and samples at least twice the shortest segment apart keep
        // every sampled piece of the spline at least MIN_SEGMENT_LENGTH long (a
        // chord c >= spacing is cut into ceil(c / spacing) pieces, each longer
        // than spacing / 2).
        let closest = 2.0 * MIN_SEGMENT_LENGTH;
        if !(spacing.is_finite() && spacing >= closest) {
            return Err(Error::argument(
                "waypoint spacing",
                format!("{} m", fmt_value(spacing)),
                &format!("must be finite and at least {closest} m"),
            ));
        }
        check_size(
            "number of waypoints",
            waypoints.len() as f64,
            MAX_PATH_CELLS,
            "pass fewer waypoints",
        )?;
        for &(x, y) in waypoints {
            if !(x.is_finite()
                && y.is_finite()
                && x.abs() <= MAX_COORDINATE
                && y.abs() <= MAX_COORDINATE)
            {
                return Err(Error::argument(
                    "waypoint",
                    format!("({}, {})", fmt_value(x), fmt_value(y)),
                    &format!("must be finite with coordinates of at most {MAX_COORDINATE:e} m"),
                ));
            }
        }
        let mut t = vec![0.0];
        let mut samples = 0.0;
        for w in waypoints.windows(2) {
            let (a, b) = (w[0], w[1]);
            let chord = (b.0 - a.0).hypot(b.1 - a.1);
            samples += (chord / spacing).ceil().max(1.0);
            if chord.is_nan() || chord < closest {
                return Err(Error::argument(
                    "waypoint",
                    format!("({}, {})", fmt_value(b.0), fmt_value(b.1)),
                    &format!("repeats the previous waypoint (closer than {closest} m to it)"),
                ));
            }
            t.push(t[t.len() - 1] + chord);
        }
        // One clothoid per sample: refuse before the samples are allocated.
        let total = t[t.len() - 1];
        check_size(
            "waypoint spline samples",
            samples,
            MAX_PATH_CELLS,
            &format!(
                "{} m of waypoints sampled every {} m; raise the spacing or shorten the path",
                fmt_value(total),
                fmt_value(spacing)
            ),
        )?;
        let xs: Vec<f64> = waypoints.iter().map(|p| p.0).collect();
        let ys: Vec<f64> = waypoints.iter().map(|p| p.1).collect();
        let sx = CubicSpline::natural(&t, &xs);
        let sy = CubicSpline::natural(&t, &ys);
        // Curvature and arc length at sample points of each spline interval.
        let mut arc = vec![0.0];
        let mut kappa = vec![spline_curvature(&sx, &sy, 0.0)];
        for i in 0..t.len() - 1 {
            let (ta, tb) = (t[i], t[i + 1]);
            let n = ((tb - ta) / spacing).ceil().max(1.0) as usize;
            for j in 0..n {
                let a = ta + (tb - ta) * j as f64 / n as f64;
                let b = ta + (tb - ta) * (j + 1) as f64 / n as f64;
                let mut ds = 0.0;
                for (node, weight) in GAUSS_NODES.iter().zip(GAUSS_WEIGHTS.iter()) {
                    let tt = a + node * (b - a);
                    ds += weight * sx.derivative(tt).hypot(sy.derivative(tt));
                }
                arc.push(arc[arc.len() - 1] + ds * (b - a));
                kappa.push(spline_curvature(&sx, &sy, b));
            }
        }
        if let Some(i) = kappa
            .iter()
            .position(|k| !(k.is_finite() && k.abs() <= MAX_PATH_CURVATURE))
        {
            return Err(Error::argument(
                "waypoint spline curvature",
                format!(
                    "{} 1/m at arc length {} m",
                    fmt_value(kappa[i]),
                    fmt_value(arc[i])
                ),
                &format!(
                    "exceeds {MAX_PATH_CURVATURE} 1/m (a radius below {} m); \
                     space the waypoints more evenly or smooth the corner",
                    1.0 / MAX_PATH_CURVATURE
                ),
            ));
        }
        let segments: Vec<Segment> = (0..arc.len() - 1)
            .map(|i| Segment::Clothoid {
                length: arc[i + 1] - arc[i],
                start_curvature: kappa[i],
                end_curvature: kappa[i + 1],
            })
            .collect();
        let start = Pose {
            x: xs[0],
            y: ys[0],
            heading: sy.derivative(0.0).atan2(sx.derivative(0.0)),
        };
        let mut path = Self::from_segments(start, &segments)?;
        path.sections = vec![Section {
            kind: SectionKind::Spline,
            start: 0.0,
            length: path.length,
        }];
        Ok(path)
    }

    /// The curve-entering manoeuvre of Edelmann et al. (2015), docs/rider.rst:
    /// `straight` metres straight, a clothoid of `clothoid` metres into an arc
    /// of `radius` and `arc_length`;
    /// `turn_right` selects the direction (κ = +1/R right, −1/R left).
    pub fn curve_entry(
        straight: f64,
        clothoid: f64,
        radius: f64,
        turn_right: bool,
        arc_length: f64,
    ) -> Result<Self> {
        if !(radius.is_finite() && radius > 0.0) {
            return Err(Error::argument(
                "radius",
                fmt_value(radius),
                "must be positive and finite",
            ));
        }
        let curvature = if turn_right { 1.0 } else { -1.0 } / radius;
        Self::from_segments(
            Pose::default(),
            &[
                Segment::Straight { length: straight },
                Segment::Clothoid {
                    length: clothoid,
                    start_curvature: 0.0,
                    end_curvature: curvature,
                },
                Segment::Arc {
                    length: arc_length,
                    curvature,
                },
            ],
        )
    }

    /// Total arc length [m].
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The pieces the path was built from, in order (one spline section for a
    /// path through waypoints); they tile [0, length].
    pub fn sections(&self) -> &[Section] {
        &self.sections
    }

    /// The start pose.
    pub fn start(&self) -> Pose {
        self.cells[0].start
    }

    fn cell_at(&self, s: f64) -> (&Cell, f64) {
        let mut index = 0;
        self.cell_near(s, &mut index)
    }

    /// The cell holding arc length s (clamped to the path) and the distance into
    /// it; `index` is a guess on entry (the cell of a nearby s) and the cell's
    /// index on return, so that a walk along the path finds each cell in O(1).
    #[inline]
    fn cell_near(&self, s: f64, index: &mut usize) -> (&Cell, f64) {
        let s = s.clamp(0.0, self.length);
        let last = self.cells.len() - 1;
        let mut i = (*index).min(last);
        // A few cells either way by walking, anything further by bisection.
        let mut walked = 0;
        loop {
            if self.cells[i].s0 > s && i > 0 {
                i -= 1;
            } else if i < last && self.cells[i + 1].s0 <= s {
                i += 1;
            } else {
                break;
            }
            walked += 1;
            if walked > 4 {
                i = self
                    .cells
                    .partition_point(|c| c.s0 <= s)
                    .saturating_sub(1)
                    .min(last);
                break;
            }
        }
        *index = i;
        let cell = &self.cells[i];
        (cell, (s - cell.s0).clamp(0.0, cell.length))
    }

    /// The cells of linear curvature the path is made of, in order:
    /// (start arc length, length, start curvature, end curvature).
    pub fn curvature_cells(&self) -> impl Iterator<Item = (f64, f64, f64, f64)> + '_ {
        self.cells.iter().map(|c| (c.s0, c.length, c.k0, c.k1))
    }

    /// Curvature κ(s) [1/m]; s is clamped to the path, so κ ahead of the end is
    /// the final curvature.
    pub fn curvature(&self, s: f64) -> f64 {
        let (cell, sigma) = self.cell_at(s);
        cell.curvature(sigma)
    }

    /// Pose at arc length s, clamped to the path.
    pub fn pose(&self, s: f64) -> Pose {
        let (cell, sigma) = self.cell_at(s);
        cell.pose(sigma)
    }

    /// Projects the point (x, y) with heading `heading` onto the path: Newton's
    /// method on (P − c(s))·t(s) = 0 from the arc length `hint` (so that a path
    /// that crosses itself is followed locally), with the foot point clamped to
    /// the path ends.
    pub fn project(&self, x: f64, y: f64, heading: f64, hint: f64) -> Projection {
        let mut cell = 0;
        self.project_near(x, y, heading, hint, &mut cell)
    }

    /// [`Path::project`] with a guess `cell` of the cell index near `hint`,
    /// updated to the foot point's cell: a walk along the path projects in O(1).
    pub fn project_near(
        &self,
        x: f64,
        y: f64,
        heading: f64,
        hint: f64,
        cell: &mut usize,
    ) -> Projection {
        let mut s = if hint.is_finite() {
            hint.clamp(0.0, self.length)
        } else {
            0.0
        };
        let (mut pose, mut sin, mut cos, mut kappa) = self.pose_with_tangent(s, cell);
        for _ in 0..MAX_PROJECTION_STEPS {
            let (dx, dy) = (x - pose.x, y - pose.y);
            let along = dx * cos + dy * sin;
            let across = -dx * sin + dy * cos;
            let denominator = 1.0 - kappa * across;
            // Near the centre of curvature Newton's slope vanishes; a plain step
            // along the tangent still makes progress.
            let step = if denominator > 0.1 {
                along / denominator
            } else {
                along
            };
            let next = (s + step).clamp(0.0, self.length);
            let moved = next - s;
            let cell_end = {
                let c = &self.cells[*cell];
                c.s0 + c.length
            };
            if moved.abs() <= TAYLOR_STEP && next < cell_end && next >= self.cells[*cell].s0 {
                // A step this short within the cell: the pose follows from the
                // current one to second order, whose terms (κ δ² and (κ δ)²)
                // are below rounding; the next Newton step would be as small.
                let turn = kappa * moved;
                pose = Pose {
                    x: pose.x + moved * (cos - 0.5 * turn * sin),
                    y: pose.y + moved * (sin + 0.5 * turn * cos),
                    heading: pose.heading + turn,
                };
                (sin, cos) = (sin + turn * cos, cos - turn * sin);
                kappa += self.cells[*cell].slope * moved;
                s = next;
                break;
            }
            s = next;
            (pose, sin, cos, kappa) = self.pose_with_tangent(s, cell);
            if moved.abs() <= PROJECTION_TOLERANCE {
                break;
            }
        }
        Projection {
            arc_length: s,
            lateral_deviation: -(x - pose.x) * sin + (y - pose.y) * cos,
            heading_error: wrap_angle(heading - pose.heading),
            reference: pose,
            curvature: kappa,
        }
    }

    /// The lateral deviation of [`Path::project_near`] alone, for a point whose
    /// foot lies in the cell `cell` or one of its neighbours.
    ///
    /// On a cell of constant curvature κ (a straight or an arc) it is closed
    /// form. With q = P − c₀ the offset from the cell's start and
    /// e₀ = −q_x sin ψ₀ + q_y cos ψ₀ the deviation from its start tangent, the
    /// distance d of P from the arc's centre gives |κ| d = √(1 − 2κe₀ + κ²|q|²)
    /// and the deviation 1/κ − sgn(κ) d rearranges to
    /// e = (2e₀ − κ|q|²) / (1 + |κ| d), which has no cancellation for any κ
    /// (κ = 0 gives the straight line's e₀). The foot lies in the cell when P
    /// is ahead of the normal at its start and behind the normal at its end
    /// (the normals of an arc meet at its centre, so this is the arc's sector).
    /// Elsewhere (a clothoid cell, the path's last cell, a point whose foot is
    /// further away) it falls back to Newton's projection from `hint`. The two
    /// agree to rounding.
    pub fn lateral_deviation_near(
        &self,
        x: f64,
        y: f64,
        heading: f64,
        hint: f64,
        cell: &mut usize,
    ) -> f64 {
        let last = self.cells.len() - 1;
        let mut i = (*cell).min(last);
        // This cell, then the neighbour the point has moved towards.
        for _ in 0..2 {
            let c = &self.cells[i];
            if c.k0 != c.k1 || i == last {
                break;
            }
            let (qx, qy) = (x - c.start.x, y - c.start.y);
            if qx * c.cos0 + qy * c.sin0 < 0.0 {
                if i == 0 {
                    break;
                }
                i -= 1;
                continue;
            }
            let n = &self.cells[i + 1];
            if (x - n.start.x) * n.cos0 + (y - n.start.y) * n.sin0 > 0.0 {
                i += 1;
                continue;
            }
            *cell = i;
            let e0 = -qx * c.sin0 + qy * c.cos0;
            if c.k0 == 0.0 {
                return e0;
            }
            let (k, q2) = (c.k0, qx * qx + qy * qy);
            let kd = (1.0 - 2.0 * k * e0 + k * k * q2).max(0.0).sqrt();
            return (2.0 * e0 - k * q2) / (1.0 + kd);
        }
        self.project_near(x, y, heading, hint, cell)
            .lateral_deviation
    }

    /// Pose, sine and cosine of its heading, and curvature at arc length s.
    #[inline]
    fn pose_with_tangent(&self, s: f64, index: &mut usize) -> (Pose, f64, f64, f64) {
        let (cell, sigma) = self.cell_near(s, index);
        let (pose, sin, cos) = cell.pose_with_tangent(sigma);
        (pose, sin, cos, cell.curvature(sigma))
    }
}

/// A natural cubic spline y(t) through knots (t_i, y_i).
struct CubicSpline {
    t: Vec<f64>,
    y: Vec<f64>,
    /// Second derivatives at the knots.
    m: Vec<f64>,
}

impl CubicSpline {
    fn natural(t: &[f64], y: &[f64]) -> Self {
        let n = t.len();
        let mut m = vec![0.0; n];
        if n > 2 {
            // Tridiagonal system for the interior second derivatives (Thomas algorithm).
            let h: Vec<f64> = (0..n - 1).map(|i| t[i + 1] - t[i]).collect();
            let mut diag = vec![0.0; n];
            let mut rhs = vec![0.0; n];
            for i in 1..n - 1 {
                diag[i] = 2.0 * (h[i - 1] + h[i]);
                rhs[i] = 6.0 * ((y[i + 1] - y[i]) / h[i] - (y[i] - y[i - 1]) / h[i - 1]);
            }
            for i in 2..n - 1 {
                let w = h[i - 1] / diag[i - 1];
                diag[i] -= w * h[i - 1];
                rhs[i] -= w * rhs[i - 1];
            }
            for i in (1..n - 1).rev() {
                let upper = if i + 1 < n - 1 { h[i] * m[i + 1] } else { 0.0 };
                m[i] = (rhs[i] - upper) / diag[i];
            }
        }
        CubicSpline {
            t: t.to_vec(),
            y: y.to_vec(),
            m,
        }
    }

    fn interval(&self, t: f64) -> usize {
        self.t
            .partition_point(|&k| k <= t)
            .saturating_sub(1)
            .min(self.t.len() - 2)
    }

    fn derivative(&self, t: f64) -> f64 {
        let i = self.interval(t);
        let h = self.t[i + 1] - self.t[i];
        let (a, b) = (self.t[i + 1] - t, t - self.t[i]);
        (self.y[i + 1] - self.y[i]) / h - self.m[i] * a * a / (2.0 * h)
            + self.m[i + 1] * b * b / (2.0 * h)
            - (self.m[i + 1] - self.m[i]) * h / 6.0
    }

    fn second_derivative(&self, t: f64) -> f64 {
        let i = self.interval(t);
        let h = self.t[i + 1] - self.t[i];
        (self.m[i] * (self.t[i + 1] - t) + self.m[i + 1] * (t - self.t[i])) / h
    }
}

/// Signed curvature of the plane curve (x(t), y(t)), positive turning right
/// (from X towards Y).
fn spline_curvature(sx: &CubicSpline, sy: &CubicSpline, t: f64) -> f64 {
    let (dx, dy) = (sx.derivative(t), sy.derivative(t));
    let (ddx, ddy) = (sx.second_derivative(t), sy.second_derivative(t));
    (dx * ddy - dy * ddx) / (dx * dx + dy * dy).powf(1.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arc_is_a_circle() {
        let radius = 15.0;
        let path = Path::curve_entry(0.0, 0.0, radius, true, 10.0).expect("path");
        for s in [0.0, 3.0, 7.5, 10.0] {
            let p = path.pose(s);
            // Right turn from the origin heading +X: centre at (0, R).
            let r = p.x.hypot(p.y - radius);
            assert!((r - radius).abs() < 1e-12, "{r}");
            assert!((p.heading - s / radius).abs() < 1e-14);
        }
    }

    #[test]
    fn clothoid_heading_is_quadratic() {
        let path = Path::from_segments(
            Pose::default(),
            &[Segment::Clothoid {
                length: 10.0,
                start_curvature: 0.0,
                end_curvature: -0.1,
            }],
        )
        .expect("path");
        let p = path.pose(10.0);
        assert!((p.heading - (-0.1 * 10.0 / 2.0)).abs() < 1e-14);
        assert!((path.curvature(5.0) + 0.05).abs() < 1e-15);
    }

    #[test]
    fn projection_recovers_offsets() {
        let path = Path::curve_entry(20.0, 10.0, 15.0, false, 30.0).expect("path");
        for s in [5.0, 25.0, 40.0] {
            let p = path.pose(s);
            let offset = 0.3;
            let (x, y) = (
                p.x - offset * p.heading.sin(),
                p.y + offset * p.heading.cos(),
            );
            let proj = path.project(x, y, p.heading + 0.01, s + 1.0);
            assert!(
                (proj.arc_length - s).abs() < 1e-9,
                "{} vs {s}",
                proj.arc_length
            );
            assert!((proj.lateral_deviation - offset).abs() < 1e-12);
            assert!((proj.heading_error - 0.01).abs() < 1e-12);
        }
    }

    #[test]
    fn waypoints_on_a_line_give_a_straight_path() {
        let path =
            Path::from_waypoints(&[(0.0, 0.0), (5.0, 5.0), (10.0, 10.0)], 0.5).expect("path");
        assert!((path.length() - 200f64.sqrt()).abs() < 1e-9);
        let end = path.pose(path.length());
        assert!((end.x - 10.0).abs() < 1e-9 && (end.y - 10.0).abs() < 1e-9);
    }

    #[test]
    fn spline_path_passes_near_its_waypoints() {
        let points: Vec<(f64, f64)> = (0..=10)
            .map(|i| {
                let x = 3.0 * i as f64;
                (x, 2.0 * (x / 10.0).sin())
            })
            .collect();
        let path = Path::from_waypoints(&points, 0.1).expect("path");
        let mut hint = 0.0;
        for &(x, y) in &points {
            let proj = path.project(x, y, 0.0, hint);
            hint = proj.arc_length;
            let p = proj.reference;
            assert!((p.x - x).hypot(p.y - y) < 5e-3, "{x} {y}: {p:?}");
        }
    }

    #[test]
    fn bad_segments_are_rejected() {
        assert!(
            Path::from_segments(Pose::default(), &[Segment::Straight { length: -1.0 }]).is_err()
        );
        assert!(Path::from_segments(Pose::default(), &[]).is_err());
        assert!(Path::curve_entry(20.0, 10.0, 0.0, true, 10.0).is_err());
        assert!(Path::from_waypoints(&[(0.0, 0.0)], 0.5).is_err());
    }

    #[test]
    fn oversized_and_overcurved_paths_are_refused_before_allocating() {
        let long = Path::from_segments(Pose::default(), &[Segment::Straight { length: 1e8 }])
            .expect_err("too long")
            .to_string();
        assert!(
            long.contains("path cells") && long.contains("1000000"),
            "{long}"
        );
        let sharp = Path::from_segments(
            Pose::default(),
            &[Segment::Arc {
                length: 10.0,
                curvature: 1e308,
            }],
        )
        .expect_err("too sharp")
        .to_string();
        assert!(sharp.contains("1e+308"), "{sharp}");
        let dense = Path::from_waypoints(&[(0.0, 0.0), (10.0, 0.0), (20.0, 1.0)], 1e-6)
            .expect_err("too dense")
            .to_string();
        assert!(dense.contains("spacing"), "{dense}");
        let far = Path::from_waypoints(&[(0.0, 0.0), (1e300, 0.0), (0.0, 1e300)], 0.25)
            .expect_err("too far")
            .to_string();
        assert!(far.contains("1e+300"), "{far}");
        // Within the budget the longest path builds.
        let length = MAX_PATH_CELLS as f64 * MAX_CELL_LENGTH;
        let path = Path::from_segments(Pose::default(), &[Segment::Straight { length }]);
        assert!(path.is_ok());
    }

    #[test]
    fn closed_form_lateral_deviation_equals_the_projection() {
        // Straights, arcs from nearly straight (κ = 1e-9, where 1/κ − d would
        // cancel) to tight, and a clothoid (the Newton fallback); points up to
        // 2 m either side, anywhere along, with a cell guess at most one cell off.
        let mut rng = crate::rng::Rng::new(11);
        for curvature in [1e-9, -0.0667, 0.5, -1.0 / 15.0] {
            let path = Path::from_segments(
                Pose {
                    x: 3.0,
                    y: -40.0,
                    heading: 2.5,
                },
                &[
                    Segment::Straight { length: 5.0 },
                    Segment::Clothoid {
                        length: 2.0,
                        start_curvature: 0.0,
                        end_curvature: curvature,
                    },
                    Segment::Arc {
                        length: 4.0,
                        curvature,
                    },
                    Segment::Straight { length: 3.0 },
                ],
            )
            .expect("path");
            let mut closed_form = 0;
            for _ in 0..400 {
                let s = 0.2 + (path.length() - 0.4) * rng.next_open_unit();
                let offset = 4.0 * rng.next_open_unit() - 2.0;
                let foot = path.pose(s);
                let (sin, cos) = foot.heading.sin_cos();
                let (x, y) = (foot.x - offset * sin, foot.y + offset * cos);
                let mut cell = 0;
                let want = path.project_near(x, y, 0.0, s, &mut cell);
                let tangent = (want.arc_length - s).abs();
                assert!(tangent < 1e-9 && (want.lateral_deviation - offset).abs() < 1e-9);
                for guess in [cell.saturating_sub(1), cell, cell + 1] {
                    let mut c = guess.min(path.cells.len() - 1);
                    let got = path.lateral_deviation_near(x, y, 0.0, s, &mut c);
                    // Both are exact to rounding of coordinates of order 50 m.
                    assert!(
                        (got - want.lateral_deviation).abs() < 1e-13,
                        "κ {curvature}, s {s}, e {offset}: {got} vs {}",
                        want.lateral_deviation
                    );
                    let constant = path.cells[c].k0 == path.cells[c].k1;
                    closed_form += usize::from(constant && c + 1 < path.cells.len());
                }
            }
            // Most points lie on the straights and the arc: the closed form ran.
            assert!(closed_form > 600, "{closed_form}");
            // Behind the start and beyond the end the foot point is the end
            // point (s clamped), as for the projection, from any guess.
            let (start, end) = (path.pose(0.0), path.pose(path.length()));
            for (pose, along, hint) in [(start, -0.7, 0.0), (end, 0.7, path.length())] {
                let (sin, cos) = pose.heading.sin_cos();
                for offset in [-1.0, 0.0, 1.5] {
                    let (x, y) = (
                        pose.x + along * cos - offset * sin,
                        pose.y + along * sin + offset * cos,
                    );
                    let want = path.project(x, y, 0.0, hint).lateral_deviation;
                    assert!((want - offset).abs() < 1e-12, "{want} vs {offset}");
                    for guess in [0, 1, path.cells.len() - 2, path.cells.len() - 1] {
                        let mut c = guess;
                        let got = path.lateral_deviation_near(x, y, 0.0, hint, &mut c);
                        assert!((got - want).abs() < 1e-12, "guess {guess}: {got} vs {want}");
                    }
                }
            }
        }
    }

    #[test]
    fn wrap_angle_range() {
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-15);
        // The interval is half-open: -pi maps to pi, pi stays.
        use std::f64::consts::{PI, TAU};
        assert_eq!(wrap_angle(-PI), PI);
        assert_eq!(wrap_angle(PI), PI);
        // Any angle lands in (-pi, pi], a whole number of turns away.
        for angle in [
            7.0,
            -7.0,
            -4.0,
            4.0,
            100.5,
            -100.5,
            1e6,
            -1e6,
            -PI - 1e-9,
            PI + 1e-9,
        ] {
            let w = wrap_angle(angle);
            assert!(w > -PI && w <= PI, "{angle} -> {w}");
            let turns = (angle - w) / TAU;
            assert!((turns - turns.round()).abs() < 1e-9, "{angle} -> {w}");
            assert!(turns.round() != 0.0, "{angle} -> {w}");
        }
    }

    // Tests added for the cargo-mutants run (issue 12).

    #[test]
    fn two_waypoints_make_a_straight_path() {
        // The fewest waypoints accepted: the spline through two points is their
        // chord, 5 m long, heading atan2(3, 4), no curvature.
        let path = Path::from_waypoints(&[(1.0, 2.0), (5.0, 5.0)], 0.5).expect("two points");
        assert!((path.length() - 5.0).abs() < 1e-9, "{}", path.length());
        let end = path.pose(path.length());
        assert!(
            (end.x - 5.0).abs() < 1e-9 && (end.y - 5.0).abs() < 1e-9,
            "{end:?}"
        );
        assert!((end.heading - 3f64.atan2(4.0)).abs() < 1e-12);
        assert!(path.curvature(2.5).abs() < 1e-12);
        assert!(Path::from_waypoints(&[(1.0, 2.0)], 0.5).is_err());
    }

    #[test]
    fn the_natural_spline_is_smooth_through_its_knots() {
        // What defines it, checked from outside the tridiagonal solve: it
        // interpolates, its slope is continuous at every interior knot (left and
        // right limits), and its second derivative vanishes at both ends.
        // Unequal spacing, so that h[i] and h[i - 1] differ.
        let t = [0.0, 1.0, 3.0, 4.0, 4.5, 6.0];
        let y = [0.0, 2.0, 1.0, 3.0, 2.0, 2.5];
        let spline = CubicSpline::natural(&t, &y);
        let value = |x: f64| {
            // Integrate the slope from the left knot (Simpson, exact for a quadratic).
            let i = spline.interval(x);
            let mid = 0.5 * (t[i] + x);
            y[i] + (x - t[i]) / 6.0
                * (spline.derivative(t[i]) + 4.0 * spline.derivative(mid) + spline.derivative(x))
        };
        for k in 1..t.len() - 1 {
            let eps = 1e-9;
            let (left, right) = (spline.derivative(t[k] - eps), spline.derivative(t[k] + eps));
            assert!((left - right).abs() < 1e-6, "knot {k}: {left} vs {right}");
            // Reaching the knot from the interval on its left gives its value.
            assert!((value(t[k] - 1e-12) - y[k]).abs() < 1e-9, "knot {k}");
        }
        assert!((value(t[5]) - y[5]).abs() < 1e-9);
        assert!(spline.second_derivative(t[0]).abs() < 1e-12);
        assert!(spline.second_derivative(t[5]).abs() < 1e-12);
    }

    #[test]
    fn a_projection_onto_a_clothoid_reports_the_curvature_at_its_foot_point() {
        // Points 0.3 m beside the clothoid of a curve entry (curvature growing
        // linearly in s), projected from a hint at (or within 1e-8 m of) the
        // foot point, where Newton ends with its short Taylor step: the
        // curvature, lateral deviation and foot point are those of the path at
        // the returned arc length.
        let path = Path::curve_entry(20.0, 10.0, 15.0, false, 60.0).expect("path");
        for s in [21.0, 24.5, 29.0] {
            let foot = path.pose(s);
            let (sin, cos) = foot.heading.sin_cos();
            let (x, y) = (foot.x - 0.3 * sin, foot.y + 0.3 * cos);
            for hint in [s, s + 1e-8] {
                let p = path.project(x, y, foot.heading, hint);
                assert!((p.arc_length - s).abs() < 1e-9, "{s}: {}", p.arc_length);
                assert!(
                    (p.curvature - path.curvature(p.arc_length)).abs() < 1e-12,
                    "{s}"
                );
                assert!(path.curvature(s).abs() > 1e-3, "on the clothoid");
                assert!(
                    (p.lateral_deviation - 0.3).abs() < 1e-9,
                    "{s}: {}",
                    p.lateral_deviation
                );
                assert!(p.heading_error.abs() < 1e-9, "{s}");
            }
        }
    }

    #[test]
    fn a_clothoid_chain_follows_its_fresnel_integrals() {
        // A clothoid from 0.02 to -0.1 1/m over 25 m (100 cells), from a start
        // pose off the origin: x(s) = x0 + integral of cos(theta), y likewise
        // with sin, theta(s) = h0 + k0 s + (k1 - k0) s^2 / (2 L). The reference
        // is Simpson's rule on 20,000 intervals (error ~1e-15 m here).
        let (x0, y0, h0) = (1.0, -2.0, 0.3);
        let (length, k0, k1) = (25.0, 0.02, -0.1);
        let path = Path::from_segments(
            Pose {
                x: x0,
                y: y0,
                heading: h0,
            },
            &[Segment::Clothoid {
                length,
                start_curvature: k0,
                end_curvature: k1,
            }],
        )
        .expect("path");
        let theta = |s: f64| h0 + k0 * s + (k1 - k0) * s * s / (2.0 * length);
        for s in [0.0, 0.1, 3.3, 12.5, 25.0] {
            let n = 20_000;
            let h = s / n as f64;
            let (mut x, mut y) = (0.0, 0.0);
            for i in 0..=n {
                let w = if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                let (sin, cos) = theta(i as f64 * h).sin_cos();
                x += w * cos;
                y += w * sin;
            }
            let (x, y) = (x0 + x * h / 3.0, y0 + y * h / 3.0);
            let p = path.pose(s);
            assert!((p.x - x).hypot(p.y - y) < 1e-9, "{s}: {p:?} vs ({x}, {y})");
            assert!((p.heading - theta(s)).abs() < 1e-12, "{s}");
        }
    }

    #[test]
    fn bad_lengths_and_coordinates_are_named() {
        let message = |start: Pose, segments: &[Segment]| {
            Path::from_segments(start, segments)
                .expect_err("invalid")
                .to_string()
        };
        // A bad segment after a good one, so that the path's total stays
        // positive and only the segment's own check can refuse it.
        for length in [-1.0, f64::NAN, f64::INFINITY] {
            let m = message(
                Pose::default(),
                &[
                    Segment::Straight { length: 10.0 },
                    Segment::Arc {
                        length,
                        curvature: 0.05,
                    },
                ],
            );
            assert!(m.starts_with("segment length"), "{length}: {m}");
        }
        let straight = [Segment::Straight { length: 10.0 }];
        for bad in [f64::NAN, f64::INFINITY, -2.0 * MAX_COORDINATE] {
            let at_x = Pose {
                x: bad,
                ..Pose::default()
            };
            let at_y = Pose {
                y: bad,
                ..Pose::default()
            };
            assert!(message(at_x, &straight).starts_with("start x"), "{bad}");
            assert!(message(at_y, &straight).starts_with("start y"), "{bad}");
        }
        let edge = Pose {
            x: MAX_COORDINATE,
            y: -MAX_COORDINATE,
            heading: 0.0,
        };
        assert!(Path::from_segments(edge, &straight).is_ok());
        for heading in [1e7, -1e7, f64::INFINITY, f64::NAN] {
            let start = Pose {
                heading,
                ..Pose::default()
            };
            assert!(
                message(start, &straight).starts_with("start heading"),
                "{heading}"
            );
        }
    }

    #[test]
    fn sections_name_each_segment_with_its_start_and_drop_empty_ones() {
        // A zero-length straight between the clothoid and the arc is dropped;
        // the sections tile the path and start where the curvature profile
        // changes form.
        let path = Path::from_segments(
            Pose::default(),
            &[
                Segment::Straight { length: 20.0 },
                Segment::Clothoid {
                    length: 10.0,
                    start_curvature: 0.0,
                    end_curvature: -1.0 / 15.0,
                },
                Segment::Straight { length: 0.0 },
                Segment::Arc {
                    length: 7.3,
                    curvature: -1.0 / 15.0,
                },
            ],
        )
        .expect("path");
        let kinds: Vec<_> = path.sections().iter().map(|s| s.kind.name()).collect();
        assert_eq!(kinds, ["straight", "clothoid", "arc"]);
        let starts: Vec<_> = path.sections().iter().map(|s| s.start).collect();
        assert_eq!(starts[0], 0.0);
        assert!((starts[1] - 20.0).abs() < 1e-12, "{starts:?}");
        assert!((starts[2] - 30.0).abs() < 1e-12, "{starts:?}");
        for pair in path.sections().windows(2) {
            assert_eq!(pair[0].start + pair[0].length, pair[1].start);
        }
        let last = path.sections()[2];
        assert_eq!(last.start + last.length, path.length());
        // Just past the clothoid's start the curvature has left zero; just
        // before it, it is still zero.
        assert_eq!(path.curvature(starts[1] - 1e-9), 0.0);
        assert!(path.curvature(starts[1] + 1e-3) < 0.0);
        // A path through waypoints is one spline section of the whole length.
        let spline =
            Path::from_waypoints(&[(0.0, 0.0), (5.0, 1.0), (10.0, 0.0)], 0.25).expect("spline");
        assert_eq!(
            spline.sections(),
            &[Section {
                kind: SectionKind::Spline,
                start: 0.0,
                length: spline.length(),
            }]
        );
    }

    #[test]
    fn segments_are_cut_into_cells_of_at_most_the_cell_length() {
        // 10 m, 0.3 m and 0.1 m segments: ceil(L / 0.25) equal cells each, laid
        // end to end, with the curvature interpolated linearly over a clothoid.
        let path = Path::from_segments(
            Pose::default(),
            &[
                Segment::Straight { length: 10.0 },
                Segment::Clothoid {
                    length: 0.3,
                    start_curvature: 0.0,
                    end_curvature: 0.06,
                },
                Segment::Arc {
                    length: 0.1,
                    curvature: 0.06,
                },
            ],
        )
        .expect("path");
        let cells: Vec<_> = path.curvature_cells().collect();
        assert_eq!(cells.len(), 40 + 2 + 1);
        let mut s = 0.0;
        for (i, &(s0, length, k0, k1)) in cells.iter().enumerate() {
            assert!((s0 - s).abs() < 1e-12, "cell {i}");
            let want = match i {
                0..=39 => 0.25,
                40 | 41 => 0.15,
                _ => 0.1,
            };
            assert!((length - want).abs() < 1e-15, "cell {i}: {length}");
            if i == 40 {
                assert_eq!(k0, 0.0);
                assert!((k1 - 0.03).abs() < 1e-15);
            }
            s += length;
        }
        assert!((path.length() - 10.4).abs() < 1e-12);
        // One cell past the budget is refused, and the message gives the length.
        let length = MAX_PATH_CELLS as f64 * MAX_CELL_LENGTH + 1.0;
        let m = Path::from_segments(Pose::default(), &[Segment::Straight { length }])
            .expect_err("too long")
            .to_string();
        assert!(m.contains(&format!("a path of {length} m")), "{m}");
    }

    #[test]
    fn a_waypoint_path_follows_the_curve_its_waypoints_sample() {
        // Waypoints every 3 m on y = 2 sin(x / 10). Between the waypoints the
        // chord-length spline is the curve to its interpolation error, of
        // order f'''' h^4 / 384 plus slope terms: 1.1e-4 m measured at
        // mid-interval away from the natural ends. At the waypoints the path is
        // the spline to its sampling error, which falls with the spacing
        // squared (1.2e-6 m at 0.1 m, 2.3e-5 m at 0.5 m, measured).
        let curve = |x: f64| 2.0 * (x / 10.0).sin();
        let points: Vec<(f64, f64)> = (0..=10)
            .map(|i| (3.0 * i as f64, curve(3.0 * i as f64)))
            .collect();
        for (spacing, at_waypoints) in [(0.1, 5e-6), (0.5, 1e-4)] {
            let path = Path::from_waypoints(&points, spacing).expect("path");
            if spacing == 0.1 {
                // One clothoid per ceil(chord / spacing) of each interval, each
                // shorter than a cell: one cell apiece.
                let samples: usize = points
                    .windows(2)
                    .map(|w| ((w[1].0 - w[0].0).hypot(w[1].1 - w[0].1) / spacing).ceil() as usize)
                    .sum();
                assert_eq!(path.curvature_cells().count(), samples);
            }
            let mut hint = 0.0;
            for &(x, y) in &points {
                let proj = path.project(x, y, 0.0, hint);
                hint = proj.arc_length;
                let p = proj.reference;
                assert!(
                    (p.x - x).hypot(p.y - y) < at_waypoints,
                    "{spacing}: {x} {y}: {p:?}"
                );
            }
            let mut hint = 0.0;
            for i in 2..8 {
                let x = 3.0 * i as f64 + 1.5;
                let proj = path.project(x, curve(x), 0.0, hint);
                hint = proj.arc_length;
                assert!(
                    proj.lateral_deviation.abs() < 5e-4,
                    "{spacing}: {x}: {proj:?}"
                );
            }
        }
        // Waypoints every 10 degrees on a half circle of 20 m: the middle half
        // of the path has curvature 1/R to 0.3 % (measured; the natural ends
        // pull it towards zero only near the ends), and its length is the half
        // circumference to 0.01 %.
        let r = 20.0;
        let half_circle: Vec<(f64, f64)> = (0..=18)
            .map(|i| {
                let a = (10.0 * i as f64).to_radians();
                (r * a.sin(), r - r * a.cos())
            })
            .collect();
        let path = Path::from_waypoints(&half_circle, 0.1).expect("circle");
        let length = path.length();
        assert!(
            (length / (std::f64::consts::PI * r) - 1.0).abs() < 1e-4,
            "{length}"
        );
        for k in 0..=50 {
            let s = length * (0.25 + 0.5 * k as f64 / 50.0);
            let kappa = path.curvature(s);
            assert!((kappa * r - 1.0).abs() < 1e-2, "{s}: {kappa}");
        }
    }

    #[test]
    fn bad_waypoint_settings_are_named() {
        let points = [(0.0, 0.0), (10.0, 0.0), (20.0, 5.0)];
        for spacing in [0.0, -0.5, f64::INFINITY, f64::NAN] {
            let m = Path::from_waypoints(&points, spacing)
                .expect_err("bad spacing")
                .to_string();
            assert!(m.starts_with("waypoint spacing"), "{spacing}: {m}");
        }
        // A corner too sharp for any bicycle: refused as the spline's curvature.
        let corner = [(0.0, 0.0), (0.05, 0.0), (0.05, 0.05), (0.0, 0.05)];
        let m = Path::from_waypoints(&corner, 0.01)
            .expect_err("too sharp")
            .to_string();
        assert!(m.starts_with("waypoint spline curvature"), "{m}");
    }

    #[test]
    fn a_curve_entry_needs_a_positive_finite_radius_and_starts_at_the_origin() {
        for radius in [0.0, -15.0, f64::INFINITY, f64::NAN] {
            let m = Path::curve_entry(20.0, 10.0, radius, true, 10.0)
                .expect_err("bad radius")
                .to_string();
            assert!(m.starts_with("radius"), "{radius}: {m}");
        }
        let path = Path::curve_entry(20.0, 10.0, 15.0, true, 10.0).expect("path");
        assert_eq!(path.start(), Pose::default());
        // A path's start is the pose it was built from.
        let start = Pose {
            x: 3.0,
            y: -4.0,
            heading: 0.7,
        };
        let path = Path::from_segments(start, &[Segment::Straight { length: 1.0 }]).expect("path");
        assert_eq!(path.start(), start);
    }

    #[test]
    fn a_projection_onto_a_tight_arc_converges_from_either_side() {
        // An arc of radius 5 m (right turn from the origin: centre (0, 5)).
        // A point d metres to the right of the foot point at angle phi, i.e.
        // towards the centre for d > 0, projects to arc length R phi and lateral
        // deviation d, from a hint a metre off. Newton's step divides by
        // 1 - kappa d, which ranges here from 4 (15 m outside) to 0.2 (4 m
        // inside); a plain step along the tangent would overshoot by that
        // factor outside and crawl inside.
        let r = 5.0;
        let path = Path::from_segments(
            Pose::default(),
            &[Segment::Arc {
                length: 20.0,
                curvature: 1.0 / r,
            }],
        )
        .expect("path");
        for d in [-15.0, -3.0, -0.5, 0.0, 0.5, 2.0, 4.0] {
            for phi in [0.6, 1.7, 3.3] {
                let (sin, cos) = f64::sin_cos(phi);
                let (x, y) = (r * sin - d * sin, r - r * cos + d * cos);
                for hint in [r * phi - 1.0, r * phi + 1.0] {
                    let p = path.project(x, y, phi + 0.1, hint);
                    assert!(
                        (p.arc_length - r * phi).abs() < 1e-9,
                        "d {d} phi {phi}: {p:?}"
                    );
                    assert!(
                        (p.lateral_deviation - d).abs() < 1e-9,
                        "d {d} phi {phi}: {p:?}"
                    );
                    assert!(
                        (p.heading_error - 0.1).abs() < 1e-9,
                        "d {d} phi {phi}: {p:?}"
                    );
                    assert!((p.curvature - 1.0 / r).abs() < 1e-15);
                }
            }
        }
    }

    #[test]
    fn lengths_below_a_millimetre_are_refused_and_zero_is_dropped() {
        // A clothoid of 1e-320 m (a denormal) made NaN path points (issue 17).
        for tiny in [1e-320, 5e-324, 1e-12, 0.999 * MIN_SEGMENT_LENGTH] {
            let error = Path::curve_entry(20.0, tiny, 15.0, false, 60.0)
                .expect_err("too short")
                .to_string();
            assert!(error.contains("segment length"), "{error}");
            assert!(Path::from_waypoints(&[(0.0, 0.0), (1.0, 0.0)], tiny).is_err());
            assert!(
                Path::from_waypoints(&[(0.0, 0.0), (1.0, 0.0), (1.0 + tiny, 0.0)], 0.25).is_err()
            );
        }
        for length in [0.0, MIN_SEGMENT_LENGTH] {
            let path = Path::curve_entry(20.0, length, 15.0, false, 60.0).expect("path");
            for k in 0..=400 {
                let pose = path.pose(path.length() * k as f64 / 400.0);
                assert!(pose.x.is_finite() && pose.y.is_finite() && pose.heading.is_finite());
            }
        }
    }
}
