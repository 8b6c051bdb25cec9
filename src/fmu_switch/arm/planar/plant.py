"""Plants of the planar arm behind one small interface: the reference FMU and an independent integration.

``PlanarArmFMU`` drives ``fmus/PlanarArm.fmu`` (FMI 2 or 3 Co-Simulation)
with fmpy directly: the 1-DOF :class:`fmu_switch.plant.PlantFMU` is built
around the contract ``F_c -> x, v, F_e`` and is left alone. ``ReferenceArm``
integrates the same arm in joint coordinates with scipy's ``solve_ivp``
(DOP853, event location on the gap), independently of the FMU's
wall-frame states and hand-written integrator: the tests' cross-check.

Both have ``start(t0)``, ``outputs() -> dict``, ``step(tau, h)``, ``close()``.
"""

from __future__ import annotations

import atexit

import shutil
import threading
from pathlib import Path

import numpy as np

from ...errors import FMI_STATUS, FmuError
from ...plant import claim_fmi2_logging, fmi2_callbacks, fmpy_object
from ...resources import candidates, shipped
from ..model import ContactPlane
from ..plant import ArmFMUInstance, ReferencePlant, hold_through_contact
from .model import PlanarArm

__all__ = ["planar_arm_fmu", "PlanarArmFMU", "ReferenceArm", "OUTPUTS"]

#: what a plant reports each sample
OUTPUTS = ("q1", "q2", "dq1", "dq2", "x_n", "v_n", "x_tan", "v_tan", "F_e", "Lambda_n")
#: what a planar-arm plant FMU must have: its outputs, then its torque inputs
PLANT_VARIABLES = (*OUTPUTS, "tau1", "tau2")


def planar_arm_fmu(fmi_version: int = 2) -> Path:
    """Path of the shipped PlanarArm FMU (``make fmus`` builds it).

    Parameters
    ----------
    fmi_version : {2, 3}

    Returns
    -------
    pathlib.Path

    Raises
    ------
    FmuError
        For a version other than 2 or 3, or when the file is not there.
    """
    if fmi_version not in (2, 3):
        raise FmuError(f"fmi_version = {fmi_version!r} is not allowed; expected 2 or 3")
    sub = Path("PlanarArm.fmu") if fmi_version == 2 else Path("fmi3") / "PlanarArm.fmu"
    path = shipped(Path("fmus", sub))         # installed wheel, else the source checkout
    if path.is_file():
        return path
    raise FmuError(f"PlanarArm FMU {sub} not found (looked in {', '.join(map(str, candidates(Path('fmus', sub))))}); "
                   "build it with `make fmus`")


def _start_values(arm: PlanarArm, wall: ContactPlane, q0, dq0) -> dict[str, float]:
    out = {**arm.to_dict(), **wall.to_dict()}
    out.update(q1_0=float(q0[0]), q2_0=float(q0[1]), dq1_0=float(dq0[0]), dq2_0=float(dq0[1]))
    return out


#: the FMU interfaces :class:`PlanarArmFMU` drives
INTERFACES = ("cs", "me")

#: FMU files extracted in this process: (path, size, mtime) -> (model description, folder), the newest few
_EXTRACTED: dict = {}
_EXTRACTED_KEPT = 4
_EXTRACT_LOCK = threading.Lock()


def _extracted(path: Path):
    """The model description and extraction folder of an FMU file, made once per process and file version.

    A sweep's runs (and a user's loop of runs) open the same FMU each run:
    reading and unzipping it again cost 8 ms a run, about as much as a short
    run itself. A changed file (size or modification time) is extracted
    anew; the folders are removed when the process ends (the oldest sooner,
    beyond :data:`_EXTRACTED_KEPT` files).
    """
    from fmpy import extract, read_model_description
    st = path.stat()
    key = (str(path.resolve()), st.st_size, st.st_mtime_ns)
    with _EXTRACT_LOCK:
        hit = _EXTRACTED.get(key)
        if hit is None or not Path(hit[1]).is_dir():
            hit = _EXTRACTED[key] = (read_model_description(str(path)), extract(str(path)))
            atexit.register(shutil.rmtree, hit[1], True)
            while len(_EXTRACTED) > _EXTRACTED_KEPT:        # dict order: the oldest first
                _, folder = _EXTRACTED.pop(next(iter(_EXTRACTED)))
                shutil.rmtree(folder, ignore_errors=True)   # a loaded library stays mapped
    return hit


class PlanarArmFMU(ArmFMUInstance):
    """The PlanarArm reference FMU in Co-Simulation, stepped by fmpy.

    Parameters
    ----------
    arm, wall : PlanarArm, ContactPlane
        Parameters set on the FMU.
    q0, dq0 : array_like
        Initial joint angles and rates.
    path : path-like, optional
        The FMU (default: :func:`planar_arm_fmu`).
    tol : float
        Relative tolerance of the FMU's integrator (its parameter ``tol``).
    fmi_version : {2, 3}
        Which of the shipped archives (when ``path`` is not given).
    interface : {"cs", "me"}
        Co-Simulation (the FMU's own Dormand-Prince, events located), or Model
        Exchange integrated by the master over each period
        (:class:`~fmu_switch.model_exchange.ModelExchangeStepper`: CVode at
        relative tolerance ``tol``, the FMU's event indicators as roots), as a
        1-DOF plant's ``interface="me"``.
    """

    #: a distance ``abs(x_n)`` beyond this [m] ends a run as diverged (the arm loop reads it)
    DIVERGED = 1e3

    def __init__(self, arm: PlanarArm, wall: ContactPlane, q0, dq0=(0.0, 0.0), *, path=None,
                 tol: float = 1e-10, fmi_version: int = 2, interface: str = "cs"):
        self.path = Path(path) if path is not None else planar_arm_fmu(fmi_version)
        if not self.path.is_file():
            raise FmuError(f"FMU {self.path} not found")
        if interface not in INTERFACES:
            raise FmuError(f"interface = {interface!r} is not allowed; expected one of {', '.join(INTERFACES)}")
        self._md, self._dir = _extracted(self.path)
        self.interface = interface
        if getattr(self._md, "modelExchange" if interface == "me" else "coSimulation") is None:
            raise FmuError(f"{self.path.name}: interface = {interface!r} asked for, but the FMU has no "
                           f"{'Model Exchange' if interface == 'me' else 'Co-Simulation'} interface")
        self._stepper = None
        self._vr = {v.name: v.valueReference for v in self._md.modelVariables}
        self._values = _start_values(arm, wall, q0, dq0)
        self._values["tol"] = float(tol)
        missing = [n for n in PLANT_VARIABLES if n not in self._vr]
        params = [n for n in self._values if n not in self._vr]
        if missing or params:      # another kind of plant (a 1-DOF FMU): refused before anything runs
            also = f" and {len(params)} of its parameters ({', '.join(params[:4])}, ...)" if len(params) > 4 else (
                f" and the parameters {', '.join(params)}" if params else "")
            raise FmuError(f"{self.path.name} is not a planar-arm plant: it lacks the variables "
                           f"{', '.join(missing) or '(none)'}{also} (a planar-arm scenario needs PlanarArm's "
                           "variables, e.g. fmus/PlanarArm.fmu)")
        self._out = [self._vr[n] for n in OUTPUTS]
        self._in = [self._vr["tau1"], self._vr["tau2"]]
        self._fmu = None
        self._v2 = self._md.fmiVersion.startswith("2")
        self.log: list[str] = []
        self.time = 0.0

    def configure(self, arm: PlanarArm, wall: ContactPlane, q0, dq0=(0.0, 0.0), *, tol: float = 1e-10) -> None:
        """The parameters and initial state of the next run (a reused instance's, before :meth:`start`).

        Parameters
        ----------
        arm, wall, q0, dq0, tol
            As for the constructor.
        """
        self._values = _start_values(arm, wall, q0, dq0)
        self._values["tol"] = float(tol)

    @classmethod
    def borrowed(cls, arm: PlanarArm, wall: ContactPlane, q0, dq0=(0.0, 0.0), *, path=None,
                 tol: float = 1e-10, fmi_version: int = 2, interface: str = "cs"):
        """A plant of the FMU file from the process's pool, configured for one run; handed back after the block.

        The pool keeps the instance, its loaded library and bound calls
        between runs: :meth:`close` (the arm loop's, at the run's end)
        terminates and resets it (``fmi2Reset`` / ``fmi3Reset``) instead of
        freeing it, and the next run of the same file sets its parameters
        anew. An instance whose run saw a failed FMI call is freed, not kept;
        a file changed on disk (size, mtime, inode) is opened anew. The pool
        is the 1-DOF plants' (``fmu_switch.plant.pool_take``), with its
        bound on idle instances.

        Parameters
        ----------
        arm, wall, q0, dq0, path, tol, fmi_version, interface
            As for the constructor.

        Yields
        ------
        PlanarArmFMU
            To be started by the run.
        """
        path = Path(path) if path is not None else planar_arm_fmu(fmi_version)
        return cls.pooled(path, ("planar-arm", interface),
                          lambda: cls(arm, wall, q0, dq0, path=path, tol=tol, fmi_version=fmi_version,
                                      interface=interface),
                          lambda p: p.configure(arm, wall, q0, dq0, tol=tol))

    def _logger(self, *args):
        # FMI 2: (env, instanceName, status, category, message); FMI 3: (env, status, category, message)
        status, message = (args[2], args[4]) if self._v2 else (args[1], args[3])
        text = message.decode("utf-8", "replace") if isinstance(message, bytes) else str(message)
        self.log.append(f"[{FMI_STATUS[status] if 0 <= status < len(FMI_STATUS) else status}] {text}")

    def describe(self) -> dict:
        """Model name, FMI version, GUID and path, for a result's attrs."""
        return {"model_name": "PlanarArm", "fmi_version": 2 if self._v2 else 3, "guid": self._md.guid,
                "fmu": str(self.path), "interface": self.interface}

    def start(self, t0: float = 0.0) -> None:
        """Instantiate, set the parameters, initialise at ``t0``.

        Raises
        ------
        FmuError
            With the FMU's own message when it refuses a parameter or the start.
        """
        try:
            self._start(t0)
        except FmuError:
            raise
        except Exception as exc:          # fmpy's FMICallException
            raise FmuError(self._failure(exc)) from None

    def _failure(self, exc) -> str:
        self._failed = True
        last = next((m for m in reversed(self.log) if m.startswith(("[Error]", "[Fatal]"))), None)
        return f"{self.path.name}: {exc}" + (f": {last}" if last else "")

    def _start(self, t0: float) -> None:

        from fmpy import fmi2, fmi3
        md = self._md
        me = self.interface == "me"
        self.log.clear()
        self._failed = self._idle = False
        self._stepper = None
        if self._fmu is None:
            cls = (fmi2.FMU2Model if me else fmi2.FMU2Slave) if self._v2 else (fmi3.FMU3Model if me else fmi3.FMU3Slave)
            # fmpy names the instantiation token of FMI 3 `guid` as well
            self._fmu = fmpy_object(cls, guid=md.guid, unzipDirectory=self._dir,
                                    modelIdentifier=(md.modelExchange if me else md.coSimulation).modelIdentifier,
                                    instanceName="arm")
            if self._v2:
                # the process's one logger behind fmpy's proxy, routed to this instance (plant.fmi2_callbacks)
                cb = fmi2_callbacks(self)
                self._callbacks = cb
                self._fmu.instantiate(callbacks=cb, loggingOn=True)
            else:
                self._fmu.instantiate(loggingOn=True, logMessage=self._logger)
        # else: an instance kept by borrowed(), reset by close(): instantiated, its start values back
        f = self._fmu
        names = list(self._values)
        if self._v2:
            claim_fmi2_logging()
            f.setupExperiment(startTime=t0)
            f.enterInitializationMode()
            f.setReal([self._vr[n] for n in names], [self._values[n] for n in names])
            f.exitInitializationMode()
            self._get, self._set = f.getReal, f.setReal
        else:
            f.enterInitializationMode(startTime=t0)
            f.setFloat64([self._vr[n] for n in names], [self._values[n] for n in names])
            f.exitInitializationMode()
            self._get, self._set = f.getFloat64, f.setFloat64
        if me:
            from ...model_exchange import ModelExchangeStepper
            self._stepper = ModelExchangeStepper(f, 2 if self._v2 else 3, md.numberOfContinuousStates,
                                                 md.numberOfEventIndicators, t0, self._values["tol"], self.log)
        self._t0, self._k = float(t0), 0
        self.time = float(t0)

    def outputs(self) -> dict[str, float]:
        """The plant's outputs (:data:`OUTPUTS`) now.

        Raises
        ------
        FmuError
            When the FMU's get call fails.
        """
        try:
            return dict(zip(OUTPUTS, self._get(self._out)))
        except Exception as exc:
            raise FmuError(self._failure(exc)) from None

    def _period(self, t_k: float, h: float) -> None:
        """The FMU over one period: its Co-Simulation step, or the master's Model Exchange integration."""
        if self._stepper is None:
            self._fmu.doStep(currentCommunicationPoint=t_k, communicationStepSize=h)
            return
        st = self._stepper.step(None, t_k, h)
        if st > 1 or self._stepper.terminated:
            raise self._integration_failed(st, t_k)

    def _integration_failed(self, status: int, t_k: float) -> FmuError:
        """The error of a failed Model Exchange period, named as the 1-DOF Model Exchange plant names it.

        Its message has the integration's failure and the FMU's own last error
        before it (e.g. a state that is not finite); its context is the call
        (``function``, ``status``), which the run's fault reports.
        """
        from fmpy.fmi1 import FMICallException
        self._failed = True
        stopped = self._stepper.terminated
        version = "fmi2" if self._v2 else "fmi3"
        function = f"{version} Model Exchange " + ("(terminateSimulation)" if stopped else "integration")
        own = next((m for m in reversed(self.log) if m.startswith(("[Error]", "[Fatal]"))
                    and "Model Exchange integration" not in m), None)
        why = "the FMU asked to stop" if stopped else (self._stepper.error or "failed")
        error = FmuError(f"{self.path.name}: {function} of the period from t = {t_k:.9g} s: {why}"
                         + (f"; the FMU said: {own}" if own else ""))
        error.__context__ = FMICallException(function, status if status > 1 else 2)
        return error

    def _free(self) -> None:
        self._idle = False
        try:
            self._fmu.terminate()
        except Exception:          # an instance in the error state (or terminated) refuses terminate: free it anyway
            pass
        try:
            self._fmu.freeInstance()
        except Exception:          # not instantiated
            pass
        self._fmu = None


class ReferenceArm(ReferencePlant):
    """The same arm integrated in joint coordinates by scipy (the tests' reference).

    ``solve_ivp`` with DOP853 over each held-torque interval, the gap
    ``x_n(q)`` as terminal event: at a make or break the integration
    restarts in the other mode of (2) from the located state.

    Parameters
    ----------
    arm, wall, q0, dq0
        As for :class:`PlanarArmFMU`.
    rtol, atol : float
        Tolerances of ``solve_ivp`` (1e-10 and 1e-13 by default).
    """

    #: a distance ``abs(x_n)`` beyond this [m] ends a run as diverged (the arm loop reads it)
    DIVERGED = 1e3
    MODEL_NAME = "ReferenceArm (scipy)"

    def __init__(self, arm: PlanarArm, wall: ContactPlane, q0, dq0=(0.0, 0.0), *, rtol: float = 1e-10,
                 atol: float = 1e-13):
        self.arm, self.wall = arm, wall
        self.y = np.r_[np.asarray(q0, float), np.asarray(dq0, float)]
        self.rtol, self.atol = rtol, atol
        self.contact = self._gap(self.y) > 0.0
        self.time = 0.0
        self.events = 0

    def _gap(self, y) -> float:
        return float(self.wall.n @ self.arm.position(y[:2]) - self.wall.d_w)

    def _rhs(self, tau, contact):
        arm, n = self.arm, self.wall.n

        def f(t, y):
            q, dq = y[:2], y[2:]
            J = arm.jacobian(q)
            Jn = n @ J
            F_e = 0.0
            if contact:
                F_e = self.wall.k_e * self._gap(y) + self.wall.b_e * float(Jn @ dq)   # (2)
            r = tau - arm.coriolis(q, dq) - arm.friction(dq) - arm.gravity(q) - Jn * F_e
            return np.r_[dq, np.linalg.solve(arm.mass_matrix(q), r)]
        return f

    def outputs(self) -> dict[str, float]:
        """The plant's outputs (:data:`OUTPUTS`) now."""
        q, dq = self.y[:2], self.y[2:]
        J = self.arm.jacobian(q)
        n, t = self.wall.n, self.wall.tangent
        p, v = self.arm.position(q), J @ dq
        x_n, v_n = float(n @ p - self.wall.d_w), float(n @ v)
        Jn = n @ J
        lam = 1.0 / float(Jn @ np.linalg.solve(self.arm.mass_matrix(q), Jn))
        F_e = (self.wall.k_e * x_n + self.wall.b_e * v_n) if self.contact else 0.0
        return dict(q1=q[0], q2=q[1], dq1=dq[0], dq2=dq[1], x_n=x_n, v_n=v_n, x_tan=float(t @ p),
                    v_tan=float(t @ v), F_e=F_e, Lambda_n=lam)

    def step(self, tau, h: float) -> None:
        """Hold ``tau`` over ``[time, time + h)``, locating contact changes."""
        tau = np.asarray(tau, dtype=float)
        self.y, self.contact, events = hold_through_contact(
            lambda contact: self._rhs(tau, contact), self._gap, self.y, self.contact, 0.0, h,
            self.rtol, self.atol, t_offset=self.time)
        self.events += len(events)
        self.time += h
