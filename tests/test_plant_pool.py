"""simulate() reuses an open plant across calls (PlantFMU.borrowed), safely.

A run on a reused plant is the run on a fresh one bit for bit, whatever ran on it before;
a file changed on disk is opened anew; two threads never share a plant; a forked child
leaves its parent's plants and folders alone.
"""

import multiprocessing
import shutil
import threading
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from fmu_switch import plant as plant_module
from fmu_switch.cosim import run, simulate
from fmu_switch.interface import reference_fmu
from fmu_switch.params import load_scenario
from fmu_switch.plant import PlantFMU


@pytest.fixture
def empty_pool():
    plant_module._close_pool()
    yield plant_module._POOL
    plant_module._close_pool()


def _fresh(scenario, **kw):
    with PlantFMU(reference_fmu("CompliantContact" if scenario == "paper-fig5" else "RigidContact")) as p:
        return run(load_scenario(scenario, overrides=kw), p)


def test_a_reused_plant_gives_the_fresh_plants_run(empty_pool):
    first = simulate("paper-fig2", rate=10_000)
    simulate("paper-fig3", rate=10_000, overrides={"x0": -0.002})     # other values on the same plant
    again = simulate("paper-fig2", rate=10_000)
    assert sum(len(v) for v in empty_pool.values()) == 1                # one plant served all three
    fresh = _fresh("paper-fig2", rate=10_000)
    for df in (first, again):
        pd.testing.assert_frame_equal(df, fresh, check_exact=True)


def test_a_file_changed_on_disk_is_opened_anew(empty_pool, tmp_path):
    path = tmp_path / "plant.fmu"
    shutil.copy(reference_fmu("RigidContact"), path)
    a = simulate("paper-fig2", fmu=path, rate=10_000)
    (old,) = [p for v in empty_pool.values() for p in v]
    folder = old._dir
    shutil.copy(reference_fmu("CompliantContact"), path)               # same name, another FMU
    b = simulate("paper-fig5", fmu=path, rate=20_000)
    assert (a.attrs["model_name"], b.attrs["model_name"]) == ("RigidContact", "CompliantContact")
    assert old._fmu is None and not folder.exists()                     # the stale plant was closed
    np.testing.assert_array_equal(b["x_t"].to_numpy(), _fresh("paper-fig5", rate=20_000)["x_t"].to_numpy())


def test_two_threads_never_share_a_plant(empty_pool):
    want = _fresh("paper-fig2", rate=20_000)
    got, errors = [], []

    def work():
        try:
            for _ in range(4):
                got.append(simulate("paper-fig2", rate=20_000))
        except Exception as exc:       # pragma: no cover - reported below
            errors.append(exc)
    threads = [threading.Thread(target=work) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors and len(got) == 8
    for df in got:
        np.testing.assert_array_equal(df["F_e"].to_numpy(), want["F_e"].to_numpy())
    assert 1 <= sum(len(v) for v in empty_pool.values()) <= 2


def test_the_pool_keeps_at_most_pool_size_idle_plants(empty_pool, tmp_path, monkeypatch):
    monkeypatch.setattr(plant_module, "POOL_SIZE", 2)
    folders = []
    for i in range(4):
        path = tmp_path / f"p{i}.fmu"
        shutil.copy(reference_fmu("RigidContact"), path)
        simulate("paper-fig2", fmu=path, rate=5_000)
        folders.append([p for v in empty_pool.values() for p in v][-1]._dir)
    assert sum(len(v) for v in empty_pool.values()) == 2
    assert [f.exists() for f in folders] == [False, False, True, True]    # the least recently used closed


def _child(queue):
    df = simulate("paper-fig2", rate=5_000)
    plant_module._close_pool()            # what the child's exit would do: its own plants only
    queue.put(float(df["F_e"].max()))


def test_a_forked_child_leaves_its_parents_plants_alone(empty_pool):
    simulate("paper-fig2", rate=5_000)
    (parent_plant,) = [p for v in empty_pool.values() for p in v]
    folder = parent_plant._dir
    ctx = multiprocessing.get_context("fork")
    queue = ctx.Queue()
    child = ctx.Process(target=_child, args=(queue,))
    child.start()
    peak = queue.get(timeout=120)
    child.join(timeout=120)
    assert child.exitcode == 0 and folder.exists() and parent_plant._fmu is not None
    assert peak == float(simulate("paper-fig2", rate=5_000)["F_e"].max())


def test_a_scenario_file_changed_on_disk_is_read_anew(tmp_path):
    """Scenarios and trajectories are kept by the file's text: an edit is seen at the next call."""
    from fmu_switch.params import read_scenario_document
    doc, _ = read_scenario_document("paper-fig2")
    text = (Path(__file__).parents[1] / "src" / "fmu_switch" / "scenarios" / "paper-fig2.toml").read_text()
    path = tmp_path / "mine.toml"
    path.write_text(text)
    first = simulate(path, rate=5_000)
    assert text.count("\nb_f = 5.0") == 1
    path.write_text(text.replace("\nb_f = 5.0", "\nb_f = 9000.0"))
    second = simulate(path, rate=5_000)
    assert (first.attrs["parameters"]["b_f"], second.attrs["parameters"]["b_f"]) == (doc["controller"]["b_f"], 9000)
    assert not np.array_equal(first["F_c"].to_numpy(), second["F_c"].to_numpy())
    doc["controller"]["b_f"] = -1.0                     # the caller's copy: the cache is not touched
    assert read_scenario_document("paper-fig2")[0]["controller"]["b_f"] == 5
