"""Fixed-rate co-simulation of the planar arm under the operational-space switched law.

The same sampling as :mod:`fmu_switch.cosim`: row ``k`` at ``t_k = t0 + k h``
(integer counter), measurements at ``t_k``, torques held over
``[t_k, t_k + h)``. The normal's references are the 1-DOF trajectory of the
scenario's profile ((4)/(5), :func:`fmu_switch.trajectory.trajectory_for`).

The result has the 1-DOF columns with the normal in the place of the 1-DOF
coordinate (``x = x_n``, ``v = v_n``, ``F_c = F_n``), so
:func:`fmu_switch.metrics.bounce_label` and :func:`~fmu_switch.metrics.run_metrics`
read it unchanged, plus the arm's columns.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..cosim import step_count
from ..errors import FmuError
from ..interface import MODES, SIGNAL_UNITS
from ..status import RunStatus
from ..trajectory import trajectory_for
from .controller import ArmController
from .plant import PlanarArmFMU, ReferenceArm
from .scenario import ArmScenario, load_arm_scenario

__all__ = ["simulate_arm", "run_arm", "controller_for", "ARM_COLUMNS", "ARM_UNITS", "PLANTS"]

#: result columns, in order
ARM_COLUMNS = ("time", "x", "v", "F_e", "F_c", "x_d", "dx_d", "ddx_d", "F_d", "mode",
               "x_tan", "v_tan", "x_tan_d", "F_t", "q1", "q2", "dq1", "dq2", "tau1", "tau2",
               "M_a", "Lambda_n")
#: units of :data:`ARM_COLUMNS` (the normal's columns are the 1-DOF ones)
ARM_UNITS = {**{c: SIGNAL_UNITS.get(c, "") for c in ARM_COLUMNS[:10]}, "mode": "",
             "x_tan": "m", "v_tan": "m/s", "x_tan_d": "m", "F_t": "N", "q1": "rad", "q2": "rad",
             "dq1": "rad/s", "dq2": "rad/s", "tau1": "N m", "tau2": "N m", "M_a": "kg", "Lambda_n": "kg"}
#: plant choices of :func:`simulate_arm`
PLANTS = ("fmu", "fmu3", "reference")
#: |x_n| beyond this [m] ends a run as diverged (as the 1-DOF master's bound)
DIVERGED = 1e3


def controller_for(scenario: ArmScenario, **kw) -> ArmController:
    """The scenario's :class:`ArmController` (its model: the arm with ``mass_scale``).

    Parameters
    ----------
    scenario : ArmScenario
    **kw
        ``decouple``, ``compensate``: passed to :class:`ArmController`.

    Returns
    -------
    ArmController
    """
    return ArmController(scenario.arm, scenario.wall, scenario.controller, scenario.k_p_t,
                         scenario.k_d_t, scenario.mass_scale, **kw)


def run_arm(scenario: ArmScenario, plant, controller: ArmController | None = None) -> pd.DataFrame:
    """Run one arm scenario on a started-or-not plant (:mod:`fmu_switch.arm.plant`).

    Parameters
    ----------
    scenario : ArmScenario
    plant : PlanarArmFMU or ReferenceArm
        Started here at ``scenario.t0`` and closed at the end.
    controller : ArmController, optional
        Default :func:`controller_for`.

    Returns
    -------
    pandas.DataFrame
        :data:`ARM_COLUMNS` (``mode`` categorical, as a 1-DOF result);
        ``attrs``: ``scenario``, ``parameters``, ``units``, ``contact_windows``,
        ``status`` (a :class:`~fmu_switch.status.RunStatus`: ``"ok"``,
        ``"diverged"``, ``"fmu-error"`` for an FMU's error, ``"error"`` for a
        failed reference integration), ``error``, ``rate``, ``h``, the plant's
        ``model_name``, ``fmi_version``, ``interface``.
    """
    ctrl = controller if controller is not None else controller_for(scenario)
    traj = trajectory_for(scenario.one_dof())
    h = 1.0 / scenario.rate
    n = step_count(scenario.t0, scenario.t_end, scenario.rate)
    t = scenario.t0 + np.arange(n + 1) * h
    x_d, dx_d, ddx_d, F_d = traj(t)
    xt_d = scenario.x_tan0 + scenario.v_tan_d * (t - scenario.t0)
    rows = np.full((n + 1, len(ARM_COLUMNS)), np.nan)
    status, error = RunStatus.OK, None
    plant.start(scenario.t0)
    last = -1
    try:
        for k in range(n + 1):
            y = plant.outputs()
            q, dq = (y["q1"], y["q2"]), (y["dq1"], y["dq2"])
            x_n, v_n = y["x_n"], y["v_n"]
            if not (math.isfinite(x_n) and math.isfinite(v_n)) or abs(x_n) > DIVERGED:
                status, error = RunStatus.DIVERGED, f"|x_n| = {abs(x_n):.6g} m at t = {t[k]:.9g} s"
                break
            c = ctrl.command(q, dq, x_n, v_n, y["F_e"], y["x_tan"], y["v_tan"], x_d[k], dx_d[k],
                             ddx_d[k], F_d[k], xt_d[k], scenario.v_tan_d)
            rows[k] = (t[k], x_n, v_n, y["F_e"], c.F_n, x_d[k], dx_d[k], ddx_d[k], F_d[k],
                       1.0 if c.contact else 0.0, y["x_tan"], y["v_tan"], xt_d[k], c.F_t,
                       q[0], q[1], dq[0], dq[1], c.tau[0], c.tau[1], c.M_a, y["Lambda_n"])
            last = k
            if k < n:
                plant.step(c.tau, h)
    except Exception as exc:       # an FMU error or a failed reference integration ends the run
        status = RunStatus.FMU_ERROR if isinstance(exc, FmuError) else RunStatus.ERROR
        error = f"{type(exc).__name__}: {exc}"
    finally:
        plant.close()
    df = pd.DataFrame(rows[: last + 1], columns=list(ARM_COLUMNS))
    df["mode"] = pd.Categorical.from_codes((df["mode"].to_numpy() > 0.5).astype(np.int8), categories=list(MODES))
    is_fmu = isinstance(plant, PlanarArmFMU)
    df.attrs.update(scenario=scenario.name, parameters=scenario.parameters(),
                    units={c: ARM_UNITS[c] for c in ARM_COLUMNS},
                    contact_windows=[list(w) for w in traj.contact_windows], status=status, error=error,
                    rate=scenario.rate, h=h, model_name="PlanarArm" if is_fmu else "ReferenceArm (scipy)",
                    fmi_version=(2 if plant._v2 else 3) if is_fmu else None, interface="cs",
                    fmu=str(plant.path) if is_fmu else None)
    return df


def simulate_arm(scenario: str | ArmScenario = "planar-press", *, plant: str = "fmu",
                 overrides=None, rate: float | None = None, t_end: float | None = None,
                 tol: float = 1e-10, controller: ArmController | None = None,
                 fmu=None) -> pd.DataFrame:
    """Co-simulate an arm scenario: the reference FMU (or scipy) under :class:`ArmController`.

    Parameters
    ----------
    scenario : str or ArmScenario
        ``"planar-press"``, a path to an arm TOML file, or a scenario.
    plant : {"fmu", "fmu3", "reference"}
        The PlanarArm FMU (FMI 2 or 3 Co-Simulation) or the scipy integration
        in joint coordinates (:class:`~fmu_switch.arm.plant.ReferenceArm`).
    overrides : mapping, optional
        Flat parameter overrides (:data:`~fmu_switch.arm.scenario.ARM_PARAMETERS`).
    rate, t_end : float, optional
        Override the scenario's.
    tol : float
        Relative tolerance of the plant's integrator.
    controller : ArmController, optional
    fmu : path-like, optional
        Another FMU with PlanarArm's variables.

    Returns
    -------
    pandas.DataFrame
        As :func:`run_arm`.

    Examples
    --------
    >>> df = simulate_arm("planar-press", t_end=0.02)          # doctest: +SKIP
    """
    ov = dict(overrides or {})
    if rate is not None:
        ov["rate"] = rate
    if t_end is not None:
        ov["t_end"] = t_end
    s = load_arm_scenario(scenario, overrides=ov or None)
    q0, dq0 = s.initial_joints()
    if plant in ("fmu", "fmu3"):
        p = PlanarArmFMU(s.arm, s.wall, q0, dq0, path=fmu, tol=tol,
                         fmi_version=3 if plant == "fmu3" else 2)
    elif plant == "reference":
        p = ReferenceArm(s.arm, s.wall, q0, dq0, rtol=tol)
    else:
        raise FmuError(f"plant = {plant!r} is not allowed; expected one of {', '.join(PLANTS)}")
    return run_arm(s, p, controller)
