"""The wheel as a user has it: built from this checkout, installed into a fresh venv outside it,
used from an empty folder.

One module-scoped installation (``pip wheel`` of the checkout, ``python -m venv``, ``pip install
'fmu_switch-*.whl[sweep]' pytest``; a fresh cache folder, ``$FMU_SWITCH_CACHE``), then, as a
user would type them:

* ``fmu-switch --version`` (the installed metadata), the package imported from the venv's
  site-packages, every shipped file in the wheel byte for byte as in the checkout;
* ``fmu-switch reproduce``: its summary equal to the same runs in this process;
* ``fmu-switch export-fmu`` of both plants, the first making the exporter's front-end
  environment in the cache folder (saying so on stderr): ``fmpy validate`` clean, every
  member of the archive equal to the same export from the checkout, the Co-Simulation within
  1e-9 of each signal's peak of the reference FMU (tests/test_modelica_export.py's check);
  and from a Python >= 3.12 with the ``[modelica]`` extra, in that interpreter, the same bytes;
* a 10-run ``fmu-switch sweep``: its table equal to the same runs in this process;
* the pytest plugin on the exported plant FMU (``--plant-fmu``).

About 2 minutes here (2 min 6 s alone, 2 min 21 s beside another test file under xdist, pip's
cache warm: the wheel 3 s, its install 28 s, the first export with the front end's environment
18 s); tests/conftest.py schedules this file first.  The
exporter's part skips only where no Python >= 3.12 exists for its front end.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from fmu_switch import run_metrics, simulate
from fmu_switch.metrics import bounce_label
from fmu_switch.modelica.exporter.frontend import base_interpreter

try:
    import tomllib
except ModuleNotFoundError:          # Python 3.10
    import tomli as tomllib

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
VERSION = PYPROJECT["project"]["version"]
MODELS = ["RigidContact", "CompliantContact"]
#: what a pip failure says when the registry cannot be reached (then the test skips)
OFFLINE = ("NewConnectionError", "Temporary failure in name resolution", "Network is unreachable",
           "No matching distribution found")


def _run(cmd, *, cwd, env, timeout=900, check=True):
    proc = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)
    if check and proc.returncode != 0:
        pytest.fail(f"`{' '.join(map(str, cmd))}` exited {proc.returncode}:\n{proc.stdout[-3000:]}\n"
                    f"{proc.stderr[-3000:]}")
    return proc


def _user_env(bin_dir: Path, cache: Path) -> dict:
    """This process's environment without what would lead the user's commands back to the
    checkout or to this test run (PYTHONPATH, the venv, pytest's and the exporter's variables)."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME", "FMU_SWITCH_MODELICA_PYTHON",
                        "FMU_SWITCH_MODELICA_VENV", "FMU_SWITCH_CACHE")
           and not k.startswith("PYTEST")}
    env["PATH"] = os.pathsep.join([str(bin_dir), env.get("PATH", "")])
    env["FMU_SWITCH_CACHE"] = str(cache)
    env["MPLBACKEND"] = "Agg"
    return env


@pytest.fixture(scope="module")
def user(tmp_path_factory):
    """The installed wheel: its venv's bin folder, the user's environment and empty folder."""
    base = tmp_path_factory.mktemp("wheel")
    dist, venv, cache, home = base / "dist", base / "venv", base / "cache", base / "home"
    for d in (dist, cache, home):
        d.mkdir()
    env0 = {k: v for k, v in os.environ.items() if not k.startswith("PYTEST")}
    timings = {}
    t0 = time.perf_counter()
    proc = _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "--disable-pip-version-check",
                 "-w", dist, ROOT], cwd=base, env=env0, check=False)
    if proc.returncode != 0 and any(s in proc.stderr for s in OFFLINE):
        pytest.skip(f"building the wheel needs hatchling from the registry: {proc.stderr.strip()[-300:]}")
    assert proc.returncode == 0, proc.stderr[-3000:]
    timings["wheel"] = time.perf_counter() - t0
    (wheel,) = dist.glob("fmu_switch-*.whl")
    t0 = time.perf_counter()
    _run([sys.executable, "-m", "venv", venv], cwd=base, env=env0)
    bin_dir = venv / ("Scripts" if os.name == "nt" else "bin")
    proc = _run([bin_dir / "python", "-m", "pip", "install", "--quiet", "--disable-pip-version-check", "--no-compile",
                 f"{wheel}[sweep]", "pytest"], cwd=base, env=env0, check=False)
    if proc.returncode != 0 and any(s in proc.stderr for s in OFFLINE):
        pytest.skip(f"installing the wheel's dependencies needs the registry: {proc.stderr.strip()[-300:]}")
    assert proc.returncode == 0, proc.stderr[-3000:]
    timings["install"] = time.perf_counter() - t0
    print(f"wheel built in {timings['wheel']:.1f} s, installed with [sweep] and pytest in "
          f"{timings['install']:.1f} s")
    yield SimpleNamespace(wheel=wheel, bin=bin_dir, env=_user_env(bin_dir, cache), cwd=home,
                          cache=cache, timings=timings)
    # the environments are about 1 GB together; pytest keeps the last three runs' tmp folders
    for folder in (venv, cache):
        shutil.rmtree(folder, ignore_errors=True)


def fmu_switch(user, *args, timeout=900, check=True):
    return _run([user.bin / "fmu-switch", *args], cwd=user.cwd, env=user.env, timeout=timeout,
                check=check)


# -- the package: version, where it runs from, what it carries ---------------------------------

def test_version_is_the_installed_metadata(user):
    assert fmu_switch(user, "--version").stdout.strip() == f"fmu-switch {VERSION}"


def test_runs_from_site_packages_with_the_shipped_files(user):
    """The package imported is the venv's, and it finds its files in its own package data."""
    code = ("import fmu_switch, fmu_switch.resources as r; print(fmu_switch.__file__); "
            "print(r.checkout()); print(r.shipped('modelica/FmuSwitch')); "
            "from fmu_switch.plant import reference_fmu; print(reference_fmu('CompliantContact', 3))")
    lines = _run([user.bin / "python", "-c", code], cwd=user.cwd, env=user.env).stdout.split()
    site = Path(lines[0]).parent
    assert site.is_relative_to(user.bin.parent) and lines[1] == "None"
    assert Path(lines[2]) == site / "data" / "modelica" / "FmuSwitch"
    assert Path(lines[3]) == site / "data" / "fmus" / "fmi3" / "CompliantContact.fmu"


def test_wheel_carries_every_shipped_file_as_in_the_checkout(user):
    """The force-included files: the reference FMUs, the C layer and headers the exporter
    compiles, the Modelica package, the exporter's pins; each byte for byte."""
    include = PYPROJECT["tool"]["hatch"]["build"]["targets"]["wheel"]["force-include"]
    for needed in ("modelica/FmuSwitch", "modelica/exporter/requirements.txt", "fmus/src", "fmus/include",
                   *(f"fmus/{v}{m}.fmu" for m in (*MODELS, "PlanarArm") for v in ("", "fmi3/"))):
        assert include.get(needed) == f"fmu_switch/data/{needed}", needed
    with zipfile.ZipFile(user.wheel) as z:
        members = set(z.namelist())
        count = 0
        for src, dst in include.items():
            src = ROOT / src
            files = [src] if src.is_file() else sorted(p for p in src.rglob("*") if p.is_file())
            assert files, src
            for f in files:
                name = dst if f == src else f"{dst}/{f.relative_to(src).as_posix()}"
                assert name in members, name
                assert z.read(name) == f.read_bytes(), name
                count += 1
    assert count >= 6 + 4 + 7 + 9 + 1
    assert {"fmu_switch/scenarios/paper-fig2.toml", "fmu_switch/modelica/exporter/c/event_core.c",
            "fmu_switch/modelica/exporter/_driver.py"} <= members


# -- the paper's reproduction ---------------------------------------------------------------------

def test_reproduce_from_an_empty_folder(user):
    """``fmu-switch reproduce``: the files, and its summary equal to the same runs here."""
    fmu_switch(user, "reproduce", "--out", "rep")
    out = user.cwd / "rep"
    for name in ("summary.csv", "claims.csv", "fig2.png", "fig3.png", "fig5.png", "paper-fig2.csv",
                 "paper-fig5.json"):
        assert (out / name).stat().st_size > 0, name
    import pandas as pd
    summary = pd.read_csv(out / "summary.csv").set_index("run")
    assert list(summary.index) == ["paper-fig2", "paper-fig3", "paper-fig5", "paper-fig5-reduced"]
    claims = pd.read_csv(out / "claims.csv")
    assert len(claims) >= 15 and claims["held"].isin([True, False]).all()
    for name in ("paper-fig2", "paper-fig5"):
        df = simulate(name)
        m, label = run_metrics(df), bounce_label(df)
        row = summary.loc[name]
        assert row["rate_Hz"] == 100000.0
        assert row["contact_losses"] == m.contact_losses and bool(row["bouncing"]) == label["bouncing"]
        assert row["peak_force"] == pytest.approx(m.peak_force, rel=1e-12)
        assert row["force_rms_settled"] == pytest.approx(m.force_rms_settled, rel=1e-12)
    assert summary.loc["paper-fig2", "contact_losses"] >= 1 and summary.loc["paper-fig5", "contact_losses"] == 0


# -- the Modelica exporter ------------------------------------------------------------------------

needs_python312 = pytest.mark.skipif(base_interpreter() is None,
                                     reason="the Modelica front end needs a Python >= 3.12; none found")


@pytest.fixture(scope="module")
def exported(user):
    """Both plants exported from the empty folder; the first export makes the front-end env."""
    if base_interpreter() is None:
        pytest.skip("the Modelica front end needs a Python >= 3.12; none found")
    out, notes = {}, {}
    for m in MODELS:
        t0 = time.perf_counter()
        proc = fmu_switch(user, "export-fmu", f"Plants.{m}", "--out", f"{m}.fmu", timeout=1800)
        notes[m] = (proc.stderr, time.perf_counter() - t0)
        assert proc.stdout.strip() == (f"wrote {m}.fmu (FMI 2.0 Model Exchange + Co-Simulation, "
                                       f"from Plants.{m})")
        out[m] = user.cwd / f"{m}.fmu"
    print(f"first export (making the front-end environment) {notes[MODELS[0]][1]:.1f} s, "
          f"second {notes[MODELS[1]][1]:.1f} s")
    return SimpleNamespace(fmus=out, notes=notes)


@needs_python312
def test_first_export_makes_the_front_end_environment_in_the_cache(user, exported):
    """Outside a checkout, in a venv without ``modelica`` (the wheel is installed without the
    ``[modelica]`` extra): the exporter's own venv in ``$FMU_SWITCH_CACHE``, made once, with a
    progress line; the second export says nothing."""
    from fmu_switch.modelica.exporter.frontend import pinned_version
    first, second = exported.notes[MODELS[0]][0], exported.notes[MODELS[1]][0]
    venv = user.cache / f"modelica-{pinned_version()}"
    assert re.search(rf"making the Modelica front-end environment {re.escape(str(venv))} \(once: "
                     rf"Python 3\.1[2-9]\.\d+, modelica=={re.escape(pinned_version())}\)", first), first
    assert re.search(rf"made {re.escape(str(venv))} in \d+ s", first), first
    assert second.strip() == ""
    probe = _run([venv / "bin" / "python", "-c", "import modelica, sys; print(modelica.__version__, "
                  "sys.version_info >= (3, 12))"], cwd=user.cwd, env=user.env)
    assert probe.stdout.split() == [pinned_version(), "True"]


@needs_python312
@pytest.mark.parametrize("name", MODELS)
def test_exported_fmu_validates(user, exported, name):
    proc = _run([user.bin / "fmpy", "validate", exported.fmus[name]], cwd=user.cwd, env=user.env,
                check=False)
    assert proc.returncode == 0 and "No problems found" in proc.stdout, proc.stdout + proc.stderr


@needs_python312
@pytest.mark.parametrize("name", MODELS)
def test_exported_from_the_wheel_as_from_the_clone(exported, name, tmp_path):
    """Every member of the archive (names and contents) equal to the same export from the
    checkout (its ``.venv-modelica``); only the zip's timestamps may differ."""
    from fmu_switch.modelica.exporter import export_fmu
    from fmu_switch.modelica.exporter.frontend import ensure_venv
    if "FMU_SWITCH_MODELICA_PYTHON" not in os.environ:
        ensure_venv()
    clone = export_fmu(f"Plants.{name}", tmp_path / f"{name}.fmu")
    with zipfile.ZipFile(clone) as a, zipfile.ZipFile(exported.fmus[name]) as b:
        assert a.namelist() == b.namelist()
        assert any(n.startswith("sources/") for n in a.namelist())
        for member in a.namelist():
            assert a.read(member) == b.read(member), member


@needs_python312
@pytest.mark.parametrize("name", MODELS)
def test_exported_fmu_matches_the_reference_fmu(exported, name):
    """tests/test_modelica_export.py's check: every output at every communication point within
    1e-9 of its peak of the reference FMU, through repeated make and break."""
    from fmu_switch.plant import reference_fmu
    from test_modelica_export import _case, _contacts, run_cs, signals
    F, start = _case(name, 50)
    for h in (1e-5, 1e-3):
        ref = run_cs(reference_fmu(name, 2), name, F, h, 1e-3, start)
        got = run_cs(exported.fmus[name], name, F, h, 1e-3, start)
        assert _contacts(ref, name) >= 10
        err = np.abs(got - ref).max(axis=0) / np.abs(ref).max(axis=0)
        assert err.max() <= 1e-9, dict(zip(signals(name), err))


@needs_python312
def test_export_in_a_python_312_with_the_modelica_extra(user, exported, tmp_path):
    """``pip install 'fmu_switch[modelica]'`` into a Python >= 3.12: the front end runs in that
    interpreter (no environment made in the cache), the FMU the same bytes as above."""
    venv, cache = tmp_path / "venv312", tmp_path / "cache"
    bin_dir = venv / "bin"
    _run([base_interpreter(), "-m", "venv", venv], cwd=tmp_path, env=user.env)
    _run([bin_dir / "python", "-m", "pip", "install", "--quiet", "--disable-pip-version-check", "--no-compile",
          f"{user.wheel}[modelica]"], cwd=tmp_path, env=user.env)
    env = _user_env(bin_dir, cache)
    proc = _run([bin_dir / "fmu-switch", "export-fmu", "Plants.CompliantContact", "--out", "C.fmu"],
                cwd=tmp_path, env=env)
    shutil.rmtree(venv)
    assert proc.stderr == "" and not cache.exists()
    with zipfile.ZipFile(tmp_path / "C.fmu") as a, zipfile.ZipFile(exported.fmus["CompliantContact"]) as b:
        assert a.namelist() == b.namelist()
        for member in a.namelist():
            assert a.read(member) == b.read(member), member


# -- the pytest plugin on a plant FMU -------------------------------------------------------------

USER_TESTS = '''
from fmu_switch.pytest_plugin import assert_force_rms_below, assert_no_contact_loss

def test_exported_plant_tracks(cosim, plant_fmu):
    assert plant_fmu.path.name == "RigidContact.fmu"
    df = cosim("paper-fig3", rate=10_000, t_end=0.3)
    assert_no_contact_loss(df, after_ms=20)
    print("FORCE_RMS", repr(assert_force_rms_below(df, 1.0)))

def test_exported_plant_bounces(cosim):
    assert_no_contact_loss(cosim("paper-fig2", rate=10_000, t_end=0.3), after_ms=20)
'''


@needs_python312
def test_pytest_plugin_on_the_exported_plant(user, exported):
    """A user's suite with ``--plant-fmu`` on the wheel's export: one passes with the reference
    FMU's number, one fails naming the run."""
    suite = user.cwd / "suite"
    suite.mkdir()
    (suite / "test_plant.py").write_text(USER_TESTS, encoding="utf-8")
    proc = _run([user.bin / "python", "-m", "pytest", "-s", "-p", "no:cacheprovider", "--plant-fmu",
                 exported.fmus["RigidContact"], "test_plant.py"], cwd=suite, env=user.env, check=False)
    out = proc.stdout
    assert proc.returncode == 1 and re.search(r"\b1 failed, 1 passed\b", out), out[-3000:]
    assert "fmu_switch: plant FMU" in out
    got = float(re.search(r"FORCE_RMS ([0-9.e+-]+)", out).group(1))
    ref = run_metrics(simulate("paper-fig3", rate=10_000, t_end=0.3)).force_rms_settled
    assert got == pytest.approx(ref, rel=1e-6)
    assert re.search(r"AssertionError: run 'paper-fig2 @ 10000 Hz on RigidContact.fmu': contact lost "
                     r"at t = [0-9.]+ s", out), out[-3000:]


# -- a sweep ---------------------------------------------------------------------------------------

SWEEP = '''name = "ten"
scenario = "paper-fig5"
rate = 10000.0
t_end = 0.3

[grid]
b_t = [10.0, 60.0, 120.0, 250.0, 500.0]
k_t = [2.5e4, 1e5]
'''


def test_sweep_of_ten_runs(user):
    """``fmu-switch sweep`` on 2 workers: 10 runs stored, each equal to the same run here."""
    from fmu_switch import load_table
    (user.cwd / "ten.toml").write_text(SWEEP, encoding="utf-8")
    proc = fmu_switch(user, "sweep", "ten.toml", "--out", "ten", "--workers", "2")
    assert "ran 10 runs (0 failed)" in proc.stdout, proc.stdout
    table = load_table(user.cwd / "ten")
    assert len(table) == 10 and (table["status"] == "ok").all()
    assert sorted(zip(table["b_t"], table["k_t"])) == sorted(
        (b, k) for b in (10.0, 60.0, 120.0, 250.0, 500.0) for k in (2.5e4, 1e5))
    for row in table.itertuples():
        df = simulate("paper-fig5", rate=10000.0, t_end=0.3, overrides={"b_t": row.b_t, "k_t": row.k_t})
        m = run_metrics(df)
        assert row.contact_losses == m.contact_losses and row.bouncing == bounce_label(df)["bouncing"]
        assert row.peak_force == pytest.approx(m.peak_force, rel=1e-12)
        assert row.force_rms_settled == pytest.approx(m.force_rms_settled, rel=1e-12)
    assert table["contact_losses"].max() >= 1 and table["contact_losses"].min() == 0


# -- a long run, recorded sparsely ------------------------------------------------------------------

def test_simulate_with_output_interval(user):
    """``fmu-switch simulate paper-fig2 --output-interval 1e-3`` from the installed wheel: one row a
    millisecond, the rows the full record's, the metrics in the sidecar those of every sample."""
    import json
    proc = fmu_switch(user, "simulate", "paper-fig2", "--rate", "20000", "--output-interval", "1e-3",
                      "--out", "thin.csv")
    full = simulate("paper-fig2", rate=20_000)                 # the same run in this process, in full
    rows = np.loadtxt(user.cwd / "thin.csv", delimiter=",", skiprows=1)
    want = full.assign(mode=(full["mode"] == "contact").astype(float)).to_numpy(dtype=float)[::20]
    assert rows.shape == (401, 10) and np.array_equal(rows, want)
    side = json.loads((user.cwd / "thin.json").read_text())
    assert side["output_interval"] == 1e-3
    m = run_metrics(full).to_dict()
    got = {k: float(v) for k, v in side["metrics"].items()}          # NaN is "nan" in the sidecar
    assert all(got[k] == v or (v != v and got[k] != got[k]) for k, v in m.items())
    assert side["bounce"] == bounce_label(full)
    assert f"{m['contact_losses']} contact losses" in proc.stdout
