"""The mutation check of the physics tests (``scripts/mutation_check.py``), in the
test command: every deliberate physics error in ``tests/physics_mutations.py``
must fail a physics test on the NumPy reference. Prints the table."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_every_physics_mutation_is_caught(capsys: pytest.CaptureFixture) -> None:
    proc = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "mutation_check.py"), "--json"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert proc.returncode in (0, 1), proc.stdout + proc.stderr
    try:
        table = json.loads(proc.stdout)
    except json.JSONDecodeError:
        pytest.fail(proc.stdout + proc.stderr)
    rows = table["mutations"]
    with capsys.disabled():
        print(f"\nmutation check ({table['seconds']:.0f} s):")
        for r in rows:
            by = f"{r['by']} ({r['message']})" if r["caught"] else "-"
            print(f"  {'caught' if r['caught'] else 'MISSED'}  {r['mutation']}: {by}")
    # At least the eleven errors of issue 12.
    assert len(rows) >= 11
    missed = [r["mutation"] for r in rows if not r["caught"]]
    assert not missed, f"mutations no physics test catches: {missed}"
