"""The Modelica front end, in its own Python >= 3.12 environment, called as a subprocess.

The PyPI package ``modelica`` (pinned in ``modelica/exporter/requirements.txt``) needs
Python >= 3.12 while fmu_switch supports 3.10.  :func:`translate` runs ``_driver.py`` with
the interpreter :func:`find_python` chooses and returns the JSON description it prints;
nothing of ``modelica`` is imported into this process, so the front end is replaceable by
any program that prints the same document.  The interpreter, in this order:

1. ``$FMU_SWITCH_MODELICA_PYTHON``, when set;
2. the running Python, when it is >= 3.12 and has ``modelica`` at the pinned version (the
   ``[modelica]`` extra: ``pip install 'fmu_switch[modelica]'``);
3. in a source checkout, ``.venv-modelica`` (made by ``make modelica-venv``);
4. otherwise (an installed package) the exporter's own environment in the user's cache
   folder (``$FMU_SWITCH_MODELICA_VENV``, else ``modelica-<pin>`` in
   :func:`fmu_switch.resources.cache_dir`), made on first use from a Python >= 3.12 found
   on this machine (:func:`base_interpreter`), saying so on stderr while it installs.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

from ...errors import ExporterUnavailableError, ModelicaExportError
from ...resources import cache_dir, candidates, checkout, shipped

__all__ = ["REPO", "PACKAGE", "REQUIREMENTS", "venv_dir", "find_python", "translate", "missing",
           "base_interpreter", "ensure_venv", "pinned_version", "running_python_has_modelica"]

#: the root of the source checkout, or None in an installed package
REPO = checkout()
#: the project's Modelica package (the wheel's copy, else the checkout's)
PACKAGE = shipped("modelica/FmuSwitch")
#: pins of the exporter environment
REQUIREMENTS = shipped("modelica/exporter/requirements.txt")
DRIVER = Path(__file__).with_name("_driver.py")
ENV_VAR = "FMU_SWITCH_MODELICA_PYTHON"
VENV_VAR = "FMU_SWITCH_MODELICA_VENV"
#: the names :func:`base_interpreter` looks for on the PATH
BASE_NAMES = ("python3.12", "python3.13", "python3.14")
_PYENV = "3.12.1:3.13.0"
_STAMP = ".installed-stamp"


def _venv_python(venv: Path) -> Path:
    return venv / ("Scripts/python.exe" if os.name == "nt" else "bin/python")


def pinned_version() -> str:
    """The pinned version of ``modelica`` (``modelica/exporter/requirements.txt``), ``""`` if none.

    Returns
    -------
    str
    """
    for line in REQUIREMENTS.read_text(encoding="utf-8").splitlines():
        if line.strip().startswith("modelica=="):
            return line.split("==", 1)[1].strip()
    return ""


def running_python_has_modelica() -> bool:
    """Whether the running Python is >= 3.12 with ``modelica`` at the pinned version.

    Returns
    -------
    bool
    """
    if sys.version_info < (3, 12):
        return False
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("modelica") == pinned_version()
    except PackageNotFoundError:
        return False


def _checkout_venv() -> Path | None:
    return REPO / ".venv-modelica" if REPO is not None else None


def venv_dir() -> Path:
    """Where the exporter environment is (or is made).

    Returns
    -------
    Path
        ``$FMU_SWITCH_MODELICA_VENV`` if set; else ``.venv-modelica`` of the source checkout;
        else ``modelica-<pinned version>`` in the user's cache folder.
    """
    given = os.environ.get(VENV_VAR)
    if given:
        return Path(given).expanduser()
    return _checkout_venv() or cache_dir() / f"modelica-{pinned_version() or 'unpinned'}"


def _made_by_hand(venv: Path) -> bool:
    """The checkout's ``.venv-modelica``, which ``make modelica-venv`` makes (not this module)."""
    return venv == _checkout_venv() and not os.environ.get(VENV_VAR)


def _probe(python: Path) -> str:
    proc = subprocess.run([str(python), "-c", "import modelica; print(modelica.__version__)"],
                          capture_output=True, text=True, timeout=120)
    return proc.stdout.strip() if proc.returncode == 0 else ""


def find_python() -> Path:
    """The interpreter that runs the front end (see the module's docstring for the order).

    Outside a checkout this makes the exporter environment on first use (:func:`ensure_venv`).

    Returns
    -------
    Path

    Raises
    ------
    ExporterUnavailableError
        No such interpreter, or it lacks ``modelica`` at the pinned version, or none can be
        made; the message says what is missing and the command that fixes it.
    """
    given = os.environ.get(ENV_VAR)
    if given:
        python = Path(given)
        if not python.exists():
            raise ExporterUnavailableError(missing())
        return _pinned(python, f"${ENV_VAR} = {python}", f"`{python} -m pip install -r {REQUIREMENTS}`")
    if running_python_has_modelica():
        return Path(sys.executable)
    venv = venv_dir()
    if not _made_by_hand(venv):
        return ensure_venv(venv)
    python = _venv_python(venv)
    if not python.exists():
        raise ExporterUnavailableError(missing() or f"no exporter environment at {python}")
    return _pinned(python, str(python), f"`make modelica-venv` (or pip install -r {REQUIREMENTS})")


def _pinned(python: Path, named: str, fix: str) -> Path:
    """``python`` when it has ``modelica`` at the pinned version; else an error that says ``fix``."""
    want, have = pinned_version(), _probe(python)
    if want and have != want:
        raise ExporterUnavailableError(f"{named} has modelica {have or 'not installed'}, the exporter needs "
                                       f"modelica=={want}: run {fix}")
    return python


def base_interpreter() -> str | None:
    """A Python >= 3.12 on this machine to make the exporter environment with, or None.

    ``python3.12``, ``python3.13``, ``python3.14`` on the PATH (pyenv's shims with
    ``$PYENV_VERSION``, default ``3.12.1:3.13.0``, as ``make modelica-venv`` does), else the
    running Python if it is >= 3.12.

    Returns
    -------
    str or None
        The interpreter's own path (not a shim's).
    """
    env = {**os.environ, "PYENV_VERSION": os.environ.get("PYENV_VERSION", _PYENV)}
    for name in BASE_NAMES:
        path = shutil.which(name)
        if path:
            try:
                probe = subprocess.run(
                    [path, "-c", "import sys, venv; print(sys.version_info >= (3, 12), sys.executable)"],
                    capture_output=True, text=True, env=env, timeout=60)
            except (OSError, subprocess.TimeoutExpired):
                continue
            ok, _, exe = probe.stdout.strip().partition(" ")
            if probe.returncode == 0 and ok == "True":
                return exe or path
    if sys.version_info >= (3, 12):
        return sys.executable
    return None


def _no_python() -> str:
    want = pinned_version()
    return (f"the Modelica front end (PyPI modelica=={want}) needs Python >= 3.12, and none was found "
            f"on this machine (looked for {', '.join(BASE_NAMES)} on the PATH): install one, e.g. "
            f"`uv python install 3.12` or `pyenv install 3.12`, and run the export again (or "
            f"`pip install 'fmu_switch[modelica]'` into a Python >= 3.12 environment, or set "
            f"${ENV_VAR} to a Python >= 3.12 with modelica=={want})")


def _stamp_text() -> str:
    return hashlib.sha256(REQUIREMENTS.read_bytes()).hexdigest()


def _is_made(venv: Path) -> bool:
    stamp = venv / _STAMP
    if not (_venv_python(venv).exists() and stamp.is_file()):
        return False
    if _made_by_hand(venv):        # make's stamp: newer than the pins
        return stamp.stat().st_mtime >= REQUIREMENTS.stat().st_mtime
    return stamp.read_text(encoding="utf-8").strip() == _stamp_text()


@contextlib.contextmanager
def _locked(venv: Path):
    """One process at a time makes ``venv`` (an flock on a file next to it, where there is one)."""
    venv.parent.mkdir(parents=True, exist_ok=True)
    try:
        import fcntl
    except ImportError:             # Windows: no lock
        yield
        return
    with open(venv.parent / f".{venv.name}.lock", "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def ensure_venv(venv: Path | None = None) -> Path:
    """Make the exporter environment from :data:`REQUIREMENTS` if it is not made yet, and
    return its interpreter.

    Says on stderr that it is making it (once, about half a minute with pip's cache).

    Parameters
    ----------
    venv : Path, optional
        Where (default :func:`venv_dir`).

    Returns
    -------
    Path

    Raises
    ------
    ExporterUnavailableError
        No Python >= 3.12 on this machine, or the folder cannot be written, or pip failed
        (its last line is quoted, with the command that makes the environment by hand).
    """
    venv = Path(venv) if venv is not None else venv_dir()
    python = _venv_python(venv)
    if _is_made(venv):
        return python
    base = base_interpreter()
    if base is None:
        raise ExporterUnavailableError(_no_python())
    env = {**os.environ, "PYENV_VERSION": os.environ.get("PYENV_VERSION", _PYENV)}
    by_hand = (f"{base} -m venv {venv} && {python} -m pip install -r {REQUIREMENTS}")
    try:
        with _locked(venv):
            if _is_made(venv):      # another process made it meanwhile
                return python
            t0 = time.perf_counter()
            print(f"fmu-switch: making the Modelica front-end environment {venv} "
                  f"(once: Python {_version_of(base)}, modelica=={pinned_version()}) ...",
                  file=sys.stderr, flush=True)
            for cmd in ([base, "-m", "venv", str(venv)] if not python.exists() else [],
                        [str(python), "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
                         "-r", str(REQUIREMENTS)]):
                if not cmd:
                    continue
                proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=1800)
                if proc.returncode != 0:
                    tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
                    raise ExporterUnavailableError(
                        f"making the exporter environment {venv} failed at `{' '.join(cmd[:3])}`: "
                        f"{tail}; fix that and run the export again, or make it by hand: `{by_hand}`")
            (venv / _STAMP).write_text(_stamp_text() + "\n", encoding="utf-8")
            print(f"fmu-switch: made {venv} in {time.perf_counter() - t0:.0f} s",
                  file=sys.stderr, flush=True)
    except OSError as exc:
        raise ExporterUnavailableError(
            f"cannot make the exporter environment in {venv}: {exc.strerror or exc}; set "
            f"${VENV_VAR} (or $FMU_SWITCH_CACHE) to a writable folder") from None
    return python


def _version_of(python: str) -> str:
    proc = subprocess.run([python, "-c", "import platform; print(platform.python_version())"],
                          capture_output=True, text=True, timeout=60)
    return proc.stdout.strip() or "?"


def missing() -> str | None:
    """What is missing for the exporter on this machine, as a sentence; None if nothing.

    Nothing is missing where the environment can be made on first use (an installed
    package with a Python >= 3.12 on the machine).

    Returns
    -------
    str or None
    """
    given = os.environ.get(ENV_VAR)
    if given:
        return None if Path(given).exists() else (
            f"${ENV_VAR} = {given} does not exist: point it at a Python >= 3.12 with "
            f"modelica=={pinned_version()}, or unset it")
    if running_python_has_modelica():
        return None
    venv = venv_dir()
    if _venv_python(venv).exists():
        return None
    if base_interpreter() is None:
        return _no_python()
    if _made_by_hand(venv):
        return f"the exporter environment {venv} is not made yet: run `make modelica-venv`"
    return None


def translate(model: str, package: Path | str | None = None, python: Path | None = None) -> dict:
    """Flatten, order and generate C for ``model`` of ``package``; the driver's JSON.

    Parameters
    ----------
    model : str
        Class name, relative to the package (``"Plants.RigidContact"``) or qualified.
    package : path, optional
        Package directory (with package.mo); default :data:`PACKAGE`, the shipped
        ``FmuSwitch``.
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
    if package is None and not (root / "package.mo").is_file():
        raise ExporterUnavailableError(
            f"the Modelica package FmuSwitch is not where this fmu_switch ships it (looked in "
            f"{', '.join(map(str, candidates('modelica/FmuSwitch')))}): reinstall fmu_switch, e.g. "
            f"`pip install --force-reinstall fmu_switch`, or pass --package DIR")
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
