"""planar-press through the package's entry points: simulate, the command line, sweeps, the pytest plugin.

Each gives what the arm's own master gives (fmu_switch.arm.simulate_planar), so
the results here are checked against it, and against the 1-DOF contract
(statuses, columns, attrs) that metrics, sweeps and plots read.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from sweep_tools import count_rows

from fmu_switch import ParameterError, simulate
from fmu_switch.arm import simulate_planar
from fmu_switch.measurement import MeasurementModel
from fmu_switch.metrics import bounce_label, run_metrics


def test_simulate_runs_an_arm_scenario_on_its_master():
    df = simulate("planar-press", t_end=0.3, overrides={"b_f": 9000.0})
    own = simulate_planar("planar-press", t_end=0.3, overrides={"b_f": 9000.0})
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


def test_an_arm_sweep_stores_what_its_runs_give(tmp_path):
    """A sweep of planar-press over b_f: each record is the arm run's label and Theorem 1 at the contact point."""
    from distributed import Client, LocalCluster

    from fmu_switch.arm import load_arm_scenario
    from fmu_switch.arm.analysis import certify_arm
    from fmu_switch.sweep import SweepFileError, load_table, run_sweep, sweep_from_dict
    doc = {"name": "press", "scenario": "planar-press", "rate": 20000.0, "t_end": 0.3,
           "grid": {"b_f": [5.0, 20000.0]}}
    spec = sweep_from_dict(doc)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster, \
            Client(cluster) as client:
        summary = run_sweep(spec, tmp_path / "out", client=client, progress=False)
    assert summary.done == 2 and summary.failed == 0
    table = load_table(tmp_path / "out").set_index("b_f")
    for b_f in (5.0, 20000.0):
        s = load_arm_scenario("planar-press", overrides={"rate": 20000.0, "t_end": 0.3, "b_f": b_f})
        run = simulate("planar-press", overrides={"rate": 20000.0, "t_end": 0.3, "b_f": b_f})
        assert table.loc[b_f, "bouncing"] == bounce_label(run)["bouncing"]
        assert table.loc[b_f, "peak_force"] == run["F_e"].max()
        cert = certify_arm(s)
        assert table.loc[b_f, "certified"] == bool(cert.guas) and table.loc[b_f, "Lambda"] == cert.Lambda
    assert table.loc[5.0, "bouncing"] and not table.loc[5.0, "certified"]        # as paper-fig2
    assert table.loc[20000.0, "certified"] and not table.loc[20000.0, "bouncing"]
    # what an arm sweep may not vary or set is refused by name
    with pytest.raises(SweepFileError, match="unknown parameter `M`"):
        sweep_from_dict({**doc, "grid": {"M": [1.0, 2.0]}})
    with pytest.raises(SweepFileError, match="controller"):
        sweep_from_dict({**doc, "controller": "mylaws:law"})


def test_which_arm_a_scenario_is_for(tmp_path):
    from fmu_switch.arm.kinds import arm_kind
    assert arm_kind("planar-press").name == "planar" and arm_kind("panda-press").name == "panda"
    assert arm_kind("paper-fig2") is None and arm_kind(tmp_path / "missing.toml") is None
    from importlib import resources
    own = tmp_path / "my-panda.toml"                  # a user's file with a [robot] table
    own.write_text(resources.files("fmu_switch").joinpath("scenarios/panda-press.toml").read_text())
    assert arm_kind(own).name == "panda"


def test_a_panda_sweep_file_is_read_with_the_panda_parameters():
    pytest.importorskip("pinocchio", reason="the 7-joint arm needs pin (pinocchio)")
    from fmu_switch.sweep import SweepFileError, sweep_from_dict
    doc = {"name": "p", "scenario": "panda-press", "grid": {"b_f": [20.0, 36000.0]}}
    spec = sweep_from_dict(doc)
    assert type(spec.scenario).__name__ == "PandaScenario" and len(spec.points()) == 2
    assert spec.scenario_for({"b_f": 36000.0}).controller.b_f == 36000.0
    with pytest.raises(SweepFileError, match="unknown parameter `m1`"):    # a planar arm's link mass
        sweep_from_dict({**doc, "grid": {"m1": [1.0, 2.0]}})


def test_the_command_line_sets_an_arms_own_parameters(tmp_path, capsys):
    from fmu_switch.cli import main
    out = tmp_path / "r.csv"
    assert main(["simulate", "planar-press", "--t-end", "0.01", "--set", "mass_scale=0.6", "--out", str(out)]) == 0
    assert json.loads(out.with_suffix(".json").read_text())["parameters"]["mass_scale"] == 0.6
    assert main(["simulate", "planar-press", "--t-end", "0.01", "--set", "bogus=1", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "`bogus`" in err and "mass_scale" in err and "M_t" not in err     # the arm's names, not the wrist's


# ---------------------------------------------------------------- every entry point takes every scenario

def _cli(*argv, cwd=None):
    import subprocess
    import sys
    return subprocess.run([sys.executable, "-m", "fmu_switch.cli", *argv], capture_output=True, text=True,
                          timeout=600, cwd=cwd)


def test_a_plant_that_is_not_the_arms_is_refused_by_name_before_any_run(tmp_path):
    from fmu_switch.interface import reference_fmu
    r = _cli("simulate", "planar-press", "--fmu", str(reference_fmu("RigidContact")), "--out", str(tmp_path / "p.csv"))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "RigidContact.fmu is not a planar-arm plant: it lacks the variables q1, q2, dq1, dq2, x_n" in r.stderr
    assert not (tmp_path / "p.csv").exists()


@pytest.mark.parametrize("scenario, fmu, says", [
    ("planar-press", "RigidContact", "is not a planar-arm plant: it lacks the variables q1, q2"),
    ("paper-fig2", "arm", "the FMU has no variable `F_c`"),
])
def test_a_sweep_whose_plant_cannot_play_its_scenario_is_refused_before_any_run(tmp_path, scenario, fmu, says):
    from fmu_switch.arm.planar.plant import planar_arm_fmu
    from fmu_switch.interface import reference_fmu
    fmu = planar_arm_fmu() if fmu == "arm" else reference_fmu(fmu)
    path = tmp_path / "bad.toml"
    path.write_text(f'scenario = "{scenario}"\nfmu = "{fmu}"\nt_end = 0.01\n'
                    '[grid]\nb_f = [100.0, 200.0]\n')
    r = _cli("sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "1", "--quiet")
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert f"bad.toml: fmu = '{fmu}' cannot play scenario `{scenario}`" in r.stderr and says in r.stderr
    assert not (tmp_path / "out" / "results.sqlite").exists() or count_rows(tmp_path / "out" / "results.sqlite",
                                                                             "runs") == 0


def test_the_python_analysis_takes_an_arm_at_its_contact_point():
    """fs.analyze / design / stability_map of planar-press are Theorem 1 of its 1-DOF model at the
    contact point (M = Lambda_n), overrides applied to the arm, as the command line's."""
    import fmu_switch as fs
    from fmu_switch.arm.scenario import load_arm_scenario
    from fmu_switch.stability import analyze as analyze_one_dof
    point = load_arm_scenario("planar-press", overrides={"b_f": 3000.0}).one_dof()
    a = fs.analyze("planar-press", overrides={"b_f": 3000.0})
    assert a.Lambda == analyze_one_dof(point).Lambda and a.Lambda != fs.analyze("planar-press").Lambda
    assert fs.analyze("planar-press").Lambda == pytest.approx(9.453127639714417, rel=1e-12)
    d = fs.design("planar-press", "b_f")
    assert (d.value, d.side) == (pytest.approx(6456.06, rel=1e-5), "above")   # the CLI's "certified for b_f > 6456.06"
    from fmu_switch.stability import stability_map as map_one_dof
    m = fs.stability_map("planar-press", ("b_f", 10.0, 1e5), ("k_p", 1e3, 1e5), n=5)
    ref = map_one_dof(load_arm_scenario("planar-press").one_dof(), ("b_f", 10.0, 1e5), ("k_p", 1e3, 1e5), n=5)
    assert m.data.shape[0] == 25
    np.testing.assert_array_equal(m.data["Lambda"].to_numpy(), ref.data["Lambda"].to_numpy())
    r = _cli("analyze", "planar-press", "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["Lambda"] == pytest.approx(fs.analyze("planar-press").Lambda,
                                                                                rel=1e-15)


@pytest.mark.parametrize("command", ["export-loop", "export-controller", "export-modelica"])
def test_an_export_of_an_arm_is_refused_saying_what_it_is(tmp_path, command):
    r = _cli(command, "planar-press", "--out", str(tmp_path / "x"))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "planar-press.toml: an arm scenario (its [arm] table) where a 1-DOF scenario is needed" in r.stderr
    assert "an arm's controller has no FMU export" in r.stderr and not (tmp_path / "x").exists()


def test_the_help_lists_every_shipped_scenario_without_loading_the_arms():
    import subprocess
    import sys

    from fmu_switch.params import scenario_names
    r = _cli("simulate", "--help")
    text = " ".join(r.stdout.split())
    assert all(n in text for n in scenario_names()) and {"planar-press", "panda-press"} <= set(scenario_names())
    probe = ("import sys, fmu_switch.cli as c; c.build_parser(); "
             "print(sorted(m for m in sys.modules if m.startswith('fmu_switch.arm.')))")
    loaded = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120).stdout
    assert loaded.strip() == "['fmu_switch.arm.kinds']"
