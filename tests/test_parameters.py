"""Parameter sets, parameter files and the errors bad input gets."""

from __future__ import annotations

import json
import math
import os
import pickle
import subprocess
import sys

import numpy as np
import pytest

from bikerider import (
    PARAMETER_NAMES,
    DetailedModel,
    ExtendedModel,
    ParameterWarning,
    TorsoParameters,
    Tyre,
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


# Hardening: absurd magnitudes, strict parsing, clear messages (each of these was
# accepted, hung, or gave a traceback or an unclear message before).


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        ({"rF": 1e-184}, "parameter 'rF' = 1e-184 must be 0 or within [0.001, 100] m"),
        ({"rR": 1e-300}, "parameter 'rR' = 1e-300 must be 0 or within [0.001, 100] m"),
        ({"g": 1e165}, "parameter 'g' = 1e+165 must be within [0.01, 100] m/s^2"),
        ({"w": 1e-9}, "parameter 'w' = 1e-9 must be within [0.001, 100] m"),
        ({"mB": 1e308}, "parameter 'mB' = 1e+308 must be 0 or within [1e-6, 10000] kg"),
        ({"xB": -1e10}, "parameter 'xB' = -10000000000 must have a magnitude of at most 100 m"),
        ({"IBxx": 1e30}, "parameter 'IBxx' = 1e+30 must have a magnitude of at most"),
    ],
)
def test_absurd_magnitudes_are_refused_with_the_range(change, needle):
    with pytest.raises(ValueError) as error:
        WhippleModel({**BENCH, **change})
    assert needle in str(error.value)


def test_absurd_tyre_and_torso_values_are_refused():
    tyre = {**Tyre.default().as_dict(), "relaxation_length": 1e-300}
    with pytest.raises(ValueError, match=r"relaxation_length' = 1e-300 must be within \[1e-6"):
        DetailedModel(tyres=tyre)
    with pytest.raises(ValueError, match=r"'tyres.front.relaxation_length' = 1e-300 must be"):
        DetailedModel(tyres={"front": tyre})
    with pytest.raises(ValueError, match=r"unknown parameter 'grip\\n'"):
        DetailedModel(tyres={"rear": {**Tyre.default().as_dict(), "grip\n": 1.0}})
    with pytest.raises(ValueError, match="torso.stiffness' = 1e\\+300"):
        ExtendedModel(torso={**TorsoParameters.default().as_dict(), "stiffness": 1e300})


def _write_benchmark(path, suffix, **changes):
    values = {**BENCH, **changes}
    if suffix == ".json":
        path.write_text(json.dumps(values))
    elif suffix == ".yaml":
        path.write_text("".join(f"{k}: {v!r}\n" for k, v in values.items()))
    elif suffix == ".toml":
        path.write_text("".join(f"{k} = {v!r}\n" for k, v in values.items()))
    else:
        path.write_text("".join(f"{k} = {v!r}+/-0.0\n" for k, v in values.items()))


@pytest.mark.parametrize(
    "command",
    [["eig"], ["speeds"], ["tf", "--input", "steer_torque", "--output", "roll", "--speed", "4"]],
)
def test_cli_refuses_absurd_files_quickly(tmp_path, command):
    path = tmp_path / "tiny.json"
    _write_benchmark(path, ".json", rF=1e-184)
    run = subprocess.run(
        [sys.executable, "-m", "bikerider", *command, "--parameters", str(path)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert run.returncode == 2
    assert "rF' = 1e-184" in run.stderr and "tiny.json" in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize(
    ("name", "text", "needle"),
    [
        ("dup.json", '{"w": 1.02, "w": 1.5}', "duplicate key 'w'"),
        ("dup.yaml", "w: 1.02\nc: 0.08\nw: 1.5\n", "duplicate key 'w' (line 3)"),
        ("dup.toml", "w = 1.02\nw = 1.5\n", "bad parameter file"),
        ("dup.txt", "w = 1.02\nc = 0.08\nw = 1.5\n", "line 3: duplicate parameter 'w'"),
        ("digits.json", '{"mB": "٨٥"}', "parameter 'mB' must be a number, got '٨٥'"),
        ("digits.yaml", "mB: ８５\n", "parameter 'mB' must be a number, got '８５'"),
        ("digits.txt", "mB = ８５\n", "parameter 'mB': '８５' is not a number"),
        ("group.yaml", "mB: 8_5\n", "'8_5' (line 1) is not a decimal number"),
        ("group.toml", "mB = 8_5\n", "line 1: '8_5' is not a decimal number"),
        ("group.txt", "mB = 8_5\n", "'8_5' is not a number"),
        ("hex.toml", "mB = 0x55\n", "'0x55' is not a decimal number"),
        ("inline.toml", "tyres = {rear = {relaxation_length = 1_0}}\n", "'1_0' is not a decimal"),
        (
            # Nine levels of nine aliases: a value whose full repr has 9**9 items.
            "laughs.yaml",
            "mB: [&a [1, 1, 1, 1, 1, 1, 1, 1, 1], "
            + ", ".join(
                f"&{c} [{', '.join([f'*{p}'] * 9)}]"
                for p, c in zip("abcdefgh", "bcdefghi", strict=True)
            )
            + "]\n",
            "parameter 'mB' must be a number, got [[1, 1, 1, 1, 1, 1, ...]",
        ),
        ("sexagesimal.yaml", "mB: 1:25\n", "'1:25' (line 1) is not a decimal number"),
        ("string.json", '{"mB": "85"}', "parameter 'mB' must be a number, got '85'"),
        ("string.toml", 'mB = "85"\n', "parameter 'mB' must be a number, got '85'"),
        ("bool.json", '{"mB": true}', "parameter 'mB' must be a number, got True"),
        ("bool.yaml", "mB: yes\n", "parameter 'mB' must be a number, got True"),
        ("null.json", '{"mB": null}', "parameter 'mB' must be a number, got None"),
        ("rear.json", '{"tyres": {"rear": 5}}', "tyres.rear must be a table"),
        (
            "tyre.json",
            '{"tyres": {"rear": {"cornering_stiffness": 11.5, "camber_stiffness": 0.57, '
            '"relaxation_length": 0.175, "grip": 1}}}',
            "unknown parameter 'grip'",
        ),
        ("deep.json", '{"tyres": {"rear": {"x": {"y": 1}}}}', "nested too deeply"),
        ("nest.json", "[" * 100_000 + "]" * 100_000, "bad parameter file"),
    ],
)
def test_strict_parsing(tmp_path, name, text, needle):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ValueError) as error:
        WhippleModel(path)
    message = str(error.value)
    assert needle in message and name in message, message
    assert "\n" not in message


def test_toml_with_990_nested_tables(tmp_path):
    path = tmp_path / "deep.toml"
    path.write_text("[" + ".".join(f"t{k}" for k in range(990)) + "]\nw = 1\n")
    with pytest.raises(ValueError, match="deep.toml"):
        WhippleModel(path)


@pytest.mark.parametrize("suffix", [".json", ".yaml", ".toml", ".txt"])
def test_byte_order_mark_is_accepted(tmp_path, suffix):
    path = tmp_path / f"bom{suffix}"
    _write_benchmark(path, suffix)
    path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())
    assert WhippleParameters.from_file(path).as_dict() == BENCH


@pytest.mark.parametrize("suffix", [".json", ".yaml", ".toml", ".txt"])
def test_non_utf8_files_name_the_file(tmp_path, suffix):
    path = tmp_path / f"latin1{suffix}"
    _write_benchmark(path, suffix)
    path.write_bytes(path.read_bytes() + "# Größe\n".encode("latin-1"))
    with pytest.raises(ValueError, match=f"'{path}' is not UTF-8 text: byte 0xf6"):
        WhippleParameters.from_file(path)


def test_directory_and_fifo_get_a_correct_message(tmp_path):
    with pytest.raises(ValueError, match="is a directory, not a file"):
        WhippleModel(tmp_path)
    if not hasattr(os, "mkfifo"):
        return
    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)
    # Opening a FIFO with no writer would block: the check must not open it.
    with pytest.raises(ValueError, match="is not a regular file"):
        WhippleModel(fifo)
    run = subprocess.run(
        [sys.executable, "-m", "bikerider", "eig", "--parameters", str(fifo)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert run.returncode == 2 and "is not a regular file" in run.stderr


def test_every_table_is_validated_whatever_the_model(tmp_path):
    path = tmp_path / "bike.json"
    path.write_text(json.dumps({"bicycle": BENCH, "tyres": {"rear": 5}}))
    for command in ("eig", "speeds"):
        run = subprocess.run(
            [sys.executable, "-m", "bikerider", command, "--parameters", str(path)],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert run.returncode == 2 and "tyres.rear must be a table" in run.stderr
    with pytest.raises(ValueError, match="tyres.rear must be a table"):
        ExtendedModel.from_file(path)


def test_wrong_argument_types_raise_type_error_naming_them():
    with pytest.raises(TypeError, match="parameters must be .* got int 42"):
        WhippleModel(42)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="tyres must be .* got int 5"):
        DetailedModel(tyres=5)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="torso must be .* got str 'tall'"):
        ExtendedModel(torso="tall")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="rear_frame must be"):
        ExtendedModel(rear_frame=3.0)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="WhippleParameters needs a mapping"):
        WhippleParameters([1, 2])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="parameter 'mB' must be a number, got None"):
        WhippleParameters({**BENCH, "mB": None})
    with pytest.raises(ValueError, match="tyres.rear must be a table"):
        DetailedModel(tyres={"rear": 5})


def test_huge_values_are_cut_in_messages(tmp_path):
    huge = "9" * 50_000_000
    with pytest.raises(ValueError) as error:
        WhippleParameters({**BENCH, "mB": huge})
    assert len(str(error.value)) < 200 and "..." in str(error.value)
    path = tmp_path / "huge.json"
    path.write_text(json.dumps({**BENCH, "mB": "x" * 2_000_000}))
    with pytest.raises(ValueError) as error:
        WhippleParameters.from_file(path)
    assert len(str(error.value)) < 400 and "huge.json" in str(error.value)
    with pytest.raises(ValueError, match="parameter 'mB' = 1e\\+308 must"):
        WhippleParameters({**BENCH, "mB": 1e308})


def test_triangle_inequality_is_a_warning_unless_strict():
    with pytest.warns(ParameterWarning, match="inertia tensor IH breaks the triangle inequality"):
        p = WhippleParameters({**BENCH, "IHyy": 1.0})
    assert p["IHyy"] == 1.0
    with pytest.raises(ValueError, match="IH breaks the triangle inequality.*strict"):
        WhippleParameters({**BENCH, "IHyy": 1.0}, strict=True)
    with pytest.warns(ParameterWarning, match="inertia tensor IR breaks"):
        WhippleParameters({**BENCH, "IRyy": 0.2})


def test_cli_warns_and_runs_on_a_tensor_breaking_the_triangle_inequality(tmp_path):
    path = tmp_path / "tri.json"
    path.write_text(json.dumps({**BENCH, "IByy": 40.0}))
    run = subprocess.run(
        [sys.executable, "-m", "bikerider", "speeds", "--parameters", str(path), "--json"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert run.returncode == 0, run.stderr
    assert "ParameterWarning" in run.stderr and "IB breaks the triangle" in run.stderr
    json.loads(run.stdout)


def test_pickle_keeps_unused_names_and_warns_once(tmp_path, recwarn):
    extra = "IGxx = 0.0497+/-0.0002\nv = 5.0\n"
    text = "".join(f"{k} = {v!r}+/-0.0\n" for k, v in {**BENCH, "IHyy": 1.0}.items()) + extra
    path = tmp_path / "ExtraBenchmark.txt"
    path.write_text(text)
    with pytest.warns(ParameterWarning):
        p = WhippleParameters.from_file(path)
    recwarn.clear()
    q = pickle.loads(pickle.dumps(p))
    assert q == p and q.unused == {"IGxx": 0.0497, "v": 5.0}
    assert not [w for w in recwarn if issubclass(w.category, ParameterWarning)]
