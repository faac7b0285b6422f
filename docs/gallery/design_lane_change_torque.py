"""The least steer torque in a lane change, subject to self-stability
=====================================================================

Study (2) of ``docs/design.rst``: the peak steer torque the paper's rider
(:class:`bikerider.rider.Rider`) applies in the cosine lane change at 4 m/s
(:func:`bikerider.paths.lane_change`), minimised by
:func:`bikerider.optimise.optimise` over head angle 66–84°, fork offset
0–0.08 m and front-frame mass scale 0.5–2, subject to the bicycle being
self-stable at 5 m/s (:class:`bikerider.optimise.ClosedLoopObjective`). Left:
the objective over the head angle through the optimum (fork offset 0, front
frame twice the benchmark's mass) and through the benchmark (its fork offset
and mass), dotted where not self-stable at 5 m/s; the optimum is the star, the
benchmark the dot. Right: the steer torque the rider applies on the benchmark
and on the optimum. The script prints both values and the sensitivities at the
optimum.
"""

import math

import numpy as np
from matplotlib.figure import Figure

from bikerider import WhippleModel, WhippleParameters, design, optimise
from bikerider.paths import lane_change
from bikerider.rider import Rider
from bikerider.simulate import simulate

bench = WhippleParameters.benchmark()
bounds = {
    "head_angle": (math.radians(66.0), math.radians(84.0)),
    "fork_offset": (0.0, 0.08),
    "front_frame.mass_scale": (0.5, 2.0),
}
space = design.DesignSpace(bench, bounds)
torque = optimise.ClosedLoopObjective(
    "peak_steer_torque", ["lane_change"], [4.0], self_stable_at=5.0
)
best = optimise.optimise(space, torque, seed=0, maxiter=30, popsize=8)
sens = optimise.sensitivities(best, space, step=1e-4)

free = optimise.ClosedLoopObjective("peak_steer_torque", ["lane_change"], [4.0])
heads = np.linspace(66.0, 84.0, 73)
g0 = design.geometry(bench)
fig = Figure(figsize=(10.0, 4.2), layout="constrained")
left, right = fig.subplots(1, 2)
for label, offset, mass, colour in (
    ("d = 0, front frame × 2 (optimum)", best.values["fork_offset"], 2.0, "tab:orange"),
    (
        f"d = {g0.fork_offset:.3f} m, front frame × 1 (benchmark)",
        g0.fork_offset,
        1.0,
        "tab:blue",
    ),
):
    values, stable = [], []
    for h in heads:
        params = space.apply([math.radians(h), offset, mass])
        values.append(free.evaluate(params))
        stable.append(WhippleModel(params).eigenvalues(np.array([5.0])).real.max() < 0)
    values_a, stable_a = np.array(values), np.array(stable)
    left.plot(heads, np.where(stable_a, values_a, np.nan), color=colour, label=label)
    left.plot(heads, np.where(stable_a, np.nan, values_a), color=colour, ls=":", alpha=0.7)
left.plot(
    math.degrees(best.values["head_angle"]),
    best.value,
    "*",
    color="tab:orange",
    markersize=15,
    markeredgecolor="k",
    label="optimum",
    zorder=5,
)
bench_value = torque.evaluate(bench)
left.plot(
    g0.head_angle_deg,
    bench_value,
    "o",
    color="tab:blue",
    markeredgecolor="k",
    label="benchmark",
    zorder=5,
)
left.set_xlabel("head angle [deg]")
left.set_ylabel("peak steer torque [N m]")
left.set_title("solid: self-stable at 5 m/s; dotted: not", fontsize=9)
left.legend(fontsize=8)

for label, params, colour in (
    ("benchmark", bench, "tab:blue"),
    ("optimum", best.parameters, "tab:orange"),
):
    run = simulate(
        WhippleModel(params),
        Rider(),
        lane_change(speed=4.0),
        dt=0.01,
        integrator="exact",
    )
    right.plot(run.time, run.torque("steer_torque"), color=colour, label=label)
right.set_xlabel("time [s]")
right.set_ylabel("applied steer torque [N m]")
right.set_title("cosine lane change at 4 m/s, the paper's rider", fontsize=9)
right.legend(fontsize=8)

print(f"benchmark: peak steer torque {bench_value:.5f} N m")
print(
    f"optimum ({best.evaluations} evaluations, {best.infeasible} not self-stable): "
    f"head angle {math.degrees(best.values['head_angle']):.3f} deg, fork offset "
    f"{best.values['fork_offset']:.4f} m, "
    f"front-frame mass x{best.values['front_frame.mass_scale']:.3f}, "
    f"trail {design.geometry(best.parameters).trail:.4f} m: {best.value:.5f} N m"
)
for name, g, scheme in zip(sens.names, sens.gradient, sens.scheme, strict=True):
    print(f"d(peak steer torque)/d({name}) = {g:+.3e} ({scheme}, step 1e-4)")
