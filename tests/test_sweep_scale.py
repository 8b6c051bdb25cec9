"""Sweeps at scale: the plan computed by index, a bounded window of tasks, resume from a
partial plan, and the report counted in streaming passes."""

from __future__ import annotations

import itertools
import json
import math
import os
import signal
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sweep_tools import count_rows, replicate_store

from fmu_switch.errors import SweepFileError
from fmu_switch.sweep import (STORE_NAME, Plan, ResultStore, load_sweep, load_table, run_id, run_sweep,
                              sweep_from_dict, sweep_report)
from fmu_switch.sweep import plan as plan_module
from fmu_switch.sweep import spec as spec_module
from fmu_switch.sweep.worker import run_batch

TIMING = ["elapsed", "worker"]
FIG5 = {"scenario": "paper-fig5", "rate": 5000.0, "t_end": 0.3}


def eager_points(spec) -> list[dict]:
    """The expansion as the sweep file defines it, written independently: the grid's product in
    file order crossed with one stream of draws per random parameter (numpy's default_rng)."""
    grid = [dict(zip(spec.grid, combo)) for combo in itertools.product(*spec.grid.values())]
    if not spec.random:
        return grid
    rng = np.random.default_rng(spec.seed)
    draws = {}
    for name, (lo, hi, log) in spec.random.items():
        u = rng.random(spec.samples)
        draws[name] = (np.exp(math.log(lo) + u * (math.log(hi) - math.log(lo))) if log
                       else lo + u * (hi - lo)).tolist()
    return [{**g, **{n: draws[n][j] for n in spec.random}} for g in grid for j in range(spec.samples)]


@settings(max_examples=40, deadline=None)
@given(st.lists(st.integers(1, 5), min_size=0, max_size=3), st.integers(0, 40), st.integers(0, 2**32 - 1),
       st.data())
def test_run_i_is_the_eager_expansions_run_i(sizes, samples, seed, data):
    names = ["b_t", "k_t", "b_f"][:len(sizes)]
    doc = {**FIG5, "grid": {n: [10.0 * (i + 1) for i in range(k)] for n, k in zip(names, sizes)}}
    if samples:
        doc["random"] = {"samples": samples, "seed": seed, "k_p": [1000.0, 5000.0],
                         "k_e": {"low": 1e5, "high": 1e7, "log": True}}
    spec = sweep_from_dict(doc)
    eager = eager_points(spec)
    assert spec.points() == eager and len(spec) == len(eager)
    a = data.draw(st.integers(0, len(eager)))
    b = data.draw(st.integers(a, len(eager)))
    assert spec.points_range(a, b) == eager[a:b]           # any range, wrapping round grid points too
    i = data.draw(st.integers(0, len(eager) - 1))
    assert spec.point(i) == eager[i]
    with pytest.raises(IndexError):
        spec.points_range(0, len(eager) + 1)


def test_a_range_of_a_million_draws_costs_its_own_size():
    """Run 999,990 of a 1e6-sample sweep without drawing the 999,990 before it."""
    spec = sweep_from_dict({**FIG5, "random": {"samples": 1_000_000, "seed": 7, "k_p": [1000.0, 5000.0]}})
    u = np.random.default_rng(7).random(1_000_000)
    assert [p["k_p"] for p in spec.points_range(999_990, 1_000_000)] == (1000.0 + u[-10:] * 4000.0).tolist()


@pytest.mark.parametrize("doc", [
    {**FIG5, "grid": {"b_t": [5.0, 60.0], "k_t": [1e4, 5e4]}},
    {"scenario": "paper-fig2", "rate": 5000.0, "grid": {"b_t": [50.0, 171.0]}},       # a wrist on the rigid plant
    {"scenario": "paper-fig2", "grid": {"rate": [5000.0, 10000.0], "t_end": [0.1, 0.2]}},
    {**FIG5, "switch_on": "F_e", "random": {"samples": 5, "seed": 2, "M": [0.5, 2.0]}},
    {"scenario": "planar-press", "grid": {"k_e": [1e5, 2e5]}},
])
def test_plan_ids_are_the_runs_full_ids(doc):
    """The id merged from the first run's parameters equals run_id of the run's own scenario."""
    spec = sweep_from_dict(doc)
    plan = Plan(spec)
    runs = [r for chunk in plan.chunks(size=3) for r in chunk]
    assert [r.index for r in runs] == list(range(len(spec)))
    for r in runs:
        assert r.run_id == run_id(spec.scenario_for(r.params), plan.fmu, spec.switch_on,
                                  controller=spec.controller)
        assert r.params == spec.point(r.index)


LAW = "def make(K=1.0):\n    return lambda x, v, F_e, x_d, dx_d, ddx_d, F_d: K * (x_d - x)\n"


def test_run_ids_change_with_the_gains_and_the_source_of_a_users_law(tmp_path):
    """Two gains of one factory are two runs, and so is the same gain once the law's file is
    edited: an edited law is a new run, not a skipped one."""
    law = tmp_path / "law.py"
    law.write_text(LAW)

    def ids(K):
        spec = sweep_from_dict({**FIG5, "controller": f"{law}:make(K={K})", "grid": {"b_f": [1.0, 2.0]}})
        plan = Plan(spec)
        runs = plan.chunk(0, 2)
        for r in runs:
            assert r.run_id == run_id(spec.scenario_for(r.params), plan.fmu, "x", controller=spec.controller_identity)
        return [r.run_id for r in runs], plan.provenance
    (a, prov_a), (b, prov_b) = ids(2.0), ids(3.0)
    assert not set(a) & set(b)
    assert prov_a["controller"]["arguments"] == {"K": 2.0} and prov_b["controller"]["arguments"] == {"K": 3.0}
    law.write_text(LAW.replace("K * (x_d - x)", "K * (x_d - x) + 0.0"))
    c, prov_c = ids(2.0)
    assert not set(a) & set(c) and prov_c["controller"]["source_sha256"] != prov_a["controller"]["source_sha256"]


def test_the_store_and_the_sidecar_say_what_ran(tmp_path, client):
    """Each stored run names its provenance (law as written with its arguments and source hash,
    the FMU's path, GUID and hash, the scenario and its overrides, the versions), and a single
    run's JSON sidecar carries the same for `simulate --controller`."""
    from fmu_switch.cli import main
    from fmu_switch.provenance import file_sha256
    law = tmp_path / "law.py"
    law.write_text(LAW.replace("K * (x_d - x)", "0.8 * ddx_d + 80.0 * (dx_d - v) + K * (x_d - x)"))
    ref = f"{law}:make(K=6000.0)"
    spec = sweep_from_dict({**FIG5, "t_end": 0.05, "controller": ref, "grid": {"b_f": [1.0, 2.0]}})
    run_sweep(spec, tmp_path / "out", client=client, progress=False)
    with ResultStore(tmp_path / "out") as store:
        ids = [r for (r,) in store.db.execute("SELECT run_id FROM runs")]
        prov = store.provenance_of(ids[0])
        assert prov == store.provenance_of(ids[1])
    assert prov["controller"] == {"reference": ref, "module": str(law), "factory": "make",
                                  "arguments": {"K": 6000.0}, "source_file": str(law),
                                  "source_sha256": file_sha256(law)}
    fmu = prov["fmu"]
    assert fmu["guid"].startswith("{") and len(fmu["sha256"]) == 64 and "CompliantContact" in fmu["path"]
    assert prov["scenario"]["name"] == "paper-fig5" and prov["scenario"]["overrides"]["t_end"] == 0.05
    assert prov["version"] and prov["result_version"] >= 3 and prov["measurement"] == "ideal"
    csv = tmp_path / "one.csv"
    assert main(["simulate", "paper-fig5", "--rate", "5000", "--t-end", "0.05", "--controller", ref,
                 "--set", "b_f=2", "--out", str(csv)]) == 0
    side = json.loads(csv.with_suffix(".json").read_text())
    assert side["controller"] == ref
    assert side["provenance"]["controller"] == prov["controller"]
    assert side["provenance"]["fmu"]["sha256"] == fmu["sha256"] and side["provenance"]["fmu"]["guid"] == fmu["guid"]
    assert side["provenance"]["scenario"]["overrides"] == {"b_f": 2.0, "rate": 5000.0, "t_end": 0.05}


@pytest.mark.parametrize("doc", [
    {**FIG5, "grid": {"b_t": [5.0, 60.0, -1.0, -2.0], "k_t": [1e4, 2e4, 3e4]}},
    {**FIG5, "grid": {"b_t": [5.0, 60.0, 70.0], "k_t": [1e4, 2e4, -3e4], "M": [1.0, 0.0]}},
    {**FIG5, "grid": {"b_t": [5.0, 6.0]}, "random": {"samples": 50, "seed": 1, "k_p": [-100.0, 100.0]}},
    {"scenario": "paper-fig5", "rate": 5000.0, "grid": {"b_t": [5.0, 6.0], "t_end": [0.3, 0.30001]}},
    {"scenario": "paper-fig5", "grid": {"b_t": [5.0], "rate": [5000.0, 3000.0], "t_end": [0.3, 0.4001]}},
])
def test_the_first_bad_run_is_named_without_building_every_run(doc, monkeypatch):
    """Each swept value checked once finds the same first bad run, with the same message, as
    building every run's scenario."""
    with pytest.raises(SweepFileError) as eager:
        sweep_from_dict(doc)
    monkeypatch.setattr(spec_module, "EAGER_CHECK_RUNS", 0)
    with pytest.raises(SweepFileError) as by_value:
        sweep_from_dict(doc)
    assert str(by_value.value) == str(eager.value) and "run " in str(eager.value)


def test_a_large_sweep_is_checked_in_a_moment():
    """1e6 runs: checked and counted without building a million scenarios."""
    t = time.perf_counter()
    spec = sweep_from_dict({**FIG5, "grid": {"b_t": {"start": 5.0, "stop": 400.0, "num": 1000},
                                             "k_t": {"start": 1e4, "stop": 3e5, "num": 1000}}})
    assert len(spec) == 1_000_000
    assert time.perf_counter() - t < 20.0     # 80 us a run would be 80 s; here, about 0.2 s


GRID = {**FIG5, "batch": 2, "grid": {"b_t": [5.0, 60.0, 400.0], "k_t": [1e4, 5e4, 3e5]}}


def test_a_sweep_killed_while_planning_resumes_and_runs_each_run_once(tmp_path, client, monkeypatch):
    """The plan is written a chunk at a time; a store whose plan stopped after one chunk (two of
    its runs stored) resumes: the other 7 runs run, once, and the table equals an uninterrupted one."""
    monkeypatch.setattr(plan_module, "PLAN_CHUNK", 4)
    spec = sweep_from_dict(GRID)
    plan = Plan(spec)
    out = tmp_path / "killed"
    with ResultStore(out) as store:
        assert store.begin_plan(spec, plan.key) == 0
        first = plan.chunk(0, 4)
        store.extend_plan(first, 4)
        store.add(run_batch(spec.scenario, [(r.run_id, r.params) for r in first[:2]], plan.payload))
        assert store.planned() == 4
    s = run_sweep(spec, out, client=client, progress=False)
    assert (s.planned, s.done, s.skipped, s.failed) == (9, 7, 2, 0)
    with ResultStore(out) as store:
        assert store.planned() == 9 and store.count() == 9
    ref = tmp_path / "whole"
    run_sweep(spec, ref, client=client, progress=False)
    pd.testing.assert_frame_equal(load_table(out).drop(columns=TIMING), load_table(ref).drop(columns=TIMING))
    assert run_sweep(spec, out, client=client, progress=False).skipped == 9     # nothing left


def test_another_definition_replans_and_keeps_the_shared_runs(tmp_path, client):
    out = tmp_path / "out"
    run_sweep(sweep_from_dict(GRID), out, client=client, progress=False)
    wider = {**GRID, "grid": {"b_t": [5.0, 60.0, 400.0, 800.0], "k_t": [1e4, 5e4, 3e5]}}
    s = run_sweep(sweep_from_dict(wider), out, client=client, progress=False)
    assert (s.planned, s.done, s.skipped) == (12, 3, 9)
    assert len(load_table(out)) == 12


def test_duplicate_values_run_once_and_are_planned_once(tmp_path, client):
    spec = sweep_from_dict({**FIG5, "grid": {"b_t": [60.0, 60.0, 400.0], "k_t": [5e4]}})
    s = run_sweep(spec, tmp_path / "out", client=client, progress=False)
    assert (s.planned, s.done, s.skipped) == (3, 2, 1)
    table = load_table(tmp_path / "out")
    assert table["index"].tolist() == [0, 2] and table["b_t"].tolist() == [60.0, 400.0]


def test_tasks_in_flight_stay_within_the_window(tmp_path, client, monkeypatch):
    """60 runs in tasks of one: never more than the window's tasks submitted and not yet stored."""
    threads = sum(client.nthreads().values())
    window = 4 * threads + 2
    submitted, stored, most = [0], [0], [0]
    real_submit, real_add = client.submit, ResultStore.add

    def submit(*a, **k):
        submitted[0] += 1
        most[0] = max(most[0], submitted[0] - stored[0])
        return real_submit(*a, **k)

    def add(self, records, provenance=None):
        stored[0] += 1
        return real_add(self, records, provenance)
    monkeypatch.setattr(client, "submit", submit)
    monkeypatch.setattr(ResultStore, "add", add)
    spec = sweep_from_dict({**FIG5, "t_end": 0.05, "batch": 1,
                            "grid": {"b_t": np.linspace(5.0, 400.0, 60).tolist()}})
    s = run_sweep(spec, tmp_path / "out", client=client, progress=False)
    assert s.done == 60 and submitted[0] == 60
    assert window < 60 and most[0] == window


TINY = """
name = "tiny"
scenario = "paper-fig2"
rate = 1000.0
t_end = 0.01
[grid]
b_f = { start = 1.0, stop = 10000.0, num = 400, log = true }
k_p = { start = 1000.0, stop = 8000.0, num = 250 }
"""


@pytest.mark.slow
def test_a_100000_run_sweep_killed_at_a_random_point_resumes_to_the_uninterrupted_table(tmp_path, client):
    """kill -9 of the whole process group once a random share of the 1e5 runs is stored; the
    resumed sweep runs the rest once and its table equals an uninterrupted sweep's field by field."""
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    killed = tmp_path / "killed"
    stop_at = int(np.random.default_rng().integers(5_000, 60_000))
    proc = subprocess.Popen([sys.executable, "-m", "fmu_switch.cli", "sweep", str(path), "--out", str(killed),
                             "--workers", "1", "--quiet"], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 600
    while time.monotonic() < deadline and proc.poll() is None and count_rows(killed / STORE_NAME) < stop_at:
        time.sleep(0.05)
    assert proc.poll() is None
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    kept = count_rows(killed / STORE_NAME)
    assert stop_at <= kept < 100_000, kept
    spec = load_sweep(path)
    s = run_sweep(spec, killed, client=client, progress=False)
    assert (s.skipped, s.done, s.failed) == (kept, 100_000 - kept, 0)
    ref = tmp_path / "whole"
    run_sweep(spec, ref, client=client, progress=False)
    a, b = load_table(killed), load_table(ref)
    assert len(a) == 100_000 and a["run_id"].is_unique
    pd.testing.assert_frame_equal(a.drop(columns=TIMING), b.drop(columns=TIMING))


@pytest.fixture(scope="module")
def small_store(tmp_path_factory, client):
    out = tmp_path_factory.mktemp("small") / "out"
    spec = sweep_from_dict({**FIG5, "grid": {"b_t": [5.0, 20.0, 60.0, 171.0, 400.0], "k_t": [1e4, 5e4, 3e5]}})
    run_sweep(spec, out, client=client, progress=False)
    return out


@pytest.mark.parametrize("doc, n", [
    ({**FIG5, "grid": {"b_t": np.geomspace(5.0, 400.0, 150).tolist(), "k_t": np.geomspace(1e4, 3e5, 200).tolist()}},
     30_000),
    ({**FIG5, "grid": {"b_t": [20.0, 60.0, 171.0]}, "random": {"samples": 1000, "seed": 4, "k_t": [1e4, 3e5]}},
     3_000),
])
def test_the_streaming_report_counts_what_sql_and_the_eager_table_count(tmp_path, small_store, doc, n):
    """A store of n runs (some pending, some failed): the report's status, confusion table,
    Theorem 1 conditions and per-parameter aggregates equal a direct SQL count and pandas on
    the whole table."""
    spec = sweep_from_dict(doc)
    out = tmp_path / "big"
    replicate_store(small_store, spec, out, pending_every=7, failed_every=11)
    rep = sweep_report(out)
    with sqlite3.connect(out / STORE_NAME) as db:
        status = dict(db.execute("SELECT COALESCE(r.status, 'pending'), COUNT(*) FROM plan p "
                                 "LEFT JOIN runs r ON r.run_id = p.run_id GROUP BY 1").fetchall())
        conf = {(c, b): k for c, b, k in db.execute(
            "SELECT certified, bouncing, COUNT(*) FROM plan p JOIN runs r ON r.run_id = p.run_id "
            "WHERE status = 'ok' AND certified IS NOT NULL AND bouncing IS NOT NULL GROUP BY 1, 2")}
    assert rep.status.to_dict() == status and sum(status.values()) == n
    ct = rep.confusion
    for c, row in ((1, "certified"), (0, "not certified")):
        for b, col in ((1, "bouncing"), (0, "no bouncing")):
            assert ct.loc[row, col] == conf.get((c, b), 0)
    # the eager table, grouped by pandas
    table = load_table(out)
    ok = table[table["status"] == "ok"]
    grid_name = list(spec.grid)[0]
    agg = rep.aggregates[grid_name]
    expect = ok.groupby(grid_name).agg(runs=(grid_name, "size"),
                                       bouncing=("bouncing", lambda s: s.dropna().astype(float).mean()),
                                       mean_peak_force=("peak_force", "mean"), mean_Lambda=("Lambda", "mean"))
    assert agg.index.tolist() == expect.index.tolist()
    assert agg["runs"].tolist() == expect["runs"].tolist()
    for c in ("bouncing", "mean_peak_force", "mean_Lambda"):
        np.testing.assert_allclose(agg[c].to_numpy(), expect[c].to_numpy(), rtol=1e-12)
    if spec.random:
        name = list(spec.random)[0]
        bins = pd.qcut(ok[name], q=10, duplicates="drop")
        counts = ok.groupby(bins, observed=True).size()
        assert rep.aggregates[name]["runs"].tolist() == counts.tolist()
    by = ok[ok["bouncing"].notna()]
    cond = pd.crosstab(by["condition"].fillna("n/a"), by["bouncing"].astype(bool))
    assert f"{int(cond.to_numpy().sum())}" and "By Theorem 1 condition" in rep.text
    failed = status.get("error", 0)
    assert f"failed runs: {failed}; first errors:" in rep.text and "synthetic failure of run 0" in rep.text
    assert rep.files["map"].stat().st_size > 0
    assert ("runs" in rep.files) == (n <= 100_000)
    if "runs" in rep.files:
        csv = pd.read_csv(rep.files["runs"])
        assert csv["run_id"].tolist() == table["run_id"].tolist() and list(csv.columns) == list(table.columns)
    assert len(rep.table) == n and set(rep.table["status"].unique()) == set(status)


def test_runs_csv_is_left_out_beyond_the_limit_unless_asked(tmp_path, small_store, monkeypatch):
    from fmu_switch.sweep import report as report_module
    monkeypatch.setattr(report_module, "TABLE_RUNS", 10)
    out = tmp_path / "o"
    replicate_store(small_store, sweep_from_dict({**FIG5, "grid": {"b_t": np.linspace(5, 400, 30).tolist()}}), out)
    rep = sweep_report(out)
    assert "runs" not in rep.files and "runs.csv not written for 30 runs" in rep.text
    rep = sweep_report(out, table=True)
    assert len(pd.read_csv(rep.files["runs"])) == 30


def test_a_schema_1_store_gets_its_report_columns(tmp_path, small_store):
    """A store written before the report columns: they are added and filled from the JSON once."""
    import shutil
    old = tmp_path / "old"
    shutil.copytree(small_store, old)
    with sqlite3.connect(old / STORE_NAME) as db:
        rows = db.execute("SELECT run_id, params, status, error, result, elapsed, worker, finished FROM runs").fetchall()
        db.execute("DROP TABLE runs")
        db.execute("CREATE TABLE runs (run_id TEXT PRIMARY KEY, params TEXT, status TEXT NOT NULL, error TEXT, "
                   "result TEXT NOT NULL, elapsed REAL, worker TEXT, finished REAL)")
        db.executemany("INSERT INTO runs VALUES (?, ?, ?, ?, ?, ?, ?, ?)", rows)
        db.execute("UPDATE meta SET value = '1' WHERE key = 'schema'")
    rep_old, rep_new = sweep_report(old), sweep_report(small_store)
    pd.testing.assert_frame_equal(rep_old.confusion, rep_new.confusion)
    pd.testing.assert_frame_equal(rep_old.aggregates["b_t"], rep_new.aggregates["b_t"])
    with sqlite3.connect(old / STORE_NAME) as db:
        assert db.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone() == ("3",)
        for k in ("certified", "bouncing", "Lambda"):
            n = db.execute(f'SELECT COUNT(*) FROM runs WHERE "{k}" IS NOT json_extract(result, \'$.{k}\')').fetchone()
            assert n == (0,), k


def test_a_schema_2_store_keeps_its_plan_under_its_sweeps_name(tmp_path, small_store):
    """A store written with one unnamed plan (schema 2): its plan and meta move to the sweep of its
    file's name, and the report, the table and a resume read it as before."""
    import shutil
    old = tmp_path / "old"
    shutil.copytree(small_store, old)
    with sqlite3.connect(old / STORE_NAME) as db:
        name, key, planned, spec, text, base = db.execute(
            "SELECT name, plan_key, planned, spec, sweep_file, base_scenario FROM sweeps").fetchone()
        rows = db.execute("SELECT idx, run_id, params FROM plan ORDER BY idx").fetchall()
        db.execute("DROP TABLE plan")
        db.execute("DROP TABLE sweeps")
        db.execute("CREATE TABLE plan (idx INTEGER PRIMARY KEY, run_id TEXT NOT NULL, params TEXT NOT NULL)")
        db.executemany("INSERT INTO plan VALUES (?, ?, ?)", rows)
        db.executemany("INSERT INTO meta VALUES (?, ?)", [("plan_key", key), ("planned", str(planned)),
                                                          ("spec", spec), ("sweep_file", text),
                                                          ("base_scenario", base)])
        db.execute("UPDATE meta SET value = '2' WHERE key = 'schema'")
    pd.testing.assert_frame_equal(load_table(old), load_table(small_store))
    with ResultStore(old) as store:
        assert store.sweep_names() == [name] and store.sweep == name
        assert (store.planned(), store.info("plan_key"), store.stored_in_plan()) == (planned, key, len(rows))
        assert store.meta("plan_key") is None and store.meta("schema") == "3"
    pd.testing.assert_frame_equal(sweep_report(old).confusion, sweep_report(small_store).confusion)


def test_the_report_of_a_store_whose_plan_was_never_written(tmp_path):
    """A sweep killed before its first chunk was planned: the report says 0 runs, draws no map."""
    spec = sweep_from_dict({**FIG5, "grid": {"b_t": [5.0, 60.0], "k_t": [1e4, 5e4]}})
    with ResultStore(tmp_path / "out") as store:
        store.begin_plan(spec, Plan(spec).key)
    rep = sweep_report(tmp_path / "out")
    assert "0 runs of paper-fig5" in rep.text and "map" not in rep.files and rep.confusion.loc["total", "total"] == 0
