"""The Monte Carlo command and study files hardened (issue 17): each reproducer
of the issue as a test.

Commands that could hang or abort run in their own interpreter, with a timeout
(a hang fails the test) and, where memory is at stake, a 1 GB address-space
limit (an abort fails the test instead of killing pytest). Ctrl-C is sent to a
child whose SIGINT disposition is reset to the default before it starts: a
background job of a non-interactive shell inherits SIGINT ignored, and Python
then never raises KeyboardInterrupt.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from bikerider import WhippleModel, analysis, montecarlo, paths
from bikerider.cli import build_parser, main
from bikerider.rider import Rider
from bikerider.simulate import simulate

#: A fast study: short curve entry, 10 ms steps of the exact integrator.
FAST = """\
manoeuvre: {kind: curve_entry, straight: 4.0, clothoid: 4.0, arc_time: 1.0}
rider:
  perception_delay: {uniform: [0.05, 0.3]}
simulation: {dt: 0.01, integrator: exact}
"""
FAST_STUDY = {
    "manoeuvre": {"kind": "curve_entry", "straight": 4.0, "clothoid": 4.0, "arc_time": 1.0},
    "rider": {"perception_delay": {"uniform": [0.05, 0.3]}},
    "simulation": {"dt": 0.01, "integrator": "exact"},
}
#: Generous bound after which a command counts as hung [s].
HANG = 120.0
#: Address-space limit of commands that could exhaust memory [bytes].
MEMORY_LIMIT = 1 << 30


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _limited(memory: bool = False, fsize: int | None = None) -> object:
    def setup() -> None:
        import resource

        _default_sigint()
        if memory:
            resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
        if fsize is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))

    return setup


def cli(
    *args: str, cwd: Path | None = None, memory: bool = False, fsize: int | None = None
) -> subprocess.CompletedProcess[str]:
    """``bikerider ARGS`` in a fresh interpreter; fails on a hang or a signal."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    result = subprocess.run(
        [sys.executable, "-m", "bikerider", *args],
        capture_output=True,
        text=True,
        timeout=HANG,
        cwd=cwd,
        env=env,
        preexec_fn=_limited(memory, fsize),  # noqa: PLW1509 - no threads started yet
        check=False,
    )
    assert result.returncode >= 0, f"{args}: killed by signal {-result.returncode}"
    assert "Traceback" not in result.stderr, result.stderr
    return result


def one_error(result: subprocess.CompletedProcess[str], *needles: str) -> str:
    """The one error line of a failed command, which must contain ``needles``."""
    assert result.returncode == 2, (result.returncode, result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("bikerider: error:"), result.stderr
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name != "study.yaml")


@pytest.fixture
def study(tmp_path: Path) -> Path:
    path = tmp_path / "study.yaml"
    path.write_text(FAST)
    return path


# -- Ctrl-C -------------------------------------------------------------------

#: Runs the command line in-process and says on stderr when a chunk of samples
#: is finished, so that the test interrupts a run that has started.
_INTERRUPTIBLE = textwrap.dedent(
    """
    import sys
    from bikerider import montecarlo
    run_chunk = montecarlo._run_chunk
    def chunk(*args):
        out = run_chunk(*args)
        print("chunk done", file=sys.stderr, flush=True)
        return out
    montecarlo._run_chunk = chunk
    from bikerider.cli import main
    sys.exit(main(sys.argv[1:]))
    """
)


def interrupt_after_a_chunk(args: list[str], cwd: Path) -> tuple[int, str, str]:
    """Starts ``bikerider ARGS``, sends SIGINT once a chunk has finished;
    returns (status, stdout, stderr without the chunk lines)."""
    proc = subprocess.Popen(
        [sys.executable, "-c", _INTERRUPTIBLE, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=cwd,
        preexec_fn=_default_sigint,  # noqa: PLW1509 - no threads started yet
    )
    try:
        assert proc.stderr is not None
        line = proc.stderr.readline()
        assert line.strip() == "chunk done", line
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=HANG)
    finally:
        proc.kill()
        proc.wait()
    lines = [x for x in err.splitlines() if x != "chunk done"]
    return proc.returncode, out, "\n".join(lines)


def test_ctrl_c_exits_130_with_one_line_and_writes_nothing(study, tmp_path):
    args = ["montecarlo", "--study", str(study), "--n", "1000000", "--threads", "1"]
    args += ["--out", "t.csv", "--plot", "h.png", "--json"]
    status, out, err = interrupt_after_a_chunk(args, tmp_path)
    assert status == 130, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("bikerider: interrupted: ")
    assert " finished of 1000000 asked; nothing written" in lines[0]
    assert out == ""
    assert leftovers(tmp_path) == []


def test_ctrl_c_with_partial_writes_the_finished_samples_marked_incomplete(study, tmp_path):
    pytest.importorskip("matplotlib")
    args = ["montecarlo", "--study", str(study), "--n", "1000000", "--threads", "1"]
    args += ["--out", "t.csv", "--plot", "h.png", "--json", "--partial"]
    status, out, err = interrupt_after_a_chunk(args, tmp_path)
    assert status == 130, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("bikerider: interrupted: "), err
    summary = json.loads(out)
    assert summary["complete"] is False
    done = summary["finished"]
    assert 0 < done < 1_000_000
    assert summary["incomplete"] == f"{done} finished of 1000000 asked"
    text = (tmp_path / "t.csv").read_text().splitlines()
    assert text[0] == f"# incomplete: {done} finished of 1000000 asked"
    assert text[1].startswith("# metadata: ")
    # The mark, the metadata, the header, one row per finished sample.
    assert len(text) == 3 + done
    assert (tmp_path / "h.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert leftovers(tmp_path) == ["h.png", "t.csv"]


def test_ctrl_c_during_report_leaves_no_half_written_folder(tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    from bikerider import report

    calls = []
    save_figure = report.save_figure

    def interrupted_on_the_third(*args, **kwargs):
        calls.append(args[0])
        if len(calls) == 3:
            raise KeyboardInterrupt
        return save_figure(*args, **kwargs)

    monkeypatch.setattr(report, "save_figure", interrupted_on_the_third)
    out = tmp_path / "report"
    with pytest.raises(KeyboardInterrupt):
        report.write_report(WhippleModel(), out)
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []
    # An existing report folder keeps its old report.
    out.mkdir()
    (out / "report.md").write_text("old")
    calls.clear()
    with pytest.raises(KeyboardInterrupt):
        report.write_report(WhippleModel(), out)
    assert [p.name for p in out.iterdir()] == ["report.md"]
    assert (out / "report.md").read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["report"]


# -- Atomic outputs -----------------------------------------------------------


@pytest.mark.parametrize("name", ["t.csv", "t.npz", "t.parquet"])
def test_a_failed_table_write_leaves_no_partial_file(study, tmp_path, name):
    if name.endswith(".parquet"):
        pytest.importorskip("pandas")
        pytest.importorskip("pyarrow")
    # 20 kB: less than the table of 2000 samples in any of the formats.
    result = cli(
        "montecarlo", "--study", str(study), "--n", "2000", "--out", name, cwd=tmp_path, fsize=20000
    )
    one_error(result, name)
    assert leftovers(tmp_path) == []


def test_the_table_is_whole_when_written(study, tmp_path):
    result = cli("montecarlo", "--study", str(study), "--n", "40", "--out", "t.csv", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    rows = (tmp_path / "t.csv").read_text().splitlines()
    # The metadata line, the header and one row per sample.
    assert len(rows) == 42 and rows[0].startswith("# metadata: ")
    assert rows[1].startswith("index,status,")
    assert leftovers(tmp_path) == ["t.csv"]


@pytest.mark.parametrize(
    ("option", "value", "needle"),
    [
        ("--plot", "DIR", "is a directory"),
        ("--plot", " ", "invalid file name ' '"),
        ("--plot", "", "invalid file name ''"),
        ("--plot", "missing/h.png", "does not exist"),
        ("--out", "DIR", "is a directory"),
        ("--out", " ", "invalid file name"),
        ("--out", "", "invalid file name ''"),
        ("--out", "t.txt", "unknown format '.txt'"),
        ("--out", "t", "unknown format ''"),
        ("--out", "missing/t.csv", "does not exist"),
    ],
)
def test_bad_output_paths_are_refused_before_the_run(study, tmp_path, option, value, needle):
    (tmp_path / "DIR").mkdir()
    result = cli("montecarlo", "--study", str(study), "--n", "4", option, value, cwd=tmp_path)
    one_error(result, needle)
    assert leftovers(tmp_path) == ["DIR"]
    assert list((tmp_path / "DIR").iterdir()) == []


def test_dev_full_is_a_clear_error(study):
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full")
    pytest.importorskip("matplotlib")
    result = cli("montecarlo", "--study", str(study), "--n", "4", "--plot", "/dev/full")
    one_error(result, "/dev/full", "No space left")
    # A table needs its format's suffix, which /dev/full has not.
    result = cli("montecarlo", "--study", str(study), "--n", "4", "--out", "/dev/full")
    one_error(result, "unknown format")


@pytest.mark.parametrize("option", ["--plot", "--out"])
def test_a_fifo_without_reader_is_an_error_not_a_hang(study, tmp_path, option):
    pytest.importorskip("matplotlib")
    fifo = tmp_path / ("pipe.csv" if option == "--out" else "pipe.png")
    os.mkfifo(fifo)
    result = cli("montecarlo", "--study", str(study), "--n", "4", option, str(fifo))
    one_error(result, "pipe")


def test_a_plot_suffix_that_is_no_format_is_png_as_in_every_command(study, tmp_path):
    pytest.importorskip("matplotlib")
    result = cli("montecarlo", "--study", str(study), "--n", "4", "--plot", "h.v2", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "h.v2").read_bytes()[:4] == b"\x89PNG"
    assert leftovers(tmp_path) == ["h.v2"]


# -- Hangs and aborts ---------------------------------------------------------


def test_a_fifo_or_a_device_as_study_is_refused_without_reading(tmp_path):
    fifo = tmp_path / "study.yaml"
    os.mkfifo(fifo)
    one_error(cli("montecarlo", "--study", str(fifo)), "not a regular file")
    link = tmp_path / "zero.yaml"
    link.symlink_to("/dev/zero")
    one_error(cli("montecarlo", "--study", str(link)), "not a regular file")
    one_error(cli("montecarlo", "--study", "/dev/zero"), "unknown format")


def test_a_study_file_beyond_the_size_bound_is_refused(tmp_path):
    big = tmp_path / "big.json"
    big.write_text('{"speed": 4' + " " * (2 << 20) + "}")
    one_error(cli("montecarlo", "--study", str(big)), "bytes")


def _alias_bomb(levels: int = 9) -> str:
    lines = ["a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    for k in range(1, levels):
        refs = ", ".join([f"*a{k - 1}"] * 9)
        lines.append(f"a{k}: &a{k} [{refs}]")
    lines.append(f"speed: {{choice: *a{levels - 1}}}")
    return "\n".join(lines) + "\n"


def test_a_yaml_alias_bomb_is_refused_from_the_command_line(tmp_path):
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text(_alias_bomb())
    one_error(cli("montecarlo", "--study", str(bomb), memory=True), "too large")


def test_a_shared_structure_is_refused_from_the_api():
    code = textwrap.dedent(
        """
        import resource, sys
        resource.setrlimit(resource.RLIMIT_AS, ({limit}, {limit}))
        from bikerider import montecarlo
        nested = [1.0] * 9
        for _ in range(9):
            nested = [nested] * 9
        try:
            montecarlo.run({{"speed": {{"choice": nested}}}}, n=2, progress=False)
        except ValueError as error:
            print("ValueError", error)
        """
    ).format(limit=MEMORY_LIMIT)
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=HANG, check=False
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.startswith("ValueError study = more than 100000 values"), result.stdout


def test_too_many_yaml_aliases_are_refused(tmp_path):
    from bikerider.parameters import MAX_ALIASES

    lines = ["a: &a 0.1"] + [f"k{i}: *a" for i in range(MAX_ALIASES + 1)]
    path = tmp_path / "many.yaml"
    path.write_text("\n".join(lines))
    with pytest.raises(ValueError, match=f"more than {MAX_ALIASES} aliases"):
        montecarlo.load_study(path)


def test_bins_are_capped():
    # Under the memory limit: 10**9 bins allocated 7.45 GiB and the OOM killer
    # would end pytest itself.
    code = textwrap.dedent(
        """
        import resource
        resource.setrlimit(resource.RLIMIT_AS, ({limit}, {limit}))
        import numpy as np
        from bikerider import montecarlo
        study = {study!r}
        result = montecarlo.run(study, n=4, rng=0, progress=False)
        for bins in (10**9, np.linspace(0, 1, 10**6)):
            try:
                result.fell_fraction(by="rider.perception_delay", bins=bins)
            except ValueError as error:
                print("ValueError", error)
        print(result.fell_fraction(by="rider.perception_delay", bins=1000)["by"].size)
        """
    ).format(limit=MEMORY_LIMIT, study=FAST_STUDY)
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=HANG, check=False
    )
    assert result.returncode == 0, result.stderr[-2000:]
    lines = result.stdout.splitlines()
    assert lines[0] == "ValueError bins = 1000000000: must be an integer from 1 to 1000", lines
    assert lines[1].startswith("ValueError bins: 999999 bins, more than 1000"), lines
    assert lines[2] == "1000"


# -- Lenient study files ------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "text", "needle"),
    [
        ("dup.json", '{"speed": 4, "speed": 5}', "duplicate key 'speed'"),
        ("dup.yaml", "speed: 4\nspeed: 5\n", "duplicate key 'speed'"),
        ("group.yaml", "speed: 2_0\n", "'2_0'"),
        ("sexagesimal.yaml", "speed: 1:30\n", "'1:30'"),
        ("octal.yaml", "speed: 020\n", "leading zero"),
        ("hex.toml", "speed = 0x14\n", "'0x14'"),
        ("nested.json", "[" * 100_000 + "]" * 100_000, "nested too deeply"),
        ("latin1.yaml", "speed: 4 # caf\xe9\n", "not UTF-8"),
    ],
)
def test_lenient_study_files_are_refused(tmp_path, name, text, needle):
    path = tmp_path / name
    path.write_bytes(text.encode("latin-1") if "latin1" in name else text.encode())
    with pytest.raises(ValueError, match="study file") as error:
        montecarlo.load_study(path)
    assert needle in str(error.value)
    one_error(cli("montecarlo", "--study", str(path)), needle)


def test_an_exponent_without_a_point_is_a_number_in_yaml(tmp_path):
    path = tmp_path / "study.yaml"
    path.write_text(FAST.replace("dt: 0.01", "dt: 1e-2"))
    assert montecarlo.load_study(path)["simulation"]["dt"] == 0.01


@pytest.mark.parametrize(
    ("study", "needles"),
    [
        ({"simulation": {"duration": 1e9}}, ["nominal sample", "cannot run", "plant steps"]),
        (
            {"rider": {"inputs": ["lean_torque"]}},
            ["nominal sample", "cannot run", "'lean_torque'", "whipple"],
        ),
        (
            {**FAST_STUDY, "simulation": {"dt": 0.01, "integrator": "exact", "duration": 60.0}},
            ["nominal sample", "cannot run", "path length"],
        ),
    ],
)
def test_a_study_whose_nominal_sample_cannot_run_is_refused_up_front(study, needles):
    with pytest.raises(ValueError) as error:
        montecarlo.run(study, n=2, progress=False)
    for needle in needles:
        assert needle in str(error.value), (needle, str(error.value))


def test_a_study_key_must_be_a_string():
    with pytest.raises(ValueError, match="study key = 1: must be a string"):
        montecarlo.run({"rider": {1: 2}}, n=1, progress=False)


# -- Exception types ----------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("lateral_deviation_scale", float("inf")),
        ("neuromuscular_frequency", 1e-9),
        ("torque_scale", 1e308),
    ],
)
def test_rider_properties_the_riccati_equation_cannot_take_are_value_errors(name, value):
    with pytest.raises(ValueError, match=f"^{name} = "):
        Rider(**{name: value})
    with pytest.raises(ValueError, match=f"rider.{name}|{name}"):
        montecarlo.run({**FAST_STUDY, "rider": {name: value}}, n=1, progress=False)


def test_huge_integers_are_value_errors_naming_them():
    with pytest.raises(ValueError, match="record_every = 1000000000000000000000000000000"):
        simulate(record_every=10**30)
    with pytest.raises(ValueError, match="threads = 100000000000000000000: must be an integer"):
        montecarlo.run(FAST_STUDY, n=2, threads=10**20, progress=False)
    result = cli("montecarlo", "--threads", "1" * 27)
    one_error(result, "1" * 27, "from 1 to 1024")


# -- Lenient numbers ----------------------------------------------------------

BAD_NUMBERS = ["１２", "٣", "8_5", " 4 ", "4 ", "0x10", "1e", ""]


def _numeric_options() -> list[tuple[list[str], str]]:
    """(subcommand path, option) of every option of every command whose value
    is a number: those parsed by bikerider.cli.tools' number parsers (marked ``numeric``)
    and the simulate command's own wrappers of them."""
    wrappers = {"_number", "_non_negative", "_positive", "_seed", "parse_speeds"}
    found: list[tuple[list[str], str]] = []

    def walk(parser: argparse.ArgumentParser, prefix: list[str]) -> None:
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    walk(sub, [*prefix, name])
            elif action.option_strings and action.type is not None:
                kind = action.type
                if getattr(kind, "numeric", False) or getattr(kind, "__name__", "") in wrappers:
                    found.append((prefix, action.option_strings[-1]))
            elif action.option_strings and action.nargs != 0 and action.choices is None:
                # An option with a value but no type: must not be a number.
                assert action.dest in {
                    "study",
                    "parameters",
                    "rider_parameters",
                    "input",
                    "output",
                    "out",
                    "scheduler",
                    "help",
                }, (prefix, action.dest)

    walk(build_parser(), [])
    return found


def test_every_numeric_option_is_found():
    options = {(" ".join(p), o) for p, o in _numeric_options()}
    for expected in [
        ("montecarlo", "--n"),
        ("montecarlo", "--seed"),
        ("montecarlo", "--threads"),
        ("tf", "--speed"),
        ("speeds", "--max-speed"),
        ("controllability", "--horizon"),
        ("eig", "--speeds"),
        ("simulate curve-entry", "--speed"),
        ("simulate impulse", "--force"),
    ]:
        assert expected in options, expected


def test_every_numeric_option_refuses_lenient_numbers():
    for prefix, option in _numeric_options():
        for bad in BAD_NUMBERS:
            value = f"{bad}:5:3" if option == "--speeds" else bad
            err = io.StringIO()
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                try:
                    status = main([*prefix, f"{option}={value}"])
                except SystemExit as exit_:
                    status = exit_.code
            assert status == 2, (prefix, option, bad)
            line = err.getvalue().strip()
            assert line.startswith(f"bikerider: error: argument {option}"), (prefix, option, line)


def test_the_api_refuses_strings_for_numbers():
    with pytest.raises(TypeError, match="speeds = '5'"):
        WhippleModel().eigenvalues("5")
    with pytest.raises(TypeError, match="dt = '0.001'"):
        simulate(dt="0.001")
    with pytest.raises(TypeError, match="histories = 0.5: must be an integer"):
        montecarlo.run(FAST_STUDY, n=2, histories=[0.5], progress=False)
    with pytest.raises(ValueError, match="histories: more than 1000 samples"):
        montecarlo.run(FAST_STUDY, n=10**6, histories=range(10**12), progress=False)
    with pytest.raises(TypeError, match="speed"):
        analysis.bode(WhippleModel(), "steer_torque", "roll", "4")


@pytest.mark.parametrize("omega", [[-1.0], [], [0.0], [float("nan")], [[1.0, 2.0]]])
def test_bode_frequencies_must_be_positive_and_given(omega):
    with pytest.raises(ValueError, match="omega = .*positive, finite frequencies"):
        analysis.bode(WhippleModel(), "steer_torque", "roll", 4.0, omega=omega)


@pytest.mark.parametrize(
    ("k", "n"), [(5, 3), (-1, 3), (1.5, 3), (1, float("inf")), (np.array([1, 4]), np.array([2, 3]))]
)
def test_wilson_interval_refuses_impossible_counts(k, n):
    with pytest.raises(ValueError, match="successes"):
        montecarlo.wilson_interval(k, n)


def test_an_impulse_after_the_end_of_the_run_is_refused():
    with pytest.raises(ValueError, match="manoeuvre.start = 5 s: must be before the end"):
        paths.straight_with_impulse(duration=2.0, impulse=paths.LateralImpulse(start=5.0))
    manoeuvre = paths.straight_with_impulse(duration=10.0, impulse=paths.LateralImpulse(start=5.0))
    with pytest.raises(ValueError, match="disturbance start = 5 s: is not before the end"):
        simulate(path=manoeuvre, duration=4.0)


def test_a_signed_uncertainty_is_refused_in_a_parameter_file(tmp_path):
    from bikerider import WhippleParameters

    text = Path(__file__).with_name("data").joinpath("BenchmarkBenchmark.txt")
    if not text.exists():
        pytest.skip("no BicycleParameters benchmark file")
    lines = text.read_text().splitlines()
    changed = [
        "mB = 85+/--1" if line.replace(" ", "").startswith("mB=") else line for line in lines
    ]
    path = tmp_path / "BikeBenchmark.txt"
    path.write_text("\n".join(changed))
    with pytest.raises(ValueError, match=r"'85\+/--1' is not a number"):
        WhippleParameters.from_file(path)


def test_a_slow_run_from_the_command_line_needs_no_record_every():
    result = cli("simulate", "curve-entry", "--speed", "0.01", "--json")
    assert "record_every" not in result.stderr
    assert result.returncode == 0, result.stderr
    json.loads(result.stdout)


def test_no_leftover_temporary_files_after_any_of_these(tmp_path):
    # A sanity check of the helpers above: leftovers() sees hidden files.
    (tmp_path / ".x.part").write_text("")
    assert leftovers(tmp_path) == [".x.part"]
    shutil.rmtree(tmp_path)
