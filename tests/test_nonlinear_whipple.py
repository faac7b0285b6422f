"""The nonlinear Carvallo-Whipple bicycle (issue 18, the plant): the Rust core through
its `_core` functions and the NumPy reference (bikerider.reference.nonlinear) against
the nonlinear benchmark of Basu-Mandal, Chatterjee & Papadopoulos (2007), Table 1,
against the linear Whipple model about upright straight running, and against each
other over random states, inputs and parameter sets."""

from __future__ import annotations

import json
import math
import pickle
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bikerider import NonlinearWhippleModel, WhippleModel, WhippleParameters, _core
from bikerider.reference import nonlinear as ref
from bikerider.reference import whipple as ref_whipple

from conftest import DATA, whipple_parameters

BASU = json.loads((DATA / "basu_mandal_2007.json").read_text())
SHIPPED = sorted(DATA.glob("*Benchmark.txt"))


def basu_state() -> np.ndarray:
    """Table 1's state in bikerider's coordinates (the file's "conversion")."""
    b = BASU["state"]
    state = np.zeros(11)
    state[2] = -b["theta"]
    state[3] = math.pi / 2 - b["psi"]
    state[4] = math.pi - b["phi"]
    state[5] = -b["psif"]
    state[6] = -b["betar"]
    state[7] = -b["betaf"]
    state[8:] = [-b["psid"], -b["psifd"], -b["betard"]]
    return state


def basu_from(udot: np.ndarray, rates: np.ndarray, state: np.ndarray, r: float) -> dict:
    """bikerider's coordinate accelerations in Basu-Mandal's coordinates."""
    yaw, roll = state[2], state[3]
    yaw_rate, roll_rate = rates[2], rates[3]
    yaw_acc, roll_acc = udot[2], udot[3]
    sr, cr, sy, cy = math.sin(roll), math.cos(roll), math.sin(yaw), math.cos(yaw)
    roll_sin_acc = -sr * roll_rate**2 + cr * roll_acc
    d2_sin_sin = (
        roll_sin_acc * sy
        + 2 * cr * roll_rate * cy * yaw_rate
        + sr * (-sy * yaw_rate**2 + cy * yaw_acc)
    )
    d2_sin_cos = (
        roll_sin_acc * cy
        - 2 * cr * roll_rate * sy * yaw_rate
        + sr * (-cy * yaw_rate**2 - sy * yaw_acc)
    )
    return {
        "xdd": -(udot[0] - r * d2_sin_sin),
        "ydd": udot[1] + r * d2_sin_cos,
        "zdd": r * (-cr * roll_rate**2 - sr * roll_acc),
        "thetadd": -udot[2],
        "psidd": -udot[3],
        "phidd": -udot[4],
        "psifdd": -udot[5],
        "betardd": -udot[6],
        "betafdd": -udot[7],
    }


def core_evaluate(p, state, inputs, speed="held"):
    derivative, pitch, torque = _core.nonlinear_whipple_evaluate(
        dict(p), list(state), list(inputs), speed
    )
    return np.array(derivative), pitch, torque


@pytest.mark.parametrize("backend", ["core", "reference"])
def test_basu_mandal_table_one(backend: str) -> None:
    p = BASU["parameters"]
    state = basu_state()
    if backend == "core":
        derivative, pitch, _ = core_evaluate(p, state, np.zeros(4), "free")
        udot = np.array(_core.nonlinear_whipple_accelerations(p, list(state), [0.0] * 4, "free"))
    else:
        derivative, pitch, _ = ref.evaluate(p, state, np.zeros(4), "free")
        udot = ref.full_accelerations(p, state, np.zeros(4), "free")
    # The table's pitch and dependent rates follow from its roll, steer and rates.
    assert pitch == pytest.approx(math.pi - BASU["state"]["phi"], rel=1e-11)
    assert derivative[2] == pytest.approx(-BASU["state"]["thetad"], rel=1e-11)
    assert derivative[7] == pytest.approx(-BASU["state"]["betafd"], rel=1e-11)
    converted = basu_from(udot, derivative[:8], state, p["rR"])
    for key, expected in BASU["accelerations"].items():
        assert converted[key] == pytest.approx(expected, rel=1e-10), key


def assert_linearisation(p: dict[str, float], speed: float, backend: str) -> None:
    if backend == "core":
        a, b = _core.nonlinear_whipple_linearised(p, speed)
    else:
        a, b = ref.linearised(p, speed)
    a_lin, b_lin = WhippleModel(p).state_space(speed)
    assert np.abs(a - a_lin).max() <= 1e-9 * np.abs(a_lin).max(), (speed, a, a_lin)
    assert np.abs(b - b_lin).max() <= 1e-9 * np.abs(b_lin).max(), (speed, b, b_lin)


@settings(max_examples=30, deadline=None)
@given(p=whipple_parameters(), speed=st.floats(0.5, 10.0))
def test_linearisation_equals_the_whipple_state_space(p: dict[str, float], speed: float) -> None:
    assert_linearisation(p, speed, "core")


@settings(max_examples=5, deadline=None)
@given(p=whipple_parameters(), speed=st.floats(0.5, 10.0))
def test_reference_linearisation_equals_the_whipple_reference(
    p: dict[str, float], speed: float
) -> None:
    a, b = ref.linearised(p, speed)
    a_lin, b_lin = ref_whipple.state_space(p, speed)
    assert np.abs(a - a_lin).max() <= 1e-9 * np.abs(a_lin).max()
    assert np.abs(b - b_lin).max() <= 1e-9 * np.abs(b_lin).max()


@pytest.mark.parametrize("path", SHIPPED, ids=[f.stem for f in SHIPPED])
def test_linearisation_of_shipped_bicycles(path: Path) -> None:
    p = WhippleParameters.from_file(path).as_dict()
    if p["rR"] == 0.0:
        # The two-mass skate: skates, not wheels; the nonlinear bicycle's wheels roll.
        with pytest.raises(ValueError, match="'rR' = 0"):
            _core.nonlinear_whipple_linearised(p, 1.0)
        return
    for speed in (0.5, 3.0, 6.0, 10.0):
        assert_linearisation(p, speed, "core")


@st.composite
def states(draw: Any) -> np.ndarray:
    """A state near the physical range: any position and heading, roll and steer up
    to 0.8 rad, rates up to 3 rad/s, forward at 0.5-10 m/s (pitch left at zero, the
    solve's starting point)."""
    state = np.zeros(11)
    state[0], state[1] = draw(st.floats(-50, 50)), draw(st.floats(-50, 50))
    state[2] = draw(st.floats(-math.pi, math.pi))
    state[3], state[5] = draw(st.floats(-0.8, 0.8)), draw(st.floats(-0.8, 0.8))
    state[6], state[7] = draw(st.floats(-10, 10)), draw(st.floats(-10, 10))
    state[8], state[9] = draw(st.floats(-3, 3)), draw(st.floats(-3, 3))
    state[10] = -draw(st.floats(0.5, 10.0)) / 0.3
    return state


inputs = st.lists(st.floats(-50, 50), min_size=4, max_size=4)


@settings(max_examples=60, deadline=None)
@given(
    p=whipple_parameters(), state=states(), forces=inputs, speed=st.sampled_from(["held", "free"])
)
def test_core_equals_the_reference(
    p: dict[str, float], state: np.ndarray, forces: list[float], speed: str
) -> None:
    try:
        expected, pitch, torque = ref.evaluate(p, state, forces, speed)
    except ValueError:
        # No pitch puts the front wheel on the ground: the core says so too.
        with pytest.raises(ArithmeticError, match="no pitch"):
            core_evaluate(p, state, forces, speed)
        return
    derivative, core_pitch, core_torque = core_evaluate(p, state, forces, speed)
    scale = np.abs(expected).max()
    assert np.abs(derivative - expected).max() <= 1e-10 * scale, (derivative, expected)
    assert core_pitch == pytest.approx(pitch, rel=1e-10, abs=1e-12)
    assert core_torque == pytest.approx(torque, rel=1e-10, abs=1e-10 * scale)
    udot = _core.nonlinear_whipple_accelerations(p, list(state), list(forces), speed)
    full = ref.full_accelerations(p, state, forces, speed)
    assert np.abs(np.array(udot) - full).max() <= 1e-10 * np.abs(full).max()
    energy = _core.nonlinear_whipple_energy(p, list(state))
    assert energy == pytest.approx(ref.energy(p, state), rel=1e-10)


def test_held_speed_drive_torque_matches_the_free_plant() -> None:
    p = ref_whipple.BENCHMARK
    state = ref.upright_state(p, 4.0)
    state[3], state[5], state[8] = 0.3, 0.1, 0.5
    held, _, torque = core_evaluate(p, state, [0.0, 1.0, 0.0, 5.0], "held")
    assert held[10] == 0.0
    free, _, _ = core_evaluate(p, state, [0.0, 1.0, torque, 5.0], "free")
    assert abs(free[10]) < 1e-10
    np.testing.assert_allclose(free[8:10], held[8:10], rtol=1e-10)


def test_bad_input_names_the_value() -> None:
    p = dict(ref_whipple.BENCHMARK)
    state = list(ref.upright_state(p, 4.0))
    with pytest.raises(ValueError, match="state"):
        _core.nonlinear_whipple_evaluate(p, state[:10], [0.0] * 4)
    with pytest.raises(ValueError, match="inputs"):
        _core.nonlinear_whipple_evaluate(p, state, [0.0] * 3)
    bad = list(state)
    bad[3] = math.nan
    with pytest.raises(ValueError, match="roll"):
        _core.nonlinear_whipple_evaluate(p, bad, [0.0] * 4)
    with pytest.raises(ValueError, match="speed"):
        _core.nonlinear_whipple_evaluate(p, state, [0.0] * 4, "fast")
    with pytest.raises(ValueError, match="rF"):
        _core.nonlinear_whipple_evaluate({**p, "rF": 0.0, "IFyy": 0.0}, state, [0.0] * 4)
    lying = list(state)
    lying[3], lying[5] = 1.9, 1.4
    with pytest.raises(ArithmeticError, match="no pitch"):
        _core.nonlinear_whipple_evaluate(p, lying, [0.0] * 4)


def test_state_names() -> None:
    assert _core.NONLINEAR_STATE_NAMES[3:6] == ["roll", "pitch", "steer"]
    assert _core.NONLINEAR_INPUT_NAMES == [
        "roll_torque",
        "steer_torque",
        "drive_torque",
        "lateral_force",
    ]


def test_public_model_class() -> None:
    model = NonlinearWhippleModel()
    assert model.speed == "held"
    assert len(model.state_names) == 11 and model.state_names[10] == "rear_wheel_rate"
    a, b = model.linearised(5.0)
    a_lin, b_lin = WhippleModel().state_space(5.0)
    assert np.abs(a - a_lin).max() <= 1e-9 * np.abs(a_lin).max()
    assert np.abs(b - b_lin).max() <= 1e-9 * np.abs(b_lin).max()
    free = NonlinearWhippleModel(DATA / "BenchmarkBenchmark.txt", speed="free")
    evaluation = free.evaluate(basu_state())
    expected, pitch, _ = ref.evaluate(BASU["parameters"], basu_state(), np.zeros(4), "free")
    np.testing.assert_allclose(evaluation.derivative, expected, rtol=1e-10, atol=1e-12)
    assert evaluation.pitch == pytest.approx(pitch, rel=1e-12)
    assert free.energy(basu_state()) == pytest.approx(ref.energy(BASU["parameters"], basu_state()))
    udot = free.coordinate_accelerations(basu_state())
    assert udot[3] == pytest.approx(-BASU["accelerations"]["psidd"], rel=1e-10)
    upright = model.upright_state(4.0)
    assert upright[10] == pytest.approx(-4.0 / 0.3)
    assert model.evaluate(upright).drive_torque == pytest.approx(0.0, abs=1e-12)
    clone = pickle.loads(pickle.dumps(free))
    assert clone.speed == "free" and clone.parameters == free.parameters


def test_public_model_class_rejects_bad_input() -> None:
    with pytest.raises(ValueError, match="speed"):
        NonlinearWhippleModel(speed="fast")
    with pytest.raises(ValueError, match="'rR' = 0"):
        NonlinearWhippleModel(DATA / "TmsBenchmark.txt")
    model = NonlinearWhippleModel()
    state = model.upright_state(4.0)
    state[3], state[5] = 0.3, 0.3
    with pytest.raises(ValueError, match=r"pitch = 0: .* off the ground .*pitch = "):
        model.check_state(state)
    state[4] = model.evaluate(state).pitch
    model.check_state(state)
    with pytest.raises(ValueError, match="mB"):
        NonlinearWhippleModel({**ref_whipple.BENCHMARK, "mB": -1.0})


def test_torque_free_energy_is_conserved() -> None:
    """Speed free, no torques, from a roll of 0.2 rad at 5 m/s for 10 s with an RK4 of
    1 ms step (written here): the total energy stays constant to 1e-9 relative."""
    model = NonlinearWhippleModel(speed="free")
    state = model.upright_state(5.0)
    state[3] = 0.2
    energy0 = model.energy(state)

    def f(s: np.ndarray) -> np.ndarray:
        return model.evaluate(s).derivative

    dt = 1e-3
    worst = 0.0
    for _ in range(10_000):
        k1 = f(state)
        k2 = f(state + dt / 2 * k1)
        k3 = f(state + dt / 2 * k2)
        k4 = f(state + dt * k3)
        state = state + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        worst = max(worst, abs(model.energy(state) / energy0 - 1.0))
    assert worst < 1e-9
    # The integrated pitch kept the front wheel on the ground (within 1e-9 m).
    model.check_state(state)
    assert abs(state[3] - 0.2) > 0.01


@settings(max_examples=100, deadline=None)
@given(
    values=st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=15, max_size=15),
    speed=st.sampled_from(["held", "free"]),
)
def test_any_state_gives_a_result_or_a_clear_error(values: list[float], speed: str) -> None:
    """Whatever the numbers, the core answers with finite values or a ValueError /
    ArithmeticError, never a panic or NaN."""
    state, forces = values[:11], values[11:]
    try:
        derivative, pitch, torque = core_evaluate(ref_whipple.BENCHMARK, state, forces, speed)
    except (ValueError, ArithmeticError):
        return
    assert np.isfinite(derivative).all() and math.isfinite(pitch) and math.isfinite(torque)
