"""Theorem 1 for every point of a box of uncertain parameters: :func:`certify`.

A grid of :func:`~fmu_switch.stability.analyze` calls is evidence; this is a
proof. The box (any of the parameters that enter ``K_i, B_i`` of (8a)-(8b),
(18), (20)) is cut into sub-boxes by branch and bound. On each sub-box an
outward-rounded interval enclosure (:mod:`~fmu_switch.stability.intervals`)
bounds ``Λ`` from above for *every* point at once; a sub-box is proved when
the bound is below 1 (and ``K2 > K1``, Lemma 1, holds on all of it). A
sub-box that is not proved has its centre evaluated as ``analyze`` does
(:func:`~fmu_switch.stability.theorem1` in floats): if Theorem 1 fails
there the box is *not certified* and that point is the counterexample;
otherwise the sub-box is split. When the budget of sub-boxes runs out first
the answer is *undecided*, with the sub-boxes left.

The enclosure rests on one closed form of ``Λ`` valid in every eigenvalue
case, with visibility built in (derivation in ``docs/analysis.md``,
"Certified for a box"). With ``k1 = k_p``, ``b1 = k_d + b`` and
``k2 = (1 + k_f) k_wall``, ``b2 = (1 + k_f) b_wall + b_f + b`` (so that
``K_i = k_i/M``, ``B_i = b_i/M``, (8a)-(8b), (20)), ``ρ = ΔB/ΔK =
(b2 - b1)/(k2 - k1)``:

.. math::
    \\rho_1 = 1 - \\frac{2 k_1 \\rho}{b_1}, \\quad
    \\rho_2 = \\frac{2 k_2 \\rho}{b_2} - 1, \\quad
    \\sigma_i = \\frac{4 K_i}{B_i^2} - 1 = \\frac{4 k_i M}{b_i^2} - 1,

    \\Lambda = \\frac{k_2 b_1}{k_1 b_2}
               \\frac{\\sqrt{\\rho_1^2 + \\sigma_1}}{\\sqrt{\\rho_2^2 + \\sigma_2}}
               e^{-T(\\rho_1, \\sigma_1) - T(\\rho_2, \\sigma_2)}
               \\qquad \\text{(12)-(14) in one form}

where ``T(ρ, σ)`` is the time (in units of ``2/B_i``) the solution of mode
``i`` takes to cross its sector: ``atan(√σ/ρ)/√σ`` for complex eigenvalues
(``σ > 0``, the branch with ``T`` in ``(0, π/√σ)``), ``1/ρ`` for a repeated one,
``atanh(√-σ/ρ)/√-σ`` for real ones, and ``+∞`` when the sector is never left,
which is exactly when ``A_i`` has a visible eigenvector (Definition 2). With
``Λ_i := 0`` for a visible eigenvector, Theorem 1 certifies a point iff
``Λ < 1``: conditions i and ii in one inequality. ``T`` is decreasing in ``ρ``
and in ``σ``, so its enclosure over a sub-box is exact up to rounding; near
the visibility boundary of mode 2, where ``√(ρ_2² + σ_2) -> 0``, the factor
``e^{-T}/√(ρ² + σ) = e^{-T}|s(T)|`` is bounded by ``τ e^{-(1-μ)τ}``
(``μ = √max(0, -σ)``), which stays finite.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
import types
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Mapping

from ..errors import AnalysisError, ParameterError
from ..interface import PARAMETER_UNITS
from ..modes import mode_gains
from ..params import (PARAMETER_NAMES, Scenario, Wrist, check_number, load_scenario, parse_number,
                      reduced_wall)
from .intervals import Interval, exit_time_lower, exp_bounds, point
from .theorem import theorem1

if TYPE_CHECKING:   # the cells' table only; pandas is imported where it is made
    import pandas as pd

__all__ = ["BOX_PARAMETERS", "MAX_BOXES", "SubBox", "BoxCertificate", "certify", "parse_box",
           "check_box", "parse_ranges", "certify_cells"]

#: parameters a box may span: those that enter K1, B1, K2, B2 of (8a)-(8b), (18), (20)
#: (also :data:`fmu_switch.stability.design.DESIGN_PARAMETERS`)
BOX_PARAMETERS = ("M", "b", "k_e", "b_e", "k_p", "k_d", "k_f", "b_f", "k_t", "b_t")
_WRIST = ("k_t", "b_t")

#: physical domain of each: (bound, open) -- ``> bound`` if open, else ``>= bound`` (params.py)
_DOMAIN = {"M": (0.0, True), "b": (0.0, False), "k_e": (0.0, True), "b_e": (0.0, True),
           "k_p": (0.0, True), "k_d": (0.0, True), "k_f": (0.0, False), "b_f": (0.0, False),
           "k_t": (0.0, True), "b_t": (0.0, False)}

#: default budget of sub-boxes examined before the answer is "undecided"
MAX_BOXES = 50_000

ANSWERS = ("certified", "not certified", "undecided")


# --------------------------------------------------------------------------
# the request: a box of parameter ranges
# --------------------------------------------------------------------------

def _domain_text(name: str) -> str:
    lo, open_ = _DOMAIN[name]
    return f"{name} {'>' if open_ else '>='} {lo:g}"


def check_box(box: Mapping[str, Any]) -> dict[str, tuple[float, float]]:
    """Validate a box: names that enter Theorem 1, finite ``lo <= hi`` in the physical domain.

    Parameters
    ----------
    box : mapping
        ``{"k_e": (1e5, 1e7), "M": (0.8, 1.2)}``; a bare number fixes the parameter.

    Returns
    -------
    dict
        ``name -> (lo, hi)`` as floats.

    Raises
    ------
    ParameterError
        Naming the offending parameter or bound and the allowed range.
    """
    if not isinstance(box, Mapping) or not box:
        raise ParameterError("box", box, "a non-empty mapping NAME -> (LO, HI) of parameters in "
                             + ", ".join(BOX_PARAMETERS))
    out = {}
    for name, rng in box.items():
        if name not in BOX_PARAMETERS:
            allowed = "a parameter that enters Theorem 1: one of " + ", ".join(BOX_PARAMETERS)
            if name in PARAMETER_NAMES:
                allowed += f" (`{name}` does not enter K1, B1, K2, B2)"
            raise ParameterError(name, rng, allowed)
        if isinstance(rng, (int, float)) and not isinstance(rng, bool):
            rng = (rng, rng)
        try:
            lo, hi = rng
        except (TypeError, ValueError):
            raise ParameterError(name, rng, "a pair (LO, HI) with LO <= HI") from None
        bounds = []
        for which, v in (("lower", lo), ("upper", hi)):
            try:
                f = float(v)
            except (TypeError, ValueError):
                raise ParameterError(f"{name} ({which} bound)", v, "a finite number") from None
            if isinstance(v, bool) or not math.isfinite(f):
                raise ParameterError(f"{name} ({which} bound)", v, "a finite number")
            dlo, open_ = _DOMAIN[name]
            if f < dlo or (open_ and f == dlo):
                raise ParameterError(f"{name} ({which} bound)", v,
                                     f"a value in the physical domain {_domain_text(name)}")
            bounds.append(f)
        if bounds[0] > bounds[1]:
            raise ParameterError(name, f"{lo}..{hi}", "LO <= HI (the lower bound first)")
        out[name] = (bounds[0], bounds[1])
    return out


def parse_ranges(items, flag: str = "--box", example: str = "k_e=1e5..1e7") -> dict[str, tuple[float, float]]:
    """Parse ``NAME=LO..HI`` items of a command-line flag (``NAME=V``: ``LO = HI = V``), names unchecked.

    Parameters
    ----------
    items : iterable of str
        E.g. ``["k_e=1e5..1e7", "M=0.8..1.2"]``.
    flag : str
        The flag, named in errors.
    example : str
        An item of the right form, shown in errors.

    Returns
    -------
    dict
        ``name -> (lo, hi)`` as floats, in the order given.

    Raises
    ------
    ParameterError
        Wrong form, a name given twice, or a bound that is not a finite number.
    """
    out: dict[str, tuple[float, float]] = {}
    for text in items:
        name, sep, rng = str(text).partition("=")
        name = name.strip()
        if not sep or not name:
            raise ParameterError(flag, text, f"the form NAME=LO..HI, e.g. {example}")
        if name in out:
            raise ParameterError(flag, text, f"each name once (`{name}` is given twice)")
        lo, dots, hi = rng.partition("..")
        if not dots:
            lo = hi = rng
        out[name] = (parse_number(f"{flag} {name}", lo.strip()), parse_number(f"{flag} {name}", hi.strip()))
    return out


def parse_box(items) -> dict[str, tuple[float, float]]:
    """Parse ``NAME=LO..HI`` items as given to ``--box`` (``NAME=V`` fixes one).

    Parameters
    ----------
    items : iterable of str
        E.g. ``["k_e=1e5..1e7", "M=0.8..1.2"]``.

    Returns
    -------
    dict
        Checked by :func:`check_box`.

    Raises
    ------
    ParameterError
        Wrong form, a name given twice, or a bad bound.
    """
    return check_box(parse_ranges(items, "--box"))


# --------------------------------------------------------------------------
# the enclosure of Λ over one sub-box
# --------------------------------------------------------------------------

def _wall(p: Mapping[str, Interval], compliant: bool) -> tuple[Interval, Interval]:
    """``(k_wall, b_wall)`` over the box: ``(k_e, b_e)``, or ``(k̄_e, b̄_e)`` of (18).

    ``k̄_e`` increases with ``k_t`` and ``k_e``; ``b̄_e`` increases with ``b_t``
    and ``k_e`` and decreases with ``k_t``: evaluated at the extreme corners, by
    :func:`fmu_switch.params.reduced_wall` itself on point intervals, each enclosure
    is exact up to rounding (no dependency on the repeated ``k_e``).
    """
    if not compliant:
        return p["k_e"], p["b_e"]
    kt, ke, bt = p["k_t"], p["k_e"], p["b_t"]

    def corner(k_t, k_e, b_t):        # (18) at one corner, in outward-rounded arithmetic
        ns = types.SimpleNamespace
        return reduced_wall(ns(k_e=point(k_e)), ns(k_t=point(k_t), b_t=point(b_t)))
    kw = Interval(corner(kt.lo, ke.lo, bt.lo)[0].lo, corner(kt.hi, ke.hi, bt.hi)[0].hi)
    bw = Interval(corner(kt.hi, ke.lo, bt.lo)[1].lo, corner(kt.lo, ke.hi, bt.hi)[1].hi)
    return kw, bw


def _peak_bound(t_lo: float, a: float) -> float:
    """Upper bound of ``τ e^{-a τ}`` over ``τ >= t_lo`` (``a > 0``)."""
    if t_lo == math.inf:
        return 0.0
    one_over_a = (1.0 / point(a)).hi
    if t_lo >= one_over_a:  # decreasing there: the value at t_lo
        return (point(t_lo) * exp_bounds(-(point(a) * t_lo))).hi
    return (1.0 / (point(a) * math.e)).hi * (1 + 1e-15)  # the peak 1/(a e); e rounded: widen


def _rho1(x: Interval, y: Interval) -> Interval:
    """``ρ_1 = (1 + x - 2x/y)/(1 - x)`` at a point of ``(x, y)`` (intervals of floats)."""
    return (1.0 + x - 2.0 * x / y) / (1.0 - x)


def _rho2(x: Interval, y: Interval) -> Interval:
    """``ρ_2 = (1 + x - 2y)/(1 - x)``."""
    return (1.0 + x - 2.0 * y) / (1.0 - x)


def _corner_range(f, x: Interval, y: Interval, dx: int, dy: int) -> Interval:
    """Range of ``f`` over ``[x] x [y]`` where it is monotone: ``dx, dy`` are the
    signs of its partial derivatives (0: unknown, then the natural extension)."""
    if dx == 0 or dy == 0:
        return f(x, y)
    xs = (x.lo, x.hi) if dx > 0 else (x.hi, x.lo)
    ys = (y.lo, y.hi) if dy > 0 else (y.hi, y.lo)
    return Interval(f(point(xs[0]), point(ys[0])).lo, f(point(xs[1]), point(ys[1])).hi)


def _sign(iv: Interval) -> int:
    return 1 if iv.lo > 0.0 else (-1 if iv.hi < 0.0 else 0)


@dataclass(frozen=True, slots=True)
class _Enclosure:
    upper: float         # Λ <= upper on the whole sub-box (0: a visible eigenvector everywhere)
    lemma: bool          # K2 > K1 proved on the whole sub-box
    visible: int         # 1 or 2: the mode whose eigenvector is visible on the whole sub-box; 0 none


def _mode1_factor(r: Interval, s: Interval) -> float:
    """Upper bound of ``f_1 = √(ρ² + σ) e^{-T(ρ, σ)}`` over the box (0: the sector of
    mode 1 is never left anywhere in it, a visible eigenvector).

    ``f_1`` increases with ``σ`` (both factors do) and ``∂ ln f_1/∂ρ = (1 + ρ)/(ρ² + σ)``
    (from ``∂T/∂ρ = -1/(ρ² + σ)``): at a known sign of ``1 + ρ`` the bound is the
    value at one corner, else the product of the two factors' bounds. ``f_1 -> 0``
    where the sector stops being left (``T -> inf``), so a corner with ``T = inf`` at
    the peak of ``f_1`` means ``f_1 = 0`` on the whole box.
    """
    t_min = exit_time_lower(r.hi, s.hi)     # T decreases in ρ and σ
    if t_min == math.inf:
        return 0.0
    d = _sign(1.0 + r)
    if d == 0:
        t, q = t_min, r.square() + s
    else:
        rc = r.hi if d > 0 else r.lo
        t = t_min if d > 0 else exit_time_lower(rc, s.hi)
        if t == math.inf:
            return 0.0
        q = point(rc).square() + s.hi
    if q.hi <= 0.0:
        return 0.0
    return (Interval(0.0, q.hi).sqrt() * exp_bounds(Interval(-t, -t))).hi


def _mode2_factor(r: Interval, s: Interval) -> float:
    """Upper bound of ``f_2 = e^{-T(ρ, σ)}/√(ρ² + σ)`` (0: never leaves, visible).

    ``∂ ln f_2/∂ρ = (1 - ρ)/(ρ² + σ)``: at a known sign of ``1 - ρ`` the ``ρ`` of one
    corner; ``e^{-T}`` rises and ``1/√(ρ² + σ)`` falls with ``σ``, each bounded at its
    end. Near the visibility boundary (``ρ² + σ -> 0``) ``f_2 = e^{-T}|s(T)| <=
    T e^{-(1 - μ)T}`` with ``μ = √max(0, -σ)`` keeps the bound finite.
    """
    d = _sign(1.0 - r)
    rr = point(r.hi if d > 0 else r.lo) if d != 0 else r
    t_lo = exit_time_lower(rr.hi, s.hi)    # T decreases in ρ and σ
    if t_lo == math.inf:
        return 0.0
    q = rr.square() + s
    f = math.inf
    if q.lo > 0.0:
        f = (exp_bounds(Interval(-t_lo, -t_lo)) / Interval(q.lo, q.lo).sqrt()).hi
    mu = Interval(0.0, max(-s.lo, 0.0)).sqrt().hi
    if mu < 1.0:
        f = min(f, _peak_bound(t_lo, (1.0 - point(mu)).lo))
    return f


def _enclose(p: Mapping[str, Interval], compliant: bool) -> _Enclosure:
    """Rigorous upper bound of ``Λ`` (Theorem 1, extended by 0 where an eigenvector is visible).

    In ``x = K1/K2``, ``y = B1/B2``: ``ρ_1 = (1 + x - 2x/y)/(1 - x)`` rises with ``y``
    and has the sign of ``y - 1`` in ``x``; ``ρ_2 = (1 + x - 2y)/(1 - x)`` falls with
    ``y`` and has the sign of ``1 - y`` in ``x``; ``Λ = (y/x) f_1(ρ_1, σ_1) f_2(ρ_2, σ_2)``.
    """
    kw, bw = _wall(p, compliant)
    g = 1.0 + p["k_f"]
    k1 = p["k_p"]                            # M K1, (8a)
    b1 = p["k_d"] + p["b"]                   # M B1, (8a)
    k2 = g * kw                              # M K2, (8b) / (20)
    b2 = g * bw + p["b_f"] + p["b"]          # M B2, (8b) / (20)
    if not b2.lo > 0.0:
        return _Enclosure(math.inf, False, 0)
    x = k1 / k2                              # K1/K2 < 1: Lemma 1
    if not x.hi < 1.0:
        return _Enclosure(math.inf, False, 0)
    y = b1 / b2                              # B1/B2
    sy = _sign(1.0 - y)
    r1 = _corner_range(_rho1, x, y, -sy, 1)
    r2 = _corner_range(_rho2, x, y, sy, -1)
    M = p["M"]
    s1 = 4.0 * k1 * M / b1.square() - 1.0    # 4 K1/B1² - 1
    s2 = 4.0 * k2 * M / b2.square() - 1.0    # 4 K2/B2² - 1
    f1 = _mode1_factor(r1, s1)
    if f1 == 0.0:
        return _Enclosure(0.0, True, 1)      # Theorem 1 i.a on the whole sub-box
    f2 = _mode2_factor(r2, s2)
    if f2 == 0.0:
        return _Enclosure(0.0, True, 2)      # Theorem 1 i.b on the whole sub-box
    c = y / x                                # K2 B1/(K1 B2)
    return _Enclosure((point(c.hi) * f1 * f2).hi, True, 0)


# --------------------------------------------------------------------------
# branch and bound
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class SubBox:
    """A sub-box left undecided.

    Attributes
    ----------
    bounds : dict
        ``name -> (lo, hi)`` of the box's varied parameters.
    upper : float
        Proved upper bound of ``Λ`` on it (``inf`` where ``K2 > K1`` is not proved).
    Lambda_centre : float or None
        ``Λ`` at its centre, as ``analyze`` gives it (None: visible eigenvector).
    need : str
        What it would take to decide it.
    """

    bounds: dict
    upper: float
    Lambda_centre: float | None
    need: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"bounds": {k: list(v) for k, v in self.bounds.items()},
                "upper": None if math.isinf(self.upper) else self.upper,
                "Lambda_centre": self.Lambda_centre, "need": self.need}


@dataclass(frozen=True)
class BoxCertificate:
    """The answer of :func:`certify`.

    Attributes
    ----------
    answer : str
        ``"certified"`` (Theorem 1 holds at every point of the box: proved),
        ``"not certified"`` (``counterexample`` is a point where it fails) or
        ``"undecided"`` (the budget ran out; see ``remaining``).
    scenario : str
    box : dict
        ``name -> (lo, hi)`` as requested.
    point : dict
        The other parameters of Theorem 1, fixed at the scenario's values.
    bound : float or None
        Proved: ``Λ <= bound`` on every certified sub-box (for ``"certified"``,
        on the whole box; 0 where every sub-box has a visible eigenvector).
        None when no sub-box was proved.
    counterexample : dict or None
        The full parameter point (every parameter of Theorem 1) where it fails,
        with ``"Lambda"`` and ``"condition"`` from ``analyze`` there.
    largest_seen : float or None
        The largest ``Λ`` among the points evaluated (corners, centres): with
        ``bound``, the supremum of ``Λ`` over the box lies in ``[largest_seen, bound]``.
    boxes : int
        Sub-boxes examined.
    proved : dict
        Proved sub-boxes by what proved them: ``"ii"`` (``Λ < 1``), ``"i.a"``,
        ``"i.b"`` (a visible eigenvector on the whole sub-box).
    remaining : tuple of SubBox
        For ``"undecided"``: the open sub-boxes with the largest bounds (at most 20).
    remaining_count : int
        How many sub-boxes were open when the budget ran out.
    remaining_fraction : float
        Their share of the box (in the split coordinates: log for ranges over
        more than a factor 2, linear otherwise).
    elapsed : float
        Seconds.
    target : float
        The ``Λ < target`` proved (1: Theorem 1).
    method : str
        How the bound was proved.
    """

    answer: str
    scenario: str
    box: dict
    point: dict
    bound: float | None
    counterexample: dict | None
    largest_seen: float | None
    boxes: int
    proved: dict
    remaining: tuple = field(default=(), repr=False)
    remaining_count: int = 0
    remaining_fraction: float = 0.0
    elapsed: float = 0.0
    target: float = 1.0
    method: str = ("outward-rounded interval enclosure of Lambda (12)-(14) in one closed form, "
                   "visibility (Definition 2) included; branch and bound")

    @property
    def certified(self) -> bool:
        """True for ``answer == "certified"``."""
        return self.answer == "certified"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``answer``, ``counterexample``, ``bound``, ``boxes``, ``time_s``, ..."""
        return {"answer": self.answer, "scenario": self.scenario,
                "box": {k: list(v) for k, v in self.box.items()}, "fixed": dict(self.point),
                "bound": self.bound, "largest_seen": self.largest_seen,
                "counterexample": self.counterexample,
                "boxes": self.boxes, "proved": dict(self.proved),
                "remaining": [b.to_dict() for b in self.remaining],
                "remaining_count": self.remaining_count,
                "remaining_fraction": self.remaining_fraction,
                "time_s": self.elapsed, "target": self.target, "method": self.method}

    def report(self) -> str:
        """A readable multi-line report."""
        ranges = ", ".join(f"{k} in [{lo:.6g}, {hi:.6g}] {PARAMETER_UNITS.get(k, '')}".rstrip()
                           for k, (lo, hi) in self.box.items())
        lines = [f"scenario {self.scenario}, {ranges}:"]
        if self.answer == "certified":
            lines.append(f"  CERTIFIED for every point of the box (proved: Lambda <= {self.bound:.6g} "
                         f"< {self.target:g} or a visible eigenvector on each of "
                         f"{sum(self.proved.values())} sub-boxes)")
            if self.largest_seen is not None:
                lines.append(f"  largest Lambda at the points evaluated: {self.largest_seen:.6g}")
        elif self.answer == "not certified":
            ce = self.counterexample
            where = ", ".join(f"{k} = {ce[k]:.10g}" for k in self.box)
            lam = "undefined" if ce["Lambda"] is None else f"{ce['Lambda']:.6g}"
            lines.append(f"  NOT certified: Theorem 1 fails at {where} "
                         f"(Lambda = {lam}, condition {ce['condition']}; as `analyze` gives it)")
        else:
            lines.append(f"  UNDECIDED after {self.boxes} sub-boxes: {self.remaining_count} open, "
                         f"{100 * self.remaining_fraction:.3g} % of the box")
            for b in self.remaining[:5]:
                where = ", ".join(f"{k} in [{lo:.6g}, {hi:.6g}]" for k, (lo, hi) in b.bounds.items())
                lines.append(f"    {where}: {b.need}")
        by = ", ".join(f"{k}: {v}" for k, v in self.proved.items() if v)
        lines.append(f"  {self.boxes} sub-boxes examined ({by or 'none proved'}) in {self.elapsed:.3g} s")
        fixed = ", ".join(f"{k} = {v:g}" for k, v in self.point.items())
        lines.append(f"  fixed: {fixed}")
        return "\n".join(lines)


def _split_scale(lo: float, hi: float) -> bool:
    """True where a range is split in log coordinates (more than a factor 2, lo > 0)."""
    return lo > 0.0 and hi > 2.0 * lo


def _half(lo: float, hi: float) -> float:
    mid = math.sqrt(lo) * math.sqrt(hi) if _split_scale(lo, hi) else 0.5 * (lo + hi)
    return min(max(mid, lo), hi)


def _size(lo: float, hi: float, full: tuple[float, float]) -> float:
    """Width of ``[lo, hi]`` as a share of the requested range ``full`` (split coordinates)."""
    flo, fhi = full
    if fhi == flo:
        return 0.0
    if _split_scale(flo, fhi):
        return math.log(hi / lo) / math.log(fhi / flo)
    return (hi - lo) / (fhi - flo)


class _Problem:
    """A scenario with a box: the evaluation at points and over sub-boxes."""

    def __init__(self, scenario: Scenario, box: dict[str, tuple[float, float]]):
        self.scenario = scenario
        self.box = box
        params = scenario.parameters()
        self.compliant = scenario.wrist is not None or any(n in box for n in _WRIST)
        names = [n for n in BOX_PARAMETERS if self.compliant or n not in _WRIST]
        fixed = {}
        for n in names:
            if n in box:
                continue
            v = params.get(n)
            fixed[n] = float(getattr(Wrist(), n) if v is None else v)  # a default wrist, as overrides add
        self.fixed = fixed
        self._fixed_points = {n: point(v) for n, v in fixed.items()}   # made once, not per sub-box
        self.names = tuple(box)

    def theorem_at(self, values: Mapping[str, float]):
        """Theorem 1 at a point, as ``analyze`` evaluates it (:func:`~fmu_switch.modes.mode_gains`
        then :func:`~fmu_switch.stability.theorem1`); None where it does not apply.

        The point's parameters were checked with the box, so ``mode_gains`` reads
        them from plain namespaces instead of a re-validated Scenario (27 of 42 µs).
        """
        v = {**self.fixed, **values}
        ns = types.SimpleNamespace
        view = ns(manipulator=ns(M=v["M"], b=v["b"]),
                  environment=ns(k_e=v["k_e"], b_e=v["b_e"]),
                  controller=ns(k_p=v["k_p"], k_d=v["k_d"], k_f=v["k_f"], b_f=v["b_f"]),
                  wrist=ns(k_t=v["k_t"], b_t=v["b_t"]) if self.compliant else None)
        try:
            return theorem1(*mode_gains(view).as_tuple())
        except (AnalysisError, ParameterError):
            return None

    def enclose(self, bounds: Mapping[str, tuple[float, float]]) -> _Enclosure:
        p = dict(self._fixed_points)
        p.update({n: Interval(*bounds[n]) for n in self.names})
        return _enclose(p, self.compliant)

    def full_point(self, values: Mapping[str, float]) -> dict[str, float]:
        out = dict(self.fixed)
        out.update(values)
        return {n: out[n] for n in BOX_PARAMETERS if n in out}


def _failure(t, target: float = 1.0) -> bool:
    """Theorem 1 fails at a point (``Λ >= target`` without a visible eigenvector, or
    Lemma 1 does not apply); with ``target = 1`` exactly ``not guas``."""
    return t is None or (not t.visible and (t.Lambda is None or not t.Lambda < target))


def _lambda_value(t) -> float | None:
    return None if t is None or t.visible else t.Lambda


def certify(scenario: Scenario | str, box: Mapping[str, Any], *,
            overrides: Mapping[str, Any] | None = None, target: float = 1.0,
            max_boxes: int = MAX_BOXES, time_limit: float | None = None) -> BoxCertificate:
    """Is the design certified by Theorem 1 for every point of a box of parameters?

    Parameters
    ----------
    scenario : Scenario or str
        The design (``"paper-fig2"``, a TOML path, or a Scenario).
    box : mapping
        ``{"k_e": (1e5, 1e7), "b_e": (5, 50), "M": (0.8, 1.2)}``: ranges of any of
        :data:`BOX_PARAMETERS`; the others stay at the scenario's values. A range
        on ``k_t`` or ``b_t`` of a rigid scenario adds the default wrist, as
        ``overrides`` would.
    overrides : mapping, optional
        Parameter overrides applied to the scenario first.
    target : float
        Required ``Λ < target`` (``0 < target <= 1``; 1 is Theorem 1 itself); a
        visible eigenvector (Theorem 1 i) always counts as certified.
    max_boxes : int
        Budget of sub-boxes examined; beyond it the answer is ``"undecided"``.
    time_limit : float, optional
        Seconds; beyond them the answer is ``"undecided"`` too.

    Returns
    -------
    BoxCertificate

    Raises
    ------
    ParameterError
        A bad box (unknown or non-entering name, ``lo > hi``, non-finite bound,
        outside the physical domain), a bad budget or override.

    Notes
    -----
    Sampled evaluations never prove anything here: a sub-box counts as proved
    only by its interval bound. Evaluations at points (the box's corners and
    centre first, then each unproved sub-box's centre) only look for a
    counterexample, evaluated as :func:`~fmu_switch.stability.analyze` evaluates
    its verdict (:func:`~fmu_switch.modes.mode_gains`, then
    :func:`~fmu_switch.stability.theorem1`): ``analyze(scenario,
    overrides=counterexample)`` gives the same ``Λ`` and condition.

    Examples
    --------
    >>> from fmu_switch.stability import certify
    >>> c = certify("paper-fig2", {"k_e": (8e5, 1.2e6), "b_e": (8, 12), "M": (0.8, 1.2)},
    ...             overrides={"b_f": 2e4})
    >>> c.answer, c.bound < 1
    ('certified', True)
    """
    if isinstance(max_boxes, bool) or not isinstance(max_boxes, int) or max_boxes < 1:
        raise ParameterError("max_boxes", max_boxes, "an integer >= 1 (sub-boxes examined)")
    if time_limit is not None:
        time_limit = parse_number("time_limit", time_limit) if isinstance(time_limit, str) else time_limit
        if isinstance(time_limit, bool) or not isinstance(time_limit, (int, float)) \
                or not math.isfinite(time_limit) or time_limit <= 0:
            raise ParameterError("time_limit", time_limit, "a finite number of seconds > 0")
    target = check_number("target", target, lo=0.0, hi=1.0)
    box = check_box(box)
    scenario = load_scenario(scenario, overrides=overrides)
    prob = _Problem(scenario, box)
    start = time.perf_counter()
    names = prob.names

    def done(answer, bound, ce=None, remaining=(), n_open=0, frac=0.0):
        return BoxCertificate(answer, scenario.name, dict(box), dict(prob.fixed), bound, ce, seen[0], n_boxes,
                              dict(proved), tuple(remaining), n_open, frac,
                              time.perf_counter() - start, target)

    def counterexample(values):
        # Theorem 1 at the point through mode_gains -> theorem1, the path of analyze's verdict
        pt = prob.full_point(values)
        t = prob.theorem_at({n: pt[n] for n in names})
        if t is None:
            lam, cond = None, "none (Lemma 1 does not apply: K2 <= K1 or B2 = 0 there)"
        else:
            lam, cond = _lambda_value(t), t.condition
        return {**pt, "Lambda": lam, "condition": cond}

    n_boxes = 0
    proved = {"ii": 0, "i.a": 0, "i.b": 0}
    seen = [None]   # the largest Λ evaluated at a point

    def check(pt) -> bool:
        t = prob.theorem_at(pt)
        lam = _lambda_value(t)
        if lam is not None and (seen[0] is None or lam > seen[0]):
            seen[0] = lam
        return _failure(t, target)

    # corners and centre first: where a counterexample usually is
    corners = [dict(zip(names, c)) for c in itertools.product(*(sorted(set(box[n])) for n in names))]
    centre = {n: _half(*box[n]) for n in names}
    for pt in [centre] + corners[: 2 ** 10]:
        if check(pt):
            return done("not certified", None, counterexample(pt))
    bound = None
    heap = [(-math.inf, 0, dict(box), 1.0)]
    tie = itertools.count(1)
    while heap:
        if n_boxes >= max_boxes or (time_limit is not None and time.perf_counter() - start > time_limit):
            return _undecided(done, prob, heap, bound, target)
        _, _, b, share = heapq.heappop(heap)
        n_boxes += 1
        enc = prob.enclose(b)
        if enc.lemma and enc.upper < target:
            proved["ii" if enc.visible == 0 else ("i.a" if enc.visible == 1 else "i.b")] += 1
            bound = enc.upper if bound is None else max(bound, enc.upper)
            continue
        mid = {n: _half(*b[n]) for n in names}
        if check(mid):
            return done("not certified", bound, counterexample(mid))
        n = _split_choice(prob, b, mid, box, target)
        lo, hi = b[n]
        m = mid[n]
        if not lo < m < hi:  # cannot be split further in floating point
            heapq.heappush(heap, (-enc.upper, next(tie), b, share))
            return _undecided(done, prob, heap, bound, target)
        for part in ((lo, m), (m, hi)):
            child = dict(b)
            child[n] = part
            heapq.heappush(heap, (-enc.upper, next(tie), child, share / 2))
    return done("certified", 0.0 if bound is None else bound)


def _split_choice(prob: "_Problem", b: dict, mid: dict, box: dict, target: float) -> str:
    """The range to halve: where ``Λ`` varies most across the sub-box (at the centres
    of its two opposite faces), ties broken by the widest range in split coordinates."""
    best, best_key = None, None
    for n in prob.names:
        lo, hi = b[n]
        if not lo < hi:
            continue
        vals = []
        for v in (lo, hi):
            t = prob.theorem_at({**mid, n: v})
            vals.append(_margin_value(t, target))
        key = (abs(vals[1] - vals[0]), _size(lo, hi, box[n]))
        if best_key is None or key > best_key:
            best, best_key = n, key
    return best if best is not None else prob.names[0]


def _margin_value(t, target: float) -> float:
    """``Λ`` at a point for comparing sensitivities (0 with a visible eigenvector)."""
    if t is None:
        return 2.0 * target
    return 0.0 if t.visible or t.Lambda is None else min(t.Lambda, 2.0 * target)


def _undecided(done, prob: _Problem, heap, bound, target: float) -> BoxCertificate:
    frac = sum(item[3] for item in heap)
    worst = heapq.nsmallest(20, heap)
    left = []
    for neg_upper, _, b, _ in worst:
        mid = {n: _half(*b[n]) for n in prob.names}
        t = prob.theorem_at(mid)
        lam = _lambda_value(t)
        enc = prob.enclose(b)
        if not enc.lemma:
            need = "K2 > K1 (Lemma 1) not proved on all of it: smaller sub-boxes near K2 = K1"
        elif lam is not None and lam > 0:
            need = (f"bound {enc.upper:.6g} here, Lambda = {lam:.10g} at its centre "
                    f"({target - lam:.3g} below {target:g}): smaller sub-boxes (raise max_boxes) "
                    f"or a smaller box")
        else:
            need = (f"bound {enc.upper:.6g} >= {target:g} over a sub-box with a visible eigenvector at "
                    f"its centre: smaller sub-boxes near the visibility boundary (raise max_boxes)")
        left.append(SubBox({n: b[n] for n in prob.names}, enc.upper, lam, need))
    return done("undecided", bound, None, left, len(heap), frac)


def certify_cells(scenario: Scenario | str, x: str, x_edges, y: str, y_edges, box: Mapping[str, Any], *,
                  overrides: Mapping[str, Any] | None = None, target: float = 1.0,
                  max_boxes: int = 300) -> "pd.DataFrame":
    """Certify every cell of a two-parameter grid together with a box of the others.

    Cell ``[x_i, x_{i+1}] x [y_j, y_{j+1}]`` is certified when Theorem 1 holds for
    every point of the cell *and* of ``box``: the region a map shades as certified
    whatever the other parameters do within their ranges.

    Parameters
    ----------
    scenario : Scenario or str
    x, y : str
        The map's parameters (not in ``box``).
    x_edges, y_edges : sequence of float
        Increasing grid values; the cells lie between neighbours.
    box : mapping
        Ranges of other parameters (:func:`check_box`); empty: the cells alone.
    overrides : mapping, optional
        Parameter overrides applied first.
    target : float
        Required ``Λ < target``.
    max_boxes : int
        Sub-box budget per cell (beyond it the cell is ``"undecided"``).

    Returns
    -------
    pandas.DataFrame
        One row per cell: ``{x}_lo, {x}_hi, {y}_lo, {y}_hi, answer, bound, boxes``.

    Raises
    ------
    ParameterError
        A bad box, ``x`` or ``y`` in the box, or edges that do not increase.
    """
    import pandas as pd   # only this function needs it

    box = check_box(box) if box else {}    # no box: the cells alone
    for name in (x, y):
        if name in box:
            raise ParameterError(name, box[name], f"a parameter outside the box (`{name}` is a map axis)")
    xe, ye = [float(v) for v in x_edges], [float(v) for v in y_edges]
    for name, e in ((x, xe), (y, ye)):
        if len(e) < 2 or any(not a < b for a, b in zip(e, e[1:])):
            raise ParameterError(name, e, "at least two increasing grid values")
    scenario = load_scenario(scenario, overrides=overrides)
    rows = []
    for j in range(len(ye) - 1):
        for i in range(len(xe) - 1):
            cell = {**box, x: (xe[i], xe[i + 1]), y: (ye[j], ye[j + 1])}
            c = certify(scenario, cell, target=target, max_boxes=max_boxes)
            rows.append({f"{x}_lo": xe[i], f"{x}_hi": xe[i + 1], f"{y}_lo": ye[j], f"{y}_hi": ye[j + 1],
                         "answer": c.answer, "bound": c.bound, "boxes": c.boxes})
    df = pd.DataFrame(rows)
    df.attrs["box"] = {k: list(v) for k, v in box.items()}
    df.attrs["scenario"] = scenario.name
    return df
