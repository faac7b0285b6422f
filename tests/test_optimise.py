"""bikerider.optimise: open-loop objectives checked against the published
benchmark speeds and a NumPy reference, the optimiser against a dense grid
search (the first worked study of docs/design.rst: the widest self-stable speed range over head
angle and fork offset), penalties counted, bad input named."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bikerider import WhippleModel, WhippleParameters, design, optimise
from bikerider.reference import design as ref_design
from bikerider.reference import whipple as ref_whipple

pytest.importorskip("scipy")

BENCH = WhippleParameters.benchmark()
# Meijaard et al. (2007), Table 2: the benchmark's weave and capsize speeds.
WEAVE, CAPSIZE = 4.292382536341, 6.024262015388
# Study (1): head angle 60–80° (road and city bicycles lie within it, the
# benchmark's 72° mid-way) and fork offset 0–0.08 m (straight to strongly raked).
STUDY = {"head_angle": (math.radians(60.0), math.radians(80.0)), "fork_offset": (0.0, 0.08)}


def study_space() -> design.DesignSpace:
    return design.DesignSpace(BENCH, STUDY)


def test_the_benchmarks_open_loop_objectives_are_the_published_speeds():
    width = optimise.Objective("stable_range_width").evaluate(BENCH)
    assert width == pytest.approx(CAPSIZE - WEAVE, abs=1e-9)
    assert optimise.Objective("weave_speed").evaluate(BENCH) == pytest.approx(WEAVE, abs=1e-9)
    assert optimise.Objective("capsize_speed").evaluate(BENCH) == pytest.approx(CAPSIZE, abs=1e-9)
    # Stable between the two speeds, unstable outside: the largest real part
    # changes sign there.
    below = optimise.Objective("max_real_part", speeds=(WEAVE - 0.01,)).evaluate(BENCH)
    inside = optimise.Objective("max_real_part", speeds=(5.0,)).evaluate(BENCH)
    above = optimise.Objective("max_real_part", speeds=(CAPSIZE + 0.01, 3.0)).evaluate(BENCH)
    assert below > 0 > inside and above > 0
    # A range still open at the top of the search is measured up to it.
    short = optimise.Objective("stable_range_width", max_speed=5.5).evaluate(BENCH)
    assert short == pytest.approx(5.5 - WEAVE, abs=1e-9)


@settings(max_examples=20, deadline=None)
@given(
    head=st.floats(math.radians(60.0), math.radians(80.0)),
    offset=st.floats(0.0, 0.08),
)
def test_objectives_agree_with_the_numpy_reference(head, offset):
    params = design.DesignSpace(BENCH, STUDY).apply([head, offset])
    ref = ref_design.with_geometry(BENCH.as_dict(), head_angle=head, fork_offset=offset)
    speeds = np.arange(0.0, 20.0, 0.01)
    real = np.array(
        [np.linalg.eigvals(ref_whipple.state_space(ref, v)[0]).real.max() for v in speeds]
    )
    stable = speeds[real < 0]
    width = optimise.Objective("stable_range_width").evaluate(params)
    if stable.size == 0:
        assert width == 0.0
    else:
        # One interval in this space; sampled at 0.01 m/s.
        assert width == pytest.approx(stable[-1] - stable[0], abs=0.02)
    at = (2.0, 5.0, 7.5)
    expected = max(np.linalg.eigvals(ref_whipple.state_space(ref, v)[0]).real.max() for v in at)
    got = optimise.Objective("max_real_part", speeds=at).evaluate(params)
    assert got == pytest.approx(expected, rel=1e-8, abs=1e-10)


def test_study_1_the_optimum_agrees_with_a_dense_grid_search():
    space = study_space()
    points = 41
    grid = optimise.grid_search(space, "stable_range_width", points)
    assert grid.evaluations == points**2 and grid.infeasible == 0
    assert grid.value == np.nanmax(grid.grid_values)
    # Where the range exists it narrows with either variable (both reduce the
    # trail), so the optimum is the corner of the largest trail (docs/design.rst).
    width = grid.grid_values
    exists = width > 0
    assert np.all(np.diff(width, axis=0)[exists[1:] & exists[:-1]] < 0)
    assert np.all(np.diff(width, axis=1)[exists[:, 1:] & exists[:, :-1]] < 0)
    assert (grid.values["head_angle"], grid.values["fork_offset"]) == (STUDY["head_angle"][0], 0.0)
    found = optimise.optimise(space, "stable_range_width", seed=3, maxiter=60)
    steps = [(hi - lo) / (points - 1) for lo, hi in STUDY.values()]
    for name, step in zip(STUDY, steps, strict=True):
        assert abs(found.values[name] - grid.values[name]) <= step, name
    # No grid point beats the optimiser, and the optimum is no worse than the
    # best grid point by more than the grid's resolution allows.
    assert found.value >= grid.value - 1e-9
    assert found.value > optimise.Objective("stable_range_width").evaluate(BENCH) + 1.0
    # The result is the candidate it names, and its value is that candidate's.
    g = design.geometry(found.parameters)
    assert g.head_angle == pytest.approx(found.values["head_angle"], abs=1e-12)
    assert g.fork_offset == pytest.approx(found.values["fork_offset"], abs=1e-12)
    crit = WhippleModel(found.parameters).critical_speeds()
    assert crit.weave is not None and crit.capsize is not None
    assert found.value == pytest.approx(crit.capsize - crit.weave, abs=1e-12)
    assert found.history.size >= 1 and np.all(np.diff(found.history) >= 0)
    assert found.history[-1] <= found.value
    assert found.evaluations > found.history.size and found.infeasible == 0


def test_a_fixed_seed_gives_bit_identical_results():
    space = study_space()
    runs = [
        optimise.optimise(space, "stable_range_width", seed=7, maxiter=8, popsize=6)
        for _ in range(2)
    ]
    first, second = runs
    np.testing.assert_array_equal(first.x, second.x)
    np.testing.assert_array_equal(first.history, second.history)
    assert first.value == second.value and first.evaluations == second.evaluations
    other = optimise.optimise(space, "stable_range_width", seed=8, maxiter=8, popsize=6)
    assert other.evaluations != first.evaluations or not np.array_equal(other.x, first.x)


def test_minimising_and_maximising_are_the_grids_extremes():
    space = study_space()
    low = optimise.grid_search(space, optimise.Objective("weave_speed", "minimise"), [5, 4])
    high = optimise.grid_search(space, optimise.Objective("weave_speed", "maximise"), [5, 4])
    np.testing.assert_array_equal(low.grid_values, high.grid_values)
    assert low.grid_values.shape == (5, 4)
    assert low.value == np.nanmin(low.grid_values) < high.value == np.nanmax(high.grid_values)
    assert low.value == optimise.Objective("weave_speed").evaluate(low.parameters)


def test_infeasible_candidates_are_penalised_counted_and_reported():
    # A rear body mass at or below zero is no bicycle: those candidates are
    # refused by is_feasible and counted, never dropped.
    space = design.DesignSpace(BENCH, {"mB": (-40.0, 80.0), "fork_offset": (0.0, 0.06)})
    grid = optimise.grid_search(space, "capsize_speed", [7, 3])
    refused = [not space.is_feasible([m, d]) for m in grid.grid[0] for d in grid.grid[1]]
    assert sum(refused) == grid.infeasible > 0
    assert np.isnan(grid.grid_values).sum() == grid.infeasible
    found = optimise.optimise(space, "capsize_speed", seed=0, maxiter=5, popsize=5)
    assert found.infeasible > 0 and space.is_feasible(found.x)
    assert found.values["mB"] > 0


def test_an_objective_undefined_everywhere_is_an_error_naming_it():
    space = design.DesignSpace(BENCH, {"mB": (-40.0, -10.0)})
    with pytest.raises(ValueError, match="objective = 'weave_speed'.*every one of the 4"):
        optimise.grid_search(space, "weave_speed", 4)
    with pytest.raises(ValueError, match="objective = 'stable_range_width'"):
        optimise.optimise(space, "stable_range_width", maxiter=2, popsize=3, polish=False)


def test_bad_input_is_named():
    space = study_space()
    with pytest.raises(ValueError, match="objective = 'stability'"):
        optimise.optimise(space, "stability")
    with pytest.raises(ValueError, match="objective = 'stability'"):
        optimise.Objective("stability")
    with pytest.raises(ValueError, match="goal = 'largest'"):
        optimise.Objective("weave_speed", "largest")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="space = .*DesignSpace"):
        optimise.optimise(STUDY, "weave_speed")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="space = "):
        optimise.grid_search(BENCH, "weave_speed", 3)  # type: ignore[arg-type]
    for seed in (1.5, "1", None, True):
        with pytest.raises(TypeError, match="seed = "):
            optimise.optimise(space, "weave_speed", seed=seed)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="method = 'nelder-mead'"):
        optimise.optimise(space, "weave_speed", method="nelder-mead")
    with pytest.raises(TypeError, match="objective = 3"):
        optimise.optimise(space, 3)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="max_real_part needs the speeds"):
        optimise.Objective("max_real_part")
    for speeds in ("fast", [[1.0, 2.0]], (float("nan"),), (-1.0,)):
        with pytest.raises(ValueError, match="speeds = "):
            optimise.Objective("max_real_part", speeds=speeds)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="max_speed = "):
        optimise.Objective("weave_speed", max_speed=-1.0)
    with pytest.raises(ValueError, match="only max_real_part takes speeds"):
        optimise.Objective("weave_speed", speeds=(3.0,))
    with pytest.raises(ValueError, match="points_per_variable = 1"):
        optimise.grid_search(space, "weave_speed", 1)
    with pytest.raises(ValueError, match="one number or 2"):
        optimise.grid_search(space, "weave_speed", [3, 3, 3])


def test_an_interior_optimum_is_where_two_modes_are_equally_damped():
    # The largest real part at 5 m/s over the fork offset (head angle 72°) is
    # least where the capsize root and the weave pair have the same real part,
    # a kink inside the bounds: found here independently by a root search on
    # the NumPy reference, then by the optimiser and a grid.
    from scipy.optimize import brentq

    def gap(offset: float) -> float:
        ref = ref_design.with_geometry(BENCH.as_dict(), fork_offset=offset)
        values = np.linalg.eigvals(ref_whipple.state_space(ref, 5.0)[0])
        pair = values[np.abs(values.imag) > 1e-9].real.max()
        root = values[np.abs(values.imag) <= 1e-9].real.max()
        return float(root - pair)

    expected = brentq(gap, 0.0, 0.03, xtol=1e-12)
    assert 0.0 < expected < 0.08
    space = design.DesignSpace(BENCH, {"fork_offset": (0.0, 0.08)})
    least = optimise.Objective("max_real_part", "minimise", speeds=(5.0,))
    points = 161
    grid = optimise.grid_search(space, least, points)
    found = optimise.optimise(space, least, seed=0, maxiter=60)
    assert abs(grid.values["fork_offset"] - expected) <= 0.08 / (points - 1)
    assert found.values["fork_offset"] == pytest.approx(expected, abs=1e-6)
    assert found.value <= grid.value
    assert found.history[-1] >= found.value


# Study (2) of docs/design.rst: the paper's rider's peak steer torque in the
# cosine lane change at 4 m/s, over head angle, fork offset and front-frame mass,
# subject to the bicycle being self-stable at 5 m/s. The metrics have no RMS
# steer torque, so the peak is minimised.
LANE = optimise.ClosedLoopObjective("peak_steer_torque", ["lane_change"], [4.0], self_stable_at=5.0)
STUDY_2 = {
    "head_angle": (math.radians(66.0), math.radians(84.0)),
    "fork_offset": (0.0, 0.08),
    "front_frame.mass_scale": (0.5, 2.0),
}


def lane_metrics(params: WhippleParameters, speed: float = 4.0, rider: str = "rider"):
    from bikerider.crossover import CrossoverRider
    from bikerider.paths import lane_change
    from bikerider.rider import Rider
    from bikerider.simulate import simulate

    who = Rider() if rider == "rider" else CrossoverRider()
    result = simulate(
        WhippleModel(params), who, lane_change(speed=speed), dt=0.01, integrator="exact"
    )
    return result.metrics


def test_a_closed_loop_objective_is_the_simulations_metric_aggregated():
    # Computed independently by simulate (with histories) run by run.
    runs = [lane_metrics(BENCH, v, rider) for rider in ("rider", "crossover") for v in (4.0, 6.0)]
    assert all(m.status == "completed" for m in runs)
    for i, rider in enumerate(("rider", "crossover")):
        peaks = [m.peak_steer_torque for m in runs[2 * i : 2 * i + 2]]
        for aggregate, expected in (("mean", np.mean(peaks)), ("max", max(peaks))):
            objective = optimise.ClosedLoopObjective(
                "peak_steer_torque",
                [("lane_change", {})],
                [4.0, 6.0],
                rider=rider,  # type: ignore[arg-type]
                aggregate=aggregate,  # type: ignore[arg-type]
            )
            assert objective.assess(BENCH) == (pytest.approx(expected, rel=1e-12), "")
    deviation = optimise.ClosedLoopObjective("rms_lateral_deviation", "lane_change", 4.0)
    assert deviation.evaluate(BENCH) == pytest.approx(runs[0].rms_lateral_deviation, rel=1e-12)


@settings(max_examples=15, deadline=None)
@given(
    head=st.floats(math.radians(60.0), math.radians(80.0)),
    offset=st.floats(0.0, 0.08),
    speed=st.floats(1.0, 8.0),
)
def test_the_self_stability_constraint_agrees_with_the_numpy_reference(head, offset, speed):
    params = study_space().apply([head, offset])
    ref = ref_design.with_geometry(BENCH.as_dict(), head_angle=head, fork_offset=offset)
    largest = np.linalg.eigvals(ref_whipple.state_space(ref, speed)[0]).real.max()
    if abs(largest) < 1e-9:
        return  # on the boundary: either answer is right
    objective = optimise.ClosedLoopObjective("peak_roll", "lane_change", 4.0, self_stable_at=speed)
    value, reason = objective.assess(params)
    if largest < 0:
        assert reason == "" and math.isfinite(value)
    else:
        assert math.isnan(value) and reason == f"not self-stable at {speed:g} m/s"


def test_infeasible_closed_loop_candidates_are_counted_with_their_reasons():
    # The benchmark is not self-stable below its weave speed (4.29 m/s).
    value, reason = optimise.ClosedLoopObjective(
        "peak_steer_torque", "lane_change", 4.0, self_stable_at=3.0
    ).assess(BENCH)
    assert math.isnan(value) and reason == "not self-stable at 3 m/s"
    # The crossover rider's gains have no solution at 2 m/s on the benchmark.
    slow = optimise.ClosedLoopObjective("peak_steer_torque", "lane_change", 2.0, rider="crossover")
    value, reason = slow.assess(BENCH)
    assert math.isnan(value) and reason.startswith("crossover in lane_change at 2 m/s: ")
    space = design.DesignSpace(BENCH, {"head_angle": STUDY_2["head_angle"]})
    grid = optimise.grid_search(space, LANE, 7)
    stable = [
        WhippleModel(space.apply([h])).eigenvalues(np.array([5.0])).real.max() < 0
        for h in grid.grid[0]
    ]
    assert grid.infeasible == stable.count(False) > 0
    assert grid.reasons == {"not self-stable at 5 m/s": grid.infeasible}
    assert np.isnan(grid.grid_values[~np.array(stable)]).all()


@pytest.mark.parametrize("suffix", [".json", ".toml", ".yaml", ".txt"])
def test_the_written_optimum_reads_back_exactly(tmp_path, suffix):
    if suffix == ".yaml":
        pytest.importorskip("yaml")
    space = design.DesignSpace(BENCH, STUDY)
    found = optimise.grid_search(space, "stable_range_width", 3)
    path = tmp_path / f"optimum{suffix}"
    found.write(path)
    read = WhippleParameters.from_file(path)
    assert read.as_dict() == found.parameters.as_dict()
    assert set(read.as_dict()) == set(BENCH.as_dict()) and len(read.as_dict()) == 26


def test_study_2_least_steer_torque_in_a_lane_change_subject_to_self_stability(tmp_path):
    space = design.DesignSpace(BENCH, STUDY_2)
    found = optimise.optimise(space, LANE, seed=0, maxiter=30, popsize=8)
    assert found.infeasible > 0
    assert found.reasons == {"not self-stable at 5 m/s": found.infeasible}
    # Re-evaluated from its written parameter file by simulate, the optimum's
    # value is the one reported; it is self-stable at 5 m/s and beats the
    # benchmark (0.0999 N m) by nearly half.
    path = tmp_path / "optimum.json"
    found.write(path)
    written = WhippleParameters.from_file(path)
    metrics = lane_metrics(written)
    assert metrics.status == "completed"
    assert metrics.peak_steer_torque == pytest.approx(found.value, rel=1e-12)
    assert WhippleModel(written).eigenvalues(np.array([5.0])).real.max() < 0
    benchmark = lane_metrics(BENCH).peak_steer_torque
    assert found.value < 0.6 * benchmark
    # Two variables sit on a bound, with the sign that holds them there (the
    # objective rises into the space from the bound): the least fork offset and
    # the heaviest front frame. The head angle is interior.
    assert found.values["fork_offset"] == 0.0
    assert found.values["front_frame.mass_scale"] == 2.0
    lower, upper = STUDY_2["head_angle"]
    assert lower + 0.01 < found.values["head_angle"] < upper - 0.01
    step = 1.0e-4
    sens = optimise.sensitivities(found, space, step=step)
    assert sens.names == space.names and sens.scheme == ("central", "forward", "backward")
    np.testing.assert_array_equal(sens.step, [step] * 3)
    d_head, d_offset, d_mass = sens.gradient
    assert d_offset > 0 and d_mass < 0
    # At an interior minimum the derivative is f'' Δx, Δx the optimiser's
    # distance from the true minimum (its L-BFGS-B polish converges far below
    # 1e-4 rad = 0.006°), plus the O(h²) error of the central difference. So
    # |f'| must be below f'' × 1e-4 rad, f'' > 0 measured here by a second
    # difference 0.01 rad wide; and far below the derivative at the benchmark's
    # head angle, where the head angle is not optimal.
    x = found.x
    wide = 0.01
    values = [LANE.evaluate(space.apply(x + np.array([s * wide, 0.0, 0.0]))) for s in (-1, 0, 1)]
    curvature = (values[0] - 2 * values[1] + values[2]) / wide**2
    assert curvature > 0
    assert abs(d_head) < curvature * 1e-4
    benchmark_head = design.DesignSpace(BENCH, {"head_angle": STUDY_2["head_angle"]})
    reference = optimise.sensitivities(
        [math.radians(72.0)], benchmark_head, LANE, step=step
    ).gradient[0]
    assert abs(d_head) < 1e-3 * abs(reference)


def test_sensitivities_are_the_derivatives_of_a_known_objective():
    # The largest real part at 5 m/s over the fork offset, away from the kink,
    # against a central difference of the NumPy reference.
    space = design.DesignSpace(BENCH, {"fork_offset": (0.0, 0.08)})
    least = optimise.Objective("max_real_part", "minimise", speeds=(5.0,))
    h = 1e-5

    def reference(offset: float) -> float:
        ref = ref_design.with_geometry(BENCH.as_dict(), fork_offset=offset)
        return float(np.linalg.eigvals(ref_whipple.state_space(ref, 5.0)[0]).real.max())

    for offset, scheme in ((0.0, "forward"), (0.04, "central"), (0.08, "backward")):
        sens = optimise.sensitivities([offset], space, least, step=h)
        assert sens.scheme == (scheme,)
        up = min(offset + h, 0.08)
        down = max(offset - h, 0.0)
        expected = (reference(up) - reference(down)) / (up - down)
        assert sens.gradient[0] == pytest.approx(expected, rel=1e-6)


def test_closed_loop_bad_input_is_named():
    with pytest.raises(ValueError, match="metric = 'rms_steer_torque'"):
        optimise.ClosedLoopObjective("rms_steer_torque", "lane_change", 4.0)
    with pytest.raises(ValueError, match="manoeuvre = 'slalom'"):
        optimise.ClosedLoopObjective("peak_roll", "slalom", 4.0)
    with pytest.raises(ValueError, match="offset = "):
        optimise.ClosedLoopObjective("peak_roll", [("lane_change", {"offset": -1.0})], 4.0)
    with pytest.raises(ValueError, match="manoeuvre = 3"):
        optimise.ClosedLoopObjective("peak_roll", [3], 4.0)
    with pytest.raises(ValueError, match="options of lane_change = "):
        optimise.ClosedLoopObjective("peak_roll", [("lane_change", 2.0)], 4.0)
    with pytest.raises(ValueError, match="its speed is set by speeds"):
        optimise.ClosedLoopObjective("peak_roll", [("lane_change", {"speed": 3.0})], 4.0)
    with pytest.raises(ValueError, match="speeds = "):
        optimise.ClosedLoopObjective("peak_roll", "lane_change", [])
    with pytest.raises(ValueError, match="speeds = "):
        optimise.ClosedLoopObjective("peak_roll", "lane_change", -4.0)
    with pytest.raises(ValueError, match="rider = 'hess'"):
        optimise.ClosedLoopObjective("peak_roll", "lane_change", 4.0, rider="hess")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="aggregate = 'median'"):
        optimise.ClosedLoopObjective("peak_roll", "lane_change", 4.0, aggregate="median")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="plant = 'detailed'"):
        optimise.ClosedLoopObjective("peak_roll", "lane_change", 4.0, plant="detailed")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="self_stable_at = "):
        optimise.ClosedLoopObjective("peak_roll", "lane_change", 4.0, self_stable_at=0.0)
    with pytest.raises(ValueError, match="integrator = 'euler'"):
        optimise.ClosedLoopObjective("peak_roll", "lane_change", 4.0, integrator="euler")
    space = study_space()
    found = optimise.grid_search(space, "stable_range_width", 2)
    with pytest.raises(ValueError, match="step = "):
        optimise.sensitivities(found, space, step=[1e-3] * 3)
    with pytest.raises(ValueError, match="step = "):
        optimise.sensitivities(found, space, step="small")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="step = "):
        optimise.sensitivities(found, space, step=0.0)
    with pytest.raises(ValueError, match="objective = None"):
        optimise.sensitivities([0.1, 0.01], space)
    with pytest.raises(ValueError, match="result has 2 values"):
        optimise.sensitivities(found, design.DesignSpace(BENCH, {"mB": (10.0, 90.0)}))
