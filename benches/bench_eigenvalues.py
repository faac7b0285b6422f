"""Wall-clock comparison of bikerider's Rust core with its NumPy reference.

What is measured, on the Whipple benchmark bicycle over ``--n`` evenly spaced
speeds from 0 to ``--max-speed`` m/s:

1. The eigenvalue sweep (sorted eigenvalues of A(v) at every speed), three ways:

   - Rust core: ``WhippleModel().eigenvalues(speeds)``, one call into Rust;
   - NumPy reference: ``bikerider.reference.whipple.eigenvalues``, a Python loop
     that builds A(v) and calls ``numpy.linalg.eigvals`` at each speed;
   - NumPy vectorised: A(v) built by the reference at each speed, stacked into an
     (n, 4, 4) array and passed to ``numpy.linalg.eigvals`` once, then sorted
     row-wise. Its time includes building the stack.

   Two further NumPy rows show how far NumPy can go: "broadcast" builds the whole
   A(v) stack without a Python loop, from the reference's M, C1, K0, K2 computed
   once, then makes the same batched call; "eigvals, prebuilt stack" times only
   the batched call and the sort on a stack built beforehand.

2. Building A(v), B(v) at every speed: Rust ``WhippleModel().state_space(speeds)``
   (stacked arrays) against a loop over ``reference.whipple.state_space`` and
   against the broadcast construction.

All variants are first checked against each other (maximum absolute difference
after sorting); then each is timed with ``time.perf_counter`` and the best of
``--repeat`` runs is reported, with its ratio to Rust. Nothing is asserted about
the times: the script only prints.

The NumPy figures depend on the BLAS/LAPACK build and its settings. On a machine
where ``OPENBLAS_CORETYPE`` (or ``OPENBLAS_L2_SIZE``) is set, run with them unset
for a fair NumPy figure; the script leaves the environment as it finds it::

    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE python benches/bench_eigenvalues.py

Usage::

    python benches/bench_eigenvalues.py [--n 1000] [--repeat 5] [--max-speed 10]
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray

import bikerider
from bikerider import WhippleModel
from bikerider.reference import whipple as reference

ComplexArray = NDArray[np.complex128]
FloatArray = NDArray[np.float64]


def best_of(func: Callable[[], object], repeat: int) -> float:
    """Shortest wall-clock time of ``repeat`` calls of ``func`` [s]."""
    best = math.inf
    for _ in range(repeat):
        start = time.perf_counter()
        func()
        best = min(best, time.perf_counter() - start)
    return best


def sort_rows(values: ComplexArray) -> ComplexArray:
    """Each row sorted by real part, then imaginary part (the core's order)."""
    order = np.lexsort((values.imag, values.real), axis=-1)
    return np.take_along_axis(values, order, axis=-1)


def reference_a_stack(speeds: FloatArray) -> FloatArray:
    """A(v) of the reference at every speed, stacked to shape (n, 4, 4)."""
    return np.stack([reference.state_space(reference.BENCHMARK, v)[0] for v in speeds])


def reference_state_spaces(speeds: FloatArray) -> tuple[FloatArray, FloatArray]:
    """A(v) and B(v) of the reference at every speed, stacked on a first axis."""
    pairs = [reference.state_space(reference.BENCHMARK, v) for v in speeds]
    return np.stack([a for a, _ in pairs]), np.stack([b for _, b in pairs])


def vectorised_eigenvalues(speeds: FloatArray) -> ComplexArray:
    """Reference-built A(v) stack, one batched ``eigvals`` call, row-wise sort."""
    return sort_rows(np.linalg.eigvals(reference_a_stack(speeds)))


def broadcast_state_spaces(speeds: FloatArray) -> tuple[FloatArray, FloatArray]:
    """A(v), B(v) at every speed from the reference's M, C1, K0, K2, computed once
    and broadcast over the speeds (no Python loop)."""
    mass, damping, stiffness0, stiffness2 = reference.canonical_matrices(reference.BENCHMARK)
    mass_inv = np.linalg.inv(mass)
    v = speeds[:, None, None]
    stiffness = reference.BENCHMARK["g"] * stiffness0 + v**2 * stiffness2
    n = speeds.size
    a = np.zeros((n, 4, 4))
    a[:, :2, 2:] = np.eye(2)
    a[:, 2:, :2] = -mass_inv @ stiffness
    a[:, 2:, 2:] = -mass_inv @ (v * damping)
    b = np.zeros((n, 4, 2))
    b[:, 2:, :] = mass_inv
    return a, b


def broadcast_eigenvalues(speeds: FloatArray) -> ComplexArray:
    """Broadcast A(v) stack, one batched ``eigvals`` call, row-wise sort."""
    return sort_rows(np.linalg.eigvals(broadcast_state_spaces(speeds)[0]))


def max_abs_difference(a: np.ndarray, b: np.ndarray) -> float:
    """Largest absolute element-wise difference of two equally shaped arrays."""
    if a.shape != b.shape:
        raise ValueError(f"shapes differ: {a.shape} vs {b.shape}")
    return float(np.max(np.abs(a - b)))


def format_time(seconds: float) -> str:
    """A duration with a unit that keeps three or four significant digits."""
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6)):
        if seconds >= scale:
            return f"{seconds / scale:8.3f} {unit:<2}"
    return f"{seconds / 1e-9:8.1f} ns"


def print_table(title: str, n: int, rows: list[tuple[str, float]]) -> None:
    """Time per sweep and per speed of each row, then each row's ratio to the first."""
    name_width = max(len(name) for name, _ in rows)
    print(title)
    print(f"  {'implementation':<{name_width}}  {'per sweep':>11}  {'per speed':>11}")
    for name, seconds in rows:
        print(f"  {name:<{name_width}}  {format_time(seconds)}  {format_time(seconds / n)}")
    base_name, base_time = rows[0]
    for name, seconds in rows[1:]:
        print(f"  {name} / {base_name} = {seconds / base_time:.1f}x")
    print()


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        description="Time the Whipple eigenvalue sweep and A(v), B(v) construction: "
        "Rust core vs NumPy reference vs vectorised NumPy."
    )
    parser.add_argument("--n", type=int, default=1000, help="number of speeds (default 1000)")
    parser.add_argument(
        "--repeat", type=int, default=5, help="timed runs per variant; the best counts (default 5)"
    )
    parser.add_argument(
        "--max-speed", type=float, default=10.0, help="highest speed [m/s] (default 10)"
    )
    args = parser.parse_args(argv)
    if args.n < 2:
        parser.error("--n must be at least 2")
    if args.repeat < 1:
        parser.error("--repeat must be at least 1")
    if not (math.isfinite(args.max_speed) and args.max_speed > 0.0):
        parser.error("--max-speed must be positive and finite")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    n: int = args.n
    repeat: int = args.repeat
    speeds = np.linspace(0.0, args.max_speed, n)
    model = WhippleModel()

    python_version = sys.version.split()[0]
    print(f"bikerider {bikerider.__version__}, NumPy {np.__version__}, Python {python_version}")
    blas_vars = [
        f"{k}={os.environ[k]}" for k in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE") if k in os.environ
    ]
    if blas_vars:
        print(
            f"note: {' '.join(blas_vars)} is set; for a fair NumPy figure rerun with "
            "env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE"
        )
    print(f"{n} speeds from 0 to {args.max_speed:g} m/s, best of {repeat} runs\n")

    # Agreement first (these calls double as a warm-up).
    rust_values = model.eigenvalues(speeds)
    reference_values = reference.eigenvalues(reference.BENCHMARK, speeds)
    vectorised_values = vectorised_eigenvalues(speeds)
    broadcast_values = broadcast_eigenvalues(speeds)
    a_stack = reference_a_stack(speeds)
    print("Agreement of the eigenvalue sweeps (max |difference| after sorting) [1/s]:")
    pairs = [
        ("Rust vs NumPy reference", rust_values, reference_values),
        ("Rust vs NumPy vectorised", rust_values, vectorised_values),
        ("Rust vs NumPy broadcast", rust_values, broadcast_values),
        ("NumPy reference vs vectorised", reference_values, vectorised_values),
    ]
    for label, first, second in pairs:
        print(f"  {label + ':':<31}{max_abs_difference(first, second):.3e}")
    rust_a, rust_b = model.state_space(speeds)
    ref_a, ref_b = reference_state_spaces(speeds)
    broadcast_a, broadcast_b = broadcast_state_spaces(speeds)
    print("Agreement of the state spaces (max |difference|):")
    print(f"  {'Rust vs NumPy reference, A(v):':<31}{max_abs_difference(rust_a, ref_a):.3e}")
    print(f"  {'Rust vs NumPy reference, B(v):':<31}{max_abs_difference(rust_b, ref_b):.3e}")
    print(f"  {'Rust vs NumPy broadcast, A(v):':<31}{max_abs_difference(rust_a, broadcast_a):.3e}")
    print(f"  {'Rust vs NumPy broadcast, B(v):':<31}{max_abs_difference(rust_b, broadcast_b):.3e}")
    print()

    sweep_rows = [
        ("Rust", best_of(lambda: model.eigenvalues(speeds), repeat)),
        (
            "NumPy reference",
            best_of(lambda: reference.eigenvalues(reference.BENCHMARK, speeds), repeat),
        ),
        ("NumPy vectorised", best_of(lambda: vectorised_eigenvalues(speeds), repeat)),
        ("NumPy broadcast", best_of(lambda: broadcast_eigenvalues(speeds), repeat)),
        (
            "NumPy eigvals, prebuilt stack",
            best_of(lambda: sort_rows(np.linalg.eigvals(a_stack)), repeat),
        ),
    ]
    print_table("Eigenvalue sweep (build A(v), eigenvalues, sort):", n, sweep_rows)

    build_rows = [
        ("Rust", best_of(lambda: model.state_space(speeds), repeat)),
        ("NumPy reference", best_of(lambda: reference_state_spaces(speeds), repeat)),
        ("NumPy broadcast", best_of(lambda: broadcast_state_spaces(speeds), repeat)),
    ]
    print_table("Building A(v), B(v) at every speed:", n, build_rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
