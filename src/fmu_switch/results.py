"""Result files: a co-simulation DataFrame as CSV plus a JSON sidecar.

The CSV is plain numbers with one header line, so both ``pandas.read_csv``
and ``fmpy.util.read_csv`` (the FMI cross-check format) read it; ``mode`` is
written as 0 (free, (3a)) or 1 (contact, (3b)). The DataFrame's ``attrs``
(units, parameters, FMU name and GUID, rate, status) go to ``FILE.json``
beside it; :func:`load_result` puts both back together.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from .errors import FmuSwitchError

__all__ = ["save_result", "load_result", "sidecar_path"]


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
        path.parent.mkdir(parents=True, exist_ok=True)
        out.to_csv(path, index=False, float_format="%.17g")
        sidecar_path(path).write_text(json.dumps(_jsonable(dict(df.attrs)), indent=1))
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
        df["mode"] = pd.Categorical(np.where(df["mode"] == 1, "contact", "free"),
                                    categories=["free", "contact"])
    side = sidecar_path(path)
    if side.exists():
        df.attrs.update(json.loads(side.read_text()))
    return df
