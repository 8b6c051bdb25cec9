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

:mod:`fmu_switch.stability.return_map` measures the same ``Λ_i`` on solutions;
:mod:`fmu_switch.stability.analysis` turns a scenario into a certificate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import AnalysisError
from ..modes import eigen_case
from ..params import check_number

__all__ = [
    "CONDITIONS",
    "WorstCaseSystem",
    "worst_case_system",
    "Eigenvector",
    "visible_eigenvectors",
    "lambda_i",
    "Theorem1",
    "theorem1",
]

#: Theorem 1's conditions, in the order they are tried; "none": not certified
CONDITIONS = ("i.a", "i.b.1", "i.b.2", "ii", "none")


# --------------------------------------------------------------------------
# Lemma 1: the worst-case system
# --------------------------------------------------------------------------

def _check_gains(K1, B1, K2, B2):
    out = [check_number(name, v, lo=0.0) for name, v in (("K1", K1), ("B1", B1), ("K2", K2), ("B2", B2))]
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
