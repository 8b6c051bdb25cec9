"""Desired motion-force trajectory: from a user's profile to x_d, dx_d, ddx_d, F_d.

A profile is a list of segments in time order, starting in free motion:

* a *free* segment gives positions ``x`` at knot times ``t`` (optionally
  velocities ``v`` and accelerations ``a``, default 0). Through its knots x_d
  is the piecewise quintic Hermite polynomial matching position, velocity and
  acceleration (closed form per knot interval). A free segment followed by
  contact ends at the wall, ``x = 0``, with velocity ``v >= 0``: the desired
  impact velocity.
* a *contact* segment gives the desired force ``F`` at knot times ``t``
  (optionally its rate ``dF``, default 0), all after the impact time. F_d is
  the piecewise cubic Hermite through them, starting at the impact with
  ``F_d = be_hat v`` and ``dF_d = ke_hat v + be_hat a`` (the values (4) and
  its derivative take there, so x_d stays C2 through the impact). The virtual
  position is the exact solution of (4),
  ``be_hat dx_d + ke_hat x_d = F_d``, with ``x_d = 0`` at the impact. For a
  polynomial F_d that solution is closed-form: a polynomial particular
  solution plus a decaying exponential with time constant
  ``be_hat/ke_hat`` per knot interval, chosen so that x_d is continuous.
* a free segment after contact starts from the state (x_d, dx_d, ddx_d) the
  contact segment ends in, and runs through its own knots.

x_d is therefore C2 with bounded ddx_d everywhere (Assumption 1), and (4)
holds exactly on every contact segment, whose span is the intended contact
window. F_d is (4) evaluated on x_d at every time, also outside the windows
(where it is negative, a pull-off force): the error dynamics (7)-(8d) take
F_d from x_d by (5) whenever the loop is in contact, so the controller (3b)
does too, and F_d is C1 across every make and break. Because (4) is stiff (``be_hat/ke_hat`` = 10 µs for the paper's wall),
the first force knot must be reached quickly after impact, or F_d overshoots:
a validation error names the segment when F_d <= 0 inside contact, when x_d
leaves its side of the wall, or when times do not increase.

In a scenario file::

    [[profile.segments]]
    mode = "free"
    t = [0.0, 0.1]
    x = [-0.01, 0.0]
    v = [0.0, 0.02]

    [[profile.segments]]
    mode = "contact"
    t = [0.10008, 0.17, 0.21, 0.25]
    F = [1.0, 7.0, 7.0, 0.5]

    [[profile.segments]]
    mode = "free"
    t = [0.27, 0.34]
    x = [-0.002, -0.01]
"""

from __future__ import annotations

import copy
import functools
import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from ._cache import remember
from .errors import ParameterError, ScenarioError
from .params import Scenario, is_finite_number, wall_estimates

__all__ = ["Trajectory", "build_trajectory", "build_family", "trajectory_for", "trajectories_for",
           "sample_trajectories"]

_SEGMENT_KEYS = {"free": {"mode", "t", "x", "v", "a"}, "contact": {"mode", "t", "F", "dF"}}
#: samples per knot interval when checking signs of x_d and F_d
_CHECK_SAMPLES = 200


def _hermite(t: Sequence[float], ys: Sequence[Sequence]) -> np.ndarray:
    """Power coefficients of the piecewise Hermite polynomial through knots ``t``.

    ``ys[j]`` holds the value and its first ``r - 1`` derivatives at knot
    ``j`` (``r = 2``: cubic, ``r = 3``: quintic), each a float or an array
    over a batch of runs. Returns ``(2 r, m, *batch)``, highest power first,
    in the local time ``s = t - t_j`` of each interval ``j``. The closed
    forms below are the conditions at ``s = d`` solved once by hand, which
    keeps the construction elementwise: a batch of wall estimates is built at
    once with each run's own numbers (what ``scipy.interpolate.BPoly`` does
    one run at a time, in the Bernstein basis).
    """
    r = len(ys[0])
    intervals = []
    for j in range(len(t) - 1):
        d = t[j + 1] - t[j]
        y0, y1 = ys[j], ys[j + 1]
        # what the Taylor part from knot j leaves to the higher powers at s = d
        D = y1[0] - y0[0] - y0[1] * d - (y0[2] * d * d / 2.0 if r == 3 else 0.0)
        Dv = y1[1] - y0[1] - (y0[2] * d if r == 3 else 0.0)
        if r == 2:
            c = [(Dv * d - 2.0 * D) / d**3, (3.0 * D - Dv * d) / d**2, y0[1], y0[0]]
        else:
            Da = y1[2] - y0[2]
            c = [(6.0 * D - 3.0 * Dv * d + Da * d * d / 2.0) / d**5,
                 (-15.0 * D + 7.0 * Dv * d - Da * d * d) / d**4,
                 (10.0 * D - 4.0 * Dv * d + Da * d * d / 2.0) / d**3, y0[2] / 2.0, y0[1], y0[0]]
        intervals.append(np.broadcast_arrays(*map(np.asarray, c)))
    shape = np.broadcast_shapes(*(a.shape for c in intervals for a in c))
    out = np.empty((2 * r, len(intervals), *shape))
    for j, c in enumerate(intervals):
        for i, a in enumerate(c):
            out[i, j] = a
    return out


def _derivatives(c: np.ndarray, n: int) -> list[np.ndarray]:
    """Power coefficients ``c`` (highest first, axis 0) and those of its first ``n`` derivatives."""
    out = [c]
    for _ in range(n):
        prev = out[-1]
        deg = prev.shape[0] - 1
        if deg == 0:
            out.append(np.zeros_like(prev))
            continue
        scale = np.arange(deg, 0, -1, dtype=float).reshape((deg,) + (1,) * (prev.ndim - 1))
        out.append(prev[:-1] * scale)
    return out


def _horner(c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """A polynomial at local times ``s``: Horner over the power coefficients ``c`` (highest first).

    ``c`` is ``(k + 1,)`` for one run or ``(k + 1, N)`` for N runs (``s``
    then a column). Written here because scipy's PPoly evaluates one
    coefficient set at a time; the same elementwise operations serve one run
    and a batch, so a batch's references are each run's own, bit for bit.
    """
    y = c[0]
    for i in range(1, c.shape[0]):
        y = y * s + c[i]
    return y


def _intervals(breaks: np.ndarray, t: np.ndarray):
    """``(j, rows)`` for each interval ``j`` of ``breaks`` holding samples (the last holds the end point).

    For sorted times (every sample grid) the rows of an interval are one
    slice, and its coefficients broadcast instead of being gathered per sample.
    """
    m = len(breaks) - 1
    j = np.clip(np.searchsorted(breaks, t, side="right") - 1, 0, m - 1)
    if t.size < 2 or bool((t[1:] >= t[:-1]).all()):
        edges = np.searchsorted(j, np.arange(m + 1))
        return [(k, slice(int(edges[k]), int(edges[k + 1]))) for k in range(m) if edges[k + 1] > edges[k]]
    return [(int(k), np.flatnonzero(j == k)) for k in np.unique(j)]


def _piecewise(breaks, t, batch, evaluate, out=None):
    """Outputs of ``evaluate(j, s)`` on each interval, assembled over ``t`` (``batch``: N runs or None).

    Into the arrays ``out`` when given (a sampled batch's own rows), else new ones.
    """
    shape = t.shape if batch is None else (t.size, batch)
    for j, rows in _intervals(breaks, t):
        s = t[rows] - breaks[j]
        values = evaluate(j, s if batch is None else s[:, None])
        if out is None:
            out = [np.empty(shape) for _ in values]
        for o, v in zip(out, values):
            o[rows] = v
    return out


def _pad(c: np.ndarray, rows: int) -> np.ndarray:
    """Power coefficients padded with leading zero rows (higher powers) to ``rows``."""
    return np.concatenate([np.zeros((rows - c.shape[0], *c.shape[1:])), c]) if c.shape[0] < rows else c


@dataclass(frozen=True, eq=False)
class _FreePiece:
    """x_d as a piecewise quintic over [t_a, t_b]: power coefficients of x_d, dx_d, ddx_d per interval."""

    t_a: float
    t_b: float
    breaks: np.ndarray            # knot times
    coefficients: tuple           # x_d, dx_d, ddx_d: (6, m), (5, m), (4, m), highest power first

    @property
    def polynomial(self) -> np.ndarray:
        """Power coefficients of x_d, ``(6, m)``."""
        return self.coefficients[0]


def _batch(c: np.ndarray):
    """N runs stacked on the last axis, or None for one run's ``(k + 1, m)`` coefficients."""
    return c.shape[2] if c.ndim == 3 else None


def _evaluate_free(breaks, coefficients, t, ke, be, out=None):
    def on(j, s):
        return [_horner(c[:, j], s) for c in coefficients]
    x, dx, ddx = _piecewise(breaks, t, _batch(coefficients[0]), on, None if out is None else out[:3])
    if out is None:
        return x, dx, ddx, ke * x + be * dx          # (4) on the virtual trajectory
    np.add(ke * x, be * dx, out=out[3])              # (4)
    return out


def _evaluate_contact(breaks, coefficients, amplitude, tau, t, out=None):
    def on(j, s):
        # x_d = x_p + c_j exp(-(t - t_j)/tau): the exact solution of (4) on interval j
        xp, dxp, ddxp, F = (_horner(c[:, j], s) for c in coefficients)
        h = amplitude[j] * np.exp(-s / tau)
        return xp + h, dxp - h / tau, ddxp + h / tau**2, F
    return _piecewise(breaks, t, _batch(coefficients[0]), on, out)


@dataclass(frozen=True, eq=False)
class _ContactPiece:
    """x_d solving (4) exactly for a cubic-Hermite F_d over [t_a, t_b].

    On knot interval j, ``x_d = x_p + c_j exp(-(t - t_j)/tau)`` with the
    polynomial particular solution ``x_p`` of (4) and ``tau = be/ke``.
    """

    t_a: float
    t_b: float
    breaks: np.ndarray            # knot times of F_d: the impact, then the segment's knots
    coefficients: tuple           # x_p, dx_p, ddx_p, F_d: power coefficients per interval
    c: np.ndarray                 # homogeneous amplitude per knot interval
    ke: float
    be: float

    @property
    def knots(self) -> np.ndarray:
        """Knot times of F_d [s]."""
        return self.breaks

    @property
    def polynomial(self) -> np.ndarray:
        """Power coefficients of F_d, ``(4, m)``."""
        return self.coefficients[3]


@dataclass(frozen=True)
class Trajectory:
    """A C2 desired trajectory satisfying Assumption 1, with (4) in contact.

    Call it with times to get ``(x_d, dx_d, ddx_d, F_d)``.

    Attributes
    ----------
    ke_hat, be_hat : float
        Wall estimates used in (4) [N/m], [N s/m].
    contact_windows : tuple of (float, float)
        Intended contact intervals ``(t_make, t_break)`` [s]: the contact segments.
    """

    pieces: tuple
    ke_hat: float
    be_hat: float
    contact_windows: tuple[tuple[float, float], ...]

    @property
    def t_start(self) -> float:
        """Time of the first knot [s]."""
        return self.pieces[0].t_a

    @property
    def t_stop(self) -> float:
        """Time of the last knot [s]; x_d is held constant after it."""
        return self.pieces[-1].t_b

    def __call__(self, t):
        """Evaluate ``(x_d, dx_d, ddx_d, F_d)`` at times ``t`` (scalar or array).

        Outside the knots the trajectory holds its end values (the last knot
        has zero velocity and acceleration).
        """
        return sample_trajectories([self], t, stacked=False)[0]

    def _layout(self) -> tuple:
        """Piece kinds and breakpoints: trajectories with equal layouts are sampled as one batch."""
        return tuple((type(p).__name__, p.breaks.tobytes(), tuple(c.shape for c in p.coefficients))
                     for p in self.pieces)

    def in_contact_window(self, t) -> np.ndarray:
        """Boolean array: is ``t`` inside an intended contact window ``[t_make, t_break)``."""
        t = np.asarray(t, dtype=float)
        out = np.zeros(t.shape, dtype=bool)
        for a, b in self.contact_windows:
            out |= (t >= a) & (t < b)
        return out


def sample_trajectories(trajectories: Sequence[Trajectory], t, stacked: bool = True):
    """Sample several trajectories at the same times: ``(x_d, dx_d, ddx_d, F_d)``.

    Trajectories of one profile with other wall estimates (a sweep's family)
    have the same pieces and breakpoints; their polynomial coefficients are
    stacked and evaluated at once, with the same elementwise operations as a
    single trajectory, so every column equals that trajectory's own call bit
    for bit. Others are sampled one by one.

    Parameters
    ----------
    trajectories : sequence of Trajectory
        The trajectories.
    t : array_like
        Sample times [s], shared.
    stacked : bool
        Return four ``(len(t), N)`` arrays; ``False``, a list of N tuples.

    Returns
    -------
    tuple of numpy.ndarray, or list of tuples
    """
    t = np.asarray(t, dtype=float)
    N = len(trajectories)
    flat = t.ravel()
    groups: dict = {}
    for i, tr in enumerate(trajectories):
        groups.setdefault(tr._layout(), []).append(i)
    if len(groups) == 1:                   # one layout (a sweep's family): its arrays as they are
        out = _sample_group(list(trajectories), flat)
    else:
        out = [np.empty((flat.size, N)) for _ in range(4)]
        for members in groups.values():
            values = _sample_group([trajectories[i] for i in members], flat)
            for o, v in zip(out, values):
                o[:, members] = v
    out = [o.reshape(t.shape + (N,)) for o in out]
    if stacked:
        return tuple(out)
    return [tuple(o[..., i] for o in out) for i in range(N)]


def _sample_group(trajs, t):
    """``(x_d, dx_d, ddx_d, F_d)``, each ``(len(t), N)``, of trajectories of one layout.

    A piece all of them share (the free motion before the first contact, see
    :func:`_free_piece`) is evaluated once and only (4) is per run; the
    samples after the last knot hold its values, evaluated once per run.
    The operations on each element are those of a single trajectory's.
    """
    first = trajs[0]
    N = len(trajs)
    t = np.clip(t, first.t_start, first.t_stop)
    out = [np.empty((t.size, N)) for _ in range(4)]
    starts = np.array([p.t_a for p in first.pieces])
    which = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(first.pieces) - 1)
    hold = t >= first.t_stop
    which[hold] = -1
    ke = np.array([tr.ke_hat for tr in trajs])
    be = np.array([tr.be_hat for tr in trajs])
    for k, piece in enumerate(first.pieces):
        rows = _rows(which == k)
        if rows is not None:
            _sample_piece([tr.pieces[k] for tr in trajs], t[rows], ke, be, out, rows)
    if hold.any():
        rows = _rows(hold)
        end = np.full(1, first.t_stop)
        held = [np.empty((1, N)) for _ in range(4)]
        _sample_piece([tr.pieces[-1] for tr in trajs], end, ke, be, held, slice(None))
        for o, v in zip(out, held):
            o[rows] = v
    return out


def _rows(mask: np.ndarray):
    """The rows of ``mask``: a slice when they are one run of rows (sorted times), an index array else, None if none."""
    rows = np.flatnonzero(mask)
    if rows.size == 0:
        return None
    if rows[-1] - rows[0] + 1 == rows.size:
        return slice(int(rows[0]), int(rows[-1]) + 1)
    return rows


def _sample_piece(pieces, t, ke, be, out, rows):
    """Piece k of each trajectory at times ``t`` into ``out[:][rows]`` (``(len(t), N)`` each)."""
    piece = pieces[0]
    # a slice of rows: written in place (views of out); index arrays: copied in
    dest = [o[rows] for o in out] if isinstance(rows, slice) else None
    if all(p is piece for p in pieces) and isinstance(piece, _FreePiece):
        x, dx, ddx = _evaluate_free(piece.breaks, piece.coefficients, t, 0.0, 0.0)[:3]
        x, dx, ddx = x[:, None], dx[:, None], ddx[:, None]
        if dest is not None:
            for o, v in zip(dest, (x, dx, ddx)):
                o[...] = v
            np.add(ke * x, be * dx, out=dest[3])            # (4) on the virtual trajectory
            return
        values = (x, dx, ddx, ke * x + be * dx)               # (4) on the virtual trajectory
    else:
        coefficients = [np.stack([p.coefficients[i] for p in pieces], axis=-1)
                        for i in range(len(piece.coefficients))]
        if isinstance(piece, _ContactPiece):
            amplitude = np.stack([p.c for p in pieces], axis=-1)
            tau = np.array([p.be / p.ke for p in pieces])
            values = _evaluate_contact(piece.breaks, coefficients, amplitude, tau, t, dest)
        else:
            values = _evaluate_free(piece.breaks, coefficients, t, ke, be, dest)
        if dest is not None:
            return
    for o, v in zip(out, values):
        o[rows] = v


def _floats(seg_no: int, mode: str, key: str, values: Any, n: int | None) -> list[float]:
    where = f"profile segment {seg_no} ({mode})"
    if not isinstance(values, (list, tuple)) or not values:
        raise ScenarioError(f"{where}: `{key}` must be a non-empty list of numbers, found {values!r}")
    out = []
    for v in values:
        if not is_finite_number(v):
            raise ScenarioError(f"{where}: `{key}` must hold finite numbers, found {v!r}")
        out.append(float(v))
    if n is not None and len(out) != n:
        raise ScenarioError(f"{where}: `{key}` has {len(out)} values but `t` has {n}")
    return out


def _read_segments(profile: Mapping[str, Any]) -> list[tuple[str, dict]]:
    segments = profile.get("segments") if isinstance(profile, Mapping) else None
    if not isinstance(segments, Sequence) or isinstance(segments, str) or not segments:
        raise ScenarioError("profile: `segments` must be a non-empty list of tables")
    unknown = set(profile) - {"segments", "description"}
    if unknown:
        raise ScenarioError(f"profile: unknown key(s) {sorted(unknown)}; allowed: segments, description")
    out = []
    t_last = -math.inf
    for i, seg in enumerate(segments, start=1):
        if not isinstance(seg, Mapping) or seg.get("mode") not in _SEGMENT_KEYS:
            raise ScenarioError(f"profile segment {i}: `mode` must be \"free\" or \"contact\"")
        mode = seg["mode"]
        bad = set(seg) - _SEGMENT_KEYS[mode]
        if bad:
            raise ScenarioError(f"profile segment {i} ({mode}): unknown key(s) {sorted(bad)}; "
                                f"allowed: {', '.join(sorted(_SEGMENT_KEYS[mode]))}")
        t = _floats(i, mode, "t", seg.get("t"), None)
        n = len(t)
        data = {"t": t}
        if mode == "free":
            data["x"] = _floats(i, mode, "x", seg.get("x"), n)
            data["v"] = _floats(i, mode, "v", seg.get("v", [0.0] * n), n)
            data["a"] = _floats(i, mode, "a", seg.get("a", [0.0] * n), n)
        else:
            data["F"] = _floats(i, mode, "F", seg.get("F"), n)
            data["dF"] = _floats(i, mode, "dF", seg.get("dF", [0.0] * n), n)
            for k, (tk, Fk) in enumerate(zip(t, data["F"])):
                if Fk < 0.0 or (Fk == 0.0 and k < n - 1):
                    raise ScenarioError(
                        f"profile segment {i} (contact): desired force F = {Fk} N at t = {tk} s "
                        "must be > 0 (eq. (4) holds for F_d > 0; only the last knot may be 0)")
        for tk in t:
            if not tk > t_last:
                raise ScenarioError(f"profile segment {i} ({mode}): knot time {tk} s is not after "
                                    f"the previous knot at {t_last} s; times must increase strictly")
            t_last = tk
        if out and out[-1][0] == mode:
            raise ScenarioError(f"profile segment {i} ({mode}): follows another {mode} segment; "
                                "merge them into one")
        out.append((mode, data))
    if out[0][0] != "free":
        raise ScenarioError("profile segment 1: a profile starts in free motion (mode = \"free\")")
    if out[-1][0] == "free" and (out[-1][1]["v"][-1] != 0.0 or out[-1][1]["a"][-1] != 0.0):
        raise ScenarioError("profile: the last knot must have zero velocity and acceleration "
                            "(the trajectory is held after it)")
    return out


_SEGMENTS: dict = {}


def _segments_of(profile) -> tuple:
    """The checked segments of a profile, read once per distinct profile (a sweep's runs share one).

    Keyed by the profile's ``repr`` (profiles are tables of numbers and
    strings); an invalid profile raises each time, as it is never stored.
    """
    key = repr(profile)
    found = _SEGMENTS.get(key)
    if found is None:
        found = tuple(_read_segments(profile))
        if len(_SEGMENTS) >= 64:
            _SEGMENTS.clear()
        _SEGMENTS[key] = found
    return found


def build_trajectory(profile: Mapping[str, Any], ke_hat: float, be_hat: float) -> Trajectory:
    """Build the C2 trajectory of a profile.

    Parameters
    ----------
    profile : mapping
        ``{"segments": [...]}`` as described in the module docstring.
    ke_hat, be_hat : float
        Wall estimates of (4) [N/m], [N s/m], both > 0.

    Returns
    -------
    Trajectory

    Raises
    ------
    ScenarioError
        Naming the segment and the reason: unknown keys, non-increasing
        times, a non-positive force, contact not entered at the wall, F_d <= 0
        inside contact, or x_d on the wrong side of the wall.
    """
    found = build_family(profile, [ke_hat], [be_hat])[0]
    if isinstance(found, ScenarioError):
        raise found
    return found


def build_family(profile: Mapping[str, Any], ke_hats: Sequence[float],
                 be_hats: Sequence[float]) -> list[Trajectory | ScenarioError]:
    """The trajectories of one profile for several wall estimates, built at once.

    A sweep's family (wrists, walls) shares the profile and differs in the
    estimates of (4); the contact pieces, and the free motion after them, are
    built for all estimates with the same elementwise operations, so each
    trajectory is the one :func:`build_trajectory` gives for its estimates,
    bit for bit (it is this function with one estimate). The free motion
    before the first contact does not depend on the wall and is shared.

    Parameters
    ----------
    profile : mapping
        ``{"segments": [...]}`` as described in the module docstring.
    ke_hats, be_hats : sequence of float
        Wall estimates of (4) [N/m], [N s/m], one pair per trajectory.

    Returns
    -------
    list of Trajectory or ScenarioError
        Per pair its trajectory, or the error :func:`build_trajectory` raises
        for it (a force that dips below zero or a side of the wall crossed
        for some estimates only).

    Raises
    ------
    ParameterError
        When ``ke_hats`` and ``be_hats`` are not sequences of the same length.
    ScenarioError
        For a profile that cannot be read (unknown keys, times, values);
        an error of its shape found while building (contact not entered at
        the wall, a free segment of one knot) is each estimate's, returned
        as the one build would raise it.
    """
    segments = _segments_of(profile)
    ke = np.array(ke_hats, dtype=float)
    be = np.array(be_hats, dtype=float)
    if ke.ndim != 1 or ke.shape != be.shape:
        raise ParameterError("be_hats", f"{be.size} values", f"one estimate pair per trajectory: as many as ke_hats "
                                                               f"({ke.size}), both sequences of numbers")
    N = ke.size
    errors: list = [None] * N
    pieces: list = []          # a piece shared by all, or one per estimate
    per_run: list = []         # (kind, family arrays) of the pieces built per estimate, for the side checks
    windows = []
    state = None               # (t, x, v, a) where the previous segment ended (x, v, a: floats or (N,))
    try:
        with np.errstate(all="ignore"):      # a failed estimate's numbers are not used
            for i, (mode, d) in enumerate(segments, start=1):
                if mode == "free":
                    t = list(d["t"])
                    ys = [(x, v, a) for x, v, a in zip(d["x"], d["v"], d["a"])]
                    if state is not None:          # leave the wall from where contact ended
                        t = [state[0]] + t
                        ys = [state[1:]] + ys
                    if len(t) < 2:
                        raise ScenarioError(f"profile segment {i} (free): needs at least two knots")
                    if np.ndim(ys[0][0]) == 0:     # from the knots alone: shared by every estimate
                        pieces.append(_free_piece(tuple(map(float, t)), tuple(tuple(map(float, y)) for y in ys)))
                    else:
                        breaks = np.array(t, dtype=float)
                        coefficients = _derivatives(_hermite(breaks, ys), 2)
                        per_run.append(("free", breaks, coefficients))
                        pieces.append([_FreePiece(t[0], t[-1], breaks, tuple(c[..., r] for c in coefficients))
                                       for r in range(N)])
                    state = (float(t[-1]), *map(float, ys[-1]))   # exact knot values
                else:
                    t_m, x_m, v_m, a_m = state
                    if x_m != 0.0 or v_m < 0.0:
                        raise ScenarioError(
                            f"profile segment {i} (contact): the free motion before it must end at the "
                            f"wall, x = 0 with v >= 0; it ends at t = {t_m} s with x = {x_m} m, v = {v_m} m/s")
                    breaks = np.array([t_m, *d["t"]], dtype=float)
                    # (4) and its derivative at the impact, so x_d stays C2 there
                    ys = [(be * v_m, ke * v_m + be * a_m)] + list(zip(d["F"], d["dF"]))
                    F = _hermite(breaks, ys)                                   # (4, m, N)
                    xp, amplitude = _contact_solution(breaks, F, ke, be)
                    _check_force(i, breaks, F, errors)
                    per_run.append(("contact", breaks, (xp[0], amplitude, be / ke)))
                    pieces.append([_ContactPiece(float(breaks[0]), float(breaks[-1]), breaks,
                                                 (*(c[..., r] for c in xp), F[..., r]), amplitude[:, r],
                                                 float(ke[r]), float(be[r])) for r in range(N)])
                    windows.append((float(breaks[0]), float(breaks[-1])))
                    state = (float(breaks[-1]), *_contact_end(breaks, (*xp, F), amplitude, be / ke))
            for piece in pieces:
                if not isinstance(piece, list):
                    _check_shared_sides(piece)
            for kind, breaks, arrays in per_run:
                _check_sides(kind, breaks, arrays, errors)
    except ScenarioError as exc:       # of the profile itself: each estimate's first error, as one build raises
        return [e if e is not None else copy.copy(exc) for e in errors]
    out: list = []
    for r in range(N):
        if errors[r] is not None:
            out.append(errors[r])
            continue
        own = tuple(p[r] if isinstance(p, list) else p for p in pieces)
        out.append(Trajectory(own, float(ke[r]), float(be[r]), tuple(windows)))
    return out


def _contact_solution(breaks, F, ke, be):
    """x_p, dx_p, ddx_p of (4) for the cubic F_d, and the homogeneous amplitudes that start x_d at 0.

    ``ke x_p + be x_p' = F`` for a cubic F: ``x_p = sum_n (-tau)^n F^(n) / ke``
    (4); the amplitude of each interval makes x_d continuous from ``x_d = 0``
    at the impact: ``c_j = x_start - x_p(t_j)``, ``x_start`` the previous
    interval's end (from the left: F's derivatives jump at knots).
    """
    tau = be / ke
    dF = _derivatives(F, 5)
    rows = dF[0].shape[0]
    xp = [sum((-tau) ** n * _pad(dF[n + m], rows) for n in range(4)) / ke for m in range(3)]
    m = len(breaks) - 1
    amplitude = np.empty((m, ke.size))
    x_start = np.zeros(ke.size)
    for j in range(m):
        s_end = np.nextafter(breaks[j + 1], -np.inf) - breaks[j]
        amplitude[j] = x_start - _horner(xp[0][:, j], 0.0)
        x_start = _horner(xp[0][:, j], s_end) + amplitude[j] * np.exp(-(breaks[j + 1] - breaks[j]) / tau)
    return xp, amplitude


def _contact_end(breaks, coefficients, amplitude, tau):
    """(x, v, a) of x_d at the end of a contact piece, from the left: where the next free motion starts."""
    end = np.array([np.nextafter(breaks[-1], -np.inf)])
    x, dx, ddx, _ = _evaluate_contact(breaks, coefficients, amplitude, tau, end)
    return x[0], dx[0], ddx[0]


def _check_force(seg_no: int, breaks: np.ndarray, F: np.ndarray, errors: list) -> None:
    """F_d > 0 between the knots of a contact segment, for each estimate without an error yet."""
    for j, (a, b) in enumerate(zip(breaks[:-1], breaks[1:])):
        s = np.linspace(a, b, _CHECK_SAMPLES)[1:-1]
        values = _horner(F[:, j], (s - a)[:, None])                  # (samples, N)
        for r in np.flatnonzero((values <= 0.0).any(axis=0)):
            if errors[r] is None:
                k = int(np.argmax(values[:, r] <= 0.0))
                errors[r] = ScenarioError(
                    f"profile segment {seg_no} (contact): F_d = {values[k, r]:.3g} N <= 0 at t = {s[k]:.6g} s "
                    f"between knots at {a:.6g} and {b:.6g} s; add a knot or smooth the force profile")


@functools.lru_cache(maxsize=64)
def _free_piece(t: tuple, ys: tuple) -> _FreePiece:
    """The quintic through knots ``t`` with ``(x, v, a)`` values ``ys``.

    Immutable and shared: a sweep's runs of one profile start with the same
    free motion whatever their wall, and build, check and sample it once.
    """
    breaks = np.array(t)
    return _FreePiece(t[0], t[-1], breaks, tuple(_derivatives(_hermite(breaks, ys), 2)))


def _off_side(x: np.ndarray, contact: bool) -> np.ndarray:
    """Samples (axis 0) on the wrong side: x_d <= 0 in contact; in free motion x_d > 0 once it has left the wall."""
    if contact:
        return x <= 0.0
    # after a contact the trajectory may start inside the wall; it must cross out once
    return np.maximum.accumulate(x <= 0.0, axis=0) & (x > 0.0)


def _side_error(x: np.ndarray, s: np.ndarray, contact: bool, t_a: float, t_b: float) -> ScenarioError | None:
    """The error of one trajectory's samples ``x`` at times ``s`` on the wrong side (:func:`_off_side`), or None."""
    bad = _off_side(x, contact)
    why = "inside contact the virtual trajectory leaves the wall" if contact else "free motion pushes into the wall"
    if not bad.any():
        return None
    k = int(np.argmax(bad))
    return ScenarioError(f"profile: x_d = {x[k]:.3g} m at t = {s[k]:.6g} s: {why} "
                         f"(piece {t_a:.6g}..{t_b:.6g} s); move the knots")


def _check_shared_sides(piece: _FreePiece) -> None:
    """The side check of a shared piece, once (it raises: every estimate has the piece)."""
    if getattr(piece, "_sides_ok", False):
        return
    errors = [None]
    _check_sides("free", piece.breaks, (piece.coefficients[0][..., None],), errors)     # a batch of one
    if errors[0] is not None:
        raise errors[0]
    object.__setattr__(piece, "_sides_ok", True)


def _check_sides(kind: str, breaks: np.ndarray, arrays, errors: list) -> None:
    """The side check of a piece, for all its estimates at once (coefficients with the estimates last)."""
    t_a, t_b = float(breaks[0]), float(breaks[-1])
    s = np.linspace(t_a, t_b, _CHECK_SAMPLES * 8)[1:-1]
    if kind == "contact":
        c, amplitude, tau = arrays
        x = _piecewise(breaks, s, amplitude.shape[1],
                       lambda j, u: [_horner(c[:, j], u) + amplitude[j] * np.exp(-u / tau)])[0]
    else:
        c = arrays[0]
        x = _piecewise(breaks, s, c.shape[2], lambda j, u: [_horner(c[:, j], u)])[0]
    for r in np.flatnonzero(_off_side(x, kind == "contact").any(axis=0)):
        if errors[r] is None:
            errors[r] = _side_error(x[:, r], s, kind == "contact", t_a, t_b)


def trajectory_for(scenario: Scenario) -> Trajectory:
    """The trajectory of a scenario's profile, with its wall estimates.

    Parameters
    ----------
    scenario : Scenario

    Raises
    ------
    ScenarioError
        When the scenario has no profile or the profile is invalid.
    """
    found = trajectories_for([scenario])[0]
    if isinstance(found, Exception):
        raise found
    return found


def trajectories_for(scenarios: Sequence[Scenario]) -> list[Trajectory | Exception]:
    """The trajectories of several scenarios, each profile's family built at once (:func:`build_family`).

    Parameters
    ----------
    scenarios : sequence of Scenario

    Returns
    -------
    list of Trajectory or Exception
        Per scenario its trajectory (:func:`trajectory_for`'s, bit for bit),
        or the error :func:`trajectory_for` raises for it.
    """
    out: list = [None] * len(scenarios)
    groups: dict = {}
    for i, sc in enumerate(scenarios):
        if not sc.profile:
            out[i] = ScenarioError(f"scenario {sc.name!r} has no [profile] table")
            continue
        groups.setdefault(repr(sc.profile), []).append(i)
    for members in groups.values():
        estimates = {}
        for i in members:
            try:
                estimates[i] = wall_estimates(scenarios[i])
            except Exception as exc:         # reported as trajectory_for would raise it
                out[i] = exc
        profile = repr(scenarios[members[0]].profile) if estimates else ""
        for i in list(estimates):                 # built before (a simulate() called in a loop)
            found = _BUILT.get((profile, *estimates[i]))
            if found is not None:
                out[i] = found
                del estimates[i]
        members = list(estimates)
        if not members:
            continue
        try:
            built = build_family(scenarios[members[0]].profile, [estimates[i][0] for i in members],
                                 [estimates[i][1] for i in members])
        except ScenarioError as exc:
            built = [copy.copy(exc) for _ in members]       # one object per run: each is raised on its own
        for i, tr in zip(members, built):
            out[i] = tr
            if not isinstance(tr, Exception):
                remember(_BUILT, (profile, *estimates[i]), tr, _BUILT_SIZE)
    return out


#: trajectories built, by profile and wall estimates (all they depend on); a Trajectory is
#: frozen and its arrays are only read, so one object serves every run of its key
_BUILT: dict = {}
_BUILT_SIZE = 256
