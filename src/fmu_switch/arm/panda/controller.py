"""The paper's switched law along the surface normal of a 7-joint arm, in operational space.

The tool frame's 6-D task (position and orientation, base axes at the tool
point) is split into the surface normal ``n`` and the rest:

* along ``n``, (3a)/(3b) -- :func:`fmu_switch.controller.motion_control` and
  :func:`fmu_switch.controller.force_control`, switching on ``x_n > 0`` as
  :class:`fmu_switch.controller.SwitchedController` does (the same code as the
  1-DOF loop and the planar arm) -- with ``M_a = Lambda_hat_n(q)`` the
  controller's estimate of the inertia along the normal;
* the two tangential directions and the orientation track a pose at the
  acceleration level, ``a = dd_ref + 2 zeta_t omega_t de + omega_t^2 e``;
* the one null-space direction (7 joints, 6 task coordinates) is damped and
  pulled to a rest posture through the dynamically consistent projector
  ``N^T = I - J^T Jbar^T``, ``Jbar = M_hat^-1 J^T Lambda_hat``;
* dynamic decoupling: ``F = Lambda_hat (n F_n / Lambda_hat_n + a_rest - dJ/dt dq)``,
  ``tau = J^T F + N^T tau_0 + h(q, dq)``.

With ``M_hat = s M`` (``mass_scale`` s; gravity and Coriolis compensated by
the exact model, as a Panda's own controller does -- a 20 % gravity error
would dwarf the paper's forces), the normal's closed loop is

    Lambda_n(q) ddx_n = F_n - F_e + (1 - s) Lambda_n (dJ/dt dq)_n     (- joint friction)

the paper's (1) with ``M = Lambda_n(q)`` and ``M_a = s Lambda_n(q)``, plus a
velocity-squared remainder that vanishes for ``s = 1`` and is negligible at
the approach speeds here. What stays outside the 1-DOF model: ``Lambda_n``
changes along the path, the torques (not the forces) are held over a
sample, the surface force also accelerates the other task directions
(``J M^-1 J_n^T F_e``), which their loops reject.
"""

from __future__ import annotations

import numpy as np

from ...params import Controller, check_number
from ..controller import OperationalSpaceController
from ..loop import ArmCommand
from ..model import ContactPlane
from .model import Panda

__all__ = ["PandaController", "orientation_error"]


def orientation_error(R_d, R) -> np.ndarray:
    """Rotation vector (base axes) taking ``R`` to ``R_d``: ``log(R_d R^T)`` (pinocchio's ``log3``).

    Parameters
    ----------
    R_d, R : array_like
        Desired and current rotation matrices (3 x 3).

    Returns
    -------
    numpy.ndarray
        (3,) [rad].
    """
    import pinocchio as pin
    return np.array(pin.log3(np.asarray(R_d) @ np.asarray(R).T))


class PandaController(OperationalSpaceController):
    """Operational-space controller of the Panda with (3a)/(3b) along the surface normal.

    Parameters
    ----------
    arm : Panda
        The arm (its geometry, gravity and Coriolis model are the controller's).
    surface : ContactPlane
        Normal and plane (``k_e, b_e`` are not used here).
    gains : fmu_switch.params.Controller
        ``k_p, k_d, k_f, b_f`` of (3a)/(3b); its ``M_a`` is not used.
    mass_scale : float
        The controller's inertia model ``M_hat = mass_scale * M`` (> 0): ``M_a``
        is ``mass_scale * Lambda_n(q)``.
    omega_t, zeta_t : float
        Natural frequency [rad/s] and damping ratio of the tangential and
        orientation tracking (> 0).
    k_null, d_null : float
        Null-space posture stiffness [N m/rad] and damping [N m s/rad] (>= 0).
    q_rest : array_like, optional
        Rest posture of the null space (default: the start).
    """

    def __init__(self, arm: Panda, surface: ContactPlane, gains: Controller, *, mass_scale: float = 1.0,
                 omega_t: float = 60.0, zeta_t: float = 1.0, k_null: float = 10.0,
                 d_null: float = 2.0, q_rest=None):
        super().__init__(gains)
        self.arm = arm
        self.surface = surface
        self.mass_scale = check_number("mass_scale", mass_scale, lo=0.0)
        self.omega_t = check_number("omega_t", omega_t, lo=0.0)
        self.zeta_t = check_number("zeta_t", zeta_t, lo=0.0)
        self.k_null = check_number("k_null", k_null, lo=0.0, lo_open=False)
        self.d_null = check_number("d_null", d_null, lo=0.0, lo_open=False)
        self.q_rest = None if q_rest is None else np.asarray(q_rest, dtype=float)
        self._n = surface.n
        self._P = np.eye(3) - np.outer(self._n, self._n)      # onto the tangent plane

    def command(self, q, dq, x_n: float, v_n: float, F_e: float, x_d: float, dx_d: float,
                ddx_d: float, F_d: float, p_d, R_d, dp_d=(0.0, 0.0, 0.0)) -> ArmCommand:
        """Joint torques for one sample.

        Parameters
        ----------
        q, dq : array_like
            Measured joint angles [rad] and rates [rad/s] (7 each).
        x_n, v_n, F_e : float
            Measured normal position [m], velocity [m/s] and contact force [N].
        x_d, dx_d, ddx_d, F_d : float
            Normal references of (4)/(5).
        p_d, R_d : array_like
            Tool position (its tangential part is tracked) and orientation references.
        dp_d : array_like
            Tool velocity reference (tangential part used) [m/s].

        Returns
        -------
        ArmCommand
            ``F_t`` is None: this law has no tangential force of its own.
        """
        arm, n = self.arm, self._n
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        if self.q_rest is None:
            self.q_rest = q.copy()
        J = arm.jacobian(q)
        M_hat = self.mass_scale * arm.mass_matrix(q)
        MiJT = np.linalg.solve(M_hat, J.T)
        Lam = np.linalg.inv(J @ MiJT)                        # Lambda_hat (6 x 6)
        Jn = n @ J[:3]
        M_a = 1.0 / float(Jn @ np.linalg.solve(M_hat, Jn))    # Lambda_hat_n
        F_n, contact = self.normal_force(x_n, v_n, F_e, x_d, dx_d, ddx_d, F_d, M_a)       # (3a)/(3b)
        P = arm.placement(q)
        v = J @ dq
        w2, dz = self.omega_t ** 2, 2.0 * self.zeta_t * self.omega_t
        a_lin = self._P @ (w2 * (np.asarray(p_d, float) - P.translation)
                           + dz * (np.asarray(dp_d, float) - v[:3]))
        a_ang = w2 * orientation_error(R_d, P.rotation) - dz * v[3:]
        a = np.r_[n * (F_n / M_a) + a_lin, a_ang] - arm.jacobian_rate(q, dq)
        F = Lam @ a
        Jbar = MiJT @ Lam                                     # (7 x 6), scale-free
        tau0 = -self.k_null * (q - self.q_rest) - self.d_null * dq
        tau = J.T @ F + tau0 - J.T @ (Jbar.T @ tau0) + arm.bias(q, dq)
        return ArmCommand(tau, float(F_n), None, float(M_a), bool(contact))
