"""Numerical hardening of the analysis core and the paths (issue 9).

Every reproducer of the issue runs in its own interpreter under a 1 GB
address-space limit, so that an abort ("memory allocation failed") or a hang
fails the test instead of killing pytest; the subprocess timeout is only a hang
detector. Then: the Gramian against an independent quadrature over long
horizons, the minimum speed of the kinematic transfer-function outputs, and
Ctrl-C stopping long sweeps.
"""

from __future__ import annotations

import _thread
import json
import os
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest
from scipy.integrate import quad_vec
from scipy.linalg import expm

import bikerider
from bikerider import WhippleModel, analysis, paths

#: Address-space limit of each reproducer [bytes].
MEMORY_LIMIT = 1 << 30
#: Generous bound after which a reproducer counts as hung [s].
HANG_TIMEOUT = 60.0

_RUNNER = textwrap.dedent(
    """
    import json, math, resource, sys
    resource.setrlimit(resource.RLIMIT_AS, ({limit}, {limit}))
    import numpy as np
    import bikerider
    from bikerider import paths, analysis
    from bikerider import WhippleModel, WhippleParameters, DetailedModel
    from bikerider.rider import Rider
    from bikerider.simulate import simulate, simulate_metrics
    try:
        value = eval(sys.argv[1])
    except (ValueError, TypeError, ArithmeticError) as error:
        print(json.dumps({{"kind": "error", "type": type(error).__name__,
                           "message": str(error)}}))
    else:
        def finite(v):
            try:
                return bool(np.all(np.isfinite(np.asarray(v, dtype=complex))))
            except (TypeError, ValueError):
                return True
        print(json.dumps({{"kind": "ok", "finite": finite(value), "repr": repr(value)[:200]}}))
    """
).format(limit=MEMORY_LIMIT)


def run_limited(expression: str) -> dict:
    """Evaluates ``expression`` in a fresh interpreter under the memory limit."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    result = subprocess.run(
        [sys.executable, "-c", _RUNNER, expression],
        capture_output=True,
        text=True,
        timeout=HANG_TIMEOUT,
        env=env,
        check=False,
    )
    assert result.returncode == 0, (
        f"{expression}: exit {result.returncode}\n{result.stderr[-2000:]}"
    )
    return json.loads(result.stdout.strip().splitlines()[-1])


_BENCH = "WhippleParameters.benchmark().as_dict()"
_TEN = "paths.Path.from_segments([paths.Straight(10)])"

#: (expression, expected exception type, substrings its message must contain).
REFUSED = [
    # The eigenvalue solver spun forever on these accepted parameter values; a
    # refusal at construction (another part of the package) is as good as the
    # solver's own error naming the model and the speed.
    ("paths.Path.from_segments([paths.Straight(1e8)])", "ValueError", ["path cells", "1000000"]),
    ("paths.curve_entry(speed=1e9)", "ValueError", ["speed", "1e+09"]),
    ("paths.curve_entry(straight=1e12)", "ValueError", ["straight=1e+12"]),
    ("paths.straight_with_impulse(duration=1e9)", "ValueError", ["duration=1e+09"]),
    ("paths.straight_with_impulse(duration=-1)", "ValueError", ["duration = -1"]),
    ("paths.lane_change(speed=1e9)", "ValueError", ["speed", "1e+09"]),
    ("paths.lane_change(length=-20)", "ValueError", ["length = -20"]),
    ("paths.double_lane_change(speed=1e9)", "ValueError", ["speed", "1e+09"]),
    ("paths.double_lane_change(length=1e12)", "ValueError", ["length=1e+12"]),
    ("paths.single_lane_change(slope=1e-300)", "ValueError", ["manoeuvre.slope", "1e-300"]),
    (
        "paths.double_lane_change(width=1e6, slope=1e6)",
        "ValueError",
        ["manoeuvre.width", "1000000 m"],
    ),
    ("paths.double_lane_change(width=1e300)", "ValueError", ["manoeuvre.width", "1e+300"]),
    ("simulate(path=paths.double_lane_change(speed=1e-3))", "ValueError", ["plant steps"]),
    (
        "paths.Path.from_waypoints([[0, 0], [10, 0], [20, 1]], spacing=1e-6)",
        "ValueError",
        ["spacing", "1e-6"],
    ),
    ("paths.Path.from_waypoints([[0, 0], [1e300, 0], [0, 1e300]])", "ValueError", ["1e+300"]),
    (
        "paths.Path.from_segments([paths.Straight(10)]).points(spacing=1e-9)",
        "ValueError",
        ["points", "1e-09"],
    ),
    ("paths.Path.from_segments([paths.Straight(10)]).points(spacing=0)", "ValueError", ["spacing"]),
    ("paths.Path.from_segments([paths.Arc(10, 1e308)]).pose([5])", "ValueError", ["1e+308"]),
    (
        f"{_TEN}.curvature(float('nan'))",
        "ValueError",
        ["nan"],
    ),
    (f"{_TEN}.pose(float('nan'))", "ValueError", ["nan"]),
    (
        f"{_TEN}.project(float('nan'), 0)",
        "ValueError",
        ["x"],
    ),
    ("WhippleModel().state_space(1e160)", "ValueError", ["speed = 1e+160"]),
    # The closed loop's sizes, step and rider properties.
    ("simulate_metrics(duration=100, dt=1e-6)", "ValueError", ["plant steps", "10000000"]),
    ("simulate(path=paths.curve_entry(speed=1e-3))", "ValueError", ["plant steps"]),
    ("Rider(preview_time=1e6).design(4.0)", "ValueError", ["preview_time", "2000"]),
    ("Rider(sample_time=1e-9).design(4.0)", "ValueError", ["sample_time", "0.0001"]),
    ("Rider(prediction='no')", "ValueError", ["prediction", "True or False"]),
    ("Rider(seed=1.5)", "ValueError", ["seed", "integer"]),
    ("Rider(seed=2**64)", "ValueError", ["seed", "2**64"]),
    ("Rider(inputs='steer_torque')", "ValueError", ["inputs", "not a string"]),
    ("Rider(state_scales={'rol': 0.1}).design(4.0)", "ValueError", ["'rol'", "states"]),
    (
        "simulate_metrics(WhippleModel(), Rider(neuromuscular_frequency=1e4), duration=5.0)",
        "ValueError",
        ["RK4's stability limit", "trapezoidal"],
    ),
    ("WhippleModel().critical_speeds(min_speed=-20)", "ValueError", ["min_speed = -20"]),
    (
        "analysis.controllability(WhippleModel(), np.linspace(0, 10, 1000000))",
        "ValueError",
        ["number of speeds = 1000000", "100000"],
    ),
    (
        "analysis.transfer_function(WhippleModel(), 'steer_torque', 'lateral_position', 1e-6)",
        "ValueError",
        ["lateral_position", "0.001"],
    ),
    (
        "analysis.transfer_function(WhippleModel(), 'steer_torque', 'heading', 0.0)",
        "ValueError",
        ["heading", "0.001"],
    ),
    (
        "WhippleModel()._core.gramian(4.0, 'steer_torque', 1e5, np.array([1.0, 0, 0, 0]))",
        "ValueError",
        ["horizon", "growth rate"],
    ),
]


@pytest.mark.parametrize(
    ("name", "value"), [("rF", 1e-184), ("rR", 1e-300), ("g", 1e165), ("rF", 1e-300)]
)
def test_absurd_parameters_end_in_a_named_error_or_finite_eigenvalues(name, value):
    # The eigenvalue solver spun forever on these accepted values. Refusing them
    # at construction (naming the parameter) or the solver's own error naming
    # the model and the speed are both clear ends; so are finite eigenvalues.
    got = run_limited(f"WhippleModel({{**{_BENCH}, {name!r}: {value!r}}}).eigenvalues(1.0)")
    if got["kind"] == "ok":
        assert got["finite"], got
    elif got["type"] == "ArithmeticError":
        assert "whipple model at 1 m/s" in got["message"], got
    else:
        assert got["type"] == "ValueError" and name in got["message"], got


@pytest.mark.parametrize(("expression", "kind", "needles"), REFUSED)
def test_reproducer_is_refused_within_the_memory_limit(expression, kind, needles):
    got = run_limited(expression)
    assert got["kind"] == "error", f"{expression} returned {got}"
    if kind is not None:
        assert got["type"] == kind, got
    for needle in needles:
        assert needle in got["message"], got["message"]
    assert len(got["message"]) < 400, got["message"]


def test_controllability_at_a_long_horizon_is_quadrature_not_van_loan():
    # The W_rr = 1.33e36 (Van Loan over the whole horizon); quadrature gives 570.7.
    got = run_limited(
        "float(WhippleModel()._core.gramian(4.0, 'steer_torque', 10.0, np.ones(4))[0][0, 0])"
    )
    assert got["kind"] == "ok" and got["finite"], got
    assert float(got["repr"]) == pytest.approx(570.687, rel=1e-5)


def _quadrature(a: np.ndarray, b: np.ndarray, horizon: float) -> np.ndarray:
    """W(T) by adaptive Gauss–Kronrod quadrature of e^(A t) b b^T e^(A^T t)."""

    def integrand(t: float) -> np.ndarray:
        e = expm(a * t) @ b
        return e @ e.T

    value, _ = quad_vec(integrand, 0.0, horizon, epsabs=0.0, epsrel=1e-12, limit=2000)
    return value


@pytest.mark.parametrize("horizon", [1.0, 5.0, 10.0, 30.0])
def test_gramian_equals_quadrature_over_long_horizons(horizon):
    model = WhippleModel()
    a, b = model.state_space(4.0)  # the weave mode is unstable at 4 m/s
    target = np.array([1.0, 0.0, 0.0, 0.0])
    for j, name in enumerate(model.input_names):
        w, _ = model._core.gramian(4.0, name, horizon, target)
        want = _quadrature(a, b[:, [j]], horizon)
        error = np.linalg.norm(w - want) / np.linalg.norm(want)
        assert error < 1e-8, f"{name}, T = {horizon}: {error:.2e}"
        assert w[0, 0] == pytest.approx(want[0, 0], rel=1e-8)


def test_minimum_energy_is_finite_or_absent_and_long_horizons_are_refused():
    model = WhippleModel()
    target = np.array([1.0, 0.0, 0.0, 0.0])
    absent = []
    for horizon in [0.1, 1.0, 10.0, 30.0, 100.0, 800.0]:
        w, energy = model._core.gramian(4.0, "steer_torque", horizon, target)
        assert np.all(np.isfinite(w))
        if energy is None:
            absent.append(horizon)
        else:
            assert np.isfinite(energy) and energy > 0.0
            # target = e_roll: the energy is at least 1 / W_rr (roll alone).
            assert energy >= (1.0 - 1e-9) / w[0, 0]
    # The full-state energy needs W^-1, which an unstable mode over 100 s ruins;
    # the energy to a unit roll (1 / W_rr) that the CLI reports does not.
    assert absent and min(absent) > 10.0
    result = analysis.controllability(model, [4.0], horizon=100.0)
    w, _ = model._core.gramian(4.0, "steer_torque", 100.0, target)
    assert result.minimum_energy[0, 1] == pytest.approx(1.0 / w[0, 0], rel=1e-12)
    with pytest.raises(ValueError, match=r"horizon = 1000 s: too long .*growth rate 0\.413"):
        model._core.gramian(4.0, "steer_torque", 1000.0, target)


def test_kinematic_outputs_have_a_documented_minimum_speed():
    model = WhippleModel()
    for output in ["yaw_rate", "heading", "lateral_position"]:
        tf = analysis.transfer_function(model, "steer_torque", output, 1e-3)
        # The zero near -v / trail (trail 0.08 m) and the speed-independent pair.
        slow = tf.zeros[np.argmin(np.abs(tf.zeros))]
        assert slow.real == pytest.approx(-1e-3 / 0.08, rel=1e-9)
        assert tf.gain != 0.0
        assert [round(z.real, 4) for z in tf.rhp_zeros] == [3.1347]
    # States are fine at standstill.
    tf = analysis.transfer_function(model, "steer_torque", "roll", 0.0)
    assert np.all(np.isfinite(tf.zeros))


def test_segment_fields_of_the_wrong_type_are_named():
    with pytest.raises(TypeError, match=r"Arc.curvature = 'tight': must be a number"):
        paths.Path.from_segments([paths.Arc(10.0, "tight")])
    with pytest.raises(TypeError, match=r"Straight.length = True"):
        paths.Path.from_segments([paths.Straight(True)])
    with pytest.raises(TypeError, match="not a path segment"):
        paths.Path.from_segments([(10.0,)])


def test_limits_are_exported_once():
    limits = bikerider._core.LIMITS
    assert limits["MAX_SPEED"] == 1e3
    assert paths.LIMITS == limits
    with pytest.raises(ValueError, match=r"steps = 2000: exceeds the limit of 1000; raise dt"):
        bikerider._core.check_size("steps", 2000.0, 1000, "raise dt")


#: (name, call on the detailed model with n speeds / grid points).
_LONG_CALLS = [
    ("modal_controllability", lambda m, n: m._core.modal_controllability(np.linspace(0.5, 50, n))),
    ("modes", lambda m, n: m._core.modes(np.linspace(0.5, 50, n))),
    ("critical_speeds", lambda m, n: m._core.critical_speeds(1e-3, 1e-3 + 1e-2 * n, 1e-2)),
]


@pytest.mark.parametrize(("name", "call"), _LONG_CALLS, ids=[c[0] for c in _LONG_CALLS])
def test_ctrl_c_stops_a_long_sweep(name, call):
    model = bikerider.DetailedModel()
    # The uninterrupted run of 100 000 points is estimated from 2 000 of them
    # (seconds to tens of seconds); an interrupted one must stop long before.
    start = time.monotonic()
    call(model, 2_000)
    estimate = 50.0 * (time.monotonic() - start)
    delay = min(0.2, estimate / 20.0)
    timer = threading.Timer(delay, _thread.interrupt_main)
    start = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            call(model, 99_999)
    finally:
        timer.cancel()
    elapsed = time.monotonic() - start
    assert elapsed < delay + estimate / 3.0, f"{name}: {elapsed:.2f} s of about {estimate:.2f} s"
