"""Parameter sets and parameter files.

The Whipple bicycle is described by the 26 benchmark parameters of Meijaard et
al. (2007), under the names BicycleParameters uses::

    w c lam g rR mR IRxx IRyy xB zB mB IBxx IByy IBzz IBxz
    xH zH mH IHxx IHyy IHzz IHxz rF mF IFxx IFyy

SI units, benchmark axes (x forward, y right, z down, origin at the rear contact).

Parameter files are JSON, YAML or TOML, holding either a flat mapping of the 26
names or tables ``{"bicycle": {...}, "torso": {...}, "tyres": {...}}``;
BicycleParameters' ``*Benchmark.txt`` files (``name = value+/-uncertainty``
lines) are read as well.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any, ClassVar, NamedTuple, TypeVar

from . import _core

__all__ = [
    "PARAMETER_NAMES",
    "TABLES",
    "TorsoParameters",
    "Tyre",
    "TyreParameters",
    "WhippleParameters",
    "read_parameter_file",
]

PathLike = str | Path

#: The 26 benchmark names, in canonical order.
PARAMETER_NAMES: tuple[str, ...] = tuple(_core.WHIPPLE_PARAMETER_NAMES)

#: The tables a structured parameter file may hold.
TABLES: tuple[str, ...] = ("bicycle", "torso", "tyres")


def _as_float(name: str, value: Any) -> float:
    """One parameter value as a float; a clear ValueError when it is not a number."""
    if isinstance(value, bool):
        raise ValueError(f"parameter '{name}' must be a number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"parameter '{name}' must be a number, got {value!r}") from None


_Set = TypeVar("_Set", bound="_ParameterSet")


class _ParameterSet(Mapping[str, float]):
    """A validated, read-only mapping of named parameters in canonical order."""

    __slots__ = ("_values",)
    NAMES: ClassVar[tuple[str, ...]] = ()

    def __init__(self, values: Mapping[str, Any]) -> None:
        floats = {str(name): _as_float(str(name), value) for name, value in values.items()}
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
    Validation happens in the Rust core: every name present, every value finite,
    masses non-negative, lengths positive, inertia tensors positive definite and
    obeying the triangle inequality, a non-singular mass matrix. A failure raises
    ``ValueError`` naming the bad value.

    Parameters
    ----------
    values
        Mapping of the 26 benchmark names to numbers.
    """

    __slots__ = ()
    NAMES = PARAMETER_NAMES

    @classmethod
    def _validate(cls, floats: dict[str, float]) -> None:
        _core.validate_whipple_parameters(floats)

    @classmethod
    def benchmark(cls) -> WhippleParameters:
        """The benchmark bicycle of Meijaard et al. (2007), Table 1."""
        return cls(_core.benchmark_parameters())

    @classmethod
    def from_file(cls, path: PathLike) -> WhippleParameters:
        """Reads the ``bicycle`` table (or the flat mapping) of a parameter file."""
        tables = read_parameter_file(path)
        if "bicycle" not in tables:
            raise ValueError(f"parameter file '{path}' has no 'bicycle' table")
        return cls(tables["bicycle"])

    def to_file(self, path: PathLike) -> None:
        """Writes the set as a flat mapping; the format follows the file suffix
        (``.json``, ``.yaml``/``.yml``, ``.toml`` or BicycleParameters' ``.txt``)."""
        write_parameter_file(path, {"bicycle": dict(self._values)}, flat=True)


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
        """The default rider torso for the benchmark bicycle (SPEC §3.2)."""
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
        """11.5 /rad, 0.57 /rad, 0.175 m (SPEC §3.3)."""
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
        if any(isinstance(v, Mapping) for v in table.values()):
            unknown = [k for k in table if k not in ("rear", "front")]
            if unknown:
                raise ValueError(
                    f"tyres table has unknown entry '{unknown[0]}' "
                    "(expected the tyre names, or 'rear' and 'front' tables)"
                )
            rear = Tyre(table["rear"]) if "rear" in table else Tyre.default()
            front = Tyre(table["front"]) if "front" in table else Tyre.default()
            return cls(rear, front)
        tyre = Tyre(table)
        return cls(tyre, tyre)


def _parse_benchmark_txt(text: str, path: PathLike) -> dict[str, float]:
    """BicycleParameters' ``name = value+/-uncertainty`` lines; uncertainties are dropped."""
    values: dict[str, float] = {}
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        name, sep, rest = line.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ValueError(f"bad parameter file '{path}': line {number}: expected 'name = value'")
        nominal = rest.split("+/-", 1)[0].strip().strip("()")
        try:
            values[name] = float(nominal)
        except ValueError:
            raise ValueError(
                f"bad parameter file '{path}': line {number}: '{nominal}' is not a number"
            ) from None
    return values


def _yaml() -> Any:
    """PyYAML, or a clear error naming the extra that brings it."""
    try:
        import yaml
    except ImportError:  # pragma: no cover - depends on the environment
        raise ValueError(
            "YAML parameter files need PyYAML: pip install 'bikerider[yaml]'"
        ) from None
    return yaml


def _load_mapping(path: Path) -> Any:
    suffix = path.suffix.lower()
    text = path.read_text(encoding="utf-8")
    try:
        if suffix == ".json":
            return json.loads(text)
        if suffix in (".yaml", ".yml"):
            return _yaml().safe_load(text)
        if suffix == ".toml":
            try:
                import tomllib
            except ImportError:  # Python 3.10
                import tomli as tomllib

            return tomllib.loads(text)
        if suffix == ".txt":
            return _parse_benchmark_txt(text, path)
    except ValueError as error:
        if str(error).startswith("bad parameter file"):
            raise
        message = " ".join(str(error).split())
        raise ValueError(f"bad parameter file '{path}': {message}") from None
    except Exception as error:  # YAML errors do not derive from ValueError
        message = " ".join(str(error).split())
        raise ValueError(f"bad parameter file '{path}': {message}") from None
    raise ValueError(
        f"parameter file '{path}' has unknown format '{path.suffix}' "
        "(use .json, .yaml, .yml, .toml or a BicycleParameters .txt)"
    )


def read_parameter_file(path: PathLike) -> dict[str, dict[str, float]]:
    """Reads a parameter file into tables of floats.

    A flat mapping of numbers becomes ``{"bicycle": mapping}``; a structured file
    keeps its ``bicycle``, ``torso`` and ``tyres`` tables (nested tables such as
    ``tyres.rear`` stay nested). Values are converted to float; names are checked
    by the models that use them.

    Raises
    ------
    ValueError
        When the file is missing, malformed, or not a mapping of numbers.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"parameter file '{path}' does not exist")
    data = _load_mapping(path)
    if not isinstance(data, Mapping) or not data:
        raise ValueError(f"bad parameter file '{path}': expected a mapping of parameters")
    if all(not isinstance(value, Mapping) for value in data.values()):
        return {"bicycle": _floats(data, path, "")}
    unknown = [str(key) for key in data if key not in TABLES]
    if unknown:
        raise ValueError(
            f"bad parameter file '{path}': unknown table '{unknown[0]}' "
            f"(expected {', '.join(TABLES)} or a flat mapping)"
        )
    tables: dict[str, Any] = {}
    for table, content in data.items():
        if not isinstance(content, Mapping):
            raise ValueError(f"bad parameter file '{path}': table '{table}' must be a mapping")
        tables[str(table)] = _floats(content, path, f"{table}.")
    return tables


def _floats(mapping: Mapping[Any, Any], path: Path, prefix: str) -> Any:
    """Converts the leaves of a (possibly nested) mapping to float."""
    out: dict[str, Any] = {}
    for key, value in mapping.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out[str(key)] = _floats(value, path, f"{name}.")
        else:
            try:
                out[str(key)] = _as_float(name, value)
            except ValueError as error:
                raise ValueError(f"bad parameter file '{path}': {error}") from None
    return out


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
