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
