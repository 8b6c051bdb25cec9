"""Faults in the middle of a co-simulation: the run stops cleanly, keeps what it
computed, and says when and why (``attrs["status"]``, ``["error"]``,
``["fault"]``, ``["stopped_at"]``).

Faults are injected with the pythonfmu twin of the rigid plant
(``tests/plants/RigidContactPy.py``: ``fail_at`` (a stop request: pythonfmu answers
a failed do_step with Discard and fmi2Terminated), ``nan_at``, ``inf_at``),
with parameters that the reference FMU itself refuses to integrate or that
make the loop diverge, and by replacing the bound FMI functions of the
reference FMU with ones that fail at step k.
Sampling at 2 kHz over 0.1 s: row k is t_k = k / 2000, a fault from
t = 0.05 s acts at k = 100.
"""
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from fmu_switch.controller import SwitchedController
from fmu_switch.cosim import run, simulate
from fmu_switch.params import load_scenario
from fmu_switch.plant import PlantFMU, reference_fmu
from fmu_switch.status import RunStatus

K, T_FAULT = 100, 0.05


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("paper-fig2", overrides={"t_end": 0.1, "rate": 2_000})


@pytest.fixture(scope="module")
def twin(twin_fmu):
    with PlantFMU(twin_fmu) as plant:
        yield plant


def _kept_rows_are_clean(df, n_rows):
    assert len(df) == n_rows
    assert np.allclose(df["time"], np.arange(n_rows) / 2_000, rtol=0, atol=1e-15)
    assert np.isfinite(df[["x", "v", "F_e", "F_c"]].to_numpy()[:-1]).all()


def test_pythonfmu_stop_request_is_termination(scenario, twin):
    """pythonfmu answers a do_step that returns False with Discard and fmi2Terminated = true:
    FMI 2's way of asking the master to stop (section 4.2.3), not a failed step."""
    df = run(scenario, twin, start_values={"fail_at": T_FAULT})
    a = df.attrs
    assert a["status"] == "terminated" and a["stopped_at"] == pytest.approx(T_FAULT)
    f = a["fault"]
    assert (f["cause"], f["function"], f["status"], f["status_name"]) == (
        "terminated", "fmi2DoStep (fmi2Terminated)", 2, "Discard")
    assert f["time"] == pytest.approx(T_FAULT)
    assert any("injected fault at t = 0.05" in m for m in f["log"])
    assert "the FMU asked to stop (fmi2DoStep (fmi2Terminated)) in the step from t = 0.05 s" in a["error"]
    _kept_rows_are_clean(df, K + 1)            # row k measured, F_c computed, then the stop
    assert math.isfinite(df["F_c"].iloc[-1])


@pytest.mark.parametrize("native", [True, False])
def test_discard_without_terminated_is_an_fmu_error(scenario, monkeypatch, native):
    """A Discard whose fmi2Terminated is false (the reference FMU cannot even answer it) is a failed step."""
    with PlantFMU(reference_fmu()) as plant:
        if native:
            monkeypatch.setattr(plant, "terminate_requested", lambda status: False)
            df = run(scenario, plant, start_values={"M": 1e-12})   # the FMU's own Error, compiled path
            assert df.attrs["fault"]["status_name"] == "Error"
            return
        _inject(plant, "step", K, 2, monkeypatch)
        df = run(scenario, plant, native=False)
    f = df.attrs["fault"]
    assert df.attrs["status"] == "fmu-error"
    assert (f["function"], f["status"], f["status_name"]) == ("fmi2DoStep", 2, "Discard")
    _kept_rows_are_clean(df, K + 1)


def test_error_at_a_step_from_the_reference_fmu():
    # M = 1e-12 kg: contact makes the plant too stiff for one 10 us step (> 1e7 sub-intervals)
    df = simulate("paper-fig2", t_end=0.01, overrides={"M": 1e-12})
    f = df.attrs["fault"]
    assert df.attrs["status"] == "fmu-error"
    assert (f["function"], f["status"], f["status_name"]) == ("fmi2DoStep", 3, "Error")
    assert f["time"] == pytest.approx(1e-5) and len(df) == 2
    assert any("sub-intervals" in m and "use a shorter communication step" in m for m in f["log"])
    assert "fmi2DoStep returned Error at t = 1e-05 s" in df.attrs["error"]


def _inject(plant, which, k, status, monkeypatch):
    """From the (k+1)-th call on, the bound FMI function ``which`` (get/set/step)
    returns ``status`` and the FMU logs why: a fault at the master/FMU boundary."""
    attr = {"get": "_get", "set": "_set", "step": "_step"}[which]
    real, calls = getattr(plant, attr), [0]

    def faulty(*args):
        calls[0] += 1
        if calls[0] > k:
            plant.log.append(f"[Error] injected {which} fault")
            return status
        return real(*args)
    monkeypatch.setattr(plant, attr, faulty)


@pytest.mark.parametrize("which, status, name, rows", [
    ("get", 3, "fmi2GetReal", K),          # row k incomplete: dropped
    ("get", 4, "fmi2GetReal", K),
    ("set", 3, "fmi2SetReal", K + 1),      # row k whole: kept
    ("step", 3, "fmi2DoStep", K + 1),
    ("step", 4, "fmi2DoStep", K + 1),
])
def test_failing_call_at_step_k(scenario, monkeypatch, which, status, name, rows):
    # each of get/set/step is called once per sample: the (k+1)-th call is at t_k = 0.05 s
    with PlantFMU(reference_fmu()) as plant:
        _inject(plant, which, K, status, monkeypatch)
        df = run(scenario, plant, native=False)          # the injection is in the Python calls
    f = df.attrs["fault"]
    assert df.attrs["status"] == "fmu-error"
    assert (f["function"], f["status"]) == (name, status)
    assert f["status_name"] == {3: "Error", 4: "Fatal"}[status]
    assert f["time"] == pytest.approx(T_FAULT) and f["log"][-1] == f"[Error] injected {which} fault"
    _kept_rows_are_clean(df, rows)
    assert df.attrs["stopped_at"] == pytest.approx((rows - 1) / 2_000)
    assert f"{name} returned {f['status_name']} at t = 0.05 s" in df.attrs["error"]


@pytest.mark.parametrize("fault, variable, value", [("nan_at", "v", math.nan),
                                                    ("inf_at", "F_e", math.inf)])
def test_non_finite_plant_output_is_divergence(scenario, twin, fault, variable, value):
    ok = run(scenario, twin)
    df = run(scenario, twin, start_values={fault: T_FAULT})
    a = df.attrs
    assert a["status"] == "diverged" and a["stopped_at"] == pytest.approx(T_FAULT)
    assert a["fault"]["variable"] == variable and a["fault"]["time"] == pytest.approx(T_FAULT)
    assert a["error"].startswith(f"{variable} = {value!r} at t = 0.05 s")
    assert len(df) == K + 1
    got = df[variable].iloc[-1]
    assert (math.isnan(got) if math.isnan(value) else got == value)
    # everything before the fault is the undisturbed run
    pd.testing.assert_frame_equal(df.iloc[:K], ok.iloc[:K], check_exact=True)


def test_position_divergence():
    # M = 1e-9 kg: the sampled loop is violently unstable, |x| passes 1e3 m
    df = simulate("paper-fig2", t_end=0.01, overrides={"M": 1e-9})
    f = df.attrs["fault"]
    assert df.attrs["status"] == "diverged" and f["variable"] == "x"
    assert abs(f["value"]) > 1e3 and abs(df["x"].iloc[-1]) > 1e3
    assert np.isfinite(df["x"].iloc[:-1]).all() and (abs(df["x"].iloc[:-1]) < 1e3).all()
    assert df.attrs["stopped_at"] == pytest.approx(df["time"].iloc[-1])


def test_non_finite_control_force_is_divergence(scenario, monkeypatch):
    original = SwitchedController.force_function

    def failing(self):
        law, calls = original(self), [0]

        def law_with_fault(*args):
            calls[0] += 1          # call 1 is F_c during initialisation, call k + 2 is sample k
            return math.nan if calls[0] > K + 1 else law(*args)
        return law_with_fault
    monkeypatch.setattr(SwitchedController, "force_function", failing)
    # the scalar law the Python loop calls (the compiled loop runs the law's C, generated from it)
    with PlantFMU(reference_fmu("RigidContact")) as plant:
        df = run(scenario, plant, native=False)
    a = df.attrs
    assert a["status"] == "diverged" and a["fault"]["variable"] == "F_c"
    assert a["stopped_at"] == pytest.approx(T_FAULT) and len(df) == K + 1
    assert math.isnan(df["F_c"].iloc[-1]) and np.isfinite(df["F_c"].iloc[:-1]).all()


@pytest.mark.parametrize("overrides, t_stop", [
    ({"k_f": 1e308, "b_f": 1e308, "t_end": 0.25}, 0.1),          # (3b) overflows at the first contact
    ({"M_a": 1e308, "M": 1e308, "t_end": 0.0006, "rate": 10_000}, 0.0006),   # (3a) at the last row only
])
def test_overflowing_law_is_divergence_in_the_compiled_loop_too(scenario, overrides, t_stop):
    """A law that overflows to inf: the compiled law-and-exchange loop ends the run as the Python loop
    does, with the same rows, status and fault, also at the last row (no exchange, no screen after it)."""
    from fmu_switch.measurement import MeasurementModel
    s = scenario.with_overrides(overrides)
    with PlantFMU(reference_fmu("RigidContact")) as plant, np.errstate(over="ignore"):
        fast = run(s, plant, measurement=MeasurementModel(seed=7))
        slow = run(s, plant, native=False, measurement=MeasurementModel(seed=7))
    assert fast.attrs["stopped_at"] == pytest.approx(t_stop)
    assert fast.attrs["measurement"] == slow.attrs["measurement"] and fast.attrs["measurement"]["seed"] == 7
    assert fast.attrs["status"] == "diverged" and fast.attrs["fault"]["variable"] == "F_c"
    assert not np.isfinite(fast["F_c"].iloc[-1]) and np.isfinite(fast["F_c"].iloc[:-1]).all()
    assert json.dumps(fast.attrs["fault"], sort_keys=True) == json.dumps(slow.attrs["fault"], sort_keys=True)
    for c in fast.columns:
        np.testing.assert_array_equal(fast[c].to_numpy(), slow[c].to_numpy())


def _cli(args, tmp_path, **env):
    exe = Path(sys.executable).with_name("fmu-switch")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "fmu_switch.cli"]
    return subprocess.run(cmd + args, capture_output=True, text=True, cwd=tmp_path, timeout=120,
                          env={**os.environ, **env})


def test_cli_failing_run_writes_partial_csv_and_exits_1(twin_fmu, tmp_path):
    res = _cli(["simulate", "paper-fig2", "--fmu", str(twin_fmu), "--rate", "2000", "--t-end", "0.1",
                "--out", "run.csv"], tmp_path, FMU_SWITCH_TWIN_FAULTS="fail_at=0.05")
    assert res.returncode == 1, res.stderr
    assert "Traceback" not in res.stderr + res.stdout
    assert "run stopped: the FMU asked to stop (fmi2DoStep (fmi2Terminated)) in the step from t = 0.05 s" \
        in res.stderr
    df = pd.read_csv(tmp_path / "run.csv")
    assert len(df) == K + 1 and df["time"].iloc[-1] == pytest.approx(T_FAULT)
    side = json.loads((tmp_path / "run.json").read_text())
    assert side["status"] == "terminated" and side["fault"]["status_name"] == "Discard"


def test_cli_diverging_run_exits_1(tmp_path):
    res = _cli(["simulate", "paper-fig2", "--t-end", "0.01", "--set", "M=1e-9", "--out", "run.csv"],
               tmp_path)
    assert res.returncode == 1 and "Traceback" not in res.stderr
    assert "run stopped: x = " in res.stderr and "diverged" in res.stdout
    assert (tmp_path / "run.csv").is_file()


def test_cli_rate_not_dividing_the_run_exits_2_before_running(tmp_path):
    res = _cli(["simulate", "paper-fig2", "--rate", "3000", "--t-end", "0.1001", "--out", "run.csv"],
               tmp_path)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert "t_end" in res.stderr and "rate = 3000 Hz" in res.stderr
    assert not (tmp_path / "run.csv").exists()


def test_the_divergence_bound_is_the_plants_own(monkeypatch):
    """The 1-DOF rule is declared by the plant (PlantFMU.DIVERGED, 1e3 m), as each arm's plant
    declares its own: from x0 = -5 um paper-fig2 swings out to x = -1.09 mm, so a plant with a
    bound of 0.5 mm ends the run at the first sample past it, in the single run from Python and
    in a lockstep batch with the law in C alike (the C screen reads the same bound)."""
    from fmu_switch.lockstep import run_lockstep
    s = load_scenario("paper-fig2", overrides={"rate": 10_000, "t_end": 0.2, "x0": -5e-6})
    with PlantFMU(reference_fmu()) as plant:
        free = run(s, plant)
        monkeypatch.setattr(PlantFMU, "DIVERGED", 5e-4)
        single = run(s, plant, native=False)
        (batch,) = run_lockstep([s], [plant])
    assert free.attrs["status"] == RunStatus.OK and free["x"].min() < -1e-3
    k = int(np.flatnonzero(np.abs(free["x"].to_numpy()) >= 5e-4)[0])      # the first sample past it
    for df in (single, batch):
        assert df.attrs["status"] == RunStatus.DIVERGED and df.attrs["fault"]["variable"] == "x"
        assert len(df) == k + 1 and df.attrs["stopped_at"] == free["time"].iloc[k]
        np.testing.assert_array_equal(df["x"].to_numpy(), free["x"].to_numpy()[: k + 1])


def test_a_batch_of_plants_with_other_divergence_bounds_is_refused_by_name():
    from fmu_switch.errors import ParameterError
    from fmu_switch.lockstep import run_lockstep

    class Strict(PlantFMU):
        DIVERGED = 0.5
    s = load_scenario("paper-fig2", overrides={"rate": 10_000, "t_end": 0.01})
    with PlantFMU(reference_fmu()) as a, Strict(reference_fmu()) as b:
        with pytest.raises(ParameterError, match=r"\[0.5, 1000.0\].*one divergence bound"):
            run_lockstep([s, s], [a, b])
