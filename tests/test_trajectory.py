"""Trajectory: Assumption 1 (C2, bounded ddx_d) and (4) in contact, checked numerically."""

import numpy as np
import pytest

from fmu_switch import ScenarioError, load_scenario
from fmu_switch.params import reduced_wall
from fmu_switch.trajectory import build_trajectory, trajectory_for

SCENARIOS = ["paper-fig2", "paper-fig3", "paper-fig5"]


def _jumps(y, t, h):
    """Largest change of y over one step h across each knot, from a fine grid."""
    return np.abs(np.diff(y)).max()


@pytest.mark.parametrize("name", SCENARIOS)
def test_assumption_1_continuity(name):
    traj = trajectory_for(load_scenario(name))
    # at each knot (including make and break) compare left and right limits
    knots = sorted({p.t_a for p in traj.pieces} | {p.t_b for p in traj.pieces})
    eps = 1e-12
    for tk in knots[1:-1]:
        left = np.array(traj(np.array([tk - eps]))[:3]).ravel()
        right = np.array(traj(np.array([tk + eps]))[:3]).ravel()
        # x, dx and ddx continuous: the jump is what the slope of the next
        # derivative allows over 2*eps (bounded by 1e-6 relative to the scale)
        scale = np.array([1e-2, 1.0, 100.0])
        assert np.all(np.abs(left - right) <= 1e-7 * scale), (tk, left, right)
    t = np.linspace(0.0, 0.4, 400_001)
    x, dx, ddx, F = traj(t)
    assert np.all(np.isfinite(ddx)) and np.abs(ddx).max() < 100.0


@pytest.mark.parametrize("name", SCENARIOS)
def test_eq4_holds_in_contact(name):
    s = load_scenario(name)
    traj = trajectory_for(s)
    t = np.linspace(0.0, 0.4, 200_001)
    x, dx, ddx, F = traj(t)
    w = traj.in_contact_window(t)
    assert w.any()
    resid = traj.ke_hat * x[w] + traj.be_hat * dx[w] - F[w]                 # (4)
    assert np.abs(resid).max() <= 1e-12 * np.abs(F[w]).max()
    assert F[w].max() == pytest.approx(7.0, rel=1e-12)
    assert F[w].min() > 0.0 and np.all(x[w] > 0.0)
    # outside the windows F_d is (4) on x_d too: a pull-off force
    assert np.allclose(F[~w], traj.ke_hat * x[~w] + traj.be_hat * dx[~w], rtol=1e-12, atol=1e-12)
    assert np.all(F[t > 0.26] < 0.0)
    # the derivative of (4) holds too: dF_d = ke dx_d + be ddx_d, closed form
    piece = next(p for p in traj.pieces if hasattr(p, "F"))
    tc = t[w]
    dF = piece.F.derivative()(tc)
    assert np.allclose(dF, traj.ke_hat * dx[w] + traj.be_hat * ddx[w],
                       rtol=1e-9, atol=1e-9 * np.abs(dF).max())


def test_wrist_uses_reduced_wall():
    s = load_scenario("paper-fig5")
    traj = trajectory_for(s)
    kbar, bbar = reduced_wall(s.environment, s.wrist)
    assert (traj.ke_hat, traj.be_hat) == (kbar, bbar)
    assert kbar == pytest.approx(5e4 * 1e6 / (5e4 + 1e6))                     # (18)


def test_impact_velocity_and_windows():
    traj = trajectory_for(load_scenario("paper-fig2"))
    assert traj.contact_windows == ((0.1, 0.25),)
    x, dx, ddx, F = traj(np.array([0.1]))
    assert x[0] == 0.0 and dx[0] == pytest.approx(0.02)
    assert F[0] == pytest.approx(10.0 * 0.02)     # (4) at x_d = 0: F_d = be_hat * v


def test_closed_form_against_ode_solution():
    """The closed-form x_d in contact equals scipy's solution of (4)."""
    from scipy.integrate import solve_ivp
    s = load_scenario("paper-fig5")
    traj = trajectory_for(s)
    ke, be = traj.ke_hat, traj.be_hat
    a, b = traj.contact_windows[0]
    sol = solve_ivp(lambda t, y: (traj(np.array([t]))[3] - ke * y) / be, (a, b - 1e-9), [0.0],
                    method="LSODA", rtol=1e-10, atol=1e-14, dense_output=True)
    t = np.linspace(a, b - 1e-9, 2000)
    assert np.allclose(traj(t)[0], sol.sol(t)[0], rtol=1e-6, atol=1e-12)


BASE = [{"mode": "free", "t": [0.0, 0.1], "x": [-0.01, 0.0], "v": [0.0, 0.02]},
        {"mode": "contact", "t": [0.10038, 0.2], "F": [4.0, 0.5]},
        {"mode": "free", "t": [0.3], "x": [-0.01]}]


@pytest.mark.parametrize("change, message", [
    (lambda p: p[1].update(F=[4.0, -1.0]), "F = -1.0 N at t = 0.2 s must be > 0"),
    (lambda p: p[1].update(t=[0.05, 0.2]), "knot time 0.05 s is not after"),
    (lambda p: p[0].update(x=[-0.01, -0.001]), "must end at the wall"),
    (lambda p: p[0].update(mode="fly"), "`mode` must be"),
    (lambda p: p[1].update(G=[1.0]), "unknown key(s) ['G']"),
    (lambda p: p[1].update(F=[4.0]), "`F` has 1 values but `t` has 2"),
    (lambda p: p[1].update(dF=[0.0, 300.0]), "F_d = "),       # the force dips below 0
    (lambda p: p[0].update(x=[-1e-4, 0.0], v=[0.05, 0.001]), "pushes into the wall"),
    (lambda p: p[2].update(x=[float("nan")]), "finite numbers"),
])
def test_bad_profiles_name_segment_and_reason(change, message):
    import copy
    prof = copy.deepcopy(BASE)
    change(prof)
    with pytest.raises(ScenarioError) as err:
        build_trajectory({"segments": prof}, 1e6, 10.0)
    assert message in str(err.value)
