"""NumPy reference of the paths (independent of the Rust core, same algorithm):
curvature linear on cells of at most 0.25 m per segment, positions by 8-point
Gauss–Legendre quadrature of the heading, projection by Newton's method on the
foot-point condition from a hint."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = [
    "ReferencePath",
    "corner_tangent",
    "curve_entry_segments",
    "humancontrol_lane_change",
    "lane_change_blends",
]

MAX_CELL = 0.25
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(8)
_NODES = 0.5 * (_NODES + 1.0)
_WEIGHTS = 0.5 * _WEIGHTS


def curve_entry_segments(
    straight: float, clothoid: float, radius: float, direction: str, arc: float
) -> list[tuple[str, float, float, float]]:
    """Segments (kind, length, start curvature, end curvature) of a curve entry."""
    kappa = (1.0 if direction == "right" else -1.0) / radius
    return [
        ("straight", straight, 0.0, 0.0),
        ("clothoid", clothoid, 0.0, kappa),
        ("arc", arc, kappa, kappa),
    ]


def humancontrol_lane_change(
    x: np.ndarray,
    start: float = 35.0,
    width: float = 2.0,
    slope: float = 0.2,
    lane_length: float | None = None,
) -> np.ndarray:
    """The lateral offset y(x) [m] of HumanControl's ``lane_change.m`` (Hess,
    Moore & Hubbard 2012), as a function of x rather than at its samples: 0
    up to ``start``; ``slope`` (x − start) up to x = start + width/slope;
    then ``width`` to the end (``lane_length`` None, its 'single'), or, for
    its 'double', ``width`` up to start + lane_length − width/slope and
    slope (start + lane_length − x) down to 0 at start + lane_length, and 0
    beyond. Positive y is to the right, in HumanControl as here."""
    x = np.asarray(x, dtype=float)
    up = np.clip(slope * (x - start), 0.0, width)
    if lane_length is None:
        return up
    down = np.clip(slope * (start + lane_length - x), 0.0, width)
    return np.minimum(up, down)


def corner_tangent(turn: float, rounding: float) -> float:
    """The tangent length [m] of a corner turning by ``turn`` [rad] through
    a symmetric pair of clothoids (curvature 0 → κ → 0) of total length
    ``rounding``: the distance from the sharp corner to either end of the
    blend, Y / sin(turn) with Y the blend's lateral end offset in the frame
    of its incoming line. Y by 64-point Gauss–Legendre over each clothoid,
    whose heading is quadratic in arc length: κ u²/L on the first half, turn
    − κ (L − u)²/L on the second, κ = 2 turn / L."""
    nodes, weights = np.polynomial.legendre.leggauss(64)
    half = 0.5 * rounding
    u = 0.5 * half * (nodes + 1.0)
    w = 0.5 * half * weights
    kappa = 2.0 * turn / rounding
    first = kappa * u * u / rounding
    second = turn - kappa * (half - u) ** 2 / rounding  # u measured from the middle
    lateral = float(np.dot(w, np.sin(first)) + np.dot(w, np.sin(second)))
    return lateral / math.sin(turn)


def lane_change_blends(
    start: float,
    width: float,
    slope: float,
    rounding: float,
    lane_length: float | None = None,
) -> list[tuple[float, float]]:
    """The x intervals [m] over which the rounded lane change of
    ``bikerider.paths.single_lane_change`` / ``double_lane_change`` leaves
    :func:`humancontrol_lane_change`'s profile: each corner's blend spans its
    tangent length T (:func:`corner_tangent`) along the incoming and the
    outgoing line, i.e. T cos(heading) in x on the ramps and T on the level."""
    turn = math.atan(slope)
    tangent = corner_tangent(turn, rounding)
    across = tangent * math.cos(turn)
    corners = [(start, tangent, across), (start + width / slope, across, tangent)]
    if lane_length is not None:
        corners += [
            (start + lane_length - width / slope, tangent, across),
            (start + lane_length, across, tangent),
        ]
    return [(x - before, x + after) for x, before, after in corners]


class ReferencePath:
    """A chain of segments (kind, length, k0, k1) from a start pose (x, y, heading)."""

    def __init__(
        self,
        segments: Sequence[tuple[str, float, float, float]],
        start: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:
        cells = []  # s0, length, k0, k1, x0, y0, psi0
        x, y, psi = start
        s0 = 0.0
        for _, length, k0, k1 in segments:
            if length == 0.0:
                continue
            n = max(1, math.ceil(length / MAX_CELL))
            piece = length / n
            for i in range(n):
                a = k0 + (k1 - k0) * i / n
                b = k0 + (k1 - k0) * (i + 1) / n
                cell = (s0, piece, a, b, x, y, psi)
                x, y, psi = self._cell_pose(cell, piece)
                cells.append(cell)
                s0 += piece
        self.cells = np.array(cells)
        self.length = s0

    @staticmethod
    def _cell_pose(cell: tuple[float, ...], sigma: float) -> tuple[float, float, float]:
        _, length, k0, k1, x0, y0, psi0 = cell

        def heading(t: np.ndarray | float) -> np.ndarray | float:
            return psi0 + k0 * t + 0.5 * (k1 - k0) * t * t / length

        nodes = _NODES * sigma
        h = heading(nodes)
        return (
            x0 + sigma * float(np.dot(_WEIGHTS, np.cos(h))),
            y0 + sigma * float(np.dot(_WEIGHTS, np.sin(h))),
            float(heading(sigma)),
        )

    def _cell(self, s: float) -> tuple[tuple[float, ...], float]:
        s = min(max(s, 0.0), self.length)
        i = int(np.searchsorted(self.cells[:, 0], s, side="right")) - 1
        i = min(max(i, 0), len(self.cells) - 1)
        cell = tuple(self.cells[i])
        return cell, min(max(s - cell[0], 0.0), cell[1])

    def curvature(self, s: float) -> float:
        cell, sigma = self._cell(s)
        return cell[2] + (cell[3] - cell[2]) * sigma / cell[1]

    def pose(self, s: float) -> tuple[float, float, float]:
        cell, sigma = self._cell(s)
        return self._cell_pose(cell, sigma)

    def project(
        self, x: float, y: float, heading: float, hint: float
    ) -> tuple[float, float, float, float, float, float]:
        """(arc length, lateral deviation, heading error, ref x, ref y, curvature)."""
        s = min(max(hint, 0.0), self.length)
        pose = self.pose(s)
        for _ in range(50):
            sin, cos = math.sin(pose[2]), math.cos(pose[2])
            dx, dy = x - pose[0], y - pose[1]
            along = dx * cos + dy * sin
            across = -dx * sin + dy * cos
            den = 1.0 - self.curvature(s) * across
            step = along / den if den > 0.1 else along
            nxt = min(max(s + step, 0.0), self.length)
            moved = abs(nxt - s)
            s = nxt
            pose = self.pose(s)
            if moved <= 1e-12:
                break
        sin, cos = math.sin(pose[2]), math.cos(pose[2])
        e_y = -(x - pose[0]) * sin + (y - pose[1]) * cos
        e_psi = math.remainder(heading - pose[2], 2.0 * math.pi)
        return (s, e_y, e_psi, pose[0], pose[1], self.curvature(s))
