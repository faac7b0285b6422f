"""Monte Carlo rider studies: many riders, bicycles, speeds and paths through one
manoeuvre, run in parallel by the Rust core.

A *study* is plain data (a dict, or a JSON/YAML/TOML file), checked by the core:

>>> from bikerider import montecarlo
>>> study = {
...     "manoeuvre": {"kind": "curve_entry", "straight": 4.0, "clothoid": 4.0, "arc_time": 1.0},
...     "rider": {"perception_delay": {"uniform": [0.05, 0.3]}},
...     "simulation": {"dt": 0.01, "integrator": "exact"},
... }
>>> result = montecarlo.run(study, n=8, rng=1, progress=False)
>>> result.n, len(result.table["status"])
(8, 8)

Keys (all optional; see ``default_study()`` for the default):

- ``manoeuvre``: ``curve_entry`` (default), ``lane_change``, ``s_bend``,
  ``straight_with_impulse``, ``single_lane_change`` or ``double_lane_change``,
  or ``{"kind": ..., <parameter>: <distribution>}`` with the parameters of the
  functions of :mod:`bikerider.paths` (``radius``, ``direction`` =
  ``left``/``right``, ``offset`` (the lane-change width), ``width``...);
- ``plant``: ``whipple`` (default), ``extended``, ``detailed`` or
  ``detailed_no_torso`` (slipping tyres, the bicycle's rear body as given);
- ``speed`` [m/s]: a distribution (default 4);
- ``rider``: any numeric rider property (``perception_delay``,
  ``neuromuscular_frequency``, ``preview_time``, ``sensory_noise``,
  ``motor_noise``, ``torque_limit``, the Bryson scales...) as a distribution,
  and fixed settings (``prediction``, ``neuromuscular_model``, ``inputs``,
  ``sample_time``, ``state_scales``); ``model`` chooses the rider:
  ``lq_preview`` (default, the paper's) or ``crossover`` (Hess, Moore & Hubbard
  2012), whose properties are drawn the same way (``neuromuscular_frequency``,
  ``neuromuscular_damping``, the crossover frequencies ``crossover_roll``,
  ``crossover_heading``, ``crossover_lateral``, ``preview_time``,
  ``path_filter_frequency``, ``path_filter_damping``, ``peak_ratio``) with the
  settings ``input`` (``steer``/``roll``) and ``gains`` (the five, used as
  given). A property of one rider under the other's model is refused by name.
  The crossover rider's gains are designed on each sample's plant at its speed
  (once per distinct plant, speed and design property); it has no internal
  model, and keeps the plant's 1 ms step by default (its outer loops are
  sampled at the step, docs/crossover_loop.rst);
- ``bicycle``, ``torso``, ``tyres``: *relative* perturbations (value = nominal
  × (1 + draw)) of named parameters; ``bicycle.mass`` scales every mass and
  moment of inertia of the bicycle together; tyres take ``rear.<name>``,
  ``front.<name>`` or ``<name>`` for both. A torso on a plant without one
  (Whipple, detailed without the torso), or tyres on a plant without slipping
  tyres, is an error;
- ``internal_model``: ``follow`` (default: the rider's internal model is the
  Whipple reduction of each drawn bicycle, torso merged, tyres rigid) or
  ``fixed`` (the nominal bicycle: a rider who does not know the bicycle);
- ``simulation``: ``dt`` [s] (default 0.001), ``integrator`` (``rk4``),
  ``fall_limit`` [rad] (1) on |roll| and ``steer_limit`` [rad] (π/2) on
  |steer|, beyond which a sample has fallen, ``path_limit`` [m] (5) on
  |lateral deviation|, beyond which it has lost the path, ``duration`` [s] (the
  manoeuvre's own);
- ``parameters``: the nominal ``bicycle`` / ``torso`` / ``tyres`` tables;
- ``n``: the number of samples (the ``n=`` argument wins).

Distributions: a number (fixed); a list (values swept on a grid: all grid
quantities together span their Cartesian product and sample *i* rides cell
*i* mod the number of cells); or a one-key mapping ``{"uniform": [low, high]}``,
``{"normal": [mean, sd]}``, ``{"lognormal": [mu, sigma]}`` (of the logarithm),
``{"truncated_normal": [mean, sd, low, high]}``, ``{"choice": [...]}``.

A drawn perception delay or preview time is rounded to the nearest whole rider
sample (``sample_time``, default 10 ms); the table holds the rounded values.

Seeds: ``rng=`` follows Scientific Python SPEC 7 (an int, a
``numpy.random.SeedSequence`` or ``BitGenerator``, a ``numpy.random.Generator``
or None); one 64-bit root seed is drawn from it, and sample *i*'s draws and noise
come from a hash of (root, *i*) in the core, so a study's metrics are
bit-identical for any thread count, chunk size or executor.

A study is checked once, up front: unknown keys, bad distributions and a
nominal sample (every quantity at its nominal value) that cannot run (too many
steps, an input the plant lacks, a rider that cannot be designed) are a
ValueError with the reason. A study is at most 100,000 values however its
parts are shared (a YAML alias or a Python list reached twice counts twice)
and 16 levels deep.

Invalid draws (parameters out of their domain, a mass matrix that is singular,
a plant the eigenvalue solver rejects, a rider that cannot be designed) are
samples with status ``invalid`` and a reason, counted in ``invalid_draws``.
"""

from __future__ import annotations

import contextlib
import itertools
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from . import _core
from ._validate import integer, real, reals

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "COLUMN_UNITS",
    "METRICS",
    "STATUSES",
    "MonteCarloResult",
    "check_study",
    "PARAMETER_UNITS",
    "column_unit",
    "default_study",
    "load_study",
    "root_seed",
    "run",
    "wilson_interval",
]

#: Metric columns of the table.
METRICS: tuple[str, ...] = tuple(_core.MONTECARLO_METRICS)
#: Sample statuses, by status code.
STATUSES: tuple[str, ...] = tuple(_core.MONTECARLO_STATUSES)
#: Samples per chunk at most (the progress bar and Ctrl-C act between chunks).
MAX_CHUNK = 1000
#: Default number of samples.
DEFAULT_N = 1000
#: Most bins of one drawn input in :meth:`MonteCarloResult.fell_fraction`,
#: :meth:`~MonteCarloResult.quantiles` and the plots (a heat map has its square).
MAX_BINS = 1000
#: Most threads of the core's pool per chunk.
MAX_THREADS = int(_core.MONTECARLO_MAX_THREADS)

#: Unit of each table column and drawn input as stored (SI; "1" for a
#: dimensionless number or flag). Drawn ``bicycle.*``, ``torso.*`` and
#: ``tyres.*`` inputs are relative perturbations, fractions of the nominal
#: value (:func:`column_unit`). The figures label their axes from this table.
COLUMN_UNITS: dict[str, str] = {
    "index": "1",
    "fell": "1",
    "noise_seed": "1",
    # Metrics (the Metrics dataclass of bikerider.simulate).
    "max_lateral_deviation": "m",
    "rms_lateral_deviation": "m",
    "peak_steer_torque": "N m",
    "peak_lean_torque": "N m",
    "peak_roll": "rad",
    "peak_steer": "rad",
    "within_linear_range": "1",
    "steady_roll": "rad",
    "expected_steady_roll": "rad",
    "fall_time": "s",
    "counter_steer": "1",
    "counter_steer_angle": "rad",
    "outward_excursion": "m",
    "counter_steer_torque": "N m",
    "steady_steer_torque": "N m",
    "turn_direction": "1",
    # Drawn inputs.
    "speed": "m/s",
    "manoeuvre.radius": "m",
    "manoeuvre.direction": "1",
    "manoeuvre.straight": "m",
    "manoeuvre.clothoid": "m",
    "manoeuvre.arc_time": "s",
    "manoeuvre.arc": "m",
    "manoeuvre.after": "m",
    "manoeuvre.offset": "m",
    "manoeuvre.length": "m",
    "manoeuvre.duration": "s",
    "manoeuvre.force": "N",
    "manoeuvre.height": "m",
    "manoeuvre.impulse_duration": "s",
    "manoeuvre.start": "s",
    "rider.perception_delay": "s",
    "rider.neuromuscular_frequency": "rad/s",
    "rider.neuromuscular_damping": "1",
    "rider.preview_time": "s",
    "rider.sample_time": "s",
    "rider.torque_limit": "N m",
    "rider.sensory_noise": "SI unit of each signal",
    "rider.motor_noise": "N m",
    "rider.lateral_deviation_scale": "m",
    "rider.heading_error_scale": "rad",
    "rider.torque_scale": "N m",
    "rider.crossover_roll": "rad/s",
    "rider.crossover_heading": "rad/s",
    "rider.crossover_lateral": "rad/s",
    "rider.path_filter_frequency": "rad/s",
    "rider.path_filter_damping": "1",
    "rider.peak_ratio": "1",
}
#: Units shown in figures instead of the stored ones: (unit, factor from stored).
_SHOWN: dict[str, tuple[str, float]] = {
    "rad": ("deg", 180.0 / math.pi),
    "relative": ("%", 100.0),
}
#: Lengths of path tracking, drawn in the unit of the run figure.
_TRACKING = ("max_lateral_deviation", "rms_lateral_deviation", "outward_excursion")


#: Units of the bicycle, torso and tyre parameters, for draws in their own units.
PARAMETER_UNITS: dict[str, str] = {
    **{name: "m" for name in ("w", "c", "rR", "rF", "xB", "zB", "xH", "zH")},
    "lam": "rad",
    "g": "m/s^2",
    **{name: "kg" for name in ("mR", "mB", "mH", "mF")},
    **{
        name: "kg m^2"
        for name in ("IRxx", "IRyy", "IBxx", "IByy", "IBzz", "IBxz")
        + ("IHxx", "IHyy", "IHzz", "IHxz", "IFxx", "IFyy")
    },
    "mass": "kg",
    "x": "m",
    "z": "m",
    "Ixx": "kg m^2",
    "Izz": "kg m^2",
    "Ixz": "kg m^2",
    "hinge_height": "m",
    "stiffness": "N m/rad",
    "damping": "N m s/rad",
    "cornering_stiffness": "1/rad",
    "camber_stiffness": "1/rad",
    "relaxation_length": "m",
}


def column_unit(name: str, absolute: bool = False) -> str:
    """The unit of table column or drawn input ``name`` as stored:
    :data:`COLUMN_UNITS`; for a drawn bicycle, torso or tyre parameter the
    parameter's own unit (:data:`PARAMETER_UNITS`) when ``absolute`` (drawn as
    ``{absolute: ...}``), else ``"relative"`` (value = nominal × (1 + draw));
    ``""`` when unknown."""
    if name in COLUMN_UNITS:
        return COLUMN_UNITS[name]
    group, _, parameter = name.partition(".")
    if group in ("bicycle", "torso", "tyres"):
        if not absolute:
            return "relative"
        return PARAMETER_UNITS.get(parameter.rpartition(".")[2], "")
    return ""


def _axis(name: str, absolute: Sequence[str] = ()) -> tuple[str, float]:
    """Axis label of a column in the unit a figure shows it in, and the factor
    from the stored values; ``absolute`` names the parameters drawn in their own
    units."""
    unit = column_unit(name, name in absolute)
    if name in _TRACKING:
        from .plotting import DEVIATION_UNIT

        shown, factor = DEVIATION_UNIT
    else:
        shown, factor = _SHOWN.get(unit, (unit, 1.0))
    # The column's own name, so that a figure's axis is found in the table.
    words = name
    if unit == "relative":
        words += ", change from nominal"
    if shown in ("", "1"):
        return words, factor
    return f"{words} [{shown}]", factor


def default_study() -> dict[str, Any]:
    """The default study (defined in the core), one where the rider's human
    properties matter: the paper's setting — the detailed plant (torso, slipping
    tyres) ridden by a rider who plans on a Whipple model — through the curve
    entry at 2, 3, 4 and 5 m/s (a grid), perception delay uniform on 0.05–0.5 s,
    neuromuscular frequency uniform on 15–40 rad/s, and an imperfect internal
    model: the bicycle's masses and inertias drawn within ±10 % of the
    benchmark's while the rider plans on the nominal bicycle
    (``internal_model: fixed``). It runs ``exact`` at the rider's sample time.
    Its fall probability rises with the delay and falls with the speed
    (docs/montecarlo.rst)."""
    return _core.montecarlo_default_study()


def load_study(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Reads a study from a JSON, YAML or TOML file and checks it.

    The file is read as parameter files are (:func:`bikerider.parameters.read_data_file`):
    a regular UTF-8 file of at most 1 MiB; duplicate keys, numbers written other
    than as ASCII decimals (YAML 1.1's ``2_0``, ``1:30``, ``020``; TOML's
    ``0x14``) and more than a few YAML aliases are errors, and ``1e-2`` is a
    number. Then the core checks the study (unknown keys, bad distributions,
    a nominal sample that cannot run): every error is a ValueError naming the
    file and the bad entry.
    """
    from .parameters import read_data_file

    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"study file = {path!r:.80}: must be a str or a Path")
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in (".json", ".yaml", ".yml", ".toml"):
        raise ValueError(
            f"study file '{p}' has unknown format '{p.suffix}' (use .json, .yaml or .toml)"
        )
    data = read_data_file(p, "study file")
    if not isinstance(data, dict):
        raise ValueError(f"bad study file '{p}': the top level must be a mapping")
    try:
        _core.montecarlo_check(data)
    except ValueError as error:
        raise ValueError(f"study file '{p}': {error}") from None
    return data


def check_study(study: Mapping[str, Any]) -> dict[str, Any]:
    """Parses and checks ``study`` as :func:`run` does, without running it, and
    returns what it resolves to: ``plant``, ``manoeuvre``, drawn ``columns`` and
    the ``varying`` ones, the ``grid`` and its ``cells``, ``n``, the rider's
    ``sample_time``, the ``integrator`` and plant step ``dt`` (by default
    ``exact`` at the rider's sample time) and the ``internal_model`` rule, and
    the ``rider_model`` (``lq_preview`` or ``crossover``).
    ValueError names the first bad key or value."""
    if not isinstance(study, Mapping):
        raise TypeError(f"study = {study!r:.80}: must be a mapping")
    return dict(_core.montecarlo_check(dict(study)))


def root_seed(rng: Any = None) -> int:
    """One 64-bit root seed from ``rng`` (Scientific Python SPEC 7: None, an int, a SeedSequence,
    a BitGenerator or a Generator, which is advanced)."""
    if isinstance(rng, bool):
        raise TypeError(f"rng = {rng!r}: must be None, an int, a SeedSequence or a Generator")
    if isinstance(rng, np.random.Generator):
        generator = rng
    else:
        try:
            generator = np.random.default_rng(rng)
        except (TypeError, ValueError) as error:
            raise type(error)(f"rng = {rng!r}: {error}") from None
    return int(generator.integers(0, 2**64, dtype=np.uint64))


_draw_root_seed = root_seed  # run() takes a root_seed argument of the same name


def wilson_interval(
    successes: int | NDArray[np.int64], trials: int | NDArray[np.int64], confidence: float = 0.95
) -> tuple[Any, Any, Any]:
    """Estimate k/n and the Wilson score interval (Wilson 1927) of a binomial
    proportion at ``confidence``; the estimate is NaN where n = 0 (the interval
    then 0 to 1). ``successes`` and ``trials``
    are whole numbers with 0 <= k <= n (ValueError otherwise)."""
    confidence = real("confidence", confidence)
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence}: must lie in (0, 1)")
    from statistics import NormalDist

    z = NormalDist().inv_cdf(0.5 + 0.5 * confidence)
    k = reals("successes", successes)
    n = reals("trials", trials)
    try:
        k, n = np.broadcast_arrays(k, n)
    except ValueError:
        raise ValueError(
            f"successes and trials: shapes {k.shape} and {n.shape} do not match"
        ) from None
    bad = ~((k >= 0) & (k <= n) & (k == np.floor(k)) & (n == np.floor(n)) & np.isfinite(n))
    if np.any(bad):
        i = int(np.flatnonzero(bad.reshape(-1))[0])
        raise ValueError(
            f"successes = {k.reshape(-1)[i]:g}, trials = {n.reshape(-1)[i]:g}: "
            "must be whole numbers with 0 <= successes <= trials"
        )
    with np.errstate(invalid="ignore", divide="ignore"):
        p = k / n
        denominator = 1.0 + z * z / n
        centre = (p + z * z / (2.0 * n)) / denominator
        half = z * np.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / denominator
    # The bounds are exactly 0 at k = 0 and 1 at k = n; rounding would leave 1e-17.
    low = np.where(k == 0, 0.0, np.clip(centre - half, 0.0, 1.0))
    high = np.where(k == n, 1.0, np.clip(centre + half, 0.0, 1.0))
    if np.ndim(p) == 0:
        return float(p), float(low), float(high)
    return p, low, high


def _plain_json(value: Any) -> Any:
    """``value`` with NumPy scalars and arrays made plain Python, for JSON."""
    if isinstance(value, Mapping):
        return {str(k): _plain_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain_json(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain_json(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value


def _check_n(n: Any) -> int:
    return integer("n", n, 1, int(_core.MONTECARLO_MAX_SAMPLES))


def _run_chunk(
    study: Mapping[str, Any],
    seed: int,
    start: int,
    stop: int,
    threads: int | None,
    histories: Sequence[int],
    decimate: int,
) -> dict[str, Any]:
    """One chunk of samples, as plain data in and out (what executors ship)."""
    return _core.montecarlo_batch(
        dict(study), seed, start, stop, threads, list(histories), decimate
    )


def _worker_chunk(
    study: Mapping[str, Any],
    seed: int,
    start: int,
    stop: int,
    threads: int | None,
    histories: Sequence[int],
    decimate: int,
) -> dict[str, Any]:
    """:func:`_run_chunk` on an executor's worker. Unless told, a chunk takes the
    cores of its worker divided among the worker's task slots (a Dask worker's
    ``nthreads``; one core for any other executor, whose workers run chunks side
    by side): a worker runs as many threads as it has cores, not all cores for
    every chunk it runs at once."""
    if threads is None:
        threads = 1
        try:
            from distributed import get_worker

            worker = get_worker()
        except (ImportError, ValueError):
            pass
        else:
            # Worker.state.nthreads in current distributed, Worker.nthreads before.
            state = getattr(worker, "state", worker)
            slots = max(1, int(getattr(state, "nthreads", None) or 1))
            threads = max(1, (os.cpu_count() or 1) // slots)
    return _run_chunk(study, seed, start, stop, threads, histories, decimate)


def _is_dask_client(executor: Any) -> bool:
    return type(executor).__module__.split(".")[0] == "distributed" and hasattr(executor, "gather")


def _progress_bar(total: int, enabled: bool | None) -> Any:
    """A tqdm bar on stderr, or None. ``enabled``: True shows it wherever
    stderr goes (a notebook, a log file, a pipe), None only when stderr is a
    terminal, False never. Without tqdm there is no bar (a warning when it was
    asked for with True)."""
    if enabled is not None and not isinstance(enabled, bool):
        raise TypeError(f"progress = {enabled!r:.80}: must be True, False or None")
    stream = sys.stderr
    if enabled is False or stream is None:
        return None
    terminal = bool(getattr(stream, "isatty", None) and stream.isatty())
    if enabled is None and not terminal:
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:
        if enabled:
            import warnings

            warnings.warn(
                "progress=True needs tqdm: pip install 'bikerider[montecarlo]'", stacklevel=3
            )
        return None
    # Off a terminal each refresh is a line of its own (a log): refresh
    # less often there.
    return tqdm(
        total=total,
        unit="sample",
        desc="montecarlo",
        file=stream,
        mininterval=0.1 if terminal else 2.0,
    )


@dataclass
class MonteCarloResult:
    """The samples of a study: a table of drawn inputs and metrics per sample.

    ``table`` maps column names to NumPy arrays of equal length, in sample
    order: ``index``, ``status`` (completed / fell / diverged / lost_path /
    invalid), ``fell`` (a failed run: fell, diverged or lost the path), the
    metrics of :data:`METRICS` (lengths in m, angles in rad, torques in N m;
    NaN for invalid samples; ``fall_time`` NaN without a fall; counter-steer
    and ``within_linear_range`` flags 1/0, NaN where undefined), the drawn
    inputs (``speed``, ``manoeuvre.*``, ``rider.*``, ``bicycle.*``...) and
    ``noise_seed``. When a run was interrupted (Ctrl-C) ``complete`` is False
    and the table holds the finished samples only; ``missing`` lists the index
    ranges not run.
    """

    study: dict[str, Any]
    n: int
    root_seed: int
    table: dict[str, NDArray[Any]]
    varying: list[str]
    grid: list[tuple[str, list[float]]]
    invalid_reasons: dict[int, str]
    histories: dict[int, dict[str, NDArray[np.float64]]]
    elapsed: float
    complete: bool = True
    missing: list[tuple[int, int]] = field(default_factory=list)
    absolute: list[str] = field(default_factory=list)
    """Drawn bicycle, torso and tyre columns that hold values in their own units
    rather than relative perturbations."""

    @property
    def samples_per_second(self) -> float:
        """Samples finished per second of wall time."""
        done = len(self.table["index"])
        return done / self.elapsed if self.elapsed > 0 else math.inf

    @property
    def invalid_draws(self) -> int:
        """Number of invalid samples."""
        return int(np.count_nonzero(self.table["status"] == "invalid"))

    def valid(self) -> NDArray[np.bool_]:
        """Mask of the samples that ran (not invalid)."""
        return self.table["status"] != "invalid"

    def metadata(self) -> dict[str, Any]:
        """What reproduces this table, as plain JSON-ready data: the ``study``,
        the ``root_seed``, ``n`` asked, ``finished`` samples, ``complete`` and the
        ``bikerider_version``. Written with every table (the DataFrame's
        ``attrs``, Parquet and CSV metadata, an ``.npz`` entry)."""
        return {
            "study": _plain_json(self.study),
            "root_seed": int(self.root_seed),
            "n": int(self.n),
            "finished": int(len(self.table["index"])),
            "complete": bool(self.complete),
            "bikerider_version": _core.__version__,
        }

    def to_pandas(self) -> Any:
        """The table as a pandas DataFrame (needs pandas: ``bikerider[montecarlo]``);
        :attr:`table` is the same columns as a dict of NumPy arrays. Its ``attrs``
        hold :meth:`metadata`."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError(
                "the table as a DataFrame needs pandas: pip install 'bikerider[montecarlo]' "
                "(result.table holds the same columns as NumPy arrays)"
            ) from None
        frame = pd.DataFrame(self.table)
        frame.attrs.update(self.metadata())
        return frame

    def frame(self) -> Any:
        """The table as a pandas DataFrame, always (ImportError without pandas):
        the same as :meth:`to_pandas`."""
        return self.to_pandas()

    def _groups(
        self, by: str, bins: int | Sequence[float] | None
    ) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
        """Group centres (or values) of property ``by`` and each sample's group
        (−1 outside). Grid properties group by value; others into ``bins``
        equal-width bins (default 10)."""
        if by not in self.table:
            names = [k for k in self.table if "." in k or k == "speed"]
            raise ValueError(f"by = '{by}': not a drawn input (drawn: {', '.join(names)})")
        x = np.asarray(self.table[by], dtype=float)
        grid = dict(self.grid)
        if by in grid and bins is None:
            values = np.unique(np.asarray(grid[by], dtype=float))
            return values, np.searchsorted(values, x).astype(np.int64)
        finite = x[np.isfinite(x)]
        if finite.size == 0:
            return np.zeros(0), np.full(x.shape, -1, dtype=np.int64)
        if bins is None or isinstance(bins, (int, np.integer, bool, np.bool_)):
            count = 10 if bins is None else integer("bins", bins, 1, MAX_BINS)
            lo, hi = float(finite.min()), float(finite.max())
            edges = np.linspace(lo, hi if hi > lo else lo + 1.0, count + 1)
        else:
            edges = reals("bins", bins)
            if edges.ndim != 1 or edges.size < 2 or np.any(~(np.diff(edges) > 0)):
                raise ValueError(f"bins = {bins!r:.80}: edges must increase")
            if edges.size > MAX_BINS + 1:
                raise ValueError(f"bins: {edges.size - 1} bins, more than {MAX_BINS}")
        group = np.searchsorted(edges, x, side="right") - 1
        group[x == edges[-1]] = edges.size - 2
        group[(group < 0) | (group > edges.size - 2) | ~np.isfinite(x)] = -1
        return 0.5 * (edges[:-1] + edges[1:]), group.astype(np.int64)

    def fell_fraction(
        self, by: str | None = None, bins: Any = None, confidence: float = 0.95
    ) -> dict[str, Any]:
        """Probability of failing (fell, diverged or lost the path: the rider did
        not ride the manoeuvre) among the valid samples,
        with the Wilson interval; with ``by``, per value (grid) or bin of that
        drawn input: arrays ``by`` (centres), ``estimate``, ``low``, ``high``,
        ``falls``, ``samples``."""
        valid = self.valid()
        fell = self.table["fell"] & valid
        out: dict[str, Any] = {}
        if by is None:
            k: Any = int(fell.sum())
            n: Any = int(valid.sum())
        else:
            centres, group = self._groups(by, bins)
            ok = valid & (group >= 0)
            n = np.bincount(group[ok], minlength=centres.size)
            k = np.bincount(group[ok], weights=fell[ok], minlength=centres.size).astype(np.int64)
            out["by"] = centres
        p, low, high = wilson_interval(k, n, confidence)
        out.update(estimate=p, low=low, high=high, falls=k, samples=n, confidence=confidence)
        return out

    def quantiles(
        self,
        metric: str,
        q: Sequence[float] = (0.05, 0.5, 0.95),
        by: str | None = None,
        bins: Any = None,
        include_falls: bool = False,
    ) -> dict[str, Any]:
        """Quantiles ``q`` of ``metric`` over the samples that completed (or all
        valid ones with ``include_falls``); with ``by``, per value or bin of
        that input (NaN where a group is empty)."""
        if metric not in METRICS:
            raise ValueError(f"metric = '{metric}': unknown (metrics: {', '.join(METRICS)})")
        qs = np.asarray(q, dtype=float)
        if qs.ndim != 1 or np.any((qs < 0) | (qs > 1)):
            raise ValueError(f"q = {q!r}: quantiles must lie in [0, 1]")
        keep = self.valid() if include_falls else self.table["status"] == "completed"
        values = np.asarray(self.table[metric], dtype=float)
        keep = keep & np.isfinite(values)
        if by is None:
            chosen = values[keep]
            out = np.quantile(chosen, qs) if chosen.size else np.full(qs.shape, np.nan)
            return {"q": qs, "values": out, "samples": int(chosen.size)}
        centres, group = self._groups(by, bins)
        table = np.full((centres.size, qs.size), np.nan)
        counts = np.zeros(centres.size, dtype=np.int64)
        for g in range(centres.size):
            chosen = values[keep & (group == g)]
            counts[g] = chosen.size
            if chosen.size:
                table[g] = np.quantile(chosen, qs)
        return {"by": centres, "q": qs, "values": table, "samples": counts}

    def summary(self, confidence: float = 0.95) -> dict[str, Any]:
        """Plain-data summary: n, fell_fraction with its interval, quantiles
        (5 %, 50 %, 95 %) of each metric over the completed samples,
        invalid_draws, outside_linear_range (valid samples whose roll or steer
        left the small-angle range), samples_per_second."""
        fell = self.fell_fraction(confidence=confidence)
        quantiles = {}
        for metric in METRICS:
            qs = self.quantiles(metric)
            pairs = zip(qs["q"], qs["values"], strict=True)
            quantiles[metric] = {f"{q:g}": float(v) for q, v in pairs}
        statuses = {s: int(np.count_nonzero(self.table["status"] == s)) for s in STATUSES}
        return {
            "n": self.n,
            "finished": int(len(self.table["index"])),
            "complete": self.complete,
            "root_seed": self.root_seed,
            "fell_fraction": fell,
            "statuses": statuses,
            "invalid_draws": self.invalid_draws,
            "outside_linear_range": int(
                np.count_nonzero(self.valid() & (self.table["within_linear_range"] == 0.0))
            ),
            "quantiles": quantiles,
            "samples_per_second": self.samples_per_second,
            "varying": list(self.varying),
        }

    # Plots: matplotlib Figure objects, never pyplot. Axes are labelled in
    # the units of COLUMN_UNITS (angles in degrees, tracking lengths in cm,
    # relative perturbations in per cent).
    def plot_fall_probability(
        self, by: str, bins: Any = None, ax: Axes | None = None, confidence: float = 0.95
    ) -> Figure:
        """Fall probability with its Wilson interval against drawn input ``by``."""
        fig, ax = _figure(ax)
        f = self.fell_fraction(by, bins, confidence)
        label, factor = _axis(by, self.absolute)
        x = factor * f["by"]
        ax.plot(x, f["estimate"], "o-", label="fall probability (falls / valid samples)")
        ax.fill_between(
            x, f["low"], f["high"], alpha=0.3, label=f"{100 * confidence:g} % Wilson interval"
        )
        ax.set_xlabel(label)
        ax.set_ylabel("fall probability [–]")
        ax.set_ylim(-0.02, 1.02)
        ax.set_title(f"Fall probability against {by} ({int(np.sum(f['samples']))} samples)")
        ax.grid(True, alpha=0.3)
        ax.legend()
        return fig

    def plot_quantiles(
        self,
        metric: str,
        by: str,
        bins: Any = None,
        q: Sequence[float] = (0.05, 0.5, 0.95),
        ax: Axes | None = None,
    ) -> Figure:
        """Quantiles of ``metric`` (completed samples) against drawn input ``by``."""
        fig, ax = _figure(ax)
        r = self.quantiles(metric, q, by, bins)
        xlabel, xfactor = _axis(by, self.absolute)
        ylabel, yfactor = _axis(metric, self.absolute)
        for j, level in enumerate(r["q"]):
            ax.plot(
                xfactor * r["by"], yfactor * r["values"][:, j], "o-", label=f"{100 * level:g} %"
            )
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_title(f"Quantiles of {metric} over the completed samples")
        ax.grid(True, alpha=0.3)
        ax.legend(title="quantile")
        return fig

    def plot_heatmap(
        self,
        x: str,
        y: str,
        bins: Any = None,
        ax: Axes | None = None,
        confidence: float = 0.95,
    ) -> Figure:
        """Heat map of the fall probability over two drawn inputs (e.g.
        ``rider.perception_delay`` × ``speed``: a tolerable-delay map). Grid
        inputs use their values; others ``bins`` bins (default 10). Each cell
        shows its fall fraction, falls / valid samples and the Wilson interval
        at ``confidence``; cells without samples are hatched."""
        fig, ax = _figure(ax, (8.0, 5.5))
        grid = dict(self.grid)
        xs, gx = self._groups(x, None if x in grid else bins)
        ys, gy = self._groups(y, None if y in grid else bins)
        valid = self.valid() & (gx >= 0) & (gy >= 0)
        cell = gy[valid] * xs.size + gx[valid]
        size = xs.size * ys.size
        n = np.bincount(cell, minlength=size).reshape(ys.size, xs.size)
        falls = np.bincount(cell, weights=self.table["fell"][valid], minlength=size)
        falls = falls.reshape(ys.size, xs.size).astype(np.int64)
        p, low, high = wilson_interval(falls, n, confidence)
        xlabel, xfactor = _axis(x, self.absolute)
        ylabel, yfactor = _axis(y, self.absolute)
        xe, ye = xfactor * _edges(xs), yfactor * _edges(ys)
        mesh = ax.pcolormesh(xe, ye, np.ma.masked_invalid(p), vmin=0.0, vmax=1.0, cmap="viridis")
        if np.any(n == 0):
            # Empty cells: hatched on the background, not a colour of the scale.
            ax.pcolor(
                xe,
                ye,
                np.ma.masked_where(n > 0, np.zeros(n.shape)),
                hatch="//",
                facecolor="none",
                edgecolor="0.6",
                lw=0.0,
            )
        bar = fig.colorbar(mesh, ax=ax)
        bar.set_label("fall probability (falls / valid samples)")
        cells = max(xs.size, ys.size)
        fontsize = 8.0 if cells <= 6 else 7.0 if cells <= 8 else 5.5
        for i in range(ys.size):
            for j in range(xs.size):
                cx = 0.5 * (xe[j] + xe[j + 1])
                cy = 0.5 * (ye[i] + ye[i + 1])
                if n[i, j] == 0:
                    text, colour = "no samples", "0.3"
                else:
                    text = (
                        f"{p[i, j]:.2f}\n{falls[i, j]}/{n[i, j]}\n"
                        f"[{low[i, j]:.2f}, {high[i, j]:.2f}]"
                    )
                    # Light text on the dark (low) end of viridis.
                    colour = "white" if p[i, j] < 0.6 else "black"
                ax.text(
                    cx,
                    cy,
                    text,
                    ha="center",
                    va="center",
                    fontsize=fontsize,
                    color=colour,
                    gid=f"cell:{i}:{j}",
                )
        if x in grid:
            ax.set_xticks(xfactor * xs)
        if y in grid:
            ax.set_yticks(yfactor * ys)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_title(
            "Fall probability per cell: estimate, falls/samples, "
            f"{100 * confidence:g} % Wilson interval",
            fontsize="medium",
        )
        return fig

    def plot_histograms(
        self,
        metrics: Iterable[str] | None = None,
        bins: int = 30,
        fig: Figure | None = None,
        by: str | None = "grid",
    ) -> Figure:
        """Histograms of ``metrics`` (default: lateral deviation, peak steer
        torque, peak roll) over the completed samples, one outline per value
        of ``by`` on shared bins: ``"grid"`` (default) splits by the first
        grid quantity of the study (e.g. one per speed) when it has one, a
        drawn input's name by its values (grid) or by 4 bins, None not at all."""
        if isinstance(metrics, str):
            metrics = [metrics]
        names = list(metrics or ("max_lateral_deviation", "peak_steer_torque", "peak_roll"))
        for name in names:
            if name not in METRICS:
                raise ValueError(f"metric = '{name}': unknown (metrics: {', '.join(METRICS)})")
        if isinstance(bins, bool) or not isinstance(bins, (int, np.integer)) or bins < 1:
            raise ValueError(f"bins = {bins!r}: must be a positive integer")
        if by == "grid":
            by = self.grid[0][0] if self.grid else None
        if fig is None:
            from matplotlib.figure import Figure

            fig = Figure(figsize=(4.2 * len(names), 3.8), layout="constrained")
        axes = fig.subplots(1, len(names), squeeze=False)[0]
        done = self.table["status"] == "completed"
        if by is None:
            groups = [("all completed samples", done)]
        else:
            centres, group = self._groups(by, None if by in dict(self.grid) else 4)
            by_label, by_factor = _axis(by, self.absolute)
            unit = by_label[by_label.find("[") + 1 : -1] if "[" in by_label else ""
            groups = [
                (f"{by} = {by_factor * c:.3g} {unit}".rstrip(), done & (group == g))
                for g, c in enumerate(centres)
            ]
        for ax, name in zip(axes, names, strict=True):
            label, factor = _axis(name, self.absolute)
            values = factor * np.asarray(self.table[name], dtype=float)
            finite = np.isfinite(values)
            chosen = values[done & finite]
            lo, hi = (float(chosen.min()), float(chosen.max())) if chosen.size else (0.0, 1.0)
            edges = np.linspace(lo, hi if hi > lo else lo + 1.0, int(bins) + 1)
            for k, (text, mask) in enumerate(groups):
                picked = values[mask & finite]
                ax.hist(
                    picked,
                    bins=edges,
                    histtype="step",
                    lw=1.6,
                    color=f"C{k % 10}",
                    label=f"{text} (n = {picked.size})",
                )
            ax.set_xlabel(label)
            ax.set_ylabel("samples")
            ax.grid(True, alpha=0.3)
        axes[0].legend(fontsize="small")
        fig.suptitle("Completed samples" + ("" if by is None else f", by {by}"), fontsize="medium")
        return fig


def _figure(ax: Axes | None, figsize: tuple[float, float] = (6.5, 4.5)) -> tuple[Figure, Axes]:
    if ax is not None:
        return ax.figure, ax  # type: ignore[return-value]
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.subplots()


def _edges(centres: NDArray[np.float64]) -> NDArray[np.float64]:
    if centres.size == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    mid = 0.5 * (centres[:-1] + centres[1:])
    return np.concatenate(
        [[centres[0] - (mid[0] - centres[0])], mid, [centres[-1] + (centres[-1] - mid[-1])]]
    )


def _chunks(n: int, size: int) -> list[tuple[int, int]]:
    return [(a, min(a + size, n)) for a in range(0, n, size)]


def run(
    study: Mapping[str, Any] | str | os.PathLike[str] | None = None,
    n: int | None = None,
    rng: Any = None,
    *,
    threads: int | None = None,
    executor: Any = None,
    chunk_size: int | None = None,
    progress: bool | None = None,
    histories: Iterable[int] = (),
    decimate: int = 10,
    root_seed: int | None = None,
) -> MonteCarloResult:
    """Runs ``n`` samples of ``study`` (a dict, a study file, or None for
    :func:`default_study`).

    - ``rng``: seed (Scientific Python SPEC 7; see the module docstring); the root seed drawn is
      ``result.root_seed``;
    - ``root_seed``: the root seed itself instead of ``rng`` (an integer
      0 ≤ root_seed < 2**64, as in ``result.root_seed`` or a table's
      :meth:`~MonteCarloResult.metadata`): the same samples again;
    - ``threads``: threads of the core's pool per chunk (default: all cores
      in this process; on an executor, the worker's cores shared among the
      chunks it runs at once — one each for a ``concurrent.futures`` pool, the
      cores over ``nthreads`` on a Dask worker);
    - ``executor``: None (this process), a ``concurrent.futures.Executor`` or a
      Dask ``distributed.Client``; chunks travel as plain data (the study dict
      and an index range) and come back as NumPy columns. To use an existing
      cluster, connect a client to its scheduler, e.g.
      ``run(study, n, rng, executor=distributed.Client("tcp://scheduler:8786"))``;
      every worker needs the same bikerider version installed. Chunks lost with a
      worker are rerun elsewhere, with the same numbers;
    - ``chunk_size``: samples per chunk (default min(1000, max(16, n/100)));
      progress and Ctrl-C act between chunks;
    - ``progress``: a tqdm bar on stderr (needs tqdm, the ``montecarlo``
      extra): None (default) when stderr is a terminal, True wherever stderr
      goes (Jupyter, a log file), False never;
    - ``histories``: at most 1000 sample indices whose histories (time, lateral deviation,
      roll, applied torque, X, Y) are kept, every ``decimate``-th plant step.

    Ctrl-C stops after the running chunk(s) and returns the finished samples,
    with ``complete`` False.
    """
    if study is None:
        study = default_study()
    elif isinstance(study, (str, os.PathLike)):
        study = load_study(study)
    elif not isinstance(study, Mapping):
        raise TypeError(f"study = {study!r}: must be a mapping, a study file or None")
    study = dict(study)
    info = _core.montecarlo_check(study)
    if n is None:
        n = study.get("n", DEFAULT_N)
    n = _check_n(n)
    if threads is not None:
        threads = integer("threads", threads, 1, MAX_THREADS)
    if chunk_size is None:
        chunk_size = min(MAX_CHUNK, max(16, math.ceil(n / 100)))
    chunk_size = integer("chunk_size", chunk_size, 1, int(_core.MONTECARLO_MAX_BATCH))
    decimate = integer("decimate", decimate, 1, 2**63 - 1)
    if isinstance(histories, (str, bytes)) or not isinstance(histories, Iterable):
        raise TypeError(f"histories = {histories!r:.80}: must be sample indices")
    # Read no more than the bound (histories=range(10**12) must not loop for ever).
    limit = int(_core.MONTECARLO_MAX_HISTORIES)
    given = list(itertools.islice(histories, limit + 1))
    if len(given) > limit:
        raise ValueError(f"histories: more than {limit} samples; at most {limit} keep histories")
    wanted = sorted({integer("histories", i, 0, n - 1) for i in given})
    if root_seed is None:
        seed = _draw_root_seed(rng)
    else:
        if rng is not None:
            raise ValueError("give rng or root_seed, not both")
        seed = integer("root_seed", root_seed, 0, 2**64 - 1)
    chunks = _chunks(n, int(chunk_size))
    started = time.perf_counter()
    bar = _progress_bar(n, progress)
    results: dict[int, dict[str, Any]] = {}
    interrupted = False

    def hist_for(a: int, b: int) -> list[int]:
        return [i for i in wanted if a <= i < b]

    def finished(a: int, b: int, data: dict[str, Any]) -> bool:
        """Keeps a chunk; False once Ctrl-C was pressed."""
        results[a] = data
        if bar is not None:
            bar.update(b - a)
        return not stop.is_set()

    stop = threading.Event()
    try:
        with _ctrl_c_sets(stop):
            if executor is None:
                for a, b in chunks:
                    data = _run_chunk(study, seed, a, b, threads, hist_for(a, b), int(decimate))
                    if not finished(a, b, data):
                        interrupted = True
                        break
            else:
                interrupted = _run_on_executor(
                    executor, study, seed, chunks, threads, hist_for, int(decimate), finished
                )
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if bar is not None:
            bar.close()
    elapsed = time.perf_counter() - started
    return _assemble(study, info, n, seed, chunks, results, elapsed, interrupted)


@contextlib.contextmanager
def _ctrl_c_sets(stop: threading.Event) -> Iterator[None]:
    """While running, Ctrl-C (SIGINT) sets ``stop`` instead of raising, so the
    run stops between chunks and keeps the chunk in flight: a
    KeyboardInterrupt raised at an arbitrary point could land in a finaliser,
    where Python ignores it. Only from the main thread and when SIGINT has
    Python's default handler; otherwise KeyboardInterrupt is caught as usual."""
    if (
        threading.current_thread() is not threading.main_thread()
        or signal.getsignal(signal.SIGINT) is not signal.default_int_handler
    ):
        yield
        return
    previous = signal.signal(signal.SIGINT, lambda *_: stop.set())
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _run_on_executor(
    executor: Any,
    study: dict[str, Any],
    seed: int,
    chunks: list[tuple[int, int]],
    threads: int | None,
    hist_for: Callable[[int, int], list[int]],
    decimate: int,
    finished: Callable[[int, int, dict[str, Any]], bool],
) -> bool:
    """Submits every chunk; returns True when interrupted."""
    if _is_dask_client(executor):
        from distributed import as_completed as dask_completed

        futures = {
            executor.submit(
                _worker_chunk, study, seed, a, b, threads, hist_for(a, b), decimate, pure=False
            ): (a, b)
            for a, b in chunks
        }
        try:
            for future in dask_completed(list(futures)):  # type: ignore[no-untyped-call]
                a, b = futures[future]
                if not finished(a, b, future.result()):
                    executor.cancel(list(futures))
                    return True
        except KeyboardInterrupt:
            executor.cancel(list(futures))
            return True
        return False
    if not hasattr(executor, "submit"):
        raise TypeError(
            f"executor = {executor!r}: must be a concurrent.futures.Executor or a "
            "distributed.Client"
        )
    from concurrent.futures import as_completed

    pending = {
        executor.submit(_worker_chunk, study, seed, a, b, threads, hist_for(a, b), decimate): (a, b)
        for a, b in chunks
    }
    try:
        for future in as_completed(pending):
            a, b = pending[future]
            if not finished(a, b, future.result()):
                for other in pending:
                    other.cancel()
                return True
    except KeyboardInterrupt:
        for future in pending:
            future.cancel()
        return True
    return False


def _assemble(
    study: dict[str, Any],
    info: dict[str, Any],
    n: int,
    seed: int,
    chunks: list[tuple[int, int]],
    results: dict[int, dict[str, Any]],
    elapsed: float,
    interrupted: bool,
) -> MonteCarloResult:
    columns = ["index", "status", *METRICS, *info["columns"], "noise_seed"]
    parts = [results[a] for a, _ in chunks if a in results]
    missing = [(a, b) for a, b in chunks if a not in results]
    table: dict[str, NDArray[Any]] = {}
    for name in columns:
        if parts:
            table[name] = np.concatenate([p[name] for p in parts])
        else:
            table[name] = np.zeros(0, dtype=np.uint8 if name == "status" else float)
    codes = table["status"].astype(np.intp)
    table["status"] = np.asarray(STATUSES)[codes] if codes.size else np.zeros(0, dtype="<U9")
    # A lost path is a failed run like a fall (docs/metrics.rst).
    table["fell"] = np.isin(table["status"], ("fell", "diverged", "lost_path", "contact_lost"))
    reasons: dict[int, str] = {}
    histories: dict[int, dict[str, NDArray[np.float64]]] = {}
    for p in parts:
        reasons.update({int(i): str(r) for i, r in p["invalid_reasons"]})
        histories.update({int(i): h for i, h in p["histories"].items()})
    order = ["index", "status", "fell", *METRICS, *info["columns"], "noise_seed"]
    return MonteCarloResult(
        study=study,
        n=n,
        root_seed=seed,
        table={k: table[k] for k in order},
        varying=list(info["varying"]),
        absolute=list(info["absolute"]),
        grid=[(name, list(values)) for name, values in info["grid"]],
        invalid_reasons=reasons,
        histories=histories,
        elapsed=elapsed,
        complete=not interrupted and not missing,
        missing=missing,
    )
