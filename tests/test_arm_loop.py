"""The one arm loop (fmu_switch.arm.loop): both arms on it, with the 1-DOF result contract
(every attrs key, RunStatus and Fault), the divergence bound declared by the plant, and a
plant's failure reported as a 1-DOF run's would be."""

from __future__ import annotations

import math

import numpy as np
import pytest

import fmu_switch as fs
from fmu_switch.arm.loop import run_arm
from fmu_switch.arm.planar.cosim import planar_law, simulate_planar
from fmu_switch.arm.loop import ONE_DOF_COLUMNS, ArmLaw, ArmStep, run_arm_loop
from fmu_switch.arm.scenario import load_arm_scenario
from fmu_switch.errors import FmuError
from fmu_switch.status import RunStatus


class _Mass:
    """A unit mass along the normal under a held force, integrated exactly (x'' = u), with a
    wall nowhere: the plant of the loop's own tests. ``fail_at`` raises as an FMU would."""

    DIVERGED = 0.5

    def __init__(self, x0=-0.01, v0=0.0, fail_at=None, nan_at=None):
        self.x, self.v, self.t = x0, v0, 0.0
        self.fail_at, self.nan_at, self.closed = fail_at, nan_at, False

    def describe(self):
        return {"model_name": "Mass", "fmi_version": None, "guid": None, "fmu": None}

    def start(self, t0):
        self.t = t0

    def outputs(self):
        v = math.nan if self.nan_at is not None and self.t >= self.nan_at - 1e-12 else self.v
        return {"x_n": self.x, "v_n": v, "F_e": 0.0}

    def step(self, tau, h):
        if self.fail_at is not None and self.t >= self.fail_at - 1e-12:
            raise FmuError("Mass: the step failed")
        u = tau[0]
        self.x, self.v, self.t = self.x + self.v * h + 0.5 * u * h * h, self.v + u * h, self.t + h

    def close(self):
        self.closed = True


def _push(force):
    """A law that pushes with a constant force (the normal force is the torque of the one joint)."""
    return ArmLaw(("u",), {"u": "N"}, lambda t_k, y, x_d, dx_d, ddx_d, F_d: ArmStep(force, False, (force,), (force,)),
                  "constant push")


@pytest.fixture(scope="module")
def scenario():
    return load_arm_scenario("planar-press", overrides={"rate": 1000.0, "t_end": 1.0})


def test_the_loop_steps_a_plant_at_the_rate_exactly(scenario):
    """x(t_k) of a held unit force from rest is x0 + t_k^2 / 2, and the references are the profile's."""
    df = run_arm_loop(scenario, _Mass(x0=-0.01), _push(0.2))
    t = df["time"].to_numpy()
    assert len(df) == 1001 and t[0] == 0.0 and t[-1] == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(df["x"], -0.01 + 0.1 * t ** 2, rtol=0, atol=1e-14)
    assert list(df.columns) == [*ONE_DOF_COLUMNS, "u"] and df.attrs["status"] == RunStatus.OK
    assert df.attrs["stopped_at"] is None and df.attrs["fault"] is None and df.attrs["units"]["u"] == "N"


def test_the_plant_declares_where_a_run_diverges(scenario):
    """The bound is the plant's (0.5 m here): x = -0.01 + t^2 crosses it at t = sqrt(0.51)."""
    df = run_arm_loop(scenario, _Mass(x0=-0.01), _push(2.0))
    t_cross = math.sqrt(0.51)
    assert df.attrs["status"] == RunStatus.DIVERGED
    assert df.attrs["fault"]["variable"] == "x_n" and df.attrs["fault"]["value"] > 0.5
    # the first sample past the bound ends the run; the rows before it are kept
    assert df["time"].iloc[-1] < t_cross <= df["time"].iloc[-1] + 2e-3
    assert df.attrs["stopped_at"] == df["time"].iloc[-1]
    assert df.attrs["error"].startswith("x_n = ") and " m at t = " in df.attrs["error"]


def test_a_non_finite_velocity_is_a_divergence(scenario):
    df = run_arm_loop(scenario, _Mass(nan_at=0.25), _push(0.0))
    assert df.attrs["status"] == RunStatus.DIVERGED and df.attrs["fault"]["variable"] == "v_n"
    assert df["time"].iloc[-1] == pytest.approx(0.249, abs=1e-12)


def test_a_plants_failure_keeps_the_rows_and_closes_it(scenario):
    plant = _Mass(fail_at=0.1)
    df = run_arm_loop(scenario, plant, _push(0.1))
    assert plant.closed and df.attrs["status"] == RunStatus.FMU_ERROR
    assert df.attrs["error"] == "FmuError: Mass: the step failed"
    assert df.attrs["fault"]["cause"] == "fmu-error" and df.attrs["stopped_at"] == pytest.approx(0.1, abs=1e-12)


def test_an_arm_result_carries_every_key_of_a_one_dof_result():
    one = fs.simulate("paper-fig2", t_end=0.01)
    arm = fs.simulate("planar-press", t_end=0.01)
    assert set(one.attrs) <= set(arm.attrs)
    assert arm.attrs["guid"] and arm.attrs["provenance"]["fmu"]["sha256"]
    assert arm.attrs["controller"].startswith("operational space") and arm.attrs["switch_on"] == "x"


def test_an_arm_fmu_error_names_the_fmi_call_as_a_one_dof_run_does():
    """k_p = 1e9 flings the planar arm into a singularity: PlanarArm's doStep returns Error."""
    df = simulate_planar("planar-press", t_end=0.1, overrides={"k_p": 1e9})
    f = df.attrs["fault"]
    assert df.attrs["status"] == RunStatus.FMU_ERROR
    assert (f["function"], f["status"], f["status_name"]) == ("fmi2DoStep", 3, "Error")
    assert f["time"] == df.attrs["stopped_at"] == df["time"].iloc[-1]
    assert any(m.startswith("[Error] DoStep") for m in f["log"])


def test_run_arm_is_the_loop_with_the_planar_law():
    s = load_arm_scenario("planar-press", overrides={"t_end": 0.05})
    from fmu_switch.arm.planar.plant import PlanarArmFMU
    q0, dq0 = s.initial_joints()
    a = run_arm(s, PlanarArmFMU(s.arm, s.wall, q0, dq0))
    b = run_arm_loop(s, PlanarArmFMU(s.arm, s.wall, q0, dq0), planar_law(s))
    np.testing.assert_array_equal(a.drop(columns="mode").to_numpy(), b.drop(columns="mode").to_numpy())


# ---------------------------------------------------------------- the law and exchange in C

def _both(monkeypatch, **kw):
    """The same planar run with the compiled stretch and in Python (the stretch's loader switched off)."""
    import fmu_switch.fastpath as fastpath
    assert fastpath.load_planar_arm() is not None          # a C compiler is there: the stretch runs
    compiled = simulate_planar("planar-press", **kw)
    monkeypatch.setattr(fastpath, "load_planar_arm", lambda: None)
    python = simulate_planar("planar-press", **kw)
    monkeypatch.undo()
    return compiled, python


@pytest.mark.parametrize("kw", [
    {"t_end": 0.3},                                             # free motion, impact, contact, bounces
    {"t_end": 0.1, "plant": "fmu3"},                            # FMI 3
    {"t_end": 0.2, "overrides": {"mass_scale": 0.5, "b_f": 20.0, "k_p_t": 100.0, "v_tan_d": 0.2}},
])
def test_the_compiled_planar_law_is_the_python_law_bit_for_bit(monkeypatch, kw):
    compiled, python = _both(monkeypatch, **kw)
    assert compiled.attrs["status"] == python.attrs["status"] == RunStatus.OK
    np.testing.assert_array_equal(compiled.drop(columns="mode").to_numpy(), python.drop(columns="mode").to_numpy())
    assert (compiled["mode"] == python["mode"]).all() and (compiled["mode"] == "contact").any()


def test_the_compiled_law_without_decoupling_or_compensation_is_the_python_law(monkeypatch):
    from fmu_switch.arm.planar.cosim import planar_controller
    s = load_arm_scenario("planar-press", overrides={"t_end": 0.2})
    for options in ({"decouple": False}, {"compensate": False}):
        compiled, python = _both(monkeypatch, t_end=0.2, controller=planar_controller(s, **options))
        np.testing.assert_array_equal(compiled.drop(columns="mode").to_numpy(),
                                      python.drop(columns="mode").to_numpy())


def test_a_failed_step_inside_the_compiled_stretch_ends_the_run_as_in_python(monkeypatch):
    """k_p = 1e9: the FMU's doStep fails at t = 9.78 ms; the same rows, status, call and log."""
    compiled, python = _both(monkeypatch, t_end=0.1, overrides={"k_p": 1e9})
    np.testing.assert_array_equal(compiled.drop(columns="mode").to_numpy(), python.drop(columns="mode").to_numpy())
    a, b = compiled.attrs, python.attrs
    assert a["status"] == b["status"] == RunStatus.FMU_ERROR and a["stopped_at"] == b["stopped_at"]
    assert {k: a["fault"][k] for k in ("function", "status", "time")} == \
        {k: b["fault"][k] for k in ("function", "status", "time")} == \
        {"function": "fmi2DoStep", "status": 3, "time": a["stopped_at"]}


def test_an_fmu_file_is_extracted_once_per_version(tmp_path):
    """Runs that open the same PlanarArm FMU share one extraction; a changed file is extracted anew;
    back-to-back runs on the shared extraction give the same rows."""
    import os
    import shutil

    from fmu_switch.arm.planar.plant import PlanarArmFMU, planar_arm_fmu
    s = load_arm_scenario("planar-press", overrides={"t_end": 0.02})
    q0, dq0 = s.initial_joints()
    path = tmp_path / "PlanarArm.fmu"
    shutil.copy(planar_arm_fmu(), path)
    a, b = PlanarArmFMU(s.arm, s.wall, q0, dq0, path=path), PlanarArmFMU(s.arm, s.wall, q0, dq0, path=path)
    assert a._dir == b._dir
    first, again = run_arm(s, a), run_arm(s, b)
    np.testing.assert_array_equal(first.drop(columns="mode").to_numpy(), again.drop(columns="mode").to_numpy())
    st = path.stat()
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000_000))       # the file is rebuilt
    c = PlanarArmFMU(s.arm, s.wall, q0, dq0, path=path)
    assert c._dir != a._dir and os.path.isdir(c._dir)
    c.close()


def test_a_lockstep_family_is_its_single_runs_bit_for_bit_and_a_failing_run_stops_alone(monkeypatch):
    """Three planar runs in one compiled lockstep call (run_arm_batch), one of them flung into a
    singularity (k_p = 1e9: doStep returns Error at its own time): each frame, attrs included,
    is its simulate_planar's, and the failure ends that run only."""
    from fmu_switch.arm.planar.cosim import PlanarStretch, simulate_planar_batch
    calls = []
    run_together = PlanarStretch.run_together
    monkeypatch.setattr(PlanarStretch, "run_together",
                        staticmethod(lambda st, k: (calls.append(len(st)), run_together(st, k))[1]))
    overrides = [{"b_f": 20.0}, {"k_p": 1e9}, {"b_f": 60.0, "v_tan_d": 0.05}]
    runs = [load_arm_scenario("planar-press", overrides={**o, "t_end": 0.1}) for o in overrides]
    batch = simulate_planar_batch(runs, pooled=True)
    assert calls[0] == 3
    monkeypatch.undo()
    for s, got in zip(runs, batch):
        single = simulate_planar(s)
        assert list(got.columns) == list(single.columns) and len(got) == len(single)
        for c in single.columns:
            assert np.array_equal(got[c].to_numpy(), single[c].to_numpy()), c
        assert got.attrs == single.attrs
    assert [b.attrs["status"] for b in batch] == [RunStatus.OK, RunStatus.FMU_ERROR, RunStatus.OK]
    assert len(batch[1]) < len(batch[0]) == len(batch[2]) == 10_001


def test_a_batch_of_runs_on_different_grids_is_refused():
    from fmu_switch.arm.loop import run_arm_batch
    from fmu_switch.errors import ParameterError
    runs = [load_arm_scenario("planar-press", overrides={"t_end": t}) for t in (0.1, 0.2)]
    with pytest.raises(ParameterError, match="the same rate, t0 and t_end"):
        run_arm_batch(runs, [_Mass(), _Mass()], [_push(0.0), _push(0.0)])
