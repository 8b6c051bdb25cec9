"""The Modelica front end, in its own Python >= 3.12 environment, called as a subprocess.

The PyPI package ``modelica`` (pinned in ``modelica/exporter/requirements.txt``) needs
Python >= 3.12 while fmu_switch supports 3.10, so it lives in a virtual environment of its
own (``.venv-modelica``, made by ``make modelica-venv``).  :func:`translate` runs
``_driver.py`` with that environment's interpreter and returns the JSON description it
prints; nothing of ``modelica`` is imported into this process, so the front end is
replaceable by any program that prints the same document.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from ...errors import ExporterUnavailableError, ModelicaExportError

__all__ = ["REPO", "PACKAGE", "REQUIREMENTS", "VENV", "find_python", "translate", "missing",
           "base_interpreter", "ensure_venv"]

#: the repository root (the exporter runs from a clone: it compiles fmus/src)
REPO = Path(__file__).resolve().parents[4]
#: the project's Modelica package
PACKAGE = REPO / "modelica" / "FmuSwitch"
#: pins of the exporter environment
REQUIREMENTS = REPO / "modelica" / "exporter" / "requirements.txt"
#: the exporter environment made by ``make modelica-venv``
VENV = REPO / ".venv-modelica"
DRIVER = Path(__file__).with_name("_driver.py")
ENV_VAR = "FMU_SWITCH_MODELICA_PYTHON"


def _venv_python(venv: Path) -> Path:
    return venv / ("Scripts/python.exe" if os.name == "nt" else "bin/python")


def _pinned_version() -> str:
    for line in REQUIREMENTS.read_text(encoding="utf-8").splitlines():
        if line.strip().startswith("modelica=="):
            return line.split("==", 1)[1].strip()
    return ""


def find_python() -> Path:
    """The interpreter of the exporter environment.

    ``$FMU_SWITCH_MODELICA_PYTHON`` if set, else ``.venv-modelica`` of the clone.

    Returns
    -------
    Path

    Raises
    ------
    ExporterUnavailableError
        No such interpreter, or it lacks ``modelica`` at the pinned version; the message
        says how to make it.
    """
    given = os.environ.get(ENV_VAR)
    python = Path(given) if given else _venv_python(VENV)
    if not python.exists():
        raise ExporterUnavailableError(missing() or f"no exporter environment at {python}")
    want = _pinned_version()
    probe = subprocess.run([str(python), "-c", "import modelica, sys; print(modelica.__version__)"],
                           capture_output=True, text=True, timeout=120)
    have = probe.stdout.strip()
    if probe.returncode != 0 or (want and have != want):
        raise ExporterUnavailableError(
            f"{python} has modelica {have or 'not installed'}, the exporter needs modelica=={want}: "
            f"run `make modelica-venv` (or pip install -r {REQUIREMENTS})")
    return python


def base_interpreter() -> str | None:
    """A Python >= 3.12 on this machine to make the exporter environment with, or None."""
    for name in ("python3.12", "python3.13", "python3.14"):
        path = shutil.which(name)
        if path:
            probe = subprocess.run([path, "-c", "import sys; print(sys.version_info >= (3, 12))"],
                                   capture_output=True, text=True,
                                   env={**os.environ, "PYENV_VERSION": os.environ.get(
                                       "PYENV_VERSION", "3.12.1:3.13.0")})
            if probe.returncode == 0 and probe.stdout.strip() == "True":
                return path
    if sys.version_info >= (3, 12):
        return sys.executable
    return None


def ensure_venv() -> Path:
    """Make ``.venv-modelica`` from :data:`REQUIREMENTS` if it is not there (what
    ``make modelica-venv`` does), and return its interpreter.

    Returns
    -------
    Path

    Raises
    ------
    ExporterUnavailableError
        No Python >= 3.12 on this machine, or pip failed (its last line is quoted).
    """
    python = _venv_python(VENV)
    stamp = VENV / ".installed-stamp"
    if python.exists() and stamp.exists() and stamp.stat().st_mtime >= REQUIREMENTS.stat().st_mtime:
        return python
    base = base_interpreter()
    if base is None:
        raise ExporterUnavailableError(missing() or "no python3.12 found")
    env = {**os.environ, "PYENV_VERSION": os.environ.get("PYENV_VERSION", "3.12.1:3.13.0")}
    for cmd in ([base, "-m", "venv", str(VENV)] if not python.exists() else [],
                [str(python), "-m", "pip", "install", "--quiet", "-r", str(REQUIREMENTS)]):
        if not cmd:
            continue
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=1800)
        if proc.returncode != 0:
            tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
            raise ExporterUnavailableError(f"making {VENV} failed: {' '.join(cmd[:3])}: {tail}")
    stamp.touch()
    return python


def missing() -> str | None:
    """What is missing for the exporter on this machine, as a sentence; None if nothing."""
    given = os.environ.get(ENV_VAR)
    if given:
        return None if Path(given).exists() else f"${ENV_VAR} = {given} does not exist"
    if _venv_python(VENV).exists():
        return None
    if base_interpreter() is None:
        return "no python3.12 (or 3.13) found to run the Modelica front end (PyPI modelica needs Python >= 3.12)"
    return f"the exporter environment {VENV} is not made yet: run `make modelica-venv`"


def translate(model: str, package: Path | str | None = None, python: Path | None = None) -> dict:
    """Flatten, order and generate C for ``model`` of ``package``; the driver's JSON.

    Parameters
    ----------
    model : str
        Class name, relative to the package (``"Plants.RigidContact"``) or qualified.
    package : path, optional
        Package directory (with package.mo); default ``modelica/FmuSwitch``.
    python : Path, optional
        Interpreter of the exporter environment (default :func:`find_python`).

    Returns
    -------
    dict
        See ``_driver.py``.

    Raises
    ------
    ModelicaExportError
        The model cannot be exported; the message names construct, file and line.
    """
    root = Path(package) if package is not None else PACKAGE
    if not (root / "package.mo").is_file():
        raise ModelicaExportError(f"--package {root}: not a Modelica package directory (no package.mo)",
                                  construct="package", file=str(root), line=0)
    python = python or find_python()
    proc = subprocess.run([str(python), str(DRIVER), "--package", str(root), "--model", model],
                          capture_output=True, text=True, timeout=900)
    try:
        doc = json.loads(proc.stdout) if proc.stdout.strip() else None
    except json.JSONDecodeError:
        doc = None
    if doc is None:
        tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        raise ModelicaExportError(f"the Modelica front end failed on {model}: {tail}",
                                  construct="front end", file=str(root), line=0)
    if "error" in doc:
        e = doc["error"]
        raise ModelicaExportError(e["message"], construct=e.get("construct", ""),
                                  file=e.get("file", ""), line=e.get("line", 0))
    return doc
