"""Monte Carlo studies: reproducibility for any threads and chunking, agreement
of a sample with the single-run API, invalid draws, interruption, analysis and
bad input."""

from __future__ import annotations

import concurrent.futures
import math
import os
import signal
import threading

import numpy as np
import pytest

from bikerider import _core, montecarlo, paths
from bikerider.models import DetailedModel, ExtendedModel, WhippleModel
from bikerider.rider import Rider
from bikerider.simulate import simulate

# Short manoeuvres and coarse steps keep every test here fast.
SHORT = {"kind": "curve_entry", "straight": 4.0, "clothoid": 4.0, "arc_time": 1.5}
FAST = {"dt": 0.01, "integrator": "exact"}


def small_study(**extra):
    study = {
        "manoeuvre": dict(SHORT),
        "simulation": dict(FAST),
        "rider": {
            "perception_delay": {"uniform": [0.05, 0.4]},
            "neuromuscular_frequency": {"uniform": [15.0, 40.0]},
            "sensory_noise": {"uniform": [0.0, 0.002]},
        },
        "bicycle": {"mass": {"uniform": [-0.1, 0.1]}},
    }
    study.update(extra)
    return study


def bits(result: montecarlo.MonteCarloResult) -> dict[str, bytes]:
    """Every numeric column as raw bytes (bit-identity, NaN included)."""
    out = {}
    for name, column in result.table.items():
        array = np.ascontiguousarray(column)
        out[name] = array.tobytes() if array.dtype.kind in "fiub" else "|".join(array).encode()
    return out


def test_same_seed_same_bits_for_any_threads_and_chunks():
    study = small_study()
    reference = montecarlo.run(study, n=21, rng=11, threads=1, chunk_size=1000, progress=False)
    assert reference.complete and reference.n == 21
    assert np.count_nonzero(reference.table["status"] != "invalid") > 0
    expected = bits(reference)
    for threads, chunk in [(2, 1000), (1, 1), (2, 7), (2, 1)]:
        other = montecarlo.run(study, n=21, rng=11, threads=threads, chunk_size=chunk)
        assert bits(other) == expected, (threads, chunk)
    different = montecarlo.run(study, n=21, rng=12, progress=False)
    assert bits(different)["rider.perception_delay"] != expected["rider.perception_delay"]


def test_generator_and_int_seeds_follow_spec7():
    assert montecarlo.root_seed(5) == montecarlo.root_seed(np.random.default_rng(5))
    assert montecarlo.root_seed(np.random.SeedSequence(5)) == montecarlo.root_seed(5)
    generator = np.random.default_rng(3)
    first, second = montecarlo.root_seed(generator), montecarlo.root_seed(generator)
    assert first != second  # a Generator is advanced, like any Scientific Python SPEC 7 consumer


def test_process_pool_gives_the_same_numbers():
    study = small_study()
    local = montecarlo.run(study, n=10, rng=4, chunk_size=3, progress=False)
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as pool:
        remote = montecarlo.run(study, n=10, rng=4, chunk_size=3, executor=pool)
    assert bits(remote) == bits(local)


def test_delays_snap_to_whole_rider_samples():
    result = montecarlo.run(small_study(), n=30, rng=2, progress=False)
    delay = result.table["rider.perception_delay"]
    samples = delay / 0.01
    np.testing.assert_allclose(samples, np.round(samples), atol=1e-9)
    assert delay.min() >= 0.05 - 1e-12 and delay.max() <= 0.4 + 1e-12


@pytest.mark.parametrize(
    ("plant", "manoeuvre"),
    [
        ("whipple", {"kind": "curve_entry", "radius": 12.0, "direction": "right", **SHORT}),
        (
            "whipple",
            {"kind": "lane_change", "offset": 1.5, "straight": 5.0, "length": 12.0, "after": 3.0},
        ),
        # No straight before it: the first waypoints coincide and are dropped.
        (
            "whipple",
            {"kind": "lane_change", "offset": 1.0, "straight": 0.0, "length": 12.0, "after": 3.0},
        ),
        (
            "extended",
            {"kind": "s_bend", "straight": 4.0, "clothoid": 3.0, "arc": 3.0, "after": 2.0},
        ),
        ("detailed", {"kind": "straight_with_impulse", "duration": 3.0, "force": 40.0}),
        ("whipple", {"kind": "straight_with_impulse", "duration": 3.0, "force": 40.0}),
    ],
)
def test_a_fixed_sample_equals_the_single_run(plant, manoeuvre):
    """Everything fixed: the batch runner's sample is the run of
    ``bikerider.simulate`` with the same manoeuvre, plant and rider."""
    study = {
        "plant": plant,
        "manoeuvre": manoeuvre,
        "speed": 4.5,
        "rider": {"perception_delay": 0.12, "neuromuscular_frequency": 25.0},
        "simulation": {"dt": 0.005, "integrator": "rk4"},
    }
    result = montecarlo.run(study, n=1, rng=0, progress=False)
    assert result.table["status"][0] != "invalid", result.invalid_reasons
    kind = manoeuvre["kind"]
    kwargs = {k: v for k, v in manoeuvre.items() if k != "kind"}
    if kind == "straight_with_impulse":
        impulse = paths.LateralImpulse(force=kwargs.pop("force"))
        m = paths.straight_with_impulse(speed=4.5, impulse=impulse, **kwargs)
    else:
        m = getattr(paths, kind)(speed=4.5, **kwargs)
    model = {"whipple": WhippleModel, "extended": ExtendedModel, "detailed": DetailedModel}[plant]()
    internal = model if plant == "whipple" else model.merged()
    rider = Rider(internal_model=internal, perception_delay=0.12, neuromuscular_frequency=25.0)
    single = simulate(model, rider, m, dt=0.005, integrator="rk4").metrics
    assert result.table["status"][0] == single.status
    for name in (
        "max_lateral_deviation",
        "rms_lateral_deviation",
        "peak_steer_torque",
        "peak_roll",
        "steady_roll",
        "counter_steer_torque",
    ):
        got, want = float(result.table[name][0]), float(getattr(single, name))
        assert got == pytest.approx(want, rel=1e-9, abs=1e-12), name


def test_invalid_draws_are_counted_with_their_reason():
    study = small_study(bicycle={"mB": [0.0, -1.5]})
    result = montecarlo.run(study, n=6, rng=1, progress=False)
    assert result.invalid_draws == 3
    invalid = np.flatnonzero(result.table["status"] == "invalid")
    np.testing.assert_array_equal(invalid, [1, 3, 5])
    assert all("mB" in result.invalid_reasons[i] for i in invalid)
    assert np.isnan(result.table["max_lateral_deviation"][invalid]).all()
    fell = result.fell_fraction()
    assert fell["samples"] == 3  # invalid draws are not riders
    assert result.summary()["invalid_draws"] == 3


def test_an_unsolvable_draw_does_not_stop_the_study():
    # A front-frame inertia product hundreds of times the nominal: the inertia
    # tensor is not positive definite for most draws; each such draw is invalid,
    # not an abort (the nominal draw, the mean, is valid).
    study = small_study(bicycle={"IHxz": {"normal": [0.0, 300.0]}})
    result = montecarlo.run(study, n=8, rng=3, progress=False)
    assert len(result.table["index"]) == 8
    assert result.invalid_draws > 0
    assert result.complete


def test_ctrl_c_returns_the_finished_samples_marked_incomplete():
    study = small_study()
    timer = threading.Timer(1.0, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        result = montecarlo.run(study, n=100_000, rng=8, chunk_size=1, progress=False)
    finally:
        timer.cancel()
    done = len(result.table["index"])
    assert not result.complete
    assert 0 < done < 100_000
    assert result.missing[0][0] == done
    np.testing.assert_array_equal(result.table["index"], np.arange(done))
    again = _core.montecarlo_batch(study, result.root_seed, 0, done)
    np.testing.assert_array_equal(
        again["max_lateral_deviation"], result.table["max_lateral_deviation"]
    )


def test_grid_sweep_and_analysis():
    study = small_study(
        speed=[3.0, 5.0],
        rider={"perception_delay": [0.0, 0.3], "prediction": False},
    )
    study.pop("bicycle")
    result = montecarlo.run(study, n=8, rng=0, progress=False, histories=[2])
    speeds = result.table["speed"]
    delays = result.table["rider.perception_delay"]
    # Four cells, twice each, the last grid varying fastest.
    np.testing.assert_array_equal(speeds, [3, 3, 5, 5, 3, 3, 5, 5])
    np.testing.assert_allclose(delays, [0, 0.3, 0, 0.3, 0, 0.3, 0, 0.3])
    f = result.fell_fraction(by="rider.perception_delay")
    np.testing.assert_allclose(f["by"], [0.0, 0.3])
    assert f["samples"].tolist() == [4, 4]
    assert np.all(f["low"] <= f["estimate"]) and np.all(f["estimate"] <= f["high"])
    q = result.quantiles("peak_roll", by="speed", include_falls=True)
    assert q["values"].shape == (2, 3)
    history = result.histories[2]
    assert set(history) == {"time", "lateral_deviation", "roll", "applied_torque", "x", "y"}
    assert history["time"][1] == pytest.approx(0.1)  # every 10th step of 10 ms
    pytest.importorskip("matplotlib")
    for fig in (
        result.plot_heatmap("rider.perception_delay", "speed"),
        result.plot_fall_probability("speed"),
        result.plot_quantiles("max_lateral_deviation", "speed"),
        result.plot_histograms(),
    ):
        assert fig.axes


def test_wilson_interval_matches_the_formula():
    p, low, high = montecarlo.wilson_interval(3, 10)
    z = 1.959963984540054
    centre = (0.3 + z * z / 20) / (1 + z * z / 10)
    half = z * math.sqrt(0.3 * 0.7 / 10 + z * z / 400) / (1 + z * z / 10)
    assert (p, low, high) == pytest.approx((0.3, centre - half, centre + half), rel=1e-12)
    assert montecarlo.wilson_interval(0, 10)[1] == 0.0
    assert montecarlo.wilson_interval(10, 10)[2] == 1.0


def test_table_becomes_a_data_frame():
    pd = pytest.importorskip("pandas")
    result = montecarlo.run(small_study(), n=3, rng=0, progress=False)
    frame = result.to_pandas()
    assert isinstance(frame, pd.DataFrame)
    assert len(frame) == 3 and "rider.perception_delay" in frame.columns


@pytest.mark.parametrize(
    ("kwargs", "text"),
    [
        ({"n": 0}, "n = 0"),
        ({"n": -3}, "n = -3"),
        (
            {"study": small_study(rider={"perception_delay": {"uniform": [0.3, 0.1]}})},
            "inverted bounds",
        ),
        (
            {"study": small_study(rider={"perception_delay": {"uniform": [0.3, 0.3]}})},
            "empty bounds",
        ),
        (
            {"study": small_study(rider={"perception_delay": {"normal": [0.1, -0.02]}})},
            "negative standard deviation",
        ),
        ({"study": small_study(rider={"reaction_time": 0.1})}, "'reaction_time'"),
        ({"study": small_study(bicycle={"mass_of_everything": 0.1})}, "'mass_of_everything'"),
        (
            {"study": small_study(plant="whipple", torso={"mass": {"uniform": [-0.1, 0.1]}})},
            "whipple plant has no torso",
        ),
        (
            {"study": small_study(tyres={"cornering_stiffness": 0.1}, plant="extended")},
            "rigid tyres",
        ),
        ({"study": small_study(colour="red")}, "'colour'"),
        ({"study": small_study(manoeuvre={"kind": "loop_the_loop"})}, "'loop_the_loop'"),
        (
            {"study": small_study(manoeuvre={"kind": "curve_entry", "radius": -3.0})},
            "manoeuvre.radius = -3",
        ),
        ({"study": small_study(rider={"perception_delay": {"gamma": [1, 2]}})}, "'gamma'"),
        ({"chunk_size": 0}, "chunk_size = 0"),
        ({"threads": 0}, "threads = 0"),
        ({"histories": [50]}, "histories"),
    ],
)
def test_bad_input_gets_one_clear_error(kwargs, text):
    args = {"study": small_study(), "n": 5, "rng": 0, "progress": False, **kwargs}
    with pytest.raises((ValueError, TypeError)) as info:
        montecarlo.run(**args)
    assert text in str(info.value)


def test_study_file_with_unknown_keys_is_rejected(tmp_path):
    good = tmp_path / "study.toml"
    good.write_text(
        '[manoeuvre]\nkind = "curve_entry"\nstraight = 4.0\nclothoid = 4.0\narc_time = 1.0\n'
        "[rider]\nperception_delay = { uniform = [0.05, 0.2] }\n"
        '[simulation]\ndt = 0.01\nintegrator = "exact"\n'
    )
    result = montecarlo.run(good, n=2, rng=0, progress=False)
    assert len(result.table["index"]) == 2
    bad = tmp_path / "bad.yaml"
    bad.write_text("rider:\n  perception_delay: 0.1\nwind_speed: 3\n")
    with pytest.raises(ValueError, match="'wind_speed'"):
        montecarlo.load_study(bad)
    with pytest.raises(ValueError, match="unknown format"):
        montecarlo.load_study(tmp_path / "study.ini")


def test_readme_section_runs():
    pytest.importorskip("matplotlib")
    from pathlib import Path

    text = (Path(__file__).resolve().parent.parent / "README.md").read_text(encoding="utf-8")
    section = text.split("## Monte Carlo studies", 1)[1]
    block = section.split("```python\n", 1)[1].split("```", 1)[0]
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)
    result = namespace["result"]
    assert result.n == 40 and result.complete
    assert namespace["fig"].axes


def test_steer_limit_is_a_study_setting():
    study = small_study()
    study["simulation"] = {**study["simulation"], "steer_limit": -1.0}
    with pytest.raises(ValueError, match="simulation.steer_limit"):
        montecarlo.run(study, n=1, progress=False)
