"""NumPy/SciPy reference for the analysis: modal controllability from LAPACK's
left eigenvectors, the Kalman rank from NumPy's SVD, the finite-horizon Gramian by
adaptive quadrature of e^(A t) b b^T e^(A^T t), zeros from the generalised
eigenvalues of the Rosenbrock system pencil, and transfer functions whose roots at
the origin follow from the algebra of the outputs (a rate is s times its angle,
the heading the yaw rate over s, the lateral position (v r + s u) over s²)."""

from __future__ import annotations

import numpy as np
import scipy.integrate
import scipy.linalg

__all__ = [
    "gramian",
    "invariant_zeros",
    "kalman_rank",
    "kinematic_rows",
    "modal_angles",
    "transfer_function",
]


def modal_angles(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and Hamdan–Nayfeh angles [deg] (n_modes, n_inputs):
    cos beta_ij = |q_i^H b_j| / (|q_i| |b_j|) with q_i the left eigenvectors."""
    values, left = scipy.linalg.eig(a, left=True, right=False)
    q = left / np.linalg.norm(left, axis=0)
    cosines = np.abs(q.conj().T @ b) / np.linalg.norm(b, axis=0)
    return values, np.degrees(np.arccos(np.clip(cosines, 0.0, 1.0)))


def kalman_rank(a: np.ndarray, b: np.ndarray) -> int:
    """Rank of [B, AB, ..., A^(n-1) B]."""
    n = a.shape[0]
    blocks = [b]
    for _ in range(n - 1):
        blocks.append(a @ blocks[-1])
    return int(np.linalg.matrix_rank(np.hstack(blocks)))


def gramian(a: np.ndarray, b: np.ndarray, horizon: float) -> np.ndarray:
    """integral_0^T e^(A t) B B^T e^(A^T t) dt by adaptive quadrature."""

    def integrand(t: float) -> np.ndarray:
        e = scipy.linalg.expm(a * t) @ b
        return e @ e.T

    value, _ = scipy.integrate.quad_vec(integrand, 0.0, horizon, epsrel=1e-12, epsabs=0.0)
    return value


def invariant_zeros(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: float = 0.0) -> np.ndarray:
    """Finite generalised eigenvalues of ([[A, b], [c, d]], [[I, 0], [0, 0]])."""
    n = a.shape[0]
    top = np.hstack([a, b.reshape(n, 1)])
    bottom = np.hstack([c.reshape(1, n), np.full((1, 1), d)])
    pencil = np.vstack([top, bottom])
    e = np.zeros((n + 1, n + 1))
    e[:n, :n] = np.eye(n)
    with np.errstate(divide="ignore", invalid="ignore"):
        values = scipy.linalg.eigvals(pencil, e)
    # Infinite eigenvalues of the pencil come out as inf, nan or as huge numbers
    # (beta at rounding level); zeros of a physical model are far smaller.
    limit = 1e8 * max(1.0, np.abs(a).max())
    return values[np.isfinite(values) & (np.abs(values) < limit)]


def kinematic_rows(
    states: list[str], bicycle: dict[str, float], speed: float
) -> tuple[np.ndarray, np.ndarray]:
    """The yaw rate r and the lateral velocity u of the rear contact point as rows
    over the states: the states of that name where the model has them (tyres
    that slip), else the no-slip kinematics r = (v steer + c steer rate) cos(lam)
    / w and u = 0."""
    n = len(states)
    r, u = np.zeros(n), np.zeros(n)
    if "yaw_rate" in states:
        r[states.index("yaw_rate")] = 1.0
    else:
        factor = np.cos(bicycle["lam"]) / bicycle["w"]
        r[states.index("steer")] = speed * factor
        r[states.index("steer_rate")] = bicycle["c"] * factor
    if "lateral_velocity" in states:
        u[states.index("lateral_velocity")] = 1.0
    return r, u


def _leading(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: float) -> tuple[float, int]:
    """The first non-zero Markov parameter (d, c b, c A b, ...) and its index."""
    if d != 0.0:
        return d, 0
    scale = np.linalg.norm(b) * np.linalg.norm(c)
    norm = max(1.0, float(np.linalg.norm(a)))
    row = c.copy()
    for k in range(a.shape[0]):
        markov = float(row @ b)
        if abs(markov) > 1e-10 * scale * norm**k:
            return markov, k + 1
        row = row @ a
    return 0.0, a.shape[0]


def transfer_function(
    a: np.ndarray,
    b: np.ndarray,
    states: list[str],
    output: str,
    bicycle: dict[str, float],
    speed: float,
) -> dict[str, object]:
    """Poles, zeros, gain and relative degree from input column ``b`` of the
    model x' = A x + b u with states ``states`` to ``output`` at ``speed``.

    The roots at the origin are put there by the algebra, not by an eigenvalue
    solver: ``X_rate`` of a state ``X`` is s X (a zero at 0), the heading is
    r / s (a pole at 0), the lateral position (v r + s u) / s² (two); the other
    roots are eigenvalues of A and pencil zeros of the remaining numerator.
    """
    poles = list(np.linalg.eigvals(a))
    zeros: list[complex] = []
    # Integrators (+) and differentiators (-) the output adds to the numerator's
    # relative degree.
    extra = 0
    d = 0.0
    if output in states:
        base = output[: -len("_rate")] if output.endswith("_rate") else None
        if base in states:
            zeros.append(0j)
            extra = -1
            output = base
        c = np.zeros(len(states))
        c[states.index(output)] = 1.0
    else:
        r, u = kinematic_rows(states, bicycle, speed)
        if output == "yaw_rate":
            c = r
        elif output == "heading":
            c = r
            poles.append(0j)
            extra = 1
        elif output == "lateral_position":
            c, d = speed * r + u @ a, float(u @ b)
            poles.extend([0j, 0j])
            extra = 2
        else:
            raise ValueError(f"output = {output}: unknown")
    gain, degree = _leading(a, b, c, d)
    zeros.extend(invariant_zeros(a, b, c, d))
    return {
        "poles": np.asarray(poles, dtype=complex),
        "zeros": np.asarray(zeros, dtype=complex),
        "gain": gain,
        "relative_degree": degree + extra,
    }
