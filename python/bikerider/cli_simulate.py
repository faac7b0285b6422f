"""``bikerider simulate``: closed-loop manoeuvres from the command line.

Hook into the main parser with :func:`add_simulate_parser`. The JSON output
(``--json``) holds the metrics: fell, max_lateral_deviation,
rms_lateral_deviation, peak_steer_torque, peak_roll, steady_roll (mean roll of
the whole system over the last 3 s, in the arc), counter_steer,
counter_steer_torque, plus the run's settings.
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from .models import load_model
from .paths import curve_entry
from .rider import Rider
from .simulate import INTEGRATORS, simulate

__all__ = ["PLANTS", "add_simulate_parser"]


PLANTS = ("whipple", "extended", "detailed")


def _non_negative(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid number '{text}'") from None
    if not (math.isfinite(value) and value >= 0.0):
        raise argparse.ArgumentTypeError(f"'{text}' must be a non-negative number")
    return value


def _positive(text: str) -> float:
    value = _non_negative(text)
    if value == 0.0:
        raise argparse.ArgumentTypeError(f"'{text}' must be positive")
    return value


def add_simulate_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Adds ``simulate`` with the ``curve-entry`` manoeuvre to ``subparsers``."""
    sim = subparsers.add_parser("simulate", help="closed-loop manoeuvres with the rider")
    manoeuvres = sim.add_subparsers(dest="manoeuvre", required=True, parser_class=type(sim))
    ce = manoeuvres.add_parser("curve-entry", help="enter a curve (SPEC §6 defaults)")
    ce.add_argument(
        "--plant", choices=PLANTS, default="whipple", help="simulated model (default: whipple)"
    )
    ce.add_argument(
        "--parameters",
        metavar="FILE",
        help="parameter file of the plant (default: the benchmark bicycle and rider)",
    )
    ce.add_argument("--speed", type=_positive, default=4.0, help="speed [m/s] (default: 4)")
    ce.add_argument("--radius", type=_positive, default=15.0, help="arc radius [m] (default: 15)")
    ce.add_argument(
        "--direction", choices=("left", "right"), default="left", help="turn (default: left)"
    )
    ce.add_argument(
        "--delay", type=_non_negative, default=0.1, help="perception delay [s] (default: 0.1)"
    )
    ce.add_argument(
        "--no-prediction", action="store_true", help="rider does not predict over the delay"
    )
    ce.add_argument(
        "--integrator", choices=INTEGRATORS, default="rk4", help="plant integrator (default: rk4)"
    )
    ce.add_argument("--dt", type=_positive, default=0.001, help="plant step [s] (default: 0.001)")
    ce.add_argument("--json", action="store_true", help="print the metrics as JSON on stdout")
    ce.add_argument("--plot", metavar="FILE", help="write the plot of the run to FILE")
    ce.set_defaults(run=_run_curve_entry)
    return sim


def _run_curve_entry(args: argparse.Namespace) -> None:
    plant = load_model(args.plant, args.parameters)
    rider = Rider(perception_delay=args.delay, prediction=not args.no_prediction)
    manoeuvre = curve_entry(speed=args.speed, radius=args.radius, direction=args.direction)
    result = simulate(plant, rider, manoeuvre, dt=args.dt, integrator=args.integrator)
    m = result.metrics
    if args.plot:
        _save(args.plot, result)
    if args.json:
        out = {
            "manoeuvre": "curve_entry",
            "plant": args.plant,
            "speed": args.speed,
            "radius": args.radius,
            "direction": args.direction,
            "delay": args.delay,
            "prediction": not args.no_prediction,
            "integrator": args.integrator,
            "status": m.status,
            "fell": m.fell,
            "fall_time": m.fall_time,
            "max_lateral_deviation": m.max_lateral_deviation,
            "rms_lateral_deviation": m.rms_lateral_deviation,
            "peak_steer_torque": m.peak_steer_torque,
            "peak_roll": m.peak_roll,
            "steady_roll": m.steady_roll,
            "expected_steady_roll": manoeuvre.expected_steady_roll,
            "counter_steer": m.counter_steer,
            "counter_steer_torque": m.counter_steer_torque,
        }
        print(json.dumps(out))
        return
    print(
        f"curve entry: {args.plant} plant, v = {args.speed:g} m/s, R = {args.radius:g} m "
        f"{args.direction}, delay {args.delay:g} s "
        f"({'with' if not args.no_prediction else 'without'} prediction), {args.integrator}"
    )
    print(f"  status:                 {m.status}" + (f" at {m.fall_time:.3f} s" if m.fell else ""))
    print(f"  max lateral deviation:  {100 * m.max_lateral_deviation:.2f} cm")
    print(f"  rms lateral deviation:  {100 * m.rms_lateral_deviation:.2f} cm")
    print(f"  peak steer torque:      {m.peak_steer_torque:.3f} N m")
    print(f"  peak roll:              {math.degrees(m.peak_roll):.2f} deg")
    print(
        f"  steady roll:            {math.degrees(m.steady_roll):.2f} deg "
        f"(atan(v^2/(gR)) = {math.degrees(manoeuvre.expected_steady_roll):.2f} deg)"
    )
    print(f"  counter-steer:          {m.counter_steer} ({m.counter_steer_torque:+.3f} N m)")
    if args.plot:
        print(f"plot written to {args.plot}")


def _save(path: str, result: Any) -> None:
    from .plotting import headless_pyplot

    plt = headless_pyplot()
    fig = result.plot()
    try:
        fig.savefig(path, dpi=130)
    finally:
        plt.close(fig)
