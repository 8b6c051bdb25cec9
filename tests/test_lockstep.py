"""Lockstep batches: each run of a batch is the single-run master's run, bit for bit.

A batch mixes what a sweep mixes: other gains and wrists, measurement models
(quantisation, noise, delay) on some runs, a run that diverges, a run whose
FMU asks to stop, a run whose law raises; each must stop alone, with the
single run's rows, status, error and fault, while the others go on.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from fmu_switch import ParameterError, load_scenario
from fmu_switch.cosim import run
from fmu_switch.lockstep import run_lockstep, simulate_batch
from fmu_switch.measurement import MeasurementModel
from fmu_switch.plant import PlantFMU, reference_fmu


def _same(a, b):
    assert list(a.columns) == list(b.columns)
    for c in a.columns:
        if c == "mode":
            assert (a[c] == b[c]).all()
        else:
            np.testing.assert_array_equal(a[c].to_numpy(), b[c].to_numpy())
    for key in ("status", "error", "stopped_at", "fault", "skipped_parameters"):
        assert json.dumps(a.attrs[key], sort_keys=True) == json.dumps(b.attrs[key], sort_keys=True), key


@pytest.mark.parametrize("native", [True, False])
def test_rigid_batch_equals_single_runs(native, twin_fmu):
    base = load_scenario("paper-fig2", overrides={"rate": 10_000, "t_end": 0.25})
    scs = [base, base.with_overrides({"b_f": 9000.0}), base.with_overrides({"k_p": 9000.0, "k_d": 150.0}),
           base.with_overrides({"M": 1e-9}),                       # flies past the travel limit at once
           base.with_overrides({"x0": -0.0001}),                   # asks to stop at its travel limit
           base.with_overrides({"k_e": 2e6, "b_e": 30.0})]
    meas = [None, MeasurementModel(encoder_resolution=1e-6, force_noise=0.05, delay=1, seed=3), None, None,
            None, MeasurementModel(encoder_resolution=1e-7)]
    starts = [{}, {}, {}, {}, {"x_limit": 0.0005}, {}]
    plants = PlantFMU.instances(reference_fmu("RigidContact"), len(scs))
    # another tool's FMU in the same batch (other outputs), whose v turns nan: diverges
    scs.append(base)
    meas.append(None)
    starts.append({"nan_at": 0.05})
    plants.append(PlantFMU(twin_fmu))
    try:
        # a travel limit for one run only: its own start value, set on its own instance
        batch = run_lockstep(scs, plants, measurements=meas, start_values=starts, native=native)
        singles = [run(s, p, measurement=m, start_values=st, native=native)
                   for s, p, m, st in zip(scs, plants, meas, starts)]
    finally:
        for p in reversed(plants):
            p.close()
    statuses = [b.attrs["status"] for b in batch]
    assert statuses[3] == statuses[4] == "terminated" and statuses[6] == "diverged"
    # a sweep's records of the batch (the rigid runs measured together, the others one by one)
    from fmu_switch.sweep.worker import evaluate, evaluate_batch
    rigid = list(range(6))
    plants6 = PlantFMU.instances(reference_fmu("RigidContact"), 6)
    try:
        together = run_lockstep([scs[i] for i in rigid], plants6, measurements=[meas[i] for i in rigid],
                                start_values=[starts[i] for i in rigid], native=native, frames=None)
    finally:
        for p in reversed(plants6):
            p.close()
    assert evaluate_batch([scs[i] for i in rigid], together) == [evaluate(scs[i], singles[i]) for i in rigid]
    assert statuses.count("ok") == 4 and len(batch[0]) == 2501 and len(batch[6]) == 501
    for b, s in zip(batch, singles):
        _same(b, s)


@pytest.mark.parametrize("switch_on", ["x", "F_e"])
def test_law_in_c_equals_single_runs_through_failures(switch_on, twin_fmu):
    """The paper's law on ideal measurements runs in C between the checked rows: each run is still its
    single run bit for bit, through divergence, a stop request, another tool's FMU that turns nan,
    and a law whose output overflows to inf."""
    from fmu_switch import lockstep
    base = load_scenario("paper-fig2", overrides={"rate": 10_000, "t_end": 0.25})
    scs = [base, base.with_overrides({"b_f": 9000.0}), base.with_overrides({"k_p": 9000.0, "k_d": 150.0}),
           base.with_overrides({"M": 1e-9}), base.with_overrides({"x0": -0.0001}),
           base.with_overrides({"k_f": 1e308, "b_f": 1e308}),     # (3b) overflows at the first contact
           base]
    starts = [{}, {}, {}, {}, {"x_limit": 0.0005}, {}, {"nan_at": 0.05}]
    plants = PlantFMU.instances(reference_fmu("RigidContact"), 6) + [PlantFMU(twin_fmu)]
    try:
        batch = run_lockstep(scs, plants, start_values=starts, switch_on=switch_on)
        assert lockstep.timing["law_in_c"]
        singles = [run(s, p, start_values=st, switch_on=switch_on) for s, p, st in zip(scs, plants, starts)]
    finally:
        for p in reversed(plants):
            p.close()
    statuses = [b.attrs["status"] for b in batch]
    assert statuses[:3] == ["ok"] * 3 and statuses[3] != "ok" and statuses[4] == "terminated"
    assert statuses[5] == statuses[6] == "diverged"
    for b, s in zip(batch, singles):
        _same(b, s)


def test_wrist_batch_and_users_laws():
    base = load_scenario("paper-fig5", overrides={"rate": 5_000, "t_end": 0.2})
    scs = [base.with_overrides({"b_t": bt, "k_t": kt}) for bt in (20.0, 171.0, 600.0) for kt in (2e4, 5e4)]
    batch = simulate_batch(scs)
    for b, s in zip(batch, scs):
        _same(b, run(s, PlantFMU(reference_fmu("CompliantContact"))))
        assert "x_t" in b.columns

    def impedance(x, v, F_e, x_d, dx_d, ddx_d, F_d):           # numpy only: floats and arrays alike
        return 0.8 * ddx_d + 80.0 * (dx_d - v) + 4000.0 * (x_d - x)

    def no_contact(x, v, F_e, x_d, dx_d, ddx_d, F_d):           # raises for the runs that touch the wall
        if np.any(np.asarray(x) > 0.0):
            raise RuntimeError("no contact allowed")
        return impedance(x, v, F_e, x_d, dx_d, ddx_d, F_d)
    for law in (impedance, no_contact):
        for b, s in zip(simulate_batch(scs, controller=law), scs):
            _same(b, run(s, PlantFMU(reference_fmu("CompliantContact")), controller=law))
    stopped = [b.attrs["status"] for b in simulate_batch(scs, controller=no_contact)]
    assert set(stopped) == {"error"}                            # every wrist reaches the wall...
    assert len({b.attrs["stopped_at"] for b in simulate_batch(scs, controller=no_contact)}) == 1


def test_runs_of_different_families_are_refused():
    a = load_scenario("paper-fig2", overrides={"rate": 10_000})
    b = load_scenario("paper-fig2", overrides={"rate": 20_000})
    with pytest.raises(ParameterError, match="one family"):
        simulate_batch([a, b])


def test_bad_batch_input_is_named():
    from fmu_switch import FmuError
    assert simulate_batch([]) == []
    with pytest.raises(ParameterError, match=r"`n` = 0 .* integer >= 1"):
        PlantFMU.instances(reference_fmu("RigidContact"), 0)
    with pytest.raises(FmuError, match="nope.fmu does not exist"):
        PlantFMU.instances("nope.fmu", 2)
    base = load_scenario("paper-fig2", overrides={"rate": 10_000, "t_end": 0.01})
    plants = PlantFMU.instances(reference_fmu("RigidContact"), 2)
    try:
        with pytest.raises(ParameterError, match="start_values"):
            run_lockstep([base, base], plants, start_values=[{}])
    finally:
        for p in plants:
            p.close()


def test_arrays_without_pandas_are_the_frames():
    """frames=False (what a sweep evaluates) holds each frame's columns and attrs; the records agree."""
    from fmu_switch.sweep.worker import evaluate, evaluate_batch
    base = load_scenario("paper-fig5", overrides={"rate": 5_000, "t_end": 0.2})
    scs = [base.with_overrides({"b_t": bt}) for bt in (20.0, 171.0, 600.0)]
    plants = PlantFMU.instances(reference_fmu("CompliantContact"), len(scs))
    try:
        frames = run_lockstep(scs, plants)
        arrays = run_lockstep(scs, plants, frames=False)
        batch = run_lockstep(scs, plants, frames=None)
    finally:
        for p in reversed(plants):
            p.close()
    # the records measured on the batch's columns at once are each run's own, number for number
    assert evaluate_batch(scs, batch) == [evaluate(s, arr) for s, arr in zip(scs, arrays)]
    assert [r["status"] for r in evaluate_batch(scs, batch)] == ["ok"] * 3
    for s, df, arr in zip(scs, frames, arrays):
        assert arr.columns == list(df.columns) and len(arr) == len(df)
        _same(arr.to_frame(), df)
        assert evaluate(s, arr) == evaluate(s, df)
        # attrs entries are shared with every column pandas hands out, so they refuse changes
        with pytest.raises(TypeError, match="read-only"):
            df.attrs["parameters"]["M"] = 2.0
        assert df["x"].attrs["parameters"] is df.attrs["parameters"]
        assert json.loads(json.dumps(df.attrs["contact_windows"])) == [list(w) for w in df.attrs["contact_windows"]]
