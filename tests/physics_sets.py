"""Shared by the independent physics tests (``tests/test_physics_*.py``): random
valid bicycle–rider–tyre sets and the switch between the two implementations the
physics tests run against.

The physics tests hold a model against mechanics written out by hand, so they
can run on the Rust core and on the NumPy reference alike. The mutation check
(``scripts/mutation_check.py``) runs them on the reference only, with deliberate
errors put into its generated matrices, and requires each error to fail a test.
``BIKERIDER_PHYSICS_BACKENDS`` (comma-separated ``core``, ``reference``) selects
the implementations; both by default.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np
import pytest
from hypothesis import strategies as st

import bikerider
from bikerider.reference import detailed as ref_detailed
from bikerider.reference import extended as ref_extended

from conftest import _body_inertia, whipple_parameters

BACKENDS = [
    name.strip()
    for name in os.environ.get("BIKERIDER_PHYSICS_BACKENDS", "core,reference").split(",")
    if name.strip()
]

#: Parametrises a test over the selected implementations.
backends = pytest.mark.parametrize("backend", BACKENDS)

#: For tests of the core alone (the closed loop against the reference loop).
core_only = pytest.mark.skipif("core" not in BACKENDS, reason="core not selected")


def extended_matrices(
    backend: str, rear: Mapping, torso: Mapping, reaction: str = "torso"
) -> dict[str, np.ndarray]:
    """M, C0, C1, K0, K2, E of the extended model from one implementation."""
    if backend == "core":
        return bikerider.ExtendedModel(rear, torso, reaction).coefficient_matrices()
    return ref_extended.coefficient_matrices(rear, torso, reaction)


def extended_state_space(
    backend: str, rear: Mapping, torso: Mapping, speed: float
) -> tuple[np.ndarray, np.ndarray]:
    if backend == "core":
        return tuple(bikerider.ExtendedModel(rear, torso).state_space(speed))
    return ref_extended.state_space(rear, torso, speed)


def detailed_mass_matrix(backend: str, rear: Mapping, torso: Mapping, tyres: Mapping) -> np.ndarray:
    """Mx of Mx x' = A x + B f (the generalised inertia of the detailed model)."""
    if backend == "core":
        return bikerider.DetailedModel(rear, torso, tyres).coefficient_matrices()["Mx"]
    return ref_detailed.coefficient_matrices(rear, torso, tyres)["Mx"]


def detailed_state_space(
    backend: str, rear: Mapping, torso: Mapping, tyres: Mapping, speed: float
) -> tuple[np.ndarray, np.ndarray]:
    """A (10 x 10), B (10 x 3) of x' = A x + B f."""
    if backend == "core":
        return tuple(bikerider.DetailedModel(rear, torso, tyres).state_space(speed))
    return ref_detailed.state_space(rear, torso, tyres, speed)


def _tyre(draw: Any) -> dict[str, float]:
    return {
        "cornering_stiffness": draw(st.floats(5.0, 20.0)),
        "camber_stiffness": draw(st.floats(0.1, 1.5)),
        "relaxation_length": draw(st.floats(0.05, 0.4)),
    }


@st.composite
def rider_sets(draw: Any) -> tuple[dict, dict, dict]:
    """(rear frame without the torso, torso, tyres): a random physical bicycle, a
    torso whose centre of mass is offset from the rear frame's in x and in z, and
    different rear and front tyres. Both bodies are drawn directly (no split of a
    merged body), so every draw is valid."""
    rear = draw(whipple_parameters())
    inertia = _body_inertia(draw, "I", 1.5)
    torso = {
        "mass": draw(st.floats(15.0, 70.0)),
        # Offsets from the rear frame's centre of mass, kept clear of zero in x
        # and in z: they are what the tests of the torso exercise.
        "x": rear["xB"] + draw(st.sampled_from([-1.0, 1.0])) * draw(st.floats(0.03, 0.25)),
        "z": rear["zB"] + draw(st.sampled_from([-1.0, 1.0])) * draw(st.floats(0.03, 0.3)),
        "Ixx": inertia["Ixx"],
        "Izz": inertia["Izz"],
        "Ixz": inertia["Ixz"],
        "stiffness": draw(st.floats(50.0, 400.0)),
        "damping": draw(st.floats(5.0, 80.0)),
    }
    # The hinge is below the torso's centre of mass and above the ground.
    torso["hinge_height"] = -torso["z"] * draw(st.floats(0.3, 0.85))
    tyres = {"rear": _tyre(draw), "front": _tyre(draw)}
    return rear, torso, tyres


@st.composite
def near_benchmark_sets(draw: Any, spread: float = 0.15) -> tuple[dict, dict, dict]:
    """The benchmark bicycle and default rider and tyres with every length, mass
    and inertia scaled by its own random factor within 1 +- ``spread`` (the rear
    and front tyres drawn apart): bicycles the default rider can ride."""

    def factor() -> float:
        return 1.0 + draw(st.floats(-spread, spread))

    base = ref_extended.benchmark_rear_frame()
    rear = {k: v * factor() for k, v in base.items()}
    rear["g"] = base["g"]
    # Each body's inertia tensor scaled as a whole stays a physical tensor.
    for body, entries in (
        ("B", "xx yy zz xz"),
        ("H", "xx yy zz xz"),
        ("R", "xx yy"),
        ("F", "xx yy"),
    ):
        s = factor()
        for k in entries.split():
            rear[f"I{body}{k}"] = base[f"I{body}{k}"] * s
    rear["lam"] = base["lam"] * factor()
    torso = {k: v * factor() for k, v in ref_extended.DEFAULT_TORSO.items()}
    # The hinge stays 5-12 % of the centre of mass's height below it (the default
    # 9 %): the default rider, who does not model the torso, lets a torso hinged
    # 19 % below its centre of mass fall at 7 m/s.
    torso["hinge_height"] = -torso["z"] * draw(st.floats(0.88, 0.95))
    tyres = {
        wheel: {k: v * factor() for k, v in ref_detailed.DEFAULT_TYRES[wheel].items()}
        for wheel in ("rear", "front")
    }
    return rear, torso, tyres


def kinematic_rows(plant, speed: float) -> tuple[np.ndarray, np.ndarray]:
    """Yaw rate and lateral velocity of the rear contact as rows over the states of
    ``plant`` (a core model) at ``speed``, by hand: without tyre slip the rear
    contact moves along the rear frame and the yaw rate is cos(lam) (v steer + c
    steer rate) / w (Meijaard et al. 2007, eq. A.42); with slipping tyres both are
    states."""
    names = plant.state_names
    yaw, lateral = np.zeros(len(names)), np.zeros(len(names))
    if plant.name == "detailed":
        yaw[names.index("yaw_rate")] = 1.0
        lateral[names.index("lateral_velocity")] = 1.0
        return yaw, lateral
    p = plant.rear_frame if plant.name != "whipple" else plant.parameters
    scale = math.cos(p["lam"]) / p["w"]
    yaw[names.index("steer")] = speed * scale
    yaw[names.index("steer_rate")] = p["c"] * scale
    return yaw, lateral


def closed_loop_arrays(result: Any) -> dict[str, np.ndarray]:
    """A core closed-loop run's recorded arrays under the names the NumPy
    reference loop (``bikerider.reference.rider.simulate``) returns them by."""
    return {
        "states": result.states,
        "applied": result.applied_torque,
        "x": result.x,
        "y": result.y,
        "heading": result.heading,
        "lateral_deviation": result.lateral_deviation,
    }


def total_mass(rear: Mapping, torso: Mapping) -> float:
    return rear["mR"] + rear["mB"] + rear["mH"] + rear["mF"] + torso["mass"]


def mass_centre_x(rear: Mapping, torso: Mapping) -> float:
    """Distance of the whole system's centre of mass ahead of the rear contact [m]
    (rear wheel at 0, front wheel at the wheelbase)."""
    moment = rear["mB"] * rear["xB"] + rear["mH"] * rear["xH"] + rear["mF"] * rear["w"]
    return (moment + torso["mass"] * torso["x"]) / total_mass(rear, torso)


def static_loads(rear: Mapping, torso: Mapping) -> tuple[float, float]:
    """Rear and front vertical tyre loads [N]: moment balance about the system's
    centre of mass with no pitch acceleration (the lever rule)."""
    weight = rear["g"] * total_mass(rear, torso)
    front = weight * mass_centre_x(rear, torso) / rear["w"]
    return weight - front, front
