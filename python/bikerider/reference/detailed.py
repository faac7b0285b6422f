"""NumPy reference for the detailed bicycle-rider model with laterally slipping tyres
(docs/models.rst): the bodies of the extended model (:mod:`.extended`), but the rear frame
moves laterally (velocity u of the rear contact point, in the yaw frame) and yaws
(rate r) freely; each tyre's lateral force F follows

    (sigma / v) F' + F = Fz (C_alpha alpha + C_gamma gamma),

with slip angle alpha = -(lateral slip velocity of the contact) / v (positive alpha,
positive rightward force), camber gamma of the wheel (positive leaning right), static
vertical load Fz, load-normalised cornering and camber stiffnesses and relaxation
length sigma. The wheels still roll without longitudinal slip and the front wheel
stays on the ground. No self-aligning torque. The lateral disturbance force acts at
the hinge point of the torso (the seat), on the rear frame, horizontally.

    Mx x' = (A0 + v A1 + v^2 A2) x + B f,
    x = [u, r, roll, roll rate, lean, lean rate, steer, steer rate, F_rear, F_front],
    f = [steer torque, lean torque, lateral force].

Tyre parameters: ``{"rear": {...}, "front": {...}}`` with ``cornering_stiffness``
[1/rad], ``camber_stiffness`` [1/rad], ``relaxation_length`` [m], or one flat mapping
for both tyres.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ._generated_detailed import detailed_coefficients
from .extended import DEFAULT_TORSO, merge_torso, split_torso

__all__ = [
    "DEFAULT_TORSO",
    "DEFAULT_TYRES",
    "STATES",
    "coefficient_matrices",
    "eigenvalues",
    "merge_torso",
    "split_torso",
    "state_space",
    "static_loads",
    "tyres_for",
]

#: Load-normalised tyre properties (docs/models.rst), the same for both tyres.
DEFAULT_TYRES: dict[str, dict[str, float]] = {
    wheel: {"cornering_stiffness": 11.5, "camber_stiffness": 0.57, "relaxation_length": 0.175}
    for wheel in ("rear", "front")
}

STATES = [
    "lateral_velocity",
    "yaw_rate",
    "roll",
    "roll_rate",
    "lean",
    "lean_rate",
    "steer",
    "steer_rate",
    "rear_lateral_force",
    "front_lateral_force",
]


def tyres_for(tyres: Mapping) -> dict[str, dict[str, float]]:
    """Accepts ``{"rear": {...}, "front": {...}}`` or one flat mapping for both."""
    if "rear" in tyres or "front" in tyres:
        return {"rear": dict(tyres["rear"]), "front": dict(tyres["front"])}
    return {"rear": dict(tyres), "front": dict(tyres)}


def static_loads(bicycle: Mapping[str, float], torso: Mapping[str, float]) -> tuple[float, float]:
    """Static vertical loads (rear, front) [N] from the mass distribution."""
    p = bicycle
    moment = p["mB"] * p["xB"] + p["mH"] * p["xH"] + p["mF"] * p["w"] + torso["mass"] * torso["x"]
    front = p["g"] * moment / p["w"]
    total = p["g"] * (p["mR"] + p["mB"] + p["mH"] + p["mF"] + torso["mass"])
    return total - front, front


def coefficient_matrices(
    bicycle: Mapping[str, float],
    torso: Mapping[str, float],
    tyres: Mapping = DEFAULT_TYRES,
    steer_reaction: str = "torso",
) -> dict[str, np.ndarray]:
    """Mx, A0, A1, A2 (10 x 10), B (10 x 3) and the slip-velocity rows V0, V1 (2 x 10,
    lateral slip velocity of [rear, front] contact = (V0 + v V1) x) by name."""
    if steer_reaction not in ("torso", "rear_frame"):
        raise ValueError(f"steer_reaction = {steer_reaction!r}: use 'torso' or 'rear_frame'")
    on_torso = 1.0 if steer_reaction == "torso" else 0.0
    return detailed_coefficients(bicycle, torso, tyres_for(tyres), on_torso)


def _state_space(mats: Mapping[str, np.ndarray], speed: float) -> tuple[np.ndarray, np.ndarray]:
    if not speed > 0:
        raise ValueError(f"speed = {speed} m/s must be positive: tyre lag scales with 1/v")
    A = mats["A0"] + speed * mats["A1"] + speed**2 * mats["A2"]
    return np.linalg.solve(mats["Mx"], A), np.linalg.solve(mats["Mx"], mats["B"])


def state_space(
    bicycle: Mapping[str, float],
    torso: Mapping[str, float],
    tyres: Mapping,
    speed: float,
    steer_reaction: str = "torso",
) -> tuple[np.ndarray, np.ndarray]:
    """A (10 x 10), B (10 x 3) at a forward speed > 0 [m/s]."""
    return _state_space(coefficient_matrices(bicycle, torso, tyres, steer_reaction), speed)


def _sorted(values: np.ndarray) -> np.ndarray:
    return values[np.lexsort((values.imag, values.real))]


def eigenvalues(
    bicycle: Mapping[str, float],
    torso: Mapping[str, float],
    tyres: Mapping,
    speeds: np.ndarray,
) -> np.ndarray:
    """Eigenvalues at each speed (> 0), shape (n, 10), sorted by real then imaginary part."""
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    mats = coefficient_matrices(bicycle, torso, tyres)
    return np.array([_sorted(np.linalg.eigvals(_state_space(mats, s)[0])) for s in speeds])
