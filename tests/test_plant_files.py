"""Opening FMUs: every broken or hostile file gets a clear error naming it,
and nothing is left behind or written outside a temporary folder."""

import tempfile
import zipfile
from pathlib import Path

import pytest

from fmu_switch import FmuError
from fmu_switch.plant import PlantFMU, reference_fmu


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def _drop_cs(xml: bytes) -> bytes:
    """Remove the CoSimulation element (self-closing or with children)."""
    import re
    return re.sub(rb"<CoSimulation\b[^>]*?/>|<CoSimulation\b.*?</CoSimulation>", b"", xml, flags=re.S)


def _drop_me_and_cs(xml: bytes) -> bytes:
    """Remove both interfaces: a Scheduled-Execution-only (or broken) FMU."""
    import re
    return re.sub(rb"<ModelExchange\b[^>]*?/>|<ModelExchange\b.*?</ModelExchange>", b"", _drop_cs(xml),
                  flags=re.S)


def _temp_dirs():
    return set(Path(tempfile.gettempdir()).glob("fmu_switch_*"))


def _rewrite(src: Path, dst: Path, edit_xml=None, drop=(), add=()):
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            if any(item.filename.startswith(d) for d in drop):
                continue
            data = zin.read(item)
            if item.filename == "modelDescription.xml" and edit_xml:
                data = edit_xml(data)
            zout.writestr(item, data)
        for name, data in add:
            zout.writestr(name, data)
    return dst


@pytest.fixture
def fmu():
    return reference_fmu("RigidContact")


CASES = {
    "missing": (lambda src, p: p / "nothere.fmu", "does not exist"),
    "not a zip": (lambda src, p: _write(p / "x.fmu", b"hello"), "cannot read modelDescription.xml"),
    "truncated": (lambda src, p: _write(p / "t.fmu", src.read_bytes()[:3000]), "cannot read modelDescription.xml"),
    "malformed xml": (lambda src, p: _rewrite(src, p / "m.fmu", lambda d: d[:-40]), "cannot read modelDescription.xml"),
    "schema": (lambda src, p: _rewrite(src, p / "s.fmu", lambda d: d.replace(b'causality="input"', b'causality="sideways"')),
               "cannot read modelDescription.xml"),
    "no binary": (lambda src, p: _rewrite(src, p / "b.fmu", drop=("binaries/",)), "no binary for this platform"),
    "zip slip": (lambda src, p: _rewrite(src, p / "z.fmu", add=(("../../evil.txt", b"x"),)),
                 "would be extracted outside the FMU folder"),
    "absolute entry": (lambda src, p: _rewrite(src, p / "a.fmu", add=(("/tmp/evil_abs.txt", b"x"),)),
                       "would be extracted outside the FMU folder"),
    "ME only, CS asked": (lambda src, p: _rewrite(src, p / "me.fmu", _drop_cs),
                          "interface = 'cs' asked for, but the FMU has no Co-Simulation interface; it has "
                          "Model Exchange", {"interface": "cs"}),
    "neither interface": (lambda src, p: _rewrite(src, p / "none.fmu", _drop_me_and_cs),
                          "the FMU has neither Co-Simulation nor Model Exchange"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_fmu_files(case, fmu, tmp_path, monkeypatch):
    make, message, *kw = CASES[case]
    path = make(fmu, tmp_path)
    # the extraction folders of this test alone (other workers' come and go in the system's)
    (tmp_path / "tmp").mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    before = _temp_dirs()
    with pytest.raises(FmuError) as err:
        PlantFMU(path, **(kw[0] if kw else {}))
    assert message in str(err.value)
    assert str(path) in str(err.value)
    assert _temp_dirs() == before                           # extraction folder removed
    assert not (tmp_path.parent / "evil.txt").exists() and not Path("/tmp/evil_abs.txt").exists()


def test_wrong_variable_type(tmp_path, fmu):
    path = _rewrite(fmu, tmp_path / "w.fmu", lambda d: d)
    with pytest.raises(FmuError, match=r"variable `M` .* causality parameter; expected input"):
        PlantFMU(path, mapping={"F_c": "M"})


def test_close_removes_extraction(fmu):
    # the plant's own folder: other test processes extract FMUs into the same /tmp meanwhile
    with PlantFMU(fmu) as plant:
        folder = plant._dir
        assert folder in _temp_dirs() and (folder / "modelDescription.xml").is_file()
        assert plant.output_names == ["x", "v", "F_e"]
    assert not folder.exists()


def test_each_instance_gets_its_own_log_messages():
    """fmpy's logger proxy calls one logger for every FMU: messages still reach their instance."""
    plants = PlantFMU.instances(reference_fmu("RigidContact"), 3)
    try:
        with pytest.raises(Exception):
            plants[1]._fmu.setReal([9999], [1.0])
        assert plants[0].log == [] and plants[2].log == []
        assert len(plants[1].log) == 1 and "unknown value reference 9999" in plants[1].log[0]
    finally:
        for p in reversed(plants):
            p.close()


def test_a_freed_plant_leaves_no_dangling_logger():
    """After a PlantFMU is gone, an FMU that logs through fmpy's proxy must not call freed memory."""
    import subprocess
    import sys
    code = """
import gc
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmu_switch import simulate
from fmu_switch.plant import reference_fmu
simulate("paper-fig2", t_end=0.001)
gc.collect()
path = str(reference_fmu("RigidContact"))
md = read_model_description(path)
f = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier="RigidContact", instanceName="x")
f.instantiate(loggingOn=True)
try:
    f.setReal([9999], [1.0])
except Exception:
    pass
print("alive")
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and "alive" in proc.stdout, (proc.returncode, proc.stderr[-500:])


def test_plants_opened_by_two_threads_leave_the_working_directory_alone():
    """fmpy chdirs into the binaries folder while it loads an FMU: opened from two threads at once
    (a Dask worker with two threads) the process could end in an extraction folder that is removed
    later, and every later getcwd() fails ("[Errno 2]" when the next FMU is opened). Loads are
    serialised (plant.fmpy_object): the working directory is the one before, and the next plant opens."""
    import os
    import threading
    cwd = os.getcwd()
    errors = []

    def open_close():
        try:
            for _ in range(15):
                for p in reversed(PlantFMU.instances(reference_fmu("CompliantContact"), 2)):
                    p.close()
        except Exception as exc:           # reported by the assertion below
            errors.append(exc)
    import sys
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)           # threads take turns often: without the lock 1 run in 5 failed
    try:
        threads = [threading.Thread(target=open_close) for _ in range(3)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(interval)
    assert errors == [] and os.getcwd() == cwd
    with PlantFMU(reference_fmu("RigidContact")) as plant:
        assert plant.output_names[:3] == ["x", "v", "F_e"]
