"""Names a package exports but imports on first use (PEP 562), written once for every package."""

from __future__ import annotations

import importlib
from typing import Callable, Mapping

__all__ = ["lazy_exports"]


def lazy_exports(package: str, modules: Mapping[str, tuple[str, ...]],
                 namespace: dict) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for a package whose names load with their module.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    modules : mapping
        Submodule (relative) -> the names it provides.
    namespace : dict
        The package's ``globals()`` (its eagerly imported names and ``__all__``).

    Returns
    -------
    (getattr, dir) : tuple of callables
        To assign to the package's ``__getattr__`` and ``__dir__``.
    """
    where = {name: module for module, names in modules.items() for name in names}

    def __getattr__(name):
        module = where.get(name)
        if module is not None:
            return getattr(importlib.import_module(f".{module}", package), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__():
        # the lazy names too, so that tab completion and dir() show the whole API
        return sorted(set(namespace) | set(namespace.get("__all__", ())) | set(where))

    return __getattr__, __dir__
