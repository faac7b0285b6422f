"""The Monte Carlo figures say what they show: each heat-map cell its fall
fraction, count and Wilson interval, histograms split by grid cell, units on
every axis; and the progress bar shows where it is asked for."""

from __future__ import annotations

import numpy as np
import pytest

from bikerider import montecarlo

pytest.importorskip("matplotlib")

#: The paper's setting (detailed plant, Whipple internal model) at speeds and
#: delays where some riders fall; small and fast.
STUDY = {
    "manoeuvre": {"kind": "curve_entry", "straight": 10.0, "clothoid": 10.0, "arc_time": 3.0},
    "plant": "detailed",
    "speed": [2.0, 3.0],
    "rider": {
        "perception_delay": [0.1, 0.3, 0.5],
        "neuromuscular_frequency": {"uniform": [15.0, 40.0]},
    },
    "bicycle": {"mass": {"uniform": [-0.1, 0.1]}},
    "simulation": {"dt": 0.01, "integrator": "exact"},
}


@pytest.fixture(scope="module")
def result():
    return montecarlo.run(STUDY, n=120, rng=3, progress=False)


def test_every_table_column_has_a_unit(result):
    # One table of units serves the columns and the drawn inputs.
    missing = [
        name for name in result.table if name != "status" and not montecarlo.column_unit(name)
    ]
    assert missing == []
    assert montecarlo.column_unit("rider.perception_delay") == "s"
    assert montecarlo.column_unit("bicycle.mass") == "relative"
    assert montecarlo.column_unit("max_lateral_deviation") == "m"


def test_heatmap_cells_show_fraction_count_and_wilson_interval(result):
    fig = result.plot_heatmap("rider.perception_delay", "speed")
    ax = fig.axes[0]
    assert ax.get_xlabel() == "rider.perception_delay [s]"
    assert ax.get_ylabel() == "speed [m/s]"
    assert fig.axes[1].get_ylabel() == "fall probability (falls / valid samples)"
    texts = {t.get_gid(): t.get_text() for t in ax.texts}
    table = result.table
    valid = table["status"] != "invalid"
    assert 0 < int(np.sum(table["fell"] & valid)) < int(np.sum(valid))  # not all one colour
    for i, speed in enumerate([2.0, 3.0]):
        for j, delay in enumerate([0.1, 0.3, 0.5]):
            here = (
                valid
                & (table["speed"] == speed)
                & np.isclose(table["rider.perception_delay"], delay)
            )
            n = int(here.sum())
            k = int(np.sum(table["fell"] & here))
            p, low, high = montecarlo.wilson_interval(k, n)
            assert texts[f"cell:{i}:{j}"] == f"{p:.2f}\n{k}/{n}\n[{low:.2f}, {high:.2f}]"
    # The grid's values are the ticks.
    np.testing.assert_allclose(ax.get_xticks(), [0.1, 0.3, 0.5])


def test_heatmap_marks_cells_without_samples(result):
    # Binned on a range wider than the draws, some cells stay empty.
    fig = result.plot_heatmap("bicycle.mass", "speed", bins=[-0.3, -0.1, 0.1, 0.3])
    ax = fig.axes[0]
    assert ax.get_xlabel() == "bicycle.mass, change from nominal [%]"
    texts = [t.get_text() for t in ax.texts]
    assert texts.count("no samples") == 4  # the outer two bins at both speeds


def test_histograms_are_split_by_grid_cell_with_units(result):
    fig = result.plot_histograms()
    axes = fig.axes
    assert [ax.get_xlabel() for ax in axes] == [
        "max_lateral_deviation [cm]",
        "peak_steer_torque [N m]",
        "peak_roll [deg]",
    ]
    done = result.table["status"] == "completed"
    labels = [t.get_text() for t in axes[0].get_legend().get_texts()]
    counts = [int(np.sum(done & (result.table["speed"] == v))) for v in (2.0, 3.0)]
    assert labels == [f"speed = 2 m/s (n = {counts[0]})", f"speed = 3 m/s (n = {counts[1]})"]
    for ax in axes:
        # One outline per speed, holding that speed's completed samples.
        assert len(ax.patches) == 2
    heights = [patch.get_path().vertices[:, 1] for patch in axes[2].patches]
    assert [h.max() > 0 for h in heights] == [True, True]
    # The same split by the other grid quantity, or none.
    by_delay = result.plot_histograms(["peak_roll"], by="rider.perception_delay")
    assert len(by_delay.axes[0].patches) == 3
    whole = result.plot_histograms(["peak_roll"], by=None)
    assert len(whole.axes[0].patches) == 1
    # One metric by name is one panel; a misspelt one is named.
    assert len(result.plot_histograms("peak_roll").axes) == 1
    with pytest.raises(ValueError, match="metric = 'peak_rol': unknown"):
        result.plot_histograms(["peak_rol"])
    with pytest.raises(ValueError, match="by = 'rider.nope': not a drawn input"):
        result.plot_histograms(by="rider.nope")


def test_fall_probability_and_quantile_axes_carry_units(result):
    ax = result.plot_fall_probability("rider.perception_delay").axes[0]
    assert ax.get_xlabel() == "rider.perception_delay [s]"
    ax = result.plot_quantiles("steady_roll", "speed").axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("speed [m/s]", "steady_roll [deg]")
    line = ax.lines[1]  # the median, in degrees
    median = result.quantiles("steady_roll", by="speed")["values"][:, 1]
    np.testing.assert_allclose(line.get_ydata(), np.degrees(median))


SMALL = {**STUDY, "speed": 3.0, "rider": {"perception_delay": 0.1}}


def test_progress_true_shows_a_bar_off_a_terminal(capsys):
    pytest.importorskip("tqdm")
    montecarlo.run(SMALL, n=4, rng=0, progress=True)
    assert "montecarlo" in capsys.readouterr().err
    # The default shows it only on a terminal: captured stderr is none.
    montecarlo.run(SMALL, n=4, rng=0)
    assert capsys.readouterr().err == ""
    montecarlo.run(SMALL, n=4, rng=0, progress=False)
    assert capsys.readouterr().err == ""


def test_progress_must_be_a_flag_or_none():
    with pytest.raises(TypeError, match="progress = 'yes'"):
        montecarlo.run(SMALL, n=1, rng=0, progress="yes")
