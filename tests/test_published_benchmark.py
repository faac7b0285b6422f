"""The Whipple model against the published benchmark (Meijaard et al. 2007)."""

from __future__ import annotations

import numpy as np
import pytest

from bikerider import WhippleModel, WhippleParameters


@pytest.fixture(scope="module")
def model(published):
    return WhippleModel(published["parameters"])


def test_builtin_benchmark_equals_published_parameters(published):
    builtin = WhippleParameters.benchmark()
    assert builtin.as_dict() == pytest.approx(published["parameters"], rel=0, abs=0)


@pytest.mark.parametrize("name", ["M", "C1", "K0", "K2"])
def test_canonical_matrices_to_1e12_relative(model, published, name):
    got = getattr(model.canonical_matrices(), name)
    want = np.array(published["matrices"][name])
    # Exact zeros of the benchmark (C1[0,0], K2[:,0]) must come out as zeros; the
    # absolute floor is 1e-12 of the matrix's largest entry.
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())


def test_eigenvalues_0_to_10_to_1e10(model, published):
    for row in published["eigenvalues"]:
        want = list(row["real"])
        want = [complex(x) for x in want]
        if row["pair"] is not None:
            re, im = row["pair"]
            want += [complex(re, im), complex(re, -im)]
        want = np.array(want)
        got = model.eigenvalues(row["speed"])
        assert got.shape == (4,)
        for z in want:
            assert np.min(np.abs(got - z)) < 1e-10, (row["speed"], z, got)


def test_eigenvalues_are_sorted_by_real_then_imaginary(model):
    values = model.eigenvalues(np.linspace(0, 10, 41))
    for row in values:
        keys = [(z.real, z.imag) for z in row]
        assert keys == sorted(keys)


def test_critical_speeds_to_1e9(model, published):
    found = model.critical_speeds()
    assert found.weave == pytest.approx(published["weave_speed"], abs=1e-9)
    assert found.capsize == pytest.approx(published["capsize_speed"], abs=1e-9)
    assert found.stable_speed_range == pytest.approx((found.weave, found.capsize))
    weave_crossing = found.oscillatory_crossings[0]
    assert weave_crossing.frequency == pytest.approx(published["weave_frequency"], abs=1e-8)
    assert weave_crossing.direction == "stabilising"
    merge, *rest = found.merges
    assert not rest and merge.forms_pair
    merge_speed, double_root = merge.speed, merge.eigenvalue
    assert merge_speed == pytest.approx(published["double_root_speed"], abs=1e-9)
    # A double root is sensitive (an O(sqrt(eps)) split), so its value is checked
    # to 1e-6; its speed is a regular root of the discriminant and is precise.
    assert double_root == pytest.approx(published["double_root"], abs=1e-6)


def test_weave_is_marginal_at_the_weave_speed(model, published):
    values = model.eigenvalues(published["weave_speed"])
    pair = values[np.abs(values.imag) > 0]
    assert np.allclose(pair.real, 0.0, atol=1e-12)
    assert np.allclose(np.abs(pair.imag), published["weave_frequency"], atol=1e-10)


def test_mode_names(model):
    names = model.mode_names([0.0, 1.0, 5.0, 10.0])
    assert names[0] == ["caster", "capsize", "weave", "weave"]
    assert sorted(names[1]) == ["capsize", "caster", "weave", "weave"]
    values = model.eigenvalues(5.0)
    by_name = dict(zip(names[2], values, strict=True))
    assert by_name["caster"].real < -10
    assert by_name["capsize"].real == pytest.approx(-0.32286642900409, abs=1e-10)
    assert abs(by_name["weave"].imag) == pytest.approx(4.46486771378823, abs=1e-10)
    assert set(names[3]) == {"caster", "capsize", "weave"}


def test_state_space_structure(model):
    a, b = model.state_space(3.0)
    m = model.canonical_matrices()
    np.testing.assert_array_equal(a[:2, :2], 0.0)
    np.testing.assert_array_equal(a[:2, 2:], np.eye(2))
    np.testing.assert_allclose(b[2:], np.linalg.inv(m.M), rtol=1e-13)
    stacked_a, stacked_b = model.state_space(np.array([1.0, 3.0]))
    assert stacked_a.shape == (2, 4, 4) and stacked_b.shape == (2, 4, 2)
    np.testing.assert_array_equal(stacked_a[1], a)
    assert model.state_names == ["roll", "steer", "roll_rate", "steer_rate"]
    assert model.input_names == ["roll_torque", "steer_torque"]


def test_eigenvectors_satisfy_their_equations(model):
    a, _ = model.state_space(2.5)
    eig = model.eigenvectors(2.5)
    for k, lam in enumerate(eig.values):
        x, q = eig.right[:, k], eig.left[:, k]
        assert np.linalg.norm(a @ x - lam * x) < 1e-12
        assert np.linalg.norm(q.conj() @ a - lam * q.conj()) < 1e-12
        assert np.linalg.norm(x) == pytest.approx(1.0)
