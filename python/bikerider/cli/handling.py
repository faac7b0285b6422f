"""``bikerider handling``: the crossover rider of Hess, Moore & Hubbard (2012)
designed at each speed, with its handling-quality metric.

Per speed: the five gains, the metric's peak, its frequency and level, and the
closed loop's stability. A speed whose design fails is reported with its reason
and the other speeds still printed; the command fails (exit status 2) only when
no speed could be designed.
"""

from __future__ import annotations

import argparse
import math
import textwrap
from typing import Any

import numpy as np

from .tools import CommandError, dump_json, plot_path, save_figure

__all__ = ["add_handling_parser"]

PLANTS = ("whipple", "extended", "detailed")
GAINS = ("delta", "roll_rate", "roll", "heading", "lateral")


def add_handling_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Adds ``handling`` to ``subparsers``."""
    from .main import parse_speeds

    parser = subparsers.add_parser(
        "handling",
        help="crossover rider's gains and handling quality vs speed",
        description=textwrap.fill(
            "Design the crossover rider of Hess, Moore & Hubbard (2012) at each speed "
            "(five nested loops by successive loop closure, as HumanControl) and report "
            "its gains, the peak of the handling-quality metric with its frequency and "
            "level (1 below 5, 2 up to 8, 3 above), and whether the closed loop is stable.",
            78,
        ),
        epilog="example:\n  bikerider handling --speeds 2:10:17 --plot hqm.png\n"
        "  bikerider handling --input roll --speeds 5:10:6 --json",
    )
    parser.add_argument(
        "--plant", choices=PLANTS, default="whipple", help="plant model (default: whipple)"
    )
    parser.add_argument(
        "--parameters",
        metavar="FILE",
        help="parameter file (as the other commands); default: the benchmark bicycle",
    )
    parser.add_argument(
        "--speeds",
        type=parse_speeds,
        default=parse_speeds("2:10:17"),
        metavar="START:STOP:N",
        help="N speeds [m/s] from START to STOP (default: 2:10:17)",
    )
    parser.add_argument(
        "--input", choices=("steer", "roll"), default="steer", help="rider's channel (steer)"
    )
    parser.add_argument(
        "--json", action="store_true", help="print strict JSON on stdout (non-finite as null)"
    )
    parser.add_argument(
        "--plot",
        metavar="FILE",
        type=plot_path,
        help="write the metric's peak against speed to FILE (needs bikerider[plot])",
    )
    parser.set_defaults(run=_run_handling)
    return parser


def _one_speed(plant: Any, speed: float, rider: Any) -> dict[str, Any]:
    from ..crossover import crossover_closed_loop, handling_quality

    try:
        hq = handling_quality(plant, speed, rider, frequencies=[1.0])
        stable = crossover_closed_loop(plant, speed, rider).stable
    except ValueError as error:
        return {"speed": speed, "error": str(error)}
    return {
        "speed": speed,
        "gains": hq.gains.as_dict(),
        "peak": hq.peak,
        "peak_frequency": hq.peak_frequency,
        "level": hq.level,
        "stable": stable,
        "error": None,
    }


def _run_handling(args: argparse.Namespace) -> None:
    # Imported here: bikerider.interop imports the command line's tools, and the
    # crossover module imports the analysis, which imports interop.
    from ..crossover import CrossoverRider
    from ..models import load_model

    try:
        plant = load_model(args.plant, args.parameters)
    except (ValueError, OSError) as error:
        raise CommandError(str(error)) from error
    rider = CrossoverRider(input=args.input)
    speeds = [float(v) for v in np.asarray(args.speeds, float)]
    rows = [_one_speed(plant, v, rider) for v in speeds]
    if all(row["error"] is not None for row in rows):
        raise CommandError(f"no speed could be designed: {rows[0]['error']}")
    if args.plot:
        from ..crossover import HandlingVsSpeed
        from ..plotting import plot_handling_vs_speed

        nan = math.nan
        result = HandlingVsSpeed(
            speeds=np.array(speeds),
            peaks=np.array([r.get("peak", nan) for r in rows]),
            peak_frequencies=np.array([r.get("peak_frequency", nan) for r in rows]),
            levels=np.array([r.get("level", 0) for r in rows], dtype=np.int64),
            gains=np.array(
                [[r["gains"][g] for g in GAINS] if "gains" in r else [nan] * 5 for r in rows]
            ),
            errors=[r["error"] for r in rows],
        )
        save_figure(
            args.plot,
            lambda fig: plot_handling_vs_speed(
                result, ax=fig.subplots(), label=f"{plant.name}, {args.input} input"
            ),
        )
    if args.json:
        dump_json({"plant": plant.name, "input": args.input, "speeds": rows})
        return
    print(
        f"crossover rider (Hess, Moore & Hubbard 2012) on the {plant.name} plant, "
        f"{args.input} input"
    )
    header = "".join(f"{g:>11}" for g in GAINS)
    print(f"{'v [m/s]':>8}{header}{'HQM peak':>10}{'at [rad/s]':>11}{'level':>6}{'stable':>7}")
    for row in rows:
        if row["error"] is not None:
            print(f"{row['speed']:8.3f}  design failed: {row['error']}")
            continue
        gains = "".join(f"{row['gains'][g]:11.5g}" for g in GAINS)
        print(
            f"{row['speed']:8.3f}{gains}{row['peak']:10.4f}{row['peak_frequency']:11.4f}"
            f"{row['level']:6d}{'yes' if row['stable'] else 'NO':>7}"
        )
    if args.plot:
        print(f"plot written to {args.plot}")
