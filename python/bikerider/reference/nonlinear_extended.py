"""NumPy reference for the nonlinear extended plant: the Carvallo-Whipple bicycle with
the rider's upper torso hinged on the rear frame (spring, damper, lean torque).

The equations come from ``derivation/derive_nonlinear.py`` (``derive(torso=True)``;
the generated twin is ``_generated_nonlinear_extended.py``); the numerical part is the
nonlinear Whipple reference's (``nonlinear.py``: pitch by Newton's method, dependent
rates from the constraints, the equations projected onto the independent rates), on
nine coordinates with lean among the independent ones.

State, 13 entries: ``[x, y, yaw, roll, pitch, steer, lean, rear_wheel, front_wheel,
roll_rate, steer_rate, lean_rate, rear_wheel_rate]``. Inputs, 5 entries:
``[roll_torque, steer_torque, lean_torque, drive_torque, lateral_force]`` (the steer
torque reacted on the torso, the lateral force at the seat). ``p`` holds the rear
frame's benchmark parameters (without the torso), ``torso`` the torso's.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import numpy.typing as npt

from . import _generated_nonlinear_extended as gen
from .nonlinear import (
    central_differences,
    dependent_accelerations,
    dependent_rates,
    newton_pitch,
    projected,
)

__all__ = [
    "INDEPENDENT",
    "DEPENDENT",
    "solve_pitch",
    "rates",
    "evaluate",
    "full_accelerations",
    "energy",
    "upright_state",
    "linearised",
]

#: Positions of the independent rates (roll, steer, lean, rear wheel) among the nine.
INDEPENDENT = (3, 5, 6, 7)
#: Positions of the dependent rates (x, y, yaw, pitch, front wheel) among the nine.
DEPENDENT = (0, 1, 2, 4, 8)
#: The drive torque's position among the inputs.
DRIVE = 3

Params = Mapping[str, float]


def solve_pitch(p: Params, torso: Params, roll: float, steer: float, guess: float = 0.0) -> float:
    """The pitch [rad] at which the front wheel touches the ground, by Newton's method."""
    q = np.zeros(9)
    q[3], q[5] = roll, steer

    def height(pitch: float) -> np.ndarray:
        q[4] = pitch
        return gen.height(p, torso, q)

    return newton_pitch(height, roll, steer, guess)


def rates(p: Params, torso: Params, q: np.ndarray, independent: npt.ArrayLike) -> np.ndarray:
    """All nine coordinate rates from the four independent ones, on the constraint."""
    return dependent_rates(gen.constraint(p, torso, q), INDEPENDENT, DEPENDENT, independent)


def _configuration(p: Params, torso: Params, state: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    values = np.asarray(state, dtype=float)
    q = values[:9].copy()
    q[4] = solve_pitch(p, torso, q[3], q[5], q[4])
    return q, rates(p, torso, q, values[9:])


def evaluate(
    p: Params, torso: Params, state: npt.ArrayLike, inputs: npt.ArrayLike, speed: str = "held"
) -> tuple[np.ndarray, float, float]:
    """The state's time derivative (13 entries), the solved pitch [rad] and the drive
    torque [N m] (computed with the speed held, the input's when free)."""
    q, u = _configuration(p, torso, state)
    acc, torque = projected(
        gen.constraint(p, torso, q),
        gen.bias(p, torso, q, u),
        gen.mass(p, torso, q),
        lambda forces: gen.forcing(p, torso, q, u, forces),
        np.asarray(inputs, dtype=float),
        INDEPENDENT,
        DEPENDENT,
        DRIVE,
        speed,
    )
    return np.concatenate([u, acc]), float(q[4]), torque


def full_accelerations(
    p: Params, torso: Params, state: npt.ArrayLike, inputs: npt.ArrayLike, speed: str = "held"
) -> np.ndarray:
    """All nine coordinates' second derivatives."""
    derivative, pitch, _ = evaluate(p, torso, state, inputs, speed)
    q = np.asarray(state, dtype=float)[:9].copy()
    q[4] = pitch
    u = derivative[:9]
    return dependent_accelerations(
        gen.constraint(p, torso, q),
        gen.bias(p, torso, q, u),
        INDEPENDENT,
        DEPENDENT,
        derivative[9:],
    )


def energy(p: Params, torso: Params, state: npt.ArrayLike) -> float:
    """Total mechanical energy [J]: kinetic, gravitational and the hinge spring's."""
    q, u = _configuration(p, torso, state)
    return float(gen.energy(p, torso, q, u)[0])


def upright_state(p: Params, speed: float) -> np.ndarray:
    """Upright straight running at ``speed`` [m/s]."""
    state = np.zeros(13)
    state[12] = -speed / p["rR"]
    return state


def linearised(
    p: Params, torso: Params, speed: float, h: float = 1e-3
) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) about upright straight running with the speed held, in the extended
    model's order: states [roll, lean, steer, roll_rate, lean_rate, steer_rate], inputs
    [lean_torque, steer_torque]; fourth-order central differences."""
    base = upright_state(p, speed)
    index = [3, 6, 5, 9, 11, 10]

    def f(x: np.ndarray, torques: np.ndarray) -> np.ndarray:
        state = base.copy()
        state[index] = x
        inputs = [0.0, torques[1], torques[0], 0.0, 0.0]
        derivative, _, _ = evaluate(p, torso, state, inputs)
        return derivative[index]

    return central_differences(f, 6, 2, h)
