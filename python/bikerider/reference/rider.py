"""NumPy/SciPy reference of the rider design and of the closed-loop simulation,
written from docs/rider.rst independently of the Rust core (scipy's expm and
solve_discrete_are instead of the core's matrix exponential and doubling
algorithm; plain Python loops), for cross-checks.

The algorithm is the one documented in ``bikerider.rider`` and
``bikerider.simulate``; noise-free riders only.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from scipy.linalg import expm, lu_factor, lu_solve, solve_discrete_are

from . import nonlinear as reference_nonlinear
from . import nonlinear_extended as reference_extended
from . import whipple
from .paths import ReferencePath

__all__ = ["closed_loop_step_map", "design", "shift_register_gains", "simulate"]


def _discretise(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    n, m = b.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n] = a * dt
    block[:n, n:] = b * dt
    e = expm(block)
    return e[:n, :n], e[:n, n:]


#: Bryson torque scale of the benchmark bicycle with its rider [N m].
BENCHMARK_TORQUE_SCALE = 2.0


def torque_scale(props: Mapping[str, Any], internal: Mapping[str, float] | None) -> float:
    """The rider's Bryson torque scale: its own, or (None) the benchmark's scaled
    by the gravitational roll stiffness g mT zT of the internal bicycle
    ``internal`` (benchmark names) over the benchmark's."""
    if props["torque_scale"] is not None:
        return float(props["torque_scale"])
    if internal is None:
        raise ValueError("torque_scale None needs the internal model's parameters")

    def roll_stiffness(p: Mapping[str, float]) -> float:
        _, _, k0, _ = whipple.canonical_matrices(p)
        return float(p["g"] * k0[0, 0])

    return BENCHMARK_TORQUE_SCALE * roll_stiffness(internal) / roll_stiffness(whipple.BENCHMARK)


def design(
    a_m: np.ndarray,
    b_m: np.ndarray,
    yaw_row: np.ndarray,
    lateral_row: np.ndarray,
    state_names: Sequence[str],
    input_columns: Sequence[int],
    speed: float,
    props: Mapping[str, Any],
    internal: Mapping[str, float] | None = None,
) -> dict[str, Any]:
    """The LQ preview design (docs/rider.rst) on the internal model (a_m, b_m),
    whose Whipple reduction is ``internal`` (needed when the rider's
    ``torque_scale`` is None: see :func:`torque_scale`)."""
    n_m = a_m.shape[0]
    m = len(input_columns)
    nm = bool(props["neuromuscular_model"])
    n_s = n_m + 2
    n = n_s + 2 * m if nm else n_s
    w, z = props["neuromuscular_frequency"], props["neuromuscular_damping"]
    a = np.zeros((n, n))
    a[0, 1] = speed
    a[0, 2:n_s] = lateral_row
    a[1, 2:n_s] = yaw_row
    a[2:n_s, 2:n_s] = a_m
    b = np.zeros((n, m))
    for k, col in enumerate(input_columns):
        if nm:
            t = n_s + 2 * k
            a[2:n_s, t] = b_m[:, col]
            a[t, t + 1] = 1.0
            a[t + 1, t] = -w * w
            a[t + 1, t + 1] = -2.0 * z * w
            b[t + 1, k] = w * w
        else:
            b[2:n_s, k] = b_m[:, col]
    e = np.zeros((n, 1))
    e[1, 0] = -speed
    ts = props["sample_time"]
    a_d, be = _discretise(a, np.hstack([b, e]), ts)
    b_d, e_d = be[:, :m], be[:, m:]
    names = ["lateral_deviation", "heading_error", *state_names]
    if nm:
        for name in props["inputs"]:
            names += [f"applied_{name}", f"applied_{name}_rate"]

    def weight(scale: float) -> float:
        return 0.0 if math.isinf(scale) else 1.0 / scale**2

    q = np.zeros((n, n))
    q[0, 0] = weight(props["lateral_deviation_scale"])
    q[1, 1] = weight(props["heading_error_scale"])
    for j, name in enumerate(names[2:], start=2):
        if name in props["state_scales"]:
            q[j, j] = weight(props["state_scales"][name])
    r = np.eye(m) * weight(torque_scale(props, internal))
    p = solve_discrete_are(a_d, b_d, q, r)
    s = np.linalg.inv(r + b_d.T @ p @ b_d)
    k_fb = s @ b_d.T @ p @ a_d
    a_cl_t = (a_d - b_d @ k_fb).T
    horizon = int(round(props["preview_time"] / ts))
    gains = []
    col = p @ e_d
    for _ in range(horizon):
        gains.append((s @ b_d.T @ col)[:, 0])
        col = a_cl_t @ col
    return {
        "A": a,
        "B": b,
        "E": e,
        "A_d": a_d,
        "B_d": b_d,
        "E_d": e_d,
        "Q": q,
        "R": r,
        "P": p,
        "K": k_fb,
        "preview_gains": np.array(gains).reshape(horizon, m),
        "n_sensed": n_s,
        "state_names": names,
    }


def shift_register_gains(
    a_d: np.ndarray, b_d: np.ndarray, e_d: np.ndarray, q: np.ndarray, r: np.ndarray, horizon: int
) -> tuple[np.ndarray, np.ndarray]:
    """Feedback and preview gains from the DARE of the state augmented with a
    shift register of the previewed curvature [x, κ_k, ..., κ_{k+N−1}]."""
    n, m = b_d.shape
    na = n + horizon
    aa = np.zeros((na, na))
    aa[:n, :n] = a_d
    aa[:n, n] = e_d[:, 0]
    for j in range(horizon - 1):
        aa[n + j, n + j + 1] = 1.0
    ba = np.zeros((na, m))
    ba[:n] = b_d
    qa = np.zeros((na, na))
    qa[:n, :n] = q
    pa = solve_discrete_are(aa, ba, qa, r)
    ka = np.linalg.solve(r + ba.T @ pa @ ba, ba.T @ pa @ aa)
    return ka[:, :n], ka[:, n:].T


def simulate(
    plant_a: np.ndarray,
    plant_b: np.ndarray,
    plant_states: Sequence[str],
    plant_inputs: Sequence[str],
    plant_yaw_row: np.ndarray,
    plant_lateral_row: np.ndarray,
    rider: dict[str, Any],
    internal_states: Sequence[str],
    props: Mapping[str, Any],
    segments: Sequence[tuple[str, float, float, float]],
    speed: float,
    duration: float,
    dt: float,
    integrator: str,
    fall_limit: float = 1.0,
    steer_limit: float = math.pi / 2,
    nonlinear: Mapping[str, float] | tuple[Mapping[str, float], Mapping[str, float]] | None = None,
) -> dict[str, np.ndarray]:
    """The closed loop (docs/rider.rst), step by step as documented in
    ``bikerider.simulate`` (no noise, no disturbance).

    ``nonlinear``: the benchmark parameters of a nonlinear Whipple plant, or the
    rear frame's and the torso's of a nonlinear extended plant (speed held), to
    ride instead of the linear ``plant_a``, ``plant_b`` (then only
    ``plant_states`` and ``plant_inputs`` are read, its names): RK4 on its state
    and the neuromuscular states, the pitch solved at every stage and after every
    step, the rear contact point and yaw its own states."""
    path = ReferencePath(segments)
    v, h = speed, dt
    if isinstance(nonlinear, tuple):
        rear_frame, torso = nonlinear

        def plant_rates(x: np.ndarray, forces: np.ndarray) -> np.ndarray:
            return reference_extended.evaluate(rear_frame, torso, x, forces)[0]

        def pitch(x: np.ndarray) -> float:
            return reference_extended.solve_pitch(rear_frame, torso, x[3], x[5], x[4])

        def upright() -> np.ndarray:
            return reference_extended.upright_state(rear_frame, v)

    elif nonlinear is not None:
        bicycle = nonlinear

        def plant_rates(x: np.ndarray, forces: np.ndarray) -> np.ndarray:
            return reference_nonlinear.evaluate(bicycle, x, forces)[0]

        def pitch(x: np.ndarray) -> float:
            return reference_nonlinear.solve_pitch(bicycle, x[3], x[5], x[4])

        def upright() -> np.ndarray:
            return reference_nonlinear.upright_state(bicycle, v)

    n_p = len(plant_states) if nonlinear is not None else plant_a.shape[0]
    inputs = list(props["inputs"])
    m = len(inputs)
    n_z = n_p + 2 * m + (0 if nonlinear is not None else 1)
    ipsi = 2 if nonlinear is not None else n_z - 1
    w, zeta = props["neuromuscular_frequency"], props["neuromuscular_damping"]
    a = np.zeros((n_z, n_z))
    b = np.zeros((n_z, m))
    if nonlinear is None:
        a[:n_p, :n_p] = plant_a
    for k, name in enumerate(inputs):
        t = n_p + 2 * k
        if nonlinear is None:
            a[:n_p, t] += plant_b[:, list(plant_inputs).index(name)]
        a[t, t + 1] = 1.0
        a[t + 1, t] = -w * w
        a[t + 1, t + 1] = -2.0 * zeta * w
        b[t + 1, k] = w * w
    if nonlinear is None:
        a[ipsi, :n_p] = plant_yaw_row

    def nonlinear_rate(z: np.ndarray, u: np.ndarray) -> np.ndarray:
        forces = np.zeros(len(plant_inputs))
        for k, name in enumerate(inputs):
            forces[list(plant_inputs).index(name)] += z[n_p + 2 * k]
        derivative = np.zeros(n_z)
        derivative[:n_p] = plant_rates(z[:n_p], forces)
        # The neuromuscular rows of a (nothing else is in a for a nonlinear plant).
        derivative[n_p:] = a[n_p:] @ z + b[n_p:] @ u
        return derivative

    def rate(z: np.ndarray) -> np.ndarray:
        u = float(plant_lateral_row @ z[:n_p])
        return np.array(
            [
                v * math.cos(z[ipsi]) - u * math.sin(z[ipsi]),
                v * math.sin(z[ipsi]) + u * math.cos(z[ipsi]),
            ]
        )

    if integrator == "trapezoidal":
        lu = lu_factor(np.eye(n_z) - 0.5 * h * a)
        explicit = np.eye(n_z) + 0.5 * h * a
    elif integrator == "exact":
        phi, gam = _discretise(a, b, h)
        phi2, gam2 = _discretise(a, b, 0.5 * h)

    def step(z: np.ndarray, q: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if nonlinear is not None:
            k1 = nonlinear_rate(z, u)
            k2 = nonlinear_rate(z + 0.5 * h * k1, u)
            k3 = nonlinear_rate(z + 0.5 * h * k2, u)
            k4 = nonlinear_rate(z + h * k3, u)
            nxt = z + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            nxt[4] = pitch(nxt)
            return nxt, nxt[:2].copy()
        if integrator == "rk4":
            bw = b @ u
            k1 = a @ z + bw
            z2 = z + 0.5 * h * k1
            k2 = a @ z2 + bw
            z3 = z + 0.5 * h * k2
            k3 = a @ z3 + bw
            z4 = z + h * k3
            k4 = a @ z4 + bw
            q = q + h / 6.0 * (rate(z) + 2.0 * rate(z2) + 2.0 * rate(z3) + rate(z4))
            return z + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4), q
        if integrator == "trapezoidal":
            nxt = lu_solve(lu, explicit @ z + h * (b @ u))
            return nxt, q + 0.5 * h * (rate(z) + rate(nxt))
        mid = phi2 @ z + gam2 @ u
        nxt = phi @ z + gam @ u
        return nxt, q + h / 6.0 * (rate(z) + 4.0 * rate(mid) + rate(nxt))

    rows = [list(plant_states).index(name) for name in internal_states]
    iroll = list(plant_states).index("roll")
    isteer = list(plant_states).index("steer")
    ts = props["sample_time"]
    per_sample = int(round(ts / h))
    n_delay = int(round(props["perception_delay"] / ts))
    a_d, b_d, e_d = rider["A_d"], rider["B_d"], rider["E_d"][:, 0]
    k_fb, k_pre = rider["K"], rider["preview_gains"]
    n_s = rider["n_sensed"]
    n_nm = a_d.shape[0] - n_s
    limit = props["torque_limit"]

    z = np.zeros(n_z)
    if nonlinear is not None:
        z[:n_p] = upright()
    q = np.zeros(2)
    steps = int(round(duration / h))

    def measure(z: np.ndarray, e_y: float, e_psi: float) -> np.ndarray:
        return np.concatenate([[e_y, e_psi], z[rows]])

    first = path.project(q[0], q[1], z[ipsi], 0.0)
    efference = np.zeros(n_nm)
    init = np.concatenate([measure(z, first[1], first[2]), efference])
    buffer = deque([(init, first[0])] * n_delay)
    commands = deque([np.zeros(m)] * n_delay)
    u = np.zeros(m)
    hint = 0.0
    out: dict[str, list[Any]] = {
        k: []
        for k in (
            "time",
            "states",
            "applied",
            "commanded",
            "x",
            "y",
            "heading",
            "lateral_deviation",
        )
    }
    fell = False
    ds = v * ts
    for k in range(steps + 1):
        t = k * h
        proj = path.project(q[0], q[1], z[ipsi], hint)
        hint = proj[0]
        if k % per_sample == 0 and not fell:
            buffer.append((np.concatenate([measure(z, proj[1], proj[2]), efference]), proj[0]))
            x_meas, s_meas = buffer.popleft()
            if props["prediction"] and n_delay > 0:
                x = x_meas
                for j, uc in enumerate(commands):
                    x = a_d @ x + b_d @ uc + e_d * path.curvature(s_meas + ds * j)
                s0 = s_meas + ds * n_delay
            else:
                x, s0 = x_meas, s_meas
            u = -(k_fb @ x)
            for j in range(k_pre.shape[0]):
                u = u - k_pre[j] * path.curvature(s0 + ds * j)
            u = np.clip(u, -limit, limit)
            if n_nm:
                efference = a_d[n_s:, n_s:] @ efference + b_d[n_s:] @ u
            if n_delay:
                commands.append(u.copy())
                commands.popleft()
        out["time"].append(t)
        out["states"].append(z[:n_p].copy())
        out["applied"].append(z[n_p : n_p + 2 * m : 2].copy())
        out["commanded"].append(u.copy())
        out["x"].append(q[0])
        out["y"].append(q[1])
        out["heading"].append(z[ipsi])
        out["lateral_deviation"].append(proj[1])
        if fell or k == steps:
            break
        z, q = step(z, q, u)
        hint += v * h
        if abs(z[iroll]) > fall_limit or abs(z[isteer]) > steer_limit:
            fell = True
    return {key: np.array(val) for key, val in out.items()}


def closed_loop_step_map(
    plant_a: np.ndarray,
    plant_b: np.ndarray,
    plant_states: Sequence[str],
    plant_inputs: Sequence[str],
    plant_yaw_row: np.ndarray,
    plant_lateral_row: np.ndarray,
    rider: dict[str, Any],
    internal_states: Sequence[str],
    props: Mapping[str, Any],
    speed: float,
) -> np.ndarray:
    """The map from one rider sample to the next of the noise-free loop on a
    straight path (no curvature), linearised about it, in a realisation of its
    own: [e_y, e_ψ, plant states, applied torque and rate per channel | the
    efference copy | the N delayed measurements (each the whole internal state
    with the efference copy), oldest first | the N last commands, oldest first].
    Built column by column by running the rider's sample of :func:`simulate`
    (delay buffer, prediction with its own past commands, feedback) on each
    unit state; the plant with its path errors and neuromuscular low pass is
    discretised exactly at Ts (zero-order hold of the command)."""
    v = speed
    n_p = plant_a.shape[0]
    inputs = list(props["inputs"])
    m = len(inputs)
    w, zeta = props["neuromuscular_frequency"], props["neuromuscular_damping"]
    n_z = 2 + n_p + 2 * m
    a = np.zeros((n_z, n_z))
    b = np.zeros((n_z, m))
    a[0, 1] = v
    a[0, 2 : 2 + n_p] = plant_lateral_row
    a[1, 2 : 2 + n_p] = plant_yaw_row
    a[2 : 2 + n_p, 2 : 2 + n_p] = plant_a
    for k, name in enumerate(inputs):
        t = 2 + n_p + 2 * k
        a[2 : 2 + n_p, t] += plant_b[:, list(plant_inputs).index(name)]
        a[t, t + 1] = 1.0
        a[t + 1, t] = -w * w
        a[t + 1, t + 1] = -2.0 * zeta * w
        b[t + 1, k] = w * w
    ts = props["sample_time"]
    phi, gam = _discretise(a, b, ts)
    rows = [2 + list(plant_states).index(name) for name in internal_states]
    a_d, b_d, k_fb = rider["A_d"], rider["B_d"], rider["K"]
    n = a_d.shape[0]
    n_s = rider["n_sensed"]
    n_nm = n - n_s
    n_delay = int(round(props["perception_delay"] / ts))
    predicts = bool(props["prediction"]) and n_delay > 0
    size = n_z + n_nm + n_delay * n + n_delay * m

    def sample(state: np.ndarray) -> np.ndarray:
        z = state[:n_z]
        efference = state[n_z : n_z + n_nm]
        buffer = deque(state[n_z + n_nm + j * n : n_z + n_nm + (j + 1) * n] for j in range(n_delay))
        start = n_z + n_nm + n_delay * n
        commands = deque(state[start + j * m : start + (j + 1) * m] for j in range(n_delay))
        now = np.concatenate([[z[0], z[1]], z[rows], efference])
        buffer.append(now)
        x_meas = buffer.popleft()
        x = x_meas
        if predicts:
            for uc in commands:
                x = a_d @ x + b_d @ uc
        u = -(k_fb @ x)
        efference = a_d[n_s:, n_s:] @ efference + b_d[n_s:] @ u
        commands.append(u)
        commands.popleft()
        z = phi @ z + gam @ u
        return np.concatenate([z, efference, *buffer, *commands])

    out = np.zeros((size, size))
    for i in range(size):
        unit = np.zeros(size)
        unit[i] = 1.0
        out[:, i] = sample(unit)
    return out
