"""Modelica is the source: the plants exported from modelica/FmuSwitch behave as the reference FMUs.

The exported FMUs (fmu_switch.modelica.exporter: PyPI ``modelica`` front end, the shared FMI
layer of fmus/src) are checked against the hand-written reference FMUs, which
tests/test_fmus.py ties to an independent exact solution:

* Co-Simulation within 1e-9 of each signal's peak at communication steps 1 us .. 1 ms, through
  repeated make and break and a grazing contact inside one step;
* Model Exchange under fmpy's CVode within 1e4 rtol of the exact CS run, falling with rtol;
* paper-fig2/3/5: the same contact losses, bouncing verdict and peak force (to 1e-6);
* ``fmpy validate`` clean; modelDescription from the Modelica declarations;
* bad inputs refused with one message naming the construct, file and line, exit 2, no FMU.

Skipped (naming what is missing) only where no Python >= 3.12 exists for the front end.
"""

from __future__ import annotations

import functools
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from fmu_switch import load_scenario, simulate
from fmu_switch.errors import ModelicaExportError
from fmu_switch.metrics import bounce_label, run_metrics
from fmu_switch.modelica.exporter import export_fmu
from fmu_switch.plant import reference_fmu

from modelica_exporter_setup import exporter_venv, needs_exporter  # noqa: F401  (shared set-up)

ROOT = Path(__file__).resolve().parents[1]
BAD = Path(__file__).parent / "modelica_bad"
FMPY = str(Path(sys.executable).with_name("fmpy"))
CLI = str(Path(sys.executable).with_name("fmu-switch"))
MODELS = ["RigidContact", "CompliantContact"]
STEPS = [1e-6, 1e-5, 1e-4, 1e-3]

pytestmark = needs_exporter


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("modelica_fmus")
    return {m: export_fmu(f"Plants.{m}", out / f"{m}.fmu") for m in MODELS}


def signals(name):
    return ["x", "v", "F_e"] + (["x_t", "v_t", "F_t"] if name == "CompliantContact" else [])


@functools.lru_cache(maxsize=None)
def _unzipped(path):
    return extract(path)


def run_cs(path, name, forces, h, tick, start):
    """Drive a CS FMU at step h, the force held per tick; the outputs at every step."""
    path = str(path)
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=_unzipped(path),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="t")
    fmu.instantiate()
    fmu.setReal([vr[k] for k in start], list(start.values()))
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    out = [vr[s] for s in signals(name)]
    u = np.repeat(forces, round(tick / h))
    Y = np.empty((len(u) + 1, len(out)))
    Y[0] = fmu.getReal(out)
    for k, uk in enumerate(u):
        fmu.setReal([vr["F_c"]], [float(uk)])
        fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        Y[k + 1] = fmu.getReal(out)
    fmu.terminate()
    fmu.freeInstance()
    return Y


def _case(name, n_ticks):
    """Random pushes (rigid: repeated bounces) / alternating push-pull (compliant: chatter),
    as tests/test_fmus.py drives the reference FMUs."""
    if name == "RigidContact":
        F, x0 = np.random.default_rng(2).uniform(50.0, 250.0, n_ticks), -5e-4
        start = {"x0": x0, "v0": 0.0}
    else:
        rng = np.random.default_rng(1)
        k = np.arange(n_ticks)
        F = (-1.0) ** k * rng.uniform(200.0, 600.0, n_ticks) + rng.uniform(0.0, 80.0, n_ticks)
        x0 = -2e-4
        start = {"x0": x0, "v0": 0.0, "x_t0": x0, "v_t0": 0.0}
    return F, start


def _contacts(Y, name):
    gap = Y[:, 0] if name == "RigidContact" else Y[:, 3]
    return int(np.abs(np.diff((gap > 0).astype(int))).sum())


@pytest.mark.parametrize("name", MODELS)
@pytest.mark.parametrize("h", STEPS)
def test_cs_matches_reference_fmu(exported, name, h):
    """Every output at every communication point within 1e-9 of its peak, through make/break."""
    n_ticks = 50                                   # 50 ms: 50,000 steps at 1 us
    F, start = _case(name, n_ticks)
    ref = run_cs(reference_fmu(name, 2), name, F, h, 1e-3, start)
    got = run_cs(exported[name], name, F, h, 1e-3, start)
    assert _contacts(ref, name) >= 10                       # repeated make and break
    err = np.abs(got - ref).max(axis=0) / np.abs(ref).max(axis=0)
    assert err.max() <= 1e-9, dict(zip(signals(name), err))


def test_grazing_contact_inside_one_step(exported):
    """A contact that starts and ends inside one 1 ms step (peak x = +1e-6 m) is located."""
    x0, v0, F, h = -4.9e-5, 0.2, -400.0, 1e-3
    start = {"x0": x0, "v0": v0}
    ref = run_cs(reference_fmu("RigidContact", 2), "RigidContact", [F], h, h, start)
    got = run_cs(exported["RigidContact"], "RigidContact", [F], h, h, start)
    free_x = x0 + v0 * h + 0.5 * F * h ** 2                 # what skipping the contact gives
    assert abs(ref[-1, 0] - free_x) > 1e-9                  # the contact changes the result
    assert np.abs(got - ref).max() <= 1e-9 * np.abs(ref).max()


@pytest.mark.parametrize("name", ["paper-fig2", "paper-fig3", "paper-fig5"])
def test_paper_scenarios_on_exported_fmus(exported, name):
    """Same contact losses, bouncing verdict and peak force (to 1e-6) as the reference FMUs."""
    sc = load_scenario(name)
    model = "CompliantContact" if sc.compliant else "RigidContact"
    ref = simulate(sc, fmu=reference_fmu(model, 2))
    got = simulate(sc, fmu=exported[model])
    assert got.attrs["status"] == ref.attrs["status"] == "ok"
    assert run_metrics(got).contact_losses == run_metrics(ref).contact_losses
    assert bounce_label(got)["bouncing"] == bounce_label(ref)["bouncing"]
    peak_ref, peak = ref["F_e"].abs().max(), got["F_e"].abs().max()
    assert abs(peak - peak_ref) <= 1e-6 * peak_ref
    for c in ("x", "v", "F_e"):
        assert np.abs(got[c] - ref[c]).max() <= 1e-9 * np.abs(ref[c]).max()


@pytest.mark.parametrize("name", ["paper-fig2", "paper-fig5"])
def test_model_exchange_under_cvode(exported, name):
    """ME (fmpy's CVode with the FMU's event indicators) within 1e4 rtol of the exact CS run."""
    sc = load_scenario(name, overrides={"rate": 10_000, "t_end": 0.3})
    model = "CompliantContact" if sc.compliant else "RigidContact"
    cs = simulate(sc, fmu=reference_fmu(model, 2))
    errors = []
    for rtol in (1e-8, 1e-10):
        me = simulate(sc, fmu=exported[model], interface="me", rtol=rtol, atol=rtol * 1e-6)
        assert me.attrs["interface"] == "me" and me.attrs["status"] == "ok" and len(me) == len(cs)
        err = max(float(np.abs(me[c] - cs[c]).max() / np.abs(cs[c]).max()) for c in ("x", "v", "F_e"))
        assert err <= 1e4 * rtol, (rtol, err)
        errors.append(err)
    assert errors[1] < errors[0] / 30


@pytest.mark.parametrize("name", MODELS)
def test_fmpy_validate(exported, name):
    res = subprocess.run([FMPY, "validate", str(exported[name])], capture_output=True, text=True)
    assert res.returncode == 0 and "No problems found" in res.stdout, res.stdout + res.stderr


def _declarations(name):
    """(unit, min, default, description) of each parameter, read from Plants.mo directly."""
    text = (ROOT / "modelica" / "FmuSwitch" / "Plants.mo").read_text()
    body = text[text.index(f"model {name}"): text.index(f"end {name};")]
    units = {"Mass": "kg", "TranslationalDampingConstant": "N.s/m",
             "TranslationalSpringConstant": "N/m", "Position": "m", "Velocity": "m/s"}
    out = {}
    for m in re.finditer(r'parameter Interfaces\.(\w+) (\w+)(\(min=0\))? = ([-\d.e]+)\s*"([^"]*)"', body):
        out[m.group(2)] = (units[m.group(1)], 0.0 if m.group(3) else None, float(m.group(4)), m.group(5))
    return out


@pytest.mark.parametrize("name", MODELS)
def test_model_description_from_the_declarations(exported, name):
    md = read_model_description(str(exported[name]))
    assert md.modelExchange and md.coSimulation and md.numberOfEventIndicators == 3
    by = {v.name: v for v in md.modelVariables}
    decl = _declarations(name)
    assert len(decl) >= 7
    for p, (unit, lo, start, text) in decl.items():
        v = by[p]
        assert (v.causality, v.variability, v.unit, float(v.start), v.description) == \
            ("parameter", "fixed", unit, start, text)
        assert (None if v.min is None else float(v.min)) == lo
    assert by["F_c"].causality == "input" and by["F_c"].unit == "N"
    for s in signals(name):
        assert by[s].causality == "output"
    assert [u.variable.name for u in md.outputs] == signals(name) or \
        sorted(u.variable.name for u in md.outputs) == sorted(signals(name))
    ders = [u.variable for u in md.derivatives]
    assert len(ders) == (2 if name == "RigidContact" else 4)
    assert all(d.derivative is not None for d in ders)


_KEEP_ALIVE = []


def test_range_from_assert_is_enforced(exported):
    """assert(M > 0) in Components.Manipulator makes M = 0 a refused SetReal."""
    path = str(exported["RigidContact"])
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    from ctypes import byref
    from fmpy import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
    from fmpy.logging import addLoggerProxy
    messages = []
    logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: messages.append(msg.decode()))
    cb = fmi2CallbackFunctions()
    cb.logger = logger
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(byref(cb))     # formats the C varargs before Python sees them
    # fmpy's proxy keeps one global pointer to the last Python logger: keep this one alive
    # for the process, or the next FMU's log message (any FMU) calls freed memory
    _KEEP_ALIVE.append((logger, cb))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=_unzipped(path), modelIdentifier="RigidContact",
                    instanceName="t")
    fmu.instantiate(callbacks=cb)
    with pytest.raises(Exception, match="fmi2SetReal|status"):
        fmu.setReal([vr["M"]], [0.0])
    assert any("M" in m and "> 0" in m for m in messages), messages
    fmu.setReal([vr["M"]], [2.0])
    fmu.freeInstance()


# ------------------------------------------------------------------ bad input

#: fixture package -> (construct named in the message, file, line)
BAD_CASES = {
    "syntax": ("syntax", "Plants.mo", 4),
    "unbalanced": ("unbalanced", "Plants.mo", 3),
    "unknown_class": ("unknown class", "Plants.mo", 4),
    "sample": ("must be a parameter expression", "Plants.mo", 8),
    "external": ("external function", "Plants.mo", 6),
    "array": ("array", "Plants.mo", 11),
    "time_varying": ("time-varying", "Plants.mo", 3),
    # when-clauses are exported (tests/test_modelica_events.py, test_modelica_timed.py);
    # these forms are not
    "when_and": ("is not a relation, a Boolean variable", "Plants.mo", 9),
    "sample_interval": ("it must be > 0", "Plants.mo", 7),
    "sample_clocked": ("sample takes (start, interval)", "Plants.mo", 9),
    "change_continuous": ("only a discrete variable that a when-clause assigns", "Plants.mo", 8),
    "when_continuous": ("reinit(x, ...) rather than assign it", "Plants.mo", 7),
}


@pytest.mark.parametrize("case", sorted(BAD_CASES))
def test_bad_input_is_refused_naming_construct_file_line(tmp_path, case):
    construct, file, line = BAD_CASES[case]
    out = tmp_path / "Bad.fmu"
    pkg = BAD / case / "BadPkg"
    with pytest.raises(ModelicaExportError) as info:
        export_fmu("Plants.Bad", out, package=pkg)
    msg = str(info.value)
    assert construct in msg or construct in info.value.construct, msg
    if file:
        assert info.value.file.endswith(file) and f"{file}:" in msg, msg
    if line is not None:
        assert info.value.line == line, msg
    assert not out.exists() and not list(tmp_path.iterdir())
    # the command line: one message, exit status 2, no FMU, no traceback
    res = subprocess.run([CLI, "export-fmu", "Plants.Bad", "--out", str(out), "--package", str(pkg)],
                         capture_output=True, text=True)
    assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and "error:" in res.stderr
    assert not out.exists()


def test_failed_export_keeps_the_previous_fmu(tmp_path, exported):
    out = tmp_path / "Keep.fmu"
    out.write_bytes(Path(exported["RigidContact"]).read_bytes())
    before = out.read_bytes()
    with pytest.raises(ModelicaExportError):
        export_fmu("Plants.Bad", out, package=BAD / "syntax" / "BadPkg")
    assert out.read_bytes() == before
    assert zipfile.is_zipfile(out)


def test_unknown_model_and_package_named(tmp_path):
    with pytest.raises(ModelicaExportError, match="Nope"):
        export_fmu("Plants.Nope", tmp_path / "x.fmu")
    with pytest.raises(ModelicaExportError, match="no package.mo"):
        export_fmu("Plants.RigidContact", tmp_path / "x.fmu", package=tmp_path)


# ------------------------------------------------------------- the adaptive integrator

@pytest.fixture(scope="module")
def exported_rk(tmp_path_factory):
    out = tmp_path_factory.mktemp("modelica_fmus_rk")
    return {m: export_fmu(f"Plants.{m}", out / f"{m}.fmu", integrator="rk") for m in MODELS}


@pytest.mark.parametrize("name", MODELS)
@pytest.mark.parametrize("h", [1e-5, 1e-4, 1e-3])
def test_adaptive_integrator_matches_exact_flow(exported_rk, name, h):
    """The Dormand-Prince back end (for nonlinear models), forced on the affine plants: within
    1e-6 of each signal's peak of the exact flow through repeated make and break."""
    F, start = _case(name, 50)
    ref = run_cs(reference_fmu(name, 2), name, F, h, 1e-3, start)
    got = run_cs(exported_rk[name], name, F, h, 1e-3, start)
    err = np.abs(got - ref).max(axis=0) / np.abs(ref).max(axis=0)
    assert err.max() <= 1e-6, dict(zip(signals(name), err))
    with zipfile.ZipFile(exported_rk[name]) as z:
        assert "sources/rk_flow.c" in z.namelist() and "sources/flow.c" not in z.namelist()


def test_adaptive_integrator_locates_a_grazing_contact(exported_rk):
    x0, v0, F, h = -4.9e-5, 0.2, -400.0, 1e-3
    start = {"x0": x0, "v0": v0}
    ref = run_cs(reference_fmu("RigidContact", 2), "RigidContact", [F], h, h, start)
    got = run_cs(exported_rk["RigidContact"], "RigidContact", [F], h, h, start)
    assert np.abs(got - ref).max() <= 1e-6 * np.abs(ref).max()


# ------------------------------------------------- beyond the paper: nonlinear plants

NONLINEAR = ["HuntCrossleyContact", "FrictionContact"]


@pytest.fixture(scope="module")
def exported_nl(tmp_path_factory):
    out = tmp_path_factory.mktemp("modelica_fmus_nl")
    return {m: export_fmu(f"Plants.{m}", out / f"{m}.fmu") for m in NONLINEAR}


def _params(path):
    md = read_model_description(str(path))
    return {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}


def _rhs(name, p):
    """dz/dt and F_e of the plant, written from the Modelica equations (not the FMU)."""
    def wall(z, contact):
        x, v = z
        if not contact:
            return 0.0
        if name == "HuntCrossleyContact":
            return p["k_h"] * max(x, 0.0) ** p["n_h"] * (1.0 + p["lambda_h"] * v)
        return p["k_e"] * x + p["b_e"] * v

    def f(z, u, contact):
        x, v = z
        fric = p["b"] * v + (p["F_C"] * np.tanh(v / p["v_s"]) if name == "FrictionContact" else 0.0)
        return np.array([v, (u - fric - wall(z, contact)) / p["M"]])
    return f, wall


def scipy_held(name, p, forces, tick, h, z0):
    """Independent solution: solve_ivp (DOP853, rtol 1e-12) per tick with the contact
    make/break located as a terminal event, the mode switched there."""
    from scipy.integrate import solve_ivp
    f, wall = _rhs(name, p)
    z, contact, t = np.array(z0, float), z0[0] > 0, 0.0
    out = [[*z, wall(z, contact)]]
    per = round(tick / h)
    for u in forces:
        for _ in range(per):
            t_end = t + h
            while True:
                ev = lambda s, y, c=contact: y[0]              # noqa: E731
                ev.terminal, ev.direction = True, (-1 if contact else 1)
                sol = solve_ivp(lambda s, y, c=contact: f(y, u, c), (t, t_end), z, method="DOP853",
                                rtol=1e-12, atol=1e-15, events=ev)
                z, t = sol.y[:, -1], sol.t[-1]
                if sol.status == 1 and t < t_end - 1e-15:
                    contact = not contact
                    continue
                break
            t = t_end
            out.append([*z, wall(z, contact)])
    return np.array(out)


@pytest.mark.parametrize("name", NONLINEAR)
@pytest.mark.parametrize("h", [1e-5, 1e-4, 1e-3])
def test_nonlinear_plants_cs_match_independent_solution(exported_nl, name, h):
    """Repeated make and break (bounces under a held push, then random pushes): each signal
    within 1e-6 of its peak of the solve_ivp solution, at every tick (1 ms)."""
    F = np.concatenate([np.full(40, 10.0), np.random.default_rng(2).uniform(50.0, 250.0, 20)])
    p = _params(exported_nl[name])
    start = {"x0": -2e-5, "v0": 0.0}
    p.update(start)
    got = run_cs(exported_nl[name], "RigidContact", F, h, 1e-3, start)[::round(1e-3 / h)]
    ref = scipy_held(name, p, F, 1e-3, 1e-3, [start["x0"], 0.0])
    fine = run_cs(exported_nl[name], "RigidContact", F, 1e-4, 1e-3, start)
    assert _contacts(fine, "RigidContact") >= 10
    err = np.abs(got - ref).max(axis=0) / np.abs(ref).max(axis=0)
    assert err.max() <= 1e-6, dict(zip(["x", "v", "F_e"], err))


def test_friction_plant_without_coulomb_is_the_rigid_plant(exported_nl):
    """FrictionContact with F_C = 0 on paper-fig2: the reference RigidContact's contact losses,
    bouncing verdict and peak force (to 1e-6)."""
    sc = load_scenario("paper-fig2")
    ref = simulate(sc, fmu=reference_fmu("RigidContact", 2))
    got = simulate(sc, fmu=exported_nl["FrictionContact"], start_values={"F_C": 0.0})
    assert run_metrics(got).contact_losses == run_metrics(ref).contact_losses
    assert bounce_label(got)["bouncing"] == bounce_label(ref)["bouncing"] is True
    assert abs(got["F_e"].max() - ref["F_e"].max()) <= 1e-6 * ref["F_e"].max()


@pytest.mark.parametrize("name", NONLINEAR)
def test_nonlinear_plants_model_exchange(exported_nl, name):
    """ME under CVode agrees with the FMU's own adaptive CS run within 1e4 rtol."""
    sc = load_scenario("paper-fig2", overrides={"rate": 10_000, "t_end": 0.3})
    cs = simulate(sc, fmu=exported_nl[name])
    me = simulate(sc, fmu=exported_nl[name], interface="me", rtol=1e-9, atol=1e-15)
    assert me.attrs["status"] == cs.attrs["status"] == "ok"
    err = max(float(np.abs(me[c] - cs[c]).max() / np.abs(cs[c]).max()) for c in ("x", "v", "F_e"))
    assert err <= 1e4 * 1e-9, err


@pytest.mark.parametrize("name", NONLINEAR)
def test_nonlinear_fmus_validate(exported_nl, name):
    res = subprocess.run([FMPY, "validate", str(exported_nl[name])], capture_output=True, text=True)
    assert res.returncode == 0 and "No problems found" in res.stdout, res.stdout + res.stderr
    with zipfile.ZipFile(exported_nl[name]) as z:
        assert "sources/rk_flow.c" in z.namelist()


# ------------------------------------------------------------------ a user's package

USER = Path(__file__).parent / "modelica_user" / "UserPkg"


def _cs_outputs(path, names, start, forces, h, tick=1e-3, input_name="F_c"):
    path = str(path)
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=_unzipped(path),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="t")
    fmu.instantiate()
    fmu.setReal([vr[k] for k in start], list(start.values()))
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    out = [vr[n] for n in names]
    rows = [fmu.getReal(out)]
    for k, u in enumerate(np.repeat(forces, round(tick / h))):
        fmu.setReal([vr[input_name]], [float(u)])
        fmu.doStep(k * h, h)
        rows.append(fmu.getReal(out))
    fmu.terminate()
    fmu.freeInstance()
    return np.array(rows), md


def test_users_package_with_other_names_and_a_dependent_parameter(tmp_path):
    """--package: a plant with its own names, a top-level state, no package.order and a
    dependent parameter k_wall = ratio*k (calculatedParameter, follows k and ratio) runs
    as the reference RigidContact with k_e = k_wall, to 1e-9 of each peak."""
    path = export_fmu("Walls.StiffPush", tmp_path / "StiffPush.fmu", package=USER)
    F = np.random.default_rng(2).uniform(50.0, 250.0, 50)
    got, md = _cs_outputs(path, ["pos", "vel", "f_wall", "k_wall"], {"k": 3e5, "ratio": 2.5, "s0": -5e-4},
                          F, 1e-4, input_name="force")
    by = {v.name: v for v in md.modelVariables}
    assert by["k_wall"].causality == "calculatedParameter" and by["force"].causality == "input"
    assert np.all(got[:, 3] == 7.5e5)
    ref, _ = _cs_outputs(reference_fmu("RigidContact", 2), ["x", "v", "F_e"],
                         {"k_e": 7.5e5, "b_e": 10.0, "x0": -5e-4}, F, 1e-4)
    assert _contacts(ref, "RigidContact") >= 8
    err = np.abs(got[:, :3] - ref).max(axis=0) / np.abs(ref).max(axis=0)
    assert err.max() <= 1e-9, err
    assert subprocess.run([FMPY, "validate", str(path)], capture_output=True, text=True).returncode == 0


def test_model_without_a_relation_follows_its_closed_form(tmp_path):
    """No switching relation, no travel limit: one mode; CS at 1 ms steps is the exact
    flow: pos(t) = F/c + (s0 - F/c) cos(sqrt(c/m) t) to 1e-12 of the amplitude."""
    path = export_fmu("Walls.Spring", tmp_path / "Spring.fmu", package=USER)
    got, _ = _cs_outputs(path, ["pos"], {"c": 300.0}, [2.0] * 50, 1e-3, input_name="force")
    t = np.arange(len(got)) * 1e-3
    exact = 2.0 / 300 + (0.01 - 2.0 / 300) * np.cos(np.sqrt(300 / 0.5) * t)
    assert np.abs(got[:, 0] - exact).max() <= 1e-12 * 0.01


# ------------------------------------------------------------------ OpenModelica

@pytest.mark.skipif(__import__("shutil").which("omc") is None,
                    reason="OpenModelica's omc is not installed: modelica/export_fmus.mos not run")
def test_openmodelica_fmus_pass_the_scenario_checks(tmp_path):
    """Where omc exists, export_fmus.mos's FMUs give the reference FMUs' verdicts."""
    res = subprocess.run(["omc", str(ROOT / "modelica" / "export_fmus.mos")], cwd=ROOT,
                         capture_output=True, text=True, timeout=1800)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    for name in ("paper-fig2", "paper-fig3", "paper-fig5"):
        sc = load_scenario(name)
        model = "CompliantContact" if sc.compliant else "RigidContact"
        ref = simulate(sc, fmu=reference_fmu(model, 2))
        got = simulate(sc, fmu=ROOT / "build" / "omc" / f"{model}.fmu")
        assert run_metrics(got).contact_losses == run_metrics(ref).contact_losses
        assert bounce_label(got)["bouncing"] == bounce_label(ref)["bouncing"]
        assert abs(got["F_e"].abs().max() - ref["F_e"].abs().max()) <= 1e-4 * ref["F_e"].abs().max()


# ------------------------------------------------------------------ FMI 3.0

@pytest.fixture(scope="module")
def exported3(tmp_path_factory):
    out = tmp_path_factory.mktemp("modelica_fmus_fmi3")
    return {m: export_fmu(f"Plants.{m}", out / f"{m}.fmu", fmi_version=3) for m in MODELS}


@pytest.mark.parametrize("name", ["paper-fig2", "paper-fig5"])
def test_fmi3_export_matches_reference_fmi3(exported3, name):
    """FMI 3.0 archives (CS with event mode and early return; ME) of the same model: the
    reference FMI 3.0 FMUs' runs to 1e-9 of each peak, Co-Simulation and Model Exchange."""
    sc = load_scenario(name)
    model = "CompliantContact" if sc.compliant else "RigidContact"
    for kw in ({}, {"interface": "me", "rtol": 1e-8, "atol": 1e-14}):
        ref = simulate(sc, fmu=reference_fmu(model, 3), **kw)
        got = simulate(sc, fmu=exported3[model], **kw)
        assert got.attrs["status"] == ref.attrs["status"] == "ok"
        for c in ("x", "v", "F_e"):
            assert np.abs(got[c] - ref[c]).max() <= 1e-9 * np.abs(ref[c]).max(), (kw, c)
    md = read_model_description(str(exported3[model]))
    assert md.fmiVersion == "3.0" and md.modelExchange and md.coSimulation
    assert len(md.eventIndicators) == 3
    res = subprocess.run([FMPY, "validate", str(exported3[model])], capture_output=True, text=True)
    assert res.returncode == 0 and "No problems found" in res.stdout, res.stdout
