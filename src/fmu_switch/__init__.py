"""fmu_switch: switched position-force tracking control of a manipulator
against a stiff wall (Heck, Saccon, van de Wouw, Nijmeijer).

Certify a design with Theorem 1 (``analyze``, ``design``, ``certify`` for a
box of uncertain parameters), co-simulate it at
a fixed controller rate against a plant FMU (``simulate``), and reproduce the
paper's figures (``reproduce``).
"""

from ._lazy import lazy_exports
from .errors import (AnalysisError, FmuCallError, FmuError, FmuSwitchError, FmuSwitchWarning, ParameterError,
                     ScenarioError, SweepFileError)
from .params import (Controller, Environment, InitialState, Manipulator, Scenario, Wrist,
                     load_scenario, scenario_names)

def _installed_version() -> str:
    """The version pip installed (pyproject.toml's), read from the package metadata."""
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("fmu_switch")
    except PackageNotFoundError:     # a source tree on sys.path without an install
        return "0+unknown"


__version__ = _installed_version()

__all__ = [
    "AnalysisError", "FmuCallError", "FmuError", "FmuSwitchError", "FmuSwitchWarning", "ParameterError",
    "ScenarioError", "SweepFileError",
    "Controller", "Environment", "InitialState", "Manipulator", "Scenario", "Wrist",
    "load_scenario", "scenario_names", "__version__",
]

# The rest of the API is loaded on first use: fmpy, python-control, pandas and
# matplotlib take about a second to import, which `fmu-switch --help` or a
# parameter check should not pay.
_LAZY = {
    "stability": ("StabilityResult", "theorem1", "numerical_lambda", "certify", "BoxCertificate"),
    "design_point": ("analyze", "design", "stability_map"),
    "simulation": ("simulate",),
    "cosim": ("run",),
    "plant": ("PlantFMU",),
    "interface": ("reference_fmu", "parse_mapping", "plant_start_values"),
    "controller": ("SwitchedController",),
    "measurement": ("MeasurementModel",),
    "status": ("RunStatus", "Fault"),
    "trajectory": ("Trajectory", "build_trajectory", "trajectory_for"),
    "metrics": ("run_metrics", "RunMetrics"),
    "results": ("save_result", "load_result"),
    "plots": ("plot_run", "plot_runs", "phase_portrait", "plot_stability_map", "plot_sweep_map",
              "plot_rates"),
    "reproduction": ("reproduce",),
    "sweep": ("run_sweep", "sweep_report", "load_sweep", "load_table"),
    "controller_fmu": ("build_controller_fmu",),
    "container": ("build_loop",),
}
_LAZY_NAMES = {name: module for module, names in _LAZY.items() for name in names}
__all__ += list(_LAZY_NAMES)


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
