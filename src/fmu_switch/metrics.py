"""Per-run numbers: contact losses, peak force, tracking errors, force lag.

All are computed from a co-simulation result (:func:`fmu_switch.simulate`)
and the intended contact windows in its ``attrs``. The plant is in contact
when its contact point is inside the wall: ``x > 0`` for the rigid
manipulator (2), ``x_t > 0`` for the tip of a compliant wrist (15).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

__all__ = ["RunMetrics", "run_metrics", "plant_contact", "contact_losses", "force_lag",
           "bounce_label", "force_tracking_error", "free_position_error", "TRANSIENT"]

#: the part of intended contact treated as impact transient [s] (the paper's 20 ms, Sec. V-D)
TRANSIENT = 0.02
#: largest force lag searched [s]
_MAX_LAG = 0.05


def plant_contact(df: pd.DataFrame) -> np.ndarray:
    """Boolean per row: is the plant's contact point inside the wall.

    Parameters
    ----------
    df : pandas.DataFrame or fmu_switch.cosim.RunArrays
        A co-simulation result (``x``, and ``x_t`` for a wrist).
    """
    gap = df["x_t"] if "x_t" in df else df["x"]
    return np.asarray(gap) > 0.0


def contact_losses(time: np.ndarray, contact: np.ndarray, t_from: float, t_to: float) -> np.ndarray:
    """Times of contact -> free transitions in ``[t_from, t_to)``.

    Parameters
    ----------
    time : numpy.ndarray
        Sample times [s].
    contact : numpy.ndarray of bool
        In contact at each sample.
    t_from, t_to : float
        The interval counted [s].
    """
    drop = np.flatnonzero(contact[:-1] & ~contact[1:]) + 1
    t = time[drop]
    return t[(t >= t_from) & (t < t_to)]


def force_lag(time: np.ndarray, F_e: np.ndarray, F_d: np.ndarray, t_from: float, t_to: float,
              max_lag: float = _MAX_LAG) -> float:
    """Delay τ >= 0 that best aligns F_e(t) with F_d(t - τ) over ``[t_from, t_to)`` [s].

    The least-squares shift on the sample grid, from 0 to ``max_lag``. Zero
    for a response that follows F_d without lag.

    Parameters
    ----------
    time : numpy.ndarray
        Sample times [s], equally spaced.
    F_e, F_d : numpy.ndarray
        Contact force and desired force [N].
    t_from, t_to : float
        The interval compared [s].
    max_lag : float
        Largest delay searched [s].
    """
    h = time[1] - time[0]
    sel = np.flatnonzero((time >= t_from) & (time < t_to))
    if sel.size < 3:
        return float("nan")
    a, b = int(sel[0]), int(sel[-1]) + 1          # the window is contiguous
    S = min(int(round(max_lag / h)), a)           # shifts 0..S stay inside the record
    e = F_e[a:b]
    # sum over the window of (e - F_d shifted by s)^2 for every s at once:
    # squares by cumulative sums, the cross term by one FFT correlation
    c = np.concatenate([[0.0], np.cumsum(F_d.astype(float) ** 2)])
    s = np.arange(S + 1)
    d2 = c[b - s] - c[a - s]
    cross = _valid_correlation(F_d[a - S:b], e)[::-1]   # index s
    cost = np.sum(e**2) - 2.0 * cross + d2
    return float(s[int(np.argmin(cost))] * h)


def _valid_correlation(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``r[m] = sum_i x[m + i] y[i]`` for ``m = 0 .. len(x) - len(y)``, by numpy's FFT.

    What ``scipy.signal.correlate(x, y, "valid", method="fft")`` gives;
    numpy's FFT spares a sweep worker the 0.7 s import of scipy.signal.
    """
    W = y.size
    n = 1 << (x.size + W - 2).bit_length()          # a power of two >= the full length
    full = np.fft.irfft(np.fft.rfft(x, n) * np.fft.rfft(y[::-1], n), n)
    return full[W - 1:x.size]


def _rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(a**2))) if a.size else float("nan")


@dataclass(frozen=True)
class RunMetrics:
    """Numbers of one run (SI units)."""

    #: largest contact force [N]
    peak_force: float
    #: first sample in contact [s] (NaN: never)
    first_contact: float
    #: contact losses from the first contact to the end of the intended window
    contact_losses: int
    #: time from the first contact to the last loss of contact in the window [s] (0: none)
    bounce_duration: float
    #: RMS of F_e - F_d over the intended contact window [N]
    force_rms: float
    #: the same after the first TRANSIENT seconds of the window [N]
    force_rms_settled: float
    #: RMS of x - x_d in free motion (outside the window) [m]
    position_rms_free: float
    #: delay of F_e behind F_d after the transient [s]
    force_lag: float
    #: fraction of the intended window spent in contact
    contact_fraction: float

    def to_dict(self) -> dict:
        """The metrics as a dict."""
        return asdict(self)


def force_tracking_error(df: pd.DataFrame, window, after: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """``F_e - F_d`` over the intended contact window ``[a + after, b)``.

    Parameters
    ----------
    df : pandas.DataFrame or fmu_switch.cosim.RunArrays
        A co-simulation result.
    window : (float, float)
        The intended contact window ``(a, b)`` [s].
    after : float
        Part of the window left out at its start (impact transient) [s].

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        The times [s] and the errors [N] there.
    """
    t = np.asarray(df["time"])
    a, b = window
    sel = (t >= a + after) & (t < b)
    return t[sel], (np.asarray(df["F_e"]) - np.asarray(df["F_d"]))[sel]


def free_position_error(df: pd.DataFrame, window) -> tuple[np.ndarray, np.ndarray]:
    """``x - x_d`` in free motion: outside the intended contact window ``[a, b)``.

    Parameters
    ----------
    df : pandas.DataFrame or fmu_switch.cosim.RunArrays
        A co-simulation result.
    window : (float, float)
        The intended contact window ``(a, b)`` [s].

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        The times [s] and the errors [m] there.
    """
    t = np.asarray(df["time"])
    a, b = window
    sel = ~((t >= a) & (t < b))
    return t[sel], (np.asarray(df["x"]) - np.asarray(df["x_d"]))[sel]


def run_metrics(df: pd.DataFrame, windows=None) -> RunMetrics:
    """Compute :class:`RunMetrics` of a result.

    Parameters
    ----------
    df : pandas.DataFrame or fmu_switch.cosim.RunArrays
        A co-simulation result.
    windows : list of (float, float), optional
        Intended contact windows; default ``df.attrs["contact_windows"]``.
        The metrics use the first window.
    """
    windows = windows if windows is not None else df.attrs.get("contact_windows") or []
    if len(df) < 2:       # a run that stopped before its second sample: nothing to measure
        nan = float("nan")
        return RunMetrics(nan, nan, 0, 0.0, nan, nan, nan, nan, nan)
    t = np.asarray(df["time"])
    c = plant_contact(df)
    F_e, F_d = np.asarray(df["F_e"]), np.asarray(df["F_d"])
    first = float(t[np.argmax(c)]) if c.any() else float("nan")
    if windows:
        a, b = windows[0]
    else:
        a = b = float("nan")
    in_w = (t >= a) & (t < b)
    losses = contact_losses(t, c, first, b) if c.any() else np.array([])
    return RunMetrics(
        peak_force=float(F_e.max()) if F_e.size else float("nan"),
        first_contact=first,
        contact_losses=int(losses.size),
        bounce_duration=float(losses[-1] - first) if losses.size else 0.0,
        force_rms=_rms(force_tracking_error(df, (a, b))[1]),
        force_rms_settled=_rms(force_tracking_error(df, (a, b), TRANSIENT)[1]),
        position_rms_free=_rms(free_position_error(df, (a, b))[1]),
        force_lag=force_lag(t, F_e, F_d, a + TRANSIENT, b),
        contact_fraction=float(c[in_w].mean()) if in_w.any() else float("nan"),
    )


def bounce_label(df) -> dict:
    """Persistent bouncing, read from a run.

    With the intended contact window ``[a, b)`` (the first of
    ``df.attrs["contact_windows"]``), the first sample in contact ``t_c``
    and ``T = metrics.TRANSIENT`` (20 ms, the paper's impact transient,
    Sec. V-D), the *settled window* is ``[max(a, t_c) + T, b - T)``: the
    impact transient is left out at the start, and a release interval of the
    same length at the end, where ``F_d`` ramps down to pull-off and the tip
    may leave early or graze the wall. The run shows **persistent bouncing**
    when, in the settled window, the contact point (``x_t``, or ``x`` for a
    rigid manipulator) is not resting on the wall:

    * it re-impacts: a free -> contact sample pair at some ``t`` in the
      settled window (``bounces`` counts them), or
    * it is off the wall at the settled window's first sample: still in the
      air after the transient, or bounced off for good (``off_wall``).

    A single loss of contact not followed by a new impact is not bouncing;
    it shows in ``settled_losses``.

    Parameters
    ----------
    df : pandas.DataFrame or fmu_switch.cosim.RunArrays
        A co-simulation result (:func:`fmu_switch.cosim.run`).

    Returns
    -------
    dict
        ``bouncing`` (bool; None without a contact window, when the first
        contact comes too late to leave a settled window, or for a run that
        stopped before ``b``), ``bounces``, ``off_wall``, ``settled_losses``
        (contact losses in the settled window), ``settled_contact_fraction``.
    """
    windows = df.attrs.get("contact_windows") or []
    t = np.asarray(df["time"])
    none = {"bouncing": None, "bounces": None, "off_wall": None, "settled_losses": None,
            "settled_contact_fraction": None}
    if not windows or t.size < 2:
        return none
    a, b = windows[0]
    c = plant_contact(df)
    if t[-1] < b - 0.5 * (t[1] - t[0]) or not c.any():
        return none
    s, e = max(a, float(t[np.argmax(c)])) + TRANSIENT, b - TRANSIENT
    eps = 1e-6 * (t[1] - t[0])  # a sample at s or e up to rounding counts as at it
    sel = (t >= s - eps) & (t < e - eps)
    if not sel.any():
        return none
    makes = np.flatnonzero(~c[:-1] & c[1:]) + 1
    drops = np.flatnonzero(c[:-1] & ~c[1:]) + 1
    bounces = int(np.count_nonzero(sel[makes]))
    off = not c[int(np.argmax(sel))]
    return {"bouncing": bool(bounces > 0 or off), "bounces": bounces, "off_wall": bool(off),
            "settled_losses": int(np.count_nonzero(sel[drops])),
            "settled_contact_fraction": float(c[sel].mean())}
