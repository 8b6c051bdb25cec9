"""The FMI 2.0 reference FMUs fmus/RigidContact.fmu and fmus/CompliantContact.fmu.

Accuracy against the exact piecewise-linear solution (tests/fmu_exact.py),
Model Exchange under fmpy's CVode, ``fmpy validate`` / ``fmpy simulate``,
FMU state round trips, refusal of bad input, and the travel limit
``x_limit`` with which the FMU asks the master to stop.
"""
import functools
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Model, FMU2Slave
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Terminated, fmi2LastSuccessfulTime, fmi2DoStepStatus
from scipy.linalg import expm
from scipy.optimize import brentq

sys.path.insert(0, str(Path(__file__).parent))
import fmu_exact as fe  # noqa: E402
from fmu_log import Log  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FMUS = {"RigidContact": ROOT / "fmus" / "RigidContact.fmu",
        "CompliantContact": ROOT / "fmus" / "CompliantContact.fmu"}
FMPY = str(Path(sys.executable).with_name("fmpy"))
H_REF = 1e-6                  # reference grid; the input changes every TICK
TICK = 1e-3
N_TICKS = 50                  # 50 ms
STEPS = [1e-6, 1e-5, 1e-4, 1e-3]
RTOL_PEAK = 1e-6              # error <= 1e-6 of the signal's peak


def plant_of(name):
    return fe.rigid_plant() if name == "RigidContact" else fe.compliant_plant()


def initial_state(name, x0):
    return [x0, 0.0] if name == "RigidContact" else [x0, 0.0, x0, 0.0]


def start_values(name, x0):
    sv = {"x0": x0, "v0": 0.0}
    if name == "CompliantContact":
        sv.update(x_t0=x0, v_t0=0.0)
    return sv


def forces(name, scenario):
    """Held force per 1 ms tick (N) and the start position (m)."""
    if scenario == "drop":                       # constant push onto the wall
        return np.full(N_TICKS, 10.0), -1e-3
    if name == "RigidContact":                   # random pushes: repeated bounces
        return np.random.default_rng(2).uniform(50.0, 250.0, N_TICKS), -5e-4
    rng = np.random.default_rng(1)               # alternating push/pull: chatter
    k = np.arange(N_TICKS)
    return (-1.0) ** k * rng.uniform(200.0, 600.0, N_TICKS) + rng.uniform(0.0, 80.0, N_TICKS), -2e-4


@functools.lru_cache(maxsize=None)
def reference(name, scenario):
    F, x0 = forces(name, scenario)
    per = round(TICK / H_REF)
    return fe.simulate_held(plant_of(name), initial_state(name, x0), np.repeat(F, per), H_REF)


@functools.lru_cache(maxsize=None)
def unzipped(name):
    return extract(str(FMUS[name]))


def signals(name):
    return ["x", "v", "F_e"] + (["x_t", "v_t", "F_t"] if name == "CompliantContact" else [])


def vrs(name):
    md = read_model_description(str(FMUS[name]))
    return {v.name: v.valueReference for v in md.modelVariables}


def slave(name, sv=None, log=None, cls=FMU2Slave):
    md = read_model_description(str(FMUS[name]))
    fmu = cls(guid=md.guid, unzipDirectory=unzipped(name),
              modelIdentifier=md.coSimulation.modelIdentifier, instanceName="test")
    fmu.instantiate(callbacks=log.callbacks() if log else None)
    if sv:
        ref = vrs(name)
        fmu.setReal([ref[k] for k in sv], list(sv.values()))
    return fmu


def run_cs(name, F_ticks, x0, h):
    """Drive the FMU in CS at step h with F held per tick; outputs at t_k."""
    ref = vrs(name)
    fmu = slave(name, start_values(name, x0))
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    per = round(TICK / h)
    u = np.repeat(F_ticks, per)
    out_vr = [ref[s] for s in signals(name)]
    Y = np.empty((len(u) + 1, len(out_vr)))
    Y[0] = fmu.getReal(out_vr)
    vr_F = [ref["F_c"]]
    for k, uk in enumerate(u):
        fmu.setReal(vr_F, [uk])
        fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        Y[k + 1] = fmu.getReal(out_vr)
    fmu.terminate()
    fmu.freeInstance()
    return {s: Y[:, i] for i, s in enumerate(signals(name))}


def rel_errors(name, scenario, h, got):
    r = reference(name, scenario)
    stride = round(h / H_REF)
    return {s: np.abs(got[s] - r[s][::stride]).max() / np.abs(r[s]).max() for s in signals(name)}


# ------------------------------------------------------------------ accuracy

@pytest.mark.parametrize("name", list(FMUS))
@pytest.mark.parametrize("scenario", ["drop", "random"])
def test_reference_has_contacts(name, scenario):
    """The scenarios exercise what they claim: contact make and break."""
    n = len(reference(name, scenario)["crossings"])
    assert n >= (1 if scenario == "drop" else 10), n


@pytest.mark.parametrize("name", list(FMUS))
@pytest.mark.parametrize("scenario", ["drop", "random"])
@pytest.mark.parametrize("h", STEPS)
def test_cs_matches_exact_solution(name, scenario, h):
    """Error at every communication point <= 1e-6 of the signal's peak."""
    F, x0 = forces(name, scenario)
    got = run_cs(name, F, x0, h)
    err = rel_errors(name, scenario, h, got)
    assert max(err.values()) <= RTOL_PEAK, err


@pytest.mark.parametrize("name", list(FMUS))
def test_me_cvode_matches_exact_solution(name):
    """Model Exchange under CVode locates contact via the event indicator."""
    rtol = 1e-8
    x0 = -1e-3
    r = reference(name, "drop")
    sv = dict(start_values(name, x0), F_c=10.0)
    res = simulate_fmu(str(FMUS[name]), fmi_type="ModelExchange", start_values=sv,
                       stop_time=0.02, output_interval=1e-5, relative_tolerance=rtol)
    # fmpy adds rows at events; compare at the regular grid points
    t = res["time"]
    keep = np.isclose(t / 1e-5, np.round(t / 1e-5), rtol=0, atol=1e-6)
    _, first = np.unique(np.round(t[keep] / 1e-5).astype(int), return_index=True)
    rows = res[keep][first]
    idx = np.round(rows["time"] / H_REF).astype(int)
    for s in ["x", "v"]:
        err = np.abs(rows[s] - r[s][idx]).max() / np.abs(r[s]).max()
        assert err < 1e3 * rtol, (s, err)
    # the contact time (first row with x > 0) agrees to the output grid
    gap = "x" if name == "RigidContact" else "x_t"
    t_contact = r["crossings"][0][0]
    assert abs(rows["time"][np.argmax(rows[gap] > 0)] - t_contact) <= 1e-5 + 1e-12


# ------------------------------------------------------------- fmpy commands

@pytest.mark.parametrize("name", list(FMUS))
def test_fmpy_validate(name):
    res = subprocess.run([FMPY, "validate", str(FMUS[name])], capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "No problems found" in res.stdout


def test_fmpy_simulate_command(tmp_path):
    out = tmp_path / "out.csv"
    res = subprocess.run([FMPY, "simulate", str(FMUS["RigidContact"]), "--start-values",
                          "F_c", "10", "x0", "-0.001", "--output-interval", "1e-5",
                          "--output-file", str(out)], capture_output=True, text=True,
                         cwd=tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert data["time"][-1] == pytest.approx(0.1)       # DefaultExperiment
    assert np.allclose(np.diff(data["time"]), 1e-5)
    assert data["x"][0] == -0.001
    # free fall under 10 N until contact at sqrt(2 * 0.001 / 10) s, exactly (1)
    t = data["time"]
    free = t < 0.014
    assert np.allclose(data["x"][free], -0.001 + 5.0 * t[free] ** 2, rtol=0, atol=1e-12)
    assert data["F_e"].max() == pytest.approx(reference("RigidContact", "drop")["F_e"].max(),
                                              rel=1e-6)


def test_default_experiment_and_units():
    for name, path in FMUS.items():
        md = read_model_description(str(path))
        de = md.defaultExperiment
        assert (float(de.startTime), float(de.stopTime), float(de.stepSize)) == (0.0, 0.1, 1e-5)
        units = {v.name: (v.unit or (v.declaredType.unit if v.declaredType else None))
                 for v in md.modelVariables}
        assert units["M"] == "kg" and units["b"] == "N.s/m" and units["k_e"] == "N/m"
        assert units["x"] == "m" and units["v"] == "m/s" and units["F_c"] == "N"
        causality = {v.name: v.causality for v in md.modelVariables}
        assert causality["F_c"] == "input"
        assert {causality[s] for s in signals(name)} == {"output"}
        assert md.coSimulation.canHandleVariableCommunicationStepSize
        assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
        # the contact gap, then the travel-limit margins x_limit - x, x_limit + x
        assert md.numberOfEventIndicators == 3
        assert units["x_limit"] == "m" and causality["x_limit"] == "parameter"
        x_limit = {v.name: v for v in md.modelVariables}["x_limit"]
        assert float(x_limit.start) == 1e4 and x_limit.variability == "fixed"
        assert "terminateSimulation" in x_limit.description


# ----------------------------------------------------------------- FMU state

@pytest.mark.parametrize("name", list(FMUS))
def test_state_round_trip_reproduces_continuation(name):
    ref = vrs(name)
    out_vr = [ref[s] for s in signals(name)]
    F, x0 = forces(name, "random")
    h = 1e-4
    u = np.repeat(F, round(TICK / h))
    fmu = slave(name, start_values(name, x0))
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()

    def advance(k0, k1):
        Y = []
        for k in range(k0, k1):
            fmu.setReal([ref["F_c"]], [u[k]])
            fmu.doStep(k * h, h)
            Y.append(fmu.getReal(out_vr))
        return np.array(Y)

    advance(0, 120)
    state = fmu.getFMUstate()
    blob = fmu.serializeFMUstate(state)
    first = advance(120, 400)
    fmu.setFMUstate(state)
    second = advance(120, 400)
    restored = fmu.deSerializeFMUstate(blob)
    fmu.setFMUstate(restored)
    third = advance(120, 400)
    fmu.freeFMUstate(state)
    fmu.freeFMUstate(restored)
    fmu.terminate()
    fmu.freeInstance()
    assert np.abs(first).max() > 0
    assert np.array_equal(first, second) and np.array_equal(first, third)


# ----------------------------------------------------------------- bad input

BAD_PARAMETERS = [("M", 0.0), ("M", -1.0), ("b", -0.5), ("k_e", -1e6), ("k_e", 0.0),
                  ("b_e", -10.0), ("x0", float("nan")), ("v0", float("inf")),
                  ("M", float("-inf")), ("x_limit", 0.0), ("x_limit", -1.0),
                  ("x_limit", float("nan")), ("x_limit", float("inf"))]


WRIST_BAD_PARAMETERS = [("M_t", 0.0), ("k_t", -1.0), ("b_t", -1.0)]


@pytest.mark.parametrize("name, var, value",
                         [(n, v, x) for n in FMUS for v, x in BAD_PARAMETERS]
                         + [("CompliantContact", v, x) for v, x in WRIST_BAD_PARAMETERS])
def test_bad_parameter_is_refused_with_message(name, var, value):
    log = Log()
    fmu = slave(name, log=log)
    with pytest.raises(FMICallException) as exc:
        fmu.setReal([vrs(name)[var]], [value])
    assert exc.value.status == 3                               # fmi2Error
    text = log.text()
    assert f"{var} (vr " in text and ("%g" % value) in text, text
    # the refused value was not applied and the instance still works
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.setReal([vrs(name)["F_c"]], [10.0])
    fmu.doStep(0.0, 1e-3)
    x = fmu.getReal([vrs(name)["x"]])[0]
    exact = fe.simulate_held(plant_of(name), initial_state(name, -0.01), [10.0], 1e-3)
    assert x == pytest.approx(exact["x"][-1], rel=1e-13)   # default parameters in use
    fmu.terminate()
    fmu.freeInstance()


@pytest.mark.parametrize("name", list(FMUS))
def test_bad_calls_are_refused_with_message(name):
    ref = vrs(name)
    log = Log()
    fmu = slave(name, log=log)
    bad = [
        (lambda: fmu.getReal([999]), "999"),
        (lambda: fmu.setReal([999], [1.0]), "999"),
        (lambda: fmu.getInteger([1]), "1"),
        (lambda: fmu.setReal([ref["F_c"]], [float("nan")]), "F_c"),
        (lambda: fmu.setReal([ref["x"]], [0.5]), "output"),
    ]
    for call, needle in bad:
        n = len(log.messages)
        with pytest.raises(FMICallException):
            call()
        assert any(needle in m for _, _, m in log.messages[n:]), log.messages[n:]
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    for call, needle in [(lambda: fmu.setReal([ref["M"]], [2.0]), "fixed parameter"),
                         (lambda: fmu.doStep(0.5, 1e-3), "currentCommunicationPoint = 0.5"),
                         (lambda: fmu.doStep(0.0, -1e-3), "-0.001"),
                         (lambda: fmu.doStep(0.0, float("nan")), "nan")]:
        n = len(log.messages)
        with pytest.raises(FMICallException):
            call()
        assert any(needle in m for _, _, m in log.messages[n:]), (needle, log.messages[n:])
    fmu.terminate()
    fmu.freeInstance()


def test_me_interface_refuses_cs_calls_and_wrong_guid():
    log = Log()
    md = read_model_description(str(FMUS["RigidContact"]))
    fmu = FMU2Model(guid="{00000000-0000-0000-0000-000000000000}",
                    unzipDirectory=unzipped("RigidContact"),
                    modelIdentifier=md.modelExchange.modelIdentifier, instanceName="bad")
    with pytest.raises(Exception):
        fmu.instantiate(callbacks=log.callbacks())
    assert "does not match" in log.text() and "{00000000" in log.text()


@pytest.mark.skipif(__import__("shutil").which("cmake") is None, reason="needs cmake")
@pytest.mark.parametrize("path", [FMUS["RigidContact"],
                                  ROOT / "fmus" / "fmi3" / "CompliantContact.fmu"])
def test_fmpy_compile_rebuilds_from_sources(tmp_path, path):
    """The shipped sources/ rebuild the binary (as on another platform)."""
    copy = tmp_path / path.name
    copy.write_bytes(path.read_bytes())
    res = subprocess.run([FMPY, "compile", str(copy)], capture_output=True, text=True)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    sv = {"F_c": 10.0, "x0": -1e-3}
    kw = dict(start_values=sv, stop_time=0.03, output_interval=1e-4)
    a = simulate_fmu(str(path), **kw)
    b = simulate_fmu(str(copy), **kw)
    for s in ["x", "v", "F_e"]:
        assert np.allclose(a[s], b[s], rtol=1e-12, atol=0), s


def test_grazing_contact_inside_one_step_is_not_skipped():
    """A brief contact that starts and ends inside one step changes the result.

    From x0 = -4.9e-5 m, v0 = 0.2 m/s under F_c = -400 N the free parabola
    peaks at x = +1e-6 m after 0.5 ms and is back at x < 0 after 1 ms: both
    ends of the 1 ms step are free, only the extremum check sees the contact.
    """
    x0, v0, F, h = -4.9e-5, 0.2, -400.0, 1e-3
    exact = fe.simulate_held(fe.rigid_plant(), [x0, v0], [F], h)
    assert [m for _, m in exact["crossings"]] == [fe.CONTACT, fe.FREE]
    fmu = slave("RigidContact", {"x0": x0, "v0": v0})
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.setReal([vrs("RigidContact")["F_c"]], [F])
    fmu.doStep(0.0, h)
    x, v = fmu.getReal([1, 2])
    fmu.terminate()
    fmu.freeInstance()
    free_x = x0 + v0 * h + 0.5 * F * h ** 2          # what skipping the contact gives
    assert x < 0 and exact["x"][-1] < 0
    assert abs(x - exact["x"][-1]) <= 1e-9 * abs(exact["x"][-1])
    assert abs(v - exact["v"][-1]) <= 1e-9 * abs(exact["v"][-1])
    assert abs(x - free_x) > 1e3 * abs(x - exact["x"][-1])


# -------------------------------------------------------------- travel limit
# x_limit: where |x| (the arm) reaches it, the FMU asks the master to stop.

#: (name, case) -> (start position m, held force N, x_limit m): "free" pulls
#: the arm away from the wall until x = -x_limit; "contact" pushes it onto
#: the wall from just in front of it, and x = +x_limit is reached while in
#: contact (static deflection F/k_e = 1e-4 m rigid, F/k_e + F/k_t = 2.1e-3 m
#: compliant; the impact overshoots it)
LIMIT_CASES = {("RigidContact", "free"): (-0.01, -10.0, 0.02),
               ("RigidContact", "contact"): (-5e-5, 100.0, 1.5e-4),
               ("CompliantContact", "free"): (-0.01, -10.0, 0.02),
               ("CompliantContact", "contact"): (-5e-5, 100.0, 1e-3)}


def first_reach(name, x0, F, level, t_end=0.1):
    """Exact first time where |x| = level under the held force F from rest at x0.

    Independent of the FMU: the contact changes come from fmu_exact, and on
    each mode interval the flow is scipy's expm of the mode's augmented
    matrix, its root by brentq.  Returns (time, mode there).
    """
    plant = plant_of(name)
    z0 = np.array(initial_state(name, x0), float)
    crossings = fe.simulate_held(plant, z0, [F], t_end)["crossings"]
    n = len(z0)
    ix = plant.states.index("x")
    bounds = [0.0] + [c[0] for c in crossings] + [t_end]
    mode = fe.CONTACT if z0[plant.gap] > 0 else fe.FREE
    w = np.append(z0, F)
    for t_a, t_b in zip(bounds[:-1], bounds[1:]):
        aug = np.zeros((n + 1, n + 1))
        aug[:n, :n], aug[:n, n] = plant.A[mode], plant.B

        def excess(t, w=w, aug=aug, t_a=t_a):
            return abs((expm(aug * (t - t_a)) @ w)[ix]) - level
        grid = np.linspace(t_a, t_b, 2001)
        f = np.array([excess(t) for t in grid])
        hit = np.nonzero(f >= 0)[0]
        if len(hit):
            j = hit[0]
            assert j > 0, "already at the limit at the start of a mode interval"
            return brentq(excess, grid[j - 1], grid[j], xtol=1e-300, rtol=8.9e-16), mode
        w = expm(aug * (t_b - t_a)) @ w
        mode = 1 - mode
    raise AssertionError(f"|x| does not reach {level} m before {t_end} s")


def test_first_reach_closed_form():
    """The helper agrees with x(t) = x0 + F t^2 / (2 M) in free motion (b = 0)."""
    x0, F, level = LIMIT_CASES[("RigidContact", "free")]
    t, mode = first_reach("RigidContact", x0, F, level)
    assert mode == fe.FREE
    assert t == pytest.approx(np.sqrt(2.0 * 1.0 * (level + x0) / -F), rel=1e-14, abs=0)


@pytest.mark.parametrize("name, case", list(LIMIT_CASES))
def test_cs_stops_at_travel_limit_with_discard(name, case):
    """FMI 2 CS: the step that contains |x| = x_limit returns fmi2Discard; the
    FMU is at that instant, fmi2Terminated is true, later steps are refused."""
    x0, F, level = LIMIT_CASES[(name, case)]
    t_star, mode = first_reach(name, x0, F, level)
    assert mode == (fe.FREE if case == "free" else fe.CONTACT)
    ref = vrs(name)
    h = 1e-3
    log = Log()
    fmu = slave(name, dict(start_values(name, x0), x_limit=level), log=log)
    fmu.setDebugLogging(True, [])       # no categories: all on
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.setReal([ref["F_c"]], [F])
    before = None
    for k in range(200):
        if k == int(t_star / h):
            before = fmu.getFMUstate()   # at the start of the step with the crossing
        try:
            fmu.doStep(k * h, h)
        except FMICallException as exc:
            assert exc.status == 2                                    # fmi2Discard
            break
    else:
        pytest.fail("no Discard")
    assert k == int(t_star / h)                                       # that very step
    assert fmu.getBooleanStatus(fmi2Terminated)
    assert fmu.getStatus(fmi2DoStepStatus) == 2
    last = fmu.getRealStatus(fmi2LastSuccessfulTime)
    assert abs(last - t_star) <= 1e-12, (last, t_star)
    x, time = fmu.getReal([ref["x"], ref["time"]])
    assert time == last
    assert abs(abs(x) - level) <= 1e-9 * level and abs(x) >= level     # just past it
    discard = [(st, cat, m) for st, cat, m in log.messages if st == 2]
    assert len(discard) == 1 and discard[0][1] == "logStatusDiscard", log.messages
    assert "reached the travel limit x_limit = %.17g m: terminating" % level in discard[0][2]
    assert discard[0][2].startswith("t = %.17g s: |x| = " % last)
    # stepFailed: no more steps, the reason is named, nothing changes
    n = len(log.messages)
    with pytest.raises(FMICallException) as exc:
        fmu.doStep(last, h)
    assert exc.value.status == 3
    assert any("asked to terminate" in m and "x_limit" in m for _, _, m in log.messages[n:])
    assert fmu.getReal([ref["x"], ref["time"]]) == [x, time]
    assert fmu.getRealStatus(fmi2LastSuccessfulTime) == last
    # an earlier FMU state is not terminated: the master may go back
    fmu.setFMUstate(before)
    assert not fmu.getBooleanStatus(fmi2Terminated)
    fmu.doStep(k * h, 0.5 * (t_star - k * h))                       # short of the limit
    fmu.freeFMUstate(before)
    fmu.terminate()
    fmu.freeInstance()


def test_cs_travel_limit_reached_at_start_stops_at_once():
    """|x0| >= x_limit: the first step returns Discard at its start time."""
    log = Log()
    fmu = slave("RigidContact", {"x0": -0.01, "x_limit": 0.005}, log=log)
    fmu.setupExperiment(startTime=0.25)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    with pytest.raises(FMICallException) as exc:
        fmu.doStep(0.25, 1e-3)
    assert exc.value.status == 2
    assert fmu.getBooleanStatus(fmi2Terminated)
    assert fmu.getRealStatus(fmi2LastSuccessfulTime) == 0.25
    assert fmu.getReal([1]) == [-0.01]
    fmu.terminate()
    fmu.freeInstance()


def test_default_travel_limit_changes_nothing():
    """x_limit = 1e4 m (the default) set explicitly: the same bits as unset."""
    F, x0 = forces("RigidContact", "random")
    a = run_cs("RigidContact", F[:10], x0, 1e-4)
    ref = vrs("RigidContact")
    fmu = slave("RigidContact", dict(start_values("RigidContact", x0), x_limit=1e4))
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    out = [ref[s] for s in signals("RigidContact")]
    Y = [fmu.getReal(out)]
    for k, uk in enumerate(np.repeat(F[:10], 10)):
        fmu.setReal([ref["F_c"]], [uk])
        fmu.doStep(k * 1e-4, 1e-4)
        Y.append(fmu.getReal(out))
    assert not fmu.getBooleanStatus(fmi2Terminated)
    fmu.terminate()
    fmu.freeInstance()
    Y = np.array(Y)
    for i, s in enumerate(signals("RigidContact")):
        assert np.array_equal(Y[:, i], a[s]), s


@pytest.mark.parametrize("name, case", list(LIMIT_CASES))
def test_me_cvode_stops_at_travel_limit(name, case):
    """FMI 2 ME under fmpy's CVode: the event indicator x_limit -/+ x ends the
    run (fmi2NewDiscreteStates sets terminateSimulation) at the crossing."""
    x0, F, level = LIMIT_CASES[(name, case)]
    t_star, _ = first_reach(name, x0, F, level)
    sv = dict(start_values(name, x0), F_c=F, x_limit=level)
    res = simulate_fmu(str(FMUS[name]), fmi_type="ModelExchange", start_values=sv,
                       stop_time=0.1, output_interval=1e-5, relative_tolerance=1e-8,
                       output=["x", "x_margin_up", "x_margin_down"])
    t_end, x_end = res["time"][-1], res["x"][-1]
    assert t_end < 0.1 - 1e-3                                 # stopped early
    assert abs(t_end - t_star) <= 1e-6, (t_end, t_star)       # at the crossing
    assert abs(abs(x_end) - level) <= 1e-4 * level
    assert np.all(np.abs(res["x"][:-1]) < level)
    assert np.allclose(res["x_margin_up"], level - res["x"], rtol=0, atol=1e-15)
    assert np.allclose(res["x_margin_down"], level + res["x"], rtol=0, atol=1e-15)
