"""The rider control model (SPEC §5): a discrete LQ preview controller with human
properties, designed in Rust on an internal model.

The internal model is the Whipple benchmark by default (the rider's own belief
about the bicycle, which may differ from the plant), augmented with the path
errors: x_i = [e_y, e_ψ, φ, δ, φ', δ'] with e_y' = v e_ψ and
e_ψ' = (v δ + c δ') cos λ / w − v κ; with ``neuromuscular_model`` (default) the
rider's own neuromuscular low pass [T, T'] per channel is appended, its state
known from an efference copy of the rider's commands.

Design at speed v: exact zero-order-hold discretisation at the sample time Ts;
Bryson weights Q_ii = 1/scale_i², R = I/torque_scale²; P from the discrete
algebraic Riccati equation (structure-preserving doubling);
u_k = −K x_k − Σ_j K_j κ_{k+j} with K = (R + BᵀPB)⁻¹BᵀPA and
K_j = (R + BᵀPB)⁻¹Bᵀ(A_clᵀ)^j P E over the preview horizon Tp/Ts.

At run time (see :func:`bikerider.simulate.simulate`) every measured signal is
delayed by τ; with ``prediction`` the rider propagates the delayed measurement
over τ with its internal model and its own past commands; the command is
clipped at ``torque_limit``, motor noise is added, and the neuromuscular low
pass T'' = ω²(u − T) − 2ζωT' turns it into the applied torque.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import _core
from .models import LinearModel, WhippleModel

__all__ = ["DEFAULT_STATE_SCALES", "Rider", "RiderDesign"]

#: Bryson scales of the internal-model states (rad, rad/s): the deviation of each
#: that costs as much as ``torque_scale`` of torque.
DEFAULT_STATE_SCALES: dict[str, float] = {
    "roll": 0.1,
    "steer": 0.1,
    "roll_rate": 0.5,
    "steer_rate": 1.0,
    "lean": 0.1,
    "lean_rate": 0.5,
}


@dataclass(frozen=True)
class RiderDesign:
    """The rider's controller at one speed (arrays from the Rust design)."""

    speed: float
    state_names: list[str]
    """Internal states: lateral_deviation, heading_error, the internal model's
    states and (with a neuromuscular model) applied torque and its rate per channel."""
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


@dataclass(frozen=True)
class Rider:
    """A human-like rider: every property has the default of SPEC §5.

    Parameters
    ----------
    internal_model
        The rider's internal model of the bicycle (default: the Whipple
        benchmark bicycle); any model with the inputs in ``inputs``.
    perception_delay
        Delay τ on every measured signal [s] (0.1); a whole multiple of
        ``sample_time``.
    prediction
        Propagate the delayed measurement over τ with the internal model and the
        rider's past commands (True).
    neuromuscular_frequency, neuromuscular_damping
        ω [rad/s] (30) and ζ (0.707) of the low pass from commanded to applied torque.
    neuromuscular_model
        Design and predict with the neuromuscular low pass included (True); False
        designs on x_i = [e_y, e_ψ, φ, δ, φ', δ'] alone.
    preview_time
        Tp [s] (2); a whole multiple of ``sample_time``.
    sample_time
        Ts [s] (0.01); the command is held between samples.
    torque_limit
        Largest commanded torque per channel [N m] (50; ``inf`` for none).
    sensory_noise, motor_noise
        Standard deviations of white noise on every delayed measured signal (SI
        units) and on every commanded torque [N m] (0, 0).
    seed
        Seed of the noise generator (xoshiro256**).
    inputs
        Rider channels by input name: ``("steer_torque",)``; ``("lean_torque",)``
        is hands-free riding (needs a lean-torque internal model).
    lateral_deviation_scale, heading_error_scale
        Bryson scales [m] (0.1) and [rad] (0.1).
    state_scales
        Bryson scales of internal-model states by name (DEFAULT_STATE_SCALES).
    torque_scale
        Bryson scale of the torques [N m] (5).
    """

    internal_model: LinearModel = field(default_factory=WhippleModel)
    perception_delay: float = 0.1
    prediction: bool = True
    neuromuscular_frequency: float = 30.0
    neuromuscular_damping: float = 0.707
    neuromuscular_model: bool = True
    preview_time: float = 2.0
    sample_time: float = 0.01
    torque_limit: float = 50.0
    sensory_noise: float = 0.0
    motor_noise: float = 0.0
    seed: int = 0
    inputs: tuple[str, ...] = ("steer_torque",)
    lateral_deviation_scale: float = 0.1
    heading_error_scale: float = 0.1
    state_scales: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_STATE_SCALES))
    torque_scale: float = 5.0

    def properties(self) -> dict[str, Any]:
        """The properties the Rust core reads (everything but the internal model)."""
        # Not dataclasses.asdict: it would deep-copy the internal model.
        out = {name: getattr(self, name) for name in self.__dataclass_fields__}
        out.pop("internal_model")
        out["inputs"] = list(self.inputs)
        out["state_scales"] = {k: float(v) for k, v in self.state_scales.items()}
        out["seed"] = int(self.seed)
        for name in (
            "perception_delay",
            "neuromuscular_frequency",
            "neuromuscular_damping",
            "preview_time",
            "sample_time",
            "torque_limit",
            "sensory_noise",
            "motor_noise",
            "lateral_deviation_scale",
            "heading_error_scale",
            "torque_scale",
        ):
            out[name] = float(out[name])
        out["prediction"] = bool(out["prediction"])
        out["neuromuscular_model"] = bool(out["neuromuscular_model"])
        if out["seed"] < 0:
            raise ValueError(f"seed = {out['seed']}: must be non-negative")
        return out

    def design(self, speed: float) -> RiderDesign:
        """The LQ preview design at ``speed`` [m/s]."""
        raw = _core.rider_design(self.internal_model._core, self.properties(), float(speed))
        return RiderDesign(
            speed=raw["speed"],
            state_names=list(raw["state_names"]),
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

    def gain_schedule(self, speeds: Any) -> dict[str, NDArray[np.float64]]:
        """Feedback and preview gains designed at each of ``speeds``: arrays
        ``speeds``, ``K`` (n_speeds x inputs x states) and ``preview_gains``
        (n_speeds x horizon x inputs); interpolate linearly in speed."""
        speeds = np.asarray(speeds, dtype=float).reshape(-1)
        designs = [self.design(v) for v in speeds]
        return {
            "speeds": speeds,
            "K": np.stack([d.K for d in designs]),
            "preview_gains": np.stack([d.preview_gains for d in designs]),
        }
