"""Controllability: steer torque against lean torque
===================================================

The Hamdan–Nayfeh angle between each mode of the extended model (bicycle with
the rider's upper torso) and each input, against speed: 0° when the input acts
fully along the mode, 90° when it cannot excite it. Steer torque reaches the
weave and capsize modes; the rider's lean torque, acting between the torso and
the rear frame, barely does — the paper's finding that lean torque has a
marginal effect on the bicycle's dynamics compared with steer torque.
"""

import numpy as np
from matplotlib.figure import Figure

from bikerider import ExtendedModel, analysis
from bikerider.plotting import plot_controllability

model = ExtendedModel()
speeds = np.linspace(0.5, 10.0, 40)
result = analysis.controllability(model, speeds)

fig = Figure(figsize=(9.0, 4.5))
plot_controllability(result, modes=["weave", "capsize", "lean"], axes=fig.subplots(1, 2))
fig.tight_layout()

compared = analysis.compare_inputs(result, "steer_torque", "lean_torque")
ratio = compared["unit_roll"]["energy_ratio"]
finite = ratio[np.isfinite(ratio)]
print(
    "energy to reach a unit roll angle in 1 s, lean torque / steer torque: "
    f"{finite.min():.3g} to {finite.max():.3g} over {speeds[0]:g}-{speeds[-1]:g} m/s"
)
