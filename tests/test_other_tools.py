"""Plant FMUs that other tools exported (OpenModelica, the Reference-FMUs), as a user brings them.

The FMUs come pinned from PyPI packages (tests/thirdparty.py). The OpenModelica
``Mass_Damper`` (input ``f`` [N], a mass on a spring and a damper) is driven by
the switched controller with our names mapped onto its own
(``F_c=f, x=mass.s, v=mass.v, F_e=spring.f``): the master's run must equal a
plain fmpy loop that holds the same F_c sequence, through Co-Simulation and
through Model Exchange.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from fmu_switch import FmuError, FmuSwitchWarning, load_scenario
from fmu_switch.cosim import run
from fmu_switch.plant import PlantFMU

sys.path.insert(0, str(Path(__file__).parent))
from thirdparty import thirdparty_fmu  # noqa: E402

MAPPING = {"F_c": "f", "x": "mass.s", "v": "mass.v", "F_e": "spring.f"}


@pytest.fixture(scope="module")
def mass_damper():
    return thirdparty_fmu("Mass_Damper")


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("paper-fig2", overrides={"rate": 1_000, "t_end": 0.2})


def _plain_fmpy_cs(path, F_c, h, n):
    """What a user writes with fmpy: held input, doStep, getReal (no fmu_switch code)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    d = extract(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="plain")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0, stopTime=n * h)
    fmu.enterInitializationMode()
    fmu.setReal([vr["f"]], [F_c[0]])
    fmu.exitInitializationMode()
    out = [vr[MAPPING[k]] for k in ("x", "v", "F_e")]
    Y = np.zeros((n + 1, 3))
    for k in range(n + 1):
        Y[k] = fmu.getReal(out)
        if k == n:
            break
        fmu.setReal([vr["f"]], [F_c[k]])
        fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
    fmu.terminate()
    fmu.freeInstance()
    return Y


def test_openmodelica_cs_plant_equals_a_plain_fmpy_loop(mass_damper, scenario):
    with PlantFMU(mass_damper, MAPPING) as plant:
        assert plant.model_description.generationTool.startswith("OpenModelica")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FmuSwitchWarning)        # the scenario's M, k_e, ... are not its
            df = run(scenario, plant)
    assert df.attrs["status"] == "ok" and df.attrs["interface"] == "cs"
    assert set(df.attrs["skipped_parameters"]) >= {"M", "k_e", "b_e", "x0", "v0"}
    Y = _plain_fmpy_cs(mass_damper, df["F_c"].to_numpy(), 1.0 / scenario.rate, len(df) - 1)
    for i, c in enumerate(("x", "v", "F_e")):
        peak = np.max(np.abs(Y[:, i]))
        assert np.max(np.abs(df[c].to_numpy() - Y[:, i])) <= 1e-12 * peak, c
    assert np.ptp(df["x"]) > 1e-4                                   # the controller really moved it


def test_openmodelica_me_plant_equals_fmpys_own_me_simulation(mass_damper, scenario):
    """Through Model Exchange our CVode driver gives what fmpy.simulate_fmu gives with the same held F_c."""
    from fmpy import simulate_fmu
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FmuSwitchWarning)
        with PlantFMU(mass_damper, MAPPING, interface="me", rtol=1e-10) as plant:
            me = run(scenario, plant)
    assert me.attrs["status"] == "ok" and me.attrs["interface"] == "me"
    F, h = me["F_c"].to_numpy(), 1.0 / scenario.rate
    n = len(F) - 1
    rows = [(0.0, F[0])] + [r for k in range(1, n + 1) for r in ((k * h, F[k - 1]), (k * h, F[k]))]
    signal = np.array(rows, dtype=[("time", np.float64), ("f", np.float64)])     # F_c held, jumps at t_k
    ref = simulate_fmu(str(mass_damper), fmi_type="ModelExchange", input=signal, output_interval=h,
                       stop_time=n * h, relative_tolerance=1e-10, output=["mass.s", "mass.v", "spring.f"])
    at = np.searchsorted(ref["time"], me["time"].to_numpy() * (1 + 1e-15), side="right") - 1
    for ours, theirs in (("x", "mass.s"), ("v", "mass.v"), ("F_e", "spring.f")):
        r = ref[theirs][at]
        assert np.max(np.abs(me[ours].to_numpy() - r)) <= 1e-9 * np.ptp(r), ours


def test_reference_fmus_feedthrough_is_refused():
    path = thirdparty_fmu("Feedthrough")
    m = {"F_c": "Float64_continuous_input", "x": "Float64_continuous_output",
         "v": "Float64_discrete_output", "F_e": "Float64_discrete_output"}
    with pytest.raises(FmuError, match=r"output `Float64_continuous_output` \(our `x`\) depends directly on "
                                       r"the input `Float64_continuous_input`"):
        PlantFMU(path, m)


def test_reference_fmus_array_input_is_refused():
    path = thirdparty_fmu("StateSpace3")
    with pytest.raises(FmuError, match=r"`u` \(mapped from `F_c`\) is an array \(3\)"):
        PlantFMU(path, {"F_c": "u", "x": "y", "v": "y", "F_e": "y"})
