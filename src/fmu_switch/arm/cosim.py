"""Co-simulation of the planar arm under the operational-space switched law.

The planar arm's law adapter (:func:`planar_law`) and plant choice on the one
arm loop (:func:`fmu_switch.arm.loop.run_arm_loop`, shared with the 7-joint
arm): its sampling, divergence rule, fault report and result are written there.
"""

from __future__ import annotations

import pandas as pd

from ..errors import FmuError
from ..interface import SIGNAL_UNITS
from .controller import ArmController
from .loop import ONE_DOF_COLUMNS, ArmLaw, ArmStep, run_arm_loop
from .plant import PlanarArmFMU, ReferenceArm
from .scenario import ArmScenario, load_arm_scenario

__all__ = ["simulate_arm", "run_arm", "planar_law", "controller_for", "ARM_COLUMNS", "ARM_UNITS", "PLANTS"]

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
#: the law as a result's ``attrs["controller"]`` names it
LAW_NAME = "operational space: paper (3a)/(3b) along the normal, tangent tracking (planar arm)"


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


def planar_law(scenario: ArmScenario, controller: ArmController | None = None) -> ArmLaw:
    """The planar arm's operational-space law as the arm loop calls it (:class:`~fmu_switch.arm.loop.ArmLaw`).

    The normal tracks (3a)/(3b); the tangent tracks ``x_tan0 + v_tan_d (t - t0)``.

    Parameters
    ----------
    scenario : ArmScenario
    controller : ArmController, optional
        Default :func:`controller_for`.

    Returns
    -------
    ArmLaw
    """
    ctrl = controller if controller is not None else controller_for(scenario)
    x_tan0, v_tan_d, t0 = scenario.x_tan0, scenario.v_tan_d, scenario.t0

    def command(t_k, y, x_d, dx_d, ddx_d, F_d) -> ArmStep:
        q, dq = (y["q1"], y["q2"]), (y["dq1"], y["dq2"])
        xt_d = x_tan0 + v_tan_d * (t_k - t0)
        c = ctrl.command(q, dq, y["x_n"], y["v_n"], y["F_e"], y["x_tan"], y["v_tan"], x_d, dx_d, ddx_d, F_d,
                         xt_d, v_tan_d)
        return ArmStep(c.F_n, c.contact, c.tau, (y["x_tan"], y["v_tan"], xt_d, c.F_t, q[0], q[1], dq[0], dq[1],
                                                 c.tau[0], c.tau[1], c.M_a, y["Lambda_n"]))
    return ArmLaw(ARM_COLUMNS[len(ONE_DOF_COLUMNS):], {c: ARM_UNITS[c] for c in ARM_COLUMNS[len(ONE_DOF_COLUMNS):]},
                  command, LAW_NAME)


def run_arm(scenario: ArmScenario, plant, controller: ArmController | None = None) -> pd.DataFrame:
    """Run one planar-arm scenario on a plant (:mod:`fmu_switch.arm.plant`): the arm loop with its law.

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
        :data:`ARM_COLUMNS`, ``attrs`` as a 1-DOF result's
        (:func:`fmu_switch.arm.loop.run_arm_loop`).
    """
    return run_arm_loop(scenario, plant, planar_law(scenario, controller))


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
