"""The nonlinear Carvallo-Whipple bicycle: the benchmark bicycle at any lean.

Four rigid bodies (rear wheel, rear frame with the rigid rider, front frame, front
wheel), knife-edge wheels rolling without slip on flat level ground, the 25 benchmark
parameters plus g of :class:`~bikerider.WhippleParameters` (Meijaard et al. 2007);
derived symbolically (``derivation/derive_nonlinear.py``) and checked against the
nonlinear benchmark of Basu-Mandal, Chatterjee & Papadopoulos (2007), Table 1.

State, 11 entries (:attr:`NonlinearWhippleModel.state_names`): ``[x, y, yaw, roll,
pitch, steer, rear_wheel, front_wheel, roll_rate, steer_rate, rear_wheel_rate]`` [m,
rad, rad/s], benchmark axes (x forward, y right, z down), (x, y) the rear contact
point, pitch the rear frame's (zero in the benchmark's reference configuration; it is
solved from the front wheel's contact at every evaluation, the state's pitch being
the solve's starting point). The wheel angles turn about the axles, so rolling forward
upright at speed v the rear wheel turns at -v/rR.

Inputs, 4 entries (:attr:`NonlinearWhippleModel.input_names`): roll torque on the rear
frame [N m], steer torque [N m], drive torque on the rear wheel, positive forward
[N m], lateral force at the rear frame's mass centre, horizontal [N].

:class:`NonlinearExtendedModel` is the same bicycle with the rider's upper torso
hinged on the rear frame (the bodies and hinge of :class:`~bikerider.ExtendedModel`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from . import _core
from ._validate import real
from .models import (
    ExtendedModel,
    LinearModel,
    ParametersLike,
    WhippleModel,
    _no_overrides,
    _read_rider_tables,
    _torso_tables,
    _whipple_parameters,
)
from .parameters import TorsoParameters, WhippleParameters

__all__ = [
    "NONLINEAR_MODELS",
    "NonlinearEvaluation",
    "NonlinearExtendedModel",
    "NonlinearModel",
    "NonlinearWhippleModel",
    "load_nonlinear",
]


class NonlinearEvaluation(NamedTuple):
    """One evaluation of the nonlinear bicycle's equations of motion."""

    #: Time derivative of the state (11 entries, state order).
    derivative: np.ndarray
    #: The pitch that puts the front wheel on the ground [rad].
    pitch: float
    #: Drive torque on the rear wheel [N m]: computed with the speed held, the input's
    #: when free.
    drive_torque: float


class NonlinearModel:
    """What every nonlinear plant offers (the core's plant in :attr:`_core`): names,
    the equations of motion, the energy and the linearisation. Not built directly:
    use :class:`NonlinearWhippleModel` or :class:`NonlinearExtendedModel`."""

    _core: _core.NonlinearModel
    _speed: str

    @property
    def name(self) -> str:
        """Short name, as in a study file (``nonlinear_whipple``, ``nonlinear_extended``)."""
        return self._core.name

    @property
    def description(self) -> str:
        """One line: what is simulated."""
        return self._core.description

    @property
    def speed(self) -> str:
        """``"held"`` or ``"free"``."""
        return self._speed

    @property
    def n_states(self) -> int:
        """Number of states."""
        return len(self._core.state_names)

    @property
    def state_names(self) -> tuple[str, ...]:
        """State names, in state order."""
        return tuple(self._core.state_names)

    @property
    def input_names(self) -> tuple[str, ...]:
        """Input names, in input order."""
        return tuple(self._core.input_names)

    def linear_model(self) -> LinearModel:
        """The linear model this plant linearises to about upright straight
        running."""
        raise NotImplementedError

    def whipple_reduction(self) -> WhippleModel:
        """The Whipple model of the same bicycle (torso locked): the rider's
        default internal model of this plant."""
        return self.linear_model().whipple_reduction()

    def upright_state(self, speed: float) -> np.ndarray:
        """Upright straight running at ``speed`` [m/s]."""
        return np.array(self._core.upright_state(float(speed)))

    def state(self, speed: float, **values: float) -> np.ndarray:
        """A state on the contact constraint: upright straight running at ``speed``
        [m/s] with the named entries set (any of :attr:`state_names` but pitch,
        e.g. ``roll=0.2, steer_rate=0.1``) and the pitch solved from the front
        wheel's contact. ValueError names an unknown entry, a non-finite value,
        or a roll and steer at which the front wheel cannot touch the ground."""
        state = self.upright_state(speed)
        for name, value in values.items():
            if name not in self.state_names or name == "pitch":
                raise ValueError(
                    f"{name} = {value!r}: not a state to set (states: "
                    f"{', '.join(n for n in self.state_names if n != 'pitch')}; pitch is solved)"
                )
            state[self.state_names.index(name)] = real(name, value)
        return np.array(self._core.project(state.tolist()))

    def check_state(self, state: npt.ArrayLike) -> None:
        """Raises ValueError unless ``state`` is finite and satisfies the contact
        constraints (within 1e-9 m); the message names the value that would."""
        self._core.check_state(np.asarray(state, dtype=float).ravel().tolist())

    def derivative(
        self, state: npt.ArrayLike, inputs: npt.ArrayLike | None = None
    ) -> tuple[np.ndarray, float]:
        """The state's time derivative under ``inputs`` (zero if None) and the drive
        torque on the rear wheel [N m] (computed with the speed held)."""
        n_inputs = len(self._core.input_names)
        forces = [0.0] * n_inputs if inputs is None else np.asarray(inputs, dtype=float).tolist()
        derivative, torque = self._core.derivative(
            np.asarray(state, dtype=float).ravel().tolist(), forces
        )
        return np.array(derivative), torque

    def energy(self, state: npt.ArrayLike) -> float:
        """Total mechanical energy of ``state`` [J], kinetic plus gravitational."""
        return self._core.energy(np.asarray(state, dtype=float).ravel().tolist())

    def linearised(self, speed: float) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) about upright straight running at ``speed`` [m/s] with the speed
        held, in the state and input order of the corresponding linear model's
        ``state_space(speed)``."""
        return self._core.linearised(float(speed))


class NonlinearWhippleModel(NonlinearModel):
    """The nonlinear Carvallo-Whipple bicycle (see the module doc).

    Parameters
    ----------
    parameters
        A :class:`WhippleParameters`, a mapping of the 26 benchmark names, a parameter
        file path, or None for the benchmark bicycle. Both wheel radii must be
        positive.
    speed
        ``"held"`` (default): the drive torque that keeps the rear wheel's rate
        constant is computed at every evaluation (the linear models' constant speed,
        exactly); ``"free"``: the drive torque is the input's, and torque-free the
        energy is conserved.
    """

    def __init__(self, parameters: ParametersLike = None, speed: str = "held") -> None:
        if parameters is None:
            parameters = WhippleParameters.benchmark()
        elif isinstance(parameters, (str, os.PathLike)):
            parameters = WhippleParameters.from_file(parameters)
        else:
            parameters = _whipple_parameters("parameters", parameters)
        if not isinstance(speed, str):
            raise ValueError(f"speed = {speed!r}: must be 'held' or 'free'")
        self._core = _core.NonlinearModel("nonlinear_whipple", parameters.as_dict(), None, speed)
        self._parameters = parameters
        self._values = parameters.as_dict()
        self._speed = speed

    @property
    def parameters(self) -> WhippleParameters:
        """The benchmark parameters."""
        return self._parameters

    def linear_model(self) -> WhippleModel:
        """The Whipple benchmark model of the same bicycle."""
        return WhippleModel(self._parameters)

    def evaluate(
        self, state: npt.ArrayLike, inputs: npt.ArrayLike | None = None
    ) -> NonlinearEvaluation:
        """The equations of motion at ``state`` under ``inputs`` (zero if None)."""
        forces = [0.0] * 4 if inputs is None else np.asarray(inputs, dtype=float).tolist()
        derivative, pitch, torque = _core.nonlinear_whipple_evaluate(
            self._values, np.asarray(state, dtype=float).tolist(), forces, self._speed
        )
        return NonlinearEvaluation(np.array(derivative), pitch, torque)

    def coordinate_accelerations(
        self, state: npt.ArrayLike, inputs: npt.ArrayLike | None = None
    ) -> np.ndarray:
        """The eight coordinates' second derivatives at ``state``."""
        forces = [0.0] * 4 if inputs is None else np.asarray(inputs, dtype=float).tolist()
        return np.array(
            _core.nonlinear_whipple_accelerations(
                self._values, np.asarray(state, dtype=float).tolist(), forces, self._speed
            )
        )

    def __repr__(self) -> str:
        return f"NonlinearWhippleModel(speed={self._speed!r})"

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self._parameters, self._speed))


class NonlinearExtendedModel(NonlinearModel):
    """The nonlinear extended plant: the Carvallo-Whipple bicycle at any lean with the
    rider's upper torso hinged on the rear frame, as :class:`~bikerider.ExtendedModel`
    has it (spring and damper at the hinge, lean torque between torso and rear frame,
    steer torque reacted on the torso), without linearising.

    State, 13 entries (:attr:`state_names`): ``[x, y, yaw, roll, pitch, steer, lean,
    rear_wheel, front_wheel, roll_rate, steer_rate, lean_rate, rear_wheel_rate]``, lean
    the torso's relative to the rear frame, positive to the right; the rest as in
    :class:`NonlinearWhippleModel`. Inputs, 5 entries (:attr:`input_names`): roll
    torque on the rear frame, steer torque, lean torque, drive torque on the rear wheel
    [N m], and a horizontal lateral force at the seat (the torso's hinge, where
    :class:`~bikerider.DetailedModel` applies its lateral force) [N].

    Parameters
    ----------
    rear_frame
        Benchmark parameters whose rear body is the rear frame *without* the torso;
        None for the benchmark bicycle with ``torso`` split off its rear body; or a
        parameter file, read as :class:`~bikerider.ExtendedModel` reads it (then
        ``torso`` must be None: the file's tables give it). Both wheel radii must be
        positive.
    torso
        :class:`TorsoParameters` or a mapping of them, or None for the default rider.
    speed
        ``"held"`` (default) or ``"free"``, as for :class:`NonlinearWhippleModel`
        (torque-free and undamped, ``"free"`` conserves the energy, the hinge
        spring's included).
    """

    def __init__(
        self,
        rear_frame: ParametersLike = None,
        torso: TorsoParameters | Mapping[str, Any] | None = None,
        speed: str = "held",
    ) -> None:
        if isinstance(rear_frame, (str, os.PathLike)):
            _no_overrides(rear_frame, torso=torso)
            rear_frame, torso, _ = _read_rider_tables(rear_frame)
        self._rear_frame, self._torso = _torso_tables(rear_frame, torso)
        if not isinstance(speed, str):
            raise ValueError(f"speed = {speed!r}: must be 'held' or 'free'")
        self._core = _core.NonlinearModel(
            "nonlinear_extended", self._rear_frame.as_dict(), self._torso.as_dict(), speed
        )
        self._speed = speed

    @property
    def parameters(self) -> WhippleParameters:
        """The rear frame's benchmark parameters (the rear body without the torso)."""
        return self._rear_frame

    @property
    def rear_frame(self) -> WhippleParameters:
        """The rear frame's benchmark parameters (as :attr:`parameters`)."""
        return self._rear_frame

    @property
    def torso(self) -> TorsoParameters:
        """The rider's upper torso."""
        return self._torso

    def linear_model(self) -> ExtendedModel:
        """The extended model of the same bicycle and torso, which this plant
        linearises to about upright straight running."""
        return ExtendedModel(self._rear_frame, self._torso)

    def __repr__(self) -> str:
        return f"NonlinearExtendedModel(speed={self._speed!r})"

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self._rear_frame, self._torso, self._speed))


#: Every nonlinear plant by its command-line name.
NONLINEAR_MODELS: dict[str, type[NonlinearModel]] = {
    "nonlinear_whipple": NonlinearWhippleModel,
    "nonlinear_extended": NonlinearExtendedModel,
}


def load_nonlinear(name: str, parameters: str | os.PathLike[str] | None = None) -> NonlinearModel:
    """The nonlinear plant called ``name`` (``nonlinear_whipple``,
    ``nonlinear_extended``) from a parameter file, or with its defaults when
    ``parameters`` is None."""
    if name not in NONLINEAR_MODELS:
        raise ValueError(
            f"unknown nonlinear plant '{name:.80}' (expected one of {', '.join(NONLINEAR_MODELS)})"
        )
    cls: Any = NONLINEAR_MODELS[name]
    return cls() if parameters is None else cls(parameters)
