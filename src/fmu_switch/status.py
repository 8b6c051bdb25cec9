"""How a run ended: one vocabulary for the master, the sweep, the plugin and the CLI.

A run's ``df.attrs["status"]`` is a :class:`RunStatus` (a ``str``, so it
compares equal to its value, ``"ok"``, and is written as that in JSON, CSV
and SQLite) and ``df.attrs["fault"]`` the :meth:`Fault.to_dict` of what
stopped it.
"""

from __future__ import annotations

import enum
import math
from dataclasses import asdict, dataclass, field

__all__ = ["RunStatus", "Fault", "FAILED", "diverged", "first_non_finite", "law_failed", "fmu_stopped"]


class RunStatus(str, enum.Enum):
    """How a run ended."""

    #: reached t_end
    OK = "ok"
    #: an FMI call returned Discard, Error or Fatal
    FMU_ERROR = "fmu-error"
    #: the FMU asked the master to stop (FMI 2 fmi2Terminated, FMI 3 terminateSimulation)
    TERMINATED = "terminated"
    #: ``|x|`` beyond the bound, or nan/inf in an output or in F_c
    DIVERGED = "diverged"
    #: (sweeps) the run ended but an output is not finite
    NAN = "nan"
    #: (sweeps) the run's task raised
    ERROR = "error"

    __str__ = str.__str__          # "ok", not "RunStatus.OK", in messages and files
    __format__ = str.__format__


#: statuses of a run that did not give a usable result over its whole time
FAILED = frozenset({RunStatus.FMU_ERROR, RunStatus.TERMINATED, RunStatus.DIVERGED, RunStatus.NAN,
                    RunStatus.ERROR})


@dataclass(frozen=True)
class Fault:
    """What stopped a run, and when.

    Attributes
    ----------
    cause : RunStatus
        ``FMU_ERROR``, ``TERMINATED`` or ``DIVERGED``.
    time : float or None
        Simulation time of the failing call or of the bad value [s].
    function : str or None
        The FMI function (FMU error, termination).
    status : int or None
        Its FMI status (0 OK for a termination request, 2 Discard, 3 Error, 4 Fatal).
    status_name : str or None
        ``"OK"``, ``"Discard"``, ``"Error"``, ``"Fatal"``.
    log : list of str
        The FMU's log up to the fault.
    variable : str or None
        The signal that diverged.
    value : float or None
        Its value.
    """

    cause: RunStatus
    time: float | None = None
    function: str | None = None
    status: int | None = None
    status_name: str | None = None
    log: list = field(default_factory=list)
    variable: str | None = None
    value: float | None = None

    def to_dict(self) -> dict:
        """The fields that apply, as a JSON-ready dict (``cause`` as its string).

        Returns
        -------
        dict
        """
        d = {k: v for k, v in asdict(self).items() if v is not None and not (k == "log" and not v)}
        d["cause"] = self.cause.value
        if self.function is not None:
            d["log"] = list(self.log)
        return d


# How a run stops, as the masters record it (cosim.run and lockstep.run_lockstep
# build their messages and faults here, so that a batch gives each run the
# single run's record word for word).

def diverged(variable: str, value: float, t: float, unit: str = "") -> tuple[str, Fault]:
    """The error message and fault of a signal that left its bounds or is not finite.

    Parameters
    ----------
    variable : str
        ``"x"``, ``"v"``, ``"F_e"``, ``"F_c"`` or a wrist output.
    value : float
        Its value.
    t : float
        Time of the sample [s].
    unit : str
        Shown after the value (``" m"`` for x beyond its bound).

    Returns
    -------
    (str, Fault)
    """
    return (f"{variable} = {value!r}{unit} at t = {t:.9g} s",
            Fault(RunStatus.DIVERGED, t, variable=variable, value=value))


def first_non_finite(v: float, F_e: float, F_c: float, t: float) -> tuple[str, Fault] | None:
    """The first of v, F_e, F_c that is nan or inf, as :func:`diverged`; None if none is.

    Parameters
    ----------
    v, F_e, F_c : float
        The plant's velocity and contact force, the law's output.
    t : float
        Time of the sample [s].

    Returns
    -------
    (str, Fault) or None
        None when only their sum overflowed.
    """
    for name, value in (("v", v), ("F_e", F_e), ("F_c", F_c)):
        if not math.isfinite(value):
            return diverged(name, value, t)
    return None


def law_failed(exc: BaseException, t: float) -> tuple[str, Fault]:
    """The error message and fault of a user's law that raised at ``t``.

    Parameters
    ----------
    exc : Exception
        What it raised.
    t : float
        Time of the sample [s].

    Returns
    -------
    (str, Fault)
    """
    what = f"{type(exc).__name__}: {exc}"
    return (f"the controller raised {what} at t = {t:.9g} s",
            Fault(RunStatus.ERROR, t, function="controller", log=[what]))


def fmu_stopped(exc, stop_function: str, t_k: float) -> tuple[RunStatus, str, Fault]:
    """Status, message and fault of an FMI call that failed or carried a stop request.

    Parameters
    ----------
    exc : FmuCallError
        The failed call (``exc.function == stop_function`` for a stop request).
    stop_function : str
        The plant's name of its stop request (``PlantFMU.function_names[3]``).
    t_k : float
        Start of the step it happened in [s].

    Returns
    -------
    (RunStatus, str, Fault)
    """
    status, error = RunStatus.FMU_ERROR, str(exc)
    if exc.function == stop_function:          # the FMU asked to stop: not an error of the FMU
        status = RunStatus.TERMINATED
        error = f"the FMU asked to stop ({exc.function}) in the step from t = {t_k:.9g} s"
    return status, error, Fault(status, exc.time, function=exc.function, status=exc.status,
                                status_name=exc.status_name, log=list(exc.log))
