"""Linear bicycle(-rider) models with one interface.

Every model exposes its state and input names, its state space at a speed, its
eigenvalues over speed with named modes, and its critical speeds, so analysis and
simulation code never branch on the model type.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from .parameters import WhippleParameters

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

__all__ = [
    "CanonicalMatrices",
    "CriticalSpeeds",
    "Crossing",
    "Eigen",
    "LinearModel",
    "Merge",
    "StableRange",
    "StateSpace",
    "WhippleModel",
]


class StateSpace(NamedTuple):
    """x' = A x + B u; for several speeds the arrays are stacked on a first axis."""

    A: NDArray[np.float64]
    B: NDArray[np.float64]


class Eigen(NamedTuple):
    """Eigenvalues sorted by real then imaginary part, with unit right eigenvectors
    (columns, A x = lambda x) and left eigenvectors (columns, q^H A = lambda q^H)."""

    values: NDArray[np.complex128]
    right: NDArray[np.complex128]
    left: NDArray[np.complex128]


class CanonicalMatrices(NamedTuple):
    """M q'' + v C1 q' + (g K0 + v^2 K2) q = f of the Whipple benchmark."""

    M: NDArray[np.float64]
    C1: NDArray[np.float64]
    K0: NDArray[np.float64]
    K2: NDArray[np.float64]


@dataclass(frozen=True)
class Crossing:
    """A speed where an eigenvalue (real) or a pair (oscillatory) crosses the
    imaginary axis."""

    speed: float
    """Speed of the crossing [m/s]."""
    frequency: float
    """Imaginary part at the crossing, 0 for a real root [rad/s]."""
    direction: str
    """``"stabilising"`` or ``"destabilising"`` as speed increases."""


@dataclass(frozen=True)
class Merge:
    """A speed where two real eigenvalues meet (a double root) and leave as a
    complex pair (``forms_pair``) or, the other way round, split into two real
    roots."""

    speed: float
    """Speed of the double root [m/s]."""
    eigenvalue: float
    """The double root [1/s]; sensitive, accurate to about sqrt(machine eps)."""
    forms_pair: bool
    """True when a complex pair forms as speed increases."""


@dataclass(frozen=True)
class StableRange:
    """A speed interval of asymptotic stability; ``stop`` is None when the model
    is still stable at the top of the search."""

    start: float
    stop: float | None


@dataclass(frozen=True)
class CriticalSpeeds:
    """Characteristic speeds [m/s], each refined to 1e-12 m/s."""

    weave: float | None
    """First speed where an oscillatory mode turns stable."""
    capsize: float | None
    """First speed where a real mode turns unstable."""
    stable_ranges: list[StableRange] = field(default_factory=list)
    oscillatory_crossings: list[Crossing] = field(default_factory=list)
    real_crossings: list[Crossing] = field(default_factory=list)
    merges: list[Merge] = field(default_factory=list)
    """Speeds where two real eigenvalues merge into a pair, or a pair splits."""

    @property
    def stable_speed_range(self) -> tuple[float, float | None] | None:
        """The first stable range as (start, stop), or None."""
        if not self.stable_ranges:
            return None
        first = self.stable_ranges[0]
        return (first.start, first.stop)


def _speeds_array(speeds: ArrayLike) -> tuple[NDArray[np.float64], bool]:
    array = np.asarray(speeds, dtype=float)
    if array.ndim > 1:
        raise ValueError(f"speeds must be a scalar or a 1-D array, got shape {array.shape}")
    return np.ascontiguousarray(array.reshape(-1)), array.ndim == 0


class LinearModel:
    """Base of all models: a thin typed layer over a core model."""

    def __init__(self, core: _core.Model) -> None:
        self._core = core

    @property
    def name(self) -> str:
        """Short name (``whipple``, ``extended``, ``detailed``)."""
        return self._core.name

    @property
    def state_names(self) -> list[str]:
        """Names of the states, in state order."""
        return list(self._core.state_names)

    @property
    def input_names(self) -> list[str]:
        """Names of the inputs, in input-column order."""
        return list(self._core.input_names)

    def coefficient_matrices(self) -> dict[str, NDArray[np.float64]]:
        """The model's coefficient matrices by name."""
        return dict(self._core.coefficient_matrices())

    def state_space(self, speed: ArrayLike) -> StateSpace:
        """A(v), B(v) at a speed [m/s], or stacked over a 1-D array of speeds."""
        speeds, scalar = _speeds_array(speed)
        if scalar:
            return StateSpace(*self._core.state_space(float(speeds[0])))
        return StateSpace(*self._core.state_space_many(speeds))

    def eigenvalues(self, speeds: ArrayLike) -> NDArray[np.complex128]:
        """Eigenvalues [1/s] at each speed, sorted by real then imaginary part:
        shape (n_speeds, n_states), or (n_states,) for a scalar speed."""
        array, scalar = _speeds_array(speeds)
        values = self._core.eigenvalues(array)
        return values[0] if scalar else values

    def eigenvectors(self, speed: float) -> Eigen:
        """Eigenvalues with right and left eigenvectors at one speed."""
        return Eigen(*self._core.eigen(float(speed)))

    def mode_names(self, speeds: ArrayLike) -> list[list[str]]:
        """A mode name for every eigenvalue of :meth:`eigenvalues`, per speed."""
        array, scalar = _speeds_array(speeds)
        names = self._core.mode_names(self._core.eigenvalues(array))
        return names[0] if scalar else names

    def critical_speeds(
        self, min_speed: float = 0.0, max_speed: float = 20.0, step: float = 0.01
    ) -> CriticalSpeeds:
        """Weave and capsize speeds, every crossing of the imaginary axis, merges of
        real roots and the stable speed ranges, searched on a grid of ``step`` from
        ``min_speed`` to ``max_speed`` and refined to 1e-12 m/s."""
        raw = self._core.critical_speeds(float(min_speed), float(max_speed), float(step))
        return CriticalSpeeds(
            weave=raw["weave_speed"],
            capsize=raw["capsize_speed"],
            stable_ranges=[StableRange(a, b) for a, b in raw["stable_ranges"]],
            oscillatory_crossings=[Crossing(*c) for c in raw["oscillatory_crossings"]],
            real_crossings=[Crossing(*c) for c in raw["real_crossings"]],
            merges=[Merge(*m) for m in raw["merges"]],
        )

    def plot_eigenvalues(
        self, speeds: ArrayLike | None = None, ax: Axes | None = None, **kwargs: Any
    ) -> Axes:
        """Real (solid) and imaginary (dashed) parts of the eigenvalues vs speed,
        coloured by mode, with the stable speed range shaded (as Fig. 2 of
        Edelmann et al. 2015). Needs matplotlib (``bikerider[plot]``)."""
        from .plotting import plot_eigenvalues

        return plot_eigenvalues(self, speeds, ax=ax, **kwargs)

    def to_scipy(self, speed: float) -> Any:
        """The state space at ``speed`` as ``scipy.signal.StateSpace`` with every
        state as an output (needs scipy)."""
        try:
            from scipy import signal
        except ImportError:  # pragma: no cover - depends on the environment
            raise ImportError("to_scipy needs scipy: pip install 'bikerider[interop]'") from None
        a, b = self.state_space(float(speed))
        n, m = b.shape
        return signal.StateSpace(a, b, np.eye(n), np.zeros((n, m)))

    def to_control(self, speed: float) -> Any:
        """The state space at ``speed`` as a python-control ``StateSpace`` with named
        states, inputs and outputs (every state is an output; needs ``control``)."""
        try:
            import control
        except ImportError:  # pragma: no cover - depends on the environment
            raise ImportError(
                "to_control needs python-control: pip install 'bikerider[interop]'"
            ) from None
        a, b = self.state_space(float(speed))
        n, m = b.shape
        return control.ss(
            a,
            b,
            np.eye(n),
            np.zeros((n, m)),
            states=self.state_names,
            inputs=self.input_names,
            outputs=self.state_names,
            name=f"{self.name}@{float(speed):g}m/s",
        )

    def __repr__(self) -> str:
        return f"{type(self).__name__}(states={self.state_names}, inputs={self.input_names})"


ParametersLike = WhippleParameters | Mapping[str, Any] | str | Path | None


class WhippleModel(LinearModel):
    """The Whipple benchmark bicycle (Meijaard et al. 2007), the rider's internal
    model in Edelmann et al. (2015).

    States ``[roll, steer, roll_rate, steer_rate]`` [rad, rad/s]; inputs
    ``[roll_torque, steer_torque]`` [N m].

    Parameters
    ----------
    parameters
        A :class:`WhippleParameters`, a mapping of the 26 benchmark names, a
        parameter file path, or None for the benchmark bicycle.
    """

    def __init__(self, parameters: ParametersLike = None) -> None:
        if parameters is None:
            parameters = WhippleParameters.benchmark()
        elif isinstance(parameters, (str, Path)):
            parameters = WhippleParameters.from_file(parameters)
        elif not isinstance(parameters, WhippleParameters):
            parameters = WhippleParameters(parameters)
        self._parameters = parameters
        super().__init__(_core.Model.whipple(parameters.as_dict()))

    @property
    def parameters(self) -> WhippleParameters:
        """The benchmark parameters of this model."""
        return self._parameters

    def canonical_matrices(self) -> CanonicalMatrices:
        """M, C1, K0, K2 of M q'' + v C1 q' + (g K0 + v^2 K2) q = f."""
        m = self.coefficient_matrices()
        return CanonicalMatrices(m["M"], m["C1"], m["K0"], m["K2"])

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self._parameters,))
