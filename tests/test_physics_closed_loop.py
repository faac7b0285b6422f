"""The closed loop (rider + plant) on the extended and detailed plants: against
the NumPy reference loop over random bicycles, riders and tyres, and in the
steady turn against the plant's exact linear steady-turn solution.

The plant's yaw-rate and lateral-velocity rows handed to the reference loop are
written here by hand (no-slip kinematics: yaw rate cos(lam) (v steer + c steer
rate) / w, Meijaard et al. 2007 eq. A.42; slipping tyres: the yaw-rate and
lateral-velocity states), so the comparison also checks the core's rows.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from physics_sets import (
    closed_loop_arrays,
    core_only,
    kinematic_rows,
    near_benchmark_sets,
    rider_sets,
)

from bikerider import DetailedModel, ExtendedModel, WhippleModel, paths
from bikerider.reference import detailed as ref_detailed
from bikerider.reference import extended as ref_extended
from bikerider.reference import paths as refpaths
from bikerider.reference import rider as ref_rider
from bikerider.reference import whipple as ref_whipple
from bikerider.rider import Rider
from bikerider.simulate import simulate

pytestmark = core_only


def reference_plant(plant, speed: float) -> tuple[np.ndarray, np.ndarray]:
    rear, torso = plant.rear_frame.as_dict(), plant.torso.as_dict()
    if plant.name == "extended":
        return ref_extended.state_space(rear, torso, speed)
    tyres = {w: getattr(plant.tyres, w).as_dict() for w in ("rear", "front")}
    return ref_detailed.state_space(rear, torso, tyres, speed)


def reference_run(plant, rider: Rider, speed: float, duration: float, dt: float) -> dict:
    internal = rider.internal_model
    p = internal.parameters.as_dict()
    a_m, b_m = ref_whipple.state_space(p, speed)
    yaw_m, lateral_m = kinematic_rows(internal, speed)
    props = rider.properties()
    steer = internal.input_names.index("steer_torque")
    design = ref_rider.design(
        a_m, b_m, yaw_m, lateral_m, internal.state_names, [steer], speed, props, p
    )
    a, b = reference_plant(plant, speed)
    yaw, lateral = kinematic_rows(plant, speed)
    segments = refpaths.curve_entry_segments(20.0, 10.0, 15.0, "left", speed * 16.0)
    return ref_rider.simulate(
        a,
        b,
        plant.state_names,
        plant.input_names,
        yaw,
        lateral,
        design,
        internal.state_names,
        props,
        segments,
        speed,
        duration,
        dt,
        "rk4",
    )


def make_plant(kind: str, sets: tuple) -> ExtendedModel | DetailedModel:
    rear, torso, tyres = sets
    return ExtendedModel(rear, torso) if kind == "extended" else DetailedModel(rear, torso, tyres)


@pytest.mark.parametrize("kind", ["extended", "detailed"])
@settings(max_examples=20)
@given(
    sets=rider_sets(),
    speed=st.floats(2.5, 8.0),
    delay=st.sampled_from([0.0, 0.05, 0.1]),
    omega=st.floats(15.0, 50.0),
)
def test_closed_loop_equals_the_reference_loop(kind, sets, speed, delay, omega):
    plant = make_plant(kind, sets)
    rider = Rider(
        internal_model=plant.merged(), perception_delay=delay, neuromuscular_frequency=omega
    )
    duration, dt = 1.5, 0.002
    want = reference_run(plant, rider, speed, duration, dt)
    got = simulate(plant, rider, paths.curve_entry(speed=speed), duration=duration, dt=dt)
    n = min(len(got.time), len(want["time"]))
    assert n == len(want["time"]) == len(got.time), "one loop fell where the other did not"
    scale = max(1.0, np.abs(want["states"]).max())
    # The two differ only by the matrix exponential and the Riccati solver
    # (relative 1e-13 or so) and round-off through 750 RK4 steps: measured at
    # most 3.4e-12 (detailed) and 4e-14 (extended) over these draws.
    for name, ours in closed_loop_arrays(got).items():
        np.testing.assert_allclose(ours, want[name], rtol=0, atol=1e-10 * scale, err_msg=name)


def linear_steady_turn(a: np.ndarray, b: np.ndarray, yaw: np.ndarray, yaw_rate: float):
    """The plant's exact steady turn at ``yaw_rate``: A x + b T = 0 with the
    yaw-rate row fixed, solved for the state x and the steer torque T (no other
    input)."""
    n = a.shape[0]
    lhs = np.zeros((n + 1, n + 1))
    lhs[:n, :n] = a
    lhs[:n, n] = b
    lhs[n, :n] = yaw
    rhs = np.zeros(n + 1)
    rhs[n] = yaw_rate
    y = np.linalg.solve(lhs, rhs)
    return y[:n], y[n]


#: Speed range [m/s] and spread of the parameters about the benchmark per plant.
STEADY = {
    "whipple": (4.0, 7.0, 0.15),
    # Above 6.5 m/s the torso's lean mode under the rider decays over a minute.
    "extended": (4.0, 6.5, 0.15),
    # The detailed plant only from 6 m/s and within 5 % of the benchmark: the
    # default rider, designed on the rigid-tyre Whipple model, leaves a growing
    # steer oscillation on it below (on the benchmark itself at 4 m/s, tripling
    # every 5 s; reported in issue 12's note) and on some bicycles 15 % off the
    # benchmark at 6 m/s, so there is no steady turn to compare.
    "detailed": (6.0, 8.0, 0.05),
}


@pytest.mark.parametrize("kind", ["whipple", "extended", "detailed"])
@settings(max_examples=20)
@given(
    data=st.data(),
    fraction=st.floats(0.0, 1.0),
    radius=st.floats(12.0, 40.0),
    direction=st.sampled_from(["left", "right"]),
)
def test_closed_loop_steady_turn_is_the_linear_steady_turn(kind, data, fraction, radius, direction):
    """After the curve entry the loop settles on the arc (60 s: the torso's lean
    mode under a rider who does not model it decays by about 300 times in 20 s
    at 6.5 m/s, so after 40 s up to 2.4e-6 of the angles was still moving); the
    plant's roll and steer are then its exact linear steady turn at the yaw rate
    it runs at, and that yaw rate is the one of the circle it runs on (the path's,
    offset by the steady lateral deviation)."""
    low, high, spread = STEADY[kind]
    sets = data.draw(near_benchmark_sets(spread), label="sets")
    speed = low + fraction * (high - low)
    if kind == "whipple":
        plant = WhippleModel(ref_extended.merge_torso(sets[0], sets[1]))
        internal = plant
    else:
        plant = make_plant(kind, sets)
        internal = plant.merged()
    manoeuvre = paths.curve_entry(speed=speed, radius=radius, direction=direction, arc_time=60.0)
    run = simulate(plant, Rider(internal_model=internal), manoeuvre)
    assert run.metrics.status == "completed"
    names = plant.state_names
    roll, steer = names.index("roll"), names.index("steer")
    last = run.time > run.time[-1] - 2.0
    # Settled: over the last 2 s each angle holds still to 1e-6 of its value
    # (the torso's lean mode decays slowest).
    angles = run.states[last][:, [roll, steer]]
    settled = np.ptp(angles, axis=0) / np.abs(angles[-1])
    assert settled.max() < 1e-6, settled
    x = run.states[-1]
    yaw, lateral = kinematic_rows(plant, speed)
    yaw_rate = yaw @ x
    # The circle the rear contact runs on: radius R + e_y to the turn's outside
    # (e_y positive to the right of the path), speed sqrt(v^2 + u^2).
    turn = 1.0 if direction == "left" else -1.0
    on_circle = radius + turn * run.lateral_deviation[-1]
    ground_speed = math.hypot(speed, lateral @ x)
    assert yaw_rate == pytest.approx(-turn * ground_speed / on_circle, rel=1e-5)
    a, b = plant.state_space(speed)
    want, torque = linear_steady_turn(
        a, b[:, plant.input_names.index("steer_torque")], yaw, yaw_rate
    )
    # 1e-6: what may be left of the slowest closed-loop transient after 60 s on
    # the arc (measured at most 2e-9 over these draws). Against the path's own
    # v/R instead of the yaw rate run at, the steady lateral deviation (up to
    # 0.08 m on the detailed plant) alone would make 6e-3.
    assert x[roll] == pytest.approx(want[roll], rel=1e-6)
    assert x[steer] == pytest.approx(want[steer], rel=1e-6)
    assert run.commanded_torque[-1, 0] == pytest.approx(torque, rel=1e-3, abs=1e-6)


def _command_noise(rider_noise: dict, seed: int, samples: int) -> np.ndarray:
    """Commanded steer torque at the rider's samples, noisy minus noiseless, for
    a rider without prediction or neuromuscular model riding the benchmark
    straight ahead (the noiseless run stays exactly upright)."""
    plant = WhippleModel()
    base = {
        "internal_model": plant,
        "perception_delay": 0.5,
        "prediction": False,
        "neuromuscular_model": False,
        "sample_time": 0.01,
        "seed": seed,
    }
    duration = samples * 0.01
    runs = [
        simulate(plant, Rider(**base, **noise), paths.curve_entry(speed=4.0), duration=duration)
        for noise in (rider_noise, {})
    ]
    every = int(round(0.01 / 0.001))
    noisy, clean = (r.commanded_torque[::every, 0] for r in runs)
    return noisy - clean


def _assert_white(samples: np.ndarray, sigma: float) -> None:
    """Sample mean, variance and lag-1 correlation of n independent N(0, sigma^2)
    draws within their two-sided 1e-6 bounds (a failure is a real defect, not
    chance, at one test run in a million)."""
    from scipy import stats

    n = samples.size
    z = stats.norm.ppf(1 - 0.5e-6)
    assert abs(samples.mean()) < z * sigma / math.sqrt(n), samples.mean()
    ratio = np.sum(samples**2) / sigma**2  # chi-square with n degrees of freedom
    assert stats.chi2.ppf(0.5e-6, n) < ratio < stats.chi2.ppf(1 - 0.5e-6, n), ratio / n
    lag1 = np.sum(samples[1:] * samples[:-1]) / sigma**2
    assert abs(lag1) < z * math.sqrt(n - 1), lag1 / (n - 1)


def test_motor_noise_is_white_with_its_standard_deviation():
    """Motor noise is added to the command: until the plant's response to the
    first noisy command comes back through the 0.5 s delay (samples 0..50), the
    command's difference from the noiseless run is the noise itself."""
    sigma = 0.7
    delay_samples = 50
    draws = [
        _command_noise({"motor_noise": sigma}, seed, 2 * delay_samples)[: delay_samples + 1]
        for seed in range(40)
    ]
    _assert_white(np.concatenate(draws), sigma)


def test_sensory_noise_reaches_the_command_through_the_feedback_gain():
    """Sensory noise (one deviate per sensed signal) enters the delay line: the
    command N = tau / Ts samples later is -K nu (no prediction), until the plant's
    response to that command comes back N + 1 samples after it. So samples N..2N
    of the difference are independent normal draws with standard deviation
    sigma |K|."""
    sigma = 0.01
    delay_samples = 50
    plant = WhippleModel()
    rider = Rider(
        internal_model=plant,
        perception_delay=0.5,
        prediction=False,
        neuromuscular_model=False,
        sample_time=0.01,
    )
    gain = rider.design(4.0).K
    spread = sigma * float(np.linalg.norm(gain))
    draws = []
    for seed in range(40):
        d = _command_noise({"sensory_noise": sigma}, seed, 2 * delay_samples + 5)
        # Nothing reaches the command before the delay has passed.
        np.testing.assert_array_equal(d[:delay_samples], 0.0)
        draws.append(d[delay_samples : 2 * delay_samples + 1])
    _assert_white(np.concatenate(draws), spread)
