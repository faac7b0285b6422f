"""The curve entry: linear or nonlinear bicycle
=============================================

The paper's curve entry (20 m straight, 10 m clothoid, a 15 m left-hand arc) at 4
and 7 m/s, ridden by the default rider on the linear Whipple model and on the
nonlinear Whipple bicycle, the same benchmark bicycle and rider: the rider plans on
the Whipple model in both. At 4 m/s (about 6° of lean) roll and steer angle of the
two runs lie on top of each other, but the nonlinear bicycle holds the arc with 7 %
less steer torque out of the turn; at 7 m/s (18°) it leans about 0.9° less than
the linear one — the linear model's steady lean overshoots atan(v²/(gR)), the
nonlinear bicycle's lies on it — with a little less steer. The rider, planning on
the linear model, tracks the nonlinear bicycle with a larger steady offset (2.1 cm
at 4 m/s, 12.8 cm at 7 m/s, against 0.8 and 2.3 cm): its preview feed-forward is
the linear model's turn. The script prints each run's metrics.
"""

import math

from matplotlib.figure import Figure

from bikerider import NonlinearWhippleModel, WhippleModel, paths
from bikerider.plotting import plot_runs
from bikerider.rider import Rider
from bikerider.simulate import simulate

plants = {"linear": WhippleModel(), "nonlinear": NonlinearWhippleModel()}
runs, labels = [], []
for speed in (4.0, 7.0):
    manoeuvre = paths.curve_entry(speed=speed, radius=15.0, direction="left")
    for name, plant in plants.items():
        run = simulate(plant, Rider(), manoeuvre)
        runs.append(run)
        labels.append(f"{name}, {speed:g} m/s")
        m = run.metrics
        print(
            f"{speed:g} m/s {name:>9}: {m.status}, peak roll {math.degrees(m.peak_roll):.2f} deg, "
            f"steady roll {math.degrees(m.steady_roll):.2f} deg "
            f"(atan(v^2/(gR)) {math.degrees(m.expected_steady_roll):.2f} deg), peak steer "
            f"{math.degrees(m.peak_steer):.2f} deg, "
            f"peak steer torque {m.peak_steer_torque:.3f} N m, "
            f"max lateral deviation {100 * m.max_lateral_deviation:.2f} cm"
        )

fig = Figure(figsize=(12.0, 8.0))
plot_runs(runs, labels=labels, fig=fig)
