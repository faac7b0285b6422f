"""NumPy reference of a Monte Carlo batch: many riders on many Whipple bicycles
through one path, advanced together, one array operation per step for all
samples (stacked ``einsum`` with each sample's own plant and rider matrices),
the way a careful NumPy user writes a study over bicycles.

Written from the documented algorithm of ``bikerider.simulate`` (closed loop),
``bikerider.rider`` (design, delay, prediction, efference copy) and the
path projection, independently of the Rust core: scipy's ``expm`` and
``solve_discrete_are`` (through :func:`bikerider.reference.rider.design`) instead
of the core's. Noise-free riders, steer torque only, Whipple plant, one speed.
Used as the per-sample reference of the core's batch runner and as the NumPy
side of ``benches/compare.py``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from scipy.linalg import expm

from . import steady as steady_reference
from . import whipple
from .paths import _NODES, _WEIGHTS, ReferencePath
from .rider import design

__all__ = ["VectorPath", "bicycles_from_table", "riders_from_table", "run_batch"]

#: Mass and inertia parameters that ``bicycle.mass`` scales together.
MASS_NAMES = tuple(n for n in whipple.BENCHMARK if n[0] in "mI")
#: Window of the steady-roll metric [s].
STEADY_WINDOW = 3.0


class VectorPath(ReferencePath):
    """The reference path evaluated for arrays of arc lengths and positions."""

    def __init__(self, segments: Sequence[tuple[str, float, float, float]]) -> None:
        super().__init__(segments)
        c = self.cells
        self.s0, self.len, self.k0, self.k1 = c[:, 0], c[:, 1], c[:, 2], c[:, 3]
        self.x0, self.y0, self.psi0 = c[:, 4], c[:, 5], c[:, 6]

    def _cells(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = np.clip(s, 0.0, self.length)
        i = np.clip(np.searchsorted(self.s0, s, side="right") - 1, 0, len(self.s0) - 1)
        return i, np.clip(s - self.s0[i], 0.0, self.len[i])

    def curvatures(self, s: np.ndarray) -> np.ndarray:
        i, sigma = self._cells(s)
        return self.k0[i] + (self.k1[i] - self.k0[i]) * sigma / self.len[i]

    def poses(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        i, sigma = self._cells(s)
        k0, dk, length = self.k0[i], self.k1[i] - self.k0[i], self.len[i]

        def heading(t: np.ndarray) -> np.ndarray:
            return (
                self.psi0[i][..., None]
                + k0[..., None] * t
                + (0.5 * dk[..., None] * t * t / length[..., None])
            )

        h = heading(_NODES * sigma[..., None])
        x = self.x0[i] + sigma * (np.cos(h) @ _WEIGHTS)
        y = self.y0[i] + sigma * (np.sin(h) @ _WEIGHTS)
        psi = heading(sigma[..., None])[..., 0]
        return x, y, psi

    def projections(
        self, x: np.ndarray, y: np.ndarray, heading: np.ndarray, hint: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(arc length, lateral deviation, heading error) of each point: Newton
        on the foot-point condition from ``hint``, each point until its step is
        below 1e-12 m (at most 50 steps)."""
        s = np.clip(np.where(np.isfinite(hint), hint, 0.0), 0.0, self.length)
        px, py, ppsi = self.poses(s)
        moving = np.ones(s.shape, dtype=bool)
        for _ in range(50):
            sin, cos = np.sin(ppsi), np.cos(ppsi)
            dx, dy = x - px, y - py
            along = dx * cos + dy * sin
            across = -dx * sin + dy * cos
            den = 1.0 - self.curvatures(s) * across
            step = np.where(den > 0.1, along / np.where(den > 0.1, den, 1.0), along)
            nxt = np.clip(s + step, 0.0, self.length)
            moved = np.abs(nxt - s)
            s = np.where(moving, nxt, s)
            qx, qy, qpsi = self.poses(s)
            px, py, ppsi = (np.where(moving, a, b) for a, b in ((qx, px), (qy, py), (qpsi, ppsi)))
            moving &= ~(moved <= 1e-12)
            if not moving.any():
                break
        sin, cos = np.sin(ppsi), np.cos(ppsi)
        e_y = -(x - px) * sin + (y - py) * cos
        diff = heading - ppsi
        e_psi = diff - 2.0 * math.pi * np.round(diff / (2.0 * math.pi))
        return s, e_y, e_psi


def bicycles_from_table(
    table: Mapping[str, np.ndarray], base: Mapping[str, float] | None = None
) -> list[dict[str, float]]:
    """Each sample's Whipple parameters from the drawn relative perturbations
    (``bicycle.<name>`` and ``bicycle.mass``) of a Monte Carlo table."""
    base = dict(whipple.BENCHMARK if base is None else base)
    n = len(table["index"])
    out = []
    for i in range(n):
        p = dict(base)
        for column, values in table.items():
            if not column.startswith("bicycle."):
                continue
            name = column.split(".", 1)[1]
            for target in MASS_NAMES if name == "mass" else (name,):
                p[target] *= 1.0 + float(values[i])
        out.append(p)
    return out


def riders_from_table(
    table: Mapping[str, np.ndarray], base: Mapping[str, Any]
) -> list[dict[str, Any]]:
    """Each sample's rider properties: ``base`` with the drawn ``rider.<name>``
    columns of a Monte Carlo table."""
    out = []
    for i in range(len(table["index"])):
        props = dict(base)
        for column, values in table.items():
            if column.startswith("rider."):
                props[column.split(".", 1)[1]] = float(values[i])
        out.append(props)
    return out


def _discretise(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    n, m = b.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = a * dt, b * dt
    e = expm(block)
    return e[:n, :n], e[:n, n:]


def run_batch(
    bicycles: Sequence[Mapping[str, float]],
    riders: Sequence[Mapping[str, Any]],
    segments: Sequence[tuple[str, float, float, float]],
    speed: float,
    duration: float,
    dt: float,
    integrator: str = "rk4",
    fall_limit: float = 1.0,
    steer_limit: float = math.pi / 2,
    path_limit: float = 5.0,
) -> dict[str, np.ndarray]:
    """Runs sample i = (bicycles[i], riders[i]) with the rider's internal model
    its own bicycle; riders[i] are complete rider property dicts (noise-free,
    inputs steer torque, one preview horizon for all). Returns per-sample
    metrics: status (0 completed, 1 fell, 2 diverged, 4 lost the path: |e_y|
    beyond ``path_limit``, that step the last recorded), max and RMS lateral
    deviation, peak applied steer torque, peak roll, peak steer, whether both
    peaks stayed within the small-angle range (x / sin x - 1 <= 2 %), steady
    roll."""
    S = len(bicycles)
    v, h = float(speed), float(dt)
    path = VectorPath(segments)
    n_p, m = 4, 1
    n_z = n_p + 2 * m + 1
    ipsi = n_z - 1
    a = np.zeros((S, n_z, n_z))
    b = np.zeros((S, n_z, m))
    lean_row = np.zeros((S, n_p))
    designs = []
    names = ["roll", "steer", "roll_rate", "steer_rate"]
    for i, (p, props) in enumerate(zip(bicycles, riders, strict=True)):
        if props["inputs"] != ["steer_torque"] and tuple(props["inputs"]) != ("steer_torque",):
            raise ValueError("the reference batch rides with steer torque only")
        a_p, b_p = whipple.state_space(p, v)
        yaw = np.array([0.0, v, 0.0, p["c"]]) * math.cos(p["lam"]) / p["w"]
        w, zeta = props["neuromuscular_frequency"], props["neuromuscular_damping"]
        a[i, :n_p, :n_p] = a_p
        a[i, :n_p, n_p] += b_p[:, 1]
        a[i, n_p, n_p + 1] = 1.0
        a[i, n_p + 1, n_p] = -w * w
        a[i, n_p + 1, n_p + 1] = -2.0 * zeta * w
        b[i, n_p + 1, 0] = w * w
        a[i, ipsi, :n_p] = yaw
        _, _, k0, _ = whipple.canonical_matrices(p)
        lean_row[i, :2] = k0[0] / k0[0, 0]
        designs.append(design(a_p, b_p, yaw, np.zeros(n_p), names, [1], v, props, p))

    ts = float(riders[0]["sample_time"])
    per_sample = int(round(ts / h))
    delay = np.array([int(round(r["perception_delay"] / ts)) for r in riders])
    max_delay = int(delay.max())
    horizon = designs[0]["preview_gains"].shape[0]
    if any(d["preview_gains"].shape[0] != horizon for d in designs):
        raise ValueError("the reference batch needs one preview horizon for all samples")
    prediction = np.array([bool(r["prediction"]) for r in riders])
    limit = np.array([float(r["torque_limit"]) for r in riders])
    a_d = np.stack([d["A_d"] for d in designs])
    b_d = np.stack([d["B_d"] for d in designs])
    e_d = np.stack([d["E_d"][:, 0] for d in designs])
    k_fb = np.stack([d["K"] for d in designs])
    k_pre = np.stack([d["preview_gains"] for d in designs])  # S, Np, m
    n_s = designs[0]["n_sensed"]
    n_x = a_d.shape[1]
    a_nn, b_n = a_d[:, n_s:, n_s:], b_d[:, n_s:]

    if integrator == "rk4":
        pass
    elif integrator == "exact":
        pairs = [_discretise(a[i], b[i], h) for i in range(S)]
        halves = [_discretise(a[i], b[i], 0.5 * h) for i in range(S)]
        phi, gam = np.stack([p[0] for p in pairs]), np.stack([p[1] for p in pairs])
        phi2, gam2 = np.stack([p[0] for p in halves]), np.stack([p[1] for p in halves])
    else:
        raise ValueError(f"integrator = '{integrator}': the reference has rk4 and exact")

    def rate(z: np.ndarray) -> np.ndarray:
        psi = z[:, ipsi]
        return np.stack([v * np.cos(psi), v * np.sin(psi)], axis=1)

    def step(z: np.ndarray, q: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        bw = np.einsum("sij,sj->si", b, u)
        if integrator == "rk4":
            k1 = np.einsum("sij,sj->si", a, z) + bw
            z2 = z + 0.5 * h * k1
            k2 = np.einsum("sij,sj->si", a, z2) + bw
            z3 = z + 0.5 * h * k2
            k3 = np.einsum("sij,sj->si", a, z3) + bw
            z4 = z + h * k3
            k4 = np.einsum("sij,sj->si", a, z4) + bw
            q = q + h / 6.0 * (rate(z) + 2.0 * rate(z2) + 2.0 * rate(z3) + rate(z4))
            return z + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4), q
        mid = np.einsum("sij,sj->si", phi2, z) + np.einsum("sij,sj->si", gam2, u)
        nxt = np.einsum("sij,sj->si", phi, z) + np.einsum("sij,sj->si", gam, u)
        return nxt, q + h / 6.0 * (rate(z) + 4.0 * rate(mid) + rate(nxt))

    steps = int(round(duration / h))
    rows = np.arange(S)
    z = np.zeros((S, n_z))
    q = np.zeros((S, 2))
    s_first, ey_first, epsi_first = path.projections(q[:, 0], q[:, 1], z[:, ipsi], np.zeros(S))
    efference = np.zeros((S, n_x - n_s))
    init = np.concatenate([ey_first[:, None], epsi_first[:, None], z[:, :n_p], efference], 1)
    meas_buf = np.repeat(init[:, None, :], max_delay + 1, axis=1)
    arc_buf = np.repeat(s_first[:, None], max_delay + 1, axis=1)
    cmd_buf = np.zeros((S, max(max_delay, 1), m))
    u = np.zeros((S, m))
    hint = np.zeros(S)
    ds = v * ts
    active = np.ones(S, dtype=bool)
    status = np.zeros(S, dtype=np.int64)
    max_ey = np.zeros(S)
    sum_ey2 = np.zeros(S)
    count = np.zeros(S)
    peak_torque = np.zeros(S)
    peak_roll = np.zeros(S)
    peak_steer = np.zeros(S)
    window = int(math.ceil(STEADY_WINDOW / h)) + 2
    lean_ring = np.zeros((window, S))
    last_k = np.zeros(S, dtype=np.int64)
    preview_j = ds * np.arange(horizon)
    for k in range(steps + 1):
        s, e_y, e_psi = path.projections(q[:, 0], q[:, 1], z[:, ipsi], hint)
        hint = s
        status[active & (status == 0) & (np.abs(e_y) > path_limit)] = 4
        if k % per_sample == 0:
            riding = active & (status == 0)
            measured = np.concatenate([e_y[:, None], e_psi[:, None], z[:, :n_p], efference], 1)
            meas_buf = np.concatenate([meas_buf[:, 1:], measured[:, None]], axis=1)
            arc_buf = np.concatenate([arc_buf[:, 1:], s[:, None]], axis=1)
            x = meas_buf[rows, max_delay - delay]
            s_meas = arc_buf[rows, max_delay - delay]
            predict = prediction & (delay > 0)
            for j in range(max_delay):
                use = predict & (j < delay)
                if not use.any():
                    break
                slot = np.clip(max_delay - delay + j, 0, cmd_buf.shape[1] - 1)
                kappa = path.curvatures(s_meas + ds * j)
                nxt = (
                    np.einsum("sij,sj->si", a_d, x)
                    + np.einsum("sij,sj->si", b_d, cmd_buf[rows, slot])
                    + e_d * kappa[:, None]
                )
                x = np.where(use[:, None], nxt, x)
            start = np.where(predict, s_meas + ds * delay, s_meas)
            kappas = path.curvatures(start[:, None] + preview_j[None, :])
            command = -np.einsum("sij,sj->si", k_fb, x) - np.einsum("sjm,sj->sm", k_pre, kappas)
            command = np.clip(command, -limit[:, None], limit[:, None])
            new_efference = np.einsum("sij,sj->si", a_nn, efference) + np.einsum(
                "sij,sj->si", b_n, command
            )
            if max_delay > 0:
                cmd_buf = np.concatenate([cmd_buf[:, 1:], command[:, None]], axis=1)
            u = np.where(riding[:, None], command, u)
            efference = np.where(riding[:, None], new_efference, efference)
        # Record the samples still running (a fallen one records its last state).
        roll = z[:, 0]
        max_ey = np.where(active, np.maximum(max_ey, np.abs(e_y)), max_ey)
        sum_ey2 = np.where(active, sum_ey2 + e_y * e_y, sum_ey2)
        count += active
        peak_torque = np.where(active, np.maximum(peak_torque, np.abs(z[:, n_p])), peak_torque)
        peak_roll = np.where(active, np.maximum(peak_roll, np.abs(roll)), peak_roll)
        peak_steer = np.where(active, np.maximum(peak_steer, np.abs(z[:, 1])), peak_steer)
        lean = np.einsum("si,si->s", lean_row, z[:, :n_p])
        lean_ring[k % window] = np.where(active, lean, lean_ring[k % window])
        last_k = np.where(active, k, last_k)
        active &= status == 0
        if k == steps or not active.any():
            break
        z_new, q_new = step(z, q, u)
        z = np.where(active[:, None], z_new, z)
        q = np.where(active[:, None], q_new, q)
        hint = hint + v * h
        diverged = active & ~(np.isfinite(z).all(axis=1) & np.isfinite(q).all(axis=1))
        status[diverged] = 2
        active &= ~diverged
        beyond = (np.abs(z[:, 0]) > fall_limit) | (np.abs(z[:, 1]) > steer_limit)
        status[active & beyond] = 1

    # The edge of the linear range: the benchmark's steady turns, linear against
    # nonlinear, 2 % apart (the reference's own steady turns, rounded as the core's).
    small_angle_limit = steady_reference.benchmark_small_angle_limit()
    steady = np.zeros(S)
    for i in range(S):
        t_end = last_k[i] * h
        ks = np.arange(max(0, last_k[i] - window + 1), last_k[i] + 1)
        ks = ks[ks * h >= t_end - STEADY_WINDOW - 1e-12]
        steady[i] = lean_ring[ks % window, i].mean() if ks.size else 0.0
    return {
        "status": status,
        "max_lateral_deviation": max_ey,
        "rms_lateral_deviation": np.sqrt(sum_ey2 / np.maximum(count, 1)),
        "peak_steer_torque": peak_torque,
        "peak_roll": peak_roll,
        "peak_steer": peak_steer,
        "within_linear_range": (peak_roll <= small_angle_limit) & (peak_steer <= small_angle_limit),
        "steady_roll": steady,
    }
