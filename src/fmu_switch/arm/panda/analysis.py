"""Theorem 1 for the 7-joint arm: the 1-DOF certificate with ``M = Lambda_n(q)``.

As for the planar arm (:mod:`fmu_switch.arm.planar.analysis`): along the normal the
closed loop of :class:`~fmu_switch.arm.panda.controller.PandaController`
is the paper's (1)-(3) with ``M = Lambda_n(q)``, so Theorem 1 is the 1-DOF
code, :func:`fmu_switch.stability.analyze`, on
:meth:`PandaScenario.one_dof(q) <fmu_switch.arm.panda.scenario.PandaScenario.one_dof>`.

A wrong inertia model ``M_hat = s M`` changes ``M_a = s Lambda_n`` in (3a),
which Theorem 1 does not see (``M_a`` only shapes the free motion's
feed-forward, not ``K1, B1, K2, B2``); what it changes is the certificate a
user computes from the model: Theorem 1 with ``M = M_a``
(:func:`gain_table`'s ``guas_model``).
"""

from __future__ import annotations

from typing import Iterable

import numpy as np
import pandas as pd

from ...errors import ParameterError
from ...metrics import bounce_label, contact_losses, plant_contact
from ...stability import analyze
from .cosim import simulate_panda
from .scenario import PandaScenario, load_panda_scenario

__all__ = ["certify_panda", "theorem1_along_path", "gain_table", "press_metrics", "configuration_grid"]


def certify_panda(scenario: PandaScenario | str, q=None):
    """Theorem 1 with ``M = Lambda_n(q)`` (default: at the contact configuration).

    Parameters
    ----------
    scenario : PandaScenario or str
    q : array_like, optional
        Joint angles [rad] (7).

    Returns
    -------
    fmu_switch.stability.analysis.StabilityResult
    """
    s = load_panda_scenario(scenario)
    return analyze(s.one_dof(q), check=False)


def theorem1_along_path(scenario: PandaScenario | str, run: pd.DataFrame, every: int = 100) -> pd.DataFrame:
    """Theorem 1 at the configurations a run passes through.

    Parameters
    ----------
    scenario : PandaScenario or str
    run : pandas.DataFrame
        A :func:`~fmu_switch.arm.panda.cosim.simulate_panda` result.
    every : int
        Every ``every``-th sample (>= 1).

    Returns
    -------
    pandas.DataFrame
        ``time, Lambda_n, guas, Lambda``.
    """
    s = load_panda_scenario(scenario)
    if int(every) < 1:
        raise ParameterError("every", every, "an integer >= 1")
    rows = []
    for _, r in run.iloc[:: int(every)].iterrows():
        q = np.array([r[f"q{i}"] for i in range(1, 8)])
        res = analyze(s.one_dof(q), check=False)
        rows.append(dict(time=r["time"], Lambda_n=s.lambda_n(q), guas=res.guas, Lambda=res.Lambda))
    return pd.DataFrame(rows)


def press_metrics(run: pd.DataFrame) -> dict:
    """Peak force, contact losses in the intended window, settle time, bounce label of one run.

    ``settle`` [s] is the time from the first impact until ``|F_e - F_d|``
    stays within 10 % of the largest ``F_d`` up to ``2 TRANSIENT`` (40 ms)
    before the window's end, where the paper's profile starts its release;
    ``nan`` when it does not settle by then.

    Parameters
    ----------
    run : pandas.DataFrame
        A 7-DOF (or 1-DOF) result with ``attrs["contact_windows"]``.

    Returns
    -------
    dict
        ``peak_F, losses, t_impact, settle, bouncing, bounces``.
    """
    from ...metrics import TRANSIENT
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


def gain_table(scenario: PandaScenario | str = "panda-press", *, b_f: Iterable[float] = (20.0, 36000.0),
               mass_scale: Iterable[float] = (0.8,), simulate: bool = True, one_dof: bool = True,
               plant: str = "fmu", t_end: float | None = None) -> pd.DataFrame:
    """Theorem 1 with ``M = Lambda_n`` against simulated bouncing, over ``b_f`` and ``mass_scale``.

    Parameters
    ----------
    scenario : PandaScenario or str
    b_f : iterable of float
        Damping in contact [N s/m].
    mass_scale : iterable of float
        The controller's inertia model relative to the arm's.
    simulate : bool
        Run the arm (:func:`~fmu_switch.arm.panda.cosim.simulate_panda`).
    one_dof : bool
        Run the 1-DOF model with ``M = Lambda_n`` (:func:`fmu_switch.cosim.simulate`).
    plant : {"fmu", "reference"}
    t_end : float, optional
        Shorter runs (must cover the contact window).

    Returns
    -------
    pandas.DataFrame
        ``b_f, mass_scale, Lambda_n, M_a, guas, Lambda`` (Theorem 1 with
        ``M = Lambda_n``), ``guas_model`` (with ``M = M_a``: what the wrong
        model certifies); with ``simulate``: :func:`press_metrics` of the
        arm's run; with ``one_dof``: ``bouncing_1dof``, ``peak_F_1dof``.
    """
    s0 = load_panda_scenario(scenario)
    rows = []
    for bf in b_f:
        for ms in mass_scale:
            s = s0.with_overrides(b_f=bf, mass_scale=ms)
            one = s.one_dof()
            res = analyze(one, check=False)
            model = analyze(_with_M(one, one.controller.M_a), check=False)
            row = dict(b_f=bf, mass_scale=ms, Lambda_n=one.manipulator.M, M_a=one.controller.M_a,
                       guas=res.guas, Lambda=res.Lambda, guas_model=model.guas, Lambda_model=model.Lambda)
            if simulate:
                run = simulate_panda(s, plant=plant, t_end=t_end)
                row.update(press_metrics(run), status=run.attrs["status"])
            if one_dof:
                from ...cosim import simulate as simulate_1dof
                r1 = simulate_1dof(one, t_end=t_end)
                row.update(bouncing_1dof=bounce_label(r1)["bouncing"], peak_F_1dof=float(r1["F_e"].max()))
            rows.append(row)
    return pd.DataFrame(rows)


def _with_M(one, M):
    from dataclasses import replace
    return replace(one, manipulator=replace(one.manipulator, M=M))


def configuration_grid(scenario: PandaScenario | str = "panda-press", *, points, b_f=(20.0, 1000.0, 36000.0),
                       t_end: float | None = 0.26, one_dof: bool = True) -> pd.DataFrame:
    """Theorem 1 with ``M = Lambda_n`` against simulated bouncing over contact points and ``b_f``.

    Parameters
    ----------
    scenario : PandaScenario or str
    points : iterable of 3-sequences
        Contact points on the table [m] (the tool meets the surface there).
    b_f : iterable of float
        Damping in contact [N s/m].
    t_end : float, optional
        Run length (must cover the contact window).
    one_dof : bool
        Also run the 1-DOF model with ``M = Lambda_n`` at each point.

    Returns
    -------
    pandas.DataFrame
        ``p_x, p_y, p_z, Lambda_n, b_f, b_f_certified`` (the smallest
        certified ``b_f`` at that ``Lambda_n``), ``guas, Lambda``,
        :func:`press_metrics` of the arm's run, ``bouncing_1dof``.
    """
    from ...cosim import simulate as simulate_1dof
    from ..planar.figures import certified_b_f
    s0 = load_panda_scenario(scenario)
    rows = []
    for p in points:
        sp = s0.with_overrides(point=tuple(float(a) for a in p), **({"t_end": t_end} if t_end else {}))
        lam = sp.lambda_n()
        one0 = sp.one_dof()
        bound = certified_b_f(lam, one0.controller, one0.environment, b=one0.manipulator.b)
        for bf in b_f:
            s = sp.with_overrides(b_f=bf)
            one = s.one_dof()
            res = analyze(one, check=False)
            run = simulate_panda(s)
            row = dict(p_x=p[0], p_y=p[1], p_z=p[2], Lambda_n=lam, b_f=bf, b_f_certified=bound,
                       guas=res.guas, Lambda=res.Lambda, **press_metrics(run), status=run.attrs["status"])
            if one_dof:
                row["bouncing_1dof"] = bounce_label(simulate_1dof(one))["bouncing"]
            rows.append(row)
    return pd.DataFrame(rows)
