"""The crossover rider's two frames on HumanControl's lane change
===============================================================

The crossover rider of Hess, Moore & Hubbard (2012) on HumanControl's double
lane change at 5 m/s on the benchmark bicycle (linear Whipple model), its outer
loops measured in the path's frame at the front wheel (``frame="path"``, the
default, which rides any path) and in HumanControl's ground frame, fixed to the
lane (``frame="start"``, the published model). The path frame turns with each
ramp, which the rider's heading and lateral loops read as a step in their
reference: it swings wide at every corner, by up to 0.9 m. In the lane's frame
the rider cuts each corner a little, as HumanControl's does, and stays within
0.28 m. Top: the rear contact's lateral position against the distance (not to
scale); bottom: its lateral deviation. The script prints both runs' largest
deviation and peak roll.
"""

import math

import numpy as np
from matplotlib.figure import Figure

from bikerider import CrossoverRider, WhippleModel, paths
from bikerider.simulate import simulate

manoeuvre = paths.double_lane_change(speed=5.0)
fig = Figure(figsize=(9.0, 6.0))
top, bottom = fig.subplots(2, 1, sharex=True)
s = np.linspace(0.0, 140.0, 1401)
x, y, _ = manoeuvre.path.pose(s)
top.plot(x, y, "k--", lw=1.0, label="path")
for frame, colour in (("path", "tab:red"), ("start", "tab:green")):
    run = simulate(WhippleModel(), CrossoverRider(frame=frame), manoeuvre)
    m = run.metrics
    print(
        f'frame="{frame}": {m.status}, max lateral deviation '
        f"{100 * m.max_lateral_deviation:.1f} cm, peak roll {math.degrees(m.peak_roll):.1f} deg"
    )
    keep = np.asarray(run.x) < 140.0
    top.plot(
        np.asarray(run.x)[keep], np.asarray(run.y)[keep], color=colour, label=f'frame="{frame}"'
    )
    bottom.plot(
        np.asarray(run.x)[keep],
        100.0 * np.asarray(run.lateral_deviation)[keep],
        color=colour,
        label=f'frame="{frame}"',
    )
top.invert_yaxis()
top.set_ylabel("Y, to the right [m]\n(not to scale)")
top.set_title("Crossover rider, HumanControl's double lane change, 5 m/s, Whipple model")
top.legend(loc="upper right", fontsize="small")
bottom.axhline(0.0, color="black", lw=0.5)
bottom.set_ylabel("lateral deviation e_y [cm]\n(rear contact, + right)")
bottom.set_xlabel("X, forward [m]")
bottom.legend(loc="upper right", fontsize="small")
for ax in (top, bottom):
    ax.grid(True, alpha=0.3)
fig.tight_layout()
