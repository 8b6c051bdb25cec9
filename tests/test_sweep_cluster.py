"""A sweep on a cluster of separate processes: `dask scheduler` and two `dask worker` on loopback.

``run_sweep(..., scheduler=ADDRESS)`` stores every run, gives the table of the sweep's own
local cluster (but for where and how fast each run went), uses both worker processes, and
the processes are gone after the teardown. Self-contained: the start and stop code is here.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from fmu_switch.sweep import load_table, run_sweep

# columns that say where and how fast a run went, not what it gave
TIMING = ["elapsed", "worker"]
# every wait is generous (a machine 4x slower than this one, busy with other jobs); none is timed
START_TIMEOUT = 120.0   # s, for the scheduler file and for the workers to register
STOP_TIMEOUT = 30.0     # s, for a process to exit after SIGTERM (then SIGKILL)

SWEEP = """
name = "cluster"
scenario = "paper-fig5"
rate = 20000.0
t_end = 0.05

[grid]
b_t = { start = 5.0, stop = 1000.0, num = 12, log = true }
"""
RUNS = 12


def _dask() -> str:
    return str(Path(sys.executable).with_name("dask"))


def _tail(log: Path, n: int = 2000) -> str:
    try:
        return log.read_text(errors="replace")[-n:]
    except OSError:
        return ""


def start_scheduler(folder: Path) -> tuple[subprocess.Popen, str]:
    """A `dask scheduler` on 127.0.0.1 on a free port; (process, address from its scheduler file)."""
    sched_file, log = folder / "scheduler.json", folder / "scheduler.log"
    with open(log, "wb") as f:
        proc = subprocess.Popen([_dask(), "scheduler", "--host", "127.0.0.1", "--port", "0",
                                 "--no-dashboard", "--scheduler-file", str(sched_file)],
                                stdout=subprocess.DEVNULL, stderr=f)
    deadline = time.monotonic() + START_TIMEOUT
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"dask scheduler exited with {proc.returncode}:\n{_tail(log)}")
        try:
            return proc, json.loads(sched_file.read_text())["address"]
        except (OSError, ValueError, KeyError):   # not written yet, or half written
            time.sleep(0.1)
    proc.kill()
    proc.wait()
    raise RuntimeError(f"no scheduler file after {START_TIMEOUT:g} s:\n{_tail(log)}")


def start_worker(address: str, folder: Path, i: int) -> subprocess.Popen:
    """One single-threaded `dask worker` process without a nanny: its pid is the worker's."""
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED": "False"}
    with open(folder / f"worker-{i}.log", "wb") as f:
        return subprocess.Popen([_dask(), "worker", address, "--nthreads", "1", "--no-nanny",
                                 "--host", "127.0.0.1", "--no-dashboard",
                                 "--death-timeout", str(int(START_TIMEOUT)),
                                 "--local-directory", str(folder / f"worker-{i}")],
                                stdout=subprocess.DEVNULL, stderr=f, env=env)


def stop(procs: list[subprocess.Popen]) -> None:
    """SIGTERM, wait, SIGKILL what is left after STOP_TIMEOUT; all of ``procs`` at once."""
    for p in procs:
        if p.poll() is None:
            p.terminate()
    for p in procs:
        try:
            p.wait(timeout=STOP_TIMEOUT)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=STOP_TIMEOUT)


def stop_cluster(scheduler: subprocess.Popen | None, workers: list[subprocess.Popen]) -> None:
    """The workers first, and the scheduler once they are gone.

    SIGTERM to the scheduler while a worker is still closing can leave that worker waiting
    on a heartbeat to the closed scheduler (30 s connect timeout, then more): seen here in
    3 of 7 teardowns that signalled all three processes at once, in none of 10 with this order.
    """
    try:
        stop(workers)
    finally:
        if scheduler is not None:
            stop([scheduler])


@pytest.mark.slow
def test_sweep_on_a_dask_scheduler_and_two_worker_processes(tmp_path):
    """12 runs on `dask scheduler` + two `dask worker --nthreads 1` (loopback, subprocesses):
    all stored ok, the table equals `run_sweep(workers=1)`'s on the local cluster field by
    field but for elapsed and worker, the worker column names both worker processes, and
    after the teardown no process is left."""
    from distributed import Client

    path = tmp_path / "cluster.toml"
    path.write_text(SWEEP)
    sched, workers = None, []
    try:
        sched, address = start_scheduler(tmp_path)
        for i in range(2):
            workers.append(start_worker(address, tmp_path, i))
        with Client(address, timeout=f"{START_TIMEOUT:g}s") as c:
            try:
                c.wait_for_workers(2, timeout=START_TIMEOUT)
            except Exception:
                logs = "\n".join(_tail(tmp_path / f"worker-{i}.log") for i in range(2))
                raise AssertionError(f"the workers did not register:\n{logs}") from None
            seen = set(c.run(os.getpid).values())
        assert seen == {w.pid for w in workers}
        summary = run_sweep(path, tmp_path / "on-cluster", scheduler=address, progress=False)
    finally:
        stop_cluster(sched, workers)
    still = [p.args[1] for p in [sched, *workers] if p.poll() is None]
    assert not still, f"still running after the teardown: {still}"

    assert summary.planned == RUNS and summary.done + summary.skipped == RUNS and summary.failed == 0
    assert summary.workers == 2
    table = load_table(tmp_path / "on-cluster")
    assert len(table) == RUNS and (table["status"] == "ok").all()
    pids = {int(w.rsplit(":", 1)[1]) for w in table["worker"]}
    assert pids == {w.pid for w in workers}, (pids, [w.pid for w in workers])

    local = run_sweep(path, tmp_path / "local", workers=1, progress=False)
    assert local.done == RUNS and local.failed == 0
    pd.testing.assert_frame_equal(table.drop(columns=TIMING),
                                  load_table(tmp_path / "local").drop(columns=TIMING), check_exact=True)
