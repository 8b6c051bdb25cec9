"""The Franka Panda (7 joints) from ``example-robot-data``'s URDF, with pinocchio.

Joint coordinates ``q`` (7), the tool point at the ``panda_hand_tcp`` frame
(10.34 cm beyond the hand flange, between the fingertips), the fingers locked
at ``finger`` [m] opening (their 2 x 15 g ride on the hand). The standard
rigid-body model

.. math::

    M(q)\\ddot q + h(q, \\dot q) + B\\dot q = \\tau - J_n(q)^T F_e,
    \\qquad h = C(q, \\dot q)\\dot q + G(q)

with a flat surface of unit normal ``n`` (pointing into it, base frame),
``x_n = n . p(q) - d_w`` (contact for ``x_n > 0``, the wall plane at 0),
``J_n = n^T J_v`` the translational Jacobian along ``n`` and ``F_e`` from (2)
with ``x_n, v_n``. Along ``n`` the tool meets the operational-space inertia

.. math::

    \\Lambda_n(q) = 1 / (J_n M(q)^{-1} J_n^T),

the mass an impulse along ``n`` at the tool point meets (the paper's ``M``).

Everything is computed by pinocchio (CRBA for ``M``, RNEA for ``h``, ABA for
the forward dynamics, frame Jacobians in the ``LOCAL_WORLD_ALIGNED`` frame);
this module only chooses frames and packs results. The URDF is read from the
installed ``example-robot-data`` (the text can also be given, as the plant FMU
does with its embedded copy). Inertias are the URDF's (franka_description's
published values); joint friction is a viscous ``b`` per joint, 0 by default
as the paper's ``b = 0`` (the URDF's 0.003 N m s/rad is not used).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ...errors import FmuSwitchError, ParameterError
from ...params import check_number
from ..model import ArmModel

__all__ = ["Panda", "panda_urdf", "Q_READY", "TOOL_FRAME", "JOINTS", "missing_robot_packages"]

#: the 7 arm joints, in order
JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))
#: the tool point
TOOL_FRAME = "panda_hand_tcp"
#: franka's "ready" pose: the hand pointing down in front of the base
Q_READY = np.array([0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4])
_URDF = "panda_description/urdf/panda.urdf"


class RobotPackageError(FmuSwitchError, ImportError):
    """pinocchio (PyPI ``pin``) or ``example-robot-data`` is not installed."""


def missing_robot_packages() -> list[str]:
    """The PyPI names of the robot packages that are not installed (empty when all are)."""
    import importlib.metadata as md
    import importlib.util
    out = []
    if importlib.util.find_spec("pinocchio") is None:
        out.append("pin")
    try:
        md.distribution("example-robot-data")
    except md.PackageNotFoundError:
        out.append("example-robot-data")
    return out


def _pin():
    try:
        import pinocchio
    except ImportError:
        raise RobotPackageError("the 7-DOF arm needs pinocchio: pip install pin "
                                "(or the project's test extra)") from None
    return pinocchio


@lru_cache(maxsize=1)
def panda_urdf() -> str:
    """The Panda's URDF text from the installed ``example-robot-data``.

    Raises
    ------
    RobotPackageError
        When ``example-robot-data`` is not installed.
    """
    import importlib.metadata as md
    try:
        files = md.files("example-robot-data") or []
    except md.PackageNotFoundError:
        raise RobotPackageError("the Panda's URDF comes from example-robot-data: "
                                "pip install example-robot-data (or the project's test extra)") from None
    for f in files:
        if str(f).endswith(_URDF):
            return f.locate().read_text(encoding="utf-8")
    raise RobotPackageError(f"example-robot-data is installed but has no {_URDF}")  # pragma: no cover


class Panda(ArmModel):
    """The 7-joint Franka Panda, kinematics and dynamics by pinocchio.

    Parameters
    ----------
    urdf : str, optional
        URDF text (default: :func:`panda_urdf`).
    g : float
        Gravity along the base's -z [m/s^2] (9.81; 0 for a weightless arm).
    b : float or sequence of 7 floats
        Viscous joint friction [N m s/rad], >= 0.
    mass_scale : float
        Every link mass and inertia times this (> 0): a controller's wrong model.
    finger : float
        Finger opening at which the fingers are locked [m], in [0, 0.04].
    """

    #: joints, and the dimension the tool point moves in (ArmModel)
    n_joints, task_dim = 7, 3

    def __init__(self, urdf: str | None = None, *, g: float = 9.81, b=0.0, mass_scale: float = 1.0,
                 finger: float = 0.0):
        pin = _pin()
        self.g = check_number("g", g)
        self.mass_scale = check_number("mass_scale", mass_scale, lo=0.0)
        finger = check_number("finger", finger, lo=0.0, lo_open=False, hi=0.04)
        bb = np.broadcast_to(np.asarray(b, dtype=float), (7,)).copy()
        for i, v in enumerate(bb):
            check_number(f"b[{i}]", float(v), lo=0.0, lo_open=False)
        self.b = bb
        self.urdf = urdf if urdf is not None else panda_urdf()
        full = pin.buildModelFromXML(self.urdf)
        lock = [full.getJointId(n) for n in full.names if n.startswith("panda_finger_joint")]
        q_ref = pin.neutral(full)
        for j in lock:
            q_ref[full.joints[j].idx_q] = finger
        model = pin.buildReducedModel(full, lock, q_ref) if lock else full
        if tuple(model.names)[1:] != JOINTS:
            raise ParameterError("urdf", "<text>", f"a Panda with joints {', '.join(JOINTS)}")
        if self.mass_scale != 1.0:
            for i in range(1, model.njoints):
                Y = model.inertias[i]
                model.inertias[i] = pin.Inertia(Y.mass * self.mass_scale, Y.lever,
                                                Y.inertia * self.mass_scale)
        model.gravity.linear = np.array([0.0, 0.0, -self.g])
        self.model = model
        self.data = model.createData()
        self.tool = model.getFrameId(TOOL_FRAME)
        self.lower = np.array(model.lowerPositionLimit)
        self.upper = np.array(model.upperPositionLimit)
        self._pin = pin
        self._rf = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def scaled(self, factor: float) -> "Panda":
        """The same arm with every mass and inertia times ``factor`` (> 0) more."""
        factor = check_number("mass_scale", factor, lo=0.0)
        return Panda(self.urdf, g=self.g, b=self.b, mass_scale=self.mass_scale * factor)

    def _q(self, q) -> np.ndarray:
        q = np.asarray(q, dtype=float).ravel()
        if q.shape != (7,) or not np.all(np.isfinite(q)):
            raise ParameterError("q", q.tolist(), "7 finite joint angles [rad]")
        return q

    # ---------------------------------------------------------- kinematics
    def placement(self, q):
        """Tool frame placement (``pinocchio.SE3``: ``.translation``, ``.rotation``) at ``q``."""
        pin = self._pin
        pin.framesForwardKinematics(self.model, self.data, self._q(q))
        return self.data.oMf[self.tool].copy()

    def position(self, q) -> np.ndarray:
        """Tool point ``p(q)`` in the base frame [m], shape (3,)."""
        return np.array(self.placement(q).translation)

    def jacobian(self, q) -> np.ndarray:
        """Tool Jacobian (6 x 7): rows 0-2 ``dp/dq``, rows 3-5 the angular velocity, base axes."""
        pin = self._pin
        return np.array(pin.computeFrameJacobian(self.model, self.data, self._q(q), self.tool, self._rf))

    def jacobian_rate(self, q, dq) -> np.ndarray:
        """``dJ/dt dq`` (6,): the tool's classical linear and angular acceleration at ``ddq = 0``."""
        pin = self._pin
        q = self._q(q)
        dq = np.asarray(dq, dtype=float)
        pin.forwardKinematics(self.model, self.data, q, dq, np.zeros(7))
        pin.updateFramePlacements(self.model, self.data)
        a = pin.getFrameClassicalAcceleration(self.model, self.data, self.tool, self._rf)
        return np.r_[a.linear, a.angular]

    def tool_velocity(self, q, dq) -> np.ndarray:
        """Tool linear velocity [m/s] (3,)."""
        return self.jacobian(q)[:3] @ np.asarray(dq, dtype=float)

    # ------------------------------------------------------------ dynamics
    def mass_matrix(self, q) -> np.ndarray:
        """Joint-space inertia ``M(q)`` (7 x 7, symmetric; CRBA fills the upper triangle)."""
        pin = self._pin
        M = np.array(pin.crba(self.model, self.data, self._q(q)))
        return np.triu(M) + np.triu(M, 1).T

    def bias(self, q, dq) -> np.ndarray:
        """``h(q, dq) = C(q, dq) dq + G(q)`` [N m] (RNEA at ``ddq = 0``), without friction."""
        pin = self._pin
        return np.array(pin.nonLinearEffects(self.model, self.data, self._q(q),
                                             np.asarray(dq, dtype=float)))

    def gravity(self, q) -> np.ndarray:
        """``G(q)`` [N m]."""
        pin = self._pin
        return np.array(pin.computeGeneralizedGravity(self.model, self.data, self._q(q)))

    def friction(self, dq) -> np.ndarray:
        """Viscous joint friction ``B dq`` [N m]."""
        return self.b * np.asarray(dq, dtype=float)

    def acceleration(self, q, dq, tau, f_tool=None) -> np.ndarray:
        """Forward dynamics ``ddq`` by ABA, with an optional force (3,) [N] on the tool point.

        ``f_tool`` is applied at the tool point in base axes (the surface's
        ``-n F_e``); joint friction ``B dq`` is subtracted from ``tau``.
        """
        pin = self._pin
        q = self._q(q)
        dq = np.asarray(dq, dtype=float)
        tau = np.asarray(tau, dtype=float) - self.friction(dq)
        if f_tool is None:
            return np.array(pin.aba(self.model, self.data, q, dq, tau))
        return np.array(pin.aba(self.model, self.data, q, dq, tau, self._fext(q, f_tool)))

    def _fext(self, q, f):
        """A force ``f`` (base axes) at the tool point as pinocchio's per-joint forces (joint frames)."""
        pin = self._pin
        pin.framesForwardKinematics(self.model, self.data, q)
        fr = self.model.frames[self.tool]
        jid = fr.parentJoint
        oMi = self.data.oMi[jid]
        p_local = oMi.actInv(self.data.oMf[self.tool]).translation   # tool point in the joint frame
        f_local = oMi.rotation.T @ np.asarray(f, dtype=float)
        fext = [pin.Force.Zero() for _ in range(self.model.njoints)]
        fext[jid] = pin.Force(f_local, np.cross(p_local, f_local))
        return pin.StdVec_Force(fext) if hasattr(pin, "StdVec_Force") else fext

    def energy(self, q, dq) -> tuple[float, float]:
        """``(kinetic, potential)`` energy [J] by pinocchio's own body sums (not through ``M``)."""
        pin = self._pin
        q = self._q(q)
        dq = np.asarray(dq, dtype=float)
        T = pin.computeKineticEnergy(self.model, self.data, q, dq)
        V = pin.computePotentialEnergy(self.model, self.data, q)
        return float(T), float(V)

    # ---------------------------------------------------- along the normal
    # normal_jacobian, normal_inertia: ArmModel's
    def task_inertia(self, q) -> np.ndarray:
        """The 6 x 6 operational-space inertia ``(J M^-1 J^T)^-1`` of the tool frame."""
        J = self.jacobian(q)
        return np.linalg.inv(J @ np.linalg.solve(self.mass_matrix(q), J.T))

    # ----------------------------------------------------------------- IK
    def inverse_kinematics(self, p, R=None, q_init=None, *, tol: float = 1e-12,
                           iterations: int = 200) -> np.ndarray:
        """Joint angles placing the tool at ``p`` with orientation ``R`` (default: pointing down).

        Damped least squares on the 6-D pose error (pinocchio's ``log6``) from
        ``q_init`` (default :data:`Q_READY`); the redundancy keeps the
        solution near ``q_init``.

        Raises
        ------
        ParameterError
            When the pose is not reached within ``tol`` (out of reach), or the
            solution leaves the joint limits.
        """
        pin = self._pin
        p = np.asarray(p, dtype=float)
        if R is None:
            R = self.placement(Q_READY).rotation
        target = pin.SE3(np.asarray(R, dtype=float), p)
        q = self._q(Q_READY if q_init is None else q_init).copy()
        err = np.inf
        for _ in range(int(iterations)):
            cur = self.placement(q)
            e = pin.log6(cur.actInv(target)).vector        # error in the tool frame
            err = float(np.linalg.norm(e))
            if err < tol:
                break
            J = np.array(pin.computeFrameJacobian(self.model, self.data, q, self.tool,
                                                  pin.ReferenceFrame.LOCAL))
            q = q + J.T @ np.linalg.solve(J @ J.T + 1e-10 * np.eye(6), e)
        if not err < max(tol, 1e-9):
            raise ParameterError("tool pose", p.tolist(), f"reachable (IK error {err:.3g} left)")
        if np.any(q < self.lower - 1e-9) or np.any(q > self.upper + 1e-9):
            raise ParameterError("tool pose", p.tolist(), "reachable within the joint limits")
        return q
