"""The whole closed loop exported as one discrete-time linear system
(``bikerider.rider.closed_loop_system``): its eigenvalues against the NumPy
reference's own realisation of the loop, its curvature-step response against
``simulate`` (exact integrator) on the Whipple plant, and the python-control
and SciPy exports.

Why ``simulate`` runs at Ts/10 in the response tests: its exact integrator is
exact for the plant's states at any step, but integrates the rear contact
point's position by Simpson's rule (order 4), and the rider reads the
lateral deviation from that position; at h = Ts that quadrature error is about
5e-9 of the response, at h = Ts/10 about 1e-12 (measured), below what the
tests assert. The remaining difference is the ground-plane kinematics the
simulation keeps nonlinear: relative O(κ²) (the models are mirror-symmetric,
so no κ term), about 1e-8 at κ = 1e-4 and 1e-12 at κ = 1e-6.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st
from physics_sets import core_only, kinematic_rows, rider_sets

from bikerider import DetailedModel, ExtendedModel, WhippleModel, paths
from bikerider.reference import detailed as ref_detailed
from bikerider.reference import extended as ref_extended
from bikerider.reference import rider as ref_rider
from bikerider.reference import whipple as ref_whipple
from bikerider.rider import ClosedLoopSystem, Rider, closed_loop_system
from bikerider.simulate import simulate

pytestmark = core_only

OUTPUTS = [
    "lateral_deviation",
    "heading_error",
    "roll",
    "steer",
    "applied_steer_torque",
    "commanded_steer_torque",
]

RIDERS = {
    "predicting, 0.1 s": Rider(perception_delay=0.1),
    "predicting, no delay": Rider(perception_delay=0.0),
    "not predicting, 0.05 s": Rider(perception_delay=0.05, prediction=False),
    "not predicting, no delay": Rider(perception_delay=0.0, prediction=False),
}


def linear_response(system: ClosedLoopSystem, u: np.ndarray) -> np.ndarray:
    """y_k from X_0 = 0, by the recursion itself."""
    x = np.zeros(system.A.shape[0])
    out = np.empty((len(u), system.C.shape[0]))
    for k, value in enumerate(u):
        out[k] = system.C @ x + system.D[:, 0] * value
        x = system.A @ x + system.B[:, 0] * value
    return out


def step_manoeuvre(system: ClosedLoopSystem, kappa: float, clothoid_samples: int = 1):
    """A curve entry whose straight outlasts the preview (the loop starts from
    rest with nothing curved in view) and whose clothoid lasts whole samples;
    one sample of clothoid is the curvature step of the sampled input."""
    v, ts = system.speed, system.dt
    straight = v * ts * (system.lookahead + system.delay_samples + 30)
    return paths.curve_entry(
        speed=v,
        radius=1.0 / abs(kappa),
        direction="right" if kappa > 0 else "left",  # kappa > 0: a right-hand curve
        straight=straight,
        clothoid=v * ts * clothoid_samples,
        arc_time=3.0,
    )


def simulated_outputs(plant, rider: Rider, manoeuvre, every: int) -> np.ndarray:
    """The run's outputs at the rider's samples, at plant step Ts / every."""
    run = simulate(plant, rider, manoeuvre, integrator="exact", dt=rider.sample_time / every)
    columns = [
        run.lateral_deviation,
        run.heading_error,
        run.state("roll"),
        run.state("steer"),
        run.torque("steer_torque"),
        run.torque("steer_torque", applied=False),
    ]
    return np.column_stack(columns)[::every]


def relative_residual(system, plant, rider, kappa, every=10, clothoid_samples=1) -> np.ndarray:
    """max |simulated / κ − linear per unit κ| / max |linear|, per output."""
    manoeuvre = step_manoeuvre(system, kappa, clothoid_samples)
    simulated = simulated_outputs(plant, rider, manoeuvre, every)
    u = system.curvature_input(manoeuvre.path, len(simulated)) / kappa
    linear = linear_response(system, u)
    peak = np.abs(linear).max(axis=0)
    assert np.all(peak > 0)
    return np.abs(simulated / kappa - linear).max(axis=0) / peak


@pytest.mark.parametrize("speed", [3.0, 5.0, 7.0])
@pytest.mark.parametrize("which", list(RIDERS))
def test_curvature_step_response_equals_simulate_on_the_whipple_plant(speed, which):
    plant, rider = WhippleModel(), RIDERS[which]
    system = closed_loop_system(plant, rider, speed)
    assert system.output_names == OUTPUTS
    # kappa = 1e-6 (a 1000 km radius): the kinematic nonlinearity is 1e-12 of
    # the response; measured at most 2.2e-11 over these cases.
    residual = relative_residual(system, plant, rider, 1e-6)
    assert residual.max() < 1e-10, dict(zip(OUTPUTS, residual, strict=True))


@pytest.mark.parametrize("speed", [3.0, 7.0])
@pytest.mark.parametrize("kind", ["extended", "detailed"])
def test_the_step_response_equals_simulate_on_the_torso_and_tyre_plants(kind, speed):
    # The rider plans on the plant's Whipple reduction, the loop rides the
    # plant itself: measured at most 6.3e-11 (detailed, 3 m/s) over 3, 5 and
    # 7 m/s, predicting 0.1 s or not predicting 0.05 s.
    plant = PLANTS[kind]()
    for rider in (Rider(), Rider(perception_delay=0.05, prediction=False)):
        system = closed_loop_system(plant, rider, speed)
        residual = relative_residual(system, plant, rider, 1e-6)
        assert residual.max() < 2e-10, (rider.prediction, residual)


def test_a_rider_who_does_not_know_the_bicycle_equals_simulate_too():
    # The rider's internal model is the benchmark bicycle 20 % heavier in the
    # rear frame: its prediction no longer cancels the delay, and the loop
    # still equals the run (the internal model's states read from the plant
    # by name, its own design and prediction).
    heavier = WhippleModel().parameters.replace(mB=1.2 * WhippleModel().parameters["mB"])
    plant = WhippleModel()
    rider = Rider(internal_model=WhippleModel(heavier), perception_delay=0.1)
    system = closed_loop_system(plant, rider, 5.0)
    residual = relative_residual(system, plant, rider, 1e-6)
    assert residual.max() < 1e-10, residual
    loop = system.A[: system.n_loop, : system.n_loop]
    exact = closed_loop_system(plant, Rider(perception_delay=0.1), 5.0)
    # Not the loop of the rider who knows the bicycle.
    assert (
        np.abs(np.sort(np.abs(system.eigenvalues())) - np.sort(np.abs(exact.eigenvalues()))).max()
        > 1e-3
    )
    assert_same_spectrum(loop, reference_step_map(plant, rider, 5.0))


def test_the_residual_is_the_kinematic_nonlinearity_and_shrinks_with_kappa_squared():
    # From kappa = 1e-3 to 1e-4 the residual falls by 100 (cubic in kappa in
    # absolute terms, quadratic relative to the response), in every output;
    # at 1e-6 it is at the level of the quadrature.
    plant, rider = WhippleModel(), Rider()
    system = closed_loop_system(plant, rider, 5.0)
    large = relative_residual(system, plant, rider, 1e-3)
    small = relative_residual(system, plant, rider, 1e-4)
    ratio = large / small
    assert np.all((ratio > 80.0) & (ratio < 120.0)), ratio
    assert 1e-6 < large.max() < 1e-4, large


def test_a_curve_entry_on_a_large_radius_equals_simulate():
    # The first-order hold of the curvature is exact for a clothoid whose ends
    # lie on the sample grid: a 50-sample clothoid into a 1000 km arc.
    plant, rider = WhippleModel(), Rider()
    system = closed_loop_system(plant, rider, 4.0)
    residual = relative_residual(system, plant, rider, -1e-6, clothoid_samples=50)
    assert residual.max() < 1e-10, residual


def test_at_the_rider_sample_time_the_position_quadrature_shows():
    # simulate(..., integrator="exact", dt=Ts): the plant is exact, the rear
    # contact point's Simpson quadrature is not; 16x smaller at Ts/2 (order 4).
    plant, rider = WhippleModel(), Rider(perception_delay=0.05, prediction=False)
    system = closed_loop_system(plant, rider, 5.0)
    at_ts = relative_residual(system, plant, rider, 1e-6, every=1).max()
    at_half = relative_residual(system, plant, rider, 1e-6, every=2).max()
    assert 1e-10 < at_ts < 1e-7, at_ts
    assert 10.0 < at_ts / at_half < 20.0, (at_ts, at_half)


def reference_step_map(plant, rider: Rider, speed: float) -> np.ndarray:
    """The NumPy reference's one-sample map of the loop on a straight path."""
    internal = rider.internal_model_for(plant)
    a_m, b_m = ref_whipple.state_space(internal.parameters.as_dict(), speed)
    yaw_m, lateral_m = kinematic_rows(internal, speed)
    props = rider.properties()
    columns = [internal.input_names.index(name) for name in rider.inputs]
    design = ref_rider.design(
        a_m,
        b_m,
        yaw_m,
        lateral_m,
        internal.state_names,
        columns,
        speed,
        props,
        internal.parameters.as_dict(),
    )
    if plant.name == "whipple":
        a, b = ref_whipple.state_space(plant.parameters.as_dict(), speed)
    elif plant.name == "extended":
        a, b = ref_extended.state_space(plant.rear_frame.as_dict(), plant.torso.as_dict(), speed)
    else:
        tyres = {w: getattr(plant.tyres, w).as_dict() for w in ("rear", "front")}
        a, b = ref_detailed.state_space(
            plant.rear_frame.as_dict(), plant.torso.as_dict(), tyres, speed
        )
    yaw, lateral = kinematic_rows(plant, speed)
    return ref_rider.closed_loop_step_map(
        a,
        b,
        plant.state_names,
        plant.input_names,
        yaw,
        lateral,
        design,
        internal.state_names,
        props,
        speed,
    )


def eigenvalues_with_bounds(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues of `a` and how far rounding can move them: 10 times the
    largest move of each under three random relative perturbations of 1e-10 of
    every entry (rounding perturbs each entry by about 1e-16 relative). A
    well-conditioned eigenvalue moves by about 1e-10 times its condition; a
    near-defective one (the delay's, when the prediction nearly cancels it)
    by orders of magnitude more."""
    values = np.linalg.eigvals(a)
    rng = np.random.default_rng(1)
    moves = np.zeros(len(values))
    for _ in range(3):
        moved = np.linalg.eigvals(a * (1.0 + 1e-10 * rng.standard_normal(a.shape)))
        moves = np.maximum(moves, [np.abs(moved - value).min() for value in values])
    return values, 10.0 * moves


def assert_same_spectrum(a: np.ndarray, b: np.ndarray, stable: bool = True) -> int:
    """Every eigenvalue of `a` that rounding could not have moved from 0 (its
    modulus beyond 10 times its bound, the bound measured by nearest
    neighbours, which a scattered defective 0 defeats) has one of `b`
    within 1e-9 (relative above 1) plus their two rounding bounds, and vice
    versa (the realisations differ in their number of zeros); returns how
    many eigenvalues of `a` have their match within 1e-9."""
    ours, our_bound = eigenvalues_with_bounds(a)
    theirs, their_bound = eigenvalues_with_bounds(b)
    for x, x_bound, y, y_bound in (
        (ours, our_bound, theirs, their_bound),
        (theirs, their_bound, ours, our_bound),
    ):
        for value, bound in zip(x, x_bound, strict=True):
            if abs(value) <= 10.0 * bound + 1e-12:
                continue  # indistinguishable from 0, whose multiplicity differs
            gaps = np.abs(y - value)
            j = int(np.argmin(gaps - y_bound))
            tolerance = 1e-9 * max(1.0, abs(value)) + bound + y_bound[j]
            assert gaps[j] <= tolerance, (value, gaps[j], bound, y[j], y_bound[j])
    if stable:
        assert np.all(np.abs(ours) < 1.0) and np.all(np.abs(theirs) < 1.0)
    sharp = [np.abs(theirs - value).min() <= 1e-9 * max(1.0, abs(value)) for value in ours]
    return int(np.count_nonzero(sharp))


PLANTS = {
    "whipple": WhippleModel,
    "extended": ExtendedModel,
    "detailed": DetailedModel,
}


@pytest.mark.parametrize("speed", [3.0, 5.0, 7.0])
@pytest.mark.parametrize("which", list(RIDERS))
@pytest.mark.parametrize("kind", list(PLANTS))
def test_eigenvalues_equal_those_of_the_reference_loop(kind, which, speed):
    plant, rider = PLANTS[kind](), RIDERS[which]
    system = closed_loop_system(plant, rider, speed)
    # The curvature register (N + H states) is exactly 0 and outside the loop;
    # the loop's eigenvalues match the reference's within their rounding
    # bounds, and at least as many as the plant block has states (path errors,
    # plant, neuromuscular low pass) to 1e-9: all but the delay's ring, whose
    # eigenvalues are near-defective when the prediction nearly cancels the
    # delay (measured: matched to 1e-13, the ring to 1e-3 .. 1e-6, within its
    # bound).
    n = system.A.shape[0]
    assert n - system.n_loop == system.delay_samples + system.lookahead
    ours = system.eigenvalues()
    assert np.count_nonzero(ours[system.n_loop :]) == 0
    loop = system.A[: system.n_loop, : system.n_loop]
    np.testing.assert_array_equal(
        np.sort_complex(ours[: system.n_loop]), np.sort_complex(np.linalg.eigvals(loop))
    )
    sharp = assert_same_spectrum(loop, reference_step_map(plant, rider, speed))
    assert sharp >= 2 + len(plant.state_names) + 2


@pytest.mark.parametrize("kind", ["extended", "detailed"])
@settings(max_examples=15, deadline=None)
@given(
    sets=rider_sets(),
    speed=st.floats(2.5, 8.0),
    delay=st.sampled_from([0.0, 0.03, 0.1]),
    prediction=st.booleans(),
    omega=st.floats(15.0, 50.0),
)
def test_eigenvalues_equal_the_reference_over_random_bicycles_and_riders(
    kind, sets, speed, delay, prediction, omega
):
    # Random bicycles, torsos and tyres (some loops unstable: the comparison
    # holds all the same), the rider's internal model the plant's Whipple
    # reduction.
    rear, torso, tyres = sets
    plant = ExtendedModel(rear, torso) if kind == "extended" else DetailedModel(rear, torso, tyres)
    rider = Rider(perception_delay=delay, prediction=prediction, neuromuscular_frequency=omega)
    system = closed_loop_system(plant, rider, speed)
    loop = system.A[: system.n_loop, : system.n_loop]
    reference = reference_step_map(plant, rider, speed)
    sharp = assert_same_spectrum(loop, reference, stable=False)
    assert sharp >= 2 + len(plant.state_names) + 2


def test_with_exact_prediction_the_loop_has_the_design_poles_and_the_efference_poles():
    # The rider's internal model is the plant: prediction undoes the delay, so
    # the loop's non-zero eigenvalues are those of the design A_d - B_d K and
    # of the neuromuscular block (the efference copy's error, which nothing
    # corrects), whatever the delay.
    plant = WhippleModel()
    for delay in (0.0, 0.05, 0.1):
        rider = Rider(perception_delay=delay)
        system = closed_loop_system(plant, rider, 4.0)
        design = rider.design(4.0, plant)
        n_s = len(design.state_names) - 2
        want = scipy.linalg.block_diag(
            design.A_d - design.B_d @ design.K,
            design.A_d[n_s:, n_s:],
            np.zeros((min(system.delay_samples, 1),) * 2),
        )
        loop = system.A[: system.n_loop, : system.n_loop]
        assert assert_same_spectrum(loop, want) >= len(design.state_names) + 2


def test_named_signals_and_python_control_reproduce_the_step():
    control = pytest.importorskip("control")
    plant, rider = WhippleModel(), Rider()
    system = closed_loop_system(plant, rider, 5.0)
    sys = system.to_control()
    assert sys.dt == rider.sample_time
    assert sys.input_labels == ["curvature"]
    assert sys.output_labels == OUTPUTS
    assert sys.state_labels == system.state_names
    assert sys.state_labels[:2] == ["lateral_deviation", "heading_error"]
    assert "efference_applied_steer_torque" in sys.state_labels
    assert "delayed_feedback_steer_torque_10" in sys.state_labels
    assert "past_steer_torque_1" in sys.state_labels
    assert sys.state_labels[-1] == f"curvature_ahead_{system.lookahead - 1}"
    assert sys.nstates == 2 + 4 + 2 + 2 + 10 + 10 + 10 + 200
    kappa = 1e-6
    manoeuvre = step_manoeuvre(system, kappa)
    simulated = simulated_outputs(plant, rider, manoeuvre, 10)
    u = system.curvature_input(manoeuvre.path, len(simulated))
    t = np.arange(len(u)) * system.dt
    response = control.forced_response(sys, T=t, U=u)
    y = np.asarray(response.outputs).T
    np.testing.assert_allclose(y, linear_response(system, u), rtol=0, atol=1e-12 * np.abs(y).max())
    peak = np.abs(simulated).max(axis=0)
    assert np.all(np.abs(y - simulated).max(axis=0) < 1e-10 * peak)


def test_scipy_export_reproduces_the_recursion():
    from scipy import signal

    system = closed_loop_system(ExtendedModel(), Rider(), 4.0)
    u = np.zeros(300)
    u[240:] = 1e-3
    _, y, _ = signal.dlsim(system.to_scipy(), u)
    want = linear_response(system, u)
    np.testing.assert_allclose(y, want, rtol=0, atol=1e-13 * np.abs(want).max())
    assert system.to_scipy().dt == system.dt


def test_the_input_enters_the_command_one_sample_later():
    # D = 0; an impulse in the curvature H samples ahead moves the command at
    # the next sample (it is then the far end of the preview window).
    system = closed_loop_system(WhippleModel(), Rider(), 4.0)
    assert system.lookahead == 200 and np.all(system.D == 0.0)
    u = np.zeros(5)
    u[0] = 1.0
    y = linear_response(system, u)
    command = y[:, OUTPUTS.index("commanded_steer_torque")]
    assert command[0] == 0.0 and command[1] != 0.0
    # Without preview the input is the curvature one sample ahead.
    short = closed_loop_system(WhippleModel(), Rider(preview_time=0.0), 4.0)
    assert short.lookahead == 1 and short.preview_samples == 0


def test_curvature_input_samples_the_path_ahead_of_the_rider():
    system = closed_loop_system(WhippleModel(), Rider(), 4.0)
    path = paths.curve_entry(speed=4.0).path
    u = system.curvature_input(path, 10)
    s = 4.0 * 0.01 * (np.arange(10) + 200)
    np.testing.assert_array_equal(u, path.curvature(s))
    with pytest.raises(ValueError, match="samples = -1"):
        system.curvature_input(path, -1)


def test_bad_input_is_refused_with_the_value_named():
    with pytest.raises(ValueError, match="speed"):
        closed_loop_system(WhippleModel(), Rider(), -1.0)
    with pytest.raises(ValueError, match="speed"):
        closed_loop_system(WhippleModel(), Rider(), math.nan)
    with pytest.raises(TypeError, match="plant"):
        closed_loop_system("whipple", Rider(), 4.0)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="rider"):
        closed_loop_system(WhippleModel(), "rider", 4.0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="closed-loop states"):
        closed_loop_system(WhippleModel(), Rider(perception_delay=10.0, preview_time=20.0), 4.0)
    # An internal model with states the plant lacks.
    with pytest.raises(ValueError, match="lean"):
        closed_loop_system(WhippleModel(), Rider(internal_model=ExtendedModel()), 4.0)
