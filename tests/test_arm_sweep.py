"""A planar-press sweep task (fmu_switch.sweep.worker.run_batch) runs each family in lockstep
(fmu_switch.arm.loop.run_arm_batch: one compiled call advances every run) on pooled instances of
one FMU, reset between tasks (PlanarArmFMU.borrowed): each run is its single run bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

import fmu_switch as fs
from fmu_switch.arm.planar import plant as planar_plant
from fmu_switch.arm.planar.cosim import PlanarStretch
from fmu_switch.arm.planar.plant import planar_arm_fmu
from fmu_switch.sweep import Plan, run_batch, sweep_from_dict, worker

GRID = {"b_f": [5.0, 9000.0], "mass_scale": [0.8, 1.0], "v_tan_d": [0.0, 0.05]}


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_each_run_of_a_planar_press_sweep_batch_is_its_single_run(monkeypatch, fmi_version):
    fmu = planar_arm_fmu(fmi_version)
    spec = sweep_from_dict({"scenario": "planar-press", "rate": 1e5, "t_end": 0.15, "fmu": str(fmu), "grid": GRID})
    plan = Plan(spec)
    items = [(r.run_id, r.params) for r in plan.chunk(0, 8)]
    frames, made, together = [], [], []
    evaluate, fmpy_object = worker.evaluate, planar_plant.fmpy_object
    run_together = PlanarStretch.run_together
    monkeypatch.setattr(worker, "evaluate", lambda s, df: (frames.append(df), evaluate(s, df))[1])
    monkeypatch.setattr(planar_plant, "fmpy_object", lambda *a, **k: (made.append(1), fmpy_object(*a, **k))[1])
    monkeypatch.setattr(PlanarStretch, "run_together",
                        staticmethod(lambda st, k: (together.append(len(st)), run_together(st, k))[1]))
    records = run_batch(spec.scenario, items, plan.payload)
    assert len(frames) == len(items) == 8 and all(r["result"]["status"] == "ok" for r in records)
    assert together == [8]                    # the family's 8 runs in one lockstep call
    assert len(made) <= 8                     # an instance per run of the family (none when the pool had them)
    assert len({f.attrs["fmu"] for f in frames}) == 1
    made.clear()
    run_batch(spec.scenario, items, plan.payload)
    assert made == []                         # the next task's runs take the pooled instances, reset
    bounced = set()
    for (_, params), got in zip(items, frames):
        single = fs.simulate("planar-press", overrides=params, rate=1e5, t_end=0.15, fmu=fmu)
        assert list(got.columns) == list(single.columns) and len(got) == len(single)
        for c in single.columns:
            assert np.array_equal(got[c].to_numpy(), single[c].to_numpy()), (params, c)
        bounced.add(bool((got["x"].to_numpy() > 0).any()))
    assert bounced == {True}                   # every run reached the wall: the reset state was exercised
