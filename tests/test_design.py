"""Design search, stability maps and the phase portrait."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from fmu_switch import AnalysisError, ParameterError
from fmu_switch.plots import phase_portrait
from fmu_switch.stability import (analyze, design, numerical_lambda, parse_axis,
                                  stability_map, theorem1)


def test_bt_threshold_paper_fig5():
    r = design("paper-fig5", "b_t")
    assert r.side == "above" and r.limit == "Lambda" and r.condition == "ii"
    assert r.value == pytest.approx(163.8005, rel=1e-6)
    assert r.Lambda == pytest.approx(1.0, rel=1e-9)
    # the return map on both sides of the bound
    for f, above in ((1 - 1e-6, False), (1 + 1e-6, True)):
        a = analyze("paper-fig5", overrides={"b_t": r.value * f})
        assert a.guas == above
        assert (a.numerical.Lambda < 1) == above
    # the paper's claim "b_t > 170 gives Λ < 1" holds, but is not the tight bound
    assert analyze("paper-fig5", overrides={"b_t": 170}).guas
    assert r.value < 170


def test_bf_threshold_paper_fig2():
    r = design("paper-fig2", "b_f", lo=1, hi=1e6)
    assert r.value == pytest.approx(9586.107, rel=1e-6)
    assert not analyze("paper-fig3").guas  # b_f = 9000 < 9586
    n = numerical_lambda(4000, 80, 2e6, 20 + r.value)
    assert n.Lambda == pytest.approx(1.0, rel=1e-8)


def test_target_margin():
    r = design("paper-fig5", "b_t", target=0.5)
    assert r.Lambda == pytest.approx(0.5, rel=1e-9)
    assert r.value > design("paper-fig5", "b_t").value


def test_largest_and_applicability_limit():
    up = design("paper-fig5", "k_t", largest=True)
    assert up.side == "below" and up.limit == "Lambda"
    assert up.Lambda == pytest.approx(1.0, rel=1e-9)
    low = design("paper-fig5", "k_t")
    # below it K2 = 2 k̄_e < K1 = 4000: Theorem 1 does not apply there
    assert low.limit == "applicability"
    assert 2 * low.value * 1e6 / (low.value + 1e6) == pytest.approx(4000, rel=1e-6)


def test_lambda_vanishes_at_visibility_boundary():
    """With k_d = 1000 (A1 real) the fast eigenvector of A1 enters S1 when
    ΔK/ΔB = |λ_a| (11), at b_f = 2984.06. Approaching it from the invisible side
    the solution lingers ever longer in S1 and Λ -> 0, so a Λ = target boundary
    always precedes a visibility boundary: design() need not treat it apart."""
    K1, B1 = 4000.0, 1000.0
    la = (B1 + math.sqrt(B1 ** 2 - 4 * K1)) / 2
    bf_vis = (B1 + (2e6 - K1) / la) - 20.0
    assert theorem1(K1, B1, 2e6, 20 + bf_vis * (1 + 1e-9)).condition == "i.a"
    lams = [theorem1(K1, B1, 2e6, 20 + bf_vis * (1 - eps)).Lambda for eps in (1e-2, 1e-4, 1e-6)]
    assert lams[0] > lams[1] > lams[2] and lams[2] < 1e-3
    r = design("paper-fig2", "b_f", overrides={"k_d": B1}, lo=1, hi=1e5)
    assert r.limit == "Lambda" and r.value == pytest.approx(554.86, rel=1e-4)
    assert r.value < bf_vis


def test_no_value_in_range():
    with pytest.raises(AnalysisError, match="no value of `b_f` in \\[1, 100\\]"):
        design("paper-fig2", "b_f", lo=1, hi=100)


@pytest.mark.parametrize("kw, match", [
    (dict(vary="M_a"), "does not enter"),
    (dict(vary="nope"), "one of M, b"),
    (dict(vary="b_f", target=2.0), "target"),
    (dict(vary="b_f", target=float("nan")), "target"),
    (dict(vary="b_f", lo=-1, hi=10), "0 < LO < HI"),
    (dict(vary="b_f", lo=10, hi=1), "0 < LO < HI"),
])
def test_design_bad_input(kw, match):
    with pytest.raises(ParameterError, match=match):
        design("paper-fig2", **kw)


def test_parse_axis():
    assert parse_axis("b_t:10:1000") == ("b_t", 10.0, 1000.0)
    for bad in ("b_t:10", "b_t:a:3", "b_t:0:3", "b_t:3:1", "b_t:1:inf", "x0:1:2"):
        with pytest.raises(ParameterError):
            parse_axis(bad)


def test_stability_map(tmp_path):
    out = tmp_path / "m.png"
    m = stability_map("paper-fig2", ("k_d", 10, 1e4), "b_f:1:1e5", n=(9, 7), out=out)
    assert out.exists() and out.stat().st_size > 1000
    df = pd.read_csv(tmp_path / "m.csv")
    assert len(df) == 63 and {"k_d", "b_f", "Lambda", "guas", "condition", "visible"} <= set(df)
    assert np.allclose(np.unique(df["k_d"]), np.geomspace(10, 1e4, 9))
    for _, row in df.sample(8, random_state=1).iterrows():
        t = theorem1(row.K1, row.B1, row.K2, row.B2)
        assert t.guas == row.guas and t.condition == row.condition
        if t.Lambda is None:
            assert math.isnan(row.Lambda)
        else:
            assert row.Lambda == pytest.approx(t.Lambda, rel=1e-12)
    assert df["visible"].any() and (~df["visible"]).any()  # both regions present
    assert (df["Lambda"] < 1).any() and (df["Lambda"] > 1).any()  # the contour is crossed
    assert m.data.attrs["units"]["b_f"] == "N s/m"


def test_stability_map_plot_scale_and_certified_side():
    """The colour scale spans Λ = 0.1..10 (log10 -1..1); the certified side is shaded where guas."""
    m = stability_map("paper-fig5", ("b_t", 20.0, 2000.0), ("k_t", 5e3, 5e5), n=15)
    fig = m.plot()
    ax, cax = fig.axes
    mesh = ax.collections[0]
    assert (mesh.norm.vmin, mesh.norm.vmax) == (-1.0, 1.0)
    assert [t.get_text() for t in cax.get_yticklabels()] == ["0.1", "0.3", "1", "3", "10"]
    labels = ax.get_legend_handles_labels()[1]
    assert "certified (Theorem 1)" in labels and m.data["guas"].any() and not m.data["guas"].all()
    assert ax.get_xlabel() == "b_t [N s/m]" and ax.get_ylabel() == "k_t [N/m]"


def test_stability_map_rejects_same_axis():
    with pytest.raises(ParameterError, match="other than"):
        stability_map("paper-fig2", "b_f:1:10", "b_f:1:10")


def test_phase_portrait(tmp_path):
    """Fig. 1: the eigenvector lines are Theorem 1's, solid exactly when visible; Λ in the title."""
    from fmu_switch.modes import mode_gains
    from fmu_switch.params import load_scenario
    for name, over in (("paper-fig5", None), ("paper-fig2", {"k_d": 1000, "b_f": 5000})):
        path = tmp_path / f"{name}.png"
        fig = phase_portrait(name, path, overrides=over)
        assert path.stat().st_size > 1000
        t1 = theorem1(*mode_gains(load_scenario(name, overrides=over)).as_tuple())
        ax = fig.axes[0]
        eig = [ln for ln in ax.lines if ln.get_label().startswith("eigenvector")]
        assert len(eig) == len(t1.eigenvectors)
        assert [ln.get_linestyle() == "-" for ln in eig] == [e.visible for e in t1.eigenvectors]
        lam = "undefined" if t1.Lambda is None else f"{t1.Lambda:.4g}"
        assert f"Λ = {lam}, {t1.condition}" in ax.get_title()
        assert "[m]" in ax.get_xlabel() and "[m]" in ax.get_ylabel()
    fig = phase_portrait((1.0, 4.5, 5.0, 5.0))                  # gains directly, no file
    assert fig.axes[0].get_title().startswith("worst-case system")


@pytest.mark.parametrize("scenario, name, largest", [("paper-fig5", "k_t", False),
                                                     ("paper-fig2", "k_e", False),
                                                     ("paper-fig2", "M", False),
                                                     ("paper-fig2", "b_f", True),
                                                     ("paper-fig5", "b_t", False)])
def test_reported_interval_is_certified_and_its_outside_is_not(scenario, name, largest):
    """Every value the result calls certified is, and just outside both ends it is not."""
    r = design(scenario, name, largest=largest)
    a, b = r.interval
    inside = np.geomspace(a, b, 9)[1:-1]
    assert all(analyze(scenario, overrides={name: float(p)}, check=False).guas for p in inside)
    for end, beyond in ((a, a * 0.98), (b, b * 1.02)):
        at_range_end = (end == r.lo and r.at_range_limit) or end in (r.lo, r.hi)
        if not at_range_end:
            try:
                assert not analyze(scenario, overrides={name: float(beyond)}, check=False).guas
            except AnalysisError:
                pass                     # beyond the applicability bound: not certified either


def test_interval_for_a_closed_certified_set():
    r = design("paper-fig5", "k_t")
    a, b = r.interval
    assert r.other_end == pytest.approx(b) and r.side == "above"
    assert a == pytest.approx(2004.01, rel=1e-5) and b == pytest.approx(51687.3, rel=1e-5)
    assert "2004.01 < k_t < 51687.3" in r.report()
    assert r.to_dict()["interval"] == [pytest.approx(a), pytest.approx(b)]
    # the largest certified k_t is the same upper end, found from the other side
    assert design("paper-fig5", "k_t", largest=True).value == pytest.approx(b, rel=1e-9)
