"""Modelica's PlanarArm (modelica/FmuSwitch/Arms.mo) against the independent integration.

rumoca (the project's Modelica checker) compiles and simulates
``FmuSwitch.Arms.PlanarArmPush``: constant torques push the end effector
into the wall, with make and break of contact. The same arm and torques in
:class:`fmu_switch.arm.ReferenceArm` (scipy DOP853 with events) must agree
to rumoca's tolerance (rtol 1e-10) times the 2 mm scale of the motion.
"""

from pathlib import Path

import numpy as np
import pytest

from fmu_switch.arm import PlanarArm, ReferenceArm
from fmu_switch.arm.model import ContactPlane

rumoca = pytest.importorskip("rumoca")
PACKAGE = Path(__file__).resolve().parents[1] / "modelica" / "FmuSwitch" / "package.mo"


@pytest.mark.parametrize("model, counts", [("FmuSwitch.Arms.PlanarArm", (21, 21, 4)),
                                           ("FmuSwitch.Arms.PlanarArmPush", (23, 23, 4))])
def test_arm_models_are_balanced_without_loops(model, counts):
    st = rumoca.Session().load(str(PACKAGE), model=model).structure()
    assert st.is_balanced and st.is_matched and st.n_algebraic_loops == 0, st
    assert (st.n_equations, st.n_unknowns, st.n_states) == counts


def test_push_matches_the_reference_integration():
    m = rumoca.Session().load(str(PACKAGE), model="FmuSwitch.Arms.PlanarArmPush")
    r = m.simulate(t=(0.0, 0.05), dt=1e-4,
                   config=rumoca.SimConfig(solver="rk-like", rtol=1e-10, atol=1e-12))
    t = np.asarray(r.time)
    on = np.abs(t / 1e-4 - np.round(t / 1e-4)) < 1e-8       # output grid, not the event points
    x = np.asarray(r["arm.x_n"])[on]
    F = np.asarray(r["arm.F_e"])[on]
    q0 = (np.asarray(r["arm.q1"])[0], np.asarray(r["arm.q2"])[0])
    ref = ReferenceArm(PlanarArm(), ContactPlane(theta_n=0.0, d_w=0.8), q0)
    xr, Fr = [ref.outputs()["x_n"]], [ref.outputs()["F_e"]]
    for _ in range(len(x) - 1):
        ref.step((0.0, -0.904), 1e-4)
        xr.append(ref.outputs()["x_n"])
        Fr.append(ref.outputs()["F_e"])
    assert ref.events >= 2 and max(Fr) > 1.0            # hit, and bounced off
    np.testing.assert_allclose(x, xr, rtol=0, atol=1e-9)
    np.testing.assert_allclose(F, Fr, rtol=0, atol=1e-3)
