"""Fixed-rate co-simulation of the 7-joint arm under the operational-space switched law.

The sampling of :mod:`fmu_switch.cosim` and :mod:`fmu_switch.arm.cosim`: row
``k`` at ``t_k = t0 + k h``, measurements at ``t_k``, torques held over
``[t_k, t_k + h)``, the normal's references from the scenario's profile
((4)/(5), :func:`fmu_switch.trajectory.trajectory_for`). The planar arm's
master (:func:`fmu_switch.arm.cosim.run_arm`) is written for two joints (its
columns and its plant call carry ``tau1, tau2``), so this is its 7-joint
sibling; the law is the same code.

The result has the 1-DOF columns with the normal in the place of the 1-DOF
coordinate (``x = x_n``, ``v = v_n``, ``F_c = F_n``), so
:func:`fmu_switch.metrics.bounce_label` and :func:`fmu_switch.plots.plot_run`
read it unchanged, plus the arm's columns.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from ...cosim import step_count
from ...errors import FmuError
from ...interface import MODES, SIGNAL_UNITS
from ...status import RunStatus
from ...trajectory import trajectory_for
from .controller import PandaController
from .plant import PandaFMU, ReferencePanda, build_panda_fmu
from .scenario import PandaScenario, load_panda_scenario

__all__ = ["simulate_panda", "run_panda", "panda_controller", "PANDA_COLUMNS", "PANDA_UNITS", "panda_fmu"]

#: result columns, in order
PANDA_COLUMNS = (("time", "x", "v", "F_e", "F_c", "x_d", "dx_d", "ddx_d", "F_d", "mode",
                  "M_a", "Lambda_n", "p_x", "p_y", "p_z")
                 + tuple(f"q{i}" for i in range(1, 8)) + tuple(f"tau{i}" for i in range(1, 8)))
#: units of :data:`PANDA_COLUMNS` (the normal's columns are the 1-DOF ones)
PANDA_UNITS = {**{c: SIGNAL_UNITS.get(c, "") for c in PANDA_COLUMNS[:10]}, "mode": "", "M_a": "kg",
               "Lambda_n": "kg", "p_x": "m", "p_y": "m", "p_z": "m",
               **{f"q{i}": "rad" for i in range(1, 8)}, **{f"tau{i}": "N m" for i in range(1, 8)}}
#: |x_n| beyond this [m] ends a run as diverged
DIVERGED = 1.0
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
    return PandaController(s.arm(), s.surface(), s.controller, mass_scale=s.mass_scale,
                           omega_t=s.omega_t, zeta_t=s.zeta_t, k_null=s.k_null, d_null=s.d_null,
                           q_rest=s.initial_joints()[0])


def run_panda(scenario: PandaScenario, plant, controller: PandaController | None = None) -> pd.DataFrame:
    """Run a 7-DOF scenario on a plant with ``start/outputs/step/close``.

    Parameters
    ----------
    scenario : PandaScenario
    plant : PandaFMU, ReferencePanda or MujocoPanda
        Started here at ``scenario.t0`` and closed at the end.
    controller : PandaController, optional
        Default :func:`panda_controller`.

    Returns
    -------
    pandas.DataFrame
        :data:`PANDA_COLUMNS` (``mode`` categorical, as a 1-DOF result);
        ``attrs``: ``scenario``, ``parameters``, ``units``, ``contact_windows``,
        ``status`` (a :class:`~fmu_switch.status.RunStatus`: ``"ok"``,
        ``"diverged"``, ``"fmu-error"`` for an FMU's error, ``"error"`` for
        another plant's failure), ``error``, ``rate``, ``h``, the plant's
        ``model_name``, ``fmi_version`` (2 for the FMU, None else), ``interface``.
    """
    s = scenario
    ctrl = controller if controller is not None else panda_controller(s)
    traj = trajectory_for(s.one_dof())
    h = 1.0 / s.rate
    n = step_count(s.t0, s.t_end, s.rate)
    t = s.t0 + np.arange(n + 1) * h
    x_d, dx_d, ddx_d, F_d = traj(t)
    p_d, R_d = np.asarray(s.point), s.orientation()
    rows = np.full((n + 1, len(PANDA_COLUMNS)), np.nan)
    status, error, last = RunStatus.OK, None, -1
    plant.start(s.t0)
    try:
        for k in range(n + 1):
            y = plant.outputs()
            q = np.array([y[f"q{i}"] for i in range(1, 8)])
            dq = np.array([y[f"dq{i}"] for i in range(1, 8)])
            x_n, v_n = y["x_n"], y["v_n"]
            if not (math.isfinite(x_n) and math.isfinite(v_n)) or abs(x_n) > DIVERGED:
                status, error = RunStatus.DIVERGED, f"|x_n| = {abs(x_n):.6g} m at t = {t[k]:.9g} s"
                break
            c = ctrl.command(q, dq, x_n, v_n, y["F_e"], x_d[k], dx_d[k], ddx_d[k], F_d[k], p_d, R_d)
            rows[k, :15] = (t[k], x_n, v_n, y["F_e"], c.F_n, x_d[k], dx_d[k], ddx_d[k], F_d[k],
                            1.0 if c.contact else 0.0, c.M_a, y["Lambda_n"], y["p_x"], y["p_y"], y["p_z"])
            rows[k, 15:22] = q
            rows[k, 22:29] = c.tau
            last = k
            if k < n:
                plant.step(c.tau, h)
    except Exception as exc:      # an FMU error or a failed reference integration ends the run
        status = RunStatus.FMU_ERROR if isinstance(exc, FmuError) else RunStatus.ERROR
        error = f"{type(exc).__name__}: {exc}"
    finally:
        plant.close()
    df = pd.DataFrame(rows[: last + 1], columns=list(PANDA_COLUMNS))
    df["mode"] = pd.Categorical.from_codes((df["mode"].to_numpy() > 0.5).astype(np.int8),
                                           categories=list(MODES))
    df.attrs.update(scenario=s.name, parameters=s.parameters(), units=dict(PANDA_UNITS),
                    contact_windows=[list(w) for w in traj.contact_windows], status=status,
                    error=error, rate=s.rate, h=h, model_name=_plant_name(plant),
                    fmi_version=2 if isinstance(plant, PandaFMU) else None, interface="cs")
    return df


def _plant_name(plant) -> str:
    if isinstance(plant, PandaFMU):
        return "PandaPlant"
    if isinstance(plant, ReferencePanda):
        return "ReferencePanda (scipy)"
    return type(plant).__name__


def simulate_panda(scenario: str | PandaScenario = "panda-press", *, plant: str = "fmu",
                   overrides=None, rate: float | None = None, t_end: float | None = None,
                   tol: float = 1e-9, fmu=None) -> pd.DataFrame:
    """Co-simulate a 7-DOF scenario: the PandaPlant FMU (or scipy) under :class:`PandaController`.

    Parameters
    ----------
    scenario : str or PandaScenario
        ``"panda-press"``, a TOML path, or a scenario.
    plant : {"fmu", "reference"}
        The pythonfmu FMU (:func:`panda_fmu`, or ``fmu``) or :class:`ReferencePanda`.
    overrides : mapping, optional
        Flat parameter overrides (:data:`~fmu_switch.arm.seven_dof.scenario.PANDA_PARAMETERS`).
    rate, t_end : float, optional
    tol : float
        Relative tolerance of the plant's integrator.
    fmu : path-like, optional

    Returns
    -------
    pandas.DataFrame
        As :func:`run_panda`.
    """
    ov = dict(overrides or {})
    if rate is not None:
        ov["rate"] = rate
    if t_end is not None:
        ov["t_end"] = t_end
    s = load_panda_scenario(scenario, overrides=ov or None)
    q0, dq0 = s.initial_joints()
    if plant == "fmu":
        p = PandaFMU(fmu if fmu is not None else panda_fmu(), s.surface(), q0, dq0, g=s.g, b=s.b, tol=tol)
    elif plant == "reference":
        p = ReferencePanda(s.arm(), s.surface(), q0, dq0, rtol=tol)
    else:
        raise FmuError(f"plant = {plant!r} is not allowed; expected one of fmu, reference")
    return run_panda(s, p)
