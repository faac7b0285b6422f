"""Design variables in a designer's units (see ``docs/design.rst``).

The geometry of a Whipple bicycle — head angle, fork offset, wheel radii, wheel
base, with the trail derived, c = (rF sin λ − d) / cos λ (Meijaard et al. 2007) —
read from a parameter set with :func:`geometry` and changed with
:func:`with_geometry`, which carries the front frame (fork and handlebar) with the
steer axis as a real fork is: a change of head angle turns it about the front
wheel centre, its inertia tensor rotated, so the trail follows. A
:class:`DesignSpace` names variables with absolute bounds over a base set; each
candidate is validated like any parameter set, and an invalid one is a named
``ValueError`` from :meth:`DesignSpace.apply`, or a reason from
:meth:`DesignSpace.is_feasible`. The computations are in the Rust core
(``rust/src/design/``).

>>> import math
>>> from bikerider import WhippleParameters, design
>>> g = design.geometry(WhippleParameters.benchmark())
>>> round(g.head_angle_deg, 12), round(g.trail, 12), round(g.fork_offset, 6)
(72.0, 0.08, 0.032071)
>>> slack = design.with_geometry(WhippleParameters.benchmark(), head_angle=math.radians(70))
>>> round(design.geometry(slack).trail, 6)
0.09326
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from .parameters import WhippleParameters

__all__ = [
    "BODIES",
    "GEOMETRY_NAMES",
    "MOVES",
    "DesignSpace",
    "Feasibility",
    "Geometry",
    "geometry",
    "with_geometry",
]

#: The geometric quantities :func:`with_geometry` sets (``trail`` is derived).
GEOMETRY_NAMES: tuple[str, ...] = tuple(_core.DESIGN_GEOMETRY_NAMES)
#: The bodies of a frame move ``<body>.<move>``.
BODIES: tuple[str, ...] = tuple(_core.DESIGN_BODIES)
#: The frame moves: ``x_shift``, ``z_shift`` [m], ``mass_scale``, ``inertia_scale``.
MOVES: tuple[str, ...] = tuple(_core.DESIGN_MOVES)


def _real(name: str, value: Any) -> float:
    """A real number (not a boolean, not a string), or a ValueError naming it."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} = {value!r:.80}: must be a real number")
    return float(value)


def _parameters(params: Mapping[str, Any]) -> WhippleParameters:
    if isinstance(params, WhippleParameters):
        return params
    return WhippleParameters(params)


@dataclass(frozen=True)
class Geometry:
    """The geometry of a Whipple bicycle (SI units, angles in radians)."""

    #: Head angle from the horizontal, π/2 − λ [rad].
    head_angle: float
    #: Perpendicular distance of the front wheel centre from the steer axis,
    #: positive forward [m].
    fork_offset: float
    #: Trail, (rF sin λ − d) / cos λ [m].
    trail: float
    #: Front wheel radius rF [m].
    front_wheel_radius: float
    #: Rear wheel radius rR [m].
    rear_wheel_radius: float
    #: Wheel base w [m].
    wheelbase: float

    @property
    def head_angle_deg(self) -> float:
        """Head angle [deg]."""
        return math.degrees(self.head_angle)

    @property
    def steer_axis_tilt(self) -> float:
        """Steer axis tilt λ = π/2 − head angle [rad]."""
        return math.pi / 2 - self.head_angle


def geometry(params: Mapping[str, Any]) -> Geometry:
    """The geometry of a parameter set (a :class:`WhippleParameters` or a mapping
    of the 26 benchmark names)."""
    return Geometry(*_core.design_geometry(_parameters(params).as_dict()))


def with_geometry(params: Mapping[str, Any], **changes: float) -> WhippleParameters:
    """``params`` with its geometry changed: any of ``head_angle`` [rad],
    ``fork_offset``, ``front_wheel_radius``, ``rear_wheel_radius``, ``wheelbase``
    [m]; the others are kept. The front frame moves with the steer axis (a head
    angle change turns it about the front wheel centre, a wheel base change moves
    it forward, a front wheel radius change lifts it), the rear body stays. An
    unknown name, ``trail`` (derived) or an invalid result is a ``ValueError``."""
    values = {name: _real(name, value) for name, value in changes.items()}
    return WhippleParameters(_core.design_with_geometry(_parameters(params).as_dict(), values))


@dataclass(frozen=True)
class Feasibility:
    """Whether a candidate is feasible, and if not, why; true when feasible."""

    feasible: bool
    #: The reason an infeasible candidate is refused ("" when feasible).
    reason: str

    def __bool__(self) -> bool:
        return self.feasible


class DesignSpace:
    """A base parameter set and design variables with absolute bounds.

    Parameters
    ----------
    base
        The base set (a :class:`WhippleParameters` or a mapping).
    variables
        Name → (lower, upper). A name is a benchmark parameter (``mB``, ``lam``),
        a geometric quantity of :data:`GEOMETRY_NAMES` (its value, not a change)
        or a frame move ``<body>.<move>`` of :data:`BODIES` and :data:`MOVES`
        (a shift from the base in metres, or a factor). The order of the mapping
        is the order of a candidate's values.
    """

    __slots__ = ("_base", "_core")

    def __init__(self, base: Mapping[str, Any], variables: Mapping[str, Sequence[float]]) -> None:
        if not isinstance(variables, Mapping):
            raise TypeError(
                f"variables must be a mapping of name to (lower, upper), "
                f"got {type(variables).__name__}"
            )
        triples = []
        for name, bounds in variables.items():
            if not isinstance(name, str):
                raise ValueError(f"design variable = {name!r}: must be a name (a string)")
            if isinstance(bounds, np.ndarray):
                bounds = bounds.tolist()
            pair: Sequence[Any] = (
                (bounds,)
                if isinstance(bounds, (str, bytes)) or not isinstance(bounds, Sequence)
                else bounds
            )
            if len(pair) != 2:
                raise ValueError(
                    f"bounds of {name} = {bounds!r:.80}: must be two numbers (lower, upper)"
                )
            lower, upper = (_real(f"bounds of {name}", b) for b in pair)
            triples.append((name, lower, upper))
        self._base = _parameters(base)
        self._core = _core.DesignSpace(self._base.as_dict(), triples)

    @property
    def base(self) -> WhippleParameters:
        """The base parameter set."""
        return self._base

    @property
    def names(self) -> tuple[str, ...]:
        """The variables' names, in the order of a candidate's values."""
        return tuple(self._core.names)

    @property
    def bounds(self) -> NDArray[np.float64]:
        """Bounds as an array of shape (n, 2): lower, upper."""
        return np.column_stack([self._core.lower, self._core.upper]).astype(np.float64)

    def _values(self, x: ArrayLike) -> list[float]:
        array = np.asarray(x, dtype=np.float64)
        if array.ndim != 1:
            raise ValueError(
                f"x has shape {array.shape}: must be one value per variable ({len(self.names)})"
            )
        return [float(v) for v in array]

    def apply(self, x: ArrayLike) -> WhippleParameters:
        """The candidate of values ``x`` (one per variable, in bounds), validated.
        An invalid one is a ``ValueError`` naming the values."""
        return WhippleParameters(self._core.apply(self._values(x)))

    def is_feasible(self, x: ArrayLike) -> Feasibility:
        """Whether :meth:`apply` accepts ``x``, with the reason if not; a wrong
        number of values is a ``ValueError``."""
        reason = self._core.infeasibility(self._values(x))
        return Feasibility(reason is None, reason or "")

    def __repr__(self) -> str:
        inner = ", ".join(
            f"{n!r}: ({lo!r}, {hi!r})"
            for n, (lo, hi) in zip(self.names, self.bounds.tolist(), strict=True)
        )
        return f"DesignSpace({{{inner}}})"
