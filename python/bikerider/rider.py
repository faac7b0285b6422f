"""The rider control model of Edelmann, Haudum & Plöchl (2015): a discrete LQ
preview controller with human properties, designed in Rust on an internal model.

The internal model is, by default, the Whipple model of the bicycle being ridden
(the plant's own bicycle, with the torso locked to the rear frame and rigid
tyres: :meth:`bikerider.models.LinearModel.whipple_reduction`); a deliberately
different model describes a rider who does not know the bicycle. It is augmented
with the path errors: x_i = [e_y, e_ψ, φ, δ, φ', δ'] with e_y' = v e_ψ and
e_ψ' = (v δ + c δ') cos λ / w − v κ; with ``neuromuscular_model`` (default) the
rider's own neuromuscular low pass [T, T'] per channel is appended, its state
known from an efference copy of the rider's commands.

Design at speed v: exact zero-order-hold discretisation at the sample time Ts;
Bryson weights Q_ii = 1/scale_i², R = I/torque_scale²; P from the discrete
algebraic Riccati equation (structure-preserving doubling);
u_k = −K x_k − Σ_j K_j κ_{k+j} with K = (R + BᵀPB)⁻¹BᵀPA and
K_j = (R + BᵀPB)⁻¹Bᵀ(A_clᵀ)^j P E over the preview horizon Tp/Ts (Tomizuka 1975;
Sharp 2007).

At run time (see :func:`bikerider.simulate.simulate`) every measured signal is
delayed by τ; with ``prediction`` the rider propagates the delayed measurement
over τ with its internal model and its own past commands; the command is
clipped at ``torque_limit``, motor noise is added, and the neuromuscular low
pass T'' = ω²(u − T) − 2ζωT' turns it into the applied torque.

Every default is defined once, in the Rust core (``_core.rider_defaults()``).
"""

from __future__ import annotations

import math
import numbers
import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from . import _core
from .models import LinearModel, WhippleModel

if TYPE_CHECKING:
    from .nonlinear import NonlinearModel
    from .paths import Path

__all__ = [
    "RIDER_DEFAULTS",
    "ClosedLoopSystem",
    "Rider",
    "RiderDesign",
    "RoundingWarning",
    "closed_loop_system",
]

#: The default of every rider property, read from the core.
RIDER_DEFAULTS: dict[str, Any] = dict(_core.rider_defaults())


def _default(name: str) -> Any:
    value = RIDER_DEFAULTS[name]
    if isinstance(value, dict):
        return field(default_factory=lambda: dict(value))
    if isinstance(value, list):
        return tuple(value)
    return value


def _plain(value: Any) -> Any:
    """NumPy scalars as the Python number of the same kind (no other coercion:
    the core refuses a string for a number, a number for a bool, a float for a
    seed)."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return float(value)
    return value


def _identifier(text: str) -> str:
    """A Python identifier made of ``text`` (python-control signal names)."""
    out = "".join(c if c.isalnum() else "_" for c in text)
    return out if out[:1].isalpha() else f"s_{out}"


@dataclass(frozen=True)
class RiderDesign:
    """The rider's controller at one speed (arrays from the Rust design)."""

    speed: float
    sample_time: float
    """Ts [s] of the discrete model."""
    state_names: list[str]
    """Internal states: lateral_deviation, heading_error, the internal model's
    states and (with a neuromuscular model) applied torque and its rate per channel."""
    input_names: list[str]
    A: NDArray[np.float64]
    """Continuous augmented model x' = A x + B u + E κ."""
    B: NDArray[np.float64]
    E: NDArray[np.float64]
    A_d: NDArray[np.float64]
    """Discrete model at the sample time."""
    B_d: NDArray[np.float64]
    E_d: NDArray[np.float64]
    Q: NDArray[np.float64]
    R: NDArray[np.float64]
    P: NDArray[np.float64]
    """Solution of the discrete algebraic Riccati equation."""
    K: NDArray[np.float64]
    """Feedback gain, (inputs x states)."""
    preview_gains: NDArray[np.float64]
    """Preview gains K_j, (horizon x inputs) [N m / (1/m)]."""

    def closed_loop_eigenvalues(self) -> NDArray[np.complex128]:
        """Eigenvalues of A_d − B_d K (all inside the unit circle)."""
        return np.linalg.eigvals(self.A_d - self.B_d @ self.K)

    def loop_gain(self, frequencies: Any) -> NDArray[np.complex128]:
        """The rider's loop broken at its command, L(z) = K (zI − A_d)⁻¹ B_d at
        z = exp(jωTs), on its internal model, for one channel: (frequencies,)
        complex. With prediction the perception delay drops out of this loop
        (the rider feeds back its prediction); without it a delay τ multiplies
        L by exp(−jωτ), which moves the phase and not the magnitude, so the
        crossover frequency holds either way."""
        if self.B_d.shape[1] != 1:
            raise ValueError(
                f"inputs = {self.input_names}: the loop gain is defined for one channel"
            )
        omegas = np.atleast_1d(np.asarray(frequencies, dtype=float))
        if omegas.ndim != 1 or not np.all(np.isfinite(omegas)) or np.any(omegas <= 0.0):
            raise ValueError(f"frequencies = {frequencies!r:.80}: must be positive and finite")
        nyquist = math.pi / self.sample_time
        if np.any(omegas >= nyquist):
            raise ValueError(
                f"frequencies up to {float(omegas.max()):g} rad/s: must stay below the "
                f"Nyquist frequency π/Ts = {nyquist:g} rad/s"
            )
        n = self.A_d.shape[0]
        out = np.empty(omegas.size, dtype=complex)
        for i, omega in enumerate(omegas):
            z = np.exp(1j * omega * self.sample_time)
            x = np.linalg.solve(z * np.eye(n) - self.A_d, self.B_d[:, 0])
            out[i] = complex(self.K[0] @ x)
        return out

    def crossover_frequency(self) -> float:
        """The frequency [rad/s] at which the loop gain :meth:`loop_gain` falls
        through 1 (the highest such crossing below the Nyquist frequency, to
        1e-10 relative), comparable with the crossover frequencies of Hess's
        loops (:mod:`bikerider.crossover`); NaN when |L| stays below or above 1."""
        nyquist = math.pi / self.sample_time
        grid = np.geomspace(1e-3, 0.999 * nyquist, 2000)
        excess = np.abs(self.loop_gain(grid)) - 1.0
        falls = np.flatnonzero((excess[:-1] > 0.0) & (excess[1:] <= 0.0))
        if falls.size == 0:
            return math.nan
        lo, hi = float(grid[falls[-1]]), float(grid[falls[-1] + 1])
        while hi - lo > 1e-10 * hi:
            mid = 0.5 * (lo + hi)
            if abs(self.loop_gain([mid])[0]) > 1.0:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)

    def to_control(self) -> Any:
        """The rider's discrete design model x_{k+1} = A_d x_k + [B_d E_d] [u; κ]
        with every internal state as an output, as a python-control
        ``StateSpace`` with ``dt`` = Ts and identifier-safe names (needs
        python-control, ``bikerider[interop]``)."""
        try:
            import control
        except ImportError as error:  # pragma: no cover - depends on the environment
            raise ImportError(
                "RiderDesign.to_control needs python-control: pip install 'bikerider[interop]'"
            ) from error
        n = self.A_d.shape[0]
        return control.ss(
            self.A_d,
            np.hstack([self.B_d, self.E_d]),
            np.eye(n),
            np.zeros((n, self.B_d.shape[1] + 1)),
            dt=self.sample_time,
            inputs=[*self.input_names, "curvature"],
            outputs=list(self.state_names),
            states=[f"x_{name}" for name in self.state_names],
            name=_identifier(f"rider_design_v{self.speed:g}"),
        )


class RoundingWarning(UserWarning):
    """A rider property was rounded to a whole number of rider samples."""


def _is_real(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


@dataclass(frozen=True)
class Rider:
    """A human-like rider; every property defaults to the core's default.

    Parameters
    ----------
    internal_model
        The rider's internal model of the bicycle; None (default) is the Whipple
        model of the bicycle being ridden (the plant's
        :meth:`~bikerider.models.LinearModel.whipple_reduction`). Any model with
        the inputs in ``inputs``: a different one is a rider who does not know the
        bicycle.
    perception_delay
        Delay τ on every measured signal [s] (0.1); a whole number of rider
        samples: a value between two is rounded to the nearer, with a
        :class:`RoundingWarning` (Monte Carlo draws are rounded the same way).
    prediction
        Propagate the delayed measurement over τ with the internal model and the
        rider's past commands (True).
    neuromuscular_frequency, neuromuscular_damping
        ω [rad/s] (30) and ζ (0.707) of the low pass from commanded to applied torque.
    neuromuscular_model
        Design and predict with the neuromuscular low pass included (True); False
        designs on x_i = [e_y, e_ψ, φ, δ, φ', δ'] alone.
    preview_time
        Tp [s] (2); a whole number of rider samples, rounded as ``perception_delay``.
    sample_time
        Ts [s] (0.01); the command is held between samples.
    torque_limit
        Largest commanded torque per channel [N m] (50; ``inf`` for none).
    sensory_noise, motor_noise
        Standard deviations of white noise on every measured signal (SI units) and
        on every commanded torque [N m] (0, 0).
    seed
        Seed of the noise generator (xoshiro256**), an integer 0 ≤ seed < 2**64.
    inputs
        Rider channels by input name: ``("steer_torque",)``; ``("lean_torque",)``
        is hands-free riding (needs a lean-torque internal model).
    lateral_deviation_scale, heading_error_scale
        Bryson scales [m] (0.1) and [rad] (0.1).
    state_scales
        Bryson scales of internal-model states by name (roll and steer 0.1 rad,
        roll rate 0.5 rad/s, steer rate 1 rad/s, torso lean 0.1 rad and its rate
        0.5 rad/s); each name must be a state of the internal model.
    torque_scale
        Bryson scale of the torques [N m]; None (default) scales 2 N m, sized for
        the benchmark bicycle with its rider, by the gravitational roll
        stiffness (weight moment m h) of the internal bicycle over the
        benchmark's: about 0.1–0.6 N m for a bare 10–35 kg bicycle, whose rider
        would otherwise steer it so hard that the tyre lag its Whipple model
        lacks drives a limit cycle (docs/models.rst).

    Raises
    ------
    ValueError
        When a property is out of its range or of the wrong kind (the message
        names it).
    """

    internal_model: LinearModel | None = None
    perception_delay: float = _default("perception_delay")
    prediction: bool = _default("prediction")
    neuromuscular_frequency: float = _default("neuromuscular_frequency")
    neuromuscular_damping: float = _default("neuromuscular_damping")
    neuromuscular_model: bool = _default("neuromuscular_model")
    preview_time: float = _default("preview_time")
    sample_time: float = _default("sample_time")
    torque_limit: float = _default("torque_limit")
    sensory_noise: float = _default("sensory_noise")
    motor_noise: float = _default("motor_noise")
    seed: int = _default("seed")
    inputs: tuple[str, ...] = _default("inputs")
    lateral_deviation_scale: float = _default("lateral_deviation_scale")
    heading_error_scale: float = _default("heading_error_scale")
    state_scales: dict[str, float] = _default("state_scales")
    torque_scale: float | None = _default("torque_scale")

    def __post_init__(self) -> None:
        if self.internal_model is not None and not isinstance(self.internal_model, LinearModel):
            raise TypeError(
                f"internal_model = {self.internal_model!r:.80}: must be a bikerider model "
                "(WhippleModel, ExtendedModel, DetailedModel) or None"
            )
        self._round_to_samples()
        _core.validate_rider_properties(self.properties())

    def _round_to_samples(self) -> None:
        # One rule with the Monte Carlo draws: a delay or preview time between
        # rider samples is read as the nearest whole number of samples. A value
        # the core refuses anyway (non-finite, negative, a bad sample time) is
        # left for its validation to name.
        ts = self.sample_time
        if not (_is_real(ts) and math.isfinite(ts) and ts > 0.0):
            return
        for name in ("perception_delay", "preview_time"):
            value = getattr(self, name)
            if not (_is_real(value) and math.isfinite(value) and value >= 0.0):
                continue
            rounded = _core.nearest_sample(float(value), float(ts))
            if abs(rounded - value) > 1e-9 * max(ts, abs(value)):
                warnings.warn(
                    f"{name} = {value!r} s is not a whole number of rider samples: rounded "
                    f"to {rounded:.6g} s (sample_time = {ts:g} s), as Monte Carlo draws are",
                    RoundingWarning,
                    stacklevel=3,
                )
                object.__setattr__(self, name, rounded)

    def properties(self) -> dict[str, Any]:
        """The properties the Rust core reads (everything but the internal model)."""
        out: dict[str, Any] = {}
        for name in _core.RIDER_PROPERTIES:
            value = getattr(self, name)
            if name == "inputs" and not isinstance(value, str):
                value = list(value) if isinstance(value, (list, tuple)) else value
            elif name == "state_scales" and isinstance(value, dict):
                value = {k: _plain(v) for k, v in value.items()}
            else:
                value = _plain(value)
            out[name] = value
        return out

    def internal_model_for(self, plant: LinearModel | NonlinearModel | None = None) -> LinearModel:
        """The internal model this rider rides ``plant`` with: its own, or the
        plant's Whipple reduction (the benchmark bicycle without a plant)."""
        if self.internal_model is not None:
            return self.internal_model
        if plant is None:
            return WhippleModel()
        return plant.whipple_reduction()

    def design(
        self, speed: float, plant: LinearModel | NonlinearModel | None = None
    ) -> RiderDesign:
        """The LQ preview design at ``speed`` [m/s] on the internal model the
        rider uses for ``plant`` (see :meth:`internal_model_for`)."""
        internal = self.internal_model_for(plant)
        raw = _core.rider_design(internal._core, self.properties(), float(speed))
        return RiderDesign(
            speed=raw["speed"],
            sample_time=raw["sample_time"],
            state_names=list(raw["state_names"]),
            input_names=list(self.inputs),
            A=raw["A"],
            B=raw["B"],
            E=raw["E"],
            A_d=raw["A_d"],
            B_d=raw["B_d"],
            E_d=raw["E_d"],
            Q=raw["Q"],
            R=raw["R"],
            P=raw["P"],
            K=raw["K"],
            preview_gains=raw["preview_gains"],
        )

    def gain_schedule(
        self, speeds: Any, plant: LinearModel | None = None
    ) -> dict[str, NDArray[np.float64]]:
        """Feedback and preview gains designed at each of ``speeds``: arrays
        ``speeds``, ``K`` (n_speeds x inputs x states) and ``preview_gains``
        (n_speeds x horizon x inputs); interpolate linearly in speed."""
        speeds = np.asarray(speeds, dtype=float).reshape(-1)
        designs = [self.design(v, plant) for v in speeds]
        return {
            "speeds": speeds,
            "K": np.stack([d.K for d in designs]),
            "preview_gains": np.stack([d.preview_gains for d in designs]),
        }


@dataclass(frozen=True)
class ClosedLoopSystem:
    """The whole closed loop at one speed as a discrete-time linear system at
    the rider's sample time, X_{k+1} = A X_k + B κ_k, y_k = C X_k + D κ_k (see
    :func:`closed_loop_system`); matrices from the Rust core."""

    speed: float
    dt: float
    """The rider's sample time Ts [s]."""
    A: NDArray[np.float64]
    B: NDArray[np.float64]
    """One column: the input ``curvature`` [1/m], κ at ``lookahead`` samples
    ahead of the rider."""
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    """Zero: the input reaches the rider one sample after it enters."""
    state_names: list[str]
    input_names: list[str]
    output_names: list[str]
    """``lateral_deviation`` [m], ``heading_error`` [rad], ``roll``, ``steer``
    [rad], then ``applied_<channel>`` and ``commanded_<channel>`` [N m] per
    rider channel."""
    n_loop: int
    """States of the feedback loop; the remaining ones are the curvature
    register, driven by the input alone (eigenvalues exactly 0)."""
    lookahead: int
    """H = max(Np, 1): the input at sample k is κ(s_k + v Ts H)."""
    delay_samples: int
    preview_samples: int

    def eigenvalues(self) -> NDArray[np.complex128]:
        """Eigenvalues of A: those of the feedback loop (the first ``n_loop``
        states), then the curvature register's exact zeros.

        A delay that the prediction cancels exactly (the rider's internal model
        is the plant) leaves a defective eigenvalue 0 of the loop; rounding
        scatters its computed copies on a circle (radius up to about
        ε^(1/2N) for N delayed samples: 0.17 for N = 10), which carries no
        dynamics."""
        loop = np.linalg.eigvals(self.A[: self.n_loop, : self.n_loop])
        register = np.zeros(self.A.shape[0] - self.n_loop, dtype=complex)
        return np.concatenate([loop.astype(complex), register])

    def curvature_input(self, path: Path, samples: int) -> NDArray[np.float64]:
        """The input sequence for riding ``path`` from its start: κ at the arc
        lengths v Ts (k + H), k = 0 … samples − 1 (the path's curvature is
        clamped to its ends)."""
        if isinstance(samples, bool) or not isinstance(samples, numbers.Integral) or samples < 0:
            raise ValueError(f"samples = {samples!r:.80}: must be an integer >= 0")
        k = np.arange(int(samples), dtype=float)
        return np.asarray(path.curvature(self.speed * self.dt * (k + self.lookahead)), dtype=float)

    def to_control(self) -> Any:
        """The loop as a python-control discrete-time ``StateSpace`` with
        ``dt`` = Ts and named states, input and outputs (needs python-control,
        ``bikerider[interop]``)."""
        try:
            import control
        except ImportError as error:  # pragma: no cover - depends on the environment
            raise ImportError(
                "ClosedLoopSystem.to_control needs python-control: pip install 'bikerider[interop]'"
            ) from error
        return control.ss(
            self.A,
            self.B,
            self.C,
            self.D,
            dt=self.dt,
            inputs=list(self.input_names),
            outputs=list(self.output_names),
            states=list(self.state_names),
            name=_identifier(f"closed_loop_v{self.speed:g}"),
        )

    def to_scipy(self) -> Any:
        """The loop as a :class:`scipy.signal.StateSpace` with ``dt`` = Ts."""
        from scipy import signal

        return signal.StateSpace(self.A, self.B, self.C, self.D, dt=self.dt)


def closed_loop_system(
    plant: LinearModel, rider: Rider | None = None, speed: float = 4.0
) -> ClosedLoopSystem:
    """The whole loop of ``plant`` ridden by ``rider`` at ``speed`` [m/s] as
    one discrete-time linear system at the rider's sample time Ts, built in the
    Rust core from the pieces the simulation uses.

    Time and input: sample k is at t = k Ts, the rider then at arc length
    s_k = v k Ts from the start of the path. The one input, ``curvature``, is
    the path curvature H = max(Np, 1) samples ahead of the rider,
    κ(s_k + v Ts H) with Np = Tp/Ts the preview samples: one preview time
    ahead, one sample beyond the far end of the rider's preview window. A shift
    register inside the system carries it back over the preview and the
    delay; :meth:`ClosedLoopSystem.curvature_input` makes the sequence for a
    path.

    States, in order: the plant with the path errors and the neuromuscular
    low pass, [e_y, e_ψ, plant states, applied torque and its rate per
    channel], discretised exactly at Ts as one block (zero-order hold of the
    command, first-order hold of the curvature: exact for paths of straights,
    arcs and clothoids whose joints lie on the sample grid); the rider's
    efference copy of its neuromuscular states (``efference_…``); the
    perception-delay buffer of N = τ/Ts whole samples, holding the rider's
    feedback of each delayed measurement (``delayed_feedback_<channel>_<age>``;
    with prediction the folded gain K A_dᴺ, else K); with prediction, the
    rider's own last N commands (``past_<channel>_<age>``) for its
    internal-model propagation over the delay; and the curvature register
    (``curvature_behind_<j>``, ``curvature_ahead_<j>``, in samples from the
    rider). The command u_k is an output row (``commanded_<channel>``).

    Scope: the loop is linear for small path errors on a straight-line /
    small-heading approximation of the path kinematics (e_y' = v e_ψ + u,
    e_ψ' = r − v κ), with the rider's noise off and its torque limit not
    reached. :func:`bikerider.simulate.simulate` integrates the nonlinear
    ground-plane kinematics, so a run of curvature κ differs from this
    system's response by a relative O(κ²) (the models are mirror-symmetric,
    so there is no κ term); the response to a small curvature step equals the
    simulation to rounding (docs/rider.rst).

    Raises
    ------
    ValueError
        For a bad speed or rider (as :meth:`Rider.design`), a rider input the
        plant lacks, or more states than ``LIMITS["MAX_LOOP_STATES"]``.
    """
    rider = Rider() if rider is None else rider
    if not isinstance(plant, LinearModel):
        raise TypeError(f"plant = {plant!r:.80}: must be a bikerider model")
    if not isinstance(rider, Rider):
        raise TypeError(f"rider = {rider!r:.80}: must be a Rider or None")
    if isinstance(speed, bool) or not isinstance(speed, numbers.Real):
        raise TypeError(f"speed = {speed!r:.80}: must be a number")
    raw = _core.closed_loop_system(
        plant._core,
        None if rider.internal_model is None else rider.internal_model._core,
        rider.properties(),
        float(speed),
    )
    return ClosedLoopSystem(
        speed=raw["speed"],
        dt=raw["dt"],
        A=raw["A"],
        B=raw["B"],
        C=raw["C"],
        D=raw["D"],
        state_names=list(raw["state_names"]),
        input_names=list(raw["input_names"]),
        output_names=list(raw["output_names"]),
        n_loop=int(raw["n_loop"]),
        lookahead=int(raw["lookahead"]),
        delay_samples=int(raw["delay_samples"]),
        preview_samples=int(raw["preview_samples"]),
    )
