"""fmu_switch: switched position-force tracking control of a manipulator
against a stiff wall (Heck, Saccon, van de Wouw, Nijmeijer).

Certify a design with Theorem 1 (``analyze``, ``design``), co-simulate it at
a fixed controller rate against a plant FMU (``simulate``), and reproduce the
paper's figures (``reproduce``).
"""

from .errors import AnalysisError, FmuError, FmuSwitchError, ParameterError, ScenarioError
from .params import (Controller, Environment, InitialState, Manipulator, Scenario, Wrist,
                     load_scenario, scenario_names)

__version__ = "0.1.0"

__all__ = [
    "AnalysisError", "FmuError", "FmuSwitchError", "ParameterError", "ScenarioError",
    "Controller", "Environment", "InitialState", "Manipulator", "Scenario", "Wrist",
    "load_scenario", "scenario_names", "__version__",
]

# ---- analysis API (issue 3: modes.py, stability.py) --------------------------
# Loaded on first use: python-control and pandas take about a second to import.
_ANALYSIS_API = ("analyze", "StabilityResult", "theorem1", "numerical_lambda",
                 "design", "stability_map", "phase_portrait")
__all__ += list(_ANALYSIS_API)


def __getattr__(name):
    if name in _ANALYSIS_API:
        from . import stability
        return getattr(stability, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
