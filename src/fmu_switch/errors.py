"""Exceptions of fmu_switch.

One base class, :class:`FmuSwitchError`; each subclass also inherits the
builtin a caller expects (``ValueError`` for bad input, ``RuntimeError`` for a
failure while running), so ``except ValueError`` keeps working.
"""

__all__ = [
    "FmuSwitchError",
    "ParameterError",
    "ScenarioError",
    "AnalysisError",
    "FmuError",
    "FmuCallError",
    "SspError",
    "SweepFileError",
    "FMI_STATUS",
    "FmuSwitchWarning",
    "ModelicaExportError",
    "ExporterUnavailableError",
    "Interrupted",
]


class FmuSwitchError(Exception):
    """Base class of every error raised by fmu_switch."""


class ParameterError(FmuSwitchError, ValueError):
    """A parameter is unknown, not a number, or outside its allowed range.

    Parameters
    ----------
    name : str
        The parameter's name, as in the paper (``"b_f"``).
    value : object
        The offending value.
    allowed : str
        The allowed range, e.g. ``"> 0"``.
    where : str, optional
        Where the value came from (``"t1.toml [controller]"``), put first in the message.
    """

    def __init__(self, name, value, allowed, *, where: str | None = None):
        self.name, self.value, self.allowed, self.where = name, value, allowed, where
        text = f"parameter `{name}` = {value!r} is not allowed; expected {allowed}"
        super().__init__(f"{where}: {text}" if where else text)

    def __reduce__(self):
        # rebuilt from its fields, not its message, when it crosses a process (a Dask worker's error)
        return _rebuild, (type(self), (self.name, self.value, self.allowed), {"where": self.where})


class ScenarioError(FmuSwitchError, ValueError):
    """A scenario or profile file cannot be read or is inconsistent."""


class AnalysisError(FmuSwitchError, ValueError):
    """The stability analysis does not apply to these parameters (e.g. K2 <= K1)."""


class SweepFileError(ScenarioError):
    """A sweep file cannot be read or is inconsistent (a :class:`ScenarioError`)."""


class FmuError(FmuSwitchError, RuntimeError):
    """An FMU could not be loaded, or one of its functions failed."""


class SspError(FmuSwitchError, ValueError):
    """An SSP archive (System Structure and Parameterization 1.0) cannot be used: not a zip, a
    schema violation, a missing FMU or parameter file, a connection to an unknown connector, an
    unknown component (:mod:`fmu_switch.ssp`)."""


#: names of the FMI status codes, by value
FMI_STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")


class FmuCallError(FmuError):
    """An FMI function returned Discard, Error or Fatal.

    Attributes
    ----------
    function : str
        The FMI function, e.g. ``"fmi2DoStep"``.
    status : int
        Its return status (2 Discard, 3 Error, 4 Fatal).
    time : float or None
        Simulation time of the call [s].
    log : list of str
        The FMU's log messages up to the failure.
    status_name : str
        ``"Discard"``, ``"Error"``, ``"Fatal"`` (or ``"illegal status N"``).
    """

    def __init__(self, function: str, status: int, time: float | None, log: list[str]):
        self.function, self.status, self.time, self.log = function, status, time, list(log)
        label = FMI_STATUS[status] if 0 <= status < len(FMI_STATUS) else f"illegal status {status}"
        self.status_name = label
        at = "" if time is None else f" at t = {time:.9g} s"
        tail = f"; FMU log: {' | '.join(self.log[-5:])}" if self.log else ""
        super().__init__(f"{function} returned {label}{at}{tail}")

    def __reduce__(self):
        return _rebuild, (type(self), (self.function, self.status, self.time, self.log), {})


class ModelicaExportError(FmuSwitchError, ValueError):
    """A Modelica model cannot be exported as an FMU (fmu_switch.modelica.exporter).

    Attributes
    ----------
    construct : str
        What is refused (``"syntax"``, ``"unknown class"``, ``"unbalanced model"``,
        ``"sample()"``, ``"external function"``, ``"array"``, ...).
    file : str
        The Modelica file, ``""`` if unknown.
    line : int
        Its line (1-based), 0 if unknown.
    """

    def __init__(self, message: str, construct: str = "", file: str = "", line: int = 0):
        self.construct, self.file, self.line = construct, file, line
        where = f"{file}:{line}: " if file and line else (f"{file}: " if file else "")
        self.message = message
        super().__init__(f"{where}{message}")

    def __reduce__(self):
        return _rebuild, (type(self), (self.message, self.construct, self.file, self.line), {})


class ExporterUnavailableError(FmuSwitchError, RuntimeError):
    """The Modelica exporter's own environment (Python >= 3.12 with the pinned
    ``modelica``) or a C compiler is missing; the message says what and how to get it."""


class Interrupted(KeyboardInterrupt):
    """A command stopped by SIGINT (Ctrl-C) or SIGTERM, with what it kept.

    Parameters
    ----------
    signum : int
        The signal (``signal.SIGINT`` or ``signal.SIGTERM``).
    kept : str
        What was kept and how to go on (``"1,280 of 40,000 runs stored in out/results.sqlite; ..."``).
    """

    def __init__(self, signum: int, kept: str = ""):
        super().__init__(signum, kept)
        self.signum, self.kept = signum, kept


class FmuSwitchWarning(UserWarning):
    """Something the user should know that does not stop the work (e.g. an FMU
    that lacks parameters of the scenario)."""


def _rebuild(cls, args, kwargs):
    """Unpickle an error whose ``__init__`` takes its fields (pickle passes only the message)."""
    return cls(*args, **kwargs)
