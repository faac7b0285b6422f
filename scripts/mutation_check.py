"""Mutation check of the physics tests: each deliberate physics error in
``tests/physics_mutations.py`` is put into the NumPy reference and every physics
test that can run on the reference (the ``tests/test_physics_*.py`` tests
parametrised over ``backend``) is run on it; every error must make at least one
of them fail, and the unmutated reference must pass them all.

    python scripts/mutation_check.py [--json]

Prints one line per mutation with the first test that caught it; exits 1 when a
mutation survives, 2 when the unmutated reference fails.
``tests/test_mutations.py`` runs it in the test command.

The tests are called in this one process (hypothesis runs a ``@given`` test when
it is called), with the hypothesis profile ``mutation``: derandomised, no
shrinking, no example database, so a run is fast and the same every time.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TESTS = ROOT / "tests"


def physics_tests() -> list[tuple[str, Callable[..., None]]]:
    """(name, function) of every physics test parametrised over ``backend``."""
    found = []
    for path in sorted(TESTS.glob("test_physics_*.py")):
        module = importlib.import_module(path.stem)
        for name, fn in vars(module).items():
            if not name.startswith("test_") or not callable(fn):
                continue
            marks = getattr(fn, "pytestmark", [])
            if any(m.name == "parametrize" and m.args[0] == "backend" for m in marks):
                found.append((f"{path.stem}::{name}", fn))
    return found


def first_failure(tests: list[tuple[str, Callable[..., None]]]) -> tuple[str, str] | None:
    """(test, first line of its assertion) of the first test that fails on the
    reference, or None. Any other exception propagates: a mutation that breaks
    the code rather than the physics is no evidence that the tests check physics."""
    for name, fn in tests:
        try:
            fn(backend="reference")
        except AssertionError as error:
            lines = [line.strip() for line in str(error).splitlines() if line.strip()]
            return name, lines[0] if lines else "assertion failed"
    return None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print the table as JSON")
    args = parser.parse_args(argv)
    # Before the test modules (and their conftest) are imported: they read these.
    os.environ["HYPOTHESIS_PROFILE"] = "mutation"
    os.environ["BIKERIDER_PHYSICS_BACKENDS"] = "reference"
    sys.path.insert(0, str(TESTS))
    import physics_mutations

    start = time.perf_counter()
    tests = physics_tests()
    baseline = first_failure(tests)
    if baseline is not None:
        print("the physics tests fail on the unmutated reference:", *baseline, file=sys.stderr)
        return 2
    rows = []
    for name, (_, _, what) in physics_mutations.MUTATIONS.items():
        with physics_mutations.applied(name):
            failure = first_failure(tests)
        rows.append(
            {
                "mutation": name,
                "error": what,
                "caught": failure is not None,
                "by": failure[0] if failure else None,
                "message": failure[1] if failure else None,
            }
        )
    elapsed = time.perf_counter() - start
    if args.json:
        print(json.dumps({"tests": len(tests), "mutations": rows, "seconds": elapsed}, indent=2))
    else:
        width = max(len(r["mutation"]) for r in rows)
        for r in rows:
            by = r["by"] or "SURVIVED"
            print(f"{r['mutation']:<{width}}  {'caught' if r['caught'] else 'MISSED'}  {by}")
        caught = sum(r["caught"] for r in rows)
        print(f"{caught} of {len(rows)} mutations caught by {len(tests)} tests in {elapsed:.1f} s")
    return 0 if all(r["caught"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
