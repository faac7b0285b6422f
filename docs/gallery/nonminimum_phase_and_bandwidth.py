"""The non-minimum-phase zero and the bandwidth bounds against speed
====================================================================

Left: the zeros of the transfer function from steer torque to steer angle of
the benchmark bicycle. The pair ±3.1347 rad/s does not move with speed; the one
in the right half plane makes the response of heading and lateral position to
steer torque non-minimum phase, which is why a rider counter-steers.

Right: the crossover-frequency bounds of each loop the rider closes with steer
torque (Åström 2000): above twice the largest unstable pole, below half the
smallest right-half-plane zero. Where the lower bound passes the upper one
(circles), the loop cannot be closed alone: the rider has to stabilise roll in
an inner loop first.
"""

import numpy as np
from matplotlib.figure import Figure

from bikerider import WhippleModel, analysis
from bikerider.plotting import plot_bandwidth, plot_zeros_vs_speed

model = WhippleModel()
speeds = np.linspace(0.5, 10.0, 96)

fig = Figure(figsize=(11.0, 4.5))
left, right = fig.subplots(1, 2)
zeros = analysis.zeros_vs_speed(model, "steer_torque", "steer", speeds)
plot_zeros_vs_speed(speeds, zeros, ax=left, title="Zeros of steer torque → steer (whipple)")
limits = analysis.bandwidth_limits(model, speeds)
plot_bandwidth(limits, ax=right)
right.set_ylim(0.0, 20.0)
fig.tight_layout()

zero = analysis.transfer_function(model, "steer_torque", "steer", 4.0).rhp_zeros
print(f"right-half-plane zero of steer torque -> steer at 4 m/s: {zero[0].real:.4f} rad/s")
conflicts = sorted({lim.speed for lim in limits if lim.conflict and lim.output != "roll"})
print(f"heading/lateral-position loops conflict from {conflicts[0]:.2f} to {conflicts[-1]:.2f} m/s")
