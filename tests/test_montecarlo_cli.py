"""``bikerider montecarlo``, run as a user runs it: the installed console script."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

STUDY = """\
manoeuvre: {kind: curve_entry, straight: 4.0, clothoid: 4.0, arc_time: 1.0}
rider:
  perception_delay: {uniform: [0.05, 0.4]}
  neuromuscular_frequency: {uniform: [15.0, 40.0]}
bicycle:
  mass: {uniform: [-0.1, 0.1]}
simulation: {dt: 0.01, integrator: exact}
"""


def run(*args: str) -> subprocess.CompletedProcess[str]:
    exe = shutil.which("bikerider")
    command = [exe] if exe else [sys.executable, "-m", "bikerider"]
    return subprocess.run([*command, *args], capture_output=True, text=True, timeout=300)


@pytest.fixture
def study_file(tmp_path):
    path = tmp_path / "study.yaml"
    path.write_text(STUDY)
    return path


def test_json_summary_is_strict_and_complete(study_file, tmp_path):
    out = tmp_path / "table.npz"
    result = run(
        "montecarlo",
        "--study",
        str(study_file),
        "--n",
        "12",
        "--seed",
        "3",
        "--json",
        "--threads",
        "2",
        "--out",
        str(out),
    )
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout, parse_constant=lambda c: pytest.fail(c))
    assert summary["n"] == 12 and summary["complete"] is True
    fell = summary["fell_fraction"]
    assert fell["low"] <= fell["estimate"] <= fell["high"]
    assert summary["invalid_draws"] == 0
    assert summary["samples_per_second"] > 0
    assert set(summary["quantiles"]["max_lateral_deviation"]) == {"0.05", "0.5", "0.95"}
    assert summary["quantiles"]["fall_time"]["0.5"] is None  # nobody fell: NaN → null
    table = np.load(out)
    assert table["max_lateral_deviation"].shape == (12,)
    # The same seed gives the same numbers from the command line and from Python.
    from bikerider import montecarlo

    again = montecarlo.run(montecarlo.load_study(study_file), n=12, rng=3, progress=False)
    assert (
        again.table["max_lateral_deviation"].tobytes() == table["max_lateral_deviation"].tobytes()
    )


def test_csv_plot_and_plant_override(study_file, tmp_path):
    pytest.importorskip("matplotlib")
    csv, png = tmp_path / "t.csv", tmp_path / "h.png"
    result = run(
        "montecarlo",
        "--study",
        str(study_file),
        "--n",
        "4",
        "--plant",
        "extended",
        "--out",
        str(csv),
        "--plot",
        str(png),
    )
    assert result.returncode == 0, result.stderr
    assert "fall probability" in result.stdout
    # After the metadata comment line (pandas: read_csv(path, comment="#")).
    lines = csv.read_text().splitlines()
    assert lines[0].startswith("# metadata: ")
    header = lines[1].split(",")
    assert header[:3] == ["index", "status", "fell"]
    assert png.stat().st_size > 1000


@pytest.mark.parametrize(
    ("args", "text"),
    [
        (["--n", "0"], "--n"),
        (["--seed", "-1"], "seed"),
        (["--out", "table.xlsx"], "unknown format"),
    ],
)
def test_bad_arguments_get_one_line(study_file, args, text):
    result = run("montecarlo", "--study", str(study_file), "--n", "2", *args)
    assert result.returncode == 2
    assert text in result.stderr and "Traceback" not in result.stderr


def test_bad_study_file_names_the_key(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"rider": {"perception_delay": {"normal": [0.1, -1]}}}))
    result = run("montecarlo", "--study", str(bad))
    assert result.returncode == 2
    assert "negative standard deviation" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_parquet_table(study_file, tmp_path):
    pd = pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    out = tmp_path / "t.parquet"
    result = run("montecarlo", "--study", str(study_file), "--n", "3", "--out", str(out))
    assert result.returncode == 0, result.stderr
    frame = pd.read_parquet(out)
    assert len(frame) == 3 and "rider.perception_delay" in frame.columns
