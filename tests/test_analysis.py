"""Transfer functions, bandwidth bounds and controllability against published
values, python-control and an independent NumPy/SciPy computation."""

from __future__ import annotations

import json

import control
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment
from test_models_crosscheck import rider_sets

from bikerider import DetailedModel, ExtendedModel, WhippleModel, analysis
from bikerider.reference import analysis as ref
from bikerider.reference import detailed as ref_detailed
from bikerider.reference import extended as ref_extended
from bikerider.reference import whipple as ref_whipple

from conftest import whipple_parameters

OUTPUTS = ["roll", "steer", "roll_rate", "steer_rate", "yaw_rate", "heading", "lateral_position"]


def matched_relative_error(got: np.ndarray, want: np.ndarray) -> float:
    assert got.size == want.size, (got, want)
    if got.size == 0:
        return 0.0
    rows, cols = linear_sum_assignment(np.abs(got[:, None] - want[None, :]))
    return float(np.max(np.abs(got[rows] - want[cols]) / np.maximum(1.0, np.abs(want[cols]))))


@pytest.mark.parametrize("speed", [0.5, 2.0, 4.0, 6.0, 9.0])
def test_steer_torque_to_steer_zeros_are_speed_independent(speed):
    tf = analysis.transfer_function(WhippleModel(), "steer_torque", "steer", speed)
    np.testing.assert_allclose(np.sort(tf.zeros.real), [-3.1347, 3.1347], atol=5e-5)
    np.testing.assert_allclose(tf.zeros.imag, 0.0, atol=1e-9)
    assert not tf.minimum_phase


@pytest.mark.parametrize("output", ["heading", "lateral_position"])
@pytest.mark.parametrize("speed", [1.0, 4.0, 8.0])
def test_heading_and_lateral_position_are_non_minimum_phase(output, speed):
    tf = analysis.transfer_function(WhippleModel(), "steer_torque", output, speed)
    assert tf.rhp_zeros.size == 1
    assert tf.rhp_zeros[0].real == pytest.approx(3.1347, abs=5e-5)


@pytest.mark.parametrize("output", OUTPUTS)
@pytest.mark.parametrize("speed", [1.0, 5.0])
def test_poles_and_zeros_agree_with_python_control(output, speed):
    model = WhippleModel()
    a, b, c = analysis.siso_state_space(model, "steer_torque", output, speed)
    sys = control.ss(a, b.reshape(-1, 1), c.reshape(1, -1), 0.0)
    tf = analysis.transfer_function(model, "steer_torque", output, speed)
    assert matched_relative_error(tf.poles, np.asarray(control.poles(sys))) < 1e-6
    assert matched_relative_error(tf.zeros, np.asarray(control.zeros(sys))) < 1e-6


@given(whipple_parameters(), st.floats(0.5, 10.0), st.sampled_from(OUTPUTS))
def test_zeros_agree_with_the_rosenbrock_pencil(p, speed, output):
    assume(ref_whipple.is_physical(p))
    model = WhippleModel(p)
    a, b, c = analysis.siso_state_space(model, "steer_torque", output, speed)
    tf = analysis.transfer_function(model, "steer_torque", output, speed)
    want = ref.invariant_zeros(a, b, c)
    # A trail of nanometres makes the heading's and the lateral position's
    # leading Markov parameter (proportional to the trail) vanish to rounding:
    # the pencil then has a zero near -v/c (-5e8 rad/s at c = 1e-9 m) that the
    # core, by its relative-degree threshold, puts at infinity. Zeros beyond
    # 1e6 rad/s are compared as at infinity on both sides.
    got = tf.zeros[np.abs(tf.zeros) < 1e6]
    want = want[np.abs(want) < 1e6]
    # Zeros are roots of a polynomial: as sensitive as the pencil's eigenvalues;
    # 1e-6 relative leaves room for near-double zeros while catching any error.
    assert matched_relative_error(got, want) < 1e-6


def test_frequency_response_equals_zpk_form():
    model = WhippleModel()
    tf = analysis.transfer_function(model, "steer_torque", "roll", 3.0)
    bode = analysis.bode(model, "steer_torque", "roll", 3.0, np.logspace(-1, 2, 50))
    np.testing.assert_allclose(bode.response, tf(1j * bode.omega), rtol=1e-9)
    assert np.all(np.isfinite(bode.phase_deg))


def test_bandwidth_limits_of_the_benchmark():
    limits = analysis.bandwidth_limits(WhippleModel(), [1.0, 5.0])
    by_key = {(lim.output, lim.speed): lim for lim in limits}
    # Below the weave speed the unstable weave pair bounds the crossover from below
    # and the 3.13 rad/s zero from above: the heading loop cannot be closed alone.
    low = by_key[("heading", 1.0)]
    assert low.upper == pytest.approx(3.1347 / 2, abs=1e-4)
    assert low.lower > low.upper and low.conflict
    # In the self-stable range only the zero remains.
    stable = by_key[("heading", 5.0)]
    assert stable.lower == 0.0 and not stable.conflict
    assert by_key[("roll", 5.0)].upper == np.inf


@given(whipple_parameters(), st.floats(0.5, 10.0))
def test_modal_controllability_equals_reference(p, speed):
    assume(ref_whipple.is_physical(p))
    model = WhippleModel(p)
    result = analysis.controllability(model, [speed])
    a, b = ref_whipple.state_space(p, speed)
    values, angles = ref.modal_angles(a, b)
    rows, cols = linear_sum_assignment(np.abs(result.eigenvalues[0][:, None] - values[None, :]))
    # Angles near 0 or 90 deg come from arccos near 1 or 0; compare cosines, whose
    # error follows the eigenvector error (small unless modes nearly coincide).
    got = np.cos(np.radians(result.angles_deg[0][rows]))
    want = np.cos(np.radians(angles[cols]))
    gap = np.min(np.abs(values[:, None] - values[None, :]) + np.eye(4) * 1e300)
    assume(gap > 1e-3)
    np.testing.assert_allclose(got, want, atol=1e-7)


def test_kalman_rank_and_gramian_against_reference():
    model = WhippleModel()
    result = analysis.controllability(model, [2.0], horizon=0.8)
    a, b = ref_whipple.state_space(ref_whipple.BENCHMARK, 2.0)
    for j in range(2):
        assert result.kalman_rank[0, j] == ref.kalman_rank(a, b[:, [j]]) == 4
        w = ref.gramian(a, b[:, [j]], 0.8)
        assert result.minimum_energy[0, j] == pytest.approx(1.0 / w[0, 0], rel=1e-8)
        # The core's energy to a full target state, x_f^T W^-1 x_f, on the same W.
        target = np.array([1.0, 0.0, 0.0, 0.0])
        _, full = model._core.gramian(2.0, model.input_names[j], 0.8, target)
        assert full == pytest.approx(target @ np.linalg.solve(w, target), rel=1e-6)


def test_controllability_json_shape():
    result = analysis.controllability(WhippleModel(), [1.0, 2.0])
    out = result.to_json()
    assert out["inputs"] == ["roll_torque", "steer_torque"]
    assert len(out["modes"]) == 2 and len(out["modes"][0]) == 4
    assert len(out["modes"][0][0]["angles_deg"]) == 2


def test_bad_names_raise_value_error():
    model = WhippleModel()
    with pytest.raises(ValueError, match="input = lean_torque: unknown for the whipple model"):
        analysis.transfer_function(model, "lean_torque", "roll", 3.0)
    with pytest.raises(ValueError, match="output = pitch: unknown"):
        analysis.transfer_function(model, "steer_torque", "pitch", 3.0)
    with pytest.raises(ValueError, match="horizon"):
        analysis.controllability(model, [2.0], horizon=-1.0)


def test_least_energy_is_positive_or_not_computable():
    """Stiff, short-lagged tyres make the Gramian inaccurate (it once gave W_rr < 0,
    a negative energy); such an entry is reported as not computable (inf)."""
    from bikerider import DetailedModel, Tyre, TyreParameters

    tyre = Tyre({"cornering_stiffness": 1e3, "camber_stiffness": 0.57, "relaxation_length": 1e-3})
    model = DetailedModel(tyres=TyreParameters(rear=tyre, front=tyre))
    energy = analysis.controllability(model, [0.5, 1.0, 2.0, 4.0]).minimum_energy
    assert not np.isnan(energy).any()
    assert np.all(energy > 0.0)


def test_transfer_function_knows_its_model_and_name():
    from bikerider import ExtendedModel

    tf = analysis.transfer_function(ExtendedModel(), "lean_torque", "roll", 2.5)
    assert tf.model == "extended"
    assert tf.name == "extended_lean_torque_to_roll_v2p5" and tf.name.isidentifier()
    assert analysis.output_names(ExtendedModel())[-3:] == [
        "yaw_rate",
        "heading",
        "lateral_position",
    ]


# Roots at the origin (issue 17): the heading's and lateral position's
# integrators and a rate output's zero come out exactly; the right-half-plane
# test is relative to the system's scale.


def _exactly_zero(values: np.ndarray) -> int:
    return int(np.sum(values == 0))


@pytest.mark.parametrize("model", [WhippleModel(), ExtendedModel(), DetailedModel()])
def test_no_spurious_unstable_pole_at_a_self_stable_speed(model):
    tf = analysis.transfer_function(model, "steer_torque", "lateral_position", 4.5)
    # Was [2.5e-08] on the Whipple model: the double pole at the origin split.
    assert tf.rhp_poles.size == 0, tf.poles
    assert _exactly_zero(tf.poles) == 2
    heading = analysis.transfer_function(model, "steer_torque", "heading", 4.5)
    assert _exactly_zero(heading.poles) == 1
    # The python-control export carries an exact s^2 in the denominator and
    # none in the numerator (was 1.1e-13 s + 5.9e-14).
    exported = tf.to_control()
    den = np.asarray(exported.den[0][0])
    num = np.asarray(exported.num[0][0])
    assert den[-1] == 0.0 and den[-2] == 0.0 and den[-3] != 0.0
    assert num[-1] != 0.0
    # The exported state space keeps the integrators' structure: psi and y
    # feed nothing before them, so the block above and on their diagonal is 0.
    ss = analysis.realisation(model, "steer_torque", "lateral_position", 4.5).to_control()
    assert np.all(ss.A[:-1, -2] == 0.0) and np.all(ss.A[:, -1] == 0.0)


def test_cli_tf_json_has_no_spurious_unstable_pole():
    from test_cli import run

    result = run(
        "tf", "--input", "steer_torque", "--output", "lateral_position", "--speed", "4.5", "--json"
    )
    out = json.loads(result.stdout)
    assert out["rhp_poles"] == []
    assert sum(1 for p in out["poles"] if p == [0.0, 0.0]) == 2


@pytest.mark.parametrize("output", ["roll_rate", "steer_rate"])
def test_rate_outputs_have_an_exact_zero_at_the_origin(output):
    tf = analysis.transfer_function(WhippleModel(), "steer_torque", output, 4.5)
    angle = analysis.transfer_function(WhippleModel(), "steer_torque", output[:-5], 4.5)
    assert _exactly_zero(tf.zeros) == 1
    assert matched_relative_error(tf.zeros[tf.zeros != 0], angle.zeros) < 1e-9
    assert tf.relative_degree == angle.relative_degree - 1


def test_rhp_test_is_relative_to_the_system_scale():
    def tf(poles):
        return analysis.TransferFunction(
            "steer_torque", "roll", 4.0, np.asarray(poles, complex), np.zeros(0, complex), 1.0, 2
        )

    # 5e-6 is below 1e-9 of a system whose fastest pole is 1e4 rad/s (within
    # its rounding) but a genuine slow divergence on a system of 1 rad/s.
    assert tf([-1e4, 5e-6]).rhp_poles.size == 0
    assert tf([-1.0, 5e-6]).rhp_poles.size == 1
    # The same system in another unit of time answers the same.
    assert tf([-1e-4, 5e-14]).rhp_poles.size == 0
    assert tf([-1e-8, 5e-14]).rhp_poles.size == 1


def _reference_tf(kind, parameters, speed, input, output):
    if kind == "whipple":
        a, b = ref_whipple.state_space(parameters, speed)
        states, inputs, bicycle = (
            ["roll", "steer", "roll_rate", "steer_rate"],
            [
                "roll_torque",
                "steer_torque",
            ],
            parameters,
        )
    elif kind == "extended":
        rear, torso, _ = parameters
        a, b = ref_extended.state_space(rear, torso, speed)
        states = ["roll", "lean", "steer", "roll_rate", "lean_rate", "steer_rate"]
        inputs, bicycle = ["lean_torque", "steer_torque"], rear
    else:
        rear, torso, tyres = parameters
        a, b = ref_detailed.state_space(rear, torso, tyres, speed)
        states, inputs, bicycle = (
            ref_detailed.STATES,
            ["steer_torque", "lean_torque", "lateral_force"],
            rear,
        )
    column = b[:, inputs.index(input)]
    return ref.transfer_function(a, column, list(states), output, bicycle, speed)


def _compare_with_reference(model, kind, parameters, speed, input, output):
    got = analysis.transfer_function(model, input, output, speed)
    want = _reference_tf(kind, parameters, speed, input, output)
    case = f"{kind} {input} -> {output} at {speed}"
    # Roots at the origin: exactly, and as many on both sides.
    assert _exactly_zero(got.poles) == _exactly_zero(want["poles"]), case
    assert _exactly_zero(got.zeros) == _exactly_zero(want["zeros"]), case
    assert got.relative_degree == want["relative_degree"], case
    assert got.gain == pytest.approx(want["gain"], rel=1e-8), case
    assert matched_relative_error(got.poles, want["poles"]) < 1e-7, case
    # Zeros beyond 1e6 rad/s count as at infinity on both sides (see
    # test_zeros_agree_with_the_rosenbrock_pencil).
    gz, wz = got.zeros[np.abs(got.zeros) < 1e6], want["zeros"][np.abs(want["zeros"]) < 1e6]
    assert matched_relative_error(gz, wz) < 1e-6, case


@given(
    whipple_parameters(),
    st.floats(0.5, 10.0),
    st.sampled_from(OUTPUTS),
    st.sampled_from(["roll_torque", "steer_torque"]),
)
def test_whipple_transfer_functions_equal_the_reference(p, speed, output, input):
    assume(ref_whipple.is_physical(p))
    _compare_with_reference(WhippleModel(p), "whipple", p, speed, input, output)


@settings(max_examples=40, deadline=None)
@given(rider_sets(), st.floats(0.5, 10.0), st.data())
def test_extended_and_detailed_transfer_functions_equal_the_reference(sets, speed, data):
    rear, torso, tyres = sets
    for kind, model in [
        ("extended", ExtendedModel(rear, torso)),
        ("detailed", DetailedModel(rear, torso, tyres)),
    ]:
        input = data.draw(st.sampled_from(model.input_names), label=f"{kind} input")
        output = data.draw(st.sampled_from(analysis.output_names(model)), label=f"{kind} output")
        _compare_with_reference(model, kind, sets, speed, input, output)


@pytest.mark.parametrize("kind", ["whipple", "extended", "detailed"])
def test_every_pair_of_the_default_models_equals_the_reference(kind):
    model = {"whipple": WhippleModel, "extended": ExtendedModel, "detailed": DetailedModel}[kind]()
    if kind == "whipple":
        parameters = ref_whipple.BENCHMARK
    else:
        rear = ref_extended.benchmark_rear_frame()
        parameters = (rear, dict(ref_extended.DEFAULT_TORSO), ref_detailed.DEFAULT_TYRES)
    for speed in [1.0, 4.5, 7.0]:
        for input in model.input_names:
            for output in analysis.output_names(model):
                _compare_with_reference(model, kind, parameters, speed, input, output)
