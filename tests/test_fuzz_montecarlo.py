"""Hostile input for Monte Carlo study files and the ``montecarlo`` command.

Two fuzzers at a fixed, seeded budget (``BIKERIDER_FUZZ_SCALE=10`` multiplies it):

- study files (YAML, JSON, TOML) built from a valid study with hostile values
  and structures spliced in (YAML 1.1 numbers, digit groups, hex, non-ASCII
  digits, duplicate keys, alias bombs, deep nesting, huge lists, tags, bytes
  that are no UTF-8), read in this process by ``montecarlo.load_study``: each
  is a study or a ValueError whose message is one line naming the file;
- the ``montecarlo`` command in its own interpreter, with such study files and
  hostile paths (a FIFO, a folder, a device, a missing folder, a blank name) as
  ``--study``, ``--out`` and ``--plot`` and hostile numbers as options: it must
  end within the timeout (no hang), by exiting rather than by a signal (no
  abort), with no traceback, with status 0 and its outputs whole, or status 2,
  one line on stderr and no output file left behind (nothing partial).
"""

from __future__ import annotations

import json
import os
import select
import stat
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from bikerider import montecarlo

SCALE = float(os.environ.get("BIKERIDER_FUZZ_SCALE", "1"))
#: A command that runs longer than this [s] counts as hung.
HANG = 90.0
#: Address-space limit of each command [bytes]: an allocation beyond it aborts.
MEMORY_LIMIT = 1 << 30

#: Values for a number's place: good ones and the hostile forms readers got wrong.
NUMBERS = [
    "4",
    "3.5",
    "0.01",
    "1e-2",
    "2_0",
    "1:30",
    "020",
    "0x14",
    "0o17",
    "0b101",
    "１２",
    "٣",
    "1e400",
    "-1e400",
    ".inf",
    "-.inf",
    ".nan",
    "nan",
    "inf",
    "-4",
    "0",
    "1e-320",
    "~",
    "null",
    "true",
    "'4'",
    '"4"',
    "[]",
    "{}",
    "[4, 5]",
    "{uniform: [1, 5]}",
    "{uniform: [5, 1]}",
    "{normal: [4, -1]}",
    "{choice: []}",
    "{lognormal: [0, 1e308]}",
    "{truncated_normal: [4, 1, 9, 10]}",
    "!!python/object/apply:os.system ['true']",
    "!!binary aGVsbG8=",
    "&x 4",
    "*x",
    "9" * 400,
]
KEYS = ["speed", "plant", "n", "bicycle", "rider", "simulation", "manoeuvre", "bogus", "", "1"]


def _yaml_study(speed: str, delay: str, dt: str, extra: list[str]) -> str:
    lines = [
        "manoeuvre: {kind: curve_entry, straight: 4.0, clothoid: 4.0, arc_time: 1.0}",
        f"speed: {speed}",
        "rider:",
        f"  perception_delay: {delay}",
        f"simulation: {{dt: {dt}, integrator: exact}}",
        *extra,
    ]
    return "\n".join(lines) + "\n"


def _json_value(token: str) -> str:
    """A YAML-ish token as JSON text where it can be one (else as written)."""
    table = {"~": "null", ".inf": "Infinity", "-.inf": "-Infinity", ".nan": "NaN", "'4'": '"4"'}
    if token.startswith("{") and ":" in token and '"' not in token:
        head, _, rest = token[1:].partition(":")
        return f'{{"{head.strip()}": {rest.strip()[:-1]}}}'
    return table.get(token, token)


def _json_study(speed: str, delay: str, dt: str, extra: list[str]) -> str:
    parts = [
        '"manoeuvre": {"kind": "curve_entry", "straight": 4.0, "clothoid": 4.0, "arc_time": 1.0}',
        f'"speed": {_json_value(speed)}',
        f'"rider": {{"perception_delay": {_json_value(delay)}}}',
        f'"simulation": {{"dt": {_json_value(dt)}, "integrator": "exact"}}',
        *extra,
    ]
    return "{" + ", ".join(parts) + "}"


def _toml_study(speed: str, delay: str, dt: str, extra: list[str]) -> str:
    def value(token: str) -> str:
        if token.startswith("{") and ":" in token:
            return token.replace(":", " =", 1)
        return {"~": '""', ".inf": "inf", ".nan": "nan", "'4'": '"4"'}.get(token, token)

    lines = [
        f"speed = {value(speed)}",
        *extra,
        "[manoeuvre]",
        'kind = "curve_entry"',
        "straight = 4.0",
        "clothoid = 4.0",
        "arc_time = 1.0",
        "[rider]",
        f"perception_delay = {value(delay)}",
        "[simulation]",
        f"dt = {value(dt)}",
        'integrator = "exact"',
    ]
    return "\n".join(lines) + "\n"


def _alias_bomb(levels: int, width: int) -> list[str]:
    refs = lambda k: ", ".join([f"*b{k}"] * width)  # noqa: E731
    lines = [f"b0: &b0 [{', '.join(['1'] * width)}]"]
    lines += [f"b{k}: &b{k} [{refs(k - 1)}]" for k in range(1, levels)]
    return lines


@st.composite
def study_texts(draw: st.DrawFn) -> tuple[str, bytes]:
    """(suffix, bytes) of a study file, mostly near a valid one."""
    fmt = draw(st.sampled_from([".yaml", ".json", ".toml"]))
    speed, delay, dt = (draw(st.sampled_from(NUMBERS)) for _ in range(3))
    if draw(st.booleans()):
        speed, delay, dt = "4", "{uniform: [0.05, 0.3]}", "0.01"
        # One hostile value at a time too.
        slot = draw(st.integers(0, 2))
        token = draw(st.sampled_from(NUMBERS))
        speed, delay, dt = [token if i == slot else v for i, v in enumerate((speed, delay, dt))]
    extra: list[str] = []
    kind = draw(
        st.sampled_from(["none", "duplicate", "unknown", "bomb", "deep", "long", "bytes", "empty"])
    )
    if kind == "duplicate":
        key = draw(st.sampled_from(KEYS[:3]))
        extra = {
            ".yaml": [f"{key}: 4"],
            ".json": [f'"{key}": 4'],
            ".toml": [f"{key} = 4"],
        }[fmt]
    elif kind == "unknown":
        key = draw(st.sampled_from(KEYS))
        extra = {".yaml": [f"{key!r}: 1"], ".json": [f'"{key}x": 1'], ".toml": [f'"{key}x" = 1']}[
            fmt
        ]
    elif kind == "bomb" and fmt == ".yaml":
        levels, width = draw(st.integers(2, 10)), draw(st.integers(2, 12))
        extra = [*_alias_bomb(levels, width), f"n: {{choice: *b{levels - 1}}}"]
    elif kind == "deep":
        depth = draw(st.sampled_from([20, 1000, 5000]))
        nested = "[" * depth + "]" * depth
        extra = {".yaml": [f"bogus: {nested}"], ".json": [f'"bogus": {nested}'], ".toml": []}[fmt]
        if fmt == ".toml":
            extra = [f"bogus = {nested}"]
    elif kind == "long":
        count = draw(st.sampled_from([1000, 20_000]))
        items = ", ".join(["4"] * count)
        extra = {
            ".yaml": [f"bogus: [{items}]"],
            ".json": [f'"bogus": [{items}]'],
            ".toml": [f"bogus = [{items}]"],
        }[fmt]
    build = {".yaml": _yaml_study, ".json": _json_study, ".toml": _toml_study}[fmt]
    text = build(speed, delay, dt, extra).encode("utf-8")
    if kind == "bytes":
        junk = draw(st.binary(min_size=1, max_size=64))
        at = draw(st.integers(0, len(text)))
        text = text[:at] + junk + text[at:]
    elif kind == "empty":
        text = draw(st.sampled_from([b"", b"\xef\xbb\xbf", b"\n", b"[]", b"4", b"null"]))
    return fmt, text


#: Reads study files named on stdin, one a line, under the memory limit; prints
#: one JSON line per file: {"kind": "study" | "error", "type", "message"}.
_READER = f"""
import json, resource, sys
resource.setrlimit(resource.RLIMIT_AS, ({MEMORY_LIMIT}, {MEMORY_LIMIT}))
from bikerider import montecarlo
for line in sys.stdin:
    try:
        study = montecarlo.load_study(line.rstrip("\\n"))
        out = {{"kind": "study", "type": type(study).__name__}}
    except Exception as error:
        out = {{"kind": "error", "type": type(error).__name__, "message": str(error)}}
    print(json.dumps(out), flush=True)
"""


class _Reader:
    """One interpreter that reads the study files for all examples (starting
    one per example would cost a second each): an abort or a hang there fails
    the example that caused it instead of killing pytest."""

    process: subprocess.Popen[str] | None = None

    @classmethod
    def read(cls, path: Path) -> dict[str, str]:
        if cls.process is None or cls.process.poll() is not None:
            cls.process = subprocess.Popen(
                [sys.executable, "-c", _READER],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
                env=dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1"),
            )
        proc = cls.process
        assert proc.stdin is not None and proc.stdout is not None
        proc.stdin.write(f"{path}\n")
        proc.stdin.flush()
        ready, _, _ = select.select([proc.stdout], [], [], HANG)
        if not ready:
            proc.kill()
            proc.wait()
            cls.process = None
            raise AssertionError(f"{path}: no answer within {HANG} s (a hang)")
        line = proc.stdout.readline()
        if not line:
            status = proc.wait()
            cls.process = None
            stderr = proc.stderr.read() if proc.stderr else ""
            raise AssertionError(f"{path}: the reader died with status {status}: {stderr[-2000:]}")
        return dict(json.loads(line))


@settings(
    max_examples=int(300 * SCALE),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    derandomize=True,
)
@given(study=study_texts())
def test_any_study_file_is_a_study_or_one_clear_error(study: tuple[str, bytes]) -> None:
    suffix, data = study
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"study{suffix}"
        path.write_bytes(data)
        out = _Reader.read(path)
    if out["kind"] == "error":
        message = out["message"]
        assert out["type"] == "ValueError", out
        assert "\n" not in message, message
        assert str(path) in message, message
        assert len(message) < 2000, message
        event("refused")
        return
    assert out["type"] == "dict", out
    event("read")


# -- The command --------------------------------------------------------------

OPTION_NUMBERS = ["1", "3", "0", "-1", "8_5", "１２", "٣", " 4 ", "4.0", "1e3", "9" * 27, ""]
PATH_KINDS = ["csv", "npz", "parquet", "png", "dir", "blank", "txt", "fifo", "missing", "full"]


def _path(kind: str, folder: Path, option: str) -> str:
    if kind == "dir":
        (folder / "d").mkdir(exist_ok=True)
        return str(folder / "d")
    if kind == "blank":
        return " "
    if kind == "fifo":
        fifo = folder / f"fifo{'.csv' if option == '--out' else '.png'}"
        if not fifo.exists():
            os.mkfifo(fifo)
        return str(fifo)
    if kind == "missing":
        return str(folder / "no" / "t.csv")
    if kind == "full":
        return "/dev/full"
    return str(folder / f"out{option.strip('-')}.{kind}")


def _preexec() -> None:
    import resource
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


VALID_STUDY = _yaml_study("4", "{uniform: [0.05, 0.3]}", "0.01", []).encode()
SLOTS = [None, "--n", "--seed", "--threads", "--plant", "--out", "--plot", "--study"]


@st.composite
def command_lines(draw: st.DrawFn) -> tuple[list[tuple[str, object]], tuple[str, bytes]]:
    """Options as (option, value or a path kind), and a study file: a valid
    command with at most one hostile part (so that both outcomes are tried)."""
    hostile = draw(st.sampled_from(SLOTS))

    def pick(slot: str, good: list[str], bad: list[str]) -> str:
        return draw(st.sampled_from(bad if hostile == slot else good))

    options: list[tuple[str, object]] = [("--n", pick("--n", ["2", "3"], OPTION_NUMBERS))]
    for option in ("--seed", "--threads"):
        if hostile == option or draw(st.booleans()):
            options.append((option, pick(option, ["1", "2"], OPTION_NUMBERS)))
    if hostile == "--plant" or draw(st.booleans()):
        options.append(("--plant", pick("--plant", ["whipple", "extended"], ["bogus", ""])))
    for option, good in (("--out", ["csv", "npz", "parquet"]), ("--plot", ["png"])):
        if hostile == option or draw(st.booleans()):
            options.append((option, ("path", pick(option, good, PATH_KINDS))))
    study_kind = pick("--study", ["file"], ["file", "fifo", "dir", "zero", "missing"])
    options.append(("--study", ("study", study_kind)))
    if draw(st.booleans()):
        options.append(("--json", None))
    study = draw(study_texts()) if hostile == "--study" else (".yaml", VALID_STUDY)
    return options, study


@settings(
    max_examples=int(16 * SCALE),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    derandomize=True,
)
@given(case=command_lines())
def test_the_montecarlo_command_never_hangs_aborts_or_leaves_partial_output(case) -> None:
    options, (suffix, data) = case
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        argv: list[str] = ["montecarlo"]
        outputs: list[Path] = []
        for option, value in options:
            if value is None:
                argv.append(option)
            elif isinstance(value, tuple) and value[0] == "path":
                path = _path(str(value[1]), folder, option)
                if value[1] in ("csv", "npz", "parquet", "png", "txt"):
                    outputs.append(Path(path))
                argv += [option, path]
            elif isinstance(value, tuple) and value[0] == "study":
                study = {
                    "file": folder / f"study{suffix}",
                    "fifo": folder / "s.yaml",
                    "dir": folder / "sd.yaml",
                    "zero": folder / "z.yaml",
                    "missing": folder / "none.yaml",
                }[str(value[1])]
                if value[1] == "file":
                    study.write_bytes(data)
                elif value[1] == "fifo":
                    os.mkfifo(study)
                elif value[1] == "dir":
                    study.mkdir()
                elif value[1] == "zero":
                    study.symlink_to("/dev/zero")
                argv += [option, str(study)]
            else:
                argv.append(f"{option}={value}")
        before = set(os.listdir(folder))
        result = subprocess.run(
            [sys.executable, "-m", "bikerider", *argv],
            capture_output=True,
            text=True,
            timeout=HANG,
            preexec_fn=_preexec,  # noqa: PLW1509 - no threads started yet
            env=dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1"),
            check=False,
        )
        assert result.returncode >= 0, (argv, f"killed by signal {-result.returncode}")
        assert "Traceback" not in result.stderr, (argv, result.stderr)
        assert result.returncode in (0, 2), (argv, result.returncode, result.stderr)
        after = set(os.listdir(folder))
        leftovers = [n for n in after - before if n.endswith(".part")]
        assert leftovers == [], (argv, leftovers)
        if result.returncode == 2:
            lines = result.stderr.strip().splitlines()
            assert len(lines) == 1 and lines[0].startswith("bikerider: error:"), (argv, lines)
            for path in outputs:
                assert not path.exists(), (argv, path)
            event("error")
            return
        for path in outputs:
            info = path.stat()
            assert stat.S_ISREG(info.st_mode) and info.st_size > 0, (argv, path)
        event("ok")


@pytest.mark.parametrize("suffix", [".yaml", ".json", ".toml"])
def test_the_generators_make_valid_studies_too(suffix: str) -> None:
    # The fuzzers would prove little if every file they wrote were refused.
    build = {".yaml": _yaml_study, ".json": _json_study, ".toml": _toml_study}[suffix]
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"study{suffix}"
        path.write_text(build("4", "{uniform: [0.05, 0.3]}", "0.01", []))
        study = montecarlo.load_study(path)
    assert study["rider"]["perception_delay"] == {"uniform": [0.05, 0.3]}
