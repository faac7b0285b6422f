"""The command line, run as a user runs it: the installed console script."""

from __future__ import annotations

import argparse
import errno
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from bikerider import WhippleParameters

from conftest import DATA


def run(*args: str) -> subprocess.CompletedProcess[str]:
    exe = shutil.which("bikerider")
    command = [exe] if exe else [sys.executable, "-m", "bikerider"]
    return subprocess.run([*command, *args], capture_output=True, text=True, timeout=120)


def test_speeds_json_prints_published_values(published):
    result = run("speeds", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["weave_speed"] == pytest.approx(published["weave_speed"], abs=1e-9)
    assert out["capsize_speed"] == pytest.approx(published["capsize_speed"], abs=1e-9)
    assert out["stable_speed_ranges"] == [pytest.approx([out["weave_speed"], out["capsize_speed"]])]


def test_eig_json_prints_published_table(published):
    result = run("eig", "--speeds", "0:10:11", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["model"] == "whipple"
    assert out["speeds"] == [float(v) for v in range(11)]
    assert len(out["eigenvalues"]) == 11
    for row, published_row in zip(out["eigenvalues"], published["eigenvalues"], strict=True):
        values = [complex(re, im) for re, im in row]
        assert [(z.real, z.imag) for z in values] == sorted((z.real, z.imag) for z in values)
        want = [complex(x) for x in published_row["real"]]
        if published_row["pair"]:
            re, im = published_row["pair"]
            want += [complex(re, im), complex(re, -im)]
        for z in want:
            assert min(abs(z - g) for g in values) < 1e-10


@pytest.mark.parametrize("source", ["json", "txt"])
def test_eig_reads_parameter_files(tmp_path, source):
    if source == "json":
        path = tmp_path / "bike.json"
        path.write_text(json.dumps(WhippleParameters.benchmark().as_dict()))
    else:
        path = DATA / "BenchmarkBenchmark.txt"
    result = run("eig", "--parameters", str(path), "--speeds", "4:5:2", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["speeds"] == [4.0, 5.0]
    assert min(abs(re - 0.41325331521125) for re, _ in out["eigenvalues"][0]) < 1e-10


def test_human_readable_output():
    result = run("speeds")
    assert result.returncode == 0
    assert "weave speed:   4.2923825363 m/s" in result.stdout
    result = run("eig", "--speeds", "1:2:2")
    assert result.returncode == 0 and "v =   1.000 m/s" in result.stdout


def test_eig_plot_writes_png(tmp_path):
    pytest.importorskip("matplotlib")
    path = tmp_path / "eig.png"
    result = run("eig", "--plot", str(path))
    assert result.returncode == 0, result.stderr
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _bad_file(tmp_path, name: str, content: dict | str) -> str:
    path = tmp_path / name
    path.write_text(content if isinstance(content, str) else json.dumps(content))
    return str(path)


BENCH = WhippleParameters.benchmark().as_dict()


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["eig", "--speeds", "0:10"], "invalid speeds '0:10'"),
        (["eig", "--speeds", "a:b:c"], "invalid speeds 'a:b:c'"),
        (["eig", "--speeds", "0:10:0"], "N must be an integer from 1"),
        (["eig", "--speeds", "0:nan:3"], "START and STOP must be finite"),
        (["eig", "--model", "tricycle"], "invalid choice: 'tricycle'"),
        (["eig", "--parameters", "/nonexistent.json"], "does not exist"),
        (["speeds", "--max-speed", "-1"], "speed search range"),
    ],
)
def test_bad_arguments_exit_non_zero_with_one_line(args, needle):
    result = run(*args)
    assert result.returncode == 2
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert needle in lines[0] and "Traceback" not in result.stderr


@pytest.mark.parametrize(
    ("name", "content", "needle"),
    [
        ("missing.json", {k: v for k, v in BENCH.items() if k != "mB"}, "missing parameter 'mB'"),
        ("unknown.json", {**BENCH, "mX": 1.0}, "unknown parameter 'mX'"),
        ("negative.json", {**BENCH, "mF": -3.0}, "parameter 'mF' = -3 must be non-negative"),
        (
            "nan.yaml",
            "".join(f"{k}: {v}\n" for k, v in {**BENCH, "c": ".nan"}.items()),
            "'c' = NaN",
        ),
        (
            "inf.toml",
            "".join(f"{k} = {v}\n" for k, v in {**BENCH, "rR": "inf"}.items()),
            "'rR' = inf",
        ),
        ("pd.json", {**BENCH, "IBxz": 9.0}, "not positive semi-definite"),
        ("broken.json", '{"w": 1.02', "bad parameter file"),
        (
            "singular.json",
            {
                **BENCH,
                "c": 0.0,
                "mH": 0.0,
                "mF": 0.0,
                "IHxz": 0.0,
                "IHxx": 1e-100,
                "IHyy": 1e-100,
                "IHzz": 1e-100,
                "IFxx": 1e-100,
                "IFyy": 1e-100,
            },
            "singular mass matrix",
        ),
    ],
)
def test_bad_parameter_files_exit_non_zero_with_one_line(tmp_path, name, content, needle):
    path = _bad_file(tmp_path, name, content)
    for command in (["eig", "--json"], ["speeds", "--json"]):
        result = run(*command, "--parameters", path)
        assert result.returncode == 2, result.stdout
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and needle in lines[0], result.stderr
        assert "Traceback" not in result.stderr and "panicked" not in result.stderr


def test_tf_json_has_the_published_zero():
    result = run("tf", "--input", "steer_torque", "--output", "steer", "--speed", "4", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert set(out) >= {"poles", "zeros", "gain"}
    zeros = sorted(re for re, _ in out["zeros"])
    assert zeros == pytest.approx([-3.1347, 3.1347], abs=5e-5)
    assert len(out["poles"]) == 4 and out["minimum_phase"] is False


def test_controllability_json_shape():
    result = run("controllability", "--speeds", "1:5:3", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["speeds"] == [1.0, 3.0, 5.0]
    assert out["inputs"] == ["roll_torque", "steer_torque"]
    assert len(out["modes"]) == 3
    for row in out["modes"]:
        assert len(row) == 4
        for mode in row:
            assert len(mode["eigenvalue"]) == 2 and len(mode["angles_deg"]) == 2
            assert all(0.0 <= a <= 90.0 for a in mode["angles_deg"])


def test_report_writes_figures_and_summary(tmp_path):
    pytest.importorskip("matplotlib")
    result = run("report", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    text = (tmp_path / "report.md").read_text()
    assert "weave speed: 4.292383 m/s" in text and "**3.1347**" in text
    for name in ("eigenvalues", "zeros", "bode", "bandwidth", "controllability"):
        assert (tmp_path / f"{name}.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["tf", "--input", "lean_torque", "--output", "roll", "--speed", "4"], "lean_torque"),
        (["tf", "--input", "steer_torque", "--output", "pitch", "--speed", "4"], "pitch"),
        (["tf", "--input", "steer_torque", "--output", "roll", "--speed", "nan"], "speed"),
        (["controllability", "--horizon", "0"], "horizon"),
    ],
)
def test_analysis_commands_reject_bad_input(args, needle):
    result = run(*args)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], result.stderr


# --- the command line's contract: strict JSON, help, errors, interrupts ---------------------


def _strict_loads(text: str):
    """json.loads that refuses NaN and Infinity, which are not JSON."""

    def refuse(constant: str):
        raise ValueError(f"not JSON: {constant}")

    return json.loads(text, parse_constant=refuse)


#: One invocation of every subcommand with --json (the controllability horizon and the
#: tyres of the report are chosen so that some numbers are not computable).
JSON_COMMANDS = {
    "eig": ["eig", "--speeds", "0:10:5", "--json"],
    "speeds": ["speeds", "--json"],
    "tf": ["tf", "--input", "steer_torque", "--output", "heading", "--speed", "0.001", "--json"],
    "controllability": ["controllability", "--speeds", "4:4:1", "--horizon", "30", "--json"],
    "report": ["report", "--model", "detailed", "--json"],
    "simulate": ["simulate", "curve-entry", "--json"],
    "montecarlo": ["montecarlo", "--n", "16", "--seed", "1", "--json"],
    "handling": ["handling", "--speeds", "2:5:2", "--json"],
}

EXTREME_TYRES = {
    "tyres": {
        wheel: {"cornering_stiffness": 1e5, "camber_stiffness": 0.57, "relaxation_length": 1e-5}
        for wheel in ("rear", "front")
    }
}


def test_json_commands_cover_every_subcommand():
    from bikerider.cli import build_parser

    parser = build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    assert set(sub.choices) == set(JSON_COMMANDS)


@pytest.mark.parametrize("name", sorted(JSON_COMMANDS))
def test_every_subcommand_prints_strict_json(tmp_path, name):
    args = list(JSON_COMMANDS[name])
    if name == "report":
        tyres = tmp_path / "tyres.json"
        tyres.write_text(json.dumps(EXTREME_TYRES))
        args += ["--parameters", str(tyres), "--out", str(tmp_path / "report")]
    result = run(*args)
    assert result.returncode == 0, result.stderr
    out = _strict_loads(result.stdout)
    assert isinstance(out, dict) and out


def test_non_finite_numbers_are_null():
    import io

    from bikerider.cli.tools import dump_json

    stream = io.StringIO()
    dump_json({"a": float("inf"), "b": [float("nan"), 1.5], "c": np.float64(-np.inf)}, stream)
    assert _strict_loads(stream.getvalue()) == {"a": None, "b": [None, 1.5], "c": None}


def test_version():
    import bikerider

    result = run("--version")
    assert result.returncode == 0
    assert result.stdout.strip() == f"bikerider {bikerider.__version__}"


@pytest.mark.parametrize("name", ["eig", "speeds", "tf", "controllability", "report"])
def test_every_subcommand_has_a_description_and_an_example(name):
    result = run(name, "--help")
    assert result.returncode == 0
    usage, description, *_ = result.stdout.split("\n\n")
    assert usage.startswith("usage:") and len(description.split()) >= 8
    assert f"example:\n  bikerider {name}" in result.stdout


def test_tf_help_lists_the_valid_names():
    from bikerider import DetailedModel, ExtendedModel, WhippleModel

    text = " ".join(run("tf", "--help").stdout.split())
    for model in (WhippleModel(), ExtendedModel(), DetailedModel()):
        assert f"inputs: {', '.join(model.input_names)}" in text
        assert f"outputs: {', '.join(model._core.output_names())}" in text


def _one_line_error(result, needle: str, status: int = 2) -> None:
    assert result.returncode == status, (result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert needle in lines[0] and "Traceback" not in result.stderr


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["eig", "--compare"], "--compare draws a plot: give --plot FILE"),
        (["eig", "--plot", ""], "invalid file name ''"),
        (["tf", "--input", "steer_torque", "--output", "roll", "--speed", "4", "--plot", ""], "''"),
        (["controllability", "--plot", " "], "invalid file name"),
    ],
)
def test_options_that_need_another_option_or_a_value_are_refused(args, needle):
    _one_line_error(run(*args), needle)


@pytest.mark.parametrize(
    "args",
    [
        ["eig", "--speeds", "1:2:2"],
        ["tf", "--input", "steer_torque", "--output", "roll", "--speed", "4"],
        ["controllability", "--speeds", "1:2:2"],
    ],
)
def test_plot_to_a_full_device_fails_with_the_path(args):
    full = "/dev/full"
    if not os.path.exists(full):
        pytest.skip("no /dev/full here")
    pytest.importorskip("matplotlib")
    result = run(*args, "--plot", full)
    _one_line_error(result, f"cannot write '{full}': No space left on device")
    assert "plot written" not in result.stdout
    assert os.path.exists(full) and not os.path.isfile(full)


def test_plot_into_a_missing_folder_names_the_path(tmp_path):
    pytest.importorskip("matplotlib")
    target = tmp_path / "no" / "such" / "eig.png"
    _one_line_error(run("eig", "--speeds", "1:2:2", "--plot", str(target)), str(target))


def test_a_failed_write_leaves_no_partial_file(tmp_path, monkeypatch):
    from bikerider.cli import tools as clitools

    target = tmp_path / "figure.png"
    target.write_bytes(b"old")

    def full_disk(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(clitools.os, "fsync", full_disk)
    with pytest.raises(clitools.WriteError, match="cannot write '.*figure.png': No space left"):
        clitools.write_bytes(target, b"new figure")
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["figure.png"]


def test_negative_speeds_are_parsed():
    for args in (["--speeds", "-5:5:3"], ["--speeds=-5:5:3"]):
        result = run("eig", *args, "--json")
        assert result.returncode == 0, result.stderr
        assert _strict_loads(result.stdout)["speeds"] == [-5.0, 0.0, 5.0]


def _run_without(module: str, *args: str) -> subprocess.CompletedProcess[str]:
    """The command line with ``module`` made unimportable, as when it is not installed."""
    code = (
        f"import sys; sys.modules[{module!r}] = None\n"
        "from bikerider.cli import main\n"
        f"sys.exit(main({list(args)!r}))\n"
    )
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize(
    ("module", "args", "extra"),
    [
        ("matplotlib", ["eig", "--speeds", "1:2:2", "--plot", "{tmp}/eig.png"], "plot"),
        ("matplotlib", ["report", "--out", "{tmp}/report"], "plot"),
        ("matplotlib", ["report", "--out", "{tmp}/report", "--json"], "plot"),
        ("yaml", ["eig", "--parameters", "{tmp}/bike.yaml"], "yaml"),
    ],
)
def test_missing_optional_dependency_is_one_line_naming_the_extra(tmp_path, module, args, extra):
    (tmp_path / "bike.yaml").write_text(
        "".join(f"{k}: {v}\n" for k, v in WhippleParameters.benchmark().as_dict().items())
    )
    result = _run_without(module, *(a.format(tmp=tmp_path) for a in args))
    _one_line_error(result, f"pip install 'bikerider[{extra}]'")
    assert result.stdout == ""
    assert not (tmp_path / "eig.png").exists()


def test_missing_extra_message_for_every_optional_import():
    from bikerider.cli.tools import missing_extra

    for module, extra in [
        ("matplotlib.figure", "plot"),
        ("yaml", "yaml"),
        ("scipy.signal", "interop"),
        ("control", "interop"),
    ]:
        error = missing_extra(module, "--x")
        assert isinstance(error, ImportError)
        assert str(error).endswith(f"pip install 'bikerider[{extra}]'")


def test_ctrl_c_exits_130_with_one_line():
    # A sweep of some seconds, interrupted once the command line has started. Most of
    # it runs in Python between short calls into the core, so the interrupt is seen
    # within a fraction of a second.
    code = (
        "import sys\n"
        "from bikerider.cli import main\n"
        "print('ready', flush=True)\n"
        "sys.exit(main(['controllability', '--speeds', '0.5:10:100000', '--json']))\n"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(0.5)
        proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, stderr
    assert stderr.strip().splitlines() == ["bikerider: interrupted"]


def test_interrupt_inside_a_command_is_exit_130(capsys):
    from bikerider.cli.tools import EXIT_INTERRUPTED
    from bikerider.cli.tools import run as run_command

    def interrupted(args):
        raise KeyboardInterrupt

    assert run_command(interrupted, argparse.Namespace(command="eig")) == EXIT_INTERRUPTED
    assert capsys.readouterr().err == "bikerider: interrupted\n"


def test_report_with_extreme_tyres_says_not_computable(tmp_path):
    pytest.importorskip("matplotlib")
    tyres = tmp_path / "tyres.json"
    tyres.write_text(json.dumps(EXTREME_TYRES))
    out = tmp_path / "report"
    result = run("report", "--model", "detailed", "--parameters", str(tyres), "--out", str(out))
    assert result.returncode == 0, result.stderr
    text = (out / "report.md").read_text()
    assert "not computable" in text
    for bad in ("inf", "nan", "NaN"):
        assert not re.search(rf"\b{bad}\b", text), bad


def test_plot_to_a_pipe_without_reader_fails_instead_of_hanging(tmp_path):
    pytest.importorskip("matplotlib")
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    _one_line_error(run("eig", "--speeds", "1:2:2", "--plot", str(fifo)), f"cannot write '{fifo}'")
