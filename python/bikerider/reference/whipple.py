"""NumPy reference for the Whipple benchmark bicycle (Meijaard et al. 2007).

Everything here follows the paper's Appendix A term by term; eigenvalues come from
LAPACK (``numpy.linalg.eigvals``), and the critical speeds from polynomial
conditions on the characteristic polynomial rather than from eigenvalue tracking:

- capsize: a real eigenvalue crosses zero where det K(v) = det(g K0 + v^2 K2) = 0;
- weave: a complex pair crosses the imaginary axis where the Hurwitz determinant
  a1 a2 a3 - a0 a3^2 - a1^2 a4 of the quartic characteristic polynomial vanishes;
- the double root where two real eigenvalues merge into the weave pair, by
  bisection on whether a complex pair exists.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from numpy.polynomial import Polynomial

__all__ = [
    "BENCHMARK",
    "canonical_matrices",
    "characteristic_coefficients",
    "critical_speeds",
    "eigenvalues",
    "is_physical",
    "state_space",
]

#: Meijaard et al. (2007), Table 1.
BENCHMARK: dict[str, float] = {
    "w": 1.02,
    "c": 0.08,
    "lam": math.pi / 10.0,
    "g": 9.81,
    "rR": 0.3,
    "mR": 2.0,
    "IRxx": 0.0603,
    "IRyy": 0.12,
    "xB": 0.3,
    "zB": -0.9,
    "mB": 85.0,
    "IBxx": 9.2,
    "IByy": 11.0,
    "IBzz": 2.8,
    "IBxz": 2.4,
    "xH": 0.9,
    "zH": -0.7,
    "mH": 4.0,
    "IHxx": 0.05892,
    "IHyy": 0.06,
    "IHzz": 0.00708,
    "IHxz": -0.00756,
    "rF": 0.35,
    "mF": 3.0,
    "IFxx": 0.1405,
    "IFyy": 0.28,
}


def is_physical(p: Mapping[str, float]) -> bool:
    """Whether a parameter set is physically valid, by the same rules as the core's
    errors: finite values, positive w and g, wheel radii positive or zero with zero
    spin inertia, non-negative masses with a positive total, |lam| < pi/2, and
    every inertia tensor positive semi-definite. (The core also bounds magnitudes,
    and only warns about tensors that break the triangle inequality.)"""
    if any(not math.isfinite(float(v)) for v in p.values()):
        return False
    if min(p["w"], p["g"]) <= 0.0 or min(p["rR"], p["rF"]) < 0.0:
        return False
    if (p["rR"] == 0.0 and p["IRyy"] != 0.0) or (p["rF"] == 0.0 and p["IFyy"] != 0.0):
        return False
    masses = [p["mR"], p["mB"], p["mH"], p["mF"]]
    if min(masses) < 0.0 or sum(masses) <= 0.0 or abs(p["lam"]) >= math.pi / 2:
        return False
    tensors = {
        "R": np.diag([p["IRxx"], p["IRyy"], p["IRxx"]]),
        "F": np.diag([p["IFxx"], p["IFyy"], p["IFxx"]]),
        "B": np.array([[p["IBxx"], 0, p["IBxz"]], [0, p["IByy"], 0], [p["IBxz"], 0, p["IBzz"]]]),
        "H": np.array([[p["IHxx"], 0, p["IHxz"]], [0, p["IHyy"], 0], [p["IHxz"], 0, p["IHzz"]]]),
    }
    for tensor in tensors.values():
        principal = np.linalg.eigvalsh(tensor)
        if principal.min() < -1e-12 * max(principal.max(), 0.0):
            return False
    return True


def canonical_matrices(
    p: Mapping[str, float],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """M, C1, K0, K2 of M q'' + v C1 q' + (g K0 + v^2 K2) q = f, q = [roll, steer]."""
    w, c, lam = p["w"], p["c"], p["lam"]
    rR, mR, IRxx, IRyy = p["rR"], p["mR"], p["IRxx"], p["IRyy"]
    xB, zB, mB = p["xB"], p["zB"], p["mB"]
    IBxx, IBzz, IBxz = p["IBxx"], p["IBzz"], p["IBxz"]
    xH, zH, mH = p["xH"], p["zH"], p["mH"]
    IHxx, IHzz, IHxz = p["IHxx"], p["IHzz"], p["IHxz"]
    rF, mF, IFxx, IFyy = p["rF"], p["mF"], p["IFxx"], p["IFyy"]
    IRzz, IFzz = IRxx, IFxx  # axisymmetric wheels

    # Total mass and centre of mass, inertia of the whole bicycle about the rear
    # contact point (A.1-A.4 in the paper's numbering of Appendix A).
    mT = mR + mB + mH + mF
    xT = (xB * mB + xH * mH + w * mF) / mT
    zT = (-rR * mR + zB * mB + zH * mH - rF * mF) / mT
    ITxx = IRxx + IBxx + IHxx + IFxx + mR * rR**2 + mB * zB**2 + mH * zH**2 + mF * rF**2
    ITxz = IBxz + IHxz - mB * xB * zB - mH * xH * zH + mF * w * rF
    ITzz = IRzz + IBzz + IHzz + IFzz + mB * xB**2 + mH * xH**2 + mF * w**2

    # Front assembly: front frame plus front wheel.
    mA = mH + mF
    if mA > 0:
        xA = (xH * mH + w * mF) / mA
        zA = (zH * mH - rF * mF) / mA
    else:
        xA, zA = w, 0.0
    IAxx = IHxx + IFxx + mH * (zH - zA) ** 2 + mF * (rF + zA) ** 2
    IAxz = IHxz - mH * (xH - xA) * (zH - zA) + mF * (w - xA) * (rF + zA)
    IAzz = IHzz + IFzz + mH * (xH - xA) ** 2 + mF * (w - xA) ** 2

    # Distance of the front assembly's centre of mass ahead of the steer axis and
    # its moments about the steer axis.
    uA = (xA - w - c) * math.cos(lam) - zA * math.sin(lam)
    IAll = (
        mA * uA**2
        + IAxx * math.sin(lam) ** 2
        + 2 * IAxz * math.sin(lam) * math.cos(lam)
        + IAzz * math.cos(lam) ** 2
    )
    IAlx = -mA * uA * zA + IAxx * math.sin(lam) + IAxz * math.cos(lam)
    IAlz = mA * uA * xA + IAxz * math.sin(lam) + IAzz * math.cos(lam)

    mu = c / w * math.cos(lam)  # trail ratio
    # Gyrostatic coefficients; a wheel without radius or spin inertia (the
    # two-mass-skate bicycle of Kooijman et al. 2011) has none: I/r -> 0 with I = 0.
    SR = IRyy / rR if IRyy != 0.0 else 0.0
    SF = IFyy / rF if IFyy != 0.0 else 0.0
    ST = SR + SF
    SA = mA * uA + mu * mT * xT  # static moment term

    M = np.array(
        [
            [ITxx, IAlx + mu * ITxz],
            [IAlx + mu * ITxz, IAll + 2 * mu * IAlz + mu**2 * ITzz],
        ]
    )
    K0 = np.array([[mT * zT, -SA], [-SA, -SA * math.sin(lam)]])
    K2 = np.array(
        [
            [0.0, (ST - mT * zT) / w * math.cos(lam)],
            [0.0, (SA + SF * math.sin(lam)) / w * math.cos(lam)],
        ]
    )
    C1 = np.array(
        [
            [0.0, mu * ST + SF * math.cos(lam) + ITxz / w * math.cos(lam) - mu * mT * zT],
            [
                -(mu * ST + SF * math.cos(lam)),
                IAlz / w * math.cos(lam) + mu * (SA + ITzz / w * math.cos(lam)),
            ],
        ]
    )
    return M, C1, K0, K2


def state_space(p: Mapping[str, float], speed: float) -> tuple[np.ndarray, np.ndarray]:
    """A, B for x = [roll, steer, roll rate, steer rate], u = [roll torque, steer torque]."""
    return _state_space(canonical_matrices(p), p["g"], speed)


def _state_space(
    matrices: tuple[np.ndarray, ...], g: float, speed: float
) -> tuple[np.ndarray, np.ndarray]:
    M, C1, K0, K2 = matrices
    Minv = np.linalg.inv(M)
    K = g * K0 + speed**2 * K2
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Minv @ K, -Minv @ (speed * C1)]])
    B = np.vstack([np.zeros((2, 2)), Minv])
    return A, B


def _sorted(values: np.ndarray) -> np.ndarray:
    return values[np.lexsort((values.imag, values.real))]


def eigenvalues(p: Mapping[str, float], speeds: np.ndarray) -> np.ndarray:
    """Eigenvalues at each speed, shape (n, 4), sorted by real then imaginary part."""
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    matrices = canonical_matrices(p)
    return np.array(
        [_sorted(np.linalg.eigvals(_state_space(matrices, p["g"], v)[0])) for v in speeds]
    )


def characteristic_coefficients(p: Mapping[str, float]) -> list[Polynomial]:
    """Coefficients a0..a4 of det(M s^2 + v C1 s + g K0 + v^2 K2) = sum a_k s^k,
    each a polynomial in the speed v."""
    M, C1, K0, K2 = canonical_matrices(p)
    g = p["g"]
    v = Polynomial([0.0, 1.0])

    # Entry (i, j) of the polynomial matrix, as [s^0, s^1, s^2] coefficients in v.
    def entry(i: int, j: int) -> list[Polynomial]:
        return [g * K0[i, j] + v**2 * K2[i, j], v * C1[i, j], Polynomial([M[i, j]])]

    def times(a: list[Polynomial], b: list[Polynomial]) -> list[Polynomial]:
        out = [Polynomial([0.0]) for _ in range(len(a) + len(b) - 1)]
        for i, ai in enumerate(a):
            for j, bj in enumerate(b):
                out[i + j] = out[i + j] + ai * bj
        return out

    d1 = times(entry(0, 0), entry(1, 1))
    d2 = times(entry(0, 1), entry(1, 0))
    return [x - y for x, y in zip(d1, d2, strict=True)]


def _polished_roots(poly: Polynomial, lo: float, hi: float) -> list[float]:
    """Real roots of a polynomial in [lo, hi], polished by Newton steps."""
    dpoly = poly.deriv()
    roots = []
    for r in poly.roots():
        if abs(r.imag) > 1e-6 * max(1.0, abs(r.real)) or not lo <= r.real <= hi:
            continue
        x = r.real
        for _ in range(5):
            slope = dpoly(x)
            if slope == 0:
                break
            x -= poly(x) / slope
        roots.append(float(x))
    return sorted(roots)


def critical_speeds(p: Mapping[str, float], max_speed: float = 20.0) -> dict[str, float | None]:
    """Weave speed (first speed where the oscillatory pair turns stable), capsize speed
    (first speed where a real eigenvalue turns positive) and the speed of the real
    double root where the weave pair forms, in [0, max_speed]."""
    a0, a1, a2, a3, a4 = characteristic_coefficients(p)
    matrices = canonical_matrices(p)
    # Side probes that tell a crossing's direction; at v = 0 every odd coefficient
    # vanishes, so the Hurwitz determinant has a spurious root there.
    probe = 1e-6

    def eig(v: float) -> np.ndarray:
        return np.linalg.eigvals(_state_space(matrices, p["g"], v)[0])

    def complex_max_real(v: float) -> float:
        lam = eig(v)
        osc = lam[np.abs(lam.imag) > 1e-9]
        return float(osc.real.max()) if osc.size else math.nan

    weave = None
    for v in _polished_roots(a1 * a2 * a3 - a0 * a3**2 - a1**2 * a4, 2 * probe, max_speed):
        if complex_max_real(v - probe) > 0 > complex_max_real(v + probe):
            weave = v
            break

    def crossing_root(v: float) -> tuple[float, bool]:
        """The eigenvalue nearest zero, if real, and whether it is the largest real one."""
        lam = eig(v)
        nearest = lam[np.argmin(np.abs(lam))]
        if abs(nearest.imag) > 1e-9:
            return math.nan, False
        real = lam[np.abs(lam.imag) <= 1e-9].real
        return float(nearest.real), bool(nearest.real >= real.max())

    # Capsize: det K(v) = 0 puts a real root at zero; it counts where that root
    # is real on both sides, goes from negative to positive and is then the
    # largest real root (a weave pair splitting right next to zero is no capsize).
    capsize = None
    for v in _polished_roots(a0, 2 * probe, max_speed):
        before, _ = crossing_root(v - probe)
        after, largest = crossing_root(v + probe)
        if before < 0 < after and largest:
            capsize = v
            break

    def has_pair(v: float) -> bool:
        return bool(np.any(np.abs(eig(v).imag) > 0))

    merge = None
    grid = np.linspace(0.0, max_speed, int(max_speed / 0.01) + 1)
    stack = np.array([_state_space(matrices, p["g"], v)[0] for v in grid])
    flags = list(np.any(np.abs(np.linalg.eigvals(stack).imag) > 0, axis=1))
    for k in range(1, len(grid)):
        if not flags[k - 1] and flags[k]:
            lo, hi = grid[k - 1], grid[k]
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                lo, hi = (lo, mid) if has_pair(mid) else (mid, hi)
            merge = float(0.5 * (lo + hi))
            break
    return {"weave": weave, "capsize": capsize, "merge": merge}
