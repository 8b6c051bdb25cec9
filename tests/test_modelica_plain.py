"""Contact written the plain way: a branch that is not a number past its own event.

Both adaptive integrators are checked: the one-relation path (``c/rk_flow.c``) and the
generic event path of a model with a when-clause (``c/event_flow.c``).

``force = if pos > 0 then c * pos ^ 1.5 * (1 + lam * vel) else 0`` (tests/modelica_plain):
the relation ``pos > 0`` is frozen between events, so the adaptive integrator's stages
evaluate ``pos ^ 1.5`` at ``pos < 0`` while the mass leaves the wall. Every step long
enough to reach the crossing is refused, the steps close in on it, and the crossing is
taken where they end (``c/rk_flow.c``). Before, the step shrank to 1e-17 s and the
export failed in Co-Simulation ("the integrator step fell below ...", fmi2DoStep status 3).

Checked against an independent solution: scipy's DOP853 (rtol 1e-12) with the contact
as an event, the push held over each communication step, and against the same wall
written with ``noEvent(max(pos, 0))``, whose branch is defined on both sides.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from scipy.integrate import solve_ivp

from fmu_switch.modelica.exporter import export_fmu

from modelica_exporter_setup import exporter_venv, needs_exporter  # noqa: F401  (shared set-up)

PKG = Path(__file__).parent / "modelica_plain" / "PlainPkg"
M, C, LAM = 0.5, 3e7, 0.3           # the models' defaults
X0 = -1e-4

pytestmark = needs_exporter


def push(k: int, h: float) -> float:
    """The held push: 12 N into the wall, then 3 N out, switching every 15 ms."""
    return 12.0 if int(k * h / 0.015 + 1e-9) % 2 == 0 else -3.0


def co_simulate(fmu: Path, h: float, n: int) -> np.ndarray:
    """pos, vel, force after each of n communication steps of h, the push set before each."""
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="plant")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    rows = []
    try:
        for k in range(n):
            s.setReal([vr["push"]], [push(k, h)])
            s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            rows.append(s.getReal([vr["pos"], vr["vel"], vr["force"]]))
    finally:
        s.terminate()
        s.freeInstance()
    return np.array(rows)


def reference(h: float, n: int) -> np.ndarray:
    """scipy: each contact mode integrated on its own, the crossing an event, the push held."""
    def model(contact, u):
        def f(t, y):
            F = C * max(y[0], 0.0) ** 1.5 * (1 + LAM * y[1]) if contact else 0.0
            return [y[1], (u - F) / M]

        def gap(t, y):
            return y[0]
        gap.terminal, gap.direction = True, (-1 if contact else 1)
        return f, gap
    y, contact, out = np.array([X0, 0.0]), False, []
    for k in range(n):
        t0, t1 = k * h, (k + 1) * h
        while True:
            f, gap = model(contact, push(k, h))
            sol = solve_ivp(f, (t0, t1), y, method="DOP853", rtol=1e-12, atol=1e-16, events=gap)
            if sol.status == 1:                      # contact made or broken inside the step
                t0, y, contact = sol.t_events[0][0], sol.y_events[0][0], not contact
                continue
            y = sol.y[:, -1]
            break
        out.append([y[0], y[1], C * max(y[0], 0.0) ** 1.5 * (1 + LAM * y[1]) if contact else 0.0])
    return np.array(out)


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    out = tmp_path_factory.mktemp("plain_fmus")
    return {m: export_fmu(f"PlainPkg.{m}", out / f"{m}.fmu", package=PKG)
            for m in ("HuntCrossleyPlain", "HuntCrossleyMax", "HuntCrossleyCounted", "Drain")}


@pytest.mark.parametrize("model", ["HuntCrossleyPlain", "HuntCrossleyCounted"])
@pytest.mark.parametrize("h", [1e-4, 1e-3])
def test_plain_hunt_crossley_runs_through_every_break_and_follows_scipy(fmus, h, model):
    """0.2 s, 14 contact changes (at h = 1e-3 inside the steps). Measured, of each signal's
    peak: plain 1.4e-9 over the first 4 changes at both steps (the max() form 4.8e-8 at
    h = 1e-4, 5.9e-9 at 1e-3), 3.5e-7 over all 14 (max() 4.9e-6, 1.2e-6): the steps closing
    in on a break locate it better than the max() form's bisection on its continuous
    extension, where pos^1.5 is not smooth. ``HuntCrossleyCounted`` adds a when-clause, so
    the generic event path (``c/event_flow.c``) integrates it: 1.4e-9 / 2.0e-9 over the
    first 4 changes, 2.7e-7 / 4.7e-7 over all 14."""
    import zipfile
    flow = "event_flow.c" if model == "HuntCrossleyCounted" else "rk_flow.c"
    assert f"sources/{flow}" in zipfile.ZipFile(fmus[model]).namelist()
    n = int(round(0.2 / h))
    ref = reference(h, n)
    plain, smooth = co_simulate(fmus[model], h, n), co_simulate(fmus["HuntCrossleyMax"], h, n)
    contact = ref[:, 0] > 0
    changes = np.flatnonzero(contact[1:] != contact[:-1])
    assert len(changes) == 14
    assert ((plain[:, 0] > 0) == contact).all()              # in the wall at the same samples
    peak = np.abs(ref).max(axis=0)
    first4 = changes[3] + 2

    def error(run, rows=slice(None)):
        return float((np.abs(run[rows] - ref[rows]) / peak).max())
    assert error(plain, slice(0, first4)) <= 5e-9
    assert error(plain) <= 1e-6
    assert error(plain) <= error(smooth)                      # no worse than the form defined on both sides


def pushes(stop: float) -> np.ndarray:
    """push() as an fmpy input signal: held values, a jump every 15 ms (repeated times)."""
    edges = np.arange(0.0, stop + 0.015, 0.015)
    values = [push(int(round(t / 1e-4)), 1e-4) for t in edges]
    t = np.repeat(edges, 2)[1:]
    u = np.repeat(values, 2)[:-1]
    return np.array(list(zip(t, u)), dtype=[("time", float), ("push", float)])


def model_exchange(fmu: Path, h: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """fmpy's CVode (rtol 1e-10): pos, vel, force at the grid rows k h, and their k."""
    from fmpy import simulate_fmu
    r = simulate_fmu(str(fmu), stop_time=n * h, output_interval=h, input=pushes(n * h),
                     fmi_type="ModelExchange", relative_tolerance=1e-10,
                     output=["pos", "vel", "force"])
    # after an event fmpy's output times are the event's plus the interval: the rows on the
    # grid are compared (nearly all of them)
    grid = np.round(r["time"] / h)
    first = np.r_[True, grid[1:] != grid[:-1]] & np.isclose(r["time"], grid * h, rtol=0, atol=1e-12)
    run = np.column_stack([r["pos"], r["vel"], r["force"]])[first]
    k = grid[first].astype(int)
    return run[k >= 1], k[k >= 1]


def test_plain_hunt_crossley_in_model_exchange_follows_scipy(fmus):
    """fmpy's CVode evaluates the derivatives at trial states past a break, where the
    latched contact branch is pos^1.5 of pos < 0: the FMU gives them the branch that holds
    there (getDerivatives; the outputs likewise), and the run goes through all 14 changes.
    Before, CVode stopped at the first break ("the right-hand side routine failed in an
    unrecoverable manner"). Measured, of each signal's peak: 9.3e-7 over the first 4
    changes, 7.9e-5 over all 14: CVode's error, the max() form's to all digits (the max()
    form ran before). The plain wall with a when-clause (the generic event path) likewise."""
    h, n = 1e-4, 2000
    ref = reference(h, n)
    peak = np.abs(ref).max(axis=0)
    smooth, ks = model_exchange(fmus["HuntCrossleyMax"], h, n)
    for model in ("HuntCrossleyPlain", "HuntCrossleyCounted"):
        run, k = model_exchange(fmus[model], h, n)
        assert np.isfinite(run).all() and len(k) >= 0.95 * n and k[-1] == n, model
        error = np.abs(run - ref[k - 1]) / peak
        assert float(error[k < 560].max()) <= 5e-6, model         # the first 4 changes
        assert float(error.max()) <= 3e-4, model
        if model == "HuntCrossleyPlain":   # the same solver steps as the max() form
            _, a, b = np.intersect1d(k, ks, return_indices=True)
            assert float((np.abs(run[a] - smooth[b]) / peak).max()) <= 1e-9


def test_a_value_not_a_number_inside_its_branch_is_named_with_its_equation(fmus):
    """Torricelli's tank, der(level) = -k sqrt(level), empties at t = 2 s; past it sqrt is
    not a number with no event to end the branch. The error names the value, the file and
    line of its equation, the equation, and the values it reads (was: "the integrator step
    fell below 7e-18 s ... too stiff")."""
    from fmpy import simulate_fmu
    from fmpy.fmi1 import FMICallException
    messages = []

    def logger(component, instance, status, category, message):
        messages.append(message.decode() if isinstance(message, bytes) else message)
    with pytest.raises(FMICallException, match="fmi2DoStep"):
        simulate_fmu(str(fmus["Drain"]), stop_time=3.0, output_interval=0.01, logger=logger)
    line = next(k for k, text in enumerate((PKG / "package.mo").read_text().splitlines(), 1)
                if "outflow = k * sqrt(level)" in text)
    error = next(m for m in messages if "not a number" in m)
    assert f"package.mo:{line}: " in error and "der(level) = nan" in error, error
    assert "k * sqrt(level)" in error and "where k = 1, level = -" in error, error
    t = float(error.split(" at t = ")[1].split(" s ")[0])
    assert abs(t - 2.0) <= 1e-6, error                      # where the tank is empty
