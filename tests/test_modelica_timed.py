"""Modelica as users write it: time events, sampled when-clauses, initial(), change() and or.

The models (tests/modelica_timed/TimedPkg) are exported as they are written and run in
Co-Simulation at a short and a long communication step (the events inside a step) and in
Model Exchange under fmpy's CVode, each against a closed form or scipy with events:

- ``Kick``: ``when time >= t_kick then reinit(vel, -2 * pre(vel))``, a time event inside a
  step of 1 ms; piecewise quadratic closed form.
- ``KickedBall``: a bouncing ball (a state event) kicked at a time event; scipy's DOP853
  with the bounce as an event, integrated up to the kick and restarted after it.
- ``SampledPI``: ``when {sample(0, Ts), initial()}``, a PI controller held between samples
  (a zero-order hold); the exact discretization of the first-order plant, sample by sample.
- ``Relay``: ``when x > 1 or x < -1``, ``when change(up)``, ``when edge(up)``; a
  triangle wave.
- ``StepResponse``: ``if time >= t_step`` in an equation; the first-order step response.
- ``CoulombSlide``: a block sliding to rest under Coulomb friction (``when v < 0 then
  stuck = true; reinit(v, 0)``); uniform deceleration, then rest.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

from fmu_switch.modelica.exporter import export_fmu

from modelica_exporter_setup import exporter_venv, needs_exporter  # noqa: F401  (shared set-up)

PKG = Path(__file__).parent / "modelica_timed" / "TimedPkg"
MODELS = ("Kick", "KickedBall", "SampledPI", "Relay", "StepResponse", "CoulombSlide")
G = 9.81

pytestmark = needs_exporter


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    """Every model of the package exported once (FMI 2.0), and Kick also as FMI 3.0."""
    out = tmp_path_factory.mktemp("timed")
    made = {name: out / f"{name}.fmu" for name in MODELS}
    for name, path in made.items():
        export_fmu(name, path, package=PKG)
    made["Kick3"] = out / "Kick3.fmu"
    export_fmu("Kick", made["Kick3"], package=PKG, fmi_version=3)
    return made


def cs(fmu, stop, h, names):
    return simulate_fmu(str(fmu), stop_time=stop, output_interval=h, fmi_type="CoSimulation",
                        output=list(names))


def me(fmu, stop, h, names):
    return simulate_fmu(str(fmu), stop_time=stop, output_interval=h, fmi_type="ModelExchange",
                        relative_tolerance=1e-10, output=list(names))


def test_every_model_validates(fmus):
    for name, path in fmus.items():
        assert validate_fmu(str(path)) == [], name


# ------------------------------------------------------------------ Kick


def kick_closed_form(t, t_kick=0.0125):
    after = t >= t_kick
    s = np.where(after, t - t_kick, 0.0)
    vel = np.where(after, 2 * G * t_kick - G * s, -G * t)
    pos = np.where(after, 1 - G * t_kick ** 2 / 2 + 2 * G * t_kick * s - G * s ** 2 / 2,
                   1 - G * t ** 2 / 2)
    return pos, vel


@pytest.mark.parametrize("which", ["Kick", "Kick3"])
@pytest.mark.parametrize("h", [1e-3, 1e-4])
def test_kick_in_co_simulation_is_its_closed_form(fmus, which, h):
    """The kick at 12.5 ms, inside a step of 1 ms: the step stops at the instant."""
    r = cs(fmus[which], 0.05, h, ["pos", "vel"])
    pos, vel = kick_closed_form(r["time"])
    assert np.max(np.abs(r["pos"] - pos)) <= 1e-12
    assert np.max(np.abs(r["vel"] - vel)) <= 1e-12
    assert r["vel"][np.searchsorted(r["time"], 0.0125 + h / 2)] > 0   # kicked


@pytest.mark.parametrize("which", ["Kick", "Kick3"])
def test_kick_in_model_exchange_is_at_its_instant(fmus, which):
    """nextEventTime: CVode stops at 12.5 ms exactly, the event acts there."""
    r = me(fmus[which], 0.05, 1e-3, ["pos", "vel"])
    at = np.flatnonzero(r["time"] == 0.0125)
    assert len(at) == 2, r["time"][10:16]                 # the row before and after the event
    assert r["vel"][at[0]] < 0 < r["vel"][at[1]]
    pos, vel = kick_closed_form(r["time"])
    vel[at[0]] = -G * 0.0125                               # the row before the kick
    assert np.max(np.abs(r["pos"] - pos)) <= 1e-8
    assert np.max(np.abs(r["vel"] - vel)) <= 1e-7


# ------------------------------------------------------------------ KickedBall


def kicked_ball_reference(times, e=0.8, t_kick=0.6, dv=3.0):
    """scipy's DOP853, the bounce an event, restarted at the kick (rtol 1e-12)."""
    def f(t, y):
        return [y[1], -G]

    def ground(t, y):
        return y[0]
    ground.terminal, ground.direction = True, -1
    out = np.empty((len(times), 2))
    y, t, k = np.array([1.0, 0.0]), 0.0, 0
    kicked = False
    while k < len(times):
        end = t_kick if not kicked else times[-1]
        sol = solve_ivp(f, (t, end), y, method="DOP853", rtol=1e-12, atol=1e-14,
                        events=ground, dense_output=True)
        t_end = sol.t_events[0][0] if sol.t_events[0].size else end
        # a row at the kick's instant holds the values after it
        at_kick = not kicked and not sol.t_events[0].size
        while k < len(times) and (times[k] < t_end or (times[k] == t_end and not at_kick)):
            out[k] = sol.sol(times[k])
            k += 1
        y = sol.sol(t_end)
        if sol.t_events[0].size:
            y = np.array([0.0, -e * y[1]])
        else:
            if not kicked:
                y = y + [0.0, dv]
            kicked = True
        t = t_end
    return out


@pytest.mark.parametrize("h", [1e-3, 0.0137])
def test_kicked_ball_matches_scipy(fmus, h):
    r = cs(fmus["KickedBall"], 2.0, h, ["h", "v"])
    ref = kicked_ball_reference(r["time"])
    assert np.max(np.abs(r["h"] - ref[:, 0])) <= 1e-9
    assert np.max(np.abs(r["v"] - ref[:, 1])) <= 1e-8
    assert r["h"].min() >= -1e-12                           # every bounce located
    r = me(fmus["KickedBall"], 2.0, 0.01, ["h", "v"])
    ref = kicked_ball_reference(r["time"])
    keep = np.abs(np.subtract.outer(r["time"], [0.6]).ravel()) > 1e-9   # the kick's two rows
    assert np.max(np.abs(r["h"] - ref[:, 0])[keep]) <= 1e-6


# ------------------------------------------------------------------ SampledPI


def sampled_pi_closed_form(times, a=20.0, Ts=0.01, kp=2.0, ki=40.0, r=1.0):
    """x, e, u, n at each time: the plant's exact discretization between samples."""
    last = int(times[-1] / Ts) + 2
    xs, es, us, integral = [0.0], [], [], 0.0
    for k in range(last):
        e = r - xs[k]
        integral += Ts * e
        u = kp * e + ki * integral
        es.append(e)
        us.append(u)
        xs.append(u / a + (xs[k] - u / a) * np.exp(-a * Ts))
    k = np.floor(times / Ts + 1e-9).astype(int)             # the last sample at or before t
    s = times - k * Ts
    u = np.array(us)[k]
    x = u / a + (np.array(xs)[k] - u / a) * np.exp(-a * s)
    return x, np.array(es)[k], u, k + 1.0


@pytest.mark.parametrize("h", [1e-3, 0.0035])
def test_sampled_pi_is_its_exact_discretization(fmus, h):
    """Samples at the step ends (1 ms) and inside the steps (3.5 ms): every value exact."""
    r = cs(fmus["SampledPI"], 0.2, h, ["x", "e", "u", "n"])
    x, e, u, n = sampled_pi_closed_form(r["time"])
    assert np.array_equal(r["n"], n)
    assert np.max(np.abs(r["u"] - u)) <= 1e-12 * np.max(np.abs(u))
    assert np.max(np.abs(r["e"] - e)) <= 1e-12
    assert np.max(np.abs(r["x"] - x)) <= 1e-12


def test_sampled_pi_in_model_exchange_samples_at_the_instants(fmus):
    r = me(fmus["SampledPI"], 0.2, 0.0035, ["x", "u", "n"])
    instants = np.arange(1, 21) * 0.01
    assert all(np.count_nonzero(r["time"] == t) == 2 for t in instants[:-1])
    after = np.r_[r["time"][1:] != r["time"][:-1], True]    # the post-event row of each instant
    x, _, u, n = sampled_pi_closed_form(r["time"][after])
    assert np.array_equal(r["n"][after], n)
    assert np.max(np.abs(r["x"][after] - x)) <= 1e-7
    assert np.max(np.abs(r["u"][after] - u)) <= 1e-5


# ------------------------------------------------------------------ Relay, StepResponse


def triangle(t):
    p = np.mod(t - 1.0, 4.0)
    return np.where(t <= 1.0, t, np.where(p <= 2.0, 1.0 - p, p - 3.0))


@pytest.mark.parametrize("h", [1e-3, 0.0333])
def test_relay_is_a_triangle_wave(fmus, h):
    r = cs(fmus["Relay"], 6.0, h, ["x", "switches", "rises"])
    assert np.max(np.abs(r["x"] - triangle(r["time"]))) <= 1e-12
    away = np.abs(np.mod(r["time"], 2.0) - 1.0) > 1e-9      # not at a switch (t = 1, 3, 5)
    switches = np.where(r["time"] < 1.0, 0, np.floor((r["time"] - 1.0) / 2.0) + 1)
    assert np.array_equal(r["switches"][away], switches[away])
    assert np.array_equal(r["rises"][away], np.floor(switches[away] / 2))   # up again at 3, 7, ...
    m = me(fmus["Relay"], 6.0, 0.01, ["x"])
    assert np.max(np.abs(m["x"] - triangle(m["time"]))) <= 1e-7


def step_response_closed_form(t, t_step=0.0125, height=2.0, tau=0.01):
    return np.where(t >= t_step, height * (1 - np.exp(-(t - t_step) / tau)), 0.0)


def coulomb_slide_closed_form(t, mu=0.3, v0=2.0):
    """x and v of the block: uniform deceleration mu g until it stops, then at rest."""
    stop = v0 / (mu * G)
    s = np.minimum(t, stop)
    return v0 * s - mu * G * s ** 2 / 2, np.where(t < stop, v0 - mu * G * t, 0.0)


@pytest.mark.parametrize("h", [1e-3, 1e-4])
def test_step_response_switches_at_its_instant(fmus, h):
    r = cs(fmus["StepResponse"], 0.06, h, ["x", "y"])
    t = r["time"]
    assert np.max(np.abs(r["x"] - step_response_closed_form(t))) <= 1e-10
    assert np.array_equal(r["y"], np.where(t >= 0.0125, 2.0, 0.0))
    m = me(fmus["StepResponse"], 0.06, 1e-3, ["x"])
    assert np.count_nonzero(m["time"] == 0.0125) == 2
    assert np.max(np.abs(m["x"] - step_response_closed_form(m["time"]))) <= 1e-7


@pytest.mark.parametrize("h", [1e-3, 0.07])
def test_coulomb_slide_stops_and_stays(fmus, h):
    r = cs(fmus["CoulombSlide"], 1.5, h, ["x", "v"])
    x, v = coulomb_slide_closed_form(r["time"])
    assert np.max(np.abs(r["v"] - v)) <= 1e-12
    assert np.max(np.abs(r["x"] - x)) <= 1e-12
    m = me(fmus["CoulombSlide"], 1.5, 0.01, ["x", "v"])
    x, v = coulomb_slide_closed_form(m["time"])
    assert np.max(np.abs(m["x"] - x)) <= 1e-7
    assert np.all(m["v"][m["time"] > 2.0 / (0.3 * G) + 1e-6] == 0.0)


def test_fmi2_and_fmi3_descriptions_come_from_one_variable_list(fmus):
    """The two modelDescription.xml of one model (Kick) differ only where the versions do:
    the same variables with the same attributes (the derivative by index in FMI 2, by value
    reference in FMI 3: compared as the variable it names), FMI 3's event indicators
    declared, and the model structures name the same variables."""
    from fmpy import read_model_description
    two = read_model_description(str(fmus["Kick"]))
    three = read_model_description(str(fmus["Kick3"]))
    keys = ("name", "valueReference", "causality", "variability", "initial", "unit", "start",
            "min", "max", "nominal", "description")

    def table(md):
        return {v.name: tuple(str(getattr(v, k, None)) for k in keys)
                + ((v.derivative.name if v.derivative is not None else None),) for v in md.modelVariables}
    a, b = table(two), table(three)
    assert a == b and len(a) >= 7
    # FMI 3 declares the event indicators (locals in both) as such
    assert ({u.variable.name for u in three.eventIndicators}
            == {n for n in a if n.startswith(("_event_", "_limit_margin"))})

    def structure(md):
        return ([u.variable.name for u in md.outputs], [u.variable.name for u in md.derivatives],
                sorted(u.variable.name for u in md.initialUnknowns))
    assert structure(two) == structure(three)
