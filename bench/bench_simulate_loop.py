"""``fmu_switch.simulate`` called in a loop on a short run: the cost of a call, and where it goes.

``simulate("paper-fig2", rate=10000, t_end=0.05)`` (500 samples), in one
process, interleaved call by call:

* ``shipped``: as the package runs it; the open plant of the call before is
  reused (:meth:`fmu_switch.plant.PlantFMU.borrowed`);
* ``no plant reuse``: the same with the pool kept empty (``POOL_SIZE = 0``:
  every call extracts, reads and loads its FMU, as before).

In blocks of 20 calls of each, alternating.

Prints the median and range per call of each, their ratio, and the phases
of the shipped call (median): the lockstep loop's ``prepare``, ``loop`` and
``frames`` (:data:`fmu_switch.lockstep.timing`) and the rest (scenario file,
the arm check, provenance, the pool). Target (issue 22): shipped <= 3 ms a call.
Run: ``.venv/bin/python bench/bench_simulate_loop.py [--calls 200]``.
"""

import argparse
import os
import statistics
import time

import fmu_switch as fs
from fmu_switch import lockstep
from fmu_switch import plant as plant_module


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=200)
    args = ap.parse_args()
    print(f"load before: {os.getloadavg()[0]:.2f}  simulate('paper-fig2', rate=10000, t_end=0.05), "
          f"{args.calls} calls each, in alternating blocks of 20")
    fs.simulate("paper-fig2", rate=10_000, t_end=0.05)            # imports, the compiled law
    times = {"shipped": [], "no plant reuse": []}
    phases = {"prepare": [], "loop": [], "frames": [], "rest": []}
    size = plant_module.POOL_SIZE
    block = 20                 # calls of one variant in a row (a call right after the other variant's
    for _ in range(args.calls // block):        # 13 ms of FMU loading finds its caches cold)
        for variant in [v for v in times for _ in range(block)]:
            shipped = variant == "shipped"
            # the other variant's calls see an empty pool of their own that keeps nothing
            kept = None if shipped else dict(plant_module._POOL)
            if not shipped:
                plant_module._POOL.clear()
            plant_module.POOL_SIZE = size if shipped else 0
            t0 = time.perf_counter()
            fs.simulate("paper-fig2", rate=10_000, t_end=0.05)
            dt = time.perf_counter() - t0
            if kept is not None:
                plant_module._POOL.update(kept)
            times[variant].append(dt)
            if variant == "shipped":
                tm = lockstep.timing
                for k in ("prepare", "loop", "frames"):
                    phases[k].append(tm[k])
                phases["rest"].append(dt - tm["prepare"] - tm["loop"] - tm["frames"])
    plant_module.POOL_SIZE = size
    med = {}
    for variant, ts in times.items():
        med[variant] = statistics.median(ts)
        q = statistics.quantiles(ts, n=10)
        print(f"{variant:15s} median {med[variant] * 1e3:6.2f} ms a call (10-90 %: {q[0] * 1e3:.2f}-"
              f"{q[-1] * 1e3:.2f})")
    print(f"ratio no plant reuse / shipped: {med['no plant reuse'] / med['shipped']:.1f} (target: shipped <= 3 ms)")
    print("shipped call, median per phase: " + ", ".join(
        f"{k} {statistics.median(v) * 1e3:.2f} ms" for k, v in phases.items()))
    print(f"load after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
