"""Kinematics and dynamics of a 2-link planar arm against a Kelvin-Voigt wall (2).

Joint coordinates ``q = (q1, q2)`` (q1 from the base x axis, q2 relative to
link 1), link ``i`` of length ``l_i``, mass ``m_i``, centre of mass at
``lc_i`` along the link, inertia ``I_i`` about its centre of mass, viscous
joint friction ``b_i``; gravity ``g`` along the base's -y axis (0 for an arm
moving in a horizontal plane). The standard rigid-body model

.. math::

    M(q)\\ddot q + C(q, \\dot q)\\dot q + B\\dot q + G(q) = \\tau - J_n(q)^T F_e

with the wall's normal ``n = (cos theta_n, sin theta_n)``, tangent
``t = (-sin theta_n, cos theta_n)``, the end effector's position along the
normal ``x_n = n . p(q) - d_w`` (wall plane ``x_n = 0``, contact for
``x_n > 0``) and ``F_e`` from (2) with ``x_n, v_n`` in place of ``x, v``.
Along the normal the arm has the operational-space inertia
``Lambda_n(q) = 1 / (J_n M(q)^-1 J_n^T)``: the mass the wall meets in an
impact, where the tangential force does not change over the impact's
microseconds.

Written by hand with numpy (2 x 2 closed forms); one of the two
:class:`~fmu_switch.arm.model.ArmModel` implementations (the Panda's uses pinocchio).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import numpy as np

from ...errors import ParameterError
from ...params import check_number
from ..model import ArmModel, ContactPlane

__all__ = ["PlanarArm", "ArmState", "effective_damping"]


@dataclass(frozen=True, slots=True)
class PlanarArm(ArmModel):
    """Inertial and geometric parameters of the 2-link planar arm (SI units).

    Defaults: a light desktop arm (two 0.5 m links of 2 kg and 1 kg) moving
    in a horizontal plane (``g = 0``) without joint friction, like the
    paper's ``b = 0``.

    Parameters
    ----------
    m1, m2 : float
        Link masses [kg], ``m1 >= 0``, ``m2 > 0``.
    l1, l2 : float
        Link lengths [m], > 0.
    lc1, lc2 : float
        Centre of mass of each link from its joint [m], >= 0.
    I1, I2 : float
        Inertia of each link about its centre of mass [kg m^2], >= 0
        (``m2 lc2^2 + I2 > 0``).
    b1, b2 : float
        Viscous joint friction [N m s/rad], >= 0.
    g : float
        Gravity along the base's -y axis [m/s^2].
    """

    #: link masses [kg], m1 >= 0, m2 > 0
    m1: float = 2.0
    m2: float = 1.0
    #: link lengths [m], > 0
    l1: float = 0.5
    l2: float = 0.5
    #: centre of mass of each link, distance from its joint [m], >= 0
    lc1: float = 0.25
    lc2: float = 0.25
    #: inertia of each link about its centre of mass [kg m^2], >= 0
    I1: float = 2.0 * 0.5 ** 2 / 12
    I2: float = 1.0 * 0.5 ** 2 / 12
    #: viscous joint friction [N m s/rad], >= 0
    b1: float = 0.0
    b2: float = 0.0
    #: gravity along the base's -y axis [m/s^2] (0: horizontal plane)
    g: float = 0.0
    #: joints, and the dimension the end effector moves in (ArmModel)
    n_joints = task_dim = 2

    def __post_init__(self):
        for n, lo, lo_open in (("m1", 0.0, False), ("m2", 0.0, True), ("l1", 0.0, True),
                               ("l2", 0.0, True), ("lc1", 0.0, False), ("lc2", 0.0, False),
                               ("I1", 0.0, False), ("I2", 0.0, False), ("b1", 0.0, False),
                               ("b2", 0.0, False)):
            object.__setattr__(self, n, check_number(n, getattr(self, n), lo=lo, lo_open=lo_open))
        object.__setattr__(self, "g", check_number("g", self.g))
        if self.m2 * self.lc2 ** 2 + self.I2 <= 0.0:
            raise ParameterError("I2", self.I2, "> 0 when lc2 = 0 (link 2 needs inertia about joint 2)")

    @classmethod
    def point_mass(cls, m: float, l1: float = 0.5, l2: float = 0.5) -> "PlanarArm":
        """Massless links with a point mass ``m`` at the end effector.

        Its joint-space inertia is ``m J^T J``, so ``Lambda = m I`` in every
        non-singular configuration and the Cartesian dynamics are exactly
        ``m ddp = F``: along any normal the arm *is* the paper's 1-DOF (1) with
        ``M = m``, ``b = 0``.
        """
        return cls(m1=0.0, m2=m, l1=l1, l2=l2, lc1=0.0, lc2=l2, I1=0.0, I2=0.0)

    def scaled(self, factor: float) -> "PlanarArm":
        """The same arm with every mass and inertia times ``factor`` (> 0): a wrong estimate."""
        factor = check_number("mass_scale", factor, lo=0.0)
        return replace(self, m1=self.m1 * factor, m2=self.m2 * factor, I1=self.I1 * factor,
                       I2=self.I2 * factor)

    def to_dict(self) -> dict[str, float]:
        """Parameters by name (the FMU's names)."""
        return asdict(self)

    # ---------------------------------------------------------- kinematics
    def position(self, q) -> np.ndarray:
        """End-effector position ``p(q)`` in the base frame [m], shape ``(2,)`` or ``(2, N)``."""
        q1, q2 = np.asarray(q, dtype=float)
        return np.array([self.l1 * np.cos(q1) + self.l2 * np.cos(q1 + q2),
                         self.l1 * np.sin(q1) + self.l2 * np.sin(q1 + q2)])

    def jacobian(self, q) -> np.ndarray:
        """``J(q) = dp/dq`` (2 x 2)."""
        q1, q2 = (float(a) for a in q)
        s1, c1, s12, c12 = math.sin(q1), math.cos(q1), math.sin(q1 + q2), math.cos(q1 + q2)
        return np.array([[-self.l1 * s1 - self.l2 * s12, -self.l2 * s12],
                         [self.l1 * c1 + self.l2 * c12, self.l2 * c12]])

    def jacobian_rate(self, q, dq) -> np.ndarray:
        """``dJ/dt dq``: the end effector's acceleration at ``ddq = 0`` [m/s^2]."""
        q1, q2 = (float(a) for a in q)
        w1, w12 = float(dq[0]), float(dq[0]) + float(dq[1])
        return np.array([-self.l1 * math.cos(q1) * w1 ** 2 - self.l2 * math.cos(q1 + q2) * w12 ** 2,
                         -self.l1 * math.sin(q1) * w1 ** 2 - self.l2 * math.sin(q1 + q2) * w12 ** 2])

    def inverse_kinematics(self, p, elbow: float = 1.0) -> np.ndarray:
        """Joint angles placing the end effector at ``p``; ``elbow`` = sign of ``sin q2``.

        Raises
        ------
        ParameterError
            When ``p`` is out of reach or on the stretched/folded singularity.
        """
        px, py = (float(a) for a in p)
        c2 = (px * px + py * py - self.l1 ** 2 - self.l2 ** 2) / (2.0 * self.l1 * self.l2)
        if not abs(c2) < 1.0:
            raise ParameterError("end-effector position", (px, py),
                                 f"strictly inside the annulus {abs(self.l1 - self.l2):.6g} m < |p| < "
                                 f"{self.l1 + self.l2:.6g} m (out of reach or singular)")
        s2 = math.copysign(math.sqrt(1.0 - c2 * c2), elbow)
        q2 = math.atan2(s2, c2)
        q1 = math.atan2(py, px) - math.atan2(self.l2 * s2, self.l1 + self.l2 * c2)
        return np.array([q1, q2])

    # ------------------------------------------------------------ dynamics
    def mass_matrix(self, q) -> np.ndarray:
        """Joint-space inertia ``M(q)`` [kg m^2]."""
        c2 = math.cos(float(q[1]))
        m1, m2, l1, lc1, lc2 = self.m1, self.m2, self.l1, self.lc1, self.lc2
        M22 = m2 * lc2 ** 2 + self.I2
        M12 = M22 + m2 * l1 * lc2 * c2
        M11 = m1 * lc1 ** 2 + self.I1 + M22 + m2 * l1 ** 2 + 2.0 * m2 * l1 * lc2 * c2
        return np.array([[M11, M12], [M12, M22]])

    def coriolis(self, q, dq) -> np.ndarray:
        """Coriolis and centrifugal torques ``C(q, dq) dq`` [N m]."""
        h = -self.m2 * self.l1 * self.lc2 * math.sin(float(q[1]))
        d1, d2 = float(dq[0]), float(dq[1])
        return np.array([h * (2.0 * d1 * d2 + d2 * d2), -h * d1 * d1])

    def gravity(self, q) -> np.ndarray:
        """Gravity torques ``G(q)`` [N m] (gravity along -y)."""
        q1, q2 = float(q[0]), float(q[1])
        g2 = self.m2 * self.lc2 * self.g * math.cos(q1 + q2)
        return np.array([(self.m1 * self.lc1 + self.m2 * self.l1) * self.g * math.cos(q1) + g2, g2])

    def terms(self, q1: float, q2: float, dq1: float, dq2: float) -> tuple:
        """Everything a controller sample needs, as plain floats (no numpy).

        The same closed forms as :meth:`jacobian`, :meth:`mass_matrix`,
        :meth:`coriolis`, :meth:`gravity` and :meth:`jacobian_rate`, for the
        per-sample loop where numpy's overhead on 2 x 2 arrays dominates.

        Parameters
        ----------
        q1, q2, dq1, dq2 : float
            Joint angles [rad] and rates [rad/s].

        Returns
        -------
        tuple
            ``(J11, J12, J21, J22, M11, M12, M22, c1, c2, g1, g2, a1, a2)``:
            the Jacobian, the inertia, ``C dq``, ``G`` and ``dJ/dt dq``.
        """
        s1, c1_, s12, c12 = math.sin(q1), math.cos(q1), math.sin(q1 + q2), math.cos(q1 + q2)
        l1, l2, m2, lc2 = self.l1, self.l2, self.m2, self.lc2
        cq2 = math.cos(q2)
        M22 = m2 * lc2 * lc2 + self.I2
        M12 = M22 + m2 * l1 * lc2 * cq2
        M11 = self.m1 * self.lc1 ** 2 + self.I1 + M22 + m2 * l1 * l1 + 2.0 * m2 * l1 * lc2 * cq2
        h = -m2 * l1 * lc2 * math.sin(q2)
        gg = m2 * lc2 * self.g * c12
        w12 = dq1 + dq2
        return (-l1 * s1 - l2 * s12, -l2 * s12, l1 * c1_ + l2 * c12, l2 * c12,
                M11, M12, M22,
                h * (2.0 * dq1 * dq2 + dq2 * dq2), -h * dq1 * dq1,
                (self.m1 * self.lc1 + m2 * l1) * self.g * c1_ + gg, gg,
                -l1 * c1_ * dq1 * dq1 - l2 * c12 * w12 * w12,
                -l1 * s1 * dq1 * dq1 - l2 * s12 * w12 * w12)

    def bias(self, q, dq) -> np.ndarray:
        """``h(q, dq) = C(q, dq) dq + G(q)`` [N m] (:meth:`coriolis` plus :meth:`gravity`)."""
        return self.coriolis(q, dq) + self.gravity(q)

    def friction(self, dq) -> np.ndarray:
        """Viscous joint friction torques ``B dq`` [N m]."""
        return np.array([self.b1 * float(dq[0]), self.b2 * float(dq[1])])


@dataclass(frozen=True)
class ArmState:
    """Everything the controller and the analysis need at one configuration.

    Attributes
    ----------
    q, dq : numpy.ndarray
        Joint angles [rad] and rates [rad/s].
    p, dp : numpy.ndarray
        End-effector position [m] and velocity [m/s] in the base frame.
    x_n, v_n, x_tan, v_tan : float
        Along the wall normal and tangent.
    J : numpy.ndarray
        Jacobian; ``J_n = n^T J`` and ``J_t = t^T J`` its rows in the wall frame.
    M : numpy.ndarray
        Joint-space inertia.
    Lambda_n, Lambda_t : float
        ``1 / (J_n M^-1 J_n^T)`` and ``1 / (J_t M^-1 J_t^T)`` [kg].
    coupling : float
        ``J_n M^-1 J_t^T Lambda_n``: normal acceleration per tangential force,
        relative to the normal's own; 0 where the directions are decoupled.
    """

    q: np.ndarray
    dq: np.ndarray
    p: np.ndarray
    dp: np.ndarray
    x_n: float
    v_n: float
    x_tan: float
    v_tan: float
    J: np.ndarray
    J_wall: np.ndarray
    M: np.ndarray
    Minv: np.ndarray
    Lambda_n: float
    Lambda_t: float
    coupling: float

    @classmethod
    def at(cls, arm: PlanarArm, wall: ContactPlane, q, dq=(0.0, 0.0)) -> "ArmState":
        """Evaluate the kinematics and inertias at ``(q, dq)``."""
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        n, t = wall.n, wall.tangent
        p = arm.position(q)
        J = arm.jacobian(q)
        dp = J @ dq
        M = arm.mass_matrix(q)
        Minv = np.linalg.inv(M)
        Jw = np.vstack([n @ J, t @ J])            # rows J_n, J_t
        Li = Jw @ Minv @ Jw.T                      # Lambda^-1 in the wall frame
        return cls(q, dq, p, dp, float(n @ p - wall.d_w), float(n @ dp), float(t @ p),
                   float(t @ dp), J, Jw, M, Minv, 1.0 / Li[0, 0], 1.0 / Li[1, 1],
                   Li[0, 1] / Li[0, 0])


def effective_damping(arm: PlanarArm, wall: ContactPlane, q) -> float:
    """Joint friction seen along the normal [N s/m]: ``Lambda_n (J M^-1 B J^-1)_nn``.

    The normal acceleration a normal velocity ``v_n`` causes through the joint
    friction, times ``Lambda_n``: the arm's ``b`` in (1) (zero without joint
    friction).

    Parameters
    ----------
    arm : PlanarArm
    wall : ContactPlane
    q : array_like
        Configuration [rad].

    Returns
    -------
    float
    """
    s = ArmState.at(arm, wall, q)
    B = np.diag([arm.b1, arm.b2])
    D = s.J_wall @ s.Minv @ B @ np.linalg.inv(s.J_wall)
    return float(s.Lambda_n * D[0, 0])

