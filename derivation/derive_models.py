"""Symbolic derivation of bikerider's extended and detailed bicycle-rider models (the
detailed one with and without the torso).

Run ``python derivation/derive_models.py`` to regenerate

- ``rust/src/models/generated/{mod,extended_matrices,detailed_matrices,
  detailed_no_torso_matrices}.rs`` and
- ``python/bikerider/reference/_generated_{extended,detailed,detailed_no_torso}.py``,

or ``python derivation/derive_models.py --check`` to regenerate in memory and exit
with status 1 when a committed file differs from what the derivation gives today.

Method (see ``derivation/README.md``)
-------------------------------------
Kane's equations with Lagrange multipliers for the contact constraints, written for
*all* generalised speeds, then linearised about upright straight running at constant
forward speed v before the constraints are eliminated:

    E_j(q, u, u') + sum_k lambda_k A_kj(q) = 0,     A(q) u = 0,

with E_j = sum over bodies of (F - m a) . v_j + (T - I.alpha - w x I.w) . w_j and
v_j, w_j the partial velocities with respect to every speed u_j. The nominal motion
has u = u0 (forward speed v, wheels spinning), q = 0 and constant multipliers lambda0
(the static contact loads); perturbing q = eps dq, u = u0 + eps du, lambda = lambda0 +
eps dlambda and keeping the terms of first order in eps gives a linear system whose
multipliers are removed by projecting onto the admissible speeds (Kane's
nonholonomic partial velocities). The term d(A^T)/dq lambda0 carries the effect of the
front contact's vertical load on the changed constraint directions, which in a
Lagrangian derivation comes from the pitch angle's second-order dependence on roll and
steer. Pitch itself is a dependent coordinate that is constant to first order (checked).

Generalised speeds are quasi-velocities in the yaw frame Y (forward and lateral
velocity of the rear contact point, yaw rate), so yaw angle and ground position never
appear. Only first-order terms are needed, so sin(q) -> eps dq and cos(q) -> 1 is exact
to that order and keeps the expressions small.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import sympy as sp
import sympy.physics.mechanics as me

ROOT = Path(__file__).resolve().parent.parent
GENERATOR = "derivation/derive_models.py"

# ---------------------------------------------------------------------------
# Symbols
# ---------------------------------------------------------------------------

# Whipple benchmark parameters: symbol name -> (Rust field, Python key).
WHIPPLE = {
    "w": ("w", "w"),
    "c": ("c", "c"),
    "lam": ("lam", "lam"),
    "g": ("g", "g"),
    "rR": ("r_r", "rR"),
    "mR": ("m_r", "mR"),
    "IRxx": ("i_rxx", "IRxx"),
    "IRyy": ("i_ryy", "IRyy"),
    "xB": ("x_b", "xB"),
    "zB": ("z_b", "zB"),
    "mB": ("m_b", "mB"),
    "IBxx": ("i_bxx", "IBxx"),
    "IByy": ("i_byy", "IByy"),
    "IBzz": ("i_bzz", "IBzz"),
    "IBxz": ("i_bxz", "IBxz"),
    "xH": ("x_h", "xH"),
    "zH": ("z_h", "zH"),
    "mH": ("m_h", "mH"),
    "IHxx": ("i_hxx", "IHxx"),
    "IHyy": ("i_hyy", "IHyy"),
    "IHzz": ("i_hzz", "IHzz"),
    "IHxz": ("i_hxz", "IHxz"),
    "rF": ("r_f", "rF"),
    "mF": ("m_f", "mF"),
    "IFxx": ("i_fxx", "IFxx"),
    "IFyy": ("i_fyy", "IFyy"),
}
# Torso parameters: symbol name -> (Rust field, Python key).
TORSO = {
    "mT": ("mass", "mass"),
    "xT": ("x", "x"),
    "zT": ("z", "z"),
    "ITxx": ("i_xx", "Ixx"),
    "ITxz": ("i_xz", "Ixz"),
    "ITzz": ("i_zz", "Izz"),
    "hT": ("hinge_height", "hinge_height"),
    "kT": ("stiffness", "stiffness"),
    "cT": ("damping", "damping"),
}
# Tyre parameters: symbol name -> (wheel, field).
TYRES = {
    "CaR": ("rear", "cornering_stiffness"),
    "CgR": ("rear", "camber_stiffness"),
    "sR": ("rear", "relaxation_length"),
    "CaF": ("front", "cornering_stiffness"),
    "CgF": ("front", "camber_stiffness"),
    "sF": ("front", "relaxation_length"),
}

S = {name: sp.Symbol(name, real=True) for name in [*WHIPPLE, *TORSO, *TYRES]}
# The torso's pitch inertia: it must drop out of the lateral equations (checked).
ITyy = sp.Symbol("ITyy", real=True)
v = sp.Symbol("v", real=True)
eps = sp.Symbol("epsilon")

# Inputs.
M_lean, M_steer, F_dist = sp.symbols("M_lean M_steer F_lateral", real=True)
# Tyre lateral forces (states of the detailed model).
F_rear, F_front = sp.symbols("F_rear F_front", real=True)


def derive(slipping: bool, torso: bool = True) -> dict:
    """Linearised equations of the extended (``slipping=False``) or the detailed
    (``slipping=True``) model, as coefficient dictionaries; ``torso=False`` derives
    the bodies of the Whipple model alone (rear wheel, rear body B, front frame,
    front wheel: no torso body, no lean coordinate, no hinge)."""
    p = S
    t = me.dynamicsymbols._t
    phi, theta, delta, phir = me.dynamicsymbols("phi theta delta phir")
    ux, uy, r, uphi, utheta, udelta, uphir, wR, wF = me.dynamicsymbols(
        "u_x u_y r u_phi u_theta u_delta u_phir omega_R omega_F"
    )
    if torso:
        coords = [phi, theta, delta, phir]
        coord_speed = {phi: uphi, theta: utheta, delta: udelta, phir: uphir}
        speeds = [ux, uy, r, uphi, utheta, udelta, uphir, wR, wF]
    else:
        coords = [phi, theta, delta]
        coord_speed = {phi: uphi, theta: utheta, delta: udelta}
        speeds = [ux, uy, r, uphi, utheta, udelta, wR, wF]

    # Frames: Y yaw (inertial directions, z down), R roll, B rear frame (pitch),
    # S steer-axis frame (S.z along the steer axis, pointing down), H front frame,
    # Hb front frame in benchmark orientation, T torso.
    N = me.ReferenceFrame("N")
    Y = N.orientnew("Y", "Axis", [sp.Symbol("psi"), N.z])
    Y.set_ang_vel(N, r * Y.z)
    R = Y.orientnew("R", "Axis", [phi, Y.x])
    R.set_ang_vel(Y, uphi * Y.x)
    B = R.orientnew("B", "Axis", [theta, R.y])
    B.set_ang_vel(R, utheta * R.y)
    Sf = B.orientnew("S", "Axis", [p["lam"], B.y])
    Sf.set_ang_vel(B, 0 * B.x)
    H = Sf.orientnew("H", "Axis", [delta, Sf.z])
    H.set_ang_vel(Sf, udelta * Sf.z)
    Hb = H.orientnew("Hb", "Axis", [-p["lam"], H.y])
    Hb.set_ang_vel(H, 0 * H.x)
    T = B.orientnew("T", "Axis", [phir, B.x])
    T.set_ang_vel(B, uphir * B.x)

    # Points, located from the rear contact point P0 so that each is at its
    # benchmark coordinates in the nominal configuration.
    P0 = me.Point("P0")
    P0.set_vel(N, ux * Y.x + uy * Y.y)
    Rc = P0.locatenew("Rc", -p["rR"] * R.z)
    Rc.set_vel(N, P0.vel(N) + (R.ang_vel_in(N) ^ (-p["rR"] * R.z)))
    Bo = Rc.locatenew("Bo", p["xB"] * B.x + (p["zB"] + p["rR"]) * B.z)
    Bo.v2pt_theory(Rc, N, B)
    A0 = Rc.locatenew("A0", (p["w"] + p["c"]) * B.x + p["rR"] * B.z)
    A0.v2pt_theory(Rc, N, B)
    Ho = A0.locatenew("Ho", (p["xH"] - p["w"] - p["c"]) * Hb.x + p["zH"] * Hb.z)
    Ho.v2pt_theory(A0, N, H)
    Fc = A0.locatenew("Fc", -p["c"] * Hb.x - p["rF"] * Hb.z)
    Fc.v2pt_theory(A0, N, H)
    hinge = Rc.locatenew("hinge", p["xT"] * B.x + (p["rR"] - p["hT"]) * B.z)
    hinge.v2pt_theory(Rc, N, B)
    To = hinge.locatenew("To", (p["zT"] + p["hT"]) * T.z)
    To.v2pt_theory(hinge, N, T)

    # Wheels: axisymmetric, so their inertia is constant in B and H and their spin
    # angles never appear.
    w_rear = B.ang_vel_in(N) + wR * B.y
    w_front = H.ang_vel_in(N) + wF * H.y
    # Direction from the front wheel centre to its contact point: down, in the wheel plane.
    down = Y.z - (H.y & Y.z) * H.y
    to_contact = p["rF"] * down / sp.sqrt(down & down)
    v_rear_contact = Rc.vel(N) + (w_rear ^ (p["rR"] * R.z))
    v_front_contact = Fc.vel(N) + (w_front ^ to_contact)
    front_height = (Fc.pos_from(P0) + to_contact) & Y.z

    def dyad(frame, ixx, iyy, izz, ixz):
        return me.inertia(frame, ixx, iyy, izz, 0, 0, ixz)

    bodies = [
        # (mass, centre of mass, angular velocity, inertia dyadic)
        (p["mR"], Rc, w_rear, dyad(B, p["IRxx"], p["IRyy"], p["IRxx"], 0)),
        (p["mB"], Bo, B.ang_vel_in(N), dyad(B, p["IBxx"], p["IByy"], p["IBzz"], p["IBxz"])),
        (p["mH"], Ho, H.ang_vel_in(N), dyad(Hb, p["IHxx"], p["IHyy"], p["IHzz"], p["IHxz"])),
        (p["mF"], Fc, w_front, dyad(H, p["IFxx"], p["IFyy"], p["IFxx"], 0)),
        (p["mT"], To, T.ang_vel_in(N), dyad(T, p["ITxx"], ITyy, p["ITzz"], p["ITxz"])),
    ]
    if not torso:
        bodies.pop()

    # Torques, as (torque vector, body angular velocity, reaction angular velocity).
    hinge_torque = (M_lean - p["kT"] * phir - p["cT"] * uphir) * B.x
    steer_axis = Sf.z
    torques = [
        (hinge_torque, T.ang_vel_in(N), B.ang_vel_in(N)),
        # Steer torque on the front frame; reaction body chosen by the symbol
        # "on_torso" (1: rider's torso, hands on the handlebar; 0: rear frame).
        (M_steer * steer_axis, H.ang_vel_in(N), None),
    ]
    if not torso:
        # No hinge; the steer torque is reacted on the rear body.
        torques = [(M_steer * steer_axis, H.ang_vel_in(N), B.ang_vel_in(N))]
    on_torso = sp.Symbol("on_torso")
    # Point forces, as (force, velocity of its point of application).
    forces = [(m * p["g"] * Y.z, point.vel(N)) for m, point, _, _ in bodies]
    if slipping:
        # The disturbance acts at the seat (the torso's hinge point) or, with no
        # torso, at the rear body's centre of mass (the rider's, when B carries one).
        forces += [
            (F_rear * Y.y, v_rear_contact),
            (F_front * Y.y, v_front_contact),
            (F_dist * Y.y, (hinge if torso else Bo).vel(N)),
        ]

    # Small-angle substitution: exact to first order in eps.
    trig = {}
    for q in coords:
        trig[sp.sin(q)] = eps * sp.Symbol(f"d_{q.name}") if q != theta else 0
        trig[sp.cos(q)] = 1
    dq = {q: sp.Symbol(f"d_{q.name}") for q in coords}
    du = {u: sp.Symbol(f"du_{u.name}") for u in speeds}
    dud = {u: sp.Symbol(f"dud_{u.name}") for u in speeds}

    def scalar(expr, u0):
        """An exact scalar expression in q(t), u(t), u'(t) -> its value with the
        perturbation substituted (a polynomial in eps to first order)."""
        expr = sp.sympify(expr)
        expr = expr.xreplace({sp.Derivative(u, t): eps * dud[u] for u in speeds})
        expr = expr.xreplace({sp.Derivative(q, t): coord_speed[q] for q in coords})
        expr = expr.xreplace(trig)
        # Any coordinate left outside sin/cos (none expected) is perturbed too.
        expr = expr.xreplace({q: eps * dq[q] for q in coords if q != theta}).xreplace({theta: 0})
        expr = expr.xreplace({u: u0[u] + eps * du[u] for u in speeds})
        # Inputs and tyre forces are first-order small.
        return expr.xreplace({f: eps * f for f in (M_lean, M_steer, F_dist, F_rear, F_front)})

    def orders(expr, u0):
        e = scalar(expr, u0)
        zero = sp.expand(e.subs(eps, 0))
        first = sp.expand(sp.diff(e, eps).subs(eps, 0))
        return zero, first

    # Constraints: rolling without slip (all three directions) of both wheels for the
    # extended model; only longitudinal rolling and the front wheel's vertical
    # contact for the detailed model (the rear contact is on the ground by construction).
    if slipping:
        constraints = [v_rear_contact & Y.x, v_front_contact & Y.x, v_front_contact & Y.z]
        dependent = [utheta, wR, wF]
    else:
        constraints = [
            v_rear_contact & Y.x,
            v_rear_contact & Y.y,
            v_front_contact & Y.x,
            v_front_contact & Y.y,
            v_front_contact & Y.z,
        ]
        dependent = [uy, r, utheta, wR, wF]
    independent = [u for u in speeds if u not in dependent]

    # Nominal speeds: forward speed v, dependent speeds from the constraints.
    zero_u = {u: 0 for u in speeds}
    A_exact = sp.Matrix([[sp.sympify(c).diff(u) for u in speeds] for c in constraints])
    A_nom = A_exact.applyfunc(lambda e: scalar(e, zero_u).subs(eps, 0))
    A_nom = A_nom.applyfunc(sp.simplify)
    ai = [speeds.index(u) for u in independent]
    ad = [speeds.index(u) for u in dependent]
    A_i = A_nom.extract(list(range(len(constraints))), ai)
    A_d = A_nom.extract(list(range(len(constraints))), ad)
    u_ind0 = sp.Matrix([v if u == ux else 0 for u in independent])
    u_dep0 = (-A_d.LUsolve(A_i * u_ind0)).applyfunc(sp.simplify)
    u0 = {u: val for u, val in zip(independent, u_ind0, strict=True)}
    u0.update({u: val for u, val in zip(dependent, u_dep0, strict=True)})

    # Holonomic constraint: the front contact stays on the ground. It must hold in
    # the nominal configuration and fix pitch to first order.
    # (theta is held at 0 by the substitution, so a first-order term in d_phi or
    # d_delta would show that pitch is not constant to first order.)
    h_zero, h_first = orders(front_height, zero_u)
    assert sp.simplify(h_zero) == 0 and sp.simplify(h_first) == 0, (h_zero, h_first)
    assert sp.simplify(front_height.diff(theta).subs({phi: 0, delta: 0, theta: 0})) != 0

    # Linearised constraints: A0 du + A_q dq = 0.
    c_first = sp.Matrix([orders(c, u0)[1] for c in constraints])
    c_zero = [orders(c, u0)[0] for c in constraints]
    assert all(sp.simplify(z) == 0 for z in c_zero), c_zero
    dU = sp.Matrix([du[u] for u in speeds])
    A0 = c_first.jacobian(dU)
    assert (A0 - A_nom).applyfunc(sp.simplify) == sp.zeros(*A0.shape)
    Aq_dq = (c_first - A0 * dU).applyfunc(sp.expand)

    # Generalised active and inertia forces for every speed.
    E_zero, E_first = [], []
    for u in speeds:
        total = 0
        for m, point, omega, inertia in bodies:
            vel = point.vel(N)
            acc = point.acc(N)
            alpha = omega.dt(N)
            vj = vel.diff(u, N, var_in_dcm=False)
            wj = omega.diff(u, N, var_in_dcm=False)
            torque_star = -((inertia & alpha) + (omega ^ (inertia & omega)))
            total += (-m * acc) & vj
            total += torque_star & wj
        for force, vel in forces:
            total += force & vel.diff(u, N, var_in_dcm=False)
        for torque, omega, reaction in torques:
            total += torque & omega.diff(u, N, var_in_dcm=False)
            if reaction is not None:
                total -= torque & reaction.diff(u, N, var_in_dcm=False)
            else:
                react = on_torso * T.ang_vel_in(N) + (1 - on_torso) * B.ang_vel_in(N)
                total -= torque & react.diff(u, N, var_in_dcm=False)
        zero, first = orders(total, u0)
        E_zero.append(zero)
        E_first.append(first)
    E_zero = sp.Matrix(E_zero)
    E_first = sp.Matrix(E_first)

    # Nominal multipliers from the dependent rows; the independent rows must then
    # balance too (upright straight running is a steady motion).
    A0_d = A0.extract(list(range(len(constraints))), ad)
    A0_i = A0.extract(list(range(len(constraints))), ai)
    lam0 = (-(A0_d.T).LUsolve(E_zero.extract(ad, [0]))).applyfunc(sp.simplify)
    residual = (E_zero.extract(ai, [0]) + A0_i.T * lam0).applyfunc(sp.simplify)
    assert residual == sp.zeros(*residual.shape), residual

    # d(A^T lambda0)/dq dq.
    G = []
    for j in range(len(speeds)):
        expr = sum(lam0[k] * A_exact[k, j] for k in range(len(constraints)))
        G.append(orders(expr, u0)[1])
    G = sp.Matrix(G)

    # Eliminate the multipliers: project onto admissible speeds.
    Cmat = -A0_d.LUsolve(A0_i)
    Dmat = -A0_d.LUsolve(Aq_dq)
    Cmat = Cmat.applyfunc(sp.simplify)
    Dmat = Dmat.applyfunc(sp.expand)
    it = dependent.index(utheta)
    assert all(sp.simplify(x) == 0 for x in [*Cmat.row(it), Dmat[it]]), (Cmat.row(it), Dmat[it])

    F = E_first + G
    projected = []
    for k, u in enumerate(independent):
        if u == ux:  # the longitudinal equation decouples; the speed is held constant
            continue
        row = F[speeds.index(u)] + sum(
            Cmat[d, k] * F[speeds.index(ud)] for d, ud in enumerate(dependent)
        )
        projected.append(row)

    # Substitute the dependent speeds and accelerations.
    qdot = {dq[q]: du[coord_speed[q]] for q in coords if q != theta}
    sub = {du[ux]: 0, dud[ux]: 0}
    for d, ud in enumerate(dependent):
        expr_u = sum(Cmat[d, k] * du[u] for k, u in enumerate(independent)) + Dmat[d]
        # d/dt (D dq) = D dq', and dq' are the (independent) coordinate speeds.
        expr_ud = sum(Cmat[d, k] * dud[u] for k, u in enumerate(independent)) + Dmat[d].xreplace(
            {dq[theta]: 0, **qdot}
        )
        sub[du[ud]] = expr_u
        sub[dud[ud]] = expr_ud
    sub = {k: sp.sympify(val).xreplace({du[ux]: 0, dud[ux]: 0}) for k, val in sub.items()}
    equations = [sp.expand(sp.sympify(e).xreplace(sub)) for e in projected]

    result = {
        "equations": equations,
        "independent": [u for u in independent if u != ux],
        "dq": dq,
        "du": du,
        "dud": dud,
        "lam0": lam0,
        "dependent": dependent,
        "u0": u0,
        "on_torso": on_torso,
        "coords": (phi, delta, phir if torso else None),
    }
    if slipping:
        # Lateral slip velocity of each contact (first order), with the dependent
        # speeds substituted, and the camber angles.
        v_lat = []
        for vel in (v_rear_contact, v_front_contact):
            first = orders(vel & Y.y, u0)[1]
            v_lat.append(sp.expand(first.xreplace(sub)))
        camber = [orders(R.y & Y.z, u0)[1], orders(H.y & Y.z, u0)[1]]
        result["v_lat"] = v_lat
        result["camber"] = [sp.expand(c) for c in camber]
    return result


# ---------------------------------------------------------------------------
# Coefficient matrices
# ---------------------------------------------------------------------------


def _coefficient(expr, var):
    return sp.expand(sp.diff(expr, var))


def _split_speed(entry, max_degree):
    """Coefficients of v^0..v^max_degree of a polynomial in v (anything else fails)."""
    poly = sp.Poly(sp.expand(entry), v)
    assert poly.degree() <= max_degree, (entry, poly.degree())
    return [sp.expand(poly.coeff_monomial(v**k)) for k in range(max_degree + 1)]


def extended_matrices(res) -> dict[str, sp.Matrix]:
    """M, C0, C1, K0, K2, E of M q'' + (C0 + v C1) q' + (K0 + v^2 K2) q = E f,
    q = [roll, lean, steer], f = [lean torque, steer torque]."""
    dq, du, dud = res["dq"], res["du"], res["dud"]
    phi, delta, phir = res["coords"]
    uphi, udelta, uphir = res["independent"]
    rows = [0, 2, 1]  # the projected equations come in the order roll, steer, lean
    eqs = [res["equations"][i] for i in rows]
    q = [dq[phi], dq[phir], dq[delta]]
    qd = [du[uphi], du[uphir], du[udelta]]
    qdd = [dud[uphi], dud[uphir], dud[udelta]]
    M = sp.Matrix(3, 3, lambda i, j: -_coefficient(eqs[i], qdd[j]))
    C = sp.Matrix(3, 3, lambda i, j: -_coefficient(eqs[i], qd[j]))
    K = sp.Matrix(3, 3, lambda i, j: -_coefficient(eqs[i], q[j]))
    E = sp.Matrix(3, 2, lambda i, j: _coefficient(eqs[i], (M_lean, M_steer)[j]))
    # Nothing else may remain in the equations.
    rest = [
        sp.expand(
            e
            + sum(M[i, j] * qdd[j] + C[i, j] * qd[j] + K[i, j] * q[j] for j in range(3))
            - E[i, 0] * M_lean
            - E[i, 1] * M_steer
        )
        for i, e in enumerate(eqs)
    ]
    assert all(x == 0 for x in rest), rest
    out = {"M": M}
    c_parts = [_split_speed(x, 1) for x in C]
    k_parts = [_split_speed(x, 2) for x in K]
    assert all(x[1] == 0 for x in k_parts), "K must not hold terms linear in v"
    out["C0"] = sp.Matrix(3, 3, [x[0] for x in c_parts])
    out["C1"] = sp.Matrix(3, 3, [x[1] for x in c_parts])
    out["K0"] = sp.Matrix(3, 3, [x[0] for x in k_parts])
    out["K2"] = sp.Matrix(3, 3, [x[2] for x in k_parts])
    assert all(sp.diff(x, v) == 0 for x in [*M, *E])
    out["E"] = E
    assert all(ITyy not in x.free_symbols for m in out.values() for x in m)
    return out


DETAILED_STATES = ["u_y", "r", "phi", "u_phi", "phir", "u_phir", "delta", "u_delta", "F_r", "F_f"]


def front_load(torso: bool = True):
    """Static vertical load on the front wheel [N] (moment balance about the rear
    contact); the rear load is the rest of the weight."""
    p = S
    moment = p["mB"] * p["xB"] + p["mH"] * p["xH"] + p["mF"] * p["w"]
    if torso:
        moment += p["mT"] * p["xT"]
    return p["g"] * moment / p["w"]


def rear_load(torso: bool = True):
    p = S
    total = p["mR"] + p["mB"] + p["mH"] + p["mF"] + (p["mT"] if torso else 0)
    return p["g"] * total - front_load(torso)


def detailed_matrices(res, torso: bool = True) -> dict[str, sp.Matrix]:
    """Mx, A0, A1, A2, B of Mx x' = (A0 + v A1 + v^2 A2) x + B f with
    x = [u, r, roll, roll rate, lean, lean rate, steer, steer rate, F_rear, F_front]
    and f = [steer torque, lean torque, lateral force]; plus the contacts' lateral
    slip velocities (V0 + v V1) x, one row per tyre. With ``torso=False`` (from
    ``derive(True, torso=False)``) the lean and lean rate states and the lean
    torque input are absent."""
    p = S
    dq, du, dud = res["dq"], res["du"], res["dud"]
    phi, delta, phir = res["coords"]
    # Static loads: the derivation's front contact multiplier is the upward load.
    assert sp.simplify(res["lam0"][2] + front_load(torso)) == 0, res["lam0"]
    assert all(x == 0 for x in res["lam0"][:2])
    if torso:
        uy, r, uphi, udelta, uphir = res["independent"]
        x = [du[uy], du[r], dq[phi], du[uphi], dq[phir], du[uphir], dq[delta], du[udelta]]
        xd = [dud[uy], dud[r], du[uphi], dud[uphi], du[uphir], dud[uphir], du[udelta]]
        xd += [dud[udelta]]
        inputs = [M_steer, M_lean, F_dist]
        eq = {uy: res["equations"][0], r: res["equations"][1]}
        eq.update(
            {uphi: res["equations"][2], udelta: res["equations"][3], uphir: res["equations"][4]}
        )
        rows = [eq[uy], eq[r], None, eq[uphi], None, eq[uphir], None, eq[udelta]]
        accelerations = (3, 5, 7, 0, 1)
    else:
        uy, r, uphi, udelta = res["independent"]
        x = [du[uy], du[r], dq[phi], du[uphi], dq[delta], du[udelta]]
        xd = [dud[uy], dud[r], du[uphi], dud[uphi], du[udelta], dud[udelta]]
        inputs = [M_steer, F_dist]
        eq = dict(zip((uy, r, uphi, udelta), res["equations"], strict=True))
        rows = [eq[uy], eq[r], None, eq[uphi], None, eq[udelta]]
        accelerations = (0, 1, 3, 5)
    n_mech = len(x)
    x += [F_rear, F_front]
    xd += [sp.Symbol("dF_r"), sp.Symbol("dF_f")]
    n = len(x)
    Mx = sp.zeros(n, n)
    A = sp.zeros(n, n)
    Bm = sp.zeros(n, len(inputs))
    for i, e in enumerate(rows):
        if e is None:  # kinematics: q' = u
            Mx[i, i] = 1
            A[i, i + 1] = 1
            continue
        for j in range(n):
            if j in accelerations:
                Mx[i, j] = -_coefficient(e, xd[j])
            A[i, j] = _coefficient(e, x[j])
        for j, f in enumerate(inputs):
            Bm[i, j] = _coefficient(e, f)
        rest = sp.expand(
            e
            + sum(Mx[i, j] * xd[j] for j in range(n))
            - sum(A[i, j] * x[j] for j in range(n))
            - sum(Bm[i, j] * f for j, f in enumerate(inputs))
        )
        assert rest == 0, rest
    # Tyres: sigma F' = -v F + Fz (C_alpha alpha + C_gamma gamma) v, alpha = -v_lat / v.
    loads = [rear_load(torso), front_load(torso)]
    tyre = [(p["CaR"], p["CgR"], p["sR"]), (p["CaF"], p["CgF"], p["sF"])]
    slip_rows = []
    for k in range(2):
        ca, cg, sigma = tyre[k]
        i = n_mech + k
        vlat = res["v_lat"][k]
        gamma = res["camber"][k]
        rhs = -v * x[i] - loads[k] * ca * vlat + v * loads[k] * cg * gamma
        Mx[i, i] = sigma
        for j in range(n):
            A[i, j] = _coefficient(rhs, x[j])
        assert sp.expand(rhs - sum(A[i, j] * x[j] for j in range(n))) == 0
        slip_rows.append([_coefficient(vlat, xj) for xj in x])
    parts = [_split_speed(e, 2) for e in A]
    out = {"Mx": Mx}
    for k in range(3):
        out[f"A{k}"] = sp.Matrix(n, n, [e[k] for e in parts])
    assert all(sp.diff(e, v) == 0 for e in [*Mx, *Bm])
    out["B"] = Bm
    slip = [[_split_speed(e, 1) for e in row] for row in slip_rows]
    out["V0"] = sp.Matrix(2, n, lambda i, j: slip[i][j][0])
    out["V1"] = sp.Matrix(2, n, lambda i, j: slip[i][j][1])
    assert all(ITyy not in x.free_symbols for m in out.values() for x in m)
    return out


# ---------------------------------------------------------------------------
# Code generation
# ---------------------------------------------------------------------------

HEADER = "GENERATED by derivation/derive_models.py — do not edit."


# The generated models: kind -> (has a torso, has tyres, struct name, module doc).
KINDS = {
    "extended": (
        True,
        False,
        "ExtendedCoefficients",
        [
            "Coefficients of the extended benchmark model (rear frame + torso + front",
            "frame, no-slip wheels): M q'' + (C0 + v C1) q' + (K0 + v^2 K2) q = E f with",
            "q = [roll, lean, steer], f = [lean torque, steer torque]; gravity and the",
            "hinge spring are inside K0.",
        ],
    ),
    "detailed": (
        True,
        True,
        "DetailedCoefficients",
        [
            "Coefficients of the detailed bicycle-rider model with laterally slipping",
            "tyres: Mx x' = (A0 + v A1 + v^2 A2) x + B f with x = [u, r, roll, roll",
            "rate, lean, lean rate, steer, steer rate, F_rear, F_front] and f = [steer",
            "torque, lean torque, lateral force]; V0 + v V1 gives the contacts' lateral",
            "slip velocities [rear, front] from x.",
        ],
    ),
    "detailed_no_torso": (
        False,
        True,
        "DetailedNoTorsoCoefficients",
        [
            "Coefficients of the detailed model without the torso (the Whipple bodies on",
            "laterally slipping tyres): Mx x' = (A0 + v A1 + v^2 A2) x + B f with",
            "x = [u, r, roll, roll rate, steer, steer rate, F_rear, F_front] and",
            "f = [steer torque, lateral force at the rear body's centre of mass];",
            "V0 + v V1 gives the contacts' lateral slip velocities [rear, front] from x.",
        ],
    ),
}


def _rust_names(with_tyres: bool) -> dict:
    names = {S[k]: sp.Symbol(f"p_{rust}") for k, (rust, _) in WHIPPLE.items()}
    names.update({S[k]: sp.Symbol(f"t_{field}") for k, (field, _) in TORSO.items()})
    if with_tyres:
        names.update({S[k]: sp.Symbol(f"{wheel}_{field}") for k, (wheel, field) in TYRES.items()})
    names[sp.Symbol("on_torso")] = sp.Symbol("on_torso")
    return names


def _flatten(matrices: dict[str, sp.Matrix]):
    """(matrix name, i, j, expression) for every non-zero entry, in a fixed order."""
    entries = []
    for name, mat in matrices.items():
        for i in range(mat.rows):
            for j in range(mat.cols):
                if mat[i, j] != 0:
                    entries.append((name, i, j, mat[i, j]))
    return entries


def _cse(entries, rename):
    exprs = [e.xreplace(rename) for *_, e in entries]
    return sp.cse(exprs, symbols=sp.numbered_symbols("x"), optimizations="basic", order="canonical")


def _rust(expr) -> str:
    """rust_code with every integer literal made an f64 (except powi exponents)."""
    text = sp.rust_code(expr)
    text = re.sub(r"(?<![\w.])(\d+)(?![\w.])", r"\1.0", text)
    return re.sub(r"powi\((\d+)\.0\)", r"powi(\1)", text)


def rust_module(kind: str, matrices: dict[str, sp.Matrix]) -> str:
    with_torso, with_tyres, struct, doc = KINDS[kind]
    rename = _rust_names(with_tyres)
    entries = _flatten(matrices)
    subexpressions, reduced = _cse(entries, rename)
    used = set()
    for _, e in subexpressions:
        used |= e.free_symbols
    for e in reduced:
        used |= e.free_symbols
    fn = f"{kind}_coefficients"
    lines = [f"//! {HEADER}", "//!"]
    lines += [f"//! {line}" for line in doc]
    lines += [""]
    if with_torso:
        lines += ["use crate::models::torso::TorsoParameters;"]
    if with_tyres:
        lines += ["use crate::models::tyres::TyreParameters;"]
    lines += ["use crate::params::WhippleParameters;", ""]
    shapes = {name: (mat.rows, mat.cols) for name, mat in matrices.items()}
    lines += [
        "/// The generated coefficient matrices, row-major arrays (see the module doc).",
        "#[derive(Debug, Clone, Copy, PartialEq)]",
        f"pub(crate) struct {struct} {{",
    ]
    for name, (nr, nc) in shapes.items():
        lines.append(f"    pub {name.lower()}: [[f64; {nc}]; {nr}],")
    lines += ["}", ""]
    args = "p: &WhippleParameters"
    if with_torso:
        args += ", t: &TorsoParameters"
    if with_tyres:
        args += ", tyres: &TyreParameters"
    if with_torso:
        args += ", on_torso: f64"
        lines += [
            "/// The coefficient matrices from the parameters; `on_torso` is 1 when the steer",
            "/// torque is reacted on the rider's torso and 0 when on the rear frame.",
        ]
    else:
        lines += [
            "/// The coefficient matrices from the parameters (the steer torque is reacted",
            "/// on the rear body).",
        ]
    lines += [
        "#[allow(clippy::too_many_lines, clippy::excessive_precision)]",
        "#[allow(unused_mut, unused_variables)]",
        f"pub(crate) fn {fn}({args}) -> {struct} {{",
    ]
    for k, (rust, _) in WHIPPLE.items():
        sym = rename[S[k]]
        if sym in used:
            lines.append(f"    let {sym} = p.{rust};")
    for k, (field, _) in TORSO.items():
        sym = rename[S[k]]
        if sym in used:
            lines.append(f"    let {sym} = t.{field};")
    if with_tyres:
        for k, (wheel, field) in TYRES.items():
            sym = rename[S[k]]
            if sym in used:
                lines.append(f"    let {sym} = tyres.{wheel}.{field};")
    for name, e in subexpressions:
        lines.append(f"    let {name} = {_rust(e)};")
    for name, (nr, nc) in shapes.items():
        lines.append(f"    let mut {name.lower()} = [[0.0; {nc}]; {nr}];")
    for (name, i, j, _), e in zip(entries, reduced, strict=True):
        lines.append(f"    {name.lower()}[{i}][{j}] = {_rust(e)};")
    fields = ", ".join(name.lower() for name in shapes)
    lines += [f"    {struct} {{ {fields} }}", "}", ""]
    return "\n".join(lines)


def _py_names(with_tyres: bool) -> dict:
    names = {S[k]: sp.Symbol(k) for k in WHIPPLE}
    names.update({S[k]: sp.Symbol(f"torso_{field}") for k, (field, _) in TORSO.items()})
    names[sp.Symbol("on_torso")] = sp.Symbol("on_torso")
    if with_tyres:
        names.update({S[k]: sp.Symbol(f"{wheel}_{field}") for k, (wheel, field) in TYRES.items()})
    return names


def python_module(kind: str, matrices: dict[str, sp.Matrix]) -> str:
    with_torso, with_tyres, _, _ = KINDS[kind]
    rename = _py_names(with_tyres)
    entries = _flatten(matrices)
    subexpressions, reduced = _cse(entries, rename)
    used = set()
    for _, e in subexpressions:
        used |= e.free_symbols
    for e in reduced:
        used |= e.free_symbols
    args = "p: Mapping[str, float]"
    if with_torso:
        args += ", torso: Mapping[str, float]"
    if with_tyres:
        args += ", tyres: Mapping[str, Mapping[str, float]]"
    if with_torso:
        args += ", on_torso: float = 1.0"
        doc = [
            '    """The coefficient matrices by name; ``on_torso`` is 1 when the steer torque is',
            '    reacted on the rider\'s torso, 0 when on the rear frame."""',
        ]
    else:
        doc = [
            '    """The coefficient matrices by name (the steer torque is reacted on the rear',
            '    body)."""',
        ]
    lines = [
        f'"""{HEADER}',
        "",
        f"Coefficient matrices of the {kind} model; see python/bikerider/reference/{kind}.py.",
        '"""',
        "",
        "# ruff: noqa: E501",
        "from __future__ import annotations",
        "",
        "import math",
        "from collections.abc import Mapping",
        "",
        "import numpy as np",
        "",
        "",
        f"def {kind}_coefficients(",
        f"    {args}",
        ") -> dict[str, np.ndarray]:",
        *doc,
    ]
    for k, (_, key) in WHIPPLE.items():
        if rename[S[k]] in used:
            lines.append(f'    {rename[S[k]]} = p["{key}"]')
    for k, (_, key) in TORSO.items():
        if rename[S[k]] in used:
            lines.append(f'    {rename[S[k]]} = torso["{key}"]')
    if with_tyres:
        for k, (wheel, field) in TYRES.items():
            if rename[S[k]] in used:
                lines.append(f'    {rename[S[k]]} = tyres["{wheel}"]["{field}"]')
    for name, e in subexpressions:
        lines.append(f"    {name} = {sp.pycode(e)}")
    for name, mat in matrices.items():
        lines.append(f"    {name} = np.zeros(({mat.rows}, {mat.cols}))")
    for (name, i, j, _), e in zip(entries, reduced, strict=True):
        lines.append(f"    {name}[{i}, {j}] = {sp.pycode(e)}")
    body = ", ".join(f'"{name}": {name}' for name in matrices)
    lines += [f"    return {{{body}}}", ""]
    return "\n".join(lines)


RUST_MOD = f"""//! {HEADER}
//!
//! Coefficient matrices of the extended and detailed models (the latter with and
//! without the torso) as derived symbolically
//! by `derivation/derive_models.py` (Kane's equations, linearised about upright
//! straight running). `tests/test_derivation_current.py` checks that these files are
//! what the derivation produces today.

pub(crate) mod detailed_matrices;
pub(crate) mod detailed_no_torso_matrices;
pub(crate) mod extended_matrices;
"""


def generate() -> dict[Path, str]:
    """Every generated file by path, from a fresh derivation."""
    extended = extended_matrices(derive(False))
    detailed = detailed_matrices(derive(True))
    no_torso = detailed_matrices(derive(True, torso=False), torso=False)
    rust_dir = ROOT / "rust" / "src" / "models" / "generated"
    py_dir = ROOT / "python" / "bikerider" / "reference"
    return {
        rust_dir / "mod.rs": RUST_MOD,
        rust_dir / "extended_matrices.rs": rust_module("extended", extended),
        rust_dir / "detailed_matrices.rs": rust_module("detailed", detailed),
        rust_dir / "detailed_no_torso_matrices.rs": rust_module("detailed_no_torso", no_torso),
        py_dir / "_generated_extended.py": python_module("extended", extended),
        py_dir / "_generated_detailed.py": python_module("detailed", detailed),
        py_dir / "_generated_detailed_no_torso.py": python_module("detailed_no_torso", no_torso),
    }


def _format(files: dict[Path, str]) -> dict[Path, str]:
    """rustfmt and ruff-format the generated text, so that the committed files are
    clean under the project's formatters and --check compares like with like."""
    out = {}
    for path, text in files.items():
        if path.suffix == ".rs":
            cmd = ["rustfmt", "--edition", "2021", "--emit", "stdout", "--quiet"]
        else:
            cmd = [sys.executable, "-m", "ruff", "format", "--line-length", "100", "-"]
        proc = subprocess.run(cmd, input=text, capture_output=True, text=True, check=True)
        out[path] = proc.stdout
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--check", action="store_true", help="exit 1 if a generated file is not current"
    )
    args = parser.parse_args(argv)
    start = time.perf_counter()
    files = _format(generate())
    stale = []
    for path, text in files.items():
        rel = path.relative_to(ROOT)
        if args.check:
            if not path.exists() or path.read_text() != text:
                stale.append(str(rel))
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
            print(f"wrote {rel}")
    print(f"derivation and code generation took {time.perf_counter() - start:.1f} s")
    if stale:
        print("not current (run python derivation/derive_models.py):", *stale, sep="\n  ")
        return 1
    return 0


if __name__ == "__main__":
    # sympy's printing and cse are deterministic for a fixed hash seed; pin it so
    # that the generated text never depends on the interpreter's randomisation.
    if os.environ.get("PYTHONHASHSEED") != "0":
        env = dict(os.environ, PYTHONHASHSEED="0")
        sys.exit(subprocess.run([sys.executable, *sys.argv], env=env).returncode)
    sys.exit(main())
