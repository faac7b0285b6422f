"""The crossover rider's frame (``CrossoverRider(frame=...)``): the path's frame
at the front contact (``"path"``, the default) against HumanControl's ground
frame, the path's starting pose (``"start"``; Hess, Moore & Hubbard 2012).

The Rust loop equals the NumPy reference in both frames in
``tests/test_crossover_loop.py``; here what the frames do (docs/crossover_loop.rst,
"HumanControl's ground frame")."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from bikerider import WhippleModel, montecarlo, paths
from bikerider.crossover import CrossoverRider
from bikerider.paths import Path, Straight
from bikerider.simulate import simulate, simulate_metrics

#: HumanControl's gains for the benchmark bicycle at 5 m/s
#: (gains/BenchmarkSteerGains.txt).
BENCHMARK_5 = {
    "delta": 46.5457,
    "roll_rate": -0.0522,
    "roll": 12.6611,
    "heading": 0.1849,
    "lateral": 0.0959,
}


def test_a_straight_run_from_a_lean_is_the_same_in_both_frames():
    # On a straight line the path's frame at any point is the start frame:
    # the same loop, whatever the line's direction.
    for start in [(0.0, 0.0, 0.0), (3.0, -2.0, 0.7), (-1.0, 4.0, -2.5)]:
        path = Path.from_segments([Straight(5.0 * 15.0)], start=start)
        runs = [
            simulate(
                WhippleModel(),
                CrossoverRider(gains=BENCHMARK_5, frame=frame),
                path,
                speed=5.0,
                duration=10.0,
                initial_state=[0.03, 0.0, 0.0, 0.0],
            )
            for frame in ("path", "start")
        ]
        a, b = runs
        assert a.metrics.status == "completed"
        assert np.abs(a.roll_command).max() > 1e-3
        for name in ("states", "applied_torque", "roll_command", "x", "y", "heading"):
            ours, theirs = np.asarray(getattr(a, name)), np.asarray(getattr(b, name))
            scale = max(1.0, float(np.abs(ours).max()))
            np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12 * scale, err_msg=name)


@pytest.mark.parametrize("speed, slope", [(5.0, 0.05), (5.0, 0.02), (7.0, 0.03)])
def test_on_a_long_ramp_the_start_frame_leaves_humancontrols_offset(speed, slope):
    # A lane change whose ramp runs 60 s (60 v metres) at slope a. Riding the ramp
    # steadily (roll, steer and φ_c zero, heading ψ = atan a) the heading loop
    # needs ψ_c = ψ, so y_c − y_Q = ψ / kY. In the start frame y_c is the path's
    # lateral coordinate L = v τ_p ahead of Q along X, a L above the path at Q,
    # lagged by the path filter: a ramp in time (rate a v cos ψ) comes out of
    # ω_f²/(s² + 2 ζ_f ω_f s + ω_f²) late by 2 ζ_f/ω_f, and by h/2 more because
    # the previewed point is sampled and held over each plant step h. Across
    # the path the front contact lies
    #   cos ψ (a (L − v cos ψ (2 ζ_f/ω_f + h/2)) − ψ/kY)
    # to its right; a (L − 1/kY) to first order without the filter's lag
    # (which at 5 m/s, 4.17 m, outweighs L − 1/kY = 3.32 m: the offset is to
    # the left). The path frame holds the line: p = 0 on a straight, e_Q → 0.
    # The transient has decayed by L + 10 m before the ramp's end (the last 0.5 s
    # change the offset by < 1e-9 m); what the formula leaves out is the
    # sawtooth of the held sample through the filter, O(a v h² ω_f) ~ 1e-9 m
    # at most: bound 1e-9 m (measured 4.2e-12, 3.2e-12 and 6.9e-13 m; the
    # first-order formula a (L − 1/kY) says +0.166, +0.066 and +0.136 m).
    ramp = 60.0 * speed
    width = slope * ramp
    manoeuvre = paths.double_lane_change(
        speed=speed,
        width=width,
        slope=slope,
        start=35.0,
        lane_length=2.0 * width / slope + 40.0,
        length=35.0 + 2.0 * width / slope + 160.0,
    )
    dt = 0.001
    # HumanControl's gains at 5 m/s, the gains designed at the speed elsewhere.
    gains = BENCHMARK_5 if speed == 5.0 else CrossoverRider().design(WhippleModel(), speed)
    rider = CrossoverRider(gains=gains)
    k_lateral = rider.design(WhippleModel(), speed).lateral
    L = speed * rider.preview()
    psi = math.atan(slope)
    lag = 2.0 * rider.path_filter_damping / rider.path_filter_frequency + dt / 2.0
    offset = math.cos(psi) * (slope * (L - speed * math.cos(psi) * lag) - psi / k_lateral)
    for frame, want in [("start", offset), ("path", 0.0)]:
        r = simulate(WhippleModel(), CrossoverRider(gains=gains, frame=frame), manoeuvre, dt=dt)
        assert r.metrics.status == "completed"
        x = np.asarray(r.x)
        # Before the previewed point reaches the blend at the ramp's end.
        end = 35.0 + ramp - L - 10.0
        i = int(np.searchsorted(x, end))
        before = int(np.searchsorted(x, end - 0.5 * speed))
        front = np.asarray(r.front_lateral_deviation)
        rear = np.asarray(r.lateral_deviation)
        assert abs(front[i] - front[before]) < 1e-9, frame
        assert abs(front[i] - want) < 1e-9, (frame, front[i], want)
        # Steady on a straight: the rear contact on the same parallel.
        assert abs(rear[i] - want) < 1e-9, (frame, rear[i], want)
        assert abs(r.heading[i] - psi) < 1e-9


#: The largest deviation of the rear contact [m] on HumanControl's double lane
#: change (2 m at slope 0.2), designed gains, benchmark Whipple plant, 1 ms:
#: measured path frame 0.551, 0.926, 1.117; start frame 0.190, 0.281, 0.448
#: (docs/crossover_loop.rst).
DOUBLE_LANE_CHANGE = {3.0: (0.551, 0.190), 5.0: (0.926, 0.281), 7.0: (1.117, 0.448)}


@pytest.mark.parametrize("speed", sorted(DOUBLE_LANE_CHANGE))
def test_the_start_frame_rides_humancontrols_double_lane_change(speed):
    # HumanControl's own manoeuvre in its own frame: completed, and far closer
    # than in the path frame, whose frame turns with the ramps (φ_c gains
    # kψ α (1 − kY L) per radian α of the frame's rotation).
    manoeuvre = paths.double_lane_change(speed=speed)
    got = {}
    for frame in ("path", "start"):
        m = simulate_metrics(WhippleModel(), CrossoverRider(frame=frame), manoeuvre)
        assert m.status == "completed", (frame, m)
        got[frame] = m.max_lateral_deviation
    path_dev, start_dev = DOUBLE_LANE_CHANGE[speed]
    assert abs(got["path"] - path_dev) < 5e-4
    assert abs(got["start"] - start_dev) < 5e-4
    assert got["start"] < 0.5 * got["path"]


def test_a_path_that_turns_back_is_refused_in_the_start_frame():
    # The curve entry turns 90° from its start heading at
    # 20 + 10 + 15 (π/2 − 1/3) m (a 10 m clothoid into the 15 m arc turns by
    # 1/3 rad), within the run: the start frame's longitudinal coordinate
    # would turn back. The path frame rides it.
    manoeuvre = paths.curve_entry(speed=5.0)
    at = 20.0 + 10.0 + 15.0 * (math.pi / 2.0 - 1.0 / 3.0)
    with pytest.raises(ValueError, match=r"frame = 'start'.*s = " + f"{at:.3f}"):
        simulate(WhippleModel(), CrossoverRider(frame="start"), manoeuvre)
    assert simulate_metrics(WhippleModel(), CrossoverRider(), manoeuvre).status == "completed"
    with pytest.raises(ValueError, match="frame = 'ground'"):
        CrossoverRider(frame="ground")
    with pytest.raises(ValueError, match="frame"):
        CrossoverRider(frame=1)  # type: ignore[arg-type]


def cli(capsys, *args: str) -> tuple[int, str, str]:
    from bikerider.cli import main

    status = main(list(args))
    out = capsys.readouterr()
    return status, out.out, out.err


def test_the_command_line_and_a_study_name_the_frame(capsys):
    args = ("simulate", "lane-change", "--plant", "whipple", "--speed", "5", "--rider", "crossover")
    status, out, _ = cli(capsys, *args, "--crossover-frame", "start", "--json")
    assert status == 0
    single = simulate_metrics(
        WhippleModel(), CrossoverRider(frame="start"), paths.lane_change(speed=5.0)
    )
    path = simulate_metrics(WhippleModel(), CrossoverRider(), paths.lane_change(speed=5.0))
    assert json.loads(out)["max_lateral_deviation"] == single.max_lateral_deviation
    assert single.max_lateral_deviation != path.max_lateral_deviation
    status, _, err = cli(capsys, "simulate", "lane-change", "--crossover-frame", "start")
    assert status != 0 and "--crossover-frame" in err
    study = {
        "manoeuvre": "lane_change",
        "plant": "whipple",
        "speed": 5.0,
        "rider": {"model": "crossover", "frame": "start"},
    }
    table = montecarlo.run(study, n=1, rng=1, progress=False).table
    single = simulate_metrics(
        WhippleModel(),
        CrossoverRider(frame="start"),
        paths.lane_change(speed=5.0),
        dt=0.001,
        integrator="exact",
    )
    assert table["max_lateral_deviation"][0] == single.max_lateral_deviation
    with pytest.raises(ValueError, match="frame"):
        montecarlo.check_study({**study, "rider": {"model": "crossover", "frame": "lane"}})
    with pytest.raises(ValueError, match="frame"):
        montecarlo.check_study({**study, "rider": {"frame": "start"}})
