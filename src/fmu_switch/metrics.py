"""Per-run numbers: contact losses, peak force, tracking errors, force lag.

All are computed from a co-simulation result (:func:`fmu_switch.simulate`)
and the intended contact windows in its ``attrs``. The plant is in contact
when its contact point is inside the wall: ``x > 0`` for the rigid
manipulator (2), ``x_t > 0`` for the tip of a compliant wrist (15).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
import pandas as pd

__all__ = ["RunMetrics", "OnlineMetrics", "run_metrics", "metric_columns", "label_columns", "plant_contact", "contact_losses",
           "force_lag", "bounce_label", "force_tracking_error", "free_position_error", "TRANSIENT"]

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
    return time[1:][_losses(time, contact[:, None], t_from, t_to)[:, 0]]


def _losses(t: np.ndarray, contact: np.ndarray, t_from, t_to) -> np.ndarray:
    """``(n - 1, N)``: contact -> free from sample k to k + 1, with ``t[k + 1]`` in ``[t_from, t_to)``."""
    td = t[1:, None]
    return contact[:-1] & ~contact[1:] & (td >= t_from) & (td < t_to)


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
    col = (np.asarray(F_e, dtype=float)[:, None], np.asarray(F_d, dtype=float)[:, None])
    return float(_force_lags(np.asarray(time, dtype=float), *col, np.array([t_from]), np.array([t_to]),
                             max_lag)[0])


def _column_sums(a: np.ndarray) -> np.ndarray:
    """Sums down axis 0, in sample order: the same numbers for one column as for a batch of them.

    (numpy's ``sum`` adds one column pairwise but a 2-D block row by row, so
    a run's metrics would depend on the batch it was evaluated in.)
    """
    if a.shape[0] == 0:
        return np.zeros(a.shape[1:])
    return np.cumsum(a, axis=0)[-1]


def _force_lags(t, F_e, F_d, t_from, t_to, max_lag=_MAX_LAG, h=None) -> np.ndarray:
    """:func:`force_lag` of each column of ``F_e``, ``F_d`` (``(n, N)``) with its own interval.

    ``h``: the record's ``t[1] - t[0]`` when ``t`` is a part of it (:class:`OnlineMetrics`).
    """
    N = F_e.shape[1]
    out = np.full(N, np.nan)
    if t.size < 2:
        return out
    h = t[1] - t[0] if h is None else h
    # the samples in [t_from, t_to) of the increasing times: rows first..stop - 1
    first = np.searchsorted(t, np.broadcast_to(t_from, (N,)), side="left")
    stop = np.searchsorted(t, np.broadcast_to(t_to, (N,)), side="left")
    groups: dict = {}
    for r in np.flatnonzero(stop - first >= 3):
        groups.setdefault((int(first[r]), int(stop[r])), []).append(r)
    for (a, b), cols in groups.items():
        S = min(int(round(max_lag / h)), a)              # shifts 0..S stay inside the record
        cols = slice(None) if len(cols) == N else np.array(cols)
        e, d = F_e[a:b, cols], F_d[a - S:b, cols]
        # sum over the window of (e - F_d shifted by s)^2 for every s at once:
        # squares by cumulative sums (from the first row any shift reaches),
        # the cross term by one FFT correlation
        c = np.concatenate([np.zeros((1, e.shape[1])), np.cumsum(d * d, axis=0)])
        s = np.arange(S + 1)
        d2 = c[b - a + S - s] - c[S - s]
        cross = _valid_correlation(d, e)[::-1]   # row s
        cost = _column_sums(e * e) - 2.0 * cross + d2
        out[cols] = s[np.argmin(cost, axis=0)] * h
    return out


def _valid_correlation(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``r[m] = sum_i x[m + i] y[i]`` for ``m = 0 .. len(x) - len(y)``, by numpy's FFT.

    What ``scipy.signal.correlate(x, y, "valid", method="fft")`` gives;
    numpy's FFT spares a sweep worker the 0.7 s import of scipy.signal.
    Along axis 0: columns of ``x`` and ``y`` are correlated pairwise.
    """
    W, L = y.shape[0], x.shape[0]
    # a circular convolution of length n >= L: the wrapped terms land only
    # outside the valid part (a full linear one would need n >= L + W - 1)
    n = 1 << (L - 1).bit_length()
    full = np.fft.irfft(np.fft.rfft(x, n, axis=0) * np.fft.rfft(y[::-1], n, axis=0), n, axis=0)
    return full[W - 1:L]


def _masked_rms(a: np.ndarray, b: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """RMS of each column of ``a - b`` over its rows in ``mask`` (NaN where none).

    The squares are added in sample order. A mask shared by all columns
    (``(n, 1)``: one window for the batch) is summed stretch by stretch of
    its rows, each stretch continuing the sums of the one before (what
    adding zeros between them would give), with ``a - b`` formed only there.
    """
    count = np.count_nonzero(mask, axis=0)
    if mask.shape[1] == 1:
        edges = np.flatnonzero(np.diff(np.concatenate([[False], mask[:, 0], [False]]).astype(np.int8)))
        total = None
        for lo, hi in zip(edges[::2], edges[1::2]):
            e = a[lo:hi] - b[lo:hi]
            sq = e * e
            if total is not None:
                sq[0] = total + sq[0]                 # continue the sums in sample order
            total = np.cumsum(sq, axis=0)[-1]
        if total is None:
            return np.full(a.shape[1], np.nan)
        return np.sqrt(total / count)
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return np.full(count.shape, np.nan)
    lo, hi = rows[0], rows[-1] + 1                    # zeros outside these rows change no partial sum
    e = a[lo:hi] - b[lo:hi]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, np.sqrt(_column_sums(np.where(mask[lo:hi], e * e, 0.0)) / count), np.nan)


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
        return {f.name: getattr(self, f.name) for f in fields(self)}


_NAN = float("nan")
#: the metrics of a run that stopped before its second sample
_NOTHING_MEASURED = RunMetrics(_NAN, _NAN, 0, 0.0, _NAN, _NAN, _NAN, _NAN, _NAN)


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
        A co-simulation result. One that recorded every m-th sample only
        (``output_interval``) carries the metrics of all its samples in
        ``attrs["metrics"]``, computed as it ran; they are returned.
    windows : list of (float, float), optional
        Intended contact windows; default ``df.attrs["contact_windows"]``.
        The metrics use the first window.
    """
    if windows is None and df.attrs.get("metrics") is not None:
        # (from a JSON sidecar, a NaN or an infinity is the string "nan", "inf")
        return RunMetrics(**{k: float(v) if isinstance(v, str) else v for k, v in df.attrs["metrics"].items()})
    windows = windows if windows is not None else df.attrs.get("contact_windows") or []
    if len(df) < 2:       # a run that stopped before its second sample: nothing to measure
        return _NOTHING_MEASURED
    a, b = windows[0] if windows else (float("nan"), float("nan"))
    cols = [np.asarray(df[c], dtype=float)[:, None] for c in ("F_e", "F_d", "x", "x_d")]
    table = metric_columns(np.asarray(df["time"]), plant_contact(df)[:, None], *cols, np.array([a]),
                           np.array([b]))
    return RunMetrics(**{k: v[0].item() for k, v in table.items()})


def metric_columns(t, contact, F_e, F_d, x, x_d, a, b) -> dict:
    """The :class:`RunMetrics` of a batch of runs of the same length, one column each.

    What :func:`run_metrics` computes for one run (it calls this with one
    column), over ``(n, N)`` arrays: each column's numbers are its own
    run's, whatever the batch (sums in sample order).

    Parameters
    ----------
    t : numpy.ndarray
        Sample times ``(n,)`` [s], n >= 2.
    contact : numpy.ndarray of bool
        ``(n, N)``: the plant's contact point in the wall (:func:`plant_contact`).
    F_e, F_d, x, x_d : numpy.ndarray
        ``(n, N)`` columns of the results.
    a, b : numpy.ndarray
        ``(N,)``: each run's first intended contact window [s] (NaN: none).

    Returns
    -------
    dict
        Field of :class:`RunMetrics` -> ``(N,)`` array.
    """
    tc = t[:, None]
    c = contact
    hit = c.any(axis=0)
    first = np.where(hit, t[np.argmax(c, axis=0)], np.nan)
    losses = _losses(t, c, first, b)        # counted from the first contact to the window's end
    n_losses = np.count_nonzero(losses, axis=0)
    last_loss = t[t.size - 1 - np.argmax(losses[::-1], axis=0)]
    wa, wb = _shared(a), _shared(b)         # one window for all runs (one profile): (n, 1) masks
    in_w = (tc >= wa) & (tc < wb)
    n_w = np.count_nonzero(in_w, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        fraction = np.where(n_w > 0, np.count_nonzero(c & in_w, axis=0) / n_w, np.nan)
    return {
        "peak_force": F_e.max(axis=0),
        "first_contact": first,
        "contact_losses": n_losses,
        "bounce_duration": np.where(n_losses > 0, last_loss - first, 0.0),
        "force_rms": _masked_rms(F_e, F_d, in_w),
        "force_rms_settled": _masked_rms(F_e, F_d, (tc >= wa + TRANSIENT) & (tc < wb)),
        "position_rms_free": _masked_rms(x, x_d, ~in_w),
        "force_lag": _force_lags(t, F_e, F_d, a + TRANSIENT, b),
        "contact_fraction": fraction,
    }


def _shared(a: np.ndarray) -> np.ndarray:
    """``a[:1]`` when every entry is the same (or NaN), else ``a``: masks over it then broadcast."""
    if a.size > 1 and (np.all(a == a[0]) or np.all(np.isnan(a))):
        return a[:1]
    return a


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
        A co-simulation result (:func:`fmu_switch.cosim.run`); a decimated
        one's label is ``attrs["bounce"]``, from every sample.

    Returns
    -------
    dict
        ``bouncing`` (bool; None without a contact window, when the first
        contact comes too late to leave a settled window, or for a run that
        stopped before ``b``), ``bounces``, ``off_wall``, ``settled_losses``
        (contact losses in the settled window), ``settled_contact_fraction``.
    """
    if df.attrs.get("bounce") is not None:       # a decimated record: its label from every sample
        return dict(df.attrs["bounce"])
    windows = df.attrs.get("contact_windows") or []
    t = np.asarray(df["time"])
    if not windows or t.size < 2:
        return dict(_NO_LABEL)
    a, b = windows[0]
    return label_columns(t, plant_contact(df)[:, None], np.array([a]), np.array([b]))[0]


def _settled_window(a, first, b, h):
    """``[lo, hi)`` of :func:`bounce_label`'s settled window, for windows ``[a, b)``, first contacts
    ``first`` and sample period ``h`` (arrays or scalars): ``[max(a, first) + T, b - T)``, its ends
    moved in by 1e-6 h, so that a sample at them up to rounding counts as at them."""
    eps = 1e-6 * h
    return np.maximum(a, first) + TRANSIENT - eps, b - TRANSIENT - eps


def _label(bounces, off, losses, fraction) -> dict:
    """One run's :func:`bounce_label` from its settled window's counts."""
    return {"bouncing": bool(bounces > 0 or off), "bounces": int(bounces), "off_wall": bool(off),
            "settled_losses": int(losses), "settled_contact_fraction": float(fraction)}


_NO_LABEL = {"bouncing": None, "bounces": None, "off_wall": None, "settled_losses": None,
             "settled_contact_fraction": None}


def label_columns(t, contact, a, b) -> list[dict]:
    """:func:`bounce_label` of a batch of runs of the same length, one column each.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times ``(n,)`` [s], n >= 2.
    contact : numpy.ndarray of bool
        ``(n, N)``: the plant's contact point in the wall.
    a, b : numpy.ndarray
        ``(N,)``: each run's first intended contact window [s].

    Returns
    -------
    list of dict
        Per run, what :func:`bounce_label` returns.
    """
    c = contact
    tc = t[:, None]
    h = t[1] - t[0]
    valid = (t[-1] >= b - 0.5 * h) & c.any(axis=0)
    lo, hi = _settled_window(a, t[np.argmax(c, axis=0)], b, h)
    sel = (tc >= lo) & (tc < hi)
    n_sel = np.count_nonzero(sel, axis=0)
    valid &= n_sel > 0
    bounces = np.count_nonzero(~c[:-1] & c[1:] & sel[1:], axis=0)
    losses = np.count_nonzero(c[:-1] & ~c[1:] & sel[1:], axis=0)
    off = ~c[np.argmax(sel, axis=0), np.arange(c.shape[1])]
    with np.errstate(invalid="ignore", divide="ignore"):
        fraction = np.count_nonzero(c & sel, axis=0) / n_sel
    return [_label(bounces[r], off[r], losses[r], fraction[r]) if valid[r] else dict(_NO_LABEL)
            for r in range(c.shape[1])]


class OnlineMetrics:
    """:class:`RunMetrics` and :func:`bounce_label` of a run fed in consecutive parts, as it goes.

    For runs that do not keep every sample (``output_interval``,
    :mod:`fmu_switch.recording`): each part's rows are read once and let go.
    The numbers are those of :func:`run_metrics` and :func:`bounce_label` on
    the whole record, bit for bit: the same comparisons per sample, the sums
    of squares continued in sample order, and the force lag computed by
    :func:`force_lag` itself on the rows of its interval, which alone are kept
    (the intended contact window after the transient, plus the largest lag:
    its memory grows with that window, not with the run).

    Parameters
    ----------
    windows : list of (float, float)
        The run's intended contact windows (the first is used, as :func:`run_metrics` does).
    """

    def __init__(self, windows):
        self._a, self._b = windows[0] if windows else (np.nan, np.nan)
        self._has_window = bool(windows)
        self._rows = 0
        self._head = None                    # a first part of a single row, until the next
        self._h = None                       # the record's t[1] - t[0], from its first two rows
        self._t_last = np.nan
        self._c_prev = None                  # contact at the last row fed
        self._peak = None
        self._first = np.nan
        self._losses, self._last_loss = 0, np.nan
        self._n_w = self._c_w = 0
        self._sums = {"force_rms": [None, 0], "force_rms_settled": [None, 0], "position_rms_free": [None, 0]}
        self._lag_rows: list = []            # (t, F_e, F_d) parts inside the lag's interval
        self._bounces = self._settled_losses = self._n_sel = self._c_sel = 0
        self._off = None

    def add(self, part) -> None:
        """Feed the next rows of the run.

        Parameters
        ----------
        part : pandas.DataFrame or fmu_switch.cosim.RunArrays
            Consecutive rows (``time``, ``x`` or ``x_t``, ``F_e``, ``F_d``, ``x_d``).
        """
        cols = {k: np.asarray(part[k], dtype=float) for k in ("time", "F_e", "F_d", "x", "x_d")}
        cols["contact"] = plant_contact(part)
        if self._head is not None:            # a first part of one row: read with this one
            cols = {k: np.concatenate([self._head[k], v]) for k, v in cols.items()}
            self._head = None
        if self._rows == 0 and cols["time"].size < 2:
            self._head = cols                 # h is not known before the second row
            return
        self._add(cols["time"], cols["contact"], cols["F_e"], cols["F_d"], cols["x"], cols["x_d"])

    def _add(self, t, c, F_e, F_d, x, x_d) -> None:
        a, b = self._a, self._b
        if self._h is None:
            self._h = t[1] - t[0]
        peak = F_e.max()
        self._peak = peak if self._peak is None else np.max([self._peak, peak])
        if np.isnan(self._first) and c.any():
            self._first = t[np.argmax(c)]
        # transitions from the row before (the previous part's last) to each row of this part
        before = np.concatenate([[self._c_prev], c[:-1]]) if self._c_prev is not None else None
        c_from, c_to, t_to = (before, c, t) if before is not None else (c[:-1], c[1:], t[1:])
        lost = c_from & ~c_to & (t_to >= self._first) & (t_to < b)
        if lost.any():
            self._losses += int(np.count_nonzero(lost))
            self._last_loss = t_to[np.flatnonzero(lost)[-1]]
        in_w = (t >= a) & (t < b)
        self._n_w += int(np.count_nonzero(in_w))
        self._c_w += int(np.count_nonzero(c & in_w))
        self._sum("force_rms", F_e, F_d, in_w)
        self._sum("force_rms_settled", F_e, F_d, (t >= a + TRANSIENT) & (t < b))
        self._sum("position_rms_free", x, x_d, ~in_w)
        # the lag's interval [a + T, b), with the largest shift's rows before it (a few more
        # for rounding): _force_lags then finds the same first row, shifts and sums
        h = self._h
        keep = (t >= a + TRANSIENT - (round(_MAX_LAG / h) + 3) * h) & (t < b)
        if keep.any():
            self._lag_rows.append((t[keep], F_e[keep], F_d[keep]))
        self._label(t, c, c_from, c_to, t_to)
        self._c_prev = bool(c[-1])
        self._t_last = t[-1]
        self._rows += t.size

    def _sum(self, name, u, w, mask) -> None:
        """Continue the sum of squares of ``u - w`` over the rows in ``mask``, in sample order."""
        if not mask.any():
            return
        e = u[mask] - w[mask]
        sq = e * e
        entry = self._sums[name]
        if entry[0] is not None:
            sq[0] = entry[0] + sq[0]
        entry[0] = np.cumsum(sq)[-1]
        entry[1] += sq.size

    def _label(self, t, c, c_from, c_to, t_to) -> None:
        """The settled window's counts of :func:`label_columns`, once the first contact is known."""
        if np.isnan(self._first):
            return
        lo, hi = _settled_window(self._a, self._first, self._b, self._h)
        sel = (t >= lo) & (t < hi)
        if sel.any():
            if self._off is None:
                self._off = not bool(c[np.argmax(sel)])
            self._n_sel += int(np.count_nonzero(sel))
            self._c_sel += int(np.count_nonzero(c & sel))
        sel_to = (t_to >= lo) & (t_to < hi)
        self._bounces += int(np.count_nonzero(~c_from & c_to & sel_to))
        self._settled_losses += int(np.count_nonzero(c_from & ~c_to & sel_to))

    def metrics(self) -> RunMetrics:
        """The run's :class:`RunMetrics`, as :func:`run_metrics` gives them on the whole record."""
        nan = float("nan")
        if self._rows < 2:
            return _NOTHING_MEASURED
        a, b = self._a, self._b
        rms = {k: (float(np.sqrt(v[0] / v[1])) if v[1] else nan) for k, v in self._sums.items()}
        lag = nan
        if self._lag_rows:
            t, F_e, F_d = (np.concatenate(parts) for parts in zip(*self._lag_rows))
            lag = float(_force_lags(t, F_e[:, None], F_d[:, None], np.array([a + TRANSIENT]), np.array([b]),
                                    h=self._h)[0])
        return RunMetrics(
            peak_force=float(self._peak), first_contact=float(self._first), contact_losses=self._losses,
            bounce_duration=float(self._last_loss - self._first) if self._losses else 0.0,
            force_rms=rms["force_rms"], force_rms_settled=rms["force_rms_settled"],
            position_rms_free=rms["position_rms_free"], force_lag=lag,
            contact_fraction=self._c_w / self._n_w if self._n_w else nan)

    def label(self) -> dict:
        """The run's :func:`bounce_label`, as on the whole record."""
        if not self._has_window or self._rows < 2:
            return dict(_NO_LABEL)
        valid = self._t_last >= self._b - 0.5 * self._h and not np.isnan(self._first) and self._n_sel > 0
        if not valid:
            return dict(_NO_LABEL)
        return _label(self._bounces, self._off, self._settled_losses, self._c_sel / self._n_sel)
