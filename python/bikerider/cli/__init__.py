"""The ``bikerider`` command line: one module a subcommand group.

- :mod:`bikerider.cli.commands` — the parser, ``eig``, ``bode``, ``ctrb``,
  ``report`` and the entry point;
- :mod:`bikerider.cli.simulate` — ``simulate`` (one closed-loop run);
- :mod:`bikerider.cli.montecarlo` — ``montecarlo`` (studies);
- :mod:`bikerider.cli.tools` — the plumbing every subcommand shares (number
  parsing, the atomic writer, figures, JSON, exit codes), which the library's
  writers (:mod:`bikerider.report`, :mod:`bikerider.interop`) use too.

The package imports none of its subcommands until one runs, so that the
library's use of :mod:`bikerider.cli.tools` does not load the whole command line.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    """The ``bikerider`` argument parser (:func:`bikerider.cli.commands.build_parser`)."""
    from .commands import build_parser as build

    return build()


def main(argv: Sequence[str] | None = None) -> int:
    """Runs ``bikerider`` with ``argv`` (default: the process's arguments) and
    returns the exit status (:func:`bikerider.cli.commands.main`)."""
    from .commands import main as run

    return run(argv)
