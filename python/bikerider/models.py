"""Linear bicycle(-rider) models with one interface.

Every model exposes its state and input names, its state space at a speed, its
eigenvalues over speed with named modes, and its critical speeds, so analysis and
simulation code never branch on the model type.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from ._validate import reals
from .parameters import (
    TorsoParameters,
    TyreParameters,
    WhippleParameters,
    _in_file,
    _validate_other_tables,
    read_parameter_file,
)

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

__all__ = [
    "CanonicalMatrices",
    "CriticalSpeeds",
    "Crossing",
    "DetailedModel",
    "DetailedNoTorsoModel",
    "Eigen",
    "ExtendedModel",
    "LinearModel",
    "MODELS",
    "Merge",
    "PlantChoice",
    "StableRange",
    "StateSpace",
    "WhippleModel",
    "default_plant",
    "default_plant_choice",
    "load_model",
    "merge_torso",
    "split_torso",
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
    array = reals("speeds", speeds)
    if array.ndim > 1:
        raise ValueError(f"speeds must be a scalar or a 1-D array, got shape {array.shape}")
    return np.ascontiguousarray(array.reshape(-1)), array.ndim == 0


class LinearModel:
    """Base of all models: a thin typed layer over a core model."""

    #: Lowest speed of default speed searches and plots [m/s].
    min_speed: float = 0.0
    #: What the model is, in words (the command line's plant line).
    description: str = ""

    def __init__(self, core: _core.Model) -> None:
        self._core = core

    @property
    def name(self) -> str:
        """Short name (``whipple``, ``extended``, ``detailed``, ``detailed_no_torso``)."""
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

    @overload
    def mode_names(self, speeds: float) -> list[str]: ...
    @overload
    def mode_names(self, speeds: Sequence[float] | NDArray[np.floating]) -> list[list[str]]: ...
    def mode_names(self, speeds: ArrayLike) -> list[str] | list[list[str]]:
        """A mode name for every eigenvalue of :meth:`eigenvalues`, shaped as it
        is: a list of names for a scalar speed, a list of such lists (one per
        speed) for a sequence or array of speeds, even of length one."""
        array, scalar = _speeds_array(speeds)
        _, names = self._core.modes(array)
        return names[0] if scalar else names

    def critical_speeds(
        self, min_speed: float | None = None, max_speed: float = 20.0, step: float = 0.01
    ) -> CriticalSpeeds:
        """Weave and capsize speeds, every crossing of the imaginary axis, merges of
        real roots and the stable speed ranges, searched on a grid of ``step`` from
        ``min_speed`` to ``max_speed`` and refined to 1e-12 m/s."""
        low = self.min_speed if min_speed is None else float(min_speed)
        raw = self._core.critical_speeds(low, float(max_speed), float(step))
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

    def system_lean_row(self) -> NDArray[np.float64]:
        """Row over the states giving, to first order, the lean of the combined
        centre of mass of bicycle and rider: the roll equation's gravitational
        moment divided by its roll coefficient. For the Whipple model
        phi + S_A delta / (m_T h_T) (steering shifts the front assembly sideways);
        with a torso also m_t (h_t - h_hinge) phi_r / (m h). This is the lean that
        atan(v^2/(gR)) predicts in a steady turn."""
        return _core.system_lean_row(self._core)

    def whipple_reduction(self) -> WhippleModel:
        """The Whipple model of the same bicycle with any torso locked to the rear
        frame and tyres that do not slip: the rider's default internal model of
        this plant."""
        return WhippleModel(_core.whipple_reduction(self._core))

    def to_scipy(self, speed: float) -> Any:
        """The state space at ``speed`` [m/s] as ``scipy.signal.StateSpace`` with
        every state as an output (needs scipy, ``bikerider[interop]``)."""
        from .interop import signal_module

        signal = signal_module()
        a, b = self.state_space(float(speed))
        n, m = b.shape
        return signal.StateSpace(a, b, np.eye(n), np.zeros((n, m)))

    def to_control(self, speed: float, name: str | None = None) -> Any:
        """The state space at ``speed`` [m/s] as a python-control ``StateSpace``
        with named states, inputs and outputs (every state is an output), named
        ``{model}_v{speed}`` (``whipple_v4p5``) unless ``name`` is given; every
        name is an identifier, as ``control.interconnect`` needs. Needs
        ``control`` (``bikerider[interop]``)."""
        from .interop import control_module, identifier, system_name

        control = control_module()
        a, b = self.state_space(float(speed))
        n, m = b.shape
        states = [identifier(s) for s in self.state_names]
        return control.ss(
            a,
            b,
            np.eye(n),
            np.zeros((n, m)),
            states=states,
            inputs=[identifier(s) for s in self.input_names],
            outputs=states,
            name=identifier(name) if name is not None else system_name(self.name, speed),
        )

    def __repr__(self) -> str:
        return f"{type(self).__name__}(states={self.state_names}, inputs={self.input_names})"


ParametersLike = WhippleParameters | Mapping[str, Any] | str | Path | None


def _kind(value: Any) -> str:
    """The type and a short text of an argument, for TypeErrors."""
    text = repr(value)
    return f"{type(value).__name__} {text if len(text) <= 80 else text[:77] + '...'}"


def _whipple_parameters(argument: str, parameters: Any) -> WhippleParameters:
    """A WhippleParameters from what the constructors accept, or a TypeError
    naming the argument."""
    if isinstance(parameters, WhippleParameters):
        return parameters
    if isinstance(parameters, Mapping):
        return WhippleParameters(parameters)
    raise TypeError(
        f"{argument} must be a WhippleParameters, a mapping of the 26 benchmark names, "
        f"a parameter file path or None, got {_kind(parameters)}"
    )


class WhippleModel(LinearModel):
    """The Whipple benchmark bicycle (Meijaard et al. 2007), the rider's internal
    model in Edelmann et al. (2015).

    States ``[roll, steer, roll_rate, steer_rate]`` [rad, rad/s]; inputs
    ``[roll_torque, steer_torque]`` [N m].

    Parameters
    ----------
    parameters
        A :class:`WhippleParameters`, a mapping of the 26 benchmark names, a
        parameter file path (see :meth:`WhippleParameters.from_file`), or None for
        the benchmark bicycle.
    """

    description = "whipple (rigid rider, tyres that do not slip)"

    def __init__(self, parameters: ParametersLike = None) -> None:
        if parameters is None:
            parameters = WhippleParameters.benchmark()
        elif isinstance(parameters, (str, os.PathLike)):
            parameters = WhippleParameters.from_file(parameters)
        else:
            parameters = _whipple_parameters("parameters", parameters)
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


def _torso_tables(
    rear_frame: ParametersLike,
    torso: TorsoParameters | Mapping[str, Any] | None,
) -> tuple[WhippleParameters, TorsoParameters]:
    """The rear frame and torso of a rider model: with no rear frame given, the
    benchmark bicycle with the torso split off its rear body."""
    if torso is None:
        torso = TorsoParameters.default()
    elif isinstance(torso, Mapping):
        torso = TorsoParameters(torso)
    else:
        raise TypeError(f"torso must be a TorsoParameters, a mapping or None, got {_kind(torso)}")
    if rear_frame is None:
        rear = split_torso(WhippleParameters.benchmark(), torso)
    else:
        rear = _whipple_parameters("rear_frame", rear_frame)
    return rear, torso


def split_torso(
    bicycle: WhippleParameters | Mapping[str, Any], torso: TorsoParameters | Mapping[str, Any]
) -> WhippleParameters:
    """The rear frame left when ``torso`` is split off the rear body of ``bicycle``
    (parallel-axis theorem); ValueError when the remainder is not physical."""
    bicycle = WhippleParameters(bicycle)
    torso = TorsoParameters(torso)
    return WhippleParameters(_core.split_torso_parameters(bicycle.as_dict(), torso.as_dict()))


def merge_torso(
    rear_frame: WhippleParameters | Mapping[str, Any], torso: TorsoParameters | Mapping[str, Any]
) -> WhippleParameters:
    """Rear frame and torso merged into one rigid rear body: the Whipple model of
    the bicycle with a rigid rider."""
    rear = WhippleParameters(rear_frame)
    torso = TorsoParameters(torso)
    return WhippleParameters(_core.merge_torso_parameters(rear.as_dict(), torso.as_dict()))


def _no_overrides(path: str | os.PathLike[str], **tables: Any) -> None:
    """A model built from a parameter file takes its tables from the file."""
    given = [name for name, value in tables.items() if value is not None]
    if given:
        raise TypeError(
            f"parameter file '{os.fspath(path)}' given with {', '.join(given)}: put the "
            f"{' and '.join(given)} in the file's tables, or give mappings instead of the file"
        )


def _read_rider_tables(
    path: str | Path,
) -> tuple[WhippleParameters, TorsoParameters, dict[str, Any]]:
    """Tables of a rider-model file. With a ``torso`` table the ``bicycle`` table's
    rear body is the rear frame without the torso; without one, the bicycle (or the
    benchmark, if absent too) carries a rigid rider and the default torso is split
    off it."""
    tables = read_parameter_file(path)
    # Every table is checked, whichever the model uses, and errors name the file.
    _validate_other_tables(tables, path)

    def build() -> tuple[WhippleParameters, TorsoParameters]:
        if "torso" in tables:
            torso = TorsoParameters(tables["torso"])
            bicycle = tables.get("bicycle")
            rear = (
                split_torso(WhippleParameters.benchmark(), torso)
                if bicycle is None
                else WhippleParameters(bicycle)
            )
        else:
            torso = TorsoParameters.default()
            whole = WhippleParameters(tables.get("bicycle", WhippleParameters.benchmark()))
            rear = split_torso(whole, torso)
        return rear, torso

    rear, torso = _in_file(path, build)
    return rear, torso, tables


class _RiderBodyModel(LinearModel):
    """Shared by the two models with an upper torso."""

    _rear_frame: WhippleParameters
    _torso: TorsoParameters

    @property
    def rear_frame(self) -> WhippleParameters:
        """Benchmark parameters of the bicycle whose rear body excludes the torso."""
        return self._rear_frame

    @property
    def torso(self) -> TorsoParameters:
        """The rider's upper torso."""
        return self._torso

    def merged(self) -> WhippleModel:
        """The Whipple model of the same bicycle with the torso locked to the rear
        frame (the rider's internal model)."""
        return WhippleModel(merge_torso(self._rear_frame, self._torso))


class ExtendedModel(_RiderBodyModel):
    """The Whipple bicycle with the rider's upper torso as an inverted pendulum on
    a spring–damper hinge (Edelmann et al. 2015, eq. 2–3).

    States ``[roll, lean, steer, roll_rate, lean_rate, steer_rate]`` (``lean`` is
    the torso's roll relative to the rear frame); inputs ``[lean_torque,
    steer_torque]``: M q'' + (C0 + v C1) q' + (K0 + v^2 K2) q = E f. Unlike the
    Whipple canonical form, gravity and the hinge spring are inside K0.

    Parameters
    ----------
    rear_frame
        Benchmark parameters whose rear body is the rear frame *without* the torso;
        None for the benchmark bicycle with ``torso`` split off its rear body; or a
        parameter file, read as :meth:`from_file` reads it (then ``torso`` must be
        None: the file's tables give it).
    torso
        :class:`TorsoParameters`, or None for the default rider.
    steer_reaction
        ``"torso"`` (the paper: hands on the handlebar) or ``"rear_frame"``: the body
        on which the steer torque is reacted.
    """

    description = "extended (torso, tyres that do not slip)"

    def __init__(
        self,
        rear_frame: ParametersLike = None,
        torso: TorsoParameters | Mapping[str, Any] | None = None,
        steer_reaction: str = "torso",
    ) -> None:
        if isinstance(rear_frame, (str, os.PathLike)):
            _no_overrides(rear_frame, torso=torso)
            rear_frame, torso, _ = _read_rider_tables(rear_frame)
        self._rear_frame, self._torso = _torso_tables(rear_frame, torso)
        self._steer_reaction = steer_reaction
        super().__init__(
            _core.Model.extended(self._rear_frame.as_dict(), self._torso.as_dict(), steer_reaction)
        )

    @classmethod
    def from_file(cls, path: str | Path, steer_reaction: str = "torso") -> ExtendedModel:
        """From a file with ``bicycle`` and ``torso`` tables (see
        :func:`read_parameter_file`); absent tables take the defaults."""
        rear, torso, _ = _read_rider_tables(path)
        return _in_file(path, lambda: cls(rear, torso, steer_reaction))

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self._rear_frame, self._torso, self._steer_reaction))


class DetailedModel(_RiderBodyModel):
    """The bicycle–rider model with laterally slipping tyres and first-order tyre
    lag (sigma/v) F' + F = Fz (C_alpha alpha + C_gamma gamma).

    States ``[lateral_velocity, yaw_rate, roll, roll_rate, lean, lean_rate, steer,
    steer_rate, rear_lateral_force, front_lateral_force]``; inputs ``[steer_torque,
    lean_torque, lateral_force]`` (a lateral disturbance force at the hinge). Speed
    must be positive.
    """

    description = "detailed (torso, slipping tyres)"

    #: Lowest speed searched for critical speeds [m/s]: the tyre lag grows as 1/v.
    min_speed: float = 0.1

    def __init__(
        self,
        rear_frame: ParametersLike = None,
        torso: TorsoParameters | Mapping[str, Any] | None = None,
        tyres: TyreParameters | Mapping[str, Any] | None = None,
        steer_reaction: str = "torso",
    ) -> None:
        if isinstance(rear_frame, (str, os.PathLike)):
            _no_overrides(rear_frame, torso=torso, tyres=tyres)
            rear_frame, torso, tables = _read_rider_tables(rear_frame)
            if "tyres" in tables:
                tyres = TyreParameters.from_table(tables["tyres"])
        self._rear_frame, self._torso = _torso_tables(rear_frame, torso)
        if tyres is None:
            self._tyres = TyreParameters.default()
        elif isinstance(tyres, TyreParameters):
            self._tyres = tyres
        elif isinstance(tyres, Mapping):
            self._tyres = TyreParameters.from_table(tyres)
        else:
            raise TypeError(
                f"tyres must be a TyreParameters, a mapping or None, got {_kind(tyres)}"
            )
        self._steer_reaction = steer_reaction
        super().__init__(
            _core.Model.detailed(
                self._rear_frame.as_dict(),
                self._torso.as_dict(),
                self._tyres.rear.as_dict(),
                self._tyres.front.as_dict(),
                steer_reaction,
            )
        )

    @property
    def tyres(self) -> TyreParameters:
        """Rear and front tyre."""
        return self._tyres

    def rigid(self) -> ExtendedModel:
        """The extended model of the same bicycle and rider: tyres that do not slip."""
        return ExtendedModel(self._rear_frame, self._torso, self._steer_reaction)

    @classmethod
    def from_file(cls, path: str | Path, steer_reaction: str = "torso") -> DetailedModel:
        """From a file with ``bicycle``, ``torso`` and ``tyres`` tables; absent tables
        take the defaults."""
        rear, torso, tables = _read_rider_tables(path)
        tyres = TyreParameters.from_table(tables["tyres"]) if "tyres" in tables else None
        return _in_file(path, lambda: cls(rear, torso, tyres, steer_reaction))

    def __reduce__(self) -> tuple[Any, ...]:
        return (
            type(self),
            (self._rear_frame, self._torso, self._tyres, self._steer_reaction),
        )


def _tyre_parameters(tyres: TyreParameters | Mapping[str, Any] | None) -> TyreParameters:
    if tyres is None:
        return TyreParameters.default()
    if isinstance(tyres, TyreParameters):
        return tyres
    if isinstance(tyres, Mapping):
        return TyreParameters.from_table(tyres)
    raise TypeError(f"tyres must be a TyreParameters, a mapping or None, got {_kind(tyres)}")


def _read_bicycle_tables(path: str | Path) -> tuple[WhippleParameters, TyreParameters | None]:
    """The whole bicycle of a parameter file (its ``bicycle`` table; with a ``torso``
    table too, the rear frame and torso merged into one rigid rear body) and its
    ``tyres`` table, if any."""
    tables = read_parameter_file(path)
    _validate_other_tables(tables, path)

    def build() -> tuple[WhippleParameters, TyreParameters | None]:
        bicycle = tables.get("bicycle")
        if "torso" in tables:
            torso = TorsoParameters(tables["torso"])
            rear = (
                split_torso(WhippleParameters.benchmark(), torso)
                if bicycle is None
                else WhippleParameters(bicycle)
            )
            whole = merge_torso(rear, torso)
        elif bicycle is None:
            raise ValueError("the file has no 'bicycle' table")
        else:
            whole = WhippleParameters.from_file(path)
        tyres = TyreParameters.from_table(tables["tyres"]) if "tyres" in tables else None
        return whole, tyres

    return _in_file(path, build)


class DetailedNoTorsoModel(LinearModel):
    """The detailed model without the torso degree of freedom: the Whipple bodies
    (rear body B with any rider rigid on it, as in the benchmark) on laterally
    slipping tyres with first-order lag (sigma/v) F' + F = Fz (C_alpha alpha +
    C_gamma gamma), the tyre law of :class:`DetailedModel`. The default riding plant
    of a bicycle that carries no rider (see :func:`default_plant`).

    States ``[lateral_velocity, yaw_rate, roll, roll_rate, steer, steer_rate,
    rear_lateral_force, front_lateral_force]``; inputs ``[steer_torque,
    lateral_force]``: the lateral disturbance force acts horizontally at the rear
    body's centre of mass (xB, zB), the steer torque is reacted on the rear body.
    Speed must be positive.

    Parameters
    ----------
    parameters
        The bicycle: a :class:`WhippleParameters`, a mapping of the 26 benchmark
        names, a parameter file path (its ``bicycle`` and ``tyres`` tables, see
        :meth:`from_file`) or None for the benchmark bicycle.
    tyres
        :class:`TyreParameters` (or a ``tyres`` table), None for the defaults (or a
        file's ``tyres`` table).
    """

    description = "detailed, no torso (rigid rider, slipping tyres)"

    #: Lowest speed searched for critical speeds [m/s]: the tyre lag grows as 1/v.
    min_speed: float = 0.1

    def __init__(
        self,
        parameters: ParametersLike = None,
        tyres: TyreParameters | Mapping[str, Any] | None = None,
    ) -> None:
        file_tyres = None
        if parameters is None:
            parameters = WhippleParameters.benchmark()
        elif isinstance(parameters, (str, os.PathLike)):
            parameters, file_tyres = _read_bicycle_tables(parameters)
        else:
            parameters = _whipple_parameters("parameters", parameters)
        self._parameters = parameters
        self._tyres = _tyre_parameters(tyres if tyres is not None else file_tyres)
        super().__init__(
            _core.Model.detailed_no_torso(
                parameters.as_dict(), self._tyres.rear.as_dict(), self._tyres.front.as_dict()
            )
        )

    @property
    def parameters(self) -> WhippleParameters:
        """The bicycle's benchmark parameters (rear body as given)."""
        return self._parameters

    @property
    def tyres(self) -> TyreParameters:
        """Rear and front tyre."""
        return self._tyres

    def rigid(self) -> WhippleModel:
        """The Whipple model of the same bicycle: tyres that do not slip."""
        return WhippleModel(self._parameters)

    @classmethod
    def from_file(cls, path: str | Path) -> DetailedNoTorsoModel:
        """From a file's ``bicycle`` table (the whole bicycle; with a ``torso`` table
        as well, the rear frame and that torso merged rigidly) and ``tyres`` table;
        BicycleParameters' ``*Benchmark.txt`` files are read as well."""
        return cls(Path(path))

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self._parameters, self._tyres))


class PlantChoice(NamedTuple):
    """The default riding plant of a parameter set and why it was chosen."""

    model: DetailedModel | DetailedNoTorsoModel
    """The plant."""
    name: str
    """Its machine-readable name: ``detailed`` or ``detailed_no_torso``."""
    reason: str
    """Why, for people: ``"detailed (torso, slipping tyres)"`` or e.g. ``"detailed,
    no torso: the parameters carry no rider (rear body mass mB = 22.5 kg is not
    above the default torso's 51 kg)"``."""


def default_plant_choice(
    parameters: ParametersLike = None, carries_rider: bool | None = None
) -> PlantChoice:
    """The paper's default riding plant for a bicycle, with its name and reason.

    The bicycle (rear body with any rider rigid on it, as in the benchmark) carries
    a rider when its rear body mass mB is above the default torso's (51 kg) and the
    default torso can be split off it: it is ridden on the :class:`DetailedModel`
    with that torso split off and the default tyres. Otherwise — a bare bicycle, or
    ``carries_rider=False`` — it is ridden on the :class:`DetailedNoTorsoModel`
    with the default tyres. ``carries_rider=True`` insists on the torso: a
    ValueError naming the torso's and the rear body's mass when it cannot be split
    off. The rule is the core's (``models::default_plant``).

    Parameters
    ----------
    parameters
        None (the benchmark bicycle), a :class:`WhippleParameters`, a mapping of the
        26 benchmark names, or a parameter file path. A file with a ``torso`` table
        carries that rider (its ``bicycle`` table is the rear frame without it) and
        gives the detailed model of both; a file's ``tyres`` table replaces the
        default tyres.
    carries_rider
        None to decide by the rear body, or True/False.
    """
    if carries_rider is not None and not isinstance(carries_rider, bool):
        raise TypeError(f"carries_rider must be True, False or None, got {_kind(carries_rider)}")
    tyres: TyreParameters | None = None
    if isinstance(parameters, (str, os.PathLike)):
        path = parameters
        tables = _in_file(path, lambda: read_parameter_file(path))
        if "torso" in tables and carries_rider is not False:
            detailed = DetailedModel.from_file(path)
            return PlantChoice(detailed, detailed.name, _core.DETAILED_PLANT_REASON)
        whole, tyres = _read_bicycle_tables(path)
    elif parameters is None:
        whole = WhippleParameters.benchmark()
    else:
        whole = _whipple_parameters("parameters", parameters)
    name, reason, body, torso = _core.default_plant_choice(whole.as_dict(), carries_rider)
    model: DetailedModel | DetailedNoTorsoModel
    if torso is None:
        model = DetailedNoTorsoModel(WhippleParameters(body), tyres)
    else:
        model = DetailedModel(WhippleParameters(body), TorsoParameters(torso), tyres)
    return PlantChoice(model, name, reason)


def default_plant(
    parameters: ParametersLike = None, carries_rider: bool | None = None
) -> DetailedModel | DetailedNoTorsoModel:
    """The paper's default riding plant for a bicycle: :class:`DetailedModel` when it
    carries a rider, :class:`DetailedNoTorsoModel` when it does not; see
    :func:`default_plant_choice` (which also says why)."""
    return default_plant_choice(parameters, carries_rider).model


#: Every model by its command-line name.
MODELS: dict[str, type[LinearModel]] = {
    "whipple": WhippleModel,
    "extended": ExtendedModel,
    "detailed": DetailedModel,
    "detailed_no_torso": DetailedNoTorsoModel,
}


def load_model(name: str, parameters: str | Path | None = None) -> LinearModel:
    """The model called ``name`` (``whipple``, ``extended``, ``detailed``,
    ``detailed_no_torso``) from a parameter file, or with its defaults when
    ``parameters`` is None."""
    if not isinstance(name, str) or name not in MODELS:
        shown = name if isinstance(name, str) and len(name) <= 80 else _kind(name)
        raise ValueError(f"unknown model '{shown}' (expected one of {', '.join(MODELS)})")
    if parameters is not None and not isinstance(parameters, (str, os.PathLike)):
        raise TypeError(
            f"parameters must be a parameter file path or None, got {_kind(parameters)}"
        )
    # Every concrete model takes its defaults from a call without arguments.
    cls: Any = MODELS[name]
    model: LinearModel
    if parameters is None:
        model = cls()
    elif cls is WhippleModel:
        model = WhippleModel(parameters)
    else:
        model = cls.from_file(parameters)
    return model
