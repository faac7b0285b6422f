"""The documentation's sources: the code cites the docs or the paper (never a
specification outside the repository), the API reference covers every public
module, and every gallery script is a page. ``scripts/test.sh`` builds the site
with warnings as errors and runs the gallery."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"

pytestmark = pytest.mark.skipif(not DOCS.is_dir(), reason="needs the source tree")

#: Files whose references are being rewritten by their owners at the time of
#: writing (the closed loop and the parameters); remove an entry once it is clean.
PENDING: set[str] = set()

# Scientific Python's SPEC 7 (the ``rng=`` convention) is a published document.
SPEC_REFERENCE = re.compile(r"(?<!Scientific Python )SPEC\s*§?\s*\d")


def _sources():
    for folder, pattern in (("python", "*.py"), ("python", "*.pyi"), ("rust", "*.rs")):
        yield from sorted((ROOT / folder).rglob(pattern))
    yield from sorted((ROOT / "benches").glob("*"))
    yield from sorted((ROOT / "derivation").glob("*"))
    yield from sorted((ROOT / "tests").glob("*.py"))


def test_code_never_cites_an_outside_specification():
    hits = []
    for path in _sources():
        relative = path.relative_to(ROOT).as_posix()
        if not path.is_file() or relative in PENDING or path.name == "test_docs.py":
            continue
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if SPEC_REFERENCE.search(line):
                hits.append(f"{relative}:{number}: {line.strip()}")
    assert not hits, "\n".join(hits)


def test_api_reference_covers_every_public_module():
    text = (DOCS / "api.rst").read_text(encoding="utf-8")
    documented = set(re.findall(r"^\.\. automodule:: (\S+)", text, flags=re.M))
    package = ROOT / "python" / "bikerider"
    public = {f"bikerider.{p.stem}" for p in package.glob("*.py") if not p.stem.startswith("_")}
    assert public <= documented, sorted(public - documented)


@pytest.mark.parametrize("script", sorted((DOCS / "gallery").glob("*.py")), ids=lambda p: p.stem)
def test_gallery_scripts_are_pages_with_a_figure(script):
    tree = ast.parse(script.read_text(encoding="utf-8"))
    docstring = ast.get_docstring(tree) or ""
    title, underline, *_ = docstring.splitlines()
    assert title and set(underline) == {"="} and len(underline) >= len(title)
    assigned = {
        t.id
        for node in ast.walk(tree)
        if isinstance(node, ast.Assign)
        for t in node.targets
        if isinstance(t, ast.Name)
    }
    assert "fig" in assigned


def test_gallery_reproduces_the_papers_figures():
    names = {p.stem for p in (DOCS / "gallery").glob("*.py")}
    assert names >= {
        "eigenvalues_three_models",
        "nonminimum_phase_and_bandwidth",
        "controllability_steer_vs_lean",
        "curve_entry",
        "montecarlo_heatmap",
    }


def test_gallery_builds_into_the_output_not_the_sources(tmp_path):
    # A copy of docs/ built as CI builds it: the figures land in the build
    # directory, the gallery page holds every script's section and figure, and
    # the sources gain no generated file.
    pytest.importorskip("sphinx")
    pytest.importorskip("matplotlib")
    import shutil
    import subprocess
    import sys

    source = tmp_path / "docs"
    shutil.copytree(DOCS, source, ignore=shutil.ignore_patterns("_build", "_gallery"))
    before = sorted(p.relative_to(source) for p in source.rglob("*"))
    out = tmp_path / "out"
    result = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "-q", "-b", "html", str(source), str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stderr
    after = sorted(p.relative_to(source) for p in source.rglob("*") if "__pycache__" not in p.parts)
    assert after == [p for p in before if "__pycache__" not in p.parts]
    scripts = sorted((DOCS / "gallery").glob("*.py"))
    assert sorted(p.stem for p in (out / "_gallery").glob("*.png")) == [s.stem for s in scripts]
    page = (out / "gallery.html").read_text(encoding="utf-8")
    for script in scripts:
        assert f'src="_images/{script.stem}.png"' in page, script.name
