"""Export to python-control and scipy, and plotting through the Python API."""

from __future__ import annotations

import numpy as np
import pytest

from bikerider import WhippleModel


def test_to_control_keeps_names_and_dynamics():
    control = pytest.importorskip("control")
    model = WhippleModel()
    sys = model.to_control(5.0)
    assert isinstance(sys, control.StateSpace)
    assert list(sys.input_labels) == ["roll_torque", "steer_torque"]
    assert list(sys.state_labels) == ["roll", "steer", "roll_rate", "steer_rate"]
    poles = np.sort_complex(np.asarray(control.poles(sys)))
    np.testing.assert_allclose(poles, np.sort_complex(model.eigenvalues(5.0)), atol=1e-10)


def test_to_scipy_matches_state_space():
    pytest.importorskip("scipy")
    model = WhippleModel()
    sys = model.to_scipy(2.0)
    a, b = model.state_space(2.0)
    np.testing.assert_array_equal(sys.A, a)
    np.testing.assert_array_equal(sys.B, b)


def test_plot_eigenvalues_draws_modes_and_stable_range():
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ax = WhippleModel().plot_eigenvalues(np.linspace(0, 10, 101))
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert {"weave", "capsize", "caster"} <= set(labels)
    (span,) = ax.patches
    # The shaded span's x extent in data coordinates is the stable speed range.
    extent = span.get_path().transformed(span.get_patch_transform()).vertices[:, 0]
    assert extent.min() == pytest.approx(4.2923825, abs=1e-6)
    assert extent.max() == pytest.approx(6.0242620, abs=1e-6)
    plt.close(ax.figure)
