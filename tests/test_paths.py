"""Paths and manoeuvres (docs/rider.rst) against the NumPy reference and geometry."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bikerider import paths
from bikerider.reference.paths import ReferencePath


def test_curve_entry_defaults() -> None:
    m = paths.curve_entry()
    assert m.speed == 4.0
    assert m.duration == pytest.approx(30.0 / 4.0 + 10.0)
    assert m.path.curvature(10.0) == 0.0
    assert m.path.curvature(25.0) == pytest.approx(-0.5 / 15.0)
    assert m.path.curvature(35.0) == pytest.approx(-1.0 / 15.0)
    assert m.steady_curvature == pytest.approx(-1.0 / 15.0)


def test_arc_is_a_circle_turning_right() -> None:
    path = paths.Path.from_segments([paths.Arc(20.0, 1.0 / 10.0)])
    x, y, heading = path.pose(np.linspace(0.0, 20.0, 11))
    assert np.allclose(np.hypot(x, y - 10.0), 10.0, atol=1e-12)
    assert np.all(np.diff(heading) > 0)  # right turn: heading grows


@settings(max_examples=30)
@given(
    # A segment is 0 or at least a millimetre (shorter ones are refused).
    straight=st.just(0.0) | st.floats(1e-3, 30.0),
    clothoid=st.floats(0.1, 20.0),
    radius=st.floats(5.0, 50.0),
    direction=st.sampled_from(["left", "right"]),
    s=st.floats(0.0, 1.0),
    offset=st.floats(-1.0, 1.0),
)
def test_pose_and_projection_equal_the_reference(
    straight: float, clothoid: float, radius: float, direction: str, s: float, offset: float
) -> None:
    kappa = (1.0 if direction == "right" else -1.0) / radius
    segments = [
        paths.Straight(straight),
        paths.Clothoid(clothoid, 0.0, kappa),
        paths.Arc(15.0, kappa),
    ]
    path = paths.Path.from_segments(segments)
    ref = ReferencePath(
        [
            ("straight", straight, 0, 0),
            ("clothoid", clothoid, 0, kappa),
            ("arc", 15.0, kappa, kappa),
        ]
    )
    assert path.length == pytest.approx(ref.length, rel=1e-14)
    s *= path.length
    x, y, h = (float(a[0]) for a in path.pose(s))
    assert np.allclose((x, y, h), ref.pose(s), atol=1e-12)
    px, py = x - offset * math.sin(h), y + offset * math.cos(h)
    got = path.project(px, py, h, s + 0.5)
    want = ref.project(px, py, h, s + 0.5)
    assert np.allclose(got, want, atol=1e-10)
    if 0.0 < s < path.length:
        assert got.lateral_deviation == pytest.approx(offset, abs=1e-9)


def test_waypoint_spline_passes_near_its_waypoints() -> None:
    xs = np.linspace(0.0, 40.0, 11)
    pts = np.column_stack([xs, 2.0 * np.sin(xs / 8.0)])
    path = paths.Path.from_waypoints(pts, spacing=0.1)
    hint = 0.0
    for px, py in pts:
        p = path.project(px, py, 0.0, hint)
        hint = p.arc_length
        assert math.hypot(p.reference_x - px, p.reference_y - py) < 5e-3


@pytest.mark.parametrize("direction", ["left", "right"])
def test_lane_change_and_s_bend(direction: str) -> None:
    sign = 1.0 if direction == "right" else -1.0
    lc = paths.lane_change(direction=direction)
    x, y, _ = lc.path.pose(lc.path.length)
    assert y[0] == pytest.approx(2.0 * sign, abs=0.02)
    sb = paths.s_bend(direction=direction)
    assert np.sign(sb.path.curvature(25.0)) == sign
    assert np.sign(sb.path.curvature(60.0)) == -sign
    _, _, heading = sb.path.pose(sb.path.length)
    assert heading[0] == pytest.approx(0.0, abs=1e-9)


def test_bad_paths_are_rejected() -> None:
    with pytest.raises(ValueError, match="segment length"):
        paths.Path.from_segments([paths.Straight(-1.0)])
    with pytest.raises(ValueError, match="direction"):
        paths.curve_entry(direction="up")
    with pytest.raises(ValueError, match="radius"):
        paths.curve_entry(radius=0.0)
    with pytest.raises(ValueError, match="waypoint"):
        paths.Path.from_waypoints([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]])


def test_paths_and_manoeuvres_pickle() -> None:
    import pickle

    from bikerider import paths as p

    for path in (
        p.curve_entry().path,
        p.Path.from_waypoints([(0.0, 0.0), (10.0, 1.0), (20.0, 0.0), (30.0, -2.0)]),
    ):
        clone = pickle.loads(pickle.dumps(path))
        s = np.linspace(0.0, path.length, 7)
        np.testing.assert_array_equal(clone.curvature(s), path.curvature(s))
        np.testing.assert_array_equal(np.asarray(clone.pose(s)), np.asarray(path.pose(s)))
    manoeuvre = pickle.loads(pickle.dumps(p.curve_entry(speed=6.0)))
    assert manoeuvre.speed == 6.0


def test_lane_change_and_s_bend_follow_their_definitions() -> None:
    """The core's construction against the manoeuvres' definitions: the lane
    change's cosine profile y(x) (left is -Y), the S-bend's curvature chain."""
    m = paths.lane_change(offset=2.0, direction="left", straight=20.0, length=20.0, after=20.0)
    x, y, _ = m.path.pose(np.linspace(0.0, 60.0, 601))
    inside = np.clip((x - 20.0) / 20.0, 0.0, 1.0)
    profile = -2.0 * 0.5 * (1.0 - np.cos(math.pi * inside))
    # A spline through 36 waypoints: within millimetres of the profile.
    assert np.max(np.abs(y - profile)) < 5e-3
    assert m.duration == pytest.approx(60.0 / 4.0)
    b = paths.s_bend(radius=15.0, direction="right", straight=20.0, clothoid=10.0, arc=10.0)
    k = b.path.curvature(np.array([10.0, 25.0, 35.0, 50.0, 65.0, 75.0, 90.0]))
    want = np.array([0.0, 0.5, 1.0, 0.0, -1.0, -0.5, 0.0]) / 15.0
    np.testing.assert_allclose(k, want, atol=1e-12)


def test_sections_give_the_start_of_each_segment_a_manoeuvre_is_built_from() -> None:
    # The curve entry: straight, clothoid, arc, starting at 0, `straight` and
    # `straight + clothoid`; the figures mark these.
    m = paths.curve_entry(speed=5.0, straight=12.0, clothoid=7.5)
    kinds = [s.kind for s in m.path.sections]
    assert kinds == ["straight", "clothoid", "arc"]
    starts = [s.start for s in m.path.sections]
    assert starts == pytest.approx([0.0, 12.0, 19.5], abs=1e-12)
    last = m.path.sections[-1]
    assert last.start + last.length == pytest.approx(m.path.length, abs=1e-12)
    # A zero-length clothoid is dropped, not a section of its own.
    sharp = paths.curve_entry(speed=4.0, clothoid=0.0)
    assert [s.kind for s in sharp.path.sections] == ["straight", "arc"]
    # The S-bend's seven segments, the lane change's spline as one section.
    bend = paths.s_bend(speed=4.0, straight=20.0, clothoid=10.0, arc=10.0)
    assert [round(s.start, 9) for s in bend.path.sections] == [0, 20, 30, 40, 60, 70, 80]
    lane = paths.lane_change(speed=4.0)
    assert [(s.kind, s.start) for s in lane.path.sections] == [("spline", 0.0)]
    own = paths.Path.from_segments(
        [paths.Straight(3.0), paths.Arc(2.0, 0.1)], start=(1.0, 2.0, 0.3)
    )
    assert [(s.kind, round(s.start, 12)) for s in own.sections] == [("straight", 0.0), ("arc", 3.0)]
    # A pickled path is built again with its sections.
    assert pickle.loads(pickle.dumps(m.path)).sections == m.path.sections


# Lengths far below a bicycle's scale (issue 17): a clothoid of 1e-320 m (a
# denormal) gave 129 of 169 NaN path points and a run reported "diverged".

TINY = [1e-320, 5e-324, 1e-300, 1e-12, 9.99e-4]


@pytest.mark.parametrize("value", TINY)
@pytest.mark.parametrize(
    ("builder", "name"),
    [
        (paths.curve_entry, "clothoid"),
        (paths.curve_entry, "straight"),
        (paths.s_bend, "clothoid"),
        (paths.s_bend, "arc"),
        (paths.s_bend, "straight"),
        (paths.s_bend, "after"),
        (paths.lane_change, "straight"),
        (paths.lane_change, "after"),
    ],
)
def test_tiny_lengths_are_refused_by_name(builder, name, value) -> None:
    with pytest.raises(ValueError, match=f"^{name} = .*must be 0 or at least 0.001 m"):
        builder(**{name: value})


@pytest.mark.parametrize(
    ("builder", "name"),
    [
        (paths.curve_entry, "clothoid"),
        (paths.curve_entry, "straight"),
        (paths.s_bend, "clothoid"),
        (paths.s_bend, "arc"),
        (paths.lane_change, "straight"),
        (paths.lane_change, "after"),
    ],
)
def test_zero_and_the_smallest_lengths_build_finite_paths(builder, name) -> None:
    for value in [0.0, 1e-3]:
        manoeuvre = builder(**{name: value})
        s = np.linspace(0.0, manoeuvre.path.length, 500)
        assert np.all(np.isfinite(manoeuvre.path.pose(s))), (name, value)


@pytest.mark.parametrize("value", TINY)
def test_tiny_segments_and_waypoint_spacings_are_refused(value) -> None:
    for segment in [
        paths.Straight(value),
        paths.Arc(value, 0.1),
        paths.Clothoid(value, 0.0, 0.1),
    ]:
        with pytest.raises(ValueError, match="segment length = .*must be 0 or a finite length"):
            paths.Path.from_segments([paths.Straight(1.0), segment])
    with pytest.raises(ValueError, match="waypoint spacing = .*at least 0.002 m"):
        paths.Path.from_waypoints([[0.0, 0.0], [1.0, 0.0], [2.0, 0.5]], spacing=value)
    with pytest.raises(ValueError, match="repeats the previous waypoint"):
        paths.Path.from_waypoints([[0.0, 0.0], [1.0, 0.0], [1.0 + value, 0.0]])


def test_a_study_refuses_a_tiny_clothoid_by_name() -> None:
    from bikerider import montecarlo

    with pytest.raises(ValueError, match=r"manoeuvre\.clothoid = .*must be 0 or"):
        montecarlo.run(
            {"n": 2, "manoeuvre": {"kind": "curve_entry", "clothoid": 1e-320}}, progress=False
        )


@pytest.mark.parametrize(
    "builder", [paths.curve_entry, paths.s_bend, paths.lane_change, paths.straight_with_impulse]
)
def test_a_crawl_too_slow_for_the_paths_margin_is_refused_by_speed(builder) -> None:
    # The path runs on for a margin of time beyond the manoeuvre; at 1e-5 m/s that
    # margin is below the shortest segment (1 mm): refused naming the speed.
    with pytest.raises(ValueError, match=r"^speed = .*too slow for a manoeuvre"):
        builder(speed=1e-5)
    assert builder(speed=2e-4).path.length > 0.0
