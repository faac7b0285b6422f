//! Weighted sums of the path curvature over a window of equally spaced points,
//! Σ_j W_j κ(s₀ + j Δs), without evaluating κ point by point.
//!
//! The path's curvature is piecewise linear in arc length (straights, arcs,
//! clothoids, and the spline samples of a waypoint path), and clamped to its
//! final value beyond the end. Over the points j ∈ [j₀, j₁) that fall on one
//! piece κ(s) = κ_a + k' (s − a), the sum is
//! (κ_a + k' (s₀ − a)) Σ W_j + k' Δs Σ j W_j, and both sums are differences of
//! prefix sums computed once per window. A preview of 200 samples over a curve
//! entry then costs a handful of operations per piece instead of 200 curvature
//! look-ups; the rider's prediction over the delay uses the same sums.

use nalgebra::DMatrix;

use crate::path::Path;

/// Relative agreement of two cells' curvature laws for them to share a piece.
const MERGE_TOLERANCE: f64 = 1e-12;

/// Prefix sums of the weights W_j (one column per channel) and of j W_j.
#[derive(Debug, Clone, PartialEq)]
pub struct WeightedWindow {
    len: usize,
    channels: usize,
    /// (len + 1) × channels, row-major: Σ_{i<j} W_i.
    sum: Vec<f64>,
    /// (len + 1) × channels, row-major: Σ_{i<j} i W_i.
    moment: Vec<f64>,
}

impl WeightedWindow {
    /// The window of `weights` (one row per point, one column per channel).
    pub fn new(weights: &DMatrix<f64>) -> Self {
        let (len, channels) = weights.shape();
        let mut sum = vec![0.0; (len + 1) * channels];
        let mut moment = vec![0.0; (len + 1) * channels];
        for j in 0..len {
            for c in 0..channels {
                let w = weights[(j, c)];
                sum[(j + 1) * channels + c] = sum[j * channels + c] + w;
                moment[(j + 1) * channels + c] = moment[j * channels + c] + j as f64 * w;
            }
        }
        WeightedWindow {
            len,
            channels,
            sum,
            moment,
        }
    }
}

/// One stretch of linear curvature κ(s) = `curvature` + `slope` (s − `start`)
/// on [start, end).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Piece {
    start: f64,
    end: f64,
    curvature: f64,
    slope: f64,
}

/// The curvature of a path as linear pieces, for windowed sums.
#[derive(Debug, Clone, PartialEq)]
pub struct CurvatureProfile {
    pieces: Vec<Piece>,
    length: f64,
    final_curvature: f64,
}

impl CurvatureProfile {
    /// The profile of `path`: its cells, merged where one linear law continues.
    pub fn new(path: &Path) -> Self {
        let mut pieces: Vec<Piece> = Vec::new();
        for (start, length, k0, k1) in path.curvature_cells() {
            let slope = (k1 - k0) / length;
            let end = start + length;
            if let Some(last) = pieces.last_mut() {
                let predicted = last.curvature + last.slope * (start - last.start);
                let scale = k0.abs().max(k1.abs()).max(1e-300);
                let slope_scale = slope.abs().max(last.slope.abs()).max(1e-300);
                if (predicted - k0).abs() <= MERGE_TOLERANCE * scale
                    && (slope - last.slope).abs() <= MERGE_TOLERANCE * slope_scale
                {
                    last.end = end;
                    continue;
                }
            }
            pieces.push(Piece {
                start,
                end,
                curvature: k0,
                slope,
            });
        }
        let length = path.length();
        if let Some(last) = pieces.last_mut() {
            last.end = length;
        }
        CurvatureProfile {
            pieces,
            length,
            final_curvature: path.curvature(length),
        }
    }

    /// Number of linear pieces.
    pub fn pieces(&self) -> usize {
        self.pieces.len()
    }

    /// The piece holding arc length `s` (clamped at 0).
    fn piece_at(&self, s: f64) -> usize {
        self.pieces
            .partition_point(|p| p.start <= s)
            .saturating_sub(1)
    }

    /// The first j ≥ `from` with s₀ + j Δs ≥ `bound` (the points are computed as
    /// `s0 + ds * j`, as a point-by-point evaluation would), at most `len`.
    fn first_at_or_beyond(s0: f64, ds: f64, bound: f64, from: usize, len: usize) -> usize {
        if s0 + ds * from as f64 >= bound {
            return from;
        }
        // A guess within one of the answer (the cast truncates, and saturates),
        // corrected by the two walks below.
        let guess = (bound - s0) / ds;
        let mut j = if guess.is_finite() && guess > from as f64 {
            (guess as usize).clamp(from, len)
        } else {
            from
        };
        while j > from && s0 + ds * (j - 1) as f64 >= bound {
            j -= 1;
        }
        while j < len && s0 + ds * (j as f64) < bound {
            j += 1;
        }
        j
    }

    /// Adds Σ_j W_j κ(s0 + j ds) to `out` (one entry per channel); `ds` > 0.
    pub fn weighted_sum(&self, s0: f64, ds: f64, window: &WeightedWindow, out: &mut [f64]) {
        let (len, channels) = (window.len, window.channels);
        if len == 0 {
            return;
        }
        let mut add = |j0: usize, j1: usize, base: f64, slope_step: f64| {
            if j1 <= j0 {
                return;
            }
            let (a, b) = (j0 * channels, j1 * channels);
            for (c, value) in out.iter_mut().enumerate() {
                let sum = window.sum[b + c] - window.sum[a + c];
                let moment = window.moment[b + c] - window.moment[a + c];
                *value += base * sum + slope_step * moment;
            }
        };
        let mut j = 0;
        // Points before the start see the start's curvature (s clamped at 0).
        if s0 < 0.0 {
            let j1 = Self::first_at_or_beyond(s0, ds, 0.0, 0, len);
            add(0, j1, self.pieces.first().map_or(0.0, |p| p.curvature), 0.0);
            j = j1;
        }
        let mut p = self.piece_at(s0.max(0.0));
        while j < len && p < self.pieces.len() {
            let piece = self.pieces[p];
            let bound = if p + 1 == self.pieces.len() {
                self.length
            } else {
                piece.end
            };
            let j1 = Self::first_at_or_beyond(s0, ds, bound, j, len);
            let base = piece.curvature + piece.slope * (s0 - piece.start);
            add(j, j1, base, piece.slope * ds);
            j = j1;
            p += 1;
        }
        // At and beyond the end the curvature is the final one.
        add(j, len, self.final_curvature, 0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::path::{Pose, Segment};

    fn direct(path: &Path, s0: f64, ds: f64, weights: &DMatrix<f64>) -> Vec<f64> {
        let mut out = vec![0.0; weights.ncols()];
        for j in 0..weights.nrows() {
            let kappa = path.curvature(s0 + ds * j as f64);
            for (c, value) in out.iter_mut().enumerate() {
                *value += weights[(j, c)] * kappa;
            }
        }
        out
    }

    #[test]
    fn windowed_sums_equal_point_by_point_sums() {
        let start = Pose {
            x: 0.0,
            y: 0.0,
            heading: 0.0,
        };
        let path = Path::from_segments(
            start,
            &[
                Segment::Straight { length: 20.0 },
                Segment::Clothoid {
                    length: 10.0,
                    start_curvature: 0.0,
                    end_curvature: -1.0 / 15.0,
                },
                Segment::Arc {
                    length: 12.0,
                    curvature: -1.0 / 15.0,
                },
                Segment::Arc {
                    length: 5.0,
                    curvature: 0.2,
                },
            ],
        )
        .expect("path");
        let profile = CurvatureProfile::new(&path);
        assert_eq!(profile.pieces(), 4, "cells of one segment merge");
        let weights = DMatrix::from_fn(200, 2, |j, c| (-(j as f64) / (40.0 + c as f64)).exp());
        let window = WeightedWindow::new(&weights);
        for s0 in [0.0, 3.7, 17.3, 19.99, 25.0, 40.0, 46.5, 60.0] {
            let mut fast = vec![0.0; 2];
            profile.weighted_sum(s0, 0.04, &window, &mut fast);
            let slow = direct(&path, s0, 0.04, &weights);
            for c in 0..2 {
                assert!(
                    (fast[c] - slow[c]).abs() <= 1e-13 * (1.0 + slow[c].abs()),
                    "s0 {s0}: {fast:?} vs {slow:?}"
                );
            }
        }
    }

    #[test]
    fn points_before_the_start_see_the_start_curvature() {
        // The delay window reaches behind the start of the path; there the
        // curvature is the start's (the path clamps s at 0), not the first
        // piece's linear law continued backwards. A path that starts on a
        // clothoid tells the two apart.
        let path = Path::from_segments(
            Pose::default(),
            &[
                Segment::Clothoid {
                    length: 5.0,
                    start_curvature: 0.02,
                    end_curvature: 0.1,
                },
                Segment::Arc {
                    length: 5.0,
                    curvature: 0.1,
                },
            ],
        )
        .expect("path");
        let profile = CurvatureProfile::new(&path);
        let weights = DMatrix::from_fn(100, 1, |j, _| 1.0 + 0.01 * j as f64);
        let window = WeightedWindow::new(&weights);
        for s0 in [-1.3, -0.04, -1e-9, -6.0] {
            let mut fast = vec![0.0];
            profile.weighted_sum(s0, 0.04, &window, &mut fast);
            let slow = direct(&path, s0, 0.04, &weights);
            assert!(
                (fast[0] - slow[0]).abs() <= 1e-13 * (1.0 + slow[0].abs()),
                "s0 {s0}: {fast:?} vs {slow:?}"
            );
        }
        // The whole window behind the start: every point at the start curvature.
        let mut behind = vec![0.0];
        profile.weighted_sum(-100.0, 0.04, &window, &mut behind);
        let total: f64 = weights.iter().sum();
        assert!(
            (behind[0] - 0.02 * total).abs() < 1e-14 * total,
            "{behind:?}"
        );
    }
}
