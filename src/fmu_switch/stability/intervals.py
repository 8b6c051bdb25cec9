"""Outward-rounded interval arithmetic on floats, for proofs over boxes.

Why a small module of our own: the certificate of a box
(:mod:`fmu_switch.stability.box`) evaluates a few dozen operations per
sub-box, tens of thousands of times; mpmath's ``iv`` context is rigorous but
has no ``atan``/``atanh`` and costs about 3 µs an operation, and the other
interval libraries on PyPI are either unmaintained or C extensions without
wheels here. This module is the smallest thing that is still a proof:

* ``+ - * /`` and ``sqrt`` on IEEE 754 doubles are correctly rounded (the
  standard requires it), so the exact result lies within half an ulp of the
  computed one; moving each bound one ulp outward (``math.nextafter``)
  encloses it.
* The elementary functions (``exp``, ``atan``, ``atanh``) are evaluated at the
  bounds, where they are monotone, by mpmath at 113 bits from the exact float
  inputs (mpmath's functions are accurate to the working precision with guard
  bits), then rounded to a float and moved one ulp outward: the error of
  the 113-bit value is some 2^-110 relative, far inside that ulp. The one
  subtraction that can cancel, ``ρ² + σ`` in :func:`exit_time`, is exact at
  113 bits when it cancels (the square of a double has 106 bits, and operands
  whose exponents differ by more than a bit or two cannot cancel).

Nothing here is sampled: every function returns bounds that contain the exact
real value for every point of its input intervals.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mpmath

__all__ = ["Interval", "point", "exp_bounds", "sin_bounds", "cos_bounds", "exit_time",
           "exit_time_lower"]

_INF = math.inf
_ctx = mpmath.MPContext()
_ctx.prec = 113  # bits for the elementary functions at interval bounds


def _down(x: float) -> float:
    return math.nextafter(x, -_INF)


def _up(x: float) -> float:
    return math.nextafter(x, _INF)


def _mp_down(x) -> float:
    """A float <= the mpmath number ``x`` (rounded, then one ulp down)."""
    if _ctx.isinf(x):
        return float(x)
    return _down(float(x))


def _mp_up(x) -> float:
    """A float >= the mpmath number ``x``."""
    if _ctx.isinf(x):
        return float(x)
    return _up(float(x))


@dataclass(frozen=True, slots=True)
class Interval:
    """A closed interval ``[lo, hi]`` of reals with outward-rounded operations.

    Attributes
    ----------
    lo, hi : float
        Bounds, ``lo <= hi``; infinite bounds are allowed where a quantity is
        unbounded (an exit time that may be infinite).
    """

    lo: float
    hi: float

    def __post_init__(self):
        if not self.lo <= self.hi:  # also refuses NaN
            raise ValueError(f"not an interval: [{self.lo!r}, {self.hi!r}]")

    # -- arithmetic ---------------------------------------------------------
    def __add__(self, other: "Interval | float") -> "Interval":
        o = _as_interval(other)
        return Interval(_down(self.lo + o.lo), _up(self.hi + o.hi))

    __radd__ = __add__

    def __neg__(self) -> "Interval":
        return Interval(-self.hi, -self.lo)

    def __sub__(self, other: "Interval | float") -> "Interval":
        o = _as_interval(other)
        return Interval(_down(self.lo - o.hi), _up(self.hi - o.lo))

    def __rsub__(self, other: float) -> "Interval":
        return _as_interval(other) - self

    def __mul__(self, other: "Interval | float") -> "Interval":
        o = _as_interval(other)
        p = (self.lo * o.lo, self.lo * o.hi, self.hi * o.lo, self.hi * o.hi)
        return Interval(_down(min(p)), _up(max(p)))

    __rmul__ = __mul__

    def __truediv__(self, other: "Interval | float") -> "Interval":
        o = _as_interval(other)
        if o.lo <= 0.0 <= o.hi:
            raise ZeroDivisionError(f"interval division by {o}, which contains 0")
        q = (self.lo / o.lo, self.lo / o.hi, self.hi / o.lo, self.hi / o.hi)
        return Interval(_down(min(q)), _up(max(q)))

    def __rtruediv__(self, other: float) -> "Interval":
        return _as_interval(other) / self

    def square(self) -> "Interval":
        """``{x² : x in self}`` (0 where the interval contains 0)."""
        a, b = abs(self.lo), abs(self.hi)
        lo = 0.0 if self.lo <= 0.0 <= self.hi else _down(min(a, b) ** 2)
        return Interval(max(lo, 0.0), _up(max(a, b) ** 2))

    def sqrt(self) -> "Interval":
        """``{√x : x in self, x >= 0}``; the part below 0 is dropped (the
        callers use it where a negative value means a zero factor)."""
        if self.hi < 0.0:
            raise ValueError(f"square root of {self}, which is negative")
        lo = 0.0 if self.lo <= 0.0 else max(_down(math.sqrt(self.lo)), 0.0)
        return Interval(lo, _up(math.sqrt(self.hi)))

    # -- queries ------------------------------------------------------------
    def __contains__(self, x: float) -> bool:
        return self.lo <= x <= self.hi

    @property
    def width(self) -> float:
        """``hi - lo``."""
        return self.hi - self.lo

    def __repr__(self) -> str:
        return f"[{self.lo!r}, {self.hi!r}]"


def _as_interval(x) -> Interval:
    return x if isinstance(x, Interval) else point(x)


def point(x: float) -> Interval:
    """The degenerate interval ``[x, x]`` of a float (exact).

    Parameters
    ----------
    x : float

    Returns
    -------
    Interval
    """
    x = float(x)
    return Interval(x, x)


def exp_bounds(x: Interval) -> Interval:
    """``exp`` over an interval (monotone: the bounds' images, outward).

    Parameters
    ----------
    x : Interval

    Returns
    -------
    Interval
    """
    lo = 0.0 if x.lo == -_INF else max(_mp_down(_ctx.exp(_ctx.mpf(x.lo))), 0.0)
    hi = _INF if x.hi == _INF else _mp_up(_ctx.exp(_ctx.mpf(x.hi)))
    return Interval(lo, hi)


def _periodic_bounds(x: Interval, f, peak: float, trough: float) -> Interval:
    """Range of a 2π-periodic ``f`` in ``[-1, 1]`` with maxima at ``peak + 2kπ`` and
    minima at ``trough + 2kπ``: its values at the ends, and ±1 where an extremum lies
    inside (decided at 113 bits)."""
    a, b = _ctx.mpf(x.lo), _ctx.mpf(x.hi)
    if b - a >= 2 * _ctx.pi:
        return Interval(-1.0, 1.0)
    fa, fb = f(a), f(b)
    lo, hi = _mp_down(min(fa, fb)), _mp_up(max(fa, fb))

    def inside(c):
        k = _ctx.ceil((a - c) / (2 * _ctx.pi))
        return c + 2 * k * _ctx.pi <= b
    if inside(_ctx.mpf(peak) * _ctx.pi):
        hi = 1.0
    if inside(_ctx.mpf(trough) * _ctx.pi):
        lo = -1.0
    return Interval(max(lo, -1.0), min(hi, 1.0))


def sin_bounds(x: Interval) -> Interval:
    """``sin`` over an interval.

    Parameters
    ----------
    x : Interval
        Radians.

    Returns
    -------
    Interval
    """
    return _periodic_bounds(x, _ctx.sin, 0.5, -0.5)


def cos_bounds(x: Interval) -> Interval:
    """``cos`` over an interval.

    Parameters
    ----------
    x : Interval
        Radians.

    Returns
    -------
    Interval
    """
    return _periodic_bounds(x, _ctx.cos, 0.0, 1.0)


def _exit_time_mp(rho: float, sigma: float):
    """The exit time ``T(ρ, σ)`` at one point, as a 113-bit mpmath number (or inf)."""
    r, s = _ctx.mpf(rho), _ctx.mpf(sigma)
    if s > 0:  # complex eigenvalues: ν = √σ, T = arg(ρ + iν)/ν
        nu = _ctx.sqrt(s)
        if r > 0:
            return _ctx.atan(nu / r) / nu
        return (_ctx.pi / 2 + _ctx.atan(-r / nu)) / nu
    if s == 0:  # repeated eigenvalue
        return 1 / r if r > 0 else _ctx.inf
    # real eigenvalues: μ = √-σ; the line is reached only if ρ > μ (else the
    # eigenvector is visible, Definition 2, and the solution never leaves)
    if not (r > 0 and r * r + s > 0):   # ρ² - μ², exact at 113 bits where it cancels
        return _ctx.inf
    mu = _ctx.sqrt(-s)
    # atanh(μ/ρ) = ½ log((ρ + μ)/(ρ - μ)), with ρ - μ = (ρ² + σ)/(ρ + μ): no cancellation
    return _ctx.log((r + mu) ** 2 / (r * r + s)) / (2 * mu)


def exit_time_lower(rho: float, sigma: float) -> float:
    """A float ``<= T(ρ, σ)`` at one point (``inf`` where the sector is never left).

    Parameters
    ----------
    rho, sigma : float
        ``ρ`` and ``σ >= -1`` (see :func:`exit_time`).

    Returns
    -------
    float
    """
    return _mp_down(_exit_time_mp(rho, sigma))


def exit_time(rho: Interval, sigma: Interval) -> Interval:
    """Enclosure of the dimensionless exit time ``T(ρ, σ)`` over a box.

    ``T`` is decreasing in ``ρ`` and in ``σ`` (proved in ``docs/analysis.md``,
    section "Certified for a box"), so its range over the box
    ``[ρ] x [σ]`` is ``[T(ρ_hi, σ_hi), T(ρ_lo, σ_lo)]``: exact up to the
    rounding of the two corner values.

    Parameters
    ----------
    rho, sigma : Interval
        ``ρ`` (any real) and ``σ >= -1``.

    Returns
    -------
    Interval
        ``[T_lo, T_hi]``; ``T_hi`` (and ``T_lo``) may be ``inf``.
    """
    return Interval(_mp_down(_exit_time_mp(rho.hi, sigma.hi)),
                    _mp_up(_exit_time_mp(rho.lo, sigma.lo)))
