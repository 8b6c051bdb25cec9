"""Error dynamics of the switched closed loop, one linear model per mode.

With the tracking error ``z = (x_d - x, dx_d - dx)`` of (6), the closed loop
(1)-(3), (5) is the perturbed switched system (7)

.. math:: \\dot z = A_i z + N w_i(t), \\quad
          A_i = \\begin{bmatrix} 0 & 1 \\\\ -K_i & -B_i \\end{bmatrix},
          \\quad N = [0, 1]^T,

mode 1 being free motion under (3a) and mode 2 contact under (3b). This
module holds

* :func:`mode_gains`: ``K_i, B_i`` of (8a)-(8b), or (20) with the reduced wall
  (18) for a manipulator with a compliant wrist;
* :func:`perturbations`: ``w_1, w_2`` of (8c)-(8d) (or (19)) along a
  trajectory ``x_d, dx_d, ddx_d``;
* :class:`Mode` and :func:`modes`: each mode as a labelled python-control
  :class:`~control.StateSpace` (states ``z1, z2``, input ``w``, outputs
  ``z1, z2``) with its poles, natural frequency and damping ratio
  (:func:`control.damp`), eigenvectors, and the step response of the error
  (:func:`control.step_info`);
* :func:`wrist_matrices` and :func:`reduced_model_check`: the full 4-state
  linear model (15) of the compliant manipulator in closed loop with (3a),
  (3b), and how close its slow eigenvalues are to the reduced model (17)-(18).

Only :mod:`fmu_switch.params` is imported from the package.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import ParameterError
from .params import Scenario, check_number
from .params import reduced_wall as _reduced_wall
from .threads import small_matrix_work

if TYPE_CHECKING:   # python-control (and the matplotlib it imports) loads when a mode is analysed:
    import control  # a sweep worker that only needs mode_gains starts 1.4 s sooner

__all__ = [
    "REPEATED_RTOL",
    "ModeGains",
    "Mode",
    "eigen_case",
    "reduced_wall",
    "mode_gains",
    "modes",
    "error_statespace",
    "perturbations",
    "wrist_matrices",
    "ReducedModelCheck",
    "reduced_model_check",
]

#: Relative tolerance on the discriminant ``B**2 - 4 K`` below which a mode
#: is treated as having a repeated eigenvalue (13) rather than a complex (12)
#: or real (14) pair. Inside it the three closed forms agree to about this
#: relative size, see ``tests/test_stability.py``.
REPEATED_RTOL = 1e-9

MODE_NAMES = ("free", "contact")


def eigen_case(K: float, B: float) -> str:
    """Eigenvalue case of ``A = [[0, 1], [-K, -B]]``.

    Parameters
    ----------
    K, B : float
        Stiffness and damping per unit mass, > 0.

    Returns
    -------
    str
        ``"complex"`` if ``B**2 < 4K``, ``"repeated"`` if equal (within
        :data:`REPEATED_RTOL` of ``4K``), ``"real"`` otherwise.
    """
    disc = B * B - 4.0 * K
    if abs(disc) <= REPEATED_RTOL * 4.0 * K:
        return "repeated"
    return "complex" if disc < 0 else "real"


def reduced_wall(scenario: Scenario) -> tuple[float, float]:
    """Wall seen by the arm through the compliant wrist, eq. (18).

    .. math:: \\bar k_e = k_t \\frac{k_e}{k_t + k_e}, \\quad
              \\bar b_e = b_t \\frac{k_e}{k_t + k_e}

    Parameters
    ----------
    scenario : Scenario
        A scenario with a wrist; for a rigid one the wall ``(k_e, b_e)`` itself
        is returned.

    Returns
    -------
    (k_bar, b_bar) : tuple of float
        Stiffness [N/m] and damping [N s/m].

    Notes
    -----
    (18) is the paper's first-order result for ``k_t << k_e``. The exact
    low-frequency expansion of the series connection wrist + wall is
    ``b_t (k_e/(k_t+k_e))**2 + b_e (k_t/(k_t+k_e))**2`` for the damping; the
    two agree as ``k_t/k_e -> 0`` (5 % apart for the paper's wrist). The
    analysis uses (18) as printed; :func:`reduced_model_check` measures what
    that costs against the full model (15).
    """
    if scenario.wrist is None:
        return scenario.environment.k_e, scenario.environment.b_e
    return _reduced_wall(scenario.environment, scenario.wrist)  # (18), one implementation


@dataclass(frozen=True, slots=True)
class ModeGains:
    """Stiffness and damping per unit mass of both modes of (7).

    Attributes
    ----------
    K1, B1 : float
        Free motion, (8a) [1/s^2], [1/s].
    K2, B2 : float
        Contact, (8b), or (20) with the reduced wall for a wrist.
    k_wall, b_wall : float
        The wall stiffness and damping that entered ``K2, B2``: ``k_e, b_e``,
        or ``k̄_e, b̄_e`` of (18).
    compliant : bool
        True when the reduced wall (18) was used.
    """

    K1: float
    B1: float
    K2: float
    B2: float
    k_wall: float
    b_wall: float
    compliant: bool = False

    def as_tuple(self) -> tuple[float, float, float, float]:
        """``(K1, B1, K2, B2)``."""
        return self.K1, self.B1, self.K2, self.B2


def mode_gains(scenario: Scenario) -> ModeGains:
    """``K_i, B_i`` of the error dynamics (7) of a scenario.

    Parameters
    ----------
    scenario : Scenario
        Parameters; with a wrist the reduced wall (18) replaces the wall (20).

    Returns
    -------
    ModeGains

    Notes
    -----
    ``ke_hat`` and ``be_hat`` do not enter ``K_i, B_i``: a wrong wall estimate
    only changes the perturbation ``w_f`` of (5) (or ``w̄_f`` of (19)), hence
    ``w_2``, never the certificate.
    """
    m, c = scenario.manipulator, scenario.controller
    k_wall, b_wall = reduced_wall(scenario)
    K1 = c.k_p / m.M  # (8a)
    B1 = (c.k_d + m.b) / m.M  # (8a)
    K2 = (1.0 + c.k_f) * k_wall / m.M  # (8b) / (20)
    B2 = ((1.0 + c.k_f) * b_wall + c.b_f + m.b) / m.M  # (8b) / (20)
    return ModeGains(K1, B1, K2, B2, k_wall, b_wall, scenario.wrist is not None)


def error_statespace(K: float, B: float, name: str = "mode") -> control.StateSpace:
    """One mode of (7) as a labelled state-space model.

    Parameters
    ----------
    K, B : float
        Stiffness and damping per unit mass, > 0.
    name : str
        System name (``"free"`` or ``"contact"``).

    Returns
    -------
    control.StateSpace
        States ``z1`` (position error [m]) and ``z2`` (velocity error [m/s]),
        input ``w`` [m/s^2], outputs ``z1, z2``.

    Raises
    ------
    ParameterError
        If ``K`` or ``B`` is not a positive finite number.
    """
    import control
    K, B = (check_number(f"{label} of mode {name}", v, lo=0.0) for label, v in (("K", K), ("B", B)))
    A = [[0.0, 1.0], [-K, -B]]  # (7)
    N = [[0.0], [1.0]]  # (7)
    return control.ss(A, N, np.eye(2), np.zeros((2, 1)), name=name,
                      states=["z1", "z2"], inputs=["w"], outputs=["z1", "z2"])


@dataclass(frozen=True)
class Mode:
    """One linear mode of (7) with everything python-control says about it.

    Attributes
    ----------
    name : str
        ``"free"`` (i = 1) or ``"contact"`` (i = 2).
    index : int
        ``i`` of the paper.
    K, B : float
        Stiffness and damping per unit mass.
    sys : control.StateSpace
        The model of :func:`error_statespace`.
    case : str
        ``"complex"``, ``"repeated"`` or ``"real"`` (:func:`eigen_case`).
    poles : ndarray
        Eigenvalues of ``A_i``; for the real case sorted ``(λ_a, λ_b)`` with
        ``λ_a <= λ_b`` as in (14).
    eigenvectors : list of ndarray
        ``(1, λ)/|(1, λ)|`` per distinct eigenvalue (real vectors for real
        eigenvalues, complex otherwise).
    wn, zeta : ndarray
        Natural frequencies [rad/s] and damping ratios from :func:`control.damp`.
    step_info : dict
        :func:`control.step_info` of the position error ``z1`` after a unit
        step in ``w``.
    """

    name: str
    index: int
    K: float
    B: float
    sys: control.StateSpace = field(repr=False)
    case: str
    poles: np.ndarray
    eigenvectors: list
    wn: np.ndarray
    zeta: np.ndarray
    step_info: dict

    @property
    def A(self) -> np.ndarray:
        """The matrix ``A_i`` of (7)."""
        return np.array([[0.0, 1.0], [-self.K, -self.B]])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary; every pole and eigenvector entry as ``[re, im]``.

        One schema whatever the eigenvalue case: a real pole is ``[re, 0.0]``.
        """
        def num(v):
            v = complex(v)
            return [float(v.real), float(v.imag)]
        return {
            "name": self.name, "index": self.index, "K": self.K, "B": self.B,
            "case": self.case,
            "poles": [num(p) for p in self.poles],
            "eigenvectors": [[num(c) for c in v] for v in self.eigenvectors],
            "wn": [float(w) for w in self.wn], "zeta": [float(z) for z in self.zeta],
            "step_info": {k: float(v) for k, v in self.step_info.items()},
        }


def _make_mode(index: int, K: float, B: float) -> Mode:
    name = MODE_NAMES[index - 1]
    sys = error_statespace(K, B, name)
    case = eigen_case(K, B)
    if case == "repeated":
        poles = np.array([-B / 2.0, -B / 2.0])
    elif case == "real":
        root = np.sqrt(B * B - 4.0 * K)
        poles = np.array([(-B - root) / 2.0, (-B + root) / 2.0])  # λ_a, λ_b of (14)
    else:
        w = 0.5 * np.sqrt(4.0 * K - B * B)  # ω_i of (12)
        poles = np.array([-B / 2.0 + 1j * w, -B / 2.0 - 1j * w])
    distinct = poles[:1] if case == "repeated" else poles
    vecs = []
    for lam in distinct:
        v = np.array([1.0, lam])  # A (1, λ)^T = λ (1, λ)^T for the companion form (7)
        vecs.append(v / np.linalg.norm(v))
    import control
    wn, zeta, _ = control.damp(sys, doprint=False)
    info = control.step_info(sys[0, 0])
    return Mode(name, index, float(K), float(B), sys, case, poles, vecs,
                np.asarray(wn), np.asarray(zeta), dict(info))


@small_matrix_work()
def modes(scenario_or_gains: Scenario | ModeGains | tuple) -> tuple[Mode, Mode]:
    """Both modes of (7).

    Parameters
    ----------
    scenario_or_gains : Scenario, ModeGains or (K1, B1, K2, B2)
        Where the gains come from.

    Returns
    -------
    (Mode, Mode)
        Free motion (i = 1) and contact (i = 2).

    Raises
    ------
    ParameterError
        If a gain is not positive and finite.
    """
    if isinstance(scenario_or_gains, Scenario):
        K1, B1, K2, B2 = mode_gains(scenario_or_gains).as_tuple()
    elif isinstance(scenario_or_gains, ModeGains):
        K1, B1, K2, B2 = scenario_or_gains.as_tuple()
    else:
        K1, B1, K2, B2 = map(float, scenario_or_gains)
    return _make_mode(1, K1, B1), _make_mode(2, K2, B2)


def perturbations(scenario: Scenario, x_d, dx_d, ddx_d) -> tuple[np.ndarray, np.ndarray]:
    """The perturbations ``w_1, w_2`` of (8c)-(8d) along a trajectory.

    Parameters
    ----------
    scenario : Scenario
        Parameters (``M, b, M_a, k_f, b_f`` and the wall estimates).
    x_d, dx_d, ddx_d : array_like
        Desired (or, in contact, virtual) position [m], velocity [m/s] and
        acceleration [m/s^2], all the same shape.

    Returns
    -------
    (w1, w2) : tuple of ndarray
        [m/s^2]; ``w1`` applies in free motion, ``w2`` in contact.

    Notes
    -----
    (8d) is printed as ``w_2 = ddx_d + (b_f+b)/M dx_d - w_f/M``. Deriving it
    from (1), (3b), (5) gives ``(1 + k_f) w_f / M`` in the last term, because
    the force error ``F_d - F_e`` that contains ``w_f`` is multiplied by
    ``1 + k_f`` in (3b); we implement the derived form (they agree for
    ``k_f = 0``, and for exact wall estimates ``w_f = 0``).
    ``tests/test_modes.py`` checks it against a simulation of (1)-(3).
    """
    x_d, dx_d, ddx_d = (np.asarray(a, dtype=float) for a in (x_d, dx_d, ddx_d))
    m, c = scenario.manipulator, scenario.controller
    k_wall, b_wall = reduced_wall(scenario)
    ke_hat = k_wall if c.ke_hat is None else c.ke_hat
    be_hat = b_wall if c.be_hat is None else c.be_hat
    w_f = (ke_hat - k_wall) * x_d + (be_hat - b_wall) * dx_d  # (5) / (19)
    w1 = (m.M - c.M_a) / m.M * ddx_d + m.b / m.M * dx_d  # (8c)
    # (8d), with (1 + k_f) on w_f: see Notes
    w2 = ddx_d + (c.b_f + m.b) / m.M * dx_d - (1.0 + c.k_f) / m.M * w_f
    return w1, w2


def wrist_matrices(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """Closed-loop 4x4 matrices of the compliant manipulator (15).

    State ``(x, v, x_t, v_t)``; references set to zero (the homogeneous part,
    which carries the eigenvalues).

    Parameters
    ----------
    scenario : Scenario
        Must have a wrist.

    Returns
    -------
    (A_free, A_contact) : tuple of ndarray
        Free motion: (15) with ``F_e = 0`` and ``F_c = -k_d v - k_p x`` (3a).
        Contact: (15) with ``F_e = k_e x_t + b_e v_t`` (2) and
        ``F_c = -k_f F_e - b_f v`` (3b), the controller measuring the tip
        force.

    Raises
    ------
    ParameterError
        If the scenario has no wrist.
    """
    if scenario.wrist is None:
        raise ParameterError("wrist", None, "a scenario with a [wrist] table (M_t, k_t, b_t)")
    m, e, w, c = scenario.manipulator, scenario.environment, scenario.wrist, scenario.controller
    M, b, Mt, kt, bt = m.M, m.b, w.M_t, w.k_t, w.b_t
    # (15a) M dv = F_c - F_t, (15b) M_t dv_t = F_t - F_e, (15c) F_t = k_t (x - x_t) + b_t (v - v_t)
    A_free = np.array([
        [0.0, 1.0, 0.0, 0.0],
        [-(c.k_p + kt) / M, -(c.k_d + b + bt) / M, kt / M, bt / M],  # (15a) with (3a)
        [0.0, 0.0, 0.0, 1.0],
        [kt / Mt, bt / Mt, -kt / Mt, -bt / Mt],  # (15b), F_e = 0
    ])
    kf, ke, be = c.k_f, e.k_e, e.b_e
    A_contact = np.array([
        [0.0, 1.0, 0.0, 0.0],
        # (15a) with (3b): F_c = -k_f (k_e x_t + b_e v_t) - b_f v
        [-kt / M, -(b + c.b_f + bt) / M, (kt - kf * ke) / M, (bt - kf * be) / M],
        [0.0, 0.0, 0.0, 1.0],
        [kt / Mt, bt / Mt, -(kt + ke) / Mt, -(bt + be) / Mt],  # (15b) with (2)
    ])
    return A_free, A_contact


@dataclass(frozen=True)
class ReducedModelCheck:
    """Slow eigenvalues of (15) next to those of the reduced model (17)-(18).

    Attributes
    ----------
    mode : str
        ``"free"`` or ``"contact"``.
    full : ndarray
        All four eigenvalues of the closed-loop model (15).
    slow : ndarray
        The two eigenvalues of ``full`` nearest to ``reduced``.
    reduced : ndarray
        Eigenvalues of ``A_i`` with ``K_i, B_i`` from (8a) / (20).
    rel_error : float
        ``max |slow - reduced| / |reduced|``.
    """

    mode: str
    full: np.ndarray
    slow: np.ndarray
    reduced: np.ndarray
    rel_error: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""
        pair = lambda a: [[float(np.real(v)), float(np.imag(v))] for v in a]  # noqa: E731
        return {"mode": self.mode, "full": pair(self.full), "slow": pair(self.slow),
                "reduced": pair(self.reduced), "rel_error": self.rel_error}


def _match(full: np.ndarray, reduced: np.ndarray) -> np.ndarray:
    """Members of ``full`` nearest to each of ``reduced`` (without reuse)."""
    left = list(full)
    out = []
    for r in reduced:
        k = int(np.argmin([abs(f - r) for f in left]))
        out.append(left.pop(k))
    return np.array(out)


@small_matrix_work()
def reduced_model_check(scenario: Scenario) -> tuple[ReducedModelCheck, ReducedModelCheck]:
    """Compare the slow eigenvalues of (15) with the reduced model (17)-(18).

    Parameters
    ----------
    scenario : Scenario
        Must have a wrist.

    Returns
    -------
    (ReducedModelCheck, ReducedModelCheck)
        Free motion and contact. Under (16) (``M_t << M``, ``k_t << k_e``,
        ``b_e << b_t << k_e``) ``rel_error`` is small and tends to 0 as the
        separation grows.

    Raises
    ------
    ParameterError
        If the scenario has no wrist.
    """
    A_free, A_contact = wrist_matrices(scenario)
    g = mode_gains(scenario)
    out = []
    for name, A4, (K, B) in (("free", A_free, (g.K1, g.B1)), ("contact", A_contact, (g.K2, g.B2))):
        full = np.linalg.eigvals(A4)
        reduced = np.roots([1.0, B, K])  # det(sI - A_i) = s^2 + B_i s + K_i, (7)
        slow = _match(full, reduced)
        err = float(np.max(np.abs(slow - reduced) / np.abs(reduced)))
        out.append(ReducedModelCheck(name, full, slow, reduced, err))
    return out[0], out[1]
