"""One-process comparison of Monte Carlo throughput on the same curve-entry study
(Whipple plant, 4 m/s, 17.5 s, 1 ms plant step, RK4; perception delay uniform on
0.05–0.4 s, neuromuscular frequency uniform on 15–40 rad/s, bicycle masses and
inertias ±10 %: ``WHIPPLE_STUDY``, the default study until the paper's setting
became the default, kept here because the NumPy reference rides the Whipple
plant):

* ``rust``: the core's batch runner (``bikerider.montecarlo.run``), all threads;
* ``numpy``: the vectorised NumPy reference (``bikerider.reference.montecarlo``),
  every sample with its own plant and rider matrices, all samples advanced by
  one stacked ``einsum`` per step, on the same draws;
* ``solve_ivp``: SciPy ``solve_ivp`` (RK45) per sample and per rider sample,
  the rider's command held between rider samples (zero-order hold), the way a
  user writes it by hand.

Prints one JSON line: samples per second of each, the ratios of Rust to the
others, the peak memory of each phase (RSS high-water mark, reset between
phases where the kernel allows it) and how closely the NumPy reference agrees
with the core. Nothing is asserted.

Extra measurements (each adds keys to the JSON line):

* ``--convergence N1 N2``: the fall probability at n = N1 and n = N2 with the
  Wilson intervals, and whether they agree within them: for the default study
  (no rider falls) and for it with prediction off (most fall);
* ``--memory N1 N2``: peak RSS of two metrics-only runs of the default study
  with N1 and N2 samples (``exact`` at 10 ms to keep it short), to show that
  memory grows with n through the table only;
* ``--floors``: samples per second of the default curve entry (metrics only) on
  the Whipple plant (RK4 1 ms), the detailed plant, and with ``exact`` at 10 ms;
* ``--defaults N``: samples per second of the default study (the paper's
  setting, ``exact`` at the rider's sample time) and of the former default
  ``WHIPPLE_STUDY`` (RK4, 1 ms), side by side, with their ratio;
* ``--nonlinear N``: samples per second of the default study (speed grid 2–5
  m/s, drawn riders and masses) on the nonlinear Whipple bicycle and the
  nonlinear extended plant (RK4 at the default step, the rider's 10 ms) and on
  the linear Whipple plant (``exact`` at
  the rider's sample time, and RK4 at 1 ms) on the same draws, one after the
  other, with the ratios;
* ``--accuracy``: the largest relative difference of each metric of the
  default curve entry ridden ``exact`` at the rider's sample time, and RK4 at
  1 ms, from RK4 at 0.5 ms, on the Whipple and detailed plants at 3, 5 and 7 m/s.

Usage::

    python benches/compare.py [--n 1000] [--n-ivp 3] [--threads T]
        [--convergence 10000 40000] [--memory 2000 8000] [--floors] [--defaults 2000]
        [--nonlinear 400] [--accuracy]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import time
from collections import deque
from typing import Any

import numpy as np

from bikerider import _core, montecarlo
from bikerider.reference import montecarlo as reference
from bikerider.reference import whipple
from bikerider.reference.paths import curve_entry_segments
from bikerider.reference.rider import design

SPEED, STRAIGHT, CLOTHOID, RADIUS, ARC_TIME = 4.0, 20.0, 10.0, 15.0, 10.0
DURATION = (STRAIGHT + CLOTHOID) / SPEED + ARC_TIME
DT = 0.001

#: The curve-entry study the NumPy reference can ride (Whipple plant, RK4 at 1 ms).
WHIPPLE_STUDY: dict[str, Any] = {
    "manoeuvre": "curve_entry",
    "plant": "whipple",
    "speed": SPEED,
    "rider": {
        "perception_delay": {"uniform": [0.05, 0.4]},
        "neuromuscular_frequency": {"uniform": [15.0, 40.0]},
    },
    "bicycle": {"mass": {"uniform": [-0.1, 0.1]}},
    "simulation": {"integrator": "rk4", "dt": DT},
}


def whipple_study() -> dict[str, Any]:
    """A fresh copy of :data:`WHIPPLE_STUDY`."""
    return json.loads(json.dumps(WHIPPLE_STUDY))


def reset_peak() -> bool:
    """Resets the RSS high-water mark (Linux: writing 5 to clear_refs)."""
    try:
        with open("/proc/self/clear_refs", "w") as handle:
            handle.write("5")
        return True
    except OSError:
        return False


def peak_mb() -> float:
    """RSS high-water mark of this process [MB]."""
    try:
        with open("/proc/self/status") as handle:
            for line in handle:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def solve_ivp_run(bicycle: dict[str, float], props: dict[str, Any], path: Any) -> float:
    """One sample by hand: solve_ivp over each rider interval with the command
    held; returns the largest lateral deviation at the rider samples [m]."""
    from scipy.integrate import solve_ivp

    v = SPEED
    a_p, b_p = whipple.state_space(bicycle, v)
    yaw = np.array([0.0, v, 0.0, bicycle["c"]]) * math.cos(bicycle["lam"]) / bicycle["w"]
    names = ["roll", "steer", "roll_rate", "steer_rate"]
    d = design(a_p, b_p, yaw, np.zeros(4), names, [1], v, props, bicycle)
    w, zeta = props["neuromuscular_frequency"], props["neuromuscular_damping"]
    a = np.zeros((7, 7))
    a[:4, :4] = a_p
    a[:4, 4] = b_p[:, 1]
    a[4, 5] = 1.0
    a[5, 4], a[5, 5] = -w * w, -2.0 * zeta * w
    a[6, :4] = yaw
    b = np.zeros(7)
    b[5] = w * w
    ts = props["sample_time"]
    n_delay = int(round(props["perception_delay"] / ts))
    a_d, b_d, e_d, k_fb, k_pre = d["A_d"], d["B_d"], d["E_d"][:, 0], d["K"], d["preview_gains"]
    n_s = d["n_sensed"]
    ds = v * ts

    def rhs(_t: float, y: np.ndarray, u: float) -> np.ndarray:
        z = y[:7]
        dz = a @ z + b * u
        return np.concatenate([dz, [v * math.cos(z[6]), v * math.sin(z[6])]])

    y = np.zeros(9)
    one = np.zeros(1)
    s, e_y, e_psi = (float(x[0]) for x in path.projections(one, one, one, one))
    eff = np.zeros(2)
    meas = deque([(np.concatenate([[e_y, e_psi], y[:4], eff]), s)] * n_delay)
    cmds = deque([0.0] * n_delay)
    worst, hint = 0.0, 0.0
    for k in range(int(round(DURATION / ts))):
        s, e_y, e_psi = (
            float(x[0]) for x in path.projections(y[7:8], y[8:9], y[6:7], np.array([hint]))
        )
        hint = s
        worst = max(worst, abs(e_y))
        meas.append((np.concatenate([[e_y, e_psi], y[:4], eff]), s))
        x, s_meas = meas.popleft()
        for j, uc in enumerate(cmds):
            x = (
                a_d @ x
                + b_d[:, 0] * uc
                + e_d * float(path.curvatures(np.array([s_meas + ds * j]))[0])
            )
        s0 = s_meas + ds * n_delay
        kappa = path.curvatures(s0 + ds * np.arange(k_pre.shape[0]))
        u = float(np.clip(-(k_fb @ x)[0] - kappa @ k_pre[:, 0], -50.0, 50.0))
        eff = a_d[n_s:, n_s:] @ eff + b_d[n_s:, 0] * u
        if n_delay:
            cmds.append(u)
            cmds.popleft()
        sol = solve_ivp(rhs, (k * ts, (k + 1) * ts), y, args=(u,), rtol=1e-8, atol=1e-10)
        y = sol.y[:, -1]
        if abs(y[0]) > 1.0:
            break
    return worst


def comparison(n: int, n_ivp: int, threads: int | None) -> dict[str, Any]:
    study = whipple_study()
    out: dict[str, Any] = {"study": "Whipple curve entry", "n": n, "n_solve_ivp": n_ivp}
    reset_peak()
    rust = montecarlo.run(study, n=n, rng=0, threads=threads, progress=False)
    out["rust_samples_per_second"] = rust.samples_per_second
    out["rust_peak_rss_mb"] = peak_mb()
    out["rust_invalid_draws"] = rust.invalid_draws

    segments = curve_entry_segments(STRAIGHT, CLOTHOID, RADIUS, "left", SPEED * (ARC_TIME + 6.0))
    bicycles = reference.bicycles_from_table(rust.table)
    riders = reference.riders_from_table(rust.table, _core.rider_defaults())
    reset_peak()
    start = time.perf_counter()
    ref = reference.run_batch(bicycles, riders, segments, SPEED, DURATION, DT, "rk4")
    elapsed = time.perf_counter() - start
    out["numpy_samples_per_second"] = n / elapsed
    out["numpy_peak_rss_mb"] = peak_mb()
    ok = rust.table["status"] == "completed"
    out["numpy_max_abs_difference"] = {
        name: float(np.max(np.abs(rust.table[name][ok] - ref[name][ok]), initial=0.0))
        for name in ("max_lateral_deviation", "peak_steer_torque", "peak_roll", "steady_roll")
    }

    if n_ivp > 0:
        path = reference.VectorPath(segments)
        reset_peak()
        start = time.perf_counter()
        worst = [solve_ivp_run(bicycles[i], riders[i], path) for i in range(n_ivp)]
        elapsed = time.perf_counter() - start
        out["solve_ivp_samples_per_second"] = n_ivp / elapsed
        out["solve_ivp_peak_rss_mb"] = peak_mb()
        out["solve_ivp_max_lateral_deviation_vs_rust"] = float(
            np.max(np.abs(np.array(worst) - rust.table["max_lateral_deviation"][:n_ivp]))
        )
        out["rust_over_solve_ivp"] = (
            out["rust_samples_per_second"] / out["solve_ivp_samples_per_second"]
        )
    out["rust_over_numpy"] = out["rust_samples_per_second"] / out["numpy_samples_per_second"]
    return out


def convergence(n1: int, n2: int, threads: int | None) -> dict[str, Any]:
    """The fall probability at n1 and n2 samples, for the Whipple study (whose
    riders, predicting over their delay on an exact model, do not fall: an
    estimate of zero with a shrinking interval), for it with prediction off
    (where most riders fall) and for the default study (the paper's setting,
    where some fall: an interval with two sides)."""
    out: dict[str, Any] = {}
    blind = whipple_study()
    blind["rider"]["prediction"] = False
    for label, study in [
        ("", whipple_study()),
        ("no_prediction_", blind),
        ("default_study_", montecarlo.default_study()),
    ]:
        fractions = []
        for n in (n1, n2):
            r = montecarlo.run(study, n=n, rng=2024, threads=threads, progress=False)
            f = r.fell_fraction()
            fractions.append(f)
            out[f"{label}fell_fraction_n{n}"] = {
                k: f[k] for k in ("estimate", "low", "high", "falls")
            }
            out[f"{label}samples_per_second_n{n}"] = r.samples_per_second
        change = abs(fractions[1]["estimate"] - fractions[0]["estimate"])
        half = 0.5 * (fractions[0]["high"] - fractions[0]["low"])
        out[f"{label}fell_fraction_change"] = change
        out[f"{label}converged_within_interval"] = bool(change < half)
    return out


def memory(n1: int, n2: int, threads: int | None) -> dict[str, Any]:
    study = whipple_study()
    study["simulation"] = {"integrator": "exact", "dt": 0.01}
    out: dict[str, Any] = {}
    for n in (n1, n2):
        reset_peak()
        before = peak_mb()
        r = montecarlo.run(study, n=n, rng=1, threads=threads, progress=False)
        table_mb = sum(c.nbytes for c in r.table.values()) / 2**20
        out[f"memory_n{n}"] = {
            "peak_rss_mb": peak_mb(),
            "rss_before_mb": before,
            "table_mb": table_mb,
            "samples_per_second": r.samples_per_second,
        }
    return out


def floors(n: int, threads: int | None) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for label, extra in [
        ("whipple_rk4_1ms", {"plant": "whipple", "simulation": {"integrator": "rk4"}}),
        ("detailed_rk4_1ms", {"plant": "detailed", "simulation": {"integrator": "rk4"}}),
        ("whipple_exact_10ms", {"plant": "whipple", "simulation": {"integrator": "exact"}}),
        ("detailed_exact_10ms", {"plant": "detailed", "simulation": {"integrator": "exact"}}),
    ]:
        study = {"manoeuvre": "curve_entry", "speed": SPEED, **extra}
        r = montecarlo.run(study, n=n, rng=3, threads=threads, progress=False)
        out[f"floor_{label}_samples_per_second"] = r.samples_per_second
    return out


def defaults(n: int, threads: int | None) -> dict[str, Any]:
    """Samples per second of the default study and of the former default (the
    Whipple study, RK4 at 1 ms), run one after the other in this process."""
    out: dict[str, Any] = {}
    for label, study in [("whipple_study", whipple_study()), ("default_study", None)]:
        r = montecarlo.run(study, n=n, rng=5, threads=threads, progress=False)
        out[f"{label}_samples_per_second"] = r.samples_per_second
        out[f"{label}_fell_fraction"] = r.fell_fraction()["estimate"]
    out["default_over_whipple_study"] = (
        out["default_study_samples_per_second"] / out["whipple_study_samples_per_second"]
    )
    return out


def nonlinear(n: int, threads: int | None) -> dict[str, Any]:
    """The default study on the nonlinear and the linear Whipple plants, same draws."""
    out: dict[str, Any] = {}
    for label, plant, simulation in [
        ("nonlinear_whipple_rk4_10ms", "nonlinear_whipple", None),
        ("nonlinear_extended_rk4_10ms", "nonlinear_extended", None),
        ("whipple_exact_10ms", "whipple", None),
        ("whipple_rk4_1ms", "whipple", {"integrator": "rk4"}),
    ]:
        study = montecarlo.default_study()
        study["plant"] = plant
        if simulation is not None:
            study["simulation"] = simulation
        r = montecarlo.run(study, n=n, rng=11, threads=threads, progress=False)
        out[f"{label}_samples_per_second"] = r.samples_per_second
        out[f"{label}_fell_fraction"] = r.fell_fraction()["estimate"]
    base = out["nonlinear_whipple_rk4_10ms_samples_per_second"]
    for label in ("nonlinear_extended_rk4_10ms", "whipple_exact_10ms", "whipple_rk4_1ms"):
        out[f"{label}_over_nonlinear"] = out[f"{label}_samples_per_second"] / base
    return out


def accuracy() -> dict[str, Any]:
    """Largest relative difference over the metrics of ``exact`` at the rider's
    sample time and of RK4 at 1 ms from RK4 at 0.5 ms, per plant and speed."""
    import bikerider
    from bikerider import paths
    from bikerider.rider import Rider
    from bikerider.simulate import simulate_metrics

    out: dict[str, Any] = {}
    ts = Rider().sample_time
    for plant in (bikerider.WhippleModel(), bikerider.DetailedModel()):
        for v in (3.0, 5.0, 7.0):
            m = paths.curve_entry(speed=v)
            runs = {
                key: simulate_metrics(plant, Rider(), m, dt=dt, integrator=kind).as_dict()
                for key, kind, dt in (
                    ("reference", "rk4", 0.0005),
                    ("exact", "exact", ts),
                    ("rk4", "rk4", 0.001),
                )
            }
            for key in ("exact", "rk4"):
                worst, where = 0.0, ""
                for name, ref in runs["reference"].items():
                    if isinstance(ref, bool) or not isinstance(ref, float):
                        continue
                    error = abs(runs[key][name] - ref) / max(abs(ref), 1e-300)
                    if ref != 0.0 and error > worst:
                        worst, where = error, name
                out[f"accuracy_{plant.name}_{v:g}_{key}"] = {"relative": worst, "metric": where}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000, help="samples of Rust and NumPy")
    parser.add_argument("--n-ivp", type=int, default=3, help="samples of solve_ivp")
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--convergence", type=int, nargs=2, metavar=("N1", "N2"))
    parser.add_argument("--memory", type=int, nargs=2, metavar=("N1", "N2"))
    parser.add_argument("--floors", type=int, nargs="?", const=200, metavar="N")
    parser.add_argument("--defaults", type=int, nargs="?", const=2000, metavar="N")
    parser.add_argument("--nonlinear", type=int, nargs="?", const=400, metavar="N")
    parser.add_argument("--accuracy", action="store_true")
    parser.add_argument("--skip-comparison", action="store_true")
    args = parser.parse_args()
    out: dict[str, Any] = {"cores": os.cpu_count(), "threads": args.threads}
    if not args.skip_comparison:
        out.update(comparison(args.n, args.n_ivp, args.threads))
    if args.floors:
        out.update(floors(args.floors, args.threads))
    if args.memory:
        out.update(memory(*args.memory, args.threads))
    if args.convergence:
        out.update(convergence(*args.convergence, args.threads))
    if args.defaults:
        out.update(defaults(args.defaults, args.threads))
    if args.nonlinear:
        out.update(nonlinear(args.nonlinear, args.threads))
    if args.accuracy:
        out.update(accuracy())
    print(json.dumps(out))


if __name__ == "__main__":
    main()
