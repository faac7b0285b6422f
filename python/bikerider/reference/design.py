"""NumPy reference for the geometry of a Whipple bicycle and a change of it (the
core's ``rust/src/design/geometry.rs``), written independently: the steer axis is
located by its ground point (trail c ahead of the front contact) and its direction,
the fork offset is the signed distance of the front wheel centre from that line,
the front frame is carried as a rigid body with 3 × 3 rotation matrices, and the
new trail is where the moved axis meets the ground.

Axes of Meijaard et al. (2007): x forward, y right, z down, origin at the rear
contact. The front frame keeps its pose relative to the steer axis (origin at the
foot of the perpendicular from the front wheel centre); see ``docs/design.rst``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

__all__ = ["geometry", "with_geometry"]


def _rotation_y(angle: float) -> np.ndarray:
    """Rotation about the y axis by ``angle`` (right-handed: z turns towards x)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _axis(lam: float) -> np.ndarray:
    """Unit vector along the steer axis, pointing up (z < 0) and back."""
    return _rotation_y(lam) @ np.array([0.0, 0.0, -1.0])


def _foot(centre: np.ndarray, ground_point: np.ndarray, lam: float) -> np.ndarray:
    u = _axis(lam)
    return ground_point + np.dot(centre - ground_point, u) * u


def geometry(p: Mapping[str, float]) -> dict[str, float]:
    """Head angle, fork offset, trail, wheel radii and wheel base of a set."""
    centre = np.array([p["w"], 0.0, -p["rF"]])
    ground = np.array([p["w"] + p["c"], 0.0, 0.0])
    foot = _foot(centre, ground, p["lam"])
    normal = _rotation_y(p["lam"]) @ np.array([1.0, 0.0, 0.0])
    return {
        "head_angle": np.pi / 2 - p["lam"],
        "fork_offset": float(np.dot(centre - foot, normal)),
        "trail": p["c"],
        "front_wheel_radius": p["rF"],
        "rear_wheel_radius": p["rR"],
        "wheelbase": p["w"],
    }


def with_geometry(p: Mapping[str, float], **changes: float) -> dict[str, float]:
    """The set with the geometry changed, the front frame carried with the axis."""
    old = geometry(p)
    new = {**old, **changes}
    lam0, lam1 = p["lam"], np.pi / 2 - new["head_angle"]
    r0, r1 = _rotation_y(lam0), _rotation_y(lam1)
    # The steer-axis frame: origin at the foot, axes the columns of R(lam).
    foot0 = np.array([p["w"], 0.0, -p["rF"]]) - old["fork_offset"] * r0[:, 0]
    centre1 = np.array([new["wheelbase"], 0.0, -new["front_wheel_radius"]])
    foot1 = centre1 - new["fork_offset"] * r1[:, 0]
    body = r0.T @ (np.array([p["xH"], 0.0, p["zH"]]) - foot0)
    mass_centre = foot1 + r1 @ body
    tensor = np.array(
        [[p["IHxx"], 0.0, p["IHxz"]], [0.0, p["IHyy"], 0.0], [p["IHxz"], 0.0, p["IHzz"]]]
    )
    tensor = r1 @ (r0.T @ tensor @ r0) @ r1.T
    u1 = _axis(lam1)
    ground = foot1 - foot1[2] / u1[2] * u1
    out = dict(p)
    out.update(
        lam=lam1,
        w=new["wheelbase"],
        rF=new["front_wheel_radius"],
        rR=new["rear_wheel_radius"],
        c=float(ground[0] - new["wheelbase"]),
        xH=float(mass_centre[0]),
        zH=float(mass_centre[2]),
        IHxx=float(tensor[0, 0]),
        IHzz=float(tensor[2, 2]),
        IHxz=float(tensor[0, 2]),
        IHyy=float(tensor[1, 1]),
    )
    return out
