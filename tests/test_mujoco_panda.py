"""MuJoCo cross-check of panda-press: the same Panda (MuJoCo's own URDF import), gains,
surface and law (the package's master and controller drive a MuJoCo plant). Asserted: what
must agree -- the arm's model, free-motion tracking before contact within MuJoCo's own
integration error (Richardson: halving its Euler step), and the bouncing verdict of the clear
cases. Printed, not asserted: the differences a soft-constraint contact makes."""

import numpy as np
import pytest

from fmu_switch.arm.panda.model import missing_robot_packages

if missing_robot_packages():
    pytest.skip(f"needs {', '.join(missing_robot_packages())} (the test extra)", allow_module_level=True)
mujoco = pytest.importorskip("mujoco")
pytest.importorskip("pythonfmu")

from fmu_switch.arm.analysis import press_metrics  # noqa: E402
from fmu_switch.arm.panda.cosim import simulate_panda  # noqa: E402
from fmu_switch.arm.panda.model import Q_READY  # noqa: E402
from fmu_switch.arm.panda.mujoco_check import comparison_table, mujoco_panda, simulate_mujoco  # noqa: E402
from fmu_switch.arm.scenario import load_arm_scenario  # noqa: E402
from fmu_switch.errors import ParameterError  # noqa: E402


def test_mujoco_compiles_the_same_panda():
    """Joint-space inertia, bias forces and tool point from MuJoCo's URDF import equal
    pinocchio's to rounding at three configurations."""
    s = load_arm_scenario("panda-press")
    m = mujoco_panda(s)
    d = mujoco.MjData(m)
    arm = s.arm()
    assert m.nq == 7 and abs(m.body_mass.sum() - sum(Y.mass for Y in list(arm.model.inertias)[1:])) < 1e-12
    for q in (Q_READY, s.contact_joints(), Q_READY + 0.3):
        d.qpos[:] = q
        d.qvel[:] = np.linspace(-0.5, 0.5, 7)
        mujoco.mj_forward(m, d)
        M = np.zeros((7, 7))
        mujoco.mj_fullM(m, d, M)
        assert np.max(np.abs(M - arm.mass_matrix(q))) < 1e-12
        assert np.max(np.abs(d.qfrc_bias - arm.bias(q, d.qvel))) < 1e-11
        assert np.max(np.abs(d.site_xpos[m.site("tool").id] - arm.position(q))) < 1e-14


def test_free_motion_before_contact_agrees_within_mujocos_integration_error():
    """Before the first impact both plants are the same ODE under the same controller; ours is
    integrated to rtol 1e-9, MuJoCo by Euler at h = 10 us. Euler's error at h is about twice the
    change from h to h/2; the difference to ours must stay within 2.5 times that change (and it
    is a fraction of a micrometre)."""
    ov = {"b_f": 36000.0, "t_end": 0.098}
    ours = simulate_panda("panda-press", overrides=ov)
    mj = simulate_mujoco("panda-press", overrides=ov, timestep=1e-5)
    mj2 = simulate_mujoco("panda-press", overrides=ov, timestep=5e-6)
    assert (ours["F_e"] == 0).all() and (mj["F_e"] == 0).all()
    d_ours = np.max(np.abs(ours["x"].to_numpy() - mj["x"].to_numpy()))
    d_half = np.max(np.abs(mj["x"].to_numpy() - mj2["x"].to_numpy()))
    d_tan = np.max(np.abs(ours["p_x"].to_numpy() - mj["p_x"].to_numpy()))
    print(f"free motion: |x_n ours - MuJoCo(10 us)| = {d_ours:.3e} m, MuJoCo 10 us vs 5 us {d_half:.3e} m, "
          f"tangential |dp_x| {d_tan:.2e} m")
    assert d_ours <= 2.5 * d_half
    assert d_ours < 2e-6
    assert np.max(np.abs(ours["Lambda_n"].to_numpy() - mj["Lambda_n"].to_numpy())) < 1e-4


def test_clear_cases_get_the_same_verdict_and_the_differences_are_printed():
    """b_f = 20 (not certified) bounces on both plants, b_f = 36000 (certified) does not; the rest
    (peak force, contact losses, settle time) is printed: MuJoCo's contact force carries the
    fraction d of the applied force, which closes a loop of gain -d k_f through the sampled
    force law (3b)."""
    table = comparison_table(t_end=0.26)
    with np.printoptions(precision=4):
        print("\n" + table.to_string())
    for _, r in table.iterrows():
        assert r["bouncing"] is (not r["guas"]), r.to_dict()
    assert set(table["b_f"]) == {20.0, 36000.0}


def test_mujoco_plant_bad_input_is_named():
    s = load_arm_scenario("panda-press")
    with pytest.raises(ParameterError, match="`impedance`"):
        mujoco_panda(s, impedance="stiff")
    with pytest.raises(ParameterError, match="`normal`"):
        mujoco_panda(s.with_overrides(normal=(1.0, 0.0, 0.0), point=(0.6, 0.0, 0.3)))
    with pytest.raises(ParameterError, match="`timestep`"):
        simulate_mujoco(s, timestep=3e-5)
    assert press_metrics(simulate_mujoco(s, overrides={"t_end": 0.26}))["t_impact"] > 0.09
