"""Design optimisation over a :class:`~bikerider.design.DesignSpace` (see
``docs/design.rst``, "Optimising").

An :class:`Objective` is an open-loop property of the Whipple bicycle, declared
by name and to be minimised or maximised:

- ``stable_range_width``: the width of the self-stable speed range, capsize
  speed − weave speed from the core's critical speeds, 0 when there is no
  stable range (no weave speed, or a capsize speed at or below it); a range
  still open at the top of the search is measured up to ``max_speed``;
- ``weave_speed`` and ``capsize_speed`` [m/s] (undefined, so failing, for a
  candidate without one);
- ``max_real_part``: the largest real part of the eigenvalues over ``speeds``
  [1/s].

:func:`optimise` searches the space with SciPy's differential evolution
(``bikerider[interop]``) and :func:`grid_search` evaluates a full grid. An
infeasible candidate (:meth:`~bikerider.design.DesignSpace.is_feasible` false)
or one whose objective fails or is undefined is given a penalty, counted and
reported in the result; an objective undefined for every candidate is an error
naming it.

A :class:`ClosedLoopObjective` is a metric of
:func:`bikerider.simulate.simulate_metrics` (one of :data:`CLOSED_LOOP_METRICS`)
for a rider — the paper's (:class:`bikerider.rider.Rider`) or the crossover rider of
Hess, Moore & Hubbard (2012) (:class:`bikerider.crossover.CrossoverRider`) —
riding the candidate's Whipple model through manoeuvres of
:mod:`bikerider.paths` (by function name and keyword options) at given speeds,
aggregated by the mean or the maximum over the runs. A run that falls, diverges
or loses the path, and a candidate not self-stable at ``self_stable_at``, is
infeasible; the reasons are counted in :attr:`OptimisationResult.reasons`.
:meth:`OptimisationResult.write` writes the best candidate's parameter file and
:func:`sensitivities` differentiates an objective at the optimum.

>>> import math
>>> from bikerider import WhippleParameters, design, optimise
>>> space = design.DesignSpace(
...     WhippleParameters.benchmark(),
...     {"head_angle": (math.radians(60), math.radians(80)), "fork_offset": (0.0, 0.08)},
... )
>>> width = optimise.Objective("stable_range_width", "maximise")
>>> round(width.evaluate(WhippleParameters.benchmark()), 6)
1.731879
"""

from __future__ import annotations

import inspect
import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import paths as _paths
from .design import DesignSpace
from .models import LinearModel, WhippleModel
from .parameters import PathLike, WhippleParameters

__all__ = [
    "AGGREGATES",
    "CLOSED_LOOP_METRICS",
    "GOALS",
    "RIDERS",
    "ClosedLoopObjective",
    "Sensitivities",
    "OBJECTIVES",
    "PENALTY",
    "Objective",
    "OptimisationResult",
    "grid_search",
    "optimise",
    "sensitivities",
]

#: The objectives' names.
OBJECTIVES: tuple[str, ...] = (
    "stable_range_width",
    "weave_speed",
    "capsize_speed",
    "max_real_part",
)
#: Whether an objective is minimised or maximised.
GOALS: tuple[str, ...] = ("minimise", "maximise")
#: The cost an optimiser sees for an infeasible or failing candidate; far above
#: any cost of a feasible one (the objectives are speeds in m/s and rates in 1/s).
PENALTY: float = 1.0e9

_METHODS = ("differential_evolution",)
# The critical-speed search's defaults are the models' (one definition).
_SEARCH = inspect.signature(LinearModel.critical_speeds).parameters


def _scipy_optimize() -> Any:
    try:
        import scipy.optimize
    except ImportError as error:  # pragma: no cover - scipy is in the test extra
        raise ImportError(
            "bikerider.optimise.optimise needs SciPy: pip install 'bikerider[interop]'"
        ) from error
    return scipy.optimize


def _positive(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} = {value!r:.80}: must be a real number")
    number = float(value)
    if not (math.isfinite(number) and number > 0.0):
        raise ValueError(f"{name} = {value!r:.80}: must be finite and positive")
    return number


@dataclass(frozen=True)
class Objective:
    """An open-loop objective by name (one of :data:`OBJECTIVES`), to be
    minimised or maximised (``goal``, one of :data:`GOALS`).

    ``speeds`` [m/s] are needed by ``max_real_part`` and by no other;
    ``max_speed`` and ``step`` [m/s] are the critical-speed search's range and
    grid (:meth:`bikerider.LinearModel.critical_speeds`)."""

    name: str
    goal: Literal["minimise", "maximise"] = "maximise"
    speeds: tuple[float, ...] = ()
    max_speed: float = _SEARCH["max_speed"].default
    step: float = _SEARCH["step"].default

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or self.name not in OBJECTIVES:
            raise ValueError(
                f"objective = {self.name!r:.80}: unknown; "
                f"the objectives are {', '.join(OBJECTIVES)}"
            )
        if not isinstance(self.goal, str) or self.goal not in GOALS:
            raise ValueError(f"goal = {self.goal!r:.80}: must be 'minimise' or 'maximise'")
        object.__setattr__(self, "max_speed", _positive("max_speed", self.max_speed))
        object.__setattr__(self, "step", _positive("step", self.step))
        raw = self.speeds
        if isinstance(raw, (str, bytes)):
            raise ValueError(f"speeds = {raw!r:.80}: must be numbers [m/s]")
        try:
            array = np.atleast_1d(np.asarray(raw if raw is not None else (), dtype=np.float64))
        except (TypeError, ValueError):
            raise ValueError(f"speeds = {raw!r:.80}: must be numbers [m/s]") from None
        if array.ndim != 1:
            raise ValueError(f"speeds = {raw!r:.80}: must be a sequence of speeds [m/s]")
        speeds = tuple(float(v) for v in array)
        if self.name == "max_real_part":
            if not speeds:
                raise ValueError("speeds = (): max_real_part needs the speeds it is taken at")
            if not all(math.isfinite(v) and v >= 0.0 for v in speeds):
                raise ValueError(f"speeds = {speeds!r:.80}: must be finite and non-negative")
        elif speeds:
            raise ValueError(f"speeds = {speeds!r:.80}: only max_real_part takes speeds")
        object.__setattr__(self, "speeds", speeds)

    def evaluate(self, parameters: WhippleParameters) -> float:
        """The objective's value for a parameter set; NaN when it is undefined
        (``weave_speed`` or ``capsize_speed`` of a bicycle without one). A
        computation that fails raises."""
        model = WhippleModel(parameters)
        if self.name == "max_real_part":
            return float(np.max(model.eigenvalues(np.asarray(self.speeds)).real))
        found = model.critical_speeds(max_speed=self.max_speed, step=self.step)
        if self.name == "weave_speed":
            return math.nan if found.weave is None else found.weave
        if self.name == "capsize_speed":
            return math.nan if found.capsize is None else found.capsize
        if found.weave is None:
            return 0.0
        top = self.max_speed if found.capsize is None else found.capsize
        return max(top - found.weave, 0.0)

    def cost(self, value: float) -> float:
        """The value as a cost to be minimised: itself, or its negative when
        maximised."""
        return -value if self.goal == "maximise" else value


#: The metrics of :class:`bikerider.simulate.Metrics` a closed-loop objective can
#: be (magnitudes: torques [N m], angles [rad], lengths [m]); the metrics have no
#: RMS steer torque, so the steer-torque objective is its peak.
CLOSED_LOOP_METRICS: tuple[str, ...] = (
    "peak_steer_torque",
    "peak_lean_torque",
    "counter_steer_torque",
    "peak_roll",
    "peak_steer",
    "max_lateral_deviation",
    "rms_lateral_deviation",
)
#: How a closed-loop objective combines its runs.
AGGREGATES: tuple[str, ...] = ("mean", "max")
#: The riders of a closed-loop objective: the paper's :class:`bikerider.rider.Rider`
#: with its defaults (its internal model the candidate's own bicycle) or the
#: crossover rider :class:`bikerider.crossover.CrossoverRider` (its gains designed
#: on the candidate at each speed).
RIDERS: tuple[str, ...] = ("rider", "crossover")
# The manoeuvres a closed-loop objective can name: bikerider.paths' builders.
_MANOEUVRES = (
    "curve_entry",
    "lane_change",
    "s_bend",
    "single_lane_change",
    "double_lane_change",
    "straight_with_impulse",
)


def _speeds(raw: Any) -> tuple[float, ...]:
    if isinstance(raw, (str, bytes)):
        raise ValueError(f"speeds = {raw!r:.80}: must be numbers [m/s]")
    try:
        array = np.atleast_1d(np.asarray(raw, dtype=np.float64))
    except (TypeError, ValueError):
        raise ValueError(f"speeds = {raw!r:.80}: must be numbers [m/s]") from None
    if array.ndim != 1 or array.size == 0:
        raise ValueError(f"speeds = {raw!r:.80}: must be a non-empty sequence of speeds [m/s]")
    speeds = tuple(float(v) for v in array)
    if not all(math.isfinite(v) and v > 0.0 for v in speeds):
        raise ValueError(f"speeds = {speeds!r:.80}: must be finite and positive")
    return speeds


def _manoeuvres(
    raw: Any, speeds: tuple[float, ...]
) -> tuple[tuple[str, tuple[tuple[str, Any], ...]], ...]:
    if isinstance(raw, str):
        raw = (raw,)
    if not isinstance(raw, Sequence):
        raise ValueError(f"manoeuvres = {raw!r:.80}: must be a sequence of manoeuvres")
    out: list[tuple[str, tuple[tuple[str, Any], ...]]] = []
    for item in raw:
        options: Any
        if isinstance(item, str):
            name, options = item, {}
        elif isinstance(item, Sequence) and len(item) == 2:
            name, options = item
        else:
            raise ValueError(f"manoeuvre = {item!r:.80}: must be a name or a pair (name, options)")
        if not isinstance(name, str) or name not in _MANOEUVRES:
            raise ValueError(
                f"manoeuvre = {name!r:.80}: unknown; the manoeuvres are {', '.join(_MANOEUVRES)}"
            )
        if not isinstance(options, Mapping):
            raise ValueError(
                f"options of {name} = {options!r:.80}: must be a mapping of keyword options"
            )
        pairs = tuple(sorted((str(k), v) for k, v in options.items()))
        if any(k == "speed" for k, _ in pairs):
            raise ValueError(f"manoeuvre {name}: its speed is set by speeds, not an option")
        # Built here at every speed so that a bad option is named now, not
        # counted as an infeasible candidate.
        for speed in speeds:
            getattr(_paths, name)(speed=speed, **dict(pairs))
        out.append((name, pairs))
    if not out:
        raise ValueError("manoeuvres = (): a closed-loop objective needs at least one")
    return tuple(out)


@dataclass(frozen=True)
class ClosedLoopObjective:
    """A closed-loop objective: ``metric`` (one of :data:`CLOSED_LOOP_METRICS`)
    of :func:`bikerider.simulate.simulate_metrics`, for ``rider`` (one of
    :data:`RIDERS`) riding the candidate's Whipple model through every one of
    ``manoeuvres`` at every one of ``speeds`` [m/s], combined by ``aggregate``
    (``"mean"`` or ``"max"`` over the runs); to be minimised by default.

    A manoeuvre is the name of a :mod:`bikerider.paths` builder, or a pair
    (name, options) of its keyword options other than ``speed``. The runs use
    ``integrator`` and plant step ``dt`` [s] (default the exact discretisation at
    the rider's 10 ms sample time). The plant is the Whipple model only
    (``plant="whipple"``): the detailed model's rider and tyres are not design
    variables of a :class:`~bikerider.design.DesignSpace`.

    A candidate is infeasible — its value NaN, the reason kept — when it is not
    self-stable at ``self_stable_at`` [m/s] (if given: the largest real part of
    its Whipple model's eigenvalues there is not negative), or when a run falls,
    diverges or loses the path (any status other than ``"completed"``), or when
    the rider cannot be built for it (the crossover rider's gains have no
    solution on that bicycle at that speed)."""

    metric: str
    manoeuvres: Any
    speeds: Any
    rider: Literal["rider", "crossover"] = "rider"
    aggregate: Literal["mean", "max"] = "mean"
    goal: Literal["minimise", "maximise"] = "minimise"
    self_stable_at: float | None = None
    plant: Literal["whipple"] = "whipple"
    integrator: str = "exact"
    dt: float = 0.01

    def __post_init__(self) -> None:
        if not isinstance(self.metric, str) or self.metric not in CLOSED_LOOP_METRICS:
            raise ValueError(
                f"metric = {self.metric!r:.80}: unknown; "
                f"the closed-loop metrics are {', '.join(CLOSED_LOOP_METRICS)}"
            )
        if not isinstance(self.rider, str) or self.rider not in RIDERS:
            raise ValueError(f"rider = {self.rider!r:.80}: must be one of {', '.join(RIDERS)}")
        if not isinstance(self.aggregate, str) or self.aggregate not in AGGREGATES:
            raise ValueError(f"aggregate = {self.aggregate!r:.80}: must be 'mean' or 'max'")
        if not isinstance(self.goal, str) or self.goal not in GOALS:
            raise ValueError(f"goal = {self.goal!r:.80}: must be 'minimise' or 'maximise'")
        if self.plant != "whipple":
            raise ValueError(
                f"plant = {self.plant!r:.80}: only 'whipple' (the candidate's Whipple model)"
            )
        if self.self_stable_at is not None:
            object.__setattr__(
                self, "self_stable_at", _positive("self_stable_at", self.self_stable_at)
            )
        from .simulate import INTEGRATORS

        if not isinstance(self.integrator, str) or self.integrator not in INTEGRATORS:
            raise ValueError(
                f"integrator = {self.integrator!r:.80}: must be one of {', '.join(INTEGRATORS)}"
            )
        object.__setattr__(self, "dt", _positive("dt", self.dt))
        object.__setattr__(self, "speeds", _speeds(self.speeds))
        object.__setattr__(self, "manoeuvres", _manoeuvres(self.manoeuvres, self.speeds))

    @property
    def name(self) -> str:
        """The metric's name."""
        return self.metric

    def assess(self, parameters: WhippleParameters) -> tuple[float, str]:
        """The objective's value for a parameter set and "" — or NaN and the
        reason the candidate is infeasible."""
        model = WhippleModel(parameters)
        if self.self_stable_at is not None:
            worst = float(np.max(model.eigenvalues(np.asarray([self.self_stable_at])).real))
            if not worst < 0.0:
                return math.nan, f"not self-stable at {self.self_stable_at:g} m/s"
        from .crossover import CrossoverRider
        from .rider import Rider
        from .simulate import simulate_metrics

        values = []
        for name, options in self.manoeuvres:
            for speed in self.speeds:
                manoeuvre = getattr(_paths, name)(speed=speed, **dict(options))
                rider = Rider() if self.rider == "rider" else CrossoverRider()
                try:
                    metrics = simulate_metrics(
                        model, rider, manoeuvre, dt=self.dt, integrator=self.integrator
                    )
                except ValueError as error:
                    # The crossover rider's gains cannot be designed on every
                    # candidate (its loop-shaping criterion has no solution).
                    return math.nan, f"{self.rider} in {name} at {speed:g} m/s: {error}"
                if metrics.status != "completed":
                    return math.nan, f"{metrics.status} in {name} at {speed:g} m/s"
                values.append(float(getattr(metrics, self.metric)))
        return (float(np.mean(values)) if self.aggregate == "mean" else max(values)), ""

    def evaluate(self, parameters: WhippleParameters) -> float:
        """The objective's value for a parameter set; NaN when the candidate is
        infeasible (:meth:`assess` gives the reason)."""
        return self.assess(parameters)[0]

    def cost(self, value: float) -> float:
        """The value as a cost to be minimised: itself, or its negative when
        maximised."""
        return -value if self.goal == "maximise" else value


AnyObjective = Objective | ClosedLoopObjective
ObjectiveLike = Objective | ClosedLoopObjective | str


def _assess(objective: AnyObjective, parameters: WhippleParameters) -> tuple[float, str]:
    if isinstance(objective, ClosedLoopObjective):
        return objective.assess(parameters)
    value = objective.evaluate(parameters)
    return value, "" if math.isfinite(value) else f"{objective.name} undefined"


def _objective(objective: Any) -> AnyObjective:
    if isinstance(objective, (Objective, ClosedLoopObjective)):
        return objective
    if isinstance(objective, str):
        return Objective(objective)
    raise TypeError(
        f"objective = {objective!r:.80}: must be an Objective, a ClosedLoopObjective "
        f"or one of {', '.join(OBJECTIVES)}"
    )


def _space(space: Any) -> DesignSpace:
    if not isinstance(space, DesignSpace):
        raise TypeError(
            f"space = {space!r:.80}: must be a bikerider.design.DesignSpace, "
            f"got {type(space).__name__}"
        )
    return space


@dataclass(frozen=True)
class OptimisationResult:
    """The best candidate found, and how it was found."""

    #: The best candidate's values by variable name, in the space's order.
    values: dict[str, float]
    #: The best candidate's values as an array, in the space's order.
    x: NDArray[np.float64]
    #: The best candidate.
    parameters: WhippleParameters
    #: The objective's value at the best candidate (not the cost: a maximised
    #: objective's value is positive when its cost is negative).
    value: float
    #: The objective.
    objective: AnyObjective
    #: Best value so far after each generation (empty for a grid search).
    history: NDArray[np.float64]
    #: Candidates evaluated.
    evaluations: int
    #: Of those, the infeasible ones and those whose objective failed or was
    #: undefined (each given :data:`PENALTY`).
    infeasible: int
    #: ``"differential_evolution"`` or ``"grid_search"``.
    method: str
    #: The optimiser's message.
    message: str = ""
    #: A grid search's axes, one array per variable (empty otherwise).
    grid: tuple[NDArray[np.float64], ...] = field(default=())
    #: A grid search's objective values, shape (len(axis), ...) in the order of
    #: the variables, NaN where infeasible or failing (empty otherwise).
    grid_values: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))
    #: Why candidates were infeasible: reason → count (they sum to
    #: :attr:`infeasible`).
    reasons: dict[str, int] = field(default_factory=dict)

    def write(self, path: PathLike) -> None:
        """Writes the best candidate's parameter file, read back by
        :meth:`bikerider.WhippleParameters.from_file`; the format follows the
        suffix: ``.json``, ``.yaml``/``.yml``, ``.toml`` or BicycleParameters'
        benchmark ``.txt`` (:meth:`bikerider.WhippleParameters.to_file`)."""
        self.parameters.to_file(path)


class _Counter:
    """The cost of candidates, counting evaluations and failures; an infeasible
    or failing candidate costs :data:`PENALTY`."""

    def __init__(self, space: DesignSpace, objective: AnyObjective) -> None:
        self.space = space
        self.objective = objective
        self.evaluations = 0
        self.infeasible = 0
        self.reasons: dict[str, int] = {}
        self.best_cost = math.inf
        self.best_x: NDArray[np.float64] | None = None

    def value(self, x: NDArray[np.float64]) -> float:
        """The objective's value at x, NaN when infeasible or failing."""
        self.evaluations += 1
        value = math.nan
        feasible = self.space.is_feasible(x)
        if feasible:
            try:
                value, reason = _assess(self.objective, self.space.apply(x))
            except (ValueError, ArithmeticError) as error:
                value, reason = math.nan, f"{type(error).__name__}: {error}"
        else:
            reason = f"invalid candidate: {feasible.reason}"
        if not math.isfinite(value):
            self.infeasible += 1
            reason = reason or "non-finite value"
            self.reasons[reason] = self.reasons.get(reason, 0) + 1
            return math.nan
        cost = self.objective.cost(value)
        if cost < self.best_cost:
            self.best_cost = cost
            self.best_x = np.array(x, dtype=np.float64)
        return value

    def cost(self, x: NDArray[np.float64]) -> float:
        value = self.value(x)
        return PENALTY if math.isnan(value) else self.objective.cost(value)

    def result(
        self,
        method: str,
        message: str = "",
        history: NDArray[np.float64] | None = None,
        grid: tuple[NDArray[np.float64], ...] = (),
        grid_values: NDArray[np.float64] | None = None,
    ) -> OptimisationResult:
        if self.best_x is None:
            raise ValueError(
                f"objective = {self.objective.name!r}: undefined or failing for every one of "
                f"the {self.evaluations} candidates evaluated"
            )
        x = self.best_x
        return OptimisationResult(
            values=dict(zip(self.space.names, (float(v) for v in x), strict=True)),
            x=x,
            parameters=self.space.apply(x),
            value=self.objective.cost(self.best_cost),
            objective=self.objective,
            evaluations=self.evaluations,
            infeasible=self.infeasible,
            method=method,
            message=message,
            history=np.empty(0) if history is None else history,
            grid=grid,
            grid_values=np.empty(0) if grid_values is None else grid_values,
            reasons=dict(self.reasons),
        )


def _integer(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} = {value!r:.80}: must be an integer")
    if int(value) < minimum:
        raise ValueError(f"{name} = {value!r}: must be at least {minimum}")
    return int(value)


def optimise(
    space: DesignSpace,
    objective: ObjectiveLike,
    method: str = "differential_evolution",
    seed: int = 0,
    maxiter: int = 100,
    polish: bool = True,
    popsize: int = 15,
    tol: float = 0.01,
) -> OptimisationResult:
    """The best candidate of ``space`` for ``objective`` (an :class:`Objective`
    or an objective's name, then maximised).

    ``method`` is ``"differential_evolution"`` (SciPy's, with ``seed``,
    ``maxiter``, ``popsize``, ``tol`` and ``polish`` passed on; one worker, so a
    seed gives the same result every time). Needs SciPy (``bikerider[interop]``).
    """
    space = _space(space)
    goal = _objective(objective)
    if not isinstance(method, str) or method not in _METHODS:
        raise ValueError(f"method = {method!r:.80}: must be one of {', '.join(_METHODS)}")
    seed = _integer("seed", seed, 0)
    maxiter = _integer("maxiter", maxiter, 1)
    popsize = _integer("popsize", popsize, 1)
    tol = _positive("tol", tol)
    if not isinstance(polish, bool):
        raise TypeError(f"polish = {polish!r:.80}: must be True or False")
    scipy_optimize = _scipy_optimize()
    counter = _Counter(space, goal)
    history: list[float] = []

    def record(*_: Any, **__: Any) -> None:
        # Called after each generation (in either of SciPy's callback forms).
        history.append(goal.cost(counter.best_cost) if counter.best_x is not None else math.nan)

    # SciPy 1.15 names the generator ``rng``; earlier versions ``seed``.
    signature = inspect.signature(scipy_optimize.differential_evolution)
    generator = "rng" if "rng" in signature.parameters else "seed"
    found = scipy_optimize.differential_evolution(
        counter.cost,
        bounds=[tuple(b) for b in space.bounds.tolist()],
        **{generator: np.random.default_rng(seed)},
        maxiter=maxiter,
        popsize=popsize,
        tol=tol,
        polish=polish,
        callback=record,
        workers=1,
        updating="immediate",
    )
    return counter.result(
        "differential_evolution",
        str(found.message),
        history=np.asarray(history, dtype=np.float64),
    )


def grid_search(
    space: DesignSpace,
    objective: ObjectiveLike,
    points_per_variable: int | Sequence[int],
) -> OptimisationResult:
    """The best point of a grid spanning the bounds of ``space``, with
    ``points_per_variable`` points (≥ 2, one number for every variable or one
    per variable) evenly spaced from lower to upper bound inclusive, and every
    point's value (``grid_values``, NaN where infeasible or failing)."""
    space = _space(space)
    goal = _objective(objective)
    n_vars = len(space.names)
    if isinstance(points_per_variable, Sequence) and not isinstance(points_per_variable, str):
        counts = [_integer("points_per_variable", n, 2) for n in points_per_variable]
        if len(counts) != n_vars:
            raise ValueError(
                f"points_per_variable = {points_per_variable!r:.80}: must be one number "
                f"or {n_vars} (one per variable)"
            )
    else:
        counts = [_integer("points_per_variable", points_per_variable, 2)] * n_vars
    axes = tuple(
        np.linspace(lo, hi, n) for (lo, hi), n in zip(space.bounds.tolist(), counts, strict=True)
    )
    counter = _Counter(space, goal)
    values = np.full(counts, np.nan)
    for index in np.ndindex(*counts):
        x = np.array([axis[i] for axis, i in zip(axes, index, strict=True)])
        values[index] = counter.value(x)
    return counter.result("grid_search", grid=axes, grid_values=values)


@dataclass(frozen=True)
class Sensitivities:
    """Finite-difference derivatives of an objective's value with respect to
    each design variable at a point, in the value's units per variable unit."""

    #: The variables' names, in the space's order.
    names: tuple[str, ...]
    #: The point (an optimum's values).
    x: NDArray[np.float64]
    #: d value / d variable, one per variable.
    gradient: NDArray[np.float64]
    #: The step of each variable, in its units.
    step: NDArray[np.float64]
    #: Per variable: ``"central"``, or ``"forward"``/``"backward"`` (one-sided)
    #: where a central step would cross the lower/upper bound.
    scheme: tuple[str, ...]


def sensitivities(
    result: OptimisationResult | ArrayLike,
    space: DesignSpace,
    objective: ObjectiveLike | None = None,
    step: float | Sequence[float] = 1.0e-3,
) -> Sensitivities:
    """Derivatives of ``objective`` (default the result's) at ``result``'s best
    candidate (or at the values ``result``, one per variable, when it is not an
    :class:`OptimisationResult`; then ``objective`` is needed) with respect to
    each variable of ``space`` (the space searched):
    central differences (f(x + h) − f(x − h)) / 2h, or one-sided
    (f(x + h) − f(x)) / h, (f(x) − f(x − h)) / h where x ∓ h would leave the
    bounds. ``step`` is h in the variables' units: one number for all or one
    per variable. A point of the differences that is infeasible is a
    ``ValueError`` naming it."""
    space = _space(space)
    if isinstance(result, OptimisationResult):
        goal = result.objective if objective is None else _objective(objective)
        x = np.asarray(result.x, dtype=np.float64)
    else:
        if objective is None:
            raise ValueError("objective = None: needed when result is not an OptimisationResult")
        goal = _objective(objective)
        x = np.atleast_1d(np.asarray(result, dtype=np.float64))
    n_vars = len(space.names)
    try:
        raw = np.atleast_1d(np.asarray(step, dtype=np.float64))
    except (TypeError, ValueError):
        raise ValueError(f"step = {step!r:.80}: must be numbers, in the variables' units") from None
    if raw.size == 1:
        raw = np.full(n_vars, raw[0])
    if raw.shape != (n_vars,):
        raise ValueError(f"step = {step!r:.80}: must be one number or {n_vars} (one per variable)")
    steps = np.array([_positive("step", float(h)) for h in raw])
    if x.shape != (n_vars,):
        raise ValueError(
            f"result has {x.size} values: the space has {n_vars} variables "
            f"({', '.join(space.names)})"
        )

    def value(point: NDArray[np.float64]) -> float:
        feasible = space.is_feasible(point)
        if not feasible:
            raise ValueError(f"x = {point.tolist()!r}: infeasible ({feasible.reason})")
        found, reason = _assess(goal, space.apply(point))
        if not math.isfinite(found):
            raise ValueError(f"x = {point.tolist()!r}: infeasible ({reason})")
        return found

    centre = value(x)
    gradient = np.empty(n_vars)
    scheme = []
    for i, ((lower, upper), h) in enumerate(zip(space.bounds.tolist(), steps, strict=True)):
        up, down = x.copy(), x.copy()
        up[i] += h
        down[i] -= h
        if down[i] < lower:
            gradient[i] = (value(up) - centre) / h
            scheme.append("forward")
        elif up[i] > upper:
            gradient[i] = (centre - value(down)) / h
            scheme.append("backward")
        else:
            gradient[i] = (value(up) - value(down)) / (2.0 * h)
            scheme.append("central")
    return Sensitivities(space.names, x.copy(), gradient, steps, tuple(scheme))
