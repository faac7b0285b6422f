"""The closed loop as a linear system
===================================

The whole loop at one speed exported as a discrete-time system at the rider's
sample time (:func:`bikerider.rider.closed_loop_system`), against the
simulation. Left: a step into a 100 m curve at 5 m/s on the Whipple plant; the
exported system's response (dots, every fifth sample) on the simulated run
(lines; exact integrator at Ts/10). Middle: their largest difference relative
to the response, against the curvature: it falls with κ² (the ground-plane
kinematics the simulation keeps nonlinear) down to the 1e-12 of the run's
position quadrature. Right: the loop's eigenvalues in the z-plane on the
detailed plant at 4 m/s with 0.1 s of delay, the rider predicting over it with
its Whipple model or not. Predicting, every eigenvalue lies inside the unit
circle (the small ring at 0 is the part of the delay the prediction cancels);
not predicting, a pair lies outside it: that rider falls, as ``simulate``
shows (the export puts the limit between 0.06 and 0.07 s of delay).
"""

import numpy as np
from matplotlib.figure import Figure

from bikerider import DetailedModel, WhippleModel, paths
from bikerider.rider import Rider, closed_loop_system
from bikerider.simulate import simulate

speed = 5.0
plant, rider = WhippleModel(), Rider()
loop = closed_loop_system(plant, rider, speed)
straight = speed * loop.dt * (loop.lookahead + loop.delay_samples + 30)


def outputs(kappa: float):
    """(time, linear response, simulated run) for a one-sample curvature step."""
    manoeuvre = paths.curve_entry(
        speed=speed,
        radius=1.0 / kappa,
        direction="right",
        straight=straight,
        clothoid=speed * loop.dt,
        arc_time=3.0,
    )
    run = simulate(plant, rider, manoeuvre, integrator="exact", dt=loop.dt / 10)
    commanded = run.torque("steer_torque", applied=False)
    simulated = np.column_stack([run.lateral_deviation, commanded])[::10]
    u = loop.curvature_input(manoeuvre.path, len(simulated))
    x = np.zeros(loop.A.shape[0])
    linear = np.empty((len(u), loop.C.shape[0]))
    for k, value in enumerate(u):
        linear[k] = loop.C @ x
        x = loop.A @ x + loop.B[:, 0] * value
    columns = [
        loop.output_names.index("lateral_deviation"),
        loop.output_names.index("commanded_steer_torque"),
    ]
    return np.arange(len(u)) * loop.dt, linear[:, columns], simulated


fig = Figure(figsize=(14.0, 4.6))
ax_step, ax_residual, ax_z = fig.subplots(1, 3)

t, linear, simulated = outputs(1e-2)
ax_torque = ax_step.twinx()
ax_step.plot(t, 1e3 * simulated[:, 0], "C0", label="lateral deviation, simulate")
ax_step.plot(t[::5], 1e3 * linear[::5, 0], "C0.", ms=3, label="lateral deviation, export")
ax_torque.plot(t, simulated[:, 1], "C3", label="steer torque, simulate")
ax_torque.plot(t[::5], linear[::5, 1], "C3.", ms=3, label="steer torque, export")
ax_step.axvline(straight / speed - loop.lookahead * loop.dt, color="0.6", lw=0.8, ls=":")
ax_step.axvline(straight / speed, color="0.6", lw=0.8, ls="--")
ax_step.text(straight / speed - loop.lookahead * loop.dt, -1.9, " curve in view", fontsize=7)
ax_step.text(straight / speed, 3.3, " curve", fontsize=7)
ax_step.set_xlabel("time [s]")
ax_step.set_ylabel("lateral deviation [mm]", color="C0")
ax_torque.set_ylabel("commanded steer torque [N m]", color="C3")
ax_step.set_title("step into a 100 m right-hand curve, 5 m/s")
lines = ax_step.get_legend_handles_labels()
more = ax_torque.get_legend_handles_labels()
ax_step.legend(lines[0] + more[0], lines[1] + more[1], loc="lower right", fontsize=7)
ax_step.grid(True, alpha=0.3)

kappas = np.array([1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 1e-6])
residuals = []
for kappa in kappas:
    _, lin, sim = outputs(kappa)
    residuals.append((np.abs(sim - lin).max(axis=0) / np.abs(lin).max(axis=0)).max())
ax_residual.loglog(kappas, residuals, "ko-", label="simulate vs export")
ax_residual.loglog(kappas, residuals[0] * (kappas / kappas[0]) ** 2, "C1--", label="∝ κ²")
ax_residual.set_xlabel("path curvature κ [1/m]")
ax_residual.set_ylabel("largest difference / largest response [-]")
ax_residual.set_title("difference from the run, 5 m/s")
ax_residual.legend(loc="upper left", fontsize=8)
ax_residual.grid(True, which="both", alpha=0.3)

circle = np.exp(1j * np.linspace(0.0, 2.0 * np.pi, 400))
ax_z.plot(circle.real, circle.imag, "k-", lw=0.8)
for predicting, marker, colour in ((True, "o", "C0"), (False, "x", "C3")):
    system = closed_loop_system(
        DetailedModel(), Rider(perception_delay=0.1, prediction=predicting), 4.0
    )
    z = system.eigenvalues()[: system.n_loop]
    radius = np.abs(z).max()
    label = f"{'predicting' if predicting else 'not predicting'} (max |z| = {radius:.3f})"
    ax_z.plot(z.real, z.imag, marker, color=colour, ms=5, mfc="none", label=label)
ax_z.set_aspect("equal")
ax_z.set_xlabel("Re z [-]")
ax_z.set_ylabel("Im z [-]")
ax_z.set_title("eigenvalues, detailed plant, 4 m/s, τ = 0.1 s")
ax_z.legend(loc="lower left", fontsize=8)
ax_z.grid(True, alpha=0.3)
fig.tight_layout()

print("relative difference by curvature:")
for kappa, residual in zip(kappas, residuals, strict=True):
    print(f"  kappa = {kappa:.0e} 1/m: {residual:.1e}")
