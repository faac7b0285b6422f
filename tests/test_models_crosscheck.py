"""The Rust extended and detailed models against their NumPy reference (code
generated from the same derivation, evaluated independently of the core) over
random bicycles, torsos and tyres; their Python API, files and CLI."""

from __future__ import annotations

import json
import pickle

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment
from test_cli import run

from bikerider import DetailedModel, ExtendedModel, TorsoParameters, WhippleModel
from bikerider.reference import detailed as ref_detailed
from bikerider.reference import extended as ref_extended
from bikerider.reference import whipple as ref_whipple

from conftest import whipple_parameters


@st.composite
def rider_sets(draw):
    """A bicycle (rigid rider) and a torso that splits off it physically."""
    p = draw(whipple_parameters())
    fraction = draw(st.floats(0.2, 0.6))
    torso = dict(
        ref_extended.DEFAULT_TORSO,
        mass=fraction * p["mB"],
        x=p["xB"] + draw(st.floats(-0.1, 0.1)),
        z=p["zB"] + draw(st.floats(-0.2, 0.2)),
        Ixx=0.3 * fraction * p["IBxx"],
        Izz=0.3 * fraction * p["IBzz"],
        Ixz=0.3 * fraction * p["IBxz"],
        hinge_height=draw(st.floats(0.5, 1.0)),
        stiffness=draw(st.floats(50.0, 400.0)),
        damping=draw(st.floats(5.0, 80.0)),
    )
    assume(ref_whipple.is_physical(p))
    try:
        rear = ref_extended.split_torso(p, torso)
    except ValueError:
        assume(False)
    assume(ref_whipple.is_physical(rear))
    tyre = {
        "cornering_stiffness": draw(st.floats(5.0, 20.0)),
        "camber_stiffness": draw(st.floats(0.1, 1.5)),
        "relaxation_length": draw(st.floats(0.1, 0.3)),
    }
    return (
        rear,
        torso,
        {"rear": tyre, "front": dict(tyre, cornering_stiffness=tyre["cornering_stiffness"] * 1.1)},
    )


def _matched(got: np.ndarray, want: np.ndarray) -> float:
    rows, cols = linear_sum_assignment(np.abs(got[:, None] - want[None, :]))
    return float(np.max(np.abs(got[rows] - want[cols]) / np.maximum(1.0, np.abs(want[cols]))))


@given(rider_sets(), st.floats(0.0, 10.0), st.sampled_from(["torso", "rear_frame"]))
def test_extended_equals_reference(sets, speed, reaction):
    rear, torso, _ = sets
    model = ExtendedModel(rear, torso, reaction)
    want = ref_extended.coefficient_matrices(rear, torso, reaction)
    got = model.coefficient_matrices()
    for name, matrix in want.items():
        scale = max(1.0, np.abs(matrix).max())
        np.testing.assert_allclose(got[name], matrix, rtol=1e-12, atol=1e-12 * scale, err_msg=name)
    a, b = model.state_space(speed)
    a_ref, b_ref = ref_extended.state_space(rear, torso, speed, reaction)
    np.testing.assert_allclose(a, a_ref, rtol=1e-10, atol=1e-10 * np.abs(a_ref).max())
    np.testing.assert_allclose(b, b_ref, rtol=1e-10, atol=1e-10 * np.abs(b_ref).max())
    # Eigenvalues: condition-scaled as for the Whipple model, here with a plain
    # 1e-7 relative bound (a 6 x 6 problem with well-separated modes at these
    # parameters; near-double roots are excluded by the assume).
    values = model.eigenvalues(speed)
    gaps = np.abs(values[:, None] - values[None, :]) + np.eye(values.size)
    assume(gaps.min() > 1e-3)
    assert _matched(values, np.linalg.eigvals(a_ref)) < 1e-7


@given(rider_sets(), st.floats(0.2, 10.0))
def test_detailed_equals_reference(sets, speed):
    rear, torso, tyres = sets
    model = DetailedModel(rear, torso, tyres)
    want = ref_detailed.coefficient_matrices(rear, torso, tyres)
    got = model.coefficient_matrices()
    for name, matrix in want.items():
        scale = max(1.0, np.abs(matrix).max())
        np.testing.assert_allclose(got[name], matrix, rtol=1e-12, atol=1e-12 * scale, err_msg=name)
    a, _ = model.state_space(speed)
    a_ref, _ = ref_detailed.state_space(rear, torso, tyres, speed)
    np.testing.assert_allclose(a, a_ref, rtol=1e-9, atol=1e-9 * np.abs(a_ref).max())
    values = model.eigenvalues(speed)
    gaps = np.abs(values[:, None] - values[None, :]) + np.eye(values.size)
    assume(gaps.min() > 1e-3)
    assert _matched(values, np.linalg.eigvals(a_ref)) < 1e-7


def test_default_models_and_names():
    ext, det = ExtendedModel(), DetailedModel()
    assert ext.state_names == ["roll", "lean", "steer", "roll_rate", "lean_rate", "steer_rate"]
    assert ext.input_names == ["lean_torque", "steer_torque"]
    assert det.input_names == ["steer_torque", "lean_torque", "lateral_force"]
    assert len(det.state_names) == 10
    np.testing.assert_allclose(
        WhippleModel(ext.merged().parameters).eigenvalues(3.0), WhippleModel().eigenvalues(3.0)
    )
    assert sorted(det.mode_names(4.0)).count("tyre") == 4
    clone = pickle.loads(pickle.dumps(det))
    np.testing.assert_array_equal(clone.eigenvalues(3.0), det.eigenvalues(3.0))


def test_critical_speeds_of_the_three_models():
    whipple, ext, det = WhippleModel(), ExtendedModel(), DetailedModel()
    w, e, d = (m.critical_speeds() for m in (whipple, ext, det))
    # The tyres move weave and capsize by under 0.1 m/s (measured 0.02 and 0.05).
    assert abs(d.weave - e.weave) < 0.1
    assert abs(d.capsize - e.capsize) < 0.1
    # The torso leaves the capsize speed (a slow, nearly rigid lean of the whole
    # rider; measured 0.006 m/s lower) but, on the default lightly damped hinge
    # (10 N m s/rad), takes part in the weave and lowers its speed (measured by
    # 0.27 m/s); on a heavily damped hinge (50 N m s/rad) the rider moves as one
    # body in the weave too and the weave speed comes back within 0.1 m/s.
    assert abs(e.capsize - w.capsize) < 0.01
    assert e.weave < w.weave - 0.1
    damped = ExtendedModel(None, TorsoParameters.default().replace(damping=50.0))
    assert abs(damped.critical_speeds().weave - w.weave) < 0.1


def test_bad_torso_tyres_and_speeds():
    with pytest.raises(ValueError, match="mass"):
        TorsoParameters({**TorsoParameters.default(), "mass": -5.0})
    with pytest.raises(ValueError, match="torso.mass"):
        ExtendedModel(None, {**TorsoParameters.default(), "mass": 90.0})
    with pytest.raises(ValueError, match="cornering_stiffness"):
        DetailedModel(
            tyres={"cornering_stiffness": 0.0, "camber_stiffness": 0.5, "relaxation_length": 0.2}
        )
    with pytest.raises(ValueError, match="relaxation_length"):
        DetailedModel(
            tyres={"cornering_stiffness": 10.0, "camber_stiffness": 0.5, "relaxation_length": -0.1}
        )
    with pytest.raises(ValueError, match="1/v"):
        DetailedModel().eigenvalues(0.0)
    with pytest.raises(ValueError, match="steer_reaction"):
        ExtendedModel(steer_reaction="handlebar")


def _write(tmp_path, tables):
    path = tmp_path / "rider.json"
    path.write_text(json.dumps(tables))
    return str(path)


def test_cli_eig_for_extended_and_detailed_files(tmp_path):
    rear = ref_extended.split_torso(ref_whipple.BENCHMARK, ref_extended.DEFAULT_TORSO)
    path = _write(tmp_path, {"bicycle": rear, "torso": ref_extended.DEFAULT_TORSO})
    result = run(
        "eig", "--model", "extended", "--parameters", path, "--speeds", "0:10:21", "--json"
    )
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["model"] == "extended" and len(out["eigenvalues"]) == 21
    assert len(out["eigenvalues"][0]) == 6
    want = ExtendedModel().eigenvalues(np.linspace(0, 10, 21))
    got = np.array([[complex(*z) for z in row] for row in out["eigenvalues"]])
    np.testing.assert_allclose(got, want, atol=1e-12)

    tyres = {"cornering_stiffness": 12.0, "camber_stiffness": 0.6, "relaxation_length": 0.2}
    path = _write(tmp_path, {"bicycle": rear, "torso": ref_extended.DEFAULT_TORSO, "tyres": tyres})
    result = run(
        "eig", "--model", "detailed", "--parameters", path, "--speeds", "0.5:10:20", "--json"
    )
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert len(out["eigenvalues"][0]) == 10
    want = DetailedModel(rear, ref_extended.DEFAULT_TORSO, tyres).eigenvalues(0.5)
    got = np.array([complex(*z) for z in out["eigenvalues"][0]])
    np.testing.assert_allclose(got, want, atol=1e-12)


def test_cli_defaults_apply_when_tables_are_absent(tmp_path):
    # A flat Whipple file: the bicycle carries a rigid rider, the default torso
    # is split off it, and the default tyres apply.
    path = _write(tmp_path, ref_whipple.BENCHMARK)
    for model, expected in (("extended", ExtendedModel()), ("detailed", DetailedModel())):
        result = run("eig", "--model", model, "--parameters", path, "--speeds", "2:2:1", "--json")
        assert result.returncode == 0, result.stderr
        got = np.array([complex(*z) for z in json.loads(result.stdout)["eigenvalues"][0]])
        np.testing.assert_allclose(got, expected.eigenvalues(2.0), atol=1e-12)
    result = run("speeds", "--model", "detailed", "--json")
    assert result.returncode == 0, result.stderr
    # The CLI reports the default detailed model's own weave speed.
    weave = json.loads(result.stdout)["weave_speed"]
    assert weave == pytest.approx(DetailedModel().critical_speeds().weave, abs=1e-12)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["eig", "--model", "detailed", "--speeds", "0:10:3"], "must be positive"),
        (["eig", "--model", "extended", "--parameters", "TORSO"], "torso.mass"),
        (["eig", "--model", "detailed", "--parameters", "TYRES"], "relaxation_length"),
    ],
)
def test_cli_rejects_bad_rider_input(tmp_path, args, needle):
    bad_torso = _write(tmp_path, {"torso": {**ref_extended.DEFAULT_TORSO, "mass": 120.0}})
    tyres = {"cornering_stiffness": 12.0, "camber_stiffness": 0.6, "relaxation_length": 0.0}
    bad_tyres = tmp_path / "tyres.json"
    bad_tyres.write_text(json.dumps({"tyres": tyres}))
    args = [bad_torso if a == "TORSO" else str(bad_tyres) if a == "TYRES" else a for a in args]
    result = run(*args)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], result.stderr


@given(rider_sets(), st.floats(0.5, 10.0))
def test_modal_controllability_of_the_extended_model_equals_reference(sets, speed):
    from bikerider import analysis
    from bikerider.reference import analysis as ref_analysis

    rear, torso, _ = sets
    model = ExtendedModel(rear, torso)
    result = analysis.controllability(model, [speed])
    a, b = ref_extended.state_space(rear, torso, speed)
    values, angles = ref_analysis.modal_angles(a, b)
    gaps = np.abs(values[:, None] - values[None, :]) + np.eye(values.size) * 1e300
    assume(gaps.min() > 1e-3)
    rows, cols = linear_sum_assignment(np.abs(result.eigenvalues[0][:, None] - values[None, :]))
    got = np.cos(np.radians(result.angles_deg[0][rows]))
    np.testing.assert_allclose(got, np.cos(np.radians(angles[cols])), atol=1e-7)


def test_steer_torque_beats_lean_torque_on_the_rider_models():
    """The paper's controllability finding, on the same footing: reaching a unit
    roll angle in 1 s with lean torque alone takes far more energy than with steer
    torque, for both rider models over 0.5-10 m/s."""
    from bikerider import analysis

    speeds = np.linspace(0.5, 10.0, 8)
    for model in (ExtendedModel(), DetailedModel()):
        result = analysis.controllability(model, speeds)
        ratio = analysis.compare_inputs(result)["unit_roll"]["energy_ratio"]
        assert np.all(ratio > 10.0), (model.name, ratio)


def test_tf_rejects_speeds_out_of_range_for_the_model():
    result = run(
        "tf", "--model", "detailed", "--input", "steer_torque", "--output", "roll", "--speed", "0"
    )
    assert result.returncode == 2 and "must be positive" in result.stderr
    result = run(
        "tf",
        "--model",
        "extended",
        "--input",
        "lean_torque",
        "--output",
        "lean",
        "--speed",
        "4",
        "--json",
    )
    assert result.returncode == 0, result.stderr
