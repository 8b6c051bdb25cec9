"""Co-simulation of the 7-joint arm under the operational-space switched law.

The arm's law adapter (:func:`panda_law`), its FMU and plant choice on the one
arm loop (:func:`fmu_switch.arm.loop.run_arm_loop`, shared with the planar
arm): its sampling, divergence rule, fault report and result are written there.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from ...errors import FmuError
from ...interface import SIGNAL_UNITS
from ..loop import ONE_DOF_COLUMNS, ArmLaw, ArmStep, run_arm_loop
from .controller import PandaController
from .plant import PandaFMU, ReferencePanda, build_panda_fmu
from ..scenario import load_arm_scenario
from .scenario import PandaScenario

__all__ = ["simulate_panda", "panda_law", "panda_controller", "PANDA_COLUMNS", "PANDA_UNITS", "panda_fmu"]

#: result columns, in order
PANDA_COLUMNS = (("time", "x", "v", "F_e", "F_c", "x_d", "dx_d", "ddx_d", "F_d", "mode",
                  "M_a", "Lambda_n", "p_x", "p_y", "p_z")
                 + tuple(f"q{i}" for i in range(1, 8)) + tuple(f"tau{i}" for i in range(1, 8)))
#: units of :data:`PANDA_COLUMNS` (the normal's columns are the 1-DOF ones)
PANDA_UNITS = {**{c: SIGNAL_UNITS.get(c, "") for c in PANDA_COLUMNS[:10]}, "mode": "", "M_a": "kg",
               "Lambda_n": "kg", "p_x": "m", "p_y": "m", "p_z": "m",
               **{f"q{i}": "rad" for i in range(1, 8)}, **{f"tau{i}": "N m" for i in range(1, 8)}}
#: the law as a result's ``attrs["controller"]`` names it
LAW_NAME = "operational space: paper (3a)/(3b) along the normal, pose hold (7-joint arm)"
_FMU: dict = {}


def panda_fmu() -> Path:
    """``PandaPlant.fmu`` built once per process into a temporary folder."""
    if "path" not in _FMU or not _FMU["path"].is_file():
        import atexit
        import shutil
        tmp = tempfile.mkdtemp(prefix="fmu_switch_panda_fmu_")
        atexit.register(shutil.rmtree, tmp, True)        # removed when the process ends
        _FMU["path"] = build_panda_fmu(Path(tmp))
    return _FMU["path"]


def panda_controller(scenario: PandaScenario) -> PandaController:
    """The scenario's :class:`PandaController` (inertia model ``mass_scale * M``).

    Parameters
    ----------
    scenario : PandaScenario

    Returns
    -------
    PandaController
    """
    s = scenario
    return PandaController(s.arm(), s.plane(), s.controller, mass_scale=s.mass_scale,
                           omega_t=s.omega_t, zeta_t=s.zeta_t, k_null=s.k_null, d_null=s.d_null,
                           q_rest=s.initial_joints()[0])


def panda_law(scenario: PandaScenario, controller: PandaController | None = None) -> ArmLaw:
    """The 7-joint arm's operational-space law as the arm loop calls it (:class:`~fmu_switch.arm.loop.ArmLaw`).

    The normal tracks (3a)/(3b); the tool holds the scenario's point and
    orientation. In Python each sample (pinocchio's calls); no compiled form.

    Parameters
    ----------
    scenario : PandaScenario
        Its point and orientation are the held pose (``controller`` default: :func:`panda_controller`).
    controller : PandaController, optional
    """
    ctrl = controller if controller is not None else panda_controller(scenario)
    p_d, R_d = np.asarray(scenario.point), scenario.orientation()
    joints = range(1, 8)

    def command(t_k, y, x_d, dx_d, ddx_d, F_d) -> ArmStep:
        q = np.array([y[f"q{i}"] for i in joints])
        dq = np.array([y[f"dq{i}"] for i in joints])
        c = ctrl.command(q, dq, y["x_n"], y["v_n"], y["F_e"], x_d, dx_d, ddx_d, F_d, p_d, R_d)
        return ArmStep(c.F_n, c.contact, c.tau, (c.M_a, y["Lambda_n"], y["p_x"], y["p_y"], y["p_z"], *q, *c.tau))
    own = PANDA_COLUMNS[len(ONE_DOF_COLUMNS):]
    return ArmLaw(own, {c: PANDA_UNITS[c] for c in own}, command, LAW_NAME)


def simulate_panda(scenario: str | PandaScenario = "panda-press", *, plant: str = "fmu",
                   overrides=None, rate: float | None = None, t_end: float | None = None,
                   tol: float = 1e-9, fmu=None, pooled: bool = False) -> pd.DataFrame:
    """Co-simulate a 7-DOF scenario: the PandaPlant FMU (or scipy) under :class:`PandaController`.

    Parameters
    ----------
    scenario : str or PandaScenario
        ``"panda-press"``, a TOML path, or a scenario.
    plant : {"fmu", "reference"}
        The pythonfmu FMU (:func:`panda_fmu`, or ``fmu``) or :class:`ReferencePanda`.
    overrides : mapping, optional
        Flat parameter overrides (:data:`~fmu_switch.arm.panda.scenario.PANDA_PARAMETERS`).
    rate, t_end : float, optional
    tol : float
        Relative tolerance of the plant's integrator.
    fmu : path-like, optional
    pooled : bool
        Accepted as every arm's ``simulate`` takes it; the pythonfmu plant is
        opened and freed each run (no pool yet).

    Returns
    -------
    pandas.DataFrame
        :data:`PANDA_COLUMNS`, ``attrs`` as a 1-DOF result's
        (:func:`fmu_switch.arm.loop.run_arm_loop`).
    """
    s = load_arm_scenario(scenario, overrides=overrides, rate=rate, t_end=t_end)
    q0, dq0 = s.initial_joints()
    if plant == "fmu":
        p = PandaFMU(fmu if fmu is not None else panda_fmu(), s.plane(), q0, dq0, g=s.g, b=s.b, tol=tol)
    elif plant == "reference":
        p = ReferencePanda(s.arm(), s.plane(), q0, dq0, rtol=tol)
    else:
        raise FmuError(f"plant = {plant!r} is not allowed; expected one of fmu, reference")
    return run_arm_loop(s, p, panda_law(s))


#: the names every arm's cosim has (:class:`fmu_switch.arm.kinds.ArmKind` calls them)
simulate, plant_fmu, law = simulate_panda, panda_fmu, panda_law
