"""Fuzzing the rider and the closed loop: any rider properties and run settings,
ordinary or hostile (NaN, infinities, huge and tiny numbers, wrong types), end in
a finite result, a ValueError/TypeError naming the value, or an ArithmeticError
for a rider the design cannot make stable; never a hang, an abort or NaN
metrics. The example budget is fixed; ``BIKERIDER_FUZZ_SCALE=10``
multiplies it."""

from __future__ import annotations

import math
import os

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from bikerider import DetailedModel, ExtendedModel, WhippleModel, paths
from bikerider.rider import RIDER_DEFAULTS, Rider
from bikerider.simulate import INTEGRATORS, simulate_metrics

SCALE = float(os.environ.get("BIKERIDER_FUZZ_SCALE", "1"))
#: Milliseconds after which one case counts as hung (a hang detector, not a speed test).
HANG_DEADLINE = 20_000

HOSTILE = st.sampled_from(
    [math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, 1e-300, 1e300, 5e-324, 1e6, -1e6]
)
REAL = st.one_of(st.floats(0.0, 100.0), HOSTILE, st.just("0.1"), st.just(None), st.booleans())


def _property(name: str) -> st.SearchStrategy:
    default = RIDER_DEFAULTS[name]
    if isinstance(default, bool):
        return st.one_of(st.booleans(), st.just("no"), st.just(1), st.just(None))
    if isinstance(default, int) and name == "seed":
        return st.one_of(st.integers(-5, 2**65), st.just(1.5), st.just("7"))
    if isinstance(default, list):
        return st.one_of(
            st.just(("steer_torque",)),
            st.just(("lean_torque",)),
            st.just(("steer_torque", "lean_torque")),
            st.just("steer_torque"),
            st.just(()),
            st.just(("pedal_torque",)),
        )
    if isinstance(default, dict):
        return st.dictionaries(
            st.sampled_from(["roll", "steer", "roll_rate", "lean", "rol", "x"]), REAL, max_size=3
        )
    # A delay or preview near the defaults' sample grid, or anything.
    if name in ("perception_delay", "preview_time"):
        return st.one_of(st.integers(0, 300).map(lambda k: k * 0.01), REAL)
    if name == "sample_time":
        return st.one_of(st.sampled_from([0.005, 0.01, 0.02]), REAL)
    return st.one_of(st.floats(1e-3, 1e3), REAL)


RIDERS = st.fixed_dictionaries(
    {}, optional={name: _property(name) for name in RIDER_DEFAULTS if name != "inputs"}
)


@settings(
    max_examples=int(60 * SCALE),
    deadline=HANG_DEADLINE,
    suppress_health_check=[HealthCheck.too_slow],
    derandomize=True,
)
@given(
    properties=RIDERS,
    inputs=_property("inputs"),
    plant=st.sampled_from([WhippleModel, ExtendedModel, DetailedModel]),
    speed=st.one_of(st.floats(0.5, 12.0), HOSTILE),
    duration=st.one_of(st.floats(0.01, 3.0), HOSTILE),
    dt=st.one_of(st.sampled_from([0.001, 0.002, 0.005, 0.01]), HOSTILE),
    integrator=st.one_of(st.sampled_from(INTEGRATORS), st.just("euler")),
    fall_limit=st.one_of(st.floats(0.1, 2.0), HOSTILE),
)
def test_any_rider_and_run_ends_in_a_result_or_a_clear_error(
    properties, inputs, plant, speed, duration, dt, integrator, fall_limit
) -> None:
    try:
        rider = Rider(**properties, inputs=inputs)
        m = simulate_metrics(
            plant(),
            rider,
            paths.straight_with_impulse(speed=speed, duration=5.0),
            duration=duration,
            dt=dt,
            integrator=integrator,
            fall_limit=fall_limit,
        )
    except (ValueError, TypeError, ArithmeticError) as error:
        # ArithmeticError: a rider the LQ design cannot make stable (muscles far too
        # slow, say), named as such.
        text = str(error)
        assert text and len(text) < 600, text
        event(type(error).__name__)
        return
    event(f"ran: {m.status}")
    assert m.status in ("completed", "fell", "diverged")
    for name in ("max_lateral_deviation", "rms_lateral_deviation", "peak_roll"):
        value = getattr(m, name)
        assert math.isfinite(value) or m.status == "diverged", (name, m)


PLAUSIBLE = st.fixed_dictionaries(
    {
        "perception_delay": st.integers(0, 30).map(lambda k: k * 0.01),
        "prediction": st.booleans(),
        "neuromuscular_frequency": st.floats(5.0, 100.0),
        "neuromuscular_damping": st.floats(0.2, 2.0),
        "preview_time": st.integers(0, 300).map(lambda k: k * 0.01),
        "torque_limit": st.floats(1.0, 100.0),
        "sensory_noise": st.floats(0.0, 0.01),
        "motor_noise": st.floats(0.0, 1.0),
        "seed": st.integers(0, 2**64 - 1),
        "lateral_deviation_scale": st.floats(0.02, 1.0),
        "torque_scale": st.floats(0.5, 20.0),
    }
)


@settings(max_examples=int(30 * SCALE), deadline=HANG_DEADLINE, derandomize=True)
@given(
    properties=PLAUSIBLE,
    plant=st.sampled_from([WhippleModel, ExtendedModel, DetailedModel]),
    speed=st.floats(1.0, 10.0),
    integrator=st.sampled_from(INTEGRATORS),
    dt=st.sampled_from([0.001, 0.002, 0.005]),
)
def test_plausible_riders_ride_or_fall_with_finite_metrics(
    properties, plant, speed, integrator, dt
) -> None:
    """Riders in human ranges on every plant: the run completes or falls, never
    diverges, and every metric it reports is finite (an explicit step beyond its
    stability limit is refused instead)."""
    rider = Rider(**properties)
    try:
        m = simulate_metrics(
            plant(),
            rider,
            paths.curve_entry(speed=speed),
            duration=4.0,
            dt=dt,
            integrator=integrator,
        )
    except ValueError as error:
        assert "stability limit" in str(error), error
        event("refused: RK4 step")
        return
    except ArithmeticError as error:
        assert "Riccati" in str(error), error
        event("no stabilising design")
        return
    event(f"ran: {m.status}")
    assert m.status in ("completed", "fell"), m
    for name, value in m.as_dict().items():
        if isinstance(value, float):
            assert math.isfinite(value), (name, m)
