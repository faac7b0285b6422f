"""Library plotting leaves the user's matplotlib alone: no backend switch, no pyplot,
figures drawn on ``matplotlib.figure.Figure`` objects or on the axes passed in."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

from bikerider import WhippleModel

pytest.importorskip("matplotlib")

#: Calls every plotting function of the library once, in a fresh interpreter whose
#: backend is set to "template" first (as a notebook sets its own backend).
SCRIPT = textwrap.dedent(
    """
    import sys, tempfile
    import matplotlib
    matplotlib.use("template")
    import numpy as np
    from bikerider import DetailedModel, ExtendedModel, WhippleModel, analysis, plotting
    from bikerider.cli.tools import save_figure
    from bikerider.report import write_report

    calls = []
    def check(name):
        backend = matplotlib.get_backend()
        assert backend == "template", (name, backend)
        assert "matplotlib.pyplot" not in sys.modules, name
        calls.append(name)

    model = WhippleModel()
    v = np.linspace(0.5, 8.0, 12)
    plotting.plot_eigenvalues(model, v); check("plot_eigenvalues")
    model.plot_eigenvalues(v); check("LinearModel.plot_eigenvalues")
    plotting.plot_eigenvalue_comparison([model, ExtendedModel(), DetailedModel()], v)
    check("plot_eigenvalue_comparison")
    zeros = analysis.zeros_vs_speed(model, "steer_torque", "steer", v)
    plotting.plot_zeros_vs_speed(v, zeros); check("plot_zeros_vs_speed")
    responses = {f"{s} m/s": analysis.bode(model, "steer_torque", "roll", s) for s in (2.0, 4.0)}
    plotting.plot_bode(responses); check("plot_bode")
    plotting.plot_bandwidth(analysis.bandwidth_limits(model, v)); check("plot_bandwidth")
    plotting.plot_controllability(analysis.controllability(model, v))
    check("plot_controllability")
    plotting.new_figure(); check("new_figure")
    with tempfile.TemporaryDirectory() as folder:
        save_figure(folder + "/f.png", lambda fig: plotting.plot_bode(
            responses, axes=fig.subplots(2, 1)))
        check("save_figure")
        write_report(model, folder); check("write_report")
    print(",".join(calls))
    """
)


def test_plotting_never_changes_the_backend_nor_imports_pyplot():
    result = subprocess.run(
        [sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().split(",") == [
        "plot_eigenvalues",
        "LinearModel.plot_eigenvalues",
        "plot_eigenvalue_comparison",
        "plot_zeros_vs_speed",
        "plot_bode",
        "plot_bandwidth",
        "plot_controllability",
        "new_figure",
        "save_figure",
        "write_report",
    ]


def test_plotting_draws_on_the_axes_given():
    from matplotlib.figure import Figure

    from bikerider import plotting

    fig = Figure()
    ax = fig.subplots()
    assert plotting.plot_eigenvalues(WhippleModel(), np.linspace(1, 5, 5), ax=ax) is ax
    assert len(ax.lines) > 0 and fig.axes == [ax]


def test_new_axes_belong_to_a_figure_outside_pyplot():
    from matplotlib.figure import Figure

    from bikerider import plotting

    ax = plotting.plot_zeros_vs_speed([2.0, 4.0], [[3.1], [4.2]])
    assert type(ax.figure) is Figure
    assert not hasattr(ax.figure, "number")  # pyplot numbers the figures it manages


def test_missing_matplotlib_names_the_extra():
    code = (
        "import sys; sys.modules['matplotlib'] = None; sys.modules['matplotlib.figure'] = None\n"
        "from bikerider import WhippleModel\n"
        "try:\n"
        "    WhippleModel().plot_eigenvalues([1.0, 2.0])\n"
        "except ImportError as error:\n"
        "    print(error)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "pip install 'bikerider[plot]'" in result.stdout


# The run figure ----------------------------------------------------------------


def _curve_entry_runs():
    from bikerider import DetailedModel, paths
    from bikerider.rider import Rider
    from bikerider.simulate import simulate

    rider = Rider(perception_delay=0.1)
    return [
        simulate(WhippleModel(), rider, paths.curve_entry(speed=4.0), dt=0.002),
        simulate(DetailedModel(), rider, paths.curve_entry(speed=4.0), dt=0.002),
        simulate(DetailedModel(), rider, paths.curve_entry(speed=6.0), dt=0.002),
    ]


@pytest.fixture(scope="module")
def runs():
    return _curve_entry_runs()


def _panels(fig):
    from bikerider.plotting import RUN_PANELS

    panels = {ax.get_label(): ax for ax in fig.axes if ax.get_label() in RUN_PANELS}
    assert set(panels) == set(RUN_PANELS)
    return panels


def test_run_figure_is_titled_with_manoeuvre_plant_and_speed(runs):
    fig = runs[1].plot()
    title = fig.get_suptitle()
    assert "Curve entry" in title and "R = 15 m, left" in title, title
    assert "detailed model (rider plans on its Whipple reduction)" in title, title
    assert "4 m/s" in title, title
    assert "(rider plans on an exact copy)" in runs[0].plot().get_suptitle()
    # Every axis is labelled with its unit in brackets.
    panels = _panels(fig)
    for name, ax in panels.items():
        assert "[" in ax.get_ylabel() and "]" in ax.get_ylabel(), (name, ax.get_ylabel())
    assert panels["run:path"].get_xlabel().endswith("[m]")
    assert panels["run:lateral_deviation"].get_xlabel() == "time t [s]"


def test_lateral_deviation_is_drawn_in_the_unit_its_label_and_the_readme_name(runs):
    from pathlib import Path

    from bikerider.plotting import DEVIATION_UNIT

    unit, factor = DEVIATION_UNIT
    run = runs[1]
    ax = _panels(run.plot())["run:lateral_deviation"]
    assert f"[{unit}]" in ax.get_ylabel()
    (line,) = [ln for ln in ax.lines if ln.get_gid() == "run:0"]
    np.testing.assert_array_equal(line.get_ydata(), factor * run.lateral_deviation)
    readme = " ".join((Path(__file__).parents[1] / "README.md").read_text(encoding="utf-8").split())
    words = {"mm": "millimetres", "cm": "centimetres", "m": "metres"}
    assert f"lateral deviation ({words[unit]})" in readme


def test_segment_starts_are_marked_where_and_when_the_rider_reaches_them(runs):
    # At 4 m/s the clothoid begins 20 m in (5 s), the arc 30 m in (7.5 s); at
    # 6 m/s at 3.33 s and 5 s. The rider's foot point reaches them within a step.
    fig = None
    for run in runs:
        fig = run.plot(fig=fig)
    panels = _panels(fig)
    for k, (t_clothoid, t_arc) in enumerate([(5.0, 7.5), (5.0, 7.5), (20 / 6, 5.0)]):
        for name in ("run:torque", "run:steer", "run:roll", "run:lateral_deviation"):
            ax = panels[name]
            for kind, when in (("clothoid", t_clothoid), ("arc", t_arc)):
                (line,) = [ln for ln in ax.lines if ln.get_gid() == f"section:{kind}:{k}"]
                assert line.get_xdata()[0] == pytest.approx(when, abs=0.02), (name, kind, k)
    # On the path: one marker per segment start after the first, at its pose
    # (plotted as (Y, X)), drawn once for the three runs of one geometry.
    path = runs[0].path
    for kind, s in (("clothoid", 20.0), ("arc", 30.0)):
        (marker,) = [ln for ln in panels["run:path"].lines if ln.get_gid() == f"section:{kind}"]
        x, y, _ = path.pose([s])
        assert marker.get_xdata()[0] == pytest.approx(y[0])
        assert marker.get_ydata()[0] == pytest.approx(x[0])


def test_runs_overlaid_have_one_line_per_panel_and_a_legend_entry_each(runs):
    from bikerider import plotting

    fig = plotting.plot_runs(runs[:2], labels=["rigid tyres", None])
    runs[2].plot(fig=fig, label="slipping tyres, faster")
    panels = _panels(fig)
    for name in ("run:path", "run:torque", "run:steer", "run:lateral_deviation"):
        gids = [ln.get_gid() for ln in panels[name].lines if str(ln.get_gid()).startswith("run:")]
        assert gids == ["run:0", "run:1", "run:2"], (name, gids)
    # The roll panel: roll of each run, and the torso lean of the two detailed runs.
    roll = [ln.get_gid() for ln in panels["run:roll"].lines if str(ln.get_gid()).startswith("run")]
    assert sorted(roll) == ["run:0", "run:1", "run:1", "run:2", "run:2"]
    texts = [t.get_text() for t in panels["run:path"].get_legend().get_texts()]
    assert texts[0] == "reference path"
    assert texts[1].startswith("rigid tyres (completed")
    assert texts[2].startswith("detailed model, 4 m/s (")
    assert texts[3].startswith("slipping tyres, faster (")
    colours = {ln.get_gid(): ln.get_color() for ln in panels["run:steer"].lines}
    assert len({colours[f"run:{k}"] for k in range(3)}) == 3
    title = fig.get_suptitle()
    assert title.splitlines() == [
        "Curve entry (R = 15 m, left) at v = 4 / 6 m/s",
        "whipple model (rider plans on an exact copy)",
        "detailed model (rider plans on its Whipple reduction)",
    ], title


def test_run_figure_refuses_bad_input(runs):
    from matplotlib.figure import Figure

    from bikerider import plotting

    with pytest.raises(ValueError, match="runs is empty"):
        plotting.plot_runs([])
    with pytest.raises(ValueError, match="labels: 1 given for 2 runs"):
        plotting.plot_runs(runs[:2], labels=["one"])
    with pytest.raises(TypeError, match=r"runs\[1\] = 'not a run': must be a SimulationResult"):
        plotting.plot_runs([runs[0], "not a run"])
    with pytest.raises(TypeError, match=r"labels\[0\] = 3: must be a string or None"):
        plotting.plot_runs(runs[:1], labels=[3])
    partial = Figure()
    partial.add_subplot(label="run:path")
    with pytest.raises(ValueError, match="only some of the run figure's panels"):
        runs[0].plot(fig=partial)


def test_plotting_imports_nothing_of_bikerider_at_run_time():
    # The data flows parameters -> model -> analysis | simulation -> plots:
    # plotting imports nothing that imports it back (only names for typing).
    import ast
    from pathlib import Path

    import bikerider.plotting as module

    tree = ast.parse(Path(module.__file__).read_text(encoding="utf-8"))
    typing_only = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            typing_only |= {id(n) for n in ast.walk(node)}
    found = [
        ast.unparse(node)
        for node in ast.walk(tree)
        if isinstance(node, ast.ImportFrom | ast.Import)
        and id(node) not in typing_only
        and (
            (
                isinstance(node, ast.ImportFrom)
                and (node.level > 0 or "bikerider" in (node.module or ""))
            )
            or (isinstance(node, ast.Import) and any("bikerider" in a.name for a in node.names))
        )
    ]
    assert found == []


def test_eigenvalue_comparison_gives_each_model_its_marker_and_names_the_modes():
    from bikerider import DetailedModel, ExtendedModel, plotting

    models = [WhippleModel(), ExtendedModel(), DetailedModel()]
    ax_re, ax_im = plotting.plot_eigenvalue_comparison(models, np.linspace(0.0, 10.0, 101))
    styles = {}
    for ax in (ax_re, ax_im):
        for line in ax.lines:
            gid = line.get_gid()
            if gid is None:
                continue
            model = gid.split(":")[0]
            # Hollow, so that a smaller marker inside a larger one stays visible.
            assert line.get_markerfacecolor() == "none", gid
            styles.setdefault(model, set()).add(
                (line.get_markeredgecolor(), line.get_marker(), line.get_markersize())
            )
    assert set(styles) == {"whipple", "extended", "detailed"}
    assert all(len(s) == 1 for s in styles.values()), styles  # one style per model
    (a,), (b,), (c,) = styles.values()
    assert len({a[0], b[0], c[0]}) == 3 and len({a[1], b[1], c[1]}) == 3
    assert a[2] > b[2] > c[2]  # nested sizes
    # Every model's weave branch is drawn on both panels.
    for model in styles:
        for ax, part in ((ax_re, "re"), (ax_im, "im")):
            assert any(ln.get_gid() == f"{model}:weave:{part}" for ln in ax.lines)
    legend = [t.get_text() for t in ax_re.get_legend().get_texts()]
    assert legend == ["whipple model", "extended model", "detailed model"]
    named = {t.get_text() for ax in (ax_re, ax_im) for t in ax.texts if t.get_gid()}
    assert {"weave", "capsize", "caster", "lean", "tyre"} <= named
    assert ax_re.get_ylabel() == "real part [1/s]"
    assert ax_im.get_ylabel() == "imaginary part (> 0) [1/s]"
    assert ax_im.get_xlabel() == "speed v [m/s]"


def test_a_lateral_impulse_is_shaded_while_it_acts():
    from bikerider import paths
    from bikerider.simulate import simulate

    impulse = paths.LateralImpulse(force=40.0, start=1.0, duration=0.2)
    run = simulate(WhippleModel(), path=paths.straight_with_impulse(speed=4.0, impulse=impulse))
    panels = _panels(run.plot())
    for name in ("run:torque", "run:steer", "run:roll", "run:lateral_deviation"):
        (span,) = [p for p in panels[name].patches if p.get_gid() == "impulse:0"]
        edges = (span.get_x(), span.get_x() + span.get_width())
        assert edges == pytest.approx((1.0, 1.2), abs=2e-3), name
    assert any(t.get_text() == "lateral impulse 40 N" for t in panels["run:torque"].texts)
    # A straight has no segment start to mark, and the legend does not claim one.
    texts = [t.get_text() for t in panels["run:path"].get_legend().get_texts()]
    assert not any("segment" in t for t in texts)


def test_a_long_narrow_path_is_drawn_not_to_scale_with_crowded_labels_shared():
    # HumanControl's double lane change: 2 m of offset over 220 m, each corner a
    # pair of 2.5 m clothoids. Drawn to scale its lateral motion would vanish;
    # its twelve segment starts keep their markers but not twelve labels.
    from bikerider import paths
    from bikerider.rider import Rider
    from bikerider.simulate import simulate

    run = simulate(WhippleModel(), Rider(), paths.double_lane_change(speed=5.0))
    panels = _panels(run.plot())
    ax = panels["run:path"]
    assert ax.get_aspect() == "auto"
    assert ax.get_xlabel().endswith("(not to scale)")
    markers = [ln for ln in ax.lines if str(ln.get_gid()).startswith("section:")]
    labels = [t for t in ax.texts if t.get_text().endswith("begins")]
    assert len(markers) == len(run.path.sections) - 1
    assert 1 <= len(labels) < len(markers)
    # Labels above the time panels: none closer than the shared spacing.
    times = sorted(float(t.xy[0]) for t in panels["run:torque"].texts)
    assert np.all(np.diff(times) >= 0.04 * float(run.time[-1]) - 1e-9)


def test_a_curve_entry_is_drawn_to_scale_with_every_segment_labelled(runs):
    panels = _panels(runs[0].plot())
    ax = panels["run:path"]
    assert ax.get_aspect() == 1.0
    labels = {t.get_text() for t in ax.texts}
    assert labels == {"clothoid begins", "arc begins"}


def test_riders_side_by_side_one_column_per_speed_one_style_per_rider():
    from bikerider import CrossoverRider, paths
    from bikerider.plotting import RIDER_STYLES, plot_rider_comparison
    from bikerider.rider import Rider
    from bikerider.simulate import simulate

    plant = WhippleModel()
    runs = [
        simulate(plant, rider, paths.double_lane_change(speed=v))
        for v in (4.0, 6.0)
        for rider in (Rider(), CrossoverRider())
    ]
    fig = plot_rider_comparison(runs, notes={4.0: "a note"})
    axes = fig.axes
    assert len(axes) == 6
    top = axes[0]
    assert "a note" in top.get_title() and "v = 4 m/s" in top.get_title()
    # Reference dashed black, then one line per rider in its style.
    reference, lq, crossover = top.lines
    assert reference.get_linestyle() == "--" and reference.get_color() == "k"
    assert lq.get_color() == RIDER_STYLES["lq_preview"]["color"]
    assert crossover.get_color() == RIDER_STYLES["crossover"]["color"]
    # Long and narrow: not to scale, Y to the right drawn downwards.
    assert top.get_aspect() == "auto" and top.yaxis_inverted()
    with pytest.raises(ValueError, match="second crossover run at 4 m/s"):
        plot_rider_comparison([runs[1], runs[1]])


def test_a_run_figure_names_the_crossover_rider_in_its_title():
    from bikerider import CrossoverRider, paths
    from bikerider.simulate import simulate

    run = simulate(WhippleModel(), CrossoverRider(), paths.double_lane_change(speed=5.0))
    title = run.plot()._suptitle.get_text()
    assert title.endswith("whipple model, crossover rider (Hess et al. 2012)")
