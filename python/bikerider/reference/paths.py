"""NumPy reference of the paths (independent of the Rust core, same algorithm):
curvature linear on cells of at most 0.25 m per segment, positions by 8-point
Gauss–Legendre quadrature of the heading, projection by Newton's method on the
foot-point condition from a hint."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["ReferencePath", "curve_entry_segments"]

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
