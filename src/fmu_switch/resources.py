"""Files shipped with fmu_switch, found in an installed wheel or in a source checkout.

A wheel carries copies of files that live outside ``src/`` in the repository (the reference
FMUs, their C layer and headers, the Modelica package ``FmuSwitch`` and the exporter's pins)
under ``fmu_switch/data/``, at the same relative paths as in the repository (see
``[tool.hatch.build.targets.wheel.force-include]`` in pyproject.toml).  An editable install
or a source tree on ``sys.path`` has no such copies: the files are found in the checkout
instead.  :func:`shipped` is the one place that knows both.

Also the user's cache folder (:func:`cache_dir`), where fmu_switch keeps what it builds on
first use: ``$FMU_SWITCH_CACHE``, else ``$XDG_CACHE_HOME/fmu_switch``, else
``~/.cache/fmu_switch``.

Example
-------
>>> from fmu_switch.resources import shipped
>>> shipped("modelica/FmuSwitch").name
'FmuSwitch'
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["DATA", "checkout", "candidates", "shipped", "cache_dir"]

#: where an installed wheel keeps the shipped files (absent in a checkout)
DATA = Path(__file__).resolve().with_name("data")


def checkout() -> Path | None:
    """The root of the source checkout this package runs from, or None when installed.

    A checkout is recognised by the layout ``<root>/src/fmu_switch`` with a
    ``<root>/pyproject.toml`` next to ``<root>/fmus``.

    Returns
    -------
    Path or None
    """
    pkg = Path(__file__).resolve().parent
    root = pkg.parents[1]
    if pkg.parent.name == "src" and (root / "pyproject.toml").is_file() and (root / "fmus").is_dir():
        return root
    return None


def candidates(relative: str | os.PathLike) -> list[Path]:
    """Where a shipped file is looked for, in order: the installed data, then the checkout.

    Parameters
    ----------
    relative : str or path-like
        Its path relative to the repository root, e.g. ``"fmus/RigidContact.fmu"``.

    Returns
    -------
    list of Path
    """
    rel = Path(relative)
    if rel.is_absolute() or ".." in rel.parts:
        raise ValueError(f"shipped file {relative!s}: expected a path relative to the repository root")
    places = [DATA / rel]
    root = checkout()
    if root is not None:
        places.append(root / rel)
    return places


def shipped(relative: str | os.PathLike) -> Path:
    """A file or folder shipped with fmu_switch, from the installed package data or the checkout.

    Parameters
    ----------
    relative : str or path-like
        Its path relative to the repository root, e.g. ``"modelica/FmuSwitch"``.

    Returns
    -------
    Path
        The first of :func:`candidates` that exists; if none does, the first of them (where
        an installed wheel would have it), so that the caller's error can name it.
    """
    places = candidates(relative)
    return next((p for p in places if p.exists()), places[0])


def cache_dir() -> Path:
    """The user's cache folder of fmu_switch (not created here).

    Returns
    -------
    Path
        ``$FMU_SWITCH_CACHE``, else ``$XDG_CACHE_HOME/fmu_switch``, else ``~/.cache/fmu_switch``.
    """
    base = os.environ.get("FMU_SWITCH_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "fmu_switch")
    return Path(base)
