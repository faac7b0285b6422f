"""The rider's acceptance: curve entry with the defaults, speeds, directions,
radii, delay with and without prediction, lean-torque-only riding."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bikerider import models, paths
from bikerider.rider import Rider
from bikerider.simulate import compare_lean_and_steer, simulate, tolerable_delay


def _plants() -> list:
    return [
        pytest.param(models.WhippleModel, id="whipple"),
        pytest.param(models.ExtendedModel, id="extended"),
        pytest.param(models.DetailedModel, id="detailed"),
    ]


def _check_curve_entry(plant, speed: float, radius: float, direction: str) -> None:
    m = simulate(plant, Rider(), paths.curve_entry(speed=speed, radius=radius, direction=direction))
    metrics = m.metrics
    expected = math.atan(speed**2 / (9.81 * radius))
    assert not metrics.fell, metrics
    # The steer goes out of the turn before it goes in (the rear contact point's
    # outward excursion is checked at 4 and 7 m/s in tests/test_closed_loop.py:
    # on slipping tyres at 6 m/s and above it moves inward from the start).
    assert metrics.counter_steer_angle > 0.0, metrics
    # The linear model's own steady turn is checked to 1e-6 in
    # tests/test_physics_closed_loop.py; here the lean of the combined centre of
    # mass against the point-mass estimate atan(v²/(gR)): the linear model leans
    # by v²/(gR) itself, 3.4 % more at the sweep's largest lean of 18 degrees.
    assert metrics.steady_roll is not None
    assert abs(abs(metrics.steady_roll) - expected) < 0.1 * expected, (metrics, expected)
    assert np.sign(metrics.steady_roll) == (1.0 if direction == "right" else -1.0)
    assert metrics.max_lateral_deviation < 0.1, metrics
    # No limit cycle held by the torque limit: in the steady arc the rider
    # commands about the steady-turn torque (a few N m at most).
    late = m.time > m.time[-1] - 5.0
    assert np.abs(m.commanded_torque[late]).max() < 5.0, metrics


@pytest.mark.parametrize("plant_class", _plants())
def test_curve_entry_with_the_defaults(plant_class) -> None:
    _check_curve_entry(plant_class(), 4.0, 15.0, "left")


#: Speeds, radii and directions of the acceptance sweep, wherever the steady lean
#: atan(v^2/(gR)) stays below 20 degrees.
SWEEP = [
    (speed, radius, direction)
    for speed in (2.0, 4.0, 6.0, 8.0)
    for radius in (8.0, 10.0, 12.0, 15.0, 20.0, 25.0, 30.0, 40.0)
    for direction in ("left", "right")
    if math.atan(speed**2 / (9.81 * radius)) < math.radians(20.0)
]


@pytest.mark.parametrize("plant_class", _plants())
@pytest.mark.parametrize(("speed", "radius", "direction"), SWEEP)
def test_curve_entry_over_speeds_radii_directions(
    plant_class, speed: float, radius: float, direction: str
) -> None:
    _check_curve_entry(plant_class(), speed, radius, direction)


def test_prediction_on_an_exact_model_tolerates_any_delay_no_prediction_little() -> None:
    speeds = (2.0, 4.0, 6.0, 8.0)
    whipple = models.WhippleModel()
    with_prediction = tolerable_delay(speeds, prediction=True, plant=whipple, max_delay=0.5)
    without = tolerable_delay(speeds, prediction=False, plant=whipple, max_delay=0.5)
    # Measured: beyond the search (inf: the internal model is exact, prediction
    # cancels the delay) with prediction, 0.06-0.1 s without.
    assert np.all(np.isinf(with_prediction))
    assert np.all(without <= 0.1)
    # The default rider (0.1 s) without prediction falls, on either plant.
    assert simulate(whipple, rider=Rider(prediction=False)).metrics.fell
    assert simulate(rider=Rider(prediction=False)).metrics.fell


def test_lean_torque_only_needs_far_larger_torques() -> None:
    plant = models.ExtendedModel()
    out = compare_lean_and_steer(plant, plant)
    assert not out["steer"].fell, out["steer"]
    assert not out["lean"].fell, out["lean"]
    assert out["lean"].peak_lean_torque > 20.0 * out["steer"].peak_steer_torque, out
