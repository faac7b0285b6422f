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
    from bikerider.clitools import save_figure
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
    plotting.plot_zeros_vs_speed(model, "steer_torque", "steer", v); check("plot_zeros_vs_speed")
    plotting.plot_bode(model, "steer_torque", "roll", (2.0, 4.0)); check("plot_bode")
    plotting.plot_bandwidth(analysis.bandwidth_limits(model, v)); check("plot_bandwidth")
    plotting.plot_controllability(analysis.controllability(model, v))
    check("plot_controllability")
    plotting.new_figure(); check("new_figure")
    with tempfile.TemporaryDirectory() as folder:
        save_figure(folder + "/f.png", lambda fig: plotting.plot_bode(
            model, "steer_torque", "roll", (4.0,), axes=fig.subplots(2, 1)))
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

    ax = plotting.plot_zeros_vs_speed(WhippleModel(), "steer_torque", "steer", [2.0, 4.0])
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
