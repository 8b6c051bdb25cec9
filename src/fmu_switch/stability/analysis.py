"""A scenario's certificate: :func:`analyze` and its :class:`StabilityResult`.

The mode gains (8a)-(8b) or (20) of a scenario, Theorem 1 on them, the
numerical return map as a cross-check, each mode as a python-control system,
and for a wrist the check of the reduced model (17)-(18).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from ..modes import ModeGains, ReducedModelCheck, mode_gains, modes, reduced_model_check
from ..params import Scenario, load_scenario
from .return_map import NumericalReturnMap, numerical_lambda
from .theorem import Theorem1, theorem1

__all__ = ["StabilityResult", "analyze"]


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


def analyze(scenario: Scenario | str, *, overrides: Mapping[str, Any] | None = None,
            check: bool = True) -> StabilityResult:
    """Certify a design with Theorem 1.

    Parameters
    ----------
    scenario : Scenario or str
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
    scenario = load_scenario(scenario, overrides=overrides)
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
