"""The detailed model without the torso (docs/models.rst) and the default riding
plant: the no-slip limit, the kinematic yaw rate, the Rust core against the NumPy
reference over random bicycles and tyres, the Python API, files, CLI and Monte Carlo
study, and every bicycle BicycleParameters ships riding the default curve entry on
its default plant."""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment
from test_cli import run

import bikerider
from bikerider import (
    DetailedModel,
    DetailedNoTorsoModel,
    ExtendedModel,
    TyreParameters,
    WhippleModel,
    WhippleParameters,
    montecarlo,
    paths,
)
from bikerider.reference import detailed_no_torso as ref
from bikerider.reference import whipple as ref_whipple
from bikerider.rider import Rider
from bikerider.simulate import simulate

from conftest import DATA, whipple_parameters

BALANCEASSIST = DATA / "Balanceassistv1Benchmark.txt"


def subset_error(subset: np.ndarray, superset: np.ndarray) -> float:
    return float(np.abs(subset[:, None] - superset[None, :]).min(axis=1).max())


def stiff_tyres(ca: float) -> dict[str, float]:
    """Cornering stiffness ``ca`` with the relaxation length shrinking as 1/ca and the
    camber stiffness held, as the detailed model's tests do (tests/test_models_detailed.py):
    the stiff tyre then forces the slip angle to zero."""
    return {
        "cornering_stiffness": ca,
        "camber_stiffness": 0.57,
        "relaxation_length": 0.175 * 11.5 / ca,
    }


def _matched(got: np.ndarray, want: np.ndarray) -> float:
    rows, cols = linear_sum_assignment(np.abs(got[:, None] - want[None, :]))
    return float(np.max(np.abs(got[rows] - want[cols]) / np.maximum(1.0, np.abs(want[cols]))))


BARE = dict(
    WhippleParameters.benchmark().as_dict(),
    mB=22.5,
    xB=0.4,
    zB=-0.6,
    IBxx=1.2,
    IByy=1.9,
    IBzz=0.9,
    IBxz=0.3,
)


# --- the no-slip limit -------------------------------------------------------------


@pytest.mark.parametrize("bicycle", ["benchmark", "bare", "balanceassist"])
@pytest.mark.parametrize("speed", [2.0, 4.0, 6.0, 8.0])
def test_stiff_tyres_converge_to_the_whipple_model(bicycle, speed):
    p = {
        "benchmark": WhippleParameters.benchmark(),
        "bare": WhippleParameters(BARE),
        "balanceassist": WhippleParameters.from_file(BALANCEASSIST),
    }[bicycle]
    want = WhippleModel(p).eigenvalues(speed)
    errors, ref_errors = [], []
    for exponent in range(2, 7):
        tyres = stiff_tyres(10.0**exponent)
        got = DetailedNoTorsoModel(p, {"rear": tyres, "front": tyres}).eigenvalues(speed)
        errors.append(subset_error(want, got))
        ref_errors.append(subset_error(want, ref.eigenvalues(p.as_dict(), tyres, speed)[0]))
    for e in (errors, ref_errors):
        assert all(b < a for a, b in zip(e, e[1:], strict=False)), e
        assert e[-1] < 1e-4, e


def test_stiff_tyres_give_the_kinematic_yaw_rate():
    """The weave eigenvector's yaw rate tends to (v delta + c delta') cos(lam) / w."""
    p = WhippleParameters.benchmark()
    for speed in (3.0, 5.0, 7.0):
        errors = []
        for exponent in range(2, 7):
            tyres = stiff_tyres(10.0**exponent)
            model = DetailedNoTorsoModel(p, {"rear": tyres, "front": tyres})
            eig = model.eigenvectors(speed)
            names = model.mode_names(speed)
            k = names.index("weave")
            x = eig.right[:, k]
            kinematic = (speed * x[4] + p["c"] * x[5]) * np.cos(p["lam"]) / p["w"]
            errors.append(abs(x[1] - kinematic) / abs(x[4]))
        assert all(b < a for a, b in zip(errors, errors[1:], strict=False)), (speed, errors)
        assert errors[-1] < 1e-4, (speed, errors)


def test_steady_turn_yaw_rate_is_kinematic_with_stiff_tyres():
    """A steady response to a constant steer torque (A x + B f = 0, the statically
    unstable bicycle's equilibrium): r = v delta cos(lam) / w once the tyres are stiff."""
    p = WhippleParameters.benchmark()
    speed = 5.0
    for exponent, tol in [(3, 5e-2), (6, 5e-5)]:
        tyres = stiff_tyres(10.0**exponent)
        a, b = DetailedNoTorsoModel(p, {"rear": tyres, "front": tyres}).state_space(speed)
        x = np.linalg.solve(a, -b[:, 0])
        assert x[1] == pytest.approx(speed * x[4] * np.cos(p["lam"]) / p["w"], rel=tol)


def test_default_tyres_move_weave_and_capsize_by_little():
    whipple = WhippleModel().critical_speeds()
    slipping = DetailedNoTorsoModel().critical_speeds()
    assert slipping.weave == pytest.approx(whipple.weave, abs=0.1)
    assert slipping.capsize == pytest.approx(whipple.capsize, abs=0.1)
    names = DetailedNoTorsoModel().mode_names([1.0, 4.0, 8.0])
    for row in names:
        assert sorted(row) == sorted(["weave", "weave", "capsize", "caster", *["tyre"] * 4])


# --- against the NumPy reference ---------------------------------------------------


@st.composite
def bicycles_on_tyres(draw):
    p = draw(whipple_parameters())
    assume(ref_whipple.is_physical(p))
    tyre = {
        "cornering_stiffness": draw(st.floats(5.0, 20.0)),
        "camber_stiffness": draw(st.floats(0.1, 1.5)),
        "relaxation_length": draw(st.floats(0.1, 0.3)),
    }
    front = dict(tyre, cornering_stiffness=tyre["cornering_stiffness"] * draw(st.floats(0.8, 1.2)))
    return p, {"rear": tyre, "front": front}


@given(bicycles_on_tyres(), st.floats(0.2, 10.0))
def test_rust_equals_reference(sets, speed):
    p, tyres = sets
    model = DetailedNoTorsoModel(p, tyres)
    want = ref.coefficient_matrices(p, tyres)
    got = model.coefficient_matrices()
    assert sorted(got) == sorted(want)
    for name, matrix in want.items():
        scale = max(1.0, np.abs(matrix).max())
        np.testing.assert_allclose(got[name], matrix, rtol=1e-12, atol=1e-12 * scale, err_msg=name)
    a, b = model.state_space(speed)
    a_ref, b_ref = ref.state_space(p, tyres, speed)
    np.testing.assert_allclose(a, a_ref, rtol=1e-9, atol=1e-9 * np.abs(a_ref).max())
    np.testing.assert_allclose(b, b_ref, rtol=1e-9, atol=1e-9 * np.abs(b_ref).max())
    values = model.eigenvalues(speed)
    gaps = np.abs(values[:, None] - values[None, :]) + np.eye(values.size)
    assume(gaps.min() > 1e-3)
    assert _matched(values, np.linalg.eigvals(a_ref)) < 1e-7


@given(bicycles_on_tyres())
def test_the_two_derivations_agree_where_the_torso_vanishes(sets):
    """The detailed model's equations with a massless torso locked to the rear body
    (lean row and column and the lean torque deleted, the steer torque reacted on
    the rear frame, the hinge point moved to the rear body's centre of mass) are the
    torso-free model's: two derivations of one system."""
    from bikerider.reference._generated_detailed import detailed_coefficients

    p, tyres = sets
    massless = dict.fromkeys(("mass", "Ixx", "Ixz", "Izz", "stiffness", "damping"), 0.0)
    torso = dict(massless, x=p["xB"], z=p["zB"], hinge_height=-p["zB"])
    full = detailed_coefficients(p, torso, tyres, on_torso=0.0)
    keep = [0, 1, 2, 3, 6, 7, 8, 9]
    want = ref.coefficient_matrices(p, tyres)
    for name, matrix in want.items():
        got = full[name]
        got = got if name in ("V0", "V1") else got[keep]
        got = got[:, [0, 2]] if name == "B" else got[:, keep]
        scale = max(1.0, np.abs(matrix).max())
        np.testing.assert_allclose(got, matrix, rtol=1e-12, atol=1e-12 * scale, err_msg=name)


@given(bicycles_on_tyres())
def test_loads_and_reduction(sets):
    p, tyres = sets
    rear, front = ref.static_loads(p)
    weight = p["g"] * (p["mR"] + p["mB"] + p["mH"] + p["mF"])
    assert rear + front == pytest.approx(weight, rel=1e-12)
    model = DetailedNoTorsoModel(p, tyres)
    assert model.whipple_reduction().parameters.as_dict() == pytest.approx(p, rel=0, abs=0)
    row = model.system_lean_row()
    whipple_row = WhippleModel(p).system_lean_row()
    np.testing.assert_array_equal(row[[2, 4]], whipple_row[:2])
    assert np.count_nonzero(row) == 2


# --- API, files, CLI, Monte Carlo --------------------------------------------------


def test_names_pickling_and_files(tmp_path):
    model = DetailedNoTorsoModel()
    assert model.name == "detailed_no_torso"
    assert model.state_names == ref.STATES
    assert model.input_names == ["steer_torque", "lateral_force"]
    assert model.min_speed > 0
    back = pickle.loads(pickle.dumps(model))
    np.testing.assert_array_equal(back.eigenvalues(4.0), model.eigenvalues(4.0))
    assert back.tyres == model.tyres and back.parameters == model.parameters
    # From a file: a BicycleParameters text file, and a structured one with tyres.
    bare = DetailedNoTorsoModel(BALANCEASSIST)
    assert bare.parameters == WhippleParameters.from_file(BALANCEASSIST)
    assert DetailedNoTorsoModel.from_file(BALANCEASSIST).parameters == bare.parameters
    assert bikerider.models.load_model("detailed_no_torso", BALANCEASSIST).name == bare.name
    tyre = stiff_tyres(30.0)
    path = tmp_path / "bike.json"
    path.write_text(json.dumps({"bicycle": BARE, "tyres": tyre}))
    from_file = DetailedNoTorsoModel.from_file(path)
    assert from_file.tyres == TyreParameters.from_table(tyre)
    np.testing.assert_array_equal(
        from_file.eigenvalues(3.0),
        DetailedNoTorsoModel(BARE, {"rear": tyre, "front": tyre}).eigenvalues(3.0),
    )
    # A file with a torso table: the rider merged rigidly onto the rear frame.
    rider_file = tmp_path / "rider.json"
    rear = DetailedModel().rear_frame.as_dict()
    rider_file.write_text(json.dumps({"bicycle": rear, "torso": dict(DetailedModel().torso)}))
    merged = DetailedNoTorsoModel.from_file(rider_file).parameters
    np.testing.assert_allclose(
        [merged[k] for k in merged], [WhippleParameters.benchmark()[k] for k in merged], atol=1e-12
    )


def test_bad_input_names_the_value():
    with pytest.raises(ValueError, match="must be positive"):
        DetailedNoTorsoModel().eigenvalues(0.0)
    with pytest.raises(ValueError, match="mB"):
        DetailedNoTorsoModel(dict(BARE, mB=-1.0))
    with pytest.raises(ValueError, match="cornering_stiffness"):
        DetailedNoTorsoModel(tyres=dict(stiff_tyres(10.0), cornering_stiffness=-1.0))
    with pytest.raises(TypeError, match="tyres"):
        DetailedNoTorsoModel(tyres=3.0)  # type: ignore[arg-type]


def test_a_riderless_set_refuses_a_torso():
    """Asking explicitly for a torso on a bare bicycle stays the clear error."""
    for call in (
        lambda: ExtendedModel.from_file(BALANCEASSIST),
        lambda: DetailedModel.from_file(BALANCEASSIST),
        lambda: bikerider.models.load_model("detailed", BALANCEASSIST),
        lambda: bikerider.default_plant(BALANCEASSIST, carries_rider=True),
    ):
        with pytest.raises(ValueError, match=r"torso\.mass.*51.*mB = 22\.5"):
            call()


def test_the_default_plant_rule():
    choice = bikerider.default_plant_choice()
    assert (choice.name, choice.reason) == ("detailed", "detailed (torso, slipping tyres)")
    assert isinstance(choice.model, DetailedModel)
    np.testing.assert_array_equal(choice.model.eigenvalues(4.0), DetailedModel().eigenvalues(4.0))
    bare = bikerider.default_plant_choice(BALANCEASSIST)
    assert bare.name == "detailed_no_torso" == bare.model.name
    assert bare.reason == (
        "detailed, no torso: the parameters carry no rider (rear body mass mB = 22.5 kg "
        "is not above the default torso's 51 kg)"
    )
    assert bare.model.parameters == WhippleParameters.from_file(BALANCEASSIST)
    # The flag, and every way of giving parameters.
    flagged = bikerider.default_plant_choice(None, carries_rider=False)
    assert flagged.name == "detailed_no_torso" and "carries_rider = false" in flagged.reason
    assert flagged.model.parameters == WhippleParameters.benchmark()
    for given_as in (BARE, WhippleParameters(BARE), str(BALANCEASSIST)):
        assert bikerider.default_plant(given_as).name == "detailed_no_torso"
    with pytest.raises(TypeError, match="carries_rider"):
        bikerider.default_plant(carries_rider="yes")  # type: ignore[arg-type]


@given(whipple_parameters(), st.floats(10.0, 120.0))
def test_the_default_plant_rule_over_random_bicycles(p, mass):
    """The core's choice against the rule written out with the NumPy reference's
    split: the detailed model exactly when the default torso splits off physically."""
    from bikerider.reference import extended as ref_extended

    p = dict(p, mB=mass)
    assume(ref_whipple.is_physical(p))
    try:
        rear = ref_extended.split_torso(p, ref_extended.DEFAULT_TORSO)
        carries = mass > ref_extended.DEFAULT_TORSO["mass"] and ref_whipple.is_physical(rear)
    except ValueError:
        carries = False
    choice = bikerider.default_plant_choice(p)
    assert choice.name == ("detailed" if carries else "detailed_no_torso"), choice.reason
    if carries:
        merged = choice.model.merged().parameters
        np.testing.assert_allclose([merged[k] for k in p], list(p.values()), rtol=1e-9, atol=1e-9)
    else:
        assert choice.model.parameters.as_dict() == p


def test_the_default_plant_of_files_with_a_torso_and_tyres(tmp_path):
    tyre = stiff_tyres(20.0)
    path = tmp_path / "rider.json"
    rear = DetailedModel().rear_frame.as_dict()
    torso = dict(DetailedModel().torso, mass=40.0)
    path.write_text(json.dumps({"bicycle": rear, "torso": torso, "tyres": tyre}))
    model = bikerider.default_plant(path)
    assert isinstance(model, DetailedModel) and model.torso["mass"] == 40.0
    assert model.tyres == TyreParameters.from_table(tyre)
    bare = tmp_path / "bare.json"
    bare.write_text(json.dumps({"bicycle": BARE, "tyres": tyre}))
    model = bikerider.default_plant(bare)
    assert isinstance(model, DetailedNoTorsoModel)
    assert model.tyres == TyreParameters.from_table(tyre)


def test_cli_plant_and_model_names():
    out = run(
        "simulate",
        "curve-entry",
        "--plant",
        "detailed-no-torso",
        "--parameters",
        str(BALANCEASSIST),
        "--json",
    )
    result = json.loads(out.stdout)
    assert result["plant"] == "detailed_no_torso"
    assert result["status"] == "completed"
    eig = json.loads(
        run("eig", "--model", "detailed-no-torso", "--speeds", "1:5:3", "--json").stdout
    )
    assert eig["model"] == "detailed_no_torso"
    assert len(eig["eigenvalues"][0]) == 8


def test_the_montecarlo_command_takes_the_plant(tmp_path):
    study = tmp_path / "study.json"
    fixed = {
        "plant": "whipple",
        "speed": 4.0,
        "manoeuvre": {"kind": "straight_with_impulse", "duration": 3.0, "force": 40.0},
        "rider": {"perception_delay": 0.12},
    }
    study.write_text(json.dumps(fixed))
    deviation = {}
    for plant in ("whipple", "detailed-no-torso"):
        out = run("montecarlo", "--study", str(study), "--n", "1", "--plant", plant, "--json")
        deviation[plant] = json.loads(out.stdout)["quantiles"]["max_lateral_deviation"]["0.5"]
    want = montecarlo.run(dict(fixed, plant="detailed_no_torso"), n=1, rng=0, progress=False)
    assert deviation["detailed-no-torso"] == float(want.table["max_lateral_deviation"][0])
    assert deviation["detailed-no-torso"] != deviation["whipple"]


def test_a_monte_carlo_study_on_the_torso_free_plant():
    study = {
        "plant": "detailed_no_torso",
        "manoeuvre": {"kind": "straight_with_impulse", "duration": 3.0, "force": 40.0},
        "speed": 4.5,
        "rider": {"perception_delay": 0.12},
        "simulation": {"dt": 0.005, "integrator": "rk4"},
        "tyres": {"cornering_stiffness": {"uniform": [-0.1, 0.1]}},
    }
    result = montecarlo.run(study, n=4, rng=0, progress=False)
    assert list(result.table["status"]) == ["completed"] * 4, result.invalid_reasons
    # One fixed sample is the single run on the same plant.
    fixed = {k: v for k, v in study.items() if k != "tyres"}
    one = montecarlo.run(fixed, n=1, rng=0, progress=False)
    impulse = paths.LateralImpulse(force=40.0)
    m = paths.straight_with_impulse(speed=4.5, impulse=impulse, duration=3.0)
    plant = DetailedNoTorsoModel()
    rider = Rider(internal_model=WhippleModel(), perception_delay=0.12)
    single = simulate(plant, rider, m, dt=0.005, integrator="rk4").metrics
    got = float(one.table["max_lateral_deviation"][0])
    assert got == pytest.approx(single.max_lateral_deviation, rel=1e-9)
    with pytest.raises(ValueError, match="detailed_no_torso plant has no torso"):
        montecarlo.run(dict(fixed, torso={"mass": {"uniform": [-0.1, 0.1]}}), n=1, rng=0)


# --- every shipped bicycle rides its default plant -----------------------------------

bp = pytest.importorskip("bicycleparameters")
APP_DATA = Path(bp.__file__).parent / "app-data"
BICYCLES = [
    *sorted(APP_DATA.glob("bicycles/*/Parameters/*Benchmark.txt")),
    BALANCEASSIST,
]
#: A ride whose steer torque exceeds this has lost the bicycle to a limit cycle: on
#: the no-slip (Whipple) plant these bicycles need at most 0.6 N m in the curve entry.
SANE_TORQUE = 5.0


def _name(path: Path) -> str:
    return path.name[: -len("Benchmark.txt")]


def _rides(path: Path, speed: float, rider: Rider) -> None:
    choice = bikerider.default_plant_choice(path)
    p = WhippleParameters.from_file(path)
    riderless = p["mB"] <= bikerider.TorsoParameters.default()["mass"]
    assert choice.name == ("detailed_no_torso" if riderless else "detailed"), choice.reason
    m = simulate(choice.model, rider, paths.curve_entry(speed=speed), integrator="exact").metrics
    assert m.status == "completed" and not m.fell, (choice.reason, m)
    assert m.peak_steer_torque < SANE_TORQUE, (choice.reason, m)


@pytest.mark.filterwarnings("ignore::bikerider.ParameterWarning")
@pytest.mark.parametrize("speed", [4.0, 6.0])
@pytest.mark.parametrize("path", BICYCLES, ids=_name)
def test_every_bicycle_rides_the_curve_entry_on_its_default_plant(path, speed):
    # The default rider's torque weight follows the bicycle (Rider.torque_scale
    # None: 2 N m times the weight moment over the benchmark's).
    _rides(path, speed, Rider())


@pytest.mark.filterwarnings("ignore::bikerider.ParameterWarning")
@pytest.mark.parametrize(("name", "speed"), [("Fisher", 6.0), ("Pista", 4.0), ("Yellow", 6.0)])
def test_the_benchmark_torque_weight_on_a_bare_bicycle_loses_it_to_a_limit_cycle(name, speed):
    # Why the torque weight follows the bicycle: 2 N m, sized for the 94 kg
    # benchmark with its rider, steers a 10-35 kg frame so hard that the lag of
    # the tyre mode its rider's Whipple model lacks drives a 3.5-4 Hz limit cycle
    # at the torque limit, or a fall (docs/models.rst).
    path = next(p for p in BICYCLES if _name(p) == name)
    m = simulate(
        bikerider.default_plant(path),
        Rider(torque_scale=2.0),
        paths.curve_entry(speed=speed),
        integrator="exact",
    ).metrics
    assert m.fell or m.peak_steer_torque > 10 * SANE_TORQUE, m


def test_a_split_that_breaks_the_triangle_inequality_is_no_rider():
    # Hypothesis found this 53 kg rear body: splitting the default torso off it
    # leaves a rear frame with principal moments 6.10, 0.60, 4.51 kg m^2, positive
    # but no rigid body (6.10 > 0.60 + 4.51). The core once split it and chose the
    # detailed model; like the reference it now rides it without the torso.
    p = {
        "w": 1.0,
        "c": 0.0,
        "lam": 0.5,
        "g": 9.81,
        "rR": 0.25,
        "rF": 0.25,
        "mR": 1.0,
        "mF": 1.0,
        "xB": 0.21875,
        "zB": -1.0,
        "mB": 53.0,
        "xH": 1.0,
        "zH": -0.5,
        "mH": 1.0,
        "IRxx": 0.03125,
        "IRyy": 0.03125,
        "IFxx": 0.03125,
        "IFyy": 0.03125,
        "IBxx": 10.0,
        "IByy": 10.0,
        "IBzz": 10.0,
        "IBxz": 0.0,
        "IHxx": 0.2,
        "IHyy": 0.2,
        "IHzz": 0.2,
        "IHxz": 0.0,
    }
    choice = bikerider.default_plant_choice(p)
    assert choice.name == "detailed_no_torso"
    assert "breaks the triangle inequality" in choice.reason
