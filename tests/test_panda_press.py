"""panda-press: the 7-joint arm under the operational-space law against its 1-DOF model
(Theorem 1 with M = Lambda_n, and the 1-DOF simulation with M = Lambda_n at the contact
pose); the closed loop on the FMU against the independent scipy plant; a wrong inertia model."""

import numpy as np
import pytest

from fmu_switch.arm.panda.model import missing_robot_packages

if missing_robot_packages():
    pytest.skip(f"needs {', '.join(missing_robot_packages())} (the test extra)", allow_module_level=True)
pytest.importorskip("pythonfmu")

from fmu_switch.arm.analysis import certify_arm, press_metrics, theorem1_along_path  # noqa: E402
from fmu_switch.arm.panda.cosim import simulate_panda  # noqa: E402
from fmu_switch.arm.scenario import load_arm_scenario  # noqa: E402
from fmu_switch.cosim import simulate  # noqa: E402
from fmu_switch.errors import ParameterError, ScenarioError  # noqa: E402
from fmu_switch.metrics import bounce_label  # noqa: E402

T_END = 0.26            # covers the intended contact window [0.1, 0.25) that bounce_label reads
CASES = [(20.0, 0.8), (36000.0, 0.8), (36000.0, 0.5), (36000.0, 2.0)]


@pytest.fixture(scope="module")
def runs():
    out = {}
    for b_f, ms in CASES:
        s = load_arm_scenario("panda-press", overrides={"b_f": b_f, "mass_scale": ms, "t_end": T_END})
        out[(b_f, ms)] = (s, simulate_panda(s), simulate(s.one_dof()))
    return out


def test_contact_pose_and_its_lambda_n():
    s = load_arm_scenario("panda-press")
    q = s.contact_joints()
    arm = s.arm()
    assert np.max(np.abs(arm.position(q) - [0.5, 0.0, 0.3])) < 1e-10
    assert abs(s.plane().gap(arm.position(q))) < 1e-10
    lam = s.lambda_n()
    M = arm.mass_matrix(q)
    Jn = arm.normal_jacobian(q, [0, 0, -1])
    assert abs(lam - 1.0 / (Jn @ np.linalg.inv(M) @ Jn)) < 1e-12 * lam
    assert 4.40 < lam < 4.43              # the figure quoted in the scenario's description (4.414 kg)


@pytest.mark.parametrize("case", CASES)
def test_arm_bounces_where_its_one_dof_model_does(runs, case):
    """The arm's label equals the 1-DOF run's (M = Lambda_n at the contact pose, M_a = s M); the
    peak force within 1 % (measured <= 0.08 %: Lambda_n varies by <= 1.2 % along the runs and an
    impact's peak scales with its square root) and the first impact within two samples."""
    s, arm, one = runs[case]
    a, o = press_metrics(arm), bounce_label(one)
    lam = arm["Lambda_n"].to_numpy()
    var = (lam.max() - lam.min()) / s.lambda_n()
    print(f"b_f {case[0]:g}, mass_scale {case[1]:g}: arm {a}, 1-DOF bouncing {o['bouncing']} "
          f"peak {one['F_e'].max():.4f} N, Lambda_n along the run {lam.min():.4f}..{lam.max():.4f} kg")
    assert arm.attrs["status"] == "ok"
    assert var < 0.015                      # the premise of the 1 % below
    assert a["bouncing"] == o["bouncing"]
    assert abs(a["peak_F"] - one["F_e"].max()) < 0.01 * one["F_e"].max()
    assert abs(a["t_impact"] - float(one["time"][np.argmax(one["x"].to_numpy() > 0)])) <= 2e-4


def test_theorem1_against_the_simulation_for_small_and_large_b_f(runs):
    """b_f = 20: not certified and bouncing (Fig. 2); b_f = 36000: certified and resting (Fig. 3);
    along each run's path (Lambda_n(q) at every 10 ms) the verdict does not change."""
    for (b_f, ms), want in (((20.0, 0.8), False), ((36000.0, 0.8), True)):
        s, arm, _ = runs[(b_f, ms)]
        res = certify_arm(s)
        assert res.guas is want
        assert press_metrics(arm)["bouncing"] is (not want)
        path = theorem1_along_path(s, arm, every=100)
        assert (path["guas"] == want).all()
    assert certify_arm(runs[(20.0, 0.8)][0]).Lambda > 1.0 > certify_arm(runs[(36000.0, 0.8)][0]).Lambda


def test_a_wrong_inertia_model_moves_the_impact_not_the_certificate(runs):
    """M_a enters (3a)'s feed-forward only: Theorem 1 is the same for M_hat = 0.5 M, 0.8 M, 2 M;
    the free-motion error at the intended impact time is not: with 0.5 M the tool arrives early,
    while (4) still pulls (F_d < 0), is pushed off and re-impacts -- labelled bouncing although
    certified, in the arm and in its 1-DOF model alike; with 2 M it arrives late."""
    lam = [certify_arm(runs[(36000.0, ms)][0]).Lambda for ms in (0.5, 0.8, 2.0)]
    assert lam[0] == lam[1] == lam[2]
    t = {ms: press_metrics(runs[(36000.0, ms)][1])["t_impact"] for ms in (0.5, 0.8, 2.0)}
    assert t[0.5] < 0.1 - 1e-3 and t[2.0] > 0.1 + 1e-2 and abs(t[0.8] - 0.1) < 2e-3
    assert press_metrics(runs[(36000.0, 0.5)][1])["bouncing"] is True
    assert press_metrics(runs[(36000.0, 2.0)][1])["bouncing"] is False


def test_closed_loop_on_the_fmu_matches_the_scipy_plant():
    """Through the first impact (b_f = 20): the same master and controller on the FMU and on the
    independent plant (both at rtol 1e-10) give the same x_n within 1e-10 m and F_e within 1e-4 N
    (measured: x_n bit-identical at every sample, joint angles <= 1e-18 rad, F_e 4e-15 N)."""
    ov = {"t_end": 0.115}
    a = simulate_panda("panda-press", overrides=ov, tol=1e-10)
    r = simulate_panda("panda-press", overrides=ov, tol=1e-10, plant="reference")
    assert a["F_e"].max() > 5.0
    dx = np.max(np.abs(a["x"].to_numpy() - r["x"].to_numpy()))
    dF = np.max(np.abs(a["F_e"].to_numpy() - r["F_e"].to_numpy()))
    print(f"FMU vs reference in the loop: |dx_n| {dx:.2e} m, |dF_e| {dF:.2e} N")
    assert dx < 1e-10 and dF < 1e-4
    assert (a["mode"] == r["mode"]).all()


def test_bad_scenario_input_is_named(tmp_path):
    with pytest.raises(ParameterError, match="`b_ff`"):
        load_arm_scenario("panda-press", overrides={"b_ff": 1.0})
    with pytest.raises(ParameterError, match="`mass_scale`"):
        load_arm_scenario("panda-press", overrides={"mass_scale": -1.0})
    with pytest.raises(ScenarioError, match="unknown arm scenario"):
        load_arm_scenario("panda-squash")
    p = tmp_path / "p.toml"
    p.write_text('[robot]\nmodel = "ur5"\n', encoding="utf-8")
    with pytest.raises(ScenarioError, match="'ur5' is not available"):
        load_arm_scenario(p)
    p.write_text('[controller]\nM_a = 1.0\n', encoding="utf-8")
    with pytest.raises(ScenarioError, match="mass_scale"):
        load_arm_scenario(p)
    with pytest.raises(ParameterError, match="tool pose"):
        load_arm_scenario("panda-press", overrides={"point": (1.5, 0.0, 0.3)}).initial_joints()


def test_a_heavier_contact_pose_needs_more_b_f_and_rests_uncertified():
    """At (0.4, 0, 0.2) m Lambda_n = 5.0 kg: the smallest certified b_f (bisection on Theorem 1)
    is larger than at the scenario's pose (4.41 kg); b_f = 20 is not certified there and the arm
    rests, as its 1-DOF model does (the certificate is sufficient, not necessary)."""
    from fmu_switch.arm.panda.analysis import configuration_grid
    from fmu_switch.stability import analyze
    g = configuration_grid(points=[(0.4, 0.0, 0.2)], b_f=(20.0,))
    r = g.iloc[0]
    assert 4.95 < r["Lambda_n"] < 5.05
    assert r["bouncing"] is not None and r["bouncing_1dof"] is not None
    assert not r["guas"] and not r["bouncing"] and not r["bouncing_1dof"]
    s = load_arm_scenario("panda-press", overrides={"point": (0.4, 0.0, 0.2)})
    bound = r["b_f_certified"]
    assert analyze(s.with_overrides(b_f=bound * 1.001).one_dof(), check=False).guas
    assert not analyze(s.with_overrides(b_f=bound * 0.999).one_dof(), check=False).guas
    here = certify_arm("panda-press")
    assert bound > 9.7e3 and here.guas is False


def test_fmu_switch_simulate_runs_panda_press(tmp_path, capsys):
    """The command line dispatches panda-press to the 7-joint master; the result keeps the
    1-DOF result contract (status, rate, h, plant name, FMI version, interface)."""
    from fmu_switch.cli import main
    out = tmp_path / "pp.csv"
    assert main(["simulate", "panda-press", "--t-end", "0.01", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "on PandaPlant (FMI 2 Co-Simulation), status ok" in text
    df = simulate_panda("panda-press", t_end=0.01)
    assert df.attrs["h"] == 1e-4 and df.attrs["interface"] == "cs" and df.attrs["fmi_version"] == 2
    assert str(df["mode"].dtype) == "category" and df.attrs["units"]["tau1"] == "N m"


def test_gain_table_rows_agree_with_theorem_1_and_the_one_dof_model():
    """docs/panda.md's gain table on its two clear gains (its Reproduce block, ~2 minutes,
    is not run by the docs tests): M_a = mass_scale * Lambda_n, the run bounces exactly
    where Theorem 1 does not certify, and as its one-DOF model does, at its peak force."""
    from fmu_switch.arm.panda.analysis import gain_table
    t = gain_table(b_f=(20, 36000), mass_scale=(0.8,))
    assert len(t) == 2 and t["Lambda_n"].nunique() == 1
    assert np.allclose(t["M_a"], 0.8 * t["Lambda_n"], rtol=1e-12)
    assert list(t["guas"]) == [False, True] and list(t["bouncing"]) == [True, False]
    assert list(t["bouncing_1dof"]) == list(t["bouncing"])
    assert np.allclose(t["peak_F"], t["peak_F_1dof"], rtol=1e-2)
