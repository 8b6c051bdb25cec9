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
    "FmuSwitchWarning",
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
    """

    def __init__(self, name, value, allowed):
        self.name, self.value, self.allowed = name, value, allowed
        super().__init__(f"parameter `{name}` = {value!r} is not allowed; expected {allowed}")


class ScenarioError(FmuSwitchError, ValueError):
    """A scenario or profile file cannot be read or is inconsistent."""


class AnalysisError(FmuSwitchError, ValueError):
    """The stability analysis does not apply to these parameters (e.g. K2 <= K1)."""


class FmuError(FmuSwitchError, RuntimeError):
    """An FMU could not be loaded, or one of its functions failed."""


class FmuSwitchWarning(UserWarning):
    """Something the user should know that does not stop the work (e.g. an FMU
    that lacks parameters of the scenario)."""
