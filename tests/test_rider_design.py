"""The rider's LQ preview design against SciPy (docs/rider.rst)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import solve_discrete_are

from bikerider import WhippleModel
from bikerider.reference import rider as ref
from bikerider.reference import whipple as rw
from bikerider.rider import Rider

from conftest import whipple_parameters


def _reference_design(model: WhippleModel, rider: Rider, speed: float) -> dict:
    p = model.parameters.as_dict()
    a_m, b_m = rw.state_space(p, speed)
    scale = math.cos(p["lam"]) / p["w"]
    yaw = np.array([0.0, speed * scale, 0.0, p["c"] * scale])
    return ref.design(
        a_m, b_m, yaw, np.zeros(4), model.state_names, [1], speed, rider.properties(), p
    )


riders = st.builds(
    Rider,
    perception_delay=st.just(0.1),
    lateral_deviation_scale=st.floats(0.02, 0.5),
    heading_error_scale=st.floats(0.02, 0.5),
    torque_scale=st.floats(0.5, 20.0),
    neuromuscular_frequency=st.floats(10.0, 60.0),
    neuromuscular_damping=st.floats(0.4, 1.2),
    neuromuscular_model=st.booleans(),
    preview_time=st.sampled_from([0.0, 0.5, 2.0]),
)


@settings(max_examples=25)
@given(rider=riders, speed=st.floats(1.0, 10.0), params=whipple_parameters())
def test_riccati_solution_and_gains_equal_scipy(rider: Rider, speed: float, params: dict) -> None:
    model = WhippleModel(params)
    rider = Rider(
        **{**{k: getattr(rider, k) for k in rider.__dataclass_fields__}, "internal_model": model}
    )
    # scipy solves every draw of these strategies (300 of 300 tried); a failure
    # here is a failure of the test, not a pass.
    want = _reference_design(model, rider, speed)
    got = rider.design(speed)
    # The core's P solves the Riccati equation and its gain stabilises the
    # sampled model (relative residual: round-off of the doubling iterations on a
    # P whose entries span several decades).
    a, b, q, r, p_core = got.A_d, got.B_d, got.Q, got.R, got.P
    btp = b.T @ p_core
    rhs = a.T @ p_core @ a - a.T @ p_core @ b @ np.linalg.solve(r + btp @ b, btp @ a) + q
    assert np.abs(rhs - p_core).max() < 1e-9 * np.abs(p_core).max()
    np.testing.assert_allclose(got.K, np.linalg.solve(r + btp @ b, btp @ a), rtol=1e-9, atol=0)
    assert np.all(np.abs(got.closed_loop_eigenvalues()) < 1.0)
    p_scipy = solve_discrete_are(got.A_d, got.B_d, got.Q, got.R)
    assert np.allclose(got.P, p_scipy, rtol=1e-9, atol=1e-9 * np.abs(p_scipy).max())
    for name in ("A_d", "B_d", "E_d"):
        assert np.allclose(getattr(got, name), want[name], rtol=1e-11, atol=1e-14), name
    k_scale = np.abs(want["K"]).max()
    assert np.allclose(got.K, want["K"], rtol=0, atol=1e-9 * k_scale)
    if got.preview_gains.size:
        g_scale = np.abs(want["preview_gains"]).max()
        assert np.allclose(got.preview_gains, want["preview_gains"], rtol=0, atol=1e-9 * g_scale)


@pytest.mark.parametrize("speed", [2.0, 4.0, 6.0, 8.0])
@pytest.mark.parametrize("neuromuscular_model", [True, False])
def test_preview_gains_equal_the_shift_register_design(
    speed: float, neuromuscular_model: bool
) -> None:
    rider = Rider(preview_time=0.2, neuromuscular_model=neuromuscular_model)  # 20 steps
    d = rider.design(speed)
    k, k_pre = ref.shift_register_gains(d.A_d, d.B_d, d.E_d, d.Q, d.R, 20)
    assert d.preview_gains.shape == (20, 1)
    assert np.allclose(d.K, k, rtol=0, atol=1e-9 * np.abs(k).max())
    assert np.allclose(d.preview_gains, k_pre, rtol=0, atol=1e-9 * np.abs(k_pre).max())


def test_internal_state_follows_spec() -> None:
    d = Rider(neuromuscular_model=False).design(4.0)
    assert d.state_names == [
        "lateral_deviation",
        "heading_error",
        "roll",
        "steer",
        "roll_rate",
        "steer_rate",
    ]
    p = WhippleModel().parameters.as_dict()
    # e_psi' = (v delta + c delta') cos(lam) / w - v kappa
    assert d.A[1, 3] == pytest.approx(4.0 * math.cos(p["lam"]) / p["w"], rel=1e-14)
    assert d.A[1, 5] == pytest.approx(p["c"] * math.cos(p["lam"]) / p["w"], rel=1e-14)
    assert d.A[0, 1] == 4.0 and d.E[1, 0] == -4.0
    full = Rider().design(4.0)
    assert full.state_names[-2:] == ["applied_steer_torque", "applied_steer_torque_rate"]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"perception_delay": -0.1}, "perception_delay"),
        ({"sample_time": 0.0}, "sample_time"),
        ({"preview_time": -1.0}, "preview_time"),
        ({"neuromuscular_frequency": -3.0}, "neuromuscular_frequency"),
        ({"torque_scale": 0.0}, "torque_scale"),
        ({"inputs": ("lean_torque",)}, "not an input of the internal whipple model"),
        ({"inputs": ()}, "at least one input"),
    ],
)
def test_bad_rider_properties_are_rejected(change: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        Rider(**change).design(4.0)


def test_delay_and_preview_between_samples_round_as_monte_carlo_draws_do() -> None:
    from bikerider import montecarlo
    from bikerider.rider import RoundingWarning

    with pytest.warns(RoundingWarning, match=r"perception_delay = 0.107 s .* rounded to 0.11 s"):
        rider = Rider(perception_delay=0.107)
    assert rider.perception_delay == pytest.approx(0.11, abs=1e-15)
    with pytest.warns(RoundingWarning, match="preview_time"):
        assert Rider(preview_time=1.234).preview_time == pytest.approx(1.23, abs=1e-15)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert Rider(perception_delay=0.1).perception_delay == 0.1
    # The same draw in a study lands on the same sample count.
    study = {"plant": "whipple", "rider": {"perception_delay": 0.107, "preview_time": 1.234}}
    table = montecarlo.run(study, n=1, rng=0).table
    assert table["rider.perception_delay"][0] == pytest.approx(rider.perception_delay, abs=1e-15)
    assert table["rider.preview_time"][0] == pytest.approx(1.23, abs=1e-15)
    # Bad values are still refused by name.
    with pytest.raises(ValueError, match="perception_delay"):
        Rider(perception_delay=-0.107)


def test_design_needs_a_positive_speed() -> None:
    with pytest.raises(ValueError, match="speed"):
        Rider().design(0.0)


def test_gain_schedule_has_one_design_per_speed() -> None:
    schedule = Rider().gain_schedule([2.0, 4.0, 6.0])
    assert schedule["K"].shape == (3, 1, 8)
    assert schedule["preview_gains"].shape == (3, 200, 1)


@pytest.mark.parametrize("speed", [3.0, 5.0, 7.0])
def test_the_rider_loop_gain_is_python_controls_and_crosses_once_where_stated(speed):
    # The loop broken at the command, K (zI - A_d)^-1 B_d, against python-control's
    # frequency response of the same discrete system; the crossover frequency
    # lies where its magnitude is 1 and above it the loop stays below 1.
    control = pytest.importorskip("control")
    design = Rider().design(speed, WhippleModel())
    omegas = np.geomspace(0.05, 100.0, 40)
    loop = control.ss(design.A_d, design.B_d, design.K, 0.0, dt=design.sample_time)
    expected = np.asarray(control.frequency_response(loop, omegas).complex).ravel()
    np.testing.assert_allclose(design.loop_gain(omegas), expected, rtol=1e-10)
    crossover = design.crossover_frequency()
    assert abs(abs(design.loop_gain([crossover])[0]) - 1.0) < 1e-8
    above = np.geomspace(crossover * 1.01, 0.99 * np.pi / design.sample_time, 200)
    assert np.all(np.abs(design.loop_gain(above)) < 1.0)


@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan, 1e4])
def test_the_rider_loop_gain_refuses_frequencies_naming_them(bad):
    design = Rider().design(5.0, WhippleModel())
    with pytest.raises(ValueError, match="frequencies"):
        design.loop_gain([1.0, bad])
