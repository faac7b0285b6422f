"""NumPy/SciPy reference for the analysis: modal controllability from LAPACK's
left eigenvectors, the Kalman rank from NumPy's SVD, the finite-horizon Gramian by
adaptive quadrature of e^(A t) b b^T e^(A^T t), and zeros from the generalised
eigenvalues of the Rosenbrock system pencil."""

from __future__ import annotations

import numpy as np
import scipy.integrate
import scipy.linalg

__all__ = ["gramian", "invariant_zeros", "kalman_rank", "modal_angles"]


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


def invariant_zeros(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Finite generalised eigenvalues of ([[A, b], [c, 0]], [[I, 0], [0, 0]])."""
    n = a.shape[0]
    top = np.hstack([a, b.reshape(n, 1)])
    bottom = np.hstack([c.reshape(1, n), np.zeros((1, 1))])
    pencil = np.vstack([top, bottom])
    e = np.zeros((n + 1, n + 1))
    e[:n, :n] = np.eye(n)
    with np.errstate(divide="ignore", invalid="ignore"):
        values = scipy.linalg.eigvals(pencil, e)
    # Infinite eigenvalues of the pencil come out as inf, nan or as huge numbers
    # (beta at rounding level); zeros of a physical model are far smaller.
    limit = 1e8 * max(1.0, np.abs(a).max())
    return values[np.isfinite(values) & (np.abs(values) < limit)]
