"""The arm run against the paper's 1-DOF run where the arm's normal *is* the 1-DOF model.

A point mass at the end of massless links has ``Lambda = m I`` in every
configuration: with ``m = 1 kg`` and ``mass_scale = 0.8`` the arm's normal
is paper-fig2's (1)-(3) (``M = 1``, ``M_a = 0.8``) exactly, except that the
master holds joint torques, not the Cartesian force, over a sample: the
Cartesian force drifts with ``J(q(t))`` inside a step, a first-order effect
in ``h``. So the runs switch at the same samples and differ by O(h): halving
``h`` halves the difference.

A real arm (distributed masses) on a wall whose normal decouples from its
tangent at the contact configuration, scaled to ``Lambda_n = 1 kg`` there,
is the 1-DOF model up to ``Lambda_n`` changing along the 5 mm path.
"""

from dataclasses import replace

import numpy as np
import pytest

from fmu_switch.arm import ArmState, PlanarArm, decoupled_wall, load_arm_scenario, simulate_planar
from fmu_switch.cosim import simulate
from fmu_switch.metrics import bounce_label


@pytest.fixture(scope="module")
def point_mass():
    return replace(load_arm_scenario("planar-press"), arm=PlanarArm.point_mass(1.0))


def test_point_mass_arm_is_paper_fig2(point_mass):
    one = simulate("paper-fig2")
    arm = simulate_planar(point_mass)
    assert arm.attrs["status"] == "ok" and len(arm) == len(one)
    np.testing.assert_array_equal(arm["time"], one["time"])
    np.testing.assert_array_equal(arm["mode"], one["mode"])          # same switching samples
    assert bounce_label(arm) == bounce_label(one)
    for col in ("x_d", "dx_d", "ddx_d", "F_d"):                         # the same references
        np.testing.assert_array_equal(arm[col], one[col])
    assert one["F_e"].max() > 10.0


def test_point_mass_difference_is_the_torque_hold(point_mass):
    # free motion up to the impact: max |x_arm - x_1dof| is first order in h
    d = {}
    for rate in (1e5, 2e5):
        one = simulate("paper-fig2", rate=rate, t_end=0.09)
        arm = simulate_planar(point_mass, rate=rate, t_end=0.09)
        d[rate] = np.abs(arm["x"].to_numpy() - one["x"].to_numpy()).max()
    assert 0 < d[2e5] < d[1e5]
    assert d[1e5] / d[2e5] == pytest.approx(2.0, rel=0.02)


def test_decoupled_real_arm_is_the_1dof_run_up_to_lambda_variation():
    s = load_arm_scenario("planar-press")
    q = s.contact_state().q
    L = ArmState.at(s.arm, decoupled_wall(s.arm, q), q).Lambda_n
    arm = s.arm.scaled(1.0 / L)                       # Lambda_n = 1 kg at q
    wall = decoupled_wall(arm, q)
    s = replace(s, arm=arm, wall=wall, x_tan0=float(wall.tangent @ arm.position(q)))
    st = s.contact_state()
    assert st.Lambda_n == pytest.approx(1.0, rel=1e-12) and abs(st.coupling) < 1e-12
    one = simulate("paper-fig2")
    run = simulate_planar(s)
    assert bounce_label(run)["bouncing"] == bounce_label(one)["bouncing"] is True
    # a relative mass error delta moves the response by about delta of its size
    delta = np.abs(run["Lambda_n"].to_numpy() - 1.0).max()
    assert 0 < delta < 1e-3
    assert np.abs(run["x"] - one["x"]).max() <= delta * np.abs(one["x"]).max()
