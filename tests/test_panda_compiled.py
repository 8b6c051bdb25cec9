"""The 7-joint arm in compiled code against pinocchio: the C model generated from the URDF
(M by CRBA, h by RNEA, J, dJ/dt dq, the tool pose, Lambda_n) to ~1e-15 relative, log3, the C
operational-space law against PandaController.command, the arm loop's C stretch bit for bit
its Python rows, and the compiled FMU's description and dependencies (self-contained)."""

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fmu_switch.arm.panda.model import missing_robot_packages
from fmu_switch.toolchain import c_compiler

if missing_robot_packages():
    pytest.skip(f"needs {', '.join(missing_robot_packages())} (the test extra)", allow_module_level=True)
if c_compiler() is None:
    pytest.skip("the compiled Panda needs a C compiler", allow_module_level=True)

from fmu_switch.arm.loop import run_arm_loop  # noqa: E402
from fmu_switch.arm.model import ContactPlane  # noqa: E402
from fmu_switch.arm.panda.compiled import compiled_panda_fmu, fmu_variables, law_library, panda_terms  # noqa: E402
from fmu_switch.arm.panda.cosim import compiled_law, panda_controller, panda_law, simulate_panda  # noqa: E402
from fmu_switch.arm.panda.model import Q_READY, Panda  # noqa: E402
from fmu_switch.arm.panda.plant import OUTPUTS, PLANT_VARIABLES, CompiledPandaFMU, ReferencePanda  # noqa: E402
from fmu_switch.arm.scenario import load_arm_scenario  # noqa: E402
from fmu_switch.errors import FmuError  # noqa: E402

ARMS = [Panda(), Panda(g=0.0, b=0.05), Panda(mass_scale=0.8)]


def _relative(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(1.0, np.max(np.abs(b))))


@pytest.mark.parametrize("arm", ARMS, ids=["urdf", "g0-b", "scaled"])
def test_c_model_matches_pinocchio(arm):
    """M (CRBA), h (RNEA), J, dJ/dt dq and the tool pose of the generated C model against pinocchio
    at 20 random states: measured <= 1.2e-15 relative; asserted 1e-12."""
    lib = law_library(arm)
    rng = np.random.default_rng(7)
    worst = {}
    for _ in range(20):
        q, dq = Q_READY + rng.uniform(-1.0, 1.0, 7), rng.uniform(-2.0, 2.0, 7)
        c = panda_terms(lib, q, dq, arm.g)
        P = arm.placement(q)
        ref = {"M": arm.mass_matrix(q), "h": arm.bias(q, dq), "J": arm.jacobian(q), "p": P.translation,
               "R": P.rotation, "dJdq": arm.jacobian_rate(q, dq)}
        for k, v in ref.items():
            worst[k] = max(worst.get(k, 0.0), _relative(c[k], v))
    print({k: f"{v:.1e}" for k, v in worst.items()})
    assert max(worst.values()) < 1e-12
    assert np.array_equal(c["M"], c["M"].T)


def test_fmu_outputs_and_lambda_n_match_pinocchio():
    """The compiled FMU's outputs at a start state: the tool point, x_n, v_n and Lambda_n (its C
    Cholesky solve) against pinocchio's within 1e-12 relative (measured <= 1e-15)."""
    arm = Panda()
    rng = np.random.default_rng(3)
    for normal in ((0.0, 0.0, -1.0), (0.3, -0.2, -1.0)):
        n = np.asarray(normal) / np.linalg.norm(normal)
        s = ContactPlane(normal=normal, d_w=-0.3)
        q, dq = Q_READY + rng.uniform(-0.5, 0.5, 7), rng.uniform(-1.0, 1.0, 7)
        p = CompiledPandaFMU(s, q, dq)
        p.start(0.0)
        y = p.outputs()
        p.close()
        Jn = arm.normal_jacobian(q, n)
        assert abs(y["Lambda_n"] - arm.normal_inertia(q, n)) < 1e-12 * y["Lambda_n"]
        assert np.max(np.abs([y["p_x"] - arm.position(q)[0], y["p_y"] - arm.position(q)[1],
                              y["p_z"] - arm.position(q)[2]])) < 1e-14
        assert abs(y["x_n"] - s.gap(arm.position(q))) < 1e-14
        assert abs(y["v_n"] - float(Jn @ dq)) < 1e-13


def test_log3_matches_pinocchio():
    """The orientation error's log3 from small angles to near pi: within 1e-15 rad up to 2 rad, 1e-12 rad
    near pi (measured 2.7e-13 at pi - 1e-3, where the axis is ill-conditioned: 1 / sin(th) = 1e3)."""
    import ctypes

    import pinocchio as pin
    lib = law_library()
    rng = np.random.default_rng(5)
    for th in (0.0, 1e-9, 1e-5, 0.3, 2.0, np.pi - 1e-3, np.pi - 1e-7):
        a = rng.normal(size=3)
        R = np.ascontiguousarray(pin.exp3(a / np.linalg.norm(a) * th))
        w = np.zeros(3)
        lib.fmu_switch_panda_log3(R.ctypes.data_as(ctypes.c_void_p), w.ctypes.data_as(ctypes.c_void_p))
        assert np.max(np.abs(w - pin.log3(R))) < (1e-12 if th > 3.0 else 1e-15), th


def test_c_law_matches_pandacontroller():
    """fmu_switch_panda_command against PandaController.command (pinocchio, numpy's LAPACK) at 30
    states near the press pose, both branches (3a)/(3b): the torques within 1e-12 relative to their
    largest (measured 3.7e-15), F_n and M_a within 1e-13, the same mode."""
    s = load_arm_scenario("panda-press")
    ctrl = panda_controller(s)
    c_law = compiled_law(s, panda_controller(s))
    arm, (q0, _) = s.arm(), s.initial_joints()
    rng = np.random.default_rng(0)
    worst = 0.0
    for k in range(30):
        q, dq = q0 + rng.uniform(-0.05, 0.05, 7), rng.uniform(-0.3, 0.3, 7)
        ref_plant = ReferencePanda(arm, s.plane(), q, dq)
        ref_plant.contact = bool(k % 2)
        y = ref_plant.outputs()
        y["x_n"] = 0.0005 if k % 2 else -0.001
        r = (-0.001, 0.01, 0.2, 8.0)
        tau, F_n, M_a, contact = c_law.command(y, *r)
        ref = ctrl.command(q, dq, y["x_n"], y["v_n"], y["F_e"], *r, np.asarray(s.point), s.orientation())
        worst = max(worst, float(np.max(np.abs(tau - ref.tau)) / np.max(np.abs(ref.tau))))
        assert contact == ref.contact
        assert abs(F_n - ref.F_n) <= 1e-13 * abs(ref.F_n)
        assert abs(M_a - ref.M_a) <= 1e-13 * ref.M_a
    print(f"C law against pinocchio's: {worst:.1e} relative")
    assert worst < 1e-12


@pytest.fixture(scope="module")
def press():
    s = load_arm_scenario("panda-press", overrides={"t_end": 0.26})
    return s, simulate_panda(s)


def test_c_stretch_is_bit_for_bit_the_python_loop(press):
    """panda-press through make and break: the rows of the C stretch (law and exchange in C) equal
    those of the arm loop in Python calling the same C law each sample, bit for bit."""
    s, df = press
    q0, dq0 = s.initial_joints()
    law = dataclasses.replace(panda_law(s), native=None)
    plant = CompiledPandaFMU(s.plane(), q0, dq0, g=s.g, b=s.b, tol=1e-11, arm=s.arm())
    slow = run_arm_loop(s, plant, law)
    assert df.attrs["status"] == slow.attrs["status"] == "ok"
    assert (df["mode"] == "contact").any() and df["F_e"].max() > 5.0
    assert np.array_equal(df.drop(columns="mode").to_numpy(), slow.drop(columns="mode").to_numpy())
    assert (df["mode"] == slow["mode"]).all()


def test_compiled_run_matches_the_pinocchio_law_on_the_reference_plant(press):
    """The whole compiled run (C plant, C law) against the pinocchio law on scipy's CRBA/RNEA plant at
    rtol 1e-10: the joints within 1e-10 rad (measured 1.5e-14), the force within 1e-5 N (3.4e-9)."""
    s, df = press
    ref = simulate_panda(s, plant="reference", law="python", tol=1e-10)
    qs = [f"q{i}" for i in range(1, 8)]
    dq = np.max(np.abs(df[qs].to_numpy() - ref[qs].to_numpy()))
    dF = np.max(np.abs(df["F_e"].to_numpy() - ref["F_e"].to_numpy()))
    print(f"compiled run against pinocchio law + scipy plant: {dq:.1e} rad, {dF:.1e} N")
    assert dq < 1e-10 and dF < 1e-5
    assert (df["mode"] == ref["mode"]).all()


def test_compiled_fmu_is_valid_and_self_contained():
    """fmpy validate is clean; the variables are the pythonfmu plant's, outputs at value references
    0..23 in OUTPUTS order; the binary needs the C library and libm only and names no folder of
    this machine (checkout, cache)."""
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu
    fmu = compiled_panda_fmu()
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    assert set(PLANT_VARIABLES) <= set(vr)
    assert [vr[n] for n in OUTPUTS] == list(range(len(OUTPUTS)))
    assert [v[0] for v in fmu_variables()] == [v.name for v in md.modelVariables]
    binary = next(fmu.with_suffix("").glob("binaries/*/PandaPlant.*"))
    data = binary.read_bytes()
    for folder in (Path(__file__).resolve().parents[1], fmu.parent):
        assert str(folder).encode() not in data
    if sys.platform.startswith("linux"):
        out = subprocess.run(["readelf", "-d", str(binary)], capture_output=True, text=True)
        if out.returncode == 0:
            needed = {line.split("[")[1].split("]")[0] for line in out.stdout.splitlines() if "(NEEDED)" in line}
            assert needed <= {"libm.so.6", "libc.so.6"}, needed


def test_default_plant_is_the_compiled_fmu_and_bad_choices_are_named(press):
    s, df = press
    assert Path(df.attrs["fmu"]).name.startswith("PandaPlant-")
    assert df.attrs["model_name"] == "PandaPlant"
    with pytest.raises(FmuError, match="plant = 'nope' is not allowed; expected one of compiled, fmu, reference"):
        simulate_panda(s, plant="nope")
    with pytest.raises(FmuError, match="law = 'nope' is not allowed"):
        simulate_panda(s, law="nope")
