"""The planar arm's model, scenario files and controller against independent derivations.

The joint-space model (mass matrix, Coriolis, gravity) is checked against
the Lagrangian of the links computed here from the link centres of mass by
finite differences; ``Lambda_n`` against its definition; the point-mass arm
against ``Lambda = m I``.
"""

import math

import numpy as np
import pytest

from fmu_switch.arm.model import ContactPlane
from fmu_switch.arm import PlanarController, ArmState, PlanarArm, load_arm_scenario
from fmu_switch.arm.planar.scenario import decoupled_wall
from fmu_switch.errors import ParameterError, ScenarioError
from fmu_switch.params import Controller, load_scenario

ARM = PlanarArm(m1=2.3, m2=1.1, l1=0.55, l2=0.45, lc1=0.3, lc2=0.2, I1=0.05, I2=0.02,
                b1=0.1, b2=0.05, g=9.81)
CONFIGS = [(-0.9, 1.8), (0.3, -1.1), (1.2, 0.7), (-2.0, 2.5)]


def _com_jacobians(arm, q, eps=1e-6):
    """COM positions and their Jacobians by central differences; link angles."""
    def coms(q):
        q1, q2 = q
        c1 = arm.lc1 * np.array([math.cos(q1), math.sin(q1)])
        c2 = (arm.l1 * np.array([math.cos(q1), math.sin(q1)])
              + arm.lc2 * np.array([math.cos(q1 + q2), math.sin(q1 + q2)]))
        return c1, c2
    J1, J2 = np.zeros((2, 2)), np.zeros((2, 2))
    for j in range(2):
        dq = np.zeros(2)
        dq[j] = eps
        a1, a2 = coms(np.asarray(q) + dq)
        b1, b2 = coms(np.asarray(q) - dq)
        J1[:, j], J2[:, j] = (a1 - b1) / (2 * eps), (a2 - b2) / (2 * eps)
    return coms(q), J1, J2


def _mass_lagrangian(arm, q):
    _, J1, J2 = _com_jacobians(arm, q)
    w1, w2 = np.array([1.0, 0.0]), np.array([1.0, 1.0])      # link angular rates per dq
    return (arm.m1 * J1.T @ J1 + arm.m2 * J2.T @ J2 + arm.I1 * np.outer(w1, w1)
            + arm.I2 * np.outer(w2, w2))


@pytest.mark.parametrize("q", CONFIGS)
def test_mass_matrix_is_the_lagrangian_one(q):
    np.testing.assert_allclose(ARM.mass_matrix(q), _mass_lagrangian(ARM, q), rtol=1e-8, atol=1e-9)


@pytest.mark.parametrize("q", CONFIGS)
def test_coriolis_from_christoffel_symbols(q):
    # c_i = sum_jk (dM_ij/dq_k - 1/2 dM_jk/dq_i) dq_j dq_k, with dM/dq by central differences
    dq = np.array([0.7, -1.3])
    eps = 1e-6
    dM = []
    for k in range(2):
        e = np.zeros(2)
        e[k] = eps
        dM.append((ARM.mass_matrix(np.add(q, e)) - ARM.mass_matrix(np.subtract(q, e))) / (2 * eps))
    c = np.array([sum((dM[k][i, j] - 0.5 * dM[i][j, k]) * dq[j] * dq[k]
                      for j in range(2) for k in range(2)) for i in range(2)])
    np.testing.assert_allclose(ARM.coriolis(q, dq), c, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("q", CONFIGS)
def test_gravity_is_the_potential_gradient(q):
    def V(q):
        (c1, c2), _, _ = _com_jacobians(ARM, q)
        return ARM.g * (ARM.m1 * c1[1] + ARM.m2 * c2[1])
    eps = 1e-6
    grad = [(V(np.add(q, e)) - V(np.subtract(q, e))) / (2 * eps) for e in np.eye(2) * eps]
    np.testing.assert_allclose(ARM.gravity(q), grad, rtol=1e-7, atol=1e-8)


@pytest.mark.parametrize("q", CONFIGS)
def test_jacobian_and_its_rate(q):
    eps = 1e-6
    J = np.column_stack([(ARM.position(np.add(q, e)) - ARM.position(np.subtract(q, e))) / (2 * eps)
                         for e in np.eye(2) * eps])
    np.testing.assert_allclose(ARM.jacobian(q), J, rtol=1e-8, atol=1e-9)
    dq = np.array([0.4, 0.9])
    # d/dt (J dq) at fixed dq along q(t) = q + t dq
    Jd = (ARM.jacobian(np.add(q, eps * dq)) - ARM.jacobian(np.subtract(q, eps * dq))) / (2 * eps)
    np.testing.assert_allclose(ARM.jacobian_rate(q, dq), Jd @ dq, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("q", CONFIGS)
def test_lambda_n_is_the_inertia_an_impulse_meets(q):
    # an impulse P along n changes dq by M^-1 J_n^T P, the normal velocity by P / Lambda_n
    wall = ContactPlane(theta_n=0.4, d_w=0.6)
    s = ArmState.at(ARM, wall, q)
    n = wall.n
    ddq = np.linalg.solve(ARM.mass_matrix(q), ARM.jacobian(q).T @ n)
    assert n @ ARM.jacobian(q) @ ddq == pytest.approx(1.0 / s.Lambda_n, rel=1e-12)


@pytest.mark.parametrize("q", CONFIGS)
def test_point_mass_arm_has_lambda_m_everywhere(q):
    arm = PlanarArm.point_mass(1.7, 0.6, 0.4)
    J = arm.jacobian(q)
    Lam = np.linalg.inv(J @ np.linalg.solve(arm.mass_matrix(q), J.T))
    np.testing.assert_allclose(Lam, 1.7 * np.eye(2), rtol=1e-12, atol=1e-12)


def test_decoupled_wall_decouples():
    q = (-0.9, 1.8)
    w = decoupled_wall(ARM, q)
    s = ArmState.at(ARM, w, q)
    assert abs(s.coupling) < 1e-12
    assert s.x_n == pytest.approx(0.0, abs=1e-15)


@pytest.mark.parametrize("elbow", [1.0, -1.0])
def test_inverse_kinematics_round_trip(elbow):
    p = np.array([0.62, -0.31])
    q = ARM.inverse_kinematics(p, elbow)
    np.testing.assert_allclose(ARM.position(q), p, atol=1e-15)
    assert math.copysign(1.0, math.sin(q[1])) == elbow


def test_out_of_reach_is_named():
    with pytest.raises(ParameterError, match=r"end-effector position.*annulus"):
        ARM.inverse_kinematics((1.5, 0.0))


def test_wall_force_is_2_unclipped():
    w = ContactPlane(k_e=1e6, b_e=10.0, theta_n=0.0, d_w=0.6)
    assert w.force(-1e-3, -5.0) == 0.0
    assert w.force(1e-6, 0.5) == pytest.approx(1e6 * 1e-6 + 10 * 0.5)
    assert w.force(1e-7, -1.0) < 0.0          # (2) as printed: not clipped at zero


@pytest.mark.parametrize("kw, name", [({"m2": 0.0}, "m2"), ({"l1": -1.0}, "l1"),
                                      ({"b1": float("nan")}, "b1"), ({"lc2": 0.0, "I2": 0.0}, "I2")])
def test_bad_arm_parameters_named(kw, name):
    with pytest.raises(ParameterError, match=f"`{name}`"):
        PlanarArm(**kw)


def test_planar_press_loads_and_the_1dof_loader_refuses_it():
    s = load_arm_scenario("planar-press")
    assert s.controller.b_f == 5.0 and s.mass_scale == 0.8
    one = s.one_dof()
    st = s.contact_state()
    assert one.manipulator.M == st.Lambda_n
    assert one.controller.M_a == pytest.approx(0.8 * st.Lambda_n, rel=1e-15)
    with pytest.raises(ScenarioError, match=r"planar-press.toml: an arm scenario \(its \[arm\] table\) where a "
                                            r"1-DOF scenario is needed; .* load_arm_scenario\(...\).one_dof\(\)"):
        load_scenario("planar-press")


def test_arm_scenario_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[controller]\nM_a = 0.8\n')
    with pytest.raises(ScenarioError, match="mass_scale"):
        load_arm_scenario(bad)
    bad.write_text('[arm]\nmass = 1.0\n')
    with pytest.raises(ScenarioError, match="unknown key `mass` in \\[arm\\]"):
        load_arm_scenario(bad)
    with pytest.raises(ParameterError, match="`M_a`"):
        load_arm_scenario("planar-press", overrides={"M_a": 1.0})
    with pytest.raises(ParameterError, match="end-effector position"):
        load_arm_scenario("planar-press", overrides={"d_w": 1.2})
    with pytest.raises(ScenarioError, match="unknown arm scenario"):
        load_arm_scenario("nope")


def test_controller_normal_branch_is_the_1dof_law():
    # exact model, decoupled: the normal acceleration the torques command is the
    # 1-DOF (3a) force over Lambda_n, and (3b) in contact
    wall = ContactPlane(theta_n=0.2, d_w=0.5)
    ctrl = PlanarController(ARM, wall, Controller(k_p=4000, k_d=80, k_f=1, b_f=5), compensate=True)
    q, dq = np.array([-0.9, 1.8]), np.array([0.3, -0.2])
    s = ArmState.at(ARM, wall, q, dq)
    for x_n, F_e, F_ref in ((-1e-3, 0.0, None), (1e-6, 2.0, 3.0 + 1.0 * (3.0 - 2.0) - 5.0 * s.v_n)):
        cmd = ctrl.command(q, dq, x_n, s.v_n, F_e, s.x_tan, s.v_tan, 0.0, 0.01, 0.5, 3.0,
                           s.x_tan, s.v_tan)
        if F_ref is None:
            F_ref = s.Lambda_n * 0.5 + 80 * (0.01 - s.v_n) + 4000 * (0.0 - x_n)
        assert cmd.F_n == pytest.approx(F_ref, rel=1e-14)
        # the plant's normal acceleration with these torques (no wall force applied)
        r = cmd.tau - ARM.coriolis(q, dq) - ARM.friction(dq) - ARM.gravity(q)
        a = ARM.jacobian(q) @ np.linalg.solve(ARM.mass_matrix(q), r) + ARM.jacobian_rate(q, dq)
        fric = wall.n @ ARM.jacobian(q) @ np.linalg.solve(ARM.mass_matrix(q), -ARM.friction(dq))
        assert wall.n @ a == pytest.approx(F_ref / s.Lambda_n + fric, rel=1e-10)


@pytest.mark.parametrize("q", CONFIGS)
def test_scalar_terms_are_the_array_methods(q):
    dq = (0.7, -1.3)
    t = ARM.terms(q[0], q[1], *dq)
    np.testing.assert_allclose(np.reshape(t[0:4], (2, 2)), ARM.jacobian(q), rtol=1e-15, atol=1e-15)
    M = ARM.mass_matrix(q)
    np.testing.assert_allclose(t[4:7], (M[0, 0], M[0, 1], M[1, 1]), rtol=1e-15)
    np.testing.assert_allclose(t[7:9], ARM.coriolis(q, dq), rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(t[9:11], ARM.gravity(q), rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(t[11:13], ARM.jacobian_rate(q, dq), rtol=1e-15, atol=1e-15)


def test_is_arm_scenario(tmp_path):
    from fmu_switch.arm import is_arm_scenario
    assert is_arm_scenario("planar-press") and is_arm_scenario(load_arm_scenario("planar-press"))
    assert not is_arm_scenario("paper-fig2") and not is_arm_scenario(load_scenario("paper-fig2"))
    f = tmp_path / "a.toml"
    f.write_text("[arm]\nm1 = 1.0\n")
    assert is_arm_scenario(f) and is_arm_scenario(str(f))
    f.write_text("[arm\n")
    assert not is_arm_scenario(f)
    assert not is_arm_scenario(tmp_path / "missing.toml")


def test_arm_results_read_by_the_1dof_metrics():
    from fmu_switch.arm import simulate_planar
    from fmu_switch.metrics import bounce_label, run_metrics
    df = simulate_planar("planar-press", overrides={"b_f": 9000.0}, t_end=0.27)
    m = run_metrics(df)
    assert bounce_label(df)["bouncing"] is False
    assert m.peak_force == pytest.approx(df["F_e"].max())
