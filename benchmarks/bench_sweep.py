"""Sweep throughput on Dask: runs per second with 1 and 2 workers, scaling, memory per worker.

The runs are Monte Carlo draws of ``paper_square`` shortened to 60 s (added
mass within +-5 %, so every run is distinct and costs about the same), made
by :func:`uvms_pin.study.sweep` on a ``distributed.LocalCluster`` of single
threaded worker processes, with the table written to ``runs.parquet`` as in
a real study. Each worker is warmed up first (numba's cache, the robot), so
the figures are the steady state; the start-up is reported on its own.

Reports, as medians of the repeats:

* runs per second with 1 and 2 workers, and the scaling efficiency
  ``rate(2) / (2 rate(1))``;
* the median time of one run on its worker, loading included (the table's
  ``wall_time``), against which the sweep's own overhead shows;
* the CPU time of one run on its worker (the workers' own CPU clocks over
  the timed sweeps): what a run costs on a core of its own, whatever else
  the machine is doing; and the share of a core this process (the client,
  its bookkeeping and the local scheduler) keeps busy;
* the resident memory of each worker after the runs (MB);
* a sizing for 10,000 runs worked out from those figures.

The machine is shared and noisy (the load average is printed): compare
medians, not single runs.

Usage: python benchmarks/bench_sweep.py [--runs N] [--repeats N]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import tempfile
import time

import numpy as np

from uvms_pin.study import sweep, worker_stats

SCENARIO = "paper_square"
DURATION = 60.0
STUDY_RUNS = 10_000


def spec(runs: int, seed: int) -> dict:
    """``runs`` Monte Carlo runs of the shortened square run."""
    return {
        "sweep": {"scenario": SCENARIO, "duration": DURATION, "samples": runs, "seed": seed},
        "random": {"model.added_mass_scale": {"uniform": [0.95, 1.05]}},
    }


def warm_cluster(workers: int, stack: contextlib.ExitStack):
    """A local cluster of ``workers`` processes, each warmed up (numba's cache, the robot), and its start-up time."""
    from distributed import Client, LocalCluster

    start = time.perf_counter()
    cluster = stack.enter_context(
        LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0")
    )
    client = stack.enter_context(Client(cluster))
    sweep(spec(2 * workers, seed=10_000), scheduler=cluster.scheduler_address, progress=False)
    return cluster, client, time.perf_counter() - start


def timed_sweep(cluster, client, runs: int, seed: int) -> dict:
    """One sweep of ``runs`` runs into a fresh directory.

    Returns its rate, its runs' wall times and the workers' CPU time per run.
    """
    before = sum(s["cpu"] for s in client.run(worker_stats).values())
    with tempfile.TemporaryDirectory() as out:
        began, own = time.perf_counter(), time.process_time()
        table = sweep(spec(runs, seed=seed), scheduler=cluster.scheduler_address, out=out, progress=False)
        wall, own = time.perf_counter() - began, time.process_time() - own
        rate, own = runs / wall, own / wall
    assert set(table["status"]) == {"ok"}, table["status"].unique()
    cpu = (sum(s["cpu"] for s in client.run(worker_stats).values()) - before) / runs
    return {"rate": rate, "run_times": list(table["wall_time"]), "cpu": cpu, "client": own}


def measure(runs: int, repeats: int) -> dict:
    """Both clusters side by side, their sweeps interleaved so that the machine's other load falls on both alike."""
    figures = {1: {"sweeps": []}, 2: {"sweeps": []}}
    with (
        contextlib.redirect_stdout(io.StringIO()),
        contextlib.ExitStack() as stack,
    ):  # each sweep prints its dashboard's address
        clusters = {workers: warm_cluster(workers, stack) for workers in figures}
        for repeat in range(repeats):
            for workers, (cluster, client, _) in clusters.items():
                figures[workers]["sweeps"].append(timed_sweep(cluster, client, runs, seed=repeat))
        for workers, (cluster, client, startup) in clusters.items():
            sweeps = figures[workers]["sweeps"]
            figures[workers].update(
                startup=startup,
                rates=[s["rate"] for s in sweeps],
                rate=float(np.median([s["rate"] for s in sweeps])),
                run_time=float(np.median([t for s in sweeps for t in s["run_times"]])),
                cpu=float(np.median([s["cpu"] for s in sweeps])),
                client=float(np.median([s["client"] for s in sweeps])),
                memory=[s["rss"] / 2**20 for s in client.run(worker_stats).values()],
            )
    return figures


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=16, help="runs per timed sweep (default 16)")
    parser.add_argument("--repeats", type=int, default=5, help="timed sweeps per worker count (default 5)")
    args = parser.parse_args(argv)

    load = os.getloadavg()[0]
    figures = measure(args.runs, args.repeats)
    one, two = figures[1], figures[2]
    efficiency = two["rate"] / (2 * one["rate"])
    memory = float(np.median(one["memory"] + two["memory"]))
    cpu = float(np.median([one["cpu"], two["cpu"]]))
    print(
        f"{SCENARIO} shortened to {DURATION:g} s, "
        f"{args.runs} runs per sweep, medians of {args.repeats} sweeps each, table written as it goes"
    )
    print(
        f"  load average over the last minute: {load:.2f} before, "
        f"{os.getloadavg()[0]:.2f} after, on {os.cpu_count()} cores"
    )
    for workers, f in figures.items():
        print(
            f"  {workers} worker{'s' if workers > 1 else ''}: {f['rate']:.2f} runs/s "
            f"({', '.join(f'{r:.2f}' for r in f['rates'])}); "
            f"one run {f['run_time']:.2f} s wall, {f['cpu']:.2f} s CPU on its worker; "
            f"start-up and warm-up {f['startup']:.1f} s; "
            f"memory {', '.join(f'{m:.0f}' for m in f['memory'])} MB per worker"
        )
    print(f"  scaling efficiency, 2 workers against 1: {efficiency:.0%}")
    client = float(np.median([one["client"], two["client"]]))
    print(f"  the client and the local scheduler (this process) kept {client:.0%} of a core busy, beside the workers")
    scaling = min(efficiency, 1.0)  # a measured gain above 1 is noise: never extrapolate it
    print(f"  sizing: {STUDY_RUNS:,} runs = {STUDY_RUNS * cpu / 3600:.1f} worker-hours at {cpu:.2f} s of CPU per run;")
    for workers in (10, 50, 100):
        print(
            f"    on {workers} workers at {scaling:.0%} efficiency: "
            f"{STUDY_RUNS * cpu / (workers * scaling) / 60:.0f} min, "
            f"{workers * memory / 1024:.1f} GB of worker memory"
        )
    return {
        "rate_1": one["rate"],
        "rate_2": two["rate"],
        "efficiency": efficiency,
        "memory_mb": memory,
        "cpu_per_run": cpu,
    }


if __name__ == "__main__":
    main()
