"""Plumbing shared by every ``bikerider`` subcommand (:mod:`bikerider.cli`).

One place for the command line's contract:

- :func:`dump_json` prints strict JSON (RFC 8259): non-finite numbers become
  ``null``, NumPy scalars and arrays become numbers and lists;
- :func:`save_figure` draws on a fresh :class:`matplotlib.figure.Figure` (no
  pyplot, the user's backend is never touched) and writes it with
  :func:`write_bytes`, which never leaves a partial file;
- :func:`missing_extra` turns a missing optional dependency into one line naming
  the extra that brings it;
- :func:`real_type` and :func:`integer_type` are the one parser of every
  numeric option: ASCII decimal digits only (no ``8_5``, ``１２``, ``٣`` or
  ``' 4 '``, all of which Python's ``float``/``int`` read), finite, in range;
- :func:`output_path` checks an output file's path before any work is done;
- :func:`run` executes a subcommand and maps every expected failure to one line
  on stderr: exit status 2 for bad input or a failed write, 130 for Ctrl-C
  (:class:`Interrupted` adds what was kept).
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import json
import math
import os
import re
import stat
import sys
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = [
    "EXIT_ERROR",
    "EXIT_INTERRUPTED",
    "EXTRAS",
    "CommandError",
    "Interrupted",
    "MissingExtra",
    "WriteError",
    "dump_json",
    "integer_type",
    "missing_extra",
    "output_path",
    "parse_integer",
    "parse_real",
    "plot_path",
    "real_type",
    "require",
    "run",
    "save_figure",
    "strict_json",
    "write_bytes",
]

#: Exit status for bad input, a missing optional dependency or a failed write.
EXIT_ERROR = 2
#: Exit status after Ctrl-C (128 + SIGINT), as shells report it.
EXIT_INTERRUPTED = 130

#: The extra of ``bikerider`` that installs each optional import.
EXTRAS: dict[str, str] = {
    "matplotlib": "plot",
    "yaml": "yaml",
    "scipy": "interop",
    "control": "interop",
}

#: Distribution name of each optional import, for messages.
_DISTRIBUTIONS: dict[str, str] = {
    "matplotlib": "matplotlib",
    "yaml": "PyYAML",
    "scipy": "SciPy",
    "control": "python-control",
}


class CommandError(Exception):
    """A failure the command line reports as one line and exit status 2."""


class MissingExtra(CommandError, ImportError):
    """An optional dependency is not installed; the message names the extra of
    ``bikerider`` that installs it. An ImportError for library callers."""


class Interrupted(Exception):
    """Ctrl-C ended a command after it kept part of its work; the message says
    what (e.g. ``13000 of 200000 samples finished; partial table written``).
    Exit status 130 like any Ctrl-C."""


class WriteError(OSError):
    """A file could not be written completely; the message names the path."""


def missing_extra(module: str, needed_by: str) -> MissingExtra:
    """The one-line error for a missing optional import ``module`` (top-level
    name, e.g. ``matplotlib``) that ``needed_by`` (e.g. ``--plot``) needs."""
    top = module.split(".")[0]
    extra = EXTRAS.get(top)
    dist = _DISTRIBUTIONS.get(top, top)
    if extra is None:
        return MissingExtra(f"{needed_by} needs the Python package '{top}', which is not installed")
    return MissingExtra(f"{needed_by} needs {dist}: pip install 'bikerider[{extra}]'")


def require(module: str, needed_by: str) -> Any:
    """Imports ``module``, or raises :func:`missing_extra`'s error."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as error:
        raise missing_extra(error.name or module, needed_by) from None


def strict_json(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None and NumPy types by
    Python ones, so that ``json.dumps(..., allow_nan=False)`` accepts it. Complex
    numbers become ``[real, imag]``."""
    if isinstance(value, bool | type(None) | str):
        return value
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        number = float(value)
        return number if math.isfinite(number) else None
    if isinstance(value, complex | np.complexfloating):
        return [strict_json(value.real), strict_json(value.imag)]
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.ndarray):
        return strict_json(value.tolist())
    if isinstance(value, Mapping):
        return {str(k): strict_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [strict_json(v) for v in value]
    raise TypeError(f"cannot write {type(value).__name__} as JSON")


def dump_json(value: Any, file: IO[str] | None = None) -> None:
    """Prints ``value`` as one line of strict JSON (non-finite numbers as null)."""
    text = json.dumps(strict_json(value), allow_nan=False)
    print(text, file=sys.stdout if file is None else file)


# A number as the command line takes it: ASCII digits, an optional sign, point
# and exponent; inf and nan are read so that the message can say "finite".
_REAL = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?", re.ASCII)
_SPECIAL = re.compile(r"[+-]?(?:inf|infinity|nan)", re.ASCII | re.IGNORECASE)
_INTEGER = re.compile(r"[+-]?[0-9]+", re.ASCII)
#: Longest text of a number the command line reads (a float has 17 digits).
_MAX_DIGITS = 40


def _quoted(text: str) -> str:
    return repr(text[:80] + ("..." if len(text) > 80 else ""))


def parse_real(text: str) -> float:
    """A finite real number written in ASCII decimal digits (``4``, ``-0.5``,
    ``1e-3``); argparse.ArgumentTypeError naming the text otherwise."""
    if len(text) <= _MAX_DIGITS and _SPECIAL.fullmatch(text):
        raise argparse.ArgumentTypeError(f"{_quoted(text)} must be a finite number")
    if len(text) > _MAX_DIGITS or not _REAL.fullmatch(text):
        raise argparse.ArgumentTypeError(
            f"invalid number {_quoted(text)}: write it in ASCII decimal digits, e.g. 4, 0.5, 1e-3"
        )
    value = float(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{_quoted(text)} is beyond the float range")
    return value


def parse_integer(text: str) -> int:
    """A whole number written in ASCII decimal digits (``12``, ``-3``)."""
    if len(text) > _MAX_DIGITS or not _INTEGER.fullmatch(text):
        raise argparse.ArgumentTypeError(
            f"invalid integer {_quoted(text)}: write it in ASCII decimal digits, e.g. 12"
        )
    return int(text)


#: Most speeds one sweep may ask for.
MAX_SPEEDS = 1_000_000


def parse_speeds(text: str) -> np.ndarray:
    """``START:STOP:N`` → N evenly spaced speeds from START to STOP [m/s]."""
    parts = text.split(":")
    bad = f"invalid speeds '{text[:80]}': expected START:STOP:N, e.g. 0:10:11"
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(bad)
    try:
        start, stop = parse_real(parts[0]), parse_real(parts[1])
        count = parse_integer(parts[2])
    except argparse.ArgumentTypeError as error:
        if "finite" in str(error):
            raise argparse.ArgumentTypeError(
                f"invalid speeds '{text[:80]}': START and STOP must be finite"
            ) from None
        raise argparse.ArgumentTypeError(bad) from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise argparse.ArgumentTypeError(f"invalid speeds '{text}': START and STOP must be finite")
    if not 1 <= count <= MAX_SPEEDS:
        raise argparse.ArgumentTypeError(
            f"invalid speeds '{text}': N must be an integer from 1 to {MAX_SPEEDS}"
        )
    return np.linspace(start, stop, count)


def real_type(
    low: float | None = None, *, strict: bool = False, high: float | None = None
) -> Callable[[str], float]:
    """argparse type of a numeric option: :func:`parse_real`, at least ``low``
    (above it with ``strict``) and at most ``high``."""

    def parse(text: str) -> float:
        value = parse_real(text)
        if low is not None and (value <= low if strict else value < low):
            bound = (
                "positive"
                if strict and low == 0
                else (
                    "non-negative" if low == 0 else f"{'above' if strict else 'at least'} {low:g}"
                )
            )
            raise argparse.ArgumentTypeError(f"{_quoted(text)} must be {bound}")
        if high is not None and value > high:
            raise argparse.ArgumentTypeError(f"{_quoted(text)} must be at most {high:g}")
        return value

    parse.__name__ = "number"
    parse.numeric = True  # type: ignore[attr-defined]
    return parse


def integer_type(low: int, high: int, what: str = "integer") -> Callable[[str], int]:
    """argparse type of an integer option from ``low`` to ``high``."""

    def parse(text: str) -> int:
        value = parse_integer(text)
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(
                f"{what} {_quoted(text)} must be an integer from {low} to {high}"
            )
        return value

    parse.__name__ = what
    parse.numeric = True  # type: ignore[attr-defined]
    return parse


def output_path(suffixes: tuple[str, ...] | None = None) -> Callable[[str], str]:
    """argparse type of an output file (``--out FILE``): a non-blank path that is
    no directory, in an existing folder, with one of ``suffixes`` (any suffix
    with None), checked before the command does any work."""

    def parse(text: str) -> str:
        if not text.strip():
            raise argparse.ArgumentTypeError(f"invalid file name {_quoted(text)}: give a path")
        path = Path(text)
        if text.endswith(("/", os.sep)) or path.is_dir():
            raise argparse.ArgumentTypeError(f"{_quoted(text)} is a directory, not a file")
        if suffixes is not None and path.suffix.lower() not in suffixes:
            raise argparse.ArgumentTypeError(
                f"{_quoted(text)}: unknown format {_quoted(path.suffix)} "
                f"(use {', '.join(suffixes)})"
            )
        folder = path.parent
        if not folder.is_dir():
            raise argparse.ArgumentTypeError(f"{_quoted(text)}: folder '{folder}' does not exist")
        return text

    parse.__name__ = "file name"
    return parse


def plot_path(text: str) -> str:
    """argparse type of ``--plot FILE``: a non-blank path that is no directory,
    in an existing folder (the format follows the suffix, PNG without one)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(
            f"invalid file name {_quoted(text)}: give the path of the figure"
        )
    return output_path()(text)


def _describe(path: Path) -> str:
    return f"'{path}'"


def write_bytes(path: str | Path, data: bytes) -> None:
    """Writes ``data`` to ``path`` so that a failure never leaves a partial file.

    A regular (or new) file is written to a temporary file in the same folder,
    flushed, synced and renamed over the target; a special file such as a
    device or a pipe is written in place and flushed. Any failure raises
    :class:`WriteError` naming the path and the reason.
    """
    target = Path(path)
    try:
        mode = target.stat().st_mode
    except FileNotFoundError:
        mode = None
    except OSError as error:
        raise WriteError(f"cannot write {_describe(target)}: {error.strerror}") from None
    if mode is not None and stat.S_ISDIR(mode):
        raise WriteError(f"cannot write {_describe(target)}: it is a directory")
    if mode is not None and not stat.S_ISREG(mode):
        # Never rename over a device or a pipe; write through it and check. A pipe
        # without a reader would block the open for ever: open without blocking
        # (ENXIO then), and block again for the writes.
        try:
            fd = os.open(target, os.O_WRONLY | os.O_NONBLOCK)
            os.set_blocking(fd, True)
            with os.fdopen(fd, "wb") as stream:
                stream.write(data)
                stream.flush()
        except OSError as error:
            reason = error.strerror
            if error.errno == errno.ENXIO and stat.S_ISFIFO(mode):
                reason = "it is a pipe that nobody reads"
            raise WriteError(f"cannot write {_describe(target)}: {reason}") from None
        return
    folder = target.parent
    try:
        handle, temporary = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=folder)
    except OSError as error:
        raise WriteError(f"cannot write {_describe(target)}: {error.strerror}") from None
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
            stream.flush()
            os.fsync(stream.fileno())
        if os.path.getsize(temporary) != len(data):
            raise OSError(0, "the file on disk is shorter than the data written")
        if mode is not None:
            os.chmod(temporary, stat.S_IMODE(mode))
        else:
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(temporary, 0o666 & ~umask)
        os.replace(temporary, target)
    except OSError as error:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise WriteError(f"cannot write {_describe(target)}: {error.strerror}") from None
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise


def save_figure(
    path: str | Path,
    draw: Callable[[Figure], Any],
    figsize: tuple[float, float] = (8.0, 5.0),
    dpi: float = 130,
    needed_by: str = "--plot",
) -> None:
    """Draws on a new figure (``draw`` receives it) and writes it to ``path``,
    in the format its suffix names (PNG without one), without pyplot."""
    import io

    figure_module = require("matplotlib.figure", needed_by)
    require("matplotlib.backends.backend_agg", needed_by)
    fig = figure_module.Figure(figsize=figsize)
    target = Path(path)
    suffix = target.suffix.lower().lstrip(".")
    supported = fig.canvas.get_supported_filetypes()
    # A suffix that is no figure format (``run.v2``, ``/dev/full``) means PNG.
    kind = suffix if suffix in supported else "png"
    draw(fig)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format=kind, dpi=dpi)
    write_bytes(target, buffer.getvalue())


def run(command: Callable[[argparse.Namespace], None], args: argparse.Namespace) -> int:
    """Runs one subcommand; returns its exit status after printing any failure
    as one line on stderr (``bikerider: error: ...``)."""
    try:
        command(args)
    except KeyboardInterrupt:
        print("bikerider: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Interrupted as kept:
        print(f"bikerider: interrupted: {_one_line(kept)}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # The reader went away (``bikerider eig | head``): nothing to report;
        # point stdout at /dev/null so that the interpreter's final flush is quiet.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1
    except CommandError as error:
        print(f"bikerider: error: {error}", file=sys.stderr)
        return EXIT_ERROR
    except ImportError as error:
        # An optional dependency imported deep in the library.
        name = error.name or ""
        if name.split(".")[0] in EXTRAS:
            print(f"bikerider: error: {missing_extra(name, args.command)}", file=sys.stderr)
        else:
            print(f"bikerider: error: {error}", file=sys.stderr)
        return EXIT_ERROR
    except (ValueError, TypeError, ArithmeticError, OSError, MemoryError) as error:
        print(f"bikerider: error: {_one_line(error)}", file=sys.stderr)
        return EXIT_ERROR
    return 0


def _one_line(error: BaseException) -> str:
    text = str(error) or type(error).__name__
    if isinstance(error, OSError) and error.filename is not None and error.strerror:
        text = f"'{error.filename}': {error.strerror}"
    return " ".join(text.split())
