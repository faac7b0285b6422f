"""NumPy reference for the detailed model without the torso (docs/models.rst): the
bodies of the Whipple model (:mod:`.whipple`; rear body B with any rider rigid on it)
on laterally slipping tyres with the tyre law of :mod:`.detailed`,

    (sigma / v) F' + F = Fz (C_alpha alpha + C_gamma gamma),

with the static loads of the bicycle's own mass distribution. The lateral
disturbance force acts horizontally at the rear body's centre of mass (xB, zB); the
steer torque is reacted on the rear body.

    Mx x' = (A0 + v A1 + v^2 A2) x + B f,
    x = [u, r, roll, roll rate, steer, steer rate, F_rear, F_front],
    f = [steer torque, lateral force].
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ._generated_detailed_no_torso import detailed_no_torso_coefficients
from .detailed import DEFAULT_TYRES, tyres_for

__all__ = [
    "DEFAULT_TYRES",
    "STATES",
    "coefficient_matrices",
    "eigenvalues",
    "state_space",
    "static_loads",
]

STATES = [
    "lateral_velocity",
    "yaw_rate",
    "roll",
    "roll_rate",
    "steer",
    "steer_rate",
    "rear_lateral_force",
    "front_lateral_force",
]


def static_loads(bicycle: Mapping[str, float]) -> tuple[float, float]:
    """Static vertical loads (rear, front) [N] from the mass distribution."""
    p = bicycle
    front = p["g"] * (p["mB"] * p["xB"] + p["mH"] * p["xH"] + p["mF"] * p["w"]) / p["w"]
    total = p["g"] * (p["mR"] + p["mB"] + p["mH"] + p["mF"])
    return total - front, front


def coefficient_matrices(
    bicycle: Mapping[str, float], tyres: Mapping = DEFAULT_TYRES
) -> dict[str, np.ndarray]:
    """Mx, A0, A1, A2 (8 x 8), B (8 x 2) and the slip-velocity rows V0, V1 (2 x 8) by
    name."""
    return detailed_no_torso_coefficients(bicycle, tyres_for(tyres))


def state_space(
    bicycle: Mapping[str, float], tyres: Mapping, speed: float
) -> tuple[np.ndarray, np.ndarray]:
    """A (8 x 8), B (8 x 2) at a forward speed > 0 [m/s]."""
    if not speed > 0:
        raise ValueError(f"speed = {speed} m/s must be positive: tyre lag scales with 1/v")
    mats = coefficient_matrices(bicycle, tyres)
    A = mats["A0"] + speed * mats["A1"] + speed**2 * mats["A2"]
    return np.linalg.solve(mats["Mx"], A), np.linalg.solve(mats["Mx"], mats["B"])


def eigenvalues(bicycle: Mapping[str, float], tyres: Mapping, speeds: np.ndarray) -> np.ndarray:
    """Eigenvalues at each speed (> 0), shape (n, 8), sorted by real then imaginary part."""
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    out = []
    for s in speeds:
        values = np.linalg.eigvals(state_space(bicycle, tyres, s)[0])
        out.append(values[np.lexsort((values.imag, values.real))])
    return np.array(out)
