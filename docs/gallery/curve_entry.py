"""The curve entry
=================

The paper's manoeuvre and setting: the rider rides the detailed model (upper
torso, slipping tyres) at 4 m/s along 20 m of straight road and a 10 m clothoid
into a left-hand arc of 15 m radius, planning on the Whipple reduction of the
bicycle, with LQ preview control of the path ahead and prediction over its
perception delay. Two riders are overlaid, with a perception delay of 0.1 s
and of 0.3 s. Left: the path in the ground plane, with the starts of the
clothoid and the arc marked; right: steer torque, steer angle, roll and torso
lean (dashed) and the lateral deviation against time, dotted where the rider
reaches each segment. The first steer torque points out of the turn
(counter-steering); the bicycle then leans into the arc at about atan(v²/(gR)).
The longer delay, which prediction cannot cancel on a model that is not the
bicycle, costs tracking accuracy and leaves an oscillation that grows in the arc.
"""

import math

from matplotlib.figure import Figure

from bikerider import DetailedModel, paths
from bikerider.plotting import plot_runs
from bikerider.rider import Rider
from bikerider.simulate import simulate

manoeuvre = paths.curve_entry(speed=4.0, radius=15.0, direction="left")
delays = (0.1, 0.3)
runs = [simulate(DetailedModel(), Rider(perception_delay=d), manoeuvre) for d in delays]

fig = Figure(figsize=(12.0, 8.0))
plot_runs(runs, labels=[f"delay {d:g} s" for d in delays], fig=fig)

for delay, run in zip(delays, runs, strict=True):
    m = run.metrics
    print(
        f"delay {delay:g} s: {m.status}, max lateral deviation "
        f"{100 * m.max_lateral_deviation:.2f} cm, counter-steer {m.counter_steer} "
        f"({m.counter_steer_torque:+.3f} N m), steady roll {math.degrees(m.steady_roll):.2f} deg "
        f"(atan(v^2/(gR)) = {math.degrees(m.expected_steady_roll):.2f} deg)"
    )
