"""Figures (needs matplotlib: ``pip install 'bikerider[plot]'``).

Every function draws on the axes it is given, or on a new
:class:`matplotlib.figure.Figure` that is not registered with pyplot, and
returns the axes; none calls ``matplotlib.use`` or changes the backend. Show
a figure in a notebook by returning ``ax.figure``, or save it with
``ax.figure.savefig(path)``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .models import LinearModel

__all__ = [
    "MODE_COLOURS",
    "headless_pyplot",
    "new_figure",
    "plot_bandwidth",
    "plot_bode",
    "plot_controllability",
    "plot_eigenvalue_comparison",
    "plot_eigenvalues",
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
    missing. Kept for ``cli_simulate``; new code writes figures with
    :func:`bikerider.clitools.save_figure`, which needs no pyplot. The backend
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
    ax = _new_axes(ax, (7.0, 4.5))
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
    ax.legend(loc="lower left", fontsize="small", ncol=2)
    ax.grid(True, alpha=0.3)
    return ax


def plot_eigenvalue_comparison(
    models: Any,
    speeds: ArrayLike | None = None,
    ax: Axes | None = None,
    ylim: tuple[float, float] = (-10.0, 10.0),
) -> Axes:
    """Real (solid) and imaginary (dashed) parts of the eigenvalues of several
    models against speed on shared axes, one colour per model (as Fig. 2 of
    Edelmann et al. 2015); fast modes fall outside ``ylim``."""
    ax = _new_axes(ax, (8.0, 5.0))
    for k, model in enumerate(models):
        low = max(model.min_speed, 0.0)
        v = np.linspace(low, 10.0, 401) if speeds is None else np.asarray(speeds, dtype=float)
        v = v[v >= low]
        values = model.eigenvalues(v)
        colour = f"C{k}"
        for column in values.T:
            ax.plot(v, column.real, ".", color=colour, ms=1.5)
            positive = np.where(column.imag > 0, column.imag, np.nan)
            ax.plot(v, positive, "x", color=colour, ms=2.0, alpha=0.6)
        ax.plot([], [], "-", color=colour, lw=3, label=model.name)
    ax.plot([], [], "k.", label="real part")
    ax.plot([], [], "kx", label="imaginary part")
    ax.axhline(0.0, color="black", lw=0.6)
    ax.set_ylim(*ylim)
    ax.set_xlim(0.0, 10.0 if speeds is None else float(np.max(speeds)))
    ax.set_xlabel("speed v [m/s]")
    ax.set_ylabel("eigenvalue [1/s]")
    ax.set_title("Eigenvalues of the bicycle–rider models")
    ax.legend(fontsize="small", loc="lower left")
    ax.grid(True, alpha=0.3)
    return ax


def plot_zeros_vs_speed(
    model: LinearModel,
    input: str,
    output: str,
    speeds: ArrayLike | None = None,
    ax: Axes | None = None,
) -> Axes:
    """Real (dots) and imaginary (crosses) parts of the zeros from ``input`` to
    ``output`` against speed; right-half-plane zeros in red."""
    from .analysis import zeros_vs_speed

    v = np.linspace(0.5, 10.0, 96) if speeds is None else np.asarray(speeds, dtype=float)
    ax = _new_axes(ax)
    zeros = zeros_vs_speed(model, input, output, v)
    for column in zeros.T:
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
    ax.set_title(f"Zeros of {input} → {output} ({model.name})")
    ax.legend(fontsize="small")
    ax.grid(True, alpha=0.3)
    return ax


def plot_bode(
    model: LinearModel,
    input: str,
    output: str,
    speeds: ArrayLike = (2.0, 4.0, 6.0),
    axes: Any = None,
) -> Any:
    """Bode magnitude and phase from ``input`` to ``output`` at a few speeds."""
    from .analysis import bode

    if axes is None:
        axes = new_figure((7.0, 6.0)).subplots(2, 1, sharex=True)
    for v in np.atleast_1d(np.asarray(speeds, dtype=float)):
        data = bode(model, input, output, float(v))
        axes[0].semilogx(data.omega, data.magnitude_db, label=f"{v:g} m/s")
        axes[1].semilogx(data.omega, data.phase_deg)
    axes[0].set_ylabel("magnitude [dB]")
    axes[1].set_ylabel("phase [deg]")
    axes[1].set_xlabel("angular frequency [rad/s]")
    axes[0].set_title(f"{input} → {output} ({model.name})")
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
        ax.plot(v, lower, "-", color=colour, label=f"{label}: lower 2p")
        if np.isfinite(upper).any():
            ax.plot(
                v,
                np.where(np.isfinite(upper), upper, np.nan),
                "--",
                color=colour,
                label=f"{label}: upper z/2",
            )
        conflict = lower > upper
        ax.plot(v[conflict], lower[conflict], "o", color=colour, ms=4, mfc="none")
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
        ax.set_ylim(0, 90)
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("angle between mode and input [deg]")
    axes[0].legend(fontsize="small")
    return axes
