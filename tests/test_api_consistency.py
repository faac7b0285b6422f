"""One rule everywhere: parameter sets read like their printed form, models take
files the same way, result shapes follow their inputs, warnings point at the
caller."""

from __future__ import annotations

import pickle
import warnings
from pathlib import Path

import numpy as np
import pytest

import bikerider
from bikerider import montecarlo

DATA = Path(__file__).parent / "data"


def test_parameters_read_as_attributes_like_their_printed_form():
    p = bikerider.WhippleParameters.benchmark()
    assert "c=0.08" in repr(p)
    assert p.c == p["c"] == 0.08
    assert p.mB == 85.0 and p.lam == p["lam"]
    assert {"c", "mB", "IHxz"} <= set(dir(p))
    with pytest.raises(AttributeError, match="no attribute 'cc'.*parameters: w, c, lam"):
        _ = p.cc
    assert pickle.loads(pickle.dumps(p)) == p
    torso = bikerider.TorsoParameters.default()
    assert torso.mass == torso["mass"] == 51.0


def test_a_parameter_warning_points_at_the_callers_line():
    tilted = bikerider.WhippleParameters.benchmark().as_dict() | {"IByy": 13.0}
    for make in (
        bikerider.WhippleParameters,
        bikerider.WhippleModel,
        lambda v: bikerider.WhippleParameters.benchmark().replace(**v),
    ):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            make(tilted)
        found = [w for w in caught if issubclass(w.category, bikerider.ParameterWarning)]
        assert found, make
        assert all(w.filename == __file__ for w in found), [w.filename for w in found]


@pytest.mark.parametrize("cls", [bikerider.ExtendedModel, bikerider.DetailedModel])
def test_every_model_takes_a_parameter_file_in_its_constructor(cls):
    path = DATA / "BenchmarkBenchmark.txt"
    for given in (path, str(path)):
        model = cls(given)
        np.testing.assert_array_equal(model.eigenvalues(4.0), cls.from_file(path).eigenvalues(4.0))
    with pytest.raises(TypeError, match="torso"):
        cls(path, torso=bikerider.TorsoParameters.default())
    assert isinstance(bikerider.WhippleModel(path), bikerider.WhippleModel)


def test_mode_names_are_shaped_like_the_eigenvalues():
    model = bikerider.WhippleModel()
    flat = model.mode_names(4.0)
    assert isinstance(flat, list) and all(isinstance(n, str) for n in flat)
    assert len(flat) == model.eigenvalues(4.0).shape[0]
    nested = model.mode_names([4.0])
    assert nested == [flat] and np.shape(model.eigenvalues([4.0])) == (1, 4)
    assert len(model.mode_names(np.array([2.0, 5.0]))) == 2


def test_frame_is_always_a_dataframe():
    pd = pytest.importorskip("pandas")
    result = montecarlo.run({"plant": "whipple", "speed": 4.0}, n=3, rng=1)
    frame = result.frame()
    assert isinstance(frame, pd.DataFrame)
    assert list(frame.columns) == list(result.table)
