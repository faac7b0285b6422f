"""BicycleParameters' own data and objects, as its users have them: every bicycle
its package ships, its parameter dictionaries and sets, its text and YAML files,
and the two-mass-skate bicycle. Eigenvalues are compared with BicycleParameters'
own computation."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import bikerider
from bikerider import ParameterWarning, WhippleModel, WhippleParameters
from bikerider.reference import whipple as ref

from conftest import DATA, sorted_eigs

bp = pytest.importorskip("bicycleparameters")
from bicycleparameters import parameter_dicts  # noqa: E402
from bicycleparameters.bicycle import ab_matrix, benchmark_par_to_canonical  # noqa: E402
from bicycleparameters.models import Meijaard2007Model  # noqa: E402
from bicycleparameters.parameter_sets import Meijaard2007ParameterSet  # noqa: E402

# BicycleParameters' own objects hold ufloats with zero uncertainty.
pytestmark = pytest.mark.filterwarnings("ignore:Using UFloat objects with std_dev==0")

APP_DATA = Path(bp.__file__).parent / "app-data"
FILES = sorted(APP_DATA.glob("bicycles/*/Parameters/*Benchmark.txt"))
NAMES = [f.name[: -len("Benchmark.txt")] for f in FILES]
SPEEDS = np.linspace(0.5, 10.0, 20)
#: The bicycles whose measured tensors miss the triangle inequality, and which.
TRIANGLE = {"Browser": "IB", "Yellow": "IH", "Yellowrev": "IH"}


def test_the_package_ships_ten_bicycles():
    assert NAMES == [
        "Benchmark",
        "Browser",
        "Browserins",
        "Crescendo",
        "Fisher",
        "Pista",
        "Rigid",
        "Silver",
        "Yellow",
        "Yellowrev",
    ]


def _bp_eigenvalues(values: dict[str, float], speed: float) -> np.ndarray:
    """BicycleParameters' path: canonical matrices, state space, LAPACK."""
    m, c1, k0, k2 = benchmark_par_to_canonical(values)
    a, _ = ab_matrix(m, c1, k0, k2, speed, values["g"])
    return sorted_eigs(np.linalg.eigvals(np.asarray(a, dtype=float)))


def _load(path: Path) -> tuple[WhippleParameters, list[str]]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        p = WhippleParameters.from_file(path)
    return p, [str(w.message) for w in caught if issubclass(w.category, ParameterWarning)]


@pytest.mark.parametrize("path", FILES, ids=NAMES)
def test_every_shipped_bicycle_loads_with_bicycleparameters_eigenvalues(path):
    p, warned = _load(path)
    name = path.name[: -len("Benchmark.txt")]
    if name in TRIANGLE:
        assert len(warned) == 1 and f"inertia tensor {TRIANGLE[name]} breaks" in warned[0]
        assert "%" in warned[0]  # the margin is named
        with pytest.raises(ValueError, match=f"{TRIANGLE[name]} breaks the triangle"):
            WhippleParameters.from_file(path, strict=True)
    else:
        assert warned == []
    model = WhippleModel(p)
    bicycle = bp.Bicycle(name, pathToData=str(APP_DATA))
    values = {k: getattr(v, "nominal_value", v) for k, v in bicycle.parameters["Benchmark"].items()}
    for speed in SPEEDS:
        np.testing.assert_allclose(
            model.eigenvalues(speed), _bp_eigenvalues(values, speed), rtol=0, atol=1e-12
        )
    # The Bicycle object gives the same set.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ParameterWarning)
        from_object = WhippleParameters.from_bicycleparameters(bicycle)
        assert from_object == p and set(from_object.unused) == set(p.unused)
        assert WhippleModel(str(path)).parameters == p


def test_extra_names_are_kept_as_unused():
    rigid, _ = _load(APP_DATA / "bicycles/Rigid/Parameters/RigidBenchmark.txt")
    assert rigid.unused["mG"] == 3.6 and rigid.unused["ISxz"] == -0.0351
    assert {"IGxx", "xS", "zG"} <= set(rigid.unused)
    silver, _ = _load(APP_DATA / "bicycles/Silver/Parameters/SilverBenchmark.txt")
    assert silver.unused == {"IRzz": 0.078, "IFzz": 0.081, "yB": 0.0, "yH": 0.0}
    assert WhippleParameters.benchmark().unused == {}


def test_wheel_zz_moment_must_equal_the_xx_moment(tmp_path):
    text = (APP_DATA / "bicycles/Silver/Parameters/SilverBenchmark.txt").read_text()
    # IRxx = 0.078 is written to 1e-3 kg m^2: 0.0784 is within
    # half its last digit, 0.0795 is not unless the uncertainty covers it.
    close = tmp_path / "CloseBenchmark.txt"
    close.write_text(text.replace("IRzz = 0.078+/-0.0", "IRzz = 0.0784+/-0.0"))
    assert WhippleParameters.from_file(close).unused["IRzz"] == 0.0784
    off = tmp_path / "OffBenchmark.txt"
    off.write_text(text.replace("IRzz = 0.078+/-0.0", "IRzz = 0.0795+/-0.0"))
    with pytest.raises(ValueError, match="IRzz' = 0.0795 differs from 'IRxx' = 0.078"):
        WhippleParameters.from_file(off)
    within = tmp_path / "WithinBenchmark.txt"
    within.write_text(text.replace("IRzz = 0.078+/-0.0", "IRzz = 0.0795+/-0.001"))
    assert WhippleParameters.from_file(within).unused["IRzz"] == 0.0795
    far = tmp_path / "FarBenchmark.txt"
    far.write_text(text.replace("IFzz = 0.081+/-0.0", "IFzz = 0.09+/-0.001"))
    with pytest.raises(ValueError, match=r"FarBenchmark.txt.*'IFzz' = 0.09 differs"):
        WhippleParameters.from_file(far)


def test_unknown_names_stay_errors_in_bikeriders_own_files(tmp_path):
    bench = WhippleParameters.benchmark().as_dict()
    path = tmp_path / "bike.json"
    path.write_text(json.dumps({**bench, "IRzz": bench["IRxx"]}))
    with pytest.raises(ValueError, match="unknown parameter 'IRzz'"):
        WhippleParameters.from_file(path)
    txt = tmp_path / "TypoBenchmark.txt"
    txt.write_text("".join(f"{k} = {v!r}\n" for k, v in bench.items()) + "mass_B = 3\n")
    with pytest.raises(ValueError, match="unknown parameter 'mass_B'"):
        WhippleParameters.from_file(txt)


def test_shared_exponents_keep_their_exponent():
    """Written in every form the uncertainties package prints; before, the
    exponent of (-7.78+/-0.11)e-02 was dropped and IHxz read as -7.78."""
    shared = WhippleParameters.from_file(DATA / "CrescendoSharedExponentBenchmark.txt")
    original = WhippleParameters.from_file(
        APP_DATA / "bicycles/Crescendo/Parameters/CrescendoBenchmark.txt"
    )
    assert shared["IHxz"] == -0.0778
    assert shared["IBxx"] == 0.4997 and shared["mB"] == 9.1 and shared["zH"] == -0.803
    assert shared == original


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("(-7.78+/-0.11)e-02", -0.0778),
        ("(7.78±0.11)e+02", 778.0),
        ("-0.0778(11)", -0.0778),
        ("7.78(11)e-02", 0.0778),
        ("12.3(1.5)", 12.3),
        ("0.0778+/-0.0011", 0.0778),
        ("0.0778±0.0011", 0.0778),
        ("0.0778 +/- 0.0011", 0.0778),
        ("1e-05+/-2e-06", 1e-05),
        ("0.0778", 0.0778),
        ("-7.78e-2", -0.0778),
    ],
)
def test_value_forms(tmp_path, text, value):
    bench = WhippleParameters.benchmark().as_dict()
    lines = [f"{k} = {v!r}" for k, v in bench.items() if k != "c"]
    path = tmp_path / "FormBenchmark.txt"
    path.write_text("\n".join([*lines, f"c = {text}"]) + "\n")
    if abs(value) > 100:  # beyond the trail's range: only the parsing is tested
        from bikerider.parameters import parse_value

        assert parse_value(text).nominal == value
        return
    assert WhippleParameters.from_file(path)["c"] == value


def test_meijaard2007_parameter_sets_match_its_model():
    """BicycleParameters' bundled dictionaries (with 'v'), as parameter sets and as
    plain dicts; eigenvalues against its Meijaard2007Model."""
    names = [n for n in dir(parameter_dicts) if n.startswith("meijaard2007_")]
    assert len(names) >= 2
    for name in names:
        values = getattr(parameter_dicts, name)
        pset = Meijaard2007ParameterSet(values, True)
        p = WhippleParameters.from_bicycleparameters(pset)
        assert p.unused == {"v": values["v"]}
        assert WhippleParameters.from_bicycleparameters(values) == p
        model, theirs = WhippleModel(p), Meijaard2007Model(pset)
        for speed in SPEEDS:
            want, _ = theirs.calc_eigen(v=speed)
            np.testing.assert_allclose(
                model.eigenvalues(speed), sorted_eigs(np.asarray(want)), rtol=0, atol=1e-10
            )


def test_28_name_dict_of_ufloats():
    from uncertainties import ufloat

    bench = WhippleParameters.benchmark().as_dict()
    values = {k: ufloat(v, 0.01 * abs(v)) for k, v in bench.items()}
    values["IRzz"] = ufloat(bench["IRxx"] + 1e-4, 1e-3)
    values["IFzz"] = ufloat(bench["IFxx"], 0.0)
    p = WhippleParameters.from_bicycleparameters(values)
    assert p == WhippleParameters.benchmark()
    assert set(p.unused) == {"IRzz", "IFzz"}
    values["IFzz"] = ufloat(bench["IFxx"] * 1.5, 1e-3)
    with pytest.raises(ValueError, match="'IFzz'.*differs from 'IFxx'"):
        WhippleParameters.from_bicycleparameters(values)
    with pytest.raises(ValueError, match="unknown parameter 'IRzzz'"):
        WhippleParameters.from_bicycleparameters({**bench, "IRzzz": 1.0})
    with pytest.raises(TypeError, match="from_bicycleparameters needs"):
        WhippleParameters.from_bicycleparameters(42)


def test_parameter_set_yaml_layout():
    path = Path(bp.__file__).parent / "tests/parameter_sets/benchmark-benchmark.yml"
    p = WhippleParameters.from_file(path)
    assert p.as_dict() == pytest.approx(WhippleParameters.benchmark().as_dict(), abs=0)
    assert p.unused == {"v": 5.0}


def test_parameter_set_yaml_of_another_parameterization_is_refused(tmp_path):
    path = tmp_path / "principal.yml"
    path.write_text("parameterization: principal\nvalues:\n  w: 1.0\n")
    with pytest.raises(ValueError, match="parameterization 'principal' is not the benchmark"):
        WhippleParameters.from_file(path)


def test_no_hard_import_of_bicycleparameters():
    code = (
        "import sys, bikerider; "
        "print('bicycleparameters' in sys.modules, 'uncertainties' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


@pytest.mark.parametrize("path", FILES, ids=NAMES)
def test_every_shipped_bicycle_through_the_cli(path):
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "bikerider",
            "eig",
            "--parameters",
            str(path),
            "--speeds",
            "0.5:10:3",
            "--json",
        ],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    got = np.array(json.loads(run.stdout)["eigenvalues"])
    got = got[..., 0] + 1j * got[..., 1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ParameterWarning)
        want = WhippleModel(path).eigenvalues(np.linspace(0.5, 10, 3))
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


# The two-mass-skate bicycle (Kooijman et al. 2011).

TMS = DATA / "TmsBenchmark.txt"


def test_two_mass_skate_matches_the_reference():
    model = WhippleModel(TMS)
    speeds = np.linspace(0.0, 10.0, 41)
    np.testing.assert_allclose(
        model.eigenvalues(speeds), ref.eigenvalues(model.parameters, speeds), rtol=0, atol=1e-12
    )
    # BicycleParameters divides by the radii; in the limit of vanishing radii
    # (with zero spin inertia) its canonical matrices are those of the TMS.
    vanishing = {**model.parameters, "rR": 1e-300, "rF": 1e-300}
    for speed in SPEEDS:
        np.testing.assert_allclose(
            model.eigenvalues(speed), _bp_eigenvalues(vanishing, speed), rtol=0, atol=1e-12
        )
    speeds_found = model.critical_speeds()
    assert speeds_found.capsize is None
    start, stop = speeds_found.stable_speed_range
    assert stop is None  # self-stable at every speed above the weave speed
    assert start == pytest.approx(ref.critical_speeds(model.parameters)["weave"], abs=1e-9)


def test_two_mass_skate_speeds_cli_prints_a_stable_range():
    run = subprocess.run(
        [sys.executable, "-m", "bikerider", "speeds", "--parameters", str(TMS), "--json"],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    assert out["weave_speed"] == pytest.approx(
        ref.critical_speeds(WhippleModel(TMS).parameters)["weave"], abs=1e-9
    )
    assert math.isfinite(out["weave_speed"])


def test_zero_radius_needs_zero_spin_inertia():
    tms = WhippleModel(TMS).parameters
    with pytest.raises(ValueError, match="'rR' = 0 needs 'IRyy' = 0"):
        tms.replace(IRyy=0.01, IRxx=0.01)
    with pytest.raises(ValueError, match="rR' = 0 must be positive for the extended and detailed"):
        bikerider.ExtendedModel(tms)
    with pytest.raises(ValueError, match="rR' = 0 must be positive for the extended and detailed"):
        bikerider.DetailedModel(tms)
