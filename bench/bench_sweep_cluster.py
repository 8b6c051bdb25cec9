"""Sweep throughput on a cluster of separate processes: ``dask scheduler`` and 1, 2 or 4 ``dask worker``.

Each measurement starts, on loopback, a ``dask scheduler`` (``--host 127.0.0.1
--port 0 --scheduler-file F --no-dashboard``; the address is read from F) and N
``dask worker`` processes (each ``--nthreads 1 --nworkers 1 --no-dashboard``,
with ``DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False`` as the sweep's own
cluster sets), waits until the scheduler sees the N workers
(``Client.wait_for_workers``), warms them with a small sweep (imports, the FMU
opened on every worker), then runs the sweep with
``run_sweep(..., scheduler=ADDRESS)`` into a fresh output folder and tears the
processes down (workers first, then the scheduler; SIGKILL after 30 s). Only
one cluster is alive at a time. The sweep: ``paper-fig5`` at 20 kHz, t_end 0.4
s, a log grid of b_t x k_t (600 runs by default, ``--runs``), batches chosen
automatically as a sweep does (about four per worker). The reference line is
the project's own local cluster, ``run_sweep(..., workers=2)`` without a
scheduler (its scheduler runs in this process; it is started by the call, so
its workers open the FMU within the measured time, once each). The kinds take
turns within each repetition (rotated from one repetition to the next), so
drift in the machine's load hits each alike.

What is measured: the steady rate, ``SweepSummary.rate`` = runs / (first
submission -> last result stored), cluster start and warm-up excluded; the
median of ``--repeat`` repetitions and its ratio to 1 worker. Next to it, the
cores busy during the ``run_sweep`` call (CPU seconds / wall seconds, from
psutil) of the workers, of the scheduler process and of this process (client,
plan, store writes), and the workers' CPU per run.

What 2 cores allow: one run is one single-threaded process's work, so 2
workers can at best double the rate of 1, and 4 worker processes on 2 cores
cannot go beyond that 2x either: they share the two cores (worker cores <= 2),
and the scheduler and this process take their share of the same cores. The 4
worker line measures what oversubscription costs (context switches, the
scheduler's extra messages); more than 2 cores are needed to see 4 workers
scale. On a machine shared with other jobs the ratios are lower than the cores
allow; ``uptime`` is printed before and after for that reason.

Checks, printed: every sweep stored every planned run (``done + skipped ==
planned``, ``failed == 0``, every row ``ok``), its table names as many worker
processes as were started, the tables (``load_table`` minus ``elapsed`` and
``worker``) are equal across worker counts and the local cluster, and no
started process is left after the teardown. The exit status is 1 if a check
fails.

Run: ``.venv/bin/python bench/bench_sweep_cluster.py [--runs 600] [--repeat 3] [--workers 1,2,4]
[--rate 20000] [--t-end 0.4]``.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd
import psutil
from distributed import Client

from fmu_switch.sweep import load_table, run_sweep

DASK = str(Path(sys.executable).with_name("dask"))
TIMING = ["elapsed", "worker"]       # where and how fast a run went, not what it gave
START_TIMEOUT = 120.0                # s: scheduler file, workers registering
STOP_TIMEOUT = 30.0                  # s: exit after SIGTERM, then SIGKILL
#: every process this benchmark started (psutil.Process: is_running() is safe against pid reuse)
STARTED: list[psutil.Process] = []

SWEEP = """\
name = "{name}"
scenario = "paper-fig5"
rate = {rate!r}
t_end = {t_end!r}

[grid]
b_t = {{ start = 5.0, stop = 1000.0, num = {n_b}, log = true }}
k_t = {{ start = 5e3, stop = 5e5, num = {n_k}, log = true }}
"""


def grid_for(runs: int) -> tuple[int, int]:
    """(b_t points, k_t points) of about ``runs`` runs, 3:2 (600 -> 30 x 20)."""
    n_k = max(1, round(math.sqrt(runs / 1.5)))
    return max(1, round(runs / n_k)), n_k


def write_sweep(folder: Path, name: str, n_b: int, n_k: int, rate: float, t_end: float) -> Path:
    path = folder / f"{name}.toml"
    path.write_text(SWEEP.format(name=name, rate=float(rate), t_end=float(t_end), n_b=n_b, n_k=n_k))
    return path


def cpu_s(procs) -> float:
    """User + system CPU seconds of ``procs`` so far."""
    total = 0.0
    for p in procs:
        try:
            t = p.cpu_times()
            total += t.user + t.system
        except psutil.NoSuchProcess:
            pass
    return total


def _tail(log: Path, n: int = 2000) -> str:
    try:
        return log.read_text(errors="replace")[-n:]
    except OSError:
        return ""


def _stop(procs: list[subprocess.Popen]) -> None:
    """SIGTERM to all of ``procs``, wait, SIGKILL what is left after STOP_TIMEOUT."""
    for p in procs:
        if p.poll() is None:
            p.terminate()
    for p in procs:
        try:
            p.wait(timeout=STOP_TIMEOUT)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=STOP_TIMEOUT)


class DaskProcesses:
    """``dask scheduler`` + ``n`` single-threaded ``dask worker`` processes on 127.0.0.1.

    A context manager: whatever happens inside (or while starting), the processes
    are terminated and waited for on the way out. The children run in a session
    of their own, so a Ctrl-C reaches only this process, which then closes them
    in order: the workers (nannies, which close their worker processes) first,
    the scheduler after them (SIGTERM to both at once can leave a closing worker
    waiting 30 s and more on a heartbeat to the closed scheduler). Should this
    process be killed outright, the scheduler exits after 10 idle minutes
    (``--idle-timeout``) and the workers after it (``--death-timeout``).
    """

    def __init__(self, n: int, folder: Path):
        self.n, self.folder = n, folder
        self.scheduler: subprocess.Popen | None = None
        self.nannies: list[subprocess.Popen] = []
        self.workers: list[psutil.Process] = []     # the worker processes under the nannies
        self.address = ""

    def __enter__(self) -> "DaskProcesses":
        try:
            self._start()
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _popen(self, argv: list[str], log: Path, env=None) -> subprocess.Popen:
        with open(log, "wb") as f:
            p = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=f,
                                 env=env, start_new_session=True)
        STARTED.append(psutil.Process(p.pid))
        return p

    def _start(self) -> None:
        sched_file, log = self.folder / "scheduler.json", self.folder / "scheduler.log"
        self.scheduler = self._popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0",
                                      "--scheduler-file", str(sched_file), "--no-dashboard",
                                      "--idle-timeout", "600s"], log)
        deadline = time.monotonic() + START_TIMEOUT
        while not self.address:
            if self.scheduler.poll() is not None:
                raise RuntimeError(f"dask scheduler exited with {self.scheduler.returncode}:\n{_tail(log)}")
            if time.monotonic() > deadline:
                raise RuntimeError(f"no scheduler file after {START_TIMEOUT:g} s:\n{_tail(log)}")
            try:
                self.address = json.loads(sched_file.read_text())["address"]
            except (OSError, ValueError, KeyError):      # not written yet, or half written
                time.sleep(0.05)
        env = {**os.environ, "DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED": "False"}
        for i in range(self.n):
            self.nannies.append(self._popen(
                [DASK, "worker", self.address, "--nthreads", "1", "--nworkers", "1", "--no-dashboard",
                 "--host", "127.0.0.1", "--death-timeout", "60s",
                 "--local-directory", str(self.folder / f"worker-{i}")],
                self.folder / f"worker-{i}.log", env))
        with Client(self.address, timeout=f"{START_TIMEOUT:g}s") as c:
            try:
                c.wait_for_workers(self.n, timeout=START_TIMEOUT)
            except Exception:
                logs = "\n".join(_tail(self.folder / f"worker-{i}.log") for i in range(self.n))
                raise RuntimeError(f"{self.n} workers did not register in {START_TIMEOUT:g} s:\n{logs}") from None
            pids = sorted(c.run(os.getpid).values())
        self.workers = [psutil.Process(pid) for pid in pids]
        STARTED.extend(self.workers)

    def close(self) -> None:
        # the nannies' worker processes, also those not yet registered
        for p in self.nannies:
            try:
                STARTED.extend(psutil.Process(p.pid).children(recursive=True))
            except psutil.NoSuchProcess:
                pass
        try:
            _stop(self.nannies)
        finally:
            if self.scheduler is not None:
                _stop([self.scheduler])
        for p in STARTED:           # a worker process its nanny did not take down
            try:
                if p.is_running():
                    p.kill()
                    p.wait(timeout=STOP_TIMEOUT)
            except psutil.NoSuchProcess:
                pass


def left_behind() -> list[str]:
    out = []
    for p in STARTED:
        try:
            if p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                out.append(f"{p.pid} {' '.join(p.cmdline()[1:3])}")
        except psutil.NoSuchProcess:
            pass
    return out


def one_sweep(kind, base: Path, sweep: Path, warm: dict) -> dict:
    """One measurement of ``kind`` (a worker count, or "local"): summary, table, CPU."""
    out = Path(tempfile.mkdtemp(dir=base, prefix="out-"))
    if kind == "local":
        # its workers (and their CPU) live inside the call, which also starts the cluster: no CPU figures
        s = run_sweep(sweep, out, workers=2, progress=False)
        return {"summary": s, "table": load_table(out), "started": 2,
                "cores": (math.nan,) * 3, "cpu_run": math.nan}
    folder = Path(tempfile.mkdtemp(dir=base, prefix=f"cluster{kind}-"))
    with DaskProcesses(kind, folder) as cl:
        for _ in range(3):          # warm-up: until every worker has run a task (opened the FMU)
            w_out = Path(tempfile.mkdtemp(dir=base, prefix="warm-"))
            run_sweep(warm[kind], w_out, scheduler=cl.address, progress=False)
            if load_table(w_out)["worker"].nunique() == kind:
                break
        sched, me = [psutil.Process(cl.scheduler.pid)], psutil.Process()
        c0 = (cpu_s(cl.workers), cpu_s(sched), cpu_s([me]))
        t0 = time.perf_counter()
        s = run_sweep(sweep, out, scheduler=cl.address, progress=False)
        wall = time.perf_counter() - t0
        c1 = (cpu_s(cl.workers), cpu_s(sched), cpu_s([me]))
    used = [b - a for a, b in zip(c0, c1)]
    return {"summary": s, "table": load_table(out), "started": kind, "call": wall,
            "cores": tuple(u / wall for u in used), "cpu_run": used[0] / max(s.done, 1)}


def uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "load average: " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def _exit_on_sigterm(signum, frame):
    raise SystemExit(128 + signum)      # run the finally blocks: the processes are closed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=600, help="about this many runs (a b_t x k_t grid)")
    ap.add_argument("--repeat", type=int, default=3, help="repetitions; the median is printed")
    ap.add_argument("--workers", default="1,2,4", help="worker process counts, comma separated")
    ap.add_argument("--rate", type=float, default=20000.0, help="controller rate [Hz]")
    ap.add_argument("--t-end", type=float, default=0.4, dest="t_end", help="end time [s]")
    args = ap.parse_args()
    counts = sorted({int(x) for x in args.workers.split(",")})
    if not counts or counts[0] < 1 or args.runs < 1 or args.repeat < 1:
        ap.error("--workers, --runs and --repeat must be >= 1")
    signal.signal(signal.SIGTERM, _exit_on_sigterm)
    logging.getLogger("distributed").setLevel(logging.ERROR)
    n_b, n_k = grid_for(args.runs)
    planned = n_b * n_k
    kinds = [*counts, "local"]
    up0 = uptime()
    res: dict = {k: [] for k in kinds}
    with tempfile.TemporaryDirectory(prefix="bench_sweep_cluster-") as tmp:
        base = Path(tmp)
        sweep = write_sweep(base, "cluster", n_b, n_k, args.rate, args.t_end)
        warm = {n: write_sweep(base, f"warm{n}", 4 * n, 1, args.rate, args.t_end) for n in counts}  # 4 runs a worker
        for r in range(args.repeat):      # each cluster is torn down inside one_sweep, whatever happens
            for kind in kinds[r % len(kinds):] + kinds[:r % len(kinds)]:
                res[kind].append(one_sweep(kind, base, sweep, warm))
    left = left_behind()
    up1 = uptime()

    # checks
    stored_ok, workers_ok, diffs = True, True, []
    ref = res[counts[0]][0]["table"].drop(columns=TIMING)
    for kind in kinds:
        for m in res[kind]:
            s, t = m["summary"], m["table"]
            stored_ok &= (s.planned == planned and s.done + s.skipped == planned and s.failed == 0
                          and len(t) == planned and bool((t["status"] == "ok").all()))
            workers_ok &= t["worker"].nunique() == m["started"]
            try:
                pd.testing.assert_frame_equal(t.drop(columns=TIMING), ref, check_exact=True)
            except AssertionError as exc:
                diffs.append(f"{kind}: {str(exc).splitlines()[0]}")

    med = {k: statistics.median(m["summary"].rate for m in res[k]) for k in kinds}
    one = med[counts[0]] if counts[0] == 1 else math.nan
    print(f"sweep on dask scheduler + dask worker processes (loopback): {planned} runs (b_t {n_b} x k_t {n_k}) "
          f"of paper-fig5 at {args.rate:g} Hz, t_end {args.t_end:g} s, batches automatic; "
          f"median of {args.repeat} repeats, {os.cpu_count()} cores")
    print(f"  uptime before: {up0}")
    print(f"  uptime after:  {up1}")
    hdr = (f"  {'cluster':<30} {'workers':>7} {'runs/s (median)':>15} {'all repeats':>22} {'ratio to 1':>10} "
           f"{'worker cores':>12} {'sched cores':>11} {'this proc cores':>15} {'worker CPU ms/run':>17}")
    print(hdr)

    def f(x, fmt):
        return "-" if isinstance(x, float) and math.isnan(x) else format(x, fmt)

    for kind in kinds:
        ms = res[kind]
        rates = [m["summary"].rate for m in ms]
        cores = [statistics.median(m["cores"][i] for m in ms) for i in range(3)]
        label, n = ("run_sweep(workers=2), local", 2) if kind == "local" else ("dask scheduler + dask worker", kind)
        sched = f(cores[1], ".2f")
        print(f"  {label:<30} {n:>7} {med[kind]:>15.1f} {', '.join(f'{r:.1f}' for r in rates):>22} "
              f"{f(med[kind] / one, '.2f'):>10} {f(cores[0], '.2f'):>12} {sched:>11} {f(cores[2], '.2f'):>15} "
              f"{f(1e3 * statistics.median(m['cpu_run'] for m in ms), '.2f'):>17}")
    share = statistics.median(m["summary"].wall / m["call"] for k in counts for m in res[k])
    print(f"  (ideal on {os.cpu_count()} cores: ratio <= {min(max(counts), os.cpu_count() or 1):d}.00 whatever the "
          f"worker count; cores = CPU s / wall s of the whole run_sweep call, of which the timed sweep is "
          f"{100 * share:.0f} % (median); the rest: connect, plan, store, close)")
    n_tables = sum(len(v) for v in res.values())
    print("  checks:")
    print(f"    every sweep stored all {planned} runs ok (done + skipped == planned, failed 0): "
          f"{'yes' if stored_ok else 'NO'}")
    print(f"    each table names as many worker processes as were started: {'yes' if workers_ok else 'NO'}")
    print("    tables equal across worker counts and the local cluster (all columns but elapsed, worker): "
          + ("yes" if not diffs else "NO") + f", {n_tables} tables of {ref.shape[0]} rows x {ref.shape[1]} columns"
          + "".join(f"\n      {d}" for d in diffs))
    print(f"    processes left after the teardown: {', '.join(left) if left else 'none'} "
          f"(of {len({p.pid for p in STARTED})} started)")
    if not (stored_ok and workers_ok and not diffs and not left):
        sys.exit(1)


if __name__ == "__main__":
    main()
