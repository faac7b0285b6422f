"""The extended model's torso against a pendulum derived by hand, on the Rust
core and on the NumPy reference, over random bicycles and torsos whose centre of
mass is offset from the rear frame's in x and in z.

The torso is a rigid body hinged to the rear frame about a longitudinal axis at
height h_T above the ground; its centre of mass is x_T ahead of the rear contact,
at height H = -z_T, a distance l = H - h_T above the hinge. With q = [roll phi,
lean phi_r (torso relative to rear frame), steer delta] and the no-slip yaw rate
psi' = cos(lam) (v delta + c delta') / w (Meijaard et al. 2007, eq. A.42 with the
rear contact on the ground), to first order about upright straight running:

- the torso's centre of mass moves sideways with velocity x_T psi' + H phi' + l phi_r'
  and has lateral acceleration x_T psi'' + H phi'' + l phi_r'' + v psi';
- its angular velocity is (phi' + phi_r') about x and psi' about z;
- its height is h_T cos(phi) + l cos(phi + phi_r), so gravity gives the stiffness
  -m g l on roll-lean and lean-lean; the hinge adds k_T phi_r and c_T phi_r'.

The lean equation (partial velocity l along y, partial angular velocity along x)
is then, with I the torso's inertia tensor entries Ixx, Ixz (benchmark sign
convention):

    m l (x_T psi'' + H phi'' + l phi_r'' + v psi') + Ixx (phi'' + phi_r'') + Ixz psi''
      - m g l (phi + phi_r) + k_T phi_r + c_T phi_r' = T_lean - sin(lam) T_steer,

the last term being the steer torque's reaction on the torso along the hinge axis.
Its coefficients form the lean row; the lean column of the roll and steer rows
follows from the same partial velocities (roll: H along y and x; steer: x_T c
cos(lam) / w along y and c cos(lam) / w about z).
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from physics_sets import backends, extended_matrices, rider_sets

ROLL, LEAN, STEER = range(3)


def pendulum(rear: dict, torso: dict) -> dict[str, np.ndarray]:
    """The lean row and the lean column of M, C0, C1, K0, K2 (NaN where the
    pendulum says nothing: the roll and steer rows' own entries)."""
    m, g = torso["mass"], rear["g"]
    height = -torso["z"]
    arm = height - torso["hinge_height"]
    xt = torso["x"]
    yaw = math.cos(rear["lam"]) / rear["w"]  # psi' per unit of v delta + c delta'
    c = rear["c"]
    out = {name: np.full((3, 3), np.nan) for name in ("M", "C0", "C1", "K0", "K2")}
    out["M"][LEAN] = [m * arm * height + torso["Ixx"], m * arm**2 + torso["Ixx"], 0.0]
    out["M"][LEAN, STEER] = (m * arm * xt + torso["Ixz"]) * c * yaw
    out["C0"][LEAN] = [0.0, torso["damping"], 0.0]
    out["C1"][LEAN] = [0.0, 0.0, (m * arm * xt + torso["Ixz"]) * yaw + m * arm * c * yaw]
    out["K0"][LEAN] = [-m * g * arm, torso["stiffness"] - m * g * arm, 0.0]
    out["K2"][LEAN] = [0.0, 0.0, m * arm * yaw]
    # The lean column: the roll and steer equations' terms in the lean coordinate.
    out["M"][ROLL, LEAN] = m * arm * height + torso["Ixx"]
    out["M"][STEER, LEAN] = (m * arm * xt + torso["Ixz"]) * c * yaw
    for name in ("C0", "C1", "K2"):
        out[name][[ROLL, STEER], LEAN] = 0.0
    out["K0"][ROLL, LEAN] = -m * g * arm
    out["K0"][STEER, LEAN] = 0.0
    return out


@settings(max_examples=25)
@backends
@given(sets=rider_sets())
def test_lean_row_and_column_are_the_hand_derived_pendulum(backend, sets):
    rear, torso, _ = sets
    mats = extended_matrices(backend, rear, torso)
    want = pendulum(rear, torso)
    for name, matrix in want.items():
        known = ~np.isnan(matrix)
        scale = np.abs(mats[name]).max()
        # Round-off of the generated expressions only (sums of O(scale) terms).
        np.testing.assert_allclose(
            mats[name][known], matrix[known], rtol=0, atol=1e-12 * scale, err_msg=name
        )


@settings(max_examples=25)
@backends
@given(sets=rider_sets())
def test_inputs_enter_as_hand_derived(backend, sets):
    """E over [lean torque, steer torque]: the lean torque acts between torso and
    rear frame; the steer torque acts on the front frame along the steer axis and
    is reacted on the torso, so it loads the lean by -sin(lam) and the roll not at
    all; reacted on the rear frame it leaves the lean alone."""
    rear, torso, _ = sets
    sin = math.sin(rear["lam"])
    on_torso = extended_matrices(backend, rear, torso, "torso")["E"]
    on_frame = extended_matrices(backend, rear, torso, "rear_frame")["E"]
    np.testing.assert_allclose(on_torso, [[0, 0], [1, -sin], [0, 1]], rtol=0, atol=1e-15)
    np.testing.assert_allclose(on_frame, [[0, 0], [1, 0], [0, 1]], rtol=0, atol=1e-15)
