"""The rigid plant (1)-(2) as a pythonfmu Co-Simulation slave: a second,
independent FMU of the same plant, integrated by scipy with event location.

Built in the tests with ``pythonfmu build -f RigidContactPy.py``; the test
suite swaps it in for the reference FMU and compares results.

Fault injection for the tests (parameters, off by default; each acts from
the given simulation time on): ``fail_at`` do_step returns False, which
pythonfmu answers with fmi2Discard and fmi2GetBooleanStatus(fmi2Terminated)
true (FMI 2's stop request), ``nan_at`` the output v is nan, ``inf_at`` the output F_e
overflows to inf.  A test that cannot set start values (the command line)
sets them by the environment: ``FMU_SWITCH_TWIN_FAULTS="fail_at=0.05"``.
(No fault raises: a Python exception inside a pythonfmu slave makes it
return fmi2Fatal and, in pythonfmu 0.7, corrupts the host interpreter's
memory -- seen as a later segfault.)
"""

import os

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status
from scipy.integrate import solve_ivp


class RigidContactPy(Fmi2Slave):

    author = "fmu_switch tests"
    description = "1-DOF manipulator against a Kelvin-Voigt wall, eqs. (1)-(2), scipy-integrated"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.F_c = 0.0
        self.M, self.b, self.k_e, self.b_e = 1.0, 0.0, 1e6, 10.0
        self.x0, self.v0 = -0.01, 0.0
        self.fail_at = 1e300   # fault injection for the tests: do_step fails from this time on
        self.nan_at = self.inf_at = 1e300
        for item in filter(None, os.environ.get("FMU_SWITCH_TWIN_FAULTS", "").split(",")):
            name, _, value = item.partition("=")
            setattr(self, name.strip(), float(value))
        self.time = 0.0
        self.x, self.v, self.F_e = self.x0, self.v0, 0.0
        self.F_c_init = float("nan")   # F_c as the master set it during initialisation
        self.register_variable(Real("F_c", causality=Fmi2Causality.input))
        for name in ("x", "v", "F_e", "F_c_init"):
            self.register_variable(Real(name, causality=Fmi2Causality.output))
        for name in ("M", "b", "k_e", "b_e", "x0", "v0", "fail_at", "nan_at", "inf_at"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable))

    def setup_experiment(self, start_time, stop_time, tolerance):
        self.time = start_time

    def exit_initialization_mode(self):
        self.F_c_init = self.F_c
        self.x, self.v = self.x0, self.v0
        self._outputs()

    def _outputs(self):
        # (2) Kelvin-Voigt wall
        self.F_e = self.k_e * self.x + self.b_e * self.v if self.x > 0.0 else 0.0
        if self.time >= self.nan_at:
            self.v = float("nan")
        if self.time >= self.inf_at:
            self.F_e = self.F_e * 1e308 * 1e308 if self.F_e else float("inf")

    def do_step(self, current_time, step_size):
        if current_time >= self.fail_at:
            self.log(f"injected fault at t = {current_time}", status=Fmi2Status.error)
            return False
        t, t_end, y = current_time, current_time + step_size, np.array([self.x, self.v])

        def rhs(_, s, contact):
            F_e = self.k_e * s[0] + self.b_e * s[1] if contact else 0.0   # (2)
            return [s[1], (self.F_c - self.b * s[1] - F_e) / self.M]       # (1)

        def gap(_, s, contact):
            return s[0]
        gap.terminal = True

        while t < t_end:
            contact = y[0] > 0.0 or (y[0] == 0.0 and y[1] > 0.0)
            sol = solve_ivp(rhs, (t, t_end), y, args=(contact,), events=gap, method="LSODA",
                            rtol=1e-11, atol=1e-14)
            y = sol.y[:, -1].copy()
            if sol.status == 1:     # crossed the wall: restart in the other mode
                t = float(sol.t_events[0][0])
                y = sol.y_events[0][0].copy()
                y[0] = 0.0
                # nudge into the new mode by the direction of motion
                y[0] = np.copysign(1e-300, y[1])
            else:
                t = t_end
        self.x, self.v = float(y[0]), float(y[1])
        self.time = t_end
        self._outputs()
        return True
