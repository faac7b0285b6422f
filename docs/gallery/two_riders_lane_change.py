"""Two riders on HumanControl's double lane change
=================================================

The paper's LQ preview rider (Edelmann, Haudum & Plöchl 2015) and the crossover
rider of Hess, Moore & Hubbard (2012) as published — its gains designed at each
speed as HumanControl designs them, its outer loops measured in HumanControl's
ground frame fixed to the lane (``frame="start"``) — ride HumanControl's double
lane change (2 m to the right at 35 m, a 60 m lane, ramps of slope 0.2, corners
blended over 5 m) on the benchmark bicycle (linear Whipple model) at 3, 5 and
7 m/s. Top: the rear contact's lateral position against the distance (not to
scale) with the path dashed; middle: the applied steer torque; bottom: the
lateral deviation. The LQ rider, which previews the path's curvature and knows
the bicycle, follows the ramps within a few centimetres with sharp torque
pulses at each corner; the crossover rider, a cascade of gains aiming at the
path's lateral position 2.75 s ahead through a 2.4 rad/s filter, cuts every
corner on a smooth curve, 19 to 45 cm off the path, with half the steer torque
and roll. Each column's title gives the loops' crossover frequencies: the LQ
rider's loop broken at its command, the crossover rider's steer-angle loop (at
its command) and its roll, heading and lateral loops as designed. The script
prints each run's status, peak steer torque, peak roll and largest deviation.
"""

import math

from matplotlib.figure import Figure

from bikerider import CrossoverRider, WhippleModel, paths
from bikerider.crossover import loop_transfer_functions
from bikerider.plotting import plot_rider_comparison
from bikerider.rider import Rider
from bikerider.simulate import simulate

plant = WhippleModel()
runs, notes = [], {}
for speed in (3.0, 5.0, 7.0):
    manoeuvre = paths.double_lane_change(speed=speed)
    for rider in (Rider(), CrossoverRider(frame="start")):
        run = simulate(plant, rider, manoeuvre)
        runs.append(run)
        m = run.metrics
        print(
            f"{speed:g} m/s {run.rider_model:>10}: {m.status}, peak steer torque "
            f"{m.peak_steer_torque:.3f} N m, peak roll {math.degrees(m.peak_roll):.2f} deg, "
            f"max lateral deviation {100 * m.max_lateral_deviation:.1f} cm"
        )
    loops = loop_transfer_functions(plant, speed)
    lq = Rider().design(speed, plant).crossover_frequency()
    notes[speed] = (
        f"crossover [rad/s]: LQ {lq:.1f}; Hess δ {loops['delta'].crossover_frequency():.1f},"
        f" φ {loops['roll'].crossover_frequency():.2g},"
        f" ψ {loops['heading'].crossover_frequency():.2g},"
        f" y {loops['lateral'].crossover_frequency():.2g}"
    )

fig = Figure(figsize=(14.0, 9.0))
plot_rider_comparison(runs, fig=fig, notes=notes)
