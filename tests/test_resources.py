"""Shipped files and the exporter's front-end environment, without building a wheel.

fmu_switch.resources finds a shipped file in the installed package data or in the checkout
and names the cache folder; the exporter's front end (fmu_switch.modelica.exporter.frontend)
chooses its interpreter in the documented order and, outside a checkout, makes its own
environment on first use, saying so, or says what is missing and the command that fixes it.
tests/test_wheel.py does the same from an installed wheel.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from fmu_switch import resources
from fmu_switch.cli import main
from fmu_switch.errors import ExporterUnavailableError
from fmu_switch.modelica.exporter import frontend

try:
    import tomllib
except ModuleNotFoundError:          # Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def clean_env(monkeypatch, tmp_path):
    """No exporter variables; the cache in tmp_path."""
    for var in ("FMU_SWITCH_MODELICA_PYTHON", "FMU_SWITCH_MODELICA_VENV", "XDG_CACHE_HOME"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setenv("FMU_SWITCH_CACHE", str(tmp_path / "cache"))
    return tmp_path


@pytest.fixture
def installed(monkeypatch, clean_env):
    """The front end as in an installed package: no checkout; the running Python without modelica."""
    monkeypatch.setattr(frontend, "REPO", None)
    monkeypatch.setattr(frontend, "running_python_has_modelica", lambda: False)
    return clean_env


# -- resources ---------------------------------------------------------------------------------

def test_checkout_found_and_shipped_files_read_from_it():
    assert resources.checkout() == ROOT
    assert not resources.DATA.exists()            # an editable install: no copies
    assert resources.shipped("modelica/FmuSwitch") == ROOT / "modelica" / "FmuSwitch"
    assert resources.shipped("fmus/fmi3/RigidContact.fmu").read_bytes() == \
        (ROOT / "fmus" / "fmi3" / "RigidContact.fmu").read_bytes()
    assert resources.candidates("fmus/src") == [resources.DATA / "fmus" / "src", ROOT / "fmus" / "src"]
    # nothing there: where a wheel would have it, for the caller's message
    assert resources.shipped("fmus/none.fmu") == resources.DATA / "fmus" / "none.fmu"


@pytest.mark.parametrize("bad", ["../etc/passwd", "/etc/passwd", "fmus/../../x"])
def test_shipped_paths_are_relative_to_the_repository(bad):
    with pytest.raises(ValueError, match=re.escape(bad)):
        resources.candidates(bad)


def test_cache_dir_rule(monkeypatch, tmp_path):
    monkeypatch.setenv("FMU_SWITCH_CACHE", str(tmp_path / "a"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "b"))
    assert resources.cache_dir() == tmp_path / "a"
    monkeypatch.delenv("FMU_SWITCH_CACHE")
    assert resources.cache_dir() == tmp_path / "b" / "fmu_switch"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert resources.cache_dir() == tmp_path / "home" / ".cache" / "fmu_switch"


def test_extras_say_what_they_bring():
    """[modelica] pins the exporter's front end as its requirements file does; [test] takes
    every extra."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    extras = project["optional-dependencies"]
    assert extras["modelica"] == [f"modelica=={frontend.pinned_version()}; python_version >= '3.12'"]
    assert frontend.pinned_version() == "0.0.205"
    assert any(r.startswith("pin") for r in extras["arm"]) and any(r.startswith("example-robot-data")
                                                                   for r in extras["arm"])
    assert [r.split(">")[0] for r in extras["mujoco"]] == ["mujoco"]
    assert "fmu_switch[sweep,modelica,arm,mujoco,docs]" in extras["test"]


# -- the front end's interpreter ---------------------------------------------------------------

def test_checkout_uses_its_venv_modelica(clean_env):
    assert frontend.venv_dir() == ROOT / ".venv-modelica"


def test_venv_folder_overridable(monkeypatch, installed):
    assert frontend.venv_dir() == installed / "cache" / f"modelica-{frontend.pinned_version()}"
    monkeypatch.setenv("FMU_SWITCH_MODELICA_VENV", str(installed / "elsewhere"))
    assert frontend.venv_dir() == installed / "elsewhere"


def test_running_python_with_modelica_runs_the_front_end(monkeypatch, installed):
    monkeypatch.setattr(frontend, "running_python_has_modelica", lambda: True)
    monkeypatch.setattr(frontend, "ensure_venv", lambda *a: pytest.fail("no venv to make"))
    assert frontend.find_python() == Path(sys.executable)
    assert frontend.missing() is None


def test_running_python_needs_312_and_the_pin():
    from importlib.metadata import PackageNotFoundError, version
    try:
        have = version("modelica")
    except PackageNotFoundError:
        have = None
    want = sys.version_info >= (3, 12) and have == frontend.pinned_version()
    assert frontend.running_python_has_modelica() is want


def test_base_interpreter_is_a_real_python_312():
    base = frontend.base_interpreter()
    if base is None:
        pytest.skip("no Python >= 3.12 on this machine")
    out = subprocess.run([base, "-c", "import sys; print(sys.executable, sys.version_info >= (3, 12))"],
                         capture_output=True, text=True).stdout.split()
    assert out == [base, "True"]            # the interpreter itself, not pyenv's shim


def test_no_python_312_says_what_is_missing_and_the_fix(monkeypatch, installed):
    monkeypatch.setattr(frontend, "base_interpreter", lambda: None)
    with pytest.raises(ExporterUnavailableError) as e:
        frontend.find_python()
    msg = str(e.value)
    assert "needs Python >= 3.12" in msg and f"modelica=={frontend.pinned_version()}" in msg
    assert "python3.12, python3.13, python3.14" in msg and "`uv python install 3.12`" in msg
    assert frontend.missing() == msg
    assert not frontend.venv_dir().exists()


def test_cli_says_it_in_one_line_exit_2(monkeypatch, installed, capsys):
    monkeypatch.setattr(frontend, "base_interpreter", lambda: None)
    out = installed / "R.fmu"
    assert main(["export-fmu", "Plants.RigidContact", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("fmu-switch export-fmu: error: the Modelica front end (PyPI modelica==")
    assert "Traceback" not in err and err.count("\n") == 1 and not out.exists()


def test_a_missing_given_interpreter_is_named(monkeypatch, clean_env, capsys):
    monkeypatch.setenv("FMU_SWITCH_MODELICA_PYTHON", str(clean_env / "no" / "python"))
    assert main(["export-fmu", "Plants.RigidContact", "--out", str(clean_env / "R.fmu")]) == 2
    err = capsys.readouterr().err
    assert f"$FMU_SWITCH_MODELICA_PYTHON = {clean_env / 'no' / 'python'} does not exist" in err
    assert "unset it" in err


def test_environment_made_on_first_use_with_a_progress_line(monkeypatch, installed, capsys):
    """The mechanism, on a requirements file of nothing to install (no registry needed): a
    venv from a Python >= 3.12, the progress lines on stderr, once; changed pins install again."""
    if frontend.base_interpreter() is None:
        pytest.skip("no Python >= 3.12 on this machine")
    req = installed / "requirements.txt"
    req.write_text("# nothing pinned\n", encoding="utf-8")
    monkeypatch.setattr(frontend, "REQUIREMENTS", req)
    venv = frontend.venv_dir()
    assert venv == installed / "cache" / "modelica-unpinned"
    python = frontend.ensure_venv()
    err = capsys.readouterr().err.splitlines()
    assert python == venv / "bin" / "python" and python.exists()
    assert re.fullmatch(rf"fmu-switch: making the Modelica front-end environment {re.escape(str(venv))} "
                        r"\(once: Python 3\.1[2-9]\.\d+, modelica==\) \.\.\.", err[0]), err
    assert re.fullmatch(rf"fmu-switch: made {re.escape(str(venv))} in \d+ s", err[1]) and len(err) == 2
    version = subprocess.run([str(python), "-c", "import sys; print(sys.version_info >= (3, 12))"],
                             capture_output=True, text=True).stdout.strip()
    assert version == "True"
    assert frontend.ensure_venv() == python and capsys.readouterr().err == ""      # made: silent
    req.write_text("# still nothing, but other pins\n", encoding="utf-8")
    assert frontend.ensure_venv() == python
    assert "making the Modelica front-end environment" in capsys.readouterr().err
    # a failing pip: its last line, and the command that makes it by hand
    req.write_text("this is not a requirement!\n", encoding="utf-8")
    with pytest.raises(ExporterUnavailableError) as e:
        frontend.ensure_venv()
    msg = str(e.value)
    assert msg.startswith(f"making the exporter environment {venv} failed at `{python} -m pip`: ")
    assert f"-m venv {venv} && {python} -m pip install -r {req}`" in msg


def test_unwritable_cache_is_named(monkeypatch, installed):
    if frontend.base_interpreter() is None:
        pytest.skip("no Python >= 3.12 on this machine")
    blocker = installed / "file"
    blocker.write_text("", encoding="utf-8")
    monkeypatch.setenv("FMU_SWITCH_MODELICA_VENV", str(blocker / "venv"))
    with pytest.raises(ExporterUnavailableError, match=r"cannot make the exporter environment in .*file/venv: "
                                                       r".*set \$FMU_SWITCH_MODELICA_VENV"):
        frontend.ensure_venv()
