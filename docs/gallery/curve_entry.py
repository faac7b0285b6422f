"""The curve entry
=================

The paper's manoeuvre: the rider rides the detailed model (slipping tyres) at
4 m/s along 20 m of straight road and a 10 m clothoid into a left-hand arc of
15 m radius, with a perception delay of 0.1 s that it predicts over, and LQ
preview control of the path ahead. Left: the path in the ground plane; right:
steer torque, steer and roll angles and the lateral deviation against time. The
first steer torque points out of the turn (counter-steering), the bicycle then
leans into the arc at about atan(v²/(gR)).
"""

import math

from matplotlib.figure import Figure

from bikerider import DetailedModel, paths
from bikerider.rider import Rider
from bikerider.simulate import simulate

manoeuvre = paths.curve_entry(speed=4.0, radius=15.0, direction="left")
run = simulate(DetailedModel(), Rider(perception_delay=0.1), manoeuvre)

fig = Figure(figsize=(11.0, 7.5))
run.plot(fig=fig)

m = run.metrics
print(f"status: {m.status}")
print(f"max lateral deviation: {100 * m.max_lateral_deviation:.2f} cm")
print(f"counter-steer: {m.counter_steer} ({m.counter_steer_torque:+.3f} N m)")
print(
    f"steady roll: {math.degrees(m.steady_roll):.2f} deg "
    f"(atan(v^2/(gR)) = {math.degrees(m.expected_steady_roll):.2f} deg)"
)
