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

- ``manoeuvre``: ``curve_entry`` (default), ``lane_change``, ``s_bend`` or
  ``straight_with_impulse``, or ``{"kind": ..., <parameter>: <distribution>}``
  with the parameters of the functions of :mod:`bikerider.paths` (``radius``,
  ``direction`` = ``left``/``right``, ``offset`` (the lane-change width), ...);
- ``plant``: ``whipple`` (default), ``extended`` or ``detailed``;
- ``speed`` [m/s]: a distribution (default 4);
- ``rider``: any numeric rider property (``perception_delay``,
  ``neuromuscular_frequency``, ``preview_time``, ``sensory_noise``,
  ``motor_noise``, ``torque_limit``, the Bryson scales...) as a distribution,
  and fixed settings (``prediction``, ``neuromuscular_model``, ``inputs``,
  ``sample_time``, ``state_scales``);
- ``bicycle``, ``torso``, ``tyres``: *relative* perturbations (value = nominal
  × (1 + draw)) of named parameters; ``bicycle.mass`` scales every mass and
  moment of inertia of the bicycle together; tyres take ``rear.<name>``,
  ``front.<name>`` or ``<name>`` for both. A torso on the Whipple plant, or tyres
  on a plant without slipping tyres, is an error;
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

Invalid draws (parameters out of their domain, a mass matrix that is singular,
a plant the eigenvalue solver rejects, a rider that cannot be designed) are
samples with status ``invalid`` and a reason, counted in ``invalid_draws``.
"""

from __future__ import annotations

import contextlib
import json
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

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "METRICS",
    "STATUSES",
    "MonteCarloResult",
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


def default_study() -> dict[str, Any]:
    """The default study (defined in the core): a curve entry at 4 m/s on the
    Whipple plant, perception delay uniform on 0.05–0.4 s, neuromuscular
    frequency uniform on 15–40 rad/s, bicycle masses and inertias perturbed
    uniformly by ±10 %."""
    return _core.montecarlo_default_study()


def load_study(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Reads a study from a JSON, YAML or TOML file and checks it (unknown keys
    and bad distributions raise ValueError naming them)."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in (".json", ".yaml", ".yml", ".toml"):
        raise ValueError(
            f"study file '{p}' has unknown format '{p.suffix}' (use .json, .yaml or .toml)"
        )
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as error:
        raise ValueError(f"cannot read study file '{p}': {error.strerror}") from None
    try:
        if suffix == ".json":
            data = json.loads(text)
        elif suffix in (".yaml", ".yml"):
            from .parameters import _yaml

            data = _yaml().safe_load(text)
        elif suffix == ".toml":
            try:
                import tomllib
            except ImportError:  # Python 3.10
                import tomli as tomllib
            data = tomllib.loads(text)
    except ValueError as error:
        raise ValueError(f"bad study file '{p}': {' '.join(str(error).split())}") from None
    except Exception as error:  # YAML errors do not derive from ValueError
        raise ValueError(f"bad study file '{p}': {' '.join(str(error).split())}") from None
    if not isinstance(data, dict):
        raise ValueError(f"bad study file '{p}': the top level must be a mapping")
    try:
        _core.montecarlo_check(data)
    except ValueError as error:
        raise ValueError(f"study file '{p}': {error}") from None
    return data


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


def wilson_interval(
    successes: int | NDArray[np.int64], trials: int | NDArray[np.int64], confidence: float = 0.95
) -> tuple[Any, Any, Any]:
    """Estimate k/n and the Wilson score interval (Wilson 1927) of a binomial
    proportion at ``confidence``; NaN where n = 0."""
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence}: must lie in (0, 1)")
    from statistics import NormalDist

    z = NormalDist().inv_cdf(0.5 + 0.5 * confidence)
    k = np.asarray(successes, dtype=float)
    n = np.asarray(trials, dtype=float)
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


def _check_n(n: Any) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise TypeError(f"n = {n!r}: must be an integer")
    n = int(n)
    limit = int(_core.MONTECARLO_MAX_SAMPLES)
    if not 1 <= n <= limit:
        raise ValueError(f"n = {n}: must be an integer from 1 to {limit}")
    return n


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


def _is_dask_client(executor: Any) -> bool:
    return type(executor).__module__.split(".")[0] == "distributed" and hasattr(executor, "gather")


def _progress_bar(total: int, enabled: bool) -> Any:
    if not (enabled and sys.stderr is not None and sys.stderr.isatty()):
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None
    return tqdm(total=total, unit="sample", desc="montecarlo", file=sys.stderr)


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

    def to_pandas(self) -> Any:
        """The table as a pandas DataFrame (needs pandas)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("to_pandas needs pandas: pip install pandas") from None
        return pd.DataFrame(self.table)

    def frame(self) -> Any:
        """A pandas DataFrame if pandas is installed, else the dict of arrays."""
        try:
            return self.to_pandas()
        except ImportError:
            return self.table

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
        if bins is None or isinstance(bins, (int, np.integer)):
            count = 10 if bins is None else int(bins)
            if count < 1:
                raise ValueError(f"bins = {bins}: must be at least 1")
            lo, hi = float(finite.min()), float(finite.max())
            edges = np.linspace(lo, hi if hi > lo else lo + 1.0, count + 1)
        else:
            edges = np.asarray(bins, dtype=float)
            if edges.ndim != 1 or edges.size < 2 or np.any(np.diff(edges) <= 0):
                raise ValueError(f"bins = {bins!r}: edges must increase")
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

    # Plots: matplotlib Figure objects, never pyplot.
    def plot_fall_probability(self, by: str, bins: Any = None, ax: Axes | None = None) -> Figure:
        """Fall probability with its Wilson interval against drawn input ``by``."""
        fig, ax = _figure(ax)
        f = self.fell_fraction(by, bins)
        ax.plot(f["by"], f["estimate"], "o-", label="fall probability")
        ax.fill_between(f["by"], f["low"], f["high"], alpha=0.3, label="95 % interval")
        ax.set_xlabel(by)
        ax.set_ylabel("fall probability")
        ax.set_ylim(-0.02, 1.02)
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
        for j, level in enumerate(r["q"]):
            ax.plot(r["by"], r["values"][:, j], "o-", label=f"{100 * level:g} %")
        ax.set_xlabel(by)
        ax.set_ylabel(metric)
        ax.legend()
        return fig

    def plot_heatmap(
        self,
        x: str,
        y: str,
        bins: Any = None,
        ax: Axes | None = None,
    ) -> Figure:
        """Heat map of the fall probability over two drawn inputs (e.g.
        ``rider.perception_delay`` × ``speed``: a tolerable-delay map). Grid
        inputs use their values; others ``bins`` bins (default 10)."""
        fig, ax = _figure(ax)
        xs, gx = self._groups(x, bins)
        ys, gy = self._groups(y, bins)
        valid = self.valid() & (gx >= 0) & (gy >= 0)
        cell = gy[valid] * xs.size + gx[valid]
        n = np.bincount(cell, minlength=xs.size * ys.size).reshape(ys.size, xs.size)
        falls = np.bincount(
            cell, weights=self.table["fell"][valid], minlength=xs.size * ys.size
        ).reshape(ys.size, xs.size)
        with np.errstate(invalid="ignore", divide="ignore"):
            p = np.where(n > 0, falls / n, np.nan)
        mesh = ax.pcolormesh(_edges(xs), _edges(ys), p, vmin=0.0, vmax=1.0, cmap="viridis")
        fig.colorbar(mesh, ax=ax, label="fall probability")
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        return fig

    def plot_histograms(
        self, metrics: Iterable[str] | None = None, bins: int = 30, fig: Figure | None = None
    ) -> Figure:
        """Histograms of ``metrics`` (default: lateral deviation, peak steer
        torque, peak roll) over the completed samples."""
        names = list(metrics or ("max_lateral_deviation", "peak_steer_torque", "peak_roll"))
        for name in names:
            if name not in METRICS:
                raise ValueError(f"metric = '{name}': unknown (metrics: {', '.join(METRICS)})")
        if fig is None:
            from matplotlib.figure import Figure

            fig = Figure(figsize=(4.0 * len(names), 3.5))
        axes = fig.subplots(1, len(names), squeeze=False)[0]
        done = self.table["status"] == "completed"
        for ax, name in zip(axes, names, strict=True):
            values = np.asarray(self.table[name], dtype=float)[done]
            ax.hist(values[np.isfinite(values)], bins=bins)
            ax.set_xlabel(name)
            ax.set_ylabel("samples")
        fig.tight_layout()
        return fig


def _figure(ax: Axes | None) -> tuple[Figure, Axes]:
    if ax is not None:
        return ax.figure, ax  # type: ignore[return-value]
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.0, 4.0))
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
    progress: bool = True,
    histories: Iterable[int] = (),
    decimate: int = 10,
) -> MonteCarloResult:
    """Runs ``n`` samples of ``study`` (a dict, a study file, or None for
    :func:`default_study`).

    - ``rng``: seed (Scientific Python SPEC 7; see the module docstring); the root seed drawn is
      ``result.root_seed``;
    - ``threads``: threads of the core's pool per chunk (default: all cores);
    - ``executor``: None (this process), a ``concurrent.futures.Executor`` or a
      Dask ``distributed.Client``; chunks travel as plain data (the study dict
      and an index range) and come back as NumPy columns. To use an existing
      cluster, connect a client to its scheduler, e.g.
      ``run(study, n, rng, executor=distributed.Client("tcp://scheduler:8786"))``;
      every worker needs the same bikerider version installed. Chunks lost with a
      worker are rerun elsewhere, with the same numbers;
    - ``chunk_size``: samples per chunk (default min(1000, max(16, n/100)));
      progress and Ctrl-C act between chunks;
    - ``progress``: a tqdm bar (when tqdm is installed and stderr is a terminal);
    - ``histories``: sample indices whose histories (time, lateral deviation,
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
    if threads is not None and (
        isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1
    ):
        raise ValueError(f"threads = {threads!r}: must be a positive integer")
    if chunk_size is None:
        chunk_size = min(MAX_CHUNK, max(16, math.ceil(n / 100)))
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)):
        raise TypeError(f"chunk_size = {chunk_size!r}: must be an integer")
    if not 1 <= chunk_size <= int(_core.MONTECARLO_MAX_BATCH):
        raise ValueError(
            f"chunk_size = {chunk_size}: must be from 1 to {int(_core.MONTECARLO_MAX_BATCH)}"
        )
    if isinstance(decimate, bool) or not isinstance(decimate, (int, np.integer)) or decimate < 1:
        raise ValueError(f"decimate = {decimate!r}: must be a positive integer")
    wanted = sorted({int(i) for i in histories})
    if any(not 0 <= i < n for i in wanted):
        raise ValueError(f"histories = {wanted}: indices must lie in 0..{n - 1}")
    seed = root_seed(rng)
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
                _run_chunk, study, seed, a, b, threads, hist_for(a, b), decimate, pure=False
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
        executor.submit(_run_chunk, study, seed, a, b, threads, hist_for(a, b), decimate): (a, b)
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
    table["fell"] = np.isin(table["status"], ("fell", "diverged", "lost_path"))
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
        grid=[(name, list(values)) for name, values in info["grid"]],
        invalid_reasons=reasons,
        histories=histories,
        elapsed=elapsed,
        complete=not interrupted and not missing,
        missing=missing,
    )
