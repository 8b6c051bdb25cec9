"""The 1,000-run wrist sweep, this tree against an earlier revision of it, interleaved.

``fmu-switch sweep examples/sweeps/fig5-wrist.toml`` (paper-fig5, 40 x 25 wrist
grid, 20 kHz, t_end 0.4 s: 8 million run-steps) into a fresh store, on the
same local cluster size, alternately with this tree's package and with the
package of an earlier checkout (``--baseline DIR``, e.g. made with ``git
worktree add /tmp/base <rev>``), several times. Printed per side: the median
of the sweep's own "ran 1000 runs in X s" (first submission to last result
stored) and of the whole command's wall time (cluster start included), and
the ratios. Both sides run on the same machine state, so the ratio is what
to compare; the load average is printed.

Run: ``.venv/bin/python bench/bench_sweep_baseline.py --baseline /tmp/base [--repeats 3]``.
"""

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SWEEP = ROOT / "examples" / "sweeps" / "fig5-wrist.toml"
RAN = re.compile(r"ran (\d+) runs \((\d+) failed\) in ([0-9.]+) s on (\d+) workers")


def one_sweep(src: Path, workers: int) -> tuple[float, float]:
    """(seconds of runs, seconds of wall) of one sweep with the package in ``src``."""
    env = dict(os.environ, PYTHONPATH=str(src))
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "fmu_switch.cli", "sweep", str(SWEEP), "--out", out,
               "--workers", str(workers), "--quiet"]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - t0
    m = RAN.search(proc.stdout + proc.stderr)
    if proc.returncode != 0 or m is None:
        raise SystemExit(f"sweep with {src} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}")
    if int(m.group(2)):
        raise SystemExit(f"sweep with {src}: {m.group(2)} runs failed")
    return float(m.group(3)), wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", required=True, type=Path, help="checkout of the earlier revision")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    sides = {"this tree": ROOT / "src", "baseline": args.baseline.resolve() / "src"}
    if not (sides["baseline"] / "fmu_switch").is_dir():
        raise SystemExit(f"--baseline {args.baseline}: no src/fmu_switch there")
    load0 = os.getloadavg()[0]
    runs = {k: [] for k in sides}
    walls = {k: [] for k in sides}
    for _ in range(args.repeats):
        for name, src in sides.items():
            r, w = one_sweep(src, args.workers)
            runs[name].append(r)
            walls[name].append(w)
    load1 = os.getloadavg()[0]
    rev = subprocess.run(["git", "-C", str(args.baseline), "rev-parse", "--short", "HEAD"],
                         capture_output=True, text=True).stdout.strip() or "?"
    print(f"1,000-run wrist sweep (fig5-wrist.toml), {args.workers} workers, {os.cpu_count()} cores, "
          f"load average {load0:.2f} before, {load1:.2f} after; median of {args.repeats}, interleaved")
    print(f"  {'side':22s} {'runs [s]':>9s} {'wall [s]':>9s}")
    for name in sides:
        label = f"{name} ({rev})" if name == "baseline" else name
        print(f"  {label:22s} {statistics.median(runs[name]):9.2f} {statistics.median(walls[name]):9.2f}")
    print(f"  speed-up of the runs: {statistics.median(runs['baseline']) / statistics.median(runs['this tree']):.2f}x, "
          f"of the whole command: {statistics.median(walls['baseline']) / statistics.median(walls['this tree']):.2f}x "
          "(target: runs >= 5x)")


if __name__ == "__main__":
    main()
