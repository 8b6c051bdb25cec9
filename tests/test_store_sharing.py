"""A store that several processes reach: a second writer is refused by name, `--join` shares
the remaining runs of the same sweep (each run stored once), a killed writer's lock is stale,
and the report says when the store holds runs outside its plan."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest
from sweep_tools import count_rows, paced_law

from fmu_switch.sweep import ResultStore, load_sweep, load_table, run_sweep, sweep_report

CLI = [sys.executable, "-m", "fmu_switch.cli"]
TIMING = ["elapsed", "worker"]
SWEEP = """
name = "{name}"
scenario = "paper-fig2"
rate = 2000.0
t_end = 0.1
batch = 1
controller = "{law}"
[grid]
b_f = {{ start = 1.0, stop = 10000.0, num = {n}, log = true }}
k_p = [2000.0, 4000.0, 6000.0]
"""


def _files(tmp_path, name="shared", n=40, pause=0.05):
    """A sweep of 3 n runs whose runs take at least 4 x ``pause`` each (200 samples, a pause every 50)."""
    path = tmp_path / f"{name}.toml"
    path.write_text(SWEEP.format(name=name, n=n, law=paced_law(tmp_path, pause, every=50)))
    return path


def _start(path, out, *extra):
    return subprocess.Popen([*CLI, "sweep", str(path), "--out", str(out), "--workers", "1", "--quiet", *extra],
                            start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _writers(out) -> int:
    return count_rows(out / "results.sqlite", "writers")


def _wait(cond, timeout=300.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not cond():
        time.sleep(0.05)
    assert cond()


@pytest.mark.slow
def test_a_busy_store_refuses_a_second_writer_and_joins_the_same_sweep(tmp_path):
    path = _files(tmp_path)
    other = _files(tmp_path, "other", n=10, pause=0.0)
    out = tmp_path / "out"
    a = _start(path, out)
    try:
        _wait(lambda: _writers(out) == 1)
        b = subprocess.run([*CLI, "sweep", str(path), "--out", str(out), "--workers", "1", "--quiet"],
                           capture_output=True, text=True, timeout=300)
        assert b.returncode == 2
        assert (f"is being written by sweep `shared` (pid {a.pid} on " in b.stderr
                and "`--join` to share its remaining runs" in b.stderr and "Traceback" not in b.stderr)
        c = subprocess.run([*CLI, "sweep", str(other), "--out", str(out), "--workers", "1", "--join", "--quiet"],
                           capture_output=True, text=True, timeout=300)
        assert c.returncode == 2 and "a different sweep definition" in c.stderr
        j = _start(path, out, "--join")
        out_a, err_a = a.communicate(timeout=600)
        out_j, err_j = j.communicate(timeout=600)
    finally:
        for p in (a,):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
    assert a.returncode == 0 and j.returncode == 0, (err_a, err_j)
    ran = [int(o.split("ran ")[1].split()[0]) for o in (out_a, out_j) if "ran " in o]
    assert sum(ran) == 120 and len(ran) == 2 and min(ran) > 0          # both worked, no run twice
    with ResultStore(out) as store:
        assert store.count() == 120 and not store.writers()
        assert store.db.execute("SELECT COUNT(*) FROM claims").fetchone() == (0,)
    # the same sweep in one process, without the pauses (which change no number, only the run ids)
    whole = tmp_path / "whole"
    (tmp_path / "ref").mkdir()
    run_sweep(load_sweep(_files(tmp_path / "ref", n=40, pause=0.0)), whole, workers=1, progress=False)
    cols = [c for c in load_table(whole) if c not in (*TIMING, "run_id")]
    pd.testing.assert_frame_equal(load_table(out)[cols], load_table(whole)[cols])


def test_a_killed_writers_lock_is_stale(tmp_path):
    path = _files(tmp_path, n=40, pause=0.002)
    out = tmp_path / "out"
    a = _start(path, out)
    _wait(lambda: _writers(out) == 1)
    os.killpg(a.pid, signal.SIGKILL)
    a.wait(timeout=60)
    assert _writers(out) == 1                  # its row is left behind by kill -9
    s = run_sweep(load_sweep(path), out, workers=1, progress=False)
    assert s.done + s.skipped == 120 and s.failed == 0
    with ResultStore(out) as store:
        assert store.count() == 120 and not store.writers()


def test_the_report_names_the_stored_runs_outside_its_plan(tmp_path):
    out = tmp_path / "out"
    first, second = _files(tmp_path, "first", n=4, pause=0.0), _files(tmp_path, "second", n=2, pause=0.0)
    run_sweep(load_sweep(first), out, workers=1, progress=False)
    run_sweep(load_sweep(second), out, workers=1, progress=False)
    rep = sweep_report(out)
    with ResultStore(out) as store:
        outside = store.count() - store.stored_in_plan()
    # 12 runs, then 6 of which 6 are shared (b_f = 1 and 1e4 at each k_p): 6 stored runs outside the plan
    assert (outside, len(rep.table)) == (6, 6)
    assert f"the store also holds {outside:,} runs that are not in this plan" in rep.text
    assert len(load_table(out, plan_only=False)) == len(rep.table) + outside
