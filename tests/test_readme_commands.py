"""Every command line the README shows runs as written (exit 0, no traceback),
with the repository's sample files in place of the reader's own: bike.txt is a
bicycle without a rider (BicycleParameters' Balanceassistv1), benchmark.txt the
benchmark bicycle with its rigid rider."""

from __future__ import annotations

import json
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data"


def readme_commands() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    commands = []
    for block in re.findall(r"```sh\n(.*?)```", text, re.S):
        for line in block.splitlines():
            line = line.split("  #")[0].strip()
            if line.startswith("bikerider "):
                commands.append(line)
    return commands


def test_the_readme_shows_commands():
    assert len(readme_commands()) >= 10


@pytest.mark.parametrize("command", readme_commands())
def test_readme_command_runs(command, tmp_path):
    pytest.importorskip("matplotlib")
    pytest.importorskip("yaml")
    bench = json.loads(json.dumps(dict(__import__("bikerider").WhippleParameters.benchmark())))
    (tmp_path / "bike.yaml").write_text(
        "".join(f"{k}: {v!r}\n" for k, v in bench.items()), encoding="utf-8"
    )
    (tmp_path / "study.yaml").write_text(
        "manoeuvre: {kind: curve_entry, straight: 5.0, clothoid: 5.0, arc_time: 2.0}\n"
        "speed: [3.0, 5.0]\n"
        "rider:\n  perception_delay: {uniform: [0.05, 0.4]}\n"
        "n: 40\n",
        encoding="utf-8",
    )
    files = {
        "bike.txt": str(DATA / "Balanceassistv1Benchmark.txt"),
        "benchmark.txt": str(DATA / "BenchmarkBenchmark.txt"),
    }
    args = [files.get(a, a) for a in shlex.split(command)]
    done = subprocess.run(
        [sys.executable, "-m", "bikerider", *args[1:]],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, (command, done.stderr[-2000:])
    assert "Traceback" not in done.stderr, done.stderr[-2000:]
    if "--json" in args:
        json.loads(done.stdout)
    for option in ("--plot", "--out"):
        if option in args:
            written = tmp_path / args[args.index(option) + 1]
            assert written.exists() and (written.is_dir() or written.stat().st_size > 0)
