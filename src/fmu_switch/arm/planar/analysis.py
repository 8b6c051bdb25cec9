"""The planar arm's Theorem 1 grids: over contact points and gains, and a wrong ``M_a`` side by side.

Theorem 1 with ``M = Lambda_n`` is :func:`fmu_switch.arm.analysis.certify_arm`
(every arm's); here it is evaluated over the planar arm's contact points
(wall planes and tangential positions) and set against its simulated runs,
counted by :func:`fmu_switch.arm.analysis.confusion_table`.
"""

from __future__ import annotations

from typing import Iterable, Sequence

import numpy as np
import pandas as pd

from ...errors import AnalysisError
from ...metrics import bounce_label
from ...stability import analyze
from .cosim import planar_controller, simulate_planar
from ..scenario import load_arm_scenario
from .scenario import PlanarScenario

__all__ = ["configuration_grid", "mass_estimate_effect"]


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
