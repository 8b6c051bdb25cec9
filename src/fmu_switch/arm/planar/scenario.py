"""The planar arm's scenario (``planar-press``): its ``[arm]`` and ``[wall]`` tables.

Read by the one arm reader, :func:`fmu_switch.arm.scenario.load_arm_scenario`
(a file with an ``[arm]`` table); the tables every arm has mean what they
mean there. The planar arm adds::

    [arm]          m1, m2, l1, l2, lc1, lc2, I1, I2, b1, b2, g  (PlanarArm)
    [wall]         theta_n, d_w                                  (ContactPlane)
    [operational]  mass_scale, k_p_t, k_d_t, v_tan_d
    [initial]      x0, v0 (along the normal), x_tan0, elbow (+1 or -1)

The profile is the normal's (4)/(5); tangentially the end effector tracks
``x_tan_d(t) = x_tan0 + v_tan_d (t - t0)``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields
from typing import Any, Mapping

import numpy as np

from ...errors import ParameterError
from ...params import Controller, check_number
from ..model import PLANE_PARAMETERS_2D, ContactPlane
from ..scenario import ArmScenario, arm_table_of
from .model import ArmState, PlanarArm, effective_damping

__all__ = ["PlanarScenario", "SCENARIO", "decoupled_wall", "PLANAR_PARAMETERS"]


@dataclass(frozen=True)
class PlanarScenario(ArmScenario, table="arm", own_tables=("arm", "wall"), joints=2):
    """A planar-arm study: arm, wall, normal law and tangential tracking, run settings.

    The fields of :class:`~fmu_switch.arm.scenario.ArmScenario` (name,
    description, controller, mass_scale, x0, v0, rate, t0, t_end, profile), and:

    Attributes
    ----------
    arm : PlanarArm
    wall : fmu_switch.arm.model.ContactPlane
        Direction (``theta_n``), plane, and ``k_e, b_e`` of (2).
    k_p_t, k_d_t : float
        Tangential motion gains.
    v_tan_d : float
        Tangential reference speed [m/s].
    x_tan0 : float
        Initial end effector along the tangent [m].
    elbow : float
        Elbow branch, sign of ``sin q2`` (+1 or -1).
    """

    rate: float = 100_000.0
    arm: PlanarArm = field(default_factory=PlanarArm)
    wall: ContactPlane = field(default_factory=lambda: ContactPlane(theta_n=0.0, d_w=0.6))
    k_p_t: float = 4000.0
    k_d_t: float = 120.0
    v_tan_d: float = 0.0
    x_tan0: float = 0.0
    elbow: float = 1.0

    def check(self) -> None:
        """The tangential gains, the elbow, and an initial point within reach."""
        for n in ("k_p_t", "k_d_t"):
            object.__setattr__(self, n, check_number(n, getattr(self, n), lo=0.0))
        for n in ("v_tan_d", "x_tan0"):
            object.__setattr__(self, n, check_number(n, getattr(self, n)))
        if self.elbow not in (1, -1, 1.0, -1.0):
            raise ParameterError("elbow", self.elbow, "+1 or -1 (the sign of sin q2)")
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

    def plane(self) -> ContactPlane:
        """The wall."""
        return self.wall

    def contact_joints(self) -> np.ndarray:
        """The joints at the wall (``x_n = 0``) where the profile first meets it."""
        t_make = self.contact_time()
        return self.joints_at(0.0, self.x_tan0 + self.v_tan_d * (t_make - self.t0))

    def contact_state(self) -> ArmState:
        """The arm at the wall (``x_n = 0``) where the profile first meets it, at rest."""
        return ArmState.at(self.arm, self.wall, self.contact_joints())

    def along_normal(self, q) -> tuple[str, float, float]:
        """``(label, Lambda_n, b)`` at ``q`` (:class:`~fmu_switch.arm.planar.model.ArmState`, :func:`effective_damping`).

        Parameters
        ----------
        q : numpy.ndarray
            Joint angles [rad].
        """
        s = ArmState.at(self.arm, self.wall, q)
        b = effective_damping(self.arm, self.wall, s.q)
        return f"q=({s.q[0]:.4g},{s.q[1]:.4g})", s.Lambda_n, max(b, 0.0)

    def normal_terms(self, q) -> dict[str, float]:
        """``Lambda_n`` [kg] and ``coupling`` (the tangent's pull on the normal) at ``q``.

        Parameters
        ----------
        q : numpy.ndarray
            Joint angles [rad].
        """
        st = ArmState.at(self.arm, self.wall, q)
        return {"Lambda_n": st.Lambda_n, "coupling": st.coupling}

    def parameters(self) -> dict[str, float]:
        """Every flat parameter name and value (what :meth:`with_overrides` takes)."""
        out = {**self.arm.to_dict(), **self.wall.to_dict(), **dataclasses.asdict(self.controller)}
        for n in _OWN:
            out[n] = getattr(self, n)
        return out

    @classmethod
    def from_tables(cls, doc: Mapping[str, Any], one, source: str, *, name: str, description: str) -> "PlanarScenario":
        """The one reader's call for this arm (:meth:`ArmScenario.from_tables`)."""
        arm = PlanarArm(**arm_table_of(doc, "arm", {f.name for f in fields(PlanarArm)}, source))
        w = arm_table_of(doc, "wall", {"theta_n", "d_w"}, source)
        wall = ContactPlane(k_e=one.environment.k_e, b_e=one.environment.b_e, **{"theta_n": 0.0, "d_w": 0.6, **w})
        op = arm_table_of(doc, "operational", {"mass_scale", "k_p_t", "k_d_t", "v_tan_d"}, source)
        ini = arm_table_of(doc, "initial", {"x0", "v0", "x_tan0", "elbow"}, source)
        return cls(name=name, description=description, arm=arm, wall=wall, controller=one.controller,
                   rate=one.rate, t0=one.t0, t_end=one.t_end, profile=one.profile, **op, **ini)


_OWN = ("mass_scale", "k_p_t", "k_d_t", "v_tan_d", "x0", "v0", "x_tan0", "elbow", "rate", "t0", "t_end")
#: flat parameter name -> the part of a PlanarScenario that owns it
PLANAR_PARAMETERS: dict[str, str] = {
    **{f.name: "arm" for f in fields(PlanarArm)}, **{n: "wall" for n in PLANE_PARAMETERS_2D},
    **{f.name: "controller" for f in fields(Controller) if f.name != "M_a"},
    **{n: "own" for n in _OWN},
}
PlanarScenario.PARAMETERS = PLANAR_PARAMETERS
#: this arm's scenario class (fmu_switch.arm.kinds reads it)
SCENARIO = PlanarScenario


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
