"""NumPy reference for the nonlinear Carvallo-Whipple bicycle.

The equations come from ``derivation/derive_nonlinear.py`` (Kane's equations over all
eight coordinate rates, with the contact constraints left as A(q) u = 0 and
A u' + b = 0; the generated twin is ``_generated_nonlinear.py``). This module does the
numerical part the Rust plant (``rust/src/models/nonlinear/whipple.rs``) does, written
independently and for clarity: pitch from the front contact's height by Newton's
method, the dependent rates from the constraints, and the equations projected onto the
independent rates (roll, steer, rear wheel), which removes the contact forces.

State, 11 entries: ``[x, y, yaw, roll, pitch, steer, rear_wheel, front_wheel,
roll_rate, steer_rate, rear_wheel_rate]`` (m, rad, rad/s; benchmark axes, x forward, y
right, z down; the rear wheel turns at -v/rR when rolling forward upright).
Inputs, 4 entries: ``[roll_torque, steer_torque, drive_torque, lateral_force]``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
import numpy.typing as npt

from . import _generated_nonlinear as gen

__all__ = [
    "INDEPENDENT",
    "DEPENDENT",
    "solve_pitch",
    "rates",
    "evaluate",
    "energy",
    "linearised",
]

#: Positions of the independent rates (roll, steer, rear wheel) among the eight.
INDEPENDENT = (3, 5, 6)
#: Positions of the dependent rates (x, y, yaw, pitch, front wheel) among the eight.
DEPENDENT = (0, 1, 2, 4, 7)


def solve_pitch(p: Mapping[str, float], roll: float, steer: float, guess: float = 0.0) -> float:
    """The pitch [rad] at which the front wheel touches the ground, by Newton's method."""
    q = np.zeros(8)
    q[3], q[4], q[5] = roll, guess, steer
    for _ in range(50):
        h, dh = gen.height(p, q)
        step = h / dh
        q[4] -= step
        if abs(step) < 1e-15 * max(1.0, abs(q[4])):
            return float(q[4])
    h, _ = gen.height(p, q)
    if abs(h) < 1e-13:
        return float(q[4])
    raise ValueError(f"no pitch satisfies the front contact at roll={roll}, steer={steer}")


def rates(p: Mapping[str, float], q: np.ndarray, independent: npt.ArrayLike) -> np.ndarray:
    """All eight coordinate rates from the three independent ones, on the constraint."""
    a = gen.constraint(p, q)
    ind, dep = list(INDEPENDENT), list(DEPENDENT)
    u = np.zeros(8)
    u[ind] = independent
    u[dep] = np.linalg.solve(a[:, dep], -a[:, ind] @ u[ind])
    return u


def evaluate(
    p: Mapping[str, float],
    state: npt.ArrayLike,
    inputs: npt.ArrayLike,
    speed: str = "held",
) -> tuple[np.ndarray, float, float]:
    """The state's time derivative (11 entries), the solved pitch [rad] and the drive
    torque [N m]. ``speed="held"``: the drive torque is what keeps the rear wheel's
    rate constant (the drive-torque input is ignored); ``"free"``: the input's."""
    values = np.asarray(state, dtype=float)
    q = values[:8].copy()
    q[4] = solve_pitch(p, q[3], q[5], q[4])
    u = rates(p, q, values[8:])
    a = gen.constraint(p, q)
    ind, dep = list(INDEPENDENT), list(DEPENDENT)
    solve_dep = np.linalg.solve
    # u = C u_ind, u' = C u_ind' + d with A_dep d_dep = -b.
    c = np.zeros((8, 3))
    c[ind, :] = np.eye(3)
    c[dep, :] = solve_dep(a[:, dep], -a[:, ind])
    d = np.zeros(8)
    d[dep] = solve_dep(a[:, dep], -gen.bias(p, q, u))
    forces = np.array(inputs, dtype=float)
    if speed == "held":
        forces[2] = 0.0
    elif speed != "free":
        raise ValueError(f"speed = {speed!r}: must be 'held' or 'free'")
    m = gen.mass(p, q)
    f = gen.forcing(p, q, u, forces)
    m_red = c.T @ m @ c
    rhs = c.T @ (f - m @ d)
    if speed == "held":
        # The drive torque's generalised force per newton metre, from the forcing's
        # linearity in the inputs.
        unit = np.zeros(4)
        unit[2] = 1.0
        drive = c.T @ (gen.forcing(p, q, u, unit) - gen.forcing(p, q, u, np.zeros(4)))
        # Unknowns: roll and steer accelerations, the drive torque.
        system = np.column_stack([m_red[:, 0], m_red[:, 1], -drive])
        roll_acc, steer_acc, torque = np.linalg.solve(system, rhs)
        acc = np.array([roll_acc, steer_acc, 0.0])
    else:
        acc = np.linalg.solve(m_red, rhs)
        torque = float(forces[2])
    derivative = np.concatenate([u, acc])
    return derivative, float(q[4]), float(torque)


def full_accelerations(
    p: Mapping[str, float], state: npt.ArrayLike, inputs: npt.ArrayLike, speed: str = "held"
) -> np.ndarray:
    """All eight coordinates' second derivatives (for comparison with published tables)."""
    derivative, pitch, _ = evaluate(p, state, inputs, speed)
    values = np.asarray(state, dtype=float)
    q = values[:8].copy()
    q[4] = pitch
    u = derivative[:8]
    a = gen.constraint(p, q)
    ind, dep = list(INDEPENDENT), list(DEPENDENT)
    udot = np.zeros(8)
    udot[ind] = derivative[8:]
    udot[dep] = np.linalg.solve(a[:, dep], -a[:, ind] @ udot[ind] - gen.bias(p, q, u))
    return udot


def energy(p: Mapping[str, float], state: npt.ArrayLike) -> float:
    """Total mechanical energy [J] of a state (pitch and dependent rates solved)."""
    values = np.asarray(state, dtype=float)
    q = values[:8].copy()
    q[4] = solve_pitch(p, q[3], q[5], q[4])
    return float(gen.energy(p, q, rates(p, q, values[8:]))[0])


def upright_state(p: Mapping[str, float], speed: float) -> np.ndarray:
    """Upright straight running at ``speed`` [m/s]."""
    state = np.zeros(11)
    state[10] = -speed / p["rR"]
    return state


def linearised(
    p: Mapping[str, float], speed: float, h: float = 1e-3
) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) about upright straight running with the speed held, in the Whipple
    model's order: states [roll, steer, roll_rate, steer_rate], inputs [roll_torque,
    steer_torque]; fourth-order central differences."""
    base = upright_state(p, speed)
    index = [3, 5, 8, 9]

    def f(x: np.ndarray, inputs: np.ndarray) -> np.ndarray:
        state = base.copy()
        state[index] = x
        derivative, _, _ = evaluate(p, state, inputs)
        return derivative[index]

    def derivative(g: Callable[[float], np.ndarray]) -> np.ndarray:
        return (-g(2 * h) + 8 * g(h) - 8 * g(-h) + g(-2 * h)) / (12 * h)

    def column(j: int, of_input: bool) -> np.ndarray:
        e = np.zeros(4)
        e[j] = 1.0

        def g(step: float) -> np.ndarray:
            if of_input:
                return f(np.zeros(4), step * e)
            return f(step * e, np.zeros(4))

        return derivative(g)

    a = np.column_stack([column(j, False) for j in range(4)])
    b = np.column_stack([column(j, True) for j in range(2)])
    return a, b
