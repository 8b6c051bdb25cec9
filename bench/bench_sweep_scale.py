"""A million-run sweep: time to the first result, the client's memory, throughput; resume; report.

Side by side in one run (fresh processes of ``fmu-switch``, paper-fig5 at 20 kHz,
0.4 s runs, 2 local workers):

* **plan**: the issue's 1e6-run grid (b_t x k_t, 1000 x 1000) against the same
  grid at 200 x 200 (4e4 runs): seconds from the process start to the first run
  stored, the client process's peak resident memory (``VmHWM`` of the CLI
  process; the workers are other processes), and the steady throughput (runs
  stored per second between 5 s after the first result and the end of the
  window). Each sweep is killed (SIGKILL to its process group) after
  ``--window`` seconds of results.
* **resume**: the killed 1e6-run sweep started again into its store: time to
  its first new result and its client's peak memory (the plan is read back a
  page at a time, not into memory).
* **report**: ``fmu-switch sweep-report`` of a store of 1e6 stored runs
  (``tests/sweep_tools.py``: the finished runs' records of the 4e4-run sweep
  under the 1e6-run plan; a report's cost is its rows) against one of 4e4 runs: wall time and peak memory.

Targets (issue 27): 1e6-run plan, client peak <= 200 MB and first result <= 10 s,
throughput not below the small plan's; report of 1e6 runs <= 30 s and <= 300 MB.

Run: ``.venv/bin/python bench/bench_sweep_scale.py [--window 30]``.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from sweep_tools import count_rows, replicate_store  # noqa: E402  (the tests' store helpers)
CLI = [sys.executable, "-m", "fmu_switch.cli"]
SWEEP = """
name = "scale"
scenario = "paper-fig5"
rate = 20000
t_end = 0.4
[grid]
b_t = {{ start = 20, stop = 300, num = {n}, log = true }}
k_t = {{ start = 1e4, stop = 2e5, num = {n}, log = true }}
"""


def _status(pid: int, key: str) -> float:
    """``VmHWM`` / ``VmRSS`` of a process [MB] (0 once it is gone)."""
    try:
        text = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return 0.0
    if f"{key}:" not in text:            # a process that has exited (a zombie until it is waited for)
        return 0.0
    return int(text.split(f"{key}:")[1].split()[0]) / 1e3


def watch_sweep(path: Path, out: Path, window: float) -> dict:
    """Start ``fmu-switch sweep``, follow its store, kill it ``window`` s after the first result."""
    before = count_rows(out / "results.sqlite")
    t0 = time.perf_counter()
    proc = subprocess.Popen([*CLI, "sweep", str(path), "--out", str(out), "--workers", "2", "--quiet"],
                            start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    first, samples, peak = None, [], 0.0
    try:
        while proc.poll() is None:
            time.sleep(0.2)
            peak = max(peak, _status(proc.pid, "VmHWM"))
            n = count_rows(out / "results.sqlite") - before
            now = time.perf_counter() - t0
            if n > 0 and first is None:
                first = now
            if first is not None:
                samples.append((now, n))
                if now > first + window:
                    break
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
    steady = [(t, n) for t, n in samples if t >= (first or 0) + 5.0]
    rate = (steady[-1][1] - steady[0][1]) / (steady[-1][0] - steady[0][0]) if len(steady) > 1 else float("nan")
    return {"first": first, "peak": peak, "rate": rate, "stored": samples[-1][1] if samples else 0}


def timed_report(out: Path) -> tuple[float, float]:
    """Wall time [s] and peak memory [MB] of ``fmu-switch sweep-report OUT`` in a fresh process."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(["/usr/bin/time", "-f", "%M", *CLI, "sweep-report", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    _, err = proc.communicate()
    if proc.returncode:
        raise SystemExit(f"sweep-report failed: {err}")
    return time.perf_counter() - t0, int(err.strip().splitlines()[-1]) / 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--window", type=float, default=30.0, help="seconds of results before each sweep is killed")
    args = ap.parse_args()
    d = Path(tempfile.mkdtemp(prefix="bench_sweep_scale_"))
    print(f"uptime: {os.popen('uptime').read().strip()}")
    rows = []
    for n in (200, 1000):
        path = d / f"grid{n}.toml"
        path.write_text(SWEEP.format(n=n))
        r = watch_sweep(path, d / f"out{n}", args.window)
        rows.append((f"{n * n:,} runs", r))
    resumed = watch_sweep(d / "grid1000.toml", d / "out1000", min(args.window, 15.0))
    rows.append(("1,000,000 runs, resumed", resumed))
    print(f"\n{'sweep':<26} {'first result [s]':>17} {'client peak [MB]':>17} {'steady runs/s':>14}")
    for name, r in rows:
        print(f"{name:<26} {r['first'] or float('nan'):>17.2f} {r['peak']:>17.1f} {r['rate']:>14.1f}")
    small, big = rows[0][1], rows[1][1]
    print(f"throughput 1e6 / 4e4 plan: {big['rate'] / small['rate']:.2f}; "
          f"targets: first result <= 10 s ({'met' if big['first'] <= 10 else 'NOT met'}), "
          f"client peak <= 200 MB ({'met' if big['peak'] <= 200 else 'NOT met'})")
    # the report of stores of 1e4 and 1e6 stored runs (records of the 1e4 sweep's finished runs)
    from fmu_switch.sweep import load_sweep
    print()
    for n in (200, 1000):
        store = d / f"synth{n}"
        t0 = time.perf_counter()
        replicate_store(d / "out200", load_sweep(d / f"grid{n}.toml"), store)
        built = time.perf_counter() - t0
        wall, peak = timed_report(store)
        print(f"sweep-report of {n * n:>9,} stored runs: {wall:6.2f} s, peak {peak:6.1f} MB "
              f"(store built in {built:.0f} s)")
    print(f"targets for 1e6: <= 30 s ({'met' if wall <= 30 else 'NOT met'}), <= 300 MB "
          f"({'met' if peak <= 300 else 'NOT met'})")
    print(f"uptime: {os.popen('uptime').read().strip()}")


if __name__ == "__main__":
    main()
