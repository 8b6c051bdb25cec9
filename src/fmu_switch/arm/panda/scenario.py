"""7-DOF arm scenarios (``panda-press``): a TOML file with a robot, a surface and the 1-DOF tables.

The tables ``[environment]``, ``[controller]`` (without ``M_a``: the
estimate is ``mass_scale * Lambda_n(q)``), ``[simulation]`` and ``[profile]``
mean what they mean for the 1-DOF scenarios and are read by the same code
(``fmu_switch.params.scenario_from_dict``); the 7-DOF arm adds::

    [robot]        model = "panda", g, b (viscous joint friction), finger
    [surface]      normal (3-vector into the surface), point (where the tool meets it)
    [operational]  mass_scale, omega_t, zeta_t, k_null, d_null
    [initial]      x0, v0 (along the normal)

The tool starts at ``point + x0 n`` with the hand pointing down (the
orientation of :data:`~fmu_switch.arm.panda.model.Q_READY`), joints by
IK from the ready pose; the profile is the normal's (4)/(5); tangentially
and in orientation the tool holds ``point`` and the start orientation.
(The table is ``[robot]``, not the planar arm's ``[arm]``, so that
:func:`fmu_switch.arm.planar.scenario.arm_scenario_names` does not list this file.)
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ...errors import ParameterError, ScenarioError
from ...params import (Controller, Environment, InitialState, Manipulator, Scenario, check_number,
                       read_scenario_document, scenario_from_dict)
from ..planar.scenario import _table, replace_flat
from ..model import ContactPlane
from .model import Q_READY, Panda

__all__ = ["PandaScenario", "load_panda_scenario", "panda_scenario_names", "PANDA_PARAMETERS"]


@dataclass(frozen=True)
class PandaScenario:
    """A 7-DOF press: robot, surface, the normal's law and the other directions' tracking.

    Attributes
    ----------
    name, description : str
    g, b, finger : float
        Gravity [m/s^2], viscous joint friction [N m s/rad], finger opening [m].
    normal : tuple
        Unit normal into the surface.
    point : tuple
        Where the tool meets the surface [m] (base frame); the plane is
        ``n . p = n . point``.
    k_e, b_e : float
        The surface (2).
    controller : fmu_switch.params.Controller
    mass_scale, omega_t, zeta_t, k_null, d_null : float
        As for :class:`~fmu_switch.arm.panda.controller.PandaController`.
    x0, v0 : float
        Initial tool point along the normal [m] and its velocity [m/s].
    rate, t0, t_end : float
    profile : dict
    """

    name: str = "custom-panda"
    description: str = ""
    g: float = 9.81
    b: float = 0.0
    finger: float = 0.0
    normal: tuple = (0.0, 0.0, -1.0)
    point: tuple = (0.5, 0.0, 0.3)
    k_e: float = 1e6
    b_e: float = 10.0
    controller: Controller = field(default_factory=Controller)
    mass_scale: float = 1.0
    omega_t: float = 60.0
    zeta_t: float = 1.0
    k_null: float = 10.0
    d_null: float = 2.0
    x0: float = -0.005
    v0: float = 0.0
    rate: float = 10_000.0
    t0: float = 0.0
    t_end: float = 0.4
    profile: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        for n_ in ("mass_scale", "omega_t", "zeta_t", "rate"):
            object.__setattr__(self, n_, check_number(n_, getattr(self, n_), lo=0.0))
        for n_ in ("k_null", "d_null", "b"):
            object.__setattr__(self, n_, check_number(n_, getattr(self, n_), lo=0.0, lo_open=False))
        for n_ in ("g", "x0", "v0", "t0"):
            object.__setattr__(self, n_, check_number(n_, getattr(self, n_)))
        object.__setattr__(self, "t_end", check_number("t_end", self.t_end, lo=self.t0))
        p = np.asarray(self.point, dtype=float).ravel()
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ParameterError("point", self.point, "a finite 3-vector [m]")
        object.__setattr__(self, "point", tuple(float(a) for a in p))
        object.__setattr__(self, "normal", self.surface().normal)

    # ----------------------------------------------------------- pieces
    def surface(self) -> ContactPlane:
        """The Kelvin-Voigt surface through ``point``."""
        n = np.asarray(self.normal, dtype=float)
        n = n / np.linalg.norm(n) if np.linalg.norm(n) > 0 else n
        return ContactPlane(k_e=self.k_e, b_e=self.b_e, normal=self.normal,
                       d_w=float(n @ np.asarray(self.point)))

    def arm(self, mass_scale: float = 1.0) -> Panda:
        """The robot (``mass_scale`` != 1: a wrong inertia model)."""
        return _panda(self.g, self.b, self.finger, mass_scale)

    def orientation(self) -> np.ndarray:
        """The tool orientation held throughout (that of the ready pose: pointing down)."""
        return self.arm().placement(Q_READY).rotation

    def joints_at(self, x_n: float) -> np.ndarray:
        """Joint angles with the tool at ``point + x_n n``, pointing down (IK from the ready pose)."""
        return self.arm().inverse_kinematics(np.asarray(self.point) + x_n * np.asarray(self.normal),
                                             self.orientation())

    def initial_joints(self) -> tuple[np.ndarray, np.ndarray]:
        """``(q0, dq0)``: at ``x0`` with normal velocity ``v0`` (least-norm joint rates)."""
        q0 = self.joints_at(self.x0)
        J = self.arm().jacobian(q0)
        twist = np.r_[self.v0 * np.asarray(self.normal), np.zeros(3)]
        return q0, np.linalg.lstsq(J, twist, rcond=None)[0]

    def contact_joints(self) -> np.ndarray:
        """The configuration where the tool meets the surface (``x_n = 0``)."""
        return self.joints_at(0.0)

    def lambda_n(self, q=None) -> float:
        """``Lambda_n(q)`` [kg] (default at the contact configuration)."""
        q = self.contact_joints() if q is None else q
        return self.arm().normal_inertia(q, self.surface().n)

    def effective_damping(self, q) -> float:
        """Joint friction seen along the normal [N s/m]: ``Lambda_n^2 J_n M^-1 B M^-1 J_n^T``.

        The normal force that the friction torques of the least-inertia motion
        along ``n`` (``dq = M^-1 J_n^T Lambda_n v_n``) exert: the ``b`` of (1).
        """
        arm = self.arm()
        Jn = arm.normal_jacobian(q, self.surface().n)
        MiJ = np.linalg.solve(arm.mass_matrix(q), Jn)
        lam = 1.0 / float(Jn @ MiJ)
        return float(lam * lam * MiJ @ (arm.b * MiJ))

    def one_dof(self, q=None) -> Scenario:
        """The paper's 1-DOF scenario of this press at ``q`` (default: at the contact point).

        ``M = Lambda_n(q)``, ``b`` the joint friction along the normal,
        ``M_a = mass_scale * Lambda_n(q)``; the same surface, gains, rate and profile.
        """
        q = self.contact_joints() if q is None else np.asarray(q, dtype=float)
        lam = self.lambda_n(q)
        return Scenario(name=f"{self.name}@Lambda_n={lam:.4g}",
                        manipulator=Manipulator(M=lam, b=self.effective_damping(q)),
                        environment=Environment(k_e=self.k_e, b_e=self.b_e),
                        controller=replace(self.controller, M_a=self.mass_scale * lam),
                        initial=InitialState(x0=self.x0, v0=self.v0), rate=self.rate, t0=self.t0,
                        t_end=self.t_end, profile=self.profile, description=self.description)

    # -------------------------------------------------------- overrides
    def parameters(self) -> dict[str, Any]:
        """Every flat parameter name and value (what :meth:`with_overrides` takes)."""
        out = {n_: getattr(self, n_) for n_ in _OWN}
        out.update({f.name: getattr(self.controller, f.name) for f in dataclasses.fields(Controller)
                    if f.name != "M_a"})
        return out

    def with_overrides(self, overrides: Mapping[str, Any] | None = None, **kw) -> "PandaScenario":
        """A copy with parameters replaced by flat name (``{"b_f": 36000, "mass_scale": 0.5}``).

        Raises
        ------
        ParameterError
            For an unknown name (the message lists the allowed ones) or a value out of range.
        """
        return replace_flat(self, {**(overrides or {}), **kw}, PANDA_PARAMETERS)


_OWN = ("g", "b", "finger", "normal", "point", "k_e", "b_e", "mass_scale", "omega_t", "zeta_t",
        "k_null", "d_null", "x0", "v0", "rate", "t0", "t_end")
#: flat parameter name -> the part of a PandaScenario that owns it
PANDA_PARAMETERS: dict[str, str] = {
    **{n_: "own" for n_ in _OWN},
    **{f.name: "controller" for f in dataclasses.fields(Controller) if f.name != "M_a"},
}
_TABLES = {"name", "description", "robot", "surface", "environment", "controller", "operational",
           "initial", "simulation", "profile"}


def _panda(g, b, finger, mass_scale):
    key = (float(g), float(b), float(finger), float(mass_scale))
    if key not in _CACHE:
        _CACHE[key] = Panda(g=g, b=b, finger=finger, mass_scale=mass_scale)
    return _CACHE[key]


_CACHE: dict = {}


def panda_scenario_from_dict(doc: Mapping[str, Any], source: str = "<panda scenario>") -> PandaScenario:
    """Build a :class:`PandaScenario` from a parsed TOML document.

    Raises
    ------
    ScenarioError
        For unknown tables or keys, ``M_a`` in ``[controller]``, another robot than the Panda.
    ParameterError
        For a value out of range.
    """
    for k in doc:
        if k not in _TABLES:
            raise ScenarioError(f"{source}: unknown key `{k}`; allowed: {', '.join(sorted(_TABLES))}")
    ctrl = doc.get("controller", {})
    if isinstance(ctrl, dict) and "M_a" in ctrl:
        raise ScenarioError(f"{source}: `M_a` in [controller] is not used by an arm: the estimate is "
                            "mass_scale * Lambda_n(q); set [operational] mass_scale instead")
    one = scenario_from_dict({k: doc[k] for k in ("environment", "controller", "simulation", "profile")
                              if k in doc}, source)
    robot = _table(doc, "robot", {"model", "g", "b", "finger"}, source)
    model = robot.pop("model", "panda")
    if model != "panda":
        raise ScenarioError(f"{source}: [robot] model = {model!r} is not available; expected 'panda'")
    surf = _table(doc, "surface", {"normal", "point"}, source)
    op = _table(doc, "operational", {"mass_scale", "omega_t", "zeta_t", "k_null", "d_null"}, source)
    ini = _table(doc, "initial", {"x0", "v0"}, source)
    return PandaScenario(name=str(doc.get("name", Path(source).stem)),
                         description=str(doc.get("description", "")), k_e=one.environment.k_e,
                         b_e=one.environment.b_e, controller=one.controller, rate=one.rate, t0=one.t0,
                         t_end=one.t_end, profile=one.profile, **robot,
                         **{k: tuple(v) for k, v in surf.items()}, **op, **ini)


def panda_scenario_names() -> list[str]:
    """Names of the shipped 7-DOF scenarios (files with a ``[robot]`` table)."""
    folder = resources.files("fmu_switch") / "scenarios"
    return sorted(p.name[:-5] for p in folder.iterdir()
                  if p.name.endswith(".toml") and "\n[robot]" in p.read_text(encoding="utf-8"))


def load_panda_scenario(scenario: str | Path | PandaScenario, *,
                        overrides: Mapping[str, Any] | None = None) -> PandaScenario:
    """Load a shipped 7-DOF scenario by name (``"panda-press"``) or a TOML file by path.

    Parameters
    ----------
    scenario : str, Path or PandaScenario
    overrides : mapping, optional
        Flat parameter overrides (:data:`PANDA_PARAMETERS`).

    Returns
    -------
    PandaScenario

    Raises
    ------
    ScenarioError
        Unknown name, unreadable file, TOML syntax error.
    ParameterError
        Unknown parameter or value out of range.
    """
    if not isinstance(scenario, PandaScenario):
        doc, source = read_scenario_document(scenario, panda_scenario_names(), "7-DOF scenario")
        scenario = panda_scenario_from_dict(doc, source)
    return scenario.with_overrides(overrides) if overrides else scenario
