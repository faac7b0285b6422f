"""NumPy/SciPy reference of the crossover rider in the closed loop (Hess, Moore &
Hubbard 2012; HumanControl), written from docs/crossover_loop.rst independently
of the Rust core, for cross-checks.

Plain Python loops: the inner loops (δ, φ̇, φ) and the neuromuscular low pass
are evaluated at every RK4 stage from the stage's state (``rk4``), or the plant
with them closed is discretised by scipy's ``expm`` (``exact``); once a plant
step the front contact Q is projected onto the path, the previewed point's
lateral coordinate in the frame at Q's foot point goes through the path filter
(discretised by ``expm``, its input held over the step), and
φ_c = kψ (kY (y_c − e_Q) − ψ_r) is held over the step. On the nonlinear plant
nothing is held: every RK4 stage evaluates φ_c and p from its own state, the
path filter's state integrated with the plant's.

With ``frame="start"`` (HumanControl's ground frame: the path's start pose, X
along its initial heading) the rider feeds back the front contact's lateral
coordinate y_Q and the heading from the initial heading, and previews the path
point whose longitudinal coordinate is X_Q + v τ_p (found by scipy's
``brentq`` on arc length): φ_c = kψ (kY (y_c − y_Q) − ψ).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from scipy.optimize import brentq

from . import nonlinear as reference_nonlinear
from .paths import ReferencePath
from .rider import _discretise

__all__ = ["front_contact", "inner_command", "simulate"]


def front_contact(
    x: float, y: float, heading: float, steer: float, w: float, c: float, lam: float
) -> tuple[float, float]:
    """The front contact Q: the wheelbase ahead along the heading, then
    −c cos λ δ to the right (HumanControl's y_Q = y_P + w ψ − c cos λ δ)."""
    offset = -c * math.cos(lam) * steer
    return (
        x + w * math.cos(heading) - offset * math.sin(heading),
        y + w * math.sin(heading) + offset * math.cos(heading),
    )


def inner_command(
    gains: Mapping[str, float],
    steer_input: bool,
    roll: float,
    roll_rate: float,
    steer: float,
    roll_command: float,
) -> float:
    """U_nm of the inner loops: kδ (kφ̇ (kφ (φ_c − φ) − φ̇) − δ) with steer input,
    kφ̇ (kφ (φ_c − φ) − φ̇) with roll input."""
    rate_command = gains["roll"] * (roll_command - roll)
    u = gains["roll_rate"] * (rate_command - roll_rate)
    if steer_input:
        u = gains["delta"] * (u - steer)
    return u


def simulate(
    plant_a: np.ndarray | None,
    plant_b: np.ndarray | None,
    plant_states: Sequence[str],
    plant_inputs: Sequence[str],
    plant_yaw_row: np.ndarray | None,
    plant_lateral_row: np.ndarray | None,
    geometry: Mapping[str, float],
    gains: Mapping[str, float],
    props: Mapping[str, Any],
    channel: str,
    segments: Sequence[tuple[str, float, float, float]],
    speed: float,
    duration: float,
    dt: float,
    integrator: str = "rk4",
    nonlinear: Mapping[str, float] | None = None,
) -> dict[str, np.ndarray]:
    """The crossover rider's closed loop on a linear plant (``plant_a``,
    ``plant_b`` with its yaw-rate and lateral-velocity rows) or the nonlinear
    Whipple bicycle with benchmark parameters ``nonlinear`` (RK4, pitch solved
    after every step); the torque drives the plant input ``channel``.
    ``geometry`` holds w, c, lam; ``props`` the crossover properties
    (``input``, ``neuromuscular_frequency``, ``neuromuscular_damping``,
    ``path_filter_frequency``, ``path_filter_damping``, ``preview_time``, and
    optionally ``frame``, ``"path"`` or ``"start"``; the start frame assumes the
    path's longitudinal coordinate increases along all of it)."""
    path = ReferencePath(segments)
    v, h = speed, dt
    steer_input = props["input"] == "steer"
    names = list(plant_states)
    i_roll, i_rate, i_steer = names.index("roll"), names.index("roll_rate"), names.index("steer")
    n_p = len(names)
    linear = nonlinear is None
    n_z = n_p + 2 + (1 if linear else 0)
    t_idx = n_p
    i_psi = n_p + 2 if linear else names.index("yaw")
    omega, zeta = props["neuromuscular_frequency"], props["neuromuscular_damping"]
    column = list(plant_inputs).index(channel)

    def rates(z: np.ndarray, roll_command: float) -> np.ndarray:
        u_nm = inner_command(gains, steer_input, z[i_roll], z[i_rate], z[i_steer], roll_command)
        out = np.zeros(n_z)
        torque = z[t_idx]
        if linear:
            assert plant_a is not None and plant_b is not None and plant_yaw_row is not None
            out[:n_p] = plant_a @ z[:n_p] + plant_b[:, column] * torque
            out[i_psi] = plant_yaw_row @ z[:n_p]
        else:
            assert nonlinear is not None
            forces = np.zeros(len(plant_inputs))
            forces[column] = torque
            out[:n_p] = reference_nonlinear.evaluate(nonlinear, z[:n_p], forces)[0]
        out[t_idx] = z[t_idx + 1]
        out[t_idx + 1] = omega * omega * (u_nm - torque) - 2.0 * zeta * omega * z[t_idx + 1]
        return out

    lateral_row = np.zeros(n_p) if plant_lateral_row is None else plant_lateral_row

    def ground(z: np.ndarray) -> np.ndarray:
        u = float(lateral_row @ z[:n_p])
        return np.array(
            [
                v * math.cos(z[i_psi]) - u * math.sin(z[i_psi]),
                v * math.sin(z[i_psi]) + u * math.cos(z[i_psi]),
            ]
        )

    if integrator == "exact":
        if not linear:
            raise ValueError("the exact integrator is for linear plants")
        # The plant with the inner loops closed, φ_c its input, by columns of
        # the rates at unit states.
        a_cl = np.column_stack([rates(np.eye(n_z)[:, j], 0.0) for j in range(n_z)])
        b_cl = rates(np.zeros(n_z), 1.0)[:, None]
        phi, gam = _discretise(a_cl, b_cl, h)
        phi2, gam2 = _discretise(a_cl, b_cl, 0.5 * h)

    def step(z: np.ndarray, q: np.ndarray, roll_command: float) -> tuple[np.ndarray, np.ndarray]:
        if integrator == "exact":
            mid = phi2 @ z + gam2[:, 0] * roll_command
            nxt = phi @ z + gam[:, 0] * roll_command
            return nxt, q + h / 6.0 * (ground(z) + 4.0 * ground(mid) + ground(nxt))
        k1 = rates(z, roll_command)
        z2 = z + 0.5 * h * k1
        k2 = rates(z2, roll_command)
        z3 = z + 0.5 * h * k2
        k3 = rates(z3, roll_command)
        z4 = z + h * k3
        k4 = rates(z4, roll_command)
        nxt = z + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if linear:
            q = q + h / 6.0 * (ground(z) + 2.0 * ground(z2) + 2.0 * ground(z3) + ground(z4))
            return nxt, q
        assert nonlinear is not None
        nxt[4] = reference_nonlinear.solve_pitch(nonlinear, nxt[3], nxt[5], nxt[4])
        return nxt, nxt[:2].copy()

    # The path filter y_c'' = ω_f² (p − y_c) − 2 ζ_f ω_f y_c', p held over a step.
    wf, zf = props["path_filter_frequency"], props["path_filter_damping"]
    f_phi, f_gam = _discretise(
        np.array([[0.0, 1.0], [-wf * wf, -2.0 * zf * wf]]), np.array([[0.0], [wf * wf]]), h
    )
    preview_distance = v * props["preview_time"]
    w, c, lam = geometry["w"], geometry["c"], geometry["lam"]

    start_frame = props.get("frame", "path") == "start"
    x0, y0, theta0 = path.pose(0.0)

    def start_coordinates(x: float, y: float) -> tuple[float, float]:
        dx, dy = x - x0, y - y0
        return (
            math.cos(theta0) * dx + math.sin(theta0) * dy,
            -math.sin(theta0) * dx + math.cos(theta0) * dy,
        )

    def start_preview(target: float) -> float:
        """The lateral coordinate of the path point at longitudinal coordinate
        ``target`` (the start or the end of the path beyond them)."""

        def along(s: float) -> float:
            px, py, _ = path.pose(s)
            return start_coordinates(px, py)[0] - target

        lo = min(max(target, 0.0), path.length)
        if along(path.length) <= 0.0:
            s = path.length
        elif along(lo) >= 0.0:
            s = lo
        else:
            s = brentq(along, lo, path.length, xtol=1e-13, rtol=1e-15)
        px, py, _ = path.pose(s)
        return start_coordinates(px, py)[1]

    def outer(
        z: np.ndarray, q: np.ndarray, hint: float
    ) -> tuple[float, float, float, float, float]:
        """(station, e_Q, lateral coordinate fed back, heading fed back, p) of
        the front contact."""
        qx, qy = front_contact(q[0], q[1], z[i_psi], z[i_steer], w, c, lam)
        s, e_q, psi_r, fx, fy, _ = path.project(qx, qy, z[i_psi], hint)
        if start_frame:
            xi, eta = start_coordinates(qx, qy)
            p = start_preview(xi + preview_distance)
            heading = math.remainder(z[i_psi] - theta0, 2.0 * math.pi)
            return s, e_q, eta, heading, p
        foot_heading = path.pose(s)[2]
        ax, ay, _ = path.pose(s + preview_distance)
        p = -math.sin(foot_heading) * (ax - fx) + math.cos(foot_heading) * (ay - fy)
        return s, e_q, e_q, psi_r, p

    def staged_rates(za: np.ndarray, hint: float) -> np.ndarray:
        """On a nonlinear plant the rates of the loop state with the path
        filter's (y_c, y_c') appended, φ_c and p from the stage's own state."""
        zz = za[:n_z]
        _, _, lateral, heading, p = outer(zz, zz[:2], hint)
        phi_c = gains["heading"] * (gains["lateral"] * (za[n_z] - lateral) - heading)
        filter_rates = [za[n_z + 1], wf * wf * (p - za[n_z]) - 2.0 * zf * wf * za[n_z + 1]]
        return np.concatenate([rates(zz, phi_c), filter_rates])

    def staged_step(za: np.ndarray, station: float) -> np.ndarray:
        k1 = staged_rates(za, station)
        k2 = staged_rates(za + 0.5 * h * k1, station + 0.5 * v * h)
        k3 = staged_rates(za + 0.5 * h * k2, station + 0.5 * v * h)
        k4 = staged_rates(za + h * k3, station + v * h)
        nxt = za + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        assert nonlinear is not None
        nxt[4] = reference_nonlinear.solve_pitch(nonlinear, nxt[3], nxt[5], nxt[4])
        return nxt

    z = np.zeros(n_z)
    q = np.zeros(2)
    if not linear:
        assert nonlinear is not None
        z[:n_p] = reference_nonlinear.upright_state(nonlinear, v)
        q = z[:2].copy()
    rear = path.project(q[0], q[1], z[i_psi], 0.0)
    station, _, _, _, p0 = outer(z, q, rear[0] + w)
    filtered = np.array([p0, 0.0])
    rear_hint = 0.0
    steps = int(round(duration / h))
    keys = (
        "time",
        "states",
        "applied",
        "commanded",
        "x",
        "y",
        "heading",
        "lateral_deviation",
        "front_lateral_deviation",
        "roll_command",
    )
    out: dict[str, list[Any]] = {k: [] for k in keys}
    for k in range(steps + 1):
        rear = path.project(q[0], q[1], z[i_psi], rear_hint)
        rear_hint = rear[0]
        station, e_q, lateral, heading, p = outer(z, q, station + v * h)
        roll_command = gains["heading"] * (gains["lateral"] * (filtered[0] - lateral) - heading)
        if linear:
            filtered = f_phi @ filtered + f_gam[:, 0] * p
        out["time"].append(k * h)
        out["states"].append(z[:n_p].copy())
        out["applied"].append([z[t_idx]])
        out["commanded"].append(
            [inner_command(gains, steer_input, z[i_roll], z[i_rate], z[i_steer], roll_command)]
        )
        out["x"].append(q[0])
        out["y"].append(q[1])
        out["heading"].append(z[i_psi])
        out["lateral_deviation"].append(rear[1])
        out["front_lateral_deviation"].append(e_q)
        out["roll_command"].append(roll_command)
        if k == steps:
            break
        if linear:
            z, q = step(z, q, roll_command)
        else:
            nxt = staged_step(np.concatenate([z, filtered]), station)
            z, filtered = nxt[:n_z], nxt[n_z:]
            q = z[:2].copy()
    return {key: np.array(val) for key, val in out.items()}
