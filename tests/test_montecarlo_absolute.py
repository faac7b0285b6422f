"""Bicycle, torso and tyre parameters drawn in their own units ({absolute: ...})
besides relative perturbations: each sample rides exactly the bicycle its row
names."""

from __future__ import annotations

import numpy as np
import pytest

import bikerider
from bikerider import montecarlo, paths
from bikerider.rider import Rider
from bikerider.simulate import simulate_metrics

SHORT = {"kind": "curve_entry", "straight": 5.0, "clothoid": 5.0, "arc_time": 2.0}


def test_trail_drawn_in_metres_is_the_trail_each_sample_rides():
    study = {
        "plant": "whipple",
        "manoeuvre": SHORT,
        "speed": 5.0,
        "bicycle": {"c": {"absolute": {"uniform": [0.04, 0.12]}}, "w": {"uniform": [-0.05, 0.05]}},
        "internal_model": "follow",
    }
    checked = montecarlo.check_study(study)
    assert "bicycle.c" in checked["absolute"] and "bicycle.w" not in checked["absolute"]
    result = montecarlo.run(study, n=6, rng=4)
    assert result.absolute == ["bicycle.c"]
    assert montecarlo.column_unit("bicycle.c", absolute=True) == "m"
    assert montecarlo.column_unit("bicycle.w") == "relative"
    assert montecarlo.column_unit("tyres.front.relaxation_length", absolute=True) == "m"
    assert montecarlo.column_unit("torso.stiffness", absolute=True) == "N m/rad"
    c, w = result.table["bicycle.c"], result.table["bicycle.w"]
    assert np.all((c >= 0.04) & (c <= 0.12)) and np.ptp(c) > 0.01
    nominal = bikerider.WhippleParameters.benchmark()
    manoeuvre = paths.curve_entry(speed=5.0, straight=5.0, clothoid=5.0, arc_time=2.0)
    for i in range(len(c)):
        bike = bikerider.WhippleModel(nominal.replace(c=float(c[i]), w=nominal.w * (1 + w[i])))
        direct = simulate_metrics(bike, Rider(), manoeuvre, dt=0.01, integrator="exact")
        assert result.table["max_lateral_deviation"][i] == pytest.approx(
            direct.max_lateral_deviation, rel=1e-12
        )


def test_an_absolute_torso_mass_replaces_the_default_riders():
    study = {
        "plant": "extended",
        "manoeuvre": SHORT,
        "torso": {"mass": {"absolute": [40.0, 60.0]}},
    }
    result = montecarlo.run(study, n=2, rng=1)
    np.testing.assert_array_equal(result.table["torso.mass"], [40.0, 60.0])
    # The study's rear frame is the benchmark less the default torso; the drawn
    # torso replaces the default one on it.
    default = bikerider.TorsoParameters.default()
    rear = bikerider.models.split_torso(bikerider.WhippleParameters.benchmark(), default)
    plant = bikerider.ExtendedModel(rear, default.replace(mass=40.0))
    manoeuvre = paths.curve_entry(speed=4.0, straight=5.0, clothoid=5.0, arc_time=2.0)
    direct = simulate_metrics(plant, Rider(), manoeuvre, dt=0.01, integrator="exact")
    assert result.table["peak_roll"][0] == pytest.approx(direct.peak_roll, rel=1e-12)


@pytest.mark.parametrize(
    ("bicycle", "match"),
    [
        ({"mass": {"absolute": 80.0}}, "bicycle.mass.*relative only"),
        ({"c": {"absolute": 0.08, "normal": [0, 1]}}, "bicycle.c.*normal"),
        ({"w": {"absolute": -1.0}}, "w"),
    ],
)
def test_bad_absolute_draws_are_named(bicycle, match):
    with pytest.raises(ValueError, match=match):
        montecarlo.check_study({"plant": "whipple", "bicycle": bicycle})
