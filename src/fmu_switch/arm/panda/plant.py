"""Plants of the 7-joint arm behind one small interface: the PandaPlant FMUs and a scipy reference.

* :class:`CompiledPandaFMU` drives the compiled ``PandaPlant.fmu`` (C generated
  from the model, :func:`fmu_switch.arm.panda.compiled.compiled_panda_fmu`;
  the default plant), with the hooks of the arm loop's C stretch; its instances
  can be pooled between runs (:meth:`CompiledPandaFMU.borrowed`).
* :func:`build_panda_fmu` builds the pythonfmu ``PandaPlant.fmu`` (FMI 2.0
  Co-Simulation) from :mod:`~fmu_switch.arm.panda.panda_slave` and the
  installed URDF (pinocchio's ABA, scipy's DOP853: the cross-check);
  :class:`PandaFMU` drives either with fmpy.
* :class:`ReferencePanda` integrates the same arm independently of the FMU's
  code path: ``M(q)`` by CRBA and ``h(q, dq)`` by RNEA through
  :class:`~fmu_switch.arm.panda.model.Panda`, the surface force through
  ``J_n^T`` (the FMU uses ABA with an external force), DOP853 with the gap as
  a located terminal event.

Both have ``start(t0)``, ``outputs() -> dict`` (:data:`OUTPUTS`),
``step(tau, h)``, ``close()``.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import numpy as np

from ...errors import FMI_STATUS, FmuError
from ...plant import claim_fmi2_logging, fmi2_callbacks, fmpy_object
from ..plant import ArmFMUInstance, ReferencePlant, hold_through_contact
from ..model import ContactPlane
from .model import Panda, panda_urdf

__all__ = ["build_panda_fmu", "PandaFMU", "CompiledPandaFMU", "ReferencePanda", "OUTPUTS", "panda_start_values"]

#: what a 7-DOF plant reports each sample
OUTPUTS = tuple(f"q{i}" for i in range(1, 8)) + tuple(f"dq{i}" for i in range(1, 8)) + (
    "x_n", "v_n", "F_e", "Lambda_n", "p_x", "p_y", "p_z", "contact", "t_event", "events")
#: what a 7-joint-arm plant FMU must have: its outputs, then its torque inputs
PLANT_VARIABLES = (*OUTPUTS, *(f"tau{i}" for i in range(1, 8)))
_SLAVE = Path(__file__).with_name("panda_slave.py")


def build_panda_fmu(out=None) -> Path:
    """Build ``PandaPlant.fmu`` with pythonfmu (the URDF embedded as a resource).

    Parameters
    ----------
    out : str or Path, optional
        The ``.fmu`` file or a folder (then ``PandaPlant.fmu`` in it); default
        the current folder.

    Returns
    -------
    Path

    Raises
    ------
    FmuError
        When pythonfmu is missing or the build fails.
    """
    from ...controller_fmu import complete_model_description, pythonfmu_build   # units, InitialUnknowns
    out = Path(out) if out is not None else Path.cwd()
    dest = out if out.suffix == ".fmu" else out / "PandaPlant.fmu"
    dest.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="fmu_switch_panda_") as tmp:
        tmp = Path(tmp)
        script = tmp / "panda_slave.py"
        shutil.copy2(_SLAVE, script)
        urdf = tmp / "panda.urdf"
        urdf.write_text(panda_urdf(), encoding="utf-8")
        built = pythonfmu_build(script, tmp / "build", [urdf], "the Panda FMU")
        complete_model_description(built, dest)
    return dest


def panda_start_values(surface: ContactPlane, q0, dq0=None, *, g: float = 9.81, b: float = 0.0,
                       tol: float = 1e-10) -> dict[str, float]:
    """The FMU's parameter values for a surface, an initial state and the arm's ``g``, ``b``.

    Parameters
    ----------
    surface : ContactPlane
    q0, dq0 : array_like
        Initial joint angles [rad] and rates [rad/s] (default at rest).
    g, b, tol : float
        Gravity [m/s^2], viscous joint friction [N m s/rad], integrator tolerance.

    Returns
    -------
    dict
    """
    q0 = np.asarray(q0, dtype=float)
    dq0 = np.zeros(7) if dq0 is None else np.asarray(dq0, dtype=float)
    n = surface.n
    out = dict(k_e=surface.k_e, b_e=surface.b_e, n_x=n[0], n_y=n[1], n_z=n[2], d_w=surface.d_w,
               g=float(g), b=float(b), tol=float(tol))
    for i in range(7):
        out[f"q{i + 1}_0"] = float(q0[i])
        out[f"dq{i + 1}_0"] = float(dq0[i])
    return out


class PandaFMU:
    """``PandaPlant.fmu`` in Co-Simulation, stepped by fmpy.

    Parameters
    ----------
    path : path-like
        The FMU (:func:`build_panda_fmu`).
    surface : ContactPlane
    q0, dq0 : array_like
        Initial joint angles and rates.
    g, b : float
        Gravity [m/s^2] and viscous joint friction [N m s/rad].
    tol : float
        Relative tolerance of the FMU's DOP853.
    """

    #: a distance ``abs(x_n)`` beyond this [m] ends a run as diverged (the arm reaches about 0.85 m)
    DIVERGED = 1.0
    MODEL_NAME = "PandaPlant"

    def __init__(self, path, surface: ContactPlane, q0, dq0=None, *, g: float = 9.81, b: float = 0.0,
                 tol: float = 1e-10):
        from fmpy import read_model_description
        self.path = Path(path)
        if not self.path.is_file():
            raise FmuError(f"FMU {self.path} not found (build it with build_panda_fmu)")
        self._md = read_model_description(str(self.path))
        self._vr = {v.name: v.valueReference for v in self._md.modelVariables}
        missing = [n for n in PLANT_VARIABLES if n not in self._vr]
        if missing:
            raise FmuError(f"{self.path.name} lacks the variables {', '.join(missing)}")
        self._values = panda_start_values(surface, q0, dq0, g=g, b=b, tol=tol)
        self._out = [self._vr[n] for n in OUTPUTS]
        self._in = [self._vr[f"tau{i}"] for i in range(1, 8)]
        self._dir = None
        self._fmu = None
        self.log: list[str] = []
        self.time = 0.0

    def _logger(self, env, instance, status, category, message):
        text = message.decode("utf-8", "replace") if isinstance(message, bytes) else str(message)
        self.log.append(f"[{FMI_STATUS[status] if 0 <= status < len(FMI_STATUS) else status}] {text}")

    def _failure(self, exc) -> str:
        last = next((m for m in reversed(self.log) if m.startswith(("[Error]", "[Fatal]"))), None)
        return f"{self.path.name}: {exc}" + (f": {last}" if last else "")

    def describe(self) -> dict:
        """Model name, FMI version, GUID and path, for a result's attrs."""
        return {"model_name": "PandaPlant", "fmi_version": 2, "guid": self._md.guid, "fmu": str(self.path)}

    def start(self, t0: float = 0.0) -> None:
        """Instantiate, set the parameters, initialise at ``t0``.

        Raises
        ------
        FmuError
            With the FMU's message when it refuses a parameter.
        """
        from fmpy import fmi2
        md = self._md
        claim_fmi2_logging()
        try:
            if self._fmu is None:          # else an instance kept by CompiledPandaFMU.borrowed, reset by close()
                unzipped = self._extract()
                self._fmu = fmpy_object(fmi2.FMU2Slave, guid=md.guid, unzipDirectory=unzipped,
                                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="panda")
                # the process's one logger behind fmpy's proxy, routed to this instance (plant.fmi2_callbacks)
                cb = fmi2_callbacks(self)
                self._callbacks = cb
                self._fmu.instantiate(callbacks=cb, loggingOn=True)
            f = self._fmu
            f.setupExperiment(startTime=t0)
            f.enterInitializationMode()
            names = list(self._values)
            f.setReal([self._vr[n] for n in names], [self._values[n] for n in names])
            f.exitInitializationMode()
        except Exception as exc:
            raise FmuError(self._failure(exc)) from None
        if any(m.startswith("[Error]") for m in self.log):
            raise FmuError(self._failure("initialisation refused"))
        self.time = t0

    def _extract(self) -> str:
        """The FMU extracted into a temporary folder (removed by :meth:`close`)."""
        from fmpy import extract
        self._dir = extract(str(self.path))
        return self._dir

    def outputs(self) -> dict[str, float]:
        """The plant's outputs (:data:`OUTPUTS`) now.

        Raises
        ------
        FmuError
            When the FMU's get call fails (the instance is then not reused).
        """
        try:
            return dict(zip(OUTPUTS, self._fmu.getReal(self._out)))
        except Exception as exc:
            raise FmuError(self._failure(exc)) from None

    def step(self, tau, h: float) -> None:
        """Hold ``tau`` (7) over ``[time, time + h)``.

        Raises
        ------
        FmuError
            With the FMU's message.
        """
        try:
            self._fmu.setReal(self._in, [float(a) for a in tau])
            self._fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        except Exception as exc:
            raise FmuError(self._failure(exc)) from None
        self.time += h

    def close(self) -> None:
        """Terminate and free the instance; remove the extraction."""
        if self._fmu is not None:
            for call in (self._fmu.terminate, self._fmu.freeInstance):
                try:
                    call()
                except Exception:      # an instance in the error state refuses terminate
                    pass
            self._fmu = None
        if self._dir is not None:
            shutil.rmtree(self._dir, ignore_errors=True)
            self._dir = None


class CompiledPandaFMU(ArmFMUInstance, PandaFMU):
    """The compiled ``PandaPlant.fmu`` (C generated from the model), stepped by fmpy or the arm loop's C stretch.

    Loaded from its extracted folder in the user's cache (no unzip per run);
    time from a step count, ``t_k = t0 + k h``, as the loop's time column.

    Parameters
    ----------
    surface, q0, dq0, g, b, tol
        As for :class:`PandaFMU`.
    arm : Panda, optional
        The model it is generated from (default ``Panda()``).
    path : path-like, optional
        A compiled PandaPlant FMU (default :func:`~fmu_switch.arm.panda.compiled.compiled_panda_fmu`).
    """

    def __init__(self, surface: ContactPlane, q0, dq0=None, *, g: float = 9.81, b: float = 0.0,
                 tol: float = 1e-10, arm: Panda | None = None, path=None):
        from .compiled import compiled_panda_fmu
        path = Path(path) if path is not None else compiled_panda_fmu(arm)
        super().__init__(path, surface, q0, dq0, g=g, b=b, tol=tol)
        folder = self.path.with_suffix("")
        self._unzipped = folder if (folder / "modelDescription.xml").is_file() else None
        self._t0, self._k = 0.0, 0

    def configure(self, surface: ContactPlane, q0, dq0=None, *, g: float = 9.81, b: float = 0.0,
                  tol: float = 1e-10) -> None:
        """The parameters and initial state of the next run (a reused instance's, before :meth:`start`).

        Parameters
        ----------
        surface, q0, dq0, g, b, tol
            As for the constructor.
        """
        self._values = panda_start_values(surface, q0, dq0, g=g, b=b, tol=tol)

    @classmethod
    def borrowed(cls, surface: ContactPlane, q0, dq0=None, *, g: float = 9.81, b: float = 0.0,
                 tol: float = 1e-10, arm: Panda | None = None, path=None):
        """A plant of the FMU file from the process's pool, configured for one run; handed back after the block.

        The pool (``fmu_switch.plant.pool_take`` / ``pool_give``, the 1-DOF
        plants' and the planar arm's, with its bound on idle instances) keeps
        the instance, its loaded library and bound calls between runs:
        :meth:`close` (the arm loop's, at the run's end) terminates and resets
        it (``fmi2Reset``: every variable back to its start value) instead of
        freeing it, and the next run of the same file sets its parameters anew
        (:meth:`configure`). An instance whose run saw a failed FMI call is
        freed, not kept; a file changed on disk (size, mtime, inode) is opened
        anew. The rows are an unpooled run's bit for bit.

        Parameters
        ----------
        surface, q0, dq0, g, b, tol, arm, path
            As for the constructor.

        Yields
        ------
        CompiledPandaFMU
            To be started by the run.
        """
        if path is None:
            from .compiled import compiled_panda_fmu
            path = compiled_panda_fmu(arm)
        path = Path(path)
        return cls.pooled(path, ("panda-compiled",),
                          lambda: cls(surface, q0, dq0, g=g, b=b, tol=tol, arm=arm, path=path),
                          lambda p: p.configure(surface, q0, dq0, g=g, b=b, tol=tol))

    def start(self, t0: float = 0.0) -> None:
        """Instantiate (or take the reset instance kept by :meth:`borrowed`), set the parameters,
        initialise at ``t0`` (from the cache's extracted folder).

        Raises
        ------
        FmuError
            With the FMU's message when it refuses a parameter.
        """
        self.log.clear()
        self._failed = self._idle = False
        super().start(t0)
        self._set = self._fmu.setReal
        self._t0, self._k = float(t0), 0

    def _failure(self, exc) -> str:
        self._failed = True
        return super()._failure(exc)

    def _free(self) -> None:
        self._idle = False
        PandaFMU.close(self)                 # terminate and free (ArmFMUInstance.close resets instead)

    def _extract(self) -> str:
        """The cache's extracted folder (kept), else a temporary extraction."""
        return str(self._unzipped) if self._unzipped is not None else super()._extract()


class ReferencePanda(ReferencePlant):
    """The same arm integrated by scipy from CRBA/RNEA (the tests' independent reference).

    Parameters
    ----------
    arm : Panda
        Its ``g`` and ``b`` are the plant's.
    surface : ContactPlane
    q0, dq0 : array_like
    rtol, atol : float
        Tolerances of ``solve_ivp`` (DOP853).
    """

    #: a distance ``abs(x_n)`` beyond this [m] ends a run as diverged (the arm reaches about 0.85 m)
    DIVERGED = 1.0
    MODEL_NAME = "ReferencePanda (scipy)"

    def __init__(self, arm: Panda, surface: ContactPlane, q0, dq0=None, *, rtol: float = 1e-10,
                 atol: float = 1e-13):
        self.arm, self.surface = arm, surface
        self.y = np.r_[np.asarray(q0, float), np.zeros(7) if dq0 is None else np.asarray(dq0, float)]
        self.rtol, self.atol = rtol, atol
        self.contact = self._gap(self.y) > 0.0
        self.time = 0.0
        self.events = 0
        self.t_event = -1.0

    def _gap(self, y) -> float:
        return self.surface.gap(self.arm.position(y[:7]))

    def _rhs(self, tau, contact):
        arm, s = self.arm, self.surface

        def f(t, y):
            q, dq = y[:7], y[7:]
            r = tau - arm.bias(q, dq) - arm.friction(dq)
            if contact:
                Jn = arm.normal_jacobian(q, s.n)
                r = r - Jn * (s.k_e * s.gap(arm.position(q)) + s.b_e * float(Jn @ dq))   # (2)
            return np.r_[dq, np.linalg.solve(arm.mass_matrix(q), r)]
        return f

    def outputs(self) -> dict[str, float]:
        """The plant's outputs (:data:`OUTPUTS`) now."""
        q, dq = self.y[:7], self.y[7:]
        p = self.arm.position(q)
        Jn = self.arm.normal_jacobian(q, self.surface.n)
        x_n, v_n = self.surface.gap(p), float(Jn @ dq)
        out = {f"q{i + 1}": q[i] for i in range(7)}
        out.update({f"dq{i + 1}": dq[i] for i in range(7)})
        out.update(x_n=x_n, v_n=v_n, F_e=(self.surface.k_e * x_n + self.surface.b_e * v_n) if self.contact else 0.0,
                   Lambda_n=self.arm.normal_inertia(q, self.surface.n), p_x=p[0], p_y=p[1], p_z=p[2],
                   contact=1.0 if self.contact else 0.0, t_event=self.t_event, events=float(self.events))
        return out

    def step(self, tau, h: float) -> None:
        """Hold ``tau`` over ``[time, time + h)``, locating contact changes."""
        tau = np.asarray(tau, dtype=float)
        t_end = self.time + h
        self.y, self.contact, events = hold_through_contact(
            lambda contact: self._rhs(tau, contact), self._gap, self.y, self.contact, self.time, t_end,
            self.rtol, self.atol)
        if events:
            self.events += len(events)
            self.t_event = events[-1]
        self.time = t_end
