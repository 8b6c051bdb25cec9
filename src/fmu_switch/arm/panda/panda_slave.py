"""PandaPlant: the 7-joint Franka Panda against a Kelvin-Voigt surface (2), a pythonfmu slave.

This file is the script pythonfmu builds into ``PandaPlant.fmu``
(:func:`fmu_switch.arm.panda.plant.build_panda_fmu`); it is not imported by
the package. It needs numpy, scipy and pinocchio in the Python that runs the
FMU, and reads the URDF from the FMU's resources (``panda.urdf``, copied from
example-robot-data at build time).

Dynamics: ``M(q) ddq + h(q, dq) + b dq = tau - J_n^T F_e`` by pinocchio's ABA
with the surface force as an external force at the tool point (never forming
M); ``F_e`` from (2) along the unit normal ``n = (n_x, n_y, n_z)``, contact for
``x_n = n . p_tool - d_w > 0``. The torques are held over each communication
step; the step is integrated by scipy's DOP853 (relative tolerance ``tol``)
with the gap as a located terminal event: at a make or break the integration
restarts in the other branch of (2) from the located state, so the force's
kink never sits inside an integrator step. ``t_event`` is the time of the last
contact change, ``events`` their count.

No exception leaves this class: a Python exception inside a pythonfmu 0.7
slave returns fmi2Fatal and can corrupt the host interpreter. Failures are
logged with status Error and ``do_step`` returns False.
"""

import math
import os

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status
from scipy.integrate import solve_ivp

__all__ = ["PandaPlant"]

_JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))
_TOOL = "panda_hand_tcp"


class PandaPlant(Fmi2Slave):

    author = "fmu_switch"
    description = ("Franka Panda (7 joints, example-robot-data URDF, pinocchio ABA) against a "
                   "Kelvin-Voigt surface (2) along a normal; torques held over a step, DOP853 with "
                   "located contact events")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.k_e, self.b_e = 1e6, 10.0
        self.n_x, self.n_y, self.n_z, self.d_w = 0.0, 0.0, -1.0, -0.30
        self.g, self.b, self.tol = 9.81, 0.0, 1e-10
        self.max_step = 0.0           # 0: the integrator chooses
        ready = (0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4)
        for i in range(7):
            setattr(self, f"tau{i + 1}", 0.0)
            setattr(self, f"q{i + 1}_0", ready[i])
            setattr(self, f"dq{i + 1}_0", 0.0)
            setattr(self, f"q{i + 1}", ready[i])
            setattr(self, f"dq{i + 1}", 0.0)
        self.x_n = self.v_n = self.F_e = self.Lambda_n = 0.0
        self.contact, self.t_event, self.events = 0.0, -1.0, 0.0
        self.p_x = self.p_y = self.p_z = 0.0
        self._y = None
        self._bad = None
        self._model = None
        for i in range(7):
            self.register_variable(Real(f"tau{i + 1}", causality=Fmi2Causality.input,
                                        description=f"joint {i + 1} torque [N m], held over a step"))
        for name, desc in [(f"q{i + 1}", f"joint {i + 1} angle [rad]") for i in range(7)] + \
                          [(f"dq{i + 1}", f"joint {i + 1} rate [rad/s]") for i in range(7)] + \
                          [("x_n", "tool point along the normal, n.p - d_w [m] (> 0: contact)"),
                           ("v_n", "tool velocity along the normal [m/s]"),
                           ("F_e", "surface force (2) [N]"),
                           ("Lambda_n", "operational-space inertia along the normal [kg]"),
                           ("p_x", "tool point x [m]"), ("p_y", "tool point y [m]"),
                           ("p_z", "tool point z [m]"),
                           ("contact", "1 while x_n > 0"),
                           ("t_event", "time of the last contact make or break [s] (-1: none)"),
                           ("events", "number of contact makes and breaks")]:
            self.register_variable(Real(name, causality=Fmi2Causality.output, description=desc))
        params = [("k_e", "surface stiffness [N/m], > 0"), ("b_e", "surface damping [N s/m], > 0"),
                  ("n_x", "normal x"), ("n_y", "normal y"), ("n_z", "normal z (normalised)"),
                  ("d_w", "plane n.p = d_w [m]"), ("g", "gravity along -z [m/s2]"),
                  ("b", "viscous joint friction [N m s/rad], >= 0"),
                  ("tol", "relative tolerance of DOP853, in (0, 1e-3]"),
                  ("max_step", "largest internal step [s] (0: free)")]
        params += [(f"q{i + 1}_0", f"initial joint {i + 1} angle [rad]") for i in range(7)]
        params += [(f"dq{i + 1}_0", f"initial joint {i + 1} rate [rad/s]") for i in range(7)]
        for name, desc in params:
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed, description=desc))

    # ----------------------------------------------------------- set-up
    def _check(self):
        for name in ("k_e", "b_e"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                return f"parameter {name} = {v!r} is not allowed; expected > 0"
        if not (math.isfinite(self.b) and self.b >= 0.0):
            return f"parameter b = {self.b!r} is not allowed; expected >= 0"
        if not (math.isfinite(self.tol) and 0.0 < self.tol <= 1e-3):
            return f"parameter tol = {self.tol!r} is not allowed; expected in (0, 1e-3]"
        n = np.array([self.n_x, self.n_y, self.n_z], dtype=float)
        if not (np.all(np.isfinite(n)) and np.linalg.norm(n) > 1e-12):
            return f"normal ({self.n_x}, {self.n_y}, {self.n_z}) is not allowed; expected a non-zero vector"
        for name in ["d_w", "g", "max_step"] + [f"q{i + 1}_0" for i in range(7)] + \
                    [f"dq{i + 1}_0" for i in range(7)]:
            if not math.isfinite(getattr(self, name)):
                return f"parameter {name} = {getattr(self, name)!r} is not allowed; expected a finite number"
        return None

    def exit_initialization_mode(self):
        try:
            self._bad = self._check()
            if self._bad:
                self.log(self._bad, status=Fmi2Status.error)
                return
            import pinocchio as pin
            self._pin = pin
            with open(os.path.join(self.resources, "panda.urdf"), encoding="utf-8") as f:
                full = pin.buildModelFromXML(f.read())
            lock = [full.getJointId(n) for n in full.names if n.startswith("panda_finger_joint")]
            model = pin.buildReducedModel(full, lock, pin.neutral(full))
            model.gravity.linear = np.array([0.0, 0.0, -self.g])
            self._model, self._data = model, model.createData()
            self._tool = model.getFrameId(_TOOL)
            self._joint = model.frames[self._tool].parentJoint
            n = np.array([self.n_x, self.n_y, self.n_z], dtype=float)
            self._n = n / np.linalg.norm(n)
            self._y = np.array([getattr(self, f"q{i + 1}_0") for i in range(7)]
                               + [getattr(self, f"dq{i + 1}_0") for i in range(7)])
            self.contact = 1.0 if self._gap(self._y) > 0.0 else 0.0
            self._outputs(self._y)
        except Exception as exc:               # never let it reach pythonfmu
            self._bad = f"initialisation failed: {type(exc).__name__}: {exc}"
            self.log(self._bad, status=Fmi2Status.error)

    # ---------------------------------------------------------- dynamics
    def _gap(self, y):
        pin = self._pin
        pin.forwardKinematics(self._model, self._data, y[:7])
        p = pin.updateFramePlacement(self._model, self._data, self._tool).translation
        return float(self._n @ p - self.d_w)

    def _rhs(self, tau, contact):
        pin, model, data, n = self._pin, self._model, self._data, self._n
        jid, tool, b = self._joint, self._tool, self.b
        zero = [pin.Force.Zero() for _ in range(model.njoints)]

        def f(_t, y):
            q, dq = y[:7], y[7:]
            if not contact:
                return np.concatenate([dq, pin.aba(model, data, q, dq, tau - b * dq)])
            pin.forwardKinematics(model, data, q, dq)
            oMf = pin.updateFramePlacement(model, data, tool)
            v = pin.getFrameVelocity(model, data, tool, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).linear
            F_e = self.k_e * float(n @ oMf.translation - self.d_w) + self.b_e * float(n @ v)   # (2)
            oMi = data.oMi[jid]
            f_loc = oMi.rotation.T @ (-F_e * n)         # the surface pushes back along -n
            r_loc = oMi.actInv(oMf).translation
            fext = list(zero)
            fext[jid] = pin.Force(f_loc, np.cross(r_loc, f_loc))
            return np.concatenate([dq, pin.aba(model, data, q, dq, tau - b * dq, fext)])
        return f

    def _outputs(self, y):
        pin, model, data, n = self._pin, self._model, self._data, self._n
        q, dq = y[:7], y[7:]
        for i in range(7):
            setattr(self, f"q{i + 1}", float(q[i]))
            setattr(self, f"dq{i + 1}", float(dq[i]))
        J = pin.computeFrameJacobian(model, data, q, self._tool, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        p = data.oMf[self._tool].translation
        Jn = n @ J[:3]
        self.p_x, self.p_y, self.p_z = (float(a) for a in p)
        self.x_n = float(n @ p - self.d_w)
        self.v_n = float(Jn @ dq)
        self.F_e = self.k_e * self.x_n + self.b_e * self.v_n if self.contact > 0.5 else 0.0   # (2)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        self.Lambda_n = 1.0 / float(Jn @ np.linalg.solve(M, Jn))

    def do_step(self, current_time, step_size):
        if self._bad:
            self.log(self._bad, status=Fmi2Status.error)
            return False
        try:
            return self._step(current_time, step_size)
        except Exception as exc:
            self.log(f"do_step at t = {current_time}: {type(exc).__name__}: {exc}", status=Fmi2Status.error)
            return False

    def _step(self, t0, h):
        tau = np.array([getattr(self, f"tau{i + 1}") for i in range(7)], dtype=float)
        if not np.all(np.isfinite(tau)):
            self.log(f"t = {t0}: a joint torque is not finite ({tau.tolist()})", status=Fmi2Status.error)
            return False
        t, t_end, y = t0, t0 + h, self._y
        extra = {"max_step": self.max_step} if self.max_step > 0.0 else {}
        while t_end - t > 1e-15 * max(1.0, abs(t_end)):
            contact = self.contact > 0.5

            def gap(_t, s):
                return self._gap(s)
            gap.terminal = True
            gap.direction = -1.0 if contact else 1.0
            sol = solve_ivp(self._rhs(tau, contact), (t, t_end), y, method="DOP853", rtol=self.tol,
                            atol=self.tol * 1e-3, events=gap, **extra)
            if sol.status == -1:
                self.log(f"t = {t}: integration failed: {sol.message}", status=Fmi2Status.error)
                return False
            if sol.status == 1 and sol.t_events[0].size:
                t = float(sol.t_events[0][0])
                y = sol.y_events[0][0]
                self.contact = 0.0 if contact else 1.0
                self.t_event = t
                self.events += 1.0
            else:
                y = sol.y[:, -1]
                t = t_end
            if not np.all(np.isfinite(y)):
                self.log(f"t = {t}: the state is not finite", status=Fmi2Status.error)
                return False
        self._y = y
        self._outputs(y)
        return True
