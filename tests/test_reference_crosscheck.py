"""The Rust core against the independent NumPy reference over random, physically
valid parameter sets (hypothesis)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from hypothesis import assume, example, given
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment

from bikerider import WhippleModel
from bikerider.reference import whipple as ref

from conftest import whipple_parameters

SPEEDS = np.linspace(0.0, 10.0, 21)


def _model(p):
    assume(ref.is_physical(p))
    return WhippleModel(p)


@given(whipple_parameters())
def test_canonical_matrices_equal_reference(p):
    got = _model(p).canonical_matrices()
    for name, want in zip(("M", "C1", "K0", "K2"), ref.canonical_matrices(p), strict=True):
        np.testing.assert_allclose(
            getattr(got, name), want, rtol=1e-12, atol=1e-12 * np.abs(want).max(), err_msg=name
        )


@given(whipple_parameters(), st.floats(-10.0, 10.0))
def test_state_space_equals_reference(p, speed):
    a, b = _model(p).state_space(speed)
    a_ref, b_ref = ref.state_space(p, speed)
    np.testing.assert_allclose(a, a_ref, rtol=1e-11, atol=1e-11 * np.abs(a_ref).max())
    np.testing.assert_allclose(b, b_ref, rtol=1e-11, atol=1e-11 * np.abs(b_ref).max())


def condition_numbers(a: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Eigenvalue condition numbers kappa_i = |x_i| |y_i| / |y_i^H x_i| from LAPACK's
    left and right eigenvectors, in the order of ``values``."""
    lam, left, right = scipy.linalg.eig(a, left=True, right=True)
    kappa = np.array(
        [
            np.linalg.norm(left[:, i])
            * np.linalg.norm(right[:, i])
            / max(abs(np.vdot(left[:, i], right[:, i])), 1e-300)
            for i in range(len(lam))
        ]
    )
    order = linear_sum_assignment(np.abs(values[:, None] - lam[None, :]))[1]
    return kappa[order]


@given(whipple_parameters())
def test_eigenvalues_equal_reference(p):
    """Tolerance: to first order a backward-stable eigensolver returns eigenvalues
    of A + E with |E| ~ eps |A|, so |d lambda_i| <= kappa_i |E|. Two such solvers
    (nalgebra's Schur form, LAPACK's dgeev) may differ by about twice that. We allow
    1e-10 kappa_i |A|_2, which is about 1e6 times the expected difference but still
    catches any wrong formula; kappa_i grows without bound near a double root (the
    speed where weave forms), where the first-order bound still holds as an upper
    bound."""
    model = _model(p)
    got = model.eigenvalues(SPEEDS)
    want = ref.eigenvalues(p, SPEEDS)
    for v, g, w in zip(SPEEDS, got, want, strict=True):
        a, _ = ref.state_space(p, v)
        rows, cols = linear_sum_assignment(np.abs(g[:, None] - w[None, :]))
        kappa = condition_numbers(a, g[rows])
        tolerance = 1e-10 * kappa * np.linalg.norm(a, 2)
        error = np.abs(g[rows] - w[cols])
        assert np.all(error <= tolerance), (v, error, tolerance)


#: Found by hypothesis: the weave pair splits into two real roots 7e-8 m/s before
#: one of them passes through zero (no capsize: the positive root never crosses).
SPLIT_NEXT_TO_ZERO = {
    **ref.BENCHMARK,
    **dict(w=1.05859375, c=0.0, lam=0.41796875, rR=0.25, rF=0.439453125, mR=1.25, mF=5.0),
    **dict(xB=0.1015625, zB=-1.296875, mB=82.0, xH=1.09375, zH=-0.875, mH=5.0),
    **dict(IRxx=0.0341796875, IRyy=0.068359375, IFxx=0.3696419298648834),
    **dict(IFyy=0.7392838597297668, IBxx=10.0, IByy=10.0, IBzz=10.0, IBxz=0.0),
    **dict(IHxx=0.11098866352994476, IHyy=0.125, IHzz=0.15151133647005527),
    **dict(IHxz=-0.03155516193029612),
}


@given(whipple_parameters())
@example(SPLIT_NEXT_TO_ZERO)
def test_critical_speeds_equal_reference(p):
    model = _model(p)
    got = model.critical_speeds(max_speed=20.0)
    want = ref.critical_speeds(p, max_speed=20.0)
    for name in ("weave", "capsize"):
        g, w = getattr(got, name), want[name]
        if w is None:
            assert g is None, (name, g)
        else:
            assert g == pytest.approx(w, abs=1e-9), name
    forming = [m.speed for m in got.merges if m.forms_pair]
    if want["merge"] is None:
        assert not forming
    else:
        assert forming, "core found no pair forming from real roots"
        assert forming[0] == pytest.approx(want["merge"], abs=1e-9)


@given(whipple_parameters())
def test_validation_agrees_with_reference_rules(p):
    """Both implementations accept the generated sets; breaking one rule is rejected."""
    assume(ref.is_physical(p))
    WhippleModel(p)
    broken = dict(p, IBxz=1.01 * math.sqrt(p["IBxx"] * p["IBzz"]))
    assert not ref.is_physical(broken)
    with pytest.raises(ValueError, match="IB"):
        WhippleModel(broken)
