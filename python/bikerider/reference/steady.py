"""NumPy reference for the steady turns of the Whipple bicycle, linear and nonlinear,
and the linear range they imply (the core's ``rust/src/steady_turn.rs``), written
independently: the linear turn from the canonical matrices by hand, the nonlinear
one by SciPy's ``fsolve`` on the reference nonlinear equations
(:mod:`bikerider.reference.nonlinear`) continued in the lateral acceleration from
upright, and the range's edges by ``brentq``.

A steady turn at speed v and lateral acceleration a (v × yaw rate, positive right):
roll, steer constant, their rates zero, the rear wheel's rate -v/rR.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence

import numpy as np
from scipy.optimize import brentq, fsolve

from . import nonlinear as ref
from . import whipple as ref_whipple

__all__ = ["linear_turn", "nonlinear_turn", "linear_range", "benchmark_small_angle_limit"]


def linear_turn(p: Mapping[str, float], v: float, a: float) -> np.ndarray:
    """[roll, steer, steer torque] of the linear Whipple model: K(v) q = [0, T] with
    the no-slip yaw rate v steer cos(lam) / w = a / v."""
    _, _, k0, k2 = ref_whipple.canonical_matrices(p)
    k = p["g"] * k0 + v**2 * k2
    steer = a * p["w"] / (v**2 * np.cos(p["lam"]))
    roll = -k[0, 1] * steer / k[0, 0]
    return np.array([roll, steer, k[1, 0] * roll + k[1, 1] * steer])


def _equations(p: Mapping[str, float], v: float, a: float, z: np.ndarray) -> np.ndarray:
    state = ref.upright_state(p, v)
    state[3], state[5] = z[0], z[1]
    state[4] = ref.solve_pitch(p, z[0], z[1])
    derivative, _, _ = ref.evaluate(p, state, [0.0, z[2], 0.0, 0.0])
    return np.array([derivative[8], derivative[9], derivative[2] - a / v])


def _solve(p: Mapping[str, float], v: float, a: float, start: np.ndarray) -> np.ndarray:
    z, info, _, message = fsolve(
        lambda x: _equations(p, v, a, x), start, xtol=1e-12, full_output=True
    )
    # fsolve may stop short of xtol at rounding level: judge it by the residual.
    if np.abs(info["fvec"]).max() > 1e-11:
        raise ValueError(f"no steady turn at v = {v} m/s, a = {a} m/s²: {message}")
    return np.asarray(z)


def nonlinear_turn(
    p: Mapping[str, float], v: float, a: float, start: np.ndarray | None = None, steps: int = 8
) -> np.ndarray:
    """[roll, steer, steer torque] of the nonlinear Whipple bicycle by ``fsolve``: from
    ``start`` (a nearby turn), or from upright over ``steps`` equal steps of a."""
    if start is not None:
        return _solve(p, v, a, start)
    z = np.zeros(3)
    for k in range(1, steps + 1):
        z = _solve(p, v, a * k / steps, z)
    return z


def linear_range(
    p: Mapping[str, float],
    speeds: Sequence[float],
    tolerance: float = 0.02,
    max_lateral_acceleration: float = 9.81,
    step: float = 0.01 * 9.81,
) -> float:
    """The smallest nonlinear steady roll [rad], over the speeds and over roll,
    steer angle and steer torque, at which the linear value first differs from the
    nonlinear by ``tolerance`` of the nonlinear (searched in steps of ``step`` from
    0, the edge then by ``brentq``)."""
    rolls = []
    for v in speeds:
        unit = linear_turn(p, v, 1.0)
        low, z_low = 0.0, np.zeros(3)
        left = [0, 1, 2]
        while left and low < max_lateral_acceleration:
            high = min(low + step, max_lateral_acceleration)
            z_high = nonlinear_turn(p, v, high, start=z_low)
            for k in list(left):
                if abs(unit[k] * high - z_high[k]) <= tolerance * abs(z_high[k]):
                    continue

                def excess(
                    a: float,
                    k: int = k,
                    z0: np.ndarray = z_low,
                    v: float = v,
                    unit: np.ndarray = unit,
                ) -> float:
                    z = nonlinear_turn(p, v, a, start=z0)
                    return float(abs(unit[k] * a - z[k]) - tolerance * abs(z[k]))

                start = 1e-6 * step if low == 0.0 else low
                edge = brentq(excess, start, high, xtol=1e-10)
                rolls.append(abs(nonlinear_turn(p, v, edge, start=z_low)[0]))
                left.remove(k)
            low, z_low = high, z_high
    if not rolls:
        raise ValueError("the linear turns stay within the tolerance up to the largest a")
    return float(min(rolls))


@functools.cache
def benchmark_small_angle_limit() -> float:
    """The small-angle flag's bound: :func:`linear_range` of the benchmark bicycle at
    4 and 7 m/s, 2 %, rounded to 6 decimals as the core's documented constant."""
    return round(linear_range(ref_whipple.BENCHMARK, (4.0, 7.0)), 6)
