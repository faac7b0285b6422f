"""Type stub of the Rust extension module (private; use the bikerider package).

Checked against the compiled module by ``python -m mypy.stubtest bikerider._core``
(scripts/test.sh). Ordered by area, each area with its own ``__all__`` entries.
"""

from collections.abc import Sequence
from typing import Any, final

import numpy as np
from numpy.typing import NDArray

# Models and their analysis (rust/src/python/models.rs).

__all__ = [
    "__version__",
    "WHIPPLE_PARAMETER_NAMES",
    "Model",
    "validate_whipple_parameters",
    "benchmark_parameters",
    "LIMITS",
    "check_size",
]

WHIPPLE_PARAMETER_NAMES: list[str]
LIMITS: dict[str, float]

def check_size(what: str, requested: float, limit: int, hint: str) -> int: ...

__version__: str

@final
class Model:
    @staticmethod
    def whipple(parameters: dict[str, float]) -> Model: ...
    @staticmethod
    def extended(
        rear_frame: dict[str, float], torso: dict[str, float], steer_reaction: str
    ) -> Model: ...
    @staticmethod
    def detailed(
        rear_frame: dict[str, float],
        torso: dict[str, float],
        rear_tyre: dict[str, float],
        front_tyre: dict[str, float],
        steer_reaction: str,
    ) -> Model: ...
    @staticmethod
    def detailed_no_torso(
        parameters: dict[str, float], rear_tyre: dict[str, float], front_tyre: dict[str, float]
    ) -> Model: ...
    @property
    def name(self) -> str: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def input_names(self) -> list[str]: ...
    def coefficient_matrices(self) -> dict[str, NDArray[np.float64]]: ...
    def state_space(self, speed: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...
    def state_space_many(
        self, speeds: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...
    def eigenvalues(self, speeds: NDArray[np.float64]) -> NDArray[np.complex128]: ...
    def eigen(
        self, speed: float
    ) -> tuple[NDArray[np.complex128], NDArray[np.complex128], NDArray[np.complex128]]: ...
    def modes(
        self, speeds: NDArray[np.float64]
    ) -> tuple[NDArray[np.complex128], list[list[str]]]: ...
    def critical_speeds(
        self, min_speed: float, max_speed: float, step: float
    ) -> dict[str, Any]: ...
    def output_names(self) -> list[str]: ...
    def siso(
        self, input: str, output: str, speed: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]: ...
    def transfer_function(self, input: str, output: str, speed: float) -> dict[str, Any]: ...
    def frequency_response(
        self, input: str, output: str, speed: float, omegas: NDArray[np.float64]
    ) -> NDArray[np.complex128]: ...
    def kalman_rank(self, speed: float, inputs: list[str]) -> dict[str, Any]: ...
    def gramian(
        self, speed: float, input: str, horizon: float, target: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], float]: ...
    def modal_controllability(
        self, speeds: NDArray[np.float64]
    ) -> tuple[NDArray[np.complex128], NDArray[np.float64], NDArray[np.float64]]: ...

def validate_whipple_parameters(parameters: dict[str, float]) -> list[str]: ...
def benchmark_parameters() -> dict[str, float]: ...

# Paths, rider design and closed-loop simulation (rust/src/python/simulation.rs).

__all__ += [
    "INTEGRATORS",
    "FALL_LIMIT",
    "STEER_LIMIT",
    "DEFAULT_PLANT",
    "PATH_LIMIT",
    "PLANT_STEP",
    "NONLINEAR_PLANT_STEP",
    "SMALL_ANGLE_LIMIT",
    "TORSO_PARAMETER_NAMES",
    "TYRE_PARAMETER_NAMES",
    "Path",
    "RIDER_PROPERTIES",
    "rider_defaults",
    "crossover_defaults",
    "validate_crossover_properties",
    "crossover_gains",
    "crossover_system",
    "crossover_handling",
    "HANDLING_LEVEL_BOUNDS",
    "validate_rider_properties",
    "rider_design",
    "closed_loop_system",
    "whipple_reduction",
    "system_lean_row",
    "simulate",
    "internal_model_is_exact",
    "nearest_sample",
    "merge_torso_parameters",
    "split_torso_parameters",
    "default_plant_choice",
    "DETAILED_PLANT_REASON",
    "validate_torso_parameters",
    "validate_tyre_parameters",
    "default_torso_parameters",
    "default_tyre_parameters",
]

INTEGRATORS: list[str]
RIDER_PROPERTIES: list[str]
FALL_LIMIT: float
STEER_LIMIT: float
DEFAULT_PLANT: str
PATH_LIMIT: float
PLANT_STEP: float
NONLINEAR_PLANT_STEP: float
SMALL_ANGLE_LIMIT: float
TORSO_PARAMETER_NAMES: list[str]
TYRE_PARAMETER_NAMES: list[str]

@final
class Path:
    @staticmethod
    def from_segments(
        start: tuple[float, float, float], segments: list[tuple[str, float, float, float]]
    ) -> Path: ...
    @staticmethod
    def from_waypoints(points: list[tuple[float, float]], spacing: float) -> Path: ...
    @property
    def length(self) -> float: ...
    def sections(self) -> list[tuple[str, float, float]]: ...
    def curvature(self, s: NDArray[np.float64]) -> NDArray[np.float64]: ...
    def pose(
        self, s: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]: ...
    def project(
        self, x: float, y: float, heading: float, hint: float
    ) -> tuple[float, float, float, float, float, float]: ...

def rider_defaults() -> dict[str, Any]: ...
def crossover_defaults() -> dict[str, Any]: ...
def validate_crossover_properties(properties: dict[str, Any]) -> None: ...
def crossover_gains(plant: Model, properties: dict[str, Any], speed: float) -> dict[str, float]: ...
def crossover_system(plant: Model, properties: dict[str, Any], speed: float) -> dict[str, Any]: ...
def crossover_handling(
    plant: Model,
    properties: dict[str, Any],
    speed: float,
    frequencies: list[float] | None = None,
) -> dict[str, Any]: ...

HANDLING_LEVEL_BOUNDS: tuple[float, float]

def validate_rider_properties(properties: dict[str, Any]) -> None: ...
def rider_design(internal: Model, properties: dict[str, Any], speed: float) -> dict[str, Any]: ...
def closed_loop_system(
    plant: Model, internal: Model | None, properties: dict[str, Any], speed: float
) -> dict[str, Any]: ...
def whipple_reduction(model: Model) -> dict[str, float]: ...
def system_lean_row(model: Model) -> NDArray[np.float64]: ...
def simulate(
    plant: Model | NonlinearModel,
    internal: Model | None,
    properties: dict[str, Any] | None,
    path: Path,
    speed: float,
    duration: float,
    plant_step: float,
    integrator: str,
    fall_limit: float,
    steer_limit: float,
    impulse: tuple[float, float, float, float] | None = None,
    initial_state: list[float] | None = None,
    system_lean: list[float] | None = None,
    record_every: int = 1,
    path_limit: float | None = None,
    crossover: dict[str, Any] | None = None,
) -> tuple[dict[str, Any], dict[str, Any]]: ...
def internal_model_is_exact(
    plant: Model | NonlinearModel, internal: Model | None, speed: float
) -> bool: ...
def nearest_sample(value: float, sample_time: float) -> float: ...
def merge_torso_parameters(
    bicycle: dict[str, float], torso: dict[str, float]
) -> dict[str, float]: ...
def split_torso_parameters(
    bicycle: dict[str, float], torso: dict[str, float]
) -> dict[str, float]: ...
def default_plant_choice(
    parameters: dict[str, float], carries_rider: bool | None = None
) -> tuple[str, str, dict[str, float], dict[str, float] | None]: ...

DETAILED_PLANT_REASON: str

def validate_torso_parameters(torso: dict[str, float]) -> None: ...
def validate_tyre_parameters(tyre: dict[str, float], wheel: str) -> None: ...
def default_torso_parameters() -> dict[str, float]: ...
def default_tyre_parameters() -> dict[str, float]: ...

# Monte Carlo studies (bikerider.montecarlo; rust/src/python/montecarlo.rs).

__all__ += [
    "MONTECARLO_METRICS",
    "MONTECARLO_STATUSES",
    "MONTECARLO_PLANTS",
    "MONTECARLO_MAX_SAMPLES",
    "MONTECARLO_MAX_BATCH",
    "MONTECARLO_MAX_THREADS",
    "MONTECARLO_MAX_HISTORIES",
    "montecarlo_default_study",
    "montecarlo_check",
    "montecarlo_batch",
    "PATH_MARGIN_TIME",
    "build_manoeuvre",
    "manoeuvre_defaults",
]

MONTECARLO_METRICS: list[str]
MONTECARLO_STATUSES: list[str]
MONTECARLO_PLANTS: list[str]
MONTECARLO_MAX_SAMPLES: int
MONTECARLO_MAX_BATCH: int
MONTECARLO_MAX_THREADS: int
MONTECARLO_MAX_HISTORIES: int
PATH_MARGIN_TIME: float

def montecarlo_default_study() -> dict[str, Any]: ...
def build_manoeuvre(
    kind: str, speed: float, parameters: dict[str, float]
) -> tuple[Path, float, tuple[float, float, float, float] | None]: ...
def manoeuvre_defaults(kind: str) -> dict[str, float]: ...
def montecarlo_check(study: dict[str, Any]) -> dict[str, Any]: ...
def montecarlo_batch(
    study: dict[str, Any],
    root_seed: int,
    start: int,
    stop: int,
    threads: int | None = None,
    histories: list[int] = ...,
    decimate: int = 10,
) -> dict[str, Any]: ...

# The nonlinear Whipple bicycle's equations (rust/src/python/nonlinear.rs).

__all__ += [
    "NonlinearModel",
    "NONLINEAR_STATE_NAMES",
    "NONLINEAR_INPUT_NAMES",
    "EXTENDED_STATE_NAMES",
    "EXTENDED_INPUT_NAMES",
    "nonlinear_whipple_check_state",
    "nonlinear_whipple_evaluate",
    "nonlinear_whipple_accelerations",
    "nonlinear_whipple_energy",
    "nonlinear_whipple_linearised",
]

NONLINEAR_STATE_NAMES: list[str]
NONLINEAR_INPUT_NAMES: list[str]
EXTENDED_STATE_NAMES: list[str]
EXTENDED_INPUT_NAMES: list[str]

@final
class NonlinearModel:
    def __new__(
        cls,
        kind: str,
        parameters: dict[str, float],
        torso: dict[str, float] | None = None,
        speed: str = "held",
    ) -> NonlinearModel: ...
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def input_names(self) -> list[str]: ...
    @property
    def gravity(self) -> float: ...
    def upright_state(self, speed: float) -> list[float]: ...
    def project(self, state: Sequence[float]) -> list[float]: ...
    def check_state(self, state: Sequence[float]) -> None: ...
    def channels(
        self, states: NDArray[np.float64], inputs: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...
    def derivative(
        self, state: Sequence[float], inputs: Sequence[float]
    ) -> tuple[list[float], float]: ...
    def energy(self, state: Sequence[float]) -> float: ...
    def linearised(self, speed: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...

def nonlinear_whipple_check_state(parameters: dict[str, float], state: Sequence[float]) -> None: ...
def nonlinear_whipple_evaluate(
    parameters: dict[str, float],
    state: Sequence[float],
    inputs: Sequence[float],
    speed: str = "held",
) -> tuple[list[float], float, float]: ...
def nonlinear_whipple_accelerations(
    parameters: dict[str, float],
    state: Sequence[float],
    inputs: Sequence[float],
    speed: str = "held",
) -> list[float]: ...
def nonlinear_whipple_energy(parameters: dict[str, float], state: Sequence[float]) -> float: ...
def nonlinear_whipple_linearised(
    parameters: dict[str, float], speed: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...

# Steady turns (rust/src/python/steady.rs).

__all__ += [
    "STEADY_COMPARED",
    "STEADY_RANGE_SPEEDS",
    "STEADY_RANGE_MAX_LATERAL_ACCELERATION",
    "SMALL_ANGLE_ERROR",
    "steady_turn_linear",
    "steady_turn_nonlinear",
    "steady_linear_range",
]

STEADY_COMPARED: list[str]
STEADY_RANGE_SPEEDS: list[float]
STEADY_RANGE_MAX_LATERAL_ACCELERATION: float
SMALL_ANGLE_ERROR: float

def steady_turn_linear(
    model: Model, speed: float, lateral_accelerations: Sequence[float]
) -> dict[str, Any]: ...
def steady_turn_nonlinear(
    plant: NonlinearModel, speed: float, lateral_accelerations: Sequence[float]
) -> dict[str, Any]: ...
def steady_linear_range(
    plant: NonlinearModel,
    speeds: Sequence[float],
    tolerance: float,
    max_lateral_acceleration: float,
) -> tuple[float, list[tuple[float, str, float | None, float | None]]]: ...

# Design variables (rust/src/python/design.rs).

__all__ += [
    "DESIGN_GEOMETRY_NAMES",
    "DESIGN_BODIES",
    "DESIGN_MOVES",
    "design_geometry",
    "design_with_geometry",
    "DesignSpace",
]

DESIGN_GEOMETRY_NAMES: list[str]
DESIGN_BODIES: list[str]
DESIGN_MOVES: list[str]

def design_geometry(
    parameters: dict[str, float],
) -> tuple[float, float, float, float, float, float]: ...
def design_with_geometry(
    parameters: dict[str, float], changes: dict[str, float]
) -> dict[str, float]: ...

@final
class DesignSpace:
    def __new__(
        cls, base: dict[str, float], variables: Sequence[tuple[str, float, float]]
    ) -> DesignSpace: ...
    @property
    def names(self) -> list[str]: ...
    @property
    def lower(self) -> list[float]: ...
    @property
    def upper(self) -> list[float]: ...
    @property
    def base(self) -> dict[str, float]: ...
    def apply(self, x: Sequence[float]) -> dict[str, float]: ...
    def infeasibility(self, x: Sequence[float]) -> str | None: ...
