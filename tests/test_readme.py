"""The README's Python tour runs as written (with the repository's sample
BicycleParameters file in place of the reader's own)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_readme_tour_runs():
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = re.search(r"```python\n(.*?)```", text, re.S)
    assert block, "the README has a Python tour"
    data = ROOT / "tests" / "data"
    code = (
        block.group(1)
        .replace('"MyBikeBenchmark.txt"', repr(str(data / "BenchmarkBenchmark.txt")))
        .replace('"Balanceassistv1Benchmark.txt"', repr(str(data / "Balanceassistv1Benchmark.txt")))
    )
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    assert abs(namespace["speeds"].weave - 4.29238253634111) < 1e-9
    assert namespace["tf"].rhp_zeros.size == 1
    assert not namespace["run"].metrics.fell
