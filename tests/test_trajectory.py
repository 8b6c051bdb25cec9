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
    piece = next(p for p in traj.pieces if hasattr(p, "knots"))
    tc = t[w]
    j = np.clip(np.searchsorted(piece.knots, tc, side="right") - 1, 0, len(piece.knots) - 2)
    dF = np.empty(tc.size)
    for jj in np.unique(j):
        dF[j == jj] = np.polyval(np.polyder(piece.polynomial[:, jj]), tc[j == jj] - piece.knots[jj])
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


def test_a_family_sampled_at_once_is_each_trajectory_bit_for_bit():
    """sample_trajectories (a sweep batch's references) = each trajectory's own call, exactly."""
    from fmu_switch.cosim import sample_times
    from fmu_switch.trajectory import sample_trajectories
    base = load_scenario("paper-fig5", overrides={"rate": 20000.0})
    family = [base.with_overrides({"b_t": b_t, "k_t": k_t}) for b_t in (20.0, 171.0, 900.0)
              for k_t in (1e4, 5e4, 3e5)]
    trajs = [trajectory_for(s) for s in family]
    # the free motion before contact does not depend on the wall: one shared piece
    assert all(tr.pieces[0] is trajs[0].pieces[0] for tr in trajs)
    assert len({(tr.ke_hat, tr.be_hat) for tr in trajs}) == len(trajs)
    t = sample_times(base)[2]
    stacked = sample_trajectories(trajs, t)
    for j, tr in enumerate(trajs):
        for got, own in zip(stacked, tr(t)):
            np.testing.assert_array_equal(got[:, j], own)
    # and (4) holds on each column: F_d = ke x_d + be dx_d inside the window; the soft,
    # damped corner (be/ke = 0.09 s, as long as the force ramps) loses 5e-10 of the peak
    # to cancellation in the particular solution, the stiff ones 1e-14
    w = trajs[0].in_contact_window(t)
    for j, tr in enumerate(trajs):
        x, dx, _, F = (a[:, j] for a in stacked)
        tol = 1e-9 if tr.be_hat / tr.ke_hat > 0.01 else 1e-12
        assert np.abs(tr.ke_hat * x[w] + tr.be_hat * dx[w] - F[w]).max() <= tol * np.abs(F[w]).max()
    # profiles of other shapes in one call: sampled one layout at a time, still exact
    rigid = trajectory_for(load_scenario("paper-fig2"))
    mixed = sample_trajectories([rigid, trajs[4]], t)
    for j, tr in enumerate((rigid, trajs[4])):
        for got, own in zip(mixed, tr(t)):
            np.testing.assert_array_equal(got[:, j], own)


def test_hermite_closed_forms_match_scipy():
    """The quintic and cubic Hermite coefficients (closed forms) against scipy's BPoly.from_derivatives."""
    from scipy.interpolate import BPoly
    from fmu_switch.trajectory import _derivatives, _hermite, _horner
    t = np.array([0.0, 0.1, 0.25, 0.4])
    for ys in ([[-0.01, 0, 0], [0, 0.02, 0.3], [0.004, -0.1, 1.0], [-0.01, 0.0, 0.0]],
               [[0.2, 30.0], [7.0, 0.0], [7.0, -5.0], [0.5, 0.0]]):
        ref = BPoly.from_derivatives(t, ys)
        coefficients = _derivatives(_hermite(t, [tuple(y) for y in ys]), len(ys[0]) - 1)
        s = np.linspace(0.0, 0.4, 4001)
        j = np.clip(np.searchsorted(t, s, side="right") - 1, 0, len(t) - 2)
        for order, c in enumerate(coefficients):
            got = np.array([_horner(c[:, jj], si - t[jj]) for si, jj in zip(s, j)])
            want = ref.derivative(order)(s) if order else ref(s)
            assert np.abs(got - want).max() <= 1e-12 * np.abs(want).max()
    # a batch of first-knot values: each column its own construction, bit for bit
    v = np.array([0.01, 0.02, 0.05])
    batch = _hermite(t[:2], [(0.0, v, 0.3 * v), (0.001, 0.0, 0.0)])
    for r, vr in enumerate(v):
        np.testing.assert_array_equal(batch[..., r], _hermite(t[:2], [(0.0, float(vr), float(0.3 * vr)),
                                                                       (0.001, 0.0, 0.0)]))


def test_family_of_mismatched_estimates_is_refused_by_name():
    from fmu_switch import ParameterError
    from fmu_switch.trajectory import build_family
    profile = load_scenario("paper-fig2").profile
    with pytest.raises(ParameterError, match=r"`be_hats` = '1 values'.*as many as ke_hats \(2\)"):
        build_family(profile, [1e6, 2e6], [10.0])
    assert len(build_family(profile, [1e6, 2e6], [10.0, 20.0])) == 2
