"""Wall-clock comparison of the crossover rider's gain design (Hess, Moore &
Hubbard 2012) in the Rust core with its NumPy reference
(``bikerider.reference.crossover``), on the Whipple benchmark bicycle at
``--speed`` m/s (default 5).

Both designs are first checked against each other (largest relative difference
of the five gains); then each is timed with ``time.perf_counter`` and the best of
``--repeat`` runs is printed with its ratio to Rust. The Rust figure includes the
call from Python; ``cargo bench --bench crossover`` times the core alone. Nothing
is asserted about the times.

Usage::

    python benches/crossover.py [--speed 5] [--repeat 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bikerider import CrossoverRider, WhippleModel
from bikerider.reference import crossover as ref


def _best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speed", type=float, default=5.0)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    model = WhippleModel()
    rider = CrossoverRider()
    p = model.whipple_reduction().parameters
    bicycle = {"lam": p["lam"], "c": p["c"], "w": p["w"]}

    def reference() -> list[float]:
        ss = model.state_space(args.speed)
        plant = ref.loop_plant(
            ss.A, ss.B, model.state_names, model.input_names, bicycle, args.speed
        )
        return ref.design(plant)

    def core() -> list[float]:
        return list(rider.design(model, args.speed).as_dict().values())

    ours, theirs = np.array(core()), np.array(reference())
    print(
        f"gain design at {args.speed:g} m/s; largest relative difference "
        f"{np.max(np.abs(ours / theirs - 1.0)):.2e}"
    )
    t_core = _best(core, args.repeat)
    t_ref = _best(reference, max(1, args.repeat // 2))
    print(f"  Rust core        {t_core * 1e3:9.3f} ms")
    print(f"  NumPy reference  {t_ref * 1e3:9.3f} ms   ({t_ref / t_core:6.0f} x Rust)")


if __name__ == "__main__":
    main()
