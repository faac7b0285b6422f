"""A small Sphinx extension that runs the gallery's scripts at build time.

Each ``docs/gallery/*.py`` is a script whose docstring is an rst title and
description and which leaves a :class:`matplotlib.figure.Figure` in the variable
``fig``. The ``.. gallery::`` directive (in ``docs/gallery.rst``) runs every
script when Sphinx reads that page and shows, per script, a section with the
description, the figure, what the script printed and the script itself. The
figures are written into the build directory (``<output>/_gallery/``), never
into the source tree, and the page is read again whenever a script changes. A
script that raises stops the build.
"""

from __future__ import annotations

import ast
import contextlib
import io
import os
import runpy
import time
from pathlib import Path
from typing import Any

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective
from sphinx.util.nodes import nested_parse_with_titles

logger = logging.getLogger(__name__)

SCRIPTS = "gallery"
OUTPUT = "_gallery"


def _indent(text: str, prefix: str = "   ") -> str:
    return "\n".join(prefix + line if line else "" for line in text.splitlines())


def run_script(script: Path, out: Path) -> tuple[str, Path, str, float]:
    """Runs one gallery script and writes its figure to ``out``: (docstring,
    figure file, printed text, seconds)."""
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
    out.mkdir(parents=True, exist_ok=True)
    image = out / f"{script.stem}.png"
    fig.savefig(image, dpi=110)
    return docstring, image, printed.getvalue(), time.perf_counter() - started


class GalleryDirective(SphinxDirective):
    """``.. gallery::``: one section per script of ``docs/gallery/``."""

    has_content = False

    def run(self) -> list[nodes.Node]:
        source = Path(self.env.srcdir)
        out = Path(self.env.app.outdir) / OUTPUT
        here = Path(self.env.doc2path(self.env.docname)).parent
        lines: list[str] = []
        for script in sorted((source / SCRIPTS).glob("*.py")):
            self.env.note_dependency(str(script))
            docstring, image, printed, elapsed = run_script(script, out)
            # The image directive takes a path relative to this page; Sphinx
            # copies the file into the site's images from there.
            relative = Path(os.path.relpath(image, here)).as_posix()
            lines += [
                docstring,
                "",
                f".. image:: {relative}",
                f"   :alt: {script.stem.replace('_', ' ')}",
                "",
            ]
            if printed.strip():
                lines += ["The script prints::", "", _indent(printed.rstrip()), ""]
            script_path = Path(os.path.relpath(script, here)).as_posix()
            lines += [
                f"The script (``docs/gallery/{script.name}``, {elapsed:.1f} s at the last build):",
                "",
                f".. literalinclude:: {script_path}",
                "   :language: python",
                "",
            ]
            logger.info(f"gallery: {script.name} ran in {elapsed:.1f} s")
        container = nodes.section()
        container.document = self.state.document
        # One entry per line, as the parser reads them.
        rows = "\n".join(lines).splitlines()
        nested_parse_with_titles(self.state, StringList(rows, source="gallery"), container)
        return list(container.children)


def setup(app: Any) -> dict[str, Any]:
    app.add_directive("gallery", GalleryDirective)
    return {"parallel_read_safe": True, "version": "2"}
