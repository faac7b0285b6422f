"""The core's batch runner against the vectorised NumPy reference, sample by
sample: each sample with its own bicycle, delay and neuromuscular bandwidth."""

from __future__ import annotations

import numpy as np
import pytest

from bikerider import _core, montecarlo

pytest.importorskip("scipy")
from bikerider.reference import montecarlo as reference  # noqa: E402
from bikerider.reference.paths import curve_entry_segments  # noqa: E402

METRICS = (
    "max_lateral_deviation",
    "rms_lateral_deviation",
    "peak_steer_torque",
    "peak_roll",
    "peak_steer",
    "steady_roll",
)


@pytest.mark.parametrize(
    ("integrator", "dt", "path_limit"),
    [("rk4", 0.005, None), ("exact", 0.01, None), ("exact", 0.01, 0.0112)],
)
def test_batch_equals_the_numpy_reference_per_sample(integrator, dt, path_limit):
    speed, straight, clothoid, arc_time = 4.0, 5.0, 5.0, 2.0
    study = {
        "plant": "whipple",  # the NumPy reference rides the Whipple plant
        "manoeuvre": {
            "kind": "curve_entry",
            "straight": straight,
            "clothoid": clothoid,
            "arc_time": arc_time,
        },
        "speed": speed,
        "rider": {
            "perception_delay": {"uniform": [0.0, 0.4]},
            "neuromuscular_frequency": {"uniform": [15.0, 40.0]},
            "prediction": True,
        },
        "bicycle": {"mass": {"uniform": [-0.1, 0.1]}, "c": {"normal": [0.0, 0.05]}},
        "simulation": {"dt": dt, "integrator": integrator},
    }
    if path_limit is not None:
        # About 11 mm: some samples lose the path, near the end of the run.
        study["simulation"]["path_limit"] = path_limit
    result = montecarlo.run(study, n=8, rng=21, progress=False)
    table = result.table
    assert (table["status"] != "invalid").all(), result.invalid_reasons
    riders = reference.riders_from_table(table, _core.rider_defaults())
    arc = speed * (arc_time + 6.0)
    segments = curve_entry_segments(straight, clothoid, 15.0, "left", arc)
    duration = (straight + clothoid) / speed + arc_time
    ref = reference.run_batch(
        reference.bicycles_from_table(table),
        riders,
        segments,
        speed,
        duration,
        dt,
        integrator,
        path_limit=5.0 if path_limit is None else path_limit,
    )
    names = np.asarray(montecarlo.STATUSES)[ref["status"]]
    np.testing.assert_array_equal(names, table["status"])
    if path_limit is not None:
        lost = table["status"] == "lost_path"
        assert 0 < lost.sum() < lost.size, table["status"]
        assert table["fell"][lost].all()
        np.testing.assert_array_equal(table["fall_time"][lost] > 0.0, True)
    np.testing.assert_array_equal(table["within_linear_range"], ref["within_linear_range"])
    done = table["status"] == "completed"
    for name in METRICS:
        # A run that ended early has no steady roll (NaN in the table).
        keep = done if name == "steady_roll" else np.ones_like(done)
        np.testing.assert_allclose(
            table[name][keep], ref[name][keep], rtol=0, atol=1e-8, err_msg=name
        )
