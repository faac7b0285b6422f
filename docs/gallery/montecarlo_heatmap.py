"""Monte Carlo: where the perception delay makes riders fall
=============================================================

The default study (:func:`bikerider.montecarlo.default_study`), the paper's
setting: the detailed model (upper torso, slipping tyres) as the bicycle, a rider
who plans on the Whipple model of the nominal benchmark bicycle while the
bicycle's masses and inertias are drawn within ±10 %, through the default curve
entry (20 m straight, 10 m clothoid, R = 15 m) at 2, 3, 4 and 5 m/s, with the
perception delay drawn uniformly on 0.05–0.5 s and the neuromuscular frequency on
15–40 rad/s. Each cell of the heat map shows the fraction of its riders that
fell, how many of how many, and the 95 % Wilson interval of the fall
probability. The risk rises with the delay and falls with the speed. The script
prints the fall probability per delay band.
"""

from matplotlib.figure import Figure

from bikerider import montecarlo

result = montecarlo.run(montecarlo.default_study(), n=2000, rng=2015, progress=False)

fig = Figure(figsize=(8.5, 5.5), layout="constrained")
result.plot_heatmap("rider.perception_delay", "speed", bins=9, ax=fig.subplots())

falls = result.fell_fraction(by="rider.perception_delay", bins=9)
for delay, p, low, high, k, n in zip(
    falls["by"],
    falls["estimate"],
    falls["low"],
    falls["high"],
    falls["falls"],
    falls["samples"],
    strict=True,
):
    print(f"delay {delay:.3f} s: {k:3d}/{n} fell, p = {p:.3f} [{low:.3f}, {high:.3f}]")
