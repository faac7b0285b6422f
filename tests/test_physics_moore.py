"""The extended model against an independent derivation: BicycleParameters'
``MooreRiderLean2012Model`` (the linearised Whipple bicycle with a leaning rider
of Moore 2012, "Human control of a bicycle", ch. "Extensions of the Whipple
model", equations generated with Autolev), for its Browser + Jason parameter set.

Parameter mapping (Moore's bodies: C rear frame with the rider's legs, D rear
wheel, E front frame, F front wheel, G the rider's upper body):

- C, D, E, F are BicycleParameters' ``meijaard2007_browser_jasonlegs`` benchmark
  set exactly: its conversion ``dtk.bicycle.benchmark_to_moore`` gives Moore's
  d1-d3, l1-l4, masses and inertias digit for digit (checked below), so it is our
  rear frame without the torso.
- G hinges to C about a horizontal longitudinal axis through the joint d4 below
  the rear wheel centre (Moore's generated code resolves d4 and the lean axis with
  the nominal pitch of C, i.e. along the inertial vertical and horizontal), so
  our hinge height is rR - d4. G's centre of mass is l5 ahead of and l6 below the
  joint: our torso x = l5, z = d4 - rR + l6. The hinge's position along its own
  axis does not matter. G's inertia ig11, ig33, ig31 is about its centre of mass
  in axes parallel to the benchmark's, tensor entries like the benchmark's IBxz:
  our Ixx, Izz, Ixz (ig22 does not enter the lateral dynamics).
- k9, c9 are the hinge's stiffness and damping; Moore's steer torque T7 acts
  between rear and front frame, so the comparison uses steer_reaction
  ``rear_frame``. States q4 roll, q7 steer, q9 lean relative to the rear frame.

Moore's state space has 12 states, six of them ignorable coordinates and the rear
wheel's rate with zero eigenvalues; the other six are compared with ours.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from bicycleparameters.models import MooreRiderLean2012Model
from bicycleparameters.parameter_dicts import (
    meijaard2007_browser_jasonlegs,
    mooreriderlean2012_browser_jason,
)
from bicycleparameters.parameter_sets import MooreRiderLean2012ParameterSet
from dtk.bicycle import benchmark_to_moore
from physics_sets import backends, extended_state_space
from scipy.optimize import linear_sum_assignment

MOORE = mooreriderlean2012_browser_jason
REAR = {k: v for k, v in meijaard2007_browser_jasonlegs.items() if k != "v"}


def torso(stiffness: float, damping: float) -> dict[str, float]:
    joint_z = MOORE["d4"] - MOORE["rr"]  # benchmark z of the hinge axis [m]
    return {
        "mass": MOORE["mg"],
        "x": MOORE["l5"],
        "z": joint_z + MOORE["l6"],
        "Ixx": MOORE["ig11"],
        "Izz": MOORE["ig33"],
        "Ixz": MOORE["ig31"],
        "hinge_height": -joint_z,
        "stiffness": stiffness,
        "damping": damping,
    }


def test_moore_rear_frame_is_the_browser_jasonlegs_benchmark_set():
    converted = benchmark_to_moore(meijaard2007_browser_jasonlegs)
    for name, value in converted.items():
        if name in MOORE:
            assert MOORE[name] == pytest.approx(value, rel=1e-14, abs=1e-15), name


@functools.cache
def moore_model() -> MooreRiderLean2012Model:
    return MooreRiderLean2012Model(MooreRiderLean2012ParameterSet(MOORE))


#: Moore's own set has no spring or damper (a free torso); 128 N m/rad with 50
#: and with 10 N m s/rad are the hinges of the paper and of the defaults.
HINGES = [(0.0, 0.0), (128.0, 50.0), (128.0, 10.0)]


@backends
def test_eigenvalues_equal_moore_rider_lean_2012(backend):
    worst = {}
    for stiffness, damping in HINGES:
        worst[stiffness, damping] = 0.0
        for speed in np.linspace(0.0, 10.0, 21):
            a_moore, _ = moore_model().form_state_space_matrices(v=speed, k9=stiffness, c9=damping)
            theirs = np.linalg.eigvals(a_moore)
            theirs = theirs[np.argsort(np.abs(theirs))][6:]  # drop the six zero roots
            a, _ = extended_state_space(backend, REAR, torso(stiffness, damping), float(speed))
            ours = np.linalg.eigvals(a)
            rows, cols = linear_sum_assignment(np.abs(ours[:, None] - theirs[None, :]))
            error = np.abs(ours[rows] - theirs[cols]) / np.maximum(1.0, np.abs(theirs[cols]))
            worst[stiffness, damping] = max(worst[stiffness, damping], float(error.max()))
    # Two derivations evaluated in double precision (measured 3e-14); 1e-10
    # leaves room for the eigensolvers and none for a modelling difference.
    assert max(worst.values()) < 1e-10, worst
