"""The montecarlo command's heat map, its tables' metadata and Dask from the
command line (--scheduler): same numbers as a local run."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import bikerider
from bikerider import montecarlo

STUDY = """\
plant: whipple
manoeuvre: {kind: curve_entry, straight: 5.0, clothoid: 5.0, arc_time: 2.0}
speed: [3.0, 5.0]
rider:
  perception_delay: {uniform: [0.05, 0.4]}
  prediction: false
"""


def cli(*args, cwd, check=True):
    done = subprocess.run(
        [sys.executable, "-m", "bikerider", "montecarlo", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
    )
    if check:
        assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    return done


@pytest.fixture
def study(tmp_path):
    path = tmp_path / "study.yaml"
    path.write_text(STUDY, encoding="utf-8")
    return path


def test_the_summary_names_plant_internal_model_and_integrator(tmp_path):
    text = cli("--n", "8", cwd=tmp_path).stdout
    assert "plant: detailed (torso, slipping tyres)" in text
    assert "nominal bicycle (internal_model: fixed)" in text
    assert "exact at 0.01 s" in text


def test_a_heat_map_over_delay_and_speed(tmp_path, study):
    pytest.importorskip("matplotlib")
    done = cli("--study", str(study), "--n", "40", "--heatmap", "hm.png", cwd=tmp_path)
    assert "heat map written to hm.png" in done.stdout
    assert (tmp_path / "hm.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_heat_map_needs_two_varying_inputs_and_writes_nothing_else(tmp_path):
    pytest.importorskip("matplotlib")
    (tmp_path / "one.yaml").write_text("plant: whipple\nspeed: [3.0, 5.0]\n", encoding="utf-8")
    done = cli(
        "--study",
        "one.yaml",
        "--n",
        "4",
        "--heatmap",
        "hm.png",
        "--out",
        "t.csv",
        cwd=tmp_path,
        check=False,
    )
    assert done.returncode == 2
    assert "--heatmap" in done.stderr and "fewer than two" in done.stderr
    assert not (tmp_path / "hm.png").exists() and not (tmp_path / "t.csv").exists()


@pytest.mark.parametrize("suffix", [".csv", ".npz", ".parquet"])
def test_every_table_carries_study_seed_and_version(tmp_path, study, suffix):
    if suffix == ".parquet":
        pd = pytest.importorskip("pandas")
        pytest.importorskip("pyarrow")
    cli("--study", str(study), "--n", "6", "--seed", "9", "--out", f"t{suffix}", cwd=tmp_path)
    path = tmp_path / f"t{suffix}"
    if suffix == ".csv":
        first = path.read_text(encoding="utf-8").splitlines()[0]
        assert first.startswith("# metadata: ")
        meta = json.loads(first[len("# metadata: ") :])
    elif suffix == ".npz":
        meta = json.loads(str(np.load(path)["metadata"]))
    else:
        meta = pd.read_parquet(path).attrs
    assert meta["bikerider_version"] == bikerider.__version__
    assert meta["n"] == meta["finished"] == 6 and meta["complete"] is True
    assert meta["study"]["speed"] == [3.0, 5.0]
    # The metadata reproduces the table.
    again = montecarlo.run(meta["study"], n=meta["n"], root_seed=meta["root_seed"])
    if suffix == ".npz":
        np.testing.assert_array_equal(
            np.load(path)["max_lateral_deviation"], again.table["max_lateral_deviation"]
        )


def test_a_dask_scheduler_from_the_command_line_gives_the_local_numbers(tmp_path, study):
    distributed = pytest.importorskip("distributed")
    local = json.loads(
        cli(
            "--study",
            str(study),
            "--n",
            "24",
            "--seed",
            "4",
            "--json",
            "--out",
            "l.npz",
            cwd=tmp_path,
        ).stdout
    )
    cluster = distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=True, dashboard_address=None
    )
    try:
        remote = json.loads(
            cli(
                "--study",
                str(study),
                "--n",
                "24",
                "--seed",
                "4",
                "--json",
                "--out",
                "r.npz",
                "--scheduler",
                cluster.scheduler_address,
                cwd=tmp_path,
            ).stdout
        )
    finally:
        cluster.close()
    assert remote["fell_fraction"] == local["fell_fraction"]
    a, b = np.load(tmp_path / "l.npz"), np.load(tmp_path / "r.npz")
    for name in ("max_lateral_deviation", "peak_roll", "rider.perception_delay"):
        assert a[name].tobytes() == b[name].tobytes(), name


def test_an_unreachable_scheduler_is_one_clear_error(tmp_path):
    pytest.importorskip("distributed")
    done = cli(
        "--n", "4", "--scheduler", "tcp://127.0.0.1:9", "--out", "t.csv", cwd=tmp_path, check=False
    )
    assert done.returncode == 2
    assert "--scheduler" in done.stderr and "cannot reach" in done.stderr
    assert not (tmp_path / "t.csv").exists()
