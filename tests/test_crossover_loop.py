"""The crossover rider of Hess, Moore & Hubbard (2012) in the closed loop: the
Rust loop against the NumPy reference (``bikerider.reference.crossover_loop``)
over random bicycles, speeds and gains on the Whipple, detailed and nonlinear
Whipple plants; the result's rider; the acceptance runs of issue 19.

The plant's yaw-rate and lateral-velocity rows handed to the reference loop are
written by hand (``physics_sets.kinematic_rows``), its front contact from the
bicycle's w, c and λ (HumanControl's y_Q = y_P + w ψ − c cos λ δ)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st
from physics_sets import kinematic_rows, rider_sets

from bikerider import DetailedModel, NonlinearWhippleModel, WhippleModel, paths
from bikerider.crossover import CrossoverGains, CrossoverRider
from bikerider.paths import Clothoid, Path, Straight
from bikerider.reference import crossover_loop as ref
from bikerider.reference import detailed as ref_detailed
from bikerider.reference import whipple as ref_whipple
from bikerider.rider import Rider
from bikerider.simulate import simulate, simulate_metrics

from conftest import whipple_parameters

#: HumanControl's gains for the benchmark bicycle at 5 m/s
#: (``gains/BenchmarkSteerGains.txt``).
BENCHMARK_5 = {
    "delta": 46.5457,
    "roll_rate": -0.0522,
    "roll": 12.6611,
    "heading": 0.1849,
    "lateral": 0.0959,
}

#: A path with both signs of curvature and a clothoid in every cell kind:
#: (kind, length, start curvature, end curvature) for the reference.
SEGMENTS = [
    ("straight", 6.0, 0.0, 0.0),
    ("clothoid", 10.0, 0.0, 0.06),
    ("clothoid", 12.0, 0.06, -0.05),
    ("clothoid", 8.0, -0.05, 0.0),
    ("straight", 80.0, 0.0, 0.0),
]


def core_path() -> Path:
    pieces = []
    for kind, length, k0, k1 in SEGMENTS:
        pieces.append(Straight(length) if kind == "straight" else Clothoid(length, k0, k1))
    return Path.from_segments(pieces)


@st.composite
def gains(draw) -> dict[str, float]:
    """HumanControl's benchmark gains at 5 m/s, each scaled by its own factor."""
    return {name: value * draw(st.floats(0.6, 1.4)) for name, value in BENCHMARK_5.items()}


def reference_props(rider: CrossoverRider) -> dict:
    props = dict(rider.properties())
    props["preview_time"] = rider.preview()
    return props


def compare(got, want, tolerance: float) -> None:
    assert len(got.time) == len(want["time"])
    for name, ours in [
        ("states", got.states),
        ("applied", got.applied_torque),
        ("commanded", got.commanded_torque),
        ("x", got.x),
        ("y", got.y),
        ("heading", got.heading),
        ("lateral_deviation", got.lateral_deviation),
        ("front_lateral_deviation", got.front_lateral_deviation),
        ("roll_command", got.roll_command),
    ]:
        theirs = want[name]
        scale = max(1.0, float(np.abs(theirs).max()))
        np.testing.assert_allclose(ours, theirs, rtol=0, atol=tolerance * scale, err_msg=name)


NO_LIMITS = {"fall_limit": math.inf, "steer_limit": math.inf, "path_limit": math.inf}


@settings(max_examples=12, deadline=None)
@given(
    p=whipple_parameters(),
    speed=st.floats(3.0, 8.0),
    k=gains(),
    integrator=st.sampled_from(["rk4", "exact"]),
    preview=st.floats(0.5, 3.0),
    frame=st.sampled_from(["path", "start"]),
)
def test_the_whipple_loop_equals_the_reference(p, speed, k, integrator, preview, frame):
    # Same equations, same steps: the two agree to rounding (measured 1e-15 of
    # the largest value on the benchmark), far inside 1e-8. Both frames: the
    # previewed point reaches the path's curves within the run.
    plant = WhippleModel(p)
    rider = CrossoverRider(gains=k, preview_time=preview, frame=frame)
    a, b = ref_whipple.state_space(p, speed)
    yaw, lateral = kinematic_rows(plant, speed)
    duration, dt = 2.0, 0.002
    want = ref.simulate(
        a, b, plant.state_names, plant.input_names, yaw, lateral, p, k,
        reference_props(rider), "steer_torque", SEGMENTS, speed, duration, dt, integrator,
    )  # fmt: skip
    got = simulate(
        plant, rider, core_path(), speed=speed, duration=duration, dt=dt,
        integrator=integrator, **NO_LIMITS,
    )  # fmt: skip
    assert got.rider_model == "crossover"
    assert got.crossover_gains == CrossoverGains(**k)
    compare(got, want, 1e-8)


@settings(max_examples=8, deadline=None)
@given(
    sets=rider_sets(),
    speed=st.floats(3.0, 8.0),
    k=gains(),
    omega=st.floats(15.0, 50.0),
    frame=st.sampled_from(["path", "start"]),
)
def test_the_detailed_loop_equals_the_reference(sets, speed, k, omega, frame):
    rear, torso, tyres = sets
    plant = DetailedModel(rear, torso, tyres)
    rider = CrossoverRider(gains=k, neuromuscular_frequency=omega, frame=frame)
    a, b = ref_detailed.state_space(rear, torso, tyres, speed)
    yaw, lateral = kinematic_rows(plant, speed)
    duration, dt = 2.0, 0.001
    want = ref.simulate(
        a, b, plant.state_names, plant.input_names, yaw, lateral, rear, k,
        reference_props(rider), "steer_torque", SEGMENTS, speed, duration, dt, "rk4",
    )  # fmt: skip
    got = simulate(plant, rider, core_path(), speed=speed, duration=duration, dt=dt, **NO_LIMITS)
    compare(got, want, 1e-8)


@settings(max_examples=3, deadline=None)
@given(speed=st.floats(4.0, 7.0), k=gains(), frame=st.sampled_from(["path", "start"]))
def test_the_nonlinear_loop_equals_the_reference(speed, k, frame):
    # RK4 on the nonlinear Whipple bicycle, pitch solved after every step; the
    # two Newton solves stop at their own tolerances (1e-12 m / 1e-15 rad), so
    # the bound is looser than the linear plants' rounding.
    plant = NonlinearWhippleModel()
    p = plant.parameters.as_dict()
    rider = CrossoverRider(gains=k, frame=frame)
    duration, dt = 1.5, 0.01
    want = ref.simulate(
        None, None, plant.state_names, plant.input_names, None, None, p, k,
        reference_props(rider), "steer_torque", SEGMENTS, speed, duration, dt, "rk4",
        nonlinear=p,
    )  # fmt: skip
    got = simulate(plant, rider, core_path(), speed=speed, duration=duration, dt=dt, **NO_LIMITS)
    compare(got, want, 1e-8)


def test_on_a_nonlinear_plant_the_run_is_fourth_order_in_the_step():
    # Every RK4 stage evaluates φ_c and the previewed point from its own state
    # and the path filter is integrated with the plant: the 5 m/s lane change on
    # the nonlinear Whipple bicycle at 10 and 5 ms against 0.5 ms, on the 10 ms
    # grid. Measured: states 2.08e-7 and 1.09e-8 (ratio 19), φ_c 1.22e-9 and
    # 1.05e-10 (ratio 12); fourth order is 16, the old held φ_c was first
    # order (2). The rear contact's deviation is bound by the same check.
    manoeuvre = paths.lane_change(speed=5.0)
    rider = CrossoverRider(gains=BENCHMARK_5)

    def grid(dt: float) -> tuple[np.ndarray, np.ndarray]:
        r = simulate(NonlinearWhippleModel(), rider, manoeuvre, dt=dt)
        assert r.metrics.status == "completed"
        every = round(0.01 / dt)
        return np.asarray(r.states)[::every], np.asarray(r.roll_command)[::every]

    fine = grid(0.0005)
    errors = []
    for dt in (0.01, 0.005):
        states, command = grid(dt)
        n = min(len(states), len(fine[0]))
        errors.append(
            (np.abs(states[:n] - fine[0][:n]).max(), np.abs(command[:n] - fine[1][:n]).max())
        )
    (s10, c10), (s5, c5) = errors
    assert s10 < 1e-6 and c10 < 1e-8, errors
    assert s10 / s5 > 10.0 and c10 / c5 > 8.0, errors


def test_the_result_names_the_rider():
    manoeuvre = paths.lane_change(speed=5.0)
    crossover = simulate(WhippleModel(), CrossoverRider(gains=BENCHMARK_5), manoeuvre)
    assert crossover.rider_model == "crossover"
    assert crossover.crossover_gains == CrossoverGains(**BENCHMARK_5)
    assert crossover.input_names == ["steer_torque"]
    assert crossover.internal_model is None and crossover.internal_model_source == "none"
    assert crossover.front_lateral_deviation.shape == crossover.time.shape
    assert crossover.roll_command.shape == crossover.time.shape
    # The metrics alone are those of the run with histories.
    assert simulate_metrics(WhippleModel(), CrossoverRider(gains=BENCHMARK_5), manoeuvre) == (
        crossover.metrics
    )
    paper = simulate(WhippleModel(), Rider(), manoeuvre)
    assert paper.rider_model == "lq_preview" and paper.crossover_gains is None
    assert paper.front_lateral_deviation is None and paper.roll_command is None
    nobody = simulate(WhippleModel(), None, speed=4.0, duration=1.0)
    assert nobody.rider_model == "none"


def test_the_commanded_torque_is_the_inner_loops_of_the_state():
    # The recorded command is U_nm of the recorded state under the held φ_c:
    # written here from the loop equations.
    r = simulate(WhippleModel(), CrossoverRider(gains=BENCHMARK_5), paths.lane_change(speed=5.0))
    k = BENCHMARK_5
    roll, steer, rate = r.state("roll"), r.state("steer"), r.state("roll_rate")
    u = k["delta"] * (k["roll_rate"] * (k["roll"] * (r.roll_command - roll) - rate) - steer)
    np.testing.assert_allclose(r.commanded_torque[:, 0], u, rtol=0, atol=1e-12)
    assert np.abs(u).max() > 0.1


def test_bad_riders_are_refused_by_name():
    with pytest.raises(TypeError, match="CrossoverRider"):
        simulate(WhippleModel(), "crossover", paths.lane_change(speed=5.0))
    with pytest.raises(ValueError, match="heading"):
        simulate(
            WhippleModel(),
            CrossoverRider(gains={**BENCHMARK_5, "heading": math.inf}),
            paths.lane_change(speed=5.0),
        )
    with pytest.raises(ValueError, match="path length"):
        simulate(
            WhippleModel(),
            CrossoverRider(gains=BENCHMARK_5, preview_time=50.0),
            paths.lane_change(speed=5.0),
        )


def cli(capsys, *args: str) -> tuple[int, str, str]:
    from bikerider.cli import main

    status = main(list(args))
    out = capsys.readouterr()
    return status, out.out, out.err


def test_the_command_line_names_the_paper_rider_by_default(capsys):
    status, out, _ = cli(capsys, "simulate", "lane-change", "--plant", "whipple", "--json")
    assert status == 0
    data = json.loads(out)
    assert data["rider"] == "lq_preview" and data["gains"] is None
    assert data["internal_model"]["source"] == "plant"
    status, out, _ = cli(capsys, "simulate", "lane-change", "--plant", "whipple")
    assert "rider: lq-preview" in out


def test_the_command_line_refuses_the_papers_options_with_the_crossover_rider(capsys):
    status, _, err = cli(
        capsys, "simulate", "lane-change", "--rider", "crossover", "--delay", "0.2", "--seed", "3"
    )
    assert status == 2
    assert "--delay, --seed" in err and "lq-preview" in err
    with pytest.raises(SystemExit):
        cli(capsys, "simulate", "lane-change", "--rider", "pid")


def test_on_a_straight_path_the_loop_is_humancontrols():
    # HumanControl's closed loop (system_state_space.m, 'lateral'), built here
    # from its formula: states [yP, psi, phi, delta, phiDot, deltaDot, T, T'],
    # the T' row -kDelta w^2 (C_psi kPhi kPhiDot kPsi + C_phi kPhi kPhiDot +
    # C_delta + C_phiDot kPhiDot + C_yQ kPhi kPhiDot kPsi kYQ) over the outputs
    # psi, phi, delta, phiDot and yQ = yP + w psi - c cos(lam) delta (its
    # whipple_pull_force_abcd.m), yc = 0. From a small lean on a straight path
    # the Rust loop (nonlinear ground kinematics, front contact projected)
    # follows it to within the kinematics' third-order terms.
    from scipy.linalg import expm

    p = WhippleModel().parameters.as_dict()
    v, k = 5.0, BENCHMARK_5
    a4, b4 = ref_whipple.state_space(p, v)  # [phi, delta, phiDot, deltaDot]
    w, c, lam = p["w"], p["c"], p["lam"]
    omega, zeta = 30.0, 0.707
    a = np.zeros((8, 8))
    a[0, 1] = v  # yP' = v psi
    a[1, 3] = v * math.cos(lam) / w  # psi' = cos(lam) (v delta + c deltaDot) / w
    a[1, 5] = c * math.cos(lam) / w
    a[2:6, 2:6] = a4
    a[2:6, 6] = b4[:, 1]  # steer torque T
    a[6, 7] = 1.0
    a[7, 6], a[7, 7] = -(omega**2), -2.0 * zeta * omega
    rows = {
        "psi": np.eye(8)[1],
        "phi": np.eye(8)[2],
        "delta": np.eye(8)[3],
        "phiDot": np.eye(8)[4],
        "yQ": np.eye(8)[0] + w * np.eye(8)[1] - c * math.cos(lam) * np.eye(8)[3],
    }
    kd, kr, kp, ks, ky = (k[n] for n in ("delta", "roll_rate", "roll", "heading", "lateral"))
    a[7] += (
        -kd
        * omega**2
        * (
            rows["psi"] * kp * kr * ks
            + rows["phi"] * kp * kr
            + rows["delta"]
            + rows["phiDot"] * kr
            + rows["yQ"] * kp * kr * ks * ky
        )
    )
    duration, roll0 = 6.0, 1e-3

    def errors(dt: float) -> dict[str, float]:
        """Largest difference of each signal relative to its largest value."""
        step = expm(a * dt)
        x = np.zeros(8)
        x[2] = roll0
        want = [x]
        for _ in range(int(round(duration / dt))):
            x = step @ x
            want.append(x)
        want = np.array(want)
        assert np.abs(want[:, 0]).max() > 1e-4  # the lean moves the bicycle sideways
        got = simulate(
            WhippleModel(),
            CrossoverRider(gains=k),
            Path.from_segments([Straight(5.0 * duration + 20.0)]),
            speed=v,
            duration=duration,
            dt=dt,
            integrator="exact",
            initial_state=[roll0, 0.0, 0.0, 0.0],
        )
        return {
            name: float(np.abs(ours - theirs).max() / np.abs(theirs).max())
            for name, ours, theirs in [
                ("yP", got.y, want[:, 0]),
                ("psi", got.heading, want[:, 1]),
                ("phi", got.state("roll"), want[:, 2]),
                ("delta", got.state("steer"), want[:, 3]),
                ("T", got.applied_torque[:, 0], want[:, 6]),
            ]
        }

    # The Rust loop holds phi_c over each step (the outer loops are sampled at
    # the plant step); HumanControl's is continuous. The difference is that
    # hold alone: first order in the step, halving with it (measured at 1 ms:
    # 1.3e-3 of the largest heading, 9.8e-4 of yP, 6.5e-4 of the torque; the
    # ratios 2.00).
    coarse, fine, finer = errors(0.001), errors(0.0005), errors(0.00025)
    for name in coarse:
        assert coarse[name] < 1.5e-3, (name, coarse)
        assert 1.9 < coarse[name] / fine[name] < 2.1, (name, coarse, fine)
        assert 1.9 < fine[name] / finer[name] < 2.1, (name, fine, finer)


@pytest.mark.parametrize("manoeuvre", ["lane_change", "curve_entry"])
@pytest.mark.parametrize("speed", [3.0, 5.0, 7.0])
@pytest.mark.parametrize("plant", ["whipple", "detailed"])
def test_the_crossover_rider_completes_the_issues_manoeuvres(plant, speed, manoeuvre):
    # Issue 19's acceptance: with its gains designed at each speed on the
    # benchmark plant, the crossover rider completes the cosine lane change and
    # the curve entry (neither falls nor loses the path).
    model = {"whipple": WhippleModel, "detailed": DetailedModel}[plant]()
    result = simulate(model, CrossoverRider(), getattr(paths, manoeuvre)(speed=speed))
    m = result.metrics
    assert m.status == "completed", (plant, speed, manoeuvre, m)
    assert result.crossover_gains is not None
    assert m.max_lateral_deviation < 5.0


def test_the_command_line_rides_the_crossover_rider(capsys):
    args = ("simulate", "lane-change", "--plant", "whipple", "--speed", "5", "--rider", "crossover")
    status, out, _ = cli(capsys, *args, "--json")
    assert status == 0
    data = json.loads(out)
    assert data["rider"] == "crossover" and data["internal_model"] is None
    designed = CrossoverRider().design(WhippleModel(), 5.0).as_dict()
    assert data["gains"] == designed
    single = simulate_metrics(WhippleModel(), CrossoverRider(), paths.lane_change(speed=5.0))
    assert data["max_lateral_deviation"] == single.max_lateral_deviation
    status, out, _ = cli(capsys, *args)
    assert status == 0 and "rider: crossover (Hess, Moore & Hubbard 2012)" in out


_HOSTILE = st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -1.0, 1e-300, 1e300, 1e6])
_REAL = st.one_of(st.floats(1e-3, 1e3), _HOSTILE, st.just("0.1"), st.just(None))
_CROSSOVER = st.fixed_dictionaries(
    {},
    optional={
        "input": st.sampled_from(["steer", "roll", "lean", 1]),
        "neuromuscular_frequency": _REAL,
        "neuromuscular_damping": _REAL,
        "peak_ratio": _REAL,
        "crossover_frequencies": st.one_of(
            st.none(), st.tuples(_REAL, _REAL, _REAL), st.just((1.0, 2.0))
        ),
        "preview_time": _REAL,
        "path_filter_frequency": _REAL,
        "path_filter_damping": _REAL,
        "gains": st.one_of(
            st.none(),
            st.fixed_dictionaries({name: _REAL for name in BENCHMARK_5}),
            gains(),
        ),
    },
)


@settings(max_examples=60, deadline=20_000, derandomize=True)
@given(
    properties=_CROSSOVER,
    plant=st.sampled_from([WhippleModel, DetailedModel, NonlinearWhippleModel]),
    speed=st.one_of(st.floats(0.5, 12.0), _HOSTILE),
    dt=st.one_of(st.sampled_from([0.001, 0.005, 0.01]), _HOSTILE),
    integrator=st.sampled_from(["rk4", "trapezoidal", "exact", "euler"]),
)
def test_any_crossover_rider_ends_in_a_result_or_a_clear_error(
    properties, plant, speed, dt, integrator
):
    # Never a panic, a hang or NaN metrics: a result, or an error naming the
    # bad value (ArithmeticError: a numerical failure named as such).
    try:
        rider = CrossoverRider(**properties)
        m = simulate_metrics(
            plant(),
            rider,
            paths.straight_with_impulse(speed=speed, duration=3.0),
            dt=dt,
            integrator=integrator,
        )
    except (ValueError, TypeError, ArithmeticError) as error:
        text = str(error)
        assert text and len(text) < 600, text
        event(type(error).__name__)
        return
    event(f"ran: {m.status}")
    assert m.status in ("completed", "fell", "diverged", "lost_path", "contact_lost")
    for name in ("max_lateral_deviation", "rms_lateral_deviation", "peak_roll"):
        value = getattr(m, name)
        assert math.isfinite(value) or m.status == "diverged", (name, m)


_PLAUSIBLE_CROSSOVER = st.fixed_dictionaries(
    {
        "input": st.sampled_from(["steer", "steer", "roll"]),
        "neuromuscular_frequency": st.floats(10.0, 60.0),
        "neuromuscular_damping": st.floats(0.3, 1.5),
        "crossover_frequencies": st.one_of(
            st.none(),
            st.tuples(st.floats(0.5, 4.0), st.floats(0.2, 2.0), st.floats(0.1, 1.0)),
        ),
        "preview_time": st.one_of(st.none(), st.floats(0.5, 4.0)),
        "path_filter_frequency": st.floats(1.0, 5.0),
        "path_filter_damping": st.floats(0.5, 2.0),
        "gains": st.one_of(st.none(), gains()),
    }
)


@settings(max_examples=30, deadline=20_000, derandomize=True)
@given(
    properties=_PLAUSIBLE_CROSSOVER,
    plant=st.sampled_from([WhippleModel, DetailedModel, NonlinearWhippleModel]),
    speed=st.floats(2.0, 9.0),
    integrator=st.sampled_from(["rk4", "trapezoidal", "exact"]),
)
def test_a_plausible_crossover_rider_rides_or_is_refused_by_name(
    properties, plant, speed, integrator
):
    model = plant()
    if isinstance(model, NonlinearWhippleModel):
        integrator = "rk4"
    try:
        m = simulate_metrics(
            model,
            CrossoverRider(**properties),
            paths.lane_change(speed=speed),
            integrator=integrator,
        )
    except ValueError as error:
        # A design with no gain meeting a loop's criterion names the speed.
        assert "speed" in str(error) or "step" in str(error), error
        event("refused")
        return
    except ArithmeticError as error:
        # A numerical failure of the design, named as such (e.g. roll input,
        # 56.5 rad/s, damping 0.42, 4.2 m/s on the benchmark: "refining the
        # roll_rate loop's peak at speed = 4.2 m/s: the bracket holds no sign
        # change").
        assert "numerical failure" in str(error) and "speed = " in str(error), error
        event("numerical failure")
        return
    event(f"ran: {m.status}")
    assert m.status in ("completed", "fell", "diverged", "lost_path", "contact_lost")
    assert math.isfinite(m.max_lateral_deviation) or m.status == "diverged"
