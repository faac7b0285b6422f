"""Monte Carlo studies on a Dask cluster the test starts itself: the same numbers
as the local run, also when a worker process is killed in the middle."""

from __future__ import annotations

import os
import signal
import threading
import time

import numpy as np
import pytest

from bikerider import montecarlo

distributed = pytest.importorskip("distributed")

STUDY = {
    "manoeuvre": {"kind": "curve_entry", "straight": 4.0, "clothoid": 4.0, "arc_time": 3.0},
    "simulation": {"dt": 0.005, "integrator": "rk4"},
    "rider": {
        "perception_delay": {"uniform": [0.05, 0.4]},
        "neuromuscular_frequency": {"uniform": [15.0, 40.0]},
        "motor_noise": {"uniform": [0.0, 0.05]},
    },
    "bicycle": {"mass": {"uniform": [-0.1, 0.1]}},
}


def same(a: montecarlo.MonteCarloResult, b: montecarlo.MonteCarloResult) -> None:
    assert a.table.keys() == b.table.keys()
    for name, column in a.table.items():
        other = b.table[name]
        if column.dtype.kind == "f":
            assert column.tobytes() == other.tobytes(), name
        else:
            np.testing.assert_array_equal(column, other, err_msg=name)


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


def test_dask_gives_the_local_numbers(client):
    local = montecarlo.run(STUDY, n=24, rng=5, chunk_size=5, threads=1, progress=False)
    remote = montecarlo.run(STUDY, n=24, rng=5, chunk_size=5, threads=1, executor=client)
    assert remote.complete
    same(local, remote)


def test_a_killed_worker_does_not_change_the_numbers(client):
    n, chunk = 160, 4
    local = montecarlo.run(STUDY, n=n, rng=9, chunk_size=chunk, threads=1, progress=False)
    pids = client.run(os.getpid)
    victim = sorted(pids.values())[0]
    killed_at: list[float] = []

    def kill() -> None:
        os.kill(victim, signal.SIGKILL)
        killed_at.append(time.perf_counter())

    # The local run above takes about as long as the remote one will; kill a
    # worker a fifth of the way in.
    timer = threading.Timer(0.2 * local.elapsed, kill)
    timer.start()
    try:
        remote = montecarlo.run(
            STUDY, n=n, rng=9, chunk_size=chunk, threads=1, executor=client, progress=False
        )
    finally:
        timer.cancel()
    finished_at = time.perf_counter()
    assert killed_at and killed_at[0] < finished_at, "the worker was not killed mid-study"
    assert remote.complete
    same(local, remote)


def test_a_chunk_takes_its_workers_share_of_the_cores(monkeypatch):
    # No oversubscription: a worker running k chunks at once gives each its
    # cores / k threads (a Dask worker's nthreads), one on any other executor.
    from concurrent.futures import ThreadPoolExecutor

    seen: list[int | None] = []
    real = montecarlo._run_chunk

    def spy(study, seed, start, stop, threads, histories, decimate):
        seen.append(threads)
        return real(study, seed, start, stop, threads, histories, decimate)

    monkeypatch.setattr(montecarlo, "_run_chunk", spy)
    with ThreadPoolExecutor(2) as pool:
        montecarlo.run(STUDY, n=4, rng=1, chunk_size=2, executor=pool)
    assert seen == [1, 1]
    seen.clear()
    with distributed.Client(
        processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None
    ) as local:
        montecarlo.run(STUDY, n=4, rng=1, chunk_size=2, executor=local)
    assert seen == [max(1, (os.cpu_count() or 1) // 2)] * 2
    seen.clear()
    with ThreadPoolExecutor(2) as pool:
        montecarlo.run(STUDY, n=4, rng=1, chunk_size=2, executor=pool, threads=2)
    assert seen == [2, 2]
