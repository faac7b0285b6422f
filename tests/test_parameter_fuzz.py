"""Fuzzing parameter dicts and parameter files (hypothesis, fixed example budget).

Every case must end in a finite result or in a ValueError/TypeError that names
the bad value (or, for files, the file), never in another exception, a hang or
non-finite eigenvalues. A watchdog kills the run if one case takes minutes (a
hang), so the suite cannot block CI. ``BIKERIDER_FUZZ_SCALE=10`` multiplies the
budget."""

from __future__ import annotations

import faulthandler
import json
import math
import os
import warnings
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from bikerider import (
    PARAMETER_NAMES,
    DetailedModel,
    ExtendedModel,
    ParameterWarning,
    TorsoParameters,
    Tyre,
    WhippleModel,
    WhippleParameters,
)
from bikerider.models import load_model

SCALE = int(os.environ.get("BIKERIDER_FUZZ_SCALE", "1"))
BUDGET = settings(
    max_examples=150 * SCALE,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
BENCH = WhippleParameters.benchmark().as_dict()
TORSO = TorsoParameters.default().as_dict()
TYRE = Tyre.default().as_dict()
SPEEDS = np.array([0.0, 1.0, 4.0, 9.0])


@contextmanager
def watchdog() -> Any:
    """Dumps the stacks and exits if a case hangs (the solver runs without the GIL,
    so no Python-level timeout could interrupt it)."""
    faulthandler.dump_traceback_later(120, exit=True)
    try:
        yield
    finally:
        faulthandler.cancel_dump_traceback_later()


# Magnitudes over the whole float range, signed, with the special values, and
# plausible ones so that a fair share of cases builds a model.
magnitudes = st.one_of(
    st.floats(-2.0, 2.0),
    st.floats(1e-3, 100.0),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-400, 400).map(lambda e: 10.0**e if -308 <= e <= 308 else 0.0),
    st.integers(-400, 400).map(lambda e: -(10.0**e) if -308 <= e <= 308 else -0.0),
    st.sampled_from([0.0, -0.0, 1e-300, 1e300, 5e-324, 1.7976931348623157e308]),
)
junk = st.one_of(
    st.none(),
    st.booleans(),
    st.text(max_size=5),
    st.sampled_from(["85", "٨٥", "８５", "8_5", "1e3", "nan"]),
    st.lists(st.floats(), max_size=2),
    st.integers(-(10**400), 10**400),
)
values = st.one_of(magnitudes, magnitudes, magnitudes, junk)


def _names_the_value(message: str, changed: set[str]) -> bool:
    needles = {"mass matrix", "total mass"}
    for name in changed:
        needles |= {name, name[:2] if name.startswith("I") else name}
        needles.add(name.split(".")[-1])
    return any(n in message for n in needles)


def _finite_eigenvalues(model: Any) -> None:
    eigs = model.eigenvalues(SPEEDS if model.name != "detailed" else SPEEDS[1:])
    assert np.all(np.isfinite(eigs)), eigs


def _check_model(model: Any) -> None:
    _finite_eigenvalues(model)
    event(f"finite eigenvalues ({model.name})")


def _refused(error: Exception) -> str:
    event(f"refused with {type(error).__name__}")
    return str(error)


@BUDGET
@given(st.dictionaries(st.sampled_from(PARAMETER_NAMES), values, min_size=1, max_size=4))
def test_whipple_parameter_dicts(changes):
    with watchdog(), warnings.catch_warnings():
        warnings.simplefilter("ignore", ParameterWarning)
        try:
            model = WhippleModel({**BENCH, **changes})
        except (ValueError, TypeError) as error:
            message = _refused(error)
            assert _names_the_value(message, set(changes)), message
            assert len(message) < 400, message
            return
        _check_model(model)


@BUDGET
@given(
    st.dictionaries(st.sampled_from(tuple(TORSO)), values, max_size=3),
    st.dictionaries(st.sampled_from(tuple(TYRE)), values, max_size=2),
    st.dictionaries(st.sampled_from(PARAMETER_NAMES), magnitudes, max_size=2),
)
def test_rider_model_dicts(torso, tyre, bicycle):
    changed = {f"torso.{k}" for k in torso} | set(tyre) | set(bicycle)
    with watchdog(), warnings.catch_warnings():
        warnings.simplefilter("ignore", ParameterWarning)
        try:
            rear = None if not bicycle else {**BENCH, **bicycle, "mB": 34.0}
            model = DetailedModel(rear, {**TORSO, **torso}, {**TYRE, **tyre})
        except (ValueError, TypeError) as error:
            message = _refused(error)
            assert _names_the_value(message, changed | {"torso", "rear frame"}), message
            return
        _check_model(model)
        _check_model(model.rigid())


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return json.dumps(value) if not isinstance(value, float) else repr(value)


def _render(table: dict[str, Any], fmt: str) -> str:
    if fmt == "json":
        return json.dumps(table)
    if fmt == "yaml":
        return "".join(f"{k}: {json.dumps(v)}\n" for k, v in table.items())
    if fmt == "toml":
        return "".join(f"{k} = {_toml_value(v)}\n" for k, v in table.items())
    return "".join(f"{k} = {v}\n" for k, v in table.items())


keys = st.one_of(
    st.sampled_from(PARAMETER_NAMES),
    st.sampled_from(["IRzz", "IFzz", "v", "mG", "IGxx", "yB", "bicycle", "tyres", "x", "w "]),
    st.text(min_size=1, max_size=4),
)
file_values = st.one_of(magnitudes, st.integers(-(10**30), 10**30), junk)


@BUDGET
@given(
    st.dictionaries(keys, file_values, max_size=6),
    st.sampled_from(["json", "yaml", "toml", "txt"]),
    st.sampled_from(["whipple", "extended", "detailed"]),
    st.sampled_from(["", "\ufeff", "\xff", "# c\n"]),
    st.booleans(),
)
def test_parameter_files(tmp_path_factory, changes, fmt, model_name, prefix, raw):
    path = Path(tmp_path_factory.mktemp("fuzz")) / f"bike.{fmt}"
    table = changes if raw else {**BENCH, **changes}
    try:
        text = prefix + _render(table, fmt)
    except (TypeError, ValueError):  # a value the format cannot hold
        return
    path.write_bytes(
        text.encode("utf-8", "surrogatepass")
        if prefix != "\xff"
        else b"\xff" + _render(table, fmt).encode("utf-8", "surrogatepass")
    )
    with watchdog(), warnings.catch_warnings():
        warnings.simplefilter("ignore", ParameterWarning)
        try:
            model = load_model(model_name, path)
        except (ValueError, TypeError) as error:
            message = _refused(error)
            assert str(path) in message, message
            assert "\n" not in message and len(message) < 800, message
            return
        _check_model(model)


@pytest.mark.parametrize("model", [WhippleModel, ExtendedModel, DetailedModel])
def test_default_models_pass_the_same_checks(model):
    _finite_eigenvalues(model())
