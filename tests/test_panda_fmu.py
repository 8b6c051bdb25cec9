"""The PandaPlant FMUs against an independent integration (CRBA/RNEA through the package's
Panda, the force through J_n^T, scipy DOP853 with events): the pythonfmu one (pinocchio ABA
with the surface force as an external force, DOP853 with located events) and the compiled
one (C generated from the model, CRBA/RNEA, Dormand-Prince 5(4) with located events); their
contact make and break times against a bisection of the gap in time; fmpy validate; named
bad input. Each test runs on both plants (the ``plant`` fixture)."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fmu_switch.arm.panda.model import missing_robot_packages

if missing_robot_packages():
    pytest.skip(f"needs {', '.join(missing_robot_packages())} (the test extra)", allow_module_level=True)

from fmu_switch.arm.model import ContactPlane  # noqa: E402
from fmu_switch.arm.panda.model import Q_READY, Panda  # noqa: E402
from fmu_switch.arm.panda.plant import CompiledPandaFMU, PandaFMU, ReferencePanda, build_panda_fmu  # noqa: E402
from fmu_switch.errors import FmuError  # noqa: E402
from fmu_switch.toolchain import c_compiler  # noqa: E402

H = 1e-3


class Plant:
    """One of the two FMUs: its file, how to open it, and the tolerances its comparison runs at."""

    def __init__(self, kind, path, tol, ref_rtol, ref_atol, dq_max, dt_max):
        self.kind, self.path, self.tol = kind, path, tol
        self.ref_rtol, self.ref_atol, self.dq_max, self.dt_max = ref_rtol, ref_atol, dq_max, dt_max

    def __call__(self, surface, q0, dq0=None, **kw):
        kw.setdefault("tol", self.tol)
        if self.kind == "compiled":
            return CompiledPandaFMU(surface, q0, dq0, path=self.path, **kw)
        return PandaFMU(self.path, surface, q0, dq0, **kw)


@pytest.fixture(scope="module", params=["pythonfmu", "compiled"])
def plant(request, tmp_path_factory):
    if request.param == "pythonfmu":
        pytest.importorskip("pythonfmu")
        # both DOP853 at rtol 1e-10: measured 2e-14..2.4e-13 rad, 1.5e-8 N, event times to 1e-15 s
        return Plant("pythonfmu", build_panda_fmu(tmp_path_factory.mktemp("panda")), 1e-10, 1e-10, 1e-13,
                     1e-11, 1e-11)
    if c_compiler() is None:
        pytest.skip("the compiled PandaPlant needs a C compiler")
    from fmu_switch.arm.panda.compiled import compiled_panda_fmu
    # Dormand-Prince 5(4) at tol 1e-13 against DOP853 at rtol 1e-12 (the 5th-order pair needs the
    # tighter tolerance for the same accuracy): measured 2.9e-14..1.4e-13 rad, 3e-9 N, 9e-15 s
    return Plant("compiled", compiled_panda_fmu(), 1e-13, 1e-12, 1e-15, 1e-12, 1e-13)


@pytest.fixture(scope="module")
def fmu(plant):
    return plant.path


def q_of(y):
    return np.array([y[f"q{i}"] for i in range(1, 8)])


def dq_of(y):
    return np.array([y[f"dq{i}"] for i in range(1, 8)])


def torque(arm, surface, y, k, push):
    """Gravity compensation, a joint-space wobble, and a push along n that reverses at k = 60."""
    q = q_of(y)
    sign = 1.0 if k < 60 else -1.5
    return (arm.gravity(q) + 0.4 * np.sin(0.05 * k + np.arange(7))
            + arm.normal_jacobian(q, surface.n) * push * sign)


def run(plant, arm, surface, n=120, push=25.0):
    plant.start(0.0)
    rows = []
    for k in range(n + 1):
        y = plant.outputs()
        rows.append(y)
        if k < n:
            plant.step(torque(arm, surface, y, k, push), H)
    plant.close()
    return rows


def test_fmpy_validate_is_clean(fmu):
    from fmpy.validation import validate_fmu
    assert validate_fmu(str(fmu)) == []


@pytest.mark.parametrize("normal,g,b", [((0.0, 0.0, -1.0), 9.81, 0.0),
                                        ((0.2, -0.1, -1.0), 9.81, 0.05),
                                        ((1.0, 0.0, 0.0), 0.0, 0.0)])
def test_fmu_matches_an_independent_integration_through_make_and_break(plant, normal, g, b):
    """The pythonfmu plant and the reference at rtol 1e-10 (measured here: 2e-14..2.4e-13 rad,
    1.5e-8 N, event times to 1e-15 s): asserted within 1e-11 rad, 1e-6 N and 1e-11 s; the
    compiled plant at tol 1e-13 and the reference at 1e-12 (measured 2.9e-14..1.4e-13 rad,
    3e-9 N, 9e-15 s): asserted within 1e-12 rad, 1e-6 N and 1e-13 s."""
    arm = Panda(g=g, b=b)
    n = np.asarray(normal) / np.linalg.norm(normal)
    surface = ContactPlane(normal=normal, d_w=float(n @ arm.position(Q_READY)) + 0.004)   # 4 mm away
    a = run(plant(surface, Q_READY, g=g, b=b), arm, surface)
    r = run(ReferencePanda(arm, surface, Q_READY, rtol=plant.ref_rtol, atol=plant.ref_atol), arm, surface)
    assert a[-1]["events"] >= 2 and a[-1]["events"] == r[-1]["events"]      # made and broke
    assert max(x["F_e"] for x in a) > 5.0
    dq = max(np.max(np.abs(q_of(x) - q_of(y))) for x, y in zip(a, r))
    dF = max(abs(x["F_e"] - y["F_e"]) for x, y in zip(a, r))
    print(f"{plant.kind}, normal {normal}: max |q_fmu - q_ref| = {dq:.2e} rad, max |dF_e| = {dF:.2e} N, "
          f"events {a[-1]['events']:.0f}, t_event {a[-1]['t_event']:.12f} vs {r[-1]['t_event']:.12f}")
    assert dq < plant.dq_max
    assert dF < 1e-6
    assert abs(a[-1]["t_event"] - r[-1]["t_event"]) < plant.dt_max
    for x, y in zip(a, r):
        assert abs(x["Lambda_n"] - arm.normal_inertia(q_of(x), surface.n)) < 1e-9 * x["Lambda_n"]
        assert x["contact"] == y["contact"]


def _bisect(f, lo, hi, tol=1e-13):
    flo = f(lo)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if (f(mid) > 0) == (flo > 0):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@pytest.mark.parametrize("phase", ["make", "break"])
def test_contact_change_is_located_where_a_bisection_of_the_gap_puts_it(plant, phase):
    """One communication step of 6 ms over which the tool crosses the plane. The reference
    integrates the branch of (2) it starts in from the step's start to t (DOP853, rtol 1e-12,
    no events) and bisects x_n(t) = 0."""
    arm = Panda()
    s = ContactPlane(normal=(0.0, 0.0, -1.0), d_w=-0.45)
    p0 = arm.position(Q_READY)
    if phase == "make":
        q0 = arm.inverse_kinematics(p0 * [1, 1, 0] + [0, 0, 0.45005])    # 0.05 mm above
        f_n = 30.0
        contact = False
    else:
        q0 = arm.inverse_kinematics(p0 * [1, 1, 0] + [0, 0, 0.4498])   # 0.2 mm in
        f_n = -30.0
        contact = True
    tau = arm.gravity(q0) + arm.normal_jacobian(q0, s.n) * f_n
    p = plant(s, q0, tol=1e-10)
    p.start(0.0)
    assert p.outputs()["contact"] == (1.0 if contact else 0.0)
    p.step(tau, 0.006)
    y = p.outputs()
    p.close()
    assert y["events"] >= 1

    def rhs(t, z):
        q, dq = z[:7], z[7:]
        f = None
        if contact:
            Jn = arm.normal_jacobian(q, s.n)
            f = -s.n * (s.k_e * s.gap(arm.position(q)) + s.b_e * float(Jn @ dq))
        return np.r_[dq, arm.acceleration(q, dq, tau, f_tool=f)]

    def gap_at(t):
        sol = solve_ivp(rhs, (0.0, t), np.r_[q0, np.zeros(7)], method="DOP853", rtol=1e-12, atol=1e-15)
        return s.gap(arm.position(sol.y[:7, -1]))
    first = y["t_event"] if y["events"] == 1 else None
    if first is None:           # it bounced back within the step: bisect before the first change
        pytest.fail(f"{y['events']} events in one step; the test wants one")
    t_ref = _bisect(gap_at, 1e-6, 0.006)
    print(f"{plant.kind} {phase}: FMU t_event = {first:.12f} s, bisection {t_ref:.12f} s, diff {first - t_ref:.1e}")
    assert abs(first - t_ref) < 1e-11          # measured 5e-14 (make), 1e-13 (break); compiled 4e-14, 3e-14


def test_refused_parameter_and_torque_end_with_the_fmus_message(plant, fmu):
    s = ContactPlane(normal=(0.0, 0.0, -1.0), d_w=-0.30)
    p = plant(s, Q_READY)
    p._values["k_e"] = -1.0
    with pytest.raises(FmuError, match=r"k_e = -1(\.0)? is not allowed"):
        p.start(0.0)
        p.step(np.zeros(7), H)
    p.close()
    p = plant(s, Q_READY)
    p.start(0.0)
    with pytest.raises(FmuError, match="not finite"):
        p.step([0.0, np.nan, 0, 0, 0, 0, 0], H)
    p.close()
    with pytest.raises(FmuError, match="not found"):
        PandaFMU(fmu.parent / "nothing.fmu", s, Q_READY)
