"""Reference paths and manoeuvres in the ground plane (docs/rider.rst).

Conventions (docs/models.rst): X forward, Y to the right, heading ψ positive to the right;
curvature κ = dψ/ds is positive for a right-hand curve, so a left turn has κ < 0.
The lateral deviation of a point is positive to the right of the path.

>>> from bikerider import paths
>>> m = paths.curve_entry()               # 20 m straight, 10 m clothoid, R = 15 m, left
>>> round(m.path.curvature(40.0), 6)
-0.066667
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core

#: The core's size and range budget (see the Rust module ``limits``).
LIMITS: dict[str, float] = dict(_core.LIMITS)

__all__ = [
    "Arc",
    "Clothoid",
    "LateralImpulse",
    "Manoeuvre",
    "Path",
    "Projection",
    "Section",
    "Straight",
    "curve_entry",
    "double_lane_change",
    "lane_change",
    "s_bend",
    "single_lane_change",
    "straight_with_impulse",
]


@dataclass(frozen=True)
class Straight:
    """A straight line of ``length`` [m]."""

    length: float


@dataclass(frozen=True)
class Arc:
    """A circular arc of ``length`` [m] and ``curvature`` [1/m] (> 0 turns right)."""

    length: float
    curvature: float


@dataclass(frozen=True)
class Clothoid:
    """A clothoid of ``length`` [m], curvature linear from ``start_curvature`` to
    ``end_curvature`` [1/m]."""

    length: float
    start_curvature: float
    end_curvature: float


Segment = Straight | Arc | Clothoid


class Section(NamedTuple):
    """A piece of a path as it was built."""

    kind: str
    """``"straight"``, ``"clothoid"``, ``"arc"``, or ``"spline"`` (a whole path
    through waypoints)."""
    start: float
    """Arc length at its start [m]."""
    length: float
    """Its length [m]."""


class Projection(NamedTuple):
    """A point relative to the path."""

    arc_length: float
    """Arc length of the foot point [m]."""
    lateral_deviation: float
    """Signed lateral deviation [m], positive right of the path."""
    heading_error: float
    """Heading minus path heading [rad], wrapped to (−π, π]."""
    reference_x: float
    reference_y: float
    curvature: float
    """Path curvature at the foot point [1/m]."""


def _as_tuple(segment: Segment) -> tuple[str, float, float, float]:
    if isinstance(segment, Straight):
        return ("straight", _number("Straight.length", segment.length), 0.0, 0.0)
    if isinstance(segment, Arc):
        kappa = _number("Arc.curvature", segment.curvature)
        return ("arc", _number("Arc.length", segment.length), kappa, kappa)
    if isinstance(segment, Clothoid):
        return (
            "clothoid",
            _number("Clothoid.length", segment.length),
            _number("Clothoid.start_curvature", segment.start_curvature),
            _number("Clothoid.end_curvature", segment.end_curvature),
        )
    raise TypeError(f"not a path segment: {segment!r:.80}")


class Path:
    """A path: a start pose and a curvature profile, from segments or waypoints.

    Use :meth:`from_segments` or :meth:`from_waypoints`. Positions are
    integrated from the curvature (8-point Gauss–Legendre on cells of at most
    0.25 m), so the geometry and the curvature the rider previews agree exactly.
    """

    def __init__(
        self, core: _core.Path, description: str = "", recipe: tuple[Any, ...] = ()
    ) -> None:
        self._core = core
        self.description = description
        # How the path was built, so that it pickles (Dask, process pools) by
        # building it again: ("segments", start, segments), ("waypoints", points,
        # spacing) or ("manoeuvre", kind, (speed, parameters)).
        self._recipe = recipe

    def __reduce__(self) -> tuple[Any, ...]:
        if not self._recipe:
            raise TypeError("this Path was not built by from_segments or from_waypoints")
        kind, first, second = self._recipe
        if kind == "segments":
            return (type(self).from_segments, (second, first))
        if kind == "manoeuvre":
            return (_rebuilt, (first, *second))
        return (type(self).from_waypoints, (first, second))

    @classmethod
    def from_segments(
        cls, segments: Sequence[Segment], start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    ) -> Path:
        """Chain ``segments`` from ``start`` = (X [m], Y [m], heading [rad])."""
        core = _core.Path.from_segments(
            tuple(float(v) for v in start), [_as_tuple(s) for s in segments]
        )
        return cls(
            core,
            ", ".join(type(s).__name__.lower() for s in segments),
            ("segments", tuple(start), list(segments)),
        )

    @classmethod
    def from_waypoints(cls, points: ArrayLike, spacing: float = 0.25) -> Path:
        """A smooth path through waypoints (N x 2 array of X, Y [m]): a natural
        cubic spline in chord length gives the curvature, sampled every
        ``spacing`` metres; the path is the clothoid chain through those
        curvatures from the first waypoint (it passes within millimetres of
        smooth waypoints)."""
        array = np.asarray(points, dtype=float)
        if array.ndim != 2 or array.shape[1] != 2:
            raise ValueError(f"waypoints must be an N x 2 array, got shape {array.shape}")
        core = _core.Path.from_waypoints([(float(x), float(y)) for x, y in array], float(spacing))
        return cls(
            core, f"spline through {len(array)} waypoints", ("waypoints", array, float(spacing))
        )

    @property
    def length(self) -> float:
        """Total arc length [m]."""
        return self._core.length

    @property
    def sections(self) -> tuple[Section, ...]:
        """The segments the path was built from, in order, zero-length ones
        dropped; they tile [0, :attr:`length`]. A path through waypoints is one
        ``spline`` section. Figures mark where the clothoid and the arc begin
        from these."""
        return tuple(Section(*row) for row in self._core.sections())

    def curvature(self, s: ArrayLike) -> NDArray[np.float64] | float:
        """Curvature κ(s) [1/m]; s is clamped to the path."""
        array = np.atleast_1d(np.asarray(s, dtype=float))
        out = self._core.curvature(np.ascontiguousarray(array.reshape(-1)))
        return float(out[0]) if np.ndim(s) == 0 else out.reshape(array.shape)

    def pose(
        self, s: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(X, Y, heading) at arc lengths s."""
        array = np.ascontiguousarray(np.atleast_1d(np.asarray(s, dtype=float)).reshape(-1))
        return self._core.pose(array)

    def project(self, x: float, y: float, heading: float = 0.0, hint: float = 0.0) -> Projection:
        """Projects a point (and heading) onto the path, searching near arc length
        ``hint`` (Newton's method on the foot-point condition)."""
        return Projection(*self._core.project(float(x), float(y), float(heading), float(hint)))

    def points(self, spacing: float = 0.1) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """X, Y of points every ``spacing`` metres (> 0), for plotting; at most
        ``LIMITS["MAX_PATH_POINTS"]`` points."""
        spacing = _positive("spacing", spacing)
        count = _core.check_size(
            "number of path points",
            self.length / spacing + 1.0,
            int(LIMITS["MAX_PATH_POINTS"]),
            f"raise the spacing (now {spacing:g} m)",
        )
        s = np.linspace(0.0, self.length, max(2, count))
        x, y, _ = self.pose(s)
        return x, y

    def __repr__(self) -> str:
        return f"Path(length={self.length:.3f} m, {self.description})"


#: The manoeuvres' parameters with their defaults, from the core, which builds
#: them (``direction`` as -1 left, +1 right).
MANOEUVRE_DEFAULTS: dict[str, dict[str, float]] = {
    kind: dict(_core.manoeuvre_defaults(kind))
    for kind in (
        "curve_entry",
        "lane_change",
        "s_bend",
        "straight_with_impulse",
        "single_lane_change",
        "double_lane_change",
    )
}
_CURVE, _LANE, _BEND, _PULSE = (
    MANOEUVRE_DEFAULTS[k] for k in ("curve_entry", "lane_change", "s_bend", "straight_with_impulse")
)
_SINGLE, _DOUBLE = (MANOEUVRE_DEFAULTS[k] for k in ("single_lane_change", "double_lane_change"))
_DIRECTION = {-1.0: "left", 1.0: "right"}


@dataclass(frozen=True)
class LateralImpulse:
    """A rectangular lateral force pulse at the seat. On a plant with a
    ``lateral_force`` input it drives that input, which acts at the plant's own
    point (the torso's hinge in the detailed model, the rear body's centre of mass
    in the detailed model without the torso; ``height`` does not enter);
    otherwise it enters as the roll torque ``force * height`` (a lateral force at
    the seat does work only through roll in the no-slip models). See
    docs/models.rst."""

    force: float = _PULSE["force"]
    """Force [N], positive to the right."""
    start: float = _PULSE["start"]
    """Start time [s]."""
    duration: float = _PULSE["impulse_duration"]
    """Duration [s]."""
    height: float = _PULSE["height"]
    """Height of the seat above the ground [m]."""

    def __post_init__(self) -> None:
        force = _number("force", self.force)
        if not math.isfinite(force):
            raise ValueError(f"force = {force:g}: must be finite")
        _non_negative("start", self.start)
        _positive("duration", self.duration)
        _positive("height", self.height)


@dataclass(frozen=True)
class Manoeuvre:
    """A path with the speed and duration it is ridden at, and an optional
    disturbance."""

    name: str
    path: Path
    speed: float
    """Forward speed [m/s]."""
    duration: float
    """Length of the run [s]."""
    disturbance: LateralImpulse | None = None
    steady_curvature: float = 0.0
    """Curvature of the final arc [1/m] (0 if none). The steady lean it asks
    for, atan(v² κ / g) with the bicycle's own g, is the run's
    ``metrics.expected_steady_roll``."""


#: Extra path beyond the end of a run, covering the rider's delay and preview [s].
PATH_MARGIN_TIME = float(_core.PATH_MARGIN_TIME)


def _built(kind: str, speed: float, options: dict[str, float]) -> tuple[Path, float]:
    """The core's construction of manoeuvre ``kind``: its path and duration."""
    core, duration, _ = _core.build_manoeuvre(kind, speed, options)
    return Path(core, kind.replace("_", " "), ("manoeuvre", kind, (speed, options))), duration


def _turn(direction: str) -> float:
    if direction not in ("left", "right"):
        raise ValueError(f"direction = '{direction}': must be 'left' or 'right'")
    return 1.0 if direction == "right" else -1.0


def _number(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise TypeError(f"{name} = {value!r:.80}: must be a number")
    return float(value)


def _positive(name: str, value: float) -> float:
    value = _number(name, value)
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} = {value:g}: must be positive and finite")
    return value


def _non_negative(name: str, value: float) -> float:
    value = _number(name, value)
    if not (math.isfinite(value) and value >= 0.0):
        raise ValueError(f"{name} = {value:g}: must be non-negative and finite")
    return value


def _length(name: str, value: float) -> float:
    """A segment length [m]: 0 (no such segment) or at least the core's
    ``MIN_SEGMENT_LENGTH`` (a denormal clothoid made NaN path points)."""
    value = _non_negative(name, value)
    smallest = LIMITS["MIN_SEGMENT_LENGTH"]
    if 0.0 < value < smallest:
        raise ValueError(f"{name} = {value:g} m: must be 0 or at least {smallest:g} m")
    return value


def _speed(value: float) -> float:
    speed = _positive("speed", value)
    if speed > LIMITS["MAX_SPEED"]:
        raise ValueError(
            f"speed = {speed:g} m/s: must be at most {LIMITS['MAX_SPEED']:g} m/s, the range a "
            "linear bicycle model describes"
        )
    return speed


def _radius(value: float) -> float:
    radius = _positive("radius", value)
    smallest = 1.0 / LIMITS["MAX_PATH_CURVATURE"]
    if radius < smallest:
        raise ValueError(f"radius = {radius:g} m: must be at least {smallest:g} m")
    return radius


def _check_duration(duration: float, options: dict[str, float]) -> float:
    """Refuses a run whose length in time is not a finite number of seconds."""
    if not math.isfinite(duration):
        named = ", ".join(f"{k}={v:g}" for k, v in options.items())
        raise ValueError(f"duration = {duration:g} s: must be finite; change one of {named}")
    return duration


def _check_path_length(length: float, options: dict[str, float]) -> None:
    """Refuses a manoeuvre whose path would exceed the core's cell budget,
    naming the options that set its length, before anything is built."""
    limit = LIMITS["MAX_PATH_CELLS"] * 0.25
    if not length <= limit:
        named = ", ".join(f"{k}={v:g}" for k, v in options.items())
        raise ValueError(
            f"path length = {length:.4g} m: exceeds the limit of {limit:g} m; reduce one of {named}"
        )


def curve_entry(
    speed: float = 4.0,
    radius: float = _CURVE["radius"],
    direction: str = _DIRECTION[_CURVE["direction"]],
    straight: float = _CURVE["straight"],
    clothoid: float = _CURVE["clothoid"],
    arc_time: float = _CURVE["arc_time"],
) -> Manoeuvre:
    """The curve-entering manoeuvre of Edelmann et al. (2015) (docs/rider.rst).

    ``straight`` metres straight, a clothoid of ``clothoid`` metres into an arc
    of ``radius`` metres, turning ``direction``; the run lasts until
    ``arc_time`` seconds after the arc begins. The arc is long enough for the
    rider's preview beyond the end of the run.
    """
    speed = _speed(speed)
    radius = _radius(radius)
    straight = _length("straight", straight)
    clothoid = _length("clothoid", clothoid)
    arc_time = _positive("arc_time", arc_time)
    sign = _turn(direction)
    named = {"speed": speed, "straight": straight, "clothoid": clothoid, "arc_time": arc_time}
    _check_duration((straight + clothoid) / speed + arc_time, named)
    _check_path_length(straight + clothoid + speed * (arc_time + PATH_MARGIN_TIME), named)
    path, duration = _built(
        "curve_entry",
        speed,
        {
            "radius": radius,
            "direction": sign,
            "straight": straight,
            "clothoid": clothoid,
            "arc_time": arc_time,
        },
    )
    return Manoeuvre("curve_entry", path, speed, duration, steady_curvature=sign / radius)


def lane_change(
    speed: float = 4.0,
    offset: float = _LANE["offset"],
    direction: str = _DIRECTION[_LANE["direction"]],
    straight: float = _LANE["straight"],
    length: float = _LANE["length"],
    after: float = _LANE["after"],
) -> Manoeuvre:
    """A lane change of ``offset`` metres to the ``direction`` over ``length``
    metres (a cosine lateral profile, as a waypoint spline), between straights.
    ``offset`` must be positive, ``length`` at least 0.1 m (the smallest path
    radius) and long enough for the offset, ``straight`` and ``after``
    non-negative."""
    speed = _speed(speed)
    offset = _positive("offset", offset)
    straight = _length("straight", straight)
    length = _positive("length", length)
    after = _length("after", after)
    sign = _turn(direction)
    options = {"speed": speed, "straight": straight, "length": length, "after": after}
    _check_path_length(straight + length + after + speed * PATH_MARGIN_TIME, options)
    smallest = 1.0 / LIMITS["MAX_PATH_CURVATURE"]
    if length < smallest:
        raise ValueError(f"length = {length:g} m: must be at least {smallest:g} m")
    # The cosine profile bends at most offset π² / (2 length²).
    bend = offset * math.pi**2 / (2.0 * length**2)
    if not bend <= LIMITS["MAX_PATH_CURVATURE"]:
        raise ValueError(
            f"offset = {offset:g} m over length = {length:g} m: bends with a radius of "
            f"{1.0 / bend:.3g} m, below the minimum {1.0 / LIMITS['MAX_PATH_CURVATURE']:g} m; "
            "lengthen the lane change or reduce the offset"
        )
    _check_duration((straight + length + after) / speed, options)
    path, duration = _built(
        "lane_change",
        speed,
        {
            "offset": offset,
            "direction": sign,
            "straight": straight,
            "length": length,
            "after": after,
        },
    )
    return Manoeuvre("lane_change", path, speed, duration)


def s_bend(
    speed: float = 4.0,
    radius: float = _BEND["radius"],
    direction: str = _DIRECTION[_BEND["direction"]],
    straight: float = _BEND["straight"],
    clothoid: float = _BEND["clothoid"],
    arc: float = _BEND["arc"],
    after: float = _BEND["after"],
) -> Manoeuvre:
    """An S-bend: straight, clothoid into an arc turning ``direction``, a
    clothoid reversing the curvature, an arc the other way, a clothoid out and a
    straight of ``after`` metres."""
    speed = _speed(speed)
    radius = _radius(radius)
    sign = _turn(direction)
    straight = _length("straight", straight)
    clothoid = _length("clothoid", clothoid)
    arc = _length("arc", arc)
    after = _length("after", after)
    length = straight + 4.0 * clothoid + 2.0 * arc + after
    _check_path_length(
        length + speed * PATH_MARGIN_TIME,
        {"speed": speed, "straight": straight, "clothoid": clothoid, "arc": arc, "after": after},
    )
    _check_duration(length / speed, {"speed": speed, "path length": length})
    path, duration = _built(
        "s_bend",
        speed,
        {
            "radius": radius,
            "direction": sign,
            "straight": straight,
            "clothoid": clothoid,
            "arc": arc,
            "after": after,
        },
    )
    return Manoeuvre("s_bend", path, speed, duration)


def straight_with_impulse(
    speed: float = 4.0,
    duration: float = _PULSE["duration"],
    impulse: LateralImpulse | None = None,
) -> Manoeuvre:
    """Straight running for ``duration`` seconds (> 0) with a lateral force
    pulse at the seat (stabilisation)."""
    speed = _speed(speed)
    duration = _positive("duration", duration)
    impulse = impulse or LateralImpulse()
    if not isinstance(impulse, LateralImpulse):
        raise TypeError(f"impulse = {impulse!r:.80}: must be a LateralImpulse")
    _check_path_length(
        speed * (duration + PATH_MARGIN_TIME), {"speed": speed, "duration": duration}
    )
    path, duration = _built(
        "straight_with_impulse",
        speed,
        {
            "duration": duration,
            "force": impulse.force,
            "height": impulse.height,
            "impulse_duration": impulse.duration,
            "start": impulse.start,
        },
    )
    return Manoeuvre("straight_with_impulse", path, speed, duration, impulse)


def _humancontrol_lane_change(
    kind: str, speed: float, direction: str, options: dict[str, float]
) -> Manoeuvre:
    """The core's construction of HumanControl's lane change ``kind``, its
    values checked for sign here and for geometry by the core."""
    speed = _speed(speed)
    sign = _turn(direction)
    checked = {name: _positive(name, value) for name, value in options.items()}
    _check_path_length(checked["length"], {"length": checked["length"]})
    path, duration = _built(kind, speed, {**checked, "direction": sign})
    return Manoeuvre(kind, path, speed, duration)


def single_lane_change(
    speed: float = 4.0,
    width: float = _SINGLE["width"],
    slope: float = _SINGLE["slope"],
    start: float = _SINGLE["start"],
    length: float = _SINGLE["length"],
    rounding: float = _SINGLE["rounding"],
    direction: str = _DIRECTION[_SINGLE["direction"]],
) -> Manoeuvre:
    """HumanControl's single lane change: a ramp over to a lane ``width``
    metres to the ``direction``, held to the end of the path.

    The path of HumanControl's ``lane_change.m`` with ``'single'`` (Hess,
    Moore & Hubbard 2012; the defaults are ``generate_data.m``'s
    ``lane_change(35, 2, 0.2, 250, speed, 500, laneType, 60)``): the lateral
    offset against the distance x is 0 up to ``start``, rises at ``slope`` to
    ``width`` at x = start + width/slope and stays there; positive y is to the
    right in HumanControl as here (``direction="right"``). The path ends at
    x = ``length``; the run lasts until the rider is ``PATH_MARGIN_TIME``
    seconds of path from that end (the margin the loop's delay and preview
    need). The two corners are rounded as in :func:`double_lane_change`: a
    symmetric clothoid pair of ``rounding`` metres each, peak curvature
    2 atan(slope)/rounding (0.0790 1/m, a radius of 12.7 m, at the defaults),
    exactly on ``lane_change.m``'s profile outside the blends and within
    atan(slope)·rounding·√(1 + slope²)/12 of it in y inside them (0.084 m; the
    largest offset, level with a corner, is 0.0830 m at the defaults).

    HumanControl also filters this path in time (a critically damped second
    order low pass at 2.4 rad/s) and previews it 2.75 s ahead: those belong
    to its rider, the crossover model (``bikerider.crossover``), not to the
    path. A ValueError names a bad value: a non-positive width, slope, start,
    length or rounding; a rounding too long for the ramp or too tight for the
    largest path curvature; a start before the first blend could begin; a
    path too short for the manoeuvre and the margin at this speed.

    >>> m = single_lane_change(speed=5.0)
    >>> x, y, _ = m.path.pose(m.path.length)
    >>> round(float(x[0]), 9), round(float(y[0]), 9), round(m.duration, 3)
    (250.0, 2.0, 44.035)
    """
    return _humancontrol_lane_change(
        "single_lane_change",
        speed,
        direction,
        {"width": width, "slope": slope, "start": start, "length": length, "rounding": rounding},
    )


def double_lane_change(
    speed: float = 4.0,
    width: float = _DOUBLE["width"],
    slope: float = _DOUBLE["slope"],
    start: float = _DOUBLE["start"],
    lane_length: float = _DOUBLE["lane_length"],
    length: float = _DOUBLE["length"],
    rounding: float = _DOUBLE["rounding"],
    direction: str = _DIRECTION[_DOUBLE["direction"]],
) -> Manoeuvre:
    """HumanControl's double lane change (its default manoeuvre): a ramp over
    to a lane ``width`` metres to the ``direction``, along it, and a ramp back
    to the original line, ending ``lane_length`` metres after ``start``.

    The path of HumanControl's ``lane_change.m`` with ``'double'`` (Hess,
    Moore & Hubbard 2012; the defaults are ``generate_data.m``'s
    ``lane_change(35, 2, 0.2, 250, speed, 500, laneType, 60)``): the lateral
    offset against the distance x is 0 up to ``start``, rises at ``slope`` to
    ``width`` at x = start + width/slope, stays there up to x = start +
    lane_length − width/slope and falls at the same slope to 0 at x = start +
    lane_length (the lane, its ramps included, is ``lane_length`` long);
    positive y is to the right in HumanControl as here
    (``direction="right"``). The path ends at x = ``length``; the run lasts
    until the rider is ``PATH_MARGIN_TIME`` seconds of path from that end (the
    margin the loop's delay and preview need), and the manoeuvre must be over
    by then.

    A rider who previews the path's curvature cannot ride the sharp corners
    of that piecewise-linear profile, so each becomes a symmetric pair of
    clothoids (curvature 0 → κ → 0) of ``rounding`` metres in all, turning by
    atan(slope); the peak curvature is κ = 2 atan(slope)/rounding (0.0790 1/m,
    a radius of 12.7 m, at the defaults). The blends are joined by straights
    whose lengths are solved so that outside the blends the path lies exactly
    on ``lane_change.m``'s profile: each blend begins and ends on the
    profile's lines its tangent length T from the sharp corner (T ≈
    rounding/2; 2.506 m at the defaults). Inside a blend the path stays within
    atan(slope)·rounding/12 of the profile measured across it (0.082 m at the
    defaults) and within atan(slope)·rounding·√(1 + slope²)/12 in y at the
    same x (0.084 m; the largest offset, level with a corner, is 0.0830 m at
    the defaults).

    HumanControl also filters this path in time (a critically damped second
    order low pass at 2.4 rad/s) and previews it 2.75 s ahead: those belong
    to its rider, the crossover model (``bikerider.crossover``), not to the
    path, which is the same for every rider. A ValueError names a bad value:
    a non-positive width, slope, start, lane_length, length or rounding; a
    lane shorter than its two ramps (2 width/slope); a rounding too long for a
    ramp or for the lane between them, or too tight for the largest path
    curvature; a start before the first blend could begin; a path too short
    for the manoeuvre and the margin at this speed.

    >>> m = double_lane_change(speed=5.0)
    >>> x, y, _ = m.path.pose(np.array([60.0, m.path.length]))
    >>> np.round(y, 9).tolist()
    [2.0, 0.0]
    """
    return _humancontrol_lane_change(
        "double_lane_change",
        speed,
        direction,
        {
            "width": width,
            "slope": slope,
            "start": start,
            "lane_length": lane_length,
            "length": length,
            "rounding": rounding,
        },
    )


def _rebuilt(kind: str, speed: float, options: dict[str, float]) -> Path:
    """A manoeuvre's path built again (unpickling)."""
    return _built(kind, speed, options)[0]
