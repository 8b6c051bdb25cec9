"""Temporary files that an interrupt cannot leave behind.

An export builds its FMU in temporary folders, some of them made by the
libraries it calls (pythonfmu, the C compiler's driver). A SIGINT or SIGTERM
that lands while such a folder is being removed (inside a
``TemporaryDirectory.__exit__``) leaves it half-deleted in ``/tmp``.
:func:`scratch_folder` points ``tempfile`` at one private folder for the
block, and removes that folder whole at the end, with interrupts held until
it is gone (:func:`interrupts_deferred`): whatever the block or the libraries
did, nothing of theirs stays.
"""

from __future__ import annotations

import contextlib
import shutil
import signal
import tempfile
import threading
from pathlib import Path

__all__ = ["interrupts_deferred", "scratch_folder"]

_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def interrupts_deferred():
    """Hold SIGINT and SIGTERM for the block; one that came is delivered again when it ends.

    Off the main thread (where Python sets no handler) the block runs as is.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    came: list[int] = []
    previous = {s: signal.signal(s, lambda signum, frame: came.append(signum)) for s in _SIGNALS}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        if came:
            signal.raise_signal(came[0])      # raised by the handler the block had before


@contextlib.contextmanager
def scratch_folder(prefix: str = "fmu_switch_scratch_"):
    """Every temporary file of the block (``tempfile``'s, the libraries' too) in one folder, removed whole.

    Parameters
    ----------
    prefix : str
        Name prefix of the folder, made in the system's temporary folder.

    Yields
    ------
    Path
        The folder (also ``tempfile.tempdir`` for the block).
    """
    with interrupts_deferred():
        folder = tempfile.mkdtemp(prefix=prefix)
        before, tempfile.tempdir = tempfile.tempdir, folder
    try:
        yield Path(folder)
    finally:
        with interrupts_deferred():
            tempfile.tempdir = before
            shutil.rmtree(folder, ignore_errors=True)
