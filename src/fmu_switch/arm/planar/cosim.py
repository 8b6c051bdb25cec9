"""Co-simulation of the planar arm under the operational-space switched law.

The planar arm's law adapter (:func:`planar_law`) and plant choice on the one
arm loop (:func:`fmu_switch.arm.loop.run_arm_loop`, shared with the 7-joint
arm): its sampling, divergence rule, fault report and result are written there.
"""

from __future__ import annotations

import functools

import pandas as pd

from ...errors import FmuError
from ...interface import SIGNAL_UNITS
from .controller import PlanarController
from ..loop import ONE_DOF_COLUMNS, ArmLaw, ArmStep, CompiledStretch, run_arm_batch, run_arm_loop
from .plant import OUTPUTS as PLANT_OUTPUTS
from .plant import PlanarArmFMU, ReferenceArm
from ..scenario import load_arm_scenario
from .plant import planar_arm_fmu
from .scenario import PlanarScenario

__all__ = ["simulate_planar", "simulate_planar_batch", "planar_law", "planar_controller", "PLANAR_COLUMNS", "PLANAR_UNITS", "PLANTS"]

#: result columns, in order
PLANAR_COLUMNS = ("time", "x", "v", "F_e", "F_c", "x_d", "dx_d", "ddx_d", "F_d", "mode",
               "x_tan", "v_tan", "x_tan_d", "F_t", "q1", "q2", "dq1", "dq2", "tau1", "tau2",
               "M_a", "Lambda_n")
#: units of :data:`PLANAR_COLUMNS` (the normal's columns are the 1-DOF ones)
PLANAR_UNITS = {**{c: SIGNAL_UNITS.get(c, "") for c in PLANAR_COLUMNS[:10]}, "mode": "",
             "x_tan": "m", "v_tan": "m/s", "x_tan_d": "m", "F_t": "N", "q1": "rad", "q2": "rad",
             "dq1": "rad/s", "dq2": "rad/s", "tau1": "N m", "tau2": "N m", "M_a": "kg", "Lambda_n": "kg"}
#: plant choices of :func:`simulate_planar`
PLANTS = ("fmu", "fmu3", "reference")
#: the law as a result's ``attrs["controller"]`` names it
LAW_NAME = "operational space: paper (3a)/(3b) along the normal, tangent tracking (planar arm)"


def planar_controller(scenario: PlanarScenario, **kw) -> PlanarController:
    """The scenario's :class:`PlanarController` (its model: the arm with ``mass_scale``).

    Parameters
    ----------
    scenario : PlanarScenario
    **kw
        ``decouple``, ``compensate``: passed to :class:`PlanarController`.

    Returns
    -------
    PlanarController
    """
    return PlanarController(scenario.arm, scenario.wall, scenario.controller, scenario.k_p_t,
                         scenario.k_d_t, scenario.mass_scale, **kw)


def planar_law(scenario: PlanarScenario, controller: PlanarController | None = None) -> ArmLaw:
    """The planar arm's operational-space law as the arm loop calls it (:class:`~fmu_switch.arm.loop.ArmLaw`).

    The normal tracks (3a)/(3b); the tangent tracks ``x_tan0 + v_tan_d (t - t0)``.
    With a :class:`PlanarController` the law and the exchange also run in C
    between checked rows (``native``: ``_native/planar_arm.c``), bit for bit.

    Parameters
    ----------
    scenario : PlanarScenario
        Its tangential reference, rate and start time.
    controller : PlanarController, optional
        Default :func:`planar_controller`.
    """
    ctrl = controller if controller is not None else planar_controller(scenario)
    x_tan0, v_tan_d, t0 = scenario.x_tan0, scenario.v_tan_d, scenario.t0

    def command(t_k, y, x_d, dx_d, ddx_d, F_d) -> ArmStep:
        q, dq = (y["q1"], y["q2"]), (y["dq1"], y["dq2"])
        xt_d = x_tan0 + v_tan_d * (t_k - t0)
        c = ctrl.command(q, dq, y["x_n"], y["v_n"], y["F_e"], y["x_tan"], y["v_tan"], x_d, dx_d, ddx_d, F_d,
                         xt_d, v_tan_d)
        return ArmStep(c.F_n, c.contact, c.tau, (y["x_tan"], y["v_tan"], xt_d, c.F_t, q[0], q[1], dq[0], dq[1],
                                                 c.tau[0], c.tau[1], c.M_a, y["Lambda_n"]))
    own = PLANAR_COLUMNS[len(ONE_DOF_COLUMNS):]
    return ArmLaw(own, {c: PLANAR_UNITS[c] for c in own}, command, LAW_NAME,
                  native=functools.partial(_compiled_stretch, scenario, ctrl))


def _compiled_stretch(scenario: PlanarScenario, ctrl: PlanarController, plant, n: int, t, refs, rows, bound: float):
    """The law and the exchange in C (``_native/planar_arm.c``) for a started PlanarArm FMU; None otherwise.

    Bit for bit :func:`planar_law`'s ``command`` (tests/test_arm_loop.py);
    ``None`` (the loop stays in Python) for another plant, a controller that
    is not :class:`PlanarController`, or without a C compiler.
    """
    from ...fastpath import load_planar_arm
    run = load_planar_arm()
    if run is None or not isinstance(plant, PlanarArmFMU) or plant.interface != "cs" \
            or type(ctrl) is not PlanarController or ctrl._switch.switch_on != "x":
        return None
    return PlanarStretch(run, scenario, ctrl, plant, n, t, refs, rows, bound)


class PlanarStretch(CompiledStretch):
    """One planar-arm run's compiled stretch (``fmu_switch_planar_run_many``): the law's 2 x 2
    algebra and the exchange in C, in lockstep with its family's (:class:`~fmu_switch.arm.loop.CompiledStretch`)."""

    def __init__(self, run, scenario, ctrl, plant, n, t, refs, rows, bound):
        from ...fastpath import PlanarLawParameters
        m, g, h = ctrl.model, ctrl.gains, 1.0 / scenario.rate       # h as the loop's sample_times
        (nx, ny), (tx, ty) = (float(v) for v in ctrl._n), (float(v) for v in ctrl._t)
        params = PlanarLawParameters(m.m1, m.m2, m.l1, m.l2, m.lc1, m.lc2, m.I1, m.I2, m.g, nx, ny, tx, ty,
                                     g.k_p, g.k_d, g.k_f, g.b_f, ctrl.k_p_t, ctrl.k_d_t, scenario.x_tan0,
                                     scenario.v_tan_d, scenario.t0, h, int(ctrl.compensate), int(ctrl.decouple))
        super().__init__(run, params, plant, n, t, refs, rows, bound, h, len(PLANT_OUTPUTS), 2, 5)

    def _fill(self, a: int, b: int) -> None:
        import numpy as np
        rows, y, L, U, col = self._rows, self.Y[a:b], self.L, self.U, _OUTPUT_COLUMN
        rows[a:b, 1], rows[a:b, 2], rows[a:b, 3] = y[:, col["x_n"]], y[:, col["v_n"]], y[:, col["F_e"]]
        rows[a:b, 4] = L[a:b, 0]
        rows[a:b, 9] = L[a:b, 3]
        rows[a:b, 10:] = np.column_stack([y[:, col["x_tan"]], y[:, col["v_tan"]], L[a:b, 4], L[a:b, 1],
                                          y[:, col["q1"]], y[:, col["q2"]], y[:, col["dq1"]], y[:, col["dq2"]],
                                          U[a:b, 0], U[a:b, 1], L[a:b, 2], y[:, col["Lambda_n"]]])


#: the column of each plant output in the stretch's rows
_OUTPUT_COLUMN = {name: i for i, name in enumerate(PLANT_OUTPUTS)}


def simulate_planar(scenario: str | PlanarScenario = "planar-press", *, plant: str = "fmu",
                 overrides=None, rate: float | None = None, t_end: float | None = None,
                 tol: float = 1e-10, controller: PlanarController | None = None,
                 fmu=None, pooled: bool = False, interface: str = "cs") -> pd.DataFrame:
    """Co-simulate an arm scenario: the reference FMU (or scipy) under :class:`PlanarController`.

    Parameters
    ----------
    scenario : str or PlanarScenario
        ``"planar-press"``, a path to an arm TOML file, or a scenario.
    plant : {"fmu", "fmu3", "reference"}
        The PlanarArm FMU (FMI 2 or 3 Co-Simulation) or the scipy integration
        in joint coordinates (:class:`~fmu_switch.arm.planar.plant.ReferenceArm`).
    overrides : mapping, optional
        Flat parameter overrides (:data:`~fmu_switch.arm.planar.scenario.PLANAR_PARAMETERS`).
    rate, t_end : float, optional
        Override the scenario's.
    tol : float
        Relative tolerance of the plant's integrator.
    controller : PlanarController, optional
    fmu : path-like, optional
        Another FMU with PlanarArm's variables.
    pooled : bool
        Take the FMU's instance from the process's pool and reset it for the
        next run (:meth:`PlanarArmFMU.borrowed`; a sweep's runs), instead of
        instantiating and freeing it; the rows are the same bit for bit.
    interface : {"cs", "me"}
        Drive the FMU through Co-Simulation, or through Model Exchange
        integrated by the master (CVode at ``tol``, events located), as a
        1-DOF plant's ``interface``; the law then runs from Python.

    Returns
    -------
    pandas.DataFrame
        :data:`PLANAR_COLUMNS`, ``attrs`` as a 1-DOF result's
        (:func:`fmu_switch.arm.loop.run_arm_loop`).

    Examples
    --------
    >>> df = simulate_planar("planar-press", t_end=0.02)          # doctest: +SKIP
    """
    s = load_arm_scenario(scenario, overrides=overrides, rate=rate, t_end=t_end)
    q0, dq0 = s.initial_joints()
    if plant in ("fmu", "fmu3"):
        fmu_options = dict(path=fmu, tol=tol, fmi_version=3 if plant == "fmu3" else 2, interface=interface)
        if pooled:
            with PlanarArmFMU.borrowed(s.arm, s.wall, q0, dq0, **fmu_options) as p:
                return run_arm_loop(s, p, planar_law(s, controller))
        p = PlanarArmFMU(s.arm, s.wall, q0, dq0, **fmu_options)
    elif plant == "reference" and interface == "cs":
        p = ReferenceArm(s.arm, s.wall, q0, dq0, rtol=tol)
    elif plant == "reference":
        raise FmuError(f"interface = {interface!r} is for an FMU plant; plant = 'reference' is the scipy integration")
    else:
        raise FmuError(f"plant = {plant!r} is not allowed; expected one of {', '.join(PLANTS)}")
    return run_arm_loop(s, p, planar_law(s, controller))


def simulate_planar_batch(scenarios, *, fmu=None, tol: float = 1e-10, pooled: bool = False,
                          fmi_version: int = 2, interface: str = "cs") -> list[pd.DataFrame]:
    """Co-simulate planar-arm runs of one family (the same rate, t0, t_end) in lockstep on instances of one FMU.

    Every run's law and exchange advance together in one compiled call
    (:func:`fmu_switch.arm.loop.run_arm_batch`); each result is its
    :func:`simulate_planar` bit for bit.

    Parameters
    ----------
    scenarios : sequence of PlanarScenario
        The runs (:func:`~fmu_switch.arm.scenario.load_arm_scenario` each).
    fmu : path-like, optional
        Another FMU with PlanarArm's variables; default the shipped one.
    tol : float
        Relative tolerance of the plant's integrator.
    pooled : bool
        Take the instances from the process's pool (:meth:`PlanarArmFMU.borrowed`).
    fmi_version : {2, 3}
        Which shipped archive, without ``fmu``.
    interface : {"cs", "me"}
        As for :func:`simulate_planar` (Model Exchange runs go one by one in Python).

    Returns
    -------
    list of pandas.DataFrame
    """
    import contextlib
    runs = [load_arm_scenario(s) for s in scenarios]
    options = dict(path=fmu, tol=tol, fmi_version=fmi_version, interface=interface)
    with contextlib.ExitStack() as stack:
        plants = []
        for s in runs:
            q0, dq0 = s.initial_joints()
            plants.append(stack.enter_context(PlanarArmFMU.borrowed(s.arm, s.wall, q0, dq0, **options)) if pooled
                          else PlanarArmFMU(s.arm, s.wall, q0, dq0, **options))
        return run_arm_batch(runs, plants, [planar_law(s) for s in runs])


#: the names every arm's cosim has (:class:`fmu_switch.arm.kinds.ArmKind` calls them; ``simulate_batch``
#: where the arm has one)
simulate, simulate_batch, plant_fmu, law = simulate_planar, simulate_planar_batch, planar_arm_fmu, planar_law
