"""The crossover rider of Hess, Moore & Hubbard (2012): its gains against
HumanControl's gains file, against the NumPy reference over random bicycles, the
closed loop's eigenvalues against python-control's ``feedback`` applied loop by
loop, the handling-quality metric, and bad input.

Tolerances. The core and the reference refine every frequency to 1e-12 in ln ω
and every gain to 1e-14 relative, from open-loop responses that agree to about
1e-13 (Hessenberg against dense solves); the peak ratio moves about twice as
fast as the gain (d ln R / d ln k ≈ 2 at the root), so the gains agree to about
1e-12 where the root is well conditioned; where the ratio is flat in the gain
the gains are held to 1e-9 and the criterion itself, the reference's peak
ratio at the core's gain, to 1e-9. A ratio that jumps across the target (the
peak ceasing to be interior: a detailed bicycle at kδ = 6.6 went from no
interior peak to 3.45 there) has no gain meeting the criterion, and both
refuse it. Each
loop is compared given the core's own inner gains (``assert_loop_by_loop``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from physics_sets import near_benchmark_sets
from scipy.optimize import linear_sum_assignment

import bikerider
from bikerider import CrossoverGains, CrossoverRider, DetailedModel, ExtendedModel, WhippleModel
from bikerider import crossover as cx
from bikerider.reference import crossover as ref

from conftest import whipple_parameters

DATA = Path(__file__).parent / "data" / "humancontrol_benchmark_steer_gains.csv"
NAMES = ("delta", "roll_rate", "roll", "heading", "lateral")
RTOL = 1e-9


def humancontrol_rows(computed_only: bool = True) -> list[tuple[float, list[float]]]:
    rows = []
    for line in DATA.read_text().splitlines():
        if line.startswith("#") or line.startswith("speed"):
            continue
        values = [float(x) for x in line.split(",")]
        if computed_only and values[6] != 1.0:
            continue
        rows.append((values[0], values[1:6]))
    return rows


def reference_plant(model, speed: float, rider: CrossoverRider | None = None) -> ref.LoopPlant:
    rider = rider if rider is not None else CrossoverRider()
    ss = model.state_space(speed)
    p = model.whipple_reduction().parameters
    bicycle = {"lam": p["lam"], "c": p["c"], "w": p["w"]}
    return ref.loop_plant(
        ss.A,
        ss.B,
        model.state_names,
        model.input_names,
        bicycle,
        speed,
        rider.input,
        rider.neuromuscular_frequency,
        rider.neuromuscular_damping,
    )


def test_benchmark_gains_are_humancontrols_within_one_percent() -> None:
    model = WhippleModel()
    rows = humancontrol_rows()
    assert [v for v, _ in rows] == [3.6, 4.8, 5.0, 8.34]
    for speed, theirs in rows:
        ours = CrossoverRider().design(model, speed).as_dict()
        for name, theirs_k in zip(NAMES, theirs, strict=True):
            assert ours[name] == pytest.approx(theirs_k, rel=0.01), (speed, name)


def test_humancontrols_grid_reproduces_its_file() -> None:
    # The same loops with HumanControl's own grid procedure (delta_mag_closed on
    # logspace(-2, 2, 1000), crossovers interpolated on logspace(-1, 2, 1000))
    # give the file's gains to its printed digits: every difference between the
    # core's gains and the file beyond 0.1 % is the grid's.
    model = WhippleModel()
    for speed, theirs in humancontrol_rows():
        gains = ref.design(reference_plant(model, speed), method="humancontrol")
        for name, got, want in zip(NAMES, gains, theirs, strict=True):
            # Half a unit of the file's fourth decimal, plus 1e-4 relative for the
            # interpolation HumanControl's fzero stops at.
            assert abs(got - want) <= 0.5e-4 + 1e-4 * abs(want), (speed, name, got, want)


def test_the_continuous_design_is_the_references() -> None:
    model = WhippleModel()
    for speed, _ in humancontrol_rows():
        ours = list(CrossoverRider().design(model, speed).as_dict().values())
        theirs = ref.design(reference_plant(model, speed))
        np.testing.assert_allclose(ours, theirs, rtol=RTOL)


def assert_loop_by_loop(plant, ours: CrossoverGains) -> None:
    """Each of the core's gains is the reference's for that loop given the
    core's own inner gains: the δ and φ̇ gains by the 10 dB criterion, the
    outer ones by their crossovers. Comparing loop by loop keeps the inner
    roots' tolerance from being amplified down the chain by the outer gains'
    sensitivity (a detailed bicycle at kδ = 6.6 moves kφ by 1.07e-9 for the
    inner gains' 1e-12), so every loop is held to RTOL on its own criterion."""
    gains = list(ours.as_dict().values())
    for loop in plant.active:
        given = [*gains[:loop], *([1.0] * (5 - loop))]
        if loop <= 1:
            want = ref._inner_gain(plant, given, loop, math.sqrt(10.0), "continuous")

            # The criterion itself, whatever the root's conditioning: the
            # reference's peak ratio at the core's gain is 10 dB (a gain where
            # the ratio jumps across it instead is refused by both).
            ratio = ref.peak_ratio(plant, [*gains[: loop + 1], *([1.0] * (4 - loop))], loop)
            assert ratio == pytest.approx(math.sqrt(10.0), rel=1e-9), (NAMES[loop], ratio)
        else:
            want = 1.0 / abs(ref._unit_open(plant, given, loop, (2.0, 1.0, 0.5)[loop - 2]))
        assert gains[loop] == pytest.approx(want, rel=RTOL), (NAMES[loop], gains, want)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(p=whipple_parameters(), speed=st.floats(2.5, 10.0))
def test_design_and_metric_match_the_reference_over_random_bicycles(p, speed) -> None:
    model = WhippleModel(p)
    plant = reference_plant(model, speed)
    try:
        theirs = ref.design(plant)
    except ValueError:
        theirs = None
    try:
        ours = CrossoverRider().design(model, speed)
    except ValueError as error:
        assert theirs is None, f"core: {error}; reference: {theirs}"
        return
    assert theirs is not None, f"core {ours}, reference failed"
    assert_loop_by_loop(plant, ours)
    hq = cx.handling_quality(model, speed)
    grid = np.linspace(0.01, 40.0, 200)
    values = ref.handling_quality(plant, theirs, grid)
    i = int(np.argmax(values))
    assume(0 < i < grid.size - 1)
    fine = np.linspace(grid[i - 1], grid[i + 1], 20001)
    peak = ref.handling_quality(plant, theirs, fine).max()
    # The reference's peak by a fine grid: within its spacing's second-order error.
    assert hq.peak == pytest.approx(peak, rel=1e-8)
    np.testing.assert_allclose(
        cx.handling_quality(model, speed, frequencies=grid).magnitude, values, rtol=RTOL
    )


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sets=near_benchmark_sets(), speed=st.floats(3.0, 9.0), detailed=st.booleans())
def test_design_matches_the_reference_on_riders_with_torsos_and_tyres(sets, speed, detailed):
    rear, torso, tyres = sets
    model = DetailedModel(rear, torso, tyres) if detailed else ExtendedModel(rear, torso)
    try:
        theirs = ref.design(reference_plant(model, speed))
    except ValueError:
        theirs = None
    try:
        ours = CrossoverRider().design(model, speed)
    except ValueError as error:
        assert theirs is None, f"core: {error}; reference: {theirs}"
        return
    assert theirs is not None, f"core {ours}, reference failed"
    assert_loop_by_loop(reference_plant(model, speed), ours)


def _feedback_eigenvalues(model, speed: float, gains: dict[str, float], rider: CrossoverRider):
    """Closed-loop poles by python-control: the plant's state space with the
    heading and lateral kinematics written here, the neuromuscular low pass as
    its own transfer function, each loop closed by ``control.feedback``."""
    control = pytest.importorskip("control")
    ss = model.state_space(speed)
    names = model.state_names
    n = len(names)
    p = model.whipple_reduction().parameters
    yaw = np.zeros(n)
    lateral = np.zeros(n)
    if "yaw_rate" in names:
        yaw[names.index("yaw_rate")] = 1.0
        lateral[names.index("lateral_velocity")] = 1.0
    else:
        yaw[names.index("steer")] = speed * math.cos(p["lam"]) / p["w"]
        yaw[names.index("steer_rate")] = p["c"] * math.cos(p["lam"]) / p["w"]
    a = np.zeros((n + 2, n + 2))
    a[:n, :n] = ss.A
    a[n, :n] = yaw  # heading' = yaw rate
    a[n + 1, :n] = lateral  # y' = v heading + lateral velocity
    a[n + 1, n] = speed
    if rider.input == "steer":
        channel = model.input_names.index("steer_torque")
    else:
        channel = next(
            model.input_names.index(x)
            for x in ("roll_torque", "lean_torque")
            if x in model.input_names
        )
    b = np.zeros((n + 2, 1))
    b[:n, 0] = ss.B[:, channel]
    c = np.zeros((5, n + 2))
    c[0, names.index("steer")] = 1.0
    c[1, names.index("roll_rate")] = 1.0
    c[2, names.index("roll")] = 1.0
    c[3, n] = 1.0
    c[4, n + 1] = 1.0
    c[4, n] = p["w"]
    c[4, names.index("steer")] = -p["c"] * math.cos(p["lam"])
    bicycle = control.ss(a, b, c, np.zeros((5, 1)))
    w, z = rider.neuromuscular_frequency, rider.neuromuscular_damping
    muscle = control.ss(control.tf([w * w], [1.0, 2.0 * z * w, w * w]))
    system = control.series(muscle, bicycle)
    loops = range(5) if rider.input == "steer" else range(1, 5)
    for j in loops:
        pick = np.zeros((1, 5))
        pick[0, j] = 1.0
        system = control.feedback(gains[NAMES[j]] * system, pick)
    return np.linalg.eigvals(system.A)


def _assert_same_eigenvalues(got: np.ndarray, want: np.ndarray) -> None:
    assert got.shape == want.shape
    cost = np.abs(got[:, None] - want[None, :])
    rows, cols = linear_sum_assignment(cost)
    scale = np.maximum(1.0, np.abs(want[cols]))
    assert np.all(cost[rows, cols] <= 1e-9 * scale), np.max(cost[rows, cols] / scale)


@pytest.mark.parametrize(
    ("model", "speed", "rider"),
    [
        (WhippleModel(), 2.5, CrossoverRider()),
        (WhippleModel(), 5.0, CrossoverRider()),
        (WhippleModel(), 10.0, CrossoverRider()),
        (ExtendedModel(), 5.0, CrossoverRider()),
        (ExtendedModel(), 8.0, CrossoverRider()),
        (DetailedModel(), 6.0, CrossoverRider()),
        (WhippleModel(), 6.0, CrossoverRider(input="roll")),
    ],
)
def test_closed_loop_eigenvalues_are_python_controls_feedback(model, speed, rider) -> None:
    loop = cx.crossover_closed_loop(model, speed, rider)
    assert loop.stable
    want = _feedback_eigenvalues(model, speed, loop.gains.as_dict(), rider)
    _assert_same_eigenvalues(loop.eigenvalues(), want)


def test_every_closed_loop_is_stable_and_the_metric_falls_with_speed() -> None:
    model = WhippleModel()
    speeds = np.arange(2.5, 10.01, 0.5)
    result = cx.handling_vs_speed(model, speeds)
    assert all(e is None for e in result.errors), result.errors
    for speed in speeds:
        assert cx.crossover_closed_loop(model, float(speed)).stable, speed
    # Hess et al. (2012): handling improves with speed.
    assert np.all(np.diff(result.peaks) < 0.0), result.peaks
    assert result.levels[0] == 3 and result.levels[-1] == 1


def test_each_loop_crosses_over_where_asked() -> None:
    loops = cx.loop_transfer_functions(WhippleModel(), 5.0)
    assert list(loops) == list(NAMES)
    for name, omega in zip(("roll", "heading", "lateral"), (2.0, 1.0, 0.5), strict=True):
        r = loops[name].open
        g = r.c @ np.linalg.solve(1j * omega * np.eye(r.A.shape[0]) - r.A, r.b)
        assert abs(g) == pytest.approx(1.0, rel=1e-12), name


def test_the_metric_follows_its_definition() -> None:
    # HQM = |F (φ̇ + δ/kφ̇)/(kφ φ_c)| with the δ, φ̇, φ loops closed: rebuilt here
    # from the roll loop's closed loop (the core's realisation, s = φ / φ_c) and
    # the plant responses.
    model = WhippleModel()
    raw = bikerider._core.crossover_system(model._core, CrossoverRider().properties(), 5.0)
    g = raw["gains"]
    a, b, c = raw["plant_A"], raw["plant_b"], raw["plant_C"]
    rows = g["delta"] * (c[0] + g["roll_rate"] * (c[1] + g["roll"] * c[2]))
    closed = a - np.outer(b, rows)
    forward = b * g["delta"] * g["roll_rate"] * g["roll"]
    omegas = np.array([0.5, 2.0, 7.0, 13.0, 30.0])
    want = []
    for w in omegas:
        x = np.linalg.solve(1j * w * np.eye(a.shape[0]) - closed, forward)
        f = 400.0 / ((1j * w) ** 2 + 40.0j * w + 400.0)
        want.append(abs(f * (c[1] @ x + (c[0] @ x) / g["roll_rate"]) / g["roll"]))
    got = cx.handling_quality(model, 5.0, frequencies=omegas).magnitude
    np.testing.assert_allclose(got, want, rtol=1e-10)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"input": "lean"}, "input"),
        ({"neuromuscular_damping": 0.0}, "neuromuscular_damping"),
        ({"neuromuscular_damping": -0.5}, "neuromuscular_damping"),
        ({"crossover_frequencies": (2.0, -1.0, 0.5)}, "crossover_frequencies['heading']"),
        ({"crossover_frequencies": (2.0, 1.0)}, "crossover_frequencies"),
        ({"peak_ratio": 0.5}, "peak_ratio"),
        ({"preview_time": -1.0}, "preview_time"),
        ({"gains": {"delta": 1.0}}, "gains"),
    ],
)
def test_bad_properties_raise_value_errors_naming_them(kwargs, name) -> None:
    with pytest.raises(ValueError) as info:
        CrossoverRider(**kwargs)
    assert str(info.value).startswith(name), info.value


def test_a_speed_without_a_gain_raises_naming_it_and_the_loop() -> None:
    with pytest.raises(
        ValueError, match=r"^speed = 2 m/s admits no crossover-rider roll_rate gain"
    ):
        CrossoverRider().design(WhippleModel(), 2.0)
    with pytest.raises(ValueError, match=r"^speed = -3 m/s"):
        cx.handling_quality(WhippleModel(), -3.0)
    with pytest.raises(ValueError, match=r"^frequency = -1"):
        cx.handling_quality(WhippleModel(), 5.0, frequencies=[1.0, -1.0])
    with pytest.raises(TypeError, match="plant"):
        CrossoverRider().design("whipple", 5.0)  # type: ignore[arg-type]


def test_the_rider_reads_its_defaults_from_the_core() -> None:
    defaults = bikerider._core.crossover_defaults()
    rider = CrossoverRider()
    for name in ("input", "neuromuscular_frequency", "neuromuscular_damping", "peak_ratio"):
        assert getattr(rider, name) == defaults[name]
    assert rider.peak_ratio == pytest.approx(math.sqrt(10.0), rel=1e-15)
    assert rider.crossovers() == (2.0, 1.0, 0.5) and rider.preview() == 2.75
    roll = CrossoverRider(input="roll")
    assert roll.crossovers() == (1.5, 0.75, 0.375) and roll.preview() == 3.5


def test_given_gains_are_used_as_given() -> None:
    gains = {"delta": 40.0, "roll_rate": -0.05, "roll": 12.0, "heading": 0.2, "lateral": 0.1}
    rider = CrossoverRider(gains=gains)
    assert isinstance(rider.gains, CrossoverGains)
    assert rider.design(WhippleModel(), 5.0).as_dict() == gains
    assert rider.properties()["gains"] == gains
    loop = cx.crossover_closed_loop(WhippleModel(), 5.0, rider)
    assert loop.gains.as_dict() == gains
    with pytest.raises(ValueError, match=r"^gains\['roll'\]"):
        CrossoverRider(gains={**gains, "roll": math.inf})


def test_the_roll_rider_keeps_a_unit_delta_gain() -> None:
    gains = CrossoverRider(input="roll").design(WhippleModel(), 6.0)
    # HumanControl's BenchmarkRollGains.txt at 6 m/s: kPhiDot 157 (set by hand).
    assert gains.delta == 1.0 and gains.roll_rate > 0.0
    theirs = ref.design(
        reference_plant(WhippleModel(), 6.0, CrossoverRider(input="roll")), (1.5, 0.75, 0.375)
    )
    np.testing.assert_allclose(list(gains.as_dict().values()), theirs, rtol=RTOL)


def test_the_plots_draw_the_metric_and_its_levels() -> None:
    pytest.importorskip("matplotlib")
    from bikerider import plotting

    assert plotting._HQM_LEVELS == cx.HANDLING_LEVEL_BOUNDS
    model = WhippleModel()
    hq = [cx.handling_quality(model, v) for v in (4.0, 6.0)]
    ax = plotting.plot_handling_quality(hq)
    lines = [line for line in ax.get_lines() if line.get_label() in ("4 m/s", "6 m/s")]
    assert len(lines) == 2
    np.testing.assert_array_equal(lines[0].get_ydata(), hq[0].magnitude)
    levels = {line.get_ydata()[0] for line in ax.get_lines() if line.get_linestyle() == "--"}
    assert levels == {5.0, 8.0}
    result = cx.handling_vs_speed(model, [2.0, 4.0, 6.0])
    ax = plotting.plot_handling_vs_speed(result)
    peaks = next(line for line in ax.get_lines() if line.get_label() == "HQM peak")
    np.testing.assert_array_equal(peaks.get_xdata(), [4.0, 6.0])
    failed = next(line for line in ax.get_lines() if line.get_label() == "no design")
    np.testing.assert_array_equal(failed.get_xdata(), [2.0])
    with pytest.raises(ValueError, match="results is empty"):
        plotting.plot_handling_quality([])


def test_the_roll_rider_s_metric_is_the_reference_s() -> None:
    # With roll input kφ is moved to a 2 rad/s crossover first and the output is
    # (1/kφ) φ̇ (HumanControl).
    rider = CrossoverRider(input="roll")
    model = WhippleModel()
    omegas = np.array([0.5, 2.0, 5.0, 9.24, 20.0])
    hq = cx.handling_quality(model, 6.0, rider, frequencies=omegas)
    plant = reference_plant(model, 6.0, rider)
    want = ref.handling_quality(plant, list(hq.gains.as_dict().values()), omegas)
    np.testing.assert_allclose(hq.magnitude, want, rtol=RTOL)
    assert hq.gains.roll == pytest.approx(rider.design(model, 6.0).roll, rel=0.0)


def test_the_closed_loop_exports_to_python_control() -> None:
    control = pytest.importorskip("control")
    loop = cx.crossover_closed_loop(DetailedModel(), 5.0)
    assert loop.input_names == ["commanded_lateral_position", "lateral_force"]
    assert loop.output_names[-2:] == ["front_lateral_position", "rider_command"]
    system = loop.to_control()
    _assert_same_eigenvalues(np.asarray(control.poles(system)), loop.eigenvalues())
    # A constant command is tracked: the front contact settles on it.
    gain = control.dcgain(system)
    assert gain[loop.output_names.index("front_lateral_position"), 0] == pytest.approx(1.0)


def test_a_peak_ratio_that_jumps_across_the_target_is_no_gain():
    # A light detailed bicycle hypothesis found: at kδ = 6.577 the δ loop's
    # closed loop gains an interior peak whose ratio is already 3.45, so the
    # ratio jumps from undefined to above √10 and no gain meets 10 dB; the core
    # and the reference both refuse it instead of returning the jump.
    rear = (
        WhippleModel()
        .parameters.replace(
            lam=0.2748893571891069,
            xB=0.345,
            zB=-0.669375,
            mB=34.0,
            IBxx=3.86825,
            IByy=4.1405,
            IBzz=1.27225,
            IBxz=1.30025,
            xH=0.84375,
            zH=-0.65625,
            IFxx=0.13171875,
            IFyy=0.2625,
        )
        .as_dict()
    )
    torso = {
        "mass": 51.0,
        "x": 0.27,
        "z": -0.99,
        "Ixx": 4.299,
        "Izz": 1.413,
        "Ixz": 1.444,
        "hinge_height": 0.928125,
        "stiffness": 128.0,
        "damping": 10.0,
    }
    tyre = {"cornering_stiffness": 11.5, "camber_stiffness": 0.57, "relaxation_length": 0.175}
    model = DetailedModel(rear, torso, {"rear": tyre, "front": tyre})
    with pytest.raises(
        ValueError,
        match=r"speed = 6 m/s admits no crossover-rider delta gain: "
        r"the peak ratio jumps across 3\.16",
    ):
        CrossoverRider().design(model, 6.0)
    with pytest.raises(ValueError, match="jumps across the target"):
        ref.design(reference_plant(model, 6.0))
