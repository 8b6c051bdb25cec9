"""Parameter sets and scenario files.

Every physical quantity is a float in SI units. Names follow the paper:
manipulator ``M, b`` (1), wall ``k_e, b_e`` (2), compliant wrist
``M_t, k_t, b_t`` (15), controller ``M_a, k_p, k_d, k_f, b_f`` (3) with wall
estimates ``ke_hat, be_hat`` (4), initial state ``x0, v0, x_t0, v_t0``.

A :class:`Scenario` bundles them with the controller rate, the run length and
the motion-force profile. Scenarios are TOML files; the package ships the
paper's three (``paper-fig2``, ``paper-fig3``, ``paper-fig5``). Any parameter
can be overridden by its flat name (``{"b_f": 9000}``), as ``--set b_f=9000``
does on the command line.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
import numbers
import sys
from dataclasses import dataclass, field, fields, replace
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from ._cache import remember
from .errors import ParameterError, ScenarioError

__all__ = [
    "read_scenario_document",
    "Manipulator",
    "Environment",
    "Wrist",
    "Controller",
    "InitialState",
    "Scenario",
    "load_scenario",
    "scenario_names",
    "parse_assignment",
    "parse_number",
    "PARAMETER_NAMES",
    "check_number",
    "is_finite_number",
    "reduced_wall",
    "wall_estimates",
]


def is_finite_number(value: Any) -> bool:
    """True for a finite real number (``int``, ``float``, numpy scalar), not ``bool``, not text.

    The predicate behind :func:`check_number`, for readers of files (scenario,
    profile, sweep) that raise their own error with the file and the key.

    Parameters
    ----------
    value : object
        The value to test.

    Returns
    -------
    bool
    """
    return (not isinstance(value, bool) and isinstance(value, numbers.Real)
            and math.isfinite(float(value)))


def check_number(name: str, value: Any, *, lo: float | None = None, lo_open: bool = True,
                 hi: float | None = None, hi_open: bool = False) -> float:
    """Return ``value`` as a finite float, or raise :class:`ParameterError`.

    The one check of a number given to the library: a real number (``int``,
    ``float`` or a numpy scalar; not ``bool``, not text: text is parsed by
    :func:`parse_number` where a command line gives it), finite, within the
    bounds.

    Parameters
    ----------
    name : str
        The parameter, named in the error.
    value : object
        The value to check.
    lo, hi : float, optional
        Bounds.
    lo_open, hi_open : bool
        Whether the bound itself is excluded (default ``> lo`` and ``<= hi``).

    Returns
    -------
    float

    Raises
    ------
    ParameterError
        Naming ``name``, the value and the allowed range.
    """
    allowed = "a finite number"
    if lo is not None:
        allowed += f" {'>' if lo_open else '>='} {lo:g}"
    if hi is not None:
        allowed += f"{' and' if lo is not None else ''} {'<' if hi_open else '<='} {hi:g}"
    if not is_finite_number(value):
        raise ParameterError(name, value, allowed)
    v = float(value)
    if lo is not None and (v <= lo if lo_open else v < lo):
        raise ParameterError(name, value, allowed)
    if hi is not None and (v >= hi if hi_open else v > hi):
        raise ParameterError(name, value, allowed)
    return v


def _positive(obj, *names):
    for n in names:
        object.__setattr__(obj, n, check_number(n, getattr(obj, n), lo=0.0))


def _nonnegative(obj, *names):
    for n in names:
        object.__setattr__(obj, n, check_number(n, getattr(obj, n), lo=0.0, lo_open=False))


def _finite(obj, *names):
    for n in names:
        object.__setattr__(obj, n, check_number(n, getattr(obj, n)))


@dataclass(frozen=True, slots=True)
class Manipulator:
    """The contact degree of freedom of the manipulator, eq. (1)."""

    #: equivalent mass [kg], > 0
    M: float = 1.0
    #: viscous joint friction [N s/m], >= 0 (the paper's examples use 0)
    b: float = 0.0

    def __post_init__(self):
        _positive(self, "M")
        _nonnegative(self, "b")


@dataclass(frozen=True, slots=True)
class Environment:
    """Kelvin-Voigt wall at x = 0, eq. (2)."""

    #: wall stiffness [N/m], > 0
    k_e: float = 1e6
    #: wall damping [N s/m], > 0
    b_e: float = 10.0

    def __post_init__(self):
        _positive(self, "k_e", "b_e")


@dataclass(frozen=True, slots=True)
class Wrist:
    """Compliant wrist between arm and end-effector, eq. (15)."""

    #: end-effector (tip) mass [kg], > 0
    M_t: float = 0.05
    #: wrist stiffness [N/m], > 0
    k_t: float = 5e4
    #: wrist damping [N s/m], >= 0
    b_t: float = 171.0

    def __post_init__(self):
        _positive(self, "M_t", "k_t")
        _nonnegative(self, "b_t")


@dataclass(frozen=True, slots=True)
class Controller:
    """Gains of the switched motion-force controller, eq. (3a)/(3b).

    ``ke_hat`` and ``be_hat`` are the wall estimates of (4); ``None`` means
    exact: ``k_e, b_e`` for a rigid manipulator, the reduced wall
    ``k̄_e, b̄_e`` of (18) for one with a compliant wrist (19).
    """

    #: estimated manipulator mass [kg], > 0
    M_a: float = 0.8
    #: proportional motion gain [N/m], > 0
    k_p: float = 4000.0
    #: derivative motion gain [N s/m], > 0
    k_d: float = 80.0
    #: proportional force gain [-], >= 0
    k_f: float = 1.0
    #: damping in contact [N s/m], >= 0
    b_f: float = 5.0
    #: estimate of the wall stiffness used in (4) [N/m], > 0, or None for exact
    ke_hat: float | None = None
    #: estimate of the wall damping used in (4) [N s/m], > 0, or None for exact
    be_hat: float | None = None

    def __post_init__(self):
        _positive(self, "M_a", "k_p", "k_d")
        _nonnegative(self, "k_f", "b_f")
        for n in ("ke_hat", "be_hat"):
            if getattr(self, n) is not None:
                _positive(self, n)


@dataclass(frozen=True, slots=True)
class InitialState:
    """Initial state of the plant; tip defaults to the arm when not given."""

    #: initial manipulator position [m]
    x0: float = -0.01
    #: initial manipulator velocity [m/s]
    v0: float = 0.0
    #: initial tip position [m] (compliant wrist), None: same as x0
    x_t0: float | None = None
    #: initial tip velocity [m/s] (compliant wrist), None: same as v0
    v_t0: float | None = None

    def __post_init__(self):
        _finite(self, "x0", "v0")
        for n in ("x_t0", "v_t0"):
            if getattr(self, n) is not None:
                _finite(self, n)


_GROUPS = {
    "manipulator": Manipulator,
    "environment": Environment,
    "wrist": Wrist,
    "controller": Controller,
    "initial": InitialState,
}

#: flat parameter name -> scenario group that owns it
PARAMETER_NAMES: dict[str, str] = {
    f.name: group for group, cls in _GROUPS.items() for f in fields(cls)
}
_RUN_FIELDS = {"rate": (0.0, True), "t_end": (0.0, True), "t0": (None, None)}


@dataclass(frozen=True, slots=True)
class Scenario:
    """A complete study: plant, wall, optional wrist, controller, run settings.

    Parameters
    ----------
    name : str
        Scenario name, e.g. ``"paper-fig2"``.
    manipulator, environment, controller, initial
        Parameter groups.
    wrist : Wrist or None
        The compliant wrist of (15); ``None`` for the rigid manipulator (1).
    rate : float
        Controller sampling rate [Hz], > 0.
    t0, t_end : float
        Start and end time of a run [s].
    profile : dict
        The motion-force profile as read from the file (see ``trajectory``).
    description : str
        One paragraph saying what the scenario is.
    """

    name: str = "custom"
    manipulator: Manipulator = field(default_factory=Manipulator)
    environment: Environment = field(default_factory=Environment)
    controller: Controller = field(default_factory=Controller)
    initial: InitialState = field(default_factory=InitialState)
    wrist: Wrist | None = None
    rate: float = 100_000.0
    t0: float = 0.0
    t_end: float = 0.4
    profile: Mapping[str, Any] = field(default_factory=dict)
    description: str = ""

    def __post_init__(self):
        object.__setattr__(self, "rate", check_number("rate", self.rate, lo=0.0))
        object.__setattr__(self, "t0", check_number("t0", self.t0))
        object.__setattr__(self, "t_end", check_number("t_end", self.t_end, lo=self.t0))

    @property
    def compliant(self) -> bool:
        """True when the manipulator has a compliant wrist (15)."""
        return self.wrist is not None

    def parameters(self) -> dict[str, float | None]:
        """All parameters as one flat dict of the paper's names."""
        out: dict[str, float | None] = {}
        for group in _GROUPS:
            obj = getattr(self, group)
            if obj is not None:
                out.update(dataclasses.asdict(obj))
        out.update(rate=self.rate, t0=self.t0, t_end=self.t_end)
        return out

    def with_overrides(self, overrides: Mapping[str, Any] | None = None, **kw) -> "Scenario":
        """Return a copy with parameters replaced by flat name.

        Parameters
        ----------
        overrides : mapping, optional
            ``{"b_f": 9000, "rate": 20000}``; keyword arguments are merged in.

        Raises
        ------
        ParameterError
            For an unknown name or a value out of range. Setting a wrist
            parameter on a rigid scenario adds a default wrist.
        """
        items = dict(overrides or {}, **kw)
        changes: dict[str, dict[str, Any]] = {}
        run: dict[str, Any] = {}
        for name, value in items.items():
            if name in _RUN_FIELDS:
                run[name] = value
            elif name in PARAMETER_NAMES:
                changes.setdefault(PARAMETER_NAMES[name], {})[name] = value
            else:
                raise ParameterError(name, value, "one of " + ", ".join(
                    sorted([*PARAMETER_NAMES, *_RUN_FIELDS])))
        new = {}
        for group, vals in changes.items():
            current = getattr(self, group)
            if current is None:  # wrist on a rigid scenario
                current = _GROUPS[group]()
            new[group] = replace(current, **vals)
        return replace(self, **new, **run)


def _group_from_table(group: str, table: Any, source: str):
    cls = _GROUPS[group]
    if not isinstance(table, dict):
        raise ScenarioError(f"{source}: [{group}] must be a table, found {type(table).__name__}")
    known = {f.name for f in fields(cls)}
    for key in table:
        if key not in known:
            raise ScenarioError(
                f"{source}: unknown key `{key}` in [{group}]; allowed: {', '.join(sorted(known))}")
    try:
        return cls(**table)
    except ParameterError as exc:      # name the file and the table the value came from
        raise ParameterError(exc.name, exc.value, exc.allowed, where=f"{source} [{group}]") from None


def scenario_from_dict(doc: Mapping[str, Any], source: str = "<scenario>") -> Scenario:
    """Build a :class:`Scenario` from a parsed TOML document.

    Raises
    ------
    ScenarioError
        For unknown keys or tables.
    ParameterError
        For a value out of range.
    """
    allowed_top = {"name", "description", "simulation", "profile", *_GROUPS}
    arm = next((k for k in ("arm", "robot") if isinstance(doc.get(k), Mapping)), None)
    if arm is not None:      # an arm's scenario given where a 1-DOF one is read: say what it is and what to do
        raise ScenarioError(
            f"{source}: an arm scenario (its [{arm}] table) where a 1-DOF scenario is needed; "
            "fmu_switch.simulate, analyze, design, stability_map and the commands simulate, analyze, "
            "design, map, certify and sweep take it; the arm's 1-DOF model at its contact point "
            "(M = Lambda_n) is load_arm_scenario(...).one_dof() (fmu_switch.arm, for [arm] and [robot] alike); "
            "an arm's controller has no FMU export (export-controller, export-loop, export-modelica)")
    for key in doc:
        if key not in allowed_top:
            raise ScenarioError(f"{source}: unknown key `{key}`; allowed: {', '.join(sorted(allowed_top))}")
    kw: dict[str, Any] = {}
    for group in _GROUPS:
        if group in doc:
            kw[group] = _group_from_table(group, doc[group], source)
    sim = doc.get("simulation", {})
    for key in sim:
        if key not in _RUN_FIELDS:
            raise ScenarioError(
                f"{source}: unknown key `{key}` in [simulation]; allowed: {', '.join(_RUN_FIELDS)}")
    kw.update(sim)
    profile = doc.get("profile", {})
    if not isinstance(profile, dict):
        raise ScenarioError(f"{source}: [profile] must be a table")
    try:
        return Scenario(name=str(doc.get("name", Path(source).stem)),
                        description=str(doc.get("description", "")), profile=profile, **kw)
    except ParameterError as exc:
        if exc.where is not None:
            raise
        raise ParameterError(exc.name, exc.value, exc.allowed, where=f"{source} [simulation]") from None


def scenario_names() -> list[str]:
    """Names of the scenarios shipped with the package."""
    return list(_shipped_names())


@functools.lru_cache(maxsize=1)
def _shipped_names() -> tuple:
    """Listed once: the package's files do not change under a running process."""
    folder = resources.files("fmu_switch") / "scenarios"
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml")))


def load_scenario(scenario: str | Path | Scenario, *, overrides: Mapping[str, Any] | None = None) -> Scenario:
    """Load a shipped scenario by name, or a TOML file by path.

    Parameters
    ----------
    scenario : str, Path or Scenario
        ``"paper-fig2"``, or a path to a ``.toml`` file; a Scenario is passed through.
    overrides : mapping, optional
        Flat parameter overrides applied after loading.

    Raises
    ------
    ScenarioError
        Unknown name, unreadable file, TOML syntax error (with its line).
    ParameterError
        Unknown parameter or value out of range; one that came in ``overrides``
        says so (``overrides['b_f']: parameter ...``).
    """
    if not isinstance(scenario, Scenario):
        text, source = _scenario_text(scenario)
        built = _LOADED.get((text, source))           # a Scenario is frozen: one object serves every call
        if built is None:
            built = remember(_LOADED, (text, source), scenario_from_dict(_parsed(text, source), source), 64)
        scenario = built
    if not overrides:
        return scenario
    try:
        return scenario.with_overrides(overrides)
    except ParameterError as exc:           # name where the value came in: the caller's overrides
        if exc.where is None and exc.name in overrides:
            raise ParameterError(exc.name, exc.value, exc.allowed, where=f"overrides[{exc.name!r}]") from None
        raise


def read_scenario_document(name_or_path: str | Path, names: list[str] | None = None,
                           kind: str = "scenario") -> tuple[dict, str]:
    """The parsed TOML of a shipped scenario (by name) or of a scenario file (by path).

    Shared by every scenario loader (the 1-DOF one, the arms').

    Parameters
    ----------
    name_or_path : str or Path
        A shipped name or a ``.toml`` path.
    names : list of str, optional
        The shipped names this loader knows; default all (:func:`scenario_names`).
    kind : str
        What the messages call it (``"scenario"``, ``"arm scenario"``).

    Returns
    -------
    (dict, str)
        The document and its source (for messages).

    Raises
    ------
    ScenarioError
        Unknown name, unreadable file, TOML syntax error (with its line).
    """
    text, source = _scenario_text(name_or_path, names, kind)
    return copy.deepcopy(_parsed(text, source)), source      # the caller's to change


def _scenario_text(name_or_path, names: list[str] | None = None, kind: str = "scenario") -> tuple[str, str]:
    """The text of a shipped scenario or a scenario file, and its source (for messages)."""
    names = scenario_names() if names is None else names
    s = str(name_or_path)
    if s in names:
        return (resources.files("fmu_switch") / "scenarios" / f"{s}.toml").read_text(encoding="utf-8"), f"{s}.toml"
    path = Path(s)
    if not (path.suffix == ".toml" or path.exists()):
        raise ScenarioError(f"unknown {kind} {s!r}; expected one of {', '.join(names)} "
                            "or a path to a .toml file")
    try:
        return path.read_text(encoding="utf-8"), str(path)
    except OSError as exc:
        raise ScenarioError(f"cannot read scenario file {path}: {exc.strerror}") from None


def _parsed(text: str, source: str) -> dict:
    """The TOML document of ``text``, parsed once (not to be changed: :func:`read_scenario_document` copies it)."""
    doc = _PARSED.get(text)
    if doc is None:
        try:
            doc = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ScenarioError(f"{source}: TOML syntax error: {exc}") from None
        remember(_PARSED, text, doc, 64)
    return doc


#: parsed scenario documents by their text (a file changed on disk is parsed anew)
_PARSED: dict = {}
#: scenarios loaded, by text and source (load_scenario)
_LOADED: dict = {}


def parse_assignment(text: str, names=None) -> tuple[str, float]:
    """Parse ``"name=value"`` as given to ``--set``.

    Parameters
    ----------
    text : str
        ``"b_f=9000"``.
    names : iterable of str, optional
        The parameter names allowed (an arm scenario's); default the 1-DOF
        scenario's. ``rate``, ``t_end`` and ``t0`` are always allowed.

    Returns
    -------
    (str, float)

    Raises
    ------
    ParameterError
        When the text has no ``=``, the name is unknown or the value is not a finite number.
    """
    if "=" not in text:
        raise ParameterError(text, text, "the form name=value")
    name, _, raw = text.partition("=")
    name, raw = name.strip(), raw.strip()
    allowed = set(PARAMETER_NAMES) if names is None else set(names)
    if name not in allowed and name not in _RUN_FIELDS:
        raise ParameterError(name, raw, "a parameter name, one of " + ", ".join(sorted({*allowed, *_RUN_FIELDS})))
    return name, parse_number(name, raw)


def parse_number(name: str, text: str) -> float:
    """Parse a finite number given as text for parameter ``name``.

    Parameters
    ----------
    name : str
        The parameter, named in the error.
    text : str
        The number as text.

    Raises
    ------
    ParameterError
        When ``text`` is not a number or not finite.
    """
    try:
        value = float(text)
    except ValueError:
        raise ParameterError(name, text, "a finite number") from None
    if not math.isfinite(value):
        raise ParameterError(name, text, "a finite number")
    return value


def reduced_wall(environment: Environment, wrist: Wrist) -> tuple[float, float]:
    """Wall stiffness and damping seen by the arm through a compliant wrist.

    .. math:: \\bar k_e = k_t \\frac{k_e}{k_t + k_e}, \\quad
              \\bar b_e = b_t \\frac{k_e}{k_t + k_e}      \\qquad (18)

    Parameters
    ----------
    environment : Environment
        The wall (2).
    wrist : Wrist
        The compliant wrist (15).

    Returns
    -------
    (k_bar, b_bar) : tuple of float
        [N/m], [N s/m].
    """
    ratio = environment.k_e / (wrist.k_t + environment.k_e)  # (18)
    return wrist.k_t * ratio, wrist.b_t * ratio


def wall_estimates(scenario: Scenario) -> tuple[float, float]:
    """The ``(ke_hat, be_hat)`` used in (4) (or (19) with a wrist).

    An estimate left ``None`` is exact: the wall (2) itself for a rigid
    manipulator, the reduced wall (18) with a compliant wrist.

    Parameters
    ----------
    scenario : Scenario
    """
    if scenario.wrist is None:
        k, b = scenario.environment.k_e, scenario.environment.b_e
    else:
        k, b = reduced_wall(scenario.environment, scenario.wrist)
    c = scenario.controller
    return (k if c.ke_hat is None else c.ke_hat), (b if c.be_hat is None else c.be_hat)
