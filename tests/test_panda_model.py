"""The Panda's kinematics and dynamics (pinocchio on example-robot-data's URDF) against
independent formulas: Franka's published Denavit-Hartenberg table for the tool point,
finite differences for the Jacobian and its rate, the Lagrangian (finite differences of
M and of the potential energy) for the bias forces, ABA with an external force for Lambda_n
(the mass an impulse along n meets), and the energy balance of a free swing."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fmu_switch.arm.panda.model import missing_robot_packages

if missing_robot_packages():
    pytest.skip(f"needs {', '.join(missing_robot_packages())} (the test extra)", allow_module_level=True)

from fmu_switch.arm.model import ContactPlane  # noqa: E402
from fmu_switch.arm.panda.model import Q_READY, Panda  # noqa: E402
from fmu_switch.errors import ParameterError  # noqa: E402

N_DOWN = np.array([0.0, 0.0, -1.0])


@pytest.fixture(scope="module")
def arm():
    return Panda()


def poses(k=6, seed=3):
    rng = np.random.default_rng(seed)
    a = Panda(g=0.0)
    lo, hi = a.lower, a.upper
    out = [Q_READY]
    for _ in range(k - 1):
        out.append(lo + (hi - lo) * (0.15 + 0.7 * rng.random(7)))
    return out


def dh_tool(q):
    """Franka's modified DH table (a, d, alpha), flange at 0.107 m, hand turned -45 deg, TCP 0.1034 m."""
    a = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088]
    d = [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0]
    al = [0.0, -math.pi / 2, math.pi / 2, math.pi / 2, -math.pi / 2, math.pi / 2, math.pi / 2]

    def craig(a_, d_, al_, th):
        ca, sa, ct, st = math.cos(al_), math.sin(al_), math.cos(th), math.sin(th)
        return np.array([[ct, -st, 0, a_], [st * ca, ct * ca, -sa, -sa * d_],
                         [st * sa, ct * sa, ca, ca * d_], [0, 0, 0, 1]])
    T = np.eye(4)
    for i in range(7):
        T = T @ craig(a[i], d[i], al[i], q[i])
    T = T @ craig(0.0, 0.107, 0.0, -math.pi / 4)            # flange, hand turned
    T = T @ craig(0.0, 0.1034, 0.0, 0.0)                    # tool centre point
    return T


@pytest.mark.parametrize("q", poses())
def test_tool_point_matches_franka_dh_table(arm, q):
    T = dh_tool(q)
    P = arm.placement(q)
    assert np.max(np.abs(P.translation - T[:3, 3])) < 1e-12
    assert np.max(np.abs(P.rotation - T[:3, :3])) < 1e-12


@pytest.mark.parametrize("q", poses())
def test_jacobian_and_its_rate_by_finite_differences(arm, q):
    h = 1e-6
    J = arm.jacobian(q)
    R0 = arm.placement(q).rotation
    for i in range(7):
        e = np.zeros(7)
        e[i] = h
        dp = (arm.position(q + e) - arm.position(q - e)) / (2 * h)
        assert np.max(np.abs(dp - J[:3, i])) < 1e-8
        Rp, Rm = arm.placement(q + e).rotation, arm.placement(q - e).rotation
        W = (Rp - Rm) / (2 * h) @ R0.T                     # skew(omega)
        w = np.array([W[2, 1], W[0, 2], W[1, 0]])
        assert np.max(np.abs(w - J[3:, i])) < 1e-8
    dq = np.linspace(-0.8, 0.9, 7)
    d = 1e-6
    rate = (arm.jacobian(q + d * dq) - arm.jacobian(q - d * dq)) / (2 * d) @ dq
    assert np.max(np.abs(arm.jacobian_rate(q, dq) - rate)) < 1e-7


@pytest.mark.parametrize("q", poses())
def test_mass_matrix_symmetric_positive_definite_and_the_kinetic_energy(arm, q):
    M = arm.mass_matrix(q)
    assert np.array_equal(M, M.T)
    assert np.linalg.eigvalsh(M).min() > 1e-4
    dq = np.cos(np.arange(7.0))
    T, _ = arm.energy(q, dq)                              # body sums, not through M
    assert abs(0.5 * dq @ M @ dq - T) < 1e-12 * max(1.0, T)


@pytest.mark.parametrize("q", poses(4))
def test_bias_forces_are_the_lagrangian(arm, q):
    """h = M' dq - 1/2 d(dq^T M dq)/dq + dV/dq, all three by central differences."""
    dq = np.array([0.7, -0.5, 0.3, 0.9, -0.6, 0.4, 1.1])
    d = 1e-6
    Mdot = (arm.mass_matrix(q + d * dq) - arm.mass_matrix(q - d * dq)) / (2 * d)
    dT = np.zeros(7)
    dV = np.zeros(7)
    for i in range(7):
        e = np.zeros(7)
        e[i] = d
        dT[i] = 0.5 * dq @ (arm.mass_matrix(q + e) - arm.mass_matrix(q - e)) @ dq / (2 * d)
        dV[i] = (arm.energy(q + e, dq)[1] - arm.energy(q - e, dq)[1]) / (2 * d)
    h = Mdot @ dq - dT + dV
    assert np.max(np.abs(arm.bias(q, dq) - h)) < 1e-6
    assert np.max(np.abs(arm.gravity(q) - dV)) < 1e-6


@pytest.mark.parametrize("q", poses())
def test_lambda_n_is_the_mass_an_impulse_along_n_meets(q):
    """ABA (never forming M) with a force F along n at the tool point, from rest, no gravity:
    the tool's acceleration along n is F / Lambda_n, so an impulse P changes v_n by P / Lambda_n."""
    arm = Panda(g=0.0)
    for n in (N_DOWN, np.array([1.0, 0.0, 0.0]), np.array([0.3, -0.4, 0.5]) / np.linalg.norm([0.3, -0.4, 0.5])):
        lam = arm.normal_inertia(q, n)
        F = 3.0
        ddq = arm.acceleration(q, np.zeros(7), np.zeros(7), f_tool=F * n)
        a_n = arm.normal_jacobian(q, n) @ ddq
        assert abs(a_n - F / lam) < 1e-10 * F / lam
        # a 1 ms push of 3 N, integrated: dv_n = P / Lambda_n + O(dt)
        sol = solve_ivp(lambda t, y: np.r_[y[7:], arm.acceleration(y[:7], y[7:], np.zeros(7),
                                                                     f_tool=F * n)],
                        (0.0, 1e-4), np.r_[q, np.zeros(7)], method="DOP853", rtol=1e-12, atol=1e-14)
        v_n = arm.normal_jacobian(sol.y[:7, -1], n) @ sol.y[7:, -1]
        assert abs(v_n - F * 1e-4 / lam) < 1e-4 * F * 1e-4 / lam


def test_a_free_swing_keeps_its_energy_and_friction_takes_the_integral():
    arm = Panda()
    q0 = Q_READY + np.array([0.3, 0.2, -0.2, 0.3, 0.2, -0.3, 0.1])
    y0 = np.r_[q0, np.zeros(7)]
    E0 = sum(arm.energy(q0, np.zeros(7)))
    sol = solve_ivp(lambda t, y: np.r_[y[7:], arm.acceleration(y[:7], y[7:], np.zeros(7))],
                    (0.0, 0.5), y0, method="DOP853", rtol=1e-11, atol=1e-12, dense_output=True)
    E = [sum(arm.energy(sol.y[:7, k], sol.y[7:, k])) for k in range(sol.y.shape[1])]
    T_end = arm.energy(sol.y[:7, -1], sol.y[7:, -1])[0]
    assert T_end > 1.0                                  # it really swung
    assert np.max(np.abs(np.array(E) - E0)) < 1e-8 * max(1.0, abs(E0))
    b = np.linspace(0.5, 2.0, 7)
    fr = Panda(b=b)

    def rhs(t, y):
        dq = y[7:14]
        return np.r_[dq, fr.acceleration(y[:7], dq, np.zeros(7)), dq @ (b * dq)]
    s2 = solve_ivp(rhs, (0.0, 0.5), np.r_[y0, 0.0], method="DOP853", rtol=1e-11, atol=1e-12)
    E_end = sum(fr.energy(s2.y[:7, -1], s2.y[7:14, -1]))
    assert abs(E_end + s2.y[14, -1] - E0) < 1e-8 * max(1.0, abs(E0))
    assert s2.y[14, -1] > 0.1


def test_scaled_model_scales_inertia_not_geometry(arm):
    s = arm.scaled(0.5)
    q = Q_READY
    assert np.allclose(s.mass_matrix(q), 0.5 * arm.mass_matrix(q), rtol=1e-13, atol=1e-15)
    assert abs(s.normal_inertia(q, N_DOWN) - 0.5 * arm.normal_inertia(q, N_DOWN)) < 1e-12
    assert np.array_equal(s.position(q), arm.position(q))


def test_inverse_kinematics_round_trip(arm):
    p = np.array([0.45, 0.1, 0.25])
    q = arm.inverse_kinematics(p)
    assert np.max(np.abs(arm.position(q) - p)) < 1e-10
    assert np.max(np.abs(arm.placement(q).rotation - arm.placement(Q_READY).rotation)) < 1e-9


def test_bad_input_named():
    with pytest.raises(ParameterError, match="`normal`"):
        ContactPlane(normal=(0.0, 0.0, 0.0))
    with pytest.raises(ParameterError, match="`k_e`"):
        ContactPlane(k_e=-1.0, normal=(0.0, 0.0, -1.0))
    arm = Panda()
    with pytest.raises(ParameterError, match="`q`"):
        arm.position(np.zeros(6))
    with pytest.raises(ParameterError, match="`q`"):
        arm.mass_matrix([np.nan] * 7)
    with pytest.raises(ParameterError, match="tool pose"):
        arm.inverse_kinematics([2.0, 0.0, 0.3])
    with pytest.raises(ParameterError, match="`mass_scale`"):
        Panda(mass_scale=0.0)
    with pytest.raises(ParameterError, match=r"`b\[2\]`"):
        Panda(b=[0, 0, -1, 0, 0, 0, 0])
    with pytest.raises(ParameterError, match="`finger`"):
        Panda(finger=0.1)
