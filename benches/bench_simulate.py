"""Wall-clock comparison of one closed-loop curve entry in the Rust core with the
same algorithm in the NumPy reference (``bikerider.reference.rider``), per
integrator, on the Whipple plant: 4 m/s, 1 ms plant step, 10 ms rider sample,
0.1 s delay with prediction, 2 s preview; ``--duration`` seconds of the manoeuvre.

Both runs are first checked to agree (largest state difference); the best of
``--repeat`` runs is reported for Rust, one run for the (slow) reference, with the
ratio. Nothing is asserted: the script only prints.

Usage::

    python benches/bench_simulate.py [--duration 9] [--repeat 5]
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable

import numpy as np

from bikerider import WhippleModel, paths
from bikerider.reference import paths as refpaths
from bikerider.reference import rider as ref
from bikerider.reference import whipple as rw
from bikerider.rider import Rider
from bikerider.simulate import INTEGRATORS, simulate

SPEED = 4.0


def reference_run(plant: WhippleModel, rider: Rider, duration: float, integrator: str) -> dict:
    """The NumPy reference closed loop with the settings of the Rust run."""
    p = plant.parameters.as_dict()
    scale = math.cos(p["lam"]) / p["w"]
    yaw = np.array([0.0, SPEED * scale, 0.0, p["c"] * scale])
    a, b = rw.state_space(p, SPEED)
    props = rider.properties()
    names = plant.state_names
    design = ref.design(a, b, yaw, np.zeros(4), names, [1], SPEED, props)
    segments = refpaths.curve_entry_segments(20.0, 10.0, 15.0, "left", SPEED * 16.0)
    return ref.simulate(
        a, b, names, plant.input_names, yaw, np.zeros(4), design, names, props, segments,
        SPEED, duration, 0.001, integrator,
    )  # fmt: skip


def best_of(func: Callable[[], object], repeat: int) -> float:
    """Shortest wall-clock time of ``repeat`` calls [s]."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=9.0, help="simulated time [s]")
    parser.add_argument("--repeat", type=int, default=5, help="Rust repeats (best taken)")
    args = parser.parse_args()
    plant, rider = WhippleModel(), Rider()
    manoeuvre = paths.curve_entry(speed=SPEED)
    print(f"curve entry, {args.duration:g} s simulated at 1 ms steps (Whipple plant)")
    print(f"  {'integrator':<12} {'Rust':>10} {'NumPy ref':>11} {'ratio':>8} {'max diff':>10}")
    for integrator in INTEGRATORS:

        def rust(integrator: str = integrator) -> object:
            return simulate(plant, rider, manoeuvre, duration=args.duration, integrator=integrator)

        got = rust()
        start = time.perf_counter()
        want = reference_run(plant, rider, args.duration, integrator)
        t_ref = time.perf_counter() - start
        diff = float(np.abs(got.states - want["states"]).max())
        t_rust = best_of(rust, args.repeat)
        print(
            f"  {integrator:<12} {1e3 * t_rust:8.2f} ms {t_ref:9.2f} s "
            f"{t_ref / t_rust:7.0f}x {diff:10.2e}"
        )


if __name__ == "__main__":
    main()
