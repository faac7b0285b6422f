"""The figure of docs/crossover_loop.rst: the lane change and the curve entry at 5 m/s on the
benchmark Whipple bicycle, ridden by the crossover rider and by the paper's rider (rear
contact in the ground plane). Run from the repository root:
``python docs/crossover_loop_figure.py``."""

import numpy as np
from matplotlib.figure import Figure

from bikerider import WhippleModel
from bikerider.crossover import CrossoverRider
from bikerider.paths import curve_entry, lane_change
from bikerider.rider import Rider
from bikerider.simulate import simulate

fig = Figure(figsize=(11, 4.4))
left, right = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.4, 1]})
for ax, title, m, ground in [
    (left, "lane change, 2 m over 20 m", lane_change(speed=5.0), False),
    (right, "curve entry, R = 15 m", curve_entry(speed=5.0), True),
]:
    runs = [
        ("crossover (Hess, Moore & Hubbard 2012)", simulate(WhippleModel(), CrossoverRider(), m)),
        ("lq_preview (Edelmann, Haudum & Plöchl 2015)", simulate(WhippleModel(), Rider(), m)),
    ]
    end = runs[0][1].arc_length[-1]
    x, y, _ = m.path.pose(np.linspace(0.0, end, 600))
    if ground:
        ax.plot(y, x, "k--", lw=1, label="path")
        for label, r in runs:
            ax.plot(
                r.y,
                r.x,
                lw=1.6,
                label=f"{label}: max |e_y| {100 * r.metrics.max_lateral_deviation:.1f} cm",
            )
        ax.set_xlabel("Y, to the right [m]")
        ax.set_ylabel("X, forward [m]")
        ax.set_aspect("equal", adjustable="datalim")
    else:
        ax.plot(x, y, "k--", lw=1, label="path")
        for label, r in runs:
            ax.plot(
                r.x,
                r.y,
                lw=1.6,
                label=f"{label}: max |e_y| {100 * r.metrics.max_lateral_deviation:.1f} cm",
            )
        ax.set_xlabel("X, forward [m]")
        ax.set_ylabel("Y, to the right [m]")
        ax.invert_yaxis()
    ax.set_title(f"{title}: benchmark Whipple, 5 m/s, rear contact", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")
fig.tight_layout()
fig.savefig("docs/crossover_loop.png", dpi=90)
