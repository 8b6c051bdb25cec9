"""The 1,000-run wrist sweep, this tree against an earlier revision of it, interleaved.

``fmu-switch sweep examples/sweeps/fig5-wrist.toml`` (paper-fig5, 40 x 25 wrist
grid, 20 kHz, t_end 0.4 s: 8 million run-steps) into a fresh store, on the
same local cluster size, alternately with this tree's package and with the
package of an earlier checkout (``--baseline DIR``, e.g. made with ``git
worktree add /tmp/base <rev>``), several times. Printed per side: the median
of the sweep's own "ran 1000 runs in X s" (first submission to last result
stored) and of the whole command's wall time (cluster start included), and
the ratios; and, without Dask, one worker's task (the sweep's first 125 runs
as one ``run_batch``, in a fresh process of each side: per run, its first and
its steady cost). Both sides run on the same machine state, so the ratio is
what to compare; the load average is printed. ``--controller REF`` runs the
same sweep with a law of yours (``controller = REF`` in the sweep file), e.g.
the impedance law of ``examples/custom_law/impedance.py``.

Run: ``.venv/bin/python bench/bench_sweep_baseline.py --baseline /tmp/base [--repeats 3]
[--controller examples/custom_law/impedance.py:impedance_law()]``.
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


def sweep_file(controller: str | None, folder: Path) -> Path:
    """fig5-wrist.toml, or a copy of it with ``controller = ...`` (a file path made absolute)."""
    if controller is None:
        return SWEEP
    where, _, name = controller.partition(":")
    if where.endswith(".py"):
        where = str(Path(where).resolve())
    text = SWEEP.read_text().replace("\n[grid]", f'\ncontroller = "{where}:{name}"\n\n[grid]', 1)
    path = folder / "sweep.toml"
    path.write_text(text)
    return path


def one_sweep(src: Path, workers: int, sweep: Path) -> tuple[float, float]:
    """(seconds of runs, seconds of wall) of one sweep with the package in ``src``."""
    env = dict(os.environ, PYTHONPATH=str(src))
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "fmu_switch.cli", "sweep", str(sweep), "--out", out,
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


# one worker's task, in a fresh process of either side: the sweep's first 125 runs as one
# batch (run_batch, what a Dask worker runs), warm-up first, then the median of 3
WORKER_TASK = r"""
import hashlib, statistics, sys, time
from pathlib import Path
from fmu_switch.sweep import load_sweep
from fmu_switch.sweep.worker import run_batch
from fmu_switch.interface import reference_fmu
spec = load_sweep(sys.argv[1])
items = [(str(i), p) for i, p in enumerate(spec.points())][:125]
path = Path(reference_fmu("CompliantContact"))
data = path.read_bytes()
fmu = {"digest": hashlib.sha256(data).hexdigest(), "name": path.name, "data": data, "mapping": None}
t0 = time.perf_counter()
run_batch(spec.scenario, items, fmu, spec.switch_on, spec.controller)
first = time.perf_counter() - t0
ts = []
for _ in range(3):
    t0 = time.perf_counter()
    run_batch(spec.scenario, items, fmu, spec.switch_on, spec.controller)
    ts.append(time.perf_counter() - t0)
print(first / len(items), statistics.median(ts) / len(items))
"""


def worker_task(src: Path, sweep: Path) -> tuple[float, float]:
    """(first, steady) seconds per run of one 125-run batch in a fresh process with ``src``'s package."""
    env = dict(os.environ, PYTHONPATH=str(src))
    proc = subprocess.run([sys.executable, "-c", WORKER_TASK, str(sweep)], env=env, capture_output=True,
                          text=True)
    if proc.returncode != 0:
        raise SystemExit(f"worker task with {src} failed:\n{proc.stderr[-2000:]}")
    first, steady = map(float, proc.stdout.split()[-2:])
    return first, steady


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", required=True, type=Path, help="checkout of the earlier revision")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--controller", help="a law of yours, as a sweep file's controller = ...")
    args = ap.parse_args()
    folder = Path(tempfile.mkdtemp())
    sweep = sweep_file(args.controller, folder)
    sides = {"this tree": ROOT / "src", "baseline": args.baseline.resolve() / "src"}
    if not (sides["baseline"] / "fmu_switch").is_dir():
        raise SystemExit(f"--baseline {args.baseline}: no src/fmu_switch there")
    load0 = os.getloadavg()[0]
    runs = {k: [] for k in sides}
    walls = {k: [] for k in sides}
    task = {k: [] for k in sides}
    for _ in range(args.repeats):
        for name, src in sides.items():
            r, w = one_sweep(src, args.workers, sweep)
            runs[name].append(r)
            walls[name].append(w)
            task[name].append(worker_task(src, sweep))
    load1 = os.getloadavg()[0]
    rev = subprocess.run(["git", "-C", str(args.baseline), "rev-parse", "--short", "HEAD"],
                         capture_output=True, text=True).stdout.strip() or "?"
    law = f", controller {args.controller}" if args.controller else ""
    print(f"1,000-run wrist sweep (fig5-wrist.toml{law}), {args.workers} workers, {os.cpu_count()} cores, "
          f"load average {load0:.2f} before, {load1:.2f} after; median of {args.repeats}, interleaved")
    print(f"  {'side':22s} {'runs [s]':>9s} {'wall [s]':>9s} {'task ms/run':>12s} {'first task':>11s}")
    for name in sides:
        label = f"{name} ({rev})" if name == "baseline" else name
        first = statistics.median(f for f, _ in task[name])
        steady = statistics.median(s for _, s in task[name])
        print(f"  {label:22s} {statistics.median(runs[name]):9.2f} {statistics.median(walls[name]):9.2f} "
              f"{1e3 * steady:12.2f} {1e3 * first:11.2f}")
    ratio = (statistics.median(s for _, s in task["baseline"]) / statistics.median(s for _, s in task["this tree"]))
    print(f"  one worker's 125-run task (run_batch in one process, no Dask): {ratio:.2f}x faster")
    print(f"  speed-up of the runs: {statistics.median(runs['baseline']) / statistics.median(runs['this tree']):.2f}x, "
          f"of the whole command: {statistics.median(walls['baseline']) / statistics.median(walls['this tree']):.2f}x "
          + ("" if args.controller else "(target: runs >= 5x)"))


if __name__ == "__main__":
    main()
