"""Parameter sets, parameter files and the errors bad input gets."""

from __future__ import annotations

import json
import math
import pickle

import numpy as np
import pytest

from bikerider import (
    PARAMETER_NAMES,
    TorsoParameters,
    WhippleModel,
    WhippleParameters,
    read_parameter_file,
)

from conftest import DATA

BENCH = WhippleParameters.benchmark().as_dict()


def test_names_are_the_26_benchmark_names():
    assert PARAMETER_NAMES == tuple(
        "w c lam g rR mR IRxx IRyy xB zB mB IBxx IByy IBzz IBxz "
        "xH zH mH IHxx IHyy IHzz IHxz rF mF IFxx IFyy".split()
    )


@pytest.mark.parametrize("suffix", [".json", ".yaml", ".toml", ".txt"])
def test_round_trip_through_every_format(tmp_path, suffix):
    path = tmp_path / f"bike{suffix}"
    WhippleParameters.benchmark().to_file(path)
    assert WhippleParameters.from_file(path).as_dict() == BENCH


def test_structured_file_with_bicycle_table(tmp_path):
    path = tmp_path / "bike.json"
    torso = TorsoParameters.default().as_dict()
    path.write_text(json.dumps({"bicycle": BENCH, "torso": torso}))
    tables = read_parameter_file(path)
    assert set(tables) == {"bicycle", "torso"}
    assert WhippleParameters.from_file(path).as_dict() == BENCH


def test_structured_toml_and_yaml(tmp_path):
    toml = tmp_path / "bike.toml"
    toml.write_text("[bicycle]\n" + "".join(f"{k} = {v!r}\n" for k, v in BENCH.items()))
    yaml = tmp_path / "bike.yaml"
    yaml.write_text("bicycle:\n" + "".join(f"  {k}: {v!r}\n" for k, v in BENCH.items()))
    assert WhippleParameters.from_file(toml).as_dict() == BENCH
    assert WhippleParameters.from_file(yaml).as_dict() == BENCH


def test_bicycleparameters_benchmark_txt_drops_uncertainties():
    p = WhippleParameters.from_file(DATA / "BenchmarkBenchmark.txt")
    assert p["mB"] == 85.0 and p["g"] == 9.81
    assert p["lam"] == pytest.approx(math.pi / 10, abs=1e-15)


def test_mapping_behaviour_replace_and_pickle():
    p = WhippleParameters.benchmark()
    assert len(p) == 26 and list(p) == list(PARAMETER_NAMES)
    q = p.replace(mB=90.0)
    assert q["mB"] == 90.0 and p["mB"] == 85.0
    assert pickle.loads(pickle.dumps(q)) == q
    model = WhippleModel(q)
    clone = pickle.loads(pickle.dumps(model))
    np.testing.assert_array_equal(clone.eigenvalues(3.0), model.eigenvalues(3.0))


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        ({"mB": -1.0}, "parameter 'mB' = -1 must be non-negative"),
        ({"w": math.nan}, "parameter 'w' = NaN must be finite"),
        ({"rF": math.inf}, "parameter 'rF' = inf must be finite"),
        ({"IBxx": -1.0}, "parameter 'IBxx' = -1 must be non-negative"),
        ({"IBxz": 6.0}, "inertia tensor IB is not positive semi-definite"),
        ({"lam": 2.0}, "parameter 'lam' = 2 must lie within"),
        ({"g": 0.0}, "parameter 'g' = 0 must be positive"),
        ({"mB": "heavy"}, "parameter 'mB' must be a number, got 'heavy'"),
    ],
)
def test_bad_values_raise_value_error_naming_them(change, needle):
    with pytest.raises(ValueError) as error:
        WhippleParameters({**BENCH, **change})
    assert needle in str(error.value)


def test_missing_and_unknown_names():
    without = {k: v for k, v in BENCH.items() if k != "IHxz"}
    with pytest.raises(ValueError, match="missing parameter 'IHxz'"):
        WhippleParameters(without)
    with pytest.raises(ValueError, match="unknown parameter 'IBxy'"):
        WhippleParameters({**BENCH, "IBxy": 0.0})


def test_singular_mass_matrix():
    # A front assembly without mass or inertia on a steer axis through the front
    # contact point: nothing resists steering, M[1, 1] = 0.
    p = {**BENCH, "c": 0.0, "mH": 0.0, "mF": 0.0, "IHxz": 0.0}
    p.update({k: 0.0 for k in ("IHxx", "IHyy", "IHzz", "IFxx", "IFyy")})
    with pytest.raises(ValueError, match="singular mass matrix"):
        WhippleModel(p)


@pytest.mark.parametrize(
    ("name", "text", "needle"),
    [
        ("bad.json", '{"w": 1.0,', "bad parameter file"),
        ("bad.yaml", "w: [1, 2\n", "bad parameter file"),
        ("bad.toml", "w = = 1\n", "bad parameter file"),
        ("bad.txt", "w 1.02\n", "line 1: expected 'name = value'"),
        ("bad2.txt", "w = abc+/-0.1\n", "line 1: parameter 'w': 'abc+/-0.1' is not a number"),
        ("list.json", "[1, 2]", "expected a mapping of parameters"),
        ("table.json", '{"bicycle": {"w": 1}, "engine": {"kW": 0.25}}', "unknown table 'engine'"),
        ("bike.csv", "w,1.02\n", "unknown format '.csv'"),
        ("text.json", '{"w": "abc"}', "parameter 'w' must be a number"),
    ],
)
def test_malformed_files_raise_value_error(tmp_path, name, text, needle):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(ValueError) as error:
        WhippleParameters.from_file(path)
    assert needle in str(error.value)
    assert "\n" not in str(error.value)


def test_missing_file(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        WhippleParameters.from_file(tmp_path / "nope.json")


def test_model_accepts_path_mapping_or_none(tmp_path):
    path = tmp_path / "b.json"
    WhippleParameters.benchmark().to_file(path)
    for source in (None, path, str(path), BENCH, WhippleParameters(BENCH)):
        assert WhippleModel(source).parameters.as_dict() == BENCH


def test_bad_speeds_raise_value_error():
    model = WhippleModel()
    with pytest.raises(ValueError, match="speed = NaN m/s must be finite"):
        model.eigenvalues([1.0, math.nan])
    with pytest.raises(ValueError, match="speeds must be a scalar or a 1-D array"):
        model.eigenvalues(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="speed search"):
        model.critical_speeds(min_speed=5.0, max_speed=1.0)
