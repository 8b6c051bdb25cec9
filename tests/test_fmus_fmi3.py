"""The FMI 3.0 reference FMUs fmus/fmi3/RigidContact.fmu and CompliantContact.fmu.

``fmpy validate``; Co-Simulation with early return stops at the contact
instant of the exact solution; results equal the FMI 2.0 Co-Simulation;
Model Exchange under CVode; FMU state round trip; bad input refused; the
travel limit x_limit (terminateSimulation in CS and ME).
"""
import functools
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave

sys.path.insert(0, str(Path(__file__).parent))
import fmu_exact as fe  # noqa: E402
import test_fmus as t2  # noqa: E402  (scenarios and the FMI 2.0 driver)

ROOT = Path(__file__).resolve().parents[1]
FMUS3 = {"RigidContact": ROOT / "fmus" / "fmi3" / "RigidContact.fmu",
         "CompliantContact": ROOT / "fmus" / "fmi3" / "CompliantContact.fmu"}
FMPY = str(Path(sys.executable).with_name("fmpy"))


@functools.lru_cache(maxsize=None)
def unzipped(name):
    return extract(str(FMUS3[name]))


@functools.lru_cache(maxsize=None)
def vrs(name):
    md = read_model_description(str(FMUS3[name]))
    return {v.name: v.valueReference for v in md.modelVariables}


def slave(name, sv=None, events=None, **kw):
    md = read_model_description(str(FMUS3[name]))
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipped(name),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="test3")

    def log(env, status, category, message):
        if events is not None:
            events.append((status, category.decode(), message.decode()))
    fmu.instantiate(logMessage=log, **kw)
    if sv:
        fmu.setFloat64([vrs(name)[k] for k in sv], list(sv.values()))
    return fmu


@pytest.mark.parametrize("name", list(FMUS3))
def test_fmpy_validate_fmi3(name):
    res = subprocess.run([FMPY, "validate", str(FMUS3[name])], capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "No problems found" in res.stdout
    md = read_model_description(str(FMUS3[name]))
    assert md.fmiVersion == "3.0"
    assert md.coSimulation.hasEventMode and md.coSimulation.canReturnEarlyAfterIntermediateUpdate
    assert md.modelExchange is not None


@pytest.mark.parametrize("name", list(FMUS3))
@pytest.mark.parametrize("h", [1e-5, 1e-3])
def test_cs_equals_fmi2_cs(name, h):
    """Same sources, same numbers: FMI 3.0 CS == FMI 2.0 CS at every point."""
    F, x0 = t2.forces(name, "random")
    two = t2.run_cs(name, F, x0, h)
    ref = vrs(name)
    fmu = slave(name, t2.start_values(name, x0))
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    out_vr = [ref[s] for s in t2.signals(name)]
    u = np.repeat(F, round(t2.TICK / h))
    Y = [fmu.getFloat64(out_vr)]
    for k, uk in enumerate(u):
        fmu.setFloat64([ref["F_c"]], [uk])
        event, terminate, early, last = fmu.doStep(k * h, h)
        assert not early and last == pytest.approx((k + 1) * h, rel=1e-15)
        Y.append(fmu.getFloat64(out_vr))
    fmu.terminate()
    fmu.freeInstance()
    Y = np.array(Y)
    for i, s in enumerate(t2.signals(name)):
        assert np.array_equal(Y[:, i], two[s]), s


@pytest.mark.parametrize("name", list(FMUS3))
@pytest.mark.parametrize("event_mode", [False, True])
def test_cs_early_return_at_contact_instant(name, event_mode):
    """With early return the master sees each contact make/break instant."""
    F, x0 = t2.forces(name, "random")
    h = 1e-3                                   # coarse: several crossings per step
    exact = fe.simulate_held(t2.plant_of(name), t2.initial_state(name, x0), F, h)
    ref = vrs(name)
    gap = "x" if name == "RigidContact" else "x_t"
    updates = []

    def intermediate(env, time, set_requested, get_allowed, step_finished, can_return,
                     early_requested, early_time):
        updates.append(time)

    fmu = slave(name, t2.start_values(name, x0), eventModeUsed=event_mode,
                earlyReturnAllowed=True, intermediateUpdate=intermediate)
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    if event_mode:
        fmu.updateDiscreteStates()
        fmu.enterStepMode()
    returns, end_states = [], []
    for k, Fk in enumerate(F):
        t, t_end = k * h, (k + 1) * h
        fmu.setFloat64([ref["F_c"]], [Fk])
        while True:
            event, terminate, early, last = fmu.doStep(t, t_end - t)
            if not early:
                break
            returns.append(last)
            g = fmu.getFloat64([ref[gap]])[0]
            assert event == event_mode
            if event_mode:
                fmu.enterEventMode()
                fmu.updateDiscreteStates()
                fmu.enterStepMode()
            end_states.append(g)
            t = last
        end_states_k = fmu.getFloat64([ref[s] for s in t2.signals(name)])
    fmu.terminate()
    fmu.freeInstance()
    crossings = np.array([c[0] for c in exact["crossings"]])
    assert len(crossings) >= 10
    assert len(returns) == len(crossings)
    # the contact instant: each crossing is located to a few ulp, the bound
    # covers the ~1e-10 relative drift of the two trajectories after 50 ms
    assert np.abs(np.array(returns) - crossings).max() <= 1e-12
    assert updates == returns                                        # callback at each
    # just past a make the tip is in contact, just past a break it is free
    made = np.array([c[1] for c in exact["crossings"]]) == fe.CONTACT
    assert np.all((np.array(end_states) > 0) == made)
    # and the final state equals the exact solution
    final = {s: exact[s][-1] for s in t2.signals(name)}
    for s, value in zip(t2.signals(name), end_states_k):
        assert value == pytest.approx(final[s], rel=1e-8, abs=1e-10 * max(1.0, abs(final[s])))


def test_fmpy_simulate_fmi3_cs_and_me():
    r = t2.reference("RigidContact", "drop")
    sv = dict(F_c=10.0, x0=-1e-3)
    cs = simulate_fmu(str(FMUS3["RigidContact"]), fmi_type="CoSimulation", start_values=sv,
                      stop_time=0.05, output_interval=1e-5)
    idx = np.round(cs["time"] / t2.H_REF).astype(int)
    assert np.abs(cs["x"] - r["x"][idx]).max() <= 1e-6 * np.abs(r["x"]).max()
    me = simulate_fmu(str(FMUS3["RigidContact"]), fmi_type="ModelExchange", start_values=sv,
                      stop_time=0.02, output_interval=1e-5, relative_tolerance=1e-8)
    t = me["time"]
    grid = np.isclose(t / 1e-5, np.round(t / 1e-5), rtol=0, atol=1e-6)
    idx = np.round(t[grid] / t2.H_REF).astype(int)
    assert np.abs(me["x"][grid] - r["x"][idx]).max() <= 1e-5 * np.abs(r["x"]).max()


@pytest.mark.parametrize("name", list(FMUS3))
def test_fmi3_state_round_trip(name):
    F, x0 = t2.forces(name, "random")
    ref = vrs(name)
    out_vr = [ref[s] for s in t2.signals(name)]
    fmu = slave(name, t2.start_values(name, x0))
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    h = 1e-4

    def advance(k0, k1):
        Y = []
        for k in range(k0, k1):
            fmu.setFloat64([ref["F_c"]], [F[k // 10]])
            fmu.doStep(k * h, h)
            Y.append(fmu.getFloat64(out_vr))
        return np.array(Y)

    advance(0, 100)
    state = fmu.getFMUState()
    blob = fmu.serializeFMUState(state)
    first = advance(100, 300)
    fmu.setFMUState(fmu.deserializeFMUState(blob))
    second = advance(100, 300)
    fmu.terminate()
    fmu.freeInstance()
    assert np.array_equal(first, second)


@pytest.mark.parametrize("name", list(FMUS3))
def test_fmi3_bad_input_refused(name):
    log = []
    fmu = slave(name, events=log)
    ref = vrs(name)
    for var, value in [("M", -1.0), ("k_e", 0.0), ("b_e", float("nan")), ("b", -2.0),
                       ("x_limit", 0.0), ("x_limit", -1.0), ("x_limit", float("nan"))]:
        n = len(log)
        with pytest.raises(FMICallException) as exc:
            fmu.setFloat64([ref[var]], [value])
        assert exc.value.status == 3
        assert any(f"{var} (vr {ref[var]}) = {value:g}" in m for _, _, m in log[n:]), log[n:]
    with pytest.raises(FMICallException):
        fmu.getFloat64([4711])
    assert "4711" in log[-1][2]
    fmu.freeInstance()


# -------------------------------------------------------------- travel limit

@pytest.mark.parametrize("name, case", list(t2.LIMIT_CASES))
@pytest.mark.parametrize("early_allowed", [False, True])
def test_cs_terminates_at_travel_limit(name, case, early_allowed):
    """FMI 3 CS: fmi3OK with terminateSimulation = true, lastSuccessfulTime the
    exact instant |x| = x_limit; earlyReturn only when allowed; then refused."""
    x0, F, level = t2.LIMIT_CASES[(name, case)]
    t_star, _ = t2.first_reach(name, x0, F, level)
    ref = vrs(name)
    log = []
    fmu = slave(name, dict(t2.start_values(name, x0), x_limit=level), events=log,
                earlyReturnAllowed=early_allowed)
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    fmu.setFloat64([ref["F_c"]], [F])
    h = 1e-3
    t, terminate = 0.0, False
    for k in range(200):
        t_end = (k + 1) * h
        while True:                   # early returns at contact changes: go on
            event, terminate, early, last = fmu.doStep(t, t_end - t)
            if terminate or not early:
                break
            assert early_allowed and last < t_end
            t = last
        if terminate:
            break
        assert last == pytest.approx(t_end, rel=1e-15)
        t = last
    else:
        pytest.fail("no terminateSimulation")
    assert k == int(t_star / h)
    assert abs(last - t_star) <= 1e-12, (last, t_star)
    assert early == early_allowed and not event
    x, time = fmu.getFloat64([ref["x"], ref["time"]])
    assert time == last and abs(abs(x) - level) <= 1e-9 * level
    with pytest.raises(FMICallException) as exc:
        fmu.doStep(last, h)
    assert exc.value.status == 3
    assert "asked to terminate" in log[-1][2] and "x_limit" in log[-1][2]
    fmu.terminate()
    fmu.freeInstance()


@pytest.mark.parametrize("name, case", list(t2.LIMIT_CASES))
def test_me_cvode_terminates_at_travel_limit_fmi3(name, case):
    """FMI 3 ME under fmpy's CVode: fmi3UpdateDiscreteStates sets
    terminateSimulation at the event of indicator x_limit -/+ x."""
    x0, F, level = t2.LIMIT_CASES[(name, case)]
    t_star, _ = t2.first_reach(name, x0, F, level)
    md = read_model_description(str(FMUS3[name]))
    assert md.numberOfEventIndicators == 3
    sv = dict(t2.start_values(name, x0), F_c=F, x_limit=level)
    res = simulate_fmu(str(FMUS3[name]), fmi_type="ModelExchange", start_values=sv,
                       stop_time=0.1, output_interval=1e-5, relative_tolerance=1e-8)
    t_end, x_end = res["time"][-1], res["x"][-1]
    assert t_end < 0.1 - 1e-3
    assert abs(t_end - t_star) <= 1e-6, (t_end, t_star)
    assert abs(abs(x_end) - level) <= 1e-4 * level


def test_fmpy_simulate_fmi3_cs_stops_at_travel_limit():
    """fmpy's own FMI 3 master stops at the requested instant (early return)."""
    x0, F, level = t2.LIMIT_CASES[("RigidContact", "free")]
    t_star, _ = t2.first_reach("RigidContact", x0, F, level)
    res = simulate_fmu(str(FMUS3["RigidContact"]), fmi_type="CoSimulation",
                       start_values=dict(x0=x0, F_c=F, x_limit=level), stop_time=0.1,
                       output_interval=1e-3, early_return_allowed=True)
    assert abs(res["time"][-1] - t_star) <= 1e-12
    assert abs(res["x"][-1] + level) <= 1e-9 * level
