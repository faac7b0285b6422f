"""Figures (needs matplotlib: ``pip install 'bikerider[plot]'``)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

    from .models import LinearModel

__all__ = ["MODE_COLOURS", "plot_eigenvalues"]

#: One colour per mode name, shared by every figure.
MODE_COLOURS: dict[str, str] = {
    "weave": "tab:blue",
    "capsize": "tab:red",
    "caster": "tab:green",
    "lean": "tab:purple",
    "tyre": "tab:brown",
    "oscillatory": "tab:gray",
}


def _pyplot() -> Any:
    try:
        import matplotlib.pyplot as plt
    except ImportError:  # pragma: no cover - depends on the environment
        raise ImportError("plotting needs matplotlib: pip install 'bikerider[plot]'") from None
    return plt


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
        Speeds [m/s]; default 0–10 m/s in 501 points.
    ax
        Axes to draw on; a new figure when None.
    ylim
        Limits of the eigenvalue axis [1/s] (fast modes fall outside, as in the
        paper's figure); None for automatic.
    """
    plt = _pyplot()
    v = np.linspace(0.0, 10.0, 501) if speeds is None else np.asarray(speeds, dtype=float)
    if ax is None:
        _, ax = plt.subplots(figsize=(7.0, 4.5))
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
