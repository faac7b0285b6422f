"""Steady turns of the linear and nonlinear plants (issue 18, "Linear or nonlinear:
where it matters"): the core's linear turns against a NumPy solve of the reference
state spaces, its nonlinear turns against the reference nonlinear equations (their
residual at the returned solution), over random valid parameter sets; the linear
range behind the small-angle flag; the Python API and its figure."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from physics_sets import rider_sets
from scipy.optimize import brentq

import bikerider
from bikerider import (
    DetailedModel,
    ExtendedModel,
    NonlinearWhippleModel,
    WhippleModel,
    steady,
    steady_turn,
)
from bikerider.reference import analysis as ref_analysis
from bikerider.reference import detailed as ref_detailed
from bikerider.reference import extended as ref_extended
from bikerider.reference import nonlinear as ref
from bikerider.reference import steady as ref_steady
from bikerider.reference import whipple as ref_whipple
from bikerider.simulate import SMALL_ANGLE_LIMIT

from conftest import whipple_parameters

G = 9.81


def reference_turn(
    a_matrix: np.ndarray,
    b_matrix: np.ndarray,
    states: list[str],
    yaw_row: np.ndarray,
    v: float,
    a: float,
    torque: int,
) -> tuple[np.ndarray, float]:
    """The equilibrium [A b_T; yaw_row 0] [x; T] = [0; a / v] by NumPy."""
    n = len(states)
    m = np.zeros((n + 1, n + 1))
    m[:n, :n] = a_matrix
    m[:n, n] = b_matrix[:, torque]
    m[n, :n] = yaw_row
    rhs = np.zeros(n + 1)
    rhs[n] = a / v
    x = np.linalg.solve(m, rhs)
    return x[:n], float(x[n])


def assert_close(actual: float, expected: float, scale: float, what: str) -> None:
    assert abs(actual - expected) <= 1e-9 * scale, (what, actual, expected)


@settings(max_examples=40, deadline=None)
@given(p=whipple_parameters(), v=st.floats(0.5, 10.0), a=st.floats(-8.0, 8.0))
def test_linear_whipple_turn_equals_the_reference_solve(p: dict, v: float, a: float) -> None:
    a_matrix, b_matrix = ref_whipple.state_space(p, v)
    states = ["roll", "steer", "roll_rate", "steer_rate"]
    yaw, _ = ref_analysis.kinematic_rows(states, p, v)
    x, torque = reference_turn(a_matrix, b_matrix, states, yaw, v, a, 1)
    t = steady_turn(WhippleModel(p), v, a)
    scale = max(abs(x[0]), abs(x[1]), 1e-12)
    assert_close(float(t.roll), x[0], scale, "roll")
    assert_close(float(t.steer), x[1], scale, "steer")
    assert_close(float(t.steer_torque), torque, max(abs(torque), 1e-12), "steer torque")
    k0 = ref_whipple.canonical_matrices(p)[2]
    lean = x[0] + k0[0, 1] / k0[0, 0] * x[1]
    assert_close(float(t.system_lean), lean, scale, "system lean")
    assert float(t.yaw_rate) == pytest.approx(a / v, rel=1e-14, abs=1e-300)
    assert float(t.pitch) == 0.0 and float(t.drive_torque) == 0.0 and t.lean is None


@settings(max_examples=25, deadline=None)
@given(sets=rider_sets(), v=st.floats(1.0, 10.0), a=st.floats(-8.0, 8.0))
def test_linear_turns_with_a_torso_and_tyres_equal_the_reference_solve(
    sets: tuple, v: float, a: float
) -> None:
    rear, torso, tyres = sets
    for model, (a_matrix, b_matrix) in (
        (ExtendedModel(rear, torso), ref_extended.state_space(rear, torso, v)),
        (
            DetailedModel(rear, torso, tyres),
            ref_detailed.state_space(rear, torso, tyres, v),
        ),
    ):
        states = model.state_names
        yaw, _ = ref_analysis.kinematic_rows(states, rear, v)
        torque = model.input_names.index("steer_torque")
        x, t_ref = reference_turn(a_matrix, b_matrix, states, yaw, v, a, torque)
        t = steady_turn(model, v, a)
        scale = np.abs(x[[states.index("roll"), states.index("steer")]]).max() + 1e-12
        for name, value in (("roll", t.roll), ("steer", t.steer), ("lean", t.lean)):
            assert value is not None
            assert_close(float(value), x[states.index(name)], scale, f"{model.name} {name}")
        assert_close(float(t.steer_torque), t_ref, abs(t_ref) + 1e-12, f"{model.name} torque")


def nonlinear_residual(p: dict, v: float, turn: steady.SteadyTurn) -> tuple[np.ndarray, float]:
    """The reference equations at the turn: roll and steer accelerations and
    v × yaw rate − a (its residual), and the reference's drive torque."""
    state = ref.upright_state(p, v)
    state[3], state[4], state[5] = float(turn.roll), float(turn.pitch), float(turn.steer)
    derivative, pitch, drive = ref.evaluate(p, state, [0.0, float(turn.steer_torque), 0.0, 0.0])
    assert pitch == pytest.approx(float(turn.pitch), abs=1e-12)
    lateral = v * derivative[2] - float(turn.lateral_acceleration)
    return np.array([derivative[8], derivative[9], lateral]), drive


@settings(max_examples=40, deadline=None)
@given(p=whipple_parameters(), v=st.floats(3.0, 8.0), fraction=st.floats(-0.6, 0.6))
def test_nonlinear_turn_solves_the_reference_equations(p: dict, v: float, fraction: float) -> None:
    turn = steady_turn(NonlinearWhippleModel(p), v, fraction * G)
    residual, drive = nonlinear_residual(p, v, turn)
    assert np.abs(residual).max() < 1e-9, residual
    # The held speed needs no drive torque (no dissipation, constant energy).
    assert abs(drive) < 1e-9 and abs(float(turn.drive_torque)) < 1e-9


def test_the_benchmark_turns_solve_the_reference_equations_up_to_0_8_g() -> None:
    p = bikerider.WhippleParameters.benchmark().as_dict()
    plant = NonlinearWhippleModel()
    for v in (2.0, 4.0, 7.0):
        turns = steady_turn(plant, v, np.linspace(-0.8, 0.8, 9) * G)
        for k in range(9):
            one = dataclasses.replace(
                turns,
                **{
                    f.name: getattr(turns, f.name)[k]
                    for f in dataclasses.fields(turns)
                    if isinstance(getattr(turns, f.name), np.ndarray)
                },
            )
            residual, _ = nonlinear_residual(p, v, one)
            assert np.abs(residual).max() < 1e-9, (v, k, residual)


def test_a_free_speed_plant_has_the_same_turns_and_no_drive_torque() -> None:
    a = np.array([0.5, 2.0, 6.0])
    held = steady_turn(NonlinearWhippleModel(), 4.0, a)
    free = steady_turn(NonlinearWhippleModel(speed="free"), 4.0, a)
    for name in ("roll", "steer", "steer_torque", "pitch", "radius"):
        np.testing.assert_allclose(getattr(free, name), getattr(held, name), rtol=1e-9)
    assert np.abs(free.drive_torque).max() < 1e-9 and np.abs(held.drive_torque).max() < 1e-9


def test_the_arrays_follow_the_shape_of_the_lateral_accelerations() -> None:
    plant = NonlinearWhippleModel()
    one = steady_turn(plant, 5.0, 2.0)
    assert one.roll.shape == () and one.lean is None and one.plant == "nonlinear_whipple"
    grid = steady_turn(WhippleModel(), 5.0, np.ones((2, 3)))
    assert grid.roll.shape == (2, 3) and np.all(grid.roll == grid.roll[0, 0])
    with pytest.raises(dataclasses.FrozenInstanceError):
        one.roll = np.zeros(())  # type: ignore[misc]
    torso = steady_turn(ExtendedModel(), 5.0, [1.0, 2.0])
    assert torso.lean is not None and torso.lean.shape == (2,) and torso.linear
    assert float(steady_turn(WhippleModel(), 5.0, 0.0).radius) == math.inf


def test_bad_input_is_refused_by_name() -> None:
    plant = NonlinearWhippleModel()
    with pytest.raises(ValueError, match="speed"):
        steady_turn(plant, 0.0, 1.0)
    with pytest.raises(ValueError, match="speed"):
        steady_turn(WhippleModel(), -3.0, 1.0)
    with pytest.raises(ValueError, match="lateral_acceleration = NaN m/s²: must be finite"):
        steady_turn(WhippleModel(), 3.0, [1.0, math.nan])
    with pytest.raises(TypeError, match="lateral_acceleration"):
        steady_turn(plant, 3.0, "1.0")
    with pytest.raises(TypeError, match="speed"):
        steady_turn(plant, "3", 1.0)
    with pytest.raises(TypeError, match="plant = dict"):
        steady_turn({}, 3.0, 1.0)  # type: ignore[arg-type]
    # Beyond what the bicycle can hold: the steer angle would pass a right angle.
    with pytest.raises(ValueError, match=r"lateral_acceleration = 49\.05.*speed = 1 m/s"):
        steady_turn(plant, 1.0, 5.0 * G)
    with pytest.raises(TypeError, match="nonlinear"):
        steady.linear_range(WhippleModel())  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="tolerance"):
        steady.linear_range(plant, tolerance=1.5)


def test_the_small_angle_limit_is_the_linear_range_of_the_benchmark() -> None:
    r = steady.linear_range(NonlinearWhippleModel())
    assert r.roll == pytest.approx(SMALL_ANGLE_LIMIT, abs=5e-7)
    assert r.tolerance == 0.02 and steady.RANGE_SPEEDS == (4.0, 7.0)
    assert len(r.edges) == 6 and {e.quantity for e in r.edges} == set(steady.COMPARED)
    limiting = r.limiting
    assert (limiting.speed, limiting.quantity) == (4.0, "steer_torque")
    # At the edge the linear steer torque is 2 % off the nonlinear one.
    assert limiting.lateral_acceleration is not None
    a = limiting.lateral_acceleration
    nl = steady_turn(NonlinearWhippleModel(), 4.0, a)
    lin = steady_turn(WhippleModel(), 4.0, a)
    assert float(lin.steer_torque / nl.steer_torque) - 1.0 == pytest.approx(0.02, abs=1e-8)
    assert float(nl.roll) == pytest.approx(r.roll, abs=1e-12)
    # A looser tolerance gives a wider range.
    assert steady.linear_range(NonlinearWhippleModel(), tolerance=0.05).roll > r.roll


def test_the_figure_has_its_panels_and_lines() -> None:
    pytest.importorskip("matplotlib")
    fig = steady.plot_steady_turns([WhippleModel(), NonlinearWhippleModel()], [4.0, 7.0], points=5)
    axes = fig.axes
    assert len(axes) == 3
    assert [ax.get_title() for ax in axes] == ["steady roll", "steer angle", "steer torque"]
    assert all(len(ax.get_lines()) >= 4 for ax in axes)
    labels = [line.get_label() for line in axes[0].get_lines()]
    assert "nonlinear_whipple, 7 m/s" in labels and "whipple, 4 m/s" in labels
    with pytest.raises(ValueError, match="points"):
        steady.plot_steady_turns([WhippleModel()], [4.0], points=1)


def test_the_core_range_and_turns_equal_the_reference_ones() -> None:
    # The reference solves its own equations by fsolve and brentq.
    p = bikerider.WhippleParameters.benchmark().as_dict()
    plant = NonlinearWhippleModel()
    for v, fraction in ((2.0, 0.3), (4.0, 0.8), (7.0, -0.5)):
        expected = ref_steady.nonlinear_turn(p, v, fraction * G)
        t = steady_turn(plant, v, fraction * G)
        got = np.array([float(t.roll), float(t.steer), float(t.steer_torque)])
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(
            [float(steady_turn(WhippleModel(), v, fraction * G).roll)],
            [ref_steady.linear_turn(p, v, fraction * G)[0]],
            rtol=1e-12,
        )
    core = steady.linear_range(plant).roll
    assert ref_steady.linear_range(p, steady.RANGE_SPEEDS) == pytest.approx(core, abs=1e-9)


@pytest.mark.parametrize("v", [1.5, 2.0, 3.0, 4.0, 5.0, 7.0, 10.0])
def test_the_flag_on_roll_and_steer_trips_near_the_edge_at_every_speed(v: float) -> None:
    # The bound comes from 4 and 7 m/s; held to both roll and steer angle it also
    # trips at the other speeds no later than where the linear turn leaves 2.5 %
    # (the steer angle catches the slow, tight turns, the roll the fast ones; from
    # 7 m/s on it trips early, at 0.1-0.2 %). Not near the capsize speed (6.02
    # m/s), where the linear steady steer torque is nearly zero and its relative
    # difference means nothing.
    plant, linear = NonlinearWhippleModel(), WhippleModel()

    def largest_angle(a: float) -> float:
        t = steady_turn(plant, v, a)
        return max(abs(float(t.roll)), abs(float(t.steer))) - SMALL_ANGLE_LIMIT

    trip = brentq(largest_angle, 1e-4, 0.5 * G, xtol=1e-12)
    nl, lin = steady_turn(plant, v, trip), steady_turn(linear, v, trip)
    worst = max(abs(float(getattr(lin, q) / getattr(nl, q)) - 1.0) for q in steady.COMPARED)
    assert worst < 0.025, worst
