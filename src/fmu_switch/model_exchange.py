"""Model Exchange plants: integrate an ME FMU over each controller period.

A plant that comes as Model Exchange only (OpenModelica's default
``buildModelFMU``, Dymola without its co-simulation option) has no
``doStep``: the master integrates it. :class:`ModelExchangeStepper` gives it
the ``step(component, t, h, flag) -> status`` of a Co-Simulation FMU, so the
fixed-rate master of :mod:`fmu_switch.cosim` drives both alike (same columns,
same sampling: F_c held over ``[t_k, t_k + h)``).

Over each period the continuous states are integrated by CVode (BDF, the
SUNDIALS build that ships with fmpy, :class:`fmpy.sundials.CVodeSolver`)
with the FMU's event indicators as root functions, and the FMI event
protocol is followed (FMI 2.0 section 3.2.2, FMI 3.0 section 3.1):

* state events: a sign change of an event indicator, located by CVode's root
  finding;
* time events: the ``nextEventTime`` the FMU announces, which the
  integration does not step past;
* step events: ``completedIntegratorStep`` asking for event mode;
* input events: the held F_c jumps at every sample; CVode is restarted there,
  and an event iteration runs when the jump flips an event indicator;
* event iteration: ``newDiscreteStates`` (FMI 2) / ``updateDiscreteStates``
  (FMI 3) until no new discrete states are needed, then back to
  continuous-time mode with the states re-read when the FMU changed them;
* ``terminateSimulation`` from any of these ends the run as "terminated".

Tolerances: ``rtol`` relative, ``rtol * nominal`` absolute per state (the
FMU's nominals), as fmpy's own simulation does.
"""

from __future__ import annotations

import ctypes

import numpy as np

__all__ = ["ModelExchangeStepper", "DEFAULT_RTOL"]

#: relative tolerance of the integration of a Model Exchange plant
DEFAULT_RTOL = 1e-8
#: most event iterations at one instant before the run is stopped
MAX_EVENT_ITERATIONS = 1000
#: FMI status codes used here
_OK, _DISCARD, _ERROR = 0, 2, 3


class _NoInput:
    """The master sets F_c itself; CVodeSolver's input hook does nothing."""

    def apply(self, time):
        return None


class ModelExchangeStepper:
    """The integration of one initialised Model Exchange FMU, period by period.

    Parameters
    ----------
    fmu : fmpy.fmi2.FMU2Model or fmpy.fmi3.FMU3Model
        The instance, after ``exitInitializationMode``.
    fmi_version : {2, 3}
        FMI version of the FMU.
    nx, nz : int
        Numbers of continuous states and event indicators.
    t0 : float
        Start time [s].
    rtol : float
        Relative tolerance of CVode.
    atol : float, optional
        Absolute tolerance of every state; default ``rtol`` times the state's
        nominal (as fmpy does), which is loose for states far below their
        nominal (a contact deflection of micrometres against a nominal of 1 m).
    log : list of str, optional
        Where a failure of the integration is written (the plant's FMU log).

    Attributes
    ----------
    terminated : bool
        The FMU asked to stop (``terminateSimulation``).
    time : float
        Time the FMU is at [s].
    events : int
        Event iterations so far (state, time, step and input events).
    error : str or None
        What failed, when :meth:`step` returned Error.
    """

    def __init__(self, fmu, fmi_version: int, nx: int, nz: int, t0: float, rtol: float = DEFAULT_RTOL,
                 log: list | None = None, atol: float | None = None):
        from fmpy.sundials import CVodeSolver

        self.fmu, self.fmi_version, self.nx, self.nz = fmu, fmi_version, nx, nz
        self.terminated = False
        self.events = 0
        self.error = None
        self.log = log if log is not None else []
        self.time = t0
        self._next_event = None
        self._callback_error = None
        self.solver = None
        self._z = np.zeros(max(nz, 1))
        self._z_ptr = self._z.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
        self._event_iteration()              # the event iteration that ends initialisation
        if self.terminated:                  # the FMU asked to stop before the first period
            return
        self.fmu.enterContinuousTimeMode()
        if fmi_version == 2:
            get_dx, get_x, set_x = fmu.getDerivatives, fmu.getContinuousStates, fmu.setContinuousStates
        else:
            get_dx = fmu.getContinuousStateDerivatives
            get_x, set_x = fmu.getContinuousStates, fmu.setContinuousStates
        g = self._guard
        self.solver = CVodeSolver(
            nx=nx, nz=nz, get_x=g(get_x), set_x=g(set_x), get_dx=g(get_dx), get_z=g(fmu.getEventIndicators),
            get_nominals=g(self._scale(fmu.getNominalsOfContinuousStates, rtol, atol)), set_time=g(fmu.setTime),
            input=_NoInput(), startTime=t0, relativeTolerance=rtol)
        self._set_stop = _stop_time_function()
        self._z_prev = self._indicators()

    @staticmethod
    def _scale(get_nominals, rtol, atol):
        """CVodeSolver sets each absolute tolerance to rtol times a 'nominal': give atol / rtol."""
        if atol is None:
            return get_nominals

        def nominals(ptr, n):
            for i in range(n):
                ptr[i] = atol / rtol
        return nominals

    def _guard(self, fn):
        """An FMI call made by CVode's callbacks: an exception is kept, not printed by ctypes.

        CVode cannot be told from fmpy's callbacks that a call failed; the
        first exception is kept and raised after the CVode call returns, so
        the run ends naming the FMI function and its status.
        """
        def call(*args):
            if self._callback_error is not None:
                return None
            try:
                return fn(*args)
            except Exception as exc:
                self._callback_error = exc
                return None
        return call

    def _raise_callback_error(self) -> None:
        exc, self._callback_error = self._callback_error, None
        if exc is not None:
            raise exc

    # -- FMI event protocol ----------------------------------------------
    def _indicators(self) -> np.ndarray:
        if self.nz == 0:
            return self._z[:0].copy()
        self.fmu.getEventIndicators(self._z_ptr, self.nz)
        return self._z[: self.nz].copy()

    def _event_iteration(self) -> None:
        """newDiscreteStates / updateDiscreteStates until done; terminateSimulation noted."""
        update = self.fmu.newDiscreteStates if self.fmi_version == 2 else self.fmu.updateDiscreteStates
        for _ in range(MAX_EVENT_ITERATIONS):
            needed, terminate, _, _, next_defined, next_time = update()
            if terminate:
                self.terminated = True
                break
            if not needed:
                break
        else:
            raise RuntimeError(f"more than {MAX_EVENT_ITERATIONS} event iterations at t = {self.time:.9g} s: "
                               "the FMU keeps asking for new discrete states")
        self._next_event = next_time if next_defined else None

    def _handle_event(self, t: float) -> None:
        self.fmu.enterEventMode()
        self.events += 1
        self._event_iteration()
        if self.terminated:
            return
        self.fmu.enterContinuousTimeMode()
        self.solver.reset(t)                 # states (possibly re-initialised) re-read
        self._raise_callback_error()

    # -- one period ------------------------------------------------------
    def step(self, component, t, h, no_set_prior=1) -> int:
        """Integrate over ``[t, t + h)`` with the inputs as set; the FMI status of the period.

        Parameters
        ----------
        component : object
            Unused (the FMU instance is known); the signature of ``doStep``.
        t, h : float or ctypes.c_double
            Start of the period and its length [s].
        no_set_prior : int
            Unused; the signature of ``doStep``.

        Returns
        -------
        int
            0 (OK); 2 (Discard) when the FMU asked to stop inside the period,
            its time then at the request (``terminated`` is True); 3
            (Error) when an FMI call or the integration failed.
        """
        t = float(getattr(t, "value", t))
        h = float(getattr(h, "value", h))
        t_end = t + h
        eps = 1e-12 * max(1.0, abs(t_end))        # rounding of t0 + k h against t + h
        if self.terminated:
            return _DISCARD
        try:
            self.fmu.setTime(t)
            self.time = t
            self.solver.reset(t)                  # the held input jumped at t: restart the BDF history
            self._raise_callback_error()
            if self._next_event is not None and self._next_event <= t + eps:
                self._handle_event(t)             # a time event due now (at the period's start)
                if self.terminated:
                    return _DISCARD
            z = self._indicators()
            if np.any(np.signbit(z) != np.signbit(self._z_prev)):
                self._handle_event(t)             # input event: the jump flipped an indicator
                if self.terminated:
                    return _DISCARD
            while t < t_end - eps:
                target = t_end
                if self._next_event is not None and self._next_event < t_end - eps:
                    target = self._next_event     # never integrate past a time event
                self._set_stop(self.solver.cvode_mem, target)      # nor evaluate the FMU past it
                _, roots, t_ret = self.solver.step(t, target)
                self._raise_callback_error()
                state_event = bool(np.any(roots))
                self.fmu.setTime(t_ret)
                time_event = self._next_event is not None and t_ret >= self._next_event - eps
                step_event, terminate = self.fmu.completedIntegratorStep()
                t = t_ret
                self.time = t
                if terminate:
                    self.terminated = True
                    return _DISCARD
                if state_event or time_event or step_event:
                    self._handle_event(t)
                    if self.terminated:
                        return _DISCARD
            if self._next_event is not None and self._next_event <= t_end + eps:
                self._handle_event(t)             # an event at the end of the period: outputs after it
                if self.terminated:
                    return _DISCARD
            self.time = t_end
            self._z_prev = self._indicators()
            return _OK
        except Exception as exc:              # an FMI call (fmpy raises) or CVode failed
            self.error = f"Model Exchange integration from t = {t:.9g} s failed: {type(exc).__name__}: {exc}"
            self.log.append(f"[Error] {self.error}")
            status = getattr(exc, "status", _ERROR)
            return int(status) if isinstance(status, int) and status > 1 else _ERROR


def _stop_time_function():
    """CVodeSetStopTime of the SUNDIALS library that fmpy ships (fmpy itself does not bind it)."""
    from fmpy.sundials.libraries import sundials_cvode
    fn = sundials_cvode.CVodeSetStopTime
    fn.argtypes, fn.restype = [ctypes.c_void_p, ctypes.c_double], ctypes.c_int
    return fn
