"""The nonlinear extended plant (issue 18): the Carvallo-Whipple bicycle with the
rider's upper torso hinged on the rear frame. The Rust core against the NumPy
reference (bikerider.reference.nonlinear_extended) over random states, inputs and
parameter sets; its linearisation against the linear ExtendedModel; torque-free
energy conservation; the torso-locked limit against the nonlinear Whipple bicycle of
the merged rear body; the public class and its bad input."""

from __future__ import annotations

import math
import pickle
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from physics_sets import rider_sets

from bikerider import (
    ExtendedModel,
    NonlinearExtendedModel,
    NonlinearWhippleModel,
    TorsoParameters,
    WhippleParameters,
    _core,
)
from bikerider.reference import extended as ref_extended
from bikerider.reference import nonlinear as ref_whipple_nl
from bikerider.reference import nonlinear_extended as ref

from conftest import DATA

# BicycleParameters' measured bicycles: some tensors miss the triangle inequality.
pytestmark = pytest.mark.filterwarnings("ignore::bikerider.ParameterWarning")

SHIPPED = sorted(DATA.glob("*Benchmark.txt"))
try:
    import bicycleparameters

    APP_DATA = sorted(
        (Path(bicycleparameters.__file__).parent / "app-data").glob(
            "bicycles/*/Parameters/*Benchmark.txt"
        )
    )
except ImportError:  # an optional extra (interop)
    APP_DATA = []
REAR = ref_extended.benchmark_rear_frame()
TORSO = dict(ref_extended.DEFAULT_TORSO)


def core(p: dict[str, float], torso: dict[str, float], speed: str = "held") -> Any:
    return _core.NonlinearModel("nonlinear_extended", dict(p), dict(torso), speed)


def core_derivative(plant: Any, state: Any, inputs: Any) -> tuple[np.ndarray, float]:
    derivative, torque = plant.derivative(list(map(float, state)), list(map(float, inputs)))
    return np.array(derivative), torque


def assert_linearisation(
    model: NonlinearExtendedModel, linear: ExtendedModel, speed: float
) -> None:
    a, b = model.linearised(speed)
    a_lin, b_lin = linear.state_space(speed)
    assert np.abs(a - a_lin).max() <= 1e-9 * np.abs(a_lin).max(), (speed, a - a_lin)
    assert np.abs(b - b_lin).max() <= 1e-9 * np.abs(b_lin).max(), (speed, b - b_lin)


@settings(max_examples=30, deadline=None)
@given(sets=rider_sets(), speed=st.floats(0.5, 10.0))
def test_linearisation_equals_the_extended_state_space(sets: Any, speed: float) -> None:
    rear, torso, _ = sets
    assert_linearisation(NonlinearExtendedModel(rear, torso), ExtendedModel(rear, torso), speed)


@settings(max_examples=3, deadline=None)
@given(sets=rider_sets(), speed=st.floats(0.5, 10.0))
def test_reference_linearisation_equals_the_extended_reference(sets: Any, speed: float) -> None:
    rear, torso, _ = sets
    a, b = ref.linearised(rear, torso, speed)
    a_lin, b_lin = ref_extended.state_space(rear, torso, speed)
    assert np.abs(a - a_lin).max() <= 1e-9 * np.abs(a_lin).max()
    assert np.abs(b - b_lin).max() <= 1e-9 * np.abs(b_lin).max()


@pytest.mark.parametrize("path", SHIPPED + APP_DATA, ids=[f.stem for f in SHIPPED + APP_DATA])
def test_linearisation_of_shipped_bicycles(path: Path) -> None:
    """Each shipped bicycle (this project's files and BicycleParameters' own, when
    installed) with the default torso split off its rear body, as ExtendedModel
    splits it; where ExtendedModel refuses the split (a bare bicycle, lighter than the
    torso), so does the plant, with the same message, and the bare bicycle is then
    the rear frame with the default torso on it."""
    try:
        linear = ExtendedModel(path)
    except ValueError as error:
        with pytest.raises(ValueError) as refused:
            NonlinearExtendedModel(path)
        assert str(refused.value) == str(error)
        bare = WhippleParameters.from_file(path)
        if bare["rR"] == 0.0:
            # The two-mass skate: skates, not wheels; the nonlinear bicycle's roll.
            with pytest.raises(ValueError, match="'rR' = 0"):
                NonlinearExtendedModel(bare)
            return
        linear = ExtendedModel(bare)
    model = NonlinearExtendedModel(linear.rear_frame, linear.torso)
    for speed in (0.5, 3.0, 6.0, 10.0):
        assert_linearisation(model, linear, speed)


@st.composite
def states(draw: Any) -> np.ndarray:
    """A state near the physical range: any position and heading, roll and steer up
    to 0.8 rad, lean up to 0.5 rad, rates up to 3 rad/s, forward at 0.5-10 m/s (pitch
    left at zero, the solve's starting point)."""
    state = np.zeros(13)
    state[0], state[1] = draw(st.floats(-50, 50)), draw(st.floats(-50, 50))
    state[2] = draw(st.floats(-math.pi, math.pi))
    state[3], state[5] = draw(st.floats(-0.8, 0.8)), draw(st.floats(-0.8, 0.8))
    state[6] = draw(st.floats(-0.5, 0.5))
    state[7], state[8] = draw(st.floats(-10, 10)), draw(st.floats(-10, 10))
    state[9], state[10], state[11] = (draw(st.floats(-3, 3)) for _ in range(3))
    state[12] = -draw(st.floats(0.5, 10.0)) / 0.3
    return state


inputs = st.lists(st.floats(-50, 50), min_size=5, max_size=5)


@settings(max_examples=60, deadline=None)
@given(sets=rider_sets(), state=states(), forces=inputs, speed=st.sampled_from(["held", "free"]))
def test_core_equals_the_reference(
    sets: Any, state: np.ndarray, forces: list[float], speed: str
) -> None:
    rear, torso, _ = sets
    plant = core(rear, torso, speed)
    try:
        expected, _, torque = ref.evaluate(rear, torso, state, forces, speed)
    except ValueError:
        # No pitch puts the front wheel on the ground: the core says so too.
        with pytest.raises(ArithmeticError, match="no pitch"):
            core_derivative(plant, state, forces)
        return
    derivative, core_torque = core_derivative(plant, state, forces)
    scale = np.abs(expected).max()
    assert np.abs(derivative - expected).max() <= 1e-10 * scale, (derivative, expected)
    assert core_torque == pytest.approx(torque, rel=1e-10, abs=1e-10 * scale)
    assert plant.energy(list(state)) == pytest.approx(ref.energy(rear, torso, state), rel=1e-10)


def test_upright_running_is_steady_and_the_held_torque_is_the_free_plants() -> None:
    model = NonlinearExtendedModel()
    upright = model.upright_state(4.0)
    assert upright[12] == pytest.approx(-4.0 / REAR["rR"])
    derivative, torque = model.derivative(upright)
    assert torque == pytest.approx(0.0, abs=1e-12)
    assert np.abs(derivative[9:]).max() < 1e-12
    state = upright.copy()
    state[3], state[5], state[6], state[9], state[11] = 0.3, 0.1, -0.1, 0.5, 0.2
    forces = [0.0, 1.0, 2.0, 0.0, 5.0]
    held, torque = model.derivative(state, forces)
    assert held[12] == 0.0
    free = NonlinearExtendedModel(speed="free")
    unheld, _ = free.derivative(state, [0.0, 1.0, 2.0, torque, 5.0])
    assert abs(unheld[12]) < 1e-10
    np.testing.assert_allclose(unheld[9:12], held[9:12], rtol=1e-10)


def rk4_energy_drift(model: NonlinearExtendedModel, dt: float, duration: float) -> float:
    """The largest relative energy change of a torque-free RK4 run (written here)
    from a roll of 0.2 rad at 5 m/s."""
    state = model.upright_state(5.0)
    state[3] = 0.2
    energy0 = model.energy(state)

    def f(s: np.ndarray) -> np.ndarray:
        return model.derivative(s)[0]

    worst = 0.0
    for _ in range(round(duration / dt)):
        k1 = f(state)
        k2 = f(state + dt / 2 * k1)
        k3 = f(state + dt / 2 * k2)
        k4 = f(state + dt * k3)
        state = state + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        worst = max(worst, abs(model.energy(state) / energy0 - 1.0))
    # The integrated pitch kept the front wheel on the ground (within 1e-9 m), and
    # the bicycle and torso moved.
    model.check_state(state)
    assert abs(state[3] - 0.2) > 0.01 and abs(state[6]) > 1e-4
    return worst


def test_torque_free_undamped_energy_is_conserved_with_fourth_order_drift() -> None:
    """Speed free, no torques, the hinge undamped (its spring conserves energy): from a
    roll of 0.2 rad at 5 m/s for 3 s the energy drift of RK4 shrinks as h^4 (the
    equations are conservative) and is below 1e-9 relative at 2 ms."""
    model = NonlinearExtendedModel(torso={**TORSO, "damping": 0.0}, speed="free")
    coarse = rk4_energy_drift(model, 8e-3, 3.0)
    fine = rk4_energy_drift(model, 4e-3, 3.0)
    finest = rk4_energy_drift(model, 2e-3, 3.0)
    # Halving the step divides an h^4 error by 16; allow 11 to 24 for the
    # pre-asymptotic part.
    for big, small in ((coarse, fine), (fine, finest)):
        assert 11.0 < big / small < 24.0, (coarse, fine, finest)
    assert finest < 1e-9, finest


def test_the_damper_dissipates() -> None:
    """With the default damper the torque-free energy falls, at the damper's power
    c lean_rate^2 (RK4 at 2 ms over 1 s, the power integrated by the trapezoid rule)."""
    model = NonlinearExtendedModel(speed="free")
    damping = TORSO["damping"]
    state = model.upright_state(5.0)
    state[3], state[11] = 0.2, 0.5
    energy0 = model.energy(state)

    def f(s: np.ndarray) -> np.ndarray:
        return model.derivative(s)[0]

    dt, dissipated = 2e-3, 0.0
    for _ in range(500):
        power0 = damping * state[11] ** 2
        k1 = f(state)
        k2 = f(state + dt / 2 * k1)
        k3 = f(state + dt / 2 * k2)
        k4 = f(state + dt * k3)
        state = state + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        dissipated += dt / 2 * (power0 + damping * state[11] ** 2)
    lost = energy0 - model.energy(state)
    assert lost > 0.0
    # The trapezoid rule's error is of order dt^2 of the power's curvature.
    assert lost == pytest.approx(dissipated, rel=1e-4)


def hinge_point(rear: Any, torso: Any, q: np.ndarray) -> np.ndarray:
    """The seat (the hinge's point in the rear frame's plane) in the ground frame
    from the coordinates, by rotation matrices written here: yaw about the ground's
    z, roll about the yaw frame's x, pitch about the roll frame's y."""
    x, y, yaw, roll, pitch = q[:5]

    def rotation(axis: int, angle: float) -> np.ndarray:
        c, s = math.cos(angle), math.sin(angle)
        i, j = [k for k in range(3) if k != axis]
        r = np.eye(3)
        r[i, i], r[j, j] = c, c
        r[i, j], r[j, i] = (-s, s) if axis != 1 else (s, -s)
        return r

    to_roll = rotation(2, yaw) @ rotation(0, roll)
    to_rear = to_roll @ rotation(1, pitch)
    centre = np.array([x, y, 0.0]) - rear["rR"] * to_roll[:, 2]
    return (
        centre + torso["x"] * to_rear[:, 0] + (rear["rR"] - torso["hinge_height"]) * to_rear[:, 2]
    )


@settings(max_examples=30, deadline=None)
@given(sets=rider_sets(), state=states(), forces=inputs)
def test_energy_balance_places_every_input(sets: Any, state: np.ndarray, forces: list) -> None:
    """The energy's rate along the motion (speed free) equals the inputs' power minus
    the damper's, each written here from where the issue puts it: roll torque times
    roll rate; steer torque times the front frame's rate relative to the torso
    (steer rate - sin(lam) lean rate: the torso takes the reaction); lean torque times
    lean rate; drive torque times -rear wheel rate; the lateral force (along the yaw
    frame's y) times the seat's velocity along it; -damping lean_rate^2."""
    rear, torso, _ = sets
    plant = core(rear, torso, "free")
    try:
        derivative, _ = core_derivative(plant, state, forces)
    except ArithmeticError:
        return  # no pitch puts the front wheel on the ground
    # The state's pitch is only the solve's guess: the motion starts on the contact.
    q = state[:9].copy()
    q[4] = ref.solve_pitch(rear, torso, q[3], q[5], q[4])
    on_contact = state.copy()
    on_contact[4] = q[4]
    eps = 1e-4

    def energy_at(step: float) -> float:
        return plant.energy(list(on_contact + step * derivative))

    # Fourth-order central differences along the motion (its steps leave the
    # contact by O(eps^2), which the energy's own pitch solve takes back).
    rate = (
        -energy_at(2 * eps) + 8 * energy_at(eps) - 8 * energy_at(-eps) + energy_at(-2 * eps)
    ) / (12 * eps)
    qdot = derivative[:9]
    seat_velocity = (
        hinge_point(rear, torso, q + eps * qdot) - hinge_point(rear, torso, q - eps * qdot)
    ) / (2 * eps)
    yaw = q[2]
    lateral = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    roll_rate, steer_rate, lean_rate, wheel_rate = on_contact[9:]
    powers = [
        forces[0] * roll_rate,
        forces[1] * (steer_rate - math.sin(rear["lam"]) * lean_rate),
        forces[2] * lean_rate,
        -forces[3] * wheel_rate,
        forces[4] * lateral @ seat_velocity,
        -torso["damping"] * lean_rate**2,
    ]
    # The differences' rounding, about 1e-16 |E| / eps = 1e-12 |E|, with a margin.
    tolerance = 1e-7 * sum(abs(p) for p in powers) + 1e-10 * abs(energy_at(0.0))
    assert rate == pytest.approx(sum(powers), abs=tolerance), (rate, powers)


def test_reference_with_the_torso_locked_is_the_whipple_reference_of_the_merged_body() -> None:
    """At zero lean and lean rate, the lean torque that makes the lean acceleration
    zero locks the hinge: every coordinate's acceleration is then the nonlinear
    Whipple bicycle's with rear frame and torso merged (the two NumPy twins)."""
    merged = ref_extended.merge_torso(REAR, TORSO)
    w_state = ref_whipple_nl.upright_state(merged, 4.0)
    w_state[2:4], w_state[5], w_state[8:10] = [0.3, 0.35], 0.15, [0.2, -0.4]
    state = np.insert(np.insert(w_state, 6, 0.0), 11, 0.0)

    def lean_acc(torque: float) -> float:
        return ref.evaluate(REAR, TORSO, state, [0.5, 1.0, torque, 0.0, 0.0])[0][11]

    a0, a1 = lean_acc(0.0), lean_acc(1.0)
    forces = [0.5, 1.0, -a0 / (a1 - a0), 0.0, 0.0]
    udot = ref.full_accelerations(REAR, TORSO, state, forces)
    want = ref_whipple_nl.full_accelerations(merged, w_state, [0.5, 1.0, 0.0, 0.0])
    assert abs(udot[6]) < 1e-10
    np.testing.assert_allclose(np.delete(udot, 6), want, rtol=1e-9, atol=1e-10)
    _, _, torque = ref.evaluate(REAR, TORSO, state, forces)
    assert torque == pytest.approx(ref_whipple_nl.evaluate(merged, w_state, forces[:2] + [0, 0])[2])


@pytest.mark.parametrize("speed", [2.0, 5.0])
def test_stiff_hinge_approaches_the_merged_whipple_bicycle(speed: float) -> None:
    """With the lean at its quasi-static deflection (lean acceleration zero at zero
    lean rate), roll and steer accelerations approach those of the nonlinear Whipple
    bicycle whose rear body is rear frame and torso merged, as 1/stiffness."""
    whipple = NonlinearWhippleModel(ExtendedModel().merged().parameters)
    w_state = whipple.upright_state(speed)
    w_state[2:4], w_state[5], w_state[8:10] = [0.3, 0.35], 0.15, [0.2, -0.4]
    w_state[4] = whipple.evaluate(w_state).pitch
    forces = [0.0, 0.8, 0.0, 0.0]
    want = whipple.evaluate(w_state, forces).derivative[8:10]
    errors = []
    for stiffness in (1e4, 1e6, 1e8):
        model = NonlinearExtendedModel(torso={**TORSO, "stiffness": stiffness})
        state = np.insert(np.insert(w_state, 6, 0.0), 11, 0.0)

        def lean_acc(lean: float, state: np.ndarray = state, model: Any = model) -> float:
            s = state.copy()
            s[6] = lean
            return model.derivative(s, [0.0, 0.8, 0.0, 0.0, 0.0])[0][11]

        x0, x1 = 0.0, 1e-6
        for _ in range(8):
            f0, f1 = lean_acc(x0), lean_acc(x1)
            if f1 == f0:
                break
            x0, x1 = x1, x1 - f1 * (x1 - x0) / (f1 - f0)
        state[6] = x1
        got = model.derivative(state, [0.0, 0.8, 0.0, 0.0, 0.0])[0][9:11]
        errors.append(np.abs(got - want).max())
    assert errors[1] < errors[0] / 50 and errors[2] < errors[1] / 50, errors
    assert errors[2] < 1e-5 * np.abs(want).max(), errors


def test_public_model_class() -> None:
    model = NonlinearExtendedModel()
    assert model.name == "nonlinear_extended" and model.speed == "held"
    assert model.n_states == 13 and model.state_names[6] == "lean"
    assert model.state_names[9:] == ("roll_rate", "steer_rate", "lean_rate", "rear_wheel_rate")
    assert model.input_names == (
        "roll_torque",
        "steer_torque",
        "lean_torque",
        "drive_torque",
        "lateral_force",
    )
    # Defaults exactly as ExtendedModel's: the benchmark less the default torso.
    linear = ExtendedModel()
    assert model.rear_frame == linear.rear_frame == model.parameters
    assert model.torso == linear.torso == TorsoParameters.default()
    assert_linearisation(model, linear, 5.0)
    assert_linearisation(model, model.linear_model(), 7.0)
    torso = {**TORSO, "stiffness": 300.0}
    given_torso = NonlinearExtendedModel(torso=TorsoParameters(torso), speed="free")
    assert given_torso.torso == ExtendedModel(torso=torso).torso
    assert given_torso.rear_frame == ExtendedModel(torso=torso).rear_frame
    clone = pickle.loads(pickle.dumps(given_torso))
    assert isinstance(clone, NonlinearExtendedModel) and clone.speed == "free"
    assert clone.torso == given_torso.torso and clone.rear_frame == given_torso.rear_frame
    state = clone.upright_state(3.0)
    state[3], state[6], state[11] = 0.1, 0.05, 0.3
    np.testing.assert_array_equal(clone.derivative(state)[0], given_torso.derivative(state)[0])
    assert repr(model) == "NonlinearExtendedModel(speed='held')"
    expected, _, _ = ref.evaluate(REAR, TORSO, state, np.zeros(5), "held")
    np.testing.assert_allclose(model.derivative(state)[0], expected, rtol=1e-10, atol=1e-12)


def test_bad_input_names_the_value() -> None:
    model = NonlinearExtendedModel()
    state = model.upright_state(4.0)
    with pytest.raises(ValueError, match="state.*13 entries"):
        model.derivative(state[:11])
    with pytest.raises(ValueError, match="inputs.*5 entries"):
        model.derivative(state, [0.0] * 4)
    bad = state.copy()
    bad[11] = math.nan
    with pytest.raises(ValueError, match="lean_rate"):
        model.derivative(bad)
    off = state.copy()
    off[3], off[5] = 0.3, 0.3
    with pytest.raises(ValueError, match=r"pitch = 0: .* off the ground .*pitch = "):
        model.check_state(off)
    with pytest.raises(ValueError, match="torso.damping"):
        NonlinearExtendedModel(torso={**TORSO, "damping": -1.0})
    with pytest.raises(ValueError, match="torso.mass"):
        NonlinearExtendedModel(REAR, {**TORSO, "mass": 0.0})
    with pytest.raises(ValueError, match="Ixz"):
        NonlinearExtendedModel(REAR, {k: v for k, v in TORSO.items() if k != "Ixz"})
    with pytest.raises(ValueError, match="speed"):
        NonlinearExtendedModel(speed="fast")
    with pytest.raises(ValueError, match="'rR' = 0"):
        NonlinearExtendedModel({**REAR, "rR": 0.0, "IRyy": 0.0})
    with pytest.raises(ValueError, match="torso"):
        _core.NonlinearModel("nonlinear_extended", REAR, None, "held")
    with pytest.raises(TypeError, match="torso"):
        NonlinearExtendedModel(DATA / "BenchmarkBenchmark.txt", torso=TORSO)
    lying = state.copy()
    lying[3], lying[5] = 1.9, 1.4
    with pytest.raises(ArithmeticError, match="no pitch"):
        model.derivative(lying)


@settings(max_examples=100, deadline=None)
@given(
    values=st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=18, max_size=18),
    speed=st.sampled_from(["held", "free"]),
)
def test_any_state_gives_a_result_or_a_clear_error(values: list[float], speed: str) -> None:
    """Whatever the numbers, the core answers with finite values or a ValueError /
    ArithmeticError, never a panic or NaN."""
    plant = core(REAR, TORSO, speed)
    try:
        derivative, torque = core_derivative(plant, values[:13], values[13:])
    except (ValueError, ArithmeticError):
        return
    assert np.isfinite(derivative).all() and math.isfinite(torque)
