"""Monte Carlo studies with the crossover rider of Hess, Moore & Hubbard (2012):
a sample equals the single run of :func:`bikerider.simulate.simulate` with the
drawn properties; the study file's strictness (unknown keys and the other
rider's properties refused by name); the default rider stays the paper's."""

from __future__ import annotations

import math

import pytest

from bikerider import montecarlo, paths
from bikerider.crossover import CrossoverRider
from bikerider.models import DetailedModel, WhippleModel
from bikerider.simulate import simulate_metrics

#: HumanControl's gains for the benchmark bicycle at 5 m/s.
GAINS = {
    "delta": 46.5457,
    "roll_rate": -0.0522,
    "roll": 12.6611,
    "heading": 0.1849,
    "lateral": 0.0959,
}


def crossover_study(plant: str = "whipple", **rider) -> dict:
    return {
        "manoeuvre": "lane_change",
        "plant": plant,
        "speed": 5.0,
        "rider": {"model": "crossover", "gains": dict(GAINS), **rider},
    }


METRICS = (
    "max_lateral_deviation",
    "rms_lateral_deviation",
    "peak_steer_torque",
    "peak_roll",
    "peak_steer",
    "counter_steer_torque",
)


@pytest.mark.parametrize("plant", ["whipple", "detailed"])
def test_a_sample_equals_the_single_run(plant):
    study = crossover_study(
        plant,
        preview_time={"uniform": [1.5, 3.0]},
        neuromuscular_frequency={"uniform": [20.0, 40.0]},
        path_filter_frequency={"uniform": [2.0, 3.0]},
    )
    info = montecarlo.check_study(study)
    assert info["rider_model"] == "crossover"
    assert info["dt"] == 0.001 and info["integrator"] == "exact"
    result = montecarlo.run(study, n=3, rng=5, progress=False)
    table = result.table
    model = {"whipple": WhippleModel, "detailed": DetailedModel}[plant]()
    for i in range(3):
        assert table["status"][i] == "completed", result.invalid_reasons
        rider = CrossoverRider(
            gains=GAINS,
            preview_time=float(table["rider.preview_time"][i]),
            neuromuscular_frequency=float(table["rider.neuromuscular_frequency"][i]),
            path_filter_frequency=float(table["rider.path_filter_frequency"][i]),
        )
        single = simulate_metrics(
            model, rider, paths.lane_change(speed=5.0), dt=0.001, integrator="exact"
        )
        for name in METRICS:
            assert table[name][i] == getattr(single, name), name


def test_the_default_rider_stays_the_papers():
    assert montecarlo.check_study({"manoeuvre": "lane_change"})["rider_model"] == "lq_preview"
    assert montecarlo.check_study({"rider": {"model": "lq_preview"}})["rider_model"] == (
        "lq_preview"
    )


@pytest.mark.parametrize(
    ("rider", "named"),
    [
        ({"perception_delay": 0.1}, "'perception_delay'"),
        ({"sample_time": 0.01}, "'sample_time'"),
        ({"crossover_pitch": 1.0}, "crossover_pitch"),
        ({"input": "lean"}, "'lean'"),
        ({"model": "pid"}, "'pid'"),
        ({"neuromuscular_damping": -0.5}, "damping"),
        ({"gains": {"delta": 1.0}}, "rider.gains"),
    ],
)
def test_a_crossover_study_refuses_by_name(rider, named):
    with pytest.raises(ValueError, match=named):
        montecarlo.check_study(crossover_study(**rider))


def test_a_crossover_property_under_the_papers_rider_is_refused_by_name():
    with pytest.raises(ValueError, match="'crossover_roll'.*crossover"):
        montecarlo.check_study({"rider": {"crossover_roll": 2.0}})
    with pytest.raises(ValueError, match="internal_model"):
        montecarlo.check_study({**crossover_study(), "internal_model": "fixed"})


def test_the_crossover_frequencies_are_drawn_one_by_one():
    study = crossover_study(
        crossover_roll={"uniform": [1.5, 2.5]},
        crossover_heading=[0.8, 1.2],
        crossover_lateral={"uniform": [0.4, 0.6]},
        neuromuscular_damping={"uniform": [0.6, 0.8]},
    )
    info = montecarlo.check_study(study)
    for name in ("crossover_roll", "crossover_heading", "crossover_lateral"):
        assert f"rider.{name}" in info["columns"]
        assert montecarlo.column_unit(f"rider.{name}") == "rad/s"
    assert info["grid"] == [("rider.crossover_heading", [0.8, 1.2])]
    # With the gains given the crossovers change nothing but the table; every
    # sample still completes.
    result = montecarlo.run(study, n=2, rng=1, progress=False)
    assert list(result.table["status"]) == ["completed", "completed"]
    assert not math.isnan(result.table["max_lateral_deviation"][0])


def test_designed_gains_are_those_of_the_single_run():
    # Without given gains each sample's are designed at its speed on its plant:
    # the metrics equal the single run's with the designed rider.
    study = {
        "manoeuvre": "lane_change",
        "plant": "whipple",
        "speed": [4.0, 6.0],
        "rider": {"model": "crossover"},
    }
    result = montecarlo.run(study, n=2, rng=2, progress=False)
    for i, speed in enumerate((4.0, 6.0)):
        assert result.table["speed"][i] == speed
        single = simulate_metrics(
            WhippleModel(),
            CrossoverRider(),
            paths.lane_change(speed=speed),
            dt=0.001,
            integrator="exact",
        )
        for name in METRICS:
            assert result.table[name][i] == getattr(single, name), name
