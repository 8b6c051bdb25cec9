"""Panda families in lockstep and pooled Panda instances: a family of panda-press runs in one
compiled call (fmu_switch_panda_run_many through PandaStretch.run_together), a Panda sweep task
batching its families, and CompiledPandaFMU.borrowed (the process's pool, fmi2Reset between runs);
every run its single, unpooled run bit for bit, columns and attrs."""

import numpy as np
import pytest

from fmu_switch.arm.panda.model import missing_robot_packages
from fmu_switch.toolchain import c_compiler

if missing_robot_packages():
    pytest.skip(f"needs {', '.join(missing_robot_packages())} (the test extra)", allow_module_level=True)
if c_compiler() is None:
    pytest.skip("the compiled Panda needs a C compiler", allow_module_level=True)

from fmu_switch import plant as plant_module  # noqa: E402
from fmu_switch.arm.panda import plant as panda_plant  # noqa: E402
from fmu_switch.arm.panda.cosim import PandaStretch, simulate_panda, simulate_panda_batch  # noqa: E402
from fmu_switch.arm.scenario import load_arm_scenario  # noqa: E402
from fmu_switch.status import RunStatus  # noqa: E402

#: 0.12 s: the approach and the impact (contact made at 0.099 s); b_f = 1e300 makes (3b)'s force
#: infinite at the impact, and the FMU's doStep fails there (its state does not stay finite)
T_END = 0.12
FAMILY = ({"b_f": 20.0}, {"b_f": 1e300}, {"b_f": 60.0, "mass_scale": 0.9})


@pytest.fixture
def empty_pool():
    plant_module._close_pool()
    yield
    plant_module._close_pool()


@pytest.fixture(scope="module")
def family():
    runs = [load_arm_scenario("panda-press", overrides={**o, "t_end": T_END}) for o in FAMILY]
    return runs, [simulate_panda(s) for s in runs]


def _same(got, single):
    assert list(got.columns) == list(single.columns) and len(got) == len(single)
    for c in single.columns:
        assert np.array_equal(got[c].to_numpy(), single[c].to_numpy()), c
    assert got.attrs == single.attrs


def _counting(monkeypatch, calls):
    run_together = PandaStretch.run_together
    monkeypatch.setattr(PandaStretch, "run_together",
                        staticmethod(lambda st, k: (calls.append(len(st)), run_together(st, k))[1]))


def test_a_panda_family_in_lockstep_is_its_single_runs_and_a_failing_run_stops_alone(family, monkeypatch):
    """Three panda-press runs advance in one lockstep call; each frame (columns, attrs) is its
    simulate_panda's; the run whose force is infinite at the impact ends alone, as an FMU error."""
    runs, singles = family
    calls = []
    _counting(monkeypatch, calls)
    batch = simulate_panda_batch(runs)
    assert calls == [3]
    for got, single in zip(batch, singles):
        _same(got, single)
    assert [b.attrs["status"] for b in batch] == [RunStatus.OK, RunStatus.FMU_ERROR, RunStatus.OK]
    assert len(batch[1]) < len(batch[0]) == len(batch[2]) == 1201
    assert batch[1].attrs["fault"]["function"] == "fmi2DoStep"
    assert all((b["mode"] == "contact").any() for b in batch)          # every run reached the surface
    assert not np.array_equal(batch[0]["F_c"].to_numpy(), batch[2]["F_c"].to_numpy())


def test_pooled_panda_runs_reuse_reset_instances_and_are_the_unpooled_runs(family, empty_pool, monkeypatch):
    """simulate_panda(pooled=True) and a pooled lockstep family take instances from the process's
    pool (one instantiation for two single runs; a family's call instantiates only what the pool
    lacks, and the instance of the run that failed is freed, not kept), and give every unpooled run's rows bit for bit."""
    runs, singles = family
    made = []
    fmpy_object = panda_plant.fmpy_object
    monkeypatch.setattr(panda_plant, "fmpy_object", lambda *a, **k: (made.append(1), fmpy_object(*a, **k))[1])
    for s, single in zip(runs[::2], singles[::2]):
        _same(simulate_panda(s, pooled=True), single)
    assert len(made) == 1                    # the second run took the first's instance, reset
    made.clear()
    for _ in range(2):
        for got, single in zip(simulate_panda_batch(runs, pooled=True), singles):
            _same(got, single)
    # the pool held 1 (2 new), then the 2 whose runs ended well (1 new); the failed instance is freed
    assert len(made) == 3
    idle = [p for v in plant_module._POOL.values() for p in v]
    assert len(idle) == 2 and all(p._idle and not p._failed for p in idle)


def test_each_run_of_a_panda_press_sweep_batch_is_its_single_run(monkeypatch):
    """A panda-press sweep task (sweep.worker.run_batch) runs its family in one lockstep call on
    pooled instances of the sweep's FMU; each run is its simulate_panda on that FMU bit for bit."""
    import fmu_switch as fs
    from fmu_switch.arm.panda.compiled import compiled_panda_fmu
    from fmu_switch.sweep import Plan, run_batch, sweep_from_dict, worker
    fmu = compiled_panda_fmu()
    grid = {"b_f": [20.0, 60.0], "mass_scale": [0.8, 1.0]}
    spec = sweep_from_dict({"scenario": "panda-press", "t_end": T_END, "fmu": str(fmu), "grid": grid})
    plan = Plan(spec)
    items = [(r.run_id, r.params) for r in plan.chunk(0, 4)]
    frames, calls = [], []
    evaluate = worker.evaluate
    monkeypatch.setattr(worker, "evaluate", lambda s, df: (frames.append(df), evaluate(s, df))[1])
    _counting(monkeypatch, calls)
    records = run_batch(spec.scenario, items, plan.payload)
    assert len(frames) == len(items) == 4 and all(r["result"]["status"] == "ok" for r in records)
    assert calls == [4]
    for (_, params), got in zip(items, frames):
        single = fs.simulate("panda-press", overrides=params, t_end=T_END, fmu=got.attrs["fmu"])
        _same(got, single)


def test_a_failed_get_of_a_pooled_panda_is_an_fmu_error_and_frees_the_instance(empty_pool, monkeypatch):
    """A get that fails inside a run (the law from Python, so the loop reads every row through
    outputs()) ends it as "fmu-error" naming fmi2GetReal, as a failure inside the C stretch does,
    and the instance is freed, not handed back to the pool."""
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave
    calls = [0]
    get_real = FMU2Slave.getReal

    def failing(self, vr):
        calls[0] += 1
        if calls[0] == 5:
            raise FMICallException("fmi2GetReal", 3)
        return get_real(self, vr)
    monkeypatch.setattr(FMU2Slave, "getReal", failing)
    df = simulate_panda("panda-press", t_end=0.01, pooled=True, law="python")
    f = df.attrs["fault"]
    assert df.attrs["status"] == RunStatus.FMU_ERROR and (f["function"], f["status"]) == ("fmi2GetReal", 3)
    assert len(df) == 4                                    # rows 0 .. 3; the get of row 4 failed
    assert sum(len(v) for v in plant_module._POOL.values()) == 0
