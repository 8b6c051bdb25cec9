"""Sweeps: the sweep file, the bouncing label, runs on a local Dask cluster,
the durable store (kill -9 and resume), failed runs, the report."""

from __future__ import annotations

import json
import math
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sweep_tools import count_rows, paced_law

from fmu_switch import load_scenario
from fmu_switch.cli import main
from fmu_switch.errors import FmuSwitchError
from fmu_switch.metrics import bounce_label
from fmu_switch.sweep import (STORE_NAME, ResultStore, SweepFileError, confusion_table,
                              load_sweep, load_table, plan_runs, run_id, run_one, run_sweep,
                              sweep_from_dict, sweep_report, verdict, worker_plant_loads)

ROOT = Path(__file__).resolve().parents[1]
# columns that say where and how fast a run went, not what it gave
TIMING = ["elapsed", "worker"]

SMALL = """
name = "small"
scenario = "paper-fig5"
rate = 5000.0
t_end = 0.3
batch = 2

[grid]
b_t = [5.0, 60.0, 400.0]
k_t = [1e4, 5e4, 3e5]
"""


def write(tmp_path, text, name="sweep.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


# ---------------------------------------------------------------- sweep file

def test_grid_is_the_full_product_in_file_order(tmp_path):
    spec = load_sweep(write(tmp_path, SMALL))
    pts = spec.points()
    assert len(spec) == len(pts) == 9
    assert pts[0] == {"b_t": 5.0, "k_t": 1e4} and pts[1] == {"b_t": 5.0, "k_t": 5e4}
    assert pts[-1] == {"b_t": 400.0, "k_t": 3e5}
    assert spec.scenario.rate == 5000.0 and spec.scenario.t_end == 0.3 and spec.batch == 2


def test_grid_table_and_random_draws(tmp_path):
    spec = load_sweep(write(tmp_path, """
scenario = "paper-fig5"
rate = 5000.0
[grid]
k_e = { start = 1e5, stop = 1e7, num = 3, log = true }
[random]
samples = 400
seed = 3
b_t = { low = 10.0, high = 1000.0, log = true }
k_t = [1e4, 2e4]
"""))
    pts = spec.points()
    assert len(pts) == 3 * 400
    assert sorted({p["k_e"] for p in pts}) == pytest.approx([1e5, 1e6, 1e7], rel=1e-12)
    bt = np.array([p["b_t"] for p in pts[:400]])
    kt = np.array([p["k_t"] for p in pts[:400]])
    assert bt.min() >= 10 and bt.max() <= 1000 and kt.min() >= 1e4 and kt.max() <= 2e4
    # log-uniform: log10 b_t uniform on [1, 3], mean 2, standard error 2/sqrt(12 * 400);
    # uniform k_t: mean 1.5e4, standard error 1e4/sqrt(12 * 400); both to 4 standard errors
    assert np.log10(bt).mean() == pytest.approx(2.0, abs=4 * 2 / math.sqrt(12 * 400))
    assert kt.mean() == pytest.approx(1.5e4, abs=4 * 1e4 / math.sqrt(12 * 400))
    assert np.log10(bt).std() == pytest.approx(2 / math.sqrt(12), rel=0.1)
    # the same draws cross every grid point, and the seed fixes them
    assert [p["b_t"] for p in pts[400:800]] == bt.tolist()
    assert load_sweep(tmp_path / "sweep.toml").points() == pts


@settings(max_examples=25, deadline=None)
@given(st.lists(st.integers(1, 4), min_size=1, max_size=3), st.integers(0, 5))
def test_run_count_is_grid_product_times_samples(sizes, samples):
    names = ["b_t", "k_t", "b_f"][:len(sizes)]
    doc = {"scenario": "paper-fig5", "rate": 5000.0,
           "grid": {n: [10.0 * (i + 1) for i in range(k)] for n, k in zip(names, sizes)}}
    if samples:
        doc["random"] = {"samples": samples, "k_p": [1000.0, 5000.0]}
    spec = sweep_from_dict(doc)
    assert len(spec.points()) == len(spec) == math.prod(sizes) * max(samples, 1)


@pytest.mark.parametrize("text, words", [
    ('scenario = "paper-fig5"\nrte = 5000', ["`rte`", "allowed:", "rate"]),
    ('rate = 5000', ["`scenario` is missing", "paper-fig5"]),
    ('scenario = "paper-fig5"\n[grid]\nbt = [1.0]', ["unknown parameter `bt`", "[grid]", "b_t"]),
    ('scenario = "paper-fig5"\n[grid]\nb_t = "big"', ["[grid] `b_t`", "list of numbers"]),
    ('scenario = "paper-fig5"\n[grid]\nb_t = []', ["[grid] `b_t`", "empty"]),
    ('scenario = "paper-fig5"\n[grid]\nb_t = {start = 1, stop = 2}', ["`num` is missing"]),
    ('scenario = "paper-fig5"\n[grid]\nb_t = {start = 0, stop = 2, num = 3, log = true}', ["log = true", "start > 0"]),
    ('scenario = "paper-fig5"\n[random]\nsamples = 3\nb_t = [5.0, 1.0]', ["low < high", "low = 5"]),
    ('scenario = "paper-fig5"\n[random]\nsamples = 3\nb_t = {low = 0, high = 1, log = true}', ["low > 0"]),
    ('scenario = "paper-fig5"\n[random]\nb_t = [1.0, 2.0]', ["needs `samples`"]),
    ('scenario = "paper-fig5"\n[random]\nsamples = 0\nb_t = [1.0, 2.0]', ["`samples`", "integer >= 1"]),
    ('scenario = "paper-fig5"\n[random]\nsamples = 2\nb_t = {lo = 1, high = 2}', ["unknown key `lo`", "high, log, low"]),
    ('scenario = "paper-fig5"\n[grid]\nb_t = [1.0]\n[random]\nsamples = 2\nb_t = [1.0, 2.0]', ["`b_t`", "both"]),
    ('scenario = "paper-fig5"\n[grid]\nb_t = [100.0, -1.0]', ["run 2 of 2", "b_t = -1", "`b_t`", ">= 0"]),
    ('scenario = "paper-fig5"\nrate = 3000.0\nt_end = 0.4001', ["`t_end`", "integer k"]),
    ('scenario = "paper-fig5"\nswitch_on = "y"', ["`switch_on`", '"x" or "F_e"']),
    ('scenario = "paper-fig5"\nfmu = "nope.fmu"', ["`fmu`", "does not exist"]),
    ('scenario = "paper-fig5"\nbatch = 0', ["`batch`", "integer >= 1"]),
    ('scenario = "paper-fig5"\n[grid]\nb_t = [1.0]\nk_t = [1e4]\n[map]\nx = "b_t"\ny = "k_e"', ["[map] `y`", "b_t, k_t"]),
    ('scenario = "paper-fig9"', ["unknown scenario", "paper-fig5"]),
    ('scenario = "paper-fig5"\n[grid\n', ["TOML syntax error"]),
])
def test_bad_sweep_files_name_key_and_allowed_values(tmp_path, capsys, text, words):
    path = write(tmp_path, text)
    with pytest.raises(FmuSwitchError) as exc:
        load_sweep(path)
    for w in words:
        assert w in str(exc.value)
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("fmu-switch sweep: error:") and words[0] in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()  # nothing started


def test_report_of_a_folder_without_store_exits_2(tmp_path, capsys):
    assert main(["sweep-report", str(tmp_path)]) == 2
    assert STORE_NAME in capsys.readouterr().err


# ---------------------------------------------------------------- one run

def _df(contact, h=1e-3, window=(0.0995, 0.2495)):
    t = np.arange(len(contact)) * h
    df = pd.DataFrame({"time": t, "x": np.where(contact, 1e-4, -1e-4), "F_e": 0.0, "F_d": 0.0})
    df.attrs["contact_windows"] = [list(window)]
    return df


def test_bounce_label_on_known_contact_patterns():
    # 1 ms samples k; intended contact from k = 100 to 249 (window edges between
    # samples); the settled window [a + T, b - T) holds k = 120 ... 229 (110 samples)
    k = np.arange(400)
    held = (k >= 100) & (k < 250)
    lab = bounce_label(_df(held))
    assert lab == {"bouncing": False, "bounces": 0, "off_wall": False, "settled_losses": 0,
                   "settled_contact_fraction": 1.0}
    # bounces in the impact transient only: not persistent
    early = held & ~((k >= 103) & (k < 107)) & ~((k >= 112) & (k < 115))
    assert bounce_label(_df(early))["bouncing"] is False
    # two flights in the settled window: two re-impacts, two losses
    late = held & ~((k >= 150) & (k < 160)) & ~((k >= 200) & (k < 205))
    lab = bounce_label(_df(late))
    assert lab["bouncing"] is True and lab["bounces"] == 2 and lab["settled_losses"] == 2
    assert lab["settled_contact_fraction"] == pytest.approx(1 - 15 / 110, rel=1e-12)
    # leaving early, once, without a new impact -> not bouncing
    release = (k >= 100) & (k < 220)
    lab = bounce_label(_df(release))
    assert lab["bouncing"] is False and lab["settled_losses"] == 1 and lab["bounces"] == 0
    assert lab["settled_contact_fraction"] == pytest.approx(100 / 110, rel=1e-12)
    # grazing in the release interval [b - T, b) is not looked at
    graze = held & ~((k >= 235) & (k < 240))
    assert bounce_label(_df(graze)) == bounce_label(_df(held))
    # in the air at the end of the transient and never back: bounced off
    off = (k >= 100) & (k < 115)
    lab = bounce_label(_df(off))
    assert lab["bouncing"] is True and lab["off_wall"] is True and lab["bounces"] == 0
    # a late first impact starts the transient late: settled from k = 160, resting
    late_arrival = (k >= 140) & (k < 250) & ~((k >= 145) & (k < 150))
    lab = bounce_label(_df(late_arrival))
    assert lab["bouncing"] is False and lab["settled_contact_fraction"] == 1.0
    assert bounce_label(_df(late_arrival & (k != 170)))["bounces"] == 1
    # never in contact, or first contact too late for a settled window: no label
    assert bounce_label(_df(np.zeros(400, bool)))["bouncing"] is None
    assert bounce_label(_df((k >= 215) & (k < 250)))["bouncing"] is None
    # no label for a run that stopped before the window's end, or a window shorter than 2 T
    assert bounce_label(_df(held[:200]))["bouncing"] is None
    assert bounce_label(_df(held, window=(0.0995, 0.1395)))["bouncing"] is None


def test_run_id_is_the_content_of_the_run():
    sc = load_scenario("paper-fig5")
    a = run_id(sc.with_overrides({"b_t": 100.0, "k_t": 5e4}), "fmu1")
    assert a == run_id(sc.with_overrides({"k_t": 5e4, "b_t": 100.0}), "fmu1")
    assert a != run_id(sc.with_overrides({"b_t": 100.0 + 1e-12, "k_t": 5e4}), "fmu1")
    assert a != run_id(sc.with_overrides({"b_t": 100.0, "k_t": 5e4}), "fmu2")
    assert a != run_id(sc.with_overrides({"b_t": 100.0, "k_t": 5e4, "rate": 50000}), "fmu1")
    assert len(a) == 16 and int(a, 16) >= 0


def test_verdict_is_theorem_1_of_analyze():
    from fmu_switch.stability import analyze
    for ov in ({}, {"b_t": 20.0}, {"k_t": 3e5}, {"b_t": 1000.0, "k_t": 1e4}):
        sc = load_scenario("paper-fig5", overrides=ov)
        v, r = verdict(sc), analyze(sc, check=False)
        assert (v["certified"], v["condition"]) == (r.guas, r.condition)
        assert v["Lambda"] == r.Lambda and v["K2"] == r.K2 and v["B2"] == r.B2
    assert verdict(load_scenario("paper-fig5"))["Lambda"] == pytest.approx(0.9675, abs=5e-4)


# ---------------------------------------------------------------- on a cluster

def _recount(table):
    ok = table[(table.status == "ok") & table.certified.notna() & table.bouncing.notna()]
    return {(c, b): sum(1 for _, r in ok.iterrows() if bool(r.certified) == c and bool(r.bouncing) == b)
            for c in (True, False) for b in (True, False)}


def test_small_sweep_end_to_end_on_a_local_cluster(tmp_path, client, capsys):
    from fmu_switch.plant import PlantFMU, reference_fmu
    spec = load_sweep(write(tmp_path, SMALL))
    out = tmp_path / "out"
    s = run_sweep(spec, out, client=client, progress=False)
    assert (s.planned, s.skipped, s.done, s.failed, s.batches) == (9, 0, 9, 0, 5)
    table = load_table(out)
    assert len(table) == 9 and (table["status"] == "ok").all()
    assert table[["b_t", "k_t"]].to_dict("records") == spec.points()
    assert table["run_id"].is_unique
    # each run is what fmu_switch gives for it in this process
    with PlantFMU(reference_fmu("CompliantContact")) as plant:
        for i in (0, 4, 8):
            direct = run_one(spec.scenario_for(spec.points()[i]), plant)
            row = table.iloc[i]
            for k in ("peak_force", "contact_losses", "force_rms_settled", "bounces", "Lambda"):
                assert row[k] == pytest.approx(direct[k], rel=1e-12), k
            assert row["certified"] == direct["certified"] and row["bouncing"] == direct["bouncing"]
    # the FMU was opened once per worker (a pool of instances, grown at most once
    # when a larger batch follows a smaller one), not once per run
    loads = client.run(worker_plant_loads)
    used = set(table["worker"].str.split(":").str[1].astype(int))
    assert used <= set(client.run(os.getpid).values())
    for w, d in loads.items():
        assert set(d.values()) <= {1, 2}
    assert sum(sum(d.values()) for d in loads.values()) <= 4 < 9
    # a rerun finds everything stored and runs nothing
    s2 = run_sweep(spec, out, client=client, progress=False)
    assert (s2.skipped, s2.done) == (9, 0)
    with ResultStore(out) as st_:
        assert st_.count() == 9
    # the report: table, aggregates, confusion table equal to a direct recount, map
    rep = sweep_report(out)
    recount = _recount(rep.table)
    ct = rep.confusion
    for (c, b), n in recount.items():
        assert ct.loc["certified" if c else "not certified", "bouncing" if b else "no bouncing"] == n
    assert ct.loc["total", "total"] == 9
    assert ct.loc["certified", "total"] == int(sum(rep.table.certified.astype(bool)))
    assert rep.aggregates["b_t"]["runs"].tolist() == [3, 3, 3]
    for name in ("runs", "confusion", "status", "by_b_t", "by_k_t", "summary", "map"):
        assert rep.files[name].is_file() and rep.files[name].stat().st_size > 0, name
    assert pd.read_csv(rep.files["runs"])["run_id"].tolist() == table["run_id"].tolist()
    assert main(["sweep-report", str(out)]) == 0
    assert "Theorem 1 vs simulated persistent bouncing" in capsys.readouterr().out


def test_confusion_table_counts_a_mixed_table():
    table = pd.DataFrame({
        "status": ["ok"] * 7 + ["diverged", "error"],
        "certified": [True, True, False, False, False, None, True, True, False],
        "bouncing": [False, True, True, False, False, False, None, None, None]})
    ct = confusion_table(table)
    assert ct.loc["certified", "no bouncing"] == 1 and ct.loc["certified", "bouncing"] == 1
    assert ct.loc["not certified", "bouncing"] == 1 and ct.loc["not certified", "no bouncing"] == 2
    assert ct.loc["total", "total"] == 5 == sum(_recount(table).values())


def test_a_run_that_raises_is_recorded_as_failed(tmp_path, monkeypatch):
    """Threads in this process (so the patch reaches the runs): one run raises, the rest go on."""
    from distributed import Client
    import fmu_switch.cosim as cosim
    import fmu_switch.lockstep as lockstep
    real = cosim.prepare_run

    def flaky(scenario, plant, *args):
        # the set-up of every run, single or in a lockstep batch
        if scenario.wrist.b_t == 60.0 and scenario.wrist.k_t == 5e4:
            raise RuntimeError("injected failure in the plant model")
        return real(scenario, plant, *args)

    monkeypatch.setattr(cosim, "prepare_run", flaky)
    monkeypatch.setattr(lockstep, "prepare_run", flaky)
    spec = load_sweep(write(tmp_path, SMALL))
    with Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=":0") as c:
        s = run_sweep(spec, tmp_path / "out", client=c, progress=False)
        assert (s.done, s.failed) == (9, 1)
        table = load_table(tmp_path / "out")
        bad = table[table.status != "ok"]
        assert len(bad) == 1 and bad.iloc[0]["status"] == "error"
        assert bad.iloc[0][["b_t", "k_t"]].tolist() == [60.0, 5e4]
        assert bad.iloc[0]["error"] == "RuntimeError: injected failure in the plant model"
        assert bad.iloc[0]["certified"] == verdict(spec.scenario_for({"b_t": 60.0, "k_t": 5e4}))["certified"]
        assert (table[table.status == "ok"]["peak_force"] > 0).all()
        # failed runs count as finished ...
        assert run_sweep(spec, tmp_path / "out", client=c, progress=False).done == 0
        # ... unless asked to retry them; the patch is gone, so now it succeeds
        monkeypatch.setattr(cosim, "prepare_run", real)
        monkeypatch.setattr(lockstep, "prepare_run", real)
        s = run_sweep(spec, tmp_path / "out", client=c, progress=False, retry_failed=True)
        assert (s.skipped, s.done, s.failed) == (8, 1, 0)
    rep = sweep_report(tmp_path / "out")
    assert (rep.table.status == "ok").all() and len(rep.table) == 9


def test_kill_9_mid_sweep_then_resume_gives_the_uninterrupted_table(tmp_path, client):
    text = """
name = "killme"
scenario = "paper-fig5"
rate = 10000.0
t_end = 0.3
batch = 1
controller = "{law}"
[grid]
b_t = { start = 5.0, stop = 800.0, num = 12, log = true }
k_t = { start = 5e3, stop = 5e5, num = 8, log = true }
"""
    # 3000 samples a run, a 1 ms pause every 100: >= 2.5 s of runs left after the 10th stored
    path = write(tmp_path, text.replace("{law}", paced_law(tmp_path, 1e-3)))
    killed = tmp_path / "killed"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "fmu_switch.cli", "sweep", str(path), "--out", str(killed),
                             "--workers", "1", "--quiet"], start_new_session=True, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    db = killed / STORE_NAME
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None and count_rows(db) < 10:
        time.sleep(0.02)
    assert proc.poll() is None, proc.stderr.read().decode()
    os.killpg(proc.pid, signal.SIGKILL)  # the CLI, the nanny, the worker: the whole group
    proc.wait(timeout=10)
    proc.stderr.close()
    n_kept = count_rows(db)
    assert 10 <= n_kept < 96  # stopped mid-way
    with sqlite3.connect(db) as con:
        assert con.execute("PRAGMA integrity_check").fetchone() == ("ok",)
    s = run_sweep(load_sweep(path), killed, client=client, progress=False)
    assert s.skipped == n_kept and s.done == 96 - n_kept
    ref = tmp_path / "uninterrupted"
    run_sweep(load_sweep(path), ref, client=client, progress=False)
    a, b = load_table(killed), load_table(ref)
    assert len(a) == 96 and a["run_id"].is_unique and (a.status == "ok").all()
    pd.testing.assert_frame_equal(a.drop(columns=TIMING), b.drop(columns=TIMING))
    with sqlite3.connect(db) as con:
        assert con.execute("SELECT COUNT(*), COUNT(DISTINCT run_id) FROM runs").fetchone() == (96, 96)


def test_cli_sweep_then_report(tmp_path, capsys):
    path = write(tmp_path, SMALL.replace("[grid]", "[set]\nb_f = 5.0\n\n[grid]").replace(
        "k_t = [1e4, 5e4, 3e5]", "k_t = [5e4]"))
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "3 runs of paper-fig5 at 5000 Hz" in text and "ran 3 runs (0 failed)" in text
    assert main(["sweep-report", str(out), "--x", "b_t", "--y", "k_t"]) == 0
    assert "fixed: rate = 5000, t_end = 0.3, b_f = 5" in capsys.readouterr().out
    assert main(["sweep-report", str(out), "--x", "b_t", "--y", "k_e"]) == 2
    assert "`k_e` is not allowed" in capsys.readouterr().err
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1", "--scheduler", "tcp://x:1"]) == 2


def test_plan_merges_duplicates_and_names_the_fmu(tmp_path):
    spec = sweep_from_dict({"scenario": "paper-fig2", "rate": 5000.0,
                            "grid": {"b_f": [5.0, 5.0, 9000.0], "b_t": [100.0]}})
    runs, payloads = plan_runs(spec)
    assert [r.params["b_f"] for r in runs] == [5.0, 9000.0]
    # a wrist parameter on the rigid scenario adds a wrist: the compliant reference FMU
    assert [p["name"] for p in payloads.values()] == ["CompliantContact.fmu"]
    spec2 = sweep_from_dict({"scenario": "paper-fig2", "rate": 5000.0, "grid": {"b_f": [5.0]}})
    assert [p["name"] for p in plan_runs(spec2)[1].values()] == ["RigidContact.fmu"]


@pytest.mark.parametrize("module", ["fmu_switch.sweep", "fmu_switch.cli.sweep"])
def test_public_docstrings_document_every_argument(module):
    import importlib
    import inspect
    mod = importlib.import_module(module)
    assert mod.__doc__ and mod.__all__
    for name in mod.__all__:
        obj = getattr(mod, name)
        if not callable(obj):
            continue
        doc = inspect.getdoc(obj) or ""
        assert doc, f"{module}.{name} has no docstring"
        if inspect.isclass(obj):
            continue
        params = [p for p in inspect.signature(obj).parameters if p not in ("self",)]
        if params:
            assert "Parameters\n----------" in doc, f"{module}.{name}: no Parameters section"
            section = doc.split("Parameters\n----------", 1)[1]
            for p in params:
                assert p in section, f"{module}.{name}: argument `{p}` undocumented"


def test_store_survives_reopen_and_keeps_the_sweep_file(tmp_path, client):
    path = write(tmp_path, SMALL)
    run_sweep(load_sweep(path), tmp_path / "o", client=client, progress=False)
    with ResultStore(tmp_path / "o") as st_:
        st_.select()
        assert st_.info("sweep_file") == SMALL
        assert st_.info("spec")["runs"] == 9
        assert st_.db.execute("PRAGMA journal_mode").fetchone() == ("wal",)


def test_user_fmu_on_an_existing_scheduler(tmp_path, client, capsys):
    """`fmu = PATH` (relative to the sweep file) and `--scheduler`: the cluster is not ours to close."""
    import shutil
    from fmu_switch.plant import reference_fmu
    shutil.copy(reference_fmu("CompliantContact"), tmp_path / "MyPlant.fmu")
    path = write(tmp_path, SMALL.replace('batch = 2', 'fmu = "MyPlant.fmu"').replace(
        "k_t = [1e4, 5e4, 3e5]", "k_t = [5e4]"))
    spec = load_sweep(path)
    runs, payloads = plan_runs(spec)
    assert [p["name"] for p in payloads.values()] == ["MyPlant.fmu"]
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--scheduler", client.scheduler.address,
                 "--quiet"]) == 0
    assert "ran 3 runs (0 failed)" in capsys.readouterr().out
    assert client.submit(sum, [1, 2]).result() == 3  # the scheduler is still up
    table = load_table(out)
    # the same bytes as the reference FMU: the same ids and numbers as a reference run
    ref = tmp_path / "ref"
    run_sweep(sweep_from_dict({**{"scenario": "paper-fig5", "rate": 5000.0, "t_end": 0.3},
                               "grid": {"b_t": [5.0, 60.0, 400.0], "k_t": [5e4]}}), ref,
              client=client, progress=False)
    pd.testing.assert_frame_equal(table.drop(columns=TIMING), load_table(ref).drop(columns=TIMING))


KILL = """
name = "kill"
scenario = "paper-fig5"
rate = 20000.0
t_end = 0.4
batch = 3
controller = "{law}"

[grid]
b_t = [20.0, 60.0, 171.0, 400.0]
k_t = [1e4, 2e4, 5e4, 1e5, 3e5]
"""


@pytest.mark.slow
def test_sweep_on_separate_dask_processes_survives_a_killed_worker(tmp_path):
    """`dask scheduler` and two `dask worker` processes on loopback; one worker is killed
    (SIGKILL) mid-sweep: the sweep finishes, every run is stored exactly once, and the table
    equals that of an uninterrupted sweep."""
    import threading
    from distributed import Client

    dask = Path(sys.executable).with_name("dask")
    sched_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(sched_file)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.time() + 120
        while not sched_file.exists() and time.time() < deadline:
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        workers = [subprocess.Popen([str(dask), "worker", address, "--nthreads", "1", "--no-nanny",
                                     "--host", "127.0.0.1", "--no-dashboard", "--death-timeout", "60"],
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                   for _ in range(2)]
        procs += workers
        with Client(address, timeout=60) as c:
            c.wait_for_workers(2, timeout=120)
        # 8000 samples a batch, a 5 ms pause every 100: >= 0.4 s a task, 7 tasks on 2 workers
        spec = load_sweep(write(tmp_path, KILL.replace("{law}", paced_law(tmp_path, 5e-3))))
        out = tmp_path / "killed"
        result = {}
        thread = threading.Thread(target=lambda: result.update(
            s=run_sweep(spec, out, scheduler=address, progress=False)))
        thread.start()
        deadline = time.time() + 300
        stored = 0
        while time.time() < deadline:               # kill one worker once results are coming in
            if (out / "results.sqlite").exists():
                with ResultStore(out) as st_:
                    stored = st_.count()
                if stored >= 3:
                    break
            time.sleep(0.05)
        workers[0].send_signal(signal.SIGKILL)
        assert 3 <= stored < 20                     # killed mid-sweep
        workers[0].wait(timeout=30)
        thread.join(timeout=600)
        assert not thread.is_alive() and result["s"].done == 20 and result["s"].failed == 0
        with ResultStore(out) as st_:
            assert st_.count() == 20
        killed = load_table(out)
        assert killed["run_id"].is_unique and len(killed) == 20
    finally:
        for p in procs:
            p.kill()
            p.wait(timeout=30)
    # the same sweep without interruption, in this process
    with Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=":0") as c:
        run_sweep(spec, tmp_path / "whole", client=c, progress=False)
    whole = load_table(tmp_path / "whole")
    cols = [c for c in whole.columns if c not in ("elapsed", "worker")]
    pd.testing.assert_frame_equal(killed[cols].reset_index(drop=True), whole[cols].reset_index(drop=True))


def test_sweep_with_a_users_law(tmp_path):
    """`controller = "file.py:factory(...)"`: loaded on the workers, used in lockstep batches and
    single runs alike; each stored run is what simulate(controller=law) gives; other run ids."""
    from distributed import Client
    from fmu_switch import run_metrics, simulate
    from fmu_switch.controller import load_law
    example = Path(__file__).resolve().parents[1] / "examples" / "custom_law" / "impedance.py"
    ref = f"{example}:impedance_law(K=6000.0, B=120.0)"
    text = SMALL.replace('batch = 2', f'batch = 4\ncontroller = "{ref}"')
    spec = load_sweep(write(tmp_path, text))
    assert spec.controller == ref
    with Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=":0") as c:
        run_sweep(spec, tmp_path / "law", client=c, progress=False)
        run_sweep(load_sweep(write(tmp_path, SMALL, "paper.toml")), tmp_path / "paper", client=c, progress=False)
    table, paper = load_table(tmp_path / "law"), load_table(tmp_path / "paper")
    assert not set(table["run_id"]) & set(paper["run_id"])
    law = load_law(ref)
    for i in (0, 4, 8):
        m = run_metrics(simulate(spec.scenario_for(spec.points()[i]), controller=law))
        assert table.iloc[i]["force_rms_settled"] == m.force_rms_settled
        assert table.iloc[i]["peak_force"] == m.peak_force
    bad = SMALL.replace('batch = 2', 'controller = "no_such_module:law"')
    with pytest.raises(SweepFileError, match=r"`controller` = 'no_such_module:law'.*ModuleNotFoundError"):
        load_sweep(write(tmp_path, bad, "bad.toml"))
