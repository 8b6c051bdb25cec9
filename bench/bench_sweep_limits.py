"""How fast a sweep too large to plan is refused, and what a dry run costs, side by side.

* the issue's 1e10-run grid: two explicit lists of 1e5 values (a 2.2 MB sweep file),
  ``fmu-switch sweep FILE --out DIR`` in a fresh process: exit 2 with its count;
* the same refusal from a 2-line file (``{start, stop, num = 100000}`` twice);
* ``--dry-run`` of the 1,000-run wrist sweep (count, estimate; nothing written).

Prints the median wall time of ``--repeats`` fresh processes (interpreter start-up
included) and the exit status. Run: ``.venv/bin/python bench/bench_sweep_limits.py``.
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CLI = [sys.executable, "-m", "fmu_switch.cli"]


def timed(argv, repeats):
    times, rc = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        rc = subprocess.run(CLI + argv, capture_output=True).returncode
        times.append(time.perf_counter() - t0)
    return statistics.median(times), rc


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    d = Path(tempfile.mkdtemp())
    vals = ", ".join(f"{10 + i * 1e-3:.6f}" for i in range(100_000))
    big = d / "huge.toml"
    big.write_text(f'scenario = "paper-fig5"\n[grid]\nb_t = [{vals}]\nk_t = [{vals}]\n')
    small = d / "huge-ranges.toml"
    small.write_text('scenario = "paper-fig5"\n[grid]\nb_t = { start = 10, stop = 1000, num = 100000 }\n'
                     'k_t = { start = 1e4, stop = 1e6, num = 100000 }\n')
    wrist = Path(__file__).resolve().parents[1] / "examples" / "sweeps" / "fig5-wrist.toml"
    print(f"2 cores, load average {os.getloadavg()[0]:.2f}; medians of {args.repeats} fresh processes")
    t_help, _ = timed(["--help"], args.repeats)
    print(f"{'case':<58} {'exit':>4} {'median s':>9}")
    print(f"{'fmu-switch --help (interpreter and parser start-up)':<58} {0:>4} {t_help:>9.3f}")
    for label, argv in ((f"1e10 runs, explicit lists ({big.stat().st_size / 1e6:.1f} MB file)",
                         ["sweep", str(big), "--out", str(d / "o1")]),
                        ("1e10 runs, {start, stop, num} ranges", ["sweep", str(small), "--out", str(d / "o2")]),
                        ("--dry-run of the 1,000-run wrist sweep",
                         ["sweep", str(wrist), "--out", str(d / "o3"), "--dry-run"])):
        t, rc = timed(argv, args.repeats)
        print(f"{label:<58} {rc:>4} {t:>9.3f}")
    print("nothing written:", not any((d / o).exists() for o in ("o1", "o2", "o3")))


if __name__ == "__main__":
    main()
