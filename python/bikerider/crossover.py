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
from numpy.typing import ArrayLike, NDArray

from . import _core
from ._validate import real, reals
from .analysis import Bode, Realisation
from .interop import control_module, identifier
from .models import LinearModel

__all__ = [
    "CROSSOVER_DEFAULTS",
    "HANDLING_LEVEL_BOUNDS",
    "CrossoverClosedLoop",
    "CrossoverGains",
    "CrossoverRider",
    "HandlingQuality",
    "HandlingVsSpeed",
    "LoopTransfer",
    "crossover_closed_loop",
    "handling_quality",
    "handling_vs_speed",
    "loop_transfer_functions",
]

#: Upper bounds of handling levels 1 and 2 of the metric's peak (Hess et al. 2012).
HANDLING_LEVEL_BOUNDS: tuple[float, float] = tuple(_core.HANDLING_LEVEL_BOUNDS)  # type: ignore[assignment]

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
    "frame",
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
    frame
        Where the outer loops measure the front contact, the heading and the
        previewed point: ``"path"`` (default) in the path's frame at the front
        contact, so that any path, curves included, is ridden;
        ``"start"`` in HumanControl's ground frame, the path's starting pose (X
        along its initial heading), as Hess, Moore & Hubbard (2012) ride their
        lane changes: the previewed point is the path point v τ_p ahead of the
        front contact along X, and a path that turns 90° from its start
        heading within the run is refused (:doc:`crossover_loop`).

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
    frame: str = _RAW_DEFAULTS["frame"]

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
        _check_plant(plant)
        raw = _core.crossover_gains(plant._core, self.properties(), real("speed", speed))
        return CrossoverGains.from_mapping(raw)


def _check_plant(plant: Any) -> None:
    if not isinstance(plant, LinearModel):
        raise TypeError(
            f"plant = {plant!r:.80}: must be a linear bikerider model "
            "(WhippleModel, ExtendedModel, DetailedModel)"
        )


def _check_rider(rider: Any) -> CrossoverRider:
    if not isinstance(rider, CrossoverRider):
        raise TypeError(f"rider = {rider!r:.80}: must be a CrossoverRider")
    return rider


@dataclass(frozen=True)
class HandlingQuality:
    """The handling-quality metric of Hess, Moore & Hubbard (2012) at one speed
    (HumanControl's): with the δ, φ̇ and φ loops closed, φ_c driven through
    400/(s² + 40 s + 400), HQM = |(1/kφ)(φ̇ + δ/kφ̇)| (roll input: |(1/kφ) φ̇|, kφ
    first moved to a 2 rad/s crossover)."""

    speed: float
    frequencies: NDArray[np.float64]
    """[rad/s]"""
    magnitude: NDArray[np.float64]
    """HQM at each frequency."""
    peak: float
    """Largest HQM over 0.01–40 rad/s (HumanControl's grid, refined)."""
    peak_frequency: float
    """[rad/s]"""
    level: int
    """1 (peak below 5), 2 (5 to 8) or 3 (above 8)."""
    gains: CrossoverGains


def handling_quality(
    plant: LinearModel,
    speed: float,
    rider: CrossoverRider | None = None,
    frequencies: ArrayLike | None = None,
) -> HandlingQuality:
    """The handling-quality metric of ``rider`` (default :class:`CrossoverRider`)
    on ``plant`` at ``speed`` [m/s], at ``frequencies`` [rad/s] (default
    HumanControl's ``linspace(0.01, 40, 200)``), designed in Rust."""
    _check_plant(plant)
    rider = _check_rider(rider if rider is not None else CrossoverRider())
    omegas = None
    if frequencies is not None:
        w = reals("frequencies", frequencies)
        if w.ndim != 1 or w.size == 0:
            raise ValueError(
                f"frequencies = {np.array2string(w, threshold=6)}: must be a non-empty "
                "1-D array of positive frequencies [rad/s]"
            )
        omegas = [float(x) for x in w]
    raw = _core.crossover_handling(plant._core, rider.properties(), real("speed", speed), omegas)
    return HandlingQuality(
        speed=float(raw["speed"]),
        frequencies=np.asarray(raw["frequencies"]),
        magnitude=np.asarray(raw["magnitude"]),
        peak=float(raw["peak"]),
        peak_frequency=float(raw["peak_frequency"]),
        level=int(raw["level"]),
        gains=CrossoverGains.from_mapping(raw["gains"]),
    )


@dataclass(frozen=True)
class HandlingVsSpeed:
    """The metric's peak at each speed; a speed whose design fails has nan
    peak, frequency and gains, level 0, and its reason in ``errors``."""

    speeds: NDArray[np.float64]
    peaks: NDArray[np.float64]
    peak_frequencies: NDArray[np.float64]
    levels: NDArray[np.int64]
    gains: NDArray[np.float64]
    """(speeds x 5): delta, roll_rate, roll, heading, lateral."""
    errors: list[str | None]


def handling_vs_speed(
    plant: LinearModel, speeds: ArrayLike, rider: CrossoverRider | None = None
) -> HandlingVsSpeed:
    """:func:`handling_quality`'s peak at each of ``speeds`` [m/s]."""
    _check_plant(plant)
    rider = _check_rider(rider if rider is not None else CrossoverRider())
    v = reals("speeds", speeds).reshape(-1)
    peaks = np.full(v.size, np.nan)
    freqs = np.full(v.size, np.nan)
    levels = np.zeros(v.size, dtype=np.int64)
    gains = np.full((v.size, 5), np.nan)
    errors: list[str | None] = []
    for i, speed in enumerate(v):
        try:
            hq = handling_quality(plant, float(speed), rider, frequencies=[1.0])
        except ValueError as error:
            errors.append(str(error))
            continue
        errors.append(None)
        peaks[i], freqs[i], levels[i] = hq.peak, hq.peak_frequency, hq.level
        gains[i] = list(hq.gains.as_dict().values())
    return HandlingVsSpeed(v, peaks, freqs, levels, gains, errors)


@dataclass(frozen=True)
class LoopTransfer:
    """One loop's open loop L (inner loops closed, its own feedback open, its
    gain in) and closed loop (from its command to its output), for Bode plots."""

    name: str
    """``delta``, ``roll_rate``, ``roll``, ``heading`` or ``lateral``."""
    open: Realisation
    closed: Realisation

    def bode(self, omega: ArrayLike | None = None, which: str = "open") -> Bode:
        """Bode data of the open or closed loop (default 0.1–100 rad/s)."""
        if which not in ("open", "closed"):
            raise ValueError(f"which = {which!r}: must be 'open' or 'closed'")
        w = np.logspace(-1, 2, 400) if omega is None else reals("omega", omega)
        if w.ndim != 1 or w.size == 0 or not np.all(np.isfinite(w) & (w > 0)):
            raise ValueError(
                f"omega = {np.array2string(w, threshold=6)}: must be a non-empty 1-D array "
                "of positive, finite frequencies [rad/s]"
            )
        r = self.open if which == "open" else self.closed
        n = r.A.shape[0]
        g = np.array(
            [r.c @ np.linalg.solve(1j * x * np.eye(n) - r.A, r.b) for x in w], dtype=np.complex128
        )
        return Bode(
            omega=w,
            response=g,
            magnitude_db=20.0 * np.log10(np.abs(g)),
            phase_deg=np.degrees(np.unwrap(np.angle(g))),
        )

    def crossover_frequency(self) -> float:
        """The frequency at which |L| = 1 first, going up from 0.01 rad/s [rad/s]
        (nan if none below 100 rad/s)."""
        w = np.logspace(-2, 2, 4001)
        mag = np.abs(self.bode(w).response)
        below = np.nonzero((mag[:-1] >= 1.0) & (mag[1:] < 1.0))[0]
        if below.size == 0:
            return math.nan
        i = int(below[0])
        t = math.log(mag[i]) / (math.log(mag[i]) - math.log(mag[i + 1]))
        return float(w[i] * (w[i + 1] / w[i]) ** t)


def _system(plant: LinearModel, speed: float, rider: CrossoverRider | None) -> dict[str, Any]:
    _check_plant(plant)
    rider = _check_rider(rider if rider is not None else CrossoverRider())
    return dict(_core.crossover_system(plant._core, rider.properties(), real("speed", speed)))


def loop_transfer_functions(
    plant: LinearModel, speed: float, rider: CrossoverRider | None = None
) -> dict[str, LoopTransfer]:
    """Each loop's open and closed loop at ``speed``, innermost first (four with
    roll input), keyed by loop name."""
    raw = _system(plant, speed, rider)
    states = list(raw["state_names"])
    out: dict[str, LoopTransfer] = {}
    for loop in raw["loops"]:
        name = str(loop["name"])

        def realisation(a: Any, kind: str, loop: Any = loop, name: str = name) -> Realisation:
            return Realisation(
                model=plant.name,
                input=f"{name}_{kind}",
                output=str(loop["output"]),
                speed=float(raw["speed"]),
                A=np.asarray(a),
                b=np.asarray(loop["b"]),
                c=np.asarray(loop["c"]),
                state_names=states,
            )

        out[name] = LoopTransfer(
            name=name,
            open=realisation(loop["open_A"], "error"),
            closed=realisation(loop["closed_A"], "command"),
        )
    return out


@dataclass(frozen=True)
class CrossoverClosedLoop:
    """The crossover rider and the plant with every loop closed at one speed,
    x' = A x + B u, y = C x + D u, u = [commanded_lateral_position (y_c), the
    plant's lateral force if it has one]; outputs every state, the front contact's
    lateral position y_Q and the rider's command U_nm."""

    speed: float
    gains: CrossoverGains
    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    state_names: list[str]
    input_names: list[str]
    output_names: list[str]

    def eigenvalues(self) -> NDArray[np.complex128]:
        """Eigenvalues of A, sorted by real then imaginary part."""
        values = np.linalg.eigvals(self.A).astype(np.complex128)
        out: NDArray[np.complex128] = values[np.lexsort((values.imag, values.real))]
        return out

    @property
    def stable(self) -> bool:
        """Whether every eigenvalue has a negative real part."""
        return bool(np.all(self.eigenvalues().real < 0.0))

    def to_control(self) -> Any:
        """As a python-control ``StateSpace`` with identifier-safe names (needs
        ``bikerider[interop]``)."""
        control = control_module()
        return control.ss(
            self.A,
            self.B,
            self.C,
            self.D,
            states=[identifier(s) for s in self.state_names],
            inputs=[identifier(s) for s in self.input_names],
            outputs=[identifier(s) for s in self.output_names],
            name=identifier(f"crossover_closed_loop_v{self.speed:g}"),
        )


def crossover_closed_loop(
    plant: LinearModel, speed: float, rider: CrossoverRider | None = None
) -> CrossoverClosedLoop:
    """The whole continuous closed loop of ``rider`` on ``plant`` at ``speed``."""
    raw = _system(plant, speed, rider)
    return CrossoverClosedLoop(
        speed=float(raw["speed"]),
        gains=CrossoverGains.from_mapping(raw["gains"]),
        A=np.asarray(raw["A"]),
        B=np.asarray(raw["B"]),
        C=np.asarray(raw["C"]),
        D=np.asarray(raw["D"]),
        state_names=list(raw["state_names"]),
        input_names=list(raw["input_names"]),
        output_names=list(raw["output_names"]),
    )
