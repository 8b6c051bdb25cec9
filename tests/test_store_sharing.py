"""A store that several processes reach: a second writer is refused by name, `--join` shares
the remaining runs of the same sweep (each run stored once), a killed writer's lock is stale,
and a store holds several named sweeps that the report shows side by side."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest
from sweep_tools import count_rows, paced_law

from fmu_switch.sweep import ResultStore, SweepFileError, load_sweep, load_table, run_sweep, sweep_report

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


def _store_counts(out, sweep):
    """Runs per status of one sweep's plan, counted in SQL (pending: planned, not stored)."""
    import sqlite3
    with sqlite3.connect(out / "results.sqlite") as db:
        return dict(db.execute("SELECT COALESCE(r.status, 'pending'), COUNT(*) FROM plan p LEFT JOIN runs r "
                               "ON r.run_id = p.run_id WHERE p.sweep = ? GROUP BY 1", (sweep,)).fetchall())


def test_two_named_sweeps_share_a_store_and_are_reported_side_by_side(tmp_path):
    """Two sweeps of different names into one folder keep both plans; a run they share is stored and
    run once; the report shows both (its counts the store's) and never leaves stored runs out."""
    from fmu_switch.sweep import sweep_reports
    out = tmp_path / "out"
    first, second = _files(tmp_path, "first", n=4, pause=0.0), _files(tmp_path, "second", n=2, pause=0.0)
    a = run_sweep(load_sweep(first), out, workers=1, progress=False)
    b = run_sweep(load_sweep(second), out, workers=1, progress=False)
    # 12 runs, then 6 of which 6 are shared (b_f = 1 and 1e4 at each k_p): none run again
    assert (a.done, b.done, b.skipped) == (12, 0, 6)
    with ResultStore(out) as store:
        assert store.sweep_names() == ["first", "second"] and store.count() == 12
        store.select("second")
        assert store.outside() == (6, 0)       # the first sweep's other 6 runs, none in no plan
    with pytest.raises(SweepFileError, match=r"holds 2 sweeps \(`first`, `second`\): name one with --sweep NAME"):
        sweep_report(out)
    with pytest.raises(SweepFileError, match=r"sweep `third` is not in .*; allowed: `first`, `second`"):
        load_table(out, sweep="third")
    rep = sweep_report(out, sweep="second")
    assert len(rep.table) == 6 and dict(rep.status) == _store_counts(out, "second") == {"ok": 6}
    assert "the store also holds 6 runs of its other sweeps (`first`)" in rep.text
    over = sweep_reports(out)
    assert list(over.table.index) == ["first", "second"]
    for name, runs in (("first", 12), ("second", 6)):
        assert over.table.loc[name, "runs"] == runs == sum(_store_counts(out, name).values())
        assert over.table.loc[name, "ok"] == _store_counts(out, name)["ok"]
        ct = over.reports[name].confusion
        assert over.table.loc[name, "certified & bouncing"] == ct.loc["certified", "bouncing"]
        assert (out / "report" / name / "summary.txt").is_file()
    pd.testing.assert_frame_equal(over.reports["second"].confusion, rep.confusion)
    # the command line: every sweep without --sweep, one with it
    r = subprocess.run([*CLI, "sweep-report", str(out)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and "2 sweeps side by side" in r.stdout and "--- sweep `second` ---" in r.stdout
    r = subprocess.run([*CLI, "sweep-report", str(out), "--sweep", "thrid"], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 2 and "sweep `thrid` is not in" in r.stderr and "Traceback" not in r.stderr


def test_an_edited_sweep_is_planned_anew_and_its_old_runs_are_named(tmp_path):
    """The same name with another definition replans that sweep; the runs only the old one had stay
    stored, and the report says so (in no plan), with load_table(plan_only=False) reading them all."""
    out = tmp_path / "out"
    path = _files(tmp_path, "edited", n=4, pause=0.0)
    run_sweep(load_sweep(path), out, workers=1, progress=False)
    path.write_text(path.read_text().replace("num = 4", "num = 2"))
    run_sweep(load_sweep(path), out, workers=1, progress=False)
    rep = sweep_report(out)
    with ResultStore(out) as store:
        assert store.sweep_names() == ["edited"] and store.outside() == (0, 6)
    assert len(rep.table) == 6
    assert "the store also holds 6 runs that are in no sweep's plan" in rep.text
    assert len(load_table(out, plan_only=False)) == len(rep.table) + 6
