"""Which arm a scenario is for, and that arm's loader, master, FMU and parameters.

The package's entry points (``simulate``, sweeps, the pytest plugin) take arm
scenarios beside the 1-DOF ones; they ask :func:`arm_kind` and use what it
returns, whatever the arm. The 7-joint arm's code needs pinocchio, so it is
recognised without being imported (a shipped name or a TOML file with a
``[robot]`` table), and imported only when used.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

from ..errors import ParameterError

__all__ = ["ArmKind", "arm_kind", "names_an_arm"]


@dataclass(frozen=True)
class ArmKind:
    """One kind of arm as the entry points see it: the package under :mod:`fmu_switch.arm` that is it.

    Every arm's package has the same modules and names: ``scenario``
    (its scenario class, whose ``PARAMETERS`` a sweep may vary), ``plant``
    (``PLANT_VARIABLES``: what its plant FMU must have), ``cosim``
    (``simulate``, ``plant_fmu``).

    Attributes
    ----------
    name : str
        ``"planar"`` (:mod:`fmu_switch.arm.planar`) or ``"panda"`` (:mod:`fmu_switch.arm.panda`).
    label : str
        What messages call its plant (``"planar-arm"``).
    table : str
        The table of a scenario file that names it (``"arm"``, ``"robot"``).
    """

    name: str
    label: str
    table: str

    def _import(self, module: str, what: str):
        try:
            return importlib.import_module(f".{self.name}.{module}", __package__)
        except ImportError as exc:
            raise ParameterError("scenario", what, f"a {self.label} scenario needs pinocchio and "
                                 f"example-robot-data (pip install pin example-robot-data): {exc}") from None

    def load(self, scenario, overrides: Mapping[str, Any] | None = None):
        """The scenario object (:func:`fmu_switch.arm.scenario.load_arm_scenario`).

        Parameters
        ----------
        scenario : str, Path or scenario
            Name, TOML path or scenario.
        overrides : mapping, optional
            Flat parameter overrides.
        """
        from .scenario import load_arm_scenario
        return load_arm_scenario(scenario, overrides=overrides)

    def simulate(self, scenario, *, overrides=None, rate=None, t_end=None, fmu=None, pooled: bool = False,
                 interface: str | None = None):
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
        pooled : bool
            Reuse an instance of the FMU from the process's pool, reset between runs (a sweep's).
        interface : {"cs", "me"}, optional
            The FMU interface, where the arm's master drives both (the planar
            arm's); refused by name for an arm whose FMU has Co-Simulation only.

        Raises
        ------
        ParameterError
            ``interface`` given for an arm whose master does not take it.
        """
        import inspect
        run = self._import("cosim", str(scenario)).simulate
        extra = {}
        if interface is not None:
            if "interface" not in inspect.signature(run).parameters:
                raise ParameterError("interface", interface, f"left at its default for a {self.label} scenario "
                                     "(its FMU is driven through Co-Simulation only)")
            extra["interface"] = interface
        return run(scenario, overrides=overrides, rate=rate, t_end=t_end, fmu=fmu, pooled=pooled, **extra)

    def simulate_batch(self, scenarios, *, fmu=None, pooled: bool = False) -> list:
        """Runs of one family (the same rate, t0, t_end) in lockstep where the arm has a batch master, else one by one.

        Parameters
        ----------
        scenarios : sequence of scenario
            This arm's scenarios.
        fmu : path-like, optional
            Another FMU with the arm FMU's variables.
        pooled : bool
            Reuse instances of the FMU from the process's pool, reset between runs.

        Returns
        -------
        list of pandas.DataFrame
            Each its single run's (:meth:`simulate`) bit for bit.
        """
        cosim = self._import("cosim", self.name)
        batch = getattr(cosim, "simulate_batch", None)
        if batch is not None and len(scenarios) > 1:
            return batch(scenarios, fmu=fmu, pooled=pooled)
        return [cosim.simulate(s, fmu=fmu, pooled=pooled) for s in scenarios]

    def law(self, scenario, controller=None):
        """The arm's law for the loop (:class:`~fmu_switch.arm.loop.ArmLaw`).

        Parameters
        ----------
        scenario : ArmScenario
        controller : optional
            The arm's controller (default: the scenario's own).
        """
        return self._import("cosim", str(scenario.name)).law(scenario, controller)

    def fmu(self) -> Path:
        """The arm's reference FMU (the Panda's is built once per process)."""
        return self._import("cosim", self.name).plant_fmu()

    def plant_variables(self) -> tuple[str, ...]:
        """The variables the arm's plant FMU must have (its outputs, then its torque inputs)."""
        return self._import("plant", self.name).PLANT_VARIABLES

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
            raise FmuError(f"{Path(path).name} is not a {self.label} plant: it lacks the variables "
                           f"{', '.join(missing)}")

    def parameters(self) -> tuple[str, ...]:
        """The flat parameter names a sweep may vary (beside ``rate``, ``t_end``, ``t0``)."""
        return tuple(self._import("scenario", self.name).SCENARIO.PARAMETERS)


#: every arm, by the table of a scenario file that names it
_KINDS = {k.table: k for k in (ArmKind("planar", "planar-arm", "arm"), ArmKind("panda", "7-joint-arm", "robot"))}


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
    return any(_has_table(scenario, table) for table in _KINDS)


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
    from .scenario import arm_table
    return _KINDS.get(arm_table(scenario))
