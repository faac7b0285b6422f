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

from collections.abc import Callable, Mapping, Sequence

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


def newton_pitch(
    height: Callable[[float], np.ndarray], roll: float, steer: float, guess: float
) -> float:
    """The pitch [rad] at which ``height(pitch)`` (the front contact's height and its
    pitch derivative) is zero, by Newton's method from ``guess``."""
    pitch = guess
    for _ in range(50):
        h, dh = height(pitch)
        step = h / dh
        pitch -= step
        if abs(step) < 1e-15 * max(1.0, abs(pitch)):
            return float(pitch)
    h, _ = height(pitch)
    if abs(h) < 1e-13:
        return float(pitch)
    raise ValueError(f"no pitch satisfies the front contact at roll={roll}, steer={steer}")


def solve_pitch(p: Mapping[str, float], roll: float, steer: float, guess: float = 0.0) -> float:
    """The pitch [rad] at which the front wheel touches the ground, by Newton's method."""
    q = np.zeros(8)
    q[3], q[5] = roll, steer

    def height(pitch: float) -> np.ndarray:
        q[4] = pitch
        return gen.height(p, q)

    return newton_pitch(height, roll, steer, guess)


def dependent_rates(
    a: np.ndarray, ind: Sequence[int], dep: Sequence[int], independent: npt.ArrayLike
) -> np.ndarray:
    """All coordinate rates from the independent ones, on the constraints ``a``."""
    u = np.zeros(a.shape[1])
    u[list(ind)] = independent
    u[list(dep)] = np.linalg.solve(a[:, list(dep)], -a[:, list(ind)] @ u[list(ind)])
    return u


def rates(p: Mapping[str, float], q: np.ndarray, independent: npt.ArrayLike) -> np.ndarray:
    """All eight coordinate rates from the three independent ones, on the constraint."""
    return dependent_rates(gen.constraint(p, q), INDEPENDENT, DEPENDENT, independent)


def projected(
    a: np.ndarray,
    bias: np.ndarray,
    m: np.ndarray,
    forcing: Callable[[np.ndarray], np.ndarray],
    inputs: np.ndarray,
    ind: Sequence[int],
    dep: Sequence[int],
    drive: int,
    speed: str,
) -> tuple[np.ndarray, float]:
    """Kane's equations ``m u' = forcing(inputs) + A^T lambda`` projected onto the
    independent rates (``ind``, the rear wheel's last): their accelerations and the
    drive torque (``inputs[drive]``). ``speed="held"``: the drive torque is what keeps
    the rear wheel's rate constant (the input's is ignored); ``"free"``: the input's."""
    ind, dep = list(ind), list(dep)
    n, k = a.shape[1], len(ind)
    # u = C u_ind, u' = C u_ind' + d with A_dep d_dep = -b.
    c = np.zeros((n, k))
    c[ind, :] = np.eye(k)
    c[dep, :] = np.linalg.solve(a[:, dep], -a[:, ind])
    d = np.zeros(n)
    d[dep] = np.linalg.solve(a[:, dep], -bias)
    forces = np.array(inputs, dtype=float)
    if speed == "held":
        forces[drive] = 0.0
    elif speed != "free":
        raise ValueError(f"speed = {speed!r}: must be 'held' or 'free'")
    f = forcing(forces)
    m_red = c.T @ m @ c
    rhs = c.T @ (f - m @ d)
    if speed == "free":
        return np.linalg.solve(m_red, rhs), float(forces[drive])
    # The drive torque's generalised force per newton metre, from the forcing's
    # linearity in the inputs.
    unit = np.zeros(len(forces))
    unit[drive] = 1.0
    per_torque = c.T @ (forcing(unit) - forcing(np.zeros(len(forces))))
    # Unknowns: the other independent accelerations, the drive torque.
    system = np.column_stack([m_red[:, :-1], -per_torque])
    solved = np.linalg.solve(system, rhs)
    return np.append(solved[:-1], 0.0), float(solved[-1])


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
    acc, torque = projected(
        gen.constraint(p, q),
        gen.bias(p, q, u),
        gen.mass(p, q),
        lambda forces: gen.forcing(p, q, u, forces),
        np.asarray(inputs, dtype=float),
        INDEPENDENT,
        DEPENDENT,
        2,
        speed,
    )
    derivative = np.concatenate([u, acc])
    return derivative, float(q[4]), torque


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
    return dependent_accelerations(a, gen.bias(p, q, u), INDEPENDENT, DEPENDENT, derivative[8:])


def dependent_accelerations(
    a: np.ndarray, bias: np.ndarray, ind: Sequence[int], dep: Sequence[int], independent: np.ndarray
) -> np.ndarray:
    """All coordinates' second derivatives from the independent ones: A u' + b = 0."""
    ind, dep = list(ind), list(dep)
    udot = np.zeros(a.shape[1])
    udot[ind] = independent
    udot[dep] = np.linalg.solve(a[:, dep], -a[:, ind] @ udot[ind] - bias)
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

    def f(x: np.ndarray, torques: np.ndarray) -> np.ndarray:
        state = base.copy()
        state[index] = x
        derivative, _, _ = evaluate(p, state, [torques[0], torques[1], 0.0, 0.0])
        return derivative[index]

    return central_differences(f, 4, 2, h)


def central_differences(
    f: Callable[[np.ndarray, np.ndarray], np.ndarray], nx: int, nu: int, h: float
) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of ``f(x, u)`` at zero by fourth-order central differences of step h."""

    def column(j: int, of_input: bool) -> np.ndarray:
        e = np.zeros(nu if of_input else nx)
        e[j] = 1.0

        def g(step: float) -> np.ndarray:
            if of_input:
                return f(np.zeros(nx), step * e)
            return f(step * e, np.zeros(nu))

        return (-g(2 * h) + 8 * g(h) - 8 * g(-h) + g(-2 * h)) / (12 * h)

    a = np.column_stack([column(j, False) for j in range(nx)])
    b = np.column_stack([column(j, True) for j in range(nu)])
    return a, b
