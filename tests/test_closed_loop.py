"""The closed loop rides bicycles other than the benchmark, reports what a reader
of the paper wants to see, and guards its inputs and its size.

Bicycles from BicycleParameters' data: the files its package ships (read from the
installed package) and ``tests/data/Balanceassistv1Benchmark.txt`` (copied from
BicycleParameters' repository, ``data/bicycles/Balanceassistv1/Parameters/``),
and its bundled Browser bicycle with the rider Jason
(``bicycleparameters.parameter_dicts.meijaard2007_browser_jason``).
"""

from __future__ import annotations

import _thread
import math
import threading
import time
from pathlib import Path

import bicycleparameters
import numpy as np
import pytest
from bicycleparameters import parameter_dicts

from bikerider import DetailedModel, TyreParameters, WhippleModel, paths
from bikerider.parameters import PARAMETER_NAMES
from bikerider.reference import metrics as ref_metrics
from bikerider.reference.paths import curve_entry_segments
from bikerider.rider import RIDER_DEFAULTS, Rider
from bikerider.simulate import simulate, simulate_metrics

DATA = Path(__file__).parent / "data"
BP_BICYCLES = Path(bicycleparameters.__file__).parent / "app-data" / "bicycles"


def _bicycles() -> dict[str, WhippleModel]:
    shipped = {
        name: WhippleModel(BP_BICYCLES / name / "Parameters" / f"{name}Benchmark.txt")
        for name in ("Benchmark", "Crescendo", "Fisher")
    }
    browser_jason = {
        k: float(v) for k, v in parameter_dicts.meijaard2007_browser_jason.items()
        if k in PARAMETER_NAMES
    }  # fmt: skip
    return {
        **shipped,
        "Balanceassistv1": WhippleModel(DATA / "Balanceassistv1Benchmark.txt"),
        "browser_jason": WhippleModel(browser_jason),
    }


BICYCLES = _bicycles()


@pytest.mark.parametrize("speed", [2.0, 4.0, 6.0, 8.0])
@pytest.mark.parametrize("name", sorted(BICYCLES))
def test_the_default_rider_rides_every_bicycle(name: str, speed: float) -> None:
    """The rider's internal model is the bicycle being ridden. With the
    benchmark's torque weight (2 N m) it tracks every bicycle to 10 cm on these
    no-slip plants; the default rider weighs torque by the bicycle's weight moment
    (robust on slipping tyres, docs/models.rst) and so tracks light bicycles more
    loosely at speed, but to 10 cm up to 4 m/s and within the small-angle range."""
    model = BICYCLES[name]
    manoeuvre = paths.curve_entry(speed=speed)
    benchmark_weight = simulate_metrics(model, Rider(torque_scale=2.0), manoeuvre)
    assert benchmark_weight.status == "completed", benchmark_weight
    assert benchmark_weight.max_lateral_deviation < 0.1, benchmark_weight
    default = simulate_metrics(model, Rider(), manoeuvre)
    assert default.status == "completed", default
    if speed <= 4.0:
        assert default.max_lateral_deviation < 0.1, default
    else:
        assert default.max_lateral_deviation < 0.5, default


def test_a_rider_who_knows_only_the_benchmark_falls_off_another_bicycle() -> None:
    """The mismatch stays possible: the benchmark bicycle (with its 72 kg rider) as
    the internal model of the 33 kg Balanceassistv1 bicycle."""
    bike = BICYCLES["Balanceassistv1"]
    for speed in (3.0, 4.0, 6.0):
        knows = simulate_metrics(bike, Rider(), paths.curve_entry(speed=speed))
        mismatched = simulate_metrics(
            bike, Rider(internal_model=WhippleModel()), paths.curve_entry(speed=speed)
        )
        assert not knows.fell and mismatched.fell, (speed, knows, mismatched)


def test_every_result_says_which_internal_model_it_used() -> None:
    plant = DetailedModel()
    own = simulate(plant, Rider(), duration=1.0, path=paths.curve_entry(speed=4.0))
    assert own.internal_model_source == "plant"
    assert own.internal_model.parameters.as_dict() == plant.whipple_reduction().parameters.as_dict()
    brought = Rider(internal_model=BICYCLES["Fisher"])
    other = simulate(plant, brought, duration=1.0, path=paths.curve_entry(speed=4.0))
    assert other.internal_model_source == "rider"
    assert other.internal_model is brought.internal_model


@pytest.mark.parametrize("speed", [4.0, 7.0])
def test_counter_steering_is_measured(speed: float) -> None:
    """Before the curve the steer angle goes out of the turn and the rear contact
    point moves outward (the non-minimum-phase signature). Below the capsize
    speed (6.02 m/s) the steady-turn torque itself points out of the turn; above
    it the steady torque points into the turn and the transient torque out of
    the turn is the counter-steer."""
    plant = WhippleModel()
    m = simulate(plant, Rider(), paths.curve_entry(speed=speed)).metrics
    assert m.turn_direction == -1.0
    assert m.counter_steer is True
    assert m.counter_steer_angle > 0.0 and m.outward_excursion > 0.0, m
    capsize = plant.critical_speeds().capsize
    assert m.steady_steer_torque is not None
    if speed < capsize:
        assert m.steady_steer_torque < 0.0, m
    else:
        assert m.steady_steer_torque > 0.0, m
        assert m.counter_steer_torque > 0.1 * m.peak_steer_torque, m


def test_counter_steer_metrics_read_the_histories() -> None:
    """The streamed metrics equal their definitions applied to the histories
    (the NumPy reference of the counter-steering window)."""
    r = simulate(WhippleModel(), Rider(), paths.curve_entry(speed=7.0))
    d = r.metrics.turn_direction
    segments = curve_entry_segments(20.0, 10.0, 15.0, "left", 1e3)
    window = ref_metrics.counter_steer_window(segments, 7.0, Rider().preview_time, 9.81)
    want = ref_metrics.counter_steering(
        r.time,
        r.state("steer"),
        r.state("roll"),
        r.lateral_deviation,
        r.torque("steer_torque"),
        window,
    )
    assert window[0] == d
    assert r.metrics.counter_steer_angle == want["counter_steer_angle"]
    assert r.metrics.outward_excursion == want["outward_excursion"]
    assert r.metrics.counter_steer is want["counter_steer"] is True
    torque = r.torque("steer_torque")
    steady = d * torque[r.time >= r.time[-1] - 3.0 - 1e-12].mean()
    assert r.metrics.steady_steer_torque == pytest.approx(steady, rel=1e-12)
    out = float((-d * torque).max())
    assert r.metrics.counter_steer_torque == pytest.approx(out - max(0.0, -steady), rel=1e-12)


def test_metrics_only_and_decimated_histories_are_the_same_run() -> None:
    plant, rider = DetailedModel(), Rider(sensory_noise=1e-3, motor_noise=0.05, seed=9)
    manoeuvre = paths.curve_entry(speed=5.0)
    full = simulate(plant, rider, manoeuvre)
    assert simulate_metrics(plant, rider, manoeuvre) == full.metrics
    every = simulate(plant, rider, manoeuvre, record_every=7)
    assert every.metrics == full.metrics
    np.testing.assert_array_equal(every.time[:-1], full.time[::7][: len(every.time) - 1])
    np.testing.assert_array_equal(every.states[:-1], full.states[::7][: len(every.time) - 1])
    assert every.time[-1] == full.time[-1]


def test_rider_properties_are_typed_not_coerced() -> None:
    for kwargs, name in (
        ({"prediction": "no"}, "prediction"),
        ({"prediction": 1}, "prediction"),
        ({"seed": 1.5}, "seed"),
        ({"seed": 2**64}, "seed"),
        ({"seed": -1}, "seed"),
        ({"inputs": "steer_torque"}, "inputs"),
        ({"inputs": ("steer_torque", "steer_torque")}, "inputs"),
        ({"perception_delay": "0.1"}, "perception_delay"),
        ({"perception_delay": None}, "perception_delay"),
        ({"perception_delay": -0.1}, "perception_delay"),
        ({"torque_scale": math.nan}, "torque_scale"),
        ({"preview_time": 1e6}, "preview_time"),
        ({"sample_time": 1e-9}, "sample_time"),
        ({"state_scales": {"roll": "0.1"}}, "state_scales"),
    ):
        with pytest.raises(ValueError, match=name):
            Rider(**kwargs)
    with pytest.raises(TypeError, match="internal_model"):
        Rider(internal_model=42)  # type: ignore[arg-type]
    # NumPy scalars are numbers of their kind.
    assert Rider(perception_delay=np.float64(0.2), seed=np.int64(3), prediction=np.bool_(True))


def test_rider_defaults_come_from_the_core() -> None:
    rider = Rider()
    for name, value in RIDER_DEFAULTS.items():
        got = getattr(rider, name)
        assert (list(got) if isinstance(got, tuple) else got) == value, name


def test_an_explicit_step_beyond_its_stability_limit_is_refused() -> None:
    """Tyres with 1 mm relaxation length lag by σ/v = 0.25 ms at 4 m/s: RK4 at
    1 ms is unstable for them and refused, naming the largest stable step; the
    A-stable trapezoidal rule rides it."""
    tyres = TyreParameters.default()
    stiff = TyreParameters(
        rear=tyres.rear.replace(relaxation_length=0.001),
        front=tyres.front.replace(relaxation_length=0.001),
    )
    plant = DetailedModel(tyres=stiff)
    with pytest.raises(ValueError, match=r"RK4's stability limit .* 'trapezoidal'"):
        simulate_metrics(plant, Rider(), paths.curve_entry(speed=4.0))
    ridden = simulate_metrics(
        plant, Rider(), paths.curve_entry(speed=4.0), integrator="trapezoidal"
    )
    assert ridden.status == "completed" and ridden.max_lateral_deviation < 0.1, ridden
    with pytest.raises(ValueError, match="RK4's stability limit"):
        simulate_metrics(WhippleModel(), Rider(neuromuscular_frequency=1e4), duration=5.0)


def test_a_long_run_stops_on_ctrl_c() -> None:
    """A run of 9 million plant steps, interrupted after 0.2 s, raises
    KeyboardInterrupt long before it would have ended: the run polls Python's
    signals every 100,000 steps. (Without polling the interrupt would surface
    only after the call returned.) The bound is relative to a tenth of the run,
    timed here: a hang detector, not a speed test."""
    plant = DetailedModel()
    start = time.perf_counter()
    simulate_metrics(plant, Rider(), paths.straight_with_impulse(speed=4.0, duration=900.0))
    tenth = time.perf_counter() - start
    manoeuvre = paths.straight_with_impulse(speed=4.0, duration=9000.0)
    timer = threading.Timer(0.2, _thread.interrupt_main)
    start = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            simulate(plant, Rider(), manoeuvre, record_every=1000)
    finally:
        timer.cancel()
    assert time.perf_counter() - start < 0.2 + 0.5 * 10 * tenth


def test_a_flailing_handlebar_is_a_fall() -> None:
    """The detailed plant at 1.5 m/s: the default rider, designed on the
    rigid-tyre model, cannot hold the front frame, and the handlebar swings
    through more than 90 degrees while the roll stays small. That is a fall (by
    the steer limit), not a completed run; without the limit it would be one."""
    manoeuvre = paths.curve_entry(speed=1.5)
    r = simulate(DetailedModel(), Rider(), manoeuvre)
    assert r.metrics.status == "fell" and r.metrics.fall_time == r.time[-1]
    assert abs(r.state("steer")[-1]) > math.pi / 2 > abs(r.state("roll")[-1])
    free = simulate_metrics(DetailedModel(), Rider(), manoeuvre, steer_limit=math.inf)
    assert free.status == "completed"
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match="steer_limit"):
            simulate_metrics(steer_limit=bad)
