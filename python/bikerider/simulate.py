"""Closed-loop simulation of a rider riding a bicycle model along a path.

The loop runs in Rust: the plant x' = A x + B u at constant speed with the
rider's neuromuscular states appended and the heading ψ' = r, the rear contact
point by the nonlinear kinematics X' = v cos ψ − u sin ψ, Y' = v sin ψ + u cos ψ;
or a nonlinear plant (:class:`~bikerider.NonlinearWhippleModel`: any lean, its
own rear contact point and yaw, RK4 with the pitch solved at every stage and
the state put back on the contact after each step); fixed plant step ``dt``;
the rider samples every ``rider.sample_time`` and holds its command.
Integrators of a linear plant (one step t → t + h, input held):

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

The default plant is the paper's setting: the detailed model (upper-torso lean
and laterally slipping tyres with tyre lag), ridden by a rider whose internal
model is its Whipple reduction (torso locked, tyres rigid). The rider's internal
model is the Whipple model of the plant's own bicycle unless the rider brings
one (:class:`~bikerider.rider.Rider`); each result says which it used, and
whether it is an exact copy of the plant — then, with prediction and without
noise, the rider's prediction cancels its perception delay (up to its
sample-and-hold of the path curvature): no delay makes it fall.

Two riders ride the loop: the paper's (:class:`~bikerider.rider.Rider`, the LQ
preview rider of Edelmann, Haudum & Plöchl 2015; the default) and the crossover
rider of Hess, Moore & Hubbard (2012) (:class:`~bikerider.crossover.CrossoverRider`,
HumanControl's five nested loops, its gains designed at the run's speed on the
plant ridden unless given; docs/crossover_loop.rst). Each result names the rider
(:attr:`SimulationResult.rider_model`) and, for the crossover rider, its gains.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from ._validate import integer, real
from .models import LinearModel, default_plant, default_plant_choice
from .nonlinear import NonlinearModel
from .paths import LateralImpulse, Manoeuvre, Path, Straight, curve_entry
from .rider import Rider

if TYPE_CHECKING:  # pragma: no cover
    from .crossover import CrossoverGains, CrossoverRider

    #: A rider :func:`simulate` rides: the paper's or the crossover rider.
    AnyRider = Rider | CrossoverRider
    from matplotlib.figure import Figure

__all__ = [
    "DEFAULT_RIDER",
    "INTEGRATORS",
    "NONLINEAR_PLANT_STEP",
    "PATH_LIMIT",
    "PLANT_STEP",
    "SMALL_ANGLE_LIMIT",
    "Metrics",
    "SimulationResult",
    "compare_lean_and_steer",
    "default_plant",
    "plot_tolerable_delay",
    "simulate",
    "simulate_metrics",
    "tolerable_delay",
]

INTEGRATORS: tuple[str, ...] = tuple(_core.INTEGRATORS)
#: Default plant step of the linear plants [s].
PLANT_STEP: float = float(_core.PLANT_STEP)
#: Default plant step of the nonlinear plants [s]: the rider's sample time (RK4
#: there keeps every metric within 1e-4 of a ten times finer step;
#: docs/nonlinear.rst).
NONLINEAR_PLANT_STEP: float = float(_core.NONLINEAR_PLANT_STEP)
#: The rider :func:`simulate` rides when none is named: :class:`Rider` with the
#: core's defaults. ``rider=None`` rides no rider (an uncontrolled run).
DEFAULT_RIDER: Rider = Rider()

#: A plant :func:`simulate` rides: a linear model or a nonlinear one.
Plant = LinearModel | NonlinearModel


def _crossover() -> Any:
    """The crossover rider's module, imported when first needed: it imports the
    analysis module, which imports the command line, which imports this one."""
    from . import crossover

    return crossover


#: Default |lateral deviation| beyond which a run has lost the path [m].
PATH_LIMIT: float = float(_core.PATH_LIMIT)
#: Largest roll and steer angle in magnitude of the linear range [rad] (0.051993
#: rad, 2.98°): up to this roll the linear Whipple model's steady turns are within
#: 2 % of the nonlinear bicycle's in roll, steer angle and steer torque at 4 and
#: 7 m/s (:func:`bikerider.steady.linear_range`, docs/nonlinear.rst); defined in
#: the core.
SMALL_ANGLE_LIMIT: float = float(_core.SMALL_ANGLE_LIMIT)


@dataclass(frozen=True)
class Metrics:
    """Summary of a run. Angles [rad], torques [N m], lengths [m].

    Signs: d = :attr:`turn_direction` is +1 when the path's first turn is to the
    right, −1 to the left; "out of the turn" means of sign −d (steer angle and
    steer torque > 0 to the right, lateral deviation > 0 right of the path).
    """

    status: str
    """``"completed"``, ``"fell"``, ``"diverged"``, ``"lost_path"`` (the
    lateral deviation passed ``path_limit``) or ``"contact_lost"`` (a nonlinear
    plant's front wheel could not touch the ground: no pitch satisfies the
    contact)."""
    fell: bool
    """True when the run did not complete: it fell, diverged, lost the path or
    the contact."""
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
    (0.051993 rad, 2.98°: where the linear steady turns first differ from the
    nonlinear bicycle's by 2 %), the range the linear plants describe; not a fall."""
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
    """Rider commands, (N x channels) [N m]; the crossover rider's is U_nm, the
    input of its neuromuscular low pass."""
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
    plant_reason: str
    """Which plant and why: the default plant's reason (e.g. "detailed, no torso:
    the parameters carry no rider (...)") or "<description>: as given"."""
    internal_model: LinearModel | None
    """The rider's internal model in this run (None without a rider)."""
    internal_model_source: str
    """``"plant"`` (the Whipple reduction of the plant's own bicycle),
    ``"rider"`` (the model the rider brought) or ``"none"`` (no rider, or the
    crossover rider, which has no internal model)."""
    exact_internal_model: bool
    """Whether the rider's internal model is an exact copy of the plant (a Whipple
    plant ridden with its own reduction)."""
    prediction: bool
    """Whether the rider predicted over its perception delay."""
    noise: bool
    """Whether the rider's sensing or commands were noisy."""
    plant: Plant | None = None
    """The model ridden."""
    energy: NDArray[np.float64] | None = None
    """Total mechanical energy, kinetic plus gravitational [J], of a nonlinear
    plant at each recorded step (None on a linear plant)."""
    drive_torque: NDArray[np.float64] | None = None
    """Drive torque on the rear wheel [N m] of a nonlinear plant at each
    recorded step: the torque that holds the speed (``speed="held"``), else the
    input's (None on a linear plant)."""
    rider_model: str = "lq_preview"
    """Which rider rode: ``"lq_preview"`` (the paper's, :class:`Rider`),
    ``"crossover"`` (:class:`~bikerider.crossover.CrossoverRider`) or ``"none"``."""
    crossover_gains: CrossoverGains | None = None
    """The crossover rider's gains in this run (designed at the run's speed on
    the plant, or given); None for another rider."""
    front_lateral_deviation: NDArray[np.float64] | None = None
    """The crossover rider's measured lateral deviation of the front contact
    from the path, e_Q [m], at each recorded step; None for another rider."""
    roll_command: NDArray[np.float64] | None = None
    """The crossover rider's commanded roll φ_c [rad] at each recorded step's
    start (on a linear plant held over the step; on a nonlinear plant evaluated
    again in every integrator stage, docs/crossover_loop.rst); None for another
    rider."""

    @property
    def plant_name(self) -> str:
        """The plant ridden (``detailed``, ``detailed_no_torso``, ``whipple`` ...)."""
        return "" if self.plant is None else self.plant.name

    @property
    def prediction_cancels_delay(self) -> bool:
        """True when the rider plans on an exact copy of the plant, predicts and
        has no noise: its prediction then reproduces the current state (up to
        its sample-and-hold of the path curvature), so no perception delay makes
        it fall and the delay barely changes the run (docs/delay.rst)."""
        return self.exact_internal_model and self.prediction and not self.noise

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

    def plot(self, fig: Figure | None = None, label: str | None = None) -> Figure:
        """The run drawn by :func:`bikerider.plotting.plot_runs`: the path in the
        ground plane with the reference and the segment starts marked, and steer
        torque, steer angle, roll (torso lean) and lateral deviation against
        time, under a title naming manoeuvre, plant and speed. ``fig``: None
        for a new :class:`matplotlib.figure.Figure` (pyplot and the backend are
        left alone), or a figure drawn by ``plot``/``plot_runs`` to overlay this
        run on, named ``label`` in the legend. Needs matplotlib
        (``bikerider[plot]``)."""
        from .plotting import plot_runs

        return plot_runs([self], [label], fig=fig)


def _run(
    plant: Plant | None,
    rider: AnyRider | None,
    path: Path | Manoeuvre | None,
    speed: float | None,
    duration: float | None,
    dt: float | None,
    integrator: str,
    fall_limit: float,
    steer_limit: float,
    disturbance: LateralImpulse | None,
    initial_state: ArrayLike | None,
    system_lean: ArrayLike | None,
    record_every: int,
    path_limit: float = _core.PATH_LIMIT,
) -> tuple[dict[str, Any], Metrics, Plant, AnyRider | None, Path, float, str]:
    if plant is None:
        choice = default_plant_choice()
        plant, plant_reason = choice.model, choice.reason
    elif isinstance(plant, (LinearModel, NonlinearModel)):
        plant_reason = f"{plant.description}: as given"
    else:
        raise TypeError(f"plant = {plant!r:.80}: must be a bikerider model or None")
    crossover_rider = _crossover().CrossoverRider
    if rider is not None and not isinstance(rider, (Rider, crossover_rider)):
        raise TypeError(
            f"rider = {rider!r:.80}: must be a Rider, a CrossoverRider or None (no rider)"
        )
    if path is None and rider is None:
        if speed is None or duration is None:
            raise ValueError("speed and duration are needed for a run without a rider")
        # Without a rider the path is only measured against: straight ahead.
        length = real("speed", speed) * real("duration", duration) + 1.0
        path = Path.from_segments([Straight(max(length, 1.0))])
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
    if dt is None:
        dt = NONLINEAR_PLANT_STEP if isinstance(plant, NonlinearModel) else PLANT_STEP
    internal = rider.internal_model if isinstance(rider, Rider) else None
    arrays, metrics = _core.simulate(
        plant._core,
        None if internal is None else internal._core,
        rider.properties() if isinstance(rider, Rider) else None,
        path._core,
        real("speed", speed),
        real("duration", duration),
        real("dt", dt),
        integrator,
        real("fall_limit", fall_limit),
        real("steer_limit", steer_limit),
        None
        if disturbance is None
        else (disturbance.start, disturbance.duration, disturbance.force, disturbance.height),
        None if initial_state is None else [float(v) for v in np.ravel(initial_state)],
        None if system_lean is None else [float(v) for v in np.ravel(system_lean)],
        integer("record_every", record_every, 0, 2**63 - 1),
        real("path_limit", path_limit),
        rider.properties() if isinstance(rider, crossover_rider) else None,
    )
    return arrays, Metrics(**metrics), plant, rider, path, float(speed), plant_reason


def simulate(
    plant: Plant | None = None,
    rider: AnyRider | None = DEFAULT_RIDER,
    path: Path | Manoeuvre | None = None,
    speed: float | None = None,
    duration: float | None = None,
    dt: float | None = None,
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
        The simulated bicycle(-rider) model (default: :func:`default_plant`, the
        paper's detailed model with torso and slipping tyres): a linear model or
        a nonlinear one (:class:`~bikerider.NonlinearWhippleModel`, any lean;
        its rear contact point and yaw are its own states, integrated by RK4
        with the pitch solved from the front contact at every stage).
    rider
        The rider (default :data:`DEFAULT_RIDER`: :class:`Rider` with the
        core's defaults, riding with the plant's own bicycle as its internal
        model), or the crossover rider of Hess, Moore & Hubbard (2012)
        (:class:`~bikerider.crossover.CrossoverRider`: its gains designed at
        ``speed`` on the plant, a nonlinear plant's linearisation, unless it
        gives them; its outer loops sampled every plant step,
        docs/crossover_loop.rst). None rides no rider: the plant runs from ``initial_state``
        under the disturbance alone (then ``speed`` and ``duration`` are needed,
        and the path, straight ahead by default, is only measured against).
    path
        A :class:`Path` or a :class:`Manoeuvre` (default: :func:`curve_entry`);
        a manoeuvre supplies speed, duration and disturbance unless given.
    speed
        Forward speed [m/s].
    duration
        Length of the run [s], rounded to whole plant steps.
    dt
        Plant step h [s]; None for :data:`PLANT_STEP` (1 ms) on a linear plant,
        :data:`NONLINEAR_PLANT_STEP` (the rider's 10 ms) on a nonlinear one. The
        rider sample time must be a whole multiple.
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
        Initial plant state (default zero; on a nonlinear plant upright
        straight running at ``speed`` at the path's start, and a given state
        must satisfy the contact: :meth:`~bikerider.NonlinearModel.state`
        builds one).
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
        bicycle lengths; docs/metrics.rst); ``math.inf`` turns it off. Without
        a rider there is no path to lose: no limit.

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
    integer("record_every", record_every, 1, 2**63 - 1)
    arrays, metrics, plant, rider, path, speed, plant_reason = _run(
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
    paper = rider if isinstance(rider, Rider) else None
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
        plant_reason=plant_reason,
        internal_model=None if paper is None else paper.internal_model_for(plant),
        internal_model_source=(
            "none" if paper is None else "plant" if paper.internal_model is None else "rider"
        ),
        exact_internal_model=paper is not None
        and _core.internal_model_is_exact(
            plant._core,
            None if paper.internal_model is None else paper.internal_model._core,
            speed,
        ),
        prediction=paper is not None and bool(paper.prediction),
        noise=paper is not None and (paper.sensory_noise > 0.0 or paper.motor_noise > 0.0),
        plant=plant,
        **_nonlinear_channels(plant, arrays),
        **_rider_channels(rider, arrays),
    )


def _rider_channels(rider: AnyRider | None, arrays: dict[str, Any]) -> dict[str, Any]:
    """Which rider rode, and the crossover rider's gains and signals."""
    if rider is None:
        return {"rider_model": "none"}
    crossover = _crossover()
    if not isinstance(rider, crossover.CrossoverRider):
        return {"rider_model": "lq_preview"}
    return {
        "rider_model": "crossover",
        "crossover_gains": crossover.CrossoverGains.from_mapping(arrays["crossover_gains"]),
        "front_lateral_deviation": arrays["front_lateral_deviation"],
        "roll_command": arrays["roll_command"],
    }


def _nonlinear_channels(plant: Plant, arrays: dict[str, Any]) -> dict[str, Any]:
    """The energy and drive-torque histories of a run on a nonlinear plant (from
    the core, at each recorded state under that row's plant inputs); nothing for
    a linear plant."""
    if not isinstance(plant, NonlinearModel):
        return {}
    names = list(plant.input_names)
    inputs = np.zeros((len(arrays["time"]), len(names)))
    for j, name in enumerate(arrays["input_names"]):
        inputs[:, names.index(name)] += arrays["applied"][:, j]
    if arrays["disturbance_input"]:
        inputs[:, names.index(arrays["disturbance_input"])] += arrays["disturbance"]
    energy, drive_torque = plant._core.channels(arrays["states"], inputs)
    return {"energy": energy, "drive_torque": drive_torque}


def simulate_metrics(
    plant: Plant | None = None,
    rider: AnyRider | None = DEFAULT_RIDER,
    path: Path | Manoeuvre | None = None,
    speed: float | None = None,
    duration: float | None = None,
    dt: float | None = None,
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
    to ``max_delay``.

    A speed at which even ``max_delay`` is tolerated gives ``inf``: the answer
    lies beyond the search, never the search's end as a number. The default
    plant is the paper's (:func:`default_plant`); on a plant the rider's model
    copies exactly, prediction cancels any delay and every speed gives ``inf``.
    Assumes the rider that copes with a delay copes with every shorter one
    (checked at the lower end: a rider that falls with no delay gives 0 — not a
    negative)."""
    rider = Rider() if rider is None else rider
    plant = default_plant() if plant is None else plant
    ts = rider.sample_time
    if isinstance(max_delay, bool) or not isinstance(max_delay, (int, float)):
        raise TypeError(f"max_delay = {max_delay!r:.80}: must be a number")
    if not math.isfinite(max_delay) or max_delay < ts:
        raise ValueError(
            f"max_delay = {max_delay!r}: must be finite and at least the rider's sample "
            f"time {ts:g} s"
        )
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
            out.append(math.inf)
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
    top = float(kwargs.get("max_delay", 1.0))
    for i, (prediction, label) in enumerate(
        ((True, "with prediction"), (False, "without prediction"))
    ):
        delays = tolerable_delay(speeds, prediction=prediction, **kwargs)
        beyond = np.isinf(delays)
        line = ax.plot(speeds, np.where(beyond, top, delays), "o-", color=f"C{i}", label=label)
        if beyond.any():
            # Tolerated up to the end of the search: the answer lies beyond it.
            ax.plot(
                speeds[beyond],
                np.full(beyond.sum(), top),
                "^",
                ms=10,
                color=line[0].get_color(),
                label=f"{label}: beyond {top:g} s",
            )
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
