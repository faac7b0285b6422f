"""Steady turns of the linear and the nonlinear plants, and where they part.

A steady turn at speed v [m/s] and lateral acceleration a [m/s²] holds roll, steer
(and the torso's lean) constant while the rear contact point runs on a circle at v
with yaw rate a / v; positive a is a right turn (benchmark axes: x forward, y right,
z down), in which roll, steer and yaw rate are positive. The core solves it
(``rust/src/steady_turn.rs``):

- for a linear model (:class:`~bikerider.WhippleModel`, :class:`~bikerider.ExtendedModel`,
  :class:`~bikerider.DetailedModel`, ...) as the equilibrium of its state space with
  the yaw rate a / v and the steer torque as the unknown input: linear in a, with
  the pitch and the drive torque zero;
- for a nonlinear plant (:class:`~bikerider.NonlinearWhippleModel`) with roll, steer
  and lean constant, their rates zero and the rear wheel's rate -v/rR: the
  independent accelerations zero and v × yaw rate = a, by Newton's method from the
  linear turn (continued from upright when that start fails). A ValueError names v
  and a when there is no steady turn (with knife-edge wheels rolling without slip
  that is where the steer angle would have to reach a right angle).

The drive torque that holds the speed in a steady turn is zero, because nothing
dissipates and the turn's energy is constant; the core computes it and finds it
zero to rounding.

:func:`linear_range` is the comparison behind the small-angle flag
(:data:`bikerider.simulate.SMALL_ANGLE_LIMIT`, ``docs/nonlinear.rst``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _core
from ._validate import real, reals
from .models import LinearModel
from .nonlinear import NonlinearModel

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = [
    "COMPARED",
    "RANGE_MAX_LATERAL_ACCELERATION",
    "RANGE_SPEEDS",
    "STEADY_STYLES",
    "LinearRange",
    "RangeEdge",
    "SteadyTurn",
    "linear_range",
    "plot_steady_turns",
    "steady_turn",
]

#: The quantities :func:`linear_range` compares.
COMPARED: tuple[str, ...] = tuple(_core.STEADY_COMPARED)
#: The speeds [m/s] at which the small-angle limit compares the steady turns.
RANGE_SPEEDS: tuple[float, ...] = tuple(_core.STEADY_RANGE_SPEEDS)
#: The largest lateral acceleration :func:`linear_range` searches by default, in g.
RANGE_MAX_LATERAL_ACCELERATION: float = float(_core.STEADY_RANGE_MAX_LATERAL_ACCELERATION)

Plant = LinearModel | NonlinearModel


@dataclass(frozen=True)
class SteadyTurn:
    """Steady turns of one plant at one speed, one per lateral acceleration; every
    array has the shape of the lateral accelerations given. Angles in rad, torques
    in N m."""

    #: The plant's short name (``whipple``, ``nonlinear_whipple``, ...).
    plant: str
    #: Speed of the rear contact point [m/s].
    speed: float
    #: Lateral acceleration of the rear contact point, v × yaw rate [m/s²].
    lateral_acceleration: np.ndarray
    #: Roll of the rear frame.
    roll: np.ndarray
    #: Steer angle.
    steer: np.ndarray
    #: The torso's lean relative to the rear frame (None without a torso).
    lean: np.ndarray | None
    #: The steer torque that holds the turn.
    steer_torque: np.ndarray
    #: Pitch of the rear frame (zero in the linear models).
    pitch: np.ndarray
    #: Yaw rate [rad/s].
    yaw_rate: np.ndarray
    #: Radius of the rear contact point's circle [m], signed like the lateral
    #: acceleration, infinite when running straight.
    radius: np.ndarray
    #: Drive torque on the rear wheel that holds the speed (zero: see the module doc).
    drive_torque: np.ndarray
    #: Lean of the combined centre of mass of bicycle and rider.
    system_lean: np.ndarray

    @property
    def linear(self) -> bool:
        """True for a linear model's turns."""
        return not self.plant.startswith("nonlinear")


def _core_plant(plant: Any) -> tuple[Any, bool]:
    """The core object of ``plant`` and whether it is nonlinear."""
    if isinstance(plant, NonlinearModel):
        return plant._core, True
    if isinstance(plant, LinearModel):
        return plant._core, False
    raise TypeError(
        f"plant = {type(plant).__name__}: must be a bikerider linear model (WhippleModel, "
        "ExtendedModel, DetailedModel, ...) or a nonlinear model (NonlinearWhippleModel)"
    )


def _gravity(plant: Plant) -> float:
    """The plant's gravitational acceleration [m/s²]."""
    if isinstance(plant, NonlinearModel):
        return float(plant._core.gravity)
    return float(_core.whipple_reduction(plant._core)["g"])


def steady_turn(plant: Plant, speed: float, lateral_acceleration: Any) -> SteadyTurn:
    """The steady turns of ``plant`` at ``speed`` [m/s] and ``lateral_acceleration``
    [m/s², a number or an array; positive: a right turn].

    Parameters
    ----------
    plant
        A linear model (any with a ``steer_torque`` input) or a nonlinear model.
    speed
        Forward speed of the rear contact point [m/s], positive.
    lateral_acceleration
        v × yaw rate [m/s²]; the arrays of the result have its shape.

    Raises
    ------
    ValueError
        For a speed that is not positive, a lateral acceleration that is not finite,
        or one at which the nonlinear plant has no steady turn (the message names the
        speed and the lateral acceleration).
    """
    core, nonlinear = _core_plant(plant)
    v = real("speed", speed, finite=True)
    a = reals("lateral_acceleration", lateral_acceleration)
    flat = a.reshape(-1).tolist()
    if nonlinear:
        raw = _core.steady_turn_nonlinear(core, v, flat)
    else:
        raw = _core.steady_turn_linear(core, v, flat)

    def shaped(name: str) -> np.ndarray:
        return np.asarray(raw[name], dtype=float).reshape(a.shape)

    lean = raw["lean"]
    return SteadyTurn(
        plant=core.name,
        speed=v,
        lateral_acceleration=shaped("lateral_acceleration"),
        roll=shaped("roll"),
        steer=shaped("steer"),
        lean=None if lean is None else np.asarray(lean, dtype=float).reshape(a.shape),
        steer_torque=shaped("steer_torque"),
        pitch=shaped("pitch"),
        yaw_rate=shaped("yaw_rate"),
        radius=shaped("radius"),
        drive_torque=shaped("drive_torque"),
        system_lean=shaped("system_lean"),
    )


@dataclass(frozen=True)
class RangeEdge:
    """Where one quantity's linear steady turn at one speed first leaves the
    tolerance."""

    #: Speed [m/s].
    speed: float
    #: ``roll``, ``steer`` or ``steer_torque``.
    quantity: str
    #: Lateral acceleration [m/s²] at which |linear - nonlinear| = tolerance ×
    #: |nonlinear| first (None: within it up to the largest searched).
    lateral_acceleration: float | None
    #: The nonlinear steady roll there [rad].
    roll: float | None


@dataclass(frozen=True)
class LinearRange:
    """The outcome of :func:`linear_range`."""

    #: The smallest nonlinear steady roll [rad] over the edges: up to it the linear
    #: model's steady roll, steer angle and steer torque are within the tolerance of
    #: the nonlinear ones at every speed compared.
    roll: float
    #: One edge per speed and quantity.
    edges: tuple[RangeEdge, ...]
    #: The tolerance (relative).
    tolerance: float

    @property
    def limiting(self) -> RangeEdge:
        """The edge that sets :attr:`roll`."""
        return min(
            (e for e in self.edges if e.roll is not None),
            key=lambda e: e.roll if e.roll is not None else math.inf,
        )


def linear_range(
    plant: NonlinearModel,
    speeds: Iterable[float] = RANGE_SPEEDS,
    tolerance: float | None = None,
    max_lateral_acceleration: float | None = None,
) -> LinearRange:
    """The lean up to which the linear model of ``plant`` describes its steady turns.

    At each speed, for each of roll, steer angle and steer torque, the smallest
    lateral acceleration at which the linear model's steady value differs from the
    nonlinear plant's by ``tolerance`` of the nonlinear one, and the nonlinear roll
    there; the range is the smallest of those rolls. With the defaults (the
    benchmark bicycle, 4 and 7 m/s, 2 %) this is
    :data:`bikerider.simulate.SMALL_ANGLE_LIMIT`.

    Parameters
    ----------
    plant
        A nonlinear model; its linear model is the one it linearises to.
    speeds
        Speeds [m/s] (default :data:`RANGE_SPEEDS`).
    tolerance
        Relative difference allowed, in (0, 1) (default 0.02, the small-angle flag's).
    max_lateral_acceleration
        Largest lateral acceleration searched [m/s²] (default
        :data:`RANGE_MAX_LATERAL_ACCELERATION` g).
    """
    if not isinstance(plant, NonlinearModel):
        raise TypeError(
            f"plant = {type(plant).__name__}: must be a nonlinear model (NonlinearWhippleModel)"
        )
    speed_list = reals("speeds", list(speeds)).reshape(-1).tolist()
    tol = _core.SMALL_ANGLE_ERROR if tolerance is None else real("tolerance", tolerance)
    if max_lateral_acceleration is None:
        top = RANGE_MAX_LATERAL_ACCELERATION * _gravity(plant)
    else:
        top = real("max_lateral_acceleration", max_lateral_acceleration)
    roll, edges = _core.steady_linear_range(plant._core, speed_list, tol, top)
    return LinearRange(
        roll=roll,
        edges=tuple(RangeEdge(*edge) for edge in edges),
        tolerance=tol,
    )


#: Line style of each plant's curves in :func:`plot_steady_turns` (by short name);
#: others are drawn dash-dotted.
STEADY_STYLES: dict[str, str] = {
    "whipple": "--",
    "nonlinear_whipple": "-",
    "extended": ":",
    "nonlinear_extended": "-.",
}


def plot_steady_turns(
    plants: Sequence[Plant],
    speeds: Sequence[float],
    max_lateral_acceleration: float | None = None,
    points: int = 81,
    fig: Figure | None = None,
) -> Figure:
    """Steady roll, steer angle and steer torque against lateral acceleration (0 to
    ``max_lateral_acceleration`` [m/s²], default 0.8 g) for each plant at each speed:
    three panels, a colour per speed, a line style per plant. Needs matplotlib."""
    from .plotting import new_figure

    if not plants or not speeds:
        raise ValueError("plot_steady_turns needs at least one plant and one speed")
    count = int(points)
    if count < 2:
        raise ValueError(f"points = {points!r}: must be at least 2")
    fig = fig if fig is not None else new_figure((11.0, 4.2))
    axes = fig.subplots(1, 3)
    for i, speed in enumerate(speeds):
        colour = f"C{i}"
        for plant in plants:
            g = _gravity(plant)
            top = 0.8 * g if max_lateral_acceleration is None else float(max_lateral_acceleration)
            a = np.linspace(0.0, top, count)
            turn = steady_turn(plant, speed, a)
            style = STEADY_STYLES.get(turn.plant, "-.")
            label = f"{turn.plant}, {speed:g} m/s"
            x = a / g
            axes[0].plot(x, np.degrees(turn.roll), style, color=colour, label=label)
            axes[1].plot(x, np.degrees(turn.steer), style, color=colour, label=label)
            axes[2].plot(x, turn.steer_torque, style, color=colour, label=label)
    for ax, (title, unit) in zip(
        axes,
        (
            ("steady roll", "roll [deg]"),
            ("steer angle", "steer [deg]"),
            ("steer torque", "steer torque [N m]"),
        ),
        strict=True,
    ):
        ax.set_xlabel("lateral acceleration a [g]")
        ax.set_ylabel(unit)
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
    axes[2].axhline(0.0, color="k", lw=0.6)
    axes[0].legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    return fig
