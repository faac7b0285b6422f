"""The detailed model (laterally slipping tyres) against mechanics written out by
hand, on the Rust core and on the NumPy reference, over random bicycles, torsos
and unequal rear and front tyres.

Conventions (benchmark axes: x forward, y right, z down; Meijaard et al. 2007):
the tyre law is (sigma / v) F' + F = Fz (C_alpha alpha + C_gamma gamma) with slip
angle alpha = -(lateral slip velocity of the wheel's contact point) / v and camber
gamma positive for the wheel leaning to the right (Edelmann et al. 2015). To first
order about upright straight running:

- rear contact: slip velocity u (the rear contact's lateral velocity), camber = roll;
- front contact, a wheelbase w ahead: slip velocity u + w r - v cos(lam) steer
  - c cos(lam) steer rate (the wheel heads cos(lam) steer to the right of the rear
  frame, and turning about the steer axis moves a contact point a trail c behind
  it sideways by c cos(lam) per radian), camber = roll + sin(lam) steer (the wheel
  plane turns about the raked steer axis).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from physics_sets import (
    backends,
    detailed_mass_matrix,
    detailed_state_space,
    rider_sets,
    static_loads,
    total_mass,
)

U, R, ROLL, ROLL_RATE, LEAN, LEAN_RATE, STEER, STEER_RATE, F_REAR, F_FRONT = range(10)
STEER_TORQUE, LEAN_TORQUE, LATERAL_FORCE = range(3)
N = 10


def _unit(i: int) -> np.ndarray:
    e = np.zeros(N)
    e[i] = 1.0
    return e


def slip_velocity_rows(rear: dict, speed: float) -> tuple[np.ndarray, np.ndarray]:
    """Lateral slip velocity of the rear and front contact as rows over the state."""
    cos = math.cos(rear["lam"])
    front = _unit(U) + rear["w"] * _unit(R)
    front -= speed * cos * _unit(STEER) + rear["c"] * cos * _unit(STEER_RATE)
    return _unit(U), front


def camber_rows(rear: dict) -> tuple[np.ndarray, np.ndarray]:
    return _unit(ROLL), _unit(ROLL) + math.sin(rear["lam"]) * _unit(STEER)


def steady_turn(a: np.ndarray, b: np.ndarray, yaw_rate: float) -> tuple[np.ndarray, float]:
    """The state and steer torque of the steady turn at ``yaw_rate`` with no lean
    torque and no disturbance: every rate zero, A x + B f = 0 solved for lateral
    velocity, roll, lean, steer, both tyre forces and the steer torque."""
    unknown = [U, ROLL, LEAN, STEER, F_REAR, F_FRONT]
    rows = [U, R, ROLL_RATE, LEAN_RATE, STEER_RATE, F_REAR, F_FRONT]
    lhs = np.column_stack([a[np.ix_(rows, unknown)], b[rows, STEER_TORQUE]])
    y = np.linalg.solve(lhs, -a[rows, R] * yaw_rate)
    x = np.zeros(N)
    x[unknown] = y[:-1]
    x[R] = yaw_rate
    # The kinematic rows (rates of roll, lean, steer) are zero by construction.
    residual = a @ x + b[:, STEER_TORQUE] * y[-1]
    assert np.abs(residual).max() < 1e-9 * max(1.0, np.abs(a @ np.abs(x)).max())
    return x, float(y[-1])


@settings(max_examples=25)
@backends
@given(sets=rider_sets(), speed=st.floats(1.0, 10.0), radius=st.floats(5.0, 50.0))
def test_steady_turn_tyre_forces(backend, sets, speed, radius):
    """In a steady turn the tyres carry the centripetal force m v r; yaw moment
    balance about the mass centre splits it between them as the static loads; and
    each force is what the tyre law gives for the slip and camber of its wheel."""
    rear, torso, tyres = sets
    a, b = detailed_state_space(backend, rear, torso, tyres, speed)
    yaw_rate = speed / radius
    x, _ = steady_turn(a, b, yaw_rate)
    centripetal = total_mass(rear, torso) * speed * yaw_rate
    f_rear, f_front = x[F_REAR], x[F_FRONT]
    # Round-off only: one 7 x 7 solve of well-scaled equations.
    assert abs(f_rear + f_front - centripetal) < 1e-9 * centripetal, "forces sum != m v r"
    load_rear, load_front = static_loads(rear, torso)
    split = f_front * load_rear - f_rear * load_front
    assert abs(split) < 1e-9 * centripetal * load_rear, "forces not split as the static loads"
    slips = slip_velocity_rows(rear, speed)
    cambers = camber_rows(rear)
    for force, load, slip, camber, tyre in zip(
        (f_rear, f_front),
        (load_rear, load_front),
        slips,
        cambers,
        (tyres["rear"], tyres["front"]),
        strict=True,
    ):
        alpha = -(slip @ x) / speed
        gamma = camber @ x
        law = load * (tyre["cornering_stiffness"] * alpha + tyre["camber_stiffness"] * gamma)
        assert abs(force - law) < 1e-9 * centripetal, f"force {force} != tyre law {law}"


@settings(max_examples=25)
@backends
@given(sets=rider_sets(), speed=st.floats(0.5, 12.0))
def test_tyre_force_rows_are_the_tyre_law_with_lag(backend, sets, speed):
    """Rows of the tyre forces: F' = (v / sigma) (Fz (C_alpha alpha + C_gamma gamma) - F),
    so a force alone relaxes with time constant sigma / v."""
    rear, torso, tyres = sets
    a, b = detailed_state_space(backend, rear, torso, tyres, speed)
    loads = static_loads(rear, torso)
    slips = slip_velocity_rows(rear, speed)
    cambers = camber_rows(rear)
    for i, load, slip, camber, wheel in zip(
        (F_REAR, F_FRONT), loads, slips, cambers, ("rear", "front"), strict=True
    ):
        tyre = tyres[wheel]
        sigma = tyre["relaxation_length"]
        want = -_unit(i) + load * (
            -tyre["cornering_stiffness"] * slip / speed + tyre["camber_stiffness"] * camber
        )
        want *= speed / sigma
        scale = np.abs(want).max()
        np.testing.assert_allclose(a[i], want, rtol=0, atol=1e-12 * scale, err_msg=wheel)
        # The time constant of the lag, directly.
        assert -1.0 / a[i, i] == pytest.approx(sigma / speed, rel=1e-12)
        np.testing.assert_array_equal(b[i], 0.0)


@settings(max_examples=25)
@backends
@given(sets=rider_sets(), speed=st.floats(0.5, 12.0))
def test_generalised_forces_of_the_inputs(backend, sets, speed):
    """Mx B: the generalised forces of each input on [lateral, yaw, roll, lean,
    steer] from its point or axis of application (virtual power by hand).

    - steer torque on the front frame along the steer axis, reacted on the torso
      (hands on the handlebar): +1 on steer, -sin(lam) on lean (the steer axis'
      component along the hinge axis), nothing on roll and yaw (action and
      reaction turn with the same roll and yaw);
    - lean torque between torso and rear frame: +1 on lean only;
    - lateral force at the seat (the hinge point, x_T ahead of the rear contact and
      h_T above the ground): 1 on lateral, x_T on yaw, h_T on roll.
    """
    rear, torso, tyres = sets
    _, b = detailed_state_space(backend, rear, torso, tyres, speed)
    mx = detailed_mass_matrix(backend, rear, torso, tyres)
    want = np.zeros((N, 3))
    want[STEER_RATE, STEER_TORQUE] = 1.0
    want[LEAN_RATE, STEER_TORQUE] = -math.sin(rear["lam"])
    want[LEAN_RATE, LEAN_TORQUE] = 1.0
    want[U, LATERAL_FORCE] = 1.0
    want[R, LATERAL_FORCE] = torso["x"]
    want[ROLL_RATE, LATERAL_FORCE] = torso["hinge_height"]
    np.testing.assert_allclose(mx @ b, want, rtol=0, atol=1e-12 * np.abs(mx).max())


@settings(max_examples=25)
@backends
@given(sets=rider_sets(), speed=st.floats(0.5, 12.0))
def test_kinematic_rows(backend, sets, speed):
    """Roll, lean and steer are the integrals of their rates."""
    rear, torso, tyres = sets
    a, b = detailed_state_space(backend, rear, torso, tyres, speed)
    for angle, rate in ((ROLL, ROLL_RATE), (LEAN, LEAN_RATE), (STEER, STEER_RATE)):
        np.testing.assert_array_equal(a[angle], _unit(rate))
        np.testing.assert_array_equal(b[angle], 0.0)
