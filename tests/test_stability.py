"""Lemma 1, Definition 2, Theorem 1: closed forms against two numerical solutions.

Reference values come from (a) ``fmu_switch.stability.numerical_lambda``
(exact matrix-exponential flows, brentq crossings) and (b) the independent
``tests/worst_case.py`` (solve_ivp DOP853, event location, cone chosen by
Lemma 1's switching function), never from the closed forms themselves.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, example, given, settings
from hypothesis import strategies as st

from fmu_switch import AnalysisError, ParameterError
from fmu_switch.modes import eigen_case
from fmu_switch.stability import (analyze, lambda_i, numerical_lambda, theorem1, visible_eigenvectors,
                                  worst_case_system)

sys.path.insert(0, str(Path(__file__).parent))
from worst_case import half_turns  # noqa: E402

RTOL = 1e-6


def _visible_by_theorem(wc) -> dict[str, bool]:
    """Conditions i.a (11), i.b.1, i.b.2 as closed-form inequalities.

    A cross-check of the geometric test of the library; (11) carries the ``ΔB < 0``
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



def independent(K1, B1, K2, B2):
    """(Λ1, Λ2, trapped1, trapped2) from the solve_ivp integrator."""
    a = half_turns(K1, B1, K2, B2, n=1, start="axis")
    b = half_turns(K1, B1, K2, B2, n=1, start="line")
    L2 = next((g for i, g, _ in a if i == 2), None)
    L1 = next((g for i, g, _ in b if i == 1), None)
    trapped = {i for seq in (a, b) for i, g, _ in seq if g is None}
    return L1, L2, 1 in trapped, 2 in trapped


def close(a, b, rtol=RTOL):
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) <= rtol * abs(b)


# ---------------------------------------------------------------- the paper's examples

PAPER = {  # scenario: (K1, B1, K2, B2) from (8a)-(8b) / (20)
    "paper-fig2": (4000.0, 80.0, 2e6, 25.0),
    "paper-fig3": (4000.0, 80.0, 2e6, 9020.0),
    "paper-fig5": (4000.0, 80.0, 2 * 5e4 / 1.05, 2 * 171 / 1.05 + 5),
}


@pytest.mark.parametrize("name", sorted(PAPER))
def test_paper_scenarios_against_independent_integration(name):
    r = analyze(name)
    assert np.allclose([r.K1, r.B1, r.K2, r.B2], PAPER[name], rtol=1e-12)
    L1, L2, t1, t2 = independent(r.K1, r.B1, r.K2, r.B2)
    assert not (t1 or t2)
    assert close(r.Lambda_1, L1) and close(r.Lambda_2, L2)
    assert close(r.Lambda, L1 * L2)
    assert close(r.numerical.Lambda, r.Lambda, 1e-9)


def test_paper_fig2_lambda_and_verdict():
    # the paper states 10.16; the return map gives 10.704 (docs/analysis.md)
    r = analyze("paper-fig2")
    assert r.Lambda == pytest.approx(10.704019, rel=1e-6)
    assert (r.guas, r.condition) == (False, "none")
    assert [m.case for m in r.modes] == ["complex", "complex"]


def test_paper_fig3_lambda_and_verdict():
    # the paper states 0.98 (certified); the return map gives 1.0855: not certified
    r = analyze("paper-fig3")
    assert r.Lambda == pytest.approx(1.085517, rel=1e-6)
    assert (r.guas, r.condition) == (False, "none")
    assert [m.case for m in r.modes] == ["complex", "real"]
    assert not any(e.visible for e in r.eigenvectors)  # as the paper says for i.b


def test_paper_fig5_certified():
    r = analyze("paper-fig5")
    assert r.Lambda == pytest.approx(0.967469, rel=1e-6)
    assert (r.guas, r.condition) == (True, "ii")
    assert r.compliant and r.k_wall == pytest.approx(5e4 / 1.05) and r.b_wall == pytest.approx(171 / 1.05)


def test_ke_hat_does_not_change_the_certificate():
    a, b = analyze("paper-fig5"), analyze("paper-fig5", overrides={"ke_hat": 1e5, "be_hat": 50.0})
    assert (a.K2, a.B2, a.Lambda) == (b.K2, b.B2, b.Lambda)


# ---------------------------------------------------------------- Λ is the half-turn growth

def test_lambda_is_growth_per_half_turn():
    K = PAPER["paper-fig2"]
    n = numerical_lambda(*K)
    assert n.half_turn_error < 1e-12  # arrives at -Λ (1, 0)
    visits = half_turns(*K, n=2)  # full revolution: four cone visits
    growth = math.prod(g for _, g, _ in visits)
    assert growth == pytest.approx(n.Lambda ** 2, rel=1e-6)
    assert [i for i, _, _ in visits] == [2, 1, 2, 1]


# ---------------------------------------------------------------- the printed-formula typos

def test_eq13_needs_exponent_on_prefactor():
    # both modes repeated (B^2 = 4K); printed (13) has no (-1)^i on |B L/(2ΔK - B ΔB)|
    K1, B1, K2, B2 = 1.0, 2.0, 4.0, 4.0
    dK, dB = K1 - K2, B1 - B2
    L = math.hypot(dK, dB)
    D = 2 * dK - B1 * dB
    printed_1 = abs(B1 * L / D) * math.exp(-2 * dK / D)
    L1, L2, _, _ = independent(K1, B1, K2, B2)
    assert close(lambda_i(1, K1, B1, dK, dB), L1)
    assert close(lambda_i(2, K2, B2, dK, dB), L2)
    assert not close(printed_1, L1, 0.5)


def test_eq11_needs_negative_delta_b():
    # A1 real, ΔB > 0: printed (11) holds (ΔK/ΔB < 0 < RHS) but no eigenvector of A1 is in S1
    K1, B1, K2, B2 = 1.0, 5.0, 10.0, 1.0
    dK, dB = K1 - K2, B1 - B2
    r = math.sqrt(B1 ** 2 - 4 * K1)
    assert dK / dB < 2 * K1 / (B1 - r)  # printed (11)
    wc = worst_case_system(K1, B1, K2, B2)
    assert not any(e.visible for e in visible_eigenvectors(wc) if e.mode == 1)
    assert not _visible_by_theorem(wc)["i.a"]
    _, _, trapped1, _ = independent(K1, B1, K2, B2)
    assert not trapped1  # the solution does leave S1: the eigenvector is not visible


def test_eq12_and_eq14_as_printed():
    # (12) and (14) (with K = K_i) written exactly as printed, against the integrator
    def printed12(i, K, B, dK, dB):
        w = 0.5 * math.sqrt(4 * K - B * B)
        L = math.hypot(dK, dB)
        Q = B * dK - 2 * K * dB
        phi = np.mod(-np.arctan((-1) ** i * 2 * w * dK / Q), np.pi)
        return ((K / w) * (dK ** 2 / L ** 2 + Q ** 2 / (4 * w ** 2 * L ** 2)) ** -0.5) ** ((-1) ** i) \
            * math.exp(-B / (2 * w) * phi)

    def printed14(i, K, B, dK, dB):
        L = math.hypot(dK, dB)
        la, lb = (-B - math.sqrt(B * B - 4 * K)) / 2, (-B + math.sqrt(B * B - 4 * K)) / 2
        p1, p2 = (-1) ** i * la / (lb - la), (-1) ** i * lb / (la - lb)
        return abs((dK * lb + K * dB) / (K * L)) ** p1 * abs((dK * la + K * dB) / (K * L)) ** p2

    K1, B1, K2, B2 = PAPER["paper-fig3"]  # mode 1 complex, mode 2 real
    dK, dB = K1 - K2, B1 - B2
    L1, L2, _, _ = independent(K1, B1, K2, B2)
    assert close(printed12(1, K1, B1, dK, dB), L1)
    assert close(printed14(2, K2, B2, dK, dB), L2)
    K1, B1, K2, B2 = 1.0, 3.0, 3.0, 1.0  # mode 1 real, mode 2 complex, ΔB > 0
    dK, dB = K1 - K2, B1 - B2
    L1, L2, _, _ = independent(K1, B1, K2, B2)
    assert close(printed14(1, K1, B1, dK, dB), L1)
    assert close(printed12(2, K2, B2, dK, dB), L2)


# ---------------------------------------------------------------- continuity across the cases

@pytest.mark.parametrize("i", [1, 2])
def test_closed_forms_continuous_at_repeated_root(i):
    K1, K2 = 1.0, 30.0
    base = {1: (K1, 2.0, K2, 4.0), 2: (K1, 0.5, K2, 2 * math.sqrt(K2))}[i]
    K = base[0] if i == 1 else base[2]
    B0 = 2 * math.sqrt(K)
    vals = []
    for eps in (-1e-7, 0.0, 1e-7):  # complex, repeated, real
        B = B0 * (1 + eps)
        g = list(base)
        g[2 * (i - 1) + 1] = B
        assert eigen_case(K, B) == ("complex", "repeated", "real")[int(np.sign(eps)) + 1]
        vals.append(lambda_i(i, K, B, g[0] - g[2], g[1] - g[3]))
    assert vals[0] == pytest.approx(vals[1], rel=1e-5)
    assert vals[2] == pytest.approx(vals[1], rel=1e-5)


# ---------------------------------------------------------------- conditions of Theorem 1

@pytest.mark.parametrize("gains, condition", [
    ((1.0, 3.0, 10.0, 40.0), "i.a"),    # A1 real, eigenvector in S1
    ((1.0, 4.5, 5.0, 5.0), "i.b.1"),    # A2 real, ΔB < 0, ΔK/ΔB large
    ((1.0, 10.0, 4.0, 5.0), "i.b.2"),   # A2 real, ΔB >= 0
    ((1.0, 2.0, 4.0, 4.0), "ii"),       # both repeated, none visible, Λ < 1
    ((4000.0, 80.0, 2e6, 25.0), "none"),
])
def test_conditions(gains, condition):
    t = theorem1(*gains)
    assert t.condition == condition
    L1, L2, trapped1, trapped2 = independent(*gains)
    # a visible eigenvector (an invariant ray in its cone) stops the solution going round
    assert (trapped1 or trapped2) == t.visible
    # Λ_i of a cone without a visible eigenvector is measured on the solution crossing it
    # (from z = (1, 0) for S2, from the line for S1), when that solution gets there
    if t.Lambda_2 is not None:
        assert close(t.Lambda_2, L2)
    if t.Lambda_1 is not None and L1 is not None:
        assert close(t.Lambda_1, L1)
    if not t.visible:
        assert L1 is not None and L2 is not None


def test_k2_not_above_k1_is_refused():
    with pytest.raises(AnalysisError, match="K2 > K1"):
        theorem1(2.0, 1.0, 2.0, 1.0)
    with pytest.raises(AnalysisError, match="K2 > K1"):
        analyze("paper-fig2", overrides={"k_p": 3e6})


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_gains(bad):
    with pytest.raises(ParameterError, match="B1"):
        theorem1(1.0, bad, 2.0, 1.0)


def test_result_to_dict_is_json():
    d = json.loads(json.dumps(analyze("paper-fig3").to_dict()))
    for key in ("K1", "B1", "K2", "B2", "Lambda", "Lambda_1", "Lambda_2", "guas", "condition"):
        assert key in d
    assert [m["name"] for m in d["modes"]] == ["free", "contact"]
    assert d["modes"][1]["visible"] == [False, False]
    assert len(d["modes"][1]["eigenvectors"]) == 2
    d = analyze("paper-fig2", overrides={"k_d": 1000, "b_f": 5000}).to_dict()
    assert d["Lambda"] is None and d["condition"] == "i.a"
    assert d["modes"][0]["visible"] == [True, False] or d["modes"][0]["visible"] == [False, True]


# ---------------------------------------------------------------- property test

CASES = ("complex", "repeated", "real")


def _damping(K, case, u):
    zeta = {"complex": 0.03 + 0.94 * u, "repeated": 1.0, "real": 1.03 + 2.97 * u}[case]
    return 2.0 * zeta * math.sqrt(K)


@st.composite
def gain_sets(draw):
    K1 = 10 ** draw(st.floats(-2.0, 5.0))
    K2 = K1 * 10 ** draw(st.floats(0.01, 4.0))
    c1, c2 = draw(st.sampled_from(CASES)), draw(st.sampled_from(CASES))
    B1 = _damping(K1, c1, draw(st.floats(0.0, 1.0)))
    B2 = _damping(K2, c2, draw(st.floats(0.0, 1.0)))
    return K1, B1, K2, B2


def _well_posed(K1, B1, K2, B2):
    """Away from the measure-zero boundaries where the verdict or the crossing
    time is ill-conditioned: eigenvectors within 0.02 rad of the line ℓ, Λ = 1."""
    dK, dB = K1 - K2, B1 - B2
    n = np.array([dK, dB]) / math.hypot(dK, dB)
    wc = worst_case_system(K1, B1, K2, B2)
    for e in visible_eigenvectors(wc):
        if abs(n @ e.vector) < 0.02:
            return False
    return True


@settings(max_examples=120, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(gain_sets())
# a solution trapped along mode 1's visible eigenvector decays to exactly 0, where the event of
# the other line fired (a fresh checkout's run drew it): the reference now calls it trapped
@example(gains=(3.1622776601683795, 3.5565588200778455, 10.000000000000002, 25.298221281347036))
def test_property_closed_form_matches_numerics(gains):
    K1, B1, K2, B2 = gains
    assume(_well_posed(*gains))
    t = theorem1(*gains)
    assume(t.Lambda is None or abs(math.log(t.Lambda)) > 1e-4)
    event(f"{eigen_case(K1, B1)}/{eigen_case(K2, B2)}")
    event("visible" if t.visible else "no visible eigenvector")
    event(f"condition {t.condition}")
    # visibility: geometry (Definition 2) == inequalities of Theorem 1 (with ΔB < 0 in (11))
    by_formula = _visible_by_theorem(t.system)
    assert by_formula["i.a"] == t.conditions["i.a"]
    assert (by_formula["i.b.1"] or by_formula["i.b.2"]) == (t.conditions["i.b.1"] or t.conditions["i.b.2"])
    # closed form vs the package's exact-flow return map
    num = numerical_lambda(*gains)
    assert close(t.Lambda_1, num.Lambda_1) and close(t.Lambda_2, num.Lambda_2)
    # closed form vs the independent integrator, and the same verdict
    L1, L2, trapped1, trapped2 = independent(*gains)
    # a visible eigenvector (an invariant ray in its cone) stops the solution going round
    assert (trapped1 or trapped2) == t.visible
    # Λ_i of a cone without a visible eigenvector is measured on the solution crossing it
    # (from z = (1, 0) for S2, from the line for S1), when that solution gets there
    if t.Lambda_2 is not None:
        assert close(t.Lambda_2, L2)
    if t.Lambda_1 is not None and L1 is not None:
        assert close(t.Lambda_1, L1)
    if not t.visible:
        assert L1 is not None and L2 is not None
    numeric_guas = trapped1 or trapped2 or (L1 * L2 < 1.0)
    assert numeric_guas == t.guas


@pytest.mark.parametrize("bad", ["1.0", True, None, float("nan"), -1.0, 0])
def test_gains_are_checked_as_params_checks_numbers(bad):
    """One validation: a gain given as text is refused as a scenario parameter is."""
    from fmu_switch import load_scenario
    from fmu_switch.modes import error_statespace
    with pytest.raises(ParameterError, match="K1"):
        theorem1(bad, 80.0, 2e6, 25.0)
    with pytest.raises(ParameterError, match="K of mode"):
        error_statespace(bad, 80.0, "free")
    if isinstance(bad, str):
        with pytest.raises(ParameterError, match="k_p"):
            load_scenario("paper-fig2", overrides={"k_p": bad})
