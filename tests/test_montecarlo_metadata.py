"""A Monte Carlo table carries what reproduces it: the study, the root seed, the
sample counts and the bikerider version."""

from __future__ import annotations

import json

import pytest

import bikerider
from bikerider import montecarlo

STUDY = {
    "plant": "whipple",
    "manoeuvre": {"kind": "curve_entry", "straight": 5.0, "clothoid": 5.0, "arc_time": 2.0},
    "speed": [3.0, 5.0],
    "rider": {"perception_delay": {"uniform": [0.05, 0.3]}},
}


def test_metadata_reproduces_the_table():
    result = montecarlo.run(STUDY, n=6, rng=17)
    meta = result.metadata()
    assert json.loads(json.dumps(meta)) == meta
    assert meta["root_seed"] == result.root_seed
    assert meta["n"] == meta["finished"] == 6 and meta["complete"] is True
    assert meta["bikerider_version"] == bikerider.__version__
    again = montecarlo.run(meta["study"], n=meta["n"], root_seed=meta["root_seed"])
    for name, column in result.table.items():
        assert column.tobytes() == again.table[name].tobytes(), name


@pytest.mark.parametrize("bad", [-1, 2**64, 1.5, True, "7"])
def test_a_bad_root_seed_is_named(bad):
    with pytest.raises((TypeError, ValueError), match="root_seed"):
        montecarlo.run(STUDY, n=1, root_seed=bad)
    with pytest.raises(ValueError, match="rng or root_seed"):
        montecarlo.run(STUDY, n=1, rng=1, root_seed=1)


def test_the_dataframe_carries_the_metadata():
    pytest.importorskip("pandas")
    result = montecarlo.run(STUDY, n=2, rng=3)
    assert result.to_pandas().attrs == result.metadata()
