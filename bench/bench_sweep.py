"""Sweep throughput on Dask with 1 and 2 workers, side by side, and memory per worker.

The same sweep (``paper-fig5`` over a log grid of b_t, default 120 runs at
20 kHz, t_end 0.4 s) runs into a fresh store on a local cluster of 1 and of 2
single-threaded worker processes (started as the sweep's own, with
``worker_settings``), interleaved, several times. Both clusters
are started and warmed up (imports, FMU opened) first, so the figures are the
steady-state rate: runs / (first submission -> last result stored). Printed:
the median runs/s of each, the ratio, the in-process serial rate (the same
runs on one PlantFMU, no Dask) and the resident memory (RSS) of each worker
process after the runs, next to a fresh worker's.

Run: ``.venv/bin/python bench/bench_sweep.py [--runs 120] [--rate 20000] [--repeats 3] [--batch 0]``.
On a machine shared with other jobs the ratio is lower than the cores allow;
the load average is printed for that reason.
"""

import argparse
import logging
import os
import statistics
import tempfile
import time

import psutil
from distributed import Client, LocalCluster

from fmu_switch.plant import PlantFMU, reference_fmu
from fmu_switch.sweep import run_one, run_sweep, sweep_from_dict
from fmu_switch.sweep.runner import worker_settings


def rss_mb() -> float:
    """Resident memory of this process [MB] (run on the workers)."""
    return psutil.Process().memory_info().rss / 2**20


def cpu_s() -> float:
    """CPU time (user + system) of this process so far [s] (run on the workers)."""
    t = psutil.Process().cpu_times()
    return t.user + t.system


def spec_for(runs: int, rate: float, t_end: float, batch: int = 0):
    doc = {"name": "bench", "scenario": "paper-fig5", "rate": rate, "t_end": t_end,
           "grid": {"b_t": {"start": 5.0, "stop": 1000.0, "num": runs, "log": True}}}
    if batch:
        doc["batch"] = batch        # else automatic: about four lockstep batches per worker
    return sweep_from_dict(doc)


def serial_rate(spec) -> float:
    pts = spec.points()
    with PlantFMU(reference_fmu("CompliantContact")) as plant:
        run_one(spec.scenario_for(pts[0]), plant)  # warm
        t0 = time.perf_counter()
        for p in pts:
            run_one(spec.scenario_for(p), plant)
        return len(pts) / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=120)
    ap.add_argument("--rate", type=float, default=20000.0)
    ap.add_argument("--t-end", type=float, default=0.4, dest="t_end")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--batch", type=int, default=0, help="runs per task (0: automatic, as a sweep chooses)")
    args = ap.parse_args()
    logging.getLogger("distributed").setLevel(logging.ERROR)
    spec = spec_for(args.runs, args.rate, args.t_end, args.batch)
    counts = (1, 2)
    clusters, clients, fresh = {}, {}, {}
    for n in counts:
        with worker_settings():             # as the sweep's own cluster (no statistical profiler)
            clusters[n] = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                       dashboard_address=":0", silence_logs=logging.ERROR)
        clients[n] = Client(clusters[n])
        fresh[n] = clients[n].run(rss_mb)
        with tempfile.TemporaryDirectory() as d:  # warm-up: imports and the FMU on every worker
            run_sweep(spec_for(4 * n, args.rate, args.t_end), d, client=clients[n], progress=False)
    rates = {n: [] for n in counts}
    shares = {n: [] for n in counts}   # CPU seconds the workers got per wall second
    cpu_per_run = {n: [] for n in counts}
    main_share = {n: [] for n in counts}  # this process: client, scheduler, store writes
    for _ in range(args.repeats):
        for n in counts:
            with tempfile.TemporaryDirectory() as d:
                c0, m0 = clients[n].run(cpu_s), cpu_s()
                s = run_sweep(spec, d, client=clients[n], progress=False)
                c1, m1 = clients[n].run(cpu_s), cpu_s()
                main_share[n].append((m1 - m0) / s.wall)
                assert s.done == args.runs and s.failed == 0
                rates[n].append(s.rate)
                used = sum(c1[w] - c0[w] for w in c0)
                shares[n].append(used / s.wall / n)
                cpu_per_run[n].append(used / s.done)
    after = {n: clients[n].run(rss_mb) for n in counts}
    serial = serial_rate(spec)
    for n in counts:
        clients[n].close()
        clusters[n].close()

    med = {n: statistics.median(rates[n]) for n in counts}
    print(f"sweep of {args.runs} runs of paper-fig5 at {args.rate:g} Hz, t_end {args.t_end:g} s, "
          f"batch {args.batch or 'automatic'}, {args.repeats} repeats, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"  {'workers':>8} {'runs/s (median)':>16} {'all repeats':>24} {'CPU share':>10} "
          f"{'CPU ms/run':>11}")
    for n in counts:
        print(f"  {n:>8} {med[n]:>16.1f} {', '.join(f'{r:.1f}' for r in rates[n]):>24} "
              f"{statistics.median(shares[n]):>10.2f} {1e3 * statistics.median(cpu_per_run[n]):>11.1f}")
    print(f"  ratio 2 workers / 1 worker: {med[2] / med[1]:.2f} (ideal 2.00); best repeats "
          f"{max(rates[2]) / max(rates[1]):.2f}")
    print("  (CPU share: CPU seconds each worker got per wall second; below 1 the cores were "
          "busy with other jobs)")
    print("  scheduler + client + store (this process), CPU share: "
          + ", ".join(f"{n} workers {statistics.median(main_share[n]):.2f}" for n in counts))
    print(f"  in-process serial (no Dask, one PlantFMU): {serial:.1f} runs/s; "
          f"1 worker reaches {100 * med[1] / serial:.0f} % of it")
    for n in counts:
        f = ", ".join(f"{v:.0f}" for v in fresh[n].values())
        a = ", ".join(f"{v:.0f}" for v in after[n].values())
        print(f"  RSS per worker ({n} workers): fresh {f} MB, after the runs {a} MB")


if __name__ == "__main__":
    main()
