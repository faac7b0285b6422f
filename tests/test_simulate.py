"""Closed loop: Rust against the NumPy reference, convergence orders, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bikerider import WhippleModel, paths
from bikerider.reference import paths as refpaths
from bikerider.reference import rider as ref
from bikerider.reference import whipple as rw
from bikerider.rider import Rider
from bikerider.simulate import INTEGRATORS, simulate

PLANT = WhippleModel()


def _reference_run(rider: Rider, speed: float, duration: float, dt: float, integrator: str):
    p = PLANT.parameters.as_dict()
    scale = math.cos(p["lam"]) / p["w"]
    yaw = np.array([0.0, speed * scale, 0.0, p["c"] * scale])
    a_m, b_m = rw.state_space(p, speed)
    props = rider.properties()
    design = ref.design(a_m, b_m, yaw, np.zeros(4), PLANT.state_names, [1], speed, props, p)
    segments = refpaths.curve_entry_segments(20.0, 10.0, 15.0, "left", speed * 16.0)
    return ref.simulate(
        a_m,
        b_m,
        PLANT.state_names,
        PLANT.input_names,
        yaw,
        np.zeros(4),
        design,
        PLANT.state_names,
        props,
        segments,
        speed,
        duration,
        dt,
        integrator,
    )


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_rust_equals_the_reference_for_each_integrator(integrator: str) -> None:
    rider = Rider()
    want = _reference_run(rider, 4.0, 9.0, 0.001, integrator)
    got = simulate(PLANT, rider, paths.curve_entry(speed=4.0), duration=9.0, integrator=integrator)
    assert got.metrics.status == "completed"
    for name, ours in (
        ("states", got.states),
        ("applied", got.applied_torque),
        ("x", got.x),
        ("y", got.y),
        ("heading", got.heading),
        ("lateral_deviation", got.lateral_deviation),
    ):
        assert np.abs(ours - want[name]).max() < 1e-8, name


@settings(max_examples=6)
@given(
    speed=st.floats(2.0, 8.0),
    delay=st.sampled_from([0.0, 0.05, 0.1, 0.2]),
    prediction=st.booleans(),
    omega=st.floats(15.0, 50.0),
    integrator=st.sampled_from(INTEGRATORS),
)
def test_rust_equals_the_reference_over_random_riders(
    speed: float, delay: float, prediction: bool, omega: float, integrator: str
) -> None:
    rider = Rider(perception_delay=delay, prediction=prediction, neuromuscular_frequency=omega)
    want = _reference_run(rider, speed, 2.0, 0.002, integrator)
    got = simulate(
        PLANT, rider, paths.curve_entry(speed=speed), duration=2.0, dt=0.002, integrator=integrator
    )
    n = min(len(got.time), len(want["time"]))
    scale = max(1.0, np.abs(want["states"]).max())
    assert np.abs(got.states[:n] - want["states"][:n]).max() < 1e-8 * scale


def _states_at_samples(integrator: str, dt: float) -> np.ndarray:
    r = simulate(
        PLANT, Rider(), paths.curve_entry(speed=4.0), duration=8.0, dt=dt, integrator=integrator
    )
    every = int(round(0.01 / dt))
    return np.column_stack([r.states, r.x, r.y])[::every]


@pytest.mark.parametrize(("integrator", "order"), [("rk4", 4.0), ("trapezoidal", 2.0)])
def test_order_of_convergence(integrator: str, order: float) -> None:
    exact = _states_at_samples("exact", 0.01 / 64)
    errors = [
        np.abs(_states_at_samples(integrator, h) - exact).max() for h in (0.01, 0.005, 0.0025)
    ]
    measured = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(measured - order) < 0.3), measured


def test_fall_ends_the_run_with_a_status() -> None:
    r = simulate(
        PLANT,
        Rider(torque_limit=1e-9),
        paths.curve_entry(speed=2.0),
        initial_state=[0.05, 0.0, 0.0, 0.0],
    )
    assert r.metrics.status == "fell" and r.metrics.fell
    assert 0.0 < r.metrics.fall_time < 10.0
    # Without torque, the weave's growing oscillation swings the handlebar past
    # the steer limit (pi/2) while the roll is still small: the last state is
    # the one beyond it.
    assert abs(r.state("steer")[-1]) > math.pi / 2 and abs(r.state("steer")[-2]) <= math.pi / 2
    assert np.all(np.isfinite(r.states))
    # With the steer limit off, the roll's limit ends the run.
    r = simulate(
        PLANT,
        Rider(torque_limit=1e-9),
        paths.curve_entry(speed=2.0),
        initial_state=[0.05, 0.0, 0.0, 0.0],
        steer_limit=math.inf,
    )
    assert r.metrics.status == "fell"
    assert abs(r.state("roll")[-1]) > 1.0 and abs(r.state("roll")[-2]) <= 1.0


def test_noise_is_seeded() -> None:
    """Determinism only; the noise's statistics are checked in
    tests/test_physics_closed_loop.py."""
    rider = Rider(sensory_noise=1e-3, motor_noise=0.2, seed=3)
    m = paths.curve_entry(speed=4.0)
    a = simulate(PLANT, rider, m, duration=3.0)
    b = simulate(PLANT, rider, m, duration=3.0)
    c = simulate(PLANT, Rider(sensory_noise=1e-3, motor_noise=0.2, seed=4), m, duration=3.0)
    assert np.array_equal(a.states, b.states)
    assert not np.array_equal(a.states, c.states)


def test_lateral_impulse_is_rejected_by_the_rider() -> None:
    m = paths.straight_with_impulse(speed=4.0, impulse=paths.LateralImpulse(force=100.0))
    r = simulate(PLANT, Rider(), m)
    assert not r.metrics.fell
    assert r.disturbance.max() == pytest.approx(100.0)  # roll torque F h with h = 1 m
    assert r.metrics.peak_roll > 1e-3
    assert abs(r.state("roll")[-1]) < 1e-3


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"dt": 0.0}, "plant step"),
        ({"dt": 0.003}, "whole multiple of the plant step"),
        ({"dt": 0.02}, "must not exceed the rider sample time"),
        ({"dt": math.nan}, "plant step"),
        ({"duration": 60.0}, "shorter than the distance ridden"),
        ({"duration": -1.0}, "duration"),
        ({"integrator": "euler"}, "integrator"),
        ({"speed": -2.0}, "speed"),
        ({"rider": Rider(preview_time=19.0)}, "shorter than the distance ridden"),
        ({"rider": Rider(sample_time=0.0125)}, "whole multiple of the plant step"),
        ({"duration": 100.0, "dt": 1e-6}, "plant steps"),
        ({"record_every": 0}, "record_every"),
        ({"rider": Rider(state_scales={"rol": 0.1})}, "state_scales"),
    ],
)
def test_bad_input_is_a_clear_error(kwargs: dict, message: str) -> None:
    args = {"plant": PLANT, "rider": Rider(), "path": paths.curve_entry(speed=4.0)}
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        simulate(**args)


def test_result_plot(tmp_path) -> None:
    import matplotlib

    backend = matplotlib.get_backend()
    r = simulate()
    fig = r.plot()
    fig.savefig(tmp_path / "curve.png")
    assert (tmp_path / "curve.png").stat().st_size > 1000
    assert matplotlib.get_backend() == backend
