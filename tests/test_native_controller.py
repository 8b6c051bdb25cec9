"""The native controller FMU (C, FMI 2.0 and 3.0) is the pythonfmu controller FMU, bit for bit.

Each FMU is built once per module. Checked: ``fmpy validate`` finds no
problem (FMI 2.0 and 3.0, both variants); the variables are the pythonfmu
FMU's (names, value references, causalities, start values); driven through
fmpy with arbitrary measurements, and in a plain fmpy loop with the
reference plant on the paper's scenarios (fig2, fig3, fig5), both FMUs give
the same F_c and reference at every sample (``np.array_equal``), with and
without the one-sample delay, and the FMI 3.0 FMU the FMI 2.0 one's; a
user's law with a C translation gives the Python law's values; bad input is
refused by name. If the Reference-FMUs' ``fmusim`` is found (``$FMUSIM`` or
on the PATH) it runs the FMU too; nothing else depends on it.
"""

from __future__ import annotations

import os
import shutil
import subprocess

import numpy as np
import pytest

from fmu_switch import ParameterError, load_scenario
from fmu_switch.controller_fmu import build_controller_fmu
from fmu_switch.interface import plant_start_values, reference_fmu_for
from fmu_switch.trajectory import trajectory_for

REFS = ("x_d", "dx_d", "ddx_d", "F_d")
OUTPUTS = ("F_c", *REFS)
#: the paper's scenarios, cut short after the first impact (at 0.1 s) to keep the tests fast
SCENARIOS = {"paper-fig2": {"t_end": 0.106}, "paper-fig3": {"t_end": 0.106}, "paper-fig5": {"t_end": 0.106}}


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """native[(scenario, fmi_version, feedthrough)] and python[(scenario, feedthrough)]: FMU paths, built once."""
    pytest.importorskip("pythonfmu")
    d = tmp_path_factory.mktemp("native_ctrl")
    native, python = {}, {}
    for name, over in SCENARIOS.items():
        for ft in (True, False):
            if name != "paper-fig2" and not ft:
                continue
            for v in ((2, 3) if name == "paper-fig2" else (2,)):
                native[name, v, ft] = build_controller_fmu(name, d / f"{name}-n{v}-{int(ft)}.fmu", overrides=over,
                                                           feedthrough=ft, fmi_version=v)
            python[name, ft] = build_controller_fmu(name, d / f"{name}-py-{int(ft)}.fmu", overrides=over,
                                                    feedthrough=ft, native=False)
    return native, python


class Slave:
    """A Co-Simulation FMU opened with fmpy (FMI 2.0 or 3.0), variables by name."""

    def __init__(self, path, start=None, t0=0.0, name="c", log=None):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        from fmpy.fmi3 import FMU3Slave
        md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.v3 = md.fmiVersion.startswith("3")
        cls, token = (FMU3Slave, md.instantiationToken) if self.v3 else (FMU2Slave, md.guid)
        self.fmu = cls(guid=token, unzipDirectory=extract(str(path)),
                       modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(**({"callbacks": log.callbacks()} if log is not None else {}))
        if self.v3:
            for name_, value in (start or {}).items():
                self.set(name_, value)
            self.fmu.enterInitializationMode(startTime=t0)
        else:
            self.fmu.setupExperiment(startTime=t0)
            for name_, value in (start or {}).items():
                self.set(name_, value)
            self.fmu.enterInitializationMode()

    def set(self, name, value):
        (self.fmu.setFloat64 if self.v3 else self.fmu.setReal)([self.vr[name]], [float(value)])

    def get(self, *names):
        return (self.fmu.getFloat64 if self.v3 else self.fmu.getReal)([self.vr[n] for n in names])

    def step(self, t, h):
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def drive(path, x, v, F_e, t0, h, read_after_step: bool):
    """Outputs of a controller FMU fed arbitrary measurements, one row per sample."""
    c = Slave(path, t0=t0)
    c.fmu.exitInitializationMode()
    out = np.empty((len(x), len(OUTPUTS)))
    for k in range(len(x)):
        c.set("x", x[k]); c.set("v", v[k]); c.set("F_e", F_e[k])
        if not read_after_step:
            out[k] = c.get(*OUTPUTS)
        c.step(t0 + k * h, h)
        if read_after_step:
            out[k] = c.get(*OUTPUTS)
    c.close()
    return out


def closed_loop(ctrl_path, scenario, overrides):
    """A plain fmpy loop of the reference plant and a controller FMU: the controller's outputs and
    the plant's x, v, F_e at every sample (inputs set, F_c read, then both stepped)."""
    sc = load_scenario(scenario, overrides=overrides)
    h, n = 1.0 / sc.rate, round((sc.t_end - sc.t0) * sc.rate)
    plant = Slave(reference_fmu_for(sc), start=plant_start_values(sc), t0=sc.t0, name="plant")
    plant.fmu.exitInitializationMode()
    c = Slave(ctrl_path, t0=sc.t0)
    c.fmu.exitInitializationMode()
    rows = np.empty((n, 3 + len(OUTPUTS)))
    for k in range(n):
        y = plant.get("x", "v", "F_e")
        c.set("x", y[0]); c.set("v", y[1]); c.set("F_e", y[2])
        o = c.get(*OUTPUTS)
        plant.set("F_c", o[0])
        t = sc.t0 + k * h
        plant.step(t, h)
        c.step(t, h)
        rows[k, :3], rows[k, 3:] = y, o
    plant.close()
    c.close()
    return rows


def measurements(n, seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(0.0, 2e-4, n), rng.normal(0.0, 0.05, n), rng.normal(2.0, 3.0, n)


# ------------------------------------------------------------------------------------------------ the FMU

@pytest.mark.parametrize("v", [2, 3])
@pytest.mark.parametrize("ft", [True, False])
def test_fmpy_validate_finds_no_problem(built, v, ft):
    from fmpy.validation import validate_fmu
    assert validate_fmu(str(built[0]["paper-fig2", v, ft])) == []


def test_variables_are_the_pythonfmu_fmus(built):
    from fmpy import read_model_description
    native, python = built

    def table(path):
        md = read_model_description(str(path))
        return {v.name: (v.valueReference, v.causality, v.variability, v.unit,
                         None if v.start is None else float(v.start))
                for v in md.modelVariables if v.name != "time"}
    py = table(python["paper-fig2", True])
    assert table(native["paper-fig2", 2, True]) == py
    assert table(native["paper-fig2", 3, True]) == py
    with __import__("zipfile").ZipFile(native["paper-fig2", 2, True]) as z:
        names = z.namelist()
    assert not any(n.endswith(".py") for n in names)               # no Python in it
    assert "resources/reference.bin" in names


def test_token_is_derived_from_the_contents(built, tmp_path):
    from fmpy import read_model_description
    native, _ = built
    tokens = {read_model_description(str(p)).guid or read_model_description(str(p)).instantiationToken
              for p in native.values()}
    assert len(tokens) == len(native)                              # every FMU its own
    again = build_controller_fmu("paper-fig2", tmp_path / "again.fmu", overrides=SCENARIOS["paper-fig2"])
    assert read_model_description(str(again)).guid == read_model_description(str(native["paper-fig2", 2, True])).guid


# ------------------------------------------------------------------------------------------------ bit for bit

@pytest.mark.parametrize("ft", [True, False])
def test_driven_alone_native_equals_pythonfmu_bit_for_bit(built, ft):
    """Arbitrary measurements across the impact, both branches of (3a)/(3b): the same F_c and (4) at every sample."""
    native, python = built
    sc = load_scenario("paper-fig2")
    h, n = 1 / sc.rate, 1500
    t0 = 0.0995                                                     # a start time off sample 0
    x, v, F_e = measurements(n, seed=int(ft))
    want = drive(python["paper-fig2", ft], x, v, F_e, t0, h, read_after_step=not ft)
    for fmi in (2, 3):
        got = drive(native["paper-fig2", fmi, ft], x, v, F_e, t0, h, read_after_step=not ft)
        assert np.array_equal(got, want), fmi
    assert (x > 0).mean() > 0.3 and (x <= 0).mean() > 0.3
    # and it is the package's law and reference (the pythonfmu FMU's own test says the same of it)
    if ft:
        from fmu_switch.controller import SwitchedController
        k0 = round(t0 / h)
        ref = trajectory_for(sc)(np.arange(k0, k0 + n) * h)
        law = SwitchedController.from_params(sc.controller).force_function()
        assert np.array_equal(want[:, 0], [law(x[k], v[k], F_e[k], *(r[k] for r in ref)) for k in range(n)])


def test_switching_on_the_force_is_bit_for_bit_too(tmp_path):
    """switch_on="F_e": contact when the measured force is positive, (3b) then."""
    pytest.importorskip("pythonfmu")
    native = build_controller_fmu("paper-fig2", tmp_path / "n.fmu", switch_on="F_e")
    python = build_controller_fmu("paper-fig2", tmp_path / "p.fmu", switch_on="F_e", native=False)
    x, v, F_e = measurements(600, seed=11)
    got = drive(native, x, v, F_e, 0.0995, 1e-5, read_after_step=False)
    assert np.array_equal(got, drive(python, x, v, F_e, 0.0995, 1e-5, read_after_step=False))
    with_x = drive(build_controller_fmu("paper-fig2", tmp_path / "x.fmu"), x, v, F_e, 0.0995, 1e-5, False)
    assert not np.array_equal(got[:, 0], with_x[:, 0])            # the criterion matters


@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_closed_loop_on_the_paper_scenarios_is_bit_for_bit(built, scenario):
    native, python = built
    want = closed_loop(python[scenario, True], scenario, SCENARIOS[scenario])
    for fmi in ((2, 3) if scenario == "paper-fig2" else (2,)):
        got = closed_loop(native[scenario, fmi, True], scenario, SCENARIOS[scenario])
        assert np.array_equal(got, want), fmi
    assert want[:, 2].max() > 1.0                                  # it reached the wall
    assert (want[:, 0] > 0).sum() > 100                           # (3b) ran, not only (3a)


def test_delay_variant_in_the_closed_loop_is_bit_for_bit(built):
    native, python = built
    want = closed_loop(python["paper-fig2", False], "paper-fig2", SCENARIOS["paper-fig2"])
    got = closed_loop(native["paper-fig2", 2, False], "paper-fig2", SCENARIOS["paper-fig2"])
    assert np.array_equal(got, want)
    assert want[:, 2].max() > 1.0


def test_a_user_law_with_a_c_translation(tmp_path):
    """The impedance law of a factory: the FMU's F_c is the Python law's at every sample, bit for bit."""
    def impedance(K, D):
        def law(x, v, F_e, x_d, dx_d, ddx_d, F_d):
            return K * (x_d - x) + D * (dx_d - v) - 0.5 * F_e
        return law
    law = impedance(6000.0, 90.0)
    path = build_controller_fmu("paper-fig2", tmp_path / "User.fmu", law=law, fmi_version=3)
    sc = load_scenario("paper-fig2")
    h, n = 1 / sc.rate, 800
    x, v, F_e = measurements(n, seed=3)
    got = drive(path, x, v, F_e, 0.0, h, read_after_step=False)
    ref = trajectory_for(sc)(np.arange(n) * h)
    assert np.array_equal(got[:, 0], [law(x[k], v[k], F_e[k], *(r[k] for r in ref)) for k in range(n)])


# ------------------------------------------------------------------------------------------------ refusals

def test_bad_options_are_refused_by_name(tmp_path):
    with pytest.raises(ParameterError, match=r"`law` = '<lambda>'.*C translation.*native=False"):
        build_controller_fmu("paper-fig2", tmp_path, law=lambda x, v, F_e, x_d, dx_d, ddx_d, F_d: 0.0)

    def plain(x, v, F_e, x_d, dx_d, ddx_d, F_d):
        return -x
    with pytest.raises(ParameterError, match=r"`law` = 'plain'.*pythonfmu"):
        build_controller_fmu("paper-fig2", tmp_path, law=plain, native=False)
    with pytest.raises(ParameterError, match=r"`fmi_version` = 4.*2 or 3"):
        build_controller_fmu("paper-fig2", tmp_path, fmi_version=4)
    with pytest.raises(ParameterError, match=r"`fmi_version` = 3.*pythonfmu"):
        build_controller_fmu("paper-fig2", tmp_path, fmi_version=3, native=False)
    assert not list(tmp_path.iterdir())


def test_another_wall_estimate_than_the_table_is_refused_at_initialisation(built):
    from fmpy.fmi1 import FMICallException
    from fmu_log import Log
    log = Log()
    c = Slave(built[0]["paper-fig2", 2, True], start={"ke_hat": 2e6, "k_p": 5000.0}, log=log)
    with pytest.raises(FMICallException):
        c.fmu.exitInitializationMode()
    c.fmu.freeInstance()
    out = log.text()
    assert "parameter ke_hat = 2000000 is not allowed; expected 1000000" in out, out


def test_cli_export_controller_native_fmi3_and_python(tmp_path, capsys):
    from fmpy import read_model_description
    from fmu_switch.cli import main
    out = tmp_path / "C3.fmu"
    assert main(["export-controller", "paper-fig2", "--t-end", "0.01", "--fmi-version", "3", "--out", str(out)]) == 0
    assert "native C, FMI 3.0" in capsys.readouterr().out
    assert read_model_description(str(out)).fmiVersion == "3.0"
    assert main(["export-controller", "paper-fig2", "--fmi-version", "3", "--python",
                 "--out", str(tmp_path / "P.fmu")]) == 2
    assert "fmi_version" in capsys.readouterr().err and not (tmp_path / "P.fmu").exists()


# ------------------------------------------------------------------------------------------------ fmusim

def _fmusim():
    found = os.environ.get("FMUSIM") or shutil.which("fmusim")
    return found if found and os.access(found, os.X_OK) else None


@pytest.mark.parametrize("v,ft", [(2, True), (3, True), (2, False)])
def test_fmusim_runs_it_if_found(built, tmp_path, v, ft):
    """The Reference-FMUs' importer (built outside this repository) feeds measurements from a CSV: it sets
    the inputs of t_(k-1), steps, then records, so its row k is the law of sample k - 1's inputs with the
    reference at t_k, for both variants; it prints 16 significant digits, compared as text."""
    exe = _fmusim()
    if exe is None:
        pytest.skip("fmusim not found ($FMUSIM or PATH)")
    import pandas as pd
    from fmu_switch.controller import SwitchedController
    sc = load_scenario("paper-fig2")
    h, n = 1 / sc.rate, 300
    t = np.arange(n) * h + 0.0995
    x, vel, F_e = (a.tolist() for a in measurements(n, seed=5))
    inputs = tmp_path / "in.csv"
    inputs.write_text('"time","x","v","F_e"\n' + "".join(f"{float(t[k])!r},{x[k]!r},{vel[k]!r},{F_e[k]!r}\n"
                                                      for k in range(n)))
    csv = tmp_path / "out.csv"
    proc = subprocess.run([exe, "--interface-type", "cs", "--start-time", repr(float(t[0])),
                           "--stop-time", repr(float(t[-1])), "--output-interval", repr(h), "--input-file",
                           str(inputs), "--output-file", str(csv), str(built[0]["paper-fig2", v, ft])],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    got = pd.read_csv(csv, dtype=str)["F_c"].tolist()
    k0 = round(t[0] / h)
    ref = trajectory_for(sc)((k0 + np.arange(n)) * h)
    law = SwitchedController.from_params(sc.controller).force_function()
    want = ["%.16g" % law(x[max(k - 1, 0)], vel[max(k - 1, 0)], F_e[max(k - 1, 0)], *(r[k] for r in ref))
            for k in range(len(got))]
    assert len(got) == n and got == want


def test_cli_controller_option_takes_a_users_law_with_a_c_form(tmp_path, capsys):
    from fmu_switch.cli import main
    laws = tmp_path / "laws.py"
    laws.write_text("def impedance(K, D):\n"
                    "    def law(x, v, F_e, x_d, dx_d, ddx_d, F_d):\n"
                    "        return K * (x_d - x) + D * (dx_d - v)\n"
                    "    return law\n\n\n"
                    "def clipped(x, v, F_e, x_d, dx_d, ddx_d, F_d):\n"
                    "    return min(1.0, x_d - x)\n")
    out = tmp_path / "U.fmu"
    assert main(["export-controller", "paper-fig2", "--t-end", "0.01", "--controller",
                 f"{laws}:impedance(K=6000.0, D=90.0)", "--out", str(out)]) == 0
    capsys.readouterr()
    sc = load_scenario("paper-fig2")
    x, v, F_e = measurements(50, seed=7)
    got = drive(out, x, v, F_e, 0.0, 1 / sc.rate, read_after_step=False)[:, 0]
    ref = trajectory_for(sc)(np.arange(50) / sc.rate)
    assert np.array_equal(got, [6000.0 * (ref[0][k] - x[k]) + 90.0 * (ref[1][k] - v[k]) for k in range(50)])
    bad = tmp_path / "B.fmu"
    assert main(["export-controller", "paper-fig2", "--controller", f"{laws}:clipped", "--out", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "`law` = 'clipped'" in err and "C translation" in err and not bad.exists()


def test_resources_in_a_folder_whose_uri_is_percent_encoded(built, tmp_path):
    """FMI 2.0 passes the resources as a file URI: a space and a non-ASCII letter arrive %-encoded."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    path = built[0]["paper-fig2", 2, True]
    folder = extract(str(path), unzipdir=str(tmp_path / "a b é"))
    md = read_model_description(str(path))
    s = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier)
    s.instantiate()                                     # reads resources/reference.bin
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    sc = load_scenario("paper-fig2")
    assert s.getReal([4, 7]) == [float(r[0]) for r in trajectory_for(sc)(np.array([0.0]))[::3]]
    s.terminate()
    s.freeInstance()
