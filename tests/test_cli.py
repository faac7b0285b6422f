"""The command line, run as a user runs it: the installed console script."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pytest

from bikerider import WhippleParameters

from conftest import DATA


def run(*args: str) -> subprocess.CompletedProcess[str]:
    exe = shutil.which("bikerider")
    command = [exe] if exe else [sys.executable, "-m", "bikerider"]
    return subprocess.run([*command, *args], capture_output=True, text=True, timeout=120)


def test_speeds_json_prints_published_values(published):
    result = run("speeds", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["weave_speed"] == pytest.approx(published["weave_speed"], abs=1e-9)
    assert out["capsize_speed"] == pytest.approx(published["capsize_speed"], abs=1e-9)
    assert out["stable_speed_ranges"] == [pytest.approx([out["weave_speed"], out["capsize_speed"]])]


def test_eig_json_prints_published_table(published):
    result = run("eig", "--speeds", "0:10:11", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["model"] == "whipple"
    assert out["speeds"] == [float(v) for v in range(11)]
    assert len(out["eigenvalues"]) == 11
    for row, published_row in zip(out["eigenvalues"], published["eigenvalues"], strict=True):
        values = [complex(re, im) for re, im in row]
        assert [(z.real, z.imag) for z in values] == sorted((z.real, z.imag) for z in values)
        want = [complex(x) for x in published_row["real"]]
        if published_row["pair"]:
            re, im = published_row["pair"]
            want += [complex(re, im), complex(re, -im)]
        for z in want:
            assert min(abs(z - g) for g in values) < 1e-10


@pytest.mark.parametrize("source", ["json", "txt"])
def test_eig_reads_parameter_files(tmp_path, source):
    if source == "json":
        path = tmp_path / "bike.json"
        path.write_text(json.dumps(WhippleParameters.benchmark().as_dict()))
    else:
        path = DATA / "BenchmarkBenchmark.txt"
    result = run("eig", "--parameters", str(path), "--speeds", "4:5:2", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["speeds"] == [4.0, 5.0]
    assert min(abs(re - 0.41325331521125) for re, _ in out["eigenvalues"][0]) < 1e-10


def test_human_readable_output():
    result = run("speeds")
    assert result.returncode == 0
    assert "weave speed:   4.2923825363 m/s" in result.stdout
    result = run("eig", "--speeds", "1:2:2")
    assert result.returncode == 0 and "v =   1.000 m/s" in result.stdout


def test_eig_plot_writes_png(tmp_path):
    pytest.importorskip("matplotlib")
    path = tmp_path / "eig.png"
    result = run("eig", "--plot", str(path))
    assert result.returncode == 0, result.stderr
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _bad_file(tmp_path, name: str, content: dict | str) -> str:
    path = tmp_path / name
    path.write_text(content if isinstance(content, str) else json.dumps(content))
    return str(path)


BENCH = WhippleParameters.benchmark().as_dict()


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["eig", "--speeds", "0:10"], "invalid speeds '0:10'"),
        (["eig", "--speeds", "a:b:c"], "invalid speeds 'a:b:c'"),
        (["eig", "--speeds", "0:10:0"], "N must be an integer from 1"),
        (["eig", "--speeds", "0:nan:3"], "START and STOP must be finite"),
        (["eig", "--model", "tricycle"], "invalid choice: 'tricycle'"),
        (["eig", "--parameters", "/nonexistent.json"], "does not exist"),
        (["speeds", "--max-speed", "-1"], "speed search range"),
    ],
)
def test_bad_arguments_exit_non_zero_with_one_line(args, needle):
    result = run(*args)
    assert result.returncode == 2
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert needle in lines[0] and "Traceback" not in result.stderr


@pytest.mark.parametrize(
    ("name", "content", "needle"),
    [
        ("missing.json", {k: v for k, v in BENCH.items() if k != "mB"}, "missing parameter 'mB'"),
        ("unknown.json", {**BENCH, "mX": 1.0}, "unknown parameter 'mX'"),
        ("negative.json", {**BENCH, "mF": -3.0}, "parameter 'mF' = -3 must be non-negative"),
        (
            "nan.yaml",
            "".join(f"{k}: {v}\n" for k, v in {**BENCH, "c": ".nan"}.items()),
            "'c' = NaN",
        ),
        (
            "inf.toml",
            "".join(f"{k} = {v}\n" for k, v in {**BENCH, "rR": "inf"}.items()),
            "'rR' = inf",
        ),
        ("pd.json", {**BENCH, "IBxz": 9.0}, "not positive semi-definite"),
        ("broken.json", '{"w": 1.02', "bad parameter file"),
        (
            "singular.json",
            {
                **BENCH,
                "c": 0.0,
                "mH": 0.0,
                "mF": 0.0,
                "IHxz": 0.0,
                "IHxx": 1e-100,
                "IHyy": 1e-100,
                "IHzz": 1e-100,
                "IFxx": 1e-100,
                "IFyy": 1e-100,
            },
            "singular mass matrix",
        ),
    ],
)
def test_bad_parameter_files_exit_non_zero_with_one_line(tmp_path, name, content, needle):
    path = _bad_file(tmp_path, name, content)
    for command in (["eig", "--json"], ["speeds", "--json"]):
        result = run(*command, "--parameters", path)
        assert result.returncode == 2, result.stdout
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and needle in lines[0], result.stderr
        assert "Traceback" not in result.stderr and "panicked" not in result.stderr


def test_tf_json_has_the_published_zero():
    result = run("tf", "--input", "steer_torque", "--output", "steer", "--speed", "4", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert set(out) >= {"poles", "zeros", "gain"}
    zeros = sorted(re for re, _ in out["zeros"])
    assert zeros == pytest.approx([-3.1347, 3.1347], abs=5e-5)
    assert len(out["poles"]) == 4 and out["minimum_phase"] is False


def test_controllability_json_shape():
    result = run("controllability", "--speeds", "1:5:3", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["speeds"] == [1.0, 3.0, 5.0]
    assert out["inputs"] == ["roll_torque", "steer_torque"]
    assert len(out["modes"]) == 3
    for row in out["modes"]:
        assert len(row) == 4
        for mode in row:
            assert len(mode["eigenvalue"]) == 2 and len(mode["angles_deg"]) == 2
            assert all(0.0 <= a <= 90.0 for a in mode["angles_deg"])


def test_report_writes_figures_and_summary(tmp_path):
    pytest.importorskip("matplotlib")
    result = run("report", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    text = (tmp_path / "report.md").read_text()
    assert "weave speed: 4.292383 m/s" in text and "**3.1347**" in text
    for name in ("eigenvalues", "zeros", "bode", "bandwidth", "controllability"):
        assert (tmp_path / f"{name}.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["tf", "--input", "lean_torque", "--output", "roll", "--speed", "4"], "lean_torque"),
        (["tf", "--input", "steer_torque", "--output", "pitch", "--speed", "4"], "pitch"),
        (["tf", "--input", "steer_torque", "--output", "roll", "--speed", "nan"], "speed"),
        (["controllability", "--horizon", "0"], "horizon"),
    ],
)
def test_analysis_commands_reject_bad_input(args, needle):
    result = run(*args)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], result.stderr
