"""``bikerider montecarlo``: a Monte Carlo rider study from the command line.

Hook into the main parser with :func:`add_montecarlo_parser`. Without
``--study`` it runs :func:`bikerider.montecarlo.default_study`. ``--json``
prints strict JSON (non-finite numbers as null) with ``n``, ``fell_fraction``
(estimate, low, high of the 95 % Wilson interval, falls, samples),
``quantiles`` (5 %, 50 %, 95 %) of each metric over the completed samples,
``invalid_draws``, ``statuses``, ``samples_per_second``, ``root_seed``,
``complete`` and the study.

Every path is checked before the study runs; ``--out`` and ``--plot`` are
written through :func:`bikerider.cli.tools.write_bytes` (a temporary file
renamed at the end), so a failed write leaves no partial file. Ctrl-C ends
the command with exit status 130 and one line on stderr; it writes nothing
unless ``--partial`` asks for the finished samples, which are then marked
incomplete ("n finished of N asked") in the table, the figure and the JSON.
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import io
import json
from typing import Any

import numpy as np

from .. import _core, montecarlo
from ..models import MODELS
from ..nonlinear import NONLINEAR_MODELS, load_nonlinear
from .simulate import plant_name
from .tools import (
    Interrupted,
    dump_json,
    integer_type,
    output_path,
    plot_path,
    require,
    save_figure,
    strict_json,
    write_bytes,
)

__all__ = ["TABLE_FORMATS", "add_montecarlo_parser", "strict_json"]

#: The formats of ``--out``, by suffix.
TABLE_FORMATS = (".parquet", ".csv", ".npz")


def add_montecarlo_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Adds ``montecarlo`` to ``subparsers``."""
    mc = subparsers.add_parser("montecarlo", help="Monte Carlo rider study")
    mc.add_argument(
        "--study", metavar="FILE", help="study file (.yaml, .toml, .json); default study if absent"
    )
    mc.add_argument(
        "--n",
        type=integer_type(1, int(_core.MONTECARLO_MAX_SAMPLES), "sample count"),
        default=None,
        help=f"samples (default: the study's, else {montecarlo.DEFAULT_N})",
    )
    mc.add_argument(
        "--seed",
        type=integer_type(0, 2**64 - 1, "seed"),
        default=0,
        help="root of all seeds (default: 0)",
    )
    mc.add_argument(
        "--plant",
        type=plant_name,
        choices=tuple(_core.MONTECARLO_PLANTS),
        help="override the study's plant",
    )
    mc.add_argument(
        "--threads",
        type=integer_type(1, montecarlo.MAX_THREADS, "thread count"),
        help="threads (default: all cores)",
    )
    mc.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    mc.add_argument(
        "--plot",
        metavar="FILE",
        type=plot_path,
        help="write histograms of the metrics to FILE (format from the suffix, PNG without one)",
    )
    mc.add_argument(
        "--out",
        metavar="FILE",
        type=output_path(TABLE_FORMATS),
        help="write the table to FILE (.parquet, .csv or .npz)",
    )
    mc.add_argument(
        "--heatmap",
        metavar="FILE",
        type=plot_path,
        help="write a heat map of the fall probability to FILE, over the study's first two "
        "varying inputs (perception delay and speed for the default study)",
    )
    mc.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the chunks on the Dask cluster of this scheduler (e.g. "
        "tcp://scheduler:8786; needs bikerider[dask] here and the same bikerider on every "
        "worker); the numbers are those of a local run",
    )
    mc.add_argument(
        "--partial",
        action="store_true",
        help="on Ctrl-C, write the finished samples, marked incomplete, instead of nothing",
    )
    mc.set_defaults(run=_run)
    return mc


def _incomplete(result: montecarlo.MonteCarloResult) -> str | None:
    """'n finished of N asked' for an interrupted run, else None."""
    if result.complete:
        return None
    return f"{len(result.table['index'])} finished of {result.n} asked"


def _check_outputs(args: argparse.Namespace) -> None:
    """What the outputs and the executor need, checked before the study runs."""
    if args.plot:
        require("matplotlib.figure", "--plot")
    if args.heatmap:
        require("matplotlib.figure", "--heatmap")
    if args.scheduler is not None:
        if not args.scheduler.strip():
            raise ValueError("--scheduler: give the scheduler's address, e.g. tcp://host:8786")
        require("distributed", "--scheduler")
    if args.out and args.out.lower().endswith(".parquet"):
        require("pandas", "--out .parquet")
        if not any(importlib.util.find_spec(m) for m in ("pyarrow", "fastparquet")):
            raise ValueError(f"--out {args.out}: parquet needs pyarrow: pip install pyarrow")


def _table_bytes(path: str, result: montecarlo.MonteCarloResult) -> bytes:
    """The table in the format of ``path``'s suffix (one of TABLE_FORMATS)."""
    suffix = path.lower().rsplit(".", 1)[-1]
    table = result.table
    mark = _incomplete(result)
    # What reproduces the table (study, root seed, counts, version) travels with it.
    metadata = json.dumps(strict_json(result.metadata()), allow_nan=False, sort_keys=True)
    if suffix == "npz":
        buffer = io.BytesIO()
        extra = {"metadata": np.array(metadata)}
        if mark is not None:
            extra["incomplete"] = np.array(mark)
        np.savez(buffer, **dict(table), **extra)  # type: ignore[arg-type]
        return buffer.getvalue()
    if suffix == "csv":
        text = io.StringIO(newline="")
        if mark is not None:
            text.write(f"# incomplete: {mark}\n")
        text.write(f"# metadata: {metadata}\n")
        writer = csv.writer(text, lineterminator="\n")
        writer.writerow(list(table))
        writer.writerows(zip(*(column.tolist() for column in table.values()), strict=True))
        return text.getvalue().encode("utf-8")
    frame = result.to_pandas()
    if mark is not None:
        frame.attrs["incomplete"] = mark
    buffer = io.BytesIO()
    frame.to_parquet(buffer)
    return buffer.getvalue()


def _draw_histograms(result: montecarlo.MonteCarloResult) -> Any:
    mark = _incomplete(result)

    def draw(fig: Any) -> None:
        result.plot_histograms(fig=fig)
        if mark is not None:
            fig.suptitle(f"incomplete: {mark}")

    return draw


def _heatmap_axes(result: montecarlo.MonteCarloResult) -> tuple[str, str]:
    """The heat map's axes: the perception delay (else the first varying drawn
    input) across, the first grid quantity (or the next varying input) up."""
    grid = [name for name, _ in result.grid]
    drawn = [name for name in result.varying if name not in grid]
    drawn.sort(key=lambda name: name != "rider.perception_delay")
    across = (drawn or grid)[0] if (drawn or grid) else None
    up = next((name for name in grid + drawn if name != across), None)
    if across is None or up is None:
        raise ValueError(
            "--heatmap: the study varies fewer than two inputs "
            f"(varying: {', '.join(result.varying) or 'none'})"
        )
    return across, up


def _draw_heatmap(result: montecarlo.MonteCarloResult) -> Any:
    x, y = _heatmap_axes(result)
    mark = _incomplete(result)

    def draw(fig: Any) -> None:
        result.plot_heatmap(x, y, ax=fig.add_subplot())
        if mark is not None:
            fig.suptitle(f"incomplete: {mark}")

    return draw


def _write_outputs(args: argparse.Namespace, result: montecarlo.MonteCarloResult) -> None:
    if args.heatmap:
        _heatmap_axes(result)  # refused before anything is written
    if args.out:
        write_bytes(args.out, _table_bytes(args.out, result))
    if args.plot:
        save_figure(args.plot, _draw_histograms(result), figsize=(12.0, 3.5), needed_by="--plot")
    if args.heatmap:
        save_figure(args.heatmap, _draw_heatmap(result), figsize=(8.0, 5.5), needed_by="--heatmap")


def _print_summary(
    args: argparse.Namespace, result: montecarlo.MonteCarloResult, study: dict[str, Any]
) -> None:
    summary = result.summary()
    mark = _incomplete(result)
    if args.json:
        summary["study"] = study
        if mark is not None:
            summary["incomplete"] = mark
        dump_json(summary)
        return
    f = summary["fell_fraction"]
    print(
        f"Monte Carlo study: {result.n} samples ({summary['finished']} finished), "
        f"root seed {result.root_seed}, {summary['samples_per_second']:.1f} samples/s"
    )
    info = montecarlo.check_study(study)
    internal = (
        "the Whipple reduction of each drawn bicycle"
        if info["internal_model"] == "follow"
        else "the Whipple reduction of the nominal bicycle (internal_model: fixed)"
    )
    if info["rider_model"] == "crossover":
        print(
            f"  plant: {_description(info['plant'])}; rider: crossover (Hess, Moore & "
            f"Hubbard 2012), gains designed on each sample's plant; "
            f"{info['integrator']} at {info['dt']:g} s"
        )
    else:
        print(
            f"  plant: {_description(info['plant'])}; rider's internal "
            f"model: {internal}; {info['integrator']} at {info['dt']:g} s"
        )
    print(
        f"  fall probability:  {f['estimate']:.4f} (fell, diverged or lost the path)  "
        f"(95 % Wilson interval {f['low']:.4f} to {f['high']:.4f}; "
        f"{f['falls']} of {f['samples']} valid samples)"
    )
    print(f"  invalid draws:     {summary['invalid_draws']}")
    print("  statuses:          " + ", ".join(f"{k} {v}" for k, v in summary["statuses"].items()))
    print(f"  beyond linear range: {summary['outside_linear_range']} valid samples")
    for metric in ("max_lateral_deviation", "peak_steer_torque", "peak_roll"):
        q = summary["quantiles"][metric]
        print(f"  {metric:22s} 5 %: {q['0.05']:.4g}  median: {q['0.5']:.4g}  95 %: {q['0.95']:.4g}")
    if mark is not None:
        print(f"  incomplete: {mark}")
    if args.out:
        print(f"table written to {args.out}")
    if args.plot:
        print(f"plot written to {args.plot}")
    if args.heatmap:
        print(f"heat map written to {args.heatmap}")


def _run_on_cluster(args: argparse.Namespace, study: dict[str, Any]) -> montecarlo.MonteCarloResult:
    distributed = require("distributed", "--scheduler")
    try:
        client = distributed.Client(args.scheduler, timeout="10s")
    except (OSError, ValueError, TypeError) as error:
        raise ValueError(
            f"--scheduler {args.scheduler!r}: cannot reach a Dask scheduler there "
            f"({type(error).__name__}: {str(error)[:200]})"
        ) from None
    with client:
        return montecarlo.run(study, n=args.n, rng=args.seed, threads=args.threads, executor=client)


def _description(plant: str) -> str:
    """One line on the study's plant."""
    if plant in NONLINEAR_MODELS:
        return load_nonlinear(plant).description
    return MODELS[plant].description


def _run(args: argparse.Namespace) -> None:
    _check_outputs(args)
    study = montecarlo.load_study(args.study) if args.study else montecarlo.default_study()
    if args.plant:
        study["plant"] = args.plant
    if args.scheduler is None:
        result = montecarlo.run(study, n=args.n, rng=args.seed, threads=args.threads)
    else:
        result = _run_on_cluster(args, study)
    mark = _incomplete(result)
    if mark is not None and not args.partial:
        raise Interrupted(f"{mark}; nothing written (--partial keeps the finished samples)")
    _write_outputs(args, result)
    _print_summary(args, result, study)
    if mark is not None:
        raise Interrupted(f"{mark}; the outputs hold the finished samples, marked incomplete")
