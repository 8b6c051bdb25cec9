"""What ran: the controller as the user wrote it, the FMU's bytes, the package version.

A result file's sidecar (``attrs["provenance"]``) and a sweep's store record
these, so that two runs of different gains, law sources or FMU files can be
told apart from their files; a sweep's run id includes the law's and the
FMU's hashes, so that a changed file is a new run, not a skipped one.
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import math
import threading
from pathlib import Path
from typing import Any

__all__ = ["law_provenance", "reference_provenance", "scenario_provenance", "fmu_provenance", "file_sha256",
           "package_version", "LAW_REFERENCE"]

#: attribute a loaded law carries: how the user named it (``controller.load_law``)
LAW_REFERENCE = "__fmu_switch_reference__"
_lock = threading.Lock()
_hashes: dict = {}


def file_sha256(path) -> str | None:
    """SHA-256 of a file's bytes (cached by path, size and modification time); None if unreadable.

    Parameters
    ----------
    path : str or Path
    """
    p = Path(path)
    try:
        st = p.stat()
    except OSError:
        return None
    key = (str(p.resolve()), st.st_size, st.st_mtime_ns)
    with _lock:
        if key in _hashes:
            return _hashes[key]
    try:
        digest = hashlib.sha256(p.read_bytes()).hexdigest()
    except OSError:
        return None
    with _lock:
        _hashes[key] = digest
    return digest


@functools.lru_cache(maxsize=1)
def package_version() -> str:
    """fmu_switch's version from the installed metadata (``fmu_switch.__version__``)."""
    from . import __version__
    return __version__


def _plain(value) -> Any:
    """A JSON-ready copy of a factory argument or closure value, or None when it is not plain data."""
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else repr(value)
    if isinstance(value, (list, tuple)):
        items = [_plain(v) for v in value]
        return None if any(i is None and v is not None for i, v in zip(items, value)) else items
    return None


def law_provenance(law) -> dict:
    """Where a controller comes from, as JSON-ready data.

    Parameters
    ----------
    law : callable or None
        ``None`` for the paper's (3a)/(3b); a law loaded by
        :func:`fmu_switch.controller.load_law` (its reference as written, the
        module or file, the factory and its arguments, the source's SHA-256);
        any other callable (its module, qualified name, source file and hash,
        and the plain values it closes over, such as a factory's gains).

    Returns
    -------
    dict
    """
    if law is None:
        return {"law": "paper (3a)/(3b)"}
    ref = getattr(law, LAW_REFERENCE, None)
    if ref is not None:
        return dict(ref)
    out: dict = {"callable": f"{getattr(law, '__module__', '?')}.{getattr(law, '__qualname__', type(law).__name__)}"}
    try:
        source = inspect.getsourcefile(law)
    except TypeError:                      # a builtin or a C extension's callable
        source = None
    if source:
        out.update(source_file=source, source_sha256=file_sha256(source))
    try:
        cells = inspect.getclosurevars(law).nonlocals
    except TypeError:
        cells = {}
    closure = {k: _plain(v) for k, v in sorted(cells.items()) if _plain(v) is not None}
    if closure:
        out["closure"] = closure
    return out


def reference_provenance(text: str, where: str, factory: str, arguments: dict | None, origin: str | None) -> dict:
    """The provenance of a law named by reference (:func:`fmu_switch.controller.load_law`).

    Parameters
    ----------
    text : str
        The reference as written (``"laws.py:impedance(K=6000.0)"``).
    where, factory : str
        The module or file, and the function or factory.
    arguments : dict or None
        The factory's keyword arguments.
    origin : str or None
        The source file the module was loaded from.
    """
    out = {"reference": text, "module": where, "factory": factory,
           "arguments": {k: _plain(v) for k, v in (arguments or {}).items()}}
    if origin:
        out.update(source_file=origin, source_sha256=file_sha256(origin))
    return out


def fmu_provenance(path, guid: str | None) -> dict:
    """The plant FMU: its path, GUID and the SHA-256 of its file.

    Parameters
    ----------
    path : str or Path
    guid : str or None
        ``guid`` (FMI 2) or ``instantiationToken`` (FMI 3).
    """
    return {"path": str(path), "guid": guid, "sha256": file_sha256(path)}


def scenario_provenance(scenario, overrides=None) -> dict:
    """The scenario as given: a shipped name or a file (with its SHA-256), and every override.

    Parameters
    ----------
    scenario : str, Path or Scenario
        As passed to :func:`fmu_switch.simulate`.
    overrides : mapping, optional
        The overrides applied to it (``rate`` and ``t_end`` included).
    """
    from importlib import resources

    from .params import scenario_names
    out: dict = {"overrides": {k: _plain(v) for k, v in (overrides or {}).items()}}
    if isinstance(scenario, (str, Path)):
        s = str(scenario)
        if s in scenario_names():
            text = (resources.files("fmu_switch") / "scenarios" / f"{s}.toml").read_bytes()
            out.update(name=s, file=f"fmu_switch/scenarios/{s}.toml", sha256=hashlib.sha256(text).hexdigest())
        else:
            out.update(name=Path(s).stem, file=s, sha256=file_sha256(s))
    else:
        out.update(name=getattr(scenario, "name", "?"), file=None, sha256=None)
    return out
