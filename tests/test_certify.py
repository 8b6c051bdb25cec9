"""Theorem 1 over boxes of parameters: the interval arithmetic, the closed form it
encloses, and certify()/design(box=) checked against analyze at many points."""

from __future__ import annotations

import itertools
import json
import math
import random
from fractions import Fraction

import mpmath
import numpy as np
import pytest

from fmu_switch import AnalysisError, ParameterError
from fmu_switch.cli import main
from fmu_switch.params import load_scenario
from fmu_switch.stability import analyze, certify, design, numerical_lambda, theorem1
from fmu_switch.stability.box import _Problem, check_box, parse_box
from fmu_switch.stability.intervals import Interval, exit_time, exit_time_lower, exp_bounds, point

# ---------------------------------------------------------------------------
# the interval arithmetic: every result contains the exact one
# ---------------------------------------------------------------------------


def _rand_interval(rng):
    a = rng.uniform(-1e3, 1e3) * 10 ** rng.uniform(-5, 5)
    b = a + abs(rng.uniform(0, 1)) * 10 ** rng.uniform(-8, 3)
    return Interval(a, b)


def test_basic_operations_enclose_the_exact_results():
    rng = random.Random(1)
    for _ in range(3000):
        x, y = _rand_interval(rng), _rand_interval(rng)
        xs = [Fraction(v) for v in (x.lo, x.hi, (x.lo + x.hi) / 2)]
        ys = [Fraction(v) for v in (y.lo, y.hi, (y.lo + y.hi) / 2)]
        for op, f in (("+", lambda a, b: a + b), ("-", lambda a, b: a - b), ("*", lambda a, b: a * b)):
            r = {"+": x + y, "-": x - y, "*": x * y}[op]
            for a, b in itertools.product(xs, ys):
                assert Fraction(r.lo) <= f(a, b) <= Fraction(r.hi), (op, x, y)
        if not (y.lo <= 0 <= y.hi):
            r = x / y
            for a, b in itertools.product(xs, ys):
                assert Fraction(r.lo) <= a / b <= Fraction(r.hi)
        sq = x.square()
        for a in xs:
            assert Fraction(sq.lo) <= a * a <= Fraction(sq.hi)


def test_rounding_is_outward_even_where_the_float_result_is_exact():
    r = point(0.1) + point(0.2)
    assert r.lo < 0.30000000000000004 and r.hi > 0.3
    assert (point(2.0) * 3.0).lo < 6.0 < (point(2.0) * 3.0).hi
    s = Interval(4.0, 9.0).sqrt()
    assert s.lo < 2.0 and s.hi > 3.0


def test_exp_and_exit_time_against_mpmath_at_300_bits():
    ctx = mpmath.MPContext()
    ctx.prec = 300
    rng = random.Random(2)
    for _ in range(400):
        x = rng.uniform(-50, 50)
        e = exp_bounds(point(x))
        assert ctx.mpf(e.lo) <= ctx.exp(x) <= ctx.mpf(e.hi)
        rho = rng.choice([-1, 1]) * 10 ** rng.uniform(-4, 3)
        sigma = -1 + 10 ** rng.uniform(-4, 4)
        nu2 = ctx.mpf(sigma)
        if nu2 > 0:
            nu = ctx.sqrt(nu2)
            exact = ctx.atan2(nu, rho) / nu     # arg(ρ + iν)/ν, in (0, π/ν)
        elif rho > 0 and rho * rho + sigma > 0:
            mu = ctx.sqrt(-nu2)
            exact = ctx.atanh(mu / rho) / mu
        else:
            exact = ctx.inf
        t = exit_time(point(rho), point(sigma))
        assert ctx.mpf(t.lo) <= exact <= ctx.mpf(t.hi)
        if exact != ctx.inf:
            assert t.hi - t.lo <= 2 * math.ulp(float(exact))   # one ulp each way


def test_exit_time_is_the_crossing_time_of_the_return_map():
    """T_i = B_i t_i / 2 with t_i the time the solution of (10) spends in each sector,
    measured on solutions (matrix exponentials, located crossings)."""
    for K1, B1, K2, B2 in ((4000, 80, 2e6, 25), (4000, 80, 2e6, 20 + 9586.1), (4000, 1000, 2e6, 3e3),
                           (4000, 80, 5e4, 500)):
        n = numerical_lambda(K1, B1, K2, B2)
        dK, dB = K1 - K2, B1 - B2
        for i, (K, B, t) in enumerate(((K1, B1, n.t_1), (K2, B2, n.t_2)), start=1):
            Q = B * dK - 2 * K * dB
            rho = (-Q if i == 1 else Q) / (2 * abs(dK)) * 2 / B      # 2 r_i / B_i
            sigma = 4 * K / B ** 2 - 1
            T = exit_time(point(rho), point(sigma))
            if t is None:
                assert T.lo == math.inf
            else:
                assert B * t / 2 == pytest.approx(T.lo, rel=1e-9)


def test_exit_time_decreases_in_rho_and_sigma():
    """The monotonicity the enclosure rests on (proved in docs/analysis.md), checked
    on random pairs of points ordered in both coordinates."""
    rng = random.Random(3)
    for _ in range(5000):
        r1 = rng.choice([-1, 1]) * 10 ** rng.uniform(-3, 2)
        s1 = -1 + 10 ** rng.uniform(-3, 3)
        r2 = r1 + 10 ** rng.uniform(-4, 1)
        s2 = s1 + 10 ** rng.uniform(-4, 2)
        assert exit_time_lower(r2, s2) <= exit_time_lower(r1, s1) * (1 + 1e-15)
        assert exit_time_lower(r2, s1) <= exit_time_lower(r1, s1) * (1 + 1e-15)
        assert exit_time_lower(r1, s2) <= exit_time_lower(r1, s1) * (1 + 1e-15)


# ---------------------------------------------------------------------------
# the closed form: at a point it is Theorem 1 as analyze evaluates it
# ---------------------------------------------------------------------------


def _random_design(rng):
    return {"M": 10 ** rng.uniform(-1, 1), "b": rng.choice([0.0, 10 ** rng.uniform(-2, 1)]),
            "k_e": 10 ** rng.uniform(4, 8), "b_e": 10 ** rng.uniform(-1, 2),
            "k_p": 10 ** rng.uniform(2, 5), "k_d": 10 ** rng.uniform(0, 3.5),
            "k_f": rng.choice([0.0, 10 ** rng.uniform(-1, 1)]), "b_f": 10 ** rng.uniform(-1, 5)}


@pytest.mark.parametrize("scenario", ["paper-fig2", "paper-fig5"])
def test_enclosure_of_a_point_is_theorem_1_in_every_case(scenario):
    """Complex, repeated, real eigenvalues, visible eigenvectors (Λ_i := 0): the
    enclosure of a degenerate box is Λ of Theorem 1 to rounding, 0 exactly when
    an eigenvector is visible."""
    rng = random.Random(4)
    base = load_scenario(scenario)
    counts = {}
    for _ in range(3000):
        pt = _random_design(rng)
        if scenario == "paper-fig5":
            pt.update(k_t=10 ** rng.uniform(3, 6), b_t=10 ** rng.uniform(0, 3))
        prob = _Problem(base, {n: (v, v) for n, v in pt.items()})
        t = prob.theorem_at(pt)
        enc = prob.enclose(prob.box)
        if t is None:
            assert not enc.lemma
            continue
        counts[t.condition] = counts.get(t.condition, 0) + 1
        if t.visible:
            assert enc.upper == 0.0
        else:
            assert enc.upper == pytest.approx(t.Lambda, rel=1e-9)
            assert enc.upper >= t.Lambda * (1 - 1e-11)
    # every branch of Theorem 1 was exercised
    assert {"i.a", "ii", "none"} <= set(counts) and (counts.get("i.b.1", 0) + counts.get("i.b.2", 0)) > 0


def test_repeated_eigenvalue_points():
    """B_i^2 = 4 K_i exactly (13): K1 = 1600 with B1 = 80."""
    prob = _Problem(load_scenario("paper-fig2"), {"k_p": (1600.0, 1600.0)})
    enc = prob.enclose(prob.box)
    t = theorem1(1600, 80, 2e6, 25)
    assert enc.upper == pytest.approx(t.Lambda, rel=1e-9)


# ---------------------------------------------------------------------------
# certify: proofs that sampling cannot refute, counterexamples analyze confirms
# ---------------------------------------------------------------------------


def _sample_max(scenario, box, n, seed, overrides=None):
    """Largest Λ over ``n`` random points of the box (plus its corners), through the
    same mode_gains -> theorem1 path as analyze; and whether any point fails."""
    prob = _Problem(load_scenario(scenario, overrides=overrides), check_box(box))
    rng = np.random.default_rng(seed)
    names = list(box)
    lo = np.array([box[k][0] for k in names])
    hi = np.array([box[k][1] for k in names])
    pts = lo + (hi - lo) * rng.random((n, len(names)))
    corners = np.array(list(itertools.product(*[(a, b) for a, b in zip(lo, hi)])))
    worst, fails = 0.0, 0
    for row in np.vstack([corners, pts]):
        t = prob.theorem_at(dict(zip(names, row)))
        if t is None or not t.guas:
            fails += 1
        elif not t.visible:
            worst = max(worst, t.Lambda)
    return worst, fails


#: certified boxes, two of them within 1 % of Lambda = 1 (the design bounds for the box)
CERTIFIED_BOXES = [
    ("paper-fig2", {"k_e": (8e5, 1.2e6), "b_e": (8, 12), "M": (0.8, 1.2)}, {"b_f": 2e4}),
    ("paper-fig2", {"k_e": (8e5, 1.2e6), "b_e": (8, 12), "M": (0.8, 1.2)}, {"b_f": 13672.4}),
    ("paper-fig5", {"M": (0.95, 1.05), "k_e": (9.5e5, 1.05e6), "b_e": (9.5, 10.5), "k_p": (3800, 4200),
                    "k_d": (76, 84), "k_t": (4.75e4, 5.25e4), "b_t": (205.0, 226.0)}, None),
    ("paper-fig5", {"b_t": (163.81, 400.0), "k_t": (4e4, 5e4)}, None),
]


@pytest.mark.slow
@pytest.mark.parametrize("scenario, box, overrides", CERTIFIED_BOXES)
def test_a_certified_box_has_no_failing_point_among_1e5(scenario, box, overrides):
    c = certify(scenario, box, overrides=overrides, max_boxes=200_000)
    assert c.answer == "certified" and c.counterexample is None
    assert c.bound < 1.0
    worst, fails = _sample_max(scenario, box, 100_000, seed=len(box), overrides=overrides)
    assert fails == 0
    assert worst <= c.bound                  # the proved bound holds at every sampled point
    assert c.largest_seen <= c.bound


def test_boxes_that_touch_lambda_1_within_1_percent_are_certified_and_tight():
    c = certify("paper-fig2", CERTIFIED_BOXES[1][1], overrides={"b_f": 13672.4})
    assert c.answer == "certified"
    assert 0.99 < c.largest_seen < 1.0 and c.largest_seen <= c.bound < 1.0


def test_sampled_points_agree_with_analyze_itself():
    """theorem_at (the point check of certify) is analyze's verdict and Λ."""
    box = {"k_e": (1e5, 1e7), "b_e": (5, 50), "M": (0.8, 1.2), "b_t": (100, 400)}
    prob = _Problem(load_scenario("paper-fig5"), check_box(box))
    rng = random.Random(6)
    for _ in range(60):
        pt = {k: rng.uniform(*v) for k, v in box.items()}
        t = prob.theorem_at(pt)
        a = analyze("paper-fig5", overrides=pt, check=False)
        assert a.guas == t.guas and a.condition == t.condition
        assert (a.Lambda is None and t.Lambda is None) or a.Lambda == t.Lambda


@pytest.mark.parametrize("scenario, box, overrides", [
    ("paper-fig2", {"k_e": (1e5, 1e7), "b_e": (5, 50), "M": (0.8, 1.2)}, {"b_f": 2e4}),
    ("paper-fig5", {"b_t": (150.0, 170.0)}, None),
    # paper-fig3's b_f = 9000 (Λ = 1.0855) up to just above the bound 9586.11
    ("paper-fig2", {"b_f": (9000.0, 9600.0)}, None),
    # K2 <= K1 in part of the box: Lemma 1 does not apply there
    ("paper-fig5", {"k_t": (1000.0, 5e4)}, None),
])
def test_not_certified_boxes_give_a_counterexample_that_analyze_confirms(scenario, box, overrides):
    c = certify(scenario, box, overrides=overrides)
    assert c.answer == "not certified"
    ce = c.counterexample
    assert all(box[k][0] <= ce[k] <= box[k][1] for k in box)
    over = {**(overrides or {}), **{k: ce[k] for k in box}}
    if ce["condition"].startswith("none (Lemma 1"):   # K2 <= K1 there: analyze refuses it
        with pytest.raises(AnalysisError, match="K2 > K1"):
            analyze(scenario, overrides=over, check=False)
    else:
        a = analyze(scenario, overrides=over, check=False)
        assert not a.guas and a.Lambda == ce["Lambda"]
    assert set(ce) >= {"M", "b", "k_e", "b_e", "k_p", "k_d", "k_f", "b_f", "Lambda", "condition"}


@pytest.mark.parametrize("scenario, name, value", [("paper-fig2", "b_f", 9586.107),
                                                    ("paper-fig5", "b_t", 163.8005)])
def test_one_parameter_boxes_agree_with_design(scenario, name, value):
    d = design(scenario, name)
    assert d.value == pytest.approx(value, rel=1e-6)
    above = certify(scenario, {name: (d.value * (1 + 1e-6), d.value * 3)})
    assert above.answer == "certified"
    below = certify(scenario, {name: (d.value * (1 - 1e-6), d.value * 3)})
    assert below.answer == "not certified"
    assert below.counterexample[name] < d.value


def test_visible_eigenvectors_are_proved_for_whole_boxes():
    """k_d = 1000 makes A1's eigenvalues real; for b_f above 2984.06 the fast
    eigenvector is visible in S1 (Theorem 1 i.a), on the whole box."""
    assert analyze("paper-fig2", overrides={"k_d": 1000, "b_f": 3000}).condition == "i.a"
    c = certify("paper-fig2", {"b_f": (3000.0, 1e5)}, overrides={"k_d": 1000})
    assert c.answer == "certified" and c.proved["i.a"] > 0 and c.bound == 0.0


def test_undecided_when_the_budget_runs_out_with_what_is_left():
    c = certify("paper-fig2", {"b_f": (9586.2, 9600)}, max_boxes=3)
    assert c.answer == "undecided" and c.boxes == 3
    assert c.remaining_count >= 1 and 0 < c.remaining_fraction <= 1
    assert all("max_boxes" in b.need for b in c.remaining)
    assert certify("paper-fig2", {"b_f": (9586.2, 9600)}).answer == "certified"


def test_a_wrist_range_on_a_rigid_scenario_adds_the_default_wrist():
    c = certify("paper-fig2", {"b_t": (200.0, 300.0)})
    a = analyze("paper-fig2", overrides={"b_t": 250.0})
    assert a.compliant and c.answer == ("certified" if a.guas else "not certified")


# ---------------------------------------------------------------------------
# bad boxes: a clear error naming the bound
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("box, words", [
    ({"k_e": (1e7, 1e5)}, ["k_e", "LO <= HI"]),
    ({"k_e": (float("nan"), 1e6)}, ["k_e (lower bound)", "finite"]),
    ({"M": (0.5, float("inf"))}, ["M (upper bound)", "finite"]),
    ({"k_e": (-1.0, 1e6)}, ["k_e (lower bound)", "physical domain k_e > 0"]),
    ({"b": (-0.1, 1.0)}, ["b (lower bound)", "b >= 0"]),
    ({"M_a": (0.5, 1.0)}, ["M_a", "does not enter"]),
    ({"x0": (0.5, 1.0)}, ["x0", "does not enter"]),
    ({"k_q": (0.5, 1.0)}, ["k_q", "one of M, b, k_e"]),
    ({"k_e": "wide"}, ["k_e", "(LO, HI)"]),
    ({}, ["box", "non-empty"]),
])
def test_bad_boxes_are_refused_by_name(box, words):
    with pytest.raises(ParameterError) as e:
        certify("paper-fig2", box)
    for w in words:
        assert w in str(e.value)


def test_bad_budget_and_target():
    with pytest.raises(ParameterError, match="max_boxes"):
        certify("paper-fig2", {"b_f": (1, 2)}, max_boxes=0)
    with pytest.raises(ParameterError, match="target"):
        certify("paper-fig2", {"b_f": (1, 2)}, target=1.5)


def test_parse_box_forms():
    assert parse_box(["k_e=1e5..1e7", "M=1.5"]) == {"k_e": (1e5, 1e7), "M": (1.5, 1.5)}
    with pytest.raises(ParameterError, match="twice"):
        parse_box(["M=1..2", "M=2..3"])
    with pytest.raises(ParameterError, match="NAME=LO..HI"):
        parse_box(["k_e"])


# ---------------------------------------------------------------------------
# design for a box
# ---------------------------------------------------------------------------


def test_design_for_a_box_is_the_worst_points_own_bound():
    box = {"k_e": (8e5, 1.2e6), "b_e": (8, 12), "M": (0.8, 1.2)}
    r = design("paper-fig2", "b_f", box=box)
    assert r.answer == "certified" and r.certificate.answer == "certified"
    # the limit point's own bound (design at that point) is the box's, just below value
    own = design("paper-fig2", "b_f", overrides=r.limit_point)
    assert own.value == pytest.approx(r.limit_value, rel=1e-9)
    assert r.limit_value < r.value <= r.limit_value * (1 + 1.1e-4)
    # every value below the limit fails at the limit point, so at the box
    c = certify("paper-fig2", {**box, "b_f": (r.limit_value * (1 - 1e-6),) * 2})
    assert c.answer == "not certified"
    # the box's bound is far above the nominal point's 9586.11
    assert r.value > 1.4 * design("paper-fig2", "b_f").value


def test_design_for_a_box_largest_side():
    r = design("paper-fig5", "k_t", box={"k_e": (8e5, 1.2e6), "M": (0.8, 1.2)}, largest=True)
    assert r.side == "below" and r.answer == "certified"
    assert r.limit_value * (1 - 1.1e-4) <= r.value < r.limit_value


def test_design_for_a_box_refuses_the_varied_parameter_in_the_box():
    with pytest.raises(ParameterError, match="outside the box"):
        design("paper-fig2", "b_f", box={"b_f": (1, 2)})


# ---------------------------------------------------------------------------
# the command line
# ---------------------------------------------------------------------------


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_certify_json(capsys):
    code, out, _ = run(capsys, "certify", "paper-fig2", "--box", "k_e=8e5..1.2e6", "--box", "b_e=8..12",
                       "--box", "M=0.8..1.2", "--set", "b_f=2e4", "--json")
    assert code == 0
    d = json.loads(out)
    assert d["answer"] == "certified" and d["counterexample"] is None
    assert 0 < d["bound"] < 1 and d["boxes"] >= 1 and d["time_s"] >= 0
    assert d["box"] == {"k_e": [8e5, 1.2e6], "b_e": [8.0, 12.0], "M": [0.8, 1.2]}


def test_cli_certify_not_certified_exits_0_with_the_point(capsys):
    code, out, _ = run(capsys, "certify", "paper-fig2", "--box", "k_e=1e5..1e7", "--box", "b_e=5..50",
                       "--box", "M=0.8..1.2", "--set", "b_f=2e4", "--json")
    assert code == 0
    d = json.loads(out)
    assert d["answer"] == "not certified" and d["counterexample"]["Lambda"] >= 1
    code, out, _ = run(capsys, "certify", "paper-fig2", "--box", "b_f=9586.2..9600", "--max-boxes", "3")
    assert code == 0 and "UNDECIDED" in out


@pytest.mark.parametrize("argv, words", [
    (["--box", "k_e=1e7..1e5"], ["k_e", "LO <= HI"]),
    (["--box", "M_a=1..2"], ["M_a", "does not enter"]),
    (["--box", "k_e=abc..1"], ["--box k_e", "finite number"]),
    (["--box", "k_e=1..2", "--max-boxes", "0"], ["--max-boxes", ">= 1"]),
])
def test_cli_certify_bad_requests_exit_2(capsys, argv, words):
    code, out, err = run(capsys, "certify", "paper-fig2", *argv)
    assert code == 2 and out == "" and "Traceback" not in err
    for w in words:
        assert w in err


def test_cli_design_box(capsys):
    code, out, _ = run(capsys, "design", "paper-fig2", "--vary", "b_f", "--box", "k_e=8e5..1.2e6",
                       "--box", "M=0.8..1.2", "--json")
    assert code == 0
    d = json.loads(out)
    assert d["answer"] == "certified" and d["certificate"]["answer"] == "certified"
    assert d["value"] > d["limit_value"] > 9586.11


# ---------------------------------------------------------------------------
# the proof against the 1,000-run sweep and the map
# ---------------------------------------------------------------------------


@pytest.mark.slow
def test_cells_certified_for_the_sweep_range_agree_with_its_1000_runs():
    """examples/sweeps/fig5-wrist.toml (b_t x k_t, 40 x 25 log grid): every grid cell is
    certified or refuted as a box; every run at a corner of a certified cell is
    certified by analyze's verdict and does not bounce (the confusion table's
    "certified / bouncing" is 0), and the proved cells cover most certified runs."""
    from fmu_switch.stability.box import certify_cells
    from fmu_switch.sweep.runner import plan_runs
    from fmu_switch.sweep.spec import load_sweep
    from fmu_switch.sweep.worker import run_batch
    spec = load_sweep("examples/sweeps/fig5-wrist.toml")
    runs, payloads = plan_runs(spec)
    base = spec.scenario_for({})
    records = {}
    for k in range(0, len(runs), 125):
        chunk = runs[k:k + 125]
        for rec in run_batch(base, [(r.run_id, r.params) for r in chunk], payloads[chunk[0].fmu]):
            p = rec["params"]
            records[(p["b_t"], p["k_t"])] = rec["result"]
    assert len(records) == 1000 and all(r["status"] == "ok" for r in records.values())
    bts = sorted({k[0] for k in records})
    kts = sorted({k[1] for k in records})
    cells = certify_cells("paper-fig5", "b_t", bts, "k_t", kts, {})
    proved_corners = set()
    for c in cells[cells["answer"] == "certified"].itertuples(index=False):
        proved_corners |= {(c.b_t_lo, c.k_t_lo), (c.b_t_lo, c.k_t_hi), (c.b_t_hi, c.k_t_lo), (c.b_t_hi, c.k_t_hi)}
    certified_runs = {k for k, r in records.items() if r["certified"]}
    assert proved_corners <= certified_runs
    assert not any(records[k]["bouncing"] for k in proved_corners)
    assert not any(records[k]["bouncing"] for k in certified_runs)      # the table's 0
    assert len(proved_corners) >= 0.9 * len(certified_runs)
    # a refuted cell has a corner or an inside point that analyze does not certify
    refuted = cells[cells["answer"] == "not certified"]
    assert len(refuted) > 0


def test_map_with_a_box_shades_the_cells_certified_for_the_whole_box(capsys, tmp_path):
    png = tmp_path / "m.png"
    code = main(["map", "paper-fig5", "--x", "b_t:100:1000", "--y", "k_t:1e4:1e5", "--n", "6",
                 "--box", "k_e=5e5..2e6", "--box", "M=0.9..1.1", "--out", str(png)])
    out, _ = capsys.readouterr()
    assert code == 0 and png.exists() and "25 cells" in out
    import pandas as pd
    cells = pd.read_csv(tmp_path / "m-box.csv")
    assert len(cells) == 25 and set(cells["answer"]) <= {"certified", "not certified", "undecided"}
    for r in cells.itertuples(index=False):
        box = {"k_e": (5e5, 2e6), "M": (0.9, 1.1), "b_t": (r.b_t_lo, r.b_t_hi), "k_t": (r.k_t_lo, r.k_t_hi)}
        if r.answer == "certified":
            worst, fails = _sample_max("paper-fig5", box, 300, seed=1)
            assert fails == 0
    assert (cells["answer"] == "certified").any() and (cells["answer"] == "not certified").any()


def test_the_cli_default_budget_is_the_librarys():
    from fmu_switch.cli.analysis import MAX_BOXES_DEFAULT
    from fmu_switch.stability.box import MAX_BOXES
    assert MAX_BOXES_DEFAULT == MAX_BOXES


def test_a_time_limit_answers_undecided_with_what_was_proved():
    box = {"M": (0.95, 1.05), "k_e": (9.5e5, 1.05e6), "b_e": (9.5, 10.5), "k_p": (3800, 4200),
           "k_d": (76, 84), "k_t": (4.75e4, 5.25e4), "b_t": (205.0, 226.0)}
    c = certify("paper-fig5", box, time_limit=0.05)
    assert c.answer == "undecided" and c.remaining_count > 0 and c.elapsed < 5.0
    with pytest.raises(ParameterError, match="time_limit"):
        certify("paper-fig5", box, time_limit=-1)

