"""Shared fixtures and hypothesis strategies."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

DATA = Path(__file__).parent / "data"

settings.register_profile(
    "default", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "thorough", max_examples=500, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))


@pytest.fixture(scope="session")
def published() -> dict[str, Any]:
    """Meijaard et al. (2007) benchmark values (source named in the file)."""
    return json.loads((DATA / "meijaard2007_benchmark.json").read_text())


def _body_inertia(draw: Any, prefix: str, scale: float) -> dict[str, float]:
    """An inertia tensor with the xz-plane symmetry of the benchmark: principal
    moments (a+b, b+c, a+c) always satisfy the triangle inequality; a rotation
    about y by theta gives Ixx, Izz and Ixz."""
    a, b, c = (draw(st.floats(0.05, 1.0)) * scale for _ in range(3))
    p1, p2, p3 = a + b, b + c, a + c
    theta = draw(st.floats(-math.pi / 2, math.pi / 2))
    cos, sin = math.cos(theta), math.sin(theta)
    return {
        f"{prefix}xx": p1 * cos**2 + p3 * sin**2,
        f"{prefix}yy": p2,
        f"{prefix}zz": p1 * sin**2 + p3 * cos**2,
        f"{prefix}xz": (p1 - p3) * sin * cos,
    }


@st.composite
def whipple_parameters(draw: Any) -> dict[str, float]:
    """Random, physically valid benchmark parameter sets around real bicycles."""
    p: dict[str, float] = {
        "w": draw(st.floats(0.8, 1.3)),
        "c": draw(st.floats(0.0, 0.15)),
        "lam": draw(st.floats(0.05, 0.5)),
        "g": 9.81,
        "rR": draw(st.floats(0.2, 0.45)),
        "rF": draw(st.floats(0.2, 0.45)),
        "mR": draw(st.floats(0.5, 5.0)),
        "mF": draw(st.floats(0.5, 5.0)),
        "xB": draw(st.floats(0.1, 0.7)),
        "zB": draw(st.floats(-1.3, -0.5)),
        "mB": draw(st.floats(30.0, 120.0)),
        "xH": draw(st.floats(0.75, 1.1)),
        "zH": draw(st.floats(-0.9, -0.4)),
        "mH": draw(st.floats(1.0, 8.0)),
    }
    for wheel in ("R", "F"):
        ixx = 0.5 * p[f"m{wheel}"] * p[f"r{wheel}"] ** 2 * draw(st.floats(0.6, 1.0))
        p[f"I{wheel}xx"] = ixx
        p[f"I{wheel}yy"] = ixx * draw(st.floats(1.0, 2.0))
    p.update(_body_inertia(draw, "IB", 5.0))
    p.update(_body_inertia(draw, "IH", 0.1))
    return p


def sorted_eigs(values: np.ndarray) -> np.ndarray:
    return values[np.lexsort((values.imag, values.real))]
