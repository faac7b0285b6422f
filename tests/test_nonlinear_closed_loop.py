"""The rider on the nonlinear Whipple bicycle: Rust against the NumPy reference,
every manoeuvre, the uncontrolled run and its energy, statuses, bad input, the
command line and Monte Carlo."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from physics_sets import rider_sets

from bikerider import (
    ExtendedModel,
    NonlinearExtendedModel,
    NonlinearModel,
    NonlinearWhippleModel,
    WhippleModel,
    montecarlo,
    paths,
)
from bikerider.reference import _generated_nonlinear as gen
from bikerider.reference import paths as refpaths
from bikerider.reference import rider as ref
from bikerider.reference import whipple as rw
from bikerider.rider import Rider
from bikerider.simulate import NONLINEAR_PLANT_STEP, simulate, simulate_metrics

from conftest import whipple_parameters

PLANT = NonlinearWhippleModel()


def _reference_run(plant: NonlinearModel, rider: Rider, speed: float, duration: float, dt: float):
    p = plant.whipple_reduction().parameters.as_dict()
    scale = math.cos(p["lam"]) / p["w"]
    yaw = np.array([0.0, speed * scale, 0.0, p["c"] * scale])
    a_m, b_m = rw.state_space(p, speed)
    props = rider.properties()
    names = WhippleModel().state_names
    design = ref.design(a_m, b_m, yaw, np.zeros(4), names, [1], speed, props, p)
    segments = refpaths.curve_entry_segments(20.0, 10.0, 15.0, "left", speed * 16.0)
    return ref.simulate(
        np.zeros((0, 0)),
        np.zeros((0, 0)),
        plant.state_names,
        plant.input_names,
        np.zeros(0),
        np.zeros(0),
        design,
        names,
        props,
        segments,
        speed,
        duration,
        dt,
        "rk4",
        nonlinear=(
            (plant.rear_frame.as_dict(), plant.torso.as_dict())
            if isinstance(plant, NonlinearExtendedModel)
            else p
        ),
    )


@settings(max_examples=4, deadline=None)
@given(p=whipple_parameters(), speed=st.floats(3.0, 7.0), delay=st.sampled_from([0.0, 0.1, 0.2]))
def test_rust_equals_the_reference_closed_loop(p: dict[str, float], speed: float, delay: float):
    # Into the curve: the rider turns and leans the bicycle; every state of the
    # nonlinear run, the applied torque and the rear contact point agree.
    _agrees_with_the_reference(NonlinearWhippleModel(p), Rider(perception_delay=delay), speed)


@settings(max_examples=3, deadline=None)
@given(sets=rider_sets(), speed=st.floats(3.0, 7.0), delay=st.sampled_from([0.0, 0.1]))
def test_rust_equals_the_reference_closed_loop_with_a_torso(
    sets: tuple[dict, dict, dict], speed: float, delay: float
) -> None:
    rear, torso, _ = sets
    plant = NonlinearExtendedModel(rear, torso)
    _agrees_with_the_reference(plant, Rider(perception_delay=delay), speed)


def _agrees_with_the_reference(plant: NonlinearModel, rider: Rider, speed: float) -> None:
    duration = 30.0 / speed + 2.0
    want = _reference_run(plant, rider, speed, duration, NONLINEAR_PLANT_STEP)
    got = simulate(plant, rider, paths.curve_entry(speed=speed), duration=duration)
    assert got.state_names == list(plant.state_names)
    for name, ours in (
        ("states", got.states),
        ("applied", got.applied_torque),
        ("x", got.x),
        ("y", got.y),
        ("heading", got.heading),
        ("lateral_deviation", got.lateral_deviation),
    ):
        theirs = want[name]
        assert ours.shape == theirs.shape, name
        scale = max(1.0, float(np.abs(theirs).max()))
        assert np.abs(ours - theirs).max() < 1e-8 * scale, name


@pytest.mark.parametrize(
    "manoeuvre",
    [
        paths.curve_entry(speed=4.0),
        paths.lane_change(speed=4.0),
        paths.s_bend(speed=4.0),
        paths.straight_with_impulse(speed=4.0),
    ],
    ids=["curve_entry", "lane_change", "s_bend", "impulse"],
)
@pytest.mark.parametrize("plant", [PLANT, NonlinearExtendedModel()], ids=["whipple", "extended"])
def test_every_manoeuvre_rides_on_the_nonlinear_plant(
    manoeuvre: paths.Manoeuvre, plant: NonlinearModel
) -> None:
    run = simulate(plant, path=manoeuvre)
    assert run.metrics.status == "completed", run.metrics
    assert run.metrics.max_lateral_deviation < 0.15
    # The rear contact point and yaw are the plant's own states.
    assert np.array_equal(run.x, run.state("x"))
    assert np.array_equal(run.y, run.state("y"))
    assert np.array_equal(run.heading, run.state("yaw"))
    # Held speed: the rear wheel's rate never changes; the drive torque holding it
    # is reported, as is the energy.
    assert np.all(run.state("rear_wheel_rate") == -4.0 / plant.parameters.rR)
    assert run.drive_torque is not None and run.energy is not None
    assert np.isfinite(run.drive_torque).all() and np.isfinite(run.energy).all()
    assert run.plant_name == plant.name
    assert not run.exact_internal_model
    if manoeuvre.disturbance is not None:
        # The impulse is the plant's lateral force at the rear frame's mass centre.
        assert run.disturbance.max() == pytest.approx(manoeuvre.disturbance.force)


def test_torque_free_energy_and_the_contact_over_ten_seconds() -> None:
    # The check: speed free, 0.2 rad of roll at 5 m/s, 10 s at a tenth of
    # the default step: energy constant to 1e-9 relative; the contact to 1e-10 m.
    free = NonlinearWhippleModel(speed="free")
    start = free.state(5.0, roll=0.2)
    run = simulate(free, None, initial_state=start, speed=5.0, duration=10.0, dt=0.001)
    assert run.metrics.status == "completed"
    assert run.internal_model is None and run.internal_model_source == "none"
    assert run.energy is not None
    drift = np.abs(run.energy - run.energy[0]).max() / abs(run.energy[0])
    assert drift < 1e-9, drift
    p = free.parameters.as_dict()
    heights = [abs(gen.height(p, row[:8])[0]) for row in run.states[::20]]
    assert max(heights) < 1e-10, max(heights)
    # The speed is free: it changes as the bicycle leans into its turn.
    assert np.ptp(run.state("rear_wheel_rate")) > 1e-3
    # Held, the drive torque keeps the rate constant and the energy is not conserved.
    held = simulate(PLANT, None, initial_state=start, speed=5.0, duration=2.0)
    assert np.all(held.state("rear_wheel_rate") == start[10])
    assert np.ptp(held.drive_torque) > 0.0


def test_a_linear_plant_runs_without_a_rider_too() -> None:
    # At 5 m/s the benchmark bicycle is self-stable: released leaning, it rights.
    run = simulate(WhippleModel(), None, initial_state=[0.1, 0, 0, 0], speed=5.0, duration=8.0)
    assert run.metrics.status == "completed"
    assert abs(run.state("roll")[-1]) < 0.02
    assert run.energy is None and run.input_names == []


@pytest.mark.parametrize(
    "plants",
    [(PLANT, WhippleModel()), (NonlinearExtendedModel(), ExtendedModel())],
    ids=["whipple", "extended"],
)
def test_small_motions_agree_with_the_linear_loop(plants: tuple) -> None:
    # 200 m at 4 m/s (0.47 deg of lean): every metric within 1 % but the rms lateral
    # deviation, a residual (the rider's steady offset in the arc, 0.42 mm) that is
    # off by 1.3 % and converges as 1/R^2 (docs/nonlinear.rst).
    manoeuvre = paths.curve_entry(speed=4.0, radius=200.0)
    nonlinear = simulate_metrics(plants[0], path=manoeuvre).as_dict()
    linear = simulate_metrics(plants[1], path=manoeuvre).as_dict()
    for name in (
        "max_lateral_deviation",
        "peak_steer_torque",
        "peak_roll",
        "peak_steer",
        "steady_roll",
        "counter_steer_angle",
        "outward_excursion",
        "counter_steer_torque",
        "steady_steer_torque",
        "peak_lean_torque",
    ):
        assert nonlinear[name] == pytest.approx(linear[name], rel=0.01, abs=1e-12), name
    assert nonlinear["rms_lateral_deviation"] == pytest.approx(
        linear["rms_lateral_deviation"], rel=0.015
    )
    assert nonlinear["counter_steer"] and linear["counter_steer"]


def test_at_large_lean_the_plants_differ() -> None:
    # 7 m/s on a 15 m curve: 18 deg of lean. The nonlinear bicycle leans less than
    # the linear one (whose steady roll 19.37 deg overshoots atan(v^2/gR) =
    # 18.42 deg); the docs give the numbers.
    manoeuvre = paths.curve_entry(speed=7.0, radius=15.0)
    nonlinear = simulate_metrics(PLANT, path=manoeuvre)
    linear = simulate_metrics(WhippleModel(), path=manoeuvre)
    assert nonlinear.status == linear.status == "completed"
    expected = abs(nonlinear.expected_steady_roll)
    assert abs(abs(nonlinear.steady_roll) - expected) < abs(abs(linear.steady_roll) - expected)
    assert abs(nonlinear.peak_roll - linear.peak_roll) > 0.01


def test_bad_input_names_the_value() -> None:
    leaned = PLANT.upright_state(4.0)
    leaned[3] = leaned[5] = 0.3
    with pytest.raises(ValueError, match="pitch"):
        simulate(PLANT, initial_state=leaned, speed=4.0, path=paths.curve_entry(speed=4.0))
    with pytest.raises(ValueError, match="rear_wheel_rate"):
        simulate(PLANT, initial_state=PLANT.upright_state(3.0), path=paths.curve_entry(speed=4.0))
    free = NonlinearWhippleModel(speed="free")
    with pytest.raises(ValueError, match="speed"):
        simulate(free, None, initial_state=free.upright_state(0.0), speed=0.0, duration=1.0)
    with pytest.raises(ValueError, match="rear_wheel_rate"):
        simulate(free, None, initial_state=free.upright_state(0.0), speed=3.0, duration=1.0)
    with pytest.raises(ValueError, match="no pitch"):
        PLANT.state(4.0, roll=1.5, steer=1.5)
    with pytest.raises(ValueError, match="lean"):
        PLANT.state(4.0, lean=0.1)
    with pytest.raises(ValueError, match="rk4"):
        simulate(PLANT, path=paths.curve_entry(speed=4.0), integrator="exact")
    with pytest.raises(ValueError, match="initial_state"):
        simulate(PLANT, initial_state=[0.0] * 4, path=paths.curve_entry(speed=4.0))


def test_a_lost_contact_ends_the_run_with_its_status() -> None:
    # Released far over and steered at a crawl, the bicycle goes over until no pitch
    # puts the front wheel on the ground (0.17 s in): the run ends with its own
    # status, the last state on the contact, never NaN.
    start = PLANT.state(0.5, roll=0.9, steer=1.4)
    run = simulate(
        PLANT,
        None,
        initial_state=start,
        speed=0.5,
        duration=5.0,
        fall_limit=10.0,
        steer_limit=math.inf,
    )
    assert run.metrics.status == "contact_lost", run.metrics
    assert run.metrics.fell and np.isfinite(run.states).all()


def test_the_command_line_rides_the_nonlinear_plant() -> None:
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "bikerider",
            "simulate",
            "curve-entry",
            "--plant",
            "nonlinear-whipple",
            "--speed",
            "5",
            "--json",
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    data = json.loads(out.stdout)
    assert data["plant"] == "nonlinear_whipple" and data["status"] == "completed"
    assert data["dt"] == NONLINEAR_PLANT_STEP


def test_a_monte_carlo_study_rides_the_nonlinear_plant() -> None:
    study = montecarlo.default_study()
    study["plant"] = "nonlinear_whipple"
    info = montecarlo.check_study(study)
    assert (info["integrator"], info["dt"]) == ("rk4", NONLINEAR_PLANT_STEP)
    result = montecarlo.run(study, n=24, progress=False, root_seed=7)
    summary = result.summary()
    assert summary["statuses"]["completed"] + summary["statuses"]["fell"] == 24
    # The same draws on the linear Whipple plant: the same riders, similar results.
    study["plant"] = "whipple"
    linear = montecarlo.run(study, n=24, progress=False, root_seed=7)
    both = (result.table["status"] == "completed") & (linear.table["status"] == "completed")
    assert both.sum() >= 12
    ratio = result.table["peak_roll"][both] / linear.table["peak_roll"][both]
    assert np.all(np.abs(ratio - 1.0) < 0.05), ratio
    bad = dict(study, plant="nonlinear_whipple", simulation={"integrator": "exact"})
    with pytest.raises(ValueError, match="rk4"):
        montecarlo.check_study(bad)
