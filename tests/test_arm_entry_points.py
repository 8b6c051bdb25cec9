"""planar-press through the package's entry points: simulate, the command line, sweeps, the pytest plugin.

Each gives what the arm's own master gives (fmu_switch.arm.simulate_arm), so
the results here are checked against it, and against the 1-DOF contract
(statuses, columns, attrs) that metrics, sweeps and plots read.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from fmu_switch import ParameterError, simulate
from fmu_switch.arm import simulate_arm
from fmu_switch.measurement import MeasurementModel
from fmu_switch.metrics import bounce_label, run_metrics


def test_simulate_runs_an_arm_scenario_on_its_master():
    df = simulate("planar-press", t_end=0.3, overrides={"b_f": 9000.0})
    own = simulate_arm("planar-press", t_end=0.3, overrides={"b_f": 9000.0})
    assert df.attrs["status"] == "ok" and df.attrs["model_name"] == "PlanarArm"
    np.testing.assert_array_equal(df[["x", "F_e", "F_c"]].to_numpy(), own[["x", "F_e", "F_c"]].to_numpy())
    assert list(df["mode"].cat.categories) == ["free", "contact"]
    # the 1-DOF metrics read it: b_f = 9000 is certified at this contact point and keeps contact
    assert bounce_label(df)["bouncing"] is False and run_metrics(df).contact_losses == 0
    assert df.attrs["units"]["F_e"] == "N" and df.attrs["units"]["q1"] == "rad"


def test_options_an_arm_master_does_not_take_are_refused_by_name():
    with pytest.raises(ParameterError, match="controller"):
        simulate("planar-press", t_end=0.01, controller=lambda *a: 0.0)
    with pytest.raises(ParameterError, match="measurement"):
        simulate("planar-press", t_end=0.01, measurement=MeasurementModel(encoder_resolution=1e-6))
    # an ideal measurement (what the command line always builds) is no option at all
    assert simulate("planar-press", t_end=0.002, measurement=MeasurementModel()).attrs["status"] == "ok"


def test_the_command_line_simulates_an_arm(tmp_path):
    from fmu_switch.cli import main
    out = tmp_path / "press.csv"
    assert main(["simulate", "planar-press", "--t-end", "0.3", "--out", str(out),
                 "--plot", str(tmp_path / "press.png")]) == 0
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["status"] == "ok" and meta["model_name"] == "PlanarArm"
    assert (tmp_path / "press.png").stat().st_size > 10_000
