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


# --- exports with identifier-safe names, connected by name ---------------------------------


def test_exported_names_are_identifiers():
    from bikerider.interop import identifier, system_name

    assert system_name("whipple", 4.5) == "whipple_v4p5"
    assert system_name("whipple", -1.0, "steer_torque", "heading") == (
        "whipple_steer_torque_to_heading_vm1"
    )
    assert identifier("whipple@4.5m/s") == "whipple_4_5m_s"
    assert identifier("4x").isidentifier()
    for speed in (0.0, 1e-5, 4.5, 12.25, -3.0):
        assert system_name("extended", speed).isidentifier()


def test_model_export_is_named_by_identifiers():
    pytest.importorskip("control")
    from bikerider import DetailedModel

    for model in (WhippleModel(), DetailedModel()):
        sys = model.to_control(4.5)
        assert sys.name == f"{model.name}_v4p5"
        for label in [*sys.input_labels, *sys.output_labels, *sys.state_labels]:
            assert label.isidentifier()


def test_interconnect_closes_a_roll_loop_by_name():
    """Steer torque = k roll through control.interconnect, connected by the exported
    names, has the eigenvalues of A + k b_steer e_roll^T."""
    control = pytest.importorskip("control")
    model = WhippleModel()
    speed, k = 3.0, 25.0
    bicycle = model.to_control(speed)
    gain = control.ss([], [], [], [[k]], inputs="roll", outputs="steer_torque", name="rider")
    closed = control.interconnect(
        [bicycle, gain],
        connections=[
            [f"{bicycle.name}.steer_torque", "rider.steer_torque"],
            ["rider.roll", f"{bicycle.name}.roll"],
        ],
        inplist=[f"{bicycle.name}.roll_torque"],
        outlist=[f"{bicycle.name}.roll", f"{bicycle.name}.steer"],
        check_unused=False,
    )
    a, b = model.state_space(speed)
    expected = a + k * np.outer(b[:, 1], np.eye(4)[0])
    np.testing.assert_allclose(
        np.sort_complex(np.linalg.eigvals(closed.A)),
        np.sort_complex(np.linalg.eigvals(expected)),
        rtol=1e-10,
        atol=1e-10,
    )


def test_transfer_function_and_realisation_exports_connect_in_series():
    """Two exported systems in series by name (the heading realisation into a unit
    gain, a transfer function alongside), with the poles and zeros of the core."""
    control = pytest.importorskip("control")
    from bikerider import analysis

    model = WhippleModel()
    tf = analysis.transfer_function(model, "steer_torque", "heading", 4.0)
    real = analysis.realisation(model, "steer_torque", "heading", 4.0)
    assert real.state_names == [*model.state_names, "heading"]
    assert tf.name == real.name == "whipple_steer_torque_to_heading_v4"
    g = tf.to_control(name="g_tf")
    s = real.to_control()
    assert list(s.state_labels) == real.state_names
    assert (g.input_labels, g.output_labels) == (["steer_torque"], ["heading"])
    # The realisation and the transfer function fed by one input: the difference of
    # their outputs is zero at every frequency.
    diff = control.summing_junction(inputs=["a", "b"], outputs="e", name="diff")
    sign = control.ss([], [], [], [[-1.0]], inputs="u", outputs="y", name="neg")
    combined = control.interconnect(
        [s, g, sign, diff],
        connections=[
            ["neg.u", "g_tf.heading"],
            ["diff.a", f"{s.name}.heading"],
            ["diff.b", "neg.y"],
        ],
        inplist=[[f"{s.name}.steer_torque", "g_tf.steer_torque"]],
        outlist=["diff.e"],
    )
    omega = np.logspace(-1, 2, 30)
    response = np.squeeze(combined(1j * omega))
    scale = np.abs(np.squeeze(s(1j * omega)))
    assert np.all(np.abs(response) <= 1e-8 * np.maximum(scale, 1.0))
    np.testing.assert_allclose(
        np.sort_complex(np.asarray(control.poles(s))), np.sort_complex(tf.poles), atol=1e-9
    )


# scipy's freqresp of a StateSpace goes through ss2tf, whose numerator has leading
# coefficients of rounding size for a relative degree above one.
@pytest.mark.filterwarnings("ignore:Badly conditioned filter coefficients")
@pytest.mark.parametrize("output", ["roll", "heading", "lateral_position"])
def test_to_scipy_of_transfer_function_and_realisation_agree(output):
    signal = pytest.importorskip("scipy.signal")
    from bikerider import analysis

    model = WhippleModel()
    tf = analysis.transfer_function(model, "steer_torque", output, 5.0)
    zpk = tf.to_scipy()
    ss = analysis.realisation(model, "steer_torque", output, 5.0).to_scipy()
    assert isinstance(zpk, signal.ZerosPolesGain) and isinstance(ss, signal.StateSpace)
    omega = np.logspace(-1, 1.5, 25)
    _, h_zpk = signal.freqresp(zpk, omega)
    _, h_ss = signal.freqresp(ss, omega)
    np.testing.assert_allclose(h_zpk, h_ss, rtol=1e-7)
    np.testing.assert_allclose(h_zpk, tf(1j * omega), rtol=1e-9)


def test_lateral_position_realisation_has_named_kinematic_states():
    from bikerider import ExtendedModel, analysis

    model = ExtendedModel()
    real = analysis.realisation(model, "lean_torque", "lateral_position", 3.0)
    assert real.state_names[-2:] == ["heading", "lateral_position"]
    assert real.A.shape == (len(real.state_names),) * 2
    assert real.c[-1] == 1.0 and not real.c[:-1].any()
