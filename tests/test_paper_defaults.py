"""The paper's setting is the default: the detailed plant (torso, slipping tyres)
ridden by a rider who plans on its Whipple reduction, so that the rider's human
properties (delay above all) matter in the default runs and the default study.

With an exact internal model, prediction and no noise, the rider's prediction
reproduces the current state exactly and cancels any delay: such runs say so.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

import bikerider
from bikerider import montecarlo, paths
from bikerider.rider import Rider
from bikerider.simulate import default_plant, simulate, simulate_metrics, tolerable_delay


def test_the_default_plant_is_the_detailed_model_of_the_benchmark():
    plant = default_plant()
    assert isinstance(plant, bikerider.DetailedModel)
    run = simulate()
    assert run.state_names == plant.state_names
    assert run.internal_model.name == "whipple"
    assert run.internal_model_source == "plant"
    assert not run.exact_internal_model
    assert not run.prediction_cancels_delay


def test_a_whipple_plant_ridden_on_its_own_model_says_prediction_cancels_the_delay():
    whipple = bikerider.WhippleModel()
    run = simulate(whipple, Rider(), paths.curve_entry(speed=4.0), integrator="exact", dt=0.01)
    assert run.exact_internal_model and run.prediction_cancels_delay
    # ... and it does, up to the rider's sample-and-hold of the path curvature in
    # its prediction: with 0.9 s of delay the balance is that of no delay to 1 %,
    # where the paper's setting falls.
    manoeuvre = paths.curve_entry(speed=4.0)
    for delay in (0.4, 0.9):
        late = simulate_metrics(
            whipple, Rider(perception_delay=delay), manoeuvre, integrator="exact", dt=0.01
        )
        assert late.status == "completed"
        assert late.peak_roll == pytest.approx(run.metrics.peak_roll, rel=0.01)
        assert late.steady_roll == pytest.approx(run.metrics.steady_roll, rel=1e-3)
    assert simulate_metrics(
        None, Rider(perception_delay=0.9), manoeuvre, integrator="exact", dt=0.01
    ).fell
    for rider in (Rider(prediction=False), Rider(motor_noise=0.1), Rider(sensory_noise=1e-3)):
        other = simulate(whipple, rider, paths.curve_entry(speed=4.0), integrator="exact", dt=0.01)
        assert other.exact_internal_model and not other.prediction_cancels_delay
    heavier = bikerider.WhippleModel(bikerider.WhippleParameters.benchmark().replace(mB=95.0))
    other = simulate(
        whipple,
        Rider(internal_model=heavier),
        paths.curve_entry(speed=4.0),
        dt=0.01,
        integrator="exact",
    )
    assert not other.exact_internal_model
    # A rider who brings an exact copy of the plant is an exact internal model too.
    copy = simulate(
        whipple,
        Rider(internal_model=bikerider.WhippleModel()),
        paths.curve_entry(speed=4.0),
        dt=0.01,
        integrator="exact",
    )
    assert copy.exact_internal_model


def test_tolerable_delay_on_the_default_plant_is_finite_at_low_speed_and_flagged_beyond():
    with_prediction = tolerable_delay((2.0, 4.0, 7.0))
    # Finite, human-range delays at 2 and 4 m/s; at 7 m/s, well above the weave
    # speed, the rider copes with every delay searched: beyond the search (inf).
    assert 0.1 < with_prediction[0] < with_prediction[1] < 1.0
    assert math.isinf(with_prediction[2])
    without = tolerable_delay((2.0, 4.0), prediction=False)
    assert np.all(without < with_prediction[:2])
    assert np.all(without > 0.0)


def test_tolerable_delay_on_an_exact_internal_model_is_beyond_any_search():
    # The trap the defaults used to set: prediction on an exact copy cancels delay.
    assert math.isinf(tolerable_delay((4.0,), plant=bikerider.WhippleModel(), max_delay=0.5)[0])


@pytest.mark.parametrize("max_delay", [0.0, -1.0, math.nan, math.inf])
def test_tolerable_delay_refuses_a_search_it_cannot_make(max_delay):
    with pytest.raises(ValueError, match="max_delay"):
        tolerable_delay((4.0,), max_delay=max_delay)


def test_the_default_study_rides_the_paper_setting_with_an_imperfect_internal_model():
    study = montecarlo.default_study()
    assert study["plant"] == "detailed"
    assert study["internal_model"] == "fixed"
    assert len(study["speed"]) >= 2 and min(study["speed"]) >= 2.0


def test_the_default_study_falls_sometimes_and_more_often_with_more_delay():
    result = montecarlo.run(montecarlo.default_study(), n=2000, rng=11)
    overall = result.fell_fraction()
    # Strictly between 0 and 1, with the interval to show it.
    assert overall["low"] > 0.0 and overall["high"] < 1.0
    delay = result.table["rider.perception_delay"]
    fell = result.table["status"] != "completed"
    edges = [0.05, 0.2, 0.35, 0.5 + 1e-9]
    intervals = []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        inside = (delay >= lo) & (delay < hi)
        intervals.append(montecarlo.wilson_interval(int(fell[inside].sum()), int(inside.sum())))
    # Each band's interval lies wholly above the one of shorter delays.
    for shorter, longer in zip(intervals[:-1], intervals[1:], strict=True):
        assert longer[1] > shorter[2], (shorter, longer)


def test_a_study_that_names_no_integrator_rides_exact_at_the_rider_sample_time():
    checked = montecarlo.check_study({})
    assert checked["integrator"] == "exact"
    assert checked["dt"] == pytest.approx(bikerider.rider.RIDER_DEFAULTS["sample_time"])
    rk4 = montecarlo.check_study({"simulation": {"integrator": "rk4"}})
    assert rk4["integrator"] == "rk4" and rk4["dt"] == pytest.approx(0.001)
    given = montecarlo.check_study({"simulation": {"dt": 0.005}})
    assert given["integrator"] == "exact" and given["dt"] == pytest.approx(0.005)


def test_a_study_without_a_plant_reads_its_bicycle_as_the_whole_bicycle_with_rider():
    # The benchmark given as parameters with the plant left to its default is the
    # default study's own nominal bicycle: the torso is split off it, not added.
    bench = bikerider.WhippleParameters.benchmark().as_dict()
    base = {"manoeuvre": "curve_entry", "speed": 4.0}
    given = montecarlo.run({**base, "parameters": {"bicycle": bench}}, n=2, rng=3)
    nominal = montecarlo.run(base, n=2, rng=3)
    for name in ("max_lateral_deviation", "peak_roll"):
        np.testing.assert_array_equal(given.table[name], nominal.table[name])


@pytest.mark.parametrize(("plant", "exact"), [(None, False), ("whipple", True)])
def test_the_cli_summary_names_plant_and_internal_model(plant, exact):
    args = [
        sys.executable,
        "-m",
        "bikerider",
        "simulate",
        "curve-entry",
        "--integrator",
        "exact",
        "--dt",
        "0.01",
    ]
    if plant:
        args += ["--plant", plant]
    text = subprocess.run(args, capture_output=True, text=True, check=True).stdout
    if plant is None:
        assert "plant: detailed (torso, slipping tyres)" in text
        assert "rider's internal model: its Whipple reduction" in text
        assert "cancels the delay" not in text
    else:
        assert "exact copy" in text and "cancels the delay" in text
    data = json.loads(
        subprocess.run(args + ["--json"], capture_output=True, text=True, check=True).stdout
    )
    assert data["plant"] == (plant or "detailed")
    assert data["internal_model"]["exact_copy_of_plant"] is exact
    assert data["internal_model"]["prediction_cancels_delay"] is exact


@pytest.mark.parametrize("plant", [bikerider.WhippleModel(), bikerider.DetailedModel()])
@pytest.mark.parametrize("speed", [3.0, 5.0, 7.0])
def test_exact_at_the_rider_sample_time_is_as_accurate_as_rk4(plant, speed):
    # Why a study rides `exact` at 10 ms by default: every metric within 2.5e-4
    # of an RK4 run at 0.5 ms (measured: at most 1.9e-4, the RMS deviation, which
    # exact at 10 ms samples twenty times less often; docs/delay.rst).
    manoeuvre = paths.curve_entry(speed=speed)
    fine = simulate_metrics(plant, Rider(), manoeuvre, dt=0.0005, integrator="rk4").as_dict()
    exact = simulate_metrics(plant, Rider(), manoeuvre, dt=0.01, integrator="exact").as_dict()
    for name, value in fine.items():
        if isinstance(value, float) and value != 0.0:
            assert exact[name] == pytest.approx(value, rel=2.5e-4), name
        else:
            assert exact[name] == value, name
