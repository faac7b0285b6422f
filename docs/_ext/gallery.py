"""A small Sphinx extension that runs the gallery's scripts at build time.

Each ``docs/gallery/*.py`` is a script whose docstring is an rst title and
description and which leaves a :class:`matplotlib.figure.Figure` in the variable
``fig``. Before Sphinx reads the sources, every script runs once; its figure is
written to ``docs/_gallery/NAME.png`` and a page ``docs/_gallery/NAME.rst`` shows
the description, the figure, what the script printed and the script itself. A
script that raises stops the build.
"""

from __future__ import annotations

import ast
import contextlib
import io
import runpy
import time
from pathlib import Path
from typing import Any

from sphinx.util import logging

logger = logging.getLogger(__name__)

SCRIPTS = "gallery"
OUTPUT = "_gallery"


def _indent(text: str, prefix: str = "   ") -> str:
    return "\n".join(prefix + line if line else "" for line in text.splitlines())


def run_gallery(app: Any) -> None:
    source = Path(app.srcdir)
    out = source / OUTPUT
    out.mkdir(exist_ok=True)
    for old in out.iterdir():
        old.unlink()
    for script in sorted((source / SCRIPTS).glob("*.py")):
        docstring = ast.get_docstring(ast.parse(script.read_text(encoding="utf-8"))) or ""
        if not docstring:
            raise RuntimeError(f"gallery script {script.name} has no docstring")
        started = time.perf_counter()
        printed = io.StringIO()
        with contextlib.redirect_stdout(printed):
            namespace = runpy.run_path(str(script), run_name="__main__")
        fig = namespace.get("fig")
        if fig is None:
            raise RuntimeError(f"gallery script {script.name} leaves no figure in 'fig'")
        fig.savefig(out / f"{script.stem}.png", dpi=110)
        elapsed = time.perf_counter() - started
        lines = [
            docstring,
            "",
            f".. image:: {script.stem}.png",
            f"   :alt: {script.stem.replace('_', ' ')}",
            "",
        ]
        if printed.getvalue().strip():
            lines += ["The script prints::", "", _indent(printed.getvalue().rstrip()), ""]
        lines += [
            f"The script (``docs/gallery/{script.name}``, {elapsed:.1f} s at the last build):",
            "",
            f".. literalinclude:: ../gallery/{script.name}",
            "   :language: python",
            "",
        ]
        (out / f"{script.stem}.rst").write_text("\n".join(lines), encoding="utf-8")
        logger.info(f"gallery: {script.name} ran in {elapsed:.1f} s")


def setup(app: Any) -> dict[str, Any]:
    app.connect("builder-inited", run_gallery)
    return {"parallel_read_safe": True, "version": "1"}
