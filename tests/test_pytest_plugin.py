"""The pytest plugin: options, fixtures and assertions with readable failures.

The project's own checks below use the plugin's fixtures on the reference
FMUs (the plugin is active through the ``pytest11`` entry point). The
``pytester`` tests run a user's suite as a user would: a plant FMU from
another tool (the pythonfmu twin of the rigid plant, its variables renamed
as a Modelica export might name them) given by ``--plant-fmu`` and mapped by
``--plant-map``; one user test passes, one fails, and the failure message is
checked for the run, the time, the measured value and the bound.
"""

from __future__ import annotations

import re
import zipfile

import pytest

from fmu_switch import run_metrics, simulate
from fmu_switch.metrics import contact_losses, plant_contact
from fmu_switch.pytest_plugin import (PlantUnderTest, assert_certified, assert_force_rms_below,
                                      assert_free_position_rms_below, assert_no_contact_loss)

pytest_plugins = ["pytester"]

#: the user's names for our variables
USER_NAMES = {"x": "arm.pos", "v": "arm.vel", "F_e": "contact.force", "F_c": "drive.force"}


# -- the project's own use, on the reference FMUs -------------------------------

def test_plugin_is_registered(pytestconfig):
    assert pytestconfig.pluginmanager.has_plugin("fmu_switch")


def test_default_plant_is_the_reference(plant_fmu, rigid_plant_fmu, compliant_plant_fmu):
    assert plant_fmu == PlantUnderTest(None, {})
    assert rigid_plant_fmu.name == "RigidContact.fmu" and compliant_plant_fmu.name == "CompliantContact.fmu"


def test_wrist_design_meets_the_criteria(cosim):
    """paper-fig5 passes every criterion; the returned figures are run_metrics'."""
    df = cosim("paper-fig5")
    m = run_metrics(df)
    r = assert_certified("paper-fig5")
    assert r.guas and r.Lambda < 1
    assert_no_contact_loss(df, after_ms=0)
    assert assert_force_rms_below(df, 0.1) == pytest.approx(m.force_rms_settled, rel=1e-12)
    assert assert_free_position_rms_below(df, 2e-4) < 2e-4
    assert cosim("paper-fig5") is df                     # cached per session
    assert df.attrs["run"] == "paper-fig5 @ 100000 Hz on CompliantContact.fmu"


def test_failure_messages_name_run_time_value_and_bound(cosim):
    df = cosim("paper-fig2", t_end=0.3)
    t = df["time"].to_numpy()
    c = plant_contact(df)
    first = t[c.argmax()]
    losses = contact_losses(t, c, first, df.attrs["contact_windows"][0][1])
    with pytest.raises(AssertionError) as e:
        assert_no_contact_loss(df, after_ms=20)
    msg = str(e.value)
    assert msg.startswith("run 'paper-fig2 @ 100000 Hz on RigidContact.fmu': contact lost at t = ")
    t_loss = float(re.search(r"contact lost at t = ([0-9.e-]+) s", msg).group(1))
    assert t_loss == pytest.approx(losses[losses > first + 0.02][0], abs=1e-9)
    assert "bound: no contact loss after the first 20 ms" in msg and f"({losses.size} losses" in msg

    rms = run_metrics(df).force_rms_settled
    with pytest.raises(AssertionError, match=rf"force-tracking RMS = {rms:.4g} N over t = .* "
                                             r"bound: below 1 N; largest \|F_e - F_d\| = .* at t = "):
        assert_force_rms_below(df, 1.0)
    with pytest.raises(AssertionError, match=r"position tracking RMS in free motion = .* m, "
                                             r"bound: below 1e-06 m; largest \|x - x_d\|"):
        assert_free_position_rms_below(df, 1e-6)
    with pytest.raises(AssertionError, match=r"'paper-fig2' is not certified by Theorem 1: "
                                             r"Lambda = 10.7, bound: Lambda < 1"):
        assert_certified("paper-fig2")
    # a run's parameters are what is certified
    assert assert_certified(df, {"b_f": 20000}).guas


# -- a user's suite through the command-line options ----------------------------

USER_TESTS = '''
from fmu_switch.pytest_plugin import assert_force_rms_below, assert_no_contact_loss

def test_user_plant_passes(cosim, plant_fmu):
    assert plant_fmu.path.name == "UserArm.fmu"
    df = cosim("paper-fig3", rate=10_000, t_end=0.3)
    assert df.attrs["model_name"] == "RigidContactPy"
    assert_no_contact_loss(df, after_ms=20)
    print("FORCE_RMS", assert_force_rms_below(df, 1.0))

def test_user_plant_bounces(cosim):
    assert_no_contact_loss(cosim("paper-fig2", rate=10_000, t_end=0.3), after_ms=20)
'''


@pytest.fixture(scope="module")
def user_fmu(tmp_path_factory, twin_fmu):
    """The twin with the user's variable names (the FMU's binary is addressed by value reference)."""
    out = tmp_path_factory.mktemp("user") / "UserArm.fmu"
    with zipfile.ZipFile(twin_fmu) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                for ours, theirs in USER_NAMES.items():
                    data = data.replace(f'name="{ours}"'.encode(), f'name="{theirs}"'.encode())
            dst.writestr(item, data)
    return out


def test_user_suite_with_plant_fmu_and_map(pytester, user_fmu):
    pytester.makepyfile(test_user=USER_TESTS)
    maps = [a for ours, theirs in USER_NAMES.items() for a in ("--plant-map", f"{ours}={theirs}")]
    result = pytester.runpytest("--plant-fmu", str(user_fmu), *maps, "-s", "-p", "no:cacheprovider")
    result.assert_outcomes(passed=1, failed=1)
    out = result.stdout.str()
    assert "fmu_switch: plant FMU" in out and "x=arm.pos" in out        # report header
    # the passing test's number agrees with the reference FMU's run
    ref = simulate("paper-fig3", rate=10_000, t_end=0.3)
    got = float(re.search(r"FORCE_RMS ([0-9.e-]+)", out).group(1))
    assert got == pytest.approx(run_metrics(ref).force_rms_settled, rel=1e-4)
    # the failing test names the run, the time, the value and the bound
    msg = re.search(r"E\s+AssertionError: (run .*)", out).group(1)
    assert msg.startswith("run 'paper-fig2 @ 10000 Hz on UserArm.fmu': contact lost at t = ")
    assert "bound: no contact loss after the first 20 ms" in msg
    ref2 = simulate("paper-fig2", rate=10_000, t_end=0.3)
    t, c = ref2["time"].to_numpy(), plant_contact(ref2)
    first = t[c.argmax()]
    late = contact_losses(t, c, first, 0.25)
    t_loss = float(re.search(r"at t = ([0-9.e-]+) s", msg).group(1))
    assert abs(t_loss - late[late > first + 0.02][0]) <= 1e-4 + 1e-9      # within one sample


def test_unmapped_user_fmu_says_which_map_is_missing(pytester, user_fmu):
    pytester.makepyfile(test_user=USER_TESTS)
    result = pytester.runpytest("--plant-fmu", str(user_fmu), "-k", "bounces", "-p", "no:cacheprovider")
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*has no variable `F_c`*F_c=<FMU variable>*"])


def test_bad_options_are_usage_errors(pytester, user_fmu):
    pytester.makepyfile(test_user=USER_TESTS)
    result = pytester.runpytest("--plant-fmu", str(user_fmu), "--plant-map", "position=arm.pos")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    result.stderr.fnmatch_lines(["*--plant-map:*position=arm.pos*a name of ours on the left*"])
    result = pytester.runpytest("--plant-fmu", "missing.fmu")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    result.stderr.fnmatch_lines(["*--plant-fmu: missing.fmu does not exist*"])


def test_an_arm_scenario_through_the_fixtures(cosim):
    """cosim("planar-press") runs the arm on its own FMU; the assertions read it as a 1-DOF run."""
    from fmu_switch.arm.analysis import certify_arm
    stiff = cosim("planar-press", t_end=0.3, overrides={"b_f": 20000.0})
    assert stiff.attrs["run"] == "planar-press [b_f=20000] @ 100000 Hz on PlanarArm.fmu"
    r = assert_certified(stiff)
    from fmu_switch.arm import load_arm_scenario
    own = certify_arm(load_arm_scenario("planar-press", overrides={"b_f": 20000.0}))
    assert r.guas and r.Lambda == own.Lambda and r.condition == own.condition
    assert_no_contact_loss(stiff)
    soft = cosim("planar-press", t_end=0.3)
    with pytest.raises(AssertionError, match="planar-press"):
        assert_no_contact_loss(soft)
    with pytest.raises(AssertionError, match="not certified by Theorem 1"):
        assert_certified("planar-press")
