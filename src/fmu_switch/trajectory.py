"""Desired motion-force trajectory: from a user's profile to x_d, dx_d, ddx_d, F_d.

A profile is a list of segments in time order, starting in free motion:

* a *free* segment gives positions ``x`` at knot times ``t`` (optionally
  velocities ``v`` and accelerations ``a``, default 0). Through its knots x_d
  is the piecewise quintic matching position, velocity and acceleration
  (``scipy.interpolate.BPoly.from_derivatives``). A free segment followed by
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

import functools
import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np
from scipy.interpolate import BPoly

from .errors import ScenarioError
from .params import Scenario, is_finite_number, wall_estimates

__all__ = ["Trajectory", "build_trajectory", "trajectory_for", "sample_trajectories"]

_SEGMENT_KEYS = {"free": {"mode", "t", "x", "v", "a"}, "contact": {"mode", "t", "F", "dF"}}
#: samples per knot interval when checking signs of x_d and F_d
_CHECK_SAMPLES = 200


@functools.lru_cache(maxsize=16)
def _bernstein_to_power(k: int) -> np.ndarray:
    """``T`` with ``T[m, a]`` the coefficient of ``s^m`` in ``C(k, a) s^a (1 - s)^(k - a)``."""
    T = np.zeros((k + 1, k + 1))
    for a in range(k + 1):
        for m in range(a, k + 1):
            T[m, a] = math.comb(k, a) * math.comb(k - a, m - a) * (-1.0) ** (m - a)
    return T


def _power_coefficients(poly: BPoly, n: int) -> list[np.ndarray]:
    """Local power-basis coefficients of ``poly`` and its first ``n`` derivatives, ``(k + 1, m)`` each.

    Highest power first, in ``t - x_j`` (scipy's PPoly layout). The basis
    change is one small matrix product per degree: scipy's
    ``PPoly.from_bernstein_basis`` loops in Python over binomials and cost
    a third of building a sweep run's trajectory.
    """
    c = np.asarray(poly.c, dtype=float)             # (k + 1, m) Bernstein coefficients
    k = c.shape[0] - 1
    dx = np.diff(np.asarray(poly.x, dtype=float))
    powers = _bernstein_to_power(k) @ c / dx[None, :] ** np.arange(k + 1)[:, None]   # s^m -> (t - x_j)^m
    out = [powers[::-1]]
    for _ in range(n):
        prev = out[-1]
        deg = prev.shape[0] - 1
        if deg == 0:
            out.append(np.zeros_like(prev))
            continue
        out.append(prev[:-1] * np.arange(deg, 0, -1, dtype=float)[:, None])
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


def _piecewise(breaks, t, batch, evaluate):
    """Outputs of ``evaluate(j, s)`` on each interval, assembled over ``t`` (``batch``: N runs or None)."""
    shape = t.shape if batch is None else (t.size, batch)
    out = None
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


@dataclass(frozen=True)
class _FreePiece:
    """x_d as a piecewise quintic over [t_a, t_b]."""

    t_a: float
    t_b: float
    x: BPoly

    def __post_init__(self):
        # x_d, dx_d, ddx_d in the local power basis: what evaluation uses
        object.__setattr__(self, "breaks", np.asarray(self.x.x, dtype=float))
        object.__setattr__(self, "coefficients", tuple(_power_coefficients(self.x, 2)))

    def derivatives(self, t, ke, be):
        return _evaluate_free(self.breaks, self.coefficients, np.asarray(t, dtype=float), ke, be)

    def position(self, t):
        """x_d alone (the side checks need no more)."""
        c = self.coefficients[0]
        return _piecewise(self.breaks, np.asarray(t, dtype=float), None, lambda j, s: [_horner(c[:, j], s)])[0]


def _batch(c: np.ndarray):
    """N runs stacked on the last axis, or None for one run's ``(k + 1, m)`` coefficients."""
    return c.shape[2] if c.ndim == 3 else None


def _evaluate_free(breaks, coefficients, t, ke, be):
    def on(j, s):
        return [_horner(c[:, j], s) for c in coefficients]
    x, dx, ddx = _piecewise(breaks, t, _batch(coefficients[0]), on)
    return x, dx, ddx, ke * x + be * dx          # (4) on the virtual trajectory


def _evaluate_contact(breaks, coefficients, amplitude, tau, t):
    def on(j, s):
        # x_d = x_p + c_j exp(-(t - t_j)/tau): the exact solution of (4) on interval j
        xp, dxp, ddxp, F = (_horner(c[:, j], s) for c in coefficients)
        h = amplitude[j] * np.exp(-s / tau)
        return xp + h, dxp - h / tau, ddxp + h / tau**2, F
    return _piecewise(breaks, t, _batch(coefficients[0]), on)


@dataclass(frozen=True)
class _ContactPiece:
    """x_d solving (4) exactly for a cubic-Hermite F_d over [t_a, t_b]."""

    t_a: float
    t_b: float
    F: BPoly
    ke: float
    be: float
    knots: np.ndarray       # knot times of F inside [t_a, t_b]
    c: np.ndarray = field(default=None)  # homogeneous amplitude per knot interval

    def __post_init__(self):
        # ke x_p + be x_p' = F for a cubic F: x_p = sum_n (-tau)^n F^(n) / ke  (4);
        # x_p, x_p', x_p'' and F as power coefficients on F's knots
        tau = self.be / self.ke
        dF = _power_coefficients(self.F, 5)
        rows = dF[0].shape[0]
        xp = [sum((-tau) ** n * _pad(dF[n + m], rows) for n in range(4)) / self.ke for m in range(3)]
        object.__setattr__(self, "breaks", np.asarray(self.F.x, dtype=float))
        object.__setattr__(self, "coefficients", (*xp, dF[0]))

    def _particular(self, t):
        return _piecewise(self.breaks, np.asarray(t, dtype=float), None,
                          lambda j, s: [_horner(self.coefficients[0][:, j], s)])[0]

    def position(self, t):
        """x_d alone (the side checks need no more)."""
        tau = self.be / self.ke
        c = self.coefficients[0]
        return _piecewise(self.breaks, np.asarray(t, dtype=float), None,
                          lambda j, s: [_horner(c[:, j], s) + self.c[j] * np.exp(-s / tau)])[0]

    def derivatives(self, t, ke=None, be=None):
        return _evaluate_contact(self.breaks, self.coefficients, self.c, self.be / self.ke,
                                 np.asarray(t, dtype=float))

    def with_start(self, x0: float) -> "_ContactPiece":
        """Fix the homogeneous terms so that x_d is continuous from x_d(t_a) = x0."""
        tau = self.be / self.ke
        starts = self.knots[:-1]
        # ends of the intervals, evaluated from the left (F^(n) jump at knots)
        ends = np.nextafter(self.knots[1:], -np.inf)
        p_start, p_end = self._particular(starts), self._particular(ends)
        decay = np.exp(-np.diff(self.knots) / tau)
        c = np.empty(len(self.knots) - 1)
        x_start = x0
        for i in range(len(c)):
            c[i] = x_start - p_start[i]
            x_start = float(p_end[i] + c[i] * decay[i])
        return _ContactPiece(self.t_a, self.t_b, self.F, self.ke, self.be, self.knots, c)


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
    out = [np.empty((flat.size, N)) for _ in range(4)]
    groups: dict = {}
    for i, tr in enumerate(trajectories):
        groups.setdefault(tr._layout(), []).append(i)
    for members in groups.values():
        values = _sample_group([trajectories[i] for i in members], flat)
        cols = slice(None) if len(members) == N else members
        for o, v in zip(out, values):
            o[:, cols] = v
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
        rows = np.flatnonzero(which == k)
        if rows.size:
            _sample_piece([tr.pieces[k] for tr in trajs], t[rows], ke, be, out, rows)
    if hold.any():
        rows = np.flatnonzero(hold)
        end = np.full(1, first.t_stop)
        held = [np.empty((1, N)) for _ in range(4)]
        _sample_piece([tr.pieces[-1] for tr in trajs], end, ke, be, held, slice(None))
        for o, v in zip(out, held):
            o[rows] = v
    return out


def _sample_piece(pieces, t, ke, be, out, rows):
    """Piece k of each trajectory at times ``t`` into ``out[:][rows]`` (``(len(t), N)`` each)."""
    piece = pieces[0]
    if all(p is piece for p in pieces) and isinstance(piece, _FreePiece):
        x, dx, ddx = _evaluate_free(piece.breaks, piece.coefficients, t, 0.0, 0.0)[:3]
        x, dx, ddx = x[:, None], dx[:, None], ddx[:, None]
        values = (x, dx, ddx, ke * x + be * dx)               # (4) on the virtual trajectory
    else:
        coefficients = [np.stack([p.coefficients[i] for p in pieces], axis=-1)
                        for i in range(len(piece.coefficients))]
        if isinstance(piece, _ContactPiece):
            amplitude = np.stack([p.c for p in pieces], axis=-1)
            tau = np.array([p.be / p.ke for p in pieces])
            values = _evaluate_contact(piece.breaks, coefficients, amplitude, tau, t)
        else:
            values = _evaluate_free(piece.breaks, coefficients, t, ke, be)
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
    segments = _segments_of(profile)
    pieces: list = []
    windows = []
    state = None   # (t, x, v, a) where the previous segment ended
    for i, (mode, d) in enumerate(segments, start=1):
        if mode == "free":
            t = np.array(d["t"])
            ys = [[x, v, a] for x, v, a in zip(d["x"], d["v"], d["a"])]
            if state is not None:          # leave the wall from where contact ended
                t = np.concatenate([[state[0]], t])
                ys = [list(state[1:])] + ys
            if len(t) < 2:
                raise ScenarioError(f"profile segment {i} (free): needs at least two knots")
            pieces.append(_free_piece(tuple(map(float, t)), tuple(tuple(map(float, y)) for y in ys)))
            state = (float(t[-1]), *map(float, ys[-1]))   # exact knot values
        else:
            t_m, x_m, v_m, a_m = state
            if x_m != 0.0 or v_m < 0.0:
                raise ScenarioError(
                    f"profile segment {i} (contact): the free motion before it must end at the "
                    f"wall, x = 0 with v >= 0; it ends at t = {t_m} s with x = {x_m} m, v = {v_m} m/s")
            t = np.concatenate([[t_m], d["t"]])
            # (4) and its derivative at the impact, so x_d stays C2 there
            ys = [[be_hat * v_m, ke_hat * v_m + be_hat * a_m]]
            ys += [[F, dF] for F, dF in zip(d["F"], d["dF"])]
            F = BPoly.from_derivatives(t, ys)
            piece = _ContactPiece(float(t[0]), float(t[-1]), F, ke_hat, be_hat, t).with_start(0.0)
            _check_force(i, piece)
            pieces.append(piece)
            windows.append((float(t[0]), float(t[-1])))
            state = (float(t[-1]), *d_end(piece))
    traj = Trajectory(tuple(pieces), float(ke_hat), float(be_hat), tuple(windows))
    _check_sides(traj)
    return traj


def d_end(piece):
    """(x, v, a) at the end of a contact piece, from the left."""
    t = np.array([np.nextafter(piece.t_b, -np.inf)])
    return tuple(float(y[0]) for y in piece.derivatives(t)[:3])


def _check_force(seg_no: int, piece: _ContactPiece) -> None:
    for a, b in zip(piece.knots[:-1], piece.knots[1:]):
        s = np.linspace(a, b, _CHECK_SAMPLES)[1:-1]
        F = piece.F(s)
        if (F <= 0.0).any():
            k = int(np.argmax(F <= 0.0))
            raise ScenarioError(
                f"profile segment {seg_no} (contact): F_d = {F[k]:.3g} N <= 0 at t = {s[k]:.6g} s "
                f"between knots at {a:.6g} and {b:.6g} s; add a knot or smooth the force profile")


@functools.lru_cache(maxsize=64)
def _free_piece(t: tuple, ys: tuple) -> _FreePiece:
    """The quintic through knots ``t`` with ``(x, v, a)`` values ``ys``.

    Immutable and shared: a sweep's runs of one profile start with the same
    free motion whatever their wall, and build, check and sample it once.
    """
    return _FreePiece(t[0], t[-1], BPoly.from_derivatives(np.array(t), [list(y) for y in ys]))


def _check_sides(traj: Trajectory) -> None:
    """x_d > 0 in contact; in free motion x_d <= 0 once it has left the wall."""
    for piece in traj.pieces:
        if getattr(piece, "_sides_ok", False):   # a shared piece, checked before
            continue
        s = np.linspace(piece.t_a, piece.t_b, _CHECK_SAMPLES * 8)[1:-1]
        x = piece.position(s)
        if isinstance(piece, _ContactPiece):
            bad = x <= 0.0
            why = "inside contact the virtual trajectory leaves the wall"
        else:
            # after a contact the trajectory may start inside the wall; it must cross out once
            out = np.maximum.accumulate(x <= 0.0)
            bad = out & (x > 0.0)
            why = "free motion pushes into the wall"
        if bad.any():
            k = int(np.argmax(bad))
            raise ScenarioError(f"profile: x_d = {x[k]:.3g} m at t = {s[k]:.6g} s: {why} "
                                f"(piece {piece.t_a:.6g}..{piece.t_b:.6g} s); move the knots")
        object.__setattr__(piece, "_sides_ok", True)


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
    if not scenario.profile:
        raise ScenarioError(f"scenario {scenario.name!r} has no [profile] table")
    ke_hat, be_hat = wall_estimates(scenario)
    return build_trajectory(scenario.profile, ke_hat, be_hat)
