"""Co-simulation of the 7-joint arm under the operational-space switched law.

The arm's law adapter (:func:`panda_law`), its FMU and plant choice on the one
arm loop (:func:`fmu_switch.arm.loop.run_arm_loop`, shared with the planar
arm): its sampling, divergence rule, fault report and result are written there.

By default both halves are compiled: the plant is the PandaPlant FMU compiled
from C generated from the model (:func:`~fmu_switch.arm.panda.compiled.compiled_panda_fmu`),
the law is the C translation of :class:`PandaController` (``_native/panda_law.c``),
called from Python at the rows the loop checks and run with the exchange in C
between them (the arm loop's ``native`` stretch), bit for bit the same rows
either way. The pythonfmu plant and the pinocchio law stay as cross-checks
(``plant="fmu"``, ``law="python"``).

A family of runs (the same rate, t0 and t_end: a sweep's) runs in lockstep
(:func:`simulate_panda_batch`, the arm's ``simulate_batch``): one compiled call
advances every run sample by sample (:meth:`PandaStretch.run_together`,
``fmu_switch_panda_run_many``), each run stopping alone, each run's rows its
single run's bit for bit; with ``pooled`` the compiled FMU's instances come
from the process's pool, reset between runs (:meth:`CompiledPandaFMU.borrowed`).
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from ...errors import FmuError
from ...interface import SIGNAL_UNITS
from ..loop import ONE_DOF_COLUMNS, ArmLaw, ArmStep, CompiledStretch, run_arm_batch, run_arm_loop
from .controller import PandaController
from .plant import OUTPUTS as PLANT_OUTPUTS
from .plant import CompiledPandaFMU, PandaFMU, ReferencePanda, build_panda_fmu
from ..scenario import load_arm_scenario
from .scenario import PandaScenario

__all__ = ["simulate_panda", "simulate_panda_batch", "PandaStretch", "panda_law", "panda_controller", "PANDA_COLUMNS", "PANDA_UNITS", "panda_fmu",
           "PLANTS", "LAWS", "compiled_law"]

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
#: plant choices of :func:`simulate_panda`: the compiled FMU, the pythonfmu FMU, the scipy reference
PLANTS = ("compiled", "fmu", "reference")
#: law choices of :func:`panda_law`: the C translation (when a C compiler is there), pinocchio's Python
LAWS = ("compiled", "python")
_FMU: dict = {}


def panda_fmu() -> Path:
    """The pythonfmu ``PandaPlant.fmu`` built once per process into a temporary folder (the cross-check)."""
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


class _CompiledLaw:
    """The C law of one controller and scenario: its parameters and its library (:func:`compiled_law`)."""

    def __init__(self, lib, ctrl: PandaController, scenario: PandaScenario):
        from .compiled import PandaLawParameters
        g = ctrl.gains
        p = PandaLawParameters()
        p.n[:] = [float(a) for a in ctrl._n]
        p.k_p, p.k_d, p.k_f, p.b_f = g.k_p, g.k_d, g.k_f, g.b_f
        p.mass_scale, p.omega_t, p.zeta_t = ctrl.mass_scale, ctrl.omega_t, ctrl.zeta_t
        p.k_null, p.d_null, p.g = ctrl.k_null, ctrl.d_null, ctrl.arm.g
        if ctrl.q_rest is not None:
            p.q_rest[:] = [float(a) for a in ctrl.q_rest]
        p.p_d[:] = [float(a) for a in scenario.point]
        p.R_d[:] = [float(a) for a in np.asarray(scenario.orientation(), dtype=float).ravel()]
        p.dp_d[:] = [0.0, 0.0, 0.0]
        self.lib, self.params, self.ctrl = lib, p, ctrl
        self._y = np.zeros(len(PLANT_OUTPUTS))
        self._r = np.zeros(4)
        self._tau = np.zeros(7)
        self._out = np.zeros(3)
        self._ptr = [a.ctypes.data_as(ctypes.c_void_p) for a in (self._y, self._r, self._tau, self._out)]

    def command(self, y, x_d, dx_d, ddx_d, F_d):
        """``(tau, F_n, M_a, contact)`` for one row of plant outputs (a dict), by ``fmu_switch_panda_command``."""
        self._y[:] = [y[c] for c in PLANT_OUTPUTS]
        if self.ctrl.q_rest is None:              # the controller's own default: the first posture
            self.ctrl.q_rest = self._y[:7].copy()
            self.params.q_rest[:] = [float(a) for a in self.ctrl.q_rest]
        self._r[:] = (x_d, dx_d, ddx_d, F_d)
        self.lib.fmu_switch_panda_command(ctypes.byref(self.params), *self._ptr)
        return self._tau.copy(), float(self._out[0]), float(self._out[1]), bool(self._out[2] > 0.5)


def compiled_law(scenario: PandaScenario, controller: PandaController | None = None) -> _CompiledLaw | None:
    """The C law (``_native/panda_law.c``) of a :class:`PandaController`, or None where it has none.

    Parameters
    ----------
    scenario : PandaScenario
        The held pose (its ``point`` and :meth:`~PandaScenario.orientation`).
    controller : PandaController, optional
        Default :func:`panda_controller`.

    Returns
    -------
    object or None
        With ``command(y, x_d, dx_d, ddx_d, F_d) -> (tau, F_n, M_a, contact)``; None for a
        controller that is not a :class:`PandaController` (a subclass may change the law),
        one that does not switch on ``x``, or without a C compiler.
    """
    from .compiled import law_library
    ctrl = controller if controller is not None else panda_controller(scenario)
    if type(ctrl) is not PandaController or ctrl._switch.switch_on != "x":
        return None
    lib = law_library(ctrl.arm)
    return None if lib is None else _CompiledLaw(lib, ctrl, scenario)


def panda_law(scenario: PandaScenario, controller: PandaController | None = None, *,
              law: str = "compiled") -> ArmLaw:
    """The 7-joint arm's operational-space law as the arm loop calls it (:class:`~fmu_switch.arm.loop.ArmLaw`).

    The normal tracks (3a)/(3b); the tool holds the scenario's point and
    orientation (:class:`PandaController`).

    Parameters
    ----------
    scenario : PandaScenario
        Its point and orientation are the held pose (``controller`` default: :func:`panda_controller`).
    controller : PandaController, optional
    law : {"compiled", "python"}
        ``"compiled"``: the C translation (:func:`compiled_law`), at the rows the
        loop computes in Python and, on the compiled PandaPlant FMU, with the
        exchange in C between them (``native``), the same rows bit for bit; where
        there is no C law, pinocchio's Python. ``"python"``: pinocchio's
        :meth:`PandaController.command` every sample (their torques differ by
        ~1e-12 relative: tests/test_panda_compiled.py).

    Raises
    ------
    FmuError
        For another ``law``.
    """
    if law not in LAWS:
        raise FmuError(f"law = {law!r} is not allowed; expected one of {', '.join(LAWS)}")
    ctrl = controller if controller is not None else panda_controller(scenario)
    p_d, R_d = np.asarray(scenario.point), scenario.orientation()
    joints = range(1, 8)
    own = PANDA_COLUMNS[len(ONE_DOF_COLUMNS):]
    c_law = compiled_law(scenario, ctrl) if law == "compiled" else None
    if c_law is not None:
        def command(t_k, y, x_d, dx_d, ddx_d, F_d) -> ArmStep:
            tau, F_n, M_a, contact = c_law.command(y, x_d, dx_d, ddx_d, F_d)
            return ArmStep(F_n, contact, tau, (M_a, y["Lambda_n"], y["p_x"], y["p_y"], y["p_z"],
                                               *(y[f"q{i}"] for i in joints), *tau))
        return ArmLaw(own, {c: PANDA_UNITS[c] for c in own}, command, LAW_NAME,
                      native=functools.partial(_compiled_stretch, scenario, c_law))

    def command(t_k, y, x_d, dx_d, ddx_d, F_d) -> ArmStep:
        q = np.array([y[f"q{i}"] for i in joints])
        dq = np.array([y[f"dq{i}"] for i in joints])
        c = ctrl.command(q, dq, y["x_n"], y["v_n"], y["F_e"], x_d, dx_d, ddx_d, F_d, p_d, R_d)
        return ArmStep(c.F_n, c.contact, c.tau, (c.M_a, y["Lambda_n"], y["p_x"], y["p_y"], y["p_z"], *q, *c.tau))
    return ArmLaw(own, {c: PANDA_UNITS[c] for c in own}, command, LAW_NAME)


def _compiled_stretch(scenario: PandaScenario, c_law: _CompiledLaw, plant, n: int, t, refs, rows, bound: float):
    """The law and the exchange in C (:class:`PandaStretch`) for a started CompiledPandaFMU; None otherwise.

    Bit for bit the rows of :func:`panda_law`'s compiled ``command`` (one C
    function computes both); ``None`` (the loop stays in Python) for another plant.
    """
    if not isinstance(plant, CompiledPandaFMU) or plant._fmu is None:
        return None
    if c_law.ctrl.q_rest is None:                  # the controller's default rest posture: the start
        y0 = plant.outputs()
        c_law.ctrl.q_rest = np.array([y0[f"q{i}"] for i in range(1, 8)])
        c_law.params.q_rest[:] = [float(a) for a in c_law.ctrl.q_rest]
    return PandaStretch(c_law, scenario, plant, n, t, refs, rows, bound)


#: the column of each plant output in the stretch's rows
_OUTPUT_COLUMN = {name: i for i, name in enumerate(PLANT_OUTPUTS)}
#: the plant outputs of the result's columns Lambda_n, p_x, p_y, p_z, q1 .. q7, in order
_PICK = [_OUTPUT_COLUMN[c] for c in ("Lambda_n", "p_x", "p_y", "p_z")] + list(range(7))


class PandaStretch(CompiledStretch):
    """One Panda run's compiled stretch (``fmu_switch_panda_run_many``), in lockstep with its family's.

    Per sample, the law (:class:`PandaController` in C: (3a) in free motion,
    (3b) in contact, along the normal; the pose held in the other directions)
    and the exchange with the started CompiledPandaFMU instance
    (:class:`~fmu_switch.arm.loop.CompiledStretch`: a family's runs whose arms
    compile to one library share a call).

    Parameters
    ----------
    c_law : object
        The run's C law (:func:`compiled_law`): its library and parameters.
    scenario : PandaScenario
        Its rate (``h = 1 / rate``, as the loop's sample times).
    plant : CompiledPandaFMU
        Started.
    n, t, refs, rows, bound
        The loop's: the last row, the time column, the normal's references
        (4)/(5) (``x_d``, ``dx_d``, ``ddx_d``, ``F_d``), the rows to fill, the
        plant's divergence bound [m].
    """

    def __init__(self, c_law, scenario: PandaScenario, plant, n: int, t, refs, rows, bound: float):
        super().__init__(c_law.lib.fmu_switch_panda_run_many, c_law.params, plant, n, t, refs, rows, bound,
                         1.0 / scenario.rate, len(PLANT_OUTPUTS), 7, 3)

    def _fill(self, a: int, b: int) -> None:
        rows, y, L, U, col = self._rows, self.Y[a:b], self.L, self.U, _OUTPUT_COLUMN
        rows[a:b, 1], rows[a:b, 2], rows[a:b, 3] = y[:, col["x_n"]], y[:, col["v_n"]], y[:, col["F_e"]]
        rows[a:b, 4] = L[a:b, 0]
        rows[a:b, 9] = L[a:b, 2]
        rows[a:b, 10] = L[a:b, 1]
        rows[a:b, 11:22] = y[:, _PICK]
        rows[a:b, 22:29] = U[a:b]


def simulate_panda(scenario: str | PandaScenario = "panda-press", *, plant: str = "compiled",
                   overrides=None, rate: float | None = None, t_end: float | None = None,
                   tol: float | None = None, fmu=None, pooled: bool = False, law: str = "compiled",
                   controller: PandaController | None = None) -> pd.DataFrame:
    """Co-simulate a 7-DOF scenario: the PandaPlant FMU (or scipy) under :class:`PandaController`.

    Parameters
    ----------
    scenario : str or PandaScenario
        ``"panda-press"``, a TOML path, or a scenario.
    plant : {"compiled", "fmu", "reference"}
        The compiled FMU (:class:`~fmu_switch.arm.panda.plant.CompiledPandaFMU`, or the
        FMU ``fmu`` driven the same way), the pythonfmu FMU (:func:`panda_fmu`, or
        ``fmu``) or :class:`ReferencePanda`.
    overrides : mapping, optional
        Flat parameter overrides (:data:`~fmu_switch.arm.panda.scenario.PANDA_PARAMETERS`).
    rate, t_end : float, optional
    tol : float, optional
        Relative tolerance of the plant's integrator: default 1e-9 for the DOP853 of
        the pythonfmu and scipy plants, 1e-11 for the compiled FMU's Dormand-Prince
        5(4) (a lower order: at 1e-11 it is as close to a tight integration as DOP853
        at 1e-9, docs/panda.md).
    fmu : path-like, optional
    pooled : bool
        For the compiled plant: take the FMU's instance from the process's pool
        and reset it for the next run (:meth:`CompiledPandaFMU.borrowed`; a
        sweep's runs), instead of instantiating and freeing it; the rows are the
        same bit for bit. The other plants are opened and freed each run.
    law : {"compiled", "python"}
        :func:`panda_law`'s.
    controller : PandaController, optional

    Returns
    -------
    pandas.DataFrame
        :data:`PANDA_COLUMNS`, ``attrs`` as a 1-DOF result's
        (:func:`fmu_switch.arm.loop.run_arm_loop`).

    Raises
    ------
    FmuError
        For another ``plant``, a compiled plant without a C compiler, or an FMU
        that is not a Panda plant.
    """
    s = load_arm_scenario(scenario, overrides=overrides, rate=rate, t_end=t_end)
    with contextlib.ExitStack() as stack:
        if plant == "compiled":
            p = _compiled_plant(s, tol, fmu, pooled, stack)
        elif plant == "fmu":
            q0, dq0 = s.initial_joints()
            p = PandaFMU(fmu if fmu is not None else panda_fmu(), s.plane(), q0, dq0, g=s.g, b=s.b,
                         tol=1e-9 if tol is None else tol)
        elif plant == "reference":
            q0, dq0 = s.initial_joints()
            p = ReferencePanda(s.arm(), s.plane(), q0, dq0, rtol=1e-9 if tol is None else tol)
        else:
            raise FmuError(f"plant = {plant!r} is not allowed; expected one of {', '.join(PLANTS)}")
        return run_arm_loop(s, p, panda_law(s, controller, law=law))


def simulate_panda_batch(scenarios, *, fmu=None, tol: float | None = None, pooled: bool = False,
                         law: str = "compiled") -> list[pd.DataFrame]:
    """Co-simulate Panda runs of one family (the same rate, t0, t_end) in lockstep on instances of one compiled FMU.

    Every run's law and exchange advance together, sample by sample, in one
    compiled call (:meth:`PandaStretch.run_together` on
    :func:`fmu_switch.arm.loop.run_arm_batch`); a run that diverges or whose
    FMU fails stops alone. Each result is its :func:`simulate_panda` bit for bit.

    Parameters
    ----------
    scenarios : sequence of PandaScenario or str
        The runs (:func:`~fmu_switch.arm.scenario.load_arm_scenario` each).
    fmu : path-like, optional
        A compiled PandaPlant FMU; default each run's arm's
        (:func:`~fmu_switch.arm.panda.compiled.compiled_panda_fmu`).
    tol : float, optional
        Relative tolerance of the FMU's Dormand-Prince 5(4) (default 1e-11).
    pooled : bool
        Take the instances from the process's pool (:meth:`CompiledPandaFMU.borrowed`).
    law : {"compiled", "python"}
        :func:`panda_law`'s (``"python"``: no compiled stretch, the runs one by one in Python).

    Returns
    -------
    list of pandas.DataFrame
        :data:`PANDA_COLUMNS`, ``attrs`` as :func:`simulate_panda`'s.

    Raises
    ------
    ParameterError
        For runs on different grids.
    """
    runs = [load_arm_scenario(s) for s in scenarios]
    with contextlib.ExitStack() as stack:
        plants = [_compiled_plant(s, tol, fmu, pooled, stack) for s in runs]
        return run_arm_batch(runs, plants, [panda_law(s, law=law) for s in runs])


def _compiled_plant(s: PandaScenario, tol, fmu, pooled: bool, stack) -> CompiledPandaFMU:
    """The run's compiled plant, not started: its own instance, or one from the pool held open by ``stack``."""
    q0, dq0 = s.initial_joints()
    options = dict(g=s.g, b=s.b, tol=1e-11 if tol is None else tol, arm=s.arm(), path=fmu)
    if pooled:
        return stack.enter_context(CompiledPandaFMU.borrowed(s.plane(), q0, dq0, **options))
    return CompiledPandaFMU(s.plane(), q0, dq0, **options)


def compiled_fmu() -> Path:
    """The compiled PandaPlant FMU of the URDF's arm (:func:`~fmu_switch.arm.panda.compiled.compiled_panda_fmu`)."""
    from .compiled import compiled_panda_fmu
    return compiled_panda_fmu()


#: the names every arm's cosim has (:class:`fmu_switch.arm.kinds.ArmKind` calls them)
simulate, simulate_batch, plant_fmu, law = simulate_panda, simulate_panda_batch, compiled_fmu, panda_law
