"""NumPy reference for the extended benchmark model: the Whipple bicycle whose rear
body is split into the rear frame and the rider's upper torso, an inverted pendulum
hinged to the rear frame about a longitudinal axis (Edelmann et al. 2015, eq. 2-3).

    M q'' + (C0 + v C1) q' + (K0 + v^2 K2) q = E f,
    q = [roll, lean, steer],  f = [lean torque, steer torque].

Unlike the Whipple canonical form, gravity g (and the hinge spring) are *inside* K0:
K0 is not multiplied by anything. C0 holds the hinge damping. The matrices come from
the symbolic derivation in ``derivation/derive_models.py`` (generated module
``_generated_extended``); the torso merge and split here are hand-written.

Torso parameters (a mapping): ``mass`` [kg], centre of mass ``x``, ``z`` [m] in
benchmark axes in the upright configuration, inertia about the centre of mass
``Ixx``, ``Ixz``, ``Izz`` [kg m^2] (tensor entries, the benchmark's sign convention
for IBxz), ``hinge_height`` [m] above the ground, ``stiffness`` [N m/rad] and
``damping`` [N m s/rad] of the hinge.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ._generated_extended import extended_coefficients
from .whipple import BENCHMARK

__all__ = [
    "DEFAULT_TORSO",
    "benchmark_rear_frame",
    "coefficient_matrices",
    "eigenvalues",
    "merge_torso",
    "split_torso",
    "state_space",
]

#: The rider's upper torso on the benchmark bicycle (docs/models.rst).
DEFAULT_TORSO: dict[str, float] = {
    "mass": 51.0,
    "x": 0.27,
    "z": -0.99,
    "Ixx": 4.299,
    "Izz": 1.413,
    "Ixz": 1.444,
    "hinge_height": 0.9,
    "stiffness": 128.0,
    "damping": 10.0,
}


def _torso_iyy(torso: Mapping[str, float]) -> float:
    # The torso's pitch inertia does not enter the lateral dynamics; for the
    # bookkeeping of IByy it is taken as Ixx + Izz (a planar body in the xz plane).
    return torso["Ixx"] + torso["Izz"]


def merge_torso(bicycle: Mapping[str, float], torso: Mapping[str, float]) -> dict[str, float]:
    """The Whipple parameters whose rear body is the rear frame of ``bicycle`` and the
    torso merged into one rigid body (parallel-axis theorem)."""
    mB, mT = bicycle["mB"], torso["mass"]
    m = mB + mT
    x = (mB * bicycle["xB"] + mT * torso["x"]) / m
    z = (mB * bicycle["zB"] + mT * torso["z"]) / m
    dxB, dzB = bicycle["xB"] - x, bicycle["zB"] - z
    dxT, dzT = torso["x"] - x, torso["z"] - z
    out = dict(bicycle)
    out.update(
        mB=m,
        xB=x,
        zB=z,
        IBxx=bicycle["IBxx"] + torso["Ixx"] + mB * dzB**2 + mT * dzT**2,
        IByy=bicycle["IByy"] + _torso_iyy(torso) + mB * (dxB**2 + dzB**2) + mT * (dxT**2 + dzT**2),
        IBzz=bicycle["IBzz"] + torso["Izz"] + mB * dxB**2 + mT * dxT**2,
        IBxz=bicycle["IBxz"] + torso["Ixz"] - mB * dxB * dzB - mT * dxT * dzT,
    )
    return out


def split_torso(bicycle: Mapping[str, float], torso: Mapping[str, float]) -> dict[str, float]:
    """The inverse of :func:`merge_torso`: the rear frame left when ``torso`` is taken
    out of the rear body of ``bicycle``. Raises ``ValueError`` when the remainder is
    not a physical rigid body."""
    m, mT = bicycle["mB"], torso["mass"]
    mB = m - mT
    if not mB > 0.0:
        raise ValueError(f"the torso mass {mT} kg is not less than mB = {m} kg")
    x, z = bicycle["xB"], bicycle["zB"]
    xB = (m * x - mT * torso["x"]) / mB
    zB = (m * z - mT * torso["z"]) / mB
    dxB, dzB = xB - x, zB - z
    dxT, dzT = torso["x"] - x, torso["z"] - z
    out = dict(bicycle)
    out.update(
        mB=mB,
        xB=xB,
        zB=zB,
        IBxx=bicycle["IBxx"] - torso["Ixx"] - mB * dzB**2 - mT * dzT**2,
        IByy=bicycle["IByy"] - _torso_iyy(torso) - mB * (dxB**2 + dzB**2) - mT * (dxT**2 + dzT**2),
        IBzz=bicycle["IBzz"] - torso["Izz"] - mB * dxB**2 - mT * dxT**2,
        IBxz=bicycle["IBxz"] - torso["Ixz"] + mB * dxB * dzB + mT * dxT * dzT,
    )
    tensor = np.array(
        [[out["IBxx"], 0, out["IBxz"]], [0, out["IByy"], 0], [out["IBxz"], 0, out["IBzz"]]]
    )
    principal = np.linalg.eigvalsh(tensor)
    if principal.min() <= 0 or principal.max() > (principal.sum() - principal.max()) * (1 + 1e-9):
        raise ValueError(
            f"the rear frame left after splitting off the torso is not physical: {out}"
        )
    return out


def benchmark_rear_frame() -> dict[str, float]:
    """The benchmark bicycle with the default torso split off its rear body."""
    return split_torso(BENCHMARK, DEFAULT_TORSO)


def coefficient_matrices(
    bicycle: Mapping[str, float],
    torso: Mapping[str, float],
    steer_reaction: str = "torso",
) -> dict[str, np.ndarray]:
    """M, C0, C1, K0, K2 (3 x 3) and E (3 x 2) by name. ``bicycle`` holds the rear
    frame *without* the torso. ``steer_reaction`` is the body the steer torque is
    reacted on: ``"torso"`` (hands on the handlebar, the paper's model) or
    ``"rear_frame"``."""
    if steer_reaction not in ("torso", "rear_frame"):
        raise ValueError(f"steer_reaction = {steer_reaction!r}: use 'torso' or 'rear_frame'")
    return extended_coefficients(bicycle, torso, 1.0 if steer_reaction == "torso" else 0.0)


def _state_space(mats: Mapping[str, np.ndarray], speed: float) -> tuple[np.ndarray, np.ndarray]:
    M = mats["M"]
    C = mats["C0"] + speed * mats["C1"]
    K = mats["K0"] + speed**2 * mats["K2"]
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    B = np.vstack([np.zeros((n, mats["E"].shape[1])), np.linalg.solve(M, mats["E"])])
    return A, B


def state_space(
    bicycle: Mapping[str, float],
    torso: Mapping[str, float],
    speed: float,
    steer_reaction: str = "torso",
) -> tuple[np.ndarray, np.ndarray]:
    """A (6 x 6), B (6 x 2) for x = [roll, lean, steer, roll rate, lean rate, steer
    rate], u = [lean torque, steer torque]."""
    return _state_space(coefficient_matrices(bicycle, torso, steer_reaction), speed)


def _sorted(values: np.ndarray) -> np.ndarray:
    return values[np.lexsort((values.imag, values.real))]


def eigenvalues(
    bicycle: Mapping[str, float], torso: Mapping[str, float], speeds: np.ndarray
) -> np.ndarray:
    """Eigenvalues at each speed, shape (n, 6), sorted by real then imaginary part."""
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    mats = coefficient_matrices(bicycle, torso)
    return np.array([_sorted(np.linalg.eigvals(_state_space(mats, s)[0])) for s in speeds])
