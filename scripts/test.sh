#!/usr/bin/env bash
# Runs every test the way a user gets bikerider: builds the release wheel once,
# installs it with its test, docs and typing extras into a fresh virtual
# environment, then runs the Rust tests (release profile, reusing the wheel's
# compiled dependencies), the linters, mypy and stubtest, the documentation
# build (warnings as errors, the gallery's scripts included) and the Python
# tests against the installed wheel.
set -euo pipefail
cd "$(dirname "$0")/.."

venv="${BIKERIDER_TEST_VENV:-.venv-test}"
wheels="$(mktemp -d)"
docs_out="$(mktemp -d)"
trap 'rm -rf "$wheels" "$docs_out"' EXIT

echo "== fresh virtual environment in $venv"
python3 -m venv --clear "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet "maturin>=1.7,<2"

echo "== building the release wheel"
"$venv/bin/maturin" build --release --out "$wheels"
wheel="$(ls "$wheels"/bikerider-*.whl)"
echo "   $(basename "$wheel")"
"$venv/bin/python" -m pip install --quiet "${wheel}[test,docs,typing]"

echo "== lint"
cargo fmt --all -- --check
cargo clippy --release --all-targets -- -D warnings
cargo clippy --release --all-targets --features python -- -D warnings
"$venv/bin/ruff" check .
"$venv/bin/ruff" format --check .

echo "== typing"
# mypy reads its settings from pyproject.toml (python/bikerider, strict);
# stubtest holds _core.pyi against the compiled module of the installed wheel.
"$venv/bin/mypy"
"$venv/bin/python" -m mypy.stubtest bikerider._core

echo "== documentation (warnings are errors; runs the gallery)"
"$venv/bin/sphinx-build" -W --keep-going -q -b html docs "$docs_out"

echo "== cargo test"
cargo test --release

echo "== pytest (against the installed wheel)"
# Run from the repository root: python/ is not on sys.path, so the tests import
# the installed package, not the sources.
"$venv/bin/python" -c "import bikerider, sys; print('testing', bikerider.__file__)"
"$venv/bin/pytest" tests
