"""The widest self-stable speed range over head angle and fork offset
=====================================================================

Study (1) of ``docs/design.rst``: the width of the benchmark bicycle's
self-stable speed range (capsize speed − weave speed, Meijaard et al. 2007)
over head angle 60–80° and fork offset 0–0.08 m, the front frame turned with
the steer axis (:func:`bikerider.design.with_geometry`). A coarse grid of
:func:`bikerider.optimise.grid_search` is drawn as a contour map with dashed
lines of equal trail; the optimum of :func:`bikerider.optimise.optimise`
(differential evolution) is the star, the benchmark bicycle the dot. The width
grows with the trail, so the optimum is the corner of slackest head and least
offset. The script prints both answers and the speed ranges.
"""

import math

import numpy as np
from matplotlib.figure import Figure

from bikerider import WhippleModel, WhippleParameters, design, optimise

bench = WhippleParameters.benchmark()
space = design.DesignSpace(
    bench,
    {"head_angle": (math.radians(60.0), math.radians(80.0)), "fork_offset": (0.0, 0.08)},
)
width = optimise.Objective("stable_range_width", "maximise")
grid = optimise.grid_search(space, width, [11, 9])
best = optimise.optimise(space, width, seed=3, maxiter=30, popsize=8)

heads = np.degrees(grid.grid[0])
offsets = grid.grid[1]
lam = np.radians(90.0 - heads)[:, None]
trail = (bench.rF * np.sin(lam) - offsets[None, :]) / np.cos(lam)

fig = Figure(figsize=(7.0, 5.0), layout="constrained")
ax = fig.subplots()
filled = ax.contourf(offsets, heads, grid.grid_values, levels=14, cmap="viridis")
fig.colorbar(filled, ax=ax, label="stable speed range width [m/s]")
lines = ax.contour(
    offsets,
    heads,
    trail,
    levels=[0.0, 0.05, 0.1, 0.15, 0.2],
    colors="white",
    linestyles="--",
    linewidths=0.8,
)
ax.clabel(lines, fmt=lambda c: f"c = {c:.2f} m", fontsize=8)
g0 = design.geometry(bench)
ax.plot(g0.fork_offset, g0.head_angle_deg, "o", color="tab:red", label="benchmark")
ax.plot(
    best.values["fork_offset"],
    math.degrees(best.values["head_angle"]),
    "*",
    color="tab:orange",
    markersize=16,
    markeredgecolor="k",
    label="optimum",
    clip_on=False,
    zorder=5,
)
ax.set_xlabel("fork offset d [m]")
ax.set_ylabel("head angle [deg]")
ax.legend(loc="upper right")

for label, params in (("benchmark", bench), ("optimum", best.parameters)):
    g = design.geometry(params)
    found = WhippleModel(params).critical_speeds()
    print(
        f"{label:9s} head angle {g.head_angle_deg:.2f} deg, fork offset {g.fork_offset:.4f} m, "
        f"trail {g.trail:.4f} m: stable from {found.weave:.3f} to {found.capsize:.3f} m/s"
    )
print(
    f"grid ({grid.evaluations} points): width {grid.value:.4f} m/s at "
    f"{math.degrees(grid.values['head_angle']):.1f} deg, {grid.values['fork_offset']:.3f} m; "
    f"optimiser ({best.evaluations} evaluations, {best.infeasible} infeasible): "
    f"{best.value:.4f} m/s"
)
