"""bikerider: bicycle–rider dynamics and a human-like rider model.

Implements the system of Edelmann, Haudum & Plöchl, "Bicycle Rider Control
Modelling for Path Tracking" (IFAC-PapersOnLine 48-1, 2015) on a Rust core.

>>> import bikerider
>>> model = bikerider.WhippleModel()          # the benchmark bicycle
>>> round(model.critical_speeds().weave, 6)
4.292383
"""

from . import _core, analysis, design, optimise
from .crossover import CrossoverGains, CrossoverRider
from .models import (
    CanonicalMatrices,
    CriticalSpeeds,
    Crossing,
    DetailedModel,
    DetailedNoTorsoModel,
    Eigen,
    ExtendedModel,
    LinearModel,
    Merge,
    PlantChoice,
    StableRange,
    StateSpace,
    WhippleModel,
    default_plant,
    default_plant_choice,
    merge_torso,
    split_torso,
)
from .nonlinear import NonlinearExtendedModel, NonlinearModel, NonlinearWhippleModel
from .parameters import (
    PARAMETER_NAMES,
    ParameterWarning,
    TorsoParameters,
    Tyre,
    TyreParameters,
    WhippleParameters,
    read_parameter_file,
)
from .steady import SteadyTurn, steady_turn

__version__: str = _core.__version__

__all__ = [
    "PARAMETER_NAMES",
    "CanonicalMatrices",
    "CriticalSpeeds",
    "Crossing",
    "CrossoverGains",
    "CrossoverRider",
    "DetailedModel",
    "DetailedNoTorsoModel",
    "Eigen",
    "ExtendedModel",
    "LinearModel",
    "Merge",
    "NonlinearExtendedModel",
    "NonlinearModel",
    "NonlinearWhippleModel",
    "ParameterWarning",
    "PlantChoice",
    "StableRange",
    "StateSpace",
    "SteadyTurn",
    "TorsoParameters",
    "Tyre",
    "TyreParameters",
    "WhippleModel",
    "WhippleParameters",
    "__version__",
    "analysis",
    "design",
    "default_plant",
    "default_plant_choice",
    "merge_torso",
    "optimise",
    "read_parameter_file",
    "split_torso",
    "steady_turn",
]
