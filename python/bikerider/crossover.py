"""The crossover rider of Hess, Moore & Hubbard, "Modeling the Manually
Controlled Bicycle" (IEEE Trans. SMC-A 42(3), 2012), as its companion code
HumanControl states it: five nested loops closed around a linear bicycle,

    U_nm = kδ (kφ̇ (kφ (kψ (kY (y_c − y_Q) − ψ) − φ) − φ̇) − δ),
    T_δ = G_nm(s) U_nm,  G_nm = ω²/(s² + 2ζω s + ω²),

with δ the steer angle, φ̇ the roll rate, φ the roll angle, ψ the heading, y_Q
the lateral position of the front wheel contact and y_c the commanded lateral
position (the path previewed ``preview_time`` ahead through a second-order
filter). With roll-torque input (``input="roll"``) the δ loop is absent.

The gains are designed by successive loop closure in the Rust core; every
default is defined once, there (``_core.crossover_defaults()``).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _core
from .models import LinearModel

__all__ = [
    "CROSSOVER_DEFAULTS",
    "CrossoverGains",
    "CrossoverRider",
]

_RAW_DEFAULTS: dict[str, Any] = dict(_core.crossover_defaults())

#: The default of every crossover-rider property, read from the core; the
#: per-input defaults of ``crossover_frequencies`` and ``preview_time`` are under
#: ``default_crossover_frequencies`` and ``default_preview_time`` (by input name).
CROSSOVER_DEFAULTS: dict[str, Any] = _RAW_DEFAULTS

_PROPERTY_NAMES = (
    "input",
    "neuromuscular_frequency",
    "neuromuscular_damping",
    "peak_ratio",
    "crossover_frequencies",
    "preview_time",
    "path_filter_frequency",
    "path_filter_damping",
    "gains",
)


def _plain(value: Any) -> Any:
    """NumPy scalars as the Python number of the same kind (no other coercion)."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return float(value)
    return value


@dataclass(frozen=True)
class CrossoverGains:
    """The five loop gains of the crossover rider, innermost first.

    ``delta`` [N m/rad] (unused with roll input), ``roll_rate`` [rad/(rad/s)],
    ``roll`` [-], ``heading`` [-], ``lateral`` [rad/m] (HumanControl's kDelta,
    kPhiDot, kPhi, kPsi, kYQ).
    """

    delta: float
    roll_rate: float
    roll: float
    heading: float
    lateral: float

    NAMES = ("delta", "roll_rate", "roll", "heading", "lateral")

    def as_dict(self) -> dict[str, float]:
        """The gains by name, innermost first."""
        return {name: _plain(getattr(self, name)) for name in self.NAMES}

    @classmethod
    def from_mapping(cls, gains: Mapping[str, Any]) -> CrossoverGains:
        """Gains from a mapping with exactly the five names (the core checks
        the values)."""
        unknown = sorted(set(gains) - set(cls.NAMES))
        missing = [name for name in cls.NAMES if name not in gains]
        if unknown or missing:
            raise ValueError(
                f"gains = {dict(gains)!r:.120}: needs exactly {', '.join(cls.NAMES)}"
                + (f" (unknown: {', '.join(map(str, unknown))})" if unknown else "")
                + (f" (missing: {', '.join(missing)})" if missing else "")
            )
        return cls(**{name: _plain(gains[name]) for name in cls.NAMES})


@dataclass(frozen=True)
class CrossoverRider:
    """The crossover rider (Hess, Moore & Hubbard 2012; HumanControl); every
    property defaults to the core's default.

    Parameters
    ----------
    input
        ``"steer"`` (steer torque, five loops) or ``"roll"`` (roll torque on the
        rear frame, hands free: no δ loop).
    neuromuscular_frequency, neuromuscular_damping
        ω [rad/s] (30) and ζ (0.707) of the neuromuscular low pass G_nm.
    peak_ratio
        Ratio of the δ and φ̇ closed loops' resonant peak to the flat part below
        it (√10, 10 dB).
    crossover_frequencies
        Crossovers of the φ, ψ and y loops [rad/s]; None: (2, 1, 0.5) with steer
        input, (1.5, 0.75, 0.375) with roll input.
    preview_time
        How far ahead the path is previewed [s]; None: 2.75 (steer), 3.5 (roll).
    path_filter_frequency, path_filter_damping
        The second-order filter on the previewed lateral position: 2.4 rad/s,
        damping 1.
    gains
        Gains used as given (a :class:`CrossoverGains` or a mapping of the five
        names); None (default) designs them at each speed.

    Raises
    ------
    ValueError
        When a property is out of its range or of the wrong kind (the message
        names it).
    """

    input: str = _RAW_DEFAULTS["input"]
    neuromuscular_frequency: float = _RAW_DEFAULTS["neuromuscular_frequency"]
    neuromuscular_damping: float = _RAW_DEFAULTS["neuromuscular_damping"]
    peak_ratio: float = _RAW_DEFAULTS["peak_ratio"]
    crossover_frequencies: tuple[float, float, float] | None = _RAW_DEFAULTS[
        "crossover_frequencies"
    ]
    preview_time: float | None = _RAW_DEFAULTS["preview_time"]
    path_filter_frequency: float = _RAW_DEFAULTS["path_filter_frequency"]
    path_filter_damping: float = _RAW_DEFAULTS["path_filter_damping"]
    gains: CrossoverGains | Mapping[str, float] | None = _RAW_DEFAULTS["gains"]

    def __post_init__(self) -> None:
        if isinstance(self.gains, Mapping):
            object.__setattr__(self, "gains", CrossoverGains.from_mapping(self.gains))
        elif self.gains is not None and not isinstance(self.gains, CrossoverGains):
            raise ValueError(
                f"gains = {self.gains!r:.80}: must be a CrossoverGains, a mapping of the "
                "five gains, or None"
            )
        if self.crossover_frequencies is not None and not isinstance(
            self.crossover_frequencies, str
        ):
            try:
                crossovers = tuple(self.crossover_frequencies)
            except TypeError:
                crossovers = None
            if crossovers is not None:
                object.__setattr__(self, "crossover_frequencies", crossovers)
        _core.validate_crossover_properties(self.properties())

    def properties(self) -> dict[str, Any]:
        """The properties as the Rust core reads them (a dict the bindings accept)."""
        out: dict[str, Any] = {}
        for name in _PROPERTY_NAMES:
            value = getattr(self, name)
            if name == "gains":
                value = None if value is None else value.as_dict()
            elif name == "crossover_frequencies":
                value = None if value is None else [_plain(v) for v in value]
            else:
                value = _plain(value)
            out[name] = value
        return out

    def crossovers(self) -> tuple[float, float, float]:
        """The crossover frequencies of the φ, ψ and y loops [rad/s], given or
        the input's default."""
        if self.crossover_frequencies is not None:
            a, b, c = (float(v) for v in self.crossover_frequencies)
            return (a, b, c)
        a, b, c = _RAW_DEFAULTS["default_crossover_frequencies"][self.input]
        return (float(a), float(b), float(c))

    def preview(self) -> float:
        """The preview time [s], given or the input's default."""
        if self.preview_time is not None:
            return float(self.preview_time)
        return float(_RAW_DEFAULTS["default_preview_time"][self.input])

    def design(self, plant: LinearModel, speed: float) -> CrossoverGains:
        """The five gains on ``plant`` at ``speed`` [m/s]: ``gains`` if given,
        else designed by successive loop closure (Rust)."""
        if self.gains is not None:
            assert isinstance(self.gains, CrossoverGains)
            return self.gains
        if not isinstance(plant, LinearModel):
            raise TypeError(
                f"plant = {plant!r:.80}: must be a linear bikerider model "
                "(WhippleModel, ExtendedModel, DetailedModel)"
            )
        if not (isinstance(speed, numbers.Real) and math.isfinite(float(speed))):
            raise ValueError(f"speed = {speed!r}: must be a finite real number [m/s]")
        raw = _core.crossover_gains(plant._core, self.properties(), float(speed))
        return CrossoverGains.from_mapping(raw)
