"""Theorem 1 for the arm: the 1-DOF certificate with ``M = Lambda_n(q)``, along a path and over configurations.

Along the normal the closed loop of :class:`~fmu_switch.arm.planar.controller.PlanarController`
is the paper's (1)-(3) with ``M = Lambda_n(q) = 1 / (J_n M(q)^-1 J_n^T)``
(the mass an impact meets: over its microseconds the tangential force does
not change), ``b`` the joint friction seen along the normal and
``M_a = mass_scale * Lambda_n``. So Theorem 1 is evaluated by the 1-DOF
code, :func:`fmu_switch.stability.analyze`, on
:meth:`PlanarScenario.one_dof(q) <fmu_switch.arm.planar.scenario.PlanarScenario.one_dof>`.
What it leaves out, and the simulation keeps: ``Lambda_n`` changes along the
path, the tangential loop couples into the normal (``coupling`` != 0),
and the torques (not the forces) are held over a sample.
"""

from __future__ import annotations

from typing import Iterable, Sequence

import numpy as np
import pandas as pd

from ...errors import AnalysisError, ParameterError
from ...metrics import bounce_label
from ...stability import analyze
from .cosim import planar_controller, simulate_planar
from .model import ArmState
from .scenario import PlanarScenario, load_arm_scenario

__all__ = ["certify_arm", "theorem1_along_path", "configuration_grid", "confusion_table",
           "mass_estimate_effect"]


def certify_arm(scenario: PlanarScenario | str, q=None):
    """Theorem 1 with ``M = Lambda_n(q)`` (default: where the profile meets the wall).

    Parameters
    ----------
    scenario : PlanarScenario or str
    q : array_like, optional
        Configuration [rad].

    Returns
    -------
    fmu_switch.stability.analysis.StabilityResult
        The 1-DOF result (``guas``, ``Lambda``, ``condition``, ``K1`` ... ``B2``).
    """
    s = load_arm_scenario(scenario)
    return analyze(s.one_dof(q), check=False)


def theorem1_along_path(scenario: PlanarScenario | str, run: pd.DataFrame | None = None,
                        every: int = 100) -> pd.DataFrame:
    """Theorem 1 at the configurations a run passes through.

    Parameters
    ----------
    scenario : PlanarScenario or str
    run : pandas.DataFrame, optional
        An arm result (:func:`~fmu_switch.arm.planar.cosim.simulate_planar`); default: simulate one.
    every : int
        Evaluate at every ``every``-th sample (> 0).

    Returns
    -------
    pandas.DataFrame
        ``time, q1, q2, Lambda_n, coupling, guas, Lambda, condition``.
    """
    s = load_arm_scenario(scenario)
    if int(every) < 1:
        raise ParameterError("every", every, "an integer >= 1")
    df = run if run is not None else simulate_planar(s)
    rows = []
    for _, r in df.iloc[:: int(every)].iterrows():
        q = (r["q1"], r["q2"])
        st = ArmState.at(s.arm, s.wall, q)
        res = analyze(s.one_dof(q), check=False)
        rows.append(dict(time=r["time"], q1=q[0], q2=q[1], Lambda_n=st.Lambda_n,
                         coupling=st.coupling, guas=res.guas, Lambda=res.Lambda,
                         condition=res.condition))
    return pd.DataFrame(rows)


def configuration_grid(scenario: PlanarScenario | str, *, x_tan: Sequence[float],
                       d_w: Sequence[float] | None = None,
                       gains: Iterable[dict] = ({},), simulate: bool = True,
                       t_end: float | None = None, plant: str = "fmu",
                       one_dof: bool = False, controller_options: dict | None = None) -> pd.DataFrame:
    """Theorem 1 with ``M = Lambda_n`` against simulated bouncing over contact points and gains.

    Each row is one contact point ``(d_w, x_tan)`` (wall plane and the
    tangential position held; the initial point is ``x0`` before it along
    the normal) and one set of parameter overrides.

    Parameters
    ----------
    scenario : PlanarScenario or str
    x_tan : sequence of float
        Tangential positions of the contact point [m].
    d_w : sequence of float, optional
        Wall planes [m]; default the scenario's.
    gains : iterable of dict
        Overrides per gain set (``{"b_f": 9000}``, ``{"mass_scale": 1.0}``).
    simulate : bool
        Also run each case and read :func:`fmu_switch.metrics.bounce_label`.
    t_end : float, optional
        Shorter runs (must still cover the first contact window).
    plant : str
        As for :func:`~fmu_switch.arm.planar.cosim.simulate_planar`.
    controller_options : dict, optional
        Keyword arguments of :class:`~fmu_switch.arm.planar.controller.PlanarController`
        (``{"decouple": False}``) for the simulated runs.
    one_dof : bool
        Also run the 1-DOF model of each case (:func:`fmu_switch.cosim.simulate`
        on :meth:`~fmu_switch.arm.planar.scenario.PlanarScenario.one_dof`): ``bouncing_1dof``.

    Returns
    -------
    pandas.DataFrame
        ``d_w, x_tan, q1, q2, Lambda_n, coupling`` and the overrides, ``K1, B1,
        K2, B2, guas, Lambda, condition``; with ``simulate``: ``bouncing,
        bounces, status``; with ``one_dof``: ``bouncing_1dof``.
    """
    s0 = load_arm_scenario(scenario)
    rows = []
    for dw in (d_w if d_w is not None else [s0.wall.d_w]):
        for xt in x_tan:
            for ov in gains:
                s = s0.with_overrides({"d_w": dw, "x_tan0": xt, **ov})
                st = s.contact_state()
                try:
                    res = analyze(s.one_dof(), check=False)
                except AnalysisError as exc:
                    raise AnalysisError(f"d_w = {dw}, x_tan = {xt}, {ov}: {exc}") from None
                row = dict(d_w=dw, x_tan=xt, q1=st.q[0], q2=st.q[1], Lambda_n=st.Lambda_n,
                           coupling=st.coupling, **ov, K1=res.K1, B1=res.B1, K2=res.K2,
                           B2=res.B2, guas=res.guas, Lambda=res.Lambda, condition=res.condition)
                if simulate:
                    ctrl = planar_controller(s, **controller_options) if controller_options else None
                    run = simulate_planar(s, t_end=t_end, plant=plant, controller=ctrl)
                    lab = bounce_label(run)
                    row.update(bouncing=lab["bouncing"], bounces=lab["bounces"],
                               status=run.attrs["status"])
                if one_dof:
                    from ...cosim import simulate as simulate_1dof
                    one = simulate_1dof(s.one_dof(), t_end=t_end)
                    row.update(bouncing_1dof=bounce_label(one)["bouncing"])
                rows.append(row)
    return pd.DataFrame(rows)


def confusion_table(grid: pd.DataFrame) -> pd.DataFrame:
    """Certified-or-not against bouncing-or-not, counted over a grid.

    Parameters
    ----------
    grid : pandas.DataFrame
        :func:`configuration_grid` with ``simulate=True``.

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




def mass_estimate_effect(scenario: PlanarScenario | str, scales: Sequence[float] = (0.6, 0.8, 1.0, 1.2),
                         t_end: float | None = None, plant: str = "fmu") -> pd.DataFrame:
    """A wrong ``M_a``: the same arm with the controller's model scaled, side by side.

    Theorem 1 does not see ``M_a`` (it enters only the perturbation ``w_1``,
    (8c)); the runs show what it does: the free-motion tracking error, so the
    impact velocity, the peak force and whether the arm bounces.

    Parameters
    ----------
    scenario : PlanarScenario or str
    scales : sequence of float
        ``mass_scale`` values (``M_a = scale * Lambda_n``), > 0.
    t_end : float, optional
        Shorter runs.
    plant : str
        As for :func:`~fmu_switch.arm.planar.cosim.simulate_planar`.

    Returns
    -------
    pandas.DataFrame
        ``mass_scale, guas, Lambda, t_impact, v_impact, F_peak, bouncing``
        (``t_impact``, ``v_impact``: the first sample in contact and the
        normal velocity at the sample before it; nan without contact).
    """
    s0 = load_arm_scenario(scenario)
    rows = []
    for sc in scales:
        s = s0.with_overrides(mass_scale=sc)
        res = analyze(s.one_dof(), check=False)
        run = simulate_planar(s, t_end=t_end, plant=plant)
        c = run["x"].to_numpy() > 0.0
        k = int(np.argmax(c)) if c.any() else -1
        rows.append(dict(mass_scale=sc, guas=res.guas, Lambda=res.Lambda,
                         t_impact=float(run["time"].iloc[k]) if k > 0 else float("nan"),
                         v_impact=float(run["v"].iloc[k - 1]) if k > 0 else float("nan"),
                         F_peak=float(run["F_e"].max()), bouncing=bounce_label(run)["bouncing"]))
    return pd.DataFrame(rows)
