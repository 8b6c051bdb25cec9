"""The PlanarArm FMU against an independent integration of the same arm.

The FMU integrates the end effector in the wall frame with its own
Dormand-Prince 5(4) and located contact events (C); the reference
integrates the joints with scipy's DOP853 and event location (Python).
Both at relative tolerance 1e-10, so they agree to ~1e-10 of the state's
scale: ``|x_n| <= 1e-11 m`` at 0.1 m reach-scale nominal, and ``F_e`` to
``k_e`` times that.
"""

import numpy as np

import fmu_switch as fs
import pytest

from fmu_switch.arm.model import ContactPlane
from fmu_switch.arm import (PlanarArm, PlanarArmFMU, ReferenceArm, planar_arm_fmu, load_arm_scenario,
                            simulate_planar)
from fmu_switch.errors import FmuError

#: gravity, joint friction, a tilted wall, the exact model (so the arm reaches the wall)
OVERRIDES = dict(g=9.81, b1=0.2, b2=0.1, theta_n=0.3, rate=20000.0, t_end=0.14, mass_scale=1.0)
X_TOL = 1e-11          # m
F_TOL = 1e6 * X_TOL + 10.0 * 1e-9   # N: k_e x_tol + b_e v_tol


@pytest.fixture(scope="module")
def runs():
    return {p: simulate_planar("planar-press", overrides=OVERRIDES, plant=p)
            for p in ("fmu", "fmu3", "reference")}


def test_closed_loop_fmu_matches_scipy(runs):
    a, b = runs["fmu"], runs["reference"]
    assert a.attrs["status"] == b.attrs["status"] == "ok"
    contact = a["mode"].to_numpy() == "contact"
    assert contact.sum() > 100                       # the run does press on the wall
    assert (a["mode"] == b["mode"]).all()
    np.testing.assert_allclose(a["x"], b["x"], rtol=0, atol=X_TOL)
    np.testing.assert_allclose(a["x_tan"], b["x_tan"], rtol=0, atol=X_TOL)
    np.testing.assert_allclose(a["F_e"], b["F_e"], rtol=0, atol=F_TOL)
    np.testing.assert_allclose(a[["q1", "q2"]], b[["q1", "q2"]], rtol=0, atol=X_TOL / 0.1)
    # the FMU's Lambda_n output (C) is the model's (Python)
    np.testing.assert_allclose(a["Lambda_n"], b["Lambda_n"], rtol=1e-9)


def test_fmi3_is_fmi2(runs):
    a, c = runs["fmu"], runs["fmu3"]
    cols = ["x", "v", "F_e", "q1", "q2", "dq1", "dq2", "x_tan", "v_tan"]
    np.testing.assert_array_equal(a[cols].to_numpy(), c[cols].to_numpy())


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_model_exchange_matches_scipy(fmi_version):
    # open loop: a constant torque pushing the end effector into the wall; CVode
    # on the FMU's derivatives and event indicators against the reference
    from fmpy import simulate_fmu
    arm, wall = PlanarArm(), ContactPlane(theta_n=0.0, d_w=0.8)
    q0 = arm.inverse_kinematics((0.798, -0.2))
    tau = arm.jacobian(q0).T @ np.array([3.0, 0.0])          # 3 N towards the wall
    start = {**arm.to_dict(), **wall.to_dict(), "q1_0": q0[0], "q2_0": q0[1],
             "tau1": tau[0], "tau2": tau[1]}
    r = simulate_fmu(str(planar_arm_fmu(fmi_version)), fmi_type="ModelExchange", stop_time=0.05, output_interval=1e-3,
                     start_values=start, relative_tolerance=1e-10,
                     output=["x_n", "v_n", "F_e", "q1", "q2"])
    ref = ReferenceArm(arm, wall, q0)
    x, F = [ref.outputs()["x_n"]], [ref.outputs()["F_e"]]
    t = r["time"]
    for k in range(1, len(r)):            # fmpy adds a row on each side of an event
        if t[k] > t[k - 1]:
            ref.step(tau, t[k] - t[k - 1])
        x.append(ref.outputs()["x_n"])
        F.append(ref.outputs()["F_e"])
    assert ref.events >= 1 and max(F) > 1.0                  # it hit the wall
    # CVode's global error at rtol 1e-10 (its nominal 1e-2 m): well below 1e-8 m
    np.testing.assert_allclose(r["x_n"], x, rtol=0, atol=1e-8)
    single = np.r_[t[1:] > t[:-1], True] & np.r_[True, t[1:] > t[:-1]]   # not at an event
    np.testing.assert_allclose(r["F_e"][single], np.array(F)[single], rtol=0, atol=1e-2)


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_fmu_refuses_bad_parameters_and_singular_start(fmi_version):
    arm, wall = PlanarArm(), ContactPlane(theta_n=0.0, d_w=0.6)
    # m2 = 0 passes no Python check here: PlanarArm would refuse it, so bypass it
    p = PlanarArmFMU(arm, wall, (-0.9, 1.8), fmi_version=fmi_version)
    p._values["m2"] = 0.0
    with pytest.raises(FmuError, match="m2"):
        p.start()
    p.close()
    p = PlanarArmFMU(arm, wall, (-0.9, 0.0), fmi_version=fmi_version)
    with pytest.raises(FmuError, match="singularity"):
        p.start()
    p.close()


def test_arm_leaving_its_reach_is_an_error_not_nan():
    # open loop into the stretched singularity: the run ends as 'fmu-error' (the shared run-status
    # vocabulary: an FMI call failed) with the FMU's message
    s = load_arm_scenario("planar-press", overrides={"t_end": 0.3, "x_tan0": -0.2})
    from fmu_switch.arm.loop import ArmCommand

    class Push:
        def command(self, *a, **k):
            return ArmCommand(np.array([0.0, -20.0]), 0.0, 0.0, 1.0, False)
    df = simulate_planar(s, controller=Push())
    assert df.attrs["status"] == "fmu-error"
    assert "singularity" in df.attrs["error"]
    assert np.isfinite(df[["x", "v", "q1", "q2"]].to_numpy()).all()


def test_a_freed_arm_fmu_leaves_no_dangling_logger(tmp_path):
    # fmpy's logger proxy calls the Python logger registered last, for every FMU;
    # after a PlanarArmFMU is freed, an FMU with fmpy's default callbacks that logs
    # must not call into freed memory (it crashed the process before)
    import subprocess
    import sys
    code = """
import gc
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmu_switch.arm import planar_arm_fmu, simulate_planar
simulate_planar("planar-press", t_end=0.001)
gc.collect()
path = str(planar_arm_fmu())
md = read_model_description(path)
f = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier="PlanarArm", instanceName="x")
f.instantiate()
f.setupExperiment(startTime=0.0)
f.enterInitializationMode()
try:
    f.setReal([12], [-1.0])          # m1 < 0: refused, logged
except Exception:
    pass
print("alive")
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "alive" in r.stdout, (r.returncode, r.stderr[-2000:])


@pytest.mark.parametrize("h", [1e-3, 1e-2])
def test_contact_events_inside_long_steps(h):
    # open loop: approaching at 0.05 m/s under a constant 20 N push, the end effector
    # bounces on the wall, several makes and breaks inside one communication step of
    # 10 ms; each is located inside doStep
    arm, wall = PlanarArm(b1=0.05), ContactPlane(theta_n=0.0, d_w=0.8)
    q0 = arm.inverse_kinematics((0.7995, 0.0))
    dq0 = np.linalg.solve(arm.jacobian(q0), [0.05, 0.0])
    tau = arm.jacobian(q0).T @ np.array([20.0, 0.0])
    fmu, ref = PlanarArmFMU(arm, wall, q0, dq0), ReferenceArm(arm, wall, q0, dq0)
    fmu.start()
    most = 0
    try:
        for _ in range(int(round(0.05 / h))):
            before = ref.events
            fmu.step(tau, h)
            ref.step(tau, h)
            most = max(most, ref.events - before)
            a, b = fmu.outputs(), ref.outputs()
            assert a["x_n"] == pytest.approx(b["x_n"], abs=X_TOL)
            assert a["v_n"] == pytest.approx(b["v_n"], abs=1e3 * X_TOL)
            assert a["F_e"] == pytest.approx(b["F_e"], abs=F_TOL)
    finally:
        fmu.close()
    assert ref.events >= 4
    if h == 1e-2:
        assert most >= 2                    # several contact changes inside one step


def test_non_finite_torque_is_refused():
    arm, wall = PlanarArm(), ContactPlane(theta_n=0.0, d_w=0.6)
    p = PlanarArmFMU(arm, wall, (-0.9, 1.8))
    p.start()
    try:
        with pytest.raises(FmuError, match="tau1.*not finite"):
            p.step((float("nan"), 0.0), 1e-5)
    finally:
        p.close()


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_fmu_state_restores_the_integrator(fmi_version):
    # the integrator's step size is part of the FMU state: a restored (or
    # deserialized) state repeats the same steps bit for bit
    arm, wall = PlanarArm(), ContactPlane(theta_n=0.0, d_w=0.8)
    q0 = arm.inverse_kinematics((0.7995, 0.0))
    dq0 = np.linalg.solve(arm.jacobian(q0), [0.05, 0.0])
    tau = arm.jacobian(q0).T @ np.array([20.0, 0.0])
    p = PlanarArmFMU(arm, wall, q0, dq0, fmi_version=fmi_version)
    p.start()
    f = p._fmu
    try:
        for _ in range(5):
            p.step(tau, 1e-3)
        state = f.getFMUState() if fmi_version == 3 else f.getFMUstate()
        blob = (f.serializeFMUState(state) if fmi_version == 3 else f.serializeFMUstate(state))
        t_mark = p.time
        first = []
        for _ in range(10):
            p.step(tau, 1e-3)
            first.append(list(p.outputs().values()))
        for restore in ("state", "bytes"):
            if restore == "state":
                (f.setFMUState if fmi_version == 3 else f.setFMUstate)(state)
            else:
                s2 = (f.deserializeFMUState(blob) if fmi_version == 3 else f.deSerializeFMUstate(blob))
                (f.setFMUState if fmi_version == 3 else f.setFMUstate)(s2)
            p.time = t_mark
            again = []
            for _ in range(10):
                p.step(tau, 1e-3)
                again.append(list(p.outputs().values()))
            np.testing.assert_array_equal(np.array(again), np.array(first))
    finally:
        p.close()


def test_the_planar_arm_fmu_through_model_exchange_meets_the_scipy_integration():
    """interface="me": the master integrates PlanarArm's Model Exchange interface (CVode at
    rtol 1e-12, the gap as event indicator) at 20 kHz through the impact; against the
    independent scipy integration in joint coordinates (DOP853, the gap a located event)."""
    from fmu_switch.arm.planar.cosim import simulate_planar
    ref = simulate_planar("planar-press", t_end=0.11, rate=2e4, plant="reference")
    me = simulate_planar("planar-press", t_end=0.11, rate=2e4, interface="me", tol=1e-12)
    assert me.attrs["status"] == "ok" and me.attrs["interface"] == "me" and len(me) == len(ref) == 2201
    rel = {c: np.abs(me[c].to_numpy() - ref[c].to_numpy()).max() / np.abs(ref[c].to_numpy()).max()
           for c in ("x", "v", "F_e", "q1", "q2")}
    # measured 1.3e-8 (x), 8.5e-7 (F_e), 1.2e-10 (q1), 1.7e-10 (q2) at rtol 1e-12
    assert rel["x"] < 1e-7 and rel["F_e"] < 5e-6 and rel["q1"] < 1e-9 and rel["q2"] < 1e-9, rel
    assert ((me["x"] > 0) == (ref["x"] > 0)).all() and (ref["x"] > 0).any()   # the same samples in contact


def test_fmu_switch_simulate_takes_the_interface_of_an_arm_and_refuses_it_by_name_where_there_is_none():
    from fmu_switch.errors import ParameterError
    assert fs.simulate("planar-press", t_end=0.002, interface="me").attrs["interface"] == "me"
    with pytest.raises(ParameterError, match="interface.*Co-Simulation only"):
        fs.simulate("panda-press", t_end=0.01, interface="me")


def test_a_failed_model_exchange_period_is_an_fmu_error_naming_the_call_and_the_fmus_reason():
    """k_p = 1e9 flings the arm into a singularity: in Model Exchange the FMU refuses the state
    CVode hands it; the fault names the integration and its status as a 1-DOF ME plant's would,
    and the message carries the FMU's own error."""
    from fmu_switch.arm.planar.cosim import simulate_planar
    df = simulate_planar("planar-press", t_end=0.05, overrides={"k_p": 1e9}, interface="me")
    f = df.attrs["fault"]
    assert df.attrs["status"] == "fmu-error" and df.attrs["interface"] == "me"
    assert (f["function"], f["status"], f["status_name"]) == ("fmi2 Model Exchange integration", 3, "Error")
    assert f["time"] == df.attrs["stopped_at"] == df["time"].iloc[-1]
    assert "the FMU said: [Error] SetContinuousStates: x[0] = nan is not finite" in df.attrs["error"]
