"""The detailed bicycle-rider model with slipping tyres, NumPy reference: the
no-slip limit, the kinematic yaw rate and the mode structure (docs/models.rst)."""

from __future__ import annotations

import numpy as np
import pytest

from bikerider.reference import detailed as det
from bikerider.reference import extended as ext


def subset_error(subset: np.ndarray, superset: np.ndarray) -> float:
    return float(np.abs(subset[:, None] - superset[None, :]).min(axis=1).max())


def stiff_tyres(ca: float) -> dict[str, float]:
    """Cornering stiffness ``ca`` with the relaxation length shrinking as 1/ca. The
    camber stiffness is held: with C_gamma / C_alpha held instead, a stiff tyre would
    force the slip angle to -(C_gamma / C_alpha) gamma rather than to zero, and the
    wheel would not tend to roll without slip."""
    return {
        "cornering_stiffness": ca,
        "camber_stiffness": 0.57,
        "relaxation_length": 0.175 * 11.5 / ca,
    }


@pytest.fixture(scope="module")
def rear_frame():
    return ext.benchmark_rear_frame()


def test_static_loads_balance_the_weight(rear_frame):
    rear, front = det.static_loads(rear_frame, ext.DEFAULT_TORSO)
    p = ext.merge_torso(rear_frame, ext.DEFAULT_TORSO)
    assert rear + front == pytest.approx(p["g"] * (p["mR"] + p["mB"] + p["mH"] + p["mF"]))
    assert front == pytest.approx(
        p["g"] * (p["mB"] * p["xB"] + p["mH"] * p["xH"] + p["mF"] * p["w"]) / p["w"]
    )


@pytest.mark.parametrize("speed", [2.0, 4.0, 6.0])
def test_stiff_tyres_converge_to_the_extended_model(rear_frame, speed):
    want = ext.eigenvalues(rear_frame, ext.DEFAULT_TORSO, speed)[0]
    errors = []
    for exponent in range(2, 7):
        got = det.eigenvalues(rear_frame, ext.DEFAULT_TORSO, stiff_tyres(10.0**exponent), speed)[0]
        errors.append(subset_error(want, got))
    assert all(b < a for a, b in zip(errors, errors[1:], strict=False)), errors
    assert errors[-1] < 1e-3, errors


def test_stiff_tyres_give_the_kinematic_yaw_rate(rear_frame):
    speed = 5.0
    p = rear_frame
    errors = []
    for exponent in range(2, 7):
        A, _ = det.state_space(rear_frame, ext.DEFAULT_TORSO, stiff_tyres(10.0**exponent), speed)
        values, vectors = np.linalg.eig(A)
        # The weave mode: the slowest oscillatory pair.
        osc = np.flatnonzero(values.imag > 1.0)
        k = osc[np.argmin(np.abs(values[osc]))]
        x = vectors[:, k]
        kinematic = (speed * x[6] + p["c"] * x[7]) * np.cos(p["lam"]) / p["w"]
        errors.append(abs(x[1] - kinematic) / abs(x[6]))
    assert all(b < a for a, b in zip(errors, errors[1:], strict=False)), errors
    assert errors[-1] < 1e-4, errors


def test_steady_turn_yaw_rate_is_kinematic_with_stiff_tyres(rear_frame):
    """A steady response to a constant steer torque, with a roll stiffness making the
    system stable enough to settle: r = v delta cos(lam) / w once the tyres are stiff."""
    speed = 5.0
    for exponent, tol in [(3, 5e-2), (6, 5e-5)]:
        mats = det.coefficient_matrices(rear_frame, ext.DEFAULT_TORSO, stiff_tyres(10.0**exponent))
        A = mats["A0"] + speed * mats["A1"] + speed**2 * mats["A2"]
        x = np.linalg.solve(A, -mats["B"][:, 0])  # 0 = A x + B f for f = unit steer torque
        kinematic = speed * x[6] * np.cos(rear_frame["lam"]) / rear_frame["w"]
        assert x[1] == pytest.approx(kinematic, rel=tol)


def test_default_modes_show_tyre_modes(rear_frame):
    for speed in [1.0, 2.0, 4.0, 6.0, 8.0]:
        values = det.eigenvalues(rear_frame, ext.DEFAULT_TORSO, det.DEFAULT_TYRES, speed)[0]
        rigid = ext.eigenvalues(rear_frame, ext.DEFAULT_TORSO, speed)[0]
        fast = values[np.abs(values.imag) > 40.0]
        assert fast.size == 4 and np.all(fast.real < 0), values
        slow = values[np.abs(values.imag) <= 40.0]
        assert subset_error(slow, rigid) < 0.2 * np.abs(rigid).max(), (slow, rigid)


def test_speed_must_be_positive(rear_frame):
    with pytest.raises(ValueError, match="1/v"):
        det.state_space(rear_frame, ext.DEFAULT_TORSO, det.DEFAULT_TYRES, 0.0)


def test_flat_and_per_wheel_tyres_agree(rear_frame):
    flat = det.coefficient_matrices(rear_frame, ext.DEFAULT_TORSO, det.DEFAULT_TYRES["rear"])
    per_wheel = det.coefficient_matrices(rear_frame, ext.DEFAULT_TORSO, det.DEFAULT_TYRES)
    for name in flat:
        np.testing.assert_array_equal(flat[name], per_wheel[name])
