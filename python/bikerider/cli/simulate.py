"""``bikerider simulate``: closed-loop manoeuvres from the command line.

Hook into the main parser with :func:`add_simulate_parser`. Each manoeuvre
(``curve-entry``, ``lane-change``, ``single-lane-change``, ``double-lane-change``,
``s-bend``, ``impulse``) prints the run's
metrics (``--json``: strict JSON with the settings, the metrics, the rider
and its internal model or gains) and can draw the run (``--plot FILE``).
``--rider`` chooses the rider: ``lq-preview`` (default, the paper's: Edelmann,
Haudum & Plöchl 2015) or ``crossover`` (Hess, Moore & Hubbard 2012, its gains
designed at the speed on the plant).
"""

from __future__ import annotations

import argparse
import math
import textwrap
from typing import TYPE_CHECKING, Any

from .. import paths
from ..models import LinearModel, WhippleModel, default_plant_choice, load_model
from ..nonlinear import NONLINEAR_MODELS, NonlinearModel, load_nonlinear
from ..rider import RIDER_DEFAULTS, Rider
from ..simulate import (
    INTEGRATORS,
    NONLINEAR_PLANT_STEP,
    PATH_LIMIT,
    PLANT_STEP,
    SMALL_ANGLE_LIMIT,
    SimulationResult,
    simulate,
)
from .tools import dump_json, parse_integer, parse_real, plot_path, save_figure

if TYPE_CHECKING:  # pragma: no cover
    from ..crossover import CrossoverRider

__all__ = ["PLANTS", "add_simulate_parser", "plant_name"]


PLANTS = ("whipple", "extended", "detailed", "detailed_no_torso", *NONLINEAR_MODELS)
#: The riders ``--rider`` names, the paper's first (the default).
RIDERS = ("lq-preview", "crossover")
#: The crossover rider's frames ``--crossover-frame`` names (the core's
#: CrossoverFrame names; the default is the core's).
CROSSOVER_FRAMES = ("path", "start")
#: Options of the paper's rider only, with their defaults (refused with the
#: crossover rider when set).
_PAPER_RIDER_OPTIONS = (
    ("delay", "--delay"),
    ("no_prediction", "--no-prediction"),
    ("sensory_noise", "--sensory-noise"),
    ("motor_noise", "--motor-noise"),
    ("seed", "--seed"),
    ("rider_parameters", "--rider-parameters"),
)


def plant_name(text: str) -> str:
    """A model name as typed: ``detailed-no-torso`` is ``detailed_no_torso``."""
    return text.replace("-", "_")


def _number(text: str) -> float:
    return parse_real(text)


def _non_negative(text: str) -> float:
    value = _number(text)
    if value < 0.0:
        raise argparse.ArgumentTypeError(f"'{text[:80]}' must be a non-negative number")
    return value


def _positive(text: str) -> float:
    value = _non_negative(text)
    if value == 0.0:
        raise argparse.ArgumentTypeError(f"'{text[:80]}' must be positive")
    return value


def _seed(text: str) -> int:
    try:
        value = parse_integer(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"invalid seed '{text[:80]}': an integer") from None
    if not 0 <= value < 2**64:
        raise argparse.ArgumentTypeError(f"seed {text[:80]} must be between 0 and 2**64 - 1")
    return value


def _curve_entry(args: argparse.Namespace) -> paths.Manoeuvre:
    return paths.curve_entry(speed=args.speed, radius=args.radius, direction=args.direction)


def _lane_change(args: argparse.Namespace) -> paths.Manoeuvre:
    return paths.lane_change(
        speed=args.speed, offset=args.offset, direction=args.direction, length=args.length
    )


def _humancontrol_lane_change(args: argparse.Namespace) -> paths.Manoeuvre:
    """HumanControl's single or double lane change with every option the
    command registered for it (the core's parameter table names them)."""
    kind = args.manoeuvre.replace("-", "_")
    build = paths.single_lane_change if kind == "single_lane_change" else paths.double_lane_change
    options = {k: getattr(args, k) for k in paths.MANOEUVRE_DEFAULTS[kind] if k != "direction"}
    return build(speed=args.speed, direction=args.direction, **options)


def _s_bend(args: argparse.Namespace) -> paths.Manoeuvre:
    return paths.s_bend(speed=args.speed, radius=args.radius, direction=args.direction)


def _impulse(args: argparse.Namespace) -> paths.Manoeuvre:
    impulse = paths.LateralImpulse(
        start=args.start, duration=args.length, force=args.force, height=args.height
    )
    return paths.straight_with_impulse(speed=args.speed, duration=args.duration, impulse=impulse)


#: name → (builder, one-line description, its own options, an example)
MANOEUVRES: dict[str, tuple[Any, str, str]] = {
    "curve-entry": (
        _curve_entry,
        "Enter a curve: 20 m straight, a 10 m clothoid, then an arc, until 10 s after the "
        "arc begins (the manoeuvre of Edelmann, Haudum & Ploechl 2015).",
        "bikerider simulate curve-entry --plant detailed --speed 6 --radius 20 --json",
    ),
    "lane-change": (
        _lane_change,
        "Change lanes: 20 m straight, a smooth lateral offset over --length metres, 20 m straight.",
        "bikerider simulate lane-change --offset 2 --length 20 --speed 5",
    ),
    "single-lane-change": (
        _humancontrol_lane_change,
        "HumanControl's single lane change (Hess, Moore & Hubbard 2012): straight to "
        "--start, a ramp at --slope over to a lane --width metres aside, held to the end of "
        "the path (--length); the corners rounded by clothoids over --rounding metres.",
        "bikerider simulate single-lane-change --width 2 --speed 5 --plot single.png",
    ),
    "double-lane-change": (
        _humancontrol_lane_change,
        "HumanControl's double lane change (Hess, Moore & Hubbard 2012): straight to "
        "--start, a ramp at --slope over to a lane --width metres aside, and back at the "
        "same slope, --lane-length metres after --start; the corners rounded by clothoids "
        "over --rounding metres.",
        "bikerider simulate double-lane-change --width 2 --speed 5 --plant whipple",
    ),
    "s-bend": (
        _s_bend,
        "Ride an S-bend: an arc one way, then the other, joined by clothoids.",
        "bikerider simulate s-bend --radius 20 --direction right --plot s_bend.png",
    ),
    "impulse": (
        _impulse,
        "Ride straight and reject a lateral force pulse at the seat (stabilisation).",
        "bikerider simulate impulse --force 100 --length 0.1 --speed 3",
    ),
}


def _add_common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--plant",
        type=plant_name,
        choices=PLANTS,
        default=None,
        help="simulated model (default: the paper's setting for the bicycle, "
        "bikerider.default_plant: detailed, with torso and slipping tyres, or "
        "detailed-no-torso for a bicycle that carries no rider; nonlinear-whipple: "
        "the Whipple bicycle at any lean)",
    )
    parser.add_argument(
        "--parameters",
        metavar="FILE",
        help="parameter file of the plant (default: the benchmark bicycle and rider)",
    )
    parser.add_argument(
        "--rider-parameters",
        metavar="FILE",
        help="parameter file of the bicycle the rider believes he rides (a Whipple "
        "bicycle; default: the plant's own bicycle, torso locked, tyres rigid)",
    )
    parser.add_argument(
        "--rider",
        choices=RIDERS,
        default=RIDERS[0],
        help="the rider: lq-preview (default; Edelmann, Haudum & Ploechl 2015) or "
        "crossover (Hess, Moore & Hubbard 2012: five nested loops, gains designed at "
        "the speed on the plant); --delay, --no-prediction, the noise options and "
        "--rider-parameters are the lq-preview rider's",
    )
    parser.add_argument(
        "--crossover-frame",
        choices=CROSSOVER_FRAMES,
        default=None,
        help="the crossover rider's frame: path (default; the path's frame at the front "
        "contact, rides any path) or start (HumanControl's ground frame, the path's "
        "starting pose; refuses a path that turns 90 degrees from its start heading)",
    )
    parser.add_argument("--speed", type=_positive, default=4.0, help="speed [m/s] (default: 4)")
    delay = RIDER_DEFAULTS["perception_delay"]
    parser.add_argument(
        "--delay",
        type=_non_negative,
        default=delay,
        help=f"perception delay [s] (default: {delay:g})",
    )
    parser.add_argument(
        "--no-prediction", action="store_true", help="rider does not predict over the delay"
    )
    parser.add_argument(
        "--sensory-noise",
        type=_non_negative,
        default=RIDER_DEFAULTS["sensory_noise"],
        help="standard deviation of the noise on every measured signal, SI units (default: 0)",
    )
    parser.add_argument(
        "--motor-noise",
        type=_non_negative,
        default=RIDER_DEFAULTS["motor_noise"],
        help="standard deviation of the noise on every commanded torque [N m] (default: 0)",
    )
    parser.add_argument(
        "--seed", type=_seed, default=RIDER_DEFAULTS["seed"], help="noise seed (default: 0)"
    )
    parser.add_argument(
        "--integrator", choices=INTEGRATORS, default="rk4", help="plant integrator (default: rk4)"
    )
    parser.add_argument(
        "--dt",
        type=_positive,
        default=None,
        help=f"plant step [s] (default: {PLANT_STEP:g}, on a nonlinear plant the rider's "
        f"sample time {NONLINEAR_PLANT_STEP:g})",
    )
    parser.add_argument("--json", action="store_true", help="print strict JSON on stdout")
    parser.add_argument("--plot", type=plot_path, metavar="FILE", help="draw the run to FILE")


def add_simulate_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Adds ``simulate`` with its manoeuvres to ``subparsers``."""
    sim = subparsers.add_parser(
        "simulate",
        help="closed-loop manoeuvres with the rider",
        description=textwrap.fill(
            "Ride a manoeuvre with the rider of Edelmann, Haudum & Ploechl (2015): LQ "
            "preview control on an internal model (by default the plant's own bicycle), "
            "perception delay with prediction, neuromuscular dynamics.",
            78,
        ),
        epilog="example:\n  bikerider simulate curve-entry --plot curve_entry.png",
    )
    manoeuvres = sim.add_subparsers(dest="manoeuvre", required=True, parser_class=type(sim))
    for name, (_, description, example) in MANOEUVRES.items():
        parser = manoeuvres.add_parser(
            name,
            help=description.split(":")[0].split(" (")[0],
            description=textwrap.fill(description, 78),
            epilog=f"example:\n  {example}",
        )
        _add_common(parser)
        # Every manoeuvre default is the core's (bikerider.paths.MANOEUVRE_DEFAULTS).
        own = paths.MANOEUVRE_DEFAULTS.get(
            "straight_with_impulse" if name == "impulse" else name.replace("-", "_"), {}
        )
        if name in ("curve-entry", "s-bend"):
            parser.add_argument(
                "--radius",
                type=_positive,
                default=own["radius"],
                help=f"arc radius [m] (default: {own['radius']:g})",
            )
        if name != "impulse":
            side = paths.MANOEUVRE_DEFAULTS.get(name.replace("-", "_"), {}).get("direction", -1)
            turn = "right" if side > 0 else "left"
            parser.add_argument(
                "--direction", choices=("left", "right"), default=turn, help=f"turn ({turn})"
            )
        if name in ("single-lane-change", "double-lane-change"):
            defaults = paths.MANOEUVRE_DEFAULTS[name.replace("-", "_")]
            for option, text in (
                ("width", "lateral offset of the lane [m]"),
                ("slope", "slope of the ramps, lateral over forward"),
                ("start", "where the first ramp begins [m]"),
                ("lane_length", "length of the lane from --start, ramps included [m]"),
                ("length", "length of the path in x [m]"),
                ("rounding", "length of the clothoids rounding each corner [m]"),
            ):
                if option in defaults:
                    parser.add_argument(
                        "--" + option.replace("_", "-"),
                        type=_positive,
                        default=defaults[option],
                        help=f"{text} ({defaults[option]:g})",
                    )
        if name == "lane-change":
            parser.add_argument(
                "--offset",
                type=_positive,
                default=own["offset"],
                help=f"lateral offset [m] (default: {own['offset']:g})",
            )
            parser.add_argument(
                "--length",
                type=_positive,
                default=own["length"],
                help=f"length of the change [m] ({own['length']:g})",
            )
        if name == "impulse":
            pulse = paths.LateralImpulse()
            for option, kind, default, text in (
                ("--force", _number, pulse.force, "lateral force at the seat [N]"),
                ("--height", _positive, pulse.height, "height of the seat above the ground [m]"),
                ("--start", _non_negative, pulse.start, "start of the pulse [s]"),
                ("--length", _positive, pulse.duration, "duration of the pulse [s]"),
            ):
                parser.add_argument(
                    option, type=kind, default=default, help=f"{text} ({default:g})"
                )
            parser.add_argument(
                "--duration",
                type=_positive,
                default=own["duration"],
                help=f"length of the run [s] ({own['duration']:g})",
            )
        parser.set_defaults(run=_run_manoeuvre)
    return sim


_PAPER_DEFAULTS: dict[str, Any] = {
    "delay": RIDER_DEFAULTS["perception_delay"],
    "no_prediction": False,
    "sensory_noise": RIDER_DEFAULTS["sensory_noise"],
    "motor_noise": RIDER_DEFAULTS["motor_noise"],
    "seed": RIDER_DEFAULTS["seed"],
    "rider_parameters": None,
}


def _internal_model(
    args: argparse.Namespace, plant: LinearModel | NonlinearModel
) -> tuple[LinearModel, str]:
    if args.rider_parameters is None:
        return plant.whipple_reduction(), "plant"
    return WhippleModel(args.rider_parameters), args.rider_parameters


#: Most history rows the command line keeps (a figure shows no more; the
#: metrics always see every step).
MAX_ROWS = 100_000


def _record_every(duration: float, dt: float) -> int:
    """Every how many plant steps the history keeps a row, so that a long run
    (a slow speed) fits the history budget the command line has no option for."""
    return max(1, math.ceil(duration / dt / MAX_ROWS))


def _run_manoeuvre(args: argparse.Namespace) -> None:
    plant: LinearModel | NonlinearModel
    if args.plant is None:
        choice = default_plant_choice(args.parameters)
        plant, args.plant, args.plant_reason = choice.model, choice.name, choice.reason
    elif args.plant in NONLINEAR_MODELS:
        plant = load_nonlinear(args.plant, args.parameters)
        args.plant_reason = f"{plant.description}: as asked"
    else:
        plant = load_model(args.plant, args.parameters)
        args.plant_reason = f"{plant.description}: as asked"
    if args.dt is None:
        args.dt = NONLINEAR_PLANT_STEP if isinstance(plant, NonlinearModel) else PLANT_STEP
    internal, source = _internal_model(args, plant)
    rider: Rider | CrossoverRider
    if args.rider == "crossover":
        given = [
            option
            for name, option in _PAPER_RIDER_OPTIONS
            if getattr(args, name) != _PAPER_DEFAULTS[name]
        ]
        if given:
            raise ValueError(
                f"{', '.join(given)}: options of the lq-preview rider, not of the crossover "
                "rider (--rider crossover)"
            )
        # Imported here: bikerider.crossover imports the analysis module, which
        # imports the command line.
        from ..crossover import CrossoverRider

        rider = (
            CrossoverRider()
            if args.crossover_frame is None
            else CrossoverRider(frame=args.crossover_frame)
        )
    else:
        if args.crossover_frame is not None:
            raise ValueError(
                "--crossover-frame: an option of the crossover rider (--rider crossover), "
                "not of the lq-preview rider"
            )
        rider = Rider(
            internal_model=None if args.rider_parameters is None else internal,
            perception_delay=args.delay,
            prediction=not args.no_prediction,
            sensory_noise=args.sensory_noise,
            motor_noise=args.motor_noise,
            seed=args.seed,
        )
    manoeuvre = MANOEUVRES[args.manoeuvre][0](args)
    result = simulate(
        plant,
        rider,
        manoeuvre,
        dt=args.dt,
        integrator=args.integrator,
        record_every=_record_every(manoeuvre.duration, args.dt),
    )
    if args.plot:
        save_figure(args.plot, lambda fig: result.plot(fig=fig), figsize=(11.0, 7.5))
    if args.json:
        dump_json(_json(args, result, internal, source, manoeuvre))
        return
    _print(args, result, source)
    if args.plot:
        print(f"plot written to {args.plot}")


def _json(
    args: argparse.Namespace,
    result: SimulationResult,
    internal: LinearModel,
    source: str,
    manoeuvre: paths.Manoeuvre,
) -> dict[str, Any]:
    settings = {
        key: value
        for key, value in vars(args).items()
        if key not in ("run", "command", "manoeuvre", "json", "plot")
    }
    gains = result.crossover_gains
    return {
        "manoeuvre": args.manoeuvre.replace("-", "_"),
        **settings,
        "rider": result.rider_model,
        "gains": None if gains is None else gains.as_dict(),
        "prediction": not args.no_prediction if result.rider_model == "lq_preview" else None,
        "duration": manoeuvre.duration,
        "internal_model": None
        if result.rider_model == "crossover"
        else {
            "source": source,
            "exact_copy_of_plant": result.exact_internal_model,
            "prediction_cancels_delay": result.prediction_cancels_delay,
            "model": internal.name,
            "parameters": internal.parameters.as_dict()
            if isinstance(internal, WhippleModel)
            else None,
        },
        **result.metrics.as_dict(),
    }


def _print(args: argparse.Namespace, result: SimulationResult, source: str) -> None:
    m = result.metrics
    gains = result.crossover_gains
    if gains is not None:
        print(f"{args.manoeuvre}: v = {args.speed:g} m/s, {args.integrator}")
        print(f"  plant: {args.plant_reason}")
        print(
            "  rider: crossover (Hess, Moore & Hubbard 2012), gains "
            + ", ".join(f"{name} {value:.4g}" for name, value in gains.as_dict().items())
        )
        _print_metrics(m)
        return
    if source != "plant":
        internal = source
    elif result.exact_internal_model:
        internal = "the plant itself (an exact copy)"
    else:
        internal = "its Whipple reduction (torso locked, tyres rigid)"
    print(
        f"{args.manoeuvre}: v = {args.speed:g} m/s, delay {args.delay:g} s "
        f"({'without' if args.no_prediction else 'with'} prediction), {args.integrator}"
    )
    print(f"  plant: {args.plant_reason}; rider's internal model: {internal}")
    print("  rider: lq-preview (Edelmann, Haudum & Ploechl 2015)")
    if result.prediction_cancels_delay:
        print(
            "  note: the rider plans on an exact copy of the plant without noise: its "
            "prediction cancels the delay, which then barely changes the run (ride the "
            "default detailed plant to see what delay does)"
        )
    _print_metrics(m)


def _print_metrics(m: Any) -> None:
    lost = f" (|lateral deviation| beyond {PATH_LIMIT:g} m)" if m.status == "lost_path" else ""
    print(
        f"  status:                 {m.status}"
        + (f" at {m.fall_time:.3f} s{lost}" if m.fell else "")
    )
    print(f"  max lateral deviation:  {100 * m.max_lateral_deviation:.2f} cm")
    print(f"  rms lateral deviation:  {100 * m.rms_lateral_deviation:.2f} cm")
    print(f"  peak steer torque:      {m.peak_steer_torque:.3f} N m")
    print(f"  peak roll:              {math.degrees(m.peak_roll):.2f} deg")
    print(f"  peak steer:             {math.degrees(m.peak_steer):.2f} deg")
    limit = math.degrees(SMALL_ANGLE_LIMIT)
    print(
        "  linear range:           "
        + (
            f"within (|roll|, |steer| <= {limit:.2f} deg)"
            if m.within_linear_range
            else f"LEFT (beyond {limit:.2f} deg): the linear plant does not describe this run"
        )
    )
    if m.steady_roll is not None:
        print(
            f"  steady roll:            {math.degrees(m.steady_roll):.2f} deg "
            f"(atan(v^2 kappa/g) = {math.degrees(m.expected_steady_roll):.2f} deg)"
        )
    if m.counter_steer is not None:
        print(
            f"  counter-steering:       steer {math.degrees(m.counter_steer_angle):.3f} deg and "
            f"rear wheel {1000 * m.outward_excursion:.2f} mm out of the turn first; "
            f"{m.counter_steer_torque:.3f} N m beyond the steady torque"
        )
    if m.steady_steer_torque is not None:
        side = "into" if m.steady_steer_torque >= 0 else "out of"
        print(f"  steady-turn torque:     {abs(m.steady_steer_torque):.3f} N m {side} the turn")
