"""Plants from other tools: Model Exchange, start values by causality, scalar signals,
the input at t0, direct feedthrough.

The ME runs of the reference FMUs are checked against their Co-Simulation runs,
whose doStep is the exact piecewise-linear flow with located contact events
(tests/test_fmus.py ties it to an independent exact solution to 1e-9 of the
peak): the ME integration (CVode with the FMU's event indicators) must agree
within a small multiple of its tolerance through every make and break.
"""

from __future__ import annotations

import re
import zipfile

import numpy as np
import pytest

from fmu_switch import FmuCallError, FmuError, FmuSwitchWarning, ParameterError, load_scenario, simulate
from fmu_switch.cosim import run
from fmu_switch.interface import initial_outputs
from fmu_switch.metrics import contact_losses, plant_contact
from fmu_switch.plant import PlantFMU, reference_fmu, settable_before_init
from fmu_switch.controller import SwitchedController
from fmu_switch.trajectory import trajectory_for


def _peak_error(a, b, col):
    return float(np.max(np.abs(a[col].to_numpy() - b[col].to_numpy())) / np.max(np.abs(b[col].to_numpy())))


def _rewrite_xml(src, dst, edit):
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item)
            if item.filename == "modelDescription.xml":
                data = edit(data.decode()).encode()
            zout.writestr(item, data)
    return dst


@pytest.mark.parametrize("fmi_version", [2, 3])
@pytest.mark.parametrize("name", ["paper-fig2", "paper-fig5"])
def test_me_run_agrees_with_exact_cs_run(name, fmi_version):
    """Through every make and break of contact: error <= 1e4 rtol, and it falls with rtol."""
    sc = load_scenario(name, overrides={"rate": 10_000, "t_end": 0.3})
    model = "CompliantContact" if sc.compliant else "RigidContact"
    fmu = reference_fmu(model, fmi_version)
    cs = simulate(sc, fmu=fmu)
    errors = []
    for rtol in (1e-8, 1e-10):
        me = simulate(sc, fmu=fmu, interface="me", rtol=rtol, atol=rtol * 1e-6)
        assert me.attrs["interface"] == "me" and cs.attrs["interface"] == "cs"
        assert me.attrs["status"] == "ok" and len(me) == len(cs)
        err = max(_peak_error(me, cs, c) for c in ("x", "v", "F_e"))
        assert err <= 1e4 * rtol, (rtol, err)
        errors.append(err)
        t = cs["time"].to_numpy()
        c_cs, c_me = plant_contact(cs), plant_contact(me)
        assert (c_cs != c_me).sum() <= 2 * max(1, int(np.abs(np.diff(c_cs.astype(int))).sum()))
        l_cs, l_me = (contact_losses(t, c, t[c.argmax()], 0.3) for c in (c_cs, c_me))
        assert len(l_cs) == len(l_me) and np.allclose(l_cs, l_me, atol=1.01e-4)   # within a sample
    assert errors[1] < errors[0] / 30


def test_me_is_the_default_only_without_cs(tmp_path):
    src = reference_fmu("RigidContact")
    me_only = _rewrite_xml(src, tmp_path / "me.fmu",
                           lambda x: re.sub(r"<CoSimulation\b.*?</CoSimulation>|<CoSimulation\b[^>]*/>", "", x,
                                            flags=re.S))
    with PlantFMU(src) as p:
        assert p.interface == "cs"
    with PlantFMU(me_only) as p:
        assert p.interface == "me" and p.step_functions.addresses is None     # no compiled exchange
    sc = load_scenario("paper-fig3", overrides={"rate": 5_000, "t_end": 0.15})
    a = simulate(sc, fmu=me_only, native=True)
    b = simulate(sc, fmu=src, interface="me", native=False)
    for c in ("x", "v", "F_e", "F_c"):
        np.testing.assert_array_equal(a[c].to_numpy(), b[c].to_numpy())
    with pytest.raises(ParameterError, match="interface"):
        PlantFMU(src, interface="xx")
    with pytest.raises(ParameterError, match="rtol"):
        PlantFMU(src, interface="me", rtol=2.0)


def test_input_during_initialisation_is_the_law_at_the_initial_state(twin_fmu):
    """F_c in initialisation mode = (3a) at (x0, v0, F_e(x0, v0)) and the reference at t0."""
    sc = load_scenario("paper-fig2", overrides={"rate": 2_000, "t_end": 0.01})
    x0, v0, Fe0 = initial_outputs(sc)
    assert (x0, v0, Fe0) == (sc.initial.x0, sc.initial.v0, 0.0)       # free motion at -5 mm... no wall force
    xd, dxd, ddxd, Fd = (float(a[0]) for a in trajectory_for(sc)(np.array([sc.t0])))
    c = sc.controller
    expected = c.M_a * ddxd + c.k_d * (dxd - v0) + c.k_p * (xd - x0)                   # (3a)
    with PlantFMU(twin_fmu) as plant:
        df = run(sc, plant)
        seen = plant._fmu.getReal([plant._vars["F_c_init"].valueReference])[0]
    assert seen == pytest.approx(expected, rel=1e-15, abs=1e-15)
    assert df["F_c"].iloc[0] == seen                     # the plant starts where the scenario says
    assert SwitchedController.from_params(c).force(x0, v0, Fe0, xd, dxd, ddxd, Fd) == seen


def test_scenario_values_only_where_the_fmu_allows(tmp_path):
    """Our M mapped onto the FMU's *output* x: skipped with a warning naming both and the causality."""
    sc = load_scenario("paper-fig3", overrides={"rate": 2_000, "t_end": 0.01})
    with PlantFMU(reference_fmu(), mapping={"M": "x"}) as plant:
        with pytest.warns(FmuSwitchWarning, match=r"our `M` is the FMU's `x` with causality output"):
            df = run(sc, plant)
    assert df.attrs["status"] == "ok"
    with PlantFMU(reference_fmu()) as plant:
        with pytest.raises(ParameterError, match=r"start_values\['x'\].*causality output"):
            run(sc, plant, start_values={"x": 1.0})
        with pytest.raises(ParameterError, match=r"start_values\['nope'\]"):
            run(sc, plant, start_values={"nope": 1.0})
        md = {v.name: v for v in plant.model_description.modelVariables}
        assert settable_before_init(md["M"]) and settable_before_init(md["F_c"])
        assert not settable_before_init(md["x"]) and not settable_before_init(md["time"])


def test_array_signal_is_refused_at_load(tmp_path):
    src = reference_fmu("RigidContact", 3)
    arr = _rewrite_xml(src, tmp_path / "arr.fmu", lambda x: re.sub(
        r'(<Float64 name="F_c"[^>]*?)\s*/>', r'\1><Dimension start="3"/></Float64>', x, count=1))
    with pytest.raises(FmuError, match=r"`F_c` is an array \(3\); our `F_c` must be a scalar"):
        PlantFMU(arr)


def test_declared_feedthrough_is_refused(tmp_path):
    src = reference_fmu("RigidContact")

    def declare(x):
        names = re.findall(r'<ScalarVariable\s+name="([^"]+)"', x)
        i_fc, i_fe = names.index("F_c") + 1, names.index("F_e") + 1
        return re.sub(rf'<Unknown\s+index="{i_fe}"[^>]*/>', f'<Unknown index="{i_fe}" dependencies="{i_fc}"/>', x,
                      count=1)
    ft = _rewrite_xml(src, tmp_path / "ft.fmu", declare)
    with pytest.raises(FmuError, match=r"output `F_e` \(our `F_e`\) depends directly on the input `F_c`"):
        PlantFMU(ft)


class _TimeEventModel:
    """An FMI 2 ME model in Python with one time event at ``te``: x' = 0 before, 1 after.

    x(t) = max(0, t - te) exactly; it records every setTime past the pending event.
    """

    def __init__(self, te):
        self.te, self.t, self.x, self.c, self.handled_at = te, 0.0, 0.0, 0.0, None
        self.late = []

    def newDiscreteStates(self):
        if self.handled_at is None and self.t >= self.te:
            self.c, self.handled_at = 1.0, self.t
        pending = self.handled_at is None
        return (False, False, False, False, pending, self.te if pending else 0.0)

    def enterEventMode(self):
        pass

    def enterContinuousTimeMode(self):
        pass

    def setTime(self, t):
        if self.handled_at is None and t > self.te:
            self.late.append(t)
        self.t = t

    def completedIntegratorStep(self):
        return (False, False)

    def getContinuousStates(self, p, n):
        p[0] = self.x

    def setContinuousStates(self, p, n):
        self.x = p[0]

    def getDerivatives(self, p, n):
        p[0] = self.c

    def getEventIndicators(self, p, n):
        pass

    def getNominalsOfContinuousStates(self, p, n):
        p[0] = 1.0


@pytest.mark.parametrize("where", ["on a sample where t_k + h < t_(k+1)", "inside a period"])
def test_time_events_are_handled_at_their_time_and_never_passed(where):
    """A time event exactly on the master's sample t_(k+1) (one ulp beyond t_k + h) and one
    inside a period: handled at its time, no setTime beyond it before, x exact to the tolerance."""
    from fmu_switch.model_exchange import ModelExchangeStepper
    h = 1e-4
    t = np.arange(2001) * h
    k = next(k for k in range(2000) if t[k] + h < t[k + 1])
    te = t[k + 1] if where.startswith("on") else t[k] + 0.37 * h
    m = _TimeEventModel(te)
    stepper = ModelExchangeStepper(m, 2, 1, 0, 0.0, rtol=1e-10, atol=1e-14)
    for j in range(k + 3):
        assert stepper.step(None, t[j], h) == 0
    assert m.handled_at == pytest.approx(te, abs=1e-15) and m.late == []
    assert m.x == pytest.approx(t[k + 3] - te, abs=1e-12)


def test_a_failed_start_does_not_poison_the_plant():
    """A law that is inf at the initial state is not set during initialisation; the run ends as
    diverged at t0, and the same plant runs the next scenario normally."""
    sc = load_scenario("paper-fig2", overrides={"rate": 10_000, "t_end": 0.01})
    with PlantFMU(reference_fmu()) as plant:
        bad = run(sc, plant, controller=lambda *a: float("inf"))
        assert bad.attrs["status"] == "diverged" and bad.attrs["fault"]["variable"] == "F_c" and len(bad) == 1
        with pytest.raises(FmuCallError):
            run(sc, plant, start_values={"M": -1.0})          # the FMU refuses it during set-up
        good = run(sc, plant)
    assert good.attrs["status"] == "ok" and len(good) == 101
