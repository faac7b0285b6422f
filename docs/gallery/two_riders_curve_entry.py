"""Two riders on the paper's curve entry
======================================

The paper's LQ preview rider (Edelmann, Haudum & Plöchl 2015) and the crossover
rider of Hess, Moore & Hubbard (2012), its gains designed at each speed, ride
the paper's curve entry (20 m straight, 10 m clothoid, a 15 m left-hand arc) on
the benchmark bicycle (linear Whipple model) at 3, 5 and 7 m/s. Top: the rear
contact's path in the ground plane with the reference dashed; middle: the
applied steer torque; bottom: the lateral deviation. The crossover rider
measures its outer loops in the path's frame at the front wheel and aims at the
path's lateral position 2.75 s ahead: on a 15 m arc that point lies well inside
the tangent (5.9 m at 5 m/s), the rider aims at the chord and rides inside the
curve, by metres, leaning more than the path needs; the LQ rider, which
previews the curvature, holds the arc within centimetres. The crossover model
was made for lane changes; this is what its loops do on a tight curve. The
script prints each run's status, steady roll against atan(v²/gR) and its
largest deviation.
"""

import math

from matplotlib.figure import Figure

from bikerider import CrossoverRider, WhippleModel, paths
from bikerider.plotting import plot_rider_comparison
from bikerider.rider import Rider
from bikerider.simulate import simulate

plant = WhippleModel()
runs = []
for speed in (3.0, 5.0, 7.0):
    manoeuvre = paths.curve_entry(speed=speed, radius=15.0, direction="left")
    for rider in (Rider(), CrossoverRider()):
        run = simulate(plant, rider, manoeuvre)
        runs.append(run)
        m = run.metrics
        print(
            f"{speed:g} m/s {run.rider_model:>10}: {m.status}, steady roll "
            f"{math.degrees(m.steady_roll):.1f} deg (atan(v^2/gR) "
            f"{math.degrees(m.expected_steady_roll):.1f} deg), peak steer torque "
            f"{m.peak_steer_torque:.3f} N m, max lateral deviation "
            f"{100 * m.max_lateral_deviation:.1f} cm"
        )

fig = Figure(figsize=(14.0, 9.0))
plot_rider_comparison(runs, fig=fig)
