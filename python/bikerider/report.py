"""An analysis report of one model: figures and a Markdown summary of the
findings with their numbers (``bikerider report --out DIR``).

Figures are drawn on :class:`matplotlib.figure.Figure` objects and written
without pyplot, so writing a report from a notebook leaves its backend alone.
A number that cannot be computed (an infinite energy, a ratio of two of them)
is written as "not computable" in the Markdown and as ``null`` in the JSON.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from . import analysis
from .cli.tools import save_figure, write_bytes
from .models import LinearModel

__all__ = ["NOT_COMPUTABLE", "REPORT_SPEEDS", "report_data", "write_report"]

#: Speeds of the report's tables [m/s].
REPORT_SPEEDS: tuple[float, ...] = (0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0)

#: What the report writes for a number that cannot be computed.
NOT_COMPUTABLE = "not computable"

#: Speeds of the report's curves [m/s].
_SWEEP = (0.5, 10.0, 96)


def _fmt(z: complex) -> str:
    if abs(z.imag) < 1e-9:
        return f"{z.real:.4f}"
    return f"{z.real:.4f} ± {abs(z.imag):.4f}i"


def _num(value: float, spec: str) -> str:
    """``value`` formatted with ``spec``, or "not computable" when non-finite."""
    return format(value, spec) if math.isfinite(value) else NOT_COMPUTABLE


def _span(values: Iterable[float], spec: str) -> str | None:
    """ "a–b" over the finite values, None when there is none."""
    finite = [float(v) for v in values if math.isfinite(v)]
    if not finite:
        return None
    return f"{format(min(finite), spec)}–{format(max(finite), spec)}"


def _speed(value: float | None) -> str:
    return "none in 0–20 m/s" if value is None else f"{value:.6f} m/s"


def _comparison_inputs(model: LinearModel) -> tuple[str, str]:
    """Steer torque against lean torque where the model has it, else against
    the Whipple model's roll torque."""
    other = "lean_torque" if "lean_torque" in model.input_names else "roll_torque"
    return "steer_torque", other


def report_data(model: LinearModel) -> dict[str, Any]:
    """The numbers of the report: critical speeds, zeros of the transfer
    functions from steer torque, bandwidth limits and controllability at
    :data:`REPORT_SPEEDS`; non-finite numbers stay as they are (the command
    line writes them as JSON ``null``)."""
    speeds = np.array(REPORT_SPEEDS)
    first, second = _comparison_inputs(model)
    crit = model.critical_speeds()
    zeros = {
        output: [
            [
                [float(z.real), float(z.imag)]
                for z in analysis.transfer_function(model, first, output, float(v)).zeros
            ]
            for v in speeds
        ]
        for output in ("steer", "heading", "lateral_position", "roll")
    }
    limits = analysis.bandwidth_limits(model, speeds)
    table = analysis.controllability(model, speeds)
    compared = analysis.compare_inputs(table, first, second)
    j1, j2 = table.inputs.index(first), table.inputs.index(second)
    return {
        "model": model.name,
        "speeds": speeds.tolist(),
        "weave_speed": crit.weave,
        "capsize_speed": crit.capsize,
        "stable_speed_ranges": [[r.start, r.stop] for r in crit.stable_ranges],
        "zeros_from": first,
        "zeros": zeros,
        "bandwidth_limits": [
            {
                "input": lim.input,
                "output": lim.output,
                "speed": lim.speed,
                "lower": lim.lower,
                "upper": lim.upper,
                "conflict": lim.conflict,
            }
            for lim in limits
        ],
        "controllability": {
            "inputs": [first, second],
            "horizon": table.horizon,
            "weave_angles_deg": [
                compared["weave"][f"angle_{first}"].tolist(),
                compared["weave"][f"angle_{second}"].tolist(),
            ],
            "capsize_angles_deg": [
                compared["capsize"][f"angle_{first}"].tolist(),
                compared["capsize"][f"angle_{second}"].tolist(),
            ],
            "minimum_energy_unit_roll": [
                table.minimum_energy[:, j1].tolist(),
                table.minimum_energy[:, j2].tolist(),
            ],
            "energy_ratio": compared["unit_roll"]["energy_ratio"].tolist(),
            "weave_gain_ratio_per_typical_torque": compared["weave"][
                "gain_ratio_per_typical_torque"
            ].tolist(),
            "typical_torques": dict(table.typical_torques),
        },
    }


def write_report(model: LinearModel, out: str | Path) -> Path:
    """Writes figures and ``report.md`` to the folder ``out`` (made if missing);
    returns the Markdown path.

    The report is written into a temporary folder beside ``out`` and moved into
    place when it is complete, so a failure or Ctrl-C leaves ``out`` as it was
    (no half-written report). Needs matplotlib (``pip install 'bikerider[plot]'``)."""
    target = Path(out)
    if target.exists() and not target.is_dir():
        raise ValueError(f"report folder '{target}' exists and is not a folder")
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".part", dir=target.parent))
    try:
        umask = os.umask(0)
        os.umask(umask)
        staging.chmod(0o777 & ~umask)  # mkdtemp's 0700 would become the report's
        _write_report_files(model, staging)
        _move_into(staging, target)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return target / "report.md"


def _move_into(staging: Path, target: Path) -> None:
    """Moves the finished report into ``target``: the whole folder in one
    rename when ``target`` does not exist, else file by file (each a rename,
    the Markdown last, so that it never points at missing figures)."""
    try:
        staging.rename(target)
        return
    except OSError:
        if not target.is_dir():
            raise
    files = sorted(staging.iterdir(), key=lambda f: f.name == "report.md")
    for file in files:
        os.replace(file, target / file.name)


def _write_report_files(model: LinearModel, out: Path) -> Path:
    """Writes the figures and ``report.md`` into the existing folder ``out``."""
    sweep = np.linspace(*_SWEEP)
    first, second = _comparison_inputs(model)
    from . import plotting

    def save(name: str, draw: Any, figsize: tuple[float, float]) -> str:
        save_figure(out / name, draw, figsize=figsize, dpi=120, needed_by="the report")
        return name

    eig_png = save(
        "eigenvalues.png",
        lambda fig: model.plot_eigenvalues(
            np.linspace(model.min_speed, 10.0, 401), ax=fig.subplots()
        ),
        (8, 5),
    )

    def zeros(fig: Any) -> None:
        for ax, output in zip(fig.subplots(1, 2), ("steer", "lateral_position"), strict=True):
            found = analysis.zeros_vs_speed(model, first, output, sweep)
            title = f"Zeros of {first} → {output} ({model.name})"
            plotting.plot_zeros_vs_speed(sweep, found, ax=ax, title=title)

    zeros_png = save("zeros.png", zeros, (11, 4.5))
    bode_png = save(
        "bode.png",
        lambda fig: plotting.plot_bode(
            {f"{v:g} m/s": analysis.bode(model, first, "roll", v) for v in (2.0, 4.0, 6.0)},
            axes=fig.subplots(2, 1, sharex=True),
            title=f"{first} → roll ({model.name})",
        ),
        (8, 6),
    )
    limits = analysis.bandwidth_limits(model, sweep)

    def bandwidth(fig: Any) -> None:
        ax = plotting.plot_bandwidth(limits, ax=fig.subplots())
        ax.set_ylim(0, 20)

    bandwidth_png = save("bandwidth.png", bandwidth, (8, 5))
    ctrb = analysis.controllability(model, sweep)
    ctrb_png = save(
        "controllability.png",
        lambda fig: plotting.plot_controllability(ctrb, axes=fig.subplots(1, len(ctrb.inputs))),
        (4.5 * len(ctrb.inputs), 4.5),
    )

    data = report_data(model)
    speeds = np.array(data["speeds"])
    lines = [
        f"# Analysis report: {model.name} model",
        "",
        f"States: {', '.join(model.state_names)}; inputs: {', '.join(model.input_names)}.",
        "",
        "## Stability of the passive system",
        "",
        f"- weave speed: {_speed(data['weave_speed'])}",
        f"- capsize speed: {_speed(data['capsize_speed'])}",
        "- stable speed ranges: "
        + (
            ", ".join(
                f"{a:.4f}–{'…' if b is None else f'{b:.4f}'} m/s"
                for a, b in data["stable_speed_ranges"]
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
    for k, v in enumerate(speeds):
        cells = []
        for output in ("steer", "heading", "lateral_position", "roll"):
            values = [complex(re, im) for re, im in data["zeros"][output][k]]
            shown = [f"**{_fmt(z)}**" if z.real > 0 else _fmt(z) for z in values if z.imag >= 0]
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
    table_limits = data["bandwidth_limits"]
    loops = list(dict.fromkeys((lim["input"], lim["output"]) for lim in table_limits))
    for loop in loops:
        cells = []
        for lim in (x for x in table_limits if (x["input"], x["output"]) == loop):
            upper = "∞" if lim["upper"] == math.inf else _num(lim["upper"], ".2f")
            cell = f"{_num(lim['lower'], '.2f')}–{upper}"
            cells.append(f"**conflict** {cell}" if lim["conflict"] else cell)
        lines.append(f"| {loop[0]} → {loop[1]} | " + " | ".join(cells) + " |")
    conflicts = sorted({lim.speed for lim in limits if lim.conflict and lim.output != "roll"})
    c = data["controllability"]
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
        f"{c['horizon']:g} s to reach a unit roll angle from rest (other states free; "
        f"*{NOT_COMPUTABLE}* where the Gramian cannot be computed accurately):",
        "",
        f"| speed [m/s] | weave: {first} | weave: {second} | capsize: {first} | "
        f"capsize: {second} | energy {first} | energy {second} | energy ratio |",
        "|---|---|---|---|---|---|---|---|",
    ]
    weave, capsize = c["weave_angles_deg"], c["capsize_angles_deg"]
    energy, ratio = c["minimum_energy_unit_roll"], c["energy_ratio"]
    for k, v in enumerate(speeds):
        lines.append(
            f"| {v:g} | {_num(weave[0][k], '.1f')} | {_num(weave[1][k], '.1f')} | "
            f"{_num(capsize[0][k], '.1f')} | {_num(capsize[1][k], '.1f')} | "
            f"{_num(energy[0][k], '.3g')} | {_num(energy[1][k], '.3g')} | "
            f"{_num(ratio[k], '.3g')} |"
        )
    t1 = c["typical_torques"].get(first, 1.0)
    t2 = c["typical_torques"].get(second, 1.0)
    ratio_span = _span(ratio, ".3g")
    gain_span = _span(c["weave_gain_ratio_per_typical_torque"], ".3g")
    lines += [""]
    if ratio_span is None:
        lines.append(
            f"The energy ratio of {second} to {first} is {NOT_COMPUTABLE} at these speeds "
            "(the Gramian of one input or both cannot be computed accurately)."
        )
    else:
        missing = sum(not math.isfinite(r) for r in ratio)
        lines.append(
            f"Over {speeds.min():g}–{speeds.max():g} m/s, reaching a unit roll angle with "
            f"{second} alone takes {ratio_span} times the energy it takes with {first}"
            + (f" ({NOT_COMPUTABLE} at {missing} of {len(ratio)} speeds)." if missing else ".")
        )
    if gain_span is None:
        lines.append(f"The weave mode's input-gain ratio is {NOT_COMPUTABLE} at these speeds.")
    else:
        lines.append(
            f"Per typical available torque ({first} {t1:g} N m, {second} {t2:g} N m, "
            f"assumptions), the weave mode's input gain of {first} is {gain_span} times "
            f"that of {second}."
        )
    lines += ["", f"![controllability]({ctrb_png})", ""]
    path = out / "report.md"
    write_bytes(path, "\n".join(lines).encode("utf-8"))
    return path
