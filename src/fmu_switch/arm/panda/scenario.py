"""The Panda's scenario (``panda-press``): its ``[robot]`` and ``[surface]`` tables.

Read by the one arm reader, :func:`fmu_switch.arm.scenario.load_arm_scenario`
(a file with a ``[robot]`` table); the tables every arm has mean what they
mean there. The Panda adds::

    [robot]        model = "panda", g, b (viscous joint friction), finger
    [surface]      normal (3-vector into the surface), point (where the tool meets it)
    [operational]  mass_scale, omega_t, zeta_t, k_null, d_null
    [initial]      x0, v0 (along the normal)

The tool starts at ``point + x0 n`` with the hand pointing down (the
orientation of :data:`~fmu_switch.arm.panda.model.Q_READY`), joints by
IK from the ready pose; the profile is the normal's (4)/(5); tangentially
and in orientation the tool holds ``point`` and the start orientation.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from ...errors import ParameterError, ScenarioError
from ...params import Controller, check_number
from ..model import ContactPlane
from ..scenario import ArmScenario, arm_table_of
from .model import Q_READY, Panda

__all__ = ["PandaScenario", "SCENARIO", "PANDA_PARAMETERS"]


@dataclass(frozen=True)
class PandaScenario(ArmScenario, table="robot", own_tables=("robot", "surface"), joints=7):
    """A 7-DOF press: robot, surface, the normal's law and the other directions' tracking.

    Attributes
    ----------
    name, description, controller, mass_scale, x0, v0, rate, t0, t_end, profile
        As every arm's (:class:`~fmu_switch.arm.scenario.ArmScenario`).
    g, b, finger : float
        Gravity [m/s^2], viscous joint friction [N m s/rad], finger opening [m].
    normal : tuple
        Unit normal into the surface.
    point : tuple
        Where the tool meets the surface [m] (base frame); the plane is
        ``n . p = n . point``.
    k_e, b_e : float
        The surface (2).
    omega_t, zeta_t, k_null, d_null : float
        As for :class:`~fmu_switch.arm.panda.controller.PandaController`.
    """

    name: str = "custom-panda"
    g: float = 9.81
    b: float = 0.0
    finger: float = 0.0
    normal: tuple = (0.0, 0.0, -1.0)
    k_e: float = 1e6
    b_e: float = 10.0
    point: tuple = (0.5, 0.0, 0.3)
    omega_t: float = 60.0
    zeta_t: float = 1.0
    k_null: float = 10.0
    d_null: float = 2.0

    def check(self) -> None:
        """The tracking and null-space gains, the robot's ``g`` and ``b``, the point; the normal normalised."""
        # (name, lower bound excluded): the tracking's > 0, the null space's and the friction >= 0
        for n_, above in (("omega_t", True), ("zeta_t", True), ("k_null", False), ("d_null", False), ("b", False)):
            object.__setattr__(self, n_, check_number(n_, getattr(self, n_), lo=0.0, lo_open=above))
        object.__setattr__(self, "g", check_number("g", self.g))
        p = np.asarray(self.point, dtype=float).ravel()
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ParameterError("point", self.point, "a finite 3-vector [m]")
        object.__setattr__(self, "point", tuple(float(a) for a in p))
        object.__setattr__(self, "normal", self.plane().normal)

    # ----------------------------------------------------------- pieces
    def plane(self) -> ContactPlane:
        """The Kelvin-Voigt surface through ``point``."""
        n = np.asarray(self.normal, dtype=float)
        n = n / np.linalg.norm(n) if np.linalg.norm(n) > 0 else n
        return ContactPlane(k_e=self.k_e, b_e=self.b_e, normal=self.normal, d_w=float(n @ np.asarray(self.point)))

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
        return self.arm().normal_inertia(q, self.plane().n)

    def effective_damping(self, q) -> float:
        """Joint friction seen along the normal [N s/m]: ``Lambda_n^2 J_n M^-1 B M^-1 J_n^T``.

        The normal force that the friction torques of the least-inertia motion
        along ``n`` (``dq = M^-1 J_n^T Lambda_n v_n``) exert: the ``b`` of (1).
        """
        arm = self.arm()
        Jn = arm.normal_jacobian(q, self.plane().n)
        MiJ = np.linalg.solve(arm.mass_matrix(q), Jn)
        lam = 1.0 / float(Jn @ MiJ)
        return float(lam * lam * MiJ @ (arm.b * MiJ))

    def along_normal(self, q) -> tuple[str, float, float]:
        """``(label, Lambda_n, b)`` at ``q`` (:meth:`lambda_n`, :meth:`effective_damping`).

        Parameters
        ----------
        q : numpy.ndarray
            Joint angles [rad] (7).
        """
        lam = self.lambda_n(q)
        return f"Lambda_n={lam:.4g}", lam, self.effective_damping(q)

    def normal_terms(self, q) -> dict[str, float]:
        """``Lambda_n`` [kg] at ``q`` (:meth:`lambda_n`).

        Parameters
        ----------
        q : numpy.ndarray
            Joint angles [rad] (7).
        """
        return {"Lambda_n": self.lambda_n(q)}

    # -------------------------------------------------------- overrides
    def parameters(self) -> dict[str, Any]:
        """Every flat parameter name and value (what :meth:`with_overrides` takes)."""
        out = {n_: getattr(self, n_) for n_ in _OWN}
        out.update({f.name: getattr(self.controller, f.name) for f in dataclasses.fields(Controller)
                    if f.name != "M_a"})
        return out

    @classmethod
    def from_tables(cls, doc: Mapping[str, Any], one, source: str, *, name: str, description: str) -> "PandaScenario":
        """The one reader's call for this arm (:meth:`ArmScenario.from_tables`)."""
        robot = arm_table_of(doc, "robot", {"model", "g", "b", "finger"}, source)
        model = robot.pop("model", "panda")
        if model != "panda":
            raise ScenarioError(f"{source}: [robot] model = {model!r} is not available; expected 'panda'")
        surf = arm_table_of(doc, "surface", {"normal", "point"}, source)
        op = arm_table_of(doc, "operational", {"mass_scale", "omega_t", "zeta_t", "k_null", "d_null"}, source)
        ini = arm_table_of(doc, "initial", {"x0", "v0"}, source)
        return cls(name=name, description=description, k_e=one.environment.k_e, b_e=one.environment.b_e,
                   controller=one.controller, rate=one.rate, t0=one.t0, t_end=one.t_end, profile=one.profile,
                   **robot, **{k: tuple(v) for k, v in surf.items()}, **op, **ini)


_OWN = ("g", "b", "finger", "normal", "point", "k_e", "b_e", "mass_scale", "omega_t", "zeta_t",
        "k_null", "d_null", "x0", "v0", "rate", "t0", "t_end")
#: flat parameter name -> the part of a PandaScenario that owns it
PANDA_PARAMETERS: dict[str, str] = {
    **{n_: "own" for n_ in _OWN},
    **{f.name: "controller" for f in dataclasses.fields(Controller) if f.name != "M_a"},
}
PandaScenario.PARAMETERS = PANDA_PARAMETERS
#: this arm's scenario class (fmu_switch.arm.kinds reads it)
SCENARIO = PandaScenario


def _panda(g, b, finger, mass_scale):
    key = (float(g), float(b), float(finger), float(mass_scale))
    if key not in _CACHE:
        _CACHE[key] = Panda(g=g, b=b, finger=finger, mass_scale=mass_scale)
    return _CACHE[key]


_CACHE: dict = {}


