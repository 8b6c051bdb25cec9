"""Arm scenarios (``planar-press``): TOML files with an arm, a wall and the 1-DOF tables.

The 1-DOF loader (:func:`fmu_switch.params.load_scenario`) refuses the arm's
tables, so arm scenarios have their own loader here. The tables
``[environment]``, ``[controller]`` (without ``M_a``: the estimate is
``mass_scale * Lambda_hat_n(q)``), ``[simulation]`` and ``[profile]`` mean
what they mean for the 1-DOF scenarios and are read by the same code; the
arm adds::

    [arm]          m1, m2, l1, l2, lc1, lc2, I1, I2, b1, b2, g  (PlanarArm)
    [wall]         theta_n, d_w                                  (ContactPlane)
    [operational]  mass_scale, k_p_t, k_d_t, v_tan_d
    [initial]      x0, v0 (along the normal), x_tan0, elbow (+1 or -1)

The profile is the normal's (4)/(5); tangentially the end effector tracks
``x_tan_d(t) = x_tan0 + v_tan_d (t - t0)``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field, fields, replace
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ...errors import ParameterError, ScenarioError
from ...params import Controller, Environment, InitialState, Manipulator, Scenario, check_number, \
    read_scenario_document, scenario_from_dict
from ..model import PLANE_PARAMETERS_2D, ContactPlane
from .model import ArmState, PlanarArm, effective_damping

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["PlanarScenario", "load_arm_scenario", "arm_scenario_names", "arm_scenario_from_dict",
           "decoupled_wall", "is_arm_scenario", "replace_flat", "PLANAR_PARAMETERS"]


@dataclass(frozen=True)
class PlanarScenario:
    """A planar-arm study: arm, wall, normal law and tangential tracking, run settings.

    Attributes
    ----------
    name, description : str
    arm : PlanarArm
    wall : ContactPlane
        Direction, plane, and ``k_e, b_e`` of (2).
    controller : fmu_switch.params.Controller
        ``k_p, k_d, k_f, b_f`` (and ``ke_hat, be_hat``) of (3a)/(3b) along the
        normal; ``M_a`` is replaced by ``mass_scale * Lambda_hat_n(q)``.
    mass_scale : float
        Controller's model masses and inertias relative to the arm's (> 0).
    k_p_t, k_d_t : float
        Tangential motion gains.
    v_tan_d : float
        Tangential reference speed [m/s].
    x0, v0, x_tan0 : float
        Initial end effector along the normal and tangent [m], [m/s].
    elbow : float
        Elbow branch, sign of ``sin q2`` (+1 or -1).
    rate, t0, t_end : float
    profile : dict
    """

    name: str = "custom-arm"
    description: str = ""
    arm: PlanarArm = field(default_factory=PlanarArm)
    wall: ContactPlane = field(default_factory=lambda: ContactPlane(theta_n=0.0, d_w=0.6))
    controller: Controller = field(default_factory=Controller)
    mass_scale: float = 1.0
    k_p_t: float = 4000.0
    k_d_t: float = 120.0
    v_tan_d: float = 0.0
    x0: float = -0.005
    v0: float = 0.0
    x_tan0: float = 0.0
    elbow: float = 1.0
    rate: float = 100_000.0
    t0: float = 0.0
    t_end: float = 0.4
    profile: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "mass_scale", check_number("mass_scale", self.mass_scale, lo=0.0))
        for n in ("k_p_t", "k_d_t"):
            object.__setattr__(self, n, check_number(n, getattr(self, n), lo=0.0))
        for n in ("v_tan_d", "x0", "v0", "x_tan0", "t0"):
            object.__setattr__(self, n, check_number(n, getattr(self, n)))
        if self.elbow not in (1, -1, 1.0, -1.0):
            raise ParameterError("elbow", self.elbow, "+1 or -1 (the sign of sin q2)")
        object.__setattr__(self, "rate", check_number("rate", self.rate, lo=0.0))
        object.__setattr__(self, "t_end", check_number("t_end", self.t_end, lo=self.t0))
        self.initial_joints()        # refuses an initial point out of reach

    # ------------------------------------------------------------ geometry
    def point(self, x_n: float, x_tan: float) -> np.ndarray:
        """Base-frame position of the wall-frame point ``(x_n, x_tan)``."""
        return (x_n + self.wall.d_w) * self.wall.n + x_tan * self.wall.tangent

    def joints_at(self, x_n: float, x_tan: float) -> np.ndarray:
        """Joint angles with the end effector at ``(x_n, x_tan)`` on the scenario's elbow branch."""
        return self.arm.inverse_kinematics(self.point(x_n, x_tan), self.elbow)

    def initial_joints(self) -> tuple[np.ndarray, np.ndarray]:
        """``(q0, dq0)``: at ``(x0, x_tan0)`` with normal velocity ``v0`` and tangential ``v_tan_d``."""
        q0 = self.joints_at(self.x0, self.x_tan0)
        v = self.v0 * self.wall.n + self.v_tan_d * self.wall.tangent
        return q0, np.linalg.solve(self.arm.jacobian(q0), v)

    def contact_state(self) -> ArmState:
        """The arm at the wall (``x_n = 0``) where the profile first meets it, at rest."""
        t_make = self.contact_time()
        return ArmState.at(self.arm, self.wall,
                           self.joints_at(0.0, self.x_tan0 + self.v_tan_d * (t_make - self.t0)))

    def contact_time(self) -> float:
        """Start of the first intended contact window [s] (``t0`` without a profile)."""
        segs = self.profile.get("segments", []) if self.profile else []
        for s in segs:
            if s.get("mode") == "contact":
                prev = segs[segs.index(s) - 1]
                return float(prev["t"][-1])
        return self.t0

    def one_dof(self, q=None) -> Scenario:
        """The paper's 1-DOF scenario of this arm at configuration ``q`` (default: at the wall).

        ``M = Lambda_n(q)``, ``b`` the joint friction seen along the normal,
        ``M_a = mass_scale * Lambda_n(q)``, the same wall, gains, rate and
        profile: what Theorem 1 and :func:`fmu_switch.cosim.simulate` read.
        """
        s = self.contact_state() if q is None else ArmState.at(self.arm, self.wall, q)
        b = effective_damping(self.arm, self.wall, s.q)
        return Scenario(name=f"{self.name}@q=({s.q[0]:.4g},{s.q[1]:.4g})",
                        manipulator=Manipulator(M=s.Lambda_n, b=max(b, 0.0)),
                        environment=Environment(k_e=self.wall.k_e, b_e=self.wall.b_e),
                        controller=replace(self.controller, M_a=self.mass_scale * s.Lambda_n),
                        initial=InitialState(x0=self.x0, v0=self.v0), rate=self.rate, t0=self.t0,
                        t_end=self.t_end, profile=self.profile, description=self.description)

    def parameters(self) -> dict[str, float]:
        """Every flat parameter name and value (what :meth:`with_overrides` takes)."""
        out = {**self.arm.to_dict(), **self.wall.to_dict(), **dataclasses.asdict(self.controller)}
        for n in _OWN:
            out[n] = getattr(self, n)
        return out

    def with_overrides(self, overrides: Mapping[str, Any] | None = None, **kw) -> "PlanarScenario":
        """A copy with parameters replaced by flat name (``{"b_f": 9000, "q2": ...}``).

        Raises
        ------
        ParameterError
            For an unknown name (the message lists the allowed ones) or a value out of range.
        """
        return replace_flat(self, {**(overrides or {}), **kw}, PLANAR_PARAMETERS)


def replace_flat(obj, overrides: Mapping[str, Any], owners: Mapping[str, str]):
    """A copy of a scenario dataclass with parameters replaced by flat name.

    Shared by the arms' scenarios: ``owners`` maps each name to the field that
    holds it (``"arm"``, ``"controller"``, ...) or ``"own"`` for a field of
    ``obj`` itself.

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


_OWN = ("mass_scale", "k_p_t", "k_d_t", "v_tan_d", "x0", "v0", "x_tan0", "elbow", "rate", "t0", "t_end")
#: flat parameter name -> the part of an PlanarScenario that owns it
PLANAR_PARAMETERS: dict[str, str] = {
    **{f.name: "arm" for f in fields(PlanarArm)}, **{n: "wall" for n in PLANE_PARAMETERS_2D},
    **{f.name: "controller" for f in fields(Controller) if f.name != "M_a"},
    **{n: "own" for n in _OWN},
}
_TABLES = {"name", "description", "arm", "wall", "environment", "controller", "operational",
           "initial", "simulation", "profile"}


def _table(doc, key, allowed, source) -> dict:
    t = doc.get(key, {})
    if not isinstance(t, dict):
        raise ScenarioError(f"{source}: [{key}] must be a table")
    for k in t:
        if k not in allowed:
            raise ScenarioError(f"{source}: unknown key `{k}` in [{key}]; allowed: {', '.join(sorted(allowed))}")
    return dict(t)


def arm_scenario_from_dict(doc: Mapping[str, Any], source: str = "<arm scenario>") -> PlanarScenario:
    """Build an :class:`PlanarScenario` from a parsed TOML document.

    Parameters
    ----------
    doc : mapping
        The parsed file.
    source : str
        Its name, for messages.

    Returns
    -------
    PlanarScenario

    Raises
    ------
    ScenarioError
        For unknown tables or keys, or ``M_a`` in ``[controller]``.
    ParameterError
        For a value out of range.
    """
    for k in doc:
        if k not in _TABLES:
            raise ScenarioError(f"{source}: unknown key `{k}`; allowed: {', '.join(sorted(_TABLES))}")
    ctrl = doc.get("controller", {})
    if isinstance(ctrl, dict) and "M_a" in ctrl:
        raise ScenarioError(f"{source}: `M_a` in [controller] is not used by an arm: the estimate is "
                            "mass_scale * Lambda_hat_n(q); set [operational] mass_scale instead")
    # the 1-DOF tables through the 1-DOF reader (same checks, same messages)
    one = scenario_from_dict({k: doc[k] for k in ("environment", "controller", "simulation", "profile")
                              if k in doc}, source)
    arm = PlanarArm(**_table(doc, "arm", {f.name for f in fields(PlanarArm)}, source))
    w = _table(doc, "wall", {"theta_n", "d_w"}, source)
    wall = ContactPlane(k_e=one.environment.k_e, b_e=one.environment.b_e, **{"theta_n": 0.0, "d_w": 0.6, **w})
    op = _table(doc, "operational", {"mass_scale", "k_p_t", "k_d_t", "v_tan_d"}, source)
    ini = _table(doc, "initial", {"x0", "v0", "x_tan0", "elbow"}, source)
    return PlanarScenario(name=str(doc.get("name", Path(source).stem)),
                       description=str(doc.get("description", "")), arm=arm, wall=wall,
                       controller=one.controller, rate=one.rate, t0=one.t0, t_end=one.t_end,
                       profile=one.profile, **op, **ini)


def arm_scenario_names() -> list[str]:
    """Names of the arm scenarios shipped with the package (files with an ``[arm]`` table)."""
    return list(_shipped_arm_names())


@functools.lru_cache(maxsize=1)
def _shipped_arm_names() -> tuple:
    """Read once: the package's files do not change under a running process."""
    folder = resources.files("fmu_switch") / "scenarios"
    return tuple(sorted(p.name[:-5] for p in folder.iterdir()
                        if p.name.endswith(".toml") and "\n[arm]" in p.read_text(encoding="utf-8")))


def is_arm_scenario(scenario) -> bool:
    """Whether ``scenario`` names an arm scenario (for a master that dispatches).

    Parameters
    ----------
    scenario : str, Path, PlanarScenario or other
        An :class:`PlanarScenario`, a shipped name, or a path to a TOML file.

    Returns
    -------
    bool
        True for an :class:`PlanarScenario`, a shipped arm scenario's name, or a
        readable TOML file with an ``[arm]`` table; False otherwise (also for
        a file that does not parse: the 1-DOF loader then says why).
    """
    if isinstance(scenario, PlanarScenario):
        return True
    if not isinstance(scenario, (str, Path)):
        return False
    if str(scenario) in arm_scenario_names():
        return True
    path = Path(scenario)
    if not path.is_file():
        return False
    try:
        return "arm" in tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False


def load_arm_scenario(scenario: str | Path | PlanarScenario, *,
                      overrides: Mapping[str, Any] | None = None) -> PlanarScenario:
    """Load a shipped arm scenario by name (``"planar-press"``) or a TOML file by path.

    Parameters
    ----------
    scenario : str, Path or PlanarScenario
        A name, a path, or a scenario (passed through).
    overrides : mapping, optional
        Flat parameter overrides (:data:`PLANAR_PARAMETERS`).

    Returns
    -------
    PlanarScenario

    Raises
    ------
    ScenarioError
        Unknown name, unreadable file, TOML syntax error.
    ParameterError
        Unknown parameter or value out of range.
    """
    if not isinstance(scenario, PlanarScenario):
        doc, source = read_scenario_document(scenario, arm_scenario_names(), "arm scenario")
        scenario = arm_scenario_from_dict(doc, source)
    return scenario.with_overrides(overrides) if overrides else scenario


def decoupled_wall(arm: PlanarArm, q, d_offset: float = 0.0) -> ContactPlane:
    """A wall through ``p(q)`` whose normal decouples from its tangent at ``q``.

    The direction ``n`` with ``n^T Lambda^-1 t = 0``: an eigenvector of
    ``J M^-1 J^T``; the one with the smaller ``Lambda_n`` (the lighter
    direction) is returned. ``d_offset`` shifts the wall plane along n.

    Parameters
    ----------
    arm : PlanarArm
    q : array_like
        Configuration [rad].
    d_offset : float
        Shift of the wall plane along n [m].

    Returns
    -------
    ContactPlane
    """
    J = arm.jacobian(q)
    Li = J @ np.linalg.solve(arm.mass_matrix(q), J.T)
    w, V = np.linalg.eigh(Li)
    n = V[:, int(np.argmax(w))]
    theta = math.atan2(n[1], n[0])
    return ContactPlane(theta_n=theta, d_w=float(n @ arm.position(q)) + d_offset)
