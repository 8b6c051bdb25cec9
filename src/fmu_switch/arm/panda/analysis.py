"""The Panda's Theorem 1 tables: over ``b_f`` and the inertia model, and over contact points.

Theorem 1 with ``M = Lambda_n`` is :func:`fmu_switch.arm.analysis.certify_arm`
(every arm's). A wrong inertia model ``M_hat = s M`` changes ``M_a = s Lambda_n``
in (3a), which Theorem 1 does not see (``M_a`` only shapes the free motion's
feed-forward, not ``K1, B1, K2, B2``); what it changes is the certificate a
user computes from the model: Theorem 1 with ``M = M_a``
(:func:`gain_table`'s ``guas_model``).
"""

from __future__ import annotations

from typing import Iterable

import pandas as pd

from ...metrics import bounce_label
from ...stability import analyze
from .cosim import simulate_panda
from ..analysis import certified_b_f, press_metrics
from ..scenario import load_arm_scenario
from .scenario import PandaScenario

__all__ = ["gain_table", "configuration_grid"]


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
    s0 = load_arm_scenario(scenario)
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
    s0 = load_arm_scenario(scenario)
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
