"""Sphinx configuration of the bikerider documentation (``sphinx-build -W docs out``)."""

from __future__ import annotations

import sys
from pathlib import Path

import bikerider

sys.path.insert(0, str(Path(__file__).parent / "_ext"))

project = "bikerider"
author = "The bikerider developers"
copyright = "2026, The bikerider developers"
release = bikerider.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "gallery",
]

exclude_patterns = ["_build", "gallery/*.py"]
templates_path: list[str] = []
html_theme = "alabaster"
html_static_path: list[str] = []
html_theme_options = {"description": "A virtual test rider for bicycles", "fixed_sidebar": True}

autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "show-inheritance": False}
napoleon_numpy_docstring = True
napoleon_google_docstring = False
# Type names in annotations are written as the modules spell them; without
# intersphinx (the build is offline) they stay plain text.
nitpicky = False


def _plain_bars(app, what, name, obj, options, lines):  # noqa: ANN001, ARG001
    """Docstrings write absolute values as |x| (plain text, read in a terminal);
    reStructuredText would take them for substitutions."""
    lines[:] = [line.replace("|", "\\|") for line in lines]


def setup(app):  # noqa: ANN001
    app.connect("autodoc-process-docstring", _plain_bars)
