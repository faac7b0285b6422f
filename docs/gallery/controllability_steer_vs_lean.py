"""Controllability: steer torque against lean torque
===================================================

The extended model (bicycle with the rider's upper torso) driven by each of its
two inputs. Left and middle: the Hamdan–Nayfeh angle between the weave, capsize
and lean modes and each input against speed (0° when the input acts fully along
the mode, 90° when it cannot excite it). Right: the least input energy ∫u² dt
that brings the bicycle from rest to a unit roll angle within 1 s, for each
input alone. The angles of both inputs stay close to 90° for the bicycle's
modes, because a mode mixes angles and rates of very different size; the
energies separate the inputs clearly: reaching the same roll with the rider's
lean torque takes orders of magnitude more effort than with steer torque — the
paper's finding that lean torque has a marginal effect on the bicycle's dynamics
compared with steer torque. The script prints the ratio.
"""

import numpy as np
from matplotlib.figure import Figure

from bikerider import ExtendedModel, analysis
from bikerider.plotting import plot_controllability

model = ExtendedModel()
speeds = np.linspace(0.5, 10.0, 40)
result = analysis.controllability(model, speeds)

fig = Figure(figsize=(13.0, 4.5))
axes = fig.subplots(1, 3)
plot_controllability(result, modes=["weave", "capsize", "lean"], axes=axes[:2])
for j, name in enumerate(result.inputs):
    axes[2].semilogy(speeds, result.minimum_energy[:, j], label=name)
axes[2].set_xlabel("speed v [m/s]")
axes[2].set_ylabel("least energy to a unit roll angle in 1 s [N² m² s]")
axes[2].set_title("minimum input energy")
axes[2].legend(fontsize="small")
axes[2].grid(True, which="both", alpha=0.3)
fig.tight_layout()

compared = analysis.compare_inputs(result, "steer_torque", "lean_torque")
ratio = compared["unit_roll"]["energy_ratio"]
finite = ratio[np.isfinite(ratio)]
print(
    "energy to reach a unit roll angle in 1 s, lean torque / steer torque: "
    f"{finite.min():.3g} to {finite.max():.3g} over {speeds[0]:g}-{speeds[-1]:g} m/s"
)
