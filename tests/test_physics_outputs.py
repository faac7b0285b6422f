"""Kinematic outputs and transfer functions: the yaw-rate, heading and
lateral-position realisations written by hand (heading psi' = yaw rate, lateral
position y' = v psi + lateral velocity of the rear contact, Meijaard et al. 2007
eq. A.42 for the no-slip yaw rate), against the core's; the transfer function's
gain and DC gain against python-control on the exported state space
(``model.to_control``), for the three models over random parameter sets."""

from __future__ import annotations

import control
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from physics_sets import core_only, kinematic_rows, rider_sets

from bikerider import DetailedModel, ExtendedModel, WhippleModel, analysis

from conftest import whipple_parameters

pytestmark = core_only

OUTPUTS = ["yaw_rate", "heading", "lateral_position"]
#: Test frequencies [1/s]: off the axes, on the imaginary axis, real.
POINTS = np.array([0.3 + 1.0j, 2.0j, 5.0, -0.7 + 3.0j, 20.0j, 0.05 + 0.1j])


def hand_realisation(model, speed: float, output: str):
    """(A, b, c) from the steer torque to ``output`` with the output rows by hand."""
    a, b = model.state_space(speed)
    b = b[:, model.input_names.index("steer_torque")]
    yaw, lateral = kinematic_rows(model, speed)
    n = a.shape[0]
    if output == "yaw_rate":
        return a, b, yaw
    if output == "heading":
        big = np.zeros((n + 1, n + 1))
        big[:n, :n] = a
        big[n, :n] = yaw
        c = np.zeros(n + 1)
        c[n] = 1.0
        return big, np.append(b, 0.0), c
    big = np.zeros((n + 2, n + 2))
    big[:n, :n] = a
    big[n, :n] = yaw
    big[n + 1, :n] = lateral
    big[n + 1, n] = speed
    c = np.zeros(n + 2)
    c[n + 1] = 1.0
    return big, np.append(b, [0.0, 0.0]), c


def response(a, b, c, s: complex) -> complex:
    return complex(c @ np.linalg.solve(s * np.eye(a.shape[0]) - a, b))


# Trails of at least 1 cm: as the trail goes to zero, the lateral position's
# leading Markov parameter (proportional to it) does too, and where the core
# calls it zero (raising the relative degree) is a threshold, not physics.
with_trail = rider_sets().filter(lambda s: s[0]["c"] > 0.01)
models = st.one_of(
    whipple_parameters().filter(lambda p: p["c"] > 0.01).map(WhippleModel),
    with_trail.map(lambda s: ExtendedModel(s[0], s[1])),
    with_trail.map(lambda s: DetailedModel(*s)),
)


@settings(max_examples=30)
@given(model=models, speed=st.floats(0.5, 10.0), output=st.sampled_from(OUTPUTS))
def test_output_realisations_equal_the_hand_built_ones(model, speed, output):
    hand = hand_realisation(model, speed, output)
    core = analysis.siso_state_space(model, "steer_torque", output, speed)
    tf = analysis.transfer_function(model, "steer_torque", output, speed)
    for s in POINTS:
        want = response(*hand, s)
        # Two solves of the same well-posed system: round-off.
        assert abs(response(*core, s) - want) <= 1e-9 * abs(want), (s, output)
        # Poles and zeros are roots: their error grows with the condition of
        # the (up to 12-state) eigenproblems, hence the looser bound.
        assert abs(tf(s) - want) <= 1e-6 * abs(want), (s, output)


def markov_gain(a, b, c) -> tuple[float, int]:
    """The first non-zero Markov parameter c A^(r-1) b and the relative degree r."""
    x = b
    for r in range(1, a.shape[0] + 1):
        value = float(c @ x)
        # Structural zeros come out as round-off of the solve with Mx (1e-16
        # relative); any physical coupling is far above 1e-10.
        if abs(value) > 1e-10 * np.linalg.norm(c) * np.linalg.norm(x):
            return value, r
        x = a @ x
    raise AssertionError("no non-zero Markov parameter")


@settings(max_examples=30)
@given(model=models, speed=st.floats(0.5, 10.0), output=st.sampled_from(OUTPUTS))
def test_gain_and_dc_gain_equal_python_control(model, speed, output):
    exported = model.to_control(speed)
    a, b = exported.A, exported.B[:, model.input_names.index("steer_torque")]
    hand = hand_realisation(model, speed, output)
    np.testing.assert_array_equal(hand[0][: a.shape[0], : a.shape[0]], a)
    np.testing.assert_array_equal(hand[1][: a.shape[0]], b)
    sys = control.ss(hand[0], hand[1].reshape(-1, 1), hand[2].reshape(1, -1), 0.0)
    tf = analysis.transfer_function(model, "steer_torque", output, speed)
    gain, degree = markov_gain(*hand)
    assert tf.relative_degree == degree
    assert abs(tf.gain - gain) <= 1e-10 * abs(gain)
    # python-control's transfer function: leading numerator over leading
    # denominator coefficient is the same gain.
    # The numerator comes padded to the denominator's length (index 0 is s^n), so
    # its leading coefficient is at the relative degree.
    g = control.ss2tf(sys)
    num, den = np.ravel(g.num[0][0]), np.ravel(g.den[0][0])
    num = np.concatenate([np.zeros(den.size - num.size), num])
    assert abs(num[degree] / den[0] - gain) <= 1e-6 * abs(gain)
    if output == "yaw_rate":
        # Heading and lateral position integrate: no DC gain. The yaw rate's is
        # -c A^-1 b, as python-control computes it.
        dc = float(np.real(control.dcgain(sys)))
        assert abs(float(np.real(tf(0.0))) - dc) <= 1e-6 * abs(dc)
        assert abs(response(*hand, 0.0) - dc) <= 1e-9 * abs(dc)
