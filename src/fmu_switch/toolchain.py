"""The C toolchain of this machine, for everything fmu_switch compiles.

Three parts compile C at run time: the fast path's exchange loop (:mod:`fmu_switch.fastpath`),
the native controller FMU (:mod:`fmu_switch.native_controller`) and the Modelica exporter's
FMUs (:mod:`fmu_switch.modelica.exporter`).  They find the compiler and name the FMU binary
folder here, once; each says in its own words what a missing compiler means for it.
"""

from __future__ import annotations

import os
import platform
import shutil
import sys

__all__ = ["c_compiler", "fmu_binary_folder"]


def c_compiler() -> str | None:
    """The C compiler: ``$CC``, else ``cc``, ``gcc`` or ``clang`` on the PATH.

    Returns
    -------
    str or None
        Its path (``$CC`` as given when it is not on the PATH by that name), or None.
    """
    given = os.environ.get("CC")
    if given:
        return shutil.which(given) or given
    for name in ("cc", "gcc", "clang"):
        found = shutil.which(name)
        if found:
            return found
    return None


def fmu_binary_folder(fmi_version: int = 2) -> tuple[str, str]:
    """The folder under ``binaries/`` for this platform, and the shared-library suffix.

    Parameters
    ----------
    fmi_version : {2, 3}
        FMI 2.0 names (``linux64``, ``darwin64``, ``win64``) or FMI 3.0 ones
        (``x86_64-linux``, ``aarch64-darwin``, ...).

    Returns
    -------
    tuple of str

    Raises
    ------
    ValueError
        ``fmi_version`` is not 2 or 3, or the system is not Linux, macOS or Windows.
    """
    if fmi_version not in (2, 3):
        raise ValueError(f"fmi_version = {fmi_version!r}; expected 2 or 3")
    machine = platform.machine().lower()
    arch = {"amd64": "x86_64", "x86_64": "x86_64", "arm64": "aarch64"}.get(machine, machine)
    wide = sys.maxsize > 2**32
    if sys.platform.startswith("linux"):
        system, suffix, v2 = "linux", ".so", "linux64" if wide else "linux32"
    elif sys.platform == "darwin":
        system, suffix, v2 = "darwin", ".dylib", "darwin64"
    elif sys.platform == "win32":
        system, suffix, v2 = "windows", ".dll", "win64" if wide else "win32"
    else:  # pragma: no cover - other systems
        raise ValueError(f"FMU binaries are built for Linux, macOS or Windows, not {sys.platform}")
    return (v2 if fmi_version == 2 else f"{arch}-{system}"), suffix
