"""The ``bikerider`` command line.

Every subcommand prints a readable summary, or JSON on stdout with ``--json``;
``--plot FILE`` writes a figure. Bad input ends the program with one line on
stderr naming the bad value and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

import numpy as np

from .cli_montecarlo import add_montecarlo_parser
from .cli_simulate import add_simulate_parser
from .models import MODELS as MODEL_CLASSES
from .models import load_model

__all__ = ["main", "parse_speeds"]

MODELS = tuple(MODEL_CLASSES)

#: Most speeds one sweep may ask for.
MAX_SPEEDS = 1_000_000


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, like every other error here."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"bikerider: error: {message}\n")


def parse_speeds(text: str) -> np.ndarray:
    """``START:STOP:N`` → N evenly spaced speeds from START to STOP [m/s]."""
    parts = text.split(":")
    bad = f"invalid speeds '{text}': expected START:STOP:N, e.g. 0:10:11"
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(bad)
    try:
        start, stop = float(parts[0]), float(parts[1])
        count = int(parts[2])
    except ValueError:
        raise argparse.ArgumentTypeError(bad) from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise argparse.ArgumentTypeError(f"invalid speeds '{text}': START and STOP must be finite")
    if not 1 <= count <= MAX_SPEEDS:
        raise argparse.ArgumentTypeError(
            f"invalid speeds '{text}': N must be an integer from 1 to {MAX_SPEEDS}"
        )
    return np.linspace(start, stop, count)


def _add_model_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--model", choices=sorted(MODELS), default="whipple", help="model (default: whipple)"
    )
    parser.add_argument(
        "--parameters",
        metavar="FILE",
        help="parameter file (JSON, YAML, TOML or BicycleParameters *Benchmark.txt); "
        "default: the benchmark bicycle",
    )
    parser.add_argument("--json", action="store_true", help="print JSON on stdout")


def _add_speeds_option(parser: argparse.ArgumentParser, default: str) -> None:
    parser.add_argument(
        "--speeds",
        type=parse_speeds,
        default=parse_speeds(default),
        metavar="START:STOP:N",
        help=f"speeds [m/s] (default: {default})",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="bikerider",
        description="Bicycle-rider dynamics and a human-like rider (Edelmann et al. 2015).",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    eig = sub.add_parser("eig", help="eigenvalues vs speed")
    _add_model_options(eig)
    _add_speeds_option(eig, "0:10:101")
    eig.add_argument("--plot", metavar="FILE", help="write the eigenvalue plot to FILE")
    eig.add_argument(
        "--compare",
        action="store_true",
        help="plot all three models on shared axes (as the paper's Fig. 2)",
    )
    eig.set_defaults(run=_run_eig)

    speeds = sub.add_parser("speeds", help="weave and capsize speeds, stable speed range")
    _add_model_options(speeds)
    speeds.add_argument(
        "--max-speed", type=float, default=20.0, help="top of the search [m/s] (default: 20)"
    )
    speeds.set_defaults(run=_run_speeds)

    tf = sub.add_parser("tf", help="transfer function: poles, zeros, gain")
    _add_model_options(tf)
    tf.add_argument("--input", required=True, help="input name, e.g. steer_torque")
    tf.add_argument("--output", required=True, help="output name, e.g. roll, heading")
    tf.add_argument("--speed", type=float, required=True, help="forward speed [m/s]")
    tf.add_argument("--plot", metavar="FILE", help="write the Bode plot to FILE")
    tf.set_defaults(run=_run_tf)

    ctrb = sub.add_parser("controllability", help="modal controllability vs speed")
    _add_model_options(ctrb)
    _add_speeds_option(ctrb, "0.5:10:20")
    ctrb.add_argument("--horizon", type=float, default=1.0, help="Gramian horizon [s] (default: 1)")
    ctrb.add_argument("--plot", metavar="FILE", help="write the angle plot to FILE")
    ctrb.set_defaults(run=_run_controllability)

    report = sub.add_parser("report", help="analysis report: figures and a Markdown summary")
    report.add_argument(
        "--model", choices=sorted(MODELS), default="whipple", help="model (default: whipple)"
    )
    report.add_argument("--parameters", metavar="FILE", help="parameter file")
    report.add_argument("--out", required=True, metavar="DIR", help="output folder")
    report.set_defaults(run=_run_report)

    add_simulate_parser(sub)
    add_montecarlo_parser(sub)
    return parser


def _pair(z: complex) -> list[float]:
    return [float(z.real), float(z.imag)]


def _run_eig(args: argparse.Namespace) -> None:
    model = load_model(args.model, args.parameters)
    speeds: np.ndarray = args.speeds
    values = model.eigenvalues(speeds)
    if args.plot and args.compare:
        from .plotting import plot_eigenvalue_comparison

        others = [load_model(name) for name in MODELS if name != args.model]
        _save_plot(
            args.plot,
            lambda fig: plot_eigenvalue_comparison([model, *others], speeds, ax=fig.subplots()),
        )
    elif args.plot:
        _save_plot(args.plot, lambda fig: model.plot_eigenvalues(speeds, ax=fig.subplots()))
    if args.json:
        out = {
            "model": model.name,
            "speeds": [float(v) for v in speeds],
            "eigenvalues": [[_pair(z) for z in row] for row in values],
            "modes": model.mode_names(speeds),
        }
        print(json.dumps(out))
        return
    print(f"eigenvalues of the {model.name} model [1/s]")
    for v, row in zip(speeds, values, strict=True):
        cells = "  ".join(f"{z.real:+10.5f}{z.imag:+10.5f}j" for z in row)
        print(f"v = {v:7.3f} m/s  {cells}")
    if args.plot:
        print(f"plot written to {args.plot}")


def _run_speeds(args: argparse.Namespace) -> None:
    model = load_model(args.model, args.parameters)
    found = model.critical_speeds(max_speed=args.max_speed)
    if args.json:
        out: dict[str, Any] = {
            "model": model.name,
            "weave_speed": found.weave,
            "capsize_speed": found.capsize,
            "stable_speed_ranges": [[r.start, r.stop] for r in found.stable_ranges],
            "merge_speeds": [m.speed for m in found.merges if m.forms_pair],
        }
        print(json.dumps(out))
        return

    def show(speed: float | None) -> str:
        return "none found" if speed is None else f"{speed:.10f} m/s"

    print(f"{model.name} model")
    print(f"  weave speed:   {show(found.weave)}")
    print(f"  capsize speed: {show(found.capsize)}")
    for r in found.stable_ranges:
        stop = f"{r.stop:.6f}" if r.stop is not None else f">= {args.max_speed:g}"
        print(f"  stable from {r.start:.6f} to {stop} m/s")


def _run_tf(args: argparse.Namespace) -> None:
    from .analysis import transfer_function

    model = load_model(args.model, args.parameters)
    tf = transfer_function(model, args.input, args.output, args.speed)
    if args.plot:
        from .plotting import plot_bode

        _save_plot(
            args.plot,
            lambda fig: plot_bode(
                model, args.input, args.output, [args.speed], axes=fig.subplots(2, 1, sharex=True)
            ),
            figsize=(8.0, 6.0),
        )
    if args.json:
        out = {
            "model": model.name,
            "input": args.input,
            "output": args.output,
            "speed": args.speed,
            "poles": [_pair(z) for z in tf.poles],
            "zeros": [_pair(z) for z in tf.zeros],
            "gain": tf.gain,
            "relative_degree": tf.relative_degree,
            "rhp_zeros": [_pair(z) for z in tf.rhp_zeros],
            "rhp_poles": [_pair(z) for z in tf.rhp_poles],
            "minimum_phase": tf.minimum_phase,
        }
        print(json.dumps(out))
        return

    def show(values: np.ndarray) -> str:
        return ", ".join(f"{z.real:+.6g}{z.imag:+.6g}j" for z in values) or "none"

    print(f"{args.input} -> {args.output} of the {model.name} model at {args.speed:g} m/s")
    print(f"  gain: {tf.gain:.6g} (relative degree {tf.relative_degree})")
    print(f"  poles: {show(tf.poles)}")
    print(f"  zeros: {show(tf.zeros)}")
    print(f"  minimum phase: {'yes' if tf.minimum_phase else 'no'}")


def _run_controllability(args: argparse.Namespace) -> None:
    from .analysis import controllability

    model = load_model(args.model, args.parameters)
    result = controllability(model, args.speeds, horizon=args.horizon)
    if args.plot:
        from .plotting import plot_controllability

        _save_plot(
            args.plot,
            lambda fig: plot_controllability(
                result, axes=fig.subplots(1, len(result.inputs), sharey=True)
            ),
            figsize=(4.5 * len(result.inputs), 4.5),
        )
    if args.json:
        print(json.dumps(result.to_json()))
        return
    print(f"modal controllability of the {model.name} model: angle [deg] per input")
    print("  speed  mode          " + "  ".join(f"{n:>14}" for n in result.inputs))
    for k, v in enumerate(result.speeds):
        for i, name in enumerate(result.mode_names[k]):
            if result.eigenvalues[k, i].imag < 0:
                continue
            cells = "  ".join(f"{a:14.2f}" for a in result.angles_deg[k, i])
            print(f"  {v:5.2f}  {name:<12}  {cells}")


def _run_report(args: argparse.Namespace) -> None:
    from .report import write_report

    model = load_model(args.model, args.parameters)
    path = write_report(model, args.out)
    print(f"report written to {path}")


def _save_plot(
    path: str, draw: Callable[[Any], Any], figsize: tuple[float, float] = (8.0, 5.0)
) -> None:
    """Draws on a new figure (``draw`` receives it) and writes it to ``path``."""
    from .plotting import headless_pyplot

    plt = headless_pyplot()
    fig = plt.figure(figsize=figsize)
    try:
        draw(fig)
        fig.tight_layout()
        fig.savefig(path, dpi=130)
    finally:
        plt.close(fig)


def main(argv: Sequence[str] | None = None) -> int:
    """Runs the command line; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        args.run(args)
    except (ValueError, ArithmeticError, OSError) as error:
        print(f"bikerider: error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
