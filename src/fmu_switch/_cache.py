"""Small bounded caches of values built from immutable inputs (scenario texts, trajectories).

One rule for every such cache of the package: insert a value, and drop the oldest
entries beyond a size, under a lock, so that threads calling ``simulate`` at once neither
see a half-evicted dict nor raise from an eviction another thread did first. Lookups are
plain ``dict.get`` (atomic in CPython).
"""

from __future__ import annotations

import threading

__all__ = ["remember"]

_LOCK = threading.Lock()


def remember(cache: dict, key, value, size: int):
    """Store ``cache[key] = value`` and keep at most ``size`` entries (the oldest go first).

    Parameters
    ----------
    cache : dict
        The cache (insertion-ordered).
    key : hashable
        Its key.
    value : object
        What was built for it (not to be changed by its users).
    size : int
        Most entries kept.

    Returns
    -------
    object
        ``value``.
    """
    with _LOCK:
        cache[key] = value
        while len(cache) > size:
            del cache[next(iter(cache))]
    return value
