"""Result files: a co-simulation DataFrame as CSV plus a JSON sidecar; every
file of the package written atomically.

The CSV is plain numbers with one header line, so both ``pandas.read_csv``
and ``fmpy.util.read_csv`` (the FMI cross-check format) read it; ``mode`` is
written as 0 (free, (3a)) or 1 (contact, (3b)). The DataFrame's ``attrs``
(units, parameters, FMU name and GUID, rate, status) go to ``FILE.json``
beside it; :func:`load_result` puts both back together, ``mode`` again as
the same categorical (free, contact) that :func:`fmu_switch.simulate` returns.

Every file the package writes (results, tables, figures, reports) goes through
:func:`atomic_write`: it is written under a temporary name in the same folder
and renamed when whole, so an interrupted command (Ctrl-C, kill, a full disk)
leaves either the previous file or none, never a truncated one.
"""

from __future__ import annotations

import contextlib
import ctypes
import json
import os
import secrets
from pathlib import Path

import numpy as np
import pandas as pd

from .errors import FmuSwitchError
from .interface import MODES

__all__ = ["save_result", "load_result", "sidecar_path", "atomic_write", "write_csv", "write_text",
           "write_rows", "save_figure"]


@contextlib.contextmanager
def atomic_write(path):
    """Yield a temporary path beside ``path``; rename it to ``path`` when the block ends cleanly.

    Parameters
    ----------
    path : str or Path
        The file to write; its folder is created.

    Yields
    ------
    Path
        Where to write (same folder and suffix, hidden name).

    Notes
    -----
    On an exception (``KeyboardInterrupt`` included) the temporary file is
    removed and ``path`` is left as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # the name is chosen before the file exists, so that an interrupt (SIGINT, SIGTERM as
    # Interrupted) at any point after it finds the file to remove; O_EXCL makes it ours, and the
    # kernel applies the umask to 0o666, as a plain open() would
    while True:
        tmp = path.parent / f".{path.name}.{secrets.token_hex(6)}.part{path.suffix}"
        try:
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
            break
        except FileExistsError:       # pragma: no cover - 48 random bits taken already
            continue
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_csv(df: pd.DataFrame, path, **kwargs) -> Path:
    """Write a DataFrame as CSV atomically.

    Parameters
    ----------
    df : pandas.DataFrame
        The table.
    path : str or Path
        The CSV file.
    **kwargs
        Passed to :meth:`pandas.DataFrame.to_csv` (default ``index=False``).

    Returns
    -------
    Path
    """
    kwargs.setdefault("index", False)
    with atomic_write(path) as tmp:
        df.to_csv(tmp, **kwargs)
    return Path(path)


def write_text(path, text: str) -> Path:
    """Write a text file (UTF-8) atomically.

    Parameters
    ----------
    path : str or Path
        The file.
    text : str
        Its content.

    Returns
    -------
    Path
    """
    with atomic_write(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def save_figure(fig, path, dpi: int = 150) -> Path:
    """Save a matplotlib figure atomically (format from the suffix).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or Path
        ``.png``, ``.pdf`` or ``.svg`` file.
    dpi : int
        Resolution of raster formats.

    Returns
    -------
    Path
    """
    path = Path(path)
    with atomic_write(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format=path.suffix.lstrip(".").lower() or "png")
    return path


#: rows formatted at a time by :func:`write_rows` (26 bytes a value of buffer)
_ROWS_AT_ONCE = 16_384
_FORMATTER: list = []          # [the compiled formatter or None], decided once


def _formatter():
    """The compiled formatter when it writes what Python writes on this machine, else None."""
    if not _FORMATTER:
        fn = None
        with contextlib.suppress(Exception):
            from .fastpath import load_format_rows
            fn = load_format_rows()
        if fn is not None:
            probe = np.array([[0.1, -0.0, 1e-5, -2.5e-310, 1.7976931348623157e308, 123456789012345678.0],
                              [np.nan, -np.nan, np.inf, -np.inf, 1 / 3, -5000.0]])
            want = "".join(",".join("%.17g" % v for v in row) + "\n" for row in probe.tolist()).encode()
            if _format(fn, probe) != want:       # another C library, or a locale's decimal comma
                fn = None
        _FORMATTER.append(fn)
    return _FORMATTER[0]


def _format(fn, table: np.ndarray) -> bytes:
    table = np.ascontiguousarray(table, dtype=float)
    cap = table.size * 26 + 1
    buf = ctypes.create_string_buffer(cap)
    used = fn(table.ctypes.data, table.shape[0], table.shape[1], buf, cap)
    return buf.raw[:used]


def write_rows(file, table: np.ndarray) -> None:
    """Write the rows of a float table as CSV lines, each value ``"%.17g" % value``.

    What ``numpy.savetxt(file, table, fmt="%.17g", delimiter=",")`` writes, byte
    for byte (NaN as ``nan``), 1.6x faster (40,001 x 13 random values: 0.26 s
    against 0.41 s here, load 2): compiled where a C compiler is (the digits
    from C's correctly rounded ``snprintf``, checked against Python's on first
    use), numpy's otherwise. Written here because numpy and pandas format
    row by row in Python; glibc's exact ``%.17g`` is itself the rest.

    Parameters
    ----------
    file : binary file
        Open for writing.
    table : numpy.ndarray
        ``(rows, columns)``.
    """
    fn = _formatter()
    if fn is None:
        np.savetxt(file, table, fmt="%.17g", delimiter=",")
        return
    for lo in range(0, table.shape[0], _ROWS_AT_ONCE):
        file.write(_format(fn, table[lo:lo + _ROWS_AT_ONCE]))


def sidecar_path(path) -> Path:
    """The JSON file that holds a result CSV's attributes.

    Parameters
    ----------
    path : str or Path
        The CSV.
    """
    return Path(path).with_suffix(".json")


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return str(obj)
    return obj


def save_result(df: pd.DataFrame, path) -> Path:
    """Write ``df`` as ``path`` (CSV) and its attrs as ``path`` with suffix .json.

    Parameters
    ----------
    df : pandas.DataFrame
        A co-simulation result.
    path : str or Path
        The CSV file.

    Returns
    -------
    Path
        The CSV path.

    Raises
    ------
    FmuSwitchError
        When the file cannot be written (the DataFrame is untouched).
    """
    path = Path(path)
    out = df.copy()
    if "mode" in out:
        out["mode"] = (out["mode"].astype(str) == "contact").astype(int)
    try:
        # sidecar first: a CSV that exists always has its attributes beside it
        write_text(sidecar_path(path), json.dumps(_jsonable(dict(df.attrs)), indent=1))
        # the same bytes as to_csv(float_format="%.17g") for a table of numbers (NaN as "nan")
        with atomic_write(path) as tmp, open(tmp, "wb") as f:
            f.write((",".join(map(str, out.columns)) + "\n").encode())
            write_rows(f, out.to_numpy(dtype=float))
    except OSError as exc:
        raise FmuSwitchError(f"cannot write result {path}: {exc.strerror}") from None
    return path


def load_result(path) -> pd.DataFrame:
    """Read a result written by :func:`save_result` (attrs restored when the sidecar exists).

    Parameters
    ----------
    path : str or Path
        The CSV file.
    """
    path = Path(path)
    df = pd.read_csv(path)
    if "mode" in df:
        df["mode"] = pd.Categorical.from_codes(df["mode"].to_numpy(dtype=np.int8),
                                               categories=list(MODES))
    side = sidecar_path(path)
    if side.exists():
        df.attrs.update(json.loads(side.read_text()))
    return df
