"""The operational-space law every arm runs: the paper's (3a)/(3b) along the contact plane's normal.

An arm's controller decomposes its task at the tool point into the plane's
normal ``n`` and the rest. Along ``n`` every arm runs the same law, written
here once (:meth:`OperationalSpaceController.normal_force`): (3a) free-motion
tracking while ``x_n <= 0`` and (3b) force control in contact -- the same
:func:`fmu_switch.controller.motion_control` and
:func:`fmu_switch.controller.force_control` as the 1-DOF loop, switching on
``x_n > 0`` as :class:`fmu_switch.controller.SwitchedController` does -- with
``M_a`` the controller's estimate of the operational-space inertia along the
normal, ``Lambda_hat_n(q) = 1 / (J_n M_hat(q)^-1 J_n^T)``.

What the arm does in the other directions, and how it turns the forces
into joint torques, is its own:
:class:`~fmu_switch.arm.planar.controller.PlanarController` (tangential
tracking, 2 x 2 closed forms) and
:class:`~fmu_switch.arm.panda.controller.PandaController` (pose hold, null space).
"""

from __future__ import annotations

from ..controller import SwitchedController, force_control, motion_control
from ..params import Controller

__all__ = ["OperationalSpaceController"]


class OperationalSpaceController:
    """The normal's law of an arm's operational-space controller; a base class.

    Parameters
    ----------
    gains : fmu_switch.params.Controller
        ``k_p, k_d, k_f, b_f`` of (3a)/(3b) along the normal; its ``M_a`` is
        not used (the estimate depends on the configuration).
    """

    def __init__(self, gains: Controller):
        self.gains = gains
        self._switch = SwitchedController.from_params(gains, switch_on="x")

    def normal_force(self, x_n: float, v_n: float, F_e: float, x_d: float, dx_d: float, ddx_d: float,
                     F_d: float, M_a: float) -> tuple[float, bool]:
        """``(F_n, contact)``: the force along the normal of (3a) or (3b), and which one.

        Parameters
        ----------
        x_n, v_n, F_e : float
            Measured normal position [m], velocity [m/s] and contact force [N].
        x_d, dx_d, ddx_d, F_d : float
            The normal's references of (4)/(5).
        M_a : float
            The estimate ``Lambda_hat_n(q)`` [kg] of (3a).
        """
        g = self.gains
        contact = self._switch.in_contact(x_n, F_e)
        if contact:
            return force_control(v_n, F_e, F_d, g.k_f, g.b_f), contact                       # (3b)
        return motion_control(x_n, v_n, x_d, dx_d, ddx_d, M_a, g.k_p, g.k_d), contact        # (3a)
