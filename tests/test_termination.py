"""An FMU that asks the master to stop: the run ends as "terminated", its rows kept,
the same on the compiled and the Python exchange, through CS and ME, FMI 2 and 3.

The reference FMUs stop at their travel limit ``x_limit``: FMI 2 Co-Simulation
returns Discard from doStep with fmi2Terminated true, FMI 3 Co-Simulation sets
terminateSimulation, Model Exchange sets terminateSimulation in the event
update of its travel-limit indicators. The arm starts 0.1 mm from the wall while
x_d(0) = -5 mm: the motion controller (3a) pulls it out through |x| = 0.5 mm
(it turns at -1.08 mm when unlimited).
"""

from __future__ import annotations

import numpy as np
import pytest

from fmu_switch import load_scenario, simulate
from fmu_switch.plant import reference_fmu

LIMIT = 0.0005


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("paper-fig2", overrides={"rate": 10_000, "t_end": 0.1, "x0": -0.0001})


def _crossing_time(scenario, fmi_version):
    """First sample time from which the unlimited run is beyond the limit (independent of the stop)."""
    free = simulate(scenario, fmu=reference_fmu("RigidContact", fmi_version))
    beyond = np.abs(free["x"].to_numpy()) >= LIMIT
    assert beyond.any() and not beyond[0]
    return free, int(np.argmax(beyond))


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_cs_stop_request_on_both_exchanges(scenario, fmi_version):
    fmu = reference_fmu("RigidContact", fmi_version)
    free, j = _crossing_time(scenario, fmi_version)
    runs = [simulate(scenario, fmu=fmu, start_values={"x_limit": LIMIT}, native=native)
            for native in (True, False)]
    for df in runs:
        a = df.attrs
        assert a["status"] == "terminated"
        f = a["fault"]
        assert f["cause"] == "terminated"
        assert (f["status"], f["status_name"]) == ((2, "Discard") if fmi_version == 2 else (0, "OK"))
        # the limit is reached inside the step from t_(j-1): rows 0..j-1 are kept and equal the free run
        assert len(df) == j and a["stopped_at"] == pytest.approx(free["time"].iloc[j - 1])
        np.testing.assert_array_equal(df["x"].to_numpy(), free["x"].to_numpy()[:j])
        assert "the FMU asked to stop" in a["error"]
    for c in ("x", "v", "F_e", "F_c"):
        np.testing.assert_array_equal(runs[0][c].to_numpy(), runs[1][c].to_numpy())
    assert runs[0].attrs["fault"] == runs[1].attrs["fault"]


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_me_stop_request(scenario, fmi_version):
    fmu = reference_fmu("RigidContact", fmi_version)
    free, j = _crossing_time(scenario, fmi_version)
    df = simulate(scenario, fmu=fmu, interface="me", rtol=1e-10, atol=1e-16,
                  start_values={"x_limit": LIMIT})
    a = df.attrs
    assert a["status"] == "terminated" and a["interface"] == "me"
    assert a["fault"]["status"] == 0 and "Model Exchange" in a["fault"]["function"]
    assert len(df) == j                                   # the same step as the exact CS run
    assert np.max(np.abs(df["x"].to_numpy() - free["x"].to_numpy()[:j])) < 1e-8 * LIMIT
