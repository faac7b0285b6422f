"""The geometry layer of the design variables (``bikerider.design``): the trail
against BicycleParameters' ``geometry.trail`` (an outside implementation), its
shipped bicycles, round trips, the rigid motion of the front frame, the core
against the NumPy reference (``bikerider.reference.design``), and bad input."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_bicycleparameters import FILES, NAMES

from bikerider import ParameterWarning, WhippleParameters, design
from bikerider.reference import design as ref

from conftest import whipple_parameters

bp = pytest.importorskip("bicycleparameters")
from bicycleparameters.geometry import trail as bp_trail  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore:Using UFloat objects with std_dev==0")

BENCH = WhippleParameters.benchmark()
CHANGES = {
    "head_angle": st.floats(math.radians(60), math.radians(80)),
    "fork_offset": st.floats(0.0, 0.08),
    "front_wheel_radius": st.floats(0.2, 0.45),
    "rear_wheel_radius": st.floats(0.2, 0.45),
    "wheelbase": st.floats(0.8, 1.3),
}


def _params(values: dict[str, float]) -> WhippleParameters:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ParameterWarning)
        return WhippleParameters(values)


def _front_tensor(p: WhippleParameters) -> np.ndarray:
    return np.array([[p.IHxx, 0, p.IHxz], [0, p.IHyy, 0], [p.IHxz, 0, p.IHzz]])


def test_the_benchmark_geometry_is_the_published_one():
    g = design.geometry(BENCH)
    assert g.head_angle_deg == pytest.approx(72.0, abs=1e-12)
    assert g.steer_axis_tilt == pytest.approx(math.pi / 10, abs=1e-15)
    assert g.trail == 0.08
    assert (g.front_wheel_radius, g.rear_wheel_radius, g.wheelbase) == (0.35, 0.3, 1.02)
    lam = math.pi / 10
    assert g.fork_offset == pytest.approx(0.35 * math.sin(lam) - 0.08 * math.cos(lam), abs=1e-15)
    # Its value to 6 digits, 0.032071 m, and BicycleParameters' trail of it.
    assert round(g.fork_offset, 6) == 0.032071
    assert float(bp_trail(0.35, lam, g.fork_offset)[0]) == pytest.approx(0.08, abs=1e-15)


@settings(max_examples=200, deadline=None)
@given(
    rf=st.floats(0.05, 1.0),
    lam=st.floats(-1.2, 1.2),
    d=st.floats(-0.2, 0.2),
)
def test_trail_of_a_geometry_is_bicycleparameters_trail(rf, lam, d):
    # A set with fork offset d built by changing the benchmark's geometry.
    p = design.with_geometry(
        BENCH, head_angle=math.pi / 2 - lam, fork_offset=d, front_wheel_radius=rf
    )
    g = design.geometry(p)
    expected = float(bp_trail(rf, lam, d)[0])
    assert g.trail == pytest.approx(expected, rel=1e-12, abs=1e-14)
    assert g.fork_offset == pytest.approx(d, abs=1e-13)
    assert g.head_angle == pytest.approx(math.pi / 2 - lam, abs=1e-12)


@pytest.mark.parametrize("path", FILES, ids=NAMES)
def test_shipped_bicycles_geometry_gives_their_trail_and_head_angle(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ParameterWarning)
        p = WhippleParameters.from_file(path)
    g = design.geometry(p)
    bicycle = bp.Bicycle(path.name[: -len("Benchmark.txt")], pathToData=str(path.parents[3]))
    values = {k: getattr(v, "nominal_value", v) for k, v in bicycle.parameters["Benchmark"].items()}
    assert g.head_angle == pytest.approx(math.pi / 2 - values["lam"], abs=1e-15)
    # Our fork offset, fed to their trail, gives their trail back.
    their = float(bp_trail(values["rF"], values["lam"], g.fork_offset)[0])
    assert their == pytest.approx(values["c"], abs=1e-14)
    # Real forks: offsets of a few centimetres (Silver's, with its 0.19 m trail,
    # comes out negative: -0.052 m).
    assert abs(g.fork_offset) < 0.1


@settings(max_examples=100, deadline=None)
@given(values=whipple_parameters(), data=st.data())
def test_core_matches_the_numpy_reference(values, data):
    p = _params(values)
    g = design.geometry(p)
    expected = ref.geometry(p)
    for name, value in expected.items():
        assert getattr(g, name) == pytest.approx(value, rel=1e-12, abs=1e-12)
    names = data.draw(st.sets(st.sampled_from(sorted(CHANGES)), min_size=1))
    changes = {n: data.draw(CHANGES[n]) for n in sorted(names)}
    q = design.with_geometry(p, **changes)
    r = ref.with_geometry(p, **changes)
    for name in p:
        assert q[name] == pytest.approx(r[name], rel=1e-12, abs=1e-12), name


@settings(max_examples=100, deadline=None)
@given(values=whipple_parameters(), angle=CHANGES["head_angle"])
def test_a_head_angle_change_turns_the_front_frame_rigidly(values, angle):
    p = _params(values)
    q = design.with_geometry(p, head_angle=angle)
    g0, g1 = design.geometry(p), design.geometry(q)
    assert g1.head_angle == pytest.approx(angle, abs=1e-12)
    assert g1.fork_offset == pytest.approx(g0.fork_offset, abs=1e-12)
    # Untouched parameters bit-identical.
    moved = {"lam", "c", "xH", "zH", "IHxx", "IHzz", "IHxz"}
    for name in p:
        if name not in moved:
            assert q[name] == p[name], name
    # The front frame: mass and inertia invariants kept.
    assert q.mH == p.mH
    t0, t1 = _front_tensor(p), _front_tensor(q)
    assert np.trace(t1) == pytest.approx(np.trace(t0), rel=1e-12)
    np.testing.assert_allclose(
        np.linalg.eigvalsh(t1), np.linalg.eigvalsh(t0), rtol=1e-12, atol=1e-15
    )

    # Its mass centre keeps its distance from the front wheel centre, which stays
    # at height rF above the front contact: the wheel stays on the ground.
    def radius(s: WhippleParameters) -> float:
        return math.hypot(s.xH - s.w, s.zH + s.rF)

    assert radius(q) == pytest.approx(radius(p), rel=1e-12)
    assert (q.w, q.rF) == (p.w, p.rF)

    # The turn is by the change of tilt: the bearing atan2(x, z) of the mass
    # centre about the wheel centre grows by lam1 - lam0, as the axis's does
    # (its upward direction (-sin lam, -cos lam) has bearing lam - pi).
    def bearing(s: WhippleParameters) -> float:
        return math.atan2(s.xH - s.w, s.zH + s.rF)

    turn = (q.lam - p.lam) - (bearing(q) - bearing(p))
    assert math.remainder(turn, 2 * math.pi) == pytest.approx(0.0, abs=1e-10)


@settings(max_examples=100, deadline=None)
@given(values=whipple_parameters(), angle=CHANGES["head_angle"])
def test_round_trips(values, angle):
    p = _params(values)
    g = design.geometry(p)
    q = design.with_geometry(p, head_angle=angle)
    assert design.geometry(q).head_angle == pytest.approx(angle, abs=1e-12)
    back = design.with_geometry(q, head_angle=g.head_angle)
    for name in p:
        assert back[name] == pytest.approx(p[name], rel=1e-12, abs=1e-13), name
    # No change at all is the same set, to the bit.
    assert design.with_geometry(p) == p
    assert design.with_geometry(p, head_angle=g.head_angle, wheelbase=p.w) == p


@settings(max_examples=100, deadline=None)
@given(values=whipple_parameters(), data=st.data())
def test_the_result_depends_on_the_new_geometry_not_the_order(values, data):
    p = _params(values)
    names = data.draw(st.permutations(sorted(CHANGES)))
    changes = {n: data.draw(CHANGES[n]) for n in names}
    together = design.with_geometry(p, **changes)
    one_by_one = p
    for name in names:
        one_by_one = design.with_geometry(one_by_one, **{name: changes[name]})
    for name in p:
        assert one_by_one[name] == pytest.approx(together[name], rel=1e-12, abs=1e-13), name


def test_other_changes_move_what_the_rule_says():
    lam = math.pi / 10
    # Wheel base: the front wheel and front frame forward, trail kept.
    q = design.with_geometry(BENCH, wheelbase=1.12)
    assert q.xH == pytest.approx(BENCH.xH + 0.1, abs=1e-15) and q.zH == BENCH.zH
    assert q.c == BENCH.c and q.xB == BENCH.xB
    # Fork offset: the axis and front frame move across the axis, trail follows.
    q = design.with_geometry(BENCH, fork_offset=0.05)
    delta = 0.05 - design.geometry(BENCH).fork_offset
    assert q.xH == pytest.approx(BENCH.xH - delta * math.cos(lam), abs=1e-15)
    assert q.zH == pytest.approx(BENCH.zH + delta * math.sin(lam), abs=1e-15)
    assert q.c == pytest.approx(BENCH.c - delta / math.cos(lam), abs=1e-15)
    # Front wheel radius: wheel centre and front frame up, the head angle and the
    # fork offset kept, so the trail grows by the rise times tan(lam).
    q = design.with_geometry(BENCH, front_wheel_radius=0.4)
    assert q.zH == pytest.approx(BENCH.zH - 0.05, abs=1e-15) and q.xH == BENCH.xH
    assert q.c == pytest.approx(BENCH.c + 0.05 * math.tan(lam), abs=1e-15)
    # Rear wheel radius: nothing but the rear wheel.
    q = design.with_geometry(BENCH, rear_wheel_radius=0.35)
    assert {n for n in BENCH if q[n] != BENCH[n]} == {"rR"}


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"head_angle": math.nan}, "head_angle = NaN"),
        ({"head_angle": 3.5}, r"head_angle = 3.5: must lie within \(0, pi\)"),
        ({"wheelbase": 0.0}, "wheelbase = 0: must be positive"),
        ({"front_wheel_radius": -0.3}, "front_wheel_radius = -0.3"),
        ({"rear_wheel_radius": math.inf}, "rear_wheel_radius = inf"),
        ({"fork_offset": math.inf}, "fork_offset = inf"),
        ({"trail": 0.1}, "trail = 0.1: is derived"),
        ({"rake": 0.1}, "geometry change = rake: is unknown"),
        ({"wheelbase": True}, "wheelbase = True: must be a real number"),
        ({"wheelbase": "1.1"}, "wheelbase = '1.1': must be a real number"),
        # A valid value whose result is not: a 1e3 m fork offset.
        ({"fork_offset": 1e3}, "parameter 'c'"),
    ],
)
def test_bad_geometry_changes_are_named(changes, message):
    with pytest.raises(ValueError, match=message):
        design.with_geometry(BENCH, **changes)


def test_a_design_space_applies_and_validates():
    space = design.DesignSpace(
        BENCH,
        {"head_angle": (1.0, 1.5), "front_frame.mass_scale": (0.5, 2.0), "mB": (50.0, 100.0)},
    )
    assert space.names == ("head_angle", "front_frame.mass_scale", "mB")
    same = design.DesignSpace(
        BENCH.as_dict(),
        {
            "head_angle": np.array([1.0, 1.5]),
            "front_frame.mass_scale": [np.float64(0.5), 2],
            "mB": (50.0, 100.0),
        },
    )
    np.testing.assert_array_equal(same.bounds, space.bounds)
    np.testing.assert_array_equal(space.bounds, [[1.0, 1.5], [0.5, 2.0], [50.0, 100.0]])
    assert space.bounds.dtype == np.float64
    x = np.array([math.radians(70), 2.0, 70.0])
    q = space.apply(x)
    scaled = BENCH.replace(mH=8.0, IHxx=2 * BENCH.IHxx, IHyy=0.12, IHzz=2 * BENCH.IHzz)
    scaled = scaled.replace(IHxz=2 * BENCH.IHxz, mB=70.0)
    expected = design.with_geometry(scaled, head_angle=math.radians(70))
    for name in BENCH:
        assert q[name] == pytest.approx(expected[name], rel=1e-15, abs=1e-16), name
    assert space.is_feasible(x) and space.is_feasible(x).reason == ""
    # Out of bounds: infeasible, named.
    out = space.is_feasible([1.6, 1.0, 70.0])
    assert not out and "head_angle = 1.6" in out.reason
    with pytest.raises(ValueError, match=r"head_angle = 1.6: must be finite and within"):
        space.apply([1.6, 1.0, 70.0])


def test_an_invalid_candidate_is_a_named_constraint_violation():
    space = design.DesignSpace(
        BENCH, {"mR": (0.0, 3.0), "mB": (0.0, 100.0), "mH": (0.0, 5.0), "mF": (0.0, 3.0)}
    )
    reason = space.is_feasible([0.0, 0.0, 0.0, 0.0]).reason
    assert "candidate = mR=0, mB=0, mH=0, mF=0: is not a valid bicycle" in reason
    assert "total mass" in reason
    with pytest.raises(ValueError, match="candidate = mR=0, mB=0"):
        space.apply([0.0, 0.0, 0.0, 0.0])
    # A frame shift that puts the front frame 200 m away: out of the ranges.
    space = design.DesignSpace(BENCH, {"front_frame.x_shift": (-1.0, 500.0)})
    assert "parameter 'xH'" in space.is_feasible([300.0]).reason


@pytest.mark.parametrize(
    ("variables", "message"),
    [
        ({"rake": (0.0, 1.0)}, "design variable = rake: is unknown"),
        ({"trail": (0.0, 1.0)}, "design variable = trail: is derived"),
        ({"front_wheel.z_shift": (0.0, 1.0)}, "front_wheel.z_shift: a wheel's centre"),
        ({"mB": (80.0, 80.0)}, r"bounds of mB = \(80, 80\): must have lower < upper"),
        ({"mB": (90.0, 80.0)}, "inverted"),
        ({"mB": (math.nan, 80.0)}, "bounds of mB = .*must be finite"),
        ({"mB": (0.0, math.inf)}, "must be finite"),
        ({"rear_body.inertia_scale": (-1.0, 2.0)}, "non-negative"),
        ({"mB": (1.0,)}, "bounds of mB = .*must be two numbers"),
        ({"mB": "ab"}, "bounds of mB = .*must be two numbers"),
        ({"mB": (1.0, "2")}, "bounds of mB = '2': must be a real number"),
        ({"mB": (False, 2.0)}, "bounds of mB = False: must be a real number"),
        ({"lam": (0.1, 0.4), "head_angle": (1.0, 1.4)}, "head_angle: sets what 'lam' sets"),
        ({"xH": (0.8, 1.0), "front_frame.x_shift": (0.0, 1.0)}, "sets what 'xH' sets"),
        ({}, "at least one"),
    ],
)
def test_bad_design_spaces_are_named(variables, message):
    with pytest.raises(ValueError, match=message):
        design.DesignSpace(BENCH, variables)


def test_a_candidate_of_the_wrong_size_is_refused():
    space = design.DesignSpace(BENCH, {"mB": (50.0, 100.0)})
    for bad in ([], [70.0, 1.0]):
        with pytest.raises(ValueError, match="must hold one value per variable"):
            space.apply(bad)
        with pytest.raises(ValueError, match="must hold one value per variable"):
            space.is_feasible(bad)
    with pytest.raises(ValueError, match="x has shape"):
        space.apply([[70.0]])
