"""What a run inside a sweep costs against the same samples inside one long single run.

On one worker (no Dask: the task itself, :func:`fmu_switch.sweep.worker.run_batch`):
a batch of 125 paper-fig5 runs (b_t on a log grid 50..500, 20 kHz, 0.4 s:
8,000 samples each), its metrics and records included; against one
paper-fig5 run of 160,000 samples (t_end 8 s) on an open plant, its result
frame included, per 8,000 samples. Interleaved, several times; prints the
medians, their ratio and the batch's phases per run (lockstep
``prepare`` and ``loop``, and the rest: metrics, records). Target (issue 22):
ratio <= 1.0.
Run: ``.venv/bin/python bench/bench_sweep_run.py [--repeats 5]``.
"""

import argparse
import hashlib
import os
import statistics
import time

import numpy as np

from fmu_switch import lockstep
from fmu_switch.cosim import run
from fmu_switch.interface import reference_fmu
from fmu_switch.params import load_scenario
from fmu_switch.plant import PlantFMU
from fmu_switch.sweep.worker import run_batch


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--runs", type=int, default=125)
    args = ap.parse_args()
    path = reference_fmu("CompliantContact")
    data = path.read_bytes()
    fmu = {"digest": hashlib.sha256(data).hexdigest(), "name": path.name, "data": data, "mapping": None}
    base = load_scenario("paper-fig5")
    N = args.runs
    items = [(f"r{i}", {"b_t": float(b)}) for i, b in enumerate(np.geomspace(50, 500, N))]
    long_run = load_scenario("paper-fig5", overrides={"t_end": 8.0})      # 160,000 samples
    print(f"load before: {os.getloadavg()[0]:.2f}  {N} paper-fig5 runs of 8,000 samples as one task, against "
          f"one 160,000-sample run; {args.repeats} repeats, interleaved")
    run_batch(base, items[:4], fmu)                                        # warm: imports, compiled law
    sweep, single, phases = [], [], {"prepare": [], "loop": [], "metrics and records": []}
    with PlantFMU(path) as plant:
        run(long_run, plant)
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            run_batch(base, items, fmu)
            total = time.perf_counter() - t0
            sweep.append(total / N)
            tm = lockstep.timing
            phases["prepare"].append(tm["prepare"] / N)
            phases["loop"].append(tm["loop"] / N)
            phases["metrics and records"].append((total - tm["prepare"] - tm["loop"]) / N)
            t0 = time.perf_counter()
            run(long_run, plant)
            single.append((time.perf_counter() - t0) / 20)
    s, lg = statistics.median(sweep), statistics.median(single)
    print(f"run in a sweep task   median {s * 1e3:6.2f} ms ({min(sweep) * 1e3:.2f}-{max(sweep) * 1e3:.2f})")
    print(f"same samples, one run median {lg * 1e3:6.2f} ms ({min(single) * 1e3:.2f}-{max(single) * 1e3:.2f})")
    print(f"ratio sweep / single: {s / lg:.2f} (target <= 1.0)")
    print("sweep run, median per phase: " + ", ".join(f"{k} {statistics.median(v) * 1e3:.2f} ms"
                                                      for k, v in phases.items()))
    print(f"load after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
