"""Theorem 1 for every arm: the 1-DOF certificate with ``M = Lambda_n(q)``, along a path, counted against runs.

Along the normal the closed loop of an arm's operational-space controller
(:mod:`fmu_switch.arm.controller`) is the paper's (1)-(3) with
``M = Lambda_n(q) = 1 / (J_n M(q)^-1 J_n^T)`` (the mass an impact meets),
``b`` the joint friction seen along the normal and ``M_a = mass_scale *
Lambda_n``. So Theorem 1 is evaluated by the 1-DOF code,
:func:`fmu_switch.stability.analyze`, on the scenario's
:meth:`~fmu_switch.arm.scenario.ArmScenario.one_dof` at ``q``, whatever the
arm. What it leaves out, and the simulation keeps: ``Lambda_n`` changes along
the path, the other directions' loops couple into the normal, and the torques
(not the forces) are held over a sample.

The grids over contact points are each arm's
(:mod:`fmu_switch.arm.planar.analysis`, :mod:`fmu_switch.arm.panda.analysis`);
what they count is here: :func:`confusion_table`, :func:`press_metrics`,
:func:`certified_b_f`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..errors import AnalysisError, ParameterError
from ..metrics import bounce_label, contact_losses, plant_contact
from ..params import Controller, Environment, Manipulator, Scenario
from ..stability import analyze, design
from .scenario import load_arm_scenario

__all__ = ["certify_arm", "theorem1_along_path", "confusion_table", "press_metrics", "certified_b_f"]


def certify_arm(scenario, q=None):
    """Theorem 1 with ``M = Lambda_n(q)`` (default: where the profile meets the plane).

    Parameters
    ----------
    scenario : ArmScenario or str
        Any arm's scenario, or its name or file.
    q : array_like, optional
        Configuration [rad].

    Returns
    -------
    fmu_switch.stability.analysis.StabilityResult
        The 1-DOF result (``guas``, ``Lambda``, ``condition``, ``K1`` ... ``B2``).
    """
    s = load_arm_scenario(scenario)
    return analyze(s.one_dof(q), check=False)


def theorem1_along_path(scenario, run: pd.DataFrame | None = None, every: int = 100) -> pd.DataFrame:
    """Theorem 1 at the configurations a run passes through.

    Parameters
    ----------
    scenario : ArmScenario or str
    run : pandas.DataFrame, optional
        An arm result (its ``q1`` .. ``qn`` columns); default: simulate one
        (:func:`fmu_switch.simulate`).
    every : int
        Evaluate at every ``every``-th sample (> 0).

    Returns
    -------
    pandas.DataFrame
        ``time, q1 .. qn``, the normal's terms at ``q``
        (:meth:`~fmu_switch.arm.scenario.ArmScenario.normal_terms`: ``Lambda_n``,
        and ``coupling`` for the planar arm), ``guas, Lambda, condition``.
    """
    s = load_arm_scenario(scenario)
    if int(every) < 1:
        raise ParameterError("every", every, "an integer >= 1")
    if run is None:
        from .kinds import arm_kind
        run = arm_kind(s).simulate(s)
    joints = [f"q{i}" for i in range(1, s.JOINTS + 1)]
    rows = []
    for _, r in run.iloc[:: int(every)].iterrows():
        q = np.array([r[j] for j in joints])
        res = analyze(s.one_dof(q), check=False)
        rows.append(dict(time=r["time"], **dict(zip(joints, q)), **s.normal_terms(q), guas=res.guas,
                         Lambda=res.Lambda, condition=res.condition))
    return pd.DataFrame(rows)


def confusion_table(grid: pd.DataFrame) -> pd.DataFrame:
    """Certified-or-not against bouncing-or-not, counted over a grid.

    Parameters
    ----------
    grid : pandas.DataFrame
        A grid with ``guas`` and ``bouncing`` columns (an arm's ``configuration_grid``
        with its runs).

    Returns
    -------
    pandas.DataFrame
        Rows ``certified`` / ``not certified``, columns ``bouncing`` / ``no bouncing``
        / ``undecided`` (no settled window, or a run that did not complete).
    """
    if "bouncing" not in grid:
        raise AnalysisError("the grid has no simulated runs (configuration_grid(simulate=True))")
    out = pd.DataFrame(0, index=["certified", "not certified"],
                       columns=["bouncing", "no bouncing", "undecided"])
    for _, r in grid.iterrows():
        row = "certified" if r["guas"] else "not certified"
        b = r["bouncing"]
        col = "undecided" if b is None or (isinstance(b, float) and np.isnan(b)) else (
            "bouncing" if b else "no bouncing")
        out.loc[row, col] += 1
    return out


def press_metrics(run: pd.DataFrame) -> dict:
    """Peak force, contact losses in the intended window, settle time, bounce label of one run.

    ``settle`` [s] is the time from the first impact until ``|F_e - F_d|``
    stays within 10 % of the largest ``F_d`` up to ``2 TRANSIENT`` (40 ms)
    before the window's end, where the paper's profile starts its release;
    ``nan`` when it does not settle by then.

    Parameters
    ----------
    run : pandas.DataFrame
        An arm's (or a 1-DOF) result with ``attrs["contact_windows"]``.

    Returns
    -------
    dict
        ``peak_F, losses, t_impact, settle, bouncing, bounces``.
    """
    from ..metrics import TRANSIENT
    t = run["time"].to_numpy()
    c = plant_contact(run)
    a, b = run.attrs["contact_windows"][0]
    lab = bounce_label(run)
    F, Fd = run["F_e"].to_numpy(), run["F_d"].to_numpy()
    t_imp = float(t[np.argmax(c)]) if c.any() else float("nan")
    end = b - 2 * TRANSIENT
    inside = (t >= a) & (t < end)
    bad = np.flatnonzero(inside & (np.abs(F - Fd) > 0.1 * np.max(Fd[inside], initial=0.0)))
    settle = 0.0 if bad.size == 0 else float(t[bad[-1] + 1] - t_imp)
    if bad.size and t[bad[-1]] >= end - 1.5 * (t[1] - t[0]):
        settle = float("nan")
    return dict(peak_F=float(np.nanmax(F)), losses=int(np.size(contact_losses(t, c, a, b))),
                t_impact=t_imp, settle=settle, bouncing=lab["bouncing"], bounces=lab["bounces"])


def certified_b_f(M: float, controller: Controller, environment: Environment, b: float = 0.0,
                  lo: float = 1.0, hi: float = 1e6) -> float:
    """The smallest ``b_f`` for which Theorem 1 certifies a 1-DOF plant of mass ``M``: :func:`fmu_switch.stability.design`.

    The design's bound (``Λ = 1`` located on Theorem 1's closed forms, or the
    edge where an eigenvector becomes visible), for a plant whose controller
    estimates its mass exactly (``M_a = M``): along an arm's path, ``M = Λ_n``.

    Parameters
    ----------
    M : float
        Mass [kg] (and ``M_a``).
    controller : fmu_switch.params.Controller
        The other gains.
    environment : fmu_switch.params.Environment
    b : float
        Friction [N s/m].
    lo, hi : float
        The range of ``b_f`` searched [N s/m].

    Returns
    -------
    float
        ``nan`` when no ``b_f`` in ``[lo, hi]`` is certified, or the certified
        ones lie below a bound (not the shape of this family: more damping in
        contact only helps); ``lo`` when all of them are.
    """
    c = controller
    s = Scenario(manipulator=Manipulator(M=M, b=b), environment=environment,
                 controller=Controller(M_a=M, k_p=c.k_p, k_d=c.k_d, k_f=c.k_f, b_f=c.b_f, ke_hat=c.ke_hat,
                                       be_hat=c.be_hat))
    try:
        r = design(s, "b_f", lo=lo, hi=hi)
    except AnalysisError:          # nothing in [lo, hi] is certified
        return float("nan")
    return float(r.value) if r.side == "above" else float("nan")
