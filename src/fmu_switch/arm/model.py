"""What every arm is to the rest of the package: an arm model interface and the one contact plane.

:class:`ArmModel` is the rigid-body model the operational-space law, the plants
and the analysis read, whatever the arm:

.. math::

    M(q)\\ddot q + h(q, \\dot q) + B\\dot q = \\tau - J_n(q)^T F_e,
    \\qquad \\Lambda_n(q) = 1 / (J_n M(q)^{-1} J_n^T),

with ``h = C(q, dq) dq + G(q)`` the bias terms, ``J_n = n^T J_v`` the
translational Jacobian along the plane's normal ``n`` and ``F_e`` the contact
force (2). Two implementations: :class:`fmu_switch.arm.planar.model.PlanarArm`
(2 joints, closed forms) and :class:`fmu_switch.arm.panda.model.Panda`
(7 joints, pinocchio).

:class:`ContactPlane` is the Kelvin-Voigt plane (2) both arms press on: the
planar arm's wall (a line of its plane, its normal at angle ``theta_n``) and
the Panda's table (a unit 3-vector normal).
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..params import check_number

__all__ = ["ArmModel", "ContactPlane", "PLANE_PARAMETERS_2D"]


class ArmModel(metaclass=abc.ABCMeta):
    """The interface of an arm's rigid-body model (joint space, SI units).

    A subclass gives ``n_joints`` and ``task_dim`` (the dimension of the
    space the tool moves in: 2 for a planar arm, 3 in space) and the methods
    marked abstract; the ones along a direction are written here once.

    Attributes
    ----------
    n_joints : int
        Number of joints.
    task_dim : int
        Rows of :meth:`jacobian` that are the tool point's translation.
    """

    __slots__ = ()
    n_joints: int
    task_dim: int

    @abc.abstractmethod
    def position(self, q) -> np.ndarray:
        """Tool point ``p(q)`` in the base frame [m], shape ``(task_dim,)``."""

    @abc.abstractmethod
    def jacobian(self, q) -> np.ndarray:
        """The tool Jacobian; its first ``task_dim`` rows are ``dp/dq``."""

    @abc.abstractmethod
    def mass_matrix(self, q) -> np.ndarray:
        """Joint-space inertia ``M(q)``, ``n_joints`` x ``n_joints``."""

    @abc.abstractmethod
    def bias(self, q, dq) -> np.ndarray:
        """Bias torques ``h(q, dq) = C(q, dq) dq + G(q)`` [N m], without friction."""

    @abc.abstractmethod
    def friction(self, dq) -> np.ndarray:
        """Viscous joint friction torques ``B dq`` [N m]."""

    @abc.abstractmethod
    def scaled(self, factor: float) -> "ArmModel":
        """The same arm with every mass and inertia times ``factor`` (> 0): a wrong estimate."""

    def normal_jacobian(self, q, n) -> np.ndarray:
        """``J_n = n^T J_v`` (``n_joints``,) along the unit direction ``n``.

        Parameters
        ----------
        q : array_like
            Joint angles [rad].
        n : array_like
            Unit direction, ``task_dim`` components.
        """
        return np.asarray(n, dtype=float) @ self.jacobian(q)[: self.task_dim]

    def tangent_jacobian(self, q, t) -> np.ndarray:
        """``J_t = t^T J_v``: :meth:`normal_jacobian` along a tangential unit direction ``t``."""
        return self.normal_jacobian(q, t)

    def normal_inertia(self, q, n) -> float:
        """``Lambda_n(q) = 1 / (J_n M^-1 J_n^T)`` [kg]: the mass an impulse along ``n`` meets (``q``, ``n`` as :meth:`normal_jacobian`)."""
        Jn = self.normal_jacobian(q, n)
        return 1.0 / float(Jn @ np.linalg.solve(self.mass_matrix(q), Jn))


@dataclass(frozen=True, slots=True)
class ContactPlane:
    """A flat Kelvin-Voigt surface (2): a wall in the planar arm's plane or a plane in space.

    The unit normal ``n`` points into the surface; the plane is
    ``n . p = d_w``, contact for ``x_n = n . p - d_w > 0``. In the plane of a
    planar arm give ``theta_n``, the normal's direction from the base x axis
    (``n = (cos theta_n, sin theta_n)``, ``normal`` is then derived from it);
    in space give ``normal``, a 3-vector (normalised here).
    """

    #: stiffness [N/m], > 0
    k_e: float = 1e6
    #: damping [N s/m], > 0
    b_e: float = 10.0
    #: in a plane: direction of the normal from the base x axis [rad]; None for a normal given as a vector
    theta_n: float | None = None
    #: plane offset along n [m]: the plane is n . p = d_w
    d_w: float = 0.0
    #: unit normal into the surface (2 or 3 components; from theta_n when that is given)
    normal: tuple | None = None

    def __post_init__(self):
        for name in ("k_e", "b_e"):
            object.__setattr__(self, name, check_number(name, getattr(self, name), lo=0.0))
        object.__setattr__(self, "d_w", check_number("d_w", self.d_w))
        if self.theta_n is not None:
            theta = check_number("theta_n", self.theta_n)
            object.__setattr__(self, "theta_n", theta)
            object.__setattr__(self, "normal", (math.cos(theta), math.sin(theta)))
            return
        if self.normal is None:
            raise ParameterError("normal", None, "a normal vector, or theta_n for a wall in the arm's plane")
        n = np.asarray(self.normal, dtype=float).ravel()
        if n.shape not in ((2,), (3,)) or not np.all(np.isfinite(n)) or np.linalg.norm(n) < 1e-12:
            raise ParameterError("normal", self.normal, "a finite, non-zero 3-vector")
        object.__setattr__(self, "normal", tuple(float(a) for a in n / np.linalg.norm(n)))

    @property
    def n(self) -> np.ndarray:
        """The unit normal as an array."""
        return np.array(self.normal)

    @property
    def tangent(self) -> np.ndarray:
        """In a plane: the unit tangent ``t``, ``n`` turned by +90 degrees.

        Raises
        ------
        ParameterError
            For a plane in space (it has no one tangent).
        """
        if len(self.normal) != 2:
            raise ParameterError("tangent", self.normal, "a wall in a plane (2 components): a plane in "
                                 "space has no one tangent")
        return np.array([-self.normal[1], self.normal[0]])

    def gap(self, p) -> float:
        """``x_n = n . p - d_w`` [m] (> 0: penetration).

        Parameters
        ----------
        p : array_like
            A point in the base frame [m].
        """
        return float(self.n @ np.asarray(p, dtype=float) - self.d_w)

    def force(self, x_n: float, v_n: float) -> float:
        """Contact force (2) [N]: 0 for ``x_n <= 0``, ``k_e x_n + b_e v_n`` else.

        As in the paper, the force is not clipped at zero: a fast pull-off can
        make it negative (adhesion) while ``x_n > 0``.

        Parameters
        ----------
        x_n, v_n : float
            Along the normal [m] and its velocity [m/s].
        """
        return self.k_e * x_n + self.b_e * v_n if x_n > 0.0 else 0.0         # (2)

    def to_dict(self) -> dict[str, float]:
        """Parameters by name: ``k_e, b_e, theta_n, d_w`` in a plane (the PlanarArm FMU's names), else
        ``k_e, b_e, normal, d_w``."""
        if self.theta_n is not None:
            return {"k_e": self.k_e, "b_e": self.b_e, "theta_n": self.theta_n, "d_w": self.d_w}
        return {"k_e": self.k_e, "b_e": self.b_e, "normal": self.normal, "d_w": self.d_w}


#: the parameters of a wall in a planar arm's plane, as scenario files and sweeps name them
PLANE_PARAMETERS_2D = ("k_e", "b_e", "theta_n", "d_w")
