"""The nonlinear bicycle's generated code is what its symbolic derivation produces today."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("sympy")

ROOT = Path(__file__).resolve().parent.parent


def test_generated_nonlinear_code_is_current():
    proc = subprocess.run(
        [sys.executable, str(ROOT / "derivation" / "derive_nonlinear.py"), "--check"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
