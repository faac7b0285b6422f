"""HumanControl's lane change (``lane_change.m``; Hess, Moore & Hubbard 2012) as
the manoeuvres ``single_lane_change`` and ``double_lane_change``: the path
against the NumPy reference of ``lane_change.m``'s profile over random valid
parameters (exact outside the clothoid blends, within the stated bound inside
them), the validation, the paper's rider riding it, a study and the command
line."""

from __future__ import annotations

import contextlib
import inspect
import io
import json
import math
import pickle
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from bikerider import montecarlo, paths
from bikerider.cli import main
from bikerider.models import DetailedModel, WhippleModel
from bikerider.reference.paths import corner_tangent, humancontrol_lane_change, lane_change_blends
from bikerider.rider import Rider
from bikerider.simulate import simulate

BUILDERS = {"single": paths.single_lane_change, "double": paths.double_lane_change}


def test_the_defaults_are_generate_data_ms() -> None:
    # generate_data.m: lane_change(35, 2, 0.2, 250, speed, 500, laneType, 60),
    # its positive y to the right.
    humancontrol = {"start": 35.0, "width": 2.0, "slope": 0.2, "length": 250.0}
    single = paths.MANOEUVRE_DEFAULTS["single_lane_change"]
    double = paths.MANOEUVRE_DEFAULTS["double_lane_change"]
    assert single == {**humancontrol, "direction": 1.0, "rounding": 5.0}
    assert double == {**single, "lane_length": 60.0}
    for name, defaults in (("single", single), ("double", double)):
        signature = inspect.signature(BUILDERS[name]).parameters
        for key, value in defaults.items():
            want = "right" if key == "direction" else value
            assert signature[key].default == want, (name, key)


def _polyline_distance(x, y, corners) -> np.ndarray:
    """Distance of the points (x, y) from the polyline through ``corners``."""
    best = np.full(x.shape, np.inf)
    for (ax, ay), (bx, by) in zip(corners[:-1], corners[1:], strict=True):
        dx, dy = bx - ax, by - ay
        t = np.clip(((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy), 0.0, 1.0)
        best = np.minimum(best, np.hypot(x - ax - t * dx, y - ay - t * dy))
    return best


def _check_against_lane_change_m(kind: str, speed: float, sign: float, **options: float) -> float:
    """Builds the manoeuvre and checks it against the reference; returns the
    largest offset in y inside the blends."""
    m = BUILDERS[kind](speed=speed, direction="right" if sign > 0 else "left", **options)
    start, width, slope = options["start"], options["width"], options["slope"]
    rounding, length = options["rounding"], options["length"]
    lane = options.get("lane_length")
    path = m.path
    # Dense samples, every section's ends among them.
    ends = [s.start for s in path.sections] + [path.length]
    s = np.union1d(np.linspace(0.0, path.length, int(path.length / 0.02) + 2), ends)
    x, y, heading = path.pose(s)
    blends = lane_change_blends(start, width, slope, rounding, lane)
    # And the points level with the sharp corners, where the offset in y is
    # largest (Newton on x(s) = corner).
    run = width / slope
    sharp = [start, start + run] + ([] if lane is None else [start + lane - run, start + lane])
    level = np.interp(sharp, x, s)
    for _ in range(4):
        xc, _, hc = path.pose(level)
        level = level - (xc - sharp) / np.cos(hc)
    s = np.union1d(s, level)
    x, y, heading = path.pose(s)
    profile = sign * humancontrol_lane_change(x, start, width, slope, lane)
    inside = np.zeros(x.shape, dtype=bool)
    for a, b in blends:
        inside |= (x > a) & (x < b)
    # Outside the blends: on lane_change.m's profile, at its heading.
    outside = ~inside
    np.testing.assert_allclose(y[outside], profile[outside], rtol=0.0, atol=1e-9)
    # The Rust path's straights are where the reference puts them: each one
    # begins where a blend ends and ends where the next one begins.
    edges = [0.0] + [v for pair in blends for v in pair] + [length]
    straights = [sec for sec in path.sections if sec.kind == "straight"]
    assert len(straights) == len(blends) + 1
    for i, sec in enumerate(straights):
        x0, _, _ = path.pose(sec.start)
        x1, _, _ = path.pose(sec.start + sec.length)
        assert x0[0] == pytest.approx(edges[2 * i], abs=1e-9)
        assert x1[0] == pytest.approx(edges[2 * i + 1], abs=1e-9)
    # Inside them: within the stated bounds.
    turn = math.atan(slope)
    across = turn * rounding / 12.0
    offset = np.abs(y - profile)
    assert offset[inside].max() <= across * math.sqrt(1.0 + slope * slope)
    corners = [(0.0, 0.0), (start, 0.0), (start + run, sign * width)]
    if lane is not None:
        corners += [(start + lane - run, sign * width), (start + lane, 0.0)]
    corners.append((length, corners[-1][1]))
    assert _polyline_distance(x, y, corners).max() <= across
    # The peak curvature, at every corner, and the end of the path.
    kappa = np.abs(path.curvature(s))
    assert kappa.max() == pytest.approx(2.0 * turn / rounding, rel=1e-12)
    assert x[-1] == pytest.approx(length, abs=1e-9)
    assert y[-1] == pytest.approx(0.0 if lane is not None else sign * width, abs=1e-9)
    assert heading[-1] == pytest.approx(0.0, abs=1e-12)
    # The run ends the loop's margin before the path does.
    assert m.duration == pytest.approx(
        (path.length - speed * paths.PATH_MARGIN_TIME) / speed, rel=1e-12
    )
    return float(offset[inside].max())


@st.composite
def lane_changes(draw: st.DrawFn) -> tuple[str, float, float, dict[str, float]]:
    """Valid parameters: the rounding a fraction of the longest the ramp (and
    the lane) allows, the start and the path long enough for the blends and
    the margin."""
    kind = draw(st.sampled_from(["single", "double"]))
    speed = draw(st.floats(1.0, 10.0))
    sign = draw(st.sampled_from([-1.0, 1.0]))
    width = draw(st.floats(0.2, 6.0))
    slope = draw(st.floats(0.02, 3.0))
    turn = math.atan(slope)
    ratio = corner_tangent(turn, 1.0)  # T per metre of rounding
    ramp = math.hypot(width, width / slope)
    flat = draw(st.floats(0.5, 80.0))
    room = min(ramp, flat) if kind == "double" else ramp
    longest = (room - 1e-3) / (2.0 * ratio)  # 1 mm of straight left
    smallest = 2.0 * turn / 10.0  # the core's largest path curvature, 10 1/m
    assume(0.95 * longest > 1.01 * smallest)
    rounding = 1.01 * smallest + draw(st.floats(0.0, 1.0)) * (0.95 * longest - 1.01 * smallest)
    tangent = ratio * rounding
    start = tangent + draw(st.floats(0.01, 60.0))
    options = {"start": start, "width": width, "slope": slope, "rounding": rounding}
    end = start + width / slope
    if kind == "double":
        options["lane_length"] = 2.0 * width / slope + flat
        end = start + options["lane_length"]
    options["length"] = end + tangent + speed * paths.PATH_MARGIN_TIME + draw(st.floats(0.01, 50.0))
    return kind, speed, sign, options


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(lane_changes())
def test_the_path_is_lane_change_m_outside_the_blends_and_near_it_inside(case) -> None:
    kind, speed, sign, options = case
    _check_against_lane_change_m(kind, speed, sign, **options)


@pytest.mark.parametrize("kind", ["single", "double"])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_the_numbers_the_docstring_states_at_the_defaults(kind, sign) -> None:
    defaults = dict(paths.MANOEUVRE_DEFAULTS[f"{kind}_lane_change"])
    del defaults["direction"]
    largest = _check_against_lane_change_m(kind, 5.0, sign, **defaults)
    turn = math.atan(0.2)
    assert 2.0 * turn / 5.0 == pytest.approx(0.0790, abs=5e-5)
    assert 1.0 / (2.0 * turn / 5.0) == pytest.approx(12.7, abs=0.05)
    assert corner_tangent(turn, 5.0) == pytest.approx(2.506, abs=5e-4)
    assert turn * 5.0 / 12.0 == pytest.approx(0.082, abs=5e-4)
    assert turn * 5.0 * math.sqrt(1.04) / 12.0 == pytest.approx(0.084, abs=5e-4)
    # The largest offset, level with a corner.
    assert largest == pytest.approx(0.0830, abs=5e-5)
    doc = " ".join((BUILDERS[kind].__doc__ or "").split())
    stated = ["0.0790 1/m", "12.7 m", "0.084 m", "0.0830 m", "2.4 rad/s", "2.75 s"]
    if kind == "double":
        stated += ["2.506 m", "0.082 m"]
    for text in stated:
        assert text in doc, text


def test_the_tangent_length_reference_is_the_clothoids_own_geometry() -> None:
    # An independent check of corner_tangent: a path of the two clothoids alone
    # ends on the line through the corner at the turned heading, T from it.
    for slope, rounding in [(0.2, 5.0), (1.0, 2.0), (3.0, 0.7), (0.02, 40.0)]:
        turn = math.atan(slope)
        k = 2.0 * turn / rounding
        corner = paths.Path.from_segments(
            [paths.Clothoid(rounding / 2, 0.0, k), paths.Clothoid(rounding / 2, k, 0.0)]
        )
        x, y, heading = corner.pose(corner.length)
        t = corner_tangent(turn, rounding)
        assert heading[0] == pytest.approx(turn, abs=1e-14)
        assert x[0] == pytest.approx(t + t * math.cos(turn), rel=1e-12)
        assert y[0] == pytest.approx(t * math.sin(turn), rel=1e-12)


@pytest.mark.parametrize(
    ("kind", "options", "text"),
    [
        ("double", {"width": 0.0}, r"^width = 0: must be positive"),
        ("double", {"slope": -0.2}, r"^slope = -0.2: must be positive"),
        ("single", {"start": 0.0}, r"^start = 0: must be positive"),
        ("double", {"lane_length": 0.0}, r"^lane_length = 0: must be positive"),
        ("single", {"length": -250.0}, r"^length = -250: must be positive"),
        ("double", {"rounding": 0.0}, r"^rounding = 0: must be positive"),
        ("single", {"rounding": math.nan}, r"^rounding = nan: must be positive"),
        ("double", {"direction": "up"}, r"^direction = 'up'"),
        ("single", {"speed": 0.0}, r"^speed = 0"),
        (
            "double",
            {"lane_length": 19.0},
            r"^manoeuvre\.lane_length = 19 m: is shorter than its two ramps, "
            r"2 width/slope = 20 m",
        ),
        ("double", {"rounding": 12.0}, r"^manoeuvre\.rounding = 12 m: is too long for a ramp"),
        ("single", {"rounding": 12.0}, r"^manoeuvre\.rounding = 12 m: is too long for a ramp"),
        ("double", {"lane_length": 21.0}, r"^manoeuvre\.rounding = 5 m: is too long for a lane"),
        ("double", {"start": 2.0}, r"^manoeuvre\.start = 2 m: leaves no straight"),
        ("double", {"length": 100.0}, r"^manoeuvre\.length = 100 m: is too short"),
        ("single", {"length": 60.0}, r"^manoeuvre\.length = 60 m: is too short"),
        ("double", {"speed": 30.0}, r"^manoeuvre\.length = 250 m: is too short .* at 30 m/s"),
        ("double", {"rounding": 0.01}, r"^manoeuvre\.rounding = 0.01 m: bends the corners"),
        ("single", {"length": 1e6}, r"^path length = 1e\+06 m: exceeds the limit"),
    ],
)
def test_bad_values_are_refused_by_name(kind, options, text) -> None:
    with pytest.raises(ValueError, match=text):
        BUILDERS[kind](**options)


NUMBER = r"([0-9.e+-]+)"


@pytest.mark.parametrize(
    ("kind", "options", "limit", "name", "side"),
    [
        ("double", {"rounding": 12.0}, rf"at most {NUMBER} m$", "rounding", "max"),
        ("single", {"rounding": 12.0}, rf"at most {NUMBER} m$", "rounding", "max"),
        ("double", {"lane_length": 22.0}, rf"at most {NUMBER} m$", "rounding", "max"),
        ("double", {"rounding": 0.01}, rf"must be at least {NUMBER} m\)$", "rounding", "min"),
        ("double", {"length": 100.0}, rf"length at least {NUMBER} m\)$", "length", "min"),
        ("single", {"start": 1.0}, rf"start must be at least {NUMBER} m", "start", "min"),
    ],
)
def test_the_limits_the_messages_state_are_the_limits(kind, options, limit, name, side) -> None:
    """The value a refusal names as the limit builds; a little beyond it does
    not."""
    with pytest.raises(ValueError) as refused:
        BUILDERS[kind](**options)
    found = re.search(limit, str(refused.value))
    assert found, str(refused.value)
    value = float(found.group(1))
    inside, beyond = (1.0 - 1e-9, 1.0 + 1e-6) if side == "max" else (1.0 + 1e-9, 1.0 - 1e-6)
    assert BUILDERS[kind](**{**options, name: value * inside}).path.length > 0.0
    with pytest.raises(ValueError, match=f"^manoeuvre.{name} = "):
        BUILDERS[kind](**{**options, name: value * beyond})


PAPER_RUNS = [(plant, speed) for plant in ("whipple", "detailed") for speed in (3.0, 5.0, 7.0)]


@pytest.mark.parametrize(("plant", "speed"), PAPER_RUNS)
def test_the_papers_rider_completes_the_double_lane_change(plant, speed) -> None:
    model = WhippleModel() if plant == "whipple" else DetailedModel()
    run = simulate(model, Rider(), paths.double_lane_change(speed=speed))
    m = run.metrics
    assert m.status == "completed" and not m.fell, (plant, speed, m.status)
    # What docs/rider.rst states of these six runs.
    assert m.max_lateral_deviation <= 0.072
    assert m.peak_steer_torque <= 1.3
    assert m.peak_roll <= math.radians(7.1)
    assert not m.within_linear_range
    # It rode the whole manoeuvre: past the last blend, the margin short of
    # the path's end.
    assert run.arc_length[-1] > 97.51
    assert run.path.length - run.arc_length[-1] == pytest.approx(
        speed * paths.PATH_MARGIN_TIME, abs=0.5
    )


def test_the_manoeuvres_pickle_and_are_rebuilt_equal() -> None:
    for build in BUILDERS.values():
        m = build(speed=6.0, direction="left", rounding=3.0)
        clone = pickle.loads(pickle.dumps(m))
        s = np.linspace(0.0, m.path.length, 101)
        np.testing.assert_array_equal(np.asarray(clone.path.pose(s)), np.asarray(m.path.pose(s)))
        assert clone.path.sections == m.path.sections and clone.duration == m.duration


def test_a_study_rides_the_double_lane_change_and_its_sample_is_the_single_run() -> None:
    drawn = {
        "plant": "whipple",
        "speed": 5.0,
        "manoeuvre": {
            "kind": "double_lane_change",
            "width": {"uniform": [1.5, 2.5]},
            "direction": "left",
            "length": 140.0,
        },
        "simulation": {"dt": 0.01, "integrator": "exact"},
    }
    result = montecarlo.run(drawn, n=4, rng=3, progress=False)
    widths = result.table["manoeuvre.width"]
    assert np.all((widths >= 1.5) & (widths <= 2.5)) and len(set(widths)) == 4
    assert list(result.table["status"]) == ["completed"] * 4
    assert np.all(result.table["manoeuvre.direction"] == -1.0)
    fixed = {**drawn, "manoeuvre": {**drawn["manoeuvre"], "width": 1.8}}
    one = montecarlo.run(fixed, n=1, rng=0, progress=False)
    m = paths.double_lane_change(speed=5.0, width=1.8, direction="left", length=140.0)
    single = simulate(WhippleModel(), Rider(), m, dt=0.01, integrator="exact").metrics
    assert one.table["status"][0] == single.status
    for name in ("max_lateral_deviation", "rms_lateral_deviation", "peak_steer_torque"):
        assert float(one.table[name][0]) == pytest.approx(getattr(single, name), rel=1e-9)


def _cli(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = main(argv)
        except SystemExit as exit_:
            status = exit_.code if isinstance(exit_.code, int) else 2
    return status, out.getvalue(), err.getvalue()


def test_the_command_line_rides_them() -> None:
    status, out, err = _cli(
        ["simulate", "double-lane-change", "--width", "2", "--plant", "whipple", "--json"]
    )
    assert status == 0, err
    run = json.loads(out)
    assert run["manoeuvre"] == "double_lane_change" and run["status"] == "completed"
    assert run["width"] == 2.0 and run["lane_length"] == 60.0 and run["direction"] == "right"
    want = paths.double_lane_change(speed=4.0)
    assert run["duration"] == pytest.approx(want.duration, rel=1e-12)
    status, out, err = _cli(
        [
            "simulate",
            "single-lane-change",
            "--direction",
            "left",
            "--slope",
            "0.4",
            "--rounding",
            "3",
            "--start",
            "20",
            "--length",
            "120",
            "--plant",
            "whipple",
            "--speed",
            "5",
            "--json",
        ]
    )
    assert status == 0, err
    run = json.loads(out)
    assert run["manoeuvre"] == "single_lane_change" and run["status"] == "completed"
    assert "lane_length" not in run
    want = paths.single_lane_change(
        speed=5.0, direction="left", slope=0.4, rounding=3.0, start=20.0, length=120.0
    )
    assert run["duration"] == pytest.approx(want.duration, rel=1e-12)


def test_the_command_line_refuses_a_bad_lane_change_in_one_line() -> None:
    status, _, err = _cli(["simulate", "double-lane-change", "--rounding", "12", "--json"])
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "manoeuvre.rounding = 12 m" in lines[0], err


@pytest.mark.parametrize("kind", ["single", "double"])
def test_a_crawl_too_slow_for_the_margin_is_refused_by_speed(kind) -> None:
    # As tests/test_paths.py checks the other manoeuvres: at 1e-5 m/s the
    # path's margin (speed x 6 s) is below the shortest segment, 1 mm.
    with pytest.raises(ValueError, match=r"^speed = .*too slow for a manoeuvre"):
        BUILDERS[kind](speed=1e-5)
    assert BUILDERS[kind](speed=2e-4).path.length > 0.0
