"""Events of exported Modelica models: when-clauses with pre()/reinit(), discrete variables,
several switching relations (fmu_switch.modelica.exporter, the generic event path).

Fixtures: tests/modelica_events/EventPkg (Events.BouncingBall, Events.Counter,
Events.TwoWalls).  Checked against closed forms (ballistic flight and bounce times, the
counter's crossing times) and an independent scipy solve_ivp solution with located events
(the two-sided wall), in Co-Simulation at several communication steps and in Model
Exchange under fmpy's CVode.  The paper plants stay on the exact-flow path, bit-identical to
the reference FMUs (tests/test_modelica_export.py).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from scipy.integrate import solve_ivp

from fmu_switch.errors import ModelicaExportError
from fmu_switch.modelica.exporter import export_fmu

from modelica_exporter_setup import exporter_venv, needs_exporter  # noqa: F401  (shared set-up)

PKG = Path(__file__).parent / "modelica_events" / "EventPkg"
FMPY = str(Path(sys.executable).with_name("fmpy"))

pytestmark = needs_exporter


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    """The affine models on the exact flow (auto) and forced onto the adaptive integrator
    (``<name>_rk``); DragBall (nonlinear) on the adaptive one; one FMI 3 archive."""
    out = tmp_path_factory.mktemp("event_fmus")
    got = {}
    for m in ["BouncingBall", "Counter", "TwoWalls", "DragBall", "ContactFriction", "Marker",
              "Gate"]:
        got[m] = str(export_fmu(f"Events.{m}", out / f"{m}.fmu", package=PKG))
    for m in ["BouncingBall", "Counter", "TwoWalls", "ContactFriction"]:
        got[f"{m}_rk"] = str(export_fmu(f"Events.{m}", out / f"{m}_rk.fmu", package=PKG,
                                        integrator="rk"))
    got["BouncingBall3"] = str(export_fmu("Events.BouncingBall", out / "BouncingBall3.fmu",
                                          package=PKG, fmi_version=3))
    return got


FLOWS = ["", "_rk"]      # exact flow per discrete configuration, adaptive integrator


def test_integrator_chosen(fmus):
    """Affine per discrete configuration -> the exact flow; nonlinear -> adaptive."""
    import zipfile
    listed = {k: zipfile.ZipFile(v).namelist() for k, v in fmus.items()}
    assert "sources/event_exact.c" in listed["TwoWalls"]
    assert "sources/event_flow.c" in listed["TwoWalls_rk"]
    assert "sources/event_flow.c" in listed["DragBall"]


# ------------------------------------------------------------------ bouncing ball

G, E, H0 = 9.81, 0.8, 1.0     # the model's defaults


def ball(t, bounces=20):
    """Closed form: free fall from H0 at rest; at the k-th bounce t_k the speed v_k is
    reversed and scaled by E; t_{k+1} = t_k + 2 E v_k / G."""
    t1 = np.sqrt(2 * H0 / G)
    tk, vk = [t1], [G * t1]                     # impact times, impact speeds
    for _ in range(bounces - 1):
        tk.append(tk[-1] + 2 * E * vk[-1] / G)
        vk.append(E * vk[-1])
    h = H0 - 0.5 * G * t**2
    v = -G * t
    for k in range(bounces - 1):
        m = (t >= tk[k]) & (t < tk[k + 1])
        s = t[m] - tk[k]
        h[m] = E * vk[k] * s - 0.5 * G * s**2
        v[m] = E * vk[k] - G * s
    return h, v, np.array(tk), np.array(vk)


@pytest.mark.parametrize("flow", FLOWS)
@pytest.mark.parametrize("step", [1e-4, 1e-3, 1e-2, 1e-1])
def test_bouncing_ball_cs_follows_the_closed_form(fmus, step, flow):
    """Every bounce inside a communication step located and reinitialised: h and v at every
    communication point within 1e-9 of the peak (measured: exact flow <= 5.7e-12, adaptive
    <= 1.9e-13; 9 bounces in 3.5 s)."""
    r = simulate_fmu(fmus["BouncingBall" + flow], stop_time=3.5, output_interval=step,
                     fmi_type="CoSimulation", output=["h", "v"])
    h, v, tk, _ = ball(r["time"])
    assert (tk < 3.5).sum() == 9
    assert np.max(np.abs(r["h"] - h)) <= 1e-9 * H0
    assert np.max(np.abs(r["v"] - v)) <= 1e-9 * np.sqrt(2 * G * H0)


def test_bouncing_ball_fmi3_follows_the_closed_form(fmus):
    """FMI 3.0: Co-Simulation as FMI 2 (1e-9); Model Exchange under CVode (fmi3
    UpdateDiscreteStates) within 1e3 rtol (measured 1.3e-9 at rtol 1e-10)."""
    r = simulate_fmu(fmus["BouncingBall3"], stop_time=3.5, output_interval=1e-2,
                     output=["h", "v"])
    h, v, _, _ = ball(r["time"])
    assert np.max(np.abs(r["h"] - h)) <= 1e-9 * H0
    assert np.max(np.abs(r["v"] - v)) <= 1e-9 * np.sqrt(2 * G * H0)
    r = simulate_fmu(fmus["BouncingBall3"], stop_time=3.5, output_interval=1e-3,
                     fmi_type="ModelExchange", relative_tolerance=1e-10, output=["h", "v"])
    h, v, _, _ = ball(r["time"])
    assert np.max(np.abs(r["h"] - h)) <= 1e-7 * H0


def _events(r):
    """Rows before and after each event (fmpy records both at the event time)."""
    i = np.nonzero(np.diff(r["time"]) == 0)[0]
    return r[i], r[i + 1]


@pytest.mark.parametrize("rtol", [1e-8, 1e-10])
def test_bouncing_ball_model_exchange_under_cvode(fmus, rtol):
    """CVode with the FMU's event indicators: every bounce an event, at t_k (to 1e3 rtol),
    the speed after it E v_k; the trajectory within 1e3 rtol of the peaks (measured for h:
    1.4e-7 at rtol 1e-8, 1.7e-9 at 1e-10; tests/modelica_events/measure_events.py)."""
    r = simulate_fmu(fmus["BouncingBall"], stop_time=3.5, output_interval=1e-3,
                     fmi_type="ModelExchange", solver="CVode", relative_tolerance=rtol,
                     output=["h", "v"])
    before, after = _events(r)
    # the bounces; the other events are the when-condition h < 0 turning false again just
    # after each bounce (its memory follows: no action)
    bounced = after["v"] != before["v"]
    assert np.all(after["v"][bounced] > 0) and np.all(np.abs(after["h"][~bounced]) < 1e-12)
    before, after = before[bounced], after[bounced]
    h, v, tk, vk = ball(r["time"])
    n = int((tk < 3.5).sum())
    assert len(before) == n
    np.testing.assert_allclose(before["time"], tk[:n], rtol=0, atol=1e3 * rtol)
    np.testing.assert_allclose(after["v"], E * vk[:n], rtol=1e3 * rtol)
    np.testing.assert_allclose(before["v"], -vk[:n], rtol=1e3 * rtol)
    # away from the bounces (where a shift of the event time moves v by 2 v_k)
    away = np.min(np.abs(r["time"][:, None] - tk[None, :n]), axis=1) > 1e-3
    assert np.max(np.abs(r["h"] - h)) <= 1e3 * rtol * H0
    assert np.max(np.abs(r["v"] - v)[away]) <= 1e3 * rtol * np.sqrt(2 * G * H0)


def test_bouncing_ball_fmu_state_repeats_a_bounce(fmus):
    """The FMU state carries the discrete state (when-memories): restored before a bounce,
    the run repeats bit for bit."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave
    path = fmus["BouncingBall"]
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="b")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    t, hs = 0.0, 0.01
    for _ in range(40):                    # to 0.4 s, before the first bounce (0.45 s)
        fmu.doStep(t, hs)
        t += hs
    state = fmu.getFMUstate()
    runs = []
    for _ in range(2):
        fmu.setFMUstate(state)
        tt, row = t, []
        for _ in range(60):
            fmu.doStep(tt, hs)
            tt += hs
            row.append(fmu.getReal([vr["h"], vr["v"]]))
        runs.append(np.array(row))
    fmu.freeFMUstate(state)
    fmu.terminate()
    fmu.freeInstance()
    assert np.array_equal(runs[0], runs[1])
    assert np.max(runs[0][:, 1]) > 3.4 and np.min(runs[0][:, 0]) > -1e-12   # bounced


@pytest.mark.parametrize("kind", ["CoSimulation", "ModelExchange"])
def test_elsewhen_branches(fmus, kind):
    """when h < 0 ... elsewhen h > h_m: k = 1 at each bounce t_k, k = 2 where the ball rises
    through h_m = 0.5 (E v_k s - G s^2 / 2 = h_m after bounce k, while it gets that high);
    the elsewhen is not active at the start (h = 1 > h_m already)."""
    r = simulate_fmu(fmus["Marker"], stop_time=3.5, output_interval=1e-3, fmi_type=kind,
                     relative_tolerance=1e-10, output=["h", "k"])
    _, _, tk, vk = ball(r["time"])
    marks = []
    for t, v in zip(tk, vk):
        up = E * v
        if up**2 > 2 * G * 0.5:
            marks.append((t + (up - np.sqrt(up**2 - 2 * G * 0.5)) / G, 2.0))
        marks.append((t, 1.0))
    marks = sorted(m for m in marks if m[0] < 3.5)
    # k changes only where it takes a new value (later bounces without a mark keep k = 1)
    marks = [m for i, m in enumerate(marks) if i == 0 or m[1] != marks[i - 1][1]]
    change = np.nonzero(np.diff(r["k"]))[0]
    got = [(r["time"][i + 1], r["k"][i + 1]) for i in change]
    assert [k for _, k in got] == [k for _, k in marks]
    tol = 1e-3 if kind == "CoSimulation" else 1e-7    # CS: seen at the next sample
    for (t, _), (tm, _) in zip(got, marks):
        assert tm - 1e-9 <= t <= tm + tol


# ------------------------------------------------------------------ discrete counter

A, XC, W0 = 2.0, 1.0, 2 * np.pi


def counter(t):
    """x = A cos(W0 t); n counts the times x falls below XC (t_k = (acos(XC/A) + 2 pi k)/W0),
    t_last the last of them, y = integral of n, m = 1 from the instant n reaches 3."""
    tk = (np.arccos(XC / A) + 2 * np.pi * np.arange(20)) / W0
    n = (t[:, None] >= tk[None, :]).sum(axis=1)
    y = np.clip(t[:, None] - tk[None, :], 0, None).sum(axis=1)
    last = np.where(n > 0, tk[np.maximum(n - 1, 0)], -1.0)
    return n, y, last, (n >= 3).astype(float), tk


@pytest.mark.parametrize("flow", FLOWS)
@pytest.mark.parametrize("step", [1e-3, 1e-2, 0.1, 0.25])
def test_counter_cs_discrete_updates_with_pre(fmus, step, flow):
    """n = pre(n) + 1 and t_last = time at each crossing, m = pre(m) + 1 at the crossing that
    makes n > 2 (the same instant: a second pass of the event iteration); y = integral of n
    within 1e-8 (measured <= 7e-11), x within 1e-8 of A (measured <= 2.3e-10 adaptive,
    1.7e-13 exact)."""
    r = simulate_fmu(fmus["Counter" + flow], stop_time=4.0, output_interval=step,
                     fmi_type="CoSimulation", output=["x", "y", "n", "m", "t_last"])
    t = r["time"]
    # the sample at a crossing instant itself is ambiguous (n before or after): off-grid
    n, y, last, m, tk = counter(t)
    off = np.min(np.abs(t[:, None] - tk[None, :4]), axis=1) > 1e-9
    assert np.array_equal(r["n"][off], n[off]) and r["n"][-1] == 4
    assert np.array_equal(r["m"][off], m[off])
    assert np.max(np.abs(r["t_last"] - last)[off]) <= 1e-8
    assert np.max(np.abs(r["y"] - y)) <= 1e-8
    assert np.max(np.abs(r["x"] - A * np.cos(W0 * t))) <= 1e-8 * A


def test_counter_model_exchange_under_cvode(fmus):
    r = simulate_fmu(fmus["Counter"], stop_time=4.0, output_interval=1e-3,
                     fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10,
                     output=["y", "n", "m", "t_last"])
    before, after = _events(r)
    n, y, last, m, tk = counter(r["time"])
    assert r["n"][-1] == 4 and r["m"][-1] == 1
    # four crossings of x, and the falling edges of x < x_c in between: each an event
    acted = after[after["n"] != before["n"]]
    np.testing.assert_allclose(acted["t_last"], tk[:4], rtol=0, atol=1e-7)
    assert list(acted["m"]) == [0, 0, 1, 1]
    assert np.max(np.abs(r["y"] - y)) <= 1e-7


def test_discrete_variables_in_the_model_description(fmus):
    md = read_model_description(fmus["Counter"])
    var = {v.name: v for v in md.modelVariables}
    for name, start in (("n", 0.0), ("m", 0.0), ("t_last", -1.0)):
        assert var[name].variability == "discrete"
        assert var[name].initial == "exact" and float(var[name].start) == start
    assert "Integer" in var["n"].description
    assert var["x"].variability == "continuous"
    assert md.numberOfEventIndicators == 2 + 2     # two when-branches, the travel margins
    for key in ("BouncingBall", "Counter", "TwoWalls", "BouncingBall3"):
        res = subprocess.run([FMPY, "validate", fmus[key]], capture_output=True, text=True)
        assert res.returncode == 0 and "No problems found" in res.stdout, res.stdout + res.stderr


# ------------------------------------------------------------------ two relations

M, K, C, D = 1.0, 1e4, 5.0, 0.01   # TwoWalls' defaults
F, TEND = 0.3, 0.5


def two_walls(times):
    """Independent solution: scipy solve_ivp (DOP853, rtol 1e-12) per contact mode, the
    walls' make and break located as terminal events; the mode decided by hand."""
    def rhs(t, z, mode):
        s, w = z
        fw = 0.0 if mode == 0 else K * (s - mode * D) + C * w
        return [w, (F - fw) / M]

    pieces, t, z, mode = [], 0.0, np.array([0.0, 0.5]), 0
    while t < TEND:
        if mode == 0:
            def right(t, z, mode):
                return z[0] - D
            def left(t, z, mode):
                return z[0] + D
            right.terminal = left.terminal = True
            right.direction, left.direction = 1, -1
            events = [right, left]
        else:
            def leave(t, z, mode):
                return z[0] - mode * D
            leave.terminal, leave.direction = True, -mode
            events = [leave]
        sol = solve_ivp(rhs, (t, TEND), z, args=(mode,), method="DOP853", rtol=1e-12,
                        atol=1e-15, events=events, dense_output=True)
        end = min([te[0] for te in sol.t_events if len(te)], default=TEND)
        pieces.append((t, end, sol.sol, mode))
        z, t = sol.sol(end), end
        if sol.status == 1:
            mode = (1 if z[0] > 0 else -1) if mode == 0 else 0
    out = np.array([next(f(x) for a, b, f, _ in pieces if a <= x <= b) for x in times])
    return out, [p[3] for p in pieces]


@pytest.mark.parametrize("flow", FLOWS)
@pytest.mark.parametrize("step", [1e-5, 1e-4, 1e-3, 1e-2])
def test_two_walls_cs_matches_solve_ivp(fmus, step, flow):
    """Two relations (s > d, s < -d), each its own latch and indicator: within 1e-7 of the
    peaks of an independent solution through six contacts (measured <= 1.9e-10 exact flow,
    <= 4.9e-9 adaptive)."""
    r = simulate_fmu(fmus["TwoWalls" + flow], stop_time=TEND, output_interval=step,
                     fmi_type="CoSimulation", start_values={"F": F}, output=["x", "v", "F_w"])
    ref, modes = two_walls(r["time"])
    assert modes.count(1) >= 3 and modes.count(-1) >= 3
    assert np.max(np.abs(r["x"] - ref[:, 0])) <= 1e-7 * np.max(np.abs(ref[:, 0]))
    assert np.max(np.abs(r["v"] - ref[:, 1])) <= 1e-7 * np.max(np.abs(ref[:, 1]))


@pytest.mark.parametrize("rtol", [1e-8, 1e-10])
def test_two_walls_model_exchange_under_cvode(fmus, rtol):
    """Measured 3.0e-5 at rtol 1e-8, 1.0e-6 at 1e-10 (x, of its peak)."""
    r = simulate_fmu(fmus["TwoWalls"], stop_time=TEND, output_interval=1e-4,
                     fmi_type="ModelExchange", solver="CVode", relative_tolerance=rtol,
                     start_values={"F": F}, output=["x", "v"])
    ref, modes = two_walls(r["time"])
    before, _ = _events(r)
    assert len(before) == len(modes) - 1               # every make and break an event
    err = np.max(np.abs(r["x"] - ref[:, 0])) / np.max(np.abs(ref[:, 0]))
    assert err <= 1e5 * rtol, err


# ------------------------------------------------------------------ contact and friction

FM, KE, BE, FCOUL, VS, X0, FPUSH = 1.0, 1e4, 2.0, 2.0, 0.01, -0.01, 5.0   # the defaults, a push


def contact_friction(times):
    """Independent solution: solve_ivp (DOP853, rtol 1e-12) with the three relations
    (x > 0, v > v_s, v < -v_s) as booleans flipped at their located crossings (each
    watched in the direction that would flip it)."""
    def rhs(t, z, c):
        fe = KE * z[0] + BE * z[1] if c[0] else 0.0
        ff = FCOUL if c[1] else (-FCOUL if c[2] else FCOUL * z[1] / VS)
        return [z[1], (FPUSH - fe - ff) / FM]

    def indicator(i, on):
        def g(t, z, c):
            return (z[0], z[1] - VS, -VS - z[1])[i]
        g.terminal, g.direction = True, -1.0 if on else 1.0
        return g

    t, z, c, pieces = 0.0, np.array([X0, 0.0]), [False, False, False], []
    while t < TEND:
        sol = solve_ivp(rhs, (t, TEND), z, args=(c,), method="DOP853", rtol=1e-12,
                        atol=1e-15, events=[indicator(i, c[i]) for i in range(3)],
                        dense_output=True)
        end, which = TEND, None
        if sol.status == 1:
            end, which = min((te[0], i) for i, te in enumerate(sol.t_events) if len(te))
        pieces.append((t, end, sol.sol))
        z, t = sol.sol(end), end
        if which is not None:
            c = [not b if i == which else b for i, b in enumerate(c)]
    out = np.array([next(f(x) for a, b, f in pieces if a <= x <= b) for x in times])
    return out, len(pieces) - 1


@pytest.mark.parametrize("flow", FLOWS)
@pytest.mark.parametrize("step", [1e-5, 1e-4, 1e-3, 1e-2])
def test_contact_and_friction_relations_cs(fmus, step, flow):
    """A wall (x > 0) and friction with a linear zone (v > v_s, v < -v_s): three relations,
    15 crossings in 0.5 s; within 1e-7 of the peaks (measured <= 7.7e-12 exact flow, 6.1e-10
    adaptive)."""
    r = simulate_fmu(fmus["ContactFriction" + flow], stop_time=TEND, output_interval=step,
                     fmi_type="CoSimulation", start_values={"F_c": FPUSH}, output=["x", "v"])
    ref, crossings = contact_friction(r["time"])
    assert crossings >= 12
    assert np.max(np.abs(r["x"] - ref[:, 0])) <= 1e-7 * np.max(np.abs(ref[:, 0]))
    assert np.max(np.abs(r["v"] - ref[:, 1])) <= 1e-7 * np.max(np.abs(ref[:, 1]))


def test_contact_and_friction_model_exchange(fmus):
    """Measured 6.9e-8 (x, of its peak) at rtol 1e-10."""
    r = simulate_fmu(fmus["ContactFriction"], stop_time=TEND, output_interval=1e-4,
                     fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10,
                     start_values={"F_c": FPUSH}, output=["x", "v"])
    ref, _ = contact_friction(r["time"])
    err = np.max(np.abs(r["x"] - ref[:, 0])) / np.max(np.abs(ref[:, 0]))
    assert err <= 1e-5, err


def test_relation_of_an_input_follows_the_input_between_steps(fmus):
    """der(x) = if u > u_0 then 1 else -1, u set between CS steps: the latch is settled at
    the start of the next step (before: a relation of anything but the states was refused)."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave
    path = fmus["Gate"]
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="g")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    u = np.r_[np.ones(30), np.zeros(50), np.ones(20)]        # per 0.01 s step
    x = []
    for k, uk in enumerate(u):
        fmu.setReal([vr["u"]], [float(uk)])
        fmu.doStep(k * 0.01, 0.01)
        x.append(fmu.getReal([vr["x"]])[0])
    fmu.terminate()
    fmu.freeInstance()
    np.testing.assert_allclose(x, np.cumsum(np.where(u > 0.5, 0.01, -0.01)), rtol=0, atol=1e-12)


# ------------------------------------------------------------------ nonlinear, with reinit

CD = 0.05      # DragBall's drag


def drag_ball(times, bounces=12):
    """Independent solution: solve_ivp (DOP853, rtol 1e-12) from bounce to bounce, h = 0
    located as a terminal event, v -> -E v there."""
    def rhs(t, z):
        return [z[1], -G - CD * z[1] ** 3]

    def ground(t, z):
        return z[0]
    ground.terminal, ground.direction = True, -1
    pieces, t, z = [], 0.0, np.array([H0, 0.0])
    for _ in range(bounces):
        sol = solve_ivp(rhs, (t, 10.0), z, method="DOP853", rtol=1e-12, atol=1e-14,
                        events=ground, dense_output=True)
        end = sol.t_events[0][0]
        pieces.append((t, end, sol.sol))
        z = sol.sol(end) * [1.0, -E]
        z[0] = 0.0
        t = end
    out = np.array([next(f(x) for a, b, f in pieces if a <= x <= b) for x in times])
    return out, [p[1] for p in pieces]


@pytest.mark.parametrize("step", [1e-4, 1e-3, 1e-2, 1e-1])
def test_drag_ball_cs_matches_solve_ivp(fmus, step):
    """Nonlinear dynamics with reinit: within 1e-8 of the peaks (measured <= 1.3e-10)."""
    r = simulate_fmu(fmus["DragBall"], stop_time=3.0, output_interval=step,
                     fmi_type="CoSimulation", output=["h", "v"])
    ref, tk = drag_ball(r["time"])
    assert sum(t < 3.0 for t in tk) >= 6
    assert np.max(np.abs(r["h"] - ref[:, 0])) <= 1e-8 * H0
    assert np.max(np.abs(r["v"] - ref[:, 1])) <= 1e-8 * np.max(np.abs(ref[:, 1]))


def test_exact_flow_refuses_a_nonlinear_event_model():
    with pytest.raises(ModelicaExportError, match="not piecewise affine"):
        export_fmu("Events.DragBall", "/nonexistent/x.fmu", package=PKG, integrator="exact")


def test_drag_ball_model_exchange_under_cvode(fmus):
    """Measured 8.6e-9 (h) at rtol 1e-10."""
    r = simulate_fmu(fmus["DragBall"], stop_time=3.0, output_interval=1e-3,
                     fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10,
                     output=["h", "v"])
    ref, _ = drag_ball(r["time"])
    assert np.max(np.abs(r["h"] - ref[:, 0])) <= 1e-7 * H0
