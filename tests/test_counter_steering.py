"""The counter-steering signatures on every plant (issue 17, item 2): measured
over the window the path defines, against the NumPy reference of the
definition, in both directions, and absent where nobody counter-steers."""

from __future__ import annotations

import math

import pytest

from bikerider import DetailedModel, ExtendedModel, WhippleModel, paths
from bikerider.reference import metrics as ref_metrics
from bikerider.reference.paths import curve_entry_segments
from bikerider.rider import Rider
from bikerider.simulate import simulate, simulate_metrics

PLANTS = {"whipple": WhippleModel, "detailed": DetailedModel}


def _reference(result, direction: str, speed: float) -> dict:
    segments = curve_entry_segments(20.0, 10.0, 15.0, direction, 1e4)
    gravity = 9.81
    window = ref_metrics.counter_steer_window(segments, speed, Rider().preview_time, gravity)
    assert window[0] == result.metrics.turn_direction
    return ref_metrics.counter_steering(
        result.time,
        result.state("steer"),
        result.state("roll"),
        result.lateral_deviation,
        result.torque("steer_torque"),
        window,
    )


@pytest.mark.parametrize("direction", ["left", "right"])
@pytest.mark.parametrize(
    ("plant", "speed"),
    [("detailed", 4.0), ("detailed", 7.0)] + [("whipple", v) for v in (3.0, 4.0, 5.0, 6.0, 7.0)],
)
def test_curve_entries_counter_steer_on_every_plant(plant, speed, direction):
    r = simulate(PLANTS[plant](), Rider(), paths.curve_entry(speed=speed, direction=direction))
    m = r.metrics
    assert m.status == "completed"
    assert m.counter_steer is True, m
    assert m.counter_steer_angle > 0.0 and m.outward_excursion > 0.0, m
    want = _reference(r, direction, speed)
    assert m.counter_steer_angle == pytest.approx(want["counter_steer_angle"], rel=1e-12)
    assert m.outward_excursion == pytest.approx(want["outward_excursion"], rel=1e-12)
    assert want["counter_steer"] is True


def test_the_detailed_plant_at_7_m_s_shows_the_outward_excursion():
    # Issue 17: counter_steer False and outward_excursion 0.0, yet the rear
    # wheel moved 12.1 mm outward at 2.83 s with 0.95 N m of counter-steer
    # torque: its deviation never went into the turn (tyre slip keeps the rear
    # wheel outside the path in the arc), so "10 % of the peak into the turn"
    # was met at once.
    m = simulate_metrics(DetailedModel(), Rider(), paths.curve_entry(speed=7.0))
    assert m.counter_steer is True
    assert m.outward_excursion == pytest.approx(0.0121, abs=2e-4)
    assert m.counter_steer_torque == pytest.approx(0.95, abs=0.01)
    # The window ends as the bicycle leans into the turn: the larger outward
    # offset of the rear wheel later in the arc (slip) is not counted.
    assert m.outward_excursion < 0.5 * m.max_lateral_deviation


def test_left_and_right_are_mirror_images():
    for plant in (WhippleModel(), DetailedModel()):
        left = simulate_metrics(plant, Rider(), paths.curve_entry(speed=5.0, direction="left"))
        right = simulate_metrics(plant, Rider(), paths.curve_entry(speed=5.0, direction="right"))
        assert (left.turn_direction, right.turn_direction) == (-1.0, 1.0)
        for name in ("counter_steer_angle", "outward_excursion", "counter_steer_torque"):
            assert getattr(left, name) == pytest.approx(getattr(right, name), rel=1e-9), name


def test_lean_torque_only_riding_does_not_counter_steer():
    # Hands-free, the bicycle swings out of the turn by itself (steer and rear
    # wheel out first), but no one applies a steer torque out of the turn.
    rider = Rider(inputs=("lean_torque",), internal_model=ExtendedModel())
    m = simulate_metrics(ExtendedModel(), rider, paths.curve_entry(speed=5.0))
    assert m.status == "completed"
    assert m.counter_steer is False
    assert m.peak_steer_torque == 0.0


def test_a_straight_path_shows_no_counter_steering():
    m = simulate_metrics(WhippleModel(), Rider(), paths.straight_with_impulse(speed=4.0))
    assert m.turn_direction == 0.0 and m.counter_steer is None
    assert (m.counter_steer_angle, m.outward_excursion) == (0.0, 0.0)


def test_the_window_follows_the_path():
    # A lane change's first bend ends before its inflection: largest |curvature|
    # 0.2, so the turn runs from 0.02 (0.4 m into the first clothoid) until the
    # curvature falls back to 0.02 (1.8 m into the second).
    segments = [
        ("straight", 10.0, 0.0, 0.0),
        ("clothoid", 4.0, 0.0, 0.2),
        ("clothoid", 4.0, 0.2, -0.2),
        ("arc", 5.0, -0.2, -0.2),
    ]
    d, start, end, roll_in = ref_metrics.counter_steer_window(segments, 4.0, 2.0, 9.81)
    assert d == 1.0
    assert start == pytest.approx(10.4 / 4.0 - 2.0)
    assert end == pytest.approx(15.8 / 4.0)
    assert roll_in == pytest.approx(0.5 * math.atan(16.0 * 0.2 / 9.81))
    # A turn seen within the preview from the start: the window opens at once.
    assert ref_metrics.counter_steer_window(segments[1:], 4.0, 2.0, 9.81)[1] == 0.0
    # The ringing of a waypoint spline on a straight is not a turn: the lane
    # change's first turn is its first bend, to the side it changes lanes to.
    for direction, sign in (("left", -1.0), ("right", 1.0)):
        m = simulate_metrics(WhippleModel(), Rider(), paths.lane_change(direction=direction))
        assert m.turn_direction == sign
        assert m.counter_steer is True, m
