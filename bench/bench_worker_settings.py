"""The 1,000-run wrist sweep on 2 workers: Dask's worker defaults against the sweep's settings, interleaved.

``fmu_switch.sweep.runner.worker_settings`` turns off Dask's statistical
profiler on the sweep's own local cluster: every 10 ms it takes the GIL from
a lockstep batch's Python loop, and with every core busy the hand-over waits
for a core. Each round starts a fresh 2-worker local cluster of each kind in
turn and runs ``examples/sweeps/fig5-wrist.toml`` (paper-fig5, 1,000 runs, 20
kHz, 0.4 s) into a fresh store, recording each task's compute time from
Dask's task stream. Printed per kind: the median task, the median sweep
(first submission to last result stored) and the ratios; compare ratios, which
come from one run on one machine state (the load average is printed).

Run: ``.venv/bin/python bench/bench_worker_settings.py [--repeats 4]``.
"""

import argparse
import contextlib
import logging
import os
import statistics
import tempfile
from pathlib import Path

from distributed import Client, LocalCluster, get_task_stream

from fmu_switch.sweep import load_sweep, run_sweep
from fmu_switch.sweep.runner import worker_settings

SWEEP = Path(__file__).resolve().parents[1] / "examples" / "sweeps" / "fig5-wrist.toml"
KINDS = {"Dask defaults": contextlib.nullcontext, "sweep settings": worker_settings}


def one_sweep(spec, settings) -> tuple[float, float]:
    """(median task [s], sweep [s]) on a fresh 2-worker cluster started under ``settings``."""
    with settings():
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                               silence_logs=logging.ERROR)
    client = Client(cluster)
    try:
        with tempfile.TemporaryDirectory() as out, get_task_stream(client) as stream:
            summary = run_sweep(spec, out, client=client, progress=False)
    finally:
        client.close()
        cluster.close()
    tasks = [s["stop"] - s["start"] for t in stream.data for s in t["startstops"] if s["action"] == "compute"]
    return statistics.median(tasks), summary.wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=4)
    args = ap.parse_args()
    spec = load_sweep(SWEEP)
    load0 = os.getloadavg()[0]
    task = {k: [] for k in KINDS}
    sweep = {k: [] for k in KINDS}
    for _ in range(args.repeats):
        for name, settings in KINDS.items():
            t, w = one_sweep(spec, settings)
            task[name].append(t)
            sweep[name].append(w)
    print(f"1,000-run wrist sweep (fig5-wrist.toml), 2 workers, {os.cpu_count()} cores, load average "
          f"{load0:.2f} before, {os.getloadavg()[0]:.2f} after; median of {args.repeats}, interleaved")
    print(f"  {'workers':16s} {'task [s]':>9s} {'sweep [s]':>10s}  sweeps")
    for name in KINDS:
        print(f"  {name:16s} {statistics.median(task[name]):9.3f} {statistics.median(sweep[name]):10.2f}  "
              + ", ".join(f"{w:.2f}" for w in sweep[name]))
    r_task = statistics.median(task["sweep settings"]) / statistics.median(task["Dask defaults"])
    r_sweep = statistics.median(sweep["sweep settings"]) / statistics.median(sweep["Dask defaults"])
    print(f"  sweep settings / Dask defaults: task {r_task:.2f}x, sweep {r_sweep:.2f}x")


if __name__ == "__main__":
    main()
