//! Reference paths in the ground plane: chains of straight, clothoid and arc
//! segments, or smooth splines through waypoints; pose and curvature by arc
//! length, and the projection of a bicycle position onto the path.
//!
//! Conventions (docs/models.rst): ground axes X forward, Y to the right (z down), heading
//! ψ from X towards Y, positive to the right. Curvature κ = dψ/ds is positive for
//! a right-hand curve, so a left turn has κ < 0. The lateral deviation of a point
//! is positive when it lies to the right of the path.

use crate::error::{Error, Result};

/// Longest piece of path integrated in one Gauss–Legendre cell [m]; the heading
/// changes by at most κ·0.25 m over a cell, so the 8-point rule is exact to
/// rounding for any curvature a bicycle can ride.
const MAX_CELL_LENGTH: f64 = 0.25;
/// Newton steps of the projection; it converges in 2–4 from a good hint.
const MAX_PROJECTION_STEPS: usize = 50;
/// Arc-length change that ends the projection [m].
const PROJECTION_TOLERANCE: f64 = 1e-12;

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
}

impl Cell {
    fn curvature(&self, sigma: f64) -> f64 {
        self.k0 + (self.k1 - self.k0) * sigma / self.length
    }

    fn heading(&self, sigma: f64) -> f64 {
        self.start.heading
            + self.k0 * sigma
            + 0.5 * (self.k1 - self.k0) * sigma * sigma / self.length
    }

    /// Pose at `sigma` into the cell: the heading is a quadratic in σ, the
    /// position its cosine and sine integrated by 8-point Gauss–Legendre.
    fn pose(&self, sigma: f64) -> Pose {
        let (mut dx, mut dy) = (0.0, 0.0);
        for (node, weight) in GAUSS_NODES.iter().zip(GAUSS_WEIGHTS.iter()) {
            let (sin, cos) = self.heading(node * sigma).sin_cos();
            dx += weight * cos;
            dy += weight * sin;
        }
        Pose {
            x: self.start.x + sigma * dx,
            y: self.start.y + sigma * dy,
            heading: self.heading(sigma),
        }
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
}

fn check_length(name: &str, value: f64) -> Result<()> {
    if !(value.is_finite() && value >= 0.0) {
        return Err(Error::argument(
            name,
            value,
            "must be finite and non-negative",
        ));
    }
    Ok(())
}

/// Wraps an angle to (−π, π].
pub fn wrap_angle(angle: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let wrapped = angle - TAU * (angle / TAU).round();
    if wrapped <= -PI {
        wrapped + TAU
    } else {
        wrapped
    }
}

impl Path {
    /// A path from `start` through `segments` in order; zero-length segments are
    /// dropped. Fails if a length or curvature is not finite, a length negative,
    /// or the whole path has zero length.
    pub fn from_segments(start: Pose, segments: &[Segment]) -> Result<Self> {
        if !(start.x.is_finite() && start.y.is_finite() && start.heading.is_finite()) {
            return Err(Error::argument(
                "start pose",
                format!("({}, {}, {})", start.x, start.y, start.heading),
                "must be finite",
            ));
        }
        let mut cells = Vec::new();
        let mut pose = start;
        let mut s0 = 0.0;
        for segment in segments {
            let length = segment.length();
            check_length("segment length", length)?;
            let (k0, k1) = segment.curvatures();
            if !(k0.is_finite() && k1.is_finite()) {
                return Err(Error::argument(
                    "segment curvature",
                    format!("({k0}, {k1})"),
                    "must be finite",
                ));
            }
            if length == 0.0 {
                continue;
            }
            let pieces = (length / MAX_CELL_LENGTH).ceil().max(1.0) as usize;
            let piece = length / pieces as f64;
            for i in 0..pieces {
                let a = k0 + (k1 - k0) * (i as f64) / pieces as f64;
                let b = k0 + (k1 - k0) * ((i + 1) as f64) / pieces as f64;
                let cell = Cell {
                    s0,
                    length: piece,
                    k0: a,
                    k1: b,
                    start: pose,
                };
                pose = cell.pose(piece);
                cells.push(cell);
                s0 += piece;
            }
        }
        if cells.is_empty() {
            return Err(Error::argument("path length", 0.0, "must be positive"));
        }
        Ok(Path { cells, length: s0 })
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
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(Error::argument(
                "waypoint spacing",
                spacing,
                "must be positive",
            ));
        }
        let mut t = vec![0.0];
        for w in waypoints.windows(2) {
            let (a, b) = (w[0], w[1]);
            if !(b.0.is_finite() && b.1.is_finite() && a.0.is_finite() && a.1.is_finite()) {
                return Err(Error::argument(
                    "waypoint",
                    format!("{b:?}"),
                    "must be finite",
                ));
            }
            let chord = (b.0 - a.0).hypot(b.1 - a.1);
            if chord <= 1e-9 {
                return Err(Error::argument(
                    "waypoint",
                    format!("{b:?}"),
                    "repeats the previous waypoint",
                ));
            }
            t.push(t[t.len() - 1] + chord);
        }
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
        Self::from_segments(start, &segments)
    }

    /// The curve-entering manoeuvre of Edelmann et al. (2015), docs/rider.rst: `straight` metres straight, a
    /// clothoid of `clothoid` metres into an arc of `radius` and `arc_length`;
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
                radius,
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

    /// The start pose.
    pub fn start(&self) -> Pose {
        self.cells[0].start
    }

    fn cell_at(&self, s: f64) -> (&Cell, f64) {
        let s = s.clamp(0.0, self.length);
        let index = self
            .cells
            .partition_point(|c| c.s0 <= s)
            .saturating_sub(1)
            .min(self.cells.len() - 1);
        let cell = &self.cells[index];
        (cell, (s - cell.s0).clamp(0.0, cell.length))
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
        let mut s = if hint.is_finite() {
            hint.clamp(0.0, self.length)
        } else {
            0.0
        };
        let mut pose = self.pose(s);
        for _ in 0..MAX_PROJECTION_STEPS {
            let (sin, cos) = pose.heading.sin_cos();
            let (dx, dy) = (x - pose.x, y - pose.y);
            let along = dx * cos + dy * sin;
            let across = -dx * sin + dy * cos;
            let denominator = 1.0 - self.curvature(s) * across;
            // Near the centre of curvature Newton's slope vanishes; a plain step
            // along the tangent still makes progress.
            let step = if denominator > 0.1 {
                along / denominator
            } else {
                along
            };
            let next = (s + step).clamp(0.0, self.length);
            let moved = (next - s).abs();
            s = next;
            pose = self.pose(s);
            if moved <= PROJECTION_TOLERANCE {
                break;
            }
        }
        let (sin, cos) = pose.heading.sin_cos();
        Projection {
            arc_length: s,
            lateral_deviation: -(x - pose.x) * sin + (y - pose.y) * cos,
            heading_error: wrap_angle(heading - pose.heading),
            reference: pose,
            curvature: self.curvature(s),
        }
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
    fn wrap_angle_range() {
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-15);
    }
}
