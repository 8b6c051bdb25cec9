"""The closed loop as an SSP archive (fmu_switch.ssp, ``fmu-switch export-ssp``, ``simulate --ssp``).

Two independent masters run the archive as written: libcosim (the Open
Simulation Platform's C++ master, PyPI ``libcosimpy``) and
``fmpy.ssp.simulate_ssp``. Both are Jacobi masters, so the controller built
with one sample of delay must give fmu_switch's own run with
``MeasurementModel(delay=1)``: in libcosim to <= 1e-9 of the peak with the
same contact breaks; fmpy's run starts its connectors at 0.0 and is measured
(docs/other_tools.md says how far it is and why). Bad archives are refused
by name before anything runs.
"""

from __future__ import annotations

import sys
import warnings
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import fmu_switch
from fmu_switch.cli import main
from fmu_switch.errors import SspError
from fmu_switch.interface import plant_start_values
from fmu_switch.measurement import MeasurementModel
from fmu_switch.params import load_scenario
from fmu_switch.ssp import (CONTROLLER, PLANT, SSD_NAME, SSD_NS, export_ssp, plant_from_ssp, ssp_parameter_set,
                            validate_ssp)

sys.path.insert(0, str(Path(__file__).parent))
from thirdparty import thirdparty_fmu  # noqa: E402

COLUMNS = ("x", "v", "F_e", "F_c")
NS = {"ssd": SSD_NS, "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}


def _ours(scenario="paper-fig2", delay=1, **kw) -> pd.DataFrame:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fmu_switch.FmuSwitchWarning)
        return fmu_switch.simulate(scenario, measurement=MeasurementModel(delay=delay), **kw)


def _libcosim(path: Path, steps: int, step_ns: int | None = None) -> np.ndarray:
    """Plant x, v, F_e and controller F_c after each of ``steps`` steps of libcosim, from the .ssp as written."""
    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(str(path)) if step_ns is None else \
        CosimExecution.from_ssp_file(str(path), step_ns)
    index = {s.name.decode(): s.index for s in ex.slave_infos()}
    refs = {name: {v.name.decode(): v.reference for v in ex.slave_variables(i)} for name, i in index.items()}
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    p_refs = [refs[PLANT][n] for n in ("x", "v", "F_e")]
    c_refs = [refs[CONTROLLER]["F_c"]]
    rows = np.empty((steps, 4))
    for k in range(steps):
        assert ex.step()
        rows[k, :3] = observer.last_real_values(index[PLANT], p_refs)
        rows[k, 3] = observer.last_real_values(index[CONTROLLER], c_refs)[0]
    return rows


def _breaks(x: np.ndarray) -> np.ndarray:
    """Samples at which the arm leaves the wall (x > 0 before, x <= 0 now)."""
    inside = x > 0.0
    return np.flatnonzero(inside[:-1] & ~inside[1:]) + 1


def _rewrite(src: Path, dest: Path, change) -> Path:
    """A copy of an archive with ``change(members)`` applied to the dict name -> bytes."""
    with zipfile.ZipFile(src) as z:
        members = {n: z.read(n) for n in z.namelist()}
    change(members)
    with zipfile.ZipFile(dest, "w") as z:
        for name, data in members.items():
            z.writestr(name, data)
    return dest


@pytest.fixture(scope="module")
def loop(tmp_path_factory) -> Path:
    """paper-fig2 as written by export-ssp (delay 1, the whole 0.4 s)."""
    return export_ssp("paper-fig2", tmp_path_factory.mktemp("ssp") / "Loop.ssp")


@pytest.fixture(scope="module")
def ours_delay1() -> pd.DataFrame:
    return _ours()


# ----------------------------------------------------------------------------------------- the archive

def test_archive_is_valid_ssp_with_plant_controller_connections_and_parameters(loop):
    assert validate_ssp(loop) == [SSD_NAME, "resources/controller.ssv", "resources/plant.ssv"]
    from fmpy.ssp.ssd import read_ssd                       # fmpy's own reader validates too
    ssd = read_ssd(str(loop))
    assert [c.name for c in ssd.system.elements] == [PLANT, CONTROLLER]
    with zipfile.ZipFile(loop) as z:
        names = set(z.namelist())
        root = ET.fromstring(z.read(SSD_NAME))
        plant_ssv = ET.fromstring(z.read("resources/plant.ssv"))
        ctrl_ssv = ET.fromstring(z.read("resources/controller.ssv"))
    assert names == {SSD_NAME, "resources/plant.fmu", "resources/controller.fmu", "resources/plant.ssv",
                     "resources/controller.ssv"}
    links = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
             for c in root.iterfind("ssd:System/ssd:Connections/ssd:Connection", NS)}
    assert links == {(PLANT, "x", CONTROLLER, "x"), (PLANT, "v", CONTROLLER, "v"),
                     (PLANT, "F_e", CONTROLLER, "F_e"), (CONTROLLER, "F_c", PLANT, "F_c")}
    exp = root.find("ssd:DefaultExperiment", NS)
    assert (float(exp.get("startTime")), float(exp.get("stopTime"))) == (0.0, 0.4)
    step = exp.find(".//{http://opensimulationplatform.com/SSP/OSPAnnotations}FixedStepAlgorithm")
    assert float(step.get("baseStepSize")) == 1e-5
    sc = load_scenario("paper-fig2")

    def values(ssv):
        return {p.get("name"): float(p.find("ssv:Real", NS).get("value"))
                for p in ssv.iterfind("ssv:Parameters/ssv:Parameter", NS)}
    assert values(plant_ssv) == plant_start_values(sc)
    c = sc.controller
    assert values(ctrl_ssv) == {"M_a": c.M_a, "k_p": c.k_p, "k_d": c.k_d, "k_f": c.k_f, "b_f": c.b_f,
                                "ke_hat": 1e6, "be_hat": 10.0, "h": 1e-5, "t0": 0.0}
    for comp in root.iterfind("ssd:System/ssd:Elements/ssd:Component", NS):
        binding = comp.find("ssd:ParameterBindings/ssd:ParameterBinding", NS)
        assert binding.get("source") == f"resources/{comp.get('name')}.ssv"


# ----------------------------------------------------------------------------------------- libcosim

def test_libcosim_runs_the_archive_as_our_one_sample_delay_run(loop, ours_delay1):
    n = len(ours_delay1) - 1                               # 40,000 steps of 10 us
    Y = _libcosim(loop, n)                                  # the step comes from the SSD's OSP annotation
    ours = ours_delay1[list(COLUMNS)].to_numpy()[1:]        # libcosim's row k: after step k, time (k+1) h
    for i, c in enumerate(COLUMNS):
        peak = np.max(np.abs(ours[:, i]))
        assert np.max(np.abs(Y[:, i] - ours[:, i])) <= 1e-9 * peak, c
    breaks = _breaks(ours[:, 0])
    assert len(breaks) >= 1
    np.testing.assert_array_equal(_breaks(Y[:, 0]), breaks)


def test_libcosim_runs_a_compliant_wrist_loop_too(tmp_path):
    """paper-fig5: the CompliantContact plant, with x_t, v_t, F_t as unconnected outputs and its wrist parameters."""
    sc = load_scenario("paper-fig5", overrides={"t_end": 0.15})
    path = export_ssp(sc, tmp_path / "Wrist.ssp")
    with zipfile.ZipFile(path) as z:
        ssd = z.read(SSD_NAME)
        assert b'name="x_t" kind="output"' in ssd and b'name="k_t" kind="parameter"' in ssd
    Y = _libcosim(path, round(sc.t_end * sc.rate))
    ours = _ours(sc)[list(COLUMNS)].to_numpy()[1:]
    assert np.max(ours[:, 2]) > 1.0                                # it is in contact
    for i, c in enumerate(COLUMNS):
        assert np.max(np.abs(Y[:, i] - ours[:, i])) <= 1e-9 * np.max(np.abs(ours[:, i])), c


def test_libcosim_with_the_feedthrough_controller_is_still_one_sample_late(tmp_path):
    """A Jacobi master reads F_c before it sets the same sample's inputs: the feedthrough
    controller (delay 0) does not give our run without delay; it too gives the one-sample-delay run."""
    sc = load_scenario("paper-fig2", overrides={"t_end": 0.12})
    path = export_ssp(sc, tmp_path / "Feedthrough.ssp", delay=0)
    n = round(sc.t_end * sc.rate)
    Y = _libcosim(path, n, step_ns=10_000)                  # the step given, in integer nanoseconds
    late = _ours(sc, delay=1)[list(COLUMNS)].to_numpy()[1:]
    at_once = _ours(sc, delay=0)[list(COLUMNS)].to_numpy()[1:]
    peak = np.max(np.abs(at_once[:, 2]))
    assert np.max(np.abs(Y[:, 2] - at_once[:, 2])) > 1e-2 * peak
    assert not np.array_equal(_breaks(Y[:, 0]), _breaks(at_once[:, 0]))
    np.testing.assert_array_equal(_breaks(Y[:, 0]), _breaks(late[:, 0]))
    for i, c in enumerate(COLUMNS):
        assert np.max(np.abs(Y[:, i] - late[:, i])) <= 1e-9 * np.max(np.abs(late[:, i])), c


# ----------------------------------------------------------------------------------------- fmpy

def test_fmpy_simulate_ssp_runs_the_archive_and_is_near_our_run(loop, ours_delay1):
    from fmpy.ssp.simulation import simulate_ssp
    n = len(ours_delay1) - 1
    r = simulate_ssp(str(loop), stop_time=0.4, step_size=1e-5, parameter_set=ssp_parameter_set(loop))
    assert len(r) == n
    np.testing.assert_allclose(r["time"][:3], [0.0, 1e-5, 2e-5])   # the start of the step each row ends
    # every connector starts at 0.0: the controller's first step sees x = v = F_e = 0, not x0 = -5 mm
    law = _law_at_zero()
    assert r["controller.F_c"][0] == pytest.approx(law, rel=1e-12)
    assert r["plant.x"][0] == -0.005                          # the plant's first step had F_c = 0.0
    ours = ours_delay1[list(COLUMNS)].to_numpy()[1:]
    far = {}
    for i, c in enumerate(COLUMNS):
        got = r[f"{CONTROLLER if c == 'F_c' else PLANT}.{c}"]
        far[c] = np.max(np.abs(got - ours[:, i])) / np.max(np.abs(ours[:, i]))
    # the start-up difference decays in free motion (to 75 nm at the impact) but moves the impact's
    # last sample: the first break one sample later, the second (after the bounce) 27 samples earlier
    x = np.abs(r["plant.x"] - ours[:, 0])
    impact = int(np.argmax(ours[:, 0] > 0.0))
    assert 1e-6 < np.max(x[:impact]) < 2e-6 and x[impact - 1] < 1e-7
    assert 1e-4 < far["x"] < 1e-3 and 0.1 < far["F_e"] < 0.3, far
    b_fmpy, b_ours = _breaks(r["plant.x"]), _breaks(ours[:, 0])
    np.testing.assert_array_equal(b_ours, [10235, 22750])
    np.testing.assert_array_equal(b_fmpy, [10236, 22723])


def _law_at_zero() -> float:
    """F_c of the paper's law with x = v = F_e = 0 at the first reference sample (3a)."""
    from fmu_switch.controller import SwitchedController
    from fmu_switch.trajectory import trajectory_for
    sc = load_scenario("paper-fig2")
    c = sc.controller
    ref = [float(np.atleast_1d(a)[0]) for a in trajectory_for(sc)(np.array([sc.t0 + 1.0 / sc.rate]))]
    return SwitchedController(c.M_a, c.k_p, c.k_d, c.k_f, c.b_f).force_function()(0.0, 0.0, 0.0, *ref)


# ----------------------------------------------------------------------------------------- an SSP in

def test_plant_from_our_archive_gives_the_fmu_the_identity_mapping_and_the_parameters(loop, tmp_path):
    fmu, mapping, values = plant_from_ssp(loop, "plant", folder=tmp_path)
    assert fmu == tmp_path / "plant.fmu" and fmu.is_file()
    assert mapping == {"x": "x", "v": "v", "F_e": "F_e", "F_c": "F_c"}
    assert values == plant_start_values(load_scenario("paper-fig2"))


def test_simulate_with_the_ssp_plant_is_the_plain_run(loop, tmp_path, capsys):
    out = tmp_path / "r.csv"
    assert main(["simulate", "paper-fig2", "--ssp", str(loop), "--component", "plant", "--t-end", "0.12",
                 "--out", str(out)]) == 0
    got = pd.read_csv(out)
    import json
    assert json.loads(out.with_suffix(".json").read_text())["ssp"] == {"file": str(loop.resolve()),
                                                                       "component": "plant"}
    want = _ours(t_end=0.12, delay=0)
    for c in COLUMNS:
        np.testing.assert_array_equal(got[c].to_numpy(), want[c].to_numpy())


def test_their_parameter_values_drive_the_run(loop, tmp_path):
    """A plant.ssv with x0 = -4 mm and k_e = 5e5: the run starts there and the record says so."""
    def change(m):
        m["resources/plant.ssv"] = (m["resources/plant.ssv"].replace(b'value="-0.005"', b'value="-0.004"')
                                    .replace(b'value="1000000.0"', b'value="500000.0"'))
    their = _rewrite(loop, tmp_path / "Their.ssp", change)
    out = tmp_path / "r.csv"
    assert main(["simulate", "paper-fig2", "--ssp", str(their), "--t-end", "0.12", "--out", str(out)]) == 0
    got = pd.read_csv(out)
    assert got["x"].iloc[0] == -0.004
    want = _ours(t_end=0.12, delay=0, overrides={"x0": -0.004, "k_e": 5e5})
    np.testing.assert_array_equal(got["F_e"].to_numpy(), want["F_e"].to_numpy())
    assert want["F_e"].max() > 0


def test_mapping_comes_from_the_connections_to_the_controller(tmp_path):
    """An OpenModelica plant under its own names: the connections to controller.x ... give the mapping."""
    mapping = {"F_c": "f", "x": "mass.s", "v": "mass.v", "F_e": "spring.f"}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fmu_switch.FmuSwitchWarning)
        path = export_ssp("paper-fig2", tmp_path / "MassDamper.ssp", plant_fmu=thirdparty_fmu("Mass_Damper"),
                          mapping=mapping, overrides={"rate": 1000, "t_end": 0.05})
    validate_ssp(path)
    fmu, got, values = plant_from_ssp(path, "plant", folder=tmp_path / "x")
    assert got == mapping and fmu.name == "plant.fmu"
    assert values == {}                                        # none of the scenario's names is its
    fmu, got, _ = plant_from_ssp(path, "plant", mapping={"F_e": "damper.f"}, folder=tmp_path / "y")
    assert got == {**mapping, "F_e": "damper.f"}               # --map wins


# ----------------------------------------------------------------------------------------- refusals

def _refused(argv, *names, capsys, out=None):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for name in names:
        assert name in err, (name, err)
    if out is not None:
        assert not Path(out).exists()                            # nothing ran
    return err


def test_missing_fmu_is_refused_by_name(loop, tmp_path, capsys):
    bad = _rewrite(loop, tmp_path / "NoFmu.ssp", lambda m: m.pop("resources/plant.fmu"))
    with pytest.raises(SspError, match="resources/plant.fmu"):
        plant_from_ssp(bad, "plant", folder=tmp_path)
    out = tmp_path / "r.csv"
    _refused(["simulate", "paper-fig2", "--ssp", str(bad), "--out", str(out)], "resources/plant.fmu",
             "not in the archive", capsys=capsys, out=out)


def test_connection_to_an_unknown_connector_is_refused_by_name(loop, tmp_path, capsys):
    def change(m):
        m[SSD_NAME] = m[SSD_NAME].replace(b'endElement="controller" endConnector="v"',
                                          b'endElement="controller" endConnector="speed"')
    bad = _rewrite(loop, tmp_path / "Unknown.ssp", change)
    out = tmp_path / "r.csv"
    _refused(["simulate", "paper-fig2", "--ssp", str(bad), "--out", str(out)], "controller.speed",
             "unknown connector", capsys=capsys, out=out)

    def change_element(m):
        m[SSD_NAME] = m[SSD_NAME].replace(b'endElement="controller" endConnector="v"',
                                          b'endElement="ctrl" endConnector="v"')
    bad = _rewrite(loop, tmp_path / "UnknownElement.ssp", change_element)
    with pytest.raises(SspError, match="unknown element 'ctrl'"):
        plant_from_ssp(bad, "plant", folder=tmp_path)


def test_schema_violation_is_refused_by_name(loop, tmp_path, capsys):
    def change(m):
        m[SSD_NAME] = m[SSD_NAME].replace(b'kind="input"', b'kind="sideways"', 1)
    bad = _rewrite(loop, tmp_path / "Schema.ssp", change)
    out = tmp_path / "r.csv"
    err = _refused(["simulate", "paper-fig2", "--ssp", str(bad), "--out", str(out)], SSD_NAME,
                   "violates the SSP 1.0 schema", "sideways", capsys=capsys, out=out)
    assert "line " in err

    def change_ssv(m):
        m["resources/plant.ssv"] = m["resources/plant.ssv"].replace(b'value="1.0"', b'value="heavy"')
    bad = _rewrite(loop, tmp_path / "SchemaSsv.ssp", change_ssv)
    with pytest.raises(SspError, match="resources/plant.ssv violates the SSP 1.0 schema"):
        validate_ssp(bad)


def test_other_bad_inputs_are_refused_by_name(loop, tmp_path, capsys):
    out = tmp_path / "r.csv"
    _refused(["simulate", "paper-fig2", "--ssp", str(loop), "--component", "robot", "--out", str(out)],
             "'robot'", "plant, controller", capsys=capsys, out=out)
    junk = tmp_path / "junk.ssp"
    junk.write_bytes(b"not a zip")
    _refused(["simulate", "paper-fig2", "--ssp", str(junk), "--out", str(out)], "junk.ssp", "not a zip",
             capsys=capsys, out=out)
    _refused(["simulate", "paper-fig2", "--ssp", str(loop), "--fmu", "fmus/RigidContact.fmu", "--out", str(out)],
             "--fmu", capsys=capsys, out=out)
    _refused(["simulate", "paper-fig2", "--component", "plant", "--out", str(out)], "--component", "--ssp",
             capsys=capsys, out=out)
    _refused(["simulate", "planar-press", "--ssp", str(loop), "--out", str(out)], "--ssp", "planar-press is an arm",
             capsys=capsys, out=out)
    # a connection that maps our x onto a connector the FMU lacks: the plant's connector list is checked
    def change(m):
        m[SSD_NAME] = m[SSD_NAME].replace(b'<ssd:Connector name="x" kind="output">',
                                          b'<ssd:Connector name="pos" kind="output">', 1)
        m[SSD_NAME] = m[SSD_NAME].replace(b'startElement="plant" startConnector="x"',
                                          b'startElement="plant" startConnector="pos"')
    bad = _rewrite(loop, tmp_path / "Pos.ssp", change)
    with pytest.raises(SspError, match="pos"):
        plant_from_ssp(bad, "plant", folder=tmp_path)


def test_export_ssp_cli_writes_a_valid_archive_and_refuses_bad_input(tmp_path, capsys):
    out = tmp_path / "L.ssp"
    assert main(["export-ssp", "paper-fig2", "--t-end", "0.01", "--set", "b_f=9", "--out", str(out)]) == 0
    assert "measurement delay of 1 sample" in capsys.readouterr().out
    validate_ssp(out)
    with zipfile.ZipFile(out) as z:
        assert b'name="b_f">\n      <ssv:Real value="9.0"' in z.read("resources/controller.ssv")
        assert b'stopTime="0.01"' in z.read(SSD_NAME)
    bad = tmp_path / "B.ssp"
    _refused(["export-ssp", "paper-fig2", "--map", "q=body.s", "--out", str(bad)], "q=body.s",
             capsys=capsys, out=bad)
    _refused(["export-ssp", "paper-fig2", "--fmu", "fmus/fmi3/RigidContact.fmu", "--out", str(bad)],
             "FMI 3", capsys=capsys, out=bad)
    assert not list(tmp_path.glob(".B.ssp*"))                   # no partial file either
