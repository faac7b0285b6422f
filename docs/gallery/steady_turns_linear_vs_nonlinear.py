"""Linear or nonlinear: steady turns
==================================

Steady roll, steer angle and steer torque against the lateral acceleration of
the rear contact point, 0 to 0.8 g, for the linear (dashed) and nonlinear
(solid) Whipple and extended (torso) plants, the benchmark bicycle and rider at 4
and 7 m/s
(:func:`bikerider.steady_turn`; docs/nonlinear.rst). The dots mark, on each
nonlinear curve, where the linear value first differs from it by 2 %
(:func:`bikerider.steady.linear_range`); the smallest nonlinear roll at those
marks is the small-angle limit of the run metrics. The list ``PLANTS`` holds the
plants drawn: a plant is one more line in it.
"""

import math

import numpy as np

from bikerider import (
    ExtendedModel,
    NonlinearExtendedModel,
    NonlinearModel,
    NonlinearWhippleModel,
    WhippleModel,
    steady,
    steady_turn,
)

PLANTS = [
    WhippleModel(),
    NonlinearWhippleModel(),
    ExtendedModel(),
    NonlinearExtendedModel(),
]
SPEEDS = [4.0, 7.0]

fig = steady.plot_steady_turns(PLANTS, SPEEDS)
roll_ax, steer_ax, torque_ax = fig.axes
for plant in PLANTS:
    if not isinstance(plant, NonlinearModel):
        continue
    r = steady.linear_range(plant, SPEEDS)
    print(f"{plant.name}: linear within {r.tolerance:.0%} up to {math.degrees(r.roll):.2f} deg")
    for edge in r.edges:
        a = edge.lateral_acceleration
        if a is None:
            print(f"  {edge.speed:g} m/s {edge.quantity}: within up to 1 g")
            continue
        turn = steady_turn(plant, edge.speed, a)
        print(
            f"  {edge.speed:g} m/s {edge.quantity:12s}: 2 % off at a = {a / 9.81:.4f} g,"
            f" roll {math.degrees(float(turn.roll)):.2f} deg"
        )
        colour = f"C{SPEEDS.index(edge.speed)}"
        x = a / 9.81
        ax, value = {
            "roll": (roll_ax, np.degrees(turn.roll)),
            "steer": (steer_ax, np.degrees(turn.steer)),
            "steer_torque": (torque_ax, turn.steer_torque),
        }[edge.quantity]
        ax.plot([x], [value], "o", color=colour, ms=5)
fig.suptitle("benchmark bicycle: steady turns, linear (dashed) and nonlinear (solid)", fontsize=10)
fig.tight_layout()
