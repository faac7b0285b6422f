"""Figures (needs matplotlib: ``pip install 'bikerider[plot]'``).

Every function draws on the axes it is given, or on a new
:class:`matplotlib.figure.Figure` that is not registered with pyplot, and
returns the axes (the run figure: the figure); none calls ``matplotlib.use`` or
changes the backend. Show a figure in a notebook by returning ``ax.figure``, or
save it with ``ax.figure.savefig(path)``.

This module sits at the end of the data flow (parameters → model → analysis |
simulation → results → plots): it imports nothing of bikerider. Its functions
take results (a :class:`~bikerider.analysis.Bode`, zeros per speed, a
:class:`~bikerider.simulate.SimulationResult`...) or call the public methods of
the model they are given; the models, the analysis and the results import it,
never the other way round.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .analysis import Bode
    from .models import LinearModel
    from .simulate import SimulationResult

__all__ = [
    "MODEL_STYLES",
    "MODE_COLOURS",
    "headless_pyplot",
    "new_figure",
    "plot_bandwidth",
    "plot_bode",
    "plot_controllability",
    "plot_eigenvalue_comparison",
    "plot_eigenvalues",
    "plot_handling_quality",
    "plot_handling_vs_speed",
    "plot_runs",
    "plot_zeros_vs_speed",
]

#: One colour per mode name, shared by every figure.
MODE_COLOURS: dict[str, str] = {
    "weave": "tab:blue",
    "capsize": "tab:red",
    "caster": "tab:green",
    "lean": "tab:purple",
    "tyre": "tab:brown",
    "oscillatory": "tab:gray",
}


def new_figure(figsize: tuple[float, float] = (7.0, 4.5)) -> Figure:
    """A new :class:`matplotlib.figure.Figure`, not registered with pyplot (so
    the backend, interactive or not, is never touched); ImportError naming the
    ``plot`` extra when matplotlib is missing."""
    try:
        from matplotlib.figure import Figure
    except ImportError:
        raise ImportError("plotting needs matplotlib: pip install 'bikerider[plot]'") from None
    return Figure(figsize=figsize)


def headless_pyplot() -> Any:
    """matplotlib.pyplot, or ValueError naming the extra when matplotlib is
    missing. Kept for ``bikerider.cli.simulate``; new code writes figures with
    :func:`bikerider.cli.tools.save_figure`, which needs no pyplot. The backend
    is left as it is: without a display matplotlib picks Agg by itself."""
    try:
        import matplotlib.pyplot as plt
    except ImportError:
        raise ValueError("--plot needs matplotlib: pip install 'bikerider[plot]'") from None
    return plt


def _new_axes(ax: Axes | None, figsize: tuple[float, float] = (7.0, 4.5)) -> Axes:
    """``ax``, or the axes of a new figure (:func:`new_figure`)."""
    if ax is not None:
        return ax
    return new_figure(figsize).subplots()


def plot_eigenvalues(
    model: LinearModel,
    speeds: ArrayLike | None = None,
    ax: Axes | None = None,
    ylim: tuple[float, float] | None = (-10.0, 10.0),
    shade_stable: bool = True,
    label_prefix: str = "",
    linestyle_real: str = "-",
    linestyle_imag: str = "--",
) -> Axes:
    """Real (solid) and imaginary (dashed) parts of the eigenvalues of ``model``
    against speed, coloured by mode name, with the stable speed range shaded.

    Parameters
    ----------
    model
        Any :class:`~bikerider.models.LinearModel`.
    speeds
        Speeds [m/s]; default from the model's ``min_speed`` to 10 m/s in 501 points.
    ax
        Axes to draw on; a new figure when None.
    ylim
        Limits of the eigenvalue axis [1/s] (fast modes fall outside, as in the
        paper's figure); None for automatic.
    """
    if speeds is None:
        v = np.linspace(model.min_speed, 10.0, 501)
    else:
        v = np.asarray(speeds, dtype=float)
    if ax is None:
        fig = new_figure((8.5, 4.5))
        fig.set_layout_engine("constrained")
        ax = fig.subplots()
    values = model.eigenvalues(v)
    names = model.mode_names(v)
    for mode in dict.fromkeys(name for row in names for name in row):
        re = np.full(values.shape, np.nan)
        im = np.full(values.shape, np.nan)
        for i, row in enumerate(names):
            for j, name in enumerate(row):
                if name == mode:
                    re[i, j] = values[i, j].real
                    # Draw each pair's frequency once, as its positive part.
                    if values[i, j].imag > 0:
                        im[i, j] = values[i, j].imag
        colour = MODE_COLOURS.get(mode, "black")
        ax.plot(v, re, linestyle_real, color=colour, lw=1.6)
        ax.plot(v, im, linestyle_imag, color=colour, lw=1.2)
        ax.plot([], [], "-", color=colour, label=f"{label_prefix}{mode}")
    if shade_stable:
        speeds_found = model.critical_speeds(min_speed=float(v.min()), max_speed=float(v.max()))
        for stable in speeds_found.stable_ranges:
            stop = float(v.max()) if stable.stop is None else stable.stop
            ax.axvspan(stable.start, stop, color="0.92", zorder=0)
    ax.axhline(0.0, color="black", lw=0.6)
    ax.plot([], [], "k-", label="real part")
    ax.plot([], [], "k--", label="imaginary part")
    ax.set_xlim(float(v.min()), float(v.max()))
    if ylim is not None:
        ax.set_ylim(*ylim)
    ax.set_xlabel("speed v [m/s]")
    ax.set_ylabel("eigenvalue [1/s]")
    ax.set_title(f"Eigenvalues of the {model.name} model (stable range shaded)")
    # Beside the axes, where it hides no branch.
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    ax.grid(True, alpha=0.3)
    return ax


#: Colour, marker and marker size of each model in comparisons: hollow markers
#: of decreasing size, so that where the models agree the three sit one inside
#: the other and none hides another.
MODEL_STYLES: dict[str, tuple[str, str, float]] = {
    "whipple": ("tab:blue", "o", 7.0),
    "extended": ("tab:orange", "s", 4.6),
    "detailed": ("tab:green", "^", 3.0),
}
_OTHER_STYLES = [("tab:purple", "D", 5.5), ("tab:brown", "v", 4.0), ("tab:gray", "P", 3.0)]


def plot_eigenvalue_comparison(
    models: Any,
    speeds: ArrayLike | None = None,
    axes: Any = None,
    ylim: tuple[float, float] = (-10.0, 10.0),
    max_markers: int = 51,
) -> Any:
    """Eigenvalues of several models against speed, as Fig. 2 of Edelmann et
    al. (2015) but with the real parts (top) and the positive imaginary parts
    (bottom) on two panels: each model its own colour and hollow marker
    (:data:`MODEL_STYLES`), each mode named once where its branch is drawn;
    modes wholly outside ``ylim`` (the tyre modes) are listed on the figure.

    Parameters
    ----------
    models
        :class:`~bikerider.models.LinearModel` objects.
    speeds
        Speeds [m/s] (default 0 to 10 m/s); markers are drawn at most at
        ``max_markers`` of them, evenly spread, so that they stay apart.
    axes
        Two axes (real, imaginary) to draw on; a new figure when None.
    ylim
        Limits of both panels [1/s].

    Returns the two axes.
    """
    models = list(models)
    if axes is None:
        fig = new_figure((8.5, 7.0))
        fig.set_layout_engine("constrained")
        axes = fig.subplots(2, 1, sharex=True)
    ax_re, ax_im = axes
    fig = ax_re.figure
    named: set[tuple[str, bool]] = set()
    outside: dict[str, list[str]] = {}
    top = 10.0 if speeds is None else float(np.max(np.asarray(speeds, dtype=float)))
    for k, model in enumerate(models):
        colour, marker, size = MODEL_STYLES.get(model.name, _OTHER_STYLES[k % len(_OTHER_STYLES)])
        low = max(model.min_speed, 0.0)
        v = np.linspace(low, 10.0, 401) if speeds is None else np.asarray(speeds, dtype=float)
        v = v[v >= low]
        if v.size > max_markers:
            v = v[np.unique(np.linspace(0, v.size - 1, max_markers).round().astype(int))]
        values = model.eigenvalues(v)
        names = np.asarray(model.mode_names(v), dtype=object)
        hollow = {"ls": "", "marker": marker, "ms": size, "mfc": "none", "mec": colour}
        for mode in dict.fromkeys(names.ravel()):
            mask = names == mode
            re = np.where(mask, values.real, np.nan)
            im = np.where(mask & (values.imag > 0), values.imag, np.nan)
            ax_re.plot(
                np.repeat(v, re.shape[1]), re.ravel(), gid=f"{model.name}:{mode}:re", **hollow
            )
            ax_im.plot(
                np.repeat(v, im.shape[1]), im.ravel(), gid=f"{model.name}:{mode}:im", **hollow
            )
            shown = False
            for ax, data in ((ax_re, re), (ax_im, im)):
                inside = np.isfinite(data) & (data > ylim[0]) & (data < ylim[1])
                if not inside.any():
                    continue
                shown = True
                if (mode, ax is ax_re) in named:
                    continue
                named.add((mode, ax is ax_re))
                # Name the branch at its last point inside the panel.
                i, j = np.argwhere(inside)[-1]
                ax.annotate(
                    str(mode),
                    (float(v[i]), float(data[i, j])),
                    xytext=(4, 4),
                    textcoords="offset points",
                    fontsize="small",
                    # Black, boxed: colours name the models here.
                    color="black",
                    bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8},
                    gid=f"mode:{mode}",
                )
            if not shown:
                outside.setdefault(str(mode), []).append(model.name)
        ax_re.plot([], [], label=f"{model.name} model", **hollow)
    for ax, part in ((ax_re, "real part"), (ax_im, "imaginary part (> 0)")):
        ax.axhline(0.0, color="black", lw=0.6)
        ax.set_ylim(*ylim)
        ax.set_xlim(0.0, top)
        ax.set_ylabel(f"{part} [1/s]")
        ax.grid(True, alpha=0.3)
    ax_im.set_ylim(0.0, ylim[1])
    ax_im.set_xlabel("speed v [m/s]")
    # Above the panels, where it hides no marker (an axes legend, so that
    # tight and constrained layouts both make room for it).
    ax_re.legend(
        loc="lower center",
        bbox_to_anchor=(0.5, 1.0),
        ncol=len(models),
        fontsize="small",
        frameon=False,
    )
    if outside:
        note = "; ".join(f"{mode} ({', '.join(who)})" for mode, who in outside.items())
        ax_im.text(
            0.99,
            0.97,
            f"outside the range shown: {note}",
            transform=ax_im.transAxes,
            ha="right",
            va="top",
            fontsize="small",
            gid="outside",
        )
    fig.suptitle("Eigenvalues of the bicycle–rider models against speed")
    return axes


def plot_zeros_vs_speed(
    speeds: ArrayLike,
    zeros: ArrayLike,
    ax: Axes | None = None,
    title: str | None = None,
) -> Axes:
    """Real (dots) and imaginary (crosses) parts of transfer-function zeros
    against speed; right-half-plane zeros in red.

    Parameters
    ----------
    speeds
        Speeds [m/s], n of them.
    zeros
        Zeros [rad/s] per speed, (n, m) complex padded with NaN, as
        :func:`bikerider.analysis.zeros_vs_speed` returns them.
    title
        Axes title, e.g. the input, output and model.
    """
    v = np.atleast_1d(np.asarray(speeds, dtype=float))
    values = np.asarray(zeros, dtype=complex).reshape(v.size, -1)
    ax = _new_axes(ax)
    for column in values.T:
        rhp = column.real > 0
        ax.plot(v[~rhp], column.real[~rhp], ".", color="tab:blue", ms=3)
        ax.plot(v[rhp], column.real[rhp], ".", color="tab:red", ms=3)
        ax.plot(v, np.abs(column.imag), "x", color="0.5", ms=3)
    ax.plot([], [], ".", color="tab:blue", label="real part, left half plane")
    ax.plot([], [], ".", color="tab:red", label="real part, right half plane")
    ax.plot([], [], "x", color="0.5", label="|imaginary part|")
    ax.axhline(0.0, color="black", lw=0.6)
    ax.set_xlabel("speed v [m/s]")
    ax.set_ylabel("zero [rad/s]")
    if title is not None:
        ax.set_title(title)
    # Room above the zeros for the legend, so that it covers none.
    ax.margins(y=0.35)
    ax.legend(fontsize="small", loc="upper right")
    ax.grid(True, alpha=0.3)
    return ax


def plot_bode(
    responses: Mapping[str, Bode],
    axes: Any = None,
    title: str | None = None,
) -> Any:
    """Bode magnitude and phase of several frequency responses, one line each,
    labelled by the keys of ``responses`` (e.g. ``{"4 m/s": analysis.bode(model,
    "steer_torque", "roll", 4.0)}``): magnitude [dB] above, unwrapped phase
    [deg] below, against angular frequency [rad/s]."""
    if axes is None:
        axes = new_figure((7.0, 6.0)).subplots(2, 1, sharex=True)
    for label, data in responses.items():
        axes[0].semilogx(data.omega, data.magnitude_db, label=label)
        axes[1].semilogx(data.omega, data.phase_deg)
    axes[0].set_ylabel("magnitude [dB]")
    axes[1].set_ylabel("phase [deg]")
    axes[1].set_xlabel("angular frequency ω [rad/s]")
    if title is not None:
        axes[0].set_title(title)
    axes[0].legend(fontsize="small")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
    return axes


def plot_bandwidth(limits: Any, ax: Axes | None = None) -> Axes:
    """Crossover bounds per loop against speed: solid the lower bound from
    unstable poles (2p), dashed the upper bound from RHP zeros (z/2); a marker
    where the two conflict."""
    ax = _new_axes(ax)
    loops = list(dict.fromkeys((lim.input, lim.output) for lim in limits))
    for k, loop in enumerate(loops):
        rows = [lim for lim in limits if (lim.input, lim.output) == loop]
        v = np.array([lim.speed for lim in rows])
        lower = np.array([lim.lower for lim in rows])
        upper = np.array([lim.upper for lim in rows])
        colour = f"C{k}"
        label = f"{loop[0]} → {loop[1]}"
        # Loops often share a bound (the same unstable pole): each later loop
        # is drawn thinner, so that coinciding lines stay visible.
        width = max(0.8, 3.2 - 1.1 * k)
        ax.plot(v, lower, "-", color=colour, lw=width, label=f"{label}: lower 2p")
        if np.isfinite(upper).any():
            ax.plot(
                v,
                np.where(np.isfinite(upper), upper, np.nan),
                "--",
                color=colour,
                lw=width,
                label=f"{label}: upper z/2",
            )
        conflict = lower > upper
        ax.plot(
            v[conflict],
            lower[conflict],
            "o",
            color=colour,
            ms=3 + 2.5 * (len(loops) - k),
            mfc="none",
        )
    ax.set_xlabel("speed v [m/s]")
    ax.set_ylabel("crossover frequency bound [rad/s]")
    ax.set_title("Bandwidth limits (circles: bounds conflict)")
    ax.legend(fontsize="x-small")
    ax.grid(True, alpha=0.3)
    return ax


def plot_controllability(result: Any, modes: Any = None, axes: Any = None) -> Any:
    """Hamdan–Nayfeh modal controllability angles against speed, one panel per
    input, one line per mode (0°: fully controllable, 90°: not at all)."""
    inputs = result.inputs
    if axes is None:
        axes = new_figure((4.5 * len(inputs), 4.0)).subplots(1, len(inputs), sharey=True)
    axes = np.atleast_1d(axes)
    names = modes or list(dict.fromkeys(n for row in result.mode_names for n in row))
    for j, (ax, name) in enumerate(zip(axes, inputs, strict=True)):
        for mode in names:
            angles = result.mode_angles(mode)[:, j]
            ax.plot(result.speeds, angles, color=MODE_COLOURS.get(mode, "black"), label=mode)
        ax.set_title(name)
        ax.set_xlabel("speed v [m/s]")
        ax.set_ylim(0, 92)  # a mode at 90° stays clear of the frame
        ax.set_yticks(range(0, 91, 10))
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("angle between mode and input [deg]")
    axes[0].legend(fontsize="small")
    return axes


# The run figure ----------------------------------------------------------------

#: Labels of the run figure's axes: runs drawn later onto the same figure find
#: their panels by these.
RUN_PANELS: tuple[str, ...] = (
    "run:path",
    "run:torque",
    "run:steer",
    "run:roll",
    "run:lateral_deviation",
)
#: Unit of the lateral deviation and other path-tracking lengths in figures,
#: and its factor from metres: centimetres, as the command line's summary.
DEVIATION_UNIT: tuple[str, float] = ("cm", 100.0)
#: Segment starts closer than this fraction of the path (or of the run's
#: duration) share one label.
_LABEL_SPACING = 0.04
#: The ground plane is drawn to scale unless the path's lateral extent is below
#: this fraction of its length.
_SCALE_RATIO = 0.05


@dataclass
class _RunFigure:
    """What a run figure holds beyond its artists: the runs' descriptions for
    the title, and the reference paths drawn (one per geometry)."""

    titles: list[tuple[str, str, float]]
    references: dict[tuple[Any, ...], tuple[Any, float]]
    marked_times: set[tuple[str, float]]


# Keyed by figure, dropped with it.
_RUN_FIGURES: weakref.WeakKeyDictionary[Any, _RunFigure] = weakref.WeakKeyDictionary()


def _run_axes(fig: Figure) -> dict[str, Axes]:
    """The run figure's panels on ``fig``: found by label when ``fig`` holds
    them, else laid out: the path on the left, four time histories on the
    right sharing the time axis."""
    found = {str(ax.get_label()): ax for ax in fig.axes if ax.get_label() in RUN_PANELS}
    if len(found) == len(RUN_PANELS):
        return found
    if found:
        raise ValueError(
            f"fig holds only some of the run figure's panels ({', '.join(sorted(found))}); "
            "pass a new figure or one drawn by plot_runs"
        )
    grid = fig.add_gridspec(4, 2, width_ratios=[1.0, 1.25])
    axes = {"run:path": fig.add_subplot(grid[:, 0], label="run:path")}
    first = None
    for row, name in enumerate(RUN_PANELS[1:]):
        ax = fig.add_subplot(grid[row, 1], sharex=first, label=name)
        first = first or ax
        axes[name] = ax
    return axes


def _manoeuvre_text(run: SimulationResult) -> str:
    """The manoeuvre in words, with the radius and direction of a final arc."""
    path = run.path
    text = path.description or "path"
    sections = path.sections
    if sections and sections[-1].kind == "arc":
        kappa = float(path.curvature(sections[-1].start + 0.5 * sections[-1].length))
        if kappa != 0.0:
            side = "right" if kappa > 0 else "left"
            text += f" (R = {1.0 / abs(kappa):.3g} m, {side})"
    return text[:1].upper() + text[1:]


def _plant_text(run: SimulationResult) -> str:
    plant = getattr(run, "plant", None)
    return "plant unknown" if plant is None else f"{plant.name} model"


def _planner_text(run: SimulationResult) -> str:
    """The plant with the model the rider plans on: what decides whether
    prediction cancels the delay."""
    plant = getattr(run, "plant", None)
    internal = getattr(run, "internal_model", None)
    model = getattr(run, "rider_model", "lq_preview")
    if plant is not None and model != "lq_preview":
        return f"{plant.name} model, {RIDER_LABELS.get(model, model)}"
    if plant is None or internal is None:
        return _plant_text(run)
    if getattr(run, "exact_internal_model", False):
        planned = "rider plans on an exact copy"
    elif run.internal_model_source == "rider":
        planned = f"rider plans on a {internal.name} model of its own"
    else:
        planned = "rider plans on its Whipple reduction"
    return f"{plant.name} model ({planned})"


def _reached(run: SimulationResult, s: float) -> float | None:
    """Time at which the rider's foot point on the path first reaches arc
    length ``s`` [s] (linear between samples), or None if it never does."""
    arc = np.asarray(run.arc_length, dtype=float)
    after = np.flatnonzero(arc >= s)
    if after.size == 0:
        return None
    i = int(after[0])
    if i == 0:
        return float(run.time[0])
    a0, a1 = arc[i - 1], arc[i]
    w = 0.0 if a1 == a0 else (s - a0) / (a1 - a0)
    return float(run.time[i - 1] + w * (run.time[i] - run.time[i - 1]))


def _geometry(run: SimulationResult) -> tuple[Any, ...]:
    """A key that is equal for paths with the same start and segment starts
    (the same manoeuvre ridden at different speeds differs only in the length
    of its last segment)."""
    x, y, heading = (float(v[0]) for v in run.path.pose([0.0]))
    starts = tuple((sec.kind, round(sec.start, 9)) for sec in run.path.sections)
    return (round(x, 9), round(y, 9), round(heading, 12), starts)


def _draw_reference(axes: dict[str, Axes], state: _RunFigure, run: SimulationResult) -> None:
    """The reference path up to just beyond the run (extended when a longer
    run on the same geometry comes), and a marker where each segment after the
    first begins."""
    ax = axes["run:path"]
    key = _geometry(run)
    end = min(float(run.arc_length[-1]) + 2.0, run.path.length)
    previous = state.references.get(key)
    if previous is not None and previous[1] >= end:
        return
    s = np.linspace(0.0, end, max(2, int(math.ceil(end / 0.1)) + 1))
    px, py, _ = run.path.pose(s)
    if previous is not None:
        line = previous[0]
        line.set_data(py, px)
    else:
        # Ground plane seen from above with Y to the right: plot (Y, X).
        (line,) = ax.plot(
            py, px, "k--", lw=1.0, label="reference path" if not state.references else None
        )
    state.references[key] = (line, end)
    labelled = -math.inf
    for section in run.path.sections[1:]:
        if section.start > end or (previous is not None and section.start <= previous[1]):
            continue
        mx, my, _ = run.path.pose([section.start])
        ax.plot(
            my,
            mx,
            "o",
            ms=7,
            mfc="white",
            mec="black",
            mew=1.2,
            zorder=5,
            gid=f"section:{section.kind}",
        )
        # Segments closer than a label's height (the lane changes' blends: a
        # few metres each) keep their markers and share the first one's label.
        if section.start - labelled < _LABEL_SPACING * end:
            continue
        labelled = section.start
        ax.annotate(
            f"{section.kind} begins",
            (float(my[0]), float(mx[0])),
            xytext=(10, -4),
            textcoords="offset points",
            fontsize="small",
        )


def _draw_run(
    axes: dict[str, Axes], state: _RunFigure, run: SimulationResult, label: str | None
) -> None:
    k = len(state.titles)
    colour = f"C{k % 10}"
    state.titles.append((_manoeuvre_text(run), _planner_text(run), float(run.speed)))
    m = run.metrics
    unit, factor = DEVIATION_UNIT
    if label is None:
        label = f"{_plant_text(run)}, {run.speed:g} m/s"
    label += f" ({m.status}; max |e_y| = {factor * m.max_lateral_deviation:.3g} {unit})"
    _draw_reference(axes, state, run)
    # Every line of run k carries gid "run:k", so that a run's artists can be
    # found again (and counted).
    # Each later run a little thinner, so that where runs agree the earlier
    # ones show as a rim around the later ones instead of vanishing under them.
    width = max(0.9, 2.4 - 0.6 * k)
    style: dict[str, Any] = {"color": colour, "lw": width, "gid": f"run:{k}"}
    axes["run:path"].plot(run.y, run.x, label=label, **style)
    t = run.time
    axes["run:torque"].plot(t, run.torque("steer_torque"), **style)
    if "lean_torque" in run.input_names:
        axes["run:torque"].plot(t, run.torque("lean_torque"), "--", **style)
    if "steer" in run.state_names:
        axes["run:steer"].plot(t, np.degrees(run.state("steer")), **style)
    if "roll" in run.state_names:
        axes["run:roll"].plot(t, np.degrees(run.state("roll")), **style)
    if "lean" in run.state_names:
        axes["run:roll"].plot(t, np.degrees(run.state("lean")), "--", **style)
    axes["run:lateral_deviation"].plot(t, factor * run.lateral_deviation, **style)
    # A lateral force pulse (straight_with_impulse): shaded while it acts.
    pushed = np.flatnonzero(np.asarray(run.disturbance) != 0.0)
    if pushed.size:
        start, stop = float(t[pushed[0]]), float(t[min(pushed[-1] + 1, t.size - 1)])
        for name in RUN_PANELS[1:]:
            axes[name].axvspan(start, stop, color=colour, alpha=0.2, lw=0, gid=f"impulse:{k}")
        force = float(np.asarray(run.disturbance)[pushed[0]])
        axes["run:torque"].annotate(
            f"lateral impulse {force:g} N",
            (start, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(0, 2),
            textcoords="offset points",
            va="bottom",
            fontsize="small",
            color=colour,
        )
    # Where the rider reaches the start of each segment after the first.
    labelled = -math.inf
    for section in run.path.sections[1:]:
        when = _reached(run, section.start)
        if when is None:
            continue
        for name in RUN_PANELS[1:]:
            axes[name].axvline(
                when, color=colour, ls=":", lw=1.0, gid=f"section:{section.kind}:{k}"
            )
        # One label per segment start and time (to 10 ms): runs that reach it
        # together share it.
        key = (section.kind, round(when, 2))
        crowded = when - labelled < _LABEL_SPACING * float(t[-1])
        if key not in state.marked_times and not crowded:
            labelled = when
            state.marked_times.add(key)
            # Above the top panel, where it hides no curve.
            axes["run:torque"].annotate(
                section.kind,
                (when, 1.0),
                xycoords=("data", "axes fraction"),
                xytext=(0, 2),
                textcoords="offset points",
                # Alternate sides, so that two runs reaching different
                # segments at the same time keep their labels apart.
                ha="right" if k % 2 == 0 else "left",
                va="bottom",
                rotation=90,
                fontsize="small",
                color=colour,
            )


def _finish_run_figure(fig: Figure, axes: dict[str, Axes], state: _RunFigure) -> None:
    """Title, labels and legends from every run drawn so far."""
    manoeuvres = list(dict.fromkeys(a for a, _, _ in state.titles))
    plants = list(dict.fromkeys(b for _, b, _ in state.titles))
    speeds = list(dict.fromkeys(c for _, _, c in state.titles))
    # Manoeuvre and speed on the first line, the plants (with what the rider
    # plans on) on the second, each plant on a line of its own when they differ.
    fig.suptitle(
        f"{' / '.join(manoeuvres)} at v = {' / '.join(f'{v:g}' for v in speeds)} m/s\n"
        + "\n".join(plants)
    )
    ax = axes["run:path"]
    ax.set_xlabel("Y, to the right [m]")
    ax.set_ylabel("X, forward [m]")
    # True to scale, unless the path is so long and narrow (HumanControl's
    # 2 m lane change over 250 m) that its lateral motion would vanish.
    xs = np.concatenate([np.asarray(ln.get_xdata(), float) for ln in ax.lines])
    ys = np.concatenate([np.asarray(ln.get_ydata(), float) for ln in ax.lines])
    lateral, forward = float(np.ptp(xs)), float(np.ptp(ys))
    if lateral >= _SCALE_RATIO * max(forward, lateral):
        ax.set_aspect("equal", adjustable="datalim")
    else:
        ax.set_xlabel("Y, to the right [m] (not to scale)")
    handles, labels = ax.get_legend_handles_labels()
    from matplotlib.lines import Line2D

    if any(str(line.get_gid()).startswith("section:") for line in ax.lines):
        handles.append(Line2D([], [], ls="", marker="o", ms=7, mfc="white", mec="black"))
        labels.append("segment begins (dotted lines: when reached)")
    # Above the path, where it covers none of it; it names the panel too.
    ax.legend(
        handles,
        labels,
        loc="lower center",
        bbox_to_anchor=(0.5, 1.0),
        fontsize="small",
        title="rear contact point in the ground plane",
        title_fontsize="small",
    )
    unit, _ = DEVIATION_UNIT
    texts = {
        "run:torque": "steer torque\nT_δ [N m]",
        "run:steer": "steer angle\nδ [deg]",
        "run:roll": "roll angle\nφ [deg]",
        "run:lateral_deviation": f"lateral deviation\ne_y [{unit}]",
    }
    for name, text in texts.items():
        axes[name].set_ylabel(text)
        axes[name].grid(True, alpha=0.3)
        axes[name].axhline(0.0, color="black", lw=0.5)
    # A second channel (lean torque, torso lean) is drawn dashed: say which is which.
    for name, solid, dashed, text in (
        ("run:torque", "steer torque", "lean torque", "steer, lean\ntorque [N m]"),
        ("run:roll", "roll", "torso lean", "roll φ,\ntorso lean [deg]"),
    ):
        if any(line.get_linestyle() == "--" for line in axes[name].lines):
            axes[name].legend(
                [Line2D([], [], color="0.3"), Line2D([], [], color="0.3", ls="--")],
                [solid, dashed],
                loc="best",
                fontsize="small",
            )
            axes[name].set_ylabel(text)
    for name in RUN_PANELS[1:-1]:
        axes[name].tick_params(labelbottom=False)
    axes["run:lateral_deviation"].set_xlabel("time t [s]")
    axes["run:lateral_deviation"].set_title(
        "positive: right of the path", fontsize="small", loc="right"
    )
    from matplotlib.layout_engine import ConstrainedLayoutEngine

    # A figure laid out by constrained layout keeps it; any other is laid out
    # tightly now (as the command line's writer does after drawing).
    if not isinstance(fig.get_layout_engine(), ConstrainedLayoutEngine):
        fig.tight_layout()


def plot_runs(
    runs: Iterable[SimulationResult],
    labels: Sequence[str | None] | None = None,
    fig: Figure | None = None,
) -> Figure:
    """Several runs overlaid on one figure: the rear contact point's path in
    the ground plane with the reference (left), and steer torque [N m], steer
    angle [deg], roll angle [deg] (torso lean dashed) and lateral deviation
    [cm] against time [s] (right), one colour per run.

    The start of each segment after the first (the clothoid, the arc) is
    marked on the path and as a dotted vertical line at the time the rider
    reaches it. The title names the manoeuvre, the plant and the speed; the
    legend names each run (``labels``, default its plant and speed) with its
    status and largest lateral deviation.

    Parameters
    ----------
    runs
        :class:`~bikerider.simulate.SimulationResult` objects.
    labels
        One legend label per run (None: plant and speed).
    fig
        A new figure (None) or one this function (or
        :meth:`~bikerider.simulate.SimulationResult.plot`) drew before: the runs
        are added to it, in the next colours.
    """
    runs = list(runs)
    if not runs:
        raise ValueError("runs is empty: give at least one SimulationResult")
    for i, run in enumerate(runs):
        # Duck-typed: this module imports nothing of bikerider.
        if not all(hasattr(run, a) for a in ("path", "time", "arc_length", "metrics", "speed")):
            raise TypeError(f"runs[{i}] = {run!r:.80}: must be a SimulationResult")
    names = [None] * len(runs) if labels is None else list(labels)
    if len(names) != len(runs):
        raise ValueError(f"labels: {len(names)} given for {len(runs)} runs")
    for i, name in enumerate(names):
        if name is not None and not isinstance(name, str):
            raise TypeError(f"labels[{i}] = {name!r:.80}: must be a string or None")
    if fig is None:
        fig = new_figure((12.0, 8.0))
    axes = _run_axes(fig)
    state = _RUN_FIGURES.setdefault(fig, _RunFigure([], {}, set()))
    for run, label in zip(runs, names, strict=True):
        _draw_run(axes, state, run, label)
    _finish_run_figure(fig, axes, state)
    return fig


#: Handling-quality levels' upper bounds (Hess, Moore & Hubbard 2012; the core's
#: ``HANDLING_LEVEL_BOUNDS``, repeated here because this module imports nothing
#: of bikerider and checked equal to it by the tests).
_HQM_LEVELS = (5.0, 8.0)
_LEVEL_COLOURS = ("tab:green", "tab:orange", "tab:red")


def _level_bands(ax: Axes, top: float, horizontal: bool = True) -> None:
    edges = [0.0, _HQM_LEVELS[0], _HQM_LEVELS[1], max(top, _HQM_LEVELS[1] * 1.25)]
    for level, (lo, hi) in enumerate(zip(edges[:-1], edges[1:], strict=True), start=1):
        ax.axhspan(lo, hi, color=_LEVEL_COLOURS[level - 1], alpha=0.08, lw=0)
        ax.text(
            0.99,
            min(hi, top) - 0.02 * top if hi < top else lo + 0.02 * top,
            f"level {level}",
            transform=ax.get_yaxis_transform(),
            ha="right",
            va="top" if hi < top else "bottom",
            fontsize="small",
            color=_LEVEL_COLOURS[level - 1],
        )
    for bound in _HQM_LEVELS:
        ax.axhline(bound, color="0.4", lw=0.8, ls="--")


def plot_handling_quality(results: Any, ax: Axes | None = None, labels: Any = None) -> Axes:
    """The handling-quality metric against frequency, one line per result (a
    :class:`~bikerider.crossover.HandlingQuality` or a sequence of them), its
    peak marked, with the level bounds 5 and 8 drawn (Hess et al. 2012)."""
    items = [results] if hasattr(results, "magnitude") else list(results)
    if not items:
        raise ValueError("results is empty: give at least one HandlingQuality")
    names = [None] * len(items) if labels is None else list(labels)
    if len(names) != len(items):
        raise ValueError(f"labels: {len(names)} given for {len(items)} results")
    ax = _new_axes(ax)
    top = 0.0
    for item, name in zip(items, names, strict=True):
        label = name if name is not None else f"{item.speed:g} m/s"
        (line,) = ax.plot(item.frequencies, item.magnitude, label=label)
        ax.plot([item.peak_frequency], [item.peak], "o", color=line.get_color(), ms=4)
        top = max(top, float(np.nanmax(item.magnitude)), item.peak)
    ax.set_ylim(0.0, 1.1 * max(top, _HQM_LEVELS[1] * 1.1))
    _level_bands(ax, ax.get_ylim()[1])
    ax.set_xlabel("angular frequency ω [rad/s]")
    ax.set_ylabel("handling-quality metric HQM [-]")
    ax.set_title("Crossover rider: handling-quality metric (Hess et al. 2012)")
    ax.legend(fontsize="small", loc="upper left")
    ax.grid(True, alpha=0.3)
    return ax


def plot_handling_vs_speed(result: Any, ax: Axes | None = None, label: str | None = None) -> Axes:
    """The metric's peak against speed (a
    :class:`~bikerider.crossover.HandlingVsSpeed`), on the level bands; speeds
    whose design failed are left out and marked along the bottom."""
    ax = _new_axes(ax)
    speeds = np.asarray(result.speeds, float)
    peaks = np.asarray(result.peaks, float)
    ok = np.isfinite(peaks)
    top = 1.1 * max(float(np.nanmax(peaks)) if ok.any() else 0.0, _HQM_LEVELS[1] * 1.1)
    ax.set_ylim(0.0, top)
    _level_bands(ax, top)
    ax.plot(speeds[ok], peaks[ok], "o-", ms=3, label=label or "HQM peak")
    if (~ok).any():
        ax.plot(
            speeds[~ok], np.zeros((~ok).sum()), "x", color="k", clip_on=False, label="no design"
        )
    ax.set_xlabel("speed v [m/s]")
    ax.set_ylabel("peak of HQM [-]")
    ax.set_title("Crossover rider: handling quality against speed")
    ax.legend(fontsize="small", loc="upper right")
    ax.grid(True, alpha=0.3)
    return ax


#: Line style of each rider in :func:`plot_rider_comparison`, by
#: :attr:`~bikerider.simulate.SimulationResult.rider_model`.
RIDER_STYLES: dict[str, dict[str, Any]] = {
    "lq_preview": {"color": "tab:blue", "ls": "-", "lw": 1.8},
    "crossover": {"color": "tab:red", "ls": "--", "lw": 1.8},
    "none": {"color": "0.4", "ls": ":", "lw": 1.2},
}
#: Legend text of each rider.
RIDER_LABELS: dict[str, str] = {
    "lq_preview": "LQ preview rider (Edelmann et al. 2015)",
    "crossover": "crossover rider (Hess et al. 2012)",
    "none": "no rider",
}


def plot_rider_comparison(
    runs: Iterable[SimulationResult],
    fig: Figure | None = None,
    notes: Mapping[float, str] | None = None,
) -> Figure:
    """Riders side by side: one column per speed, with the rear contact's path
    (the reference dashed black), the applied steer torque [N m] and the
    lateral deviation [cm] against time, each rider in its own style (:data:`RIDER_STYLES`). Runs of
    the same rider and speed may not repeat; ``notes`` adds a line under a
    column's title (per speed, e.g. the loops' crossover frequencies).

    Positions are in the path's starting frame (X along the path's initial
    heading, Y to its right), which for a lane change is the lane's axis; the
    panel is to scale unless the path is long and narrow."""
    runs = list(runs)
    if not runs:
        raise ValueError("runs is empty: give at least one SimulationResult")
    columns: dict[float, list[Any]] = {}
    for i, run in enumerate(runs):
        if not all(hasattr(run, a) for a in ("path", "time", "rider_model", "speed", "x", "y")):
            raise TypeError(f"runs[{i}] = {run!r:.80}: must be a SimulationResult")
        column = columns.setdefault(float(run.speed), [])
        if any(other.rider_model == run.rider_model for other in column):
            raise ValueError(
                f"runs[{i}]: a second {run.rider_model} run at {run.speed:g} m/s; "
                "give one run per rider and speed"
            )
        column.append(run)
    if fig is None:
        fig = new_figure((4.2 * len(columns) + 1.0, 8.5))
    grid = fig.subplots(3, len(columns), squeeze=False)
    unit, factor = DEVIATION_UNIT
    seen: dict[str, Any] = {}
    for j, (speed, column) in enumerate(sorted(columns.items())):
        top, middle, bottom = grid[0, j], grid[1, j], grid[2, j]
        x0, y0, heading = (float(v[0]) for v in column[0].path.pose([0.0]))
        c, s = math.cos(heading), math.sin(heading)
        end = max(float(run.arc_length[-1]) for run in column)
        arc = np.linspace(0.0, min(end + 2.0, column[0].path.length), 2000)
        px, py, _ = column[0].path.pose(arc)
        top.plot(c * (px - x0) + s * (py - y0), -s * (px - x0) + c * (py - y0), "k--", lw=1.0)
        for run in column:
            style = RIDER_STYLES.get(run.rider_model, RIDER_STYLES["none"])
            dx, dy = np.asarray(run.x) - x0, np.asarray(run.y) - y0
            (line,) = top.plot(c * dx + s * dy, -s * dx + c * dy, **style)
            middle.plot(run.time, run.torque("steer_torque"), **style)
            bottom.plot(run.time, factor * np.asarray(run.lateral_deviation), **style)
            seen.setdefault(run.rider_model, line)
        title = f"{_manoeuvre_text(column[0])}, v = {speed:g} m/s"
        if notes is not None and speed in notes:
            title += "\n" + notes[speed]
        top.set_title(title, fontsize="medium")
        top.set_xlabel("X, forward [m]")
        # To scale unless the path is long and narrow (as the run figure).
        reference = top.lines[0]
        forward = float(np.ptp(reference.get_xdata()))
        lateral = float(np.ptp(reference.get_ydata()))
        if lateral >= _SCALE_RATIO * max(forward, lateral):
            top.set_aspect("equal", adjustable="datalim")
        else:
            top.set_ylabel("Y, to the right [m]\n(not to scale)")
        # Y to the right of travel along X, which runs left to right: downwards.
        top.invert_yaxis()
        bottom.set_xlabel("time t [s]")
        for ax in (middle, bottom):
            ax.axhline(0.0, color="black", lw=0.5)
            ax.grid(True, alpha=0.3)
        top.grid(True, alpha=0.3)
        if j == 0:
            if not top.get_ylabel():
                top.set_ylabel("Y, to the right [m]")
            middle.set_ylabel("steer torque T_δ [N m]")
            bottom.set_ylabel(f"lateral deviation e_y [{unit}]\n(rear contact, + right)")
    fig.legend(
        [*seen.values(), grid[0, 0].lines[0]],
        [*(RIDER_LABELS.get(name, name) for name in seen), "reference path"],
        loc="lower center",
        ncol=len(seen) + 1,
        fontsize="small",
    )
    plant = _plant_text(column[0])
    fig.suptitle(f"{plant[:1].upper() + plant[1:]}: two riders side by side")
    fig.tight_layout(rect=(0.0, 0.04, 1.0, 1.0))
    return fig
