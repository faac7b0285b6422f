"""Eigenvalues of the three models against speed
==============================================

Fig. 2 of Edelmann et al. (2015): the real (dots) and imaginary (crosses) parts
of the eigenvalues of the Whipple benchmark bicycle, of the extended model with
the rider's upper-torso lean, and of the detailed model with slipping tyres,
from 0 to 10 m/s. The torso adds an oscillatory lean mode, the tyres add fast
tyre modes far outside the plotted range. The script prints how far the weave
and capsize speeds, where the weave pair and the capsize root cross zero, move
from one model to the next.
"""

import numpy as np
from matplotlib.figure import Figure

from bikerider import DetailedModel, ExtendedModel, WhippleModel
from bikerider.plotting import plot_eigenvalue_comparison

models = [WhippleModel(), ExtendedModel(), DetailedModel()]
speeds = np.linspace(0.0, 10.0, 201)

fig = Figure(figsize=(8.5, 7.0), layout="constrained")
plot_eigenvalue_comparison(models, speeds, axes=fig.subplots(2, 1, sharex=True))

for model in models:
    found = model.critical_speeds(min_speed=max(model.min_speed, 0.0))
    print(
        f"{model.name:9s} weave speed {found.weave:.4f} m/s, capsize speed {found.capsize:.4f} m/s"
    )
