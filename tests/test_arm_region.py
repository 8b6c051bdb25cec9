"""Theorem 1 over a region of contact configurations: Lambda_n enclosed (planar arm)
or bounded (Panda), then the 1-DOF box certificate with M in that range."""

from __future__ import annotations

import json
import math
import random

import numpy as np
import pytest

from fmu_switch import AnalysisError, ParameterError
from fmu_switch.arm import ArmState, load_arm_scenario
from fmu_switch.arm.region import _lambda_n_interval, certify_region, lambda_n_range
from fmu_switch.arm.panda.model import missing_robot_packages
from fmu_switch.cli import main
from fmu_switch.stability import analyze
from fmu_switch.stability.intervals import point

PLANAR = load_arm_scenario("planar-press")
Q = PLANAR.contact_state().q          # (-0.6435, 1.2870) rad: the contact point (0.8 m, 0)


def region(d1, d2):
    return {"q1": (Q[0] - d1, Q[0] + d1), "q2": (Q[1] - d2, Q[1] + d2)}


def test_closed_form_is_the_inverse_of_the_operational_space_inertia():
    """det M / (J_n adj(M) J_n^T) at points, against ArmState's numpy inverse of J M^-1 J^T."""
    rng = random.Random(1)
    for _ in range(500):
        q = (rng.uniform(-3, 3), rng.uniform(0.2, 2.9))
        enc = _lambda_n_interval(PLANAR.arm, PLANAR.wall, point(q[0]), point(q[1]))
        ref = ArmState.at(PLANAR.arm, PLANAR.wall, q).Lambda_n
        assert enc.lo <= ref * (1 + 1e-12) and enc.hi >= ref * (1 - 1e-12)
        assert enc.hi - enc.lo <= 1e-12 * ref


@pytest.mark.parametrize("d1, d2", [(0.05, 0.05), (0.3, 0.3), (1.0, 0.6)])
def test_planar_enclosure_contains_every_sampled_point_and_is_tight(d1, d2):
    r = lambda_n_range(PLANAR, region(d1, d2))
    assert r.rigorous and r.lo <= r.seen_lo and r.hi >= r.seen_hi
    assert r.lo >= r.seen_lo * (1 - 1e-4) and r.hi <= r.seen_hi * (1 + 1e-4)   # rtol
    rng = np.random.default_rng(2)
    (a1, b1), (a2, b2) = region(d1, d2).values()
    for q1, q2 in zip(rng.uniform(a1, b1, 3000), rng.uniform(a2, b2, 3000)):
        v = ArmState.at(PLANAR.arm, PLANAR.wall, (q1, q2)).Lambda_n
        assert r.lo <= v <= r.hi


def test_planar_region_certificate_agrees_with_analyze_at_its_points():
    """Certified for b_f = 2e4 (every sampled configuration certified by analyze);
    not certified for the scenario's b_f = 5, with a failing configuration."""
    reg = region(0.1, 0.1)
    ok = certify_region("planar-press", reg, overrides={"b_f": 2e4})
    assert ok.answer == "certified" and ok.Lambda_n.rigorous
    s = PLANAR.with_overrides({"b_f": 2e4})
    rng = random.Random(3)
    for _ in range(100):
        q = (rng.uniform(*reg["q1"]), rng.uniform(*reg["q2"]))
        assert analyze(s.one_dof(q), check=False).guas
    bad = certify_region("planar-press", reg)
    assert bad.answer == "not certified"
    M = bad.certificate.counterexample["M"]
    assert ok.Lambda_n.lo <= M <= ok.Lambda_n.hi
    # the configuration of the region with that Lambda_n fails analyze too
    assert not analyze(PLANAR.one_dof(Q), check=False).guas


def test_a_region_with_a_box_of_wall_parameters():
    c = certify_region("planar-press", region(0.1, 0.1), {"k_e": (8e5, 1.2e6), "b_e": (8, 12)},
                       overrides={"b_f": 2e4})
    assert c.answer == "certified" and set(c.certificate.box) == {"k_e", "b_e", "M"}


def test_singular_region_and_bad_joints_are_refused():
    with pytest.raises(AnalysisError, match="singular"):
        # q1 = q2 = 0: the stretched arm along the normal, J_n = 0, Lambda_n unbounded
        lambda_n_range(PLANAR, {"q1": (-0.1, 0.1), "q2": (-0.1, 0.1)})
    for joints, word in (({"q3": (0, 1)}, "a joint of this arm"), ({"q1": (1.0, 0.0)}, "LO <= HI"),
                         ({"q1": (0.0, math.inf)}, "finite"), ({"q1": (0.0, 7.0)}, "2 pi"), ({}, "non-empty")):
        with pytest.raises(ParameterError, match=word):
            lambda_n_range(PLANAR, joints)
    with pytest.raises(ParameterError, match="M is Lambda_n"):
        certify_region(PLANAR, region(0.1, 0.1), {"M": (1, 2)})


def test_joint_friction_needs_its_range():
    s = PLANAR.with_overrides({"b1": 0.5, "b2": 0.5})
    with pytest.raises(AnalysisError, match="joint friction"):
        certify_region(s, region(0.05, 0.05))
    c = certify_region(s, region(0.05, 0.05), {"b": (0.0, 5.0)}, overrides={"b_f": 2e4})
    assert c.answer == "certified"


def test_cli_certify_an_arm_region(capsys):
    code = main(["certify", "planar-press", "--joints", "q1=-0.74..-0.54", "--joints", "q2=1.19..1.39",
                 "--set", "b_f=20000", "--json"])
    out, _ = capsys.readouterr()
    d = json.loads(out)
    assert code == 0 and d["answer"] == "certified" and d["rigorous"] is True
    assert d["Lambda_n"]["lo"] < 0.653 < d["Lambda_n"]["hi"]
    for argv in (["certify", "planar-press"], ["certify", "paper-fig2", "--joints", "q1=1..2"],
                 ["certify", "planar-press", "--joints", "q1"]):
        assert main(argv) == 2
        _, err = capsys.readouterr()
        assert "--joints" in err and "Traceback" not in err


@pytest.mark.skipif(bool(missing_robot_packages()), reason="needs pin and example-robot-data (the test extra)")
def test_panda_region_is_bounded_by_its_stated_method():
    from fmu_switch.arm.scenario import load_arm_scenario
    s = load_arm_scenario("panda-press")
    qc = s.contact_joints()
    joints = {"q2": (qc[1] - 0.05, qc[1] + 0.05), "q4": (qc[3] - 0.05, qc[3] + 0.05)}
    c = certify_region(s, joints, overrides={"b_f": 36000})
    r = c.Lambda_n
    assert not r.rigorous and "not a proof" in c.report() and "Lipschitz" in r.method
    assert r.lo < r.seen_lo <= r.seen_hi < r.hi
    rng = np.random.default_rng(4)
    for _ in range(150):
        q = qc.copy()
        q[1] = rng.uniform(*joints["q2"])
        q[3] = rng.uniform(*joints["q4"])
        assert r.lo <= s.lambda_n(q) <= r.hi
    assert c.answer == "certified"
    assert certify_region(s, joints).answer == "not certified"     # the scenario's own b_f


def test_analyze_design_and_map_take_an_arm_scenario_at_its_contact_point(capsys, tmp_path):
    """The 1-DOF model of the arm at its contact point (M = Lambda_n), as arm.analysis.certify_arm."""
    from fmu_switch.arm.analysis import certify_arm
    from fmu_switch.stability import design
    assert main(["analyze", "planar-press", "--set", "b_f=9000", "--json"]) == 0
    d = json.loads(capsys.readouterr()[0])
    ref = certify_arm(PLANAR.with_overrides({"b_f": 9000}))
    assert d["guas"] is True and d["Lambda"] == ref.Lambda          # 0.605, docs/arm.md
    assert main(["analyze", "planar-press"]) == 0
    assert "NOT certified" in capsys.readouterr()[0]
    assert main(["design", "planar-press", "--vary", "b_f", "--json"]) == 0
    d = json.loads(capsys.readouterr()[0])
    assert d["value"] == design(PLANAR.one_dof(), "b_f").value
    assert main(["map", "planar-press", "--x", "b_f:1:1e5", "--y", "k_d:10:1e3", "--n", "4",
                 "--out", str(tmp_path / "m.png")]) == 0
    assert (tmp_path / "m.png").exists()
