"""Frequency-domain and controllability analysis of the passive bicycle(–rider).

Sections 3–5 of Edelmann et al. (2015): transfer functions from each input to
each output with their poles and zeros, the non-minimum-phase zeros that make a
rider counter-steer, the crossover bounds that right-half-plane zeros and poles
impose on each loop a rider closes, and the controllability of the bicycle from
steer torque and from lean torque. Heavy numerics run in the Rust core; this
module assembles and presents them.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validate import real, reals
from .interop import control_module, identifier, signal_module, system_name
from .models import LinearModel

__all__ = [
    "DEFAULT_LOOPS",
    "TYPICAL_TORQUES",
    "BandwidthLimit",
    "Bode",
    "Controllability",
    "Realisation",
    "TransferFunction",
    "bandwidth_limits",
    "bode",
    "controllability",
    "output_names",
    "realisation",
    "transfer_function",
    "zeros_vs_speed",
]

#: The loops a rider closes: (input, output).
DEFAULT_LOOPS: tuple[tuple[str, str], ...] = (
    ("steer_torque", "roll"),
    ("steer_torque", "heading"),
    ("steer_torque", "lateral_position"),
    ("lean_torque", "roll"),
)

#: Torques a rider can typically apply in normal riding [N m], for comparing inputs
#: on the footing of what is available: a firm steer input at the handlebar, and a
#: firm upper-body lean effort about the hips. Assumptions, stated as such.
TYPICAL_TORQUES: dict[str, float] = {
    "steer_torque": 10.0,
    "lean_torque": 50.0,
    "roll_torque": 50.0,
}

#: A pole or zero counts as in the right half plane when its real part exceeds
#: RHP_RTOL times the system's scale, the largest modulus of its poles and zeros
#: (so the test does not change with the unit of time). Simple roots of these
#: realisations are accurate to about 1e-15 of that scale; roots that are at the
#: origin by structure (the heading's and lateral position's integrators, the
#: zero of a rate output) come out as exact zeros and never count.
RHP_RTOL = 1e-9


def _rhp(values: NDArray[np.complex128], scale: float) -> NDArray[np.complex128]:
    return values[values.real > RHP_RTOL * scale]


@dataclass(frozen=True)
class TransferFunction:
    """G(s) = gain * prod(s - zeros) / prod(s - poles) from one input to one output."""

    input: str
    output: str
    speed: float
    """[m/s]"""
    poles: NDArray[np.complex128]
    zeros: NDArray[np.complex128]
    gain: float
    """High-frequency gain: the first non-zero Markov parameter c A^(r-1) b."""
    relative_degree: int
    model: str = "model"
    """Name of the model it belongs to (``whipple``, ``extended``, ``detailed``)."""

    @property
    def name(self) -> str:
        """Identifier-safe system name, e.g. ``whipple_steer_torque_to_roll_v4p5``."""
        return system_name(self.model, self.speed, self.input, self.output)

    def to_control(self, name: str | None = None) -> Any:
        """This transfer function as a python-control ``TransferFunction`` (zero-pole-
        gain form) with its input and output named as here and the system named
        :attr:`name` (or ``name``); needs ``control`` (``bikerider[interop]``)."""
        control = control_module()
        return control.zpk(
            self.zeros,
            self.poles,
            self.gain,
            inputs=[identifier(self.input)],
            outputs=[identifier(self.output)],
            name=identifier(name) if name is not None else self.name,
        )

    def to_scipy(self) -> Any:
        """This transfer function as ``scipy.signal.ZerosPolesGain`` (needs scipy,
        ``bikerider[interop]``)."""
        return signal_module().ZerosPolesGain(self.zeros, self.poles, self.gain)

    @property
    def scale(self) -> float:
        """The system's scale [rad/s]: the largest modulus of its poles and zeros."""
        roots = np.concatenate([self.poles, self.zeros])
        return float(np.max(np.abs(roots))) if roots.size else 0.0

    @property
    def rhp_poles(self) -> NDArray[np.complex128]:
        """Poles with a positive real part (unstable), beyond :data:`RHP_RTOL`
        times :attr:`scale`."""
        return _rhp(self.poles, self.scale)

    @property
    def rhp_zeros(self) -> NDArray[np.complex128]:
        """Zeros with a positive real part (non-minimum phase), beyond
        :data:`RHP_RTOL` times :attr:`scale`."""
        return _rhp(self.zeros, self.scale)

    @property
    def minimum_phase(self) -> bool:
        """True when no zero lies in the right half plane."""
        return self.rhp_zeros.size == 0

    def __call__(self, s: ArrayLike) -> NDArray[np.complex128]:
        """G evaluated at complex frequencies s."""
        s = np.asarray(s, dtype=complex)
        num = np.prod(s[..., None] - self.zeros, axis=-1) if self.zeros.size else np.ones_like(s)
        den = np.prod(s[..., None] - self.poles, axis=-1)
        return self.gain * num / den


def transfer_function(
    model: LinearModel, input: str, output: str, speed: float
) -> TransferFunction:
    """Poles, zeros and gain from ``input`` to ``output`` of ``model`` at ``speed`` [m/s].

    Outputs are the model's states (``roll``, ``steer``, ``lean``, ...) and the
    kinematic outputs ``yaw_rate``, ``heading`` and ``lateral_position``
    (:func:`output_names`). Unknown names raise ValueError naming them.
    """
    raw = model._core.transfer_function(input, output, float(speed))
    return TransferFunction(
        input=input,
        output=output,
        speed=float(speed),
        poles=np.asarray(raw["poles"]),
        zeros=np.asarray(raw["zeros"]),
        gain=float(raw["gain"]),
        relative_degree=int(raw["relative_degree"]),
        model=model.name,
    )


def output_names(model: LinearModel) -> list[str]:
    """Every output a transfer function of ``model`` can go to."""
    return list(model._core.output_names())


def siso_state_space(
    model: LinearModel, input: str, output: str, speed: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The realisation (A, b, c) behind :func:`transfer_function`; heading and
    lateral position append integrator states psi' = r, y' = v psi + u."""
    return model._core.siso(input, output, float(speed))


@dataclass(frozen=True)
class Realisation:
    """x' = A x + b u, y = c x from one input to one output at one speed: the
    realisation behind :func:`transfer_function`. For ``heading`` the model's
    states are followed by the heading psi [rad] (psi' = r), for
    ``lateral_position`` by psi and the lateral position y [m] of the rear
    contact point (y' = v psi + u, the linearised ground-plane kinematics)."""

    model: str
    input: str
    output: str
    speed: float
    """[m/s]"""
    A: NDArray[np.float64]
    b: NDArray[np.float64]
    c: NDArray[np.float64]
    state_names: list[str]

    @property
    def name(self) -> str:
        """Identifier-safe system name, e.g. ``whipple_steer_torque_to_heading_v4``."""
        return system_name(self.model, self.speed, self.input, self.output)

    def to_control(self, name: str | None = None) -> Any:
        """This realisation as a python-control ``StateSpace`` with named states,
        input and output, the system named :attr:`name` (or ``name``); needs
        ``control`` (``bikerider[interop]``)."""
        control = control_module()
        return control.ss(
            self.A,
            self.b[:, None],
            self.c[None, :],
            np.zeros((1, 1)),
            states=[identifier(s) for s in self.state_names],
            inputs=[identifier(self.input)],
            outputs=[identifier(self.output)],
            name=identifier(name) if name is not None else self.name,
        )

    def to_scipy(self) -> Any:
        """This realisation as ``scipy.signal.StateSpace`` (needs scipy,
        ``bikerider[interop]``)."""
        return signal_module().StateSpace(
            self.A, self.b[:, None], self.c[None, :], np.zeros((1, 1))
        )


#: States the core appends to a realisation for the kinematic outputs, in order.
_APPENDED_STATES = ("heading", "lateral_position")


def realisation(model: LinearModel, input: str, output: str, speed: float) -> Realisation:
    """The realisation from ``input`` to ``output`` of ``model`` at ``speed`` [m/s],
    with its states named; unknown names raise ValueError naming them."""
    a, b, c = siso_state_space(model, input, output, speed)
    states = model.state_names
    extra = a.shape[0] - len(states)
    return Realisation(
        model=model.name,
        input=input,
        output=output,
        speed=float(speed),
        A=np.asarray(a),
        b=np.asarray(b),
        c=np.asarray(c),
        state_names=[*states, *_APPENDED_STATES[:extra]],
    )


def zeros_vs_speed(
    model: LinearModel, input: str, output: str, speeds: ArrayLike
) -> NDArray[np.complex128]:
    """Zeros at each speed as an (n_speeds, max_zeros) array padded with NaN."""
    v = np.atleast_1d(np.asarray(speeds, dtype=float))
    rows = [transfer_function(model, input, output, s).zeros for s in v]
    width = max((r.size for r in rows), default=0)
    out = np.full((v.size, width), np.nan + 1j * np.nan)
    for i, r in enumerate(rows):
        out[i, : r.size] = r
    return out


@dataclass(frozen=True)
class Bode:
    """Frequency response of one input–output pair."""

    omega: NDArray[np.float64]
    """[rad/s]"""
    response: NDArray[np.complex128]
    magnitude_db: NDArray[np.float64]
    phase_deg: NDArray[np.float64]
    """Unwrapped phase [deg]."""


def bode(
    model: LinearModel,
    input: str,
    output: str,
    speed: float,
    omega: ArrayLike | None = None,
) -> Bode:
    """Bode data from ``input`` to ``output`` at ``speed``; default 0.1–100 rad/s."""
    w = np.logspace(-1, 2, 400) if omega is None else reals("omega", omega)
    if w.ndim != 1 or w.size == 0 or not np.all(np.isfinite(w) & (w > 0)):
        raise ValueError(
            f"omega = {np.array2string(w, threshold=6)}: must be a non-empty 1-D array of "
            "positive, finite frequencies [rad/s]"
        )
    g = model._core.frequency_response(input, output, real("speed", speed), np.ascontiguousarray(w))
    g = np.asarray(g)
    return Bode(
        omega=w,
        response=g,
        magnitude_db=20.0 * np.log10(np.abs(g)),
        phase_deg=np.degrees(np.unwrap(np.angle(g))),
    )


@dataclass(frozen=True)
class BandwidthLimit:
    """Crossover bounds of one loop at one speed (Åström 2000): a right-half-plane
    zero z bounds the crossover frequency from above, omega_c < |z|/2; an unstable
    pole p from below, omega_c > 2|p| (for complex ones the modulus is used)."""

    input: str
    output: str
    speed: float
    lower: float
    """2 max |p| over RHP poles, 0 without any [rad/s]."""
    upper: float
    """min |z| / 2 over RHP zeros, inf without any [rad/s]."""

    @property
    def conflict(self) -> bool:
        """True when no crossover frequency satisfies both bounds."""
        return self.lower > self.upper


def bandwidth_limits(
    model: LinearModel,
    speeds: ArrayLike,
    loops: Iterable[tuple[str, str]] | None = None,
) -> list[BandwidthLimit]:
    """Crossover bounds per loop and speed; by default every loop of
    :data:`DEFAULT_LOOPS` whose input the model has."""
    chosen = [
        (i, o)
        for i, o in (DEFAULT_LOOPS if loops is None else loops)
        if loops is not None or i in model.input_names
    ]
    out = []
    for inp, outp in chosen:
        for v in np.atleast_1d(np.asarray(speeds, dtype=float)):
            tf = transfer_function(model, inp, outp, float(v))
            p, z = np.abs(tf.rhp_poles), np.abs(tf.rhp_zeros)
            out.append(
                BandwidthLimit(
                    input=inp,
                    output=outp,
                    speed=float(v),
                    lower=2.0 * float(p.max()) if p.size else 0.0,
                    upper=0.5 * float(z.min()) if z.size else float("inf"),
                )
            )
    return out


@dataclass(frozen=True)
class Controllability:
    """Controllability of a model over speed, per input column.

    ``angles_deg[k, i, j]`` is the Hamdan–Nayfeh angle between mode i (left
    eigenvector) and input column j at speed k: 0° when the input acts fully along
    the mode, 90° when it cannot excite it. ``gains`` holds the unnormalised modal
    input gains |q_iᴴ b_j| / |q_i| (per unit torque). ``minimum_energy[k, j]`` is the
    least integral of u_j² over ``horizon`` that brings the bicycle from rest to a
    unit roll angle (the other states free) using input j alone: 1 / W_rr with W the
    controllability Gramian. Asking for the other states to be zero as well needs
    W⁻¹, whose condition number reaches 1e12 and more for these models; the result
    then swings by orders of magnitude between neighbouring speeds.
    """

    model: str
    speeds: NDArray[np.float64]
    inputs: list[str]
    eigenvalues: NDArray[np.complex128]
    mode_names: list[list[str]]
    angles_deg: NDArray[np.float64]
    gains: NDArray[np.float64]
    kalman_rank: NDArray[np.int64]
    kalman_condition: NDArray[np.float64]
    horizon: float
    minimum_energy: NDArray[np.float64]
    typical_torques: dict[str, float] = field(default_factory=dict)

    def mode_angles(self, mode: str) -> NDArray[np.float64]:
        """(n_speeds, n_inputs) angle of the named mode (the first eigenvalue with
        that name at each speed; NaN where the mode is absent)."""
        out = np.full((self.speeds.size, len(self.inputs)), np.nan)
        for k, names in enumerate(self.mode_names):
            if mode in names:
                out[k] = self.angles_deg[k, names.index(mode)]
        return out

    def mode_gains(self, mode: str) -> NDArray[np.float64]:
        """(n_speeds, n_inputs) modal input gain of the named mode per unit input."""
        out = np.full((self.speeds.size, len(self.inputs)), np.nan)
        for k, names in enumerate(self.mode_names):
            if mode in names:
                out[k] = self.gains[k, names.index(mode)]
        return out

    def to_json(self) -> dict:
        """The CLI's JSON: speeds, input names and per speed one record per mode."""
        return {
            "model": self.model,
            "speeds": [float(v) for v in self.speeds],
            "inputs": list(self.inputs),
            "modes": [
                [
                    {
                        "eigenvalue": [float(z.real), float(z.imag)],
                        "name": self.mode_names[k][i],
                        "angles_deg": [float(a) for a in self.angles_deg[k, i]],
                    }
                    for i, z in enumerate(self.eigenvalues[k])
                ]
                for k in range(self.speeds.size)
            ],
            "kalman_rank": [[int(r) for r in row] for row in self.kalman_rank],
            "horizon": self.horizon,
            "minimum_energy_unit_roll": [[float(e) for e in row] for row in self.minimum_energy],
        }


def controllability(
    model: LinearModel,
    speeds: ArrayLike,
    horizon: float = 1.0,
    typical_torques: Mapping[str, float] | None = None,
) -> Controllability:
    """Modal angles and gains, Kalman rank and conditioning, and the least energy
    to reach a unit roll angle within ``horizon`` [s], for every input of ``model``
    at each speed [m/s]."""
    v = np.ascontiguousarray(np.atleast_1d(np.asarray(speeds, dtype=float)))
    inputs = model.input_names
    values, angles, gains = model._core.modal_controllability(v)
    n = len(model.state_names)
    roll = model.state_names.index("roll")
    target = np.zeros(n)
    target[roll] = 1.0
    ranks = np.zeros((v.size, len(inputs)), dtype=np.int64)
    conditions = np.zeros((v.size, len(inputs)))
    energy = np.zeros((v.size, len(inputs)))
    for k, speed in enumerate(v):
        for j, name in enumerate(inputs):
            kal = model._core.kalman_rank(float(speed), [name])
            ranks[k, j] = kal["rank"]
            conditions[k, j] = kal["condition"]
            try:
                w, _ = model._core.gramian(float(speed), name, float(horizon), target)
                w_rr = float(w[roll, roll])
            except ArithmeticError:
                w_rr = np.nan
            # A Gramian is positive semi-definite: W_rr <= 0 or NaN means it was
            # not computed accurately, which counts as not reachable (inf).
            energy[k, j] = 1.0 / w_rr if w_rr > 0.0 and np.isfinite(w_rr) else np.inf
    torques = dict(TYPICAL_TORQUES)
    torques.update(typical_torques or {})
    return Controllability(
        model=model.name,
        speeds=v,
        inputs=inputs,
        eigenvalues=np.asarray(values),
        mode_names=model.mode_names(v),
        angles_deg=np.asarray(angles),
        gains=np.asarray(gains),
        kalman_rank=ranks,
        kalman_condition=conditions,
        horizon=float(horizon),
        minimum_energy=energy,
        typical_torques={k: torques[k] for k in inputs if k in torques},
    )


def compare_inputs(
    result: Controllability,
    first: str = "steer_torque",
    second: str = "lean_torque",
    modes: Sequence[str] = ("weave", "capsize"),
) -> dict[str, dict[str, NDArray[np.float64]]]:
    """Steer against lean torque on the same footing, per mode and speed.

    For each mode: the two angles [deg]; the ratio of modal gains per unit torque
    (first / second) and per typical available torque (scaled by
    :data:`TYPICAL_TORQUES`); and, for the whole bicycle, the ratio of least
    energies to reach a unit roll angle (second / first: how much more effort the
    second input needs).
    """
    j1, j2 = result.inputs.index(first), result.inputs.index(second)
    t1 = result.typical_torques.get(first, 1.0)
    t2 = result.typical_torques.get(second, 1.0)
    out: dict[str, dict[str, NDArray[np.float64]]] = {}
    for mode in modes:
        angles = result.mode_angles(mode)
        gains = result.mode_gains(mode)
        with np.errstate(divide="ignore", invalid="ignore"):
            out[mode] = {
                f"angle_{first}": angles[:, j1],
                f"angle_{second}": angles[:, j2],
                "gain_ratio_per_unit_torque": gains[:, j1] / gains[:, j2],
                "gain_ratio_per_typical_torque": (gains[:, j1] * t1) / (gains[:, j2] * t2),
            }
    with np.errstate(divide="ignore", invalid="ignore"):
        out["unit_roll"] = {
            "energy_ratio": result.minimum_energy[:, j2] / result.minimum_energy[:, j1],
            "rms_torque_" + first: np.sqrt(result.minimum_energy[:, j1] / result.horizon),
            "rms_torque_" + second: np.sqrt(result.minimum_energy[:, j2] / result.horizon),
        }
    return out
