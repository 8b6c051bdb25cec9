"""Error dynamics (7)-(8), (18)-(20) and the wrist model (15).

The derivations are checked against simulations of the plant equations
written out independently here, not against the module's own formulas.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fmu_switch import ParameterError, load_scenario
from fmu_switch.modes import (eigen_case, error_statespace, mode_gains, modes, perturbations,
                              reduced_model_check, reduced_wall, wrist_matrices)


def test_gains_paper_fig2():
    g = mode_gains(load_scenario("paper-fig2"))
    # (8a)-(8b) with M = 1, b = 0, k_p = 4000, k_d = 80, k_f = 1, b_f = 5, k_e = 1e6, b_e = 10
    assert g.as_tuple() == (4000.0, 80.0, 2e6, 25.0)
    assert not g.compliant


def test_gains_paper_fig5_reduced_wall():
    s = load_scenario("paper-fig5")
    kbar, bbar = reduced_wall(s)
    assert kbar == pytest.approx(5e4 * 1e6 / (5e4 + 1e6), rel=1e-15)  # (18)
    assert bbar == pytest.approx(171 * 1e6 / (5e4 + 1e6), rel=1e-15)  # (18)
    g = mode_gains(s)
    assert g.K2 == pytest.approx(2 * kbar) and g.B2 == pytest.approx(2 * bbar + 5)  # (20)
    assert g.compliant


def test_mode_models():
    free, contact = modes(load_scenario("paper-fig3"))
    assert free.sys.state_labels == ["z1", "z2"] and free.sys.input_labels == ["w"]
    assert free.sys.output_labels == ["z1", "z2"] and free.sys.name == "free"
    for m in (free, contact):
        assert np.allclose(sorted(np.roots([1, m.B, m.K]), key=lambda c: (c.real, c.imag)),
                           sorted(m.poles, key=lambda c: (c.real, c.imag)), rtol=1e-9)
        for lam, v in zip(m.poles, m.eigenvectors):
            assert np.allclose(m.A @ v, lam * v, rtol=1e-9, atol=1e-9 * abs(lam))
        # unit step in w: z1 settles at 1/K
        assert m.step_info["SteadyStateValue"] == pytest.approx(1 / m.K, rel=1e-6)
    assert free.case == "complex" and contact.case == "real"
    assert free.wn[0] == pytest.approx(math.sqrt(4000)) and free.zeta[0] == pytest.approx(80 / (2 * math.sqrt(4000)))
    assert contact.poles[0] < contact.poles[1] < 0  # λ_a < λ_b


def test_eigen_case():
    assert eigen_case(1.0, 1.0) == "complex"
    assert eigen_case(1.0, 2.0) == "repeated"
    assert eigen_case(1.0, 3.0) == "real"
    K = 2.7
    assert eigen_case(K, 2 * math.sqrt(K)) == "repeated"


def test_error_statespace_rejects_bad_gains():
    with pytest.raises(ParameterError, match="K of mode x"):
        error_statespace(-1.0, 1.0, "x")


def _profile(t):
    # a smooth desired trajectory with its derivatives
    x = 1e-3 * np.sin(30 * t) + 2e-4 * t
    dx = 30e-3 * np.cos(30 * t) + 2e-4
    ddx = -900e-3 * np.sin(30 * t)
    return x, dx, ddx


@pytest.mark.parametrize("mode", ["free", "contact"])
def test_perturbations_match_plant_simulation(mode):
    """Integrate (1) with (3a) or (3b) and the wall (2), and the error dynamics
    (7) with w_i of (8c)/(8d): the errors must agree. ke_hat, be_hat differ from
    the wall and k_f = 1.5, so the (1 + k_f) factor on w_f matters."""
    s = load_scenario("paper-fig2", overrides={"k_e": 2e4, "b_e": 30.0, "ke_hat": 2.5e4, "be_hat": 20.0,
                                     "k_f": 1.5, "M_a": 0.7, "b": 2.0, "b_f": 40.0})
    M, b = s.manipulator.M, s.manipulator.b
    ke, be = s.environment.k_e, s.environment.b_e
    c = s.controller

    def plant(t, y):
        x, v = y
        xd, dxd, ddxd = _profile(t)
        if mode == "free":
            Fe = 0.0
            Fc = c.M_a * ddxd + c.k_d * (dxd - v) + c.k_p * (xd - x)  # (3a)
        else:
            Fe = ke * x + be * v  # (2), linear branch
            Fd = c.ke_hat * xd + c.be_hat * dxd  # (4)
            Fc = Fd + c.k_f * (Fd - Fe) - c.b_f * v  # (3b)
        return [v, (Fc - Fe - b * v) / M]  # (1)

    g = mode_gains(s)
    K, B = (g.K1, g.B1) if mode == "free" else (g.K2, g.B2)

    def error(t, z):
        xd, dxd, ddxd = _profile(np.array([t]))
        w1, w2 = perturbations(s, xd, dxd, ddxd)
        w = (w1 if mode == "free" else w2)[0]
        return [z[1], -K * z[0] - B * z[1] + w]  # (7)

    y0 = [0.5e-3, 0.0]
    xd0, dxd0, _ = _profile(0.0)
    t_eval = np.linspace(0, 0.3, 301)
    p = solve_ivp(plant, (0, 0.3), y0, t_eval=t_eval, rtol=1e-10, atol=1e-13, method="LSODA")
    e = solve_ivp(error, (0, 0.3), [xd0 - y0[0], dxd0 - y0[1]], t_eval=t_eval, rtol=1e-10,
                  atol=1e-13, method="LSODA")
    xd, dxd, _ = _profile(t_eval)
    z1 = xd - p.y[0]
    assert np.max(np.abs(e.y[0] - z1)) < 1e-6 * np.max(np.abs(z1)) + 1e-11


def test_printed_8d_would_be_wrong_with_kf():
    s = load_scenario("paper-fig2", overrides={"ke_hat": 2e6, "k_f": 1.0})
    x = np.array([1e-3]); z = np.zeros(1)
    _, w2 = perturbations(s, x, z, z)
    w_f = (2e6 - 1e6) * 1e-3
    assert w2[0] == pytest.approx(-(1 + 1.0) * w_f / 1.0)  # derived; printed (8d) gives -w_f


def _wrist_rhs(s, mode, y):
    """(15) with (2) and (3) written out, references zero."""
    m, e, w, c = s.manipulator, s.environment, s.wrist, s.controller
    x, v, xt, vt = y
    Ft = w.k_t * (x - xt) + w.b_t * (v - vt)  # (15c)
    if mode == "free":
        Fe, Fc = 0.0, -c.k_d * v - c.k_p * x  # (3a)
    else:
        Fe = e.k_e * xt + e.b_e * vt  # (2)
        Fc = -c.k_f * Fe - c.b_f * v  # (3b), F_d = 0
    return np.array([v, (Fc - Ft - m.b * v) / m.M, vt, (Ft - Fe) / w.M_t])  # (15a), (15b)


def test_wrist_matrices_against_rhs():
    s = load_scenario("paper-fig5", overrides={"b": 1.5})
    for mode, A in zip(("free", "contact"), wrist_matrices(s)):
        J = np.column_stack([_wrist_rhs(s, mode, col) for col in np.eye(4)])
        assert np.allclose(A, J, rtol=1e-14, atol=0)


def test_wrist_matrices_need_wrist():
    with pytest.raises(ParameterError, match="wrist"):
        wrist_matrices(load_scenario("paper-fig2"))


def test_reduced_model_converges_under_16():
    """Make (16) stronger by a factor s (M_t/s, k_e*s): the slow eigenvalues of
    (15) approach (8a) and (20), the error falling like 1/s."""
    base = load_scenario("paper-fig5")
    errs = []
    for sc in (1, 10, 100, 1000):
        s = base.with_overrides(M_t=0.05 / sc, k_e=1e6 * sc)
        free, contact = reduced_model_check(s)
        errs.append((free.rel_error, contact.rel_error))
    errs = np.array(errs)
    assert errs[0, 0] < 0.05 and errs[0, 1] < 0.05  # paper's wrist: within 5 %
    assert np.all(np.diff(errs, axis=0) < 0)
    assert np.allclose(errs[1:] / errs[:-1], 0.1, rtol=0.1)  # first order in 1/s
    assert np.all(errs[-1] < 1e-4)
