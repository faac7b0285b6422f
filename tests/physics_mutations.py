"""Deliberate physics errors for the mutation check of the physics tests, and how
one of them is put into the NumPy reference.

Each mutation wraps the reference's generated coefficient function
(``extended_coefficients`` or ``detailed_coefficients``, as imported by
``bikerider.reference.extended`` and ``bikerider.reference.detailed``) and
returns matrices with one physical error, as a wrong derivation would: a wrong
tyre parameter inside the model, loads swapped, a moment arm or a reaction term
dropped, a coupling scaled. ``scripts/mutation_check.py`` runs the physics tests
on the reference once per mutation and requires each to fail at least one.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager

import numpy as np
from hypothesis import HealthCheck, Phase, settings

from bikerider.reference import detailed as ref_detailed
from bikerider.reference import extended as ref_extended

Coefficients = Callable[..., dict[str, np.ndarray]]

_DETAILED = ref_detailed.detailed_coefficients
_EXTENDED = ref_extended.extended_coefficients

# The detailed model's rows and inputs (see bikerider.reference.detailed).
_YAW, _ROLL_RATE, _LEAN_RATE, _STEER, _STEER_RATE, _F_REAR, _F_FRONT = 1, 3, 5, 6, 7, 8, 9
_STEER_TORQUE, _LATERAL_FORCE = 0, 2


def _tyre_parameter(field: str, change: Callable[[float], float]) -> Coefficients:
    """The model built with a wrong value of one tyre parameter on both tyres."""

    def coefficients(p: Mapping, torso: Mapping, tyres: Mapping, on_torso: float = 1.0):
        wrong = {wheel: dict(t, **{field: change(t[field])}) for wheel, t in tyres.items()}
        return _DETAILED(p, torso, wrong, on_torso)

    return coefficients


def _detailed_entry(matrix: str, i: int, j: int, change: Callable[[float], float]):
    def coefficients(p: Mapping, torso: Mapping, tyres: Mapping, on_torso: float = 1.0):
        out = _DETAILED(p, torso, tyres, on_torso)
        out[matrix][i, j] = change(out[matrix][i, j])
        return out

    return coefficients


def _loads_swapped(p: Mapping, torso: Mapping, tyres: Mapping, on_torso: float = 1.0):
    """Each tyre's force law with the other tyre's vertical load: every term of a
    tyre row but the lag's own -v F is proportional to the load."""
    out = _DETAILED(p, torso, tyres, on_torso)
    rear, front = ref_detailed.static_loads(p, torso)
    for name in ("A0", "A1", "A2"):
        for row, factor in ((_F_REAR, front / rear), (_F_FRONT, rear / front)):
            own = out[name][row, row]
            out[name][row] *= factor
            out[name][row, row] = own
    return out


def _extended_entry(matrix: str, i: int, j: int, factor: float) -> Coefficients:
    def coefficients(p: Mapping, torso: Mapping, on_torso: float = 1.0):
        out = _EXTENDED(p, torso, on_torso)
        out[matrix][i, j] *= factor
        return out

    return coefficients


def _zero(_: float) -> float:
    return 0.0


def _damping_on_roll(p: Mapping, torso: Mapping, on_torso: float = 1.0):
    out = _EXTENDED(p, torso, on_torso)
    out["C0"][0, 1] = out["C0"][1, 1]
    return out


#: name -> (module attribute patched, replacement, what the error is).
MUTATIONS: dict[str, tuple[str, Coefficients, str]] = {
    # The eleven of issue 12.
    "camber sign flipped": (
        "detailed",
        _tyre_parameter("camber_stiffness", lambda c: -c),
        "camber thrust pushes the wheel away from its lean",
    ),
    "camber zero": ("detailed", _tyre_parameter("camber_stiffness", _zero), "no camber thrust"),
    "camber x2": ("detailed", _tyre_parameter("camber_stiffness", lambda c: 2 * c), "camber x2"),
    "relaxation length x1.5": (
        "detailed",
        _tyre_parameter("relaxation_length", lambda s: 1.5 * s),
        "tyre lag 1.5 times too slow",
    ),
    "cornering stiffness x2": (
        "detailed",
        _tyre_parameter("cornering_stiffness", lambda c: 2 * c),
        "cornering stiffness x2",
    ),
    "vertical loads swapped": ("detailed", _loads_swapped, "rear tyre gets the front load"),
    "lateral force at the ground": (
        "detailed",
        _detailed_entry("B", _ROLL_RATE, _LATERAL_FORCE, _zero),
        "disturbance force applied at the ground, not at the seat (no roll moment)",
    ),
    "steer reaction off the lean row": (
        "detailed",
        _detailed_entry("B", _LEAN_RATE, _STEER_TORQUE, _zero),
        "steer torque not reacted on the torso's lean",
    ),
    "extended M[0,1] x1.3": ("extended", _extended_entry("M", 0, 1, 1.3), "roll-lean inertia"),
    "extended M[1,2] x2": ("extended", _extended_entry("M", 1, 2, 2.0), "lean-steer inertia"),
    "extended K0[0,1] x1.5": ("extended", _extended_entry("K0", 0, 1, 1.5), "roll-lean gravity"),
    # Further errors in the same physics.
    "front tyre yaw arm x0.9": (
        "detailed",
        _detailed_entry("A0", _YAW, _F_FRONT, lambda a: 0.9 * a),
        "front tyre force acts 10 % closer to the rear contact",
    ),
    "front slip without trail": (
        "detailed",
        _detailed_entry("A0", _F_FRONT, _STEER_RATE, _zero),
        "front contact's sideways motion from turning about the steer axis dropped",
    ),
    "front slip steer x1.1": (
        "detailed",
        _detailed_entry("A1", _F_FRONT, _STEER, lambda a: 1.1 * a),
        "front wheel heading 10 % off",
    ),
    "extended C0[0,1] = hinge damping": (
        "extended",
        _damping_on_roll,
        "the hinge damper also acting on roll",
    ),
    "extended K2[1,2] x1.2": ("extended", _extended_entry("K2", 1, 2, 1.2), "lean centrifugal"),
    "extended C1[1,2] x0.8": ("extended", _extended_entry("C1", 1, 2, 0.8), "lean-steer rate"),
}


@contextmanager
def applied(name: str) -> Iterator[None]:
    """Mutation ``name`` in the reference while the block runs."""
    module, replacement, _ = MUTATIONS[name]
    target, attribute = (
        (ref_detailed, "detailed_coefficients")
        if module == "detailed"
        else (ref_extended, "extended_coefficients")
    )
    original = getattr(target, attribute)
    setattr(target, attribute, replacement)
    try:
        yield
    finally:
        setattr(target, attribute, original)


# No shrinking and no example database: a mutation only needs one failing
# example, found fast and the same way every run.
settings.register_profile(
    "mutation",
    max_examples=25,
    deadline=None,
    derandomize=True,
    database=None,
    phases=[Phase.explicit, Phase.generate],
    suppress_health_check=[HealthCheck.too_slow],
)
