"""Modelica -> FMU: export a class of ``modelica/FmuSwitch`` (or of a user's package) as an FMU.

Three stages, each replaceable:

1. :mod:`.frontend` -- the PyPI ``modelica`` front end, in its own Python >= 3.12
   environment, as a subprocess: parse, flatten, order the equations, generate C for the
   derivatives, outputs and event indicators; a JSON description of the variables.
2. :mod:`.generate` -- ``config.h``, ``model.c`` and ``modelDescription.xml`` for the shared
   FMI layer of ``fmus/src`` (the same C the reference FMUs run on), nothing per model.
3. :func:`export_fmu` -- compile with the system C compiler and pack an FMI 2.0 archive
   (Model Exchange + Co-Simulation), written atomically.

Example
-------
>>> from fmu_switch.modelica.exporter import export_fmu     # doctest: +SKIP
>>> export_fmu("Plants.RigidContact", "build/RigidContact.fmu")  # doctest: +SKIP
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
import zipfile
from pathlib import Path

from ...errors import ExporterUnavailableError
from ...results import atomic_write
from ...resources import shipped
from ...toolchain import c_compiler, fmu_binary_folder
from .frontend import PACKAGE, find_python, missing, translate
from .generate import generate

__all__ = ["export_fmu", "translate", "generate", "missing", "find_python", "compiler",
           "PACKAGE", "platform_folder"]

#: the shared FMI layer (``src/``) and headers (``include/``) of the reference FMUs: the
#: wheel's copy, else the checkout's ``fmus/``
FMUS = shipped("fmus")
OWN_C = Path(__file__).with_name("c")
HEADERS = {2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h", "fmu_model.h", "dense.h"),
           3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h", "fmu_model.h", "dense.h")}


def platform_folder(fmi_version: int = 2) -> tuple[str, str]:
    """Platform folder and shared-library suffix of this machine (:func:`fmu_switch.toolchain.fmu_binary_folder`).

    Parameters
    ----------
    fmi_version : {2, 3}
        FMI 2.0 (``linux64``) or FMI 3.0 (``x86_64-linux``) naming.

    Returns
    -------
    tuple of str
    """
    return fmu_binary_folder(fmi_version)


def compiler() -> str:
    """The C compiler (:func:`fmu_switch.toolchain.c_compiler`).

    Raises
    ------
    ExporterUnavailableError
        None found.
    """
    cc = c_compiler()
    if cc is None:
        raise ExporterUnavailableError("no C compiler found (set $CC, or install gcc or clang)")
    return cc


def export_fmu(model: str, out, package=None, python=None, keep_sources: bool = True,
               integrator: str = "auto", fmi_version: int = 2) -> Path:
    """Export ``model`` as an FMU (Model Exchange + Co-Simulation), FMI 2.0 or 3.0.

    Parameters
    ----------
    model : str
        Class of the package, e.g. ``"Plants.RigidContact"`` (or fully qualified).
    out : str or Path
        The ``.fmu`` to write; replaced only when the export succeeds (no partial file).
    package : path, optional
        Modelica package directory (with package.mo); default ``modelica/FmuSwitch``.
    python : Path, optional
        Interpreter of the front end (default: :func:`.frontend.find_python`).
    keep_sources : bool
        Pack ``sources/`` too (``fmpy compile`` rebuilds the FMU from them).
    integrator : {"auto", "exact", "rk"}
        Co-Simulation integrator (see :func:`.generate.generate`): exact flow for
        piecewise-affine models, adaptive Runge-Kutta with located events otherwise; models
        with when-clauses or several relations get the event-path versions of both.
    fmi_version : {2, 3}
        FMI 2.0 (default) or FMI 3.0 (Co-Simulation with event mode and early return).

    Returns
    -------
    Path
        The FMU.

    Raises
    ------
    ModelicaExportError
        The model cannot be exported (the message names construct, file and line).
    ExporterUnavailableError
        The exporter environment or a C compiler is missing.
    """
    out = Path(out)
    doc = translate(model, package=package, python=python)
    files = generate(doc, integrator=integrator, fmi_version=fmi_version)
    ident = files["identifier"]
    cc = compiler()
    plat, suffix = platform_folder(fmi_version)
    with tempfile.TemporaryDirectory(prefix="fmu_switch_export_") as tmp:
        tmp = Path(tmp)
        src = tmp / "sources"
        src.mkdir()
        (src / "config.h").write_text(files["config.h"], encoding="utf-8")
        (src / "model.c").write_text(files["model.c"], encoding="utf-8")
        # the compiled sources and the exporter's own headers
        for name in (*files["sources"], *files.get("headers", ())):
            found = next(d / name for d in (FMUS / "src", FMUS / "include", OWN_C) if (d / name).is_file())
            shutil.copy(found, src / name)
        for name in HEADERS[fmi_version]:
            shutil.copy(FMUS / "include" / name, src / name)
        lib = tmp / "binaries" / plat / f"{ident}{suffix}"
        lib.parent.mkdir(parents=True)
        # an undeclared function is an error (as in GCC >= 14), not a guess at its type
        cmd = [cc, "-std=c99", "-O2", "-shared", "-fPIC", "-fvisibility=hidden", "-ffp-contract=off",
               "-Werror=implicit-function-declaration",
               "-I", str(src), *(str(src / n) for n in (*files["sources"], "model.c")),
               "-o", str(lib), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            from ...errors import ModelicaExportError
            first = next((ln for ln in proc.stderr.splitlines() if "error" in ln), proc.stderr[-400:])
            raise ModelicaExportError(f"the generated C of {doc['qualified']} does not compile: {first}",
                                      construct="C compilation")
        (tmp / "modelDescription.xml").write_text(files["modelDescription.xml"], encoding="utf-8")
        if "buildDescription.xml" in files:
            (src / "buildDescription.xml").write_text(files["buildDescription.xml"], encoding="utf-8")
        with atomic_write(out) as part:
            with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
                z.write(tmp / "modelDescription.xml", "modelDescription.xml")
                z.write(lib, f"binaries/{plat}/{lib.name}")
                if keep_sources:
                    for f in sorted(src.iterdir()):
                        z.write(f, f"sources/{f.name}")
    return out
