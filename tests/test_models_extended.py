"""The extended benchmark model (rear frame + upper torso), NumPy reference: its
limits and properties (docs/models.rst)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from bikerider.reference import extended as ext
from bikerider.reference import whipple as ref

from conftest import whipple_parameters

SPEEDS = [0.0, 2.0, 4.0, 6.0]


def subset_error(subset: np.ndarray, superset: np.ndarray) -> float:
    """Largest distance from each of ``subset`` to the nearest of ``superset``."""
    return float(np.abs(subset[:, None] - superset[None, :]).min(axis=1).max())


def torso_content(bicycle, torso, speed):
    """Eigenvalues (sorted) and the torso content |lean| / (|roll| + |lean| + |steer|)
    of their eigenvectors."""
    A, _ = ext.state_space(bicycle, torso, speed)
    values, vectors = np.linalg.eig(A)
    order = np.lexsort((values.imag, values.real))
    values, vectors = values[order], vectors[:, order]
    content = np.abs(vectors[1]) / np.abs(vectors[:3]).sum(axis=0)
    return values, content


@pytest.fixture(scope="module")
def rear_frame():
    return ext.benchmark_rear_frame()


def test_default_split_merges_back_to_the_benchmark(rear_frame):
    assert rear_frame["mB"] == pytest.approx(34.0)
    assert rear_frame["xB"] == pytest.approx(0.345)
    assert rear_frame["zB"] == pytest.approx(-0.765)
    merged = ext.merge_torso(rear_frame, ext.DEFAULT_TORSO)
    for name, value in ref.BENCHMARK.items():
        assert merged[name] == pytest.approx(value, abs=1e-12), name


def test_split_rejects_non_physical_remainders():
    with pytest.raises(ValueError, match="torso mass"):
        ext.split_torso(ref.BENCHMARK, dict(ext.DEFAULT_TORSO, mass=85.0))
    with pytest.raises(ValueError, match="not physical"):
        ext.split_torso(ref.BENCHMARK, dict(ext.DEFAULT_TORSO, Ixx=9.0))


@given(whipple_parameters(), st.floats(0.05, 0.5), st.floats(-0.3, 0.3), st.floats(-0.2, 0.2))
def test_locked_torso_is_the_whipple_model_of_the_merged_body(p, fraction, dz, dx):
    """Deleting the lean row and column (the hinge locked) leaves exactly the
    Meijaard (2007) matrices of the merged rear body: the derivation against the
    hand-written benchmark expressions, over random bicycles and torsos offset
    from the rear frame in x and z (the lean row and column are checked against a
    hand-derived pendulum in test_physics_extended.py)."""
    torso = dict(
        ext.DEFAULT_TORSO,
        mass=fraction * p["mB"],
        x=p["xB"] + dx,
        z=p["zB"] + dz,
        Ixx=0.3 * fraction * p["IBxx"],
        Izz=0.3 * fraction * p["IBzz"],
        Ixz=0.3 * fraction * p["IBxz"],
    )
    try:
        rear = ext.split_torso(p, torso)
    except ValueError:
        assume(False)
    assume(ref.is_physical(rear))
    mats = ext.coefficient_matrices(rear, torso)
    M, C1, K0, K2 = ref.canonical_matrices(ext.merge_torso(rear, torso))
    idx = np.ix_([0, 2], [0, 2])
    scale = np.abs(mats["M"]).max()
    np.testing.assert_allclose(mats["M"][idx], M, atol=1e-10 * scale)
    np.testing.assert_allclose(mats["C1"][idx], C1, atol=1e-10 * scale)
    np.testing.assert_allclose(mats["K0"][idx], p["g"] * K0, atol=1e-9 * scale)
    np.testing.assert_allclose(mats["K2"][idx], K2, atol=1e-10 * scale)
    np.testing.assert_allclose(mats["C0"][idx], 0.0, atol=1e-12)
    # Symmetric mass matrix; hinge spring and damper on the lean diagonal only.
    np.testing.assert_allclose(mats["M"], mats["M"].T, atol=1e-12 * scale)


@pytest.mark.parametrize("speed", SPEEDS)
def test_stiff_hinge_converges_to_the_whipple_benchmark(rear_frame, speed):
    want = ref.eigenvalues(ref.BENCHMARK, speed)[0]
    errors = []
    for exponent in range(3, 10):
        torso = dict(ext.DEFAULT_TORSO, stiffness=10.0**exponent)
        got = ext.eigenvalues(rear_frame, torso, speed)[0]
        errors.append(subset_error(want, got))
        # The extra torso pair runs off along the imaginary axis.
        assert np.abs(got.imag).max() > 0.9 * np.sqrt(10.0**exponent / 4.71)
    assert all(b < a or b < 1e-8 for a, b in zip(errors, errors[1:], strict=False)), errors
    assert errors[-1] < 1e-6, errors


@pytest.mark.parametrize("speed", [0.0, 3.0, 6.0])
def test_massless_torso_leaves_the_rear_frame_and_a_decoupled_hinge(rear_frame, speed):
    want = ref.eigenvalues(rear_frame, speed)[0]
    base = ext.DEFAULT_TORSO
    errors = []
    # From a hundredth of the torso on: with the default damper (10 N m s/rad) the
    # hinge is overdamped only once c^2 > 4 k I, i.e. I below 0.2 kg m^2; a tenth
    # of the torso still gives an oscillatory lean mode.
    for exponent in range(2, 7):
        scale = 10.0**-exponent
        torso = dict(base, **{k: base[k] * scale for k in ("mass", "Ixx", "Ixz", "Izz")})
        got = ext.eigenvalues(rear_frame, torso, speed)[0]
        errors.append(subset_error(want, got))
        # The decoupled overdamped hinge: the torso as a pendulum on a fixed
        # frame, I s^2 + c s + (k - m g l) = 0 with I = Ixx + m l^2 about the
        # hinge, whose slow root tends to -k/c and fast one to -c/I.
        arm = -torso["z"] - torso["hinge_height"]
        inertia = torso["Ixx"] + torso["mass"] * arm**2
        spring = torso["stiffness"] - torso["mass"] * 9.81 * arm
        slow = max(np.roots([inertia, torso["damping"], spring]).real)
        assert np.abs(got - slow).min() < 0.01 * abs(slow)
        assert got.real.min() < -0.5 * base["damping"] / (base["Ixx"] * scale)
    assert all(b < a for a, b in zip(errors, errors[1:], strict=False)), errors
    assert errors[-1] < 1e-4


@pytest.mark.parametrize("speed", [0.0, *np.linspace(0.5, 10.0, 20)])
def test_free_torso_has_an_unstable_real_root_at_every_speed(rear_frame, speed):
    torso = dict(ext.DEFAULT_TORSO, stiffness=0.0, damping=0.0)
    values, content = torso_content(rear_frame, torso, speed)
    torso_roots = values[(content > 0.6) & (values.imag == 0)]
    assert np.any(torso_roots.real > 2.0), (values, content)


@pytest.mark.parametrize("speed", np.linspace(0.0, 10.0, 11))
def test_lean_mode_is_stable_and_oscillatory_with_the_default_hinge(rear_frame, speed):
    """With the default hinge (128 N m/rad, 10 N m s/rad) every torso-dominated root
    is stable, and the lean mode is an oscillation (as in the paper's Fig. 2) at
    every speed from 0 to 10 m/s."""
    values, content = torso_content(rear_frame, ext.DEFAULT_TORSO, speed)
    assert np.all(values[content > 0.4].real < 0)
    best = np.argmax(np.where(values.imag != 0, content, 0))
    assert values[best].real < 0 and abs(values[best].imag) > 3.0, (values, content)
    assert content[best] > 0.4, (values, content)


def test_a_heavy_damper_overdamps_the_lean_mode(rear_frame):
    """50 N m s/rad (damping ratio about 1.3 on a fixed frame) leaves no
    torso-dominated oscillation at 2 m/s: the default must be lighter."""
    heavy = dict(ext.DEFAULT_TORSO, damping=50.0)
    values, content = torso_content(rear_frame, heavy, 2.0)
    assert not np.any((values.imag != 0) & (content > 0.4)), (values, content)


def test_steer_torque_reaction(rear_frame):
    lam = rear_frame["lam"]
    on_torso = ext.coefficient_matrices(rear_frame, ext.DEFAULT_TORSO)["E"]
    on_frame = ext.coefficient_matrices(rear_frame, ext.DEFAULT_TORSO, "rear_frame")["E"]
    np.testing.assert_allclose(on_torso, [[0, 0], [1, -np.sin(lam)], [0, 1]], atol=1e-15)
    np.testing.assert_allclose(on_frame, [[0, 0], [1, 0], [0, 1]], atol=1e-15)
    with pytest.raises(ValueError, match="steer_reaction"):
        ext.coefficient_matrices(rear_frame, ext.DEFAULT_TORSO, "handlebar")


def test_eigenvalues_are_sorted(rear_frame):
    values = ext.eigenvalues(rear_frame, ext.DEFAULT_TORSO, [1.0, 5.0])
    assert values.shape == (2, 6)
    for row in values:
        np.testing.assert_array_equal(row, row[np.lexsort((row.imag, row.real))])
