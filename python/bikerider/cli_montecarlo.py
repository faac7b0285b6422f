"""``bikerider montecarlo``: a Monte Carlo rider study from the command line.

Hook into the main parser with :func:`add_montecarlo_parser`. Without
``--study`` it runs :func:`bikerider.montecarlo.default_study`. ``--json``
prints strict JSON (non-finite numbers as null) with ``n``, ``fell_fraction``
(estimate, low, high of the 95 % Wilson interval, falls, samples),
``quantiles`` (5 %, 50 %, 95 %) of each metric over the completed samples,
``invalid_draws``, ``statuses``, ``samples_per_second``, ``root_seed``,
``complete`` and the study.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from . import montecarlo

__all__ = ["add_montecarlo_parser", "strict_json"]


def _count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid integer '{text}'") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"'{text}' must be a positive integer")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid seed '{text}'") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"seed '{text}' must be non-negative")
    return value


def add_montecarlo_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Adds ``montecarlo`` to ``subparsers``."""
    mc = subparsers.add_parser("montecarlo", help="Monte Carlo rider study")
    mc.add_argument(
        "--study", metavar="FILE", help="study file (.yaml, .toml, .json); default study if absent"
    )
    mc.add_argument(
        "--n", type=_count, default=None, help=f"samples (default: the study's, else {1000})"
    )
    mc.add_argument("--seed", type=_seed, default=0, help="root of all seeds (default: 0)")
    mc.add_argument(
        "--plant", choices=("whipple", "extended", "detailed"), help="override the study's plant"
    )
    mc.add_argument("--threads", type=_count, help="threads (default: all cores)")
    mc.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    mc.add_argument("--plot", metavar="FILE", help="write histograms of the metrics to FILE")
    mc.add_argument(
        "--out", metavar="FILE", help="write the table to FILE (.parquet, .csv or .npz)"
    )
    mc.set_defaults(run=_run)
    return mc


def strict_json(value: Any) -> Any:
    """``value`` with NumPy types made plain and non-finite floats as None."""
    if isinstance(value, dict):
        return {str(k): strict_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict_json(v) for v in value]
    if isinstance(value, np.ndarray):
        return [strict_json(v) for v in value.tolist()]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def _write_table(path: str, result: montecarlo.MonteCarloResult) -> None:
    suffix = Path(path).suffix.lower()
    table = result.table
    if suffix == ".npz":
        np.savez(path, **dict(table))  # type: ignore[arg-type]
    elif suffix == ".csv":
        with open(path, "w", newline="", encoding="utf-8") as handle:
            writer = csv.writer(handle)
            writer.writerow(list(table))
            writer.writerows(zip(*(column.tolist() for column in table.values()), strict=True))
    elif suffix == ".parquet":
        try:
            frame = result.to_pandas()
            frame.to_parquet(path)
        except ImportError as error:
            raise ValueError(f"--out {path}: parquet needs pandas and pyarrow ({error})") from None
    else:
        raise ValueError(f"--out {path}: unknown format '{suffix}' (use .parquet, .csv or .npz)")


def _save_plot(path: str, result: montecarlo.MonteCarloResult) -> None:
    from .plotting import headless_pyplot

    headless_pyplot()  # checks that matplotlib is there; the figure needs no pyplot
    fig = result.plot_histograms()
    fig.savefig(path, dpi=130)


def _run(args: argparse.Namespace) -> None:
    study = montecarlo.load_study(args.study) if args.study else montecarlo.default_study()
    if args.plant:
        study["plant"] = args.plant
    result = montecarlo.run(study, n=args.n, rng=args.seed, threads=args.threads)
    if args.out:
        _write_table(args.out, result)
    if args.plot:
        _save_plot(args.plot, result)
    summary = result.summary()
    if args.json:
        summary["study"] = study
        print(json.dumps(strict_json(summary), allow_nan=False))
        return
    f = summary["fell_fraction"]
    print(
        f"Monte Carlo study: {result.n} samples ({summary['finished']} finished), "
        f"root seed {result.root_seed}, {summary['samples_per_second']:.1f} samples/s"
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
    if not result.complete:
        print("  interrupted: the table holds the finished samples only")
    if args.out:
        print(f"table written to {args.out}")
    if args.plot:
        print(f"plot written to {args.plot}")
