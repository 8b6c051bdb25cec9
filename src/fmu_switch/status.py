"""How a run ended: one vocabulary for the master, the sweep, the plugin and the CLI.

A run's ``df.attrs["status"]`` is a :class:`RunStatus` (a ``str``, so it
compares equal to its value, ``"ok"``, and is written as that in JSON, CSV
and SQLite) and ``df.attrs["fault"]`` the :meth:`Fault.to_dict` of what
stopped it.
"""

from __future__ import annotations

import enum
from dataclasses import asdict, dataclass, field

__all__ = ["RunStatus", "Fault", "FAILED"]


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
