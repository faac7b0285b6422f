"""``bikerider handling``: the crossover rider's gains and handling quality per
speed, as a user runs it (the installed console script)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pytest

from bikerider import CrossoverRider, WhippleModel
from bikerider import crossover as cx


def run(*args: str) -> subprocess.CompletedProcess[str]:
    exe = shutil.which("bikerider")
    command = [exe] if exe else [sys.executable, "-m", "bikerider"]
    return subprocess.run([*command, *args], capture_output=True, text=True, timeout=120)


def test_json_gives_the_library_s_gains_metric_and_stability() -> None:
    result = run("handling", "--speeds", "4:6:3", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["plant"] == "whipple" and out["input"] == "steer"
    assert [row["speed"] for row in out["speeds"]] == [4.0, 5.0, 6.0]
    for row in out["speeds"]:
        assert row["error"] is None and row["stable"] is True
        want = CrossoverRider().design(WhippleModel(), row["speed"]).as_dict()
        assert row["gains"] == pytest.approx(want, rel=1e-14)
        hq = cx.handling_quality(WhippleModel(), row["speed"])
        assert row["peak"] == pytest.approx(hq.peak, rel=1e-14)
        assert row["peak_frequency"] == pytest.approx(hq.peak_frequency, rel=1e-14)
        assert row["level"] == hq.level
    assert [row["level"] for row in out["speeds"]] == [2, 1, 1]


def test_a_failing_speed_is_reported_and_the_others_printed() -> None:
    result = run("handling", "--speeds", "2:5:2", "--json")
    assert result.returncode == 0, result.stderr
    rows = json.loads(result.stdout)["speeds"]
    assert rows[0]["error"].startswith("speed = 2 m/s admits no crossover-rider roll_rate gain")
    assert "gains" not in rows[0]
    assert rows[1]["error"] is None and rows[1]["level"] == 1
    text = run("handling", "--speeds", "2:5:2")
    assert text.returncode == 0, text.stderr
    assert "design failed: speed = 2 m/s" in text.stdout
    assert "   5.000" in text.stdout


def test_no_designable_speed_is_an_error() -> None:
    result = run("handling", "--speeds", "1:2:2")
    assert result.returncode == 2
    assert result.stderr.startswith("bikerider: error: no speed could be designed: speed = 1 m/s")
    assert result.stdout == ""


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("--input", "lean"), "invalid choice: 'lean'"),
        (("--plant", "tandem"), "invalid choice: 'tandem'"),
        (("--speeds", "2:10"), "invalid speeds '2:10'"),
        (("--parameters", "/nonexistent/bike.json"), "/nonexistent/bike.json"),
    ],
)
def test_bad_input_is_one_line_and_status_2(args, needle) -> None:
    result = run("handling", *args)
    assert result.returncode == 2
    assert needle in result.stderr and result.stderr.count("\n") == 1, result.stderr


def test_roll_input_and_plot(tmp_path) -> None:
    pytest.importorskip("matplotlib")
    figure = tmp_path / "hqm.png"
    result = run("handling", "--input", "roll", "--speeds", "6:8:2", "--plot", str(figure))
    assert result.returncode == 0, result.stderr
    assert figure.stat().st_size > 10_000
    assert f"plot written to {figure}" in result.stdout
    lines = [line for line in result.stdout.splitlines() if line.startswith("   6.000")]
    assert lines and lines[0].split()[1] == "1"  # delta = 1 with roll input
