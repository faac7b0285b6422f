"""Monte Carlo: where the perception delay makes riders fall
=============================================================

A Monte Carlo study in the paper's setting — the detailed model (upper torso,
slipping tyres) as the bicycle, its Whipple reduction as the rider's internal
model — on a short curve entry (10 m straight, 10 m clothoid, R = 15 m). The
perception delay and the speed are swept on a grid; each sample draws its
neuromuscular frequency uniformly on 15–40 rad/s and its bicycle's masses and
inertias within ±10 %. Each cell of the heat map shows the fraction of its
riders that fell, how many of how many, and the 95 % Wilson interval of the
fall probability. At low speed, where the bicycle is far below its weave speed
and the rider's model differs most from the bicycle, the fall probability rises
with the delay; faster, the same delays are tolerated. The script prints the
fall probability per delay.
"""

from matplotlib.figure import Figure

from bikerider import montecarlo

study = {
    "manoeuvre": {"kind": "curve_entry", "straight": 10.0, "clothoid": 10.0, "arc_time": 3.0},
    "plant": "detailed",
    "speed": [1.5, 2.0, 2.5, 3.0],
    "rider": {
        "perception_delay": [0.1, 0.2, 0.3, 0.4, 0.5],
        "neuromuscular_frequency": {"uniform": [15.0, 40.0]},
    },
    "internal_model": "follow",
    "bicycle": {"mass": {"uniform": [-0.1, 0.1]}},
    "simulation": {"dt": 0.01, "integrator": "exact"},
}
result = montecarlo.run(study, n=800, rng=2015, progress=False)

fig = Figure(figsize=(8.5, 5.5), layout="constrained")
result.plot_heatmap("rider.perception_delay", "speed", ax=fig.subplots())

falls = result.fell_fraction(by="rider.perception_delay")
for delay, p, low, high, k, n in zip(
    falls["by"],
    falls["estimate"],
    falls["low"],
    falls["high"],
    falls["falls"],
    falls["samples"],
    strict=True,
):
    print(f"delay {delay:.1f} s: {k:3d}/{n} fell, p = {p:.3f} [{low:.3f}, {high:.3f}]")
