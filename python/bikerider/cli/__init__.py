"""The ``bikerider`` command line: one module a subcommand group.

- :mod:`bikerider.cli.main` — the parser, ``eig``, ``bode``, ``ctrb``, ``report``
  and the entry point :func:`main`;
- :mod:`bikerider.cli.simulate` — ``simulate`` (one closed-loop run);
- :mod:`bikerider.cli.montecarlo` — ``montecarlo`` (studies);
- :mod:`bikerider.cli.tools` — the plumbing every subcommand shares: number
  parsing, the atomic writer, figures, JSON, exit codes.
"""

from .main import build_parser, main

__all__ = ["build_parser", "main"]
