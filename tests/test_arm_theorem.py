"""Theorem 1 with M = Lambda_n(q) against the arm's simulated bouncing.

Theorem 1 is sufficient: a certified case must not bounce. The grid spans
contact points where ``Lambda_n`` is 0.49 .. 1.08 kg and the paper's two
damping gains; the verdicts come from the 1-DOF code on
``PlanarScenario.one_dof``, with ``Lambda_n`` cross-checked against the FMU's
own (C) computation.
"""

import pytest

from fmu_switch.arm import load_arm_scenario, simulate_planar
from fmu_switch.arm.analysis import certify_arm, confusion_table, theorem1_along_path
from fmu_switch.arm.planar.analysis import configuration_grid
from fmu_switch.errors import AnalysisError, ParameterError
from fmu_switch.params import Controller, Environment, Manipulator, Scenario
from fmu_switch.stability import analyze


def test_certificate_uses_the_fmus_lambda_n():
    s = load_arm_scenario("planar-press")
    # the FMU's Lambda_n output at the first sample in contact (C code, not the Python model)
    run = simulate_planar(s, t_end=0.12)
    k = int((run["x"] > 0).to_numpy().argmax())
    lam = run["Lambda_n"].iloc[k]
    one = Scenario(manipulator=Manipulator(M=lam, b=0.0), environment=Environment(1e6, 10.0),
                   controller=Controller(M_a=0.8 * lam, k_p=4000, k_d=80, k_f=1, b_f=5))
    ref = analyze(one, check=False)
    got = certify_arm(s, q=(run["q1"].iloc[k], run["q2"].iloc[k]))
    assert got.guas is ref.guas is False
    assert got.Lambda == pytest.approx(ref.Lambda, rel=1e-9)
    assert got.Lambda > 1.0


@pytest.fixture(scope="module")
def grid():
    return configuration_grid("planar-press", x_tan=[-0.2, 0.2],
                              gains=[{"b_f": 5.0}, {"b_f": 9000.0}], t_end=0.27, one_dof=True)


def test_certified_never_bounces(grid):
    assert len(grid) == 4 and (grid["status"] == "ok").all()
    assert grid["guas"].any() and not grid["guas"].all()          # both verdicts occur
    for _, r in grid.iterrows():
        if r["guas"]:
            assert r["bouncing"] is False, r.to_dict()


def test_arm_bounces_where_its_1dof_model_does(grid):
    # with dynamic decoupling the normal is the 1-DOF model with M = Lambda_n(q)
    assert list(grid["bouncing"]) == list(grid["bouncing_1dof"])


def test_confusion_table_counts_the_grid(grid):
    t = confusion_table(grid)
    assert t.to_numpy().sum() == len(grid)
    assert t.loc["certified", "bouncing"] == 0
    assert t.loc["certified"].sum() == int(grid["guas"].sum())
    with pytest.raises(AnalysisError, match="simulate=True"):
        confusion_table(grid.drop(columns="bouncing"))


def test_theorem1_along_a_path_sees_lambda_change():
    s = load_arm_scenario("planar-press", overrides={"t_end": 0.05})
    path = theorem1_along_path(s, every=1000)
    assert len(path) == 6
    assert path["Lambda_n"].max() > path["Lambda_n"].min()
    assert not path["guas"].any()
    with pytest.raises(ParameterError, match="every"):
        theorem1_along_path(s, run=simulate_planar(s), every=0)


def test_wrong_mass_estimate_moves_the_impact_not_the_certificate():
    from dataclasses import replace

    import numpy as np

    from fmu_switch.arm import PlanarArm
    from fmu_switch.arm.planar.analysis import mass_estimate_effect
    from fmu_switch.cosim import simulate

    s = replace(load_arm_scenario("planar-press"), arm=PlanarArm.point_mass(1.0))
    t = mass_estimate_effect(s, scales=(0.6, 1.0), t_end=0.12)
    assert t["guas"].nunique() == 1 and t["Lambda"].nunique() == 1     # M_a is not in (8a)/(8b)
    for _, r in t.iterrows():
        # the point-mass arm is the 1-DOF plant: its impact is paper-fig2's with M_a = scale kg
        one = simulate("paper-fig2", t_end=0.12, overrides={"M_a": r["mass_scale"]})
        c = one["x"].to_numpy() > 0
        k = int(np.argmax(c))
        assert r["t_impact"] == one["time"].iloc[k]
        assert r["v_impact"] == pytest.approx(one["v"].iloc[k - 1], rel=1e-6)
    # the exact estimate tracks the approach: impact at the profile's 0.02 m/s
    assert t.set_index("mass_scale").loc[1.0, "v_impact"] == pytest.approx(0.02, rel=1e-3)
    assert t.set_index("mass_scale").loc[0.6, "v_impact"] != pytest.approx(0.02, rel=1e-2)
