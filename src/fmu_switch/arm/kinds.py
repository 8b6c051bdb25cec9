"""Which arm a scenario is for, and that arm's loader, master, FMU and parameters.

The package's entry points (``simulate``, sweeps, the pytest plugin) take arm
scenarios beside the 1-DOF ones; they ask :func:`arm_kind` and use what it
returns, whatever the arm. The 7-joint arm's code needs pinocchio, so it is
recognised without being imported (a shipped name or a TOML file with a
``[robot]`` table), and imported only when used.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

from ..errors import ParameterError

__all__ = ["ArmKind", "arm_kind", "names_an_arm"]


@dataclass(frozen=True)
class ArmKind:
    """One kind of arm as the entry points see it.

    Attributes
    ----------
    name : str
        ``"planar"`` (2 links, :mod:`fmu_switch.arm.planar`) or ``"panda"``
        (the Panda, :mod:`fmu_switch.arm.panda`).
    """

    name: str

    def _module(self, what: str):
        if self.name == "planar":
            from .planar import cosim, plant, scenario
            return {"cosim": cosim, "scenario": scenario, "plant": plant}
        try:
            from .panda import cosim, scenario
        except ImportError as exc:
            raise ParameterError("scenario", what, "a 7-joint arm scenario needs pinocchio and "
                                 f"example-robot-data (pip install pin example-robot-data): {exc}") from None
        return {"cosim": cosim, "scenario": scenario}

    def load(self, scenario, overrides: Mapping[str, Any] | None = None):
        """The scenario object (``PlanarScenario`` or ``PandaScenario``).

        Parameters
        ----------
        scenario : str, Path or scenario
            Name, TOML path or scenario.
        overrides : mapping, optional
            Flat parameter overrides.
        """
        if self.name == "planar":
            return self._module(str(scenario))["scenario"].load_arm_scenario(scenario, overrides=overrides)
        return self._module(str(scenario))["scenario"].load_panda_scenario(scenario, overrides=overrides)

    def simulate(self, scenario, *, overrides=None, rate=None, t_end=None, fmu=None):
        """Run the arm's master on its FMU (or ``fmu``): a result with the 1-DOF columns along the normal.

        Parameters
        ----------
        scenario : str, Path or scenario
            Name, TOML path or scenario.
        overrides : mapping, optional
            Flat parameter overrides.
        rate, t_end : float, optional
            Override the scenario's.
        fmu : path-like, optional
            Another FMU with the arm FMU's variables.
        """
        if self.name == "planar":
            return self._module(str(scenario))["cosim"].simulate_planar(scenario, overrides=overrides, rate=rate,
                                                            t_end=t_end, fmu=fmu)
        return self._module(str(scenario))["cosim"].simulate_panda(scenario, overrides=overrides, rate=rate,
                                                                   t_end=t_end, fmu=fmu)

    def fmu(self) -> Path:
        """The arm's reference FMU (the Panda's is built once per process)."""
        if self.name == "planar":
            return self._module("planar")["plant"].planar_arm_fmu()
        return self._module("panda")["cosim"].panda_fmu()

    def plant_variables(self) -> tuple[str, ...]:
        """The variables the arm's plant FMU must have (its outputs, then its torque inputs)."""
        if self.name == "planar":
            from .planar.plant import PLANT_VARIABLES
            return PLANT_VARIABLES
        from .panda.plant import PLANT_VARIABLES as PANDA_VARIABLES
        return PANDA_VARIABLES

    def check_plant(self, path) -> None:
        """Refuse, naming what is missing, an FMU that is not this arm's plant (before any run).

        Parameters
        ----------
        path : path-like

        Raises
        ------
        FmuError
        """
        from fmpy import read_model_description

        from ..errors import FmuError
        try:
            names = {v.name for v in read_model_description(str(path)).modelVariables}
        except Exception as exc:
            raise FmuError(f"{path}: cannot read modelDescription.xml: {exc}") from None
        missing = [n for n in self.plant_variables() if n not in names]
        if missing:
            arm = "planar-arm" if self.name == "planar" else "7-joint-arm"
            raise FmuError(f"{Path(path).name} is not a {arm} plant: it lacks the variables {', '.join(missing)}")

    def parameters(self) -> tuple[str, ...]:
        """The flat parameter names a sweep may vary (beside ``rate``, ``t_end``, ``t0``)."""
        if self.name == "planar":
            from .planar.scenario import PLANAR_PARAMETERS
            return tuple(PLANAR_PARAMETERS)
        return tuple(self._module("panda")["scenario"].PANDA_PARAMETERS)


_PLANAR, _PANDA = ArmKind("planar"), ArmKind("panda")


def _has_table(scenario, table: str) -> bool:
    """A shipped scenario name, or a TOML path, whose file has ``[table]``."""
    if not isinstance(scenario, (str, Path)):
        return False
    shipped = resources.files("fmu_switch") / "scenarios" / f"{scenario}.toml"
    path = shipped if shipped.is_file() else Path(scenario)
    try:
        text = path.read_text(encoding="utf-8") if path.is_file() else ""
    except (OSError, UnicodeDecodeError):
        return False
    return f"\n[{table}]" in "\n" + text


def names_an_arm(scenario: str | Path) -> bool:
    """Whether a shipped name or TOML path is an arm scenario, read from the file's tables alone.

    Imports none of the arms' code (``fmu-switch --help`` lists the scenarios with it).

    Parameters
    ----------
    scenario : str or Path
    """
    return _has_table(scenario, "arm") or _has_table(scenario, "robot")


def arm_kind(scenario) -> ArmKind | None:
    """The arm a scenario is for, or None for a 1-DOF scenario.

    Parameters
    ----------
    scenario : str, Path, scenario object or other
        A shipped name (``"planar-press"``, ``"panda-press"``), a TOML path,
        or a scenario object.

    Returns
    -------
    ArmKind or None
    """
    from .planar.scenario import is_arm_scenario
    if is_arm_scenario(scenario):
        return _PLANAR
    if type(scenario).__name__ == "PandaScenario" or _has_table(scenario, "robot"):
        return _PANDA
    return None
