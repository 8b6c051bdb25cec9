"""Certificate of the switched closed loop: Lemma 1, Definition 2, Theorem 1.

For ``K2 > K1`` the slowest-converging switching of the unperturbed error
dynamics (9) is the conewise linear *worst-case system* (10) of Lemma 1,

.. math:: \\dot z = A_i z, \\; z \\in S_i, \\quad
          S_1 = \\{z_2(\\Delta K z_1 + \\Delta B z_2) \\le 0\\}, \\;
          S_2 = \\{z_2(\\Delta K z_1 + \\Delta B z_2) > 0\\},

with ``ΔK = K1 - K2 < 0``, ``ΔB = B1 - B2``. Its switching lines are the
``z1`` axis ``z2 = 0`` and the line ``ℓ: ΔK z1 + ΔB z2 = 0`` on which
``A1 z = A2 z`` (the vector field is continuous there). Each of ``S1, S2``
is a double cone (two opposite sectors); solutions turn clockwise.

Theorem 1 certifies GUAS of (10), hence (Lemma 2, Theorem 2) ISS of the
closed loop (7) for every trajectory satisfying Assumption 1, when

* i.a: ``A1`` has a visible eigenvector in ``S1`` (11), or
* i.b.1 / i.b.2: ``A2`` has one in ``S2``, or
* ii: there is none and ``Λ = Λ1 Λ2 < 1`` with ``Λ_i`` from (12), (13) or
  (14) by eigenvalue case.

``Λ_i`` is the factor by which ``|z|`` (Euclidean) grows while the solution
crosses one sector of ``S_i``: from ``z2 = 0`` to ``ℓ`` in ``S2``, from ``ℓ``
to ``z2 = 0`` in ``S1``. ``Λ`` is therefore the growth over one visit of each
cone, i.e. over half a revolution (the map from the positive to the negative
``z1`` axis is ``z -> -Λ z``); over a full turn ``|z|`` grows by ``Λ**2``.
:func:`numerical_lambda` measures exactly this with exact per-cone flows
(matrix exponential) and crossing times from :func:`scipy.optimize.brentq`.

Deviations from the printed formulas (each verified against the numerical
return map, see ``tests/test_stability.py`` and ``docs/analysis.md``):

* (11) lacks the condition ``ΔB < 0``: for ``ΔB >= 0`` no eigenvector of
  ``A1`` (all of the form ``(1, λ)``, ``λ < 0``) lies in ``S1``, yet the printed
  inequality holds trivially (its left side is negative).
* (13) prints the factor ``|B_i L / (2ΔK - B_i ΔB)|`` without the exponent
  ``(-1)^i`` that (12) and (14) carry; the return map needs it (for i = 1 the
  factor is inverted).
* (14) writes ``K L``; it is ``K_i L``.
* (12) as printed (exponent ``(-1)^i`` on the bracket, ``(-1)^i`` inside the
  arctangent) is right; ``arctan(a/Q)`` is evaluated as ``arctan2(a, Q)``,
  equal modulo π and defined for ``Q = 0``.

The public entry point is :func:`analyze`; :func:`theorem1` is its fast core
on four numbers (no python-control), used by the design tools at the end:

* :func:`design`: the smallest (or largest) value of one parameter for which
  the design is certified with margin: ``Λ < target`` (Theorem 1 ii) or a
  visible eigenvector with a stable eigenvalue (Theorem 1 i, no bouncing).
  A log-spaced scan brackets the boundary, :func:`scipy.optimize.brentq` on
  ``log Λ - log target`` over ``log p`` refines it.
* :func:`stability_map`: ``Λ`` over a log grid of two parameters, as a
  DataFrame, a CSV and a PNG with the ``Λ = target`` contour and the
  visible-eigenvector regions hatched.
* :func:`phase_portrait`: the worst-case system (10) with its cones and
  switching lines, as Fig. 1 of the paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pandas as pd
from scipy.linalg import expm
from scipy.optimize import brentq

from .errors import AnalysisError, ParameterError
from .modes import ModeGains, ReducedModelCheck, eigen_case, mode_gains, modes, reduced_model_check
from .params import PARAMETER_NAMES, Scenario, Wrist, load_scenario

__all__ = [
    "WorstCaseSystem",
    "worst_case_system",
    "Eigenvector",
    "visible_eigenvectors",
    "lambda_i",
    "Theorem1",
    "theorem1",
    "NumericalReturnMap",
    "numerical_lambda",
    "StabilityResult",
    "analyze",
    "DESIGN_PARAMETERS",
    "UNITS",
    "DesignResult",
    "design",
    "parse_axis",
    "StabilityMap",
    "stability_map",
    "phase_portrait",
]

CONDITIONS = ("i.a", "i.b.1", "i.b.2", "ii", "none")


# --------------------------------------------------------------------------
# Lemma 1: the worst-case system
# --------------------------------------------------------------------------

def _check_gains(K1, B1, K2, B2):
    out = []
    for name, v in (("K1", K1), ("B1", B1), ("K2", K2), ("B2", B2)):
        try:
            f = float(v)
        except (TypeError, ValueError):
            raise ParameterError(name, v, "a finite number > 0") from None
        if not (math.isfinite(f) and f > 0):
            raise ParameterError(name, v, "a finite number > 0")
        out.append(f)
    K1, B1, K2, B2 = out
    if not K2 > K1:
        raise AnalysisError(
            f"Lemma 1 and Theorem 1 need K2 > K1 (a wall stiffer than the motion "
            f"controller), found K1 = {K1:g}, K2 = {K2:g}; for K2 <= K1 the "
            f"worst-case switching is a different system, so no certificate is given")
    return K1, B1, K2, B2


@dataclass(frozen=True, slots=True)
class WorstCaseSystem:
    """The conewise linear system (10) of Lemma 1 (requires ``K2 > K1``).

    Attributes
    ----------
    K1, B1, K2, B2 : float
        Mode gains of (7).
    """

    K1: float
    B1: float
    K2: float
    B2: float

    @property
    def dK(self) -> float:
        """``ΔK = K1 - K2 < 0``."""
        return self.K1 - self.K2

    @property
    def dB(self) -> float:
        """``ΔB = B1 - B2``."""
        return self.B1 - self.B2

    @property
    def L(self) -> float:
        """``L = sqrt(ΔK² + ΔB²)`` of (12)."""
        return math.hypot(self.dK, self.dB)

    def A(self, i: int) -> np.ndarray:
        """``A_i`` of (7)."""
        K, B = (self.K1, self.B1) if i == 1 else (self.K2, self.B2)
        return np.array([[0.0, 1.0], [-K, -B]])

    def gains(self, i: int) -> tuple[float, float]:
        """``(K_i, B_i)``."""
        return (self.K1, self.B1) if i == 1 else (self.K2, self.B2)

    @property
    def line_normal(self) -> np.ndarray:
        """Normal ``(ΔK, ΔB)`` of the switching line ``ℓ``."""
        return np.array([self.dK, self.dB])

    @property
    def line_entry(self) -> np.ndarray:
        """Unit vector on ``ℓ`` where a solution leaving the positive ``z1``
        axis (in ``S2``) enters ``S1``: ``(-ΔB, ΔK)/L`` (``z2 < 0``)."""
        return np.array([-self.dB, self.dK]) / self.L

    def switching_function(self, z) -> np.ndarray:
        """``s(z) = z2 (ΔK z1 + ΔB z2)``; ``S1: s <= 0``, ``S2: s > 0`` (Lemma 1)."""
        z = np.asarray(z, dtype=float)
        return z[..., 1] * (self.dK * z[..., 0] + self.dB * z[..., 1])

    def cone(self, z) -> np.ndarray:
        """Index (1 or 2) of the cone of Lemma 1 containing ``z``."""
        return np.where(self.switching_function(z) <= 0.0, 1, 2)

    def vector_field(self, z) -> np.ndarray:
        """Right-hand side of (10) at a single point ``z``."""
        z = np.asarray(z, dtype=float)
        return self.A(int(self.cone(z))) @ z


def worst_case_system(K1: float, B1: float, K2: float, B2: float) -> WorstCaseSystem:
    """Lemma 1's worst-case system for the given gains.

    Parameters
    ----------
    K1, B1, K2, B2 : float
        Mode gains of (7), all > 0.

    Returns
    -------
    WorstCaseSystem

    Raises
    ------
    ParameterError
        If a gain is not a positive finite number.
    AnalysisError
        If ``K2 <= K1``: Lemma 1 does not apply.
    """
    return WorstCaseSystem(*_check_gains(K1, B1, K2, B2))


# --------------------------------------------------------------------------
# Definition 2: visible eigenvectors
# --------------------------------------------------------------------------

@dataclass(frozen=True, slots=True)
class Eigenvector:
    """A real eigenvector of ``A_i`` and whether it is visible in ``S_i``.

    Attributes
    ----------
    mode : int
        ``i``.
    eigenvalue : float
        ``λ < 0``.
    vector : ndarray
        ``(1, λ)/|(1, λ)|``.
    visible : bool
        True if the line through it meets the closure of ``S_i`` (Definition 2;
        ``S_i`` is symmetric under ``z -> -z``).
    """

    mode: int
    eigenvalue: float
    vector: np.ndarray
    visible: bool


def _visible(wc: WorstCaseSystem, i: int, lam: float) -> bool:
    # v = (1, λ): s(v) = λ (ΔK + ΔB λ); closure of S1: s <= 0, closure of S2: s >= 0 (Lemma 1)
    s = lam * (wc.dK + wc.dB * lam)
    return s <= 0.0 if i == 1 else s >= 0.0


def _real_eigenvalues(K: float, B: float) -> list[float]:
    case = eigen_case(K, B)
    if case == "complex":
        return []
    if case == "repeated":
        return [-B / 2.0]
    root = math.sqrt(B * B - 4.0 * K)
    return [(-B - root) / 2.0, (-B + root) / 2.0]  # λ_a, λ_b of (14)


def visible_eigenvectors(wc: WorstCaseSystem) -> list[Eigenvector]:
    """All real eigenvectors of ``A1, A2`` with their visibility (Definition 2).

    Parameters
    ----------
    wc : WorstCaseSystem

    Returns
    -------
    list of Eigenvector
        Empty when both modes have complex eigenvalues.
    """
    out = []
    for i in (1, 2):
        for lam in _real_eigenvalues(*wc.gains(i)):
            v = np.array([1.0, lam]) / math.hypot(1.0, lam)
            out.append(Eigenvector(i, lam, v, _visible(wc, i, lam)))
    return out


def _visible_by_theorem(wc: WorstCaseSystem) -> dict[str, bool]:
    """Conditions i.a (11), i.b.1, i.b.2 as closed-form inequalities.

    Used as a cross-check of the geometric test; (11) carries the ``ΔB < 0``
    the printed version lacks (module docstring). Boundaries are closed, as
    the closure in Definition 2 asks.
    """
    K1, B1, K2, B2, dK, dB = wc.K1, wc.B1, wc.K2, wc.B2, wc.dK, wc.dB
    ia = ib1 = ib2 = False
    if eigen_case(K1, B1) != "complex":
        r1 = math.sqrt(max(B1 * B1 - 4 * K1, 0.0))
        # (11), with ΔB < 0 added; 2K1/(B1 - r1) = (B1 + r1)/2 = |λ_a|
        ia = dB < 0 and dK / dB <= (B1 + r1) / 2.0
    if eigen_case(K2, B2) != "complex":
        r2 = math.sqrt(max(B2 * B2 - 4 * K2, 0.0))
        ib1 = dB < 0 and dK / dB >= 2.0 * K2 / (B2 + r2)  # i.b.1
        ib2 = dB >= 0  # i.b.2
    return {"i.a": ia, "i.b.1": ib1, "i.b.2": ib2}


# --------------------------------------------------------------------------
# Theorem 1 ii: Λ_i in closed form
# --------------------------------------------------------------------------

def lambda_i(i: int, K: float, B: float, dK: float, dB: float) -> float | None:
    """Growth factor ``Λ_i`` of ``|z|`` across one sector of ``S_i``.

    Parameters
    ----------
    i : {1, 2}
        Mode / cone index.
    K, B : float
        ``K_i, B_i`` > 0.
    dK, dB : float
        ``ΔK = K1 - K2 < 0`` and ``ΔB = B1 - B2``.

    Returns
    -------
    float or None
        ``Λ_i`` from (12) (complex), (13) (repeated) or (14) (real
        eigenvalues); ``None`` when the solution never leaves the sector
        (a visible eigenvector of ``A_i`` in ``S_i``).

    Raises
    ------
    ValueError
        If ``i`` is not 1 or 2.

    Notes
    -----
    ``s = (-1)^i``. With ``L = sqrt(ΔK² + ΔB²)`` and ``Q = B ΔK - 2 K ΔB``:

    .. math::
        \\Lambda_i = \\left(\\frac{2 K L}{\\sqrt{4\\omega^2\\Delta K^2 + Q^2}}\\right)^{s}
                     e^{-\\frac{B}{2\\omega}\\varphi}                    \\quad (12)

        \\Lambda_i = \\left|\\frac{B L}{2\\Delta K - B\\Delta B}\\right|^{s}
                     e^{s\\frac{2\\Delta K}{2\\Delta K - B\\Delta B}}    \\quad (13)

        \\Lambda_i = \\left|\\frac{\\Delta K\\lambda_b + K\\Delta B}{K L}\\right|^{\\phi_1}
                     \\left|\\frac{\\Delta K\\lambda_a + K\\Delta B}{K L}\\right|^{\\phi_2}
                                                                        \\quad (14)

    The bracket of (12) is the printed ``(K/ω)((ΔK)²/L² + Q²/(4ω²L²))^{-1/2}``
    rewritten without the division by ``ω`` (same value, no cancellation near
    a repeated root). In (13) the exponent ``s`` on the first factor is our
    correction (module docstring).
    """
    if i not in (1, 2):
        raise ValueError(f"`i` must be 1 or 2, found {i!r}")
    s = -1.0 if i == 1 else 1.0  # (-1)^i
    L = math.hypot(dK, dB)
    case = eigen_case(K, B)
    if case == "complex":
        w = 0.5 * math.sqrt(4.0 * K - B * B)  # ω_i of (12)
        Q = B * dK - 2.0 * K * dB  # Q of (12)
        # (12): φ_i = mod(-arctan((-1)^i 2 ω ΔK / Q), π); arctan2 differs by π at most
        phi = math.fmod(-math.atan2(s * 2.0 * w * dK, Q), math.pi)
        if phi < 0:
            phi += math.pi
        if phi == 0.0:  # pragma: no cover - only for ΔK = 0, excluded by K2 > K1
            phi = math.pi
        amp = 2.0 * K * L / math.hypot(2.0 * w * dK, Q)  # (12) bracket
        return amp ** s * math.exp(-B / (2.0 * w) * phi)  # (12)
    if case == "repeated":
        D = 2.0 * dK - B * dB  # (13) denominator
        # exit time 4|ΔK|/(B|D|): forward t = -4ΔK/(B D) (i = 2), backward τ = 4ΔK/(B D)
        # (i = 1); the sector is left iff that time is positive, i.e. s D > 0
        if not s * D > 0:
            return None
        return abs(B * L / D) ** s * math.exp(s * 2.0 * dK / D)  # (13), exponent s on the factor
    root = math.sqrt(B * B - 4.0 * K)
    la, lb = (-B - root) / 2.0, (-B + root) / 2.0  # λ_a, λ_b of (14)
    Pa = dK * la + K * dB  # ΔK λ_a + K_i ΔB
    Pb = dK * lb + K * dB  # ΔK λ_b + K_i ΔB
    rho = Pa / Pb
    # exit time t = ln(ρ)/(λ_a - λ_b) forward (i = 2) or τ = ln(ρ)/(λ_b - λ_a) backward (i = 1)
    if not (rho > 0 and ((rho < 1) if i == 2 else (rho > 1))):
        return None
    phi1 = s * la / (lb - la)  # φ_1 of (14)
    phi2 = s * lb / (la - lb)  # φ_2 of (14)
    KL = K * L  # printed "K L"; it is K_i L
    return math.exp(phi1 * math.log(abs(Pb / KL)) + phi2 * math.log(abs(Pa / KL)))  # (14)


@dataclass(frozen=True)
class Theorem1:
    """Outcome of Theorem 1 on four gains.

    Attributes
    ----------
    guas : bool
        Certified: the origin of (10) is GUAS, so (7) is ISS (Theorem 2).
    condition : str
        First condition that holds, in the order ``"i.a", "i.b.1", "i.b.2",
        "ii"``; ``"none"`` if none holds.
    conditions : dict
        Every condition with its truth value.
    Lambda_1, Lambda_2, Lambda : float or None
        ``Λ_i`` (None where the sector is never left) and ``Λ = Λ1 Λ2``.
    eigenvectors : list of Eigenvector
        Real eigenvectors with visibility.
    system : WorstCaseSystem
    """

    guas: bool
    condition: str
    conditions: dict
    Lambda_1: float | None
    Lambda_2: float | None
    Lambda: float | None
    eigenvectors: list
    system: WorstCaseSystem

    @property
    def visible(self) -> bool:
        """True if some eigenvector is visible (condition i)."""
        return any(e.visible for e in self.eigenvectors)


def theorem1(K1: float, B1: float, K2: float, B2: float) -> Theorem1:
    """Theorem 1 on the mode gains of (7).

    Parameters
    ----------
    K1, B1, K2, B2 : float
        Mode gains, all > 0, ``K2 > K1``.

    Returns
    -------
    Theorem1

    Raises
    ------
    ParameterError
        If a gain is not a positive finite number.
    AnalysisError
        If ``K2 <= K1`` (Lemma 1 does not apply).
    """
    wc = worst_case_system(K1, B1, K2, B2)
    eig = visible_eigenvectors(wc)
    vis1 = any(e.visible for e in eig if e.mode == 1)
    vis2 = any(e.visible for e in eig if e.mode == 2)
    conds = {
        "i.a": vis1,  # (11)
        "i.b.1": vis2 and wc.dB < 0,  # i.b.1
        "i.b.2": vis2 and wc.dB >= 0,  # i.b.2
    }
    L1 = None if vis1 else lambda_i(1, wc.K1, wc.B1, wc.dK, wc.dB)
    L2 = None if vis2 else lambda_i(2, wc.K2, wc.B2, wc.dK, wc.dB)
    Lam = L1 * L2 if (L1 is not None and L2 is not None) else None  # Theorem 1 ii
    conds["ii"] = (not vis1 and not vis2) and Lam is not None and Lam < 1.0
    condition = next((c for c in CONDITIONS[:-1] if conds[c]), "none")
    return Theorem1(condition != "none", condition, conds, L1, L2, Lam, eig, wc)


# --------------------------------------------------------------------------
# Numerical return map
# --------------------------------------------------------------------------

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


def _flow_shifted(A: np.ndarray, sigma: float, z0: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``e^{(A + σI) t} z0`` for a vector of times (stacked expm)."""
    As = A + sigma * np.eye(2)
    M = expm(t[:, None, None] * As[None, :, :])
    return M @ z0


def _first_crossing(A: np.ndarray, z0: np.ndarray, normal: np.ndarray) -> tuple[float, np.ndarray] | None:
    """First ``t > 0`` with ``normal · e^{At} z0 = 0``, and ``log|z(t)|``-safe point.

    The flow is exact (matrix exponential). The search brackets the root on
    a geometric time grid fine enough that two roots (at least half a turn
    apart for complex modes; at most one root otherwise) cannot share a cell,
    then refines with brentq. ``e^{At} = e^{-σt} e^{(A+σI)t}`` with
    ``σ = B/2`` keeps the numbers representable: the sign of the line
    function does not depend on the factor ``e^{-σt}``.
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
        h = _flow_shifted(A, sigma, z0, t) @ normal
    bad = np.nonzero(~np.isfinite(h))[0]
    if bad.size:  # beyond representable numbers: search only before
        h, t = h[:bad[0]], t[:bad[0]]
    sign0 = np.sign(h[0])
    changed = np.nonzero(np.sign(h[1:]) != sign0)[0]
    if changed.size == 0:
        return None
    k = changed[0] + 1
    f = lambda tt: float(_flow_shifted(A, sigma, z0, np.array([tt]))[0] @ normal)  # noqa: E731
    tc = brentq(f, t[k - 1], t[k], xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)
    zs = _flow_shifted(A, sigma, z0, np.array([tc]))[0]
    z = zs * math.exp(-sigma * tc)
    if not (np.all(np.isfinite(z)) and np.linalg.norm(z) > 1e-250):
        # decayed below 1e-250 before leaving: the solution has converged inside the
        # cone (a visible or, within REPEATED_RTOL, almost visible eigenvector)
        return None
    return tc, z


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
    cross2 = _first_crossing(wc.A(2), z0, wc.line_normal)
    if cross2 is None:
        t2 = L2 = None
        start1 = wc.line_entry
    else:
        t2, za = cross2
        L2 = float(np.linalg.norm(za))
        start1 = za / L2
    cross1 = _first_crossing(wc.A(1), start1, np.array([0.0, 1.0]))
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


# --------------------------------------------------------------------------
# The result object and analyze()
# --------------------------------------------------------------------------

def _num(v):
    v = complex(v)
    return float(v.real) if v.imag == 0 else [float(v.real), float(v.imag)]


@dataclass(frozen=True)
class StabilityResult:
    """Everything :func:`analyze` finds about a design.

    Attributes
    ----------
    scenario : str
        Scenario name.
    guas : bool
        Certified by Theorem 1 (GUAS of (10), hence ISS of (7)).
    condition : str
        ``"i.a"``, ``"i.b.1"``, ``"i.b.2"``, ``"ii"`` or ``"none"``.
    conditions : dict
        Each condition of Theorem 1 with its truth value.
    K1, B1, K2, B2 : float
        Mode gains, (8a)-(8b) or (20).
    Lambda, Lambda_1, Lambda_2 : float or None
        Closed forms (12)-(14); None where not defined (visible eigenvector).
    numerical : NumericalReturnMap or None
        The same measured on solutions of (10).
    modes : tuple of Mode
        Free motion and contact.
    eigenvectors : list of Eigenvector
        Real eigenvectors and their visibility.
    compliant : bool
        True with a wrist (reduced wall (18)).
    k_wall, b_wall : float
        Wall in ``K2, B2``: ``k_e, b_e`` or ``k̄_e, b̄_e``.
    reduced_check : tuple of ReducedModelCheck or None
        For a wrist: slow eigenvalues of (15) vs the reduced model.
    explanation : str
        One paragraph saying why.
    """

    scenario: str
    guas: bool
    condition: str
    conditions: dict
    K1: float
    B1: float
    K2: float
    B2: float
    Lambda: float | None
    Lambda_1: float | None
    Lambda_2: float | None
    numerical: NumericalReturnMap | None
    modes: tuple = field(repr=False)
    eigenvectors: list = field(repr=False)
    compliant: bool = False
    k_wall: float = float("nan")
    b_wall: float = float("nan")
    reduced_check: tuple | None = field(default=None, repr=False)
    explanation: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (``None`` -> ``null``, complex as ``[re, im]``)."""
        mode_list = []
        for m in self.modes:
            d = m.to_dict()
            vis = []
            for lam in (m.poles[:1] if m.case == "repeated" else m.poles):
                match = [e for e in self.eigenvectors if e.mode == m.index
                         and np.isclose(e.eigenvalue, complex(lam).real, rtol=1e-12, atol=0)]
                vis.append(bool(match and match[0].visible))
            d["visible"] = vis
            mode_list.append(d)
        num = None
        if self.numerical is not None:
            n = self.numerical
            num = {"Lambda": n.Lambda, "Lambda_1": n.Lambda_1, "Lambda_2": n.Lambda_2,
                   "t_1": n.t_1, "t_2": n.t_2, "half_turn_error": n.half_turn_error}
        return {
            "scenario": self.scenario, "guas": self.guas, "condition": self.condition,
            "conditions": dict(self.conditions),
            "K1": self.K1, "B1": self.B1, "K2": self.K2, "B2": self.B2,
            "Lambda": self.Lambda, "Lambda_1": self.Lambda_1, "Lambda_2": self.Lambda_2,
            "numerical": num, "compliant": self.compliant,
            "k_wall": self.k_wall, "b_wall": self.b_wall,
            "modes": mode_list,
            "reduced_check": None if self.reduced_check is None
            else [r.to_dict() for r in self.reduced_check],
            "explanation": self.explanation,
        }

    def report(self) -> str:
        """A readable multi-line report."""
        f = lambda v: "undefined" if v is None else f"{v:.6g}"  # noqa: E731
        lines = [f"scenario {self.scenario}: "
                 + ("CERTIFIED (GUAS of the worst-case system, ISS of the closed loop)"
                    if self.guas else "NOT certified by Theorem 1"),
                 f"  condition: {self.condition}"]
        wall = "reduced wall (18)" if self.compliant else "wall (2)"
        lines.append(f"  {wall}: k = {self.k_wall:.6g} N/m, b = {self.b_wall:.6g} N s/m")
        lines.append(f"  K1 = {self.K1:.6g} 1/s^2, B1 = {self.B1:.6g} 1/s   (8a)")
        lines.append(f"  K2 = {self.K2:.6g} 1/s^2, B2 = {self.B2:.6g} 1/s   "
                     + ("(20)" if self.compliant else "(8b)"))
        for m in self.modes:
            poles = ", ".join(f"{complex(p):.6g}" for p in m.poles)
            # control.damp gives wn, zeta per pole: one pair for complex poles,
            # one per pole (zeta = 1 each) for real ones; the mode's own are sqrt(K), B/(2 sqrt(K))
            K, B = (self.K1, self.B1) if m.index == 1 else (self.K2, self.B2)
            per_pole = ("" if m.case != "real" else
                        "; per pole (control.damp): wn = " + ", ".join(f"{w:.6g}" for w in m.wn) + " rad/s")
            lines.append(f"  mode {m.index} ({m.name}): {m.case} poles {poles}; "
                         f"wn = {math.sqrt(K):.6g} rad/s, zeta = {B / (2 * math.sqrt(K)):.4g}{per_pole}")
            for e in self.eigenvectors:
                if e.mode == m.index:
                    lines.append(f"    eigenvector ({e.vector[0]:.4g}, {e.vector[1]:.4g}) "
                                 f"lambda = {e.eigenvalue:.6g}: "
                                 + ("visible" if e.visible else "not visible"))
        lines.append(f"  Lambda_1 = {f(self.Lambda_1)}, Lambda_2 = {f(self.Lambda_2)}, "
                     f"Lambda = {f(self.Lambda)}   (Theorem 1 ii)")
        if self.numerical is not None:
            n = self.numerical
            lines.append(f"  numerical return map: Lambda_1 = {f(n.Lambda_1)}, "
                         f"Lambda_2 = {f(n.Lambda_2)}, Lambda = {f(n.Lambda)}")
        if self.reduced_check is not None:
            for r in self.reduced_check:
                lines.append(f"  reduced model (17)-(18) vs full (15), {r.mode}: slow "
                             f"eigenvalues within {100 * r.rel_error:.3g} %")
        lines.append("  " + self.explanation)
        return "\n".join(lines)


def _explain(t: Theorem1) -> str:
    c = t.condition
    if c == "i.a":
        return ("A1 (free motion) has a real eigenvector inside S1 with a stable eigenvalue: "
                "worst-case solutions settle along it without switching (no bouncing).")
    if c in ("i.b.1", "i.b.2"):
        return ("A2 (contact) has a real eigenvector inside S2 with a stable eigenvalue: "
                "worst-case solutions settle in contact without switching (no bouncing).")
    if c == "ii":
        return (f"No visible eigenvector; the worst-case solution keeps switching but |z| "
                f"shrinks by Lambda = {t.Lambda:.4g} < 1 per half revolution (one visit of "
                f"each cone), so bouncing decays.")
    return (f"No visible eigenvector and Lambda = {t.Lambda:.4g} >= 1: the worst-case switching "
            f"grows |z| by that factor per half revolution; more damping in contact (b_f, or "
            f"a wrist with larger b_t) lowers Lambda.")


def analyze(scenario_or_name: Scenario | str, overrides: Mapping[str, Any] | None = None,
            *, check: bool = True) -> StabilityResult:
    """Certify a design with Theorem 1.

    Parameters
    ----------
    scenario_or_name : Scenario or str
        A scenario, a shipped scenario name (``"paper-fig2"``) or a TOML path.
    overrides : mapping, optional
        Flat parameter overrides (``{"b_f": 9000}``).
    check : bool
        Also measure ``Λ_i`` numerically (:func:`numerical_lambda`).

    Returns
    -------
    StabilityResult

    Raises
    ------
    ParameterError
        Unknown parameter or value out of range.
    ScenarioError
        Unknown scenario or unreadable file.
    AnalysisError
        If ``K2 <= K1``.

    Examples
    --------
    >>> from fmu_switch.stability import analyze
    >>> r = analyze("paper-fig5")
    >>> r.guas, r.condition
    (True, 'ii')
    """
    scenario = load_scenario(scenario_or_name, overrides)
    g: ModeGains = mode_gains(scenario)
    t = theorem1(*g.as_tuple())
    num = numerical_lambda(*g.as_tuple()) if check else None
    ms = modes(g)
    red: tuple[ReducedModelCheck, ReducedModelCheck] | None = (
        reduced_model_check(scenario) if scenario.wrist is not None else None)
    return StabilityResult(
        scenario=scenario.name, guas=t.guas, condition=t.condition, conditions=t.conditions,
        K1=g.K1, B1=g.B1, K2=g.K2, B2=g.B2,
        Lambda=t.Lambda, Lambda_1=t.Lambda_1, Lambda_2=t.Lambda_2,
        numerical=num, modes=ms, eigenvectors=t.eigenvectors, compliant=g.compliant,
        k_wall=g.k_wall, b_wall=g.b_wall, reduced_check=red, explanation=_explain(t))


# --------------------------------------------------------------------------
# Design: one-parameter bounds, stability maps, phase portrait
# --------------------------------------------------------------------------

#: parameters that enter K_i, B_i of (8a)-(8b), (18), (20); M_a, M_t and the
#: wall estimates do not (M_a and ke_hat, be_hat only enter w_i).
DESIGN_PARAMETERS = ("M", "b", "k_e", "b_e", "k_p", "k_d", "k_f", "b_f", "k_t", "b_t")

#: SI units of the design parameters
UNITS = {"M": "kg", "b": "N s/m", "k_e": "N/m", "b_e": "N s/m", "k_p": "N/m",
         "k_d": "N s/m", "k_f": "-", "b_f": "N s/m", "k_t": "N/m", "b_t": "N s/m"}

_CLIP = 50.0  # |log Λ| used for "certified by a visible eigenvector" / "not applicable"


def _check_name(name: str) -> str:
    if name not in DESIGN_PARAMETERS:
        allowed = "one of " + ", ".join(DESIGN_PARAMETERS)
        if name in PARAMETER_NAMES:
            allowed += f" (`{name}` does not enter K1, B1, K2, B2)"
        raise ParameterError(name, name, allowed)
    return name


def _check_target(target) -> float:
    try:
        t = float(target)
    except (TypeError, ValueError):
        raise ParameterError("target", target, "a finite number > 0 and <= 1") from None
    if not (math.isfinite(t) and 0 < t <= 1):
        raise ParameterError("target", target, "a finite number > 0 and <= 1")
    return t


def _check_range(name: str, lo, hi) -> tuple[float, float]:
    allowed = "0 < LO < HI, finite (log-spaced range)"
    try:
        lo_f, hi_f = float(lo), float(hi)
    except (TypeError, ValueError):
        raise ParameterError(name, f"{lo}:{hi}", allowed) from None
    if not (math.isfinite(lo_f) and math.isfinite(hi_f) and 0 < lo_f < hi_f):
        raise ParameterError(name, f"{lo}:{hi}", allowed)
    return lo_f, hi_f


def _certificate(scenario: Scenario, name: str, value: float) -> Theorem1 | None:
    """Theorem 1 with one parameter replaced; None if Lemma 1 does not apply."""
    s = scenario.with_overrides({name: value})
    try:
        return theorem1(*mode_gains(s).as_tuple())
    except AnalysisError:
        return None


def _margin(t: Theorem1 | None, target: float) -> float:
    """``log(Λ/target)`` without a visible eigenvector, ``-_CLIP`` with one,
    ``+_CLIP`` where Lemma 1 does not apply (K2 <= K1)."""
    if t is None:
        return _CLIP
    if t.visible:  # Theorem 1 i
        return -_CLIP
    return max(min(math.log(t.Lambda / target), _CLIP), -_CLIP)


@dataclass(frozen=True)
class DesignResult:
    """The bound found by :func:`design`.

    Attributes
    ----------
    parameter : str
        The varied parameter.
    value : float
        The bound: the design is certified (with margin ``target``) just
        on the ``side`` of it.
    side : str
        ``"above"`` (smallest certified value) or ``"below"`` (largest).
    Lambda : float or None
        ``Λ`` at ``value`` (equal to ``target`` at a Λ boundary, None at a
        visibility boundary).
    condition : str
        Theorem 1 condition that holds just inside the certified side.
    target : float
    lo, hi : float
        The searched range.
    at_range_limit : bool
        True when the certified set reaches the end of the range, so the true
        bound lies outside it.
    scenario : str
    limit : str
        What sets the bound: ``"Lambda"`` (``Λ = target``), ``"visibility"``
        (an eigenvector becomes visible), ``"applicability"`` (beyond it
        ``K2 <= K1`` and Theorem 1 does not apply, so nothing is certified
        there) or ``"range"`` (``at_range_limit``).
    """

    parameter: str
    value: float
    side: str
    Lambda: float | None
    condition: str
    target: float
    lo: float
    hi: float
    at_range_limit: bool
    scenario: str
    limit: str = "Lambda"
    other_end: float | None = None
    more: bool = False

    @property
    def interval(self) -> tuple[float, float]:
        """The certified interval found, ``(low, high)`` (a range end where it reaches one)."""
        if self.side == "above":
            return (self.value, self.hi if self.other_end is None else self.other_end)
        return (self.lo if self.other_end is None else self.other_end, self.value)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (``parameter``, ``value``, ``Lambda``, ``interval``, ...)."""
        return {"parameter": self.parameter, "value": self.value, "Lambda": self.Lambda,
                "side": self.side, "condition": self.condition, "target": self.target,
                "range": [self.lo, self.hi], "at_range_limit": self.at_range_limit,
                "limit": self.limit, "scenario": self.scenario,
                "interval": list(self.interval), "bounded_on_both_sides": self.other_end is not None,
                "more_certified_ranges": self.more}

    def report(self) -> str:
        """One readable paragraph."""
        unit = UNITS.get(self.parameter, "")
        cmp = ">" if self.side == "above" else "<"
        lam = "" if self.Lambda is None else f" (Lambda = {self.Lambda:.6g} there)"
        if self.other_end is None:
            where = f"{self.parameter} {cmp} {self.value:.6g} {unit}"
        else:
            a, b = self.interval
            where = f"{a:.6g} < {self.parameter} < {b:.6g} {unit}"
        text = (f"{self.scenario}: certified for {where}{lam}; condition {self.condition} holds "
                f"on that side, target Lambda < {self.target:g}.")
        if self.other_end is not None:
            end = "Above" if self.side == "above" else "Below"
            text += (f" {end} {self.other_end:.6g} the design is not certified"
                     + (" (further out some values are certified again)." if self.more else "."))
        if self.limit == "applicability":
            where = "Below" if self.side == "above" else "Above"
            text += (f" {where} {self.value:.6g} K2 <= K1, where Lemma 1 and Theorem 1 do not "
                     f"apply: the bound is the end of the theory, not a Lambda boundary.")
        elif self.limit == "visibility":
            text += " The bound is where an eigenvector becomes visible (Theorem 1 i)."
        if self.at_range_limit:
            text += (f" The certified set reaches the end of the searched range "
                     f"[{self.lo:g}, {self.hi:g}]; the true bound lies beyond it.")
        return text


def design(scenario_or_name: Scenario | str, vary: str, target: float = 1.0, *,
           overrides: Mapping[str, Any] | None = None, lo: float | None = None,
           hi: float | None = None, largest: bool = False,
           points_per_decade: int = 25) -> DesignResult:
    """Smallest (or largest) value of one parameter that certifies the design.

    Parameters
    ----------
    scenario_or_name : Scenario or str
        The design; ``"paper-fig5"`` etc. or a TOML path.
    vary : str
        One of :data:`DESIGN_PARAMETERS` (``"b_t"``, ``"b_f"``, ...).
    target : float
        Required ``Λ < target``, ``0 < target <= 1``. A visible eigenvector
        with a stable eigenvalue (Theorem 1 i) always counts as certified.
    overrides : mapping, optional
        Other parameter overrides applied first.
    lo, hi : float, optional
        Search range (``0 < lo < hi``); default the current value times
        ``1e-4`` and ``1e4`` (``[1e-3, 1e6]`` when it is 0).
    largest : bool
        Find the largest certified value instead of the smallest.
    points_per_decade : int
        Density of the bracketing scan.

    Returns
    -------
    DesignResult

    Raises
    ------
    ParameterError
        Unknown parameter, bad target or range.
    AnalysisError
        If no value in the range certifies the design.

    Examples
    --------
    >>> from fmu_switch.stability import design
    >>> r = design("paper-fig5", "b_t")
    >>> r.side, round(r.value, 1)
    ('above', 163.8)
    """
    name = _check_name(vary)
    target = _check_target(target)
    scenario = load_scenario(scenario_or_name, overrides)
    current = scenario.parameters().get(name)
    if current is None and name in ("k_t", "b_t"):
        current = getattr(Wrist(), name)  # the default wrist with_overrides would add
    if lo is None or hi is None:
        c = float(current or 0.0)
        d_lo, d_hi = (c * 1e-4, c * 1e4) if c > 0 else (1e-3, 1e6)
        lo = d_lo if lo is None else lo
        hi = d_hi if hi is None else hi
    lo, hi = _check_range(name, lo, hi)
    n = max(int(math.ceil(math.log10(hi / lo) * points_per_decade)) + 1, 3)
    grid = np.geomspace(lo, hi, n)
    certs = [_certificate(scenario, name, p) for p in grid]
    margins = np.array([_margin(t, target) for t in certs])
    ok = margins < 0
    if not ok.any():
        lams = [t.Lambda for t in certs if t is not None and t.Lambda is not None]
        span = (f"; Lambda ranges over [{min(lams):.4g}, {max(lams):.4g}]" if lams else "")
        raise AnalysisError(
            f"no value of `{name}` in [{lo:g}, {hi:g}] gives Lambda < {target:g} or a visible "
            f"eigenvector{span}; widen the range or change another parameter")
    f = lambda logp: _margin(_certificate(scenario, name, math.exp(logp)), target)  # noqa: E731
    idx = np.nonzero(ok)[0]
    if not largest:
        k = int(idx[0])
        at_limit = k == 0
        if at_limit:
            value, inside = lo, lo
        else:
            value = math.exp(brentq(f, math.log(grid[k - 1]), math.log(grid[k]), xtol=1e-13))
            inside = grid[k]
        side = "above"
    else:
        k = int(idx[-1])
        at_limit = k == n - 1
        if at_limit:
            value, inside = hi, hi
        else:
            value = math.exp(brentq(f, math.log(grid[k]), math.log(grid[k + 1]), xtol=1e-13))
            inside = grid[k]
        side = "below"
    at_value = _certificate(scenario, name, value)
    lam = None if at_value is None or at_value.visible else at_value.Lambda
    if at_limit:
        limit = "range"
    else:
        outside = certs[k - 1] if not largest else certs[k + 1]
        if outside is None:
            limit = "applicability"  # K2 <= K1 beyond: Lemma 1 does not apply there
        elif certs[k].visible and not (at_value is not None and not at_value.visible
                                       and at_value.Lambda is not None
                                       and abs(math.log(at_value.Lambda / target)) < 1e-6):
            limit = "visibility"
        else:
            limit = "Lambda"
    t_in = _certificate(scenario, name, float(np.nextafter(value, inside)) if not at_limit else value)
    cond = t_in.condition if t_in is not None else "none"
    if cond == "none":  # exactly on the boundary: take the scan point inside
        cond = certs[k].condition
    # The certified run that starts at the bound need not reach the end of the
    # range (Lambda can rise again): find where it ends, so that the result
    # never claims certified values that are not.
    other_end, more = None, False
    if not largest:
        gaps = np.nonzero(~ok[k:])[0]
        if gaps.size:
            j = k + int(gaps[0])
            other_end = math.exp(brentq(f, math.log(grid[j - 1]), math.log(grid[j]), xtol=1e-13))
            more = bool(ok[j:].any())
    else:
        gaps = np.nonzero(~ok[:k + 1])[0]
        if gaps.size:
            j = int(gaps[-1])
            other_end = math.exp(brentq(f, math.log(grid[j]), math.log(grid[j + 1]), xtol=1e-13))
            more = bool(ok[:j].any())
    return DesignResult(name, float(value), side, lam, cond, target, lo, hi, bool(at_limit),
                        scenario.name, limit, other_end, more)


def parse_axis(text: str) -> tuple[str, float, float]:
    """Parse ``NAME:LO:HI`` as given to ``map --x/--y``.

    Parameters
    ----------
    text : str
        E.g. ``"b_t:10:1000"``.

    Returns
    -------
    (name, lo, hi) : tuple
        Name from :data:`DESIGN_PARAMETERS`, ``0 < lo < hi``.

    Raises
    ------
    ParameterError
        Wrong form, unknown name, non-numeric, non-finite or non-positive
        bounds, or ``LO >= HI``.
    """
    parts = str(text).split(":")
    if len(parts) != 3:
        raise ParameterError(text, text, "the form NAME:LO:HI, e.g. b_t:10:1000")
    name, lo, hi = (p.strip() for p in parts)
    _check_name(name)
    lo_f, hi_f = _check_range(name, lo, hi)
    return name, lo_f, hi_f


@dataclass(frozen=True)
class StabilityMap:
    """Λ over a grid of two parameters.

    Attributes
    ----------
    data : pandas.DataFrame
        One row per grid point: the two parameters, ``K1, B1, K2, B2``,
        ``Lambda, Lambda_1, Lambda_2`` (NaN where undefined), ``guas``,
        ``condition``, ``visible``, ``applicable`` (False where K2 <= K1).
    x, y : tuple
        ``(name, lo, hi)`` of each axis.
    target : float
    png, csv : Path or None
        Files written.
    """

    data: pd.DataFrame = field(repr=False)
    x: tuple
    y: tuple
    target: float
    png: Path | None = None
    csv: Path | None = None


#: most grid points per axis of a stability map (a 1001 x 1001 map is a million Theorem 1 checks)
MAX_MAP_POINTS = 1001


def stability_map(scenario_or_name: Scenario | str, x: tuple | str, y: tuple | str, *,
                  overrides: Mapping[str, Any] | None = None, n: int | tuple = 61,
                  target: float = 1.0, out: str | Path | None = None) -> StabilityMap:
    """Map ``Λ`` over two parameters on log grids.

    Parameters
    ----------
    scenario_or_name : Scenario or str
        The design.
    x, y : (name, lo, hi) or str
        Axes, as tuples or ``"NAME:LO:HI"`` strings; names from
        :data:`DESIGN_PARAMETERS`, ``0 < lo < hi``.
    overrides : mapping, optional
        Parameter overrides applied first.
    n : int or (int, int)
        Grid points per axis, 2 to :data:`MAX_MAP_POINTS`.
    target : float
        Level of the contour drawn (``0 < target <= 1``).
    out : str or Path, optional
        PNG file to write; the CSV goes beside it (same stem, ``.csv``).

    Returns
    -------
    StabilityMap

    Raises
    ------
    ParameterError
        Bad axis, grid size or target.
    """
    ax = [parse_axis(a) if isinstance(a, str) else (_check_name(a[0]), *_check_range(a[0], a[1], a[2]))
          for a in (x, y)]
    if ax[0][0] == ax[1][0]:
        raise ParameterError("y", ax[1][0], f"a parameter other than the x axis `{ax[0][0]}`")
    target = _check_target(target)
    nx, ny = (n, n) if np.isscalar(n) else n
    for label, v in (("n", nx), ("n", ny)):
        # a million grid points take minutes and gigabytes: refuse more
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 2 <= v <= MAX_MAP_POINTS:
            raise ParameterError(label, v, f"an integer from 2 to {MAX_MAP_POINTS} (grid points per axis)")
    nx, ny = int(nx), int(ny)
    scenario = load_scenario(scenario_or_name, overrides)
    xs = np.geomspace(ax[0][1], ax[0][2], nx)
    ys = np.geomspace(ax[1][1], ax[1][2], ny)
    rows = []
    for yv in ys:
        for xv in xs:
            s = scenario.with_overrides({ax[0][0]: xv, ax[1][0]: yv})
            g = mode_gains(s)
            row = {ax[0][0]: xv, ax[1][0]: yv, "K1": g.K1, "B1": g.B1, "K2": g.K2, "B2": g.B2}
            try:
                t = theorem1(*g.as_tuple())
            except AnalysisError:
                row.update(Lambda=np.nan, Lambda_1=np.nan, Lambda_2=np.nan, guas=False,
                           condition="none", visible=False, applicable=False)
            else:
                nan = lambda v: np.nan if v is None else v  # noqa: E731
                row.update(Lambda=nan(t.Lambda), Lambda_1=nan(t.Lambda_1),
                           Lambda_2=nan(t.Lambda_2), guas=t.guas, condition=t.condition,
                           visible=t.visible, applicable=True)
            rows.append(row)
    df = pd.DataFrame(rows)
    df.attrs["units"] = {ax[0][0]: UNITS[ax[0][0]], ax[1][0]: UNITS[ax[1][0]],
                         "K1": "1/s^2", "K2": "1/s^2", "B1": "1/s", "B2": "1/s", "Lambda": "-"}
    df.attrs["scenario"] = scenario.name
    png = csv = None
    if out is not None:
        png = Path(out)
        csv = png.with_suffix(".csv")
        png.parent.mkdir(parents=True, exist_ok=True)
        df.to_csv(csv, index=False)
        _plot_map(df, ax, xs, ys, target, scenario, png)
    return StabilityMap(df, tuple(ax[0]), tuple(ax[1]), target, png, csv)


def _plot_map(df, ax, xs, ys, target, scenario, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    (xn, _, _), (yn, _, _) = ax
    lam = df["Lambda"].to_numpy().reshape(len(ys), len(xs))
    vis = df["visible"].to_numpy(dtype=float).reshape(len(ys), len(xs))
    fig, axes = plt.subplots(figsize=(6.4, 4.8), constrained_layout=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        loglam = np.log10(lam)
    finite = loglam[np.isfinite(loglam)]
    vmax = max(abs(finite).max(), 0.5) if finite.size else 1.0
    mesh = axes.pcolormesh(xs, ys, loglam, shading="nearest", cmap="RdBu_r",
                           vmin=-vmax, vmax=vmax)
    fig.colorbar(mesh, ax=axes, label=r"$\log_{10}\Lambda$ (Theorem 1 ii)")
    if np.nanmin(loglam) < math.log10(target) < np.nanmax(loglam):
        cs = axes.contour(xs, ys, loglam, levels=[math.log10(target)], colors="k", linewidths=1.5)
        axes.clabel(cs, fmt={cs.levels[0]: rf"$\Lambda={target:g}$"})
    if vis.any():
        axes.contourf(xs, ys, vis, levels=[0.5, 1.5], colors="none", hatches=["//"])
        axes.contour(xs, ys, vis, levels=[0.5], colors="g", linewidths=1.0)
        axes.plot([], [], color="g", label="visible eigenvector (hatched)")
    p = scenario.parameters()
    px, py = p.get(xn), p.get(yn)
    if px and py and xs[0] <= px <= xs[-1] and ys[0] <= py <= ys[-1]:
        axes.plot(px, py, "k*", ms=10, label=scenario.name)
    axes.set_xscale("log")
    axes.set_yscale("log")
    axes.set_xlabel(f"{xn} [{UNITS[xn]}]")
    axes.set_ylabel(f"{yn} [{UNITS[yn]}]")
    axes.set_title(f"{scenario.name}: worst-case growth per half turn")
    if axes.get_legend_handles_labels()[0]:
        axes.legend(loc="best", fontsize="small")
    fig.savefig(png, dpi=120)
    plt.close(fig)


def _segment(A: np.ndarray, z0: np.ndarray, t_end: float, n: int = 200) -> np.ndarray:
    t = np.linspace(0.0, t_end, n)
    return (expm(t[:, None, None] * A[None]) @ z0)


def phase_portrait(scenario_or_name: Scenario | str | tuple, out: str | Path, *,
                   overrides: Mapping[str, Any] | None = None, half_turns: int = 4) -> Path:
    """Phase portrait of the worst-case system (10), as Fig. 1.

    The cones ``S1`` (free motion, blue) and ``S2`` (contact, orange), the
    switching lines ``z2 = 0`` and ``ΔK z1 + ΔB z2 = 0``, the real
    eigenvectors (solid if visible, dotted if not) and a worst-case solution
    from ``z = (1, 0)``. Because ``|z|`` changes by orders of magnitude per
    cone, the plot uses ``(z1, z2/ω̄)`` with ``ω̄ = (K1 K2)^{1/4}`` and a
    logarithmic radius; both maps send rays to rays, so cones and lines are
    drawn faithfully.

    Parameters
    ----------
    scenario_or_name : Scenario, str or (K1, B1, K2, B2)
        The design, or the gains directly.
    out : str or Path
        PNG file to write.
    overrides : mapping, optional
        Parameter overrides.
    half_turns : int
        Number of half revolutions of the solution drawn.

    Returns
    -------
    Path
        The PNG written.

    Raises
    ------
    AnalysisError
        If ``K2 <= K1``.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if isinstance(scenario_or_name, (tuple, list)):
        gains, title = tuple(map(float, scenario_or_name)), "worst-case system"
    else:
        s = load_scenario(scenario_or_name, overrides)
        gains, title = mode_gains(s).as_tuple(), s.name
    t1 = theorem1(*gains)
    wc = t1.system
    wbar = (wc.K1 * wc.K2) ** 0.25
    T = np.diag([1.0, 1.0 / wbar])

    # trajectory: exact flows per cone, crossing times from the numerical return map
    pieces = []
    z = np.array([1.0, 0.0])
    for _ in range(half_turns):
        for i, normal in ((2, wc.line_normal), (1, np.array([0.0, 1.0]))):
            A = wc.A(i)
            c = _first_crossing(A, z, normal)
            if c is None:  # trapped along a visible eigenvector
                K, B = wc.gains(i)
                pieces.append(_segment(A, z, 20.0 / (B / 2.0 - math.sqrt(max(B * B / 4 - K, 0)))))
                break
            pieces.append(_segment(A, z, c[0]))
            z = c[1]
        else:
            continue
        break
    traj = np.concatenate(pieces) @ T.T
    r = np.linalg.norm(traj, axis=1)
    r_min = max(r.min(), 1e-300)

    def radial(p):
        rr = np.linalg.norm(p, axis=-1, keepdims=True)
        return p / np.where(rr == 0, 1, rr) * (np.log10(np.maximum(rr, r_min) / r_min) + 1.0)

    pts = radial(traj)
    R = float(np.abs(pts).max()) * 1.1
    fig, axes = plt.subplots(figsize=(5.5, 5.5), constrained_layout=True)
    g = np.linspace(-R, R, 401)
    GX, GY = np.meshgrid(g, g)
    cone = wc.cone(np.stack([GX, GY * wbar], axis=-1))  # back to z coordinates for Lemma 1
    axes.contourf(GX, GY, cone, levels=[0.5, 1.5, 2.5], colors=["#cfe2f3", "#fce5cd"])
    axes.axhline(0.0, color="k", lw=1)
    d = np.array([wc.dB, -wc.dK]) / wc.L  # direction of ℓ
    d = T @ d
    d = d / np.linalg.norm(d) * R * 1.5
    axes.plot([-d[0], d[0]], [-d[1], d[1]], "k--", lw=1, label=r"$\Delta K z_1+\Delta B z_2=0$")
    for e in t1.eigenvectors:
        v = T @ e.vector
        v = v / np.linalg.norm(v) * R * 1.5
        axes.plot([-v[0], v[0]], [-v[1], v[1]], "-" if e.visible else ":",
                  color="tab:blue" if e.mode == 1 else "tab:orange", lw=2,
                  label=f"eigenvector of A{e.mode}, λ={e.eigenvalue:.3g}"
                        + (" (visible)" if e.visible else ""))
    axes.plot(pts[:, 0], pts[:, 1], "k", lw=1.2, label="worst-case solution")
    axes.plot(pts[0, 0], pts[0, 1], "ko")
    axes.set_xlim(-R, R)
    axes.set_ylim(-R, R)
    axes.set_aspect("equal")
    axes.set_xlabel(r"$z_1$ (log radius)")
    axes.set_ylabel(r"$z_2/\bar\omega$ (log radius)")
    lam = "undefined" if t1.Lambda is None else f"{t1.Lambda:.4g}"
    axes.set_title(f"{title}: S1 blue, S2 orange; Λ = {lam}, {t1.condition}")
    axes.legend(loc="lower left", fontsize="x-small")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
