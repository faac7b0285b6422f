"""Closed-loop simulation of a rider riding a bicycle model along a path.

The loop runs in Rust: the plant x' = A x + B u at constant speed with the
rider's neuromuscular states appended and the heading ψ' = r, the rear contact
point by the nonlinear kinematics X' = v cos ψ − u sin ψ, Y' = v sin ψ + u cos ψ;
fixed plant step ``dt``; the rider samples every ``rider.sample_time`` and holds
its command. Integrators (one step t → t + h, input held):

- ``rk4``: classical Runge–Kutta on the whole state (order 4);
- ``trapezoidal``: implicit trapezoidal rule for the linear part with a cached
  LU of I − h/2 A, X, Y by the trapezoidal rule (order 2, A-stable);
- ``exact``: zero-order-hold discretisation e^{Ah} of the linear part, X, Y by
  Simpson's rule with the exact midpoint state.

RK4 refuses a step beyond its stability limit for the fastest stable mode of
the loop (stiff tyres, a fast neuromuscular system), naming the largest stable
step. A fall (|roll| > ``fall_limit``, or |steer| > ``steer_limit``: the
handlebar turned across the bicycle) ends the run with status ``"fell"``; a
non-finite state with ``"diverged"``.

The rider's internal model is the Whipple model of the plant's own bicycle
unless the rider brings one (:class:`~bikerider.rider.Rider`); each result says
which it used.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from .models import LinearModel, WhippleModel
from .paths import LateralImpulse, Manoeuvre, Path, curve_entry
from .rider import Rider

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = [
    "INTEGRATORS",
    "PATH_LIMIT",
    "SMALL_ANGLE_LIMIT",
    "Metrics",
    "SimulationResult",
    "compare_lean_and_steer",
    "plot_tolerable_delay",
    "simulate",
    "simulate_metrics",
    "tolerable_delay",
]

INTEGRATORS: tuple[str, ...] = tuple(_core.INTEGRATORS)
#: Default |lateral deviation| beyond which a run has lost the path [m].
PATH_LIMIT: float = float(_core.PATH_LIMIT)
#: Largest |roll| and |steer| of the linear range [rad]: x / sin x − 1 = 2 %
#: there (0.344 rad, 19.7°), the root computed in the core.
SMALL_ANGLE_LIMIT: float = float(_core.SMALL_ANGLE_LIMIT)


@dataclass(frozen=True)
class Metrics:
    """Summary of a run. Angles [rad], torques [N m], lengths [m].

    Signs: d = :attr:`turn_direction` is +1 when the path's first turn is to the
    right, −1 to the left; "out of the turn" means of sign −d (steer angle and
    steer torque > 0 to the right, lateral deviation > 0 right of the path).
    """

    status: str
    """``"completed"``, ``"fell"``, ``"diverged"`` or ``"lost_path"`` (the
    lateral deviation passed ``path_limit``)."""
    fell: bool
    """True when the run did not complete: it fell, diverged or lost the path."""
    fall_time: float | None
    """When the run ended early [s]; None when it completed."""
    max_lateral_deviation: float
    rms_lateral_deviation: float
    peak_steer_torque: float
    """max |applied steer torque| (0 when the rider does not steer)."""
    peak_lean_torque: float
    peak_roll: float
    peak_steer: float
    """max |steer| [rad]."""
    within_linear_range: bool
    """Whether peak roll and peak steer stayed within :data:`SMALL_ANGLE_LIMIT`
    (0.344 rad, 19.7°, where x / sin x − 1 reaches 2 %), the range the linear
    plants describe; not a fall."""
    steady_roll: float | None
    """Mean lean of the whole bicycle–rider system (the plant's
    ``system_lean_row``) over the last 3 s, signed; None unless the run completed."""
    expected_steady_roll: float
    """atan(v² κ / g) on the path's final curvature with the plant's g, signed
    like the roll."""
    turn_direction: float
    """d: +1 when the path's first turn is to the right, −1 left, 0 straight."""
    counter_steer: bool | None
    """Whether the run shows the counter-steering signature in the
    counter-steering window (docs/metrics.rst: from when the rider sees the
    path's first turn until the roll is half way to that turn's steady lean):
    steer torque applied out of the turn, ``counter_steer_angle > 0`` and
    ``outward_excursion > 0``; False for a rider without a steer channel; None
    on a straight path."""
    counter_steer_angle: float
    """Largest out-of-turn steer angle, max(−d δ), in the counter-steering
    window [rad] (≥ 0)."""
    outward_excursion: float
    """Largest outward excursion of the rear contact point from the path,
    max(−d e_y), in the counter-steering window [m] (≥ 0): the
    non-minimum-phase signature."""
    counter_steer_torque: float
    """Transient counter-steer torque: the largest out-of-turn applied steer
    torque, max(−d T_δ), beyond the out-of-turn part of the steady-turn torque
    [N m] (≥ 0). Below the capsize speed the steady-turn torque itself points out
    of the turn; this is what the rider applies on top of it."""
    steady_steer_torque: float | None
    """Steady-turn steer torque, d × the mean applied steer torque over the last
    3 s [N m]: positive into the turn, negative out of it (below the capsize
    speed). None unless the run completed with a steer channel on a path that ends
    in a turn."""

    def as_dict(self) -> dict[str, Any]:
        """The metrics as a JSON-ready dict."""
        return asdict(self)


@dataclass(frozen=True)
class SimulationResult:
    """Histories of a run (one row per plant step) and its metrics."""

    time: NDArray[np.float64]
    state_names: list[str]
    states: NDArray[np.float64]
    """Plant states, (N x n_states)."""
    input_names: list[str]
    commanded_torque: NDArray[np.float64]
    """Rider commands, (N x channels) [N m]."""
    applied_torque: NDArray[np.float64]
    """Torques after the neuromuscular low pass, (N x channels) [N m]."""
    disturbance: NDArray[np.float64]
    x: NDArray[np.float64]
    """Rear contact point X [m]."""
    y: NDArray[np.float64]
    heading: NDArray[np.float64]
    lateral_deviation: NDArray[np.float64]
    heading_error: NDArray[np.float64]
    arc_length: NDArray[np.float64]
    reference_x: NDArray[np.float64]
    """Foot point of the projection on the path [m]."""
    reference_y: NDArray[np.float64]
    curvature: NDArray[np.float64]
    system_lean: NDArray[np.float64]
    metrics: Metrics
    path: Path
    speed: float
    integrator: str
    internal_model: LinearModel
    """The rider's internal model in this run."""
    internal_model_source: str
    """``"plant"`` (the Whipple reduction of the plant's own bicycle) or
    ``"rider"`` (the model the rider brought)."""

    def state(self, name: str) -> NDArray[np.float64]:
        """History of the plant state ``name``."""
        if name not in self.state_names:
            raise KeyError(f"no state '{name}' (states: {', '.join(self.state_names)})")
        return self.states[:, self.state_names.index(name)]

    def torque(self, name: str, applied: bool = True) -> NDArray[np.float64]:
        """History of rider channel ``name`` (zeros if the rider does not use it)."""
        if name not in self.input_names:
            return np.zeros_like(self.time)
        data = self.applied_torque if applied else self.commanded_torque
        return data[:, self.input_names.index(name)]

    def plot(self, fig: Figure | None = None) -> Figure:
        """The path in the ground plane with the reference, and steer torque,
        steer angle, roll, torso lean and lateral deviation vs time, drawn on
        ``fig`` or on a new :class:`matplotlib.figure.Figure` (pyplot and the
        backend are left alone). Needs matplotlib (``bikerider[plot]``)."""
        if fig is None:
            try:
                from matplotlib.figure import Figure
            except ImportError as error:
                raise ImportError(
                    "SimulationResult.plot needs matplotlib: pip install 'bikerider[plot]'"
                ) from error
            fig = Figure(figsize=(11.0, 7.5))
        grid = fig.add_gridspec(3, 2, width_ratios=[1.2, 1.0])
        ax_path = fig.add_subplot(grid[:, 0])
        px, py = self.path.points()
        end = self.arc_length[-1] + 2.0  # the path up to just beyond the run
        s = np.linspace(0.0, self.path.length, len(px))
        keep = s <= end
        # Ground plane seen from above with Y to the right: plot (Y, X).
        ax_path.plot(py[keep], px[keep], "k--", lw=1.0, label="reference path")
        ax_path.plot(self.y, self.x, "C0", lw=1.5, label="rear contact point")
        ax_path.set_xlabel("Y (right) [m]")
        ax_path.set_ylabel("X (forward) [m]")
        ax_path.set_aspect("equal", adjustable="datalim")
        ax_path.legend(loc="best")
        m = self.metrics
        ax_path.set_title(
            f"v = {self.speed:g} m/s, {m.status}; "
            f"max |e_y| = {100 * m.max_lateral_deviation:.1f} cm"
        )
        t = self.time
        ax = fig.add_subplot(grid[0, 1])
        ax.plot(t, self.torque("steer_torque"), label="steer torque")
        if "lean_torque" in self.input_names:
            ax.plot(t, self.torque("lean_torque"), label="lean torque")
        ax.set_ylabel("torque [N m]")
        ax.legend(loc="best")
        ax2 = fig.add_subplot(grid[1, 1], sharex=ax)
        for name, label in (("steer", "steer"), ("roll", "roll"), ("lean", "torso lean")):
            if name in self.state_names:
                ax2.plot(t, np.degrees(self.state(name)), label=label)
        ax2.set_ylabel("angle [deg]")
        ax2.legend(loc="best")
        ax3 = fig.add_subplot(grid[2, 1], sharex=ax)
        ax3.plot(t, 100.0 * self.lateral_deviation, "C3")
        ax3.set_ylabel("lateral deviation [cm]")
        ax3.set_xlabel("time [s]")
        for a in (ax, ax2, ax3):
            a.grid(True, alpha=0.3)
        fig.tight_layout()
        return fig


def _run(
    plant: LinearModel | None,
    rider: Rider | None,
    path: Path | Manoeuvre | None,
    speed: float | None,
    duration: float | None,
    dt: float,
    integrator: str,
    fall_limit: float,
    steer_limit: float,
    disturbance: LateralImpulse | None,
    initial_state: ArrayLike | None,
    system_lean: ArrayLike | None,
    record_every: int,
    path_limit: float = _core.PATH_LIMIT,
) -> tuple[dict[str, Any], Metrics, LinearModel, Rider, Path, float]:
    plant = WhippleModel() if plant is None else plant
    rider = Rider() if rider is None else rider
    if not isinstance(plant, LinearModel):
        raise TypeError(f"plant = {plant!r:.80}: must be a bikerider model or None")
    if not isinstance(rider, Rider):
        raise TypeError(f"rider = {rider!r:.80}: must be a Rider or None")
    if path is None:
        path = curve_entry(speed=4.0 if speed is None else speed)
    if isinstance(path, Manoeuvre):
        speed = path.speed if speed is None else speed
        duration = path.duration if duration is None else duration
        disturbance = path.disturbance if disturbance is None else disturbance
        path = path.path
    if not isinstance(path, Path):
        raise TypeError(f"path = {path!r:.80}: must be a Path, a Manoeuvre or None")
    if speed is None or duration is None:
        raise ValueError("speed and duration are needed when path is a Path")
    if not isinstance(integrator, str):
        raise TypeError(f"integrator = {integrator!r:.80}: must be one of {INTEGRATORS}")
    arrays, metrics = _core.simulate(
        plant._core,
        None if rider.internal_model is None else rider.internal_model._core,
        rider.properties(),
        path._core,
        float(speed),
        float(duration),
        float(dt),
        integrator,
        float(fall_limit),
        float(steer_limit),
        None
        if disturbance is None
        else (disturbance.start, disturbance.duration, disturbance.force, disturbance.height),
        None if initial_state is None else [float(v) for v in np.ravel(initial_state)],
        None if system_lean is None else [float(v) for v in np.ravel(system_lean)],
        int(record_every),
        float(path_limit),
    )
    return arrays, Metrics(**metrics), plant, rider, path, float(speed)


def simulate(
    plant: LinearModel | None = None,
    rider: Rider | None = None,
    path: Path | Manoeuvre | None = None,
    speed: float | None = None,
    duration: float | None = None,
    dt: float = 0.001,
    integrator: str = "rk4",
    fall_limit: float = _core.FALL_LIMIT,
    steer_limit: float = _core.STEER_LIMIT,
    disturbance: LateralImpulse | None = None,
    initial_state: ArrayLike | None = None,
    system_lean: ArrayLike | None = None,
    record_every: int = 1,
    path_limit: float = _core.PATH_LIMIT,
) -> SimulationResult:
    """Rides ``plant`` with ``rider`` along ``path`` at constant ``speed``.

    Parameters
    ----------
    plant
        The simulated bicycle(-rider) model (default: Whipple benchmark).
    rider
        The rider (default: :class:`Rider` with the core's defaults, riding with
        the plant's own bicycle as its internal model).
    path
        A :class:`Path` or a :class:`Manoeuvre` (default: :func:`curve_entry`);
        a manoeuvre supplies speed, duration and disturbance unless given.
    speed
        Forward speed [m/s].
    duration
        Length of the run [s], rounded to whole plant steps.
    dt
        Plant step h [s] (1 ms); the rider sample time must be a whole multiple.
    integrator
        ``"rk4"``, ``"trapezoidal"`` or ``"exact"``.
    fall_limit
        |roll| beyond which the run ends with status ``"fell"`` [rad] (1).
    steer_limit
        |steer| beyond which the run ends with status ``"fell"`` [rad] (π/2):
        the handlebar turned across the bicycle, far outside the linear models'
        small angles, as when a rider cannot hold the front frame; ``math.inf``
        turns it off.
    disturbance
        A lateral force pulse at the seat.
    initial_state
        Initial plant state (default zero).
    system_lean
        Row over the plant states whose product with the state is the lean of the
        whole system, for ``steady_roll`` (default: the plant's
        :meth:`~bikerider.models.LinearModel.system_lean_row`).
    record_every
        Keep the histories every k-th plant step (and the last); the metrics
        always see every step.
    path_limit
        |lateral deviation| beyond which the run ends with status
        ``"lost_path"`` [m] (5: beyond any lane the path runs in, about three
        bicycle lengths; docs/metrics.rst); ``math.inf`` turns it off.

    Raises
    ------
    ValueError
        For bad input, e.g. a negative delay, a path shorter than the distance
        ridden plus delay and preview, a plant step out of range or beyond RK4's
        stability limit, a rider sample time that is not a multiple of the plant
        step, or histories beyond the size budget.
    KeyboardInterrupt
        When interrupted (Ctrl-C) during a long run.
    """
    if isinstance(record_every, bool) or not isinstance(record_every, int) or record_every < 1:
        raise ValueError(f"record_every = {record_every!r:.80}: must be an integer >= 1")
    arrays, metrics, plant, rider, path, speed = _run(
        plant,
        rider,
        path,
        speed,
        duration,
        dt,
        integrator,
        fall_limit,
        steer_limit,
        disturbance,
        initial_state,
        system_lean,
        record_every,
        path_limit,
    )
    return SimulationResult(
        time=arrays["time"],
        state_names=list(arrays["state_names"]),
        states=arrays["states"],
        input_names=list(arrays["input_names"]),
        commanded_torque=arrays["commanded"],
        applied_torque=arrays["applied"],
        disturbance=arrays["disturbance"],
        x=arrays["x"],
        y=arrays["y"],
        heading=arrays["heading"],
        lateral_deviation=arrays["lateral_deviation"],
        heading_error=arrays["heading_error"],
        arc_length=arrays["arc_length"],
        reference_x=arrays["reference_x"],
        reference_y=arrays["reference_y"],
        curvature=arrays["curvature"],
        system_lean=arrays["system_lean"],
        metrics=metrics,
        path=path,
        speed=speed,
        integrator=str(integrator),
        internal_model=rider.internal_model_for(plant),
        internal_model_source="plant" if rider.internal_model is None else "rider",
    )


def simulate_metrics(
    plant: LinearModel | None = None,
    rider: Rider | None = None,
    path: Path | Manoeuvre | None = None,
    speed: float | None = None,
    duration: float | None = None,
    dt: float = 0.001,
    integrator: str = "rk4",
    fall_limit: float = _core.FALL_LIMIT,
    steer_limit: float = _core.STEER_LIMIT,
    disturbance: LateralImpulse | None = None,
    initial_state: ArrayLike | None = None,
    system_lean: ArrayLike | None = None,
    path_limit: float = _core.PATH_LIMIT,
) -> Metrics:
    """:func:`simulate` keeping only the metrics (no histories): the same numbers,
    at a fraction of the cost and memory."""
    return _run(
        plant,
        rider,
        path,
        speed,
        duration,
        dt,
        integrator,
        fall_limit,
        steer_limit,
        disturbance,
        initial_state,
        system_lean,
        0,
        path_limit,
    )[1]


def tolerable_delay(
    speeds: ArrayLike = (2.0, 4.0, 6.0, 8.0),
    prediction: bool = True,
    plant: LinearModel | None = None,
    rider: Rider | None = None,
    max_delay: float = 1.0,
    radius: float = 15.0,
    direction: str = "left",
    dt: float = 0.002,
) -> NDArray[np.float64]:
    """Largest perception delay [s] at which the rider completes the curve entry
    without falling, per speed, searched by bisection on whole rider samples up
    to ``max_delay`` (returned when even that delay is tolerated). Assumes the
    rider that copes with a delay copes with every shorter one (checked at the
    lower end: a rider that falls with no delay gives 0 — not a negative)."""
    rider = Rider() if rider is None else rider
    ts = rider.sample_time
    out = []
    for v in np.asarray(speeds, dtype=float).reshape(-1):
        manoeuvre = curve_entry(speed=float(v), radius=radius, direction=direction)

        def upright(samples: int, v: float = float(v), m: Manoeuvre = manoeuvre) -> bool:
            r = Rider(
                **{**_fields(rider), "perception_delay": samples * ts, "prediction": prediction}
            )
            return not simulate_metrics(plant, r, m, dt=dt).fell

        lo, hi = 0, int(round(max_delay / ts))
        if not upright(lo):
            out.append(0.0)
            continue
        if upright(hi):
            out.append(hi * ts)
            continue
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if upright(mid):
                lo = mid
            else:
                hi = mid
        out.append(lo * ts)
    return np.asarray(out)


def _fields(rider: Rider) -> dict[str, Any]:
    return {name: getattr(rider, name) for name in rider.__dataclass_fields__}


def plot_tolerable_delay(
    speeds: ArrayLike = (2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0), ax: Any = None, **kwargs: Any
) -> Any:
    """Tolerable delay vs speed with and without prediction, on ``ax`` or on the
    axes of a new :class:`matplotlib.figure.Figure` (needs ``bikerider[plot]``)."""
    if ax is None:
        try:
            from matplotlib.figure import Figure
        except ImportError as error:
            raise ImportError(
                "plot_tolerable_delay needs matplotlib: pip install 'bikerider[plot]'"
            ) from error
        ax = Figure(figsize=(7.0, 4.5)).add_subplot()
    speeds = np.asarray(speeds, dtype=float)
    for prediction, label in ((True, "with prediction"), (False, "without prediction")):
        delays = tolerable_delay(speeds, prediction=prediction, **kwargs)
        ax.plot(speeds, delays, "o-", label=label)
    ax.set_xlabel("speed [m/s]")
    ax.set_ylabel("tolerable perception delay [s]")
    ax.set_title("Curve entry: largest delay without a fall")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    return ax


def compare_lean_and_steer(
    plant: LinearModel,
    internal_model: LinearModel,
    speed: float = 4.0,
    radius: float = 15.0,
    direction: str = "left",
    dt: float = 0.001,
    **rider_properties: Any,
) -> dict[str, Metrics]:
    """The curve entry ridden with steer torque and with lean torque only
    (hands-free), on the same plant, with an internal model that has a lean
    torque input (e.g. the extended model); the torque limit is lifted so that
    the lean rider is not saturated. Returns the metrics of both."""
    manoeuvre = curve_entry(speed=speed, radius=radius, direction=direction)
    out = {}
    for name, inputs in (("steer", ("steer_torque",)), ("lean", ("lean_torque",))):
        rider = Rider(
            internal_model=internal_model,
            inputs=inputs,
            torque_limit=math.inf,
            **rider_properties,
        )
        out[name] = simulate_metrics(plant, rider, manoeuvre, dt=dt)
    return out
