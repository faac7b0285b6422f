"""Parameter sets and parameter files.

The Whipple bicycle is described by the 26 benchmark parameters of Meijaard et
al. (2007), under the names BicycleParameters uses::

    w c lam g rR mR IRxx IRyy xB zB mB IBxx IByy IBzz IBxz
    xH zH mH IHxx IHyy IHzz IHxz rF mF IFxx IFyy

SI units, benchmark axes (x forward, y right, z down, origin at the rear contact).

Parameter files are JSON, YAML or TOML, holding either a flat mapping of the 26
names or tables ``{"bicycle": {...}, "torso": {...}, "tyres": {...}}``. They are
read strictly: a duplicate key, an unknown name or table, a string or a boolean
where a number belongs, a number written other than in ASCII decimal digits
(``8_5``, ``0x55``, full-width or Arabic-Indic digits) are errors naming the key
and the file. A leading UTF-8 byte-order mark is ignored.

BicycleParameters' files are read as well:

- ``*Benchmark.txt`` (``name = value`` lines). Values may carry an uncertainty in
  any form the ``uncertainties`` package prints: ``0.0778``, ``0.0778+/-0.0011``,
  ``0.0778±0.0011``, ``(7.78+/-0.11)e-02`` (the exponent applies to both),
  ``0.0778(11)`` and ``7.78(11)e-02``. Uncertainties are dropped.
- its parameter-set YAML layout (``parameterization: benchmark``, ``values:`` ...).

Names in these files that are no Whipple parameter but belong to
BicycleParameters' parameter sets (the speed ``v``, ``IRzz`` and ``IFzz``, the
lateral coordinates ``yB``..., extra bodies such as ``mG``, ``xS``, ``IGxx``) are
read and kept in :attr:`WhippleParameters.unused`; ``IRzz`` and ``IFzz`` must
equal ``IRxx`` and ``IFxx`` within the file's uncertainty and rounding (the
Whipple model's wheels are symmetric). Anything else is an unknown name.

Inertia tensors whose principal moments break the triangle inequality (measured
tensors can, within their measurement error) give a :class:`ParameterWarning`
naming the tensor and the margin, or a ``ValueError`` with ``strict=True``.
"""

from __future__ import annotations

import json
import math
import numbers
import os
import re
import reprlib
import stat
import sys
import warnings
from collections.abc import Callable, Iterator, Mapping
from decimal import Decimal, InvalidOperation
from pathlib import Path
from typing import Any, ClassVar, NamedTuple, TypeVar

from . import _core

__all__ = [
    "MAX_ALIASES",
    "MAX_FILE_SIZE",
    "PARAMETER_NAMES",
    "TABLES",
    "ParameterWarning",
    "TorsoParameters",
    "Tyre",
    "TyreParameters",
    "WhippleParameters",
    "read_data_file",
    "read_parameter_file",
]

PathLike = str | os.PathLike[str]

#: The 26 benchmark names, in canonical order.
PARAMETER_NAMES: tuple[str, ...] = tuple(_core.WHIPPLE_PARAMETER_NAMES)

#: The tables a structured parameter file may hold.
TABLES: tuple[str, ...] = ("bicycle", "torso", "tyres")

#: Largest parameter file read [bytes]; a parameter file is a few kilobytes.
MAX_FILE_SIZE = 1 << 20

#: Most YAML aliases (``*name``) in one file.
MAX_ALIASES = 100

#: Longest text of a value quoted in an error message.
_QUOTE = 80


class ParameterWarning(UserWarning):
    """A parameter set the models accept but a physical body could not have, such
    as an inertia tensor breaking the triangle inequality."""


_REPR = reprlib.Repr()
_REPR.maxstring = _QUOTE
_REPR.maxother = _QUOTE
_REPR.maxlong = _QUOTE
_REPR.maxlevel = 3


def _short(value: Any) -> str:
    """A repr of ``value`` cut to 80 characters, for messages; built with bounded
    work even for a huge string or a deeply shared YAML structure."""
    text = _REPR.repr(value)
    return text if len(text) <= _QUOTE else text[: _QUOTE - 3] + "..."


def _quote(name: str) -> str:
    """A parameter name for messages: 'name', or its cut repr when it is long or
    holds characters that would break the one-line message."""
    if len(name) <= _QUOTE and name.isprintable() and "'" not in name:
        return f"'{name}'"
    return _short(name)


def _as_float(name: str, value: Any) -> float:
    """One parameter value as a float: any real number but a boolean; a clear
    ValueError naming the parameter otherwise (strings are not converted)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"parameter {_quote(name)} must be a number, got {_short(value)}")
    try:
        return float(value)
    except (OverflowError, ValueError, TypeError):
        raise ValueError(
            f"parameter {_quote(name)} must be a number within the float range, got {_short(value)}"
        ) from None


def _check_name(name: Any) -> str:
    if not isinstance(name, str):
        raise ValueError(f"parameter names must be strings, got {_short(name)}")
    return name


def _check_known(values: Mapping[str, Any], names: tuple[str, ...]) -> None:
    """Unknown names, checked here as well as in the core so that the message
    quotes the name safely (a name from a file may be long or hold a line break)."""
    for name in values:
        if name not in names:
            raise ValueError(f"unknown parameter {_quote(name)}")


_Set = TypeVar("_Set", bound="_ParameterSet")
_T = TypeVar("_T")


_PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__))


def _caller_stacklevel() -> int:
    """The ``stacklevel`` that makes a warning point at the first frame outside
    bikerider (the user's line), however deep in the package it is raised."""
    frame = sys._getframe(1)
    level = 1
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(
        _PACKAGE_DIR + os.sep
    ):
        frame = frame.f_back  # type: ignore[assignment]
        level += 1
    return level


class _ParameterSet(Mapping[str, float]):
    """A validated, read-only mapping of named parameters in canonical order."""

    __slots__ = ("_values",)
    NAMES: ClassVar[tuple[str, ...]] = ()

    def __init__(self, values: Mapping[str, Any]) -> None:
        if not isinstance(values, Mapping):
            raise TypeError(
                f"{type(self).__name__} needs a mapping of parameter names to numbers, "
                f"got {type(values).__name__} {_short(values)}"
            )
        floats = {_check_name(name): _as_float(name, value) for name, value in values.items()}
        _check_known(floats, self.NAMES)
        self._validate(floats)
        self._values = {name: floats[name] for name in self.NAMES}

    @classmethod
    def _validate(cls, floats: dict[str, float]) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def replace(self: _Set, **changes: float) -> _Set:
        """A copy with some values changed (validated again)."""
        return type(self)({**self._values, **changes})

    def as_dict(self) -> dict[str, float]:
        """The values as a plain dict in canonical order."""
        return dict(self._values)

    def __getitem__(self, name: str) -> float:
        return self._values[name]

    def __getattr__(self, name: str) -> float:
        # Only reached when ordinary lookup fails: p.c is p["c"], as the printed
        # form WhippleParameters(w=..., c=...) suggests. Private names (and the
        # slots before unpickling has set them) are never parameters.
        if not name.startswith("_"):
            try:
                return self._values[name]
            except KeyError:
                pass
        raise AttributeError(
            f"'{type(self).__name__}' object has no attribute '{name}' "
            f"(parameters: {', '.join(self.NAMES)})"
        )

    def __dir__(self) -> list[str]:
        return sorted({*super().__dir__(), *self.NAMES})

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __repr__(self) -> str:
        inner = ", ".join(f"{k}={v!r}" for k, v in self._values.items())
        return f"{type(self).__name__}({inner})"

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self._values,))


class WhippleParameters(_ParameterSet):
    """The 26 benchmark parameters of the Whipple bicycle, validated.

    Behaves as a read-only mapping from benchmark name to value (SI units).
    Validation happens in the Rust core: every name present, every value finite
    and within its accepted range (lengths 1 mm to 100 m, masses 0 or 1 mg to
    10 t, inertias up to 1e6 kg m^2, g from 0.01 to 100 m/s^2), inertia tensors
    positive semi-definite, wheel radii positive or zero with zero spin inertia,
    a non-singular mass matrix. A failure raises ``ValueError`` naming the bad
    value. A tensor breaking the triangle inequality gives a
    :class:`ParameterWarning` (a ``ValueError`` with ``strict=True``).

    Parameters
    ----------
    values
        Mapping of the 26 benchmark names to numbers.
    strict
        Refuse tensors that break the triangle inequality.
    """

    __slots__ = ("_strict", "_unused")
    NAMES = PARAMETER_NAMES

    def __init__(self, values: Mapping[str, Any], strict: bool = False) -> None:
        if not isinstance(strict, bool):
            raise TypeError(f"strict must be True or False, got {_short(strict)}")
        self._strict = strict
        super().__init__(values)
        self._unused: dict[str, float] = {}

    def _validate(self, floats: dict[str, float]) -> None:  # type: ignore[override]
        for message in _core.validate_whipple_parameters(floats):
            if self._strict:
                raise ValueError(f"{message} (strict=True)")
            warnings.warn(message, ParameterWarning, stacklevel=_caller_stacklevel())

    @property
    def unused(self) -> dict[str, float]:
        """Names read from a BicycleParameters file or object that the Whipple
        model does not use (``v``, ``IRzz``, extra bodies ...), with their values;
        empty otherwise."""
        return dict(self._unused)

    @classmethod
    def benchmark(cls) -> WhippleParameters:
        """The benchmark bicycle of Meijaard et al. (2007), Table 1."""
        return cls(_core.benchmark_parameters())

    @classmethod
    def from_file(cls, path: PathLike, strict: bool = False) -> WhippleParameters:
        """Reads the ``bicycle`` table (or the flat mapping) of a parameter file.
        Every other table in the file is validated too."""
        content = _read(path)
        _validate_other_tables(content.tables, path)
        if "bicycle" not in content.tables:
            raise ValueError(f"parameter file '{_short_path(path)}' has no 'bicycle' table")
        out = _in_file(path, lambda: cls(content.tables["bicycle"], strict=strict))
        out._unused = dict(content.unused)
        return out

    @classmethod
    def from_bicycleparameters(cls, source: Any, strict: bool = False) -> WhippleParameters:
        """The benchmark parameters of a BicycleParameters object: a ``Bicycle``
        (its ``parameters['Benchmark']``), a ``Meijaard2007ParameterSet`` (or a
        parameter set convertible to one), or a mapping of its names to floats or
        ``ufloat`` values (nominal values are used). Names of BicycleParameters'
        sets that the Whipple model does not use are kept in :attr:`unused`;
        ``IRzz``/``IFzz`` must equal ``IRxx``/``IFxx`` within their uncertainty.
        BicycleParameters itself is not imported."""
        values = _bicycleparameters_mapping(source)
        floats: dict[str, float] = {}
        spread: dict[str, float] = {}
        for name, value in values.items():
            name = _check_name(name)
            nominal = getattr(value, "nominal_value", value)
            floats[name] = _as_float(name, nominal)
            std = getattr(value, "std_dev", 0.0)
            spread[name] = (
                _as_float(f"{name} (uncertainty)", std) if std is not None else 0.0
            ) + _rounding(floats[name])
        whipple, unused = _split_bicycleparameters(floats, spread, "the given values")
        out = cls(whipple, strict=strict)
        out._unused = unused
        return out

    def to_file(self, path: PathLike) -> None:
        """Writes the set as a flat mapping; the format follows the file suffix
        (``.json``, ``.yaml``/``.yml``, ``.toml`` or BicycleParameters' ``.txt``)."""
        write_parameter_file(path, {"bicycle": dict(self._values)}, flat=True)

    def __reduce__(self) -> tuple[Any, ...]:
        return (_restore_whipple, (self._values, self._unused))


def _restore_whipple(values: dict[str, float], unused: dict[str, float]) -> WhippleParameters:
    """Unpickles a set: validated again, without repeating the warnings given when
    it was first built (and without touching the global warning filters, which
    other threads share)."""
    floats = {_check_name(name): _as_float(name, value) for name, value in values.items()}
    _check_known(floats, PARAMETER_NAMES)
    _core.validate_whipple_parameters(floats)
    out = WhippleParameters.__new__(WhippleParameters)
    out._values = {name: floats[name] for name in PARAMETER_NAMES}
    out._strict = False
    out._unused = dict(unused)
    return out


class TorsoParameters(_ParameterSet):
    """The rider's upper torso of the extended and detailed models (table ``torso``):
    ``mass`` [kg]; centre of mass ``x``, ``z`` [m] in benchmark axes (z < 0 above the
    ground); inertia about the centre of mass ``Ixx``, ``Ixz``, ``Izz`` [kg m^2] (Ixz
    with the sign convention of IBxz); ``hinge_height`` [m] of the lean hinge above
    the ground; hinge ``stiffness`` [N m/rad] and ``damping`` [N m s/rad]."""

    __slots__ = ()
    NAMES: ClassVar[tuple[str, ...]] = tuple(_core.TORSO_PARAMETER_NAMES)

    @classmethod
    def _validate(cls, floats: dict[str, float]) -> None:
        _core.validate_torso_parameters(floats)

    @classmethod
    def default(cls) -> TorsoParameters:
        """The default rider torso for the benchmark bicycle (docs/models.rst)."""
        return cls(_core.default_torso_parameters())


class Tyre(_ParameterSet):
    """One tyre's lateral force law (sigma/v) F' + F = Fz (C_alpha alpha + C_gamma gamma):
    load-normalised ``cornering_stiffness`` and ``camber_stiffness`` [1/rad] and
    ``relaxation_length`` [m]."""

    __slots__ = ()
    NAMES: ClassVar[tuple[str, ...]] = tuple(_core.TYRE_PARAMETER_NAMES)

    @classmethod
    def _validate(cls, floats: dict[str, float]) -> None:
        _core.validate_tyre_parameters(floats, "tyre")

    @classmethod
    def default(cls) -> Tyre:
        """11.5 /rad, 0.57 /rad, 0.175 m (docs/models.rst)."""
        return cls(_core.default_tyre_parameters())


class TyreParameters(NamedTuple):
    """Rear and front tyre."""

    rear: Tyre
    front: Tyre

    @classmethod
    def default(cls) -> TyreParameters:
        return cls(Tyre.default(), Tyre.default())

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> TyreParameters:
        """From a ``tyres`` table: one tyre for both wheels, or ``rear``/``front``
        sub-tables (a missing one takes the default tyre)."""
        if not isinstance(table, Mapping):
            raise TypeError(
                "tyres must be a TyreParameters or a mapping (one tyre, or 'rear' and "
                f"'front' tables), got {type(table).__name__} {_short(table)}"
            )
        if not any(key in ("rear", "front") for key in table):
            tyre = Tyre(table)
            return cls(tyre, tyre)
        unknown = [k for k in table if k not in ("rear", "front")]
        if unknown:
            raise ValueError(
                f"tyres table has unknown entry {_short(unknown[0])} "
                "(expected the tyre names, or 'rear' and 'front' tables)"
            )
        tyres = {}
        for wheel in ("rear", "front"):
            sub = table.get(wheel)
            if sub is None and wheel not in table:
                tyres[wheel] = Tyre.default()
            elif not isinstance(sub, Mapping):
                raise ValueError(
                    f"tyres.{wheel} must be a table of {', '.join(Tyre.NAMES)}, got {_short(sub)}"
                )
            else:
                # Validated under the wheel's name first, so that messages say
                # tyres.rear.relaxation_length.
                floats = {
                    _check_name(k): _as_float(f"tyres.{wheel}.{k}", v) for k, v in sub.items()
                }
                _check_known(floats, Tyre.NAMES)
                _core.validate_tyre_parameters(floats, wheel)
                tyres[wheel] = Tyre(floats)
        return cls(tyres["rear"], tyres["front"])


# Reading files.


class _Content(NamedTuple):
    tables: dict[str, Any]
    unused: dict[str, float]


def _short_path(path: Any) -> str:
    text = os.fspath(path) if isinstance(path, (str, os.PathLike)) else str(path)
    return text if len(text) <= 200 else text[:197] + "..."


def _bad(path: Any, message: str, kind: str = "parameter file") -> ValueError:
    return ValueError(f"bad {kind} '{_short_path(path)}': {message}")


def _in_file(path: Any, build: Callable[[], _T]) -> _T:
    """Runs ``build``; a ValueError gets the file's name in front."""
    try:
        return build()
    except ValueError as error:
        if str(error).startswith("bad parameter file"):
            raise
        raise _bad(path, str(error)) from None


def _read_text(path: Path, kind: str = "parameter file") -> str:
    """The file's text: a regular, UTF-8 file of at most MAX_FILE_SIZE bytes;
    errors call it a ``kind`` (``parameter file``, ``study file``)."""
    name = _short_path(path)
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise ValueError(f"{kind} '{name}' does not exist") from None
    except OSError as error:
        raise ValueError(f"{kind} '{name}' cannot be read: {error.strerror}") from None
    if stat.S_ISDIR(info.st_mode):
        raise ValueError(f"{kind} '{name}' is a directory, not a file")
    if not stat.S_ISREG(info.st_mode):
        # Opening a FIFO would block until someone writes to it.
        raise ValueError(f"{kind} '{name}' is not a regular file (a pipe or a device?)")
    if info.st_size > MAX_FILE_SIZE:
        raise ValueError(
            f"{kind} '{name}' has {info.st_size} bytes, more than the "
            f"{MAX_FILE_SIZE} a {kind} may have"
        )
    try:
        # O_NONBLOCK: should the path have become a FIFO since the stat, the open
        # returns at once instead of waiting for a writer.
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        with os.fdopen(fd, "rb") as handle:
            if not stat.S_ISREG(os.fstat(handle.fileno()).st_mode):
                raise ValueError(f"{kind} '{name}' is not a regular file (a pipe or a device?)")
            data = handle.read(MAX_FILE_SIZE + 1)
    except OSError as error:
        raise ValueError(f"{kind} '{name}' cannot be read: {error.strerror}") from None
    if len(data) > MAX_FILE_SIZE:
        raise ValueError(
            f"{kind} '{name}' has more than the {MAX_FILE_SIZE} bytes a {kind} may have"
        )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ValueError(
            f"{kind} '{name}' is not UTF-8 text: byte 0x{data[error.start]:02x} "
            f"at offset {error.start}"
        ) from None
    return text[1:] if text.startswith("\ufeff") else text


# Numbers as written: ASCII digits only, no digit grouping, no hex or octal.
_DECIMAL = r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
_SPECIAL = r"[+-]?(?:nan|inf|infinity)"
_NUMBER = re.compile(rf"(?:{_DECIMAL}|{_SPECIAL})", re.IGNORECASE | re.ASCII)
_PM = r"\s*(?:\+/-|\u00b1)\s*"
# An uncertainty as the uncertainties package prints it: unsigned (its own sign
# would be a second '-' after '+/-', as in 85+/--1).
_SPREAD = r"(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|nan|inf"
_PLAIN = re.compile(rf"({_NUMBER.pattern})(?:{_PM}({_SPREAD}))?", re.I | re.A)
_SHARED = re.compile(
    rf"\(\s*({_NUMBER.pattern}){_PM}({_SPREAD})\s*\)(?:[eE]([+-]?[0-9]+))?", re.I | re.A
)
_SHORTHAND = re.compile(
    r"([+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+))\(([0-9]+(?:\.[0-9]*)?)\)(?:[eE]([+-]?[0-9]+))?", re.A
)


class _Value(NamedTuple):
    nominal: float
    spread: float
    """Uncertainty plus half a unit of the last written digit [same unit]."""


def _decimal_float(text: str, exponent: int = 0) -> tuple[float, float]:
    """The value of ``text`` times 10**exponent, rounded once, and half a unit of
    its last written digit."""
    try:
        number = Decimal(text)
    except InvalidOperation:  # pragma: no cover - matched by the patterns
        raise ValueError(f"{_short(text)} is not a number") from None
    if not number.is_finite():
        return float(number), 0.0
    if abs(exponent) > 400:
        raise ValueError(f"exponent {exponent} is out of the float range")
    scaled = number.scaleb(exponent)
    digit = Decimal(1).scaleb(number.as_tuple().exponent + exponent)  # type: ignore[operator]
    return float(scaled), float(digit) / 2


def parse_value(text: str) -> _Value:
    """One value of a BicycleParameters text file, in any form the
    ``uncertainties`` package prints; ValueError when it is none of them."""
    text = text.strip()
    match = _SHARED.fullmatch(text)
    if match:
        exponent = int(match[3]) if match[3] else 0
        nominal, rounding = _decimal_float(match[1], exponent)
        uncertainty, _ = _decimal_float(match[2], exponent)
        return _Value(nominal, abs(uncertainty) + rounding)
    match = _SHORTHAND.fullmatch(text)
    if match:
        exponent = int(match[3]) if match[3] else 0
        nominal, rounding = _decimal_float(match[1], exponent)
        digits = match[2]
        if "." in digits:  # 12.3(1.5): the uncertainty as written
            uncertainty, _ = _decimal_float(digits, exponent)
        else:  # 0.0778(11): in units of the last digit
            uncertainty = float(int(digits)) * rounding * 2
        return _Value(nominal, uncertainty + rounding)
    match = _PLAIN.fullmatch(text)
    if match:
        nominal, rounding = _decimal_float(match[1])
        uncertainty = _decimal_float(match[2])[0] if match[2] else 0.0
        return _Value(nominal, abs(uncertainty) + rounding)
    raise ValueError(f"{_short(text)} is not a number")


def _rounding(value: float) -> float:
    """Half a unit of the last digit of the shortest text of ``value``."""
    if not math.isfinite(value):
        return 0.0
    return _decimal_float(repr(value))[1]


# Names of BicycleParameters' parameter sets beyond the 26 the Whipple model uses.
_BP_EXTRA = re.compile(r"v|I[RF]zz|[mxyz][A-Z]|I[A-Z](?:xx|xy|xz|yy|yz|zz)", re.A)


def _split_bicycleparameters(
    values: Mapping[str, float], spread: Mapping[str, float], where: str
) -> tuple[dict[str, float], dict[str, float]]:
    """The 26 Whipple values and the other names of BicycleParameters' sets;
    unknown names are an error, and IRzz/IFzz must equal IRxx/IFxx."""
    whipple: dict[str, float] = {}
    unused: dict[str, float] = {}
    for name, value in values.items():
        if name in PARAMETER_NAMES:
            whipple[name] = value
        elif _BP_EXTRA.fullmatch(name):
            unused[name] = value
        else:
            raise ValueError(
                f"unknown parameter {_short(name)} in {where} (neither a Whipple "
                "parameter nor a name of BicycleParameters' parameter sets)"
            )
    for wheel in ("R", "F"):
        zz, xx = f"I{wheel}zz", f"I{wheel}xx"
        if zz in unused and xx in whipple:
            difference = abs(unused[zz] - whipple[xx])
            allowed = spread.get(zz, 0.0) + spread.get(xx, 0.0)
            allowed += 4 * 2.0**-52 * max(abs(unused[zz]), abs(whipple[xx]))
            if not difference <= allowed:
                raise ValueError(
                    f"parameter '{zz}' = {unused[zz]!r} differs from '{xx}' = {whipple[xx]!r} "
                    f"by more than their uncertainty and rounding ({allowed:.3g}) in {where}: "
                    "the Whipple model's wheels are symmetric"
                )
    return whipple, unused


def _parse_benchmark_txt(text: str, path: Any) -> _Content:
    """BicycleParameters' ``name = value`` lines, with duplicate names refused."""
    values: dict[str, float] = {}
    spread: dict[str, float] = {}
    lines: dict[str, int] = {}
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        name, sep, rest = line.partition("=")
        name = name.strip()
        if not sep or not name:
            raise _bad(path, f"line {number}: expected 'name = value', got {_short(line)}")
        if name in lines:
            raise _bad(
                path,
                f"line {number}: duplicate parameter {_short(name)} (first on line {lines[name]})",
            )
        try:
            value = parse_value(rest)
        except ValueError as error:
            raise _bad(path, f"line {number}: parameter {_short(name)}: {error}") from None
        lines[name] = number
        values[name], spread[name] = value
    whipple, unused = _in_file(path, lambda: _split_bicycleparameters(values, spread, "the file"))
    return _Content({"bicycle": whipple}, unused)


def _yaml() -> Any:
    """PyYAML, or a clear error naming the extra that brings it."""
    try:
        import yaml
    except ImportError:  # pragma: no cover - depends on the environment
        raise ValueError(
            "YAML parameter files need PyYAML: pip install 'bikerider[yaml]'"
        ) from None
    return yaml


_YAML_INT = re.compile(r"[+-]?[0-9]+", re.A)
_YAML_FLOAT = re.compile(rf"{_DECIMAL}|[+-]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN)", re.A)


def _strict_yaml_loader() -> Any:
    """A safe YAML loader that refuses duplicate keys and numbers other than
    ASCII decimals (YAML 1.1 reads ``8_5`` as 85 and ``1:30`` as 90), and reads
    ``1e-3`` as a number (YAML 1.1 would make it a string)."""
    yaml = _yaml()

    def compose_node(loader: Any, parent: Any, index: Any) -> Any:
        # Aliases are counted as the document is composed: a few lines of them
        # can describe a tree of billions of nodes.
        if loader.check_event(yaml.AliasEvent):
            loader.aliases = getattr(loader, "aliases", 0) + 1
            if loader.aliases > MAX_ALIASES:
                mark = loader.peek_event().start_mark
                raise ValueError(
                    f"more than {MAX_ALIASES} aliases (line {mark.line + 1}): "
                    "a file this reader takes needs few, if any"
                )
        return yaml.SafeLoader.compose_node(loader, parent, index)

    loader_class: Any = type("StrictLoader", (yaml.SafeLoader,), {"compose_node": compose_node})

    def mapping(loader: Any, node: Any, deep: bool = False) -> dict[Any, Any]:
        out: dict[Any, Any] = {}
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node, deep=deep)
            try:
                duplicate = key in out
            except TypeError:
                raise ValueError(f"unhashable key {_short(key)}") from None
            if duplicate:
                raise ValueError(
                    f"duplicate key {_short(key)} (line {key_node.start_mark.line + 1})"
                )
            out[key] = loader.construct_object(value_node, deep=deep)
        return out

    def integer(loader: Any, node: Any) -> int:
        text = loader.construct_scalar(node)
        if not _YAML_INT.fullmatch(text):
            raise ValueError(
                f"{_short(text)} (line {node.start_mark.line + 1}) is not a decimal number"
            )
        if re.fullmatch(r"[+-]?0[0-9]+", text):
            raise ValueError(
                f"{_short(text)} (line {node.start_mark.line + 1}) has a leading zero, "
                "which YAML 1.1 reads as an octal number: write it without"
            )
        return int(text)

    def floating(loader: Any, node: Any) -> float:
        text = loader.construct_scalar(node)
        if not _YAML_FLOAT.fullmatch(text):
            raise ValueError(
                f"{_short(text)} (line {node.start_mark.line + 1}) is not a decimal number"
            )
        special = {".nan": math.nan, ".inf": math.inf, "+.inf": math.inf, "-.inf": -math.inf}
        return special[text.lower()] if text.lower() in special else float(text)

    loader_class.add_constructor("tag:yaml.org,2002:map", mapping)
    loader_class.add_constructor("tag:yaml.org,2002:int", integer)
    loader_class.add_constructor("tag:yaml.org,2002:float", floating)
    loader_class.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"^(?:[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)[eE][+-]?[0-9]+)$", re.A),
        list("-+0123456789."),
    )
    return loader_class


def _json_pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"duplicate key {_short(key)}")
        out[key] = value
    return out


# A TOML value that starts like a number must be a plain ASCII decimal; TOML
# itself allows 8_5, 0x55, 0o125 and 0b1010101. Every token after an '=' is
# checked, inline tables included; one inside a string can only be refused too
# early, as strings are no parameter values anyway.
_TOML_TOKEN = re.compile(r"=[ \t]*([^\s,}\]#\"'{\[]+)", re.A)


def _check_toml_numbers(text: str) -> None:
    for match in _TOML_TOKEN.finditer(text):
        value = match[1]
        if value in ("true", "false") or re.fullmatch(_SPECIAL, value, re.A):
            continue
        if value[:1] in "+-0123456789." and not re.fullmatch(_DECIMAL, value, re.A):
            line = text.count("\n", 0, match.start()) + 1
            raise ValueError(
                f"line {line}: {_short(value)} is not a decimal number "
                "(digit groups and hex, octal or binary numbers are not accepted)"
            )


def _parse_toml_float(text: str) -> float:
    if not re.fullmatch(f"{_DECIMAL}|{_SPECIAL}", text, re.A):
        raise ValueError(f"{_short(text)} is not a decimal number")
    return float(text)


def _load_mapping(path: Path, text: str, kind: str = "parameter file") -> Any:
    """The data of a JSON, YAML or TOML file, read strictly (duplicate keys,
    numbers other than ASCII decimals refused); errors call it a ``kind``."""
    suffix = path.suffix.lower()
    try:
        if suffix == ".json":
            return json.loads(text, object_pairs_hook=_json_pairs)
        if suffix in (".yaml", ".yml"):
            return _yaml().load(text, Loader=_strict_yaml_loader())  # noqa: S506 - safe subclass
        if suffix == ".toml":
            try:
                import tomllib
            except ImportError:  # Python 3.10
                import tomli as tomllib

            _check_toml_numbers(text)
            return tomllib.loads(text, parse_float=_parse_toml_float)
    except RecursionError:
        raise _bad(path, "nested too deeply", kind) from None
    except Exception as error:  # YAML errors do not derive from ValueError
        if str(error).startswith(f"bad {kind}"):
            raise
        message = " ".join(str(error).split())
        if len(message) > 300:
            message = message[:297] + "..."
        raise _bad(path, message, kind) from None
    raise ValueError(
        f"{kind} '{_short_path(path)}' has unknown format {_short(path.suffix)} "
        "(use .json, .yaml, .yml, .toml or a BicycleParameters .txt)"
    )


# The keys of BicycleParameters' parameter-set YAML files.
_BP_YAML_KEYS = ("parameterization", "parameters", "rider", "description", "values")


def _read(path: PathLike) -> _Content:
    """A parameter file's tables of floats and the unused BicycleParameters names."""
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"a parameter file path must be a str or a Path, got {_short(path)}")
    path = Path(path)
    text = _read_text(path)
    if path.suffix.lower() == ".txt":
        return _parse_benchmark_txt(text, path)
    data = _load_mapping(path, text)
    if not isinstance(data, Mapping) or not data:
        raise _bad(path, "expected a mapping of parameters")
    if "values" in data and "parameterization" in data:
        return _bicycleparameters_yaml(data, path)
    if all(not isinstance(value, Mapping) for value in data.values()):
        return _Content({"bicycle": _floats(data, path, "", 0)}, {})
    unknown = [key for key in data if key not in TABLES]
    if unknown:
        raise _bad(
            path,
            f"unknown table {_short(unknown[0])} (expected {', '.join(TABLES)} or a flat mapping)",
        )
    tables: dict[str, Any] = {}
    for table, content in data.items():
        if not isinstance(content, Mapping):
            raise _bad(path, f"table '{table}' must be a mapping, got {_short(content)}")
        tables[table] = _floats(content, path, f"{table}.", 1)
    return _Content(tables, {})


def _bicycleparameters_yaml(data: Mapping[str, Any], path: Path) -> _Content:
    unknown = [key for key in data if key not in _BP_YAML_KEYS]
    if unknown:
        raise _bad(
            path,
            f"unknown key {_short(unknown[0])} in a BicycleParameters parameter set "
            f"(expected {', '.join(_BP_YAML_KEYS)})",
        )
    kind = data["parameterization"]
    if kind not in ("benchmark", "Meijaard2007"):
        raise _bad(
            path,
            f"parameterization {_short(kind)} is not the benchmark one "
            "(expected 'benchmark' or 'Meijaard2007')",
        )
    values = data["values"]
    if not isinstance(values, Mapping):
        raise _bad(path, f"'values' must be a mapping, got {_short(values)}")
    floats = _floats(values, path, "", 1)
    spread = {name: _rounding(value) for name, value in floats.items()}
    whipple, unused = _in_file(path, lambda: _split_bicycleparameters(floats, spread, "the file"))
    return _Content({"bicycle": whipple}, unused)


def _floats(mapping: Mapping[Any, Any], path: Path, prefix: str, depth: int) -> Any:
    """The leaves of a mapping as floats; one level of sub-tables (``tyres.rear``)."""
    out: dict[str, Any] = {}
    for key, value in mapping.items():
        if not isinstance(key, str):
            raise _bad(path, f"parameter names must be strings, got {_short(key)}")
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            if depth >= 2:
                raise _bad(path, f"table {_quote(name)} is nested too deeply")
            out[key] = _floats(value, path, f"{name}.", depth + 1)
        else:
            try:
                out[key] = _as_float(name, value)
            except ValueError as error:
                raise _bad(path, str(error)) from None
    return out


def _validate_other_tables(tables: Mapping[str, Any], path: Any) -> None:
    """Validates the torso and tyres tables of a file whatever the model uses."""
    if "torso" in tables:
        _in_file(path, lambda: TorsoParameters(tables["torso"]))
    if "tyres" in tables:
        _in_file(path, lambda: TyreParameters.from_table(tables["tyres"]))


def read_data_file(path: PathLike, kind: str) -> Any:
    """The data of a JSON, YAML or TOML file read the way parameter files are:
    a regular UTF-8 file of at most :data:`MAX_FILE_SIZE` bytes, duplicate keys
    and numbers other than ASCII decimals refused, at most :data:`MAX_ALIASES`
    YAML aliases. Errors are ValueErrors naming the file as a ``kind`` (e.g.
    ``study file``)."""
    path = Path(path)
    return _load_mapping(path, _read_text(path, kind), kind)


def read_parameter_file(path: PathLike) -> dict[str, dict[str, Any]]:
    """Reads a parameter file into tables of floats.

    A flat mapping of numbers becomes ``{"bicycle": mapping}``; a structured file
    keeps its ``bicycle``, ``torso`` and ``tyres`` tables (nested tables such as
    ``tyres.rear`` stay nested); BicycleParameters' files give their 26 Whipple
    values as ``bicycle`` (the names it does not use are left out: see
    :meth:`WhippleParameters.from_file`). Values must be numbers; names are
    checked by the models that use them.

    Raises
    ------
    ValueError
        When the file is missing, not a regular UTF-8 file, malformed, or not a
        mapping of numbers; the message names the file and the bad entry.
    TypeError
        When ``path`` is not a path.
    """
    return _read(path).tables


def _bicycleparameters_mapping(source: Any) -> Mapping[str, Any]:
    """The name -> value mapping of a BicycleParameters object (duck-typed)."""
    if isinstance(source, Mapping):
        return source
    parameters = getattr(source, "parameters", None)
    if isinstance(parameters, Mapping) and "Benchmark" in parameters:
        benchmark = parameters["Benchmark"]  # a Bicycle
        if isinstance(benchmark, Mapping):
            return benchmark
    if isinstance(parameters, Mapping) and hasattr(source, "parameterization"):
        if source.parameterization == "Meijaard2007":
            return parameters
        convert = getattr(source, "to_parameterization", None)
        if convert is not None:
            try:
                converted = convert("Meijaard2007")
            except Exception as error:  # BicycleParameters raises several kinds
                raise ValueError(
                    f"cannot convert the {source.parameterization} parameter set to the "
                    f"benchmark (Meijaard2007) parameters: {error}"
                ) from None
            return _bicycleparameters_mapping(converted)
    raise TypeError(
        "from_bicycleparameters needs a BicycleParameters Bicycle, a "
        "Meijaard2007ParameterSet or a mapping of names to floats or ufloats, "
        f"got {type(source).__name__}"
    )


def _format_toml(tables: Mapping[str, Mapping[str, Any]], flat: bool) -> str:
    def lines(mapping: Mapping[str, Any]) -> list[str]:
        return [f"{k} = {_toml_float(v)}" for k, v in mapping.items()]

    if flat:
        return "\n".join(lines(tables["bicycle"])) + "\n"
    parts = []
    for table, content in tables.items():
        parts.append(f"[{table}]")
        parts.extend(lines(content))
        parts.append("")
    return "\n".join(parts)


def _toml_float(value: float) -> str:
    if math.isnan(value) or math.isinf(value):  # pragma: no cover - validated before
        raise ValueError(f"cannot write non-finite value {value} to TOML")
    return repr(float(value))


def write_parameter_file(
    path: PathLike, tables: Mapping[str, Mapping[str, Any]], flat: bool = False
) -> None:
    """Writes tables of parameters; with ``flat`` only the ``bicycle`` table, as a
    flat mapping. The format follows the suffix of ``path``."""
    path = Path(path)
    suffix = path.suffix.lower()
    content: Any = dict(tables["bicycle"]) if flat else {k: dict(v) for k, v in tables.items()}
    if suffix == ".json":
        text = json.dumps(content, indent=2) + "\n"
    elif suffix in (".yaml", ".yml"):
        text = _yaml().safe_dump(content, sort_keys=False)
    elif suffix == ".toml":
        text = _format_toml(tables, flat)
    elif suffix == ".txt":
        if not flat:
            raise ValueError("BicycleParameters .txt files hold only the bicycle table")
        text = "".join(f"{k} = {v!r}+/-0.0\n" for k, v in content.items())
    else:
        raise ValueError(
            f"parameter file '{path}' has unknown format '{path.suffix}' "
            "(use .json, .yaml, .yml, .toml or .txt)"
        )
    path.write_text(text, encoding="utf-8")
