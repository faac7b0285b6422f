"""An analysis report of one model: figures and a Markdown summary of the
findings with their numbers (``bikerider report --out DIR``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import analysis
from .models import LinearModel

__all__ = ["REPORT_SPEEDS", "write_report"]

#: Speeds of the report's tables [m/s].
REPORT_SPEEDS: tuple[float, ...] = (0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0)


def _fmt(z: complex) -> str:
    if abs(z.imag) < 1e-9:
        return f"{z.real:.4f}"
    return f"{z.real:.4f} ± {abs(z.imag):.4f}i"


def _speed(value: float | None) -> str:
    return "none in 0–20 m/s" if value is None else f"{value:.6f} m/s"


def _comparison_inputs(model: LinearModel) -> tuple[str, str]:
    """Steer torque against lean torque where the model has it, else against
    the Whipple model's roll torque."""
    other = "lean_torque" if "lean_torque" in model.input_names else "roll_torque"
    return "steer_torque", other


def write_report(model: LinearModel, out: str | Path) -> Path:
    """Writes figures and ``report.md`` to ``out``; returns the Markdown path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from . import plotting

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    speeds = np.array(REPORT_SPEEDS)
    sweep = np.linspace(0.5, 10.0, 96)
    first, second = _comparison_inputs(model)

    def save(name: str, fig: object) -> str:
        fig.tight_layout()
        fig.savefig(out / name, dpi=120)
        plt.close(fig)
        return name

    fig, ax = plt.subplots(figsize=(8, 5))
    model.plot_eigenvalues(np.linspace(model.min_speed, 10.0, 401), ax=ax)
    eig_png = save("eigenvalues.png", fig)

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    plotting.plot_zeros_vs_speed(model, first, "steer", sweep, ax=axes[0])
    plotting.plot_zeros_vs_speed(model, first, "lateral_position", sweep, ax=axes[1])
    zeros_png = save("zeros.png", fig)

    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    plotting.plot_bode(model, first, "roll", (2.0, 4.0, 6.0), axes=axes)
    bode_png = save("bode.png", fig)

    limits = analysis.bandwidth_limits(model, sweep)
    fig, ax = plt.subplots(figsize=(8, 5))
    plotting.plot_bandwidth(limits, ax=ax)
    ax.set_ylim(0, 20)
    bandwidth_png = save("bandwidth.png", fig)

    ctrb = analysis.controllability(model, sweep)
    fig, axes = plt.subplots(1, len(ctrb.inputs), figsize=(4.5 * len(ctrb.inputs), 4.5))
    plotting.plot_controllability(ctrb, axes=axes)
    ctrb_png = save("controllability.png", fig)

    crit = model.critical_speeds()
    lines = [
        f"# Analysis report: {model.name} model",
        "",
        f"States: {', '.join(model.state_names)}; inputs: {', '.join(model.input_names)}.",
        "",
        "## Stability of the passive system",
        "",
        f"- weave speed: {_speed(crit.weave)}",
        f"- capsize speed: {_speed(crit.capsize)}",
        "- stable speed ranges: "
        + (
            ", ".join(
                f"{r.start:.4f}–{'…' if r.stop is None else f'{r.stop:.4f}'} m/s"
                for r in crit.stable_ranges
            )
            or "none"
        ),
        "",
        f"![eigenvalues]({eig_png})",
        "",
        "## Zeros and non-minimum phase",
        "",
        f"Zeros of the transfer functions from {first} (right-half-plane zeros in bold):",
        "",
        "| speed [m/s] | → steer | → heading | → lateral position | → roll |",
        "|---|---|---|---|---|",
    ]
    for v in speeds:
        cells = []
        for output in ("steer", "heading", "lateral_position", "roll"):
            tf = analysis.transfer_function(model, first, output, float(v))
            shown = [f"**{_fmt(z)}**" if z.real > 0 else _fmt(z) for z in tf.zeros if z.imag >= 0]
            cells.append(", ".join(shown) or "–")
        lines.append(f"| {v:g} | " + " | ".join(cells) + " |")
    steer_zero = analysis.transfer_function(model, first, "steer", 4.0).rhp_zeros
    lines += [
        "",
        (
            f"The steer-torque → steer-angle zero in the right half plane, at "
            f"{steer_zero[0].real:.4f} rad/s at 4 m/s, makes heading and lateral position "
            "respond first in the wrong direction: the rider must counter-steer."
            if steer_zero.size
            else "No right-half-plane zero from steer torque to steer angle at 4 m/s."
        ),
        "",
        f"![zeros]({zeros_png})",
        "",
        f"![bode]({bode_png})",
        "",
        "## Bandwidth limits",
        "",
        "Crossover bounds per loop (Åström): above 2p for an unstable pole p, below z/2",
        "for a right-half-plane zero z; *conflict* where no crossover satisfies both.",
        "",
        "| loop | " + " | ".join(f"{v:g} m/s" for v in speeds) + " |",
        "|---|" + "---|" * len(speeds),
    ]
    table_limits = analysis.bandwidth_limits(model, speeds)
    loops = list(dict.fromkeys((lim.input, lim.output) for lim in table_limits))
    for loop in loops:
        cells = []
        for lim in (x for x in table_limits if (x.input, x.output) == loop):
            upper = "∞" if np.isinf(lim.upper) else f"{lim.upper:.2f}"
            cell = f"{lim.lower:.2f}–{upper}"
            cells.append(f"**conflict** {cell}" if lim.conflict else cell)
        lines.append(f"| {loop[0]} → {loop[1]} | " + " | ".join(cells) + " |")
    conflicts = sorted({lim.speed for lim in limits if lim.conflict and lim.output != "roll"})
    lines += [
        "",
        (
            f"Heading and lateral-position loops closed by steer torque alone conflict at "
            f"speeds from {min(conflicts):.2f} to {max(conflicts):.2f} m/s (of 0.5–10): "
            "there the rider must stabilise roll first (an inner loop) to track a path."
            if conflicts
            else "No bandwidth conflict for the path loops in 0.5–10 m/s."
        ),
        "",
        f"![bandwidth]({bandwidth_png})",
        "",
        "## Controllability",
        "",
        f"Hamdan–Nayfeh angles [deg] between each mode and each input (0°: fully "
        f"controllable, 90°: not at all), and the least energy ∫u² dt over "
        f"{ctrb.horizon:g} s to reach a unit roll angle from rest (other states free):",
        "",
    ]
    table = analysis.controllability(model, speeds)
    compared = analysis.compare_inputs(table, first, second)
    lines += [
        f"| speed [m/s] | weave: {first} | weave: {second} | capsize: {first} | "
        f"capsize: {second} | energy {first} | energy {second} | energy ratio |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for k, v in enumerate(speeds):
        w, c, e = compared["weave"], compared["capsize"], compared["unit_roll"]
        j1, j2 = table.inputs.index(first), table.inputs.index(second)
        lines.append(
            f"| {v:g} | {w[f'angle_{first}'][k]:.1f} | {w[f'angle_{second}'][k]:.1f} | "
            f"{c[f'angle_{first}'][k]:.1f} | {c[f'angle_{second}'][k]:.1f} | "
            f"{table.minimum_energy[k, j1]:.3g} | {table.minimum_energy[k, j2]:.3g} | "
            f"{e['energy_ratio'][k]:.3g} |"
        )
    ratio = compared["unit_roll"]["energy_ratio"]
    t1 = table.typical_torques.get(first, 1.0)
    t2 = table.typical_torques.get(second, 1.0)
    lines += [
        "",
        f"Over {speeds.min():g}–{speeds.max():g} m/s, reaching a unit roll angle with "
        f"{second} alone takes {np.nanmin(ratio):.3g}–{np.nanmax(ratio):.3g} times the "
        f"energy it takes with {first}. Per typical available torque "
        f"({first} {t1:g} N m, {second} {t2:g} N m, assumptions), the weave mode's input "
        f"gain of {first} is "
        f"{np.nanmin(compared['weave']['gain_ratio_per_typical_torque']):.3g}–"
        f"{np.nanmax(compared['weave']['gain_ratio_per_typical_torque']):.3g} times that "
        f"of {second}.",
        "",
        f"![controllability]({ctrb_png})",
        "",
    ]
    path = out / "report.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path
