"""The pythonfmu controller FMU (``native=False``) is the package's law (3a)/(3b) and reference (4).

Driven alone through fmpy's FMI 2 API with arbitrary measurements, its F_c
equals :meth:`SwitchedController.force` on the trajectory of the scenario
at every sample, bit for bit; with ``feedthrough=False`` it is the same law
one sample late. The FMU carries the package's own modules, byte for byte.
(The native FMU, the default, is compared with this one in test_native_controller.py.)
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

from fmu_switch import load_scenario
from fmu_switch.controller import SwitchedController
from fmu_switch.controller_fmu import CONTROLLER_PARAMETERS, build_controller_fmu
from fmu_switch.trajectory import trajectory_for

pytest.importorskip("pythonfmu")
SRC = Path(__file__).resolve().parents[1] / "src" / "fmu_switch"


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    d = tmp_path_factory.mktemp("ctrl")
    return {ft: build_controller_fmu("paper-fig2", d / f"ft{int(ft)}" / "SwitchedController.fmu",
                                     feedthrough=ft, native=False) for ft in (True, False)}


class Slave:
    """The FMU opened with fmpy, variables by name."""

    def __init__(self, path, start=None, t0=0.0):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.md = md
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName="c")
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=t0)
        for name, value in (start or {}).items():
            self.set(name, value)
        self.fmu.enterInitializationMode()

    def set(self, name, value):
        self.fmu.setReal([self.vr[name]], [float(value)])

    def get(self, name):
        return self.fmu.getReal([self.vr[name]])[0]

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def measurements(n, seed=0):
    """Arbitrary measurements crossing the wall both ways."""
    rng = np.random.default_rng(seed)
    return rng.normal(0.0, 2e-4, n), rng.normal(0.0, 0.05, n), rng.normal(2.0, 3.0, n)


def test_interface_and_start_values(fmus):
    from fmpy import read_model_description
    md = read_model_description(str(fmus[True]))
    by = {v.name: v for v in md.modelVariables}
    assert {n for n, v in by.items() if v.causality == "input"} == {"x", "v", "F_e"}
    assert {n for n, v in by.items() if v.causality == "output"} == {"F_c", "x_d", "dx_d", "ddx_d", "F_d"}
    s = load_scenario("paper-fig2")
    for name in CONTROLLER_PARAMETERS:
        assert by[name].causality == "parameter"
        assert float(by[name].start) == getattr(s.controller, name), name
    assert float(by["h"].start) == 1 / s.rate
    assert float(by["ke_hat"].start) == s.environment.k_e and float(by["be_hat"].start) == s.environment.b_e


def test_variables_carry_fmi_units(fmus):
    """Every variable of the contract has its unit, defined in UnitDefinitions; fmpy validates it."""
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu
    from fmu_switch.interface import BASE_UNITS
    md = read_model_description(str(fmus[True]))
    units = {u.name: u for u in md.unitDefinitions}
    by = {v.name: v for v in md.modelVariables}
    expected = {"x": "m", "v": "m/s", "F_e": "N", "F_c": "N", "x_d": "m", "dx_d": "m/s", "ddx_d": "m/s2",
                "F_d": "N", "M_a": "kg", "k_p": "N/m", "k_d": "N s/m", "b_f": "N s/m", "ke_hat": "N/m",
                "be_hat": "N s/m", "h": "s", "t0": "s"}
    assert {n: by[n].unit for n in expected} == expected
    assert by["k_f"].unit is None                                  # dimensionless
    for name in set(expected.values()):
        base = units[name].baseUnit
        got = {k: getattr(base, k) for k in ("kg", "m", "s") if getattr(base, k)}
        assert got == BASE_UNITS[name], name
    assert validate_fmu(str(fmus[True])) == []


def test_fmu_carries_the_package_code(fmus):
    with zipfile.ZipFile(fmus[True]) as z:
        for name in ("controller.py", "trajectory.py", "params.py", "errors.py"):
            assert z.read(f"resources/fmu_switch_embedded/{name}") == (SRC / name).read_bytes(), name


@pytest.mark.parametrize("override", [{}, {"k_p": 9000.0, "b_f": 300.0}])
def test_feedthrough_is_the_law_at_every_sample(fmus, override):
    """F_c after setting sample k's inputs == SwitchedController.force(.., ref(t_k))."""
    s = load_scenario("paper-fig2", overrides=override)
    law = SwitchedController.from_params(s.controller)
    h, n = 1 / s.rate, 3000
    t = np.arange(n) * h + 0.095                           # across the impact at 0.1 s
    k0 = int(round(0.095 / h))
    ref = trajectory_for(s)(np.arange(k0, k0 + n) * h)
    x, v, F_e = measurements(n)
    c = Slave(fmus[True], start=override, t0=float(t[0]))
    c.fmu.exitInitializationMode()
    got = np.empty(n)
    got_ref = np.empty((n, 4))
    for k in range(n):
        c.set("x", x[k]); c.set("v", v[k]); c.set("F_e", F_e[k])
        got[k] = c.get("F_c")
        got_ref[k] = [c.get(m) for m in ("x_d", "dx_d", "ddx_d", "F_d")]
        c.fmu.doStep(currentCommunicationPoint=float(t[k]), communicationStepSize=h)
    c.close()
    expect = np.array([law.force(x[k], v[k], F_e[k], *(r[k] for r in ref)) for k in range(n)])
    assert np.array_equal(got_ref, np.stack(ref, axis=1))
    assert np.array_equal(got, expect)
    assert (x > 0).mean() > 0.3 and (x <= 0).mean() > 0.3     # both branches exercised


def test_without_feedthrough_it_is_one_sample_late(fmus):
    """F_c read after doStep(t_k) is the law of sample k's inputs with the reference at t_(k+1)."""
    s = load_scenario("paper-fig2")
    law = SwitchedController.from_params(s.controller)
    h, n = 1 / s.rate, 2000
    ref = trajectory_for(s)(np.arange(n + 1) * h)
    x, v, F_e = measurements(n, seed=1)
    c = Slave(fmus[False])
    c.set("x", x[0]); c.set("v", v[0]); c.set("F_e", F_e[0])
    # during initialisation: the law of the inputs at t0 (as the master at k = 0)
    assert c.get("F_c") == law.force(x[0], v[0], F_e[0], *(r[0] for r in ref))
    c.fmu.exitInitializationMode()
    got = np.empty(n)
    for k in range(n):
        c.set("x", x[k]); c.set("v", v[k]); c.set("F_e", F_e[k])
        c.fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        c.set("x", 1.0)                    # later inputs do not change the held value
        got[k] = c.get("F_c")
    c.close()
    expect = np.array([law.force(x[k], v[k], F_e[k], *(r[k + 1] for r in ref)) for k in range(n)])
    assert np.array_equal(got, expect)


def test_bad_scenario_fails_before_building(tmp_path):
    from fmu_switch import ParameterError
    with pytest.raises(ParameterError, match="b_f"):
        build_controller_fmu("paper-fig2", tmp_path, overrides={"b_f": -1.0})
    with pytest.raises(ParameterError, match="switch_on"):
        build_controller_fmu("paper-fig2", tmp_path, switch_on="F")
    assert not list(tmp_path.iterdir())


def test_loading_the_controller_fmu_does_not_shadow_the_package(tmp_path):
    """The embedded copy must not hide the installed fmu_switch from the host
    process (or processes it spawns) once the FMU has run in-process."""
    import subprocess
    import sys
    code = f"""
import sys, importlib.machinery, fmpy
from fmpy import fmi2
from fmpy.model_description import read_model_description
from fmu_switch.controller_fmu import build_controller_fmu
fmu = str(build_controller_fmu("paper-fig2", out={str(tmp_path)!r}, native=False))
md = read_model_description(fmu)
slave = fmi2.FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(fmu),
                       modelIdentifier=md.coSimulation.modelIdentifier)
slave.instantiate()                      # the slave script runs in this interpreter
slave.setupExperiment(startTime=0.0)
slave.enterInitializationMode()
slave.exitInitializationMode()
slave.doStep(0.0, 1e-5)
# what a fresh process with this sys.path (a spawned Dask worker) would import
spec = importlib.machinery.PathFinder.find_spec("fmu_switch", sys.path)
print(spec.origin)
slave.terminate()
slave.freeInstance()
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    import fmu_switch
    assert out.stdout.strip().splitlines()[-1] == fmu_switch.__file__


def test_the_embedded_modules_are_their_own_import_closure():
    """Every module the controller FMU's copy imports at its top level travels with it
    (a new import of params.py or trajectory.py once broke every controller FMU)."""
    import ast
    from pathlib import Path
    import fmu_switch
    from fmu_switch.controller_fmu import _MODULES
    root = Path(fmu_switch.__file__).parent
    missing = set()
    for name in _MODULES:
        for node in ast.parse((root / name).read_text(encoding="utf-8")).body:      # top level only
            if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module:
                if f"{node.module.split('.')[0]}.py" not in _MODULES:
                    missing.add((name, node.module))
    assert not missing
