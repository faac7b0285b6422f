"""Runs that leave the path or the linear range say so (issue 17, items 3 and 4):
the ``lost_path`` status with its path limit, and the small-angle flag with
its bound, in the metrics, the Monte Carlo table and the CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from test_cli import run

from bikerider import DetailedModel, WhippleModel, montecarlo, paths
from bikerider.reference import steady as ref_steady
from bikerider.rider import Rider
from bikerider.simulate import PATH_LIMIT, SMALL_ANGLE_LIMIT, simulate, simulate_metrics


def test_the_small_angle_limit_is_the_linear_range_of_the_steady_turns():
    # Issue 18: the bound is where the linear steady turns leave the nonlinear
    # bicycle's by 2 % (tests/test_steady_turn.py recomputes it in the core), no
    # longer where x / sin x is 2 % off (19.71 deg), which no steady turn showed.
    assert math.degrees(SMALL_ANGLE_LIMIT) == pytest.approx(2.979, abs=1e-3)
    assert ref_steady.benchmark_small_angle_limit() == SMALL_ANGLE_LIMIT


def test_the_detailed_plant_at_10_m_s_leaves_the_linear_range_without_falling():
    # Issue 17: completed at 39.7 deg of roll, unflagged.
    m = simulate_metrics(DetailedModel(), Rider(), paths.curve_entry(speed=10.0))
    assert m.status == "completed" and not m.fell
    assert math.degrees(m.peak_roll) == pytest.approx(39.7, abs=0.1)
    assert m.within_linear_range is False
    # The paper's 15 m curve at 4 m/s leaves it too (6.2 deg of roll: the linear
    # steady steer torque is 8 % off there); a 200 m curve stays within.
    paper = simulate_metrics(DetailedModel(), Rider(), paths.curve_entry(speed=4.0))
    assert paper.within_linear_range is False and paper.status == "completed"
    nominal = simulate_metrics(DetailedModel(), Rider(), paths.curve_entry(speed=4.0, radius=200.0))
    assert nominal.within_linear_range is True
    assert 0.0 < nominal.peak_steer < SMALL_ANGLE_LIMIT and nominal.peak_roll < SMALL_ANGLE_LIMIT


def test_the_flag_reads_the_peak_roll_and_steer_of_the_histories():
    r = simulate(WhippleModel(), Rider(), paths.curve_entry(speed=8.0))
    m = r.metrics
    assert m.peak_steer == np.max(np.abs(r.state("steer")))
    assert m.peak_roll == np.max(np.abs(r.state("roll")))
    assert m.within_linear_range == bool(max(m.peak_roll, m.peak_steer) <= SMALL_ANGLE_LIMIT)


def test_a_run_that_leaves_the_path_ends_with_its_own_status():
    # Issue 17: "completed" with 9,989 m of lateral deviation at 1000 m/s.
    r = simulate(WhippleModel(), Rider(), paths.curve_entry(speed=1e3), record_every=10)
    m = r.metrics
    assert m.status == "lost_path" and m.fell
    assert m.fall_time == pytest.approx(r.time[-1])
    # The recorded last step is the first beyond the limit.
    assert abs(r.lateral_deviation[-1]) > PATH_LIMIT
    assert np.all(np.abs(r.lateral_deviation[:-1]) <= PATH_LIMIT)
    assert m.steady_roll is None
    # The limit is a setting; infinite turns it off (the old behaviour).
    off = simulate_metrics(
        WhippleModel(), Rider(), paths.curve_entry(speed=1e3), path_limit=math.inf
    )
    assert off.status == "completed" and off.max_lateral_deviation > 1e3


def test_a_tight_path_limit_is_the_callers_choice():
    m = simulate_metrics(WhippleModel(), Rider(), paths.curve_entry(speed=4.0), path_limit=0.002)
    assert m.status == "lost_path"
    assert simulate_metrics(WhippleModel(), Rider(), paths.curve_entry(speed=4.0)).status == (
        "completed"
    )


@pytest.mark.parametrize("limit", [0.0, -1.0, math.nan])
def test_bad_path_limits_are_refused_by_name(limit):
    with pytest.raises(ValueError, match="path_limit"):
        simulate_metrics(WhippleModel(), Rider(), paths.curve_entry(), path_limit=limit)


def test_cli_shows_the_lost_path_and_the_linear_range():
    # The run rode the Whipple plant (then the default); the default
    # plant's tyre modes at 1 km/h need exact (RK4 at 1 ms is refused by name).
    for plant in (["--plant", "whipple"], ["--integrator", "exact", "--dt", "0.01"]):
        result = run("simulate", "curve-entry", "--speed", "1e3", "--json", *plant)
        assert result.returncode == 0, result.stderr
        out = json.loads(result.stdout)
        assert out["status"] == "lost_path" and out["fell"] is True
        assert out["max_lateral_deviation"] < 2 * PATH_LIMIT
        text = run("simulate", "curve-entry", "--speed", "1e3", *plant).stdout
        assert "lost_path" in text and "beyond 5 m" in text
    refused = run("simulate", "curve-entry", "--speed", "1e3")
    assert refused.returncode == 2 and "RK4's stability limit" in refused.stderr
    detailed = run("simulate", "curve-entry", "--plant", "detailed", "--speed", "10")
    assert "linear range:           LEFT" in detailed.stdout, detailed.stdout
    data = json.loads(
        run("simulate", "curve-entry", "--plant", "detailed", "--speed", "10", "--json").stdout
    )
    assert data["within_linear_range"] is False and data["status"] == "completed"


def test_monte_carlo_counts_lost_paths_as_failures_and_flags_the_linear_range():
    study = {
        "manoeuvre": {"kind": "curve_entry"},
        "speed": [4.0, 900.0],
        "simulation": {"dt": 0.01, "integrator": "exact"},
    }
    result = montecarlo.run(study, n=4, rng=1, progress=False)
    table = result.table
    fast = table["speed"] == 900.0
    assert (table["status"][fast] == "lost_path").all(), table["status"]
    assert (table["status"][~fast] == "completed").all(), table["status"]
    assert table["fell"][fast].all() and not table["fell"][~fast].any()
    assert result.fell_fraction()["estimate"] == 0.5
    summary = result.summary()
    assert summary["statuses"]["lost_path"] == 2
    assert set(np.unique(table["within_linear_range"])) <= {0.0, 1.0}
    beyond = int(np.sum(table["within_linear_range"] == 0.0))
    assert summary["outside_linear_range"] == beyond
    assert "lost_path" in montecarlo.STATUSES
    assert {"peak_steer", "within_linear_range"} <= set(montecarlo.METRICS)


def test_monte_carlo_path_limit_is_a_study_setting():
    study = {"manoeuvre": {"kind": "curve_entry"}, "simulation": {"path_limit": 0.002}}
    result = montecarlo.run(study, n=2, rng=1, progress=False)
    assert (result.table["status"] == "lost_path").all()
    for bad in (0.0, -1.0):
        with pytest.raises(ValueError, match="simulation.path_limit"):
            montecarlo.run({"simulation": {"path_limit": bad}}, n=1, progress=False)
