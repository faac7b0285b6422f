"""The ``bikerider`` command line.

Every subcommand prints a readable summary, or strict JSON on stdout with
``--json`` (non-finite numbers as ``null``); ``--plot FILE`` writes a figure.
Bad input ends the program with one line on stderr naming the bad value and
exit status 2; Ctrl-C ends it with one line and exit status 130. The shared
plumbing is in :mod:`bikerider.cli.tools`.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
import textwrap
from collections.abc import Sequence
from typing import Any, NoReturn

import numpy as np

from .. import _core
from ..models import MODELS as MODEL_CLASSES
from ..models import load_model
from .handling import add_handling_parser
from .montecarlo import add_montecarlo_parser
from .simulate import add_simulate_parser, plant_name
from .tools import (
    EXIT_INTERRUPTED,
    CommandError,
    dump_json,
    parse_integer,
    parse_real,
    plot_path,
    real_type,
    run,
    save_figure,
)

__all__ = ["build_parser", "main", "parse_speeds"]

MODELS = tuple(MODEL_CLASSES)

#: Most speeds one sweep may ask for.
MAX_SPEEDS = 1_000_000


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, like every other error here,
    and whose help keeps the examples' line breaks."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"bikerider: error: {message}\n")


def parse_speeds(text: str) -> np.ndarray:
    """``START:STOP:N`` → N evenly spaced speeds from START to STOP [m/s]."""
    parts = text.split(":")
    bad = f"invalid speeds '{text[:80]}': expected START:STOP:N, e.g. 0:10:11"
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(bad)
    try:
        start, stop = parse_real(parts[0]), parse_real(parts[1])
        count = parse_integer(parts[2])
    except argparse.ArgumentTypeError as error:
        if "finite" in str(error):
            raise argparse.ArgumentTypeError(
                f"invalid speeds '{text[:80]}': START and STOP must be finite"
            ) from None
        raise argparse.ArgumentTypeError(bad) from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise argparse.ArgumentTypeError(f"invalid speeds '{text}': START and STOP must be finite")
    if not 1 <= count <= MAX_SPEEDS:
        raise argparse.ArgumentTypeError(
            f"invalid speeds '{text}': N must be an integer from 1 to {MAX_SPEEDS}"
        )
    return np.linspace(start, stop, count)


#: A value that starts like a negative number but which argparse would take for
#: an option (``-5:5:3``).
_NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d)")


def _join_negative_values(argv: Sequence[str]) -> list[str]:
    """``--speeds -5:5:3`` → ``--speeds=-5:5:3``: argparse only accepts a value
    that starts with '-' after an option when it is a plain number."""
    out: list[str] = []
    items = list(argv)
    k = 0
    while k < len(items):
        item = items[k]
        if (
            item.startswith("--")
            and "=" not in item
            and k + 1 < len(items)
            and _NEGATIVE_VALUE.match(items[k + 1])
        ):
            out.append(f"{item}={items[k + 1]}")
            k += 2
            continue
        out.append(item)
        k += 1
    return out


def _add_model_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--model",
        type=plant_name,
        choices=sorted(MODELS),
        default="whipple",
        help="model (default: whipple)",
    )
    parser.add_argument(
        "--parameters",
        metavar="FILE",
        help="parameter file (JSON, YAML, TOML or BicycleParameters *Benchmark.txt); "
        "default: the benchmark bicycle",
    )
    parser.add_argument(
        "--json", action="store_true", help="print strict JSON on stdout (non-finite as null)"
    )


def _add_speeds_option(parser: argparse.ArgumentParser, default: str) -> None:
    parser.add_argument(
        "--speeds",
        type=parse_speeds,
        default=parse_speeds(default),
        metavar="START:STOP:N",
        help=f"N speeds [m/s] from START to STOP (default: {default})",
    )


def _add_plot_option(parser: argparse.ArgumentParser, what: str) -> None:
    parser.add_argument(
        "--plot",
        metavar="FILE",
        type=plot_path,
        help=f"write the {what} to FILE (format from the suffix, PNG without one; "
        "needs bikerider[plot])",
    )


def _names_by_model() -> str:
    """The input and output names of every model, for ``tf --help``."""
    lines = []
    for name in MODELS:
        core = load_model(name)._core
        lines.append(f"  {name}:")
        lines.append(f"    inputs:  {', '.join(core.input_names)}")
        lines.append(f"    outputs: {', '.join(core.output_names())}")
    return "\n".join(lines)


def _text(*paragraphs: str) -> str:
    """Paragraphs wrapped to the help's width (the help keeps line breaks)."""
    return "\n\n".join(textwrap.fill(p, 78) for p in paragraphs)


def _example(*lines: str) -> str:
    return "example:\n" + "\n".join(f"  {line}" for line in lines)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``bikerider`` with every subcommand."""
    parser = _Parser(
        prog="bikerider",
        description=_text("Bicycle-rider dynamics and a human-like rider (Edelmann et al. 2015)."),
        epilog=_example("bikerider speeds", "bikerider eig --speeds 0:10:11 --json"),
    )
    parser.add_argument("--version", action="version", version=f"bikerider {_core.__version__}")
    sub = parser.add_subparsers(
        dest="command", required=True, parser_class=_Parser, metavar="COMMAND"
    )

    eig = sub.add_parser(
        "eig",
        help="eigenvalues vs speed",
        description=_text(
            "Eigenvalues [1/s] of the passive model at each speed, sorted by real "
            "then imaginary part, with their mode names (weave, capsize, caster, lean, tyre)."
        ),
        epilog=_example(
            "bikerider eig --speeds 0:10:11 --json",
            "bikerider eig --model extended --plot eig.png --compare",
            "bikerider eig --speeds=-5:5:3   (a negative START)",
        ),
    )
    _add_model_options(eig)
    _add_speeds_option(eig, "0:10:101")
    _add_plot_option(eig, "eigenvalue plot")
    eig.add_argument(
        "--compare",
        action="store_true",
        help="with --plot: plot all three models on shared axes (as the paper's Fig. 2)",
    )
    eig.set_defaults(run=_run_eig)

    speeds = sub.add_parser(
        "speeds",
        help="weave and capsize speeds, stable speed range",
        description=_text(
            "Weave and capsize speeds (where a mode crosses the imaginary axis, "
            "refined to 1e-12 m/s) and the speed ranges in which the passive model is stable."
        ),
        epilog=_example(
            "bikerider speeds",
            "bikerider speeds --parameters bike.yaml --max-speed 30 --json",
        ),
    )
    _add_model_options(speeds)
    speeds.add_argument(
        "--max-speed", type=real_type(), default=20.0, help="top of the search [m/s] (default: 20)"
    )
    speeds.set_defaults(run=_run_speeds)

    tf = sub.add_parser(
        "tf",
        help="transfer function: poles, zeros, gain",
        description=_text(
            "Poles, zeros and high-frequency gain of the transfer function from one "
            "input to one output at one speed; right-half-plane zeros make the response "
            "non-minimum phase."
        )
        + "\n\nvalid names:\n"
        + _names_by_model(),
        epilog=_example(
            "bikerider tf --input steer_torque --output steer --speed 4 --json",
            "bikerider tf --input steer_torque --output heading --speed 4 --plot bode.png",
        ),
    )
    _add_model_options(tf)
    tf.add_argument("--input", required=True, help="input name (listed above)")
    tf.add_argument("--output", required=True, help="output name (listed above)")
    tf.add_argument("--speed", type=real_type(), required=True, help="forward speed [m/s]")
    _add_plot_option(tf, "Bode plot")
    tf.set_defaults(run=_run_tf)

    ctrb = sub.add_parser(
        "controllability",
        help="modal controllability vs speed",
        description=_text(
            "Hamdan-Nayfeh angle [deg] between each mode and each input (0: fully "
            "controllable, 90: not at all), the Kalman rank, and the least input energy to "
            "reach a unit roll angle within the horizon (null in JSON where not computable)."
        ),
        epilog=_example(
            "bikerider controllability --model extended --speeds 1:8:8 --json",
            "bikerider controllability --plot angles.png",
        ),
    )
    _add_model_options(ctrb)
    _add_speeds_option(ctrb, "0.5:10:20")
    ctrb.add_argument(
        "--horizon", type=real_type(), default=1.0, help="Gramian horizon [s] (default: 1)"
    )
    _add_plot_option(ctrb, "angle plot")
    ctrb.set_defaults(run=_run_controllability)

    report = sub.add_parser(
        "report",
        help="analysis report: figures and a Markdown summary",
        description=_text(
            "Writes report.md and its figures (eigenvalues, zeros, Bode plot, "
            "bandwidth limits, controllability) to a folder; needs bikerider[plot]. With "
            "--json, prints the report's numbers as well."
        ),
        epilog=_example(
            "bikerider report --out report/",
            "bikerider report --model extended --out report/ --json",
        ),
    )
    report.add_argument(
        "--model",
        type=plant_name,
        choices=sorted(MODELS),
        default="whipple",
        help="model (default: whipple)",
    )
    report.add_argument("--parameters", metavar="FILE", help="parameter file")
    report.add_argument("--out", required=True, metavar="DIR", help="output folder")
    report.add_argument(
        "--json", action="store_true", help="print the report's numbers as strict JSON on stdout"
    )
    report.set_defaults(run=_run_report)

    add_simulate_parser(sub)
    add_montecarlo_parser(sub)
    add_handling_parser(sub)
    return parser


def _pair(z: complex) -> list[float]:
    return [float(z.real), float(z.imag)]


def _run_eig(args: argparse.Namespace) -> None:
    if args.compare and not args.plot:
        raise CommandError("--compare draws a plot: give --plot FILE as well")
    model = load_model(args.model, args.parameters)
    speeds: np.ndarray = args.speeds
    values = model.eigenvalues(speeds)
    if args.plot and args.compare:
        from ..plotting import plot_eigenvalue_comparison

        # The paper's three models (Fig. 2); the torso-free detailed model of the
        # benchmark would lie on the Whipple model's curves but for its tyre modes.
        compared = ("whipple", "extended", "detailed")
        others = [load_model(name) for name in compared if name != args.model]
        save_figure(
            args.plot,
            lambda fig: plot_eigenvalue_comparison(
                [model, *others], speeds, axes=fig.subplots(2, 1, sharex=True)
            ),
            figsize=(8.5, 7.0),
        )
    elif args.plot:
        save_figure(args.plot, lambda fig: model.plot_eigenvalues(speeds, ax=fig.subplots()))
    if args.json:
        dump_json(
            {
                "model": model.name,
                "speeds": speeds,
                "eigenvalues": [[_pair(z) for z in row] for row in values],
                "modes": model.mode_names(speeds),
            }
        )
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
        dump_json(
            {
                "model": model.name,
                "weave_speed": found.weave,
                "capsize_speed": found.capsize,
                "stable_speed_ranges": [[r.start, r.stop] for r in found.stable_ranges],
                "merge_speeds": [m.speed for m in found.merges if m.forms_pair],
            }
        )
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
    from ..analysis import bode, transfer_function

    model = load_model(args.model, args.parameters)
    tf = transfer_function(model, args.input, args.output, args.speed)
    if args.plot:
        from ..plotting import plot_bode

        response = {f"{args.speed:g} m/s": bode(model, args.input, args.output, args.speed)}
        save_figure(
            args.plot,
            lambda fig: plot_bode(
                response,
                axes=fig.subplots(2, 1, sharex=True),
                title=f"{args.input} → {args.output} ({model.name})",
            ),
            figsize=(8.0, 6.0),
        )
    if args.json:
        dump_json(
            {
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
        )
        return

    def show(values: np.ndarray) -> str:
        return ", ".join(f"{z.real:+.6g}{z.imag:+.6g}j" for z in values) or "none"

    print(f"{args.input} -> {args.output} of the {model.name} model at {args.speed:g} m/s")
    print(f"  gain: {tf.gain:.6g} (relative degree {tf.relative_degree})")
    print(f"  poles: {show(tf.poles)}")
    print(f"  zeros: {show(tf.zeros)}")
    print(f"  minimum phase: {'yes' if tf.minimum_phase else 'no'}")
    if args.plot:
        print(f"plot written to {args.plot}")


def _run_controllability(args: argparse.Namespace) -> None:
    from ..analysis import controllability

    model = load_model(args.model, args.parameters)
    result = controllability(model, args.speeds, horizon=args.horizon)
    if args.plot:
        from ..plotting import plot_controllability

        save_figure(
            args.plot,
            lambda fig: plot_controllability(
                result, axes=fig.subplots(1, len(result.inputs), sharey=True)
            ),
            figsize=(4.5 * len(result.inputs), 4.5),
        )
    if args.json:
        dump_json(result.to_json())
        return
    print(f"modal controllability of the {model.name} model: angle [deg] per input")
    print("  speed  mode          " + "  ".join(f"{n:>14}" for n in result.inputs))
    for k, v in enumerate(result.speeds):
        for i, name in enumerate(result.mode_names[k]):
            if result.eigenvalues[k, i].imag < 0:
                continue
            cells = "  ".join(f"{a:14.2f}" for a in result.angles_deg[k, i])
            print(f"  {v:5.2f}  {name:<12}  {cells}")
    if args.plot:
        print(f"plot written to {args.plot}")


def _run_report(args: argparse.Namespace) -> None:
    from ..report import report_data, write_report
    from .tools import require

    require("matplotlib", "report")
    model = load_model(args.model, args.parameters)
    path = write_report(model, args.out)
    if args.json:
        dump_json({"report": str(path), **report_data(model)})
        return
    print(f"report written to {path}")


def main(argv: Sequence[str] | None = None) -> int:
    """Runs the command line; returns the exit status."""
    try:
        raw = sys.argv[1:] if argv is None else list(argv)
        args = build_parser().parse_args(_join_negative_values(raw))
    except KeyboardInterrupt:
        print("bikerider: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return run(args.run, args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
