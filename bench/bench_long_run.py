"""A long run, recorded in full and with ``output_interval``: peak memory and time side by side.

paper-fig2 at 100 kHz for 60 s (6e6 samples), each variant in a fresh process
(its peak resident memory is the process's ``ru_maxrss``), alternating:

* ``full``: every sample kept (``fmu_switch.simulate``'s default);
* ``thinned``: ``output_interval=1e-3`` (one row in 100 kept, the metrics of
  every sample computed as the run goes, :mod:`fmu_switch.recording`);
* ``streamed``: every sample written to a CSV as the run goes (``stream=``).

Prints per variant the median (and range) of the run's time and of the
process's peak memory, the ratio thinned / full of the medians, the
estimate :func:`fmu_switch.recording.full_record_bytes` makes of the full
record against what it took, and the load average before and after.
Targets (issue 22): thinned peak <= 200 MB, thinned time <= 1.1x full.
Run: ``.venv/bin/python bench/bench_long_run.py [--repeats 3] [--seconds 60]``.
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile

CHILD = r"""
import resource, sys, time
import fmu_switch as fs
variant, seconds, out = sys.argv[1], float(sys.argv[2]), sys.argv[3]
fs.simulate("paper-fig2", rate=10_000, t_end=0.05)           # imports and the compiled law, not timed
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
kw = {"full": {}, "thinned": {"output_interval": 1e-3}, "streamed": {"stream": out}}[variant]
t0 = time.perf_counter()
df = fs.simulate("paper-fig2", rate=100_000, t_end=seconds, **kw)
dt = time.perf_counter() - t0
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
m = fs.run_metrics(df)
print(f"RESULT {dt:.4f} {peak * 1024} {base * 1024} {len(df)} {m.peak_force!r} {m.contact_losses}")
"""


def one(variant: str, seconds: float, out: str) -> tuple:
    proc = subprocess.run([sys.executable, "-c", CHILD, variant, str(seconds), out], capture_output=True,
                          text=True, check=True)
    line = next(ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT"))
    dt, peak, base, rows, peak_force, losses = line.split()[1:]
    return float(dt), int(peak), int(base), int(rows), peak_force, int(losses)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=60.0, help="run length [s] at 100 kHz")
    args = ap.parse_args()
    from fmu_switch.recording import full_record_bytes
    print(f"load before: {os.getloadavg()[0]:.2f}  paper-fig2, 100 kHz, {args.seconds:g} s "
          f"({args.seconds * 1e5:.3g} samples), {args.repeats} repeats, one fresh process each")
    got: dict = {v: [] for v in ("full", "thinned", "streamed")}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeats):
            for v in got:
                got[v].append(one(v, args.seconds, os.path.join(tmp, "run.csv")))
    for v, rows in got.items():
        t = [r[0] for r in rows]
        mem = [r[1] / 1e6 for r in rows]
        print(f"{v:9s} time median {statistics.median(t):6.2f} s ({min(t):.2f}-{max(t):.2f}), peak memory "
              f"median {statistics.median(mem):7.1f} MB ({min(mem):.1f}-{max(mem):.1f}), {rows[0][3]} rows kept, "
              f"peak F_e {float(rows[0][4]):.6g} N, {rows[0][5]} contact losses")
    same = {(r[4], r[5]) for rows in got.values() for r in rows}
    print(f"metrics of every sample equal in all variants: {len(same) == 1}")
    med = {v: statistics.median(r[0] for r in rows) for v, rows in got.items()}
    print(f"ratio thinned / full time: {med['thinned'] / med['full']:.2f} (target <= 1.1); "
          f"streamed / full: {med['streamed'] / med['full']:.2f}")
    full = got["full"][0]
    est = full_record_bytes(int(round(args.seconds * 1e5)), 3)
    print(f"full record: estimate {est / 1e6:.0f} MB, took {(full[1] - full[2]) / 1e6:.0f} MB above the "
          f"process's {full[2] / 1e6:.0f} MB before the run")
    print(f"load after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
