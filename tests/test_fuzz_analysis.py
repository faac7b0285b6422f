"""Fuzzing the analysis core and the paths (issue 9).

Hypothesis draws speeds, sweeps, horizons, frequencies, paths and manoeuvre
arguments, ordinary and hostile (NaN, infinities, 1e308, negative, tiny). Each
case must end in a finite result or in a ValueError/TypeError (or, for a
numerical failure, an ArithmeticError) whose message names the argument. The
hypothesis deadline is only a hang detector; the address space of the process
is capped 1 GB above its size for the duration of this file, so an unbounded
allocation fails here rather than swapping.

The example budget is fixed; ``BIKERIDER_FUZZ_SCALE=10`` multiplies it.
"""

from __future__ import annotations

import math
import os
import resource

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import bikerider
from bikerider import analysis, paths

SCALE = float(os.environ.get("BIKERIDER_FUZZ_SCALE", "1"))

#: Milliseconds after which a single case counts as hung (not a speed check).
HANG_DEADLINE = 5000


def budget(examples: int):
    return settings(
        max_examples=max(1, int(examples * SCALE)),
        deadline=HANG_DEADLINE,
        suppress_health_check=[HealthCheck.too_slow],
        derandomize=SCALE == 1,
        database=None,
    )


@pytest.fixture(scope="module", autouse=True)
def memory_bound():
    """Caps the address space at its current size + 1 GB while this file runs."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[0])
    size = pages * resource.getpagesize()
    limit = size + (1 << 30)
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    yield
    resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


HOSTILE = [
    math.nan,
    math.inf,
    -math.inf,
    0.0,
    -0.0,
    1e308,
    -1e308,
    1e-308,
    5e-324,
    1e-9,
    1e9,
    1e160,
    -20.0,
]

#: Mostly ordinary numbers, often hostile ones.
numbers = st.one_of(
    st.sampled_from(HOSTILE),
    st.floats(-50.0, 50.0),
    st.floats(allow_nan=True, allow_infinity=True),
)
speeds = st.one_of(st.floats(0.0, 12.0), numbers)
positive = st.one_of(st.floats(0.01, 100.0), numbers)

MODELS = {
    "whipple": bikerider.WhippleModel(),
    "extended": bikerider.ExtendedModel(),
    "detailed": bikerider.DetailedModel(),
}


def check_finite(value) -> None:
    array = np.asarray(value, dtype=complex)
    assert np.all(np.isfinite(array)), value


def check_refusal(error: Exception, *names: str) -> None:
    message = str(error)
    # Values are cut short: no 309-digit numbers, no echo of huge inputs.
    assert len(message) < 300, message
    if isinstance(error, ArithmeticError):
        assert "model at" in message, message
    else:
        assert isinstance(error, ValueError | TypeError), repr(error)
        assert any(name in message for name in names), (names, message)


def finite_or_refused(call, *names: str):
    try:
        result = call()
    except (ValueError, TypeError, ArithmeticError) as error:
        check_refusal(error, *names)
        return None
    return result


@budget(300)
@given(model=st.sampled_from(sorted(MODELS)), speed=speeds)
def test_state_space_and_eigenvalues(model, speed):
    m = MODELS[model]
    ab = finite_or_refused(lambda: m.state_space(speed), "speed")
    if ab is not None:
        check_finite(ab[0])
        check_finite(ab[1])
    values = finite_or_refused(lambda: m.eigenvalues(speed), "speed")
    if values is not None:
        check_finite(values)


@budget(200)
@given(
    model=st.sampled_from(sorted(MODELS)),
    sweep=st.lists(speeds, min_size=0, max_size=20),
)
def test_sweeps(model, sweep):
    m = MODELS[model]
    values = finite_or_refused(lambda: m.eigenvalues(np.asarray(sweep, dtype=float)), "speed")
    if values is not None:
        check_finite(values)
    result = finite_or_refused(
        lambda: analysis.controllability(m, np.asarray(sweep, dtype=float)), "speed"
    )
    if result is not None:
        check_finite(result.angles_deg)
        # A Gramian that cannot be computed is an infinite energy by the
        # analysis layer's convention; anything it reports must not be NaN.
        assert not np.any(np.isnan(result.minimum_energy))


@budget(150)
@given(
    low=st.one_of(st.floats(0.0, 5.0), numbers),
    high=st.one_of(st.floats(5.0, 30.0), numbers),
    step=st.one_of(st.floats(0.01, 1.0), numbers),
)
def test_critical_speeds(low, high, step):
    m = MODELS["whipple"]
    found = finite_or_refused(
        lambda: m.critical_speeds(min_speed=low, max_speed=high, step=step),
        "speed",
        "step",
    )
    if found is not None:
        for value in (found.weave, found.capsize):
            assert value is None or (math.isfinite(value) and low <= value <= high)


@budget(200)
@given(
    model=st.sampled_from(["whipple", "extended"]),
    speed=st.one_of(st.floats(0.5, 10.0), numbers),
    horizon=st.one_of(st.floats(0.1, 40.0), numbers),
)
def test_gramian(model, speed, horizon):
    m = MODELS[model]
    target = np.zeros(len(m.state_names))
    target[m.state_names.index("roll")] = 1.0
    result = finite_or_refused(
        lambda: m._core.gramian(float(speed), m.input_names[0], float(horizon), target),
        "speed",
        "horizon",
    )
    if result is not None:
        w, energy = result
        check_finite(w)
        # None: the Gramian is too ill-conditioned for the full-state energy.
        assert energy is None or (math.isfinite(energy) and energy > 0.0)


@budget(300)
@given(
    model=st.sampled_from(sorted(MODELS)),
    output=st.sampled_from(["roll", "steer", "yaw_rate", "heading", "lateral_position"]),
    speed=speeds,
    omega=numbers,
)
def test_transfer_functions(model, output, speed, omega):
    m = MODELS[model]
    tf = finite_or_refused(
        lambda: analysis.transfer_function(m, "steer_torque", output, speed), "speed"
    )
    if tf is not None:
        check_finite(tf.poles)
        check_finite(tf.zeros)
        assert math.isfinite(tf.gain)
    response = finite_or_refused(
        lambda: m._core.frequency_response(
            "steer_torque", output, float(speed), np.array([float(omega)])
        ),
        "speed",
        "frequency",
    )
    if response is not None:
        check_finite(response)


segments = st.one_of(
    st.builds(paths.Straight, positive),
    st.builds(paths.Arc, positive, st.one_of(st.floats(-0.5, 0.5), numbers)),
    st.builds(
        paths.Clothoid,
        positive,
        st.one_of(st.floats(-0.5, 0.5), numbers),
        st.one_of(st.floats(-0.5, 0.5), numbers),
    ),
)


@budget(400)
@given(
    chain=st.lists(segments, min_size=0, max_size=5),
    start=st.tuples(numbers, numbers, numbers),
    s=numbers,
    point=st.tuples(numbers, numbers),
)
def test_paths_from_segments(chain, start, s, point):
    path = finite_or_refused(
        lambda: paths.Path.from_segments(chain, start=start),
        "segment",
        "path",
        "start",
    )
    if path is None:
        return
    assert math.isfinite(path.length) and path.length > 0.0
    pose = finite_or_refused(lambda: path.pose([s]), "arc length")
    if pose is not None:
        check_finite(pose)
    kappa = finite_or_refused(lambda: path.curvature(s), "arc length")
    if kappa is not None:
        check_finite(kappa)
    projection = finite_or_refused(lambda: path.project(*point), "x", "y")
    if projection is not None:
        check_finite(list(projection))


@budget(250)
@given(
    points=st.lists(st.tuples(numbers, numbers), min_size=0, max_size=6),
    spacing=st.one_of(st.floats(0.05, 2.0), numbers),
)
def test_paths_from_waypoints(points, spacing):
    path = finite_or_refused(
        lambda: paths.Path.from_waypoints(np.asarray(points, dtype=float).reshape(-1, 2), spacing),
        "waypoint",
        "spacing",
        "path",
    )
    if path is not None:
        assert math.isfinite(path.length)
        xy = finite_or_refused(lambda: path.points(spacing=max(path.length / 50.0, 1e-3)), "points")
        if xy is not None:
            check_finite(xy)


MANOEUVRES = {
    "curve_entry": (
        paths.curve_entry,
        ["speed", "radius", "straight", "clothoid", "arc_time"],
    ),
    "lane_change": (paths.lane_change, ["speed", "offset", "straight", "length", "after"]),
    "s_bend": (paths.s_bend, ["speed", "radius", "straight", "clothoid", "arc", "after"]),
    "straight_with_impulse": (paths.straight_with_impulse, ["speed", "duration"]),
    "single_lane_change": (
        paths.single_lane_change,
        ["speed", "width", "slope", "start", "length", "rounding"],
    ),
    "double_lane_change": (
        paths.double_lane_change,
        ["speed", "width", "slope", "start", "lane_length", "length", "rounding"],
    ),
}


@budget(400)
@given(
    name=st.sampled_from(sorted(MANOEUVRES)),
    data=st.data(),
)
def test_manoeuvres(name, data):
    build, options = MANOEUVRES[name]
    chosen = data.draw(st.sets(st.sampled_from(options), max_size=2))
    kwargs = {k: data.draw(positive, label=k) for k in sorted(chosen)}
    manoeuvre = finite_or_refused(lambda: build(**kwargs), *options, "path length")
    if manoeuvre is not None:
        assert math.isfinite(manoeuvre.duration) and manoeuvre.duration > 0.0
        assert math.isfinite(manoeuvre.path.length)
