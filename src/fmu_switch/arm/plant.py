"""What every arm's plants share: the independent reference integration, its loop interface, and the pool.

Each arm has its FMU and a scipy integration of the same arm, independent of
the FMU's code path (the tests' cross-check):
:class:`~fmu_switch.arm.planar.plant.ReferenceArm` and
:class:`~fmu_switch.arm.panda.plant.ReferencePanda`. Both hold the torque
over each period with :func:`hold_through_contact` and are
:class:`ReferencePlant` s to the arm loop (:mod:`fmu_switch.arm.loop`:
``start``, ``outputs``, ``step``, ``close``, ``describe``, ``DIVERGED``).
"""

from __future__ import annotations

import contextlib
from pathlib import Path

from scipy.integrate import solve_ivp

from ..errors import FmuError
from ..plant import EXCHANGE_CALLS, exchange_addresses, pool_give, pool_take

__all__ = ["ReferencePlant", "ArmFMUInstance", "hold_through_contact"]


class ArmFMUInstance:
    """An arm's FMU instance as the arm loop and its compiled stretch see it, and its pool life.

    The compiled stretch (:class:`~fmu_switch.arm.loop.CompiledStretch`)
    steps the instance through :meth:`native_context` and reports back with
    :meth:`advanced_to` and :meth:`call_failed`; ``borrowed`` (the planar arm's
    and the Panda's) is :meth:`pooled`.

    Between runs the process's pool (``fmu_switch.plant.pool_take`` /
    ``pool_give``, shared with the 1-DOF plants, with its bound on idle
    instances) keeps the instance, its loaded library and bound calls:
    :meth:`close` (the arm loop's, at the run's end) terminates and resets it
    (``fmi2Reset`` / ``fmi3Reset``: every variable back to its start value)
    instead of freeing it. An instance whose run saw a failed FMI call is
    freed, not kept; a file changed on disk (size, mtime, inode) is opened
    anew. A subclass has ``_fmu`` (fmpy's object, None once freed), ``_in``
    and ``_out`` (the value references of its torques and outputs), ``_set``
    (its set call), ``_t0``, sets ``_failed`` when an FMI call fails
    (``_failure(exc)``), and gives ``_free()``.
    """

    _v2 = True             # FMI 2 (else 3)
    _keep = False          # close() resets the instance for the next run (borrowed)
    _idle = False          # reset by close(), ready for the next start
    _failed = False        # an FMI call failed in this run: the instance is freed, not reset

    @staticmethod
    @contextlib.contextmanager
    def pooled(path: Path, tag: tuple, make, configure):
        """An instance of the FMU file ``path`` from the pool (``configure(plant)``) or new (``make()``), handed back after the block.

        Parameters
        ----------
        path : Path
            The FMU file.
        tag : tuple
            What else tells its instances apart (the arm, the interface).
        make : callable
            ``make() -> plant``: a new instance (it names a missing file).
        configure : callable
            ``configure(plant)``: a pooled instance set for this run.

        Yields
        ------
        ArmFMUInstance
        """
        try:
            st = path.stat()
            key = (str(path.resolve()), (st.st_size, st.st_mtime_ns, st.st_ino), *tag)
        except OSError:
            key = None                              # make() names the missing file
        plant = None if key is None else pool_take(key)
        if plant is None:
            plant = make()
        else:
            try:
                configure(plant)
            except BaseException:                   # a bad value for the run: the instance is not lost
                plant._free()
                raise
        plant._keep = key is not None
        try:
            yield plant
        finally:
            if plant._fmu is not None and plant._keep and plant._idle:
                pool_give(key, plant)               # reset by close(): ready for the next run
            elif plant._fmu is not None:
                plant._free()

    def native_context(self, U, Y, h: float):
        """The exchange's C context of this started instance: torques from ``U``, outputs into ``Y``.

        Parameters
        ----------
        U : numpy.ndarray
            ``(n + 1, joints)`` C-contiguous: the torques of each sample (written by the law).
        Y : numpy.ndarray
            ``(n + 1, outputs)`` C-contiguous: the outputs of each row.
        h : float
            Sample period [s]; sample k is stepped from ``t0 + k h``.

        Returns
        -------
        fmu_switch.fastpath.AdvanceContext
        """
        import ctypes

        from ..fastpath import AdvanceContext, address
        version = 2 if self._v2 else 3
        set_fn, step_fn, get_fn = exchange_addresses(self._fmu.dll, version)     # fmpy's handle: no second one
        n_in, n_out = len(self._in), len(self._out)
        self._vr_in_c = (ctypes.c_uint32 * n_in)(*self._in)        # kept alive with the instance
        self._vr_out_c = (ctypes.c_uint32 * n_out)(*self._out)
        return AdvanceContext(self._fmu.component, set_fn, step_fn, get_fn, ctypes.addressof(self._vr_in_c),
                              ctypes.addressof(self._vr_out_c), n_out, address(U), address(Y),
                              self._t0, float(h), version, -1, n_out, n_in, n_in)

    def step(self, tau, h: float) -> None:
        """Hold ``tau`` over ``[t_k, t_k + h)``, ``t_k = t0 + k h`` from the count of steps (never accumulated).

        Raises
        ------
        FmuError
            With the FMU's message (e.g. the arm reached a singularity).
        """
        if self.time != self._t0 + self._k * h:    # set from outside (an FMU state restored): count from there
            self._t0, self._k = self.time, 0
        t_k = self._t0 + self._k * h
        try:
            self._set(self._in, [float(a) for a in tau])
            self._period(t_k, h)
        except FmuError:
            raise
        except Exception as exc:
            raise FmuError(self._failure(exc)) from None
        self.advanced_to(self._k + 1, h)

    def _period(self, t_k: float, h: float) -> None:
        """The FMU over one period with the torques set: its Co-Simulation step."""
        self._fmu.doStep(currentCommunicationPoint=t_k, communicationStepSize=h)

    def advanced_to(self, k: int, h: float) -> None:
        """The instance has been stepped ``k`` times from ``t0`` (by its ``step`` or the compiled stretch)."""
        self._k = int(k)
        self.time = self._t0 + self._k * h

    def call_failed(self, which: int, status: int) -> FmuError:
        """The error of a failed FMI call of the compiled stretch, worded as the plant's ``step``'s.

        Parameters
        ----------
        which : int
            The context's ``failed``: 0 get, 1 set, 2 step, 3 the step asked to terminate.
        status : int
            The call's FMI status.

        Returns
        -------
        FmuError
            Raised by the caller; its context is fmpy's exception for the call, as from ``step``.
        """
        from fmpy.fmi1 import FMICallException
        set_name, step_name, get_name = EXCHANGE_CALLS[2 if self._v2 else 3]
        names = (get_name, set_name, step_name, step_name)
        try:
            raise FMICallException(names[which if 0 <= which < 4 else 2], int(status))
        except FMICallException as exc:
            error = FmuError(self._failure(exc))
            error.__context__ = exc
            return error

    def close(self) -> None:
        """Terminate and free the instance, or reset it for the next run when it is borrowed."""
        if self._fmu is None:
            return
        if self._idle:             # an idle instance leaving the pool (evicted, or at exit)
            self._free()
            return
        if self._keep and not self._failed:
            try:
                self._fmu.terminate()
                self._fmu.reset()
                self._idle = True
                return
            except Exception:      # an instance that does not reset is freed
                pass
        self._free()


class ReferencePlant:
    """The part of the loop's plant interface a scipy reference integration writes once.

    A subclass sets ``MODEL_NAME`` and ``DIVERGED`` and gives ``outputs()``
    and ``step(tau, h)``; its clock is ``time``.
    """

    #: the plant's name in a result's attrs
    MODEL_NAME = "reference (scipy)"
    #: a distance ``abs(x_n)`` beyond this [m] ends a run as diverged
    DIVERGED = 1e3
    time = 0.0

    def describe(self) -> dict:
        """Model name (no FMU behind it), for a result's attrs."""
        return {"model_name": self.MODEL_NAME, "fmi_version": None, "guid": None, "fmu": None}

    def start(self, t0: float = 0.0) -> None:
        """Set the clock to ``t0``.

        Parameters
        ----------
        t0 : float
            Start time [s].
        """
        self.time = t0

    def close(self) -> None:
        """Nothing to release."""


def hold_through_contact(rhs_for, gap, y, contact: bool, t: float, t_end: float, rtol: float,
                         atol: float, t_offset: float = 0.0):
    """Integrate an arm with its torque held over ``[t, t_end]``, locating each contact change.

    The independent reference of the arms' FMUs (scipy's DOP853 with the gap
    as a terminal event, restarted in the other mode at each crossing), shared
    by the planar arm and the Panda.

    Parameters
    ----------
    rhs_for : callable
        ``rhs_for(contact) -> f(t, y)``, the right-hand side in that mode.
    gap : callable
        ``gap(y)``: x_n, positive in contact.
    y : numpy.ndarray
        The state at ``t``.
    contact : bool
        The mode at ``t``.
    t, t_end : float
        The interval [s].
    rtol, atol : float
        Tolerances of the integration.
    t_offset : float
        Added to times in messages (a caller integrating in local time).

    Returns
    -------
    (numpy.ndarray, bool, list of float)
        The state and mode at ``t_end`` and the times of the contact changes.

    Raises
    ------
    FmuError
        When the integration fails.
    """
    events = []
    while t_end - t > 1e-15 * max(1.0, abs(t_end)):
        def event(_t, state):
            return gap(state)
        event.terminal = True
        event.direction = -1.0 if contact else 1.0
        sol = solve_ivp(rhs_for(contact), (t, t_end), y, method="DOP853", rtol=rtol, atol=atol, events=event)
        if sol.status == -1:
            raise FmuError(f"reference integration failed at t = {t_offset + t}: {sol.message}")
        if sol.status == 1 and sol.t_events[0].size:
            t = float(sol.t_events[0][0])
            y = sol.y_events[0][0]
            contact = not contact
            events.append(t_offset + t)
        else:
            y = sol.y[:, -1]
            t = t_end
    return y, contact, events
