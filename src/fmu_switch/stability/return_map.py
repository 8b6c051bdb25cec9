"""Numerical return map of the worst-case system (10): ``Λ_i`` measured on solutions.

Each cone's flow is followed exactly (matrix exponential) from one switching
line to the next; the crossing time comes from :func:`scipy.optimize.brentq`.
The result checks the closed forms (12)-(14) of Theorem 1 ii independently.
"""

from __future__ import annotations

import math

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm
from scipy.optimize import brentq

from .theorem import worst_case_system
from ..threads import small_matrix_work

__all__ = ["NumericalReturnMap", "numerical_lambda", "first_crossing", "flow_shifted"]


@dataclass(frozen=True)
class NumericalReturnMap:
    """``Λ_i`` measured on solutions of (10).

    Attributes
    ----------
    Lambda_1, Lambda_2, Lambda : float or None
        Growth of ``|z|`` across a sector of ``S1`` (from ``ℓ`` to
        ``z2 = 0``), of ``S2`` (from ``z2 = 0`` to ``ℓ``), and their product;
        None when the solution stays in the sector (up to the search horizon).
    t_1, t_2 : float or None
        Time spent in the sector.
    half_turn_error : float or None
        ``|z_end + Λ z_0| / Λ`` for the chained half revolution: 0 up to
        rounding when the solution arrives on the negative ``z1`` axis.
    """

    Lambda_1: float | None
    Lambda_2: float | None
    Lambda: float | None
    t_1: float | None
    t_2: float | None
    half_turn_error: float | None


def flow_shifted(A: np.ndarray, sigma: float, z0: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``e^{(A + σI) t} z0`` for a vector of times (stacked expm).

    Parameters
    ----------
    A : numpy.ndarray
        The 2x2 matrix ``A_i`` of (7).
    sigma : float
        Shift ``σ`` [1/s].
    z0 : numpy.ndarray
        Initial state.
    t : numpy.ndarray
        Times [s].

    Returns
    -------
    numpy.ndarray
        One state per time, ``(len(t), 2)``.
    """
    As = A + sigma * np.eye(2)
    M = expm(t[:, None, None] * As[None, :, :])
    return M @ z0


def first_crossing(A: np.ndarray, z0: np.ndarray, normal: np.ndarray) -> tuple[float, np.ndarray] | None:
    """First ``t > 0`` with ``normal · e^{At} z0 = 0``, and ``log|z(t)|``-safe point.

    The flow is exact (matrix exponential). The search brackets the root on
    a geometric time grid fine enough that two roots (at least half a turn
    apart for complex modes; at most one root otherwise) cannot share a cell,
    then refines with brentq. ``e^{At} = e^{-σt} e^{(A+σI)t}`` with
    ``σ = B/2`` keeps the numbers representable: the sign of the line
    function does not depend on the factor ``e^{-σt}``.

    Parameters
    ----------
    A : numpy.ndarray
        The 2x2 matrix ``A_i`` of the cone's mode.
    z0 : numpy.ndarray
        Start on one switching line.
    normal : numpy.ndarray
        Normal of the switching line to reach.

    Returns
    -------
    (float, numpy.ndarray) or None
        Crossing time [s] and the state there, or None when the solution
        never reaches the line (trapped along a visible eigenvector).
    """
    K, B = -A[1, 0], -A[1, 1]
    sigma = B / 2.0
    disc = B * B - 4.0 * K
    fast = math.sqrt(K) if disc < 0 else (B + math.sqrt(max(disc, 0.0))) / 2.0
    if disc < 0:
        t_max = math.pi / (0.5 * math.sqrt(-disc))  # the line is met within half a period
    else:
        spread = math.sqrt(max(disc, 0.0))  # λ_b - λ_a
        # e^{(A+σI)t} grows like e^{spread t/2}: keep that below e^300. A root beyond
        # needs ρ < e^{-600} in (14), an eigenvector on ℓ to within rounding.
        # Repeated root: polynomial growth only.
        t_max = 600.0 / spread if spread > 0 else 700.0 / sigma
    t_min = 1e-7 / fast
    n = int(math.ceil(math.log(t_max / t_min) / math.log(1.01))) + 1
    t = np.concatenate([[0.0], np.geomspace(t_min, t_max, n)])
    with np.errstate(over="ignore", invalid="ignore"):
        h = flow_shifted(A, sigma, z0, t) @ normal
    bad = np.nonzero(~np.isfinite(h))[0]
    if bad.size:  # beyond representable numbers: search only before
        h, t = h[:bad[0]], t[:bad[0]]
    sign0 = np.sign(h[0])
    changed = np.nonzero(np.sign(h[1:]) != sign0)[0]
    if changed.size == 0:
        return None
    k = changed[0] + 1
    f = lambda tt: float(flow_shifted(A, sigma, z0, np.array([tt]))[0] @ normal)  # noqa: E731
    tc = brentq(f, t[k - 1], t[k], xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)
    zs = flow_shifted(A, sigma, z0, np.array([tc]))[0]
    z = zs * math.exp(-sigma * tc)
    if not (np.all(np.isfinite(z)) and np.linalg.norm(z) > 1e-250):
        # decayed below 1e-250 before leaving: the solution has converged inside the
        # cone (a visible or, within REPEATED_RTOL, almost visible eigenvector)
        return None
    return tc, z


@small_matrix_work()
def numerical_lambda(K1: float, B1: float, K2: float, B2: float) -> NumericalReturnMap:
    """Measure ``Λ_1, Λ_2`` on solutions of the worst-case system (10).

    Starting at ``z = (1, 0)`` the solution enters ``S2``; mode 2 is
    followed exactly (``expm``) until it meets ``ℓ`` (brentq on
    ``ΔK z1 + ΔB z2``), giving ``Λ_2 = |z|``. From there (or, if ``S2``
    traps the solution, from the unit entry point of ``ℓ``) mode 1 is followed
    until ``z2 = 0``, giving ``Λ_1``.

    Parameters
    ----------
    K1, B1, K2, B2 : float
        Mode gains, all > 0, ``K2 > K1``.

    Returns
    -------
    NumericalReturnMap

    Raises
    ------
    ParameterError, AnalysisError
        As :func:`worst_case_system`.
    """
    wc = worst_case_system(K1, B1, K2, B2)
    z0 = np.array([1.0, 0.0])
    cross2 = first_crossing(wc.A(2), z0, wc.line_normal)
    if cross2 is None:
        t2 = L2 = None
        start1 = wc.line_entry
    else:
        t2, za = cross2
        L2 = float(np.linalg.norm(za))
        start1 = za / L2
    cross1 = first_crossing(wc.A(1), start1, np.array([0.0, 1.0]))
    if cross1 is None:
        t1 = L1 = None
    else:
        t1, zb = cross1
        L1 = float(np.linalg.norm(zb))
    Lam = L1 * L2 if (L1 is not None and L2 is not None) else None
    err = None
    if Lam is not None:
        z_end = zb * L2
        err = float(np.linalg.norm(z_end + Lam * z0) / Lam)
    return NumericalReturnMap(L1, L2, Lam, t1, t2, err)
