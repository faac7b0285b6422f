"""Handling quality of the benchmark bicycle under the crossover rider
=====================================================================

The handling-quality metric of Hess, Moore & Hubbard (2012) for the benchmark
bicycle (linear Whipple model) with the crossover rider's gains designed at each
speed as HumanControl designs them. Left: the metric against frequency at 3, 4,
5, 7 and 10 m/s with its peak marked — a low hump near the roll loop's 2 rad/s
crossover and the peak at the closed loop's neuromuscular resonance, which
rises from 9 to 20 rad/s with the speed. Right: the peak against speed on the
level bands (1 below 5, 2 up to 8, 3 above): it falls with speed, handling
improving as Hess et al. find, through level 2 from about 3.4 m/s and into level
1 from about 4.7 m/s; below about 2.45 m/s the roll-rate loop has no gain
meeting its 10 dB criterion (crossed on the axis). The script prints the peak
and level at each whole speed.
"""

import numpy as np
from matplotlib.figure import Figure

from bikerider import WhippleModel
from bikerider.crossover import handling_quality, handling_vs_speed
from bikerider.plotting import plot_handling_quality, plot_handling_vs_speed

plant = WhippleModel()
curves = [handling_quality(plant, v) for v in (3.0, 4.0, 5.0, 7.0, 10.0)]
sweep = handling_vs_speed(plant, np.linspace(2.0, 10.0, 33))
for v, peak, level, error in zip(
    sweep.speeds, sweep.peaks, sweep.levels, sweep.errors, strict=True
):
    if float(v).is_integer():
        print(
            f"{v:4.1f} m/s: "
            + (f"no design ({error})" if error else f"HQM peak {peak:6.2f}, level {level}")
        )

fig = Figure(figsize=(13.0, 4.8))
left, right = fig.subplots(1, 2)
plot_handling_quality(curves, ax=left)
plot_handling_vs_speed(sweep, ax=right, label="benchmark, steer input")
fig.tight_layout()
