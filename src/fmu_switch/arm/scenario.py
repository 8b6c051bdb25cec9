"""Arm scenarios: one reader for every arm's TOML file; the table that names the arm picks its model.

An arm scenario file has the 1-DOF tables ``[environment]``, ``[controller]``
(without ``M_a``: the estimate is ``mass_scale * Lambda_hat_n(q)``),
``[simulation]`` and ``[profile]``, read by the 1-DOF reader
(``fmu_switch.params.scenario_from_dict``, the same checks and
messages), ``[operational]`` and ``[initial]``, and one table that names
the arm (:data:`ARM_TABLES`):

* ``[arm]``: the 2-link planar arm, with ``[wall]`` (theta_n, d_w):
  :class:`~fmu_switch.arm.planar.scenario.PlanarScenario`;
* ``[robot]``: the 7-joint Panda, with ``[surface]`` (normal, point):
  :class:`~fmu_switch.arm.panda.scenario.PandaScenario`.

Each arm's scenario class reads its own tables (``OWN_TABLES``,
:meth:`ArmScenario.from_tables`); the Panda's module is imported only for a
``[robot]`` file (pinocchio is needed only to build the robot).
Along the normal every arm is the paper's 1-DOF with ``M = Lambda_n(q)``:
:meth:`ArmScenario.one_dof`.
"""

from __future__ import annotations

import functools
import importlib
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any, ClassVar, Mapping

import numpy as np

from ..errors import ParameterError, ScenarioError
from ..params import (Controller, Environment, InitialState, Manipulator, Scenario, check_number,
                      read_scenario_document, scenario_from_dict)

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["ArmScenario", "ARM_TABLES", "COMMON_TABLES", "load_arm_scenario", "arm_scenario_from_dict", "arm_scenario_names",
           "arm_table", "is_arm_scenario", "replace_flat", "arm_table_of"]

#: the table that names an arm -> the module that reads that arm's own tables
ARM_TABLES = {"arm": "planar", "robot": "panda"}
#: the tables every arm scenario may have beside its arm's own
COMMON_TABLES = frozenset({"name", "description", "environment", "controller", "operational", "initial",
                           "simulation", "profile"})


@dataclass(frozen=True)
class ArmScenario:
    """What every arm scenario has: the normal's law and approach, the run settings; a base class.

    A subclass adds its arm and contact plane and gives :meth:`plane`,
    :meth:`contact_joints`, :meth:`along_normal` and :meth:`parameters`;
    :meth:`one_dof` and :meth:`with_overrides` are written here once.

    Attributes
    ----------
    name, description : str
    controller : fmu_switch.params.Controller
        ``k_p, k_d, k_f, b_f`` (and ``ke_hat, be_hat``) of (3a)/(3b) along the
        normal; ``M_a`` is replaced by ``mass_scale * Lambda_hat_n(q)``.
    mass_scale : float
        The controller's model masses and inertias relative to the arm's (> 0).
    x0, v0 : float
        Initial tool point along the normal [m] and its velocity [m/s].
    rate, t0, t_end : float
    profile : dict
    """

    name: str = "custom-arm"
    description: str = ""
    controller: Controller = field(default_factory=Controller)
    mass_scale: float = 1.0
    x0: float = -0.005
    v0: float = 0.0
    rate: float = 10_000.0
    t0: float = 0.0
    t_end: float = 0.4
    profile: Mapping[str, Any] = field(default_factory=dict)

    #: the table of a scenario file that names this arm (:data:`ARM_TABLES`)
    TABLE: ClassVar[str] = ""
    #: the arm's joints (its results' columns ``q1`` .. ``qn``)
    JOINTS: ClassVar[int] = 0
    #: the arm's own tables of a scenario file, beside ``COMMON_TABLES``
    OWN_TABLES: ClassVar[frozenset] = frozenset()
    #: flat parameter name -> the part of the scenario that owns it (``"own"``: a field of its own)
    PARAMETERS: ClassVar[Mapping[str, str]] = {}

    def __init_subclass__(cls, *, table: str = "", own_tables=(), joints: int = 0, **kw):
        super().__init_subclass__(**kw)
        cls.TABLE, cls.OWN_TABLES, cls.JOINTS = table, frozenset(own_tables), int(joints)

    def __post_init__(self):
        object.__setattr__(self, "mass_scale", check_number("mass_scale", self.mass_scale, lo=0.0))
        for n in ("x0", "v0", "t0"):
            object.__setattr__(self, n, check_number(n, getattr(self, n)))
        object.__setattr__(self, "rate", check_number("rate", self.rate, lo=0.0))
        object.__setattr__(self, "t_end", check_number("t_end", self.t_end, lo=self.t0))
        self.check()

    def check(self) -> None:
        """The arm's own checks (after the common ones); raises ParameterError."""

    @classmethod
    def from_tables(cls, doc: Mapping[str, Any], one: Scenario, source: str, *, name: str,
                    description: str) -> "ArmScenario":
        """The arm's scenario from a parsed file whose common tables are read (by :func:`arm_scenario_from_dict`).

        Parameters
        ----------
        doc : mapping
            The parsed file.
        one : fmu_switch.params.Scenario
            Its 1-DOF tables, read.
        source : str
            The file, for messages.
        name, description : str
            The scenario's.

        Raises
        ------
        ScenarioError
            For an unknown key.
        ParameterError
            For a value out of range.
        """
        raise NotImplementedError

    # ------------------------------------------------------ what the arm gives
    def plane(self):
        """The contact plane (:class:`~fmu_switch.arm.model.ContactPlane`)."""
        raise NotImplementedError

    def contact_joints(self) -> np.ndarray:
        """The configuration where the profile first meets the plane (``x_n = 0``) [rad]."""
        raise NotImplementedError

    def along_normal(self, q) -> tuple[str, float, float]:
        """``(label, Lambda_n, b)`` at ``q``: a name for the configuration, the normal's inertia [kg] and friction [N s/m].

        Parameters
        ----------
        q : numpy.ndarray
            Joint angles [rad].
        """
        raise NotImplementedError

    def normal_terms(self, q) -> dict[str, float]:
        """What the arm is along the normal at ``q``: ``Lambda_n`` [kg] and the arm's own terms.

        Parameters
        ----------
        q : numpy.ndarray
            Joint angles [rad].
        """
        raise NotImplementedError

    def parameters(self) -> dict[str, Any]:
        """Every flat parameter name and value (what :meth:`with_overrides` takes)."""
        raise NotImplementedError

    # -------------------------------------------------------- written once
    def contact_time(self) -> float:
        """Start of the first intended contact window [s] (``t0`` without a profile)."""
        segs = self.profile.get("segments", []) if self.profile else []
        for s in segs:
            if s.get("mode") == "contact":
                prev = segs[segs.index(s) - 1]
                return float(prev["t"][-1])
        return self.t0

    def one_dof(self, q=None) -> Scenario:
        """The paper's 1-DOF scenario of this arm at ``q`` (default: where the profile meets the plane).

        ``M = Lambda_n(q)``, ``b`` the joint friction seen along the normal,
        ``M_a = mass_scale * Lambda_n(q)``, the same plane, gains, rate and
        profile: what Theorem 1 and :func:`fmu_switch.cosim.simulate` read.

        Parameters
        ----------
        q : array_like, optional
            Joint angles [rad].
        """
        q = self.contact_joints() if q is None else np.asarray(q, dtype=float)
        label, lam, b = self.along_normal(q)
        plane = self.plane()
        return Scenario(name=f"{self.name}@{label}", manipulator=Manipulator(M=lam, b=b),
                        environment=Environment(k_e=plane.k_e, b_e=plane.b_e),
                        controller=replace(self.controller, M_a=self.mass_scale * lam),
                        initial=InitialState(x0=self.x0, v0=self.v0), rate=self.rate, t0=self.t0,
                        t_end=self.t_end, profile=self.profile, description=self.description)

    def with_overrides(self, overrides: Mapping[str, Any] | None = None, **kw) -> "ArmScenario":
        """A copy with parameters replaced by flat name (``{"b_f": 9000, "mass_scale": 0.5}``).

        Parameters
        ----------
        overrides : mapping, optional
            Flat name -> value (:attr:`PARAMETERS`).
        **kw
            More of them.

        Raises
        ------
        ParameterError
            For an unknown name (the message lists the allowed ones) or a value out of range.
        """
        return replace_flat(self, {**(overrides or {}), **kw}, self.PARAMETERS)


def replace_flat(obj, overrides: Mapping[str, Any], owners: Mapping[str, str]):
    """A copy of a scenario dataclass with parameters replaced by flat name.

    ``owners`` maps each name to the field that holds it (``"arm"``,
    ``"controller"``, ...) or ``"own"`` for a field of ``obj`` itself.

    Parameters
    ----------
    obj : dataclass instance
        The scenario.
    overrides : mapping
        Flat name -> value.
    owners : mapping
        Flat name -> owning part.

    Raises
    ------
    ParameterError
        For an unknown name (the message lists the allowed ones) or a value out of range.
    """
    groups: dict[str, dict[str, Any]] = {}
    for k, v in overrides.items():
        if k not in owners:
            raise ParameterError(k, v, "one of " + ", ".join(sorted(owners)))
        groups.setdefault(owners[k], {})[k] = v
    own = groups.pop("own", {})
    return replace(obj, **{part: replace(getattr(obj, part), **vals) for part, vals in groups.items()}, **own)


def arm_table_of(doc, key: str, allowed, source: str) -> dict:
    """Table ``[key]`` of a scenario document, its keys checked against ``allowed`` (a copy).

    Parameters
    ----------
    doc : mapping
        The parsed file.
    key : str
        The table.
    allowed : set of str
        Its keys.
    source : str
        The file, for messages.

    Raises
    ------
    ScenarioError
        For a value that is not a table, or an unknown key.
    """
    t = doc.get(key, {})
    if not isinstance(t, dict):
        raise ScenarioError(f"{source}: [{key}] must be a table")
    for k in t:
        if k not in allowed:
            raise ScenarioError(f"{source}: unknown key `{k}` in [{key}]; allowed: {', '.join(sorted(allowed))}")
    return dict(t)


def _scenario_class(table: str):
    return importlib.import_module(f".{ARM_TABLES[table]}.scenario", __package__).SCENARIO


def arm_scenario_from_dict(doc: Mapping[str, Any], source: str = "<arm scenario>") -> ArmScenario:
    """Build an arm's scenario from a parsed TOML document: its ``[arm]`` or ``[robot]`` table picks the arm.

    Parameters
    ----------
    doc : mapping
        The parsed file.
    source : str
        Its name, for messages.

    Returns
    -------
    ArmScenario
        A :class:`~fmu_switch.arm.planar.scenario.PlanarScenario` (also for a
        file without either table: the planar arm's defaults) or a
        :class:`~fmu_switch.arm.panda.scenario.PandaScenario`.

    Raises
    ------
    ScenarioError
        For both arm tables, unknown tables or keys, or ``M_a`` in ``[controller]``.
    ParameterError
        For a value out of range.
    """
    named = [t for t in ARM_TABLES if t in doc]
    if len(named) > 1:
        raise ScenarioError(f"{source}: one arm per scenario: [{named[0]}] or [{named[1]}], not both")
    cls = _scenario_class(named[0] if named else "arm")
    allowed = COMMON_TABLES | cls.OWN_TABLES
    for k in doc:
        if k not in allowed:
            raise ScenarioError(f"{source}: unknown key `{k}`; allowed: {', '.join(sorted(allowed))}")
    ctrl = doc.get("controller", {})
    if isinstance(ctrl, dict) and "M_a" in ctrl:
        raise ScenarioError(f"{source}: `M_a` in [controller] is not used by an arm: the estimate is "
                            "mass_scale * Lambda_hat_n(q); set [operational] mass_scale instead")
    # the 1-DOF tables through the 1-DOF reader (same checks, same messages)
    one = scenario_from_dict({k: doc[k] for k in ("environment", "controller", "simulation", "profile")
                              if k in doc}, source)
    return cls.from_tables(doc, one, source, name=str(doc.get("name", Path(source).stem)),
                              description=str(doc.get("description", "")))


def arm_scenario_names() -> list[str]:
    """Names of the arm scenarios shipped with the package (files with an ``[arm]`` or ``[robot]`` table)."""
    return sorted(_shipped_arm_tables())


@functools.lru_cache(maxsize=1)
def _shipped_arm_tables() -> dict:
    """Read once: the package's files do not change under a running process."""
    folder = resources.files("fmu_switch") / "scenarios"
    out = {}
    for p in folder.iterdir():
        if p.name.endswith(".toml"):
            text = "\n" + p.read_text(encoding="utf-8")
            table = next((t for t in ARM_TABLES if f"\n[{t}]" in text), None)
            if table is not None:
                out[p.name[:-5]] = table
    return out


def arm_table(scenario) -> str | None:
    """The table that names the arm of a scenario (``"arm"``, ``"robot"``), or None for another scenario.

    Parameters
    ----------
    scenario : str, Path, ArmScenario or other
        A scenario, a shipped name, or a path to a TOML file.

    Returns
    -------
    str or None
        None also for a file that does not parse (the 1-DOF loader then says why).
    """
    if isinstance(scenario, ArmScenario):
        return scenario.TABLE
    if not isinstance(scenario, (str, Path)):
        return None
    shipped = _shipped_arm_tables().get(str(scenario))
    if shipped is not None:
        return shipped
    path = Path(scenario)
    if not path.is_file():
        return None
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return None
    return next((t for t in ARM_TABLES if t in doc), None)


def is_arm_scenario(scenario) -> bool:
    """Whether :func:`arm_table` finds an arm (of any kind) for ``scenario``: for a master that dispatches.

    Parameters
    ----------
    scenario : object
        As :func:`arm_table` takes it.
    """
    return arm_table(scenario) is not None


def load_arm_scenario(scenario: str | Path | ArmScenario, *, overrides: Mapping[str, Any] | None = None,
                      rate: float | None = None, t_end: float | None = None) -> ArmScenario:
    """Load a shipped arm scenario by name (``"planar-press"``, ``"panda-press"``) or a TOML file by path.

    Parameters
    ----------
    scenario : str, Path or ArmScenario
        A name, a path, or a scenario (passed through).
    overrides : mapping, optional
        Flat parameter overrides (the scenario's ``PARAMETERS``).
    rate, t_end : float, optional
        Override the scenario's (as ``overrides`` would).

    Returns
    -------
    ArmScenario

    Raises
    ------
    ScenarioError
        Unknown name, unreadable file, TOML syntax error.
    ParameterError
        Unknown parameter or value out of range.
    """
    if not isinstance(scenario, ArmScenario):
        doc, source = read_scenario_document(scenario, arm_scenario_names(), "arm scenario")
        scenario = arm_scenario_from_dict(doc, source)
    ov = dict(overrides or {})
    if rate is not None:
        ov["rate"] = rate
    if t_end is not None:
        ov["t_end"] = t_end
    return scenario.with_overrides(ov) if ov else scenario
