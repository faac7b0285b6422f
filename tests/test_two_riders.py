"""Issue 19's acceptance for the two riders side by side: the paper's LQ preview
rider and the crossover rider of Hess, Moore & Hubbard (2012) both complete
HumanControl's double lane change on the benchmark bicycle at 3, 5 and 7 m/s, on
the Whipple and the detailed plant, the crossover rider in either frame
(docs/two_riders.rst)."""

from __future__ import annotations

import math

import pytest

from bikerider import CrossoverRider, DetailedModel, WhippleModel, paths
from bikerider.rider import Rider
from bikerider.simulate import simulate

PLANTS = {"whipple": WhippleModel, "detailed": DetailedModel}


@pytest.mark.parametrize("plant", sorted(PLANTS))
@pytest.mark.parametrize("speed", [3.0, 5.0, 7.0])
@pytest.mark.parametrize("rider", ["lq_preview", "crossover:path", "crossover:start"])
def test_both_riders_complete_humancontrols_double_lane_change(plant, speed, rider):
    model = PLANTS[plant]()
    model_name, _, frame = rider.partition(":")
    who = Rider() if model_name == "lq_preview" else CrossoverRider(frame=frame)
    run = simulate(model, who, paths.double_lane_change(speed=speed))
    m = run.metrics
    assert run.rider_model == model_name
    assert m.status == "completed", (plant, speed, rider, m.status)
    assert not m.fell
    # It changed lanes: the rear contact reached the 2 m lane and came back,
    # ending on the path.
    lateral = run.y - run.y[0]
    assert lateral.max() > 1.5, lateral.max()
    assert abs(run.lateral_deviation[-1]) < 0.05
    assert math.isfinite(m.peak_steer_torque) and m.peak_steer_torque > 0.0
