"""Time of ``fmu_switch.reproduce`` (``make demo``), with and without one BLAS thread.

Each repeat runs the whole reproduction (54 co-simulations at up to 100 kHz,
Theorem 1, claims, figures) in a fresh process, alternating two variants:

* ``shipped``: as the package runs it, BLAS limited to one thread around the
  small-matrix work (:mod:`fmu_switch.threads`);
* ``BLAS default``: the same with that limit switched off, numpy's and scipy's
  OpenBLAS at one thread per core (what the package did before).

Prints the reproduction time of each (median and range), their ratio, the
time per phase of the last shipped run, and the load average before and
after: absolute times here vary two- to fourfold with the machine's load, the
ratio of the two variants measured in one run much less.
Run: ``.venv/bin/python bench/bench_reproduce.py [--repeats 3]``; target 5 s.
"""

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

CHILD = r"""
import sys, time
from fmu_switch import threads
if sys.argv[1] == "off":                            # the limit switched off
    threads.small_matrix_work.__enter__ = lambda self: self
    threads.small_matrix_work.__exit__ = lambda self, *exc: False
from fmu_switch.reproduction import reproduce
t0 = time.perf_counter()
r = reproduce(sys.argv[2], progress=lambda line: print(line, file=sys.stderr))
print(f"SECONDS {r.seconds:.3f}")
"""


def one(variant: str, out: str) -> tuple[float, float, str]:
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", CHILD, variant, out], capture_output=True, text=True,
                          check=True)
    wall = time.perf_counter() - t0
    seconds = float(re.search(r"SECONDS ([0-9.]+)", proc.stdout).group(1))
    return seconds, wall, proc.stderr


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    load0 = os.getloadavg()
    times = {"shipped": [], "BLAS default": []}
    walls = {k: [] for k in times}
    log = ""
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeats):
            for variant, flag in (("shipped", "on"), ("BLAS default", "off")):
                s, w, err = one(flag, os.path.join(tmp, f"{flag}{i}"))
                times[variant].append(s)
                walls[variant].append(w)
                if flag == "on":
                    log = err
    load1 = os.getloadavg()
    print(f"machine: {os.cpu_count()} cores, load average {load0[0]:.2f} before, {load1[0]:.2f} after")
    print(f"{'variant':14s} {'reproduction [s]':>18s} {'range':>15s} {'process wall [s]':>17s}")
    for k in times:
        t = times[k]
        print(f"{k:14s} {statistics.median(t):18.2f} {min(t):7.2f}-{max(t):<7.2f} "
              f"{statistics.median(walls[k]):17.2f}")
    ratio = statistics.median(times["BLAS default"]) / statistics.median(times["shipped"])
    print(f"BLAS default / shipped: {ratio:.2f}x   (target: shipped <= 5 s of reproduction)")
    print("phases of the last shipped run:")
    for line in log.splitlines():
        if line.startswith("--"):
            print("  " + line)


if __name__ == "__main__":
    main()
