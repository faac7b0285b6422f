"""NumPy/SciPy reference of the crossover rider's gain design and handling-quality
metric (Hess, Moore & Hubbard 2012; HumanControl), written from docs/crossover.rst
independently of the Rust core: dense complex solves per frequency instead of the
core's Hessenberg form, SciPy's ``brentq`` instead of the core's Brent, NumPy's
eigenvalues for stability.

Two procedures for the inner loops' 10 dB criterion:

* ``method="continuous"`` (the project's): the peak and the flat point below it
  (the local minimum of d|T|/d ln ω) refined from the analytic frequency response,
  the gain by a bracketed root search;
* ``method="humancontrol"``: HumanControl's own grid procedure (``delta_mag_closed``
  on ``logspace(-2, 2, 1000)`` with first and second differences, the outer
  crossovers by linear interpolation on ``logspace(-1, 2, 1000)``), its root
  polished from the continuous gain, to show how much of a difference from
  HumanControl's gains file comes from its grid.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import brentq

__all__ = [
    "LoopPlant",
    "design",
    "handling_quality",
    "loop_plant",
    "peak_ratio",
]

#: Grid locating the inner loops' peak and flat point [rad/s] (the core's).
GRID = np.logspace(-2.0, 2.0, 401)
#: HumanControl's grid of the inner-loop criterion.
HC_GRID = np.logspace(-2.0, 2.0, 1000)
#: HumanControl's grid of the outer-loop crossover interpolation.
HC_OPEN_GRID = np.logspace(-1.0, 2.0, 1000)
#: Gain scan: |k| = scale * 10**e, e from -SCAN_DECADES to +SCAN_DECADES.
SCAN_DECADES = 4.0
SCAN_PER_DECADE = 10
#: The φ̇ loop's flat point when no local slope minimum exists [rad/s].
ROLL_RATE_FALLBACK = 3.0
#: Handling-quality filter and level bounds (HumanControl; Hess et al. 2012).
HQM_FILTER = 20.0
LOOPS = ("delta", "roll_rate", "roll", "heading", "lateral")


@dataclass
class LoopPlant:
    """The bicycle with the neuromuscular low pass, heading and lateral position:
    z' = A z + b u + d f, outputs C z = [δ, φ̇, φ, ψ, y_Q]."""

    a: np.ndarray
    b: np.ndarray
    d: np.ndarray
    c: np.ndarray
    states: list[str]
    active: tuple[int, ...]


def loop_plant(
    a_m: np.ndarray,
    b_m: np.ndarray,
    states: Sequence[str],
    inputs: Sequence[str],
    bicycle: Mapping[str, float],
    speed: float,
    control_input: str = "steer",
    frequency: float = 30.0,
    damping: float = 0.707,
) -> LoopPlant:
    """The loop plant of a linear model x' = a_m x + b_m u at ``speed``.

    The yaw rate is the state ``yaw_rate`` or the no-slip r = (v δ + c δ̇) cos λ / w;
    the rear contact's lateral velocity the state ``lateral_velocity`` or 0; ψ' = r,
    y' = v ψ + u; the front contact y_Q = y + w ψ − c cos λ δ (HumanControl's
    output 18 of ``whipple_pull_force_abcd``, linearised)."""
    states = list(states)
    n = len(states)
    lam, c, w = bicycle["lam"], bicycle["c"], bicycle["w"]
    yaw = np.zeros(n)
    if "yaw_rate" in states:
        yaw[states.index("yaw_rate")] = 1.0
    else:
        yaw[states.index("steer")] = speed * math.cos(lam) / w
        yaw[states.index("steer_rate")] = c * math.cos(lam) / w
    lateral = np.zeros(n)
    if "lateral_velocity" in states:
        lateral[states.index("lateral_velocity")] = 1.0
    if control_input == "steer":
        column = list(inputs).index("steer_torque")
    else:
        column = next(list(inputs).index(x) for x in ("roll_torque", "lean_torque") if x in inputs)
    size = n + 4
    a = np.zeros((size, size))
    a[:n, :n] = a_m
    a[:n, n] = b_m[:, column]
    a[n, n + 1] = 1.0
    a[n + 1, n] = -(frequency**2)
    a[n + 1, n + 1] = -2.0 * damping * frequency
    a[n + 2, :n] = yaw
    a[n + 3, :n] = lateral
    a[n + 3, n + 2] = speed
    b = np.zeros(size)
    b[n + 1] = frequency**2
    d = np.zeros((size, 0))
    if "lateral_force" in inputs:
        d = np.zeros((size, 1))
        d[:n, 0] = b_m[:, list(inputs).index("lateral_force")]
    out = np.zeros((5, size))
    out[0, states.index("steer")] = 1.0
    out[1, states.index("roll_rate")] = 1.0
    out[2, states.index("roll")] = 1.0
    out[3, n + 2] = 1.0
    out[4, n + 3] = 1.0
    out[4, n + 2] = w
    out[4, states.index("steer")] = -c * math.cos(lam)
    active = (0, 1, 2, 3, 4) if control_input == "steer" else (1, 2, 3, 4)
    names = [*states, "applied_torque", "applied_torque_rate", "heading", "lateral_position"]
    return LoopPlant(a, b, d, out, names, active)


def _responses(plant: LoopPlant, omegas: np.ndarray) -> tuple[np.ndarray, ...]:
    """H(jω) of the five outputs from u, and its first and second derivatives
    with respect to ln ω: with s = jω, dH/d ln ω = s H'(s), d²H/d ln ω² =
    s H'(s) + s² H''(s), H' = −C R² b, H'' = 2 C R³ b, R = (sI − A)⁻¹."""
    n = plant.a.shape[0]
    h = np.empty((5, omegas.size), complex)
    dh = np.empty_like(h)
    ddh = np.empty_like(h)
    for i, omega in enumerate(omegas):
        s = 1j * omega
        m = s * np.eye(n) - plant.a
        x1 = np.linalg.solve(m, plant.b.astype(complex))
        x2 = np.linalg.solve(m, x1)
        x3 = np.linalg.solve(m, x2)
        h[:, i] = plant.c @ x1
        d1 = -(plant.c @ x2)
        d2 = 2.0 * (plant.c @ x3)
        dh[:, i] = s * d1
        ddh[:, i] = s * d1 + s * s * d2
    return h, dh, ddh


def _products(gains: Sequence[float], active: Sequence[int]) -> np.ndarray:
    """P_l = product of the active gains up to loop l (0 for inactive loops)."""
    out = np.zeros(5)
    running = 1.0
    for loop in range(5):
        if loop in active:
            running *= gains[loop]
            out[loop] = running
    return out


def _closed(
    gains: Sequence[float], loop: int, active: Sequence[int], h: tuple[np.ndarray, ...]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """T = s_j / c_j with loops up to j closed, and its ln ω derivatives:
    T = P_j H_j / (1 + Σ_{l ≤ j} P_l H_l)."""
    p = _products(gains, active)
    upto = [q for q in active if q <= loop]
    num = [p[loop] * x[loop] for x in h]
    den = [sum(p[q] * x[q] for q in upto) for x in h]
    den[0] = den[0] + 1.0
    t = num[0] / den[0]
    dt = (num[1] - t * den[1]) / den[0]
    ddt = (num[2] - 2.0 * dt * den[1] - t * den[2]) / den[0]
    return t, dt, ddt


def _magnitude(t: np.ndarray, dt: np.ndarray, ddt: np.ndarray) -> tuple[np.ndarray, ...]:
    """|T| and its first and second derivatives with respect to ln ω."""
    m = np.abs(t)
    dm = np.real(np.conj(t) * dt) / m
    ddm = (np.abs(dt) ** 2 + np.real(np.conj(t) * ddt) - dm**2) / m
    return m, dm, ddm


def _evaluate(
    plant: LoopPlant, gains: Sequence[float], loop: int, log_omega: float
) -> tuple[float, float, float]:
    h = _responses(plant, np.array([math.exp(log_omega)]))
    m, dm, ddm = _magnitude(*_closed(gains, loop, plant.active, h))
    return float(m[0]), float(dm[0]), float(ddm[0])


def _grid_flat(u: np.ndarray, m: np.ndarray, dm: np.ndarray, ddm: np.ndarray, loop: int) -> Any:
    """Locates the peak and the flat point on the grid: (peak index, flat kind,
    flat index) or None without an interior peak."""
    ip = int(np.argmax(m))
    if ip == 0 or ip == m.size - 1:
        return None
    imax = int(np.argmax(ddm[: ip + 1]))
    for i in range(imax, 0, -1):
        if ddm[i - 1] < 0.0 < ddm[i]:
            return ip, "crossing", i
    if loop == 0:
        return ip, "steepest", int(np.argmin(dm[: ip + 1]))
    if math.log(ROLL_RATE_FALLBACK) < u[ip]:
        return ip, "fixed", -1
    return None


def peak_ratio(
    plant: LoopPlant,
    gains: Sequence[float],
    loop: int,
    refine: bool = True,
    grid: tuple[np.ndarray, tuple[np.ndarray, ...]] | None = None,
) -> float:
    """Ratio of the closed loop's resonant peak to the flat part below it (nan
    when there is no interior peak)."""
    if grid is None:
        grid = (GRID, _responses(plant, GRID))
    omegas, h = grid
    u = np.log(omegas)
    m, dm, ddm = _magnitude(*_closed(gains, loop, plant.active, h))
    located = _grid_flat(u, m, dm, ddm, loop)
    if located is None:
        return math.nan
    ip, kind, i = located
    if not refine:
        low = m[i] if kind != "fixed" else _evaluate(plant, gains, loop, math.log(3.0))[0]
        return float(m[ip] / low)

    def slope(x: float) -> float:
        return _evaluate(plant, gains, loop, x)[1]

    def curvature(x: float) -> float:
        return _evaluate(plant, gains, loop, x)[2]

    top = m[ip]
    if dm[ip - 1] > 0.0 > dm[ip + 1]:
        top = _evaluate(plant, gains, loop, brentq(slope, u[ip - 1], u[ip + 1], xtol=1e-12))[0]
    if kind == "crossing":
        flat = brentq(curvature, u[i - 1], u[i], xtol=1e-12)
    elif kind == "steepest":
        if 0 < i < ip and ddm[i - 1] < 0.0 < ddm[i + 1]:
            flat = brentq(curvature, u[i - 1], u[i + 1], xtol=1e-12)
        else:
            flat = u[i]
    else:
        flat = math.log(ROLL_RATE_FALLBACK)
    return float(top / _evaluate(plant, gains, loop, flat)[0])


def _resonance(
    plant: LoopPlant, gains: Sequence[float], loop: int, grid: tuple[np.ndarray, Any]
) -> tuple[float, float]:
    """The sign and magnitude of the gain at which the loop's neuromuscular
    resonance reaches the imaginary axis: at the highest phase crossover of the
    unit-gain open loop L below the neuromuscular frequency (Im L changes sign
    between grid points), 1 + k L = 0 for k = −1/L there."""
    omegas, h = grid
    g = list(gains)
    g[loop] = 1.0
    p = _products(g, plant.active)
    inner = [q for q in plant.active if q < loop]
    den = 1.0 + sum(p[q] * h[0][q] for q in inner)
    unit = p[loop] * h[0][loop] / den
    n = plant.a.shape[0]
    omega_nm = math.sqrt(-plant.a[n - 3, n - 4])
    crossings = [
        i
        for i in range(omegas.size - 1)
        if omegas[i + 1] < omega_nm and (unit[i].imag < 0.0) != (unit[i + 1].imag < 0.0)
    ]
    if not crossings:
        raise ValueError(
            f"the {LOOPS[loop]} loop has no phase crossover below the neuromuscular frequency"
        )
    i = crossings[-1]
    t = unit[i].imag / (unit[i].imag - unit[i + 1].imag)
    at = unit[i] + t * (unit[i + 1] - unit[i])
    return -math.copysign(1.0, at.real), 1.0 / abs(at.real)


def _closed_matrix(plant: LoopPlant, gains: Sequence[float], upto: int) -> np.ndarray:
    p = _products(gains, plant.active)
    rows = sum((p[q] * plant.c[q] for q in plant.active if q <= upto), np.zeros(plant.a.shape[0]))
    return plant.a - np.outer(plant.b, rows)


def _stable(a: np.ndarray) -> bool:
    """No eigenvalue in the closed right half plane, bar the pure integrators of
    an open outer loop (eigenvalues within 1e-9 of zero)."""
    values = np.linalg.eigvals(a)
    return bool(np.all((values.real < 0.0) | (np.abs(values) < 1e-9)))


def _unit_open(plant: LoopPlant, gains: Sequence[float], loop: int, omega: float) -> complex:
    h = _responses(plant, np.array([omega]))
    g = list(gains)
    g[loop] = 1.0
    p = _products(g, plant.active)
    inner = [q for q in plant.active if q < loop]
    den = 1.0 + sum(p[q] * h[0][q, 0] for q in inner)
    return complex(p[loop] * h[0][loop, 0] / den)


def _inner_gain(
    plant: LoopPlant, gains: list[float], loop: int, target: float, method: str
) -> float:
    grid = (GRID, _responses(plant, GRID))
    sign, critical = _resonance(plant, gains, loop, grid)
    scale = 1.0 / abs(_unit_open(plant, gains, loop, 30.0))
    exponents = np.arange(-SCAN_DECADES, SCAN_DECADES + 1e-9, 1.0 / SCAN_PER_DECADE)

    def excess(k: float, refine: bool) -> float:
        g = list(gains)
        g[loop] = k
        r = peak_ratio(plant, g, loop, refine=refine, grid=grid)
        return -1.0 if math.isnan(r) else r - target

    candidates = sign * scale * 10.0**exponents
    values = np.array([excess(k, False) for k in candidates])
    # The rising crossing of the target at the largest gain: just below the
    # gain at which the neuromuscular resonance reaches the imaginary axis (the
    # ratio's pole), above which the ratio only falls.
    rising = [
        i
        for i in range(len(values) - 1)
        if values[i] < 0.0 <= values[i + 1] and abs(candidates[i]) < critical
    ]
    if not rising:
        raise ValueError(f"no {LOOPS[loop]} gain meets the peak criterion")
    i = rising[-1]
    top = len(values) - 1
    # The refined ratio's crossing can lie just outside the grid's bracket:
    # widen it until the refined ratio changes sign across it.
    i_lo, i_hi = i, i + 1
    while excess(candidates[i_lo], True) >= 0.0:
        if i_lo == 0:
            raise ValueError(f"no {LOOPS[loop]} gain meets the peak criterion (refinement)")
        i_lo -= 1
    while excess(candidates[i_hi], True) < 0.0:
        if i_hi >= top:
            raise ValueError(f"no {LOOPS[loop]} gain meets the peak criterion (refinement)")
        i_hi += 1
    lo, hi = candidates[i_lo], candidates[i_hi]
    k = brentq(lambda x: excess(x, True), lo, hi, xtol=1e-14 * abs(hi), rtol=1e-14)
    # A jump of the ratio across the target (the peak ceasing to be interior,
    # the flat point switching minima) is no gain meeting the criterion.
    miss = excess(k, True)
    if not abs(miss) <= 1e-6 * target:
        raise ValueError(f"the {LOOPS[loop]} loop's peak ratio jumps across the target at {k}")
    if method == "humancontrol":
        k = _humancontrol_polish(plant, gains, loop, k, target)
    return float(k)


def _humancontrol_ratio(plant: LoopPlant, gains: Sequence[float], loop: int, hc: Any) -> float:
    """HumanControl's ``delta_mag_closed`` ratio on its grid (differences of |T|)."""
    t, _, _ = _closed(gains, loop, plant.active, hc)
    mag = np.abs(t)
    ip = int(np.argmax(mag))
    trunc = mag[: ip + 1]
    dmag = np.concatenate([[0.0], np.diff(trunc)])
    ddmag = np.concatenate([[0.0], np.diff(dmag)])
    imax = int(np.argmax(ddmag))
    found = 0
    for i in range(imax, 0, -1):
        if ddmag[i - 1] < 0.0 and ddmag[i] > 0.0:
            found = i
            break
    if found == 0:
        if loop == 0:
            found = int(np.argmin(dmag))
        else:
            found = int(np.argmin(np.abs(ROLL_RATE_FALLBACK - HC_GRID[: ip + 1])))
    return float(mag[ip] / trunc[found])


def _humancontrol_polish(
    plant: LoopPlant, gains: Sequence[float], loop: int, start: float, target: float
) -> float:
    """HumanControl's root of its grid ratio nearest the continuous gain (its
    ``fzero`` from a nearby guess). The grid ratio jumps where the peak or the
    flat point moves to the next grid point, so the sign change is located on a
    fine scan 2 % either side, then narrowed by Brent."""
    hc = _responses(plant, HC_GRID)

    def f(k: float) -> float:
        g = list(gains)
        g[loop] = k
        return _humancontrol_ratio(plant, g, loop, hc) - target

    ks = start * (1.0 + np.linspace(-0.02, 0.02, 401))
    values = [f(k) for k in ks]
    best: tuple[float, float] | None = None
    for i in range(len(ks) - 1):
        if np.sign(values[i]) != np.sign(values[i + 1]):
            if best is None or abs(ks[i] - start) < abs(best[0] - start):
                best = (ks[i], ks[i + 1])
    if best is None:
        raise ValueError(
            f"HumanControl's grid ratio of the {LOOPS[loop]} loop has no root near {start}"
        )
    lo, hi = best
    try:
        return float(brentq(f, lo, hi, xtol=1e-12 * abs(start)))
    except ValueError:
        return float(0.5 * (lo + hi))


def design(
    plant: LoopPlant,
    crossovers: Sequence[float] = (2.0, 1.0, 0.5),
    target: float = math.sqrt(10.0),
    method: str = "continuous",
) -> list[float]:
    """The five gains [kδ, kφ̇, kφ, kψ, kY] by successive loop closure (kδ = 1
    with roll input, HumanControl's gains-file value)."""
    gains = [1.0] * 5
    for loop in plant.active:
        if loop <= 1:
            gains[loop] = _inner_gain(plant, gains, loop, target, method)
            continue
        omega = crossovers[loop - 2]
        if method == "humancontrol":
            hc = _responses(plant, HC_OPEN_GRID)
            g = list(gains)
            g[loop] = 1.0
            p = _products(g, plant.active)
            inner = [q for q in plant.active if q < loop]
            den = 1.0 + sum(p[q] * hc[0][q] for q in inner)
            mag = np.abs(p[loop] * hc[0][loop] / den)
            gains[loop] = float(1.0 / np.interp(omega, HC_OPEN_GRID, mag))
        else:
            gains[loop] = 1.0 / abs(_unit_open(plant, gains, loop, omega))
        # The δ and φ̇ closed loops are unstable (a steer servo and roll-rate
        # damping do not hold the roll angle); from the φ loop on, every closed
        # loop must be.
        if not _stable(_closed_matrix(plant, gains, loop)):
            raise ValueError(f"the closed loop up to the {LOOPS[loop]} loop is unstable")
    return gains


def handling_quality(
    plant: LoopPlant, gains: Sequence[float], omegas: np.ndarray, roll_crossover: float = 2.0
) -> np.ndarray:
    """|HQM(jω)|: δ, φ̇ and φ loops closed, φ_c through 400/(s² + 40 s + 400),
    output (1/kφ)(φ̇ + δ/kφ̇) (roll input: (1/kφ) φ̇); with roll input kφ is first
    rescaled to put the φ loop's crossover at ``roll_crossover``."""
    g = list(gains)
    if plant.active[0] == 1:
        g[2] = 1.0 / abs(_unit_open(plant, g, 2, roll_crossover))
    h = _responses(plant, np.asarray(omegas, float))[0]
    p = _products(g, plant.active)
    den = 1.0 + sum(p[q] * h[q] for q in plant.active if q <= 2)
    phi_dot = p[2] * h[1] / den
    out = phi_dot
    if plant.active[0] == 0:
        out = phi_dot + (p[2] * h[0] / den) / g[1]
    s = 1j * np.asarray(omegas, float)
    filt = HQM_FILTER**2 / (s * s + 2.0 * HQM_FILTER * s + HQM_FILTER**2)
    return np.abs(filt * out / g[2])
