"""The paper's switched law along the wall normal of a planar arm, in operational space.

Decomposition in the wall frame ``(n, t)``:

* along the normal, (3a)/(3b) -- the same :func:`fmu_switch.controller.motion_control`
  and :func:`fmu_switch.controller.force_control` as the 1-DOF loop, switching on
  ``x_n > 0`` as :class:`fmu_switch.controller.SwitchedController` does -- with
  ``M_a`` the controller's estimate of the operational-space inertia along the
  normal, ``Lambda_hat_n(q) = 1 / (J_n M_hat(q)^-1 J_n^T)``;
* along the tangent, motion tracking: ``F_t = Lambda_hat_t ddx_tan_d
  + k_d_t (dx_tan_d - v_tan) + k_p_t (x_tan_d - x_tan)``;
* no null space (2 joints, 2 task directions);
* dynamic decoupling: the Cartesian force is
  ``F = Lambda_hat (n F_n / Lambda_hat_n + t F_t / Lambda_hat_t)``, so that
  each direction sees its own force through its own inertia only;
* ``tau = J^T (F + mu_hat) + G_hat(q)`` with the Coriolis and centrifugal
  compensation in operational space
  ``mu_hat = Lambda_hat (J M_hat^-1 C_hat dq - dJ/dt dq)`` and gravity
  compensation; joint friction is *not* compensated: it is the arm's ``b``.

With a model right up to a common mass scale the closed loop is
``Lambda(q) ddp = Lambda D^-1 (n F_n + t F_t) - n F_e + (1 - s) mu - ...``,
``D = diag(Lambda_n, Lambda_t)`` (the scale cancels in ``Lambda_hat
D_hat^-1``), so along the normal

    Lambda_n(q) ddx_n = F_n - F_e     (joint friction aside)

is the paper's (1) with ``M = Lambda_n(q)`` and ``M_a = s Lambda_n(q)``,
whatever the tangential loop does. What stays outside the 1-DOF model:
``Lambda_n`` changes along the path, the torques (not the forces) are held
over a sample, joint friction couples the directions. ``decouple=False``
applies ``F = n F_n + t F_t`` instead: the tangential force then reaches
the normal through ``J_n M^-1 J_t^T`` (``coupling`` of
:class:`~fmu_switch.arm.planar.model.ArmState`).
"""

from __future__ import annotations


import numpy as np

from ...params import Controller, check_number
from ..controller import OperationalSpaceController
from ..loop import ArmCommand
from ..model import ContactPlane
from .model import PlanarArm

__all__ = ["PlanarController", "ArmCommand"]   # ArmCommand: defined in .loop, for both arms


class PlanarController(OperationalSpaceController):
    """Operational-space controller of a planar arm with (3a)/(3b) along the normal.

    Parameters
    ----------
    model : PlanarArm
        The controller's model of the arm (its estimate; geometry taken as exact).
    wall : ContactPlane
        Wall direction and plane (``k_e, b_e`` are not used: the controller
        only needs the estimates of (4), which shape the reference).
    gains : fmu_switch.params.Controller
        ``k_p, k_d, k_f, b_f`` of (3a)/(3b) along the normal; its ``M_a`` is
        not used (the estimate depends on the configuration).
    k_p_t, k_d_t : float
        Tangential motion gains [N/m], [N s/m], > 0.
    mass_scale : float
        Every mass and inertia of ``model`` times this (> 0): ``M_a`` is
        ``mass_scale * Lambda_n``; 0.8 is the paper's ``M_a = 0.8 M``.
    compensate : bool
        Coriolis/centrifugal and gravity compensation (default True).
    decouple : bool
        Dynamic decoupling of normal and tangent (default True).
    """

    def __init__(self, model: PlanarArm, wall: ContactPlane, gains: Controller, k_p_t: float = 4000.0,
                 k_d_t: float = 120.0, mass_scale: float = 1.0, compensate: bool = True,
                 decouple: bool = True):
        super().__init__(gains)
        self.model = model.scaled(mass_scale)
        self.wall = wall
        self.k_p_t = check_number("k_p_t", k_p_t, lo=0.0)
        self.k_d_t = check_number("k_d_t", k_d_t, lo=0.0)
        self.mass_scale = float(mass_scale)
        self.compensate = bool(compensate)
        self.decouple = bool(decouple)
        self._n, self._t = wall.n, wall.tangent

    def normal_inertia(self, q) -> float:
        """The estimate ``Lambda_hat_n(q)`` used as ``M_a`` in (3a) [kg]."""
        J = self.model.jacobian(q)
        Jn = self._n @ J
        return 1.0 / float(Jn @ np.linalg.solve(self.model.mass_matrix(q), Jn))

    def command(self, q, dq, x_n: float, v_n: float, F_e: float, x_tan: float, v_tan: float,
                x_d: float, dx_d: float, ddx_d: float, F_d: float,
                x_tan_d: float, dx_tan_d: float, ddx_tan_d: float = 0.0) -> ArmCommand:
        """Joint torques for one sample from the measurements and references.

        Parameters
        ----------
        q, dq : array_like
            Measured joint angles [rad] and rates [rad/s].
        x_n, v_n, F_e : float
            Measured normal position [m], velocity [m/s], contact force [N].
        x_tan, v_tan : float
            Measured tangential position and velocity.
        x_d, dx_d, ddx_d, F_d : float
            Normal references, as in the 1-DOF loop ((4)/(5)).
        x_tan_d, dx_tan_d, ddx_tan_d : float
            Tangential references.

        Returns
        -------
        ArmCommand
        """
        # scalar 2 x 2 algebra: numpy's per-call overhead on arrays this small
        # cost 3x the rest of a sample (the same closed forms as PlanarArm's methods)
        (J11, J12, J21, J22, M11, M12, M22, c1, c2, g1, g2, a1, a2) = self.model.terms(
            float(q[0]), float(q[1]), float(dq[0]), float(dq[1]))
        nx, ny = self._n
        tx, ty = self._t
        dM = M11 * M22 - M12 * M12
        i11, i12, i22 = M22 / dM, -M12 / dM, M11 / dM            # M^-1
        # wall-frame Jacobian rows J_n = n^T J, J_t = t^T J
        n1, n2 = nx * J11 + ny * J21, nx * J12 + ny * J22
        t1, t2 = tx * J11 + ty * J21, tx * J12 + ty * J22
        # Lambda^-1 in the wall frame: [[Lnn, Lnt], [Lnt, Ltt]] = J_w M^-1 J_w^T
        Lnn = n1 * (i11 * n1 + i12 * n2) + n2 * (i12 * n1 + i22 * n2)
        Ltt = t1 * (i11 * t1 + i12 * t2) + t2 * (i12 * t1 + i22 * t2)
        Lnt = n1 * (i11 * t1 + i12 * t2) + n2 * (i12 * t1 + i22 * t2)
        M_a = 1.0 / Lnn
        F_n, contact = self.normal_force(x_n, v_n, F_e, x_d, dx_d, ddx_d, F_d, M_a)       # (3a)/(3b)
        F_t = (ddx_tan_d / Ltt + self.k_d_t * (dx_tan_d - v_tan)
               + self.k_p_t * (x_tan_d - x_tan))
        # forces in the wall frame (n, t); Lambda in the wall frame is the inverse of Lambda^-1
        dL = Lnn * Ltt - Lnt * Lnt
        Ann, Ant, Att = Ltt / dL, -Lnt / dL, Lnn / dL               # Lambda (wall frame)
        if self.decouple:
            fn, ft = F_n * Lnn, F_t * Ltt                            # D^-1 F_cmd
            Fn, Ft = Ann * fn + Ant * ft, Ant * fn + Att * ft
        else:
            Fn, Ft = F_n, F_t
        if self.compensate:
            # mu = Lambda (J M^-1 C dq - dJ/dt dq), in the wall frame
            u1, u2 = i11 * c1 + i12 * c2, i12 * c1 + i22 * c2        # M^-1 C dq
            en = n1 * u1 + n2 * u2 - (nx * a1 + ny * a2)
            et = t1 * u1 + t2 * u2 - (tx * a1 + ty * a2)
            Fn, Ft = Fn + Ann * en + Ant * et, Ft + Ant * en + Att * et
        # tau = J_w^T [Fn, Ft] (+ G)
        tau = np.array([n1 * Fn + t1 * Ft, n2 * Fn + t2 * Ft])
        if self.compensate:
            tau[0] += g1
            tau[1] += g2
        return ArmCommand(tau, float(F_n), float(F_t), float(M_a), bool(contact))
