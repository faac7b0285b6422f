"""The crossover rider (Hess, Moore & Hubbard 2012) on HumanControl's double lane
change at 5 m/s on the benchmark Whipple bicycle, measuring in the path's frame
at the front contact and in HumanControl's ground frame (the path's start pose);
drawn by ``python docs/crossover_frame_figure.py``."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from bikerider import WhippleModel, paths
from bikerider.crossover import CrossoverRider
from bikerider.simulate import simulate

speed = 5.0
manoeuvre = paths.double_lane_change(speed=speed)
fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
first = simulate(WhippleModel(), CrossoverRider(), manoeuvre)
s = np.linspace(0.0, 140.0, 1401)
poses = np.array([manoeuvre.path.pose(v) for v in s])
top.plot(poses[:, 0], poses[:, 1], "k-", lw=1.0, label="path")
for frame, style in [("path", "C0-"), ("start", "C1-")]:
    r = (
        first
        if frame == "path"
        else simulate(WhippleModel(), CrossoverRider(frame=frame), manoeuvre)
    )
    x, y = np.asarray(r.x), np.asarray(r.y)
    keep = x < 140.0
    top.plot(x[keep], y[keep], style, label=f'frame="{frame}"')
    bottom.plot(x[keep], np.asarray(r.lateral_deviation)[keep], style, label=f'frame="{frame}"')
top.set_ylabel("Y [m] (right)")
top.invert_yaxis()
top.legend(loc="upper right")
top.set_title("Crossover rider, double lane change, 5 m/s, benchmark Whipple bicycle")
bottom.set_ylabel("lateral deviation [m]")
bottom.set_xlabel("X [m]")
bottom.axhline(0.0, color="k", lw=0.5)
bottom.legend(loc="upper right")
fig.tight_layout()
fig.savefig("docs/crossover_frame.png", dpi=90)
