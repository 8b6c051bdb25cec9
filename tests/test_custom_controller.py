"""Your own controller: ``simulate(..., controller=law)``.

The master must call the law once per sample with that sample's measurements
and references, hold its output, and end the run cleanly when the law raises
or returns nan. The paper's law given as a user law gives the default run bit
for bit; the impedance example of examples/custom_law is checked against the
metrics it reports.
"""

from __future__ import annotations

import math
import runpy
from pathlib import Path

import numpy as np
import pytest

from fmu_switch import ParameterError, load_scenario, run_metrics, simulate
from fmu_switch.controller import SwitchedController

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "custom_law" / "impedance.py"


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("paper-fig5", overrides={"rate": 10_000, "t_end": 0.3})


def test_the_papers_law_as_a_user_law_is_the_default(scenario):
    ctrl = SwitchedController.from_params(scenario.controller)
    default = simulate(scenario)
    mine = simulate(scenario, controller=lambda *a: ctrl.force(*a))
    for c in ("x", "v", "F_e", "F_c", "x_t"):
        np.testing.assert_array_equal(mine[c].to_numpy(), default[c].to_numpy())
    assert default.attrs["controller"] == "paper (3a)/(3b)"
    assert "lambda" in mine.attrs["controller"]


def test_the_law_sees_each_sample_and_its_output_is_held(scenario):
    law = runpy.run_path(str(EXAMPLE))["impedance_law"](K=6000.0, B=120.0)
    df = simulate(scenario, controller=law)
    cols = [df[c].to_numpy() for c in ("x", "v", "F_e", "x_d", "dx_d", "ddx_d", "F_d")]
    np.testing.assert_array_equal(df["F_c"].to_numpy(), law(*cols))     # the same law on arrays
    assert df.attrs["status"] == "ok"


def test_a_law_that_raises_ends_the_run_at_its_time(scenario):
    def law(x, v, F_e, x_d, dx_d, ddx_d, F_d, calls=[0]):
        calls[0] += 1
        if calls[0] > 101:                                # call 1: initialisation; call k + 2: sample k
            raise ZeroDivisionError("my bug")
        return 0.0
    df = simulate(scenario, controller=law)
    a = df.attrs
    assert a["status"] == "error" and len(df) == 101 and math.isnan(df["F_c"].iloc[-1])
    assert a["fault"]["time"] == pytest.approx(0.01) and a["fault"]["function"] == "controller"
    assert "the controller raised ZeroDivisionError: my bug at t = 0.01 s" in a["error"]


def test_a_law_that_returns_nan_is_a_divergence(scenario):
    df = simulate(scenario, controller=lambda x, v, F_e, *refs: math.nan if x > -0.004 else 1.0)
    assert df.attrs["status"] == "diverged" and df.attrs["fault"]["variable"] == "F_c"
    assert df["x"].iloc[-1] > -0.004 and (df["x"].iloc[:-1] <= -0.004).all()


def test_bad_laws_are_refused_before_running(scenario):
    with pytest.raises(ParameterError, match="controller"):
        simulate(scenario, controller=42)
    with pytest.raises(ParameterError, match=r"at the initial state it raised TypeError"):
        simulate(scenario, controller=lambda x: x)


def test_impedance_example_reports_its_runs():
    mod = runpy.run_path(str(EXAMPLE))
    table = mod["compare"]("paper-fig5", rate=10_000)
    for name, law in (("paper (3a)/(3b)", None), ("impedance", mod["impedance_law"]())):
        m = run_metrics(simulate("paper-fig5", rate=10_000, controller=law))
        assert table.loc[name, "force_rms_settled_N"] == m.force_rms_settled
        assert table.loc[name, "contact_losses"] == m.contact_losses
    # one law everywhere controls the force only through x_d of (4): it tracks F_d far worse
    assert table.loc["impedance", "force_rms_settled_N"] > 10 * table.loc["paper (3a)/(3b)", "force_rms_settled_N"]
