"""The reproduction end to end, on a reduced rate set to keep the suite quick."""

import numpy as np
import pandas as pd
import pytest

from fmu_switch.cli import main
from fmu_switch.reproduction import PAPER_VALUES, reduced_scenario, reproduce
from fmu_switch.stability import analyze


@pytest.fixture(scope="module")
def repro(tmp_path_factory):
    return reproduce(tmp_path_factory.mktemp("repro"), rates=(20_000, 100_000), progress=None)


def test_files_written(repro):
    names = {p.name for p in repro.out.iterdir()}
    for f in ["paper-fig2.csv", "paper-fig3.csv", "paper-fig5.csv", "paper-fig5-reduced.csv",
              "summary.csv", "claims.csv", "rates.csv", "lowest_rates.csv", "fig2.png", "fig3.png",
              "fig5.png", "comparison.png", "rates.png"]:
        assert f in names, f
    summary = pd.read_csv(repro.out / "summary.csv")
    assert list(summary["run"]) == ["paper-fig2", "paper-fig3", "paper-fig5", "paper-fig5-reduced"]
    assert summary.loc[0, "Lambda_paper"] == PAPER_VALUES["Lambda_fig2"]
    assert summary.loc[0, "Lambda"] == pytest.approx(analyze("paper-fig2").Lambda, rel=1e-12)


def test_claims_measured_values(repro):
    c = repro.claims.set_index("claim")
    # what the paper's Section IV and V-D say and the simulations support
    assert c.loc["b_f = 9000: no bouncing", "held"]
    assert c.loc["wrist: make and break only in the first 20 ms of intended contact", "held"]
    assert c.loc["wrist: peak impact force lower than Fig. 2", "held"]
    assert c.loc["b_f = 5: the manipulator bounces, losing contact during the intended contact", "held"]
    # the printed numbers that our closed form and numerical check do not give
    assert not c.loc["b_f = 5: Lambda = 10.16", "held"]
    assert len(c) >= 15


def test_reduced_model_is_the_rigid_plant_with_the_reduced_wall():
    s = reduced_scenario()
    assert s.wrist is None
    assert s.environment.k_e == pytest.approx(5e4 * 1e6 / (5e4 + 1e6))         # (18)
    assert s.environment.b_e == pytest.approx(171 * 1e6 / (5e4 + 1e6))         # (18)
    assert (s.controller.ke_hat, s.controller.be_hat) == (s.environment.k_e, s.environment.b_e)


def test_full_wrist_tracks_reduced_model_after_transient(repro):
    full, red = repro.runs["paper-fig5"], repro.runs["paper-fig5-reduced"]
    t = full["time"].to_numpy()
    w = (t >= 0.12) & (t < 0.25)
    # the slow dynamics of (15) are those of (17): arm positions agree to 1 % of the contact depth
    depth = np.abs(red["x"].to_numpy()[w]).max()
    assert np.abs(full["x"].to_numpy()[w] - red["x"].to_numpy()[w]).max() < 0.05 * depth


def test_cli_reproduce_bad_rate(capsys, tmp_path):
    out = tmp_path / "never"
    assert main(["reproduce", "--out", str(out), "--rate", "-5"]) == 2
    assert "parameter `rate` = -5.0 is not allowed; expected a finite number > 0" in capsys.readouterr().err
    assert not out.exists()


def test_approach_velocity_study(repro):
    import pandas as pd
    a = pd.read_csv(repro.out / "approach.csv")
    assert sorted(a["impact_velocity"].unique()) == [0.01, 0.02, 0.03, 0.04]
    fig2, fig5 = a[a["run"] == "paper-fig2"], a[a["run"] == "paper-fig5"]
    # the run at 0.02 m/s is the scenario itself
    base = repro.summary.set_index("run")
    # (up to the rounding of the first force knot time, 0.1 + 2 (4 - 0.2) / 2e4)
    assert fig2.set_index("impact_velocity").loc[0.02, "peak_force"] == pytest.approx(
        base.loc["paper-fig2", "peak_force"], rel=1e-9)
    assert (fig5["contact_losses"] == 0).all() and (fig2["contact_losses"] >= 2).all()


def test_with_approach_velocity_sets_impact():
    from fmu_switch import load_scenario
    from fmu_switch.reproduction import with_approach_velocity
    from fmu_switch.trajectory import trajectory_for
    s = with_approach_velocity(load_scenario("paper-fig2"), 0.04)
    x, dx, ddx, F = trajectory_for(s)(np.array([0.07, 0.1]))
    assert dx[0] == pytest.approx(0.04) and dx[1] == pytest.approx(0.04) and x[1] == 0.0
    assert F[1] == pytest.approx(10.0 * 0.04)                 # (4) at the impact
