"""Lockstep batches: each run of a batch is the single-run master's run, bit for bit.

A batch mixes what a sweep mixes: other gains and wrists, measurement models
(quantisation, noise, delay) on some runs, a run that diverges, a run whose
FMU asks to stop, a run whose law raises; each must stop alone, with the
single run's rows, status, error and fault, while the others go on.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from fmu_switch import ParameterError, load_scenario
from fmu_switch.cosim import run
from fmu_switch.lockstep import run_lockstep, simulate_batch
from fmu_switch.measurement import MeasurementModel
from fmu_switch.plant import PlantFMU, reference_fmu


def _same(a, b):
    assert list(a.columns) == list(b.columns)
    for c in a.columns:
        if c == "mode":
            assert (a[c] == b[c]).all()
        else:                                   # bit for bit: -0.0 is not 0.0
            np.testing.assert_array_equal(a[c].to_numpy().view(np.int64), b[c].to_numpy().view(np.int64), c)
    for key in ("status", "error", "stopped_at", "fault", "skipped_parameters"):
        assert json.dumps(a.attrs[key], sort_keys=True) == json.dumps(b.attrs[key], sort_keys=True), key


@pytest.mark.parametrize("native", [True, False])
def test_rigid_batch_equals_single_runs(native, twin_fmu):
    base = load_scenario("paper-fig2", overrides={"rate": 10_000, "t_end": 0.25})
    scs = [base, base.with_overrides({"b_f": 9000.0}), base.with_overrides({"k_p": 9000.0, "k_d": 150.0}),
           base.with_overrides({"M": 1e-9}),                       # flies past the travel limit at once
           base.with_overrides({"x0": -0.0001}),                   # asks to stop at its travel limit
           base.with_overrides({"k_e": 2e6, "b_e": 30.0})]
    meas = [None, MeasurementModel(encoder_resolution=1e-6, force_noise=0.05, delay=1, seed=3), None, None,
            None, MeasurementModel(encoder_resolution=1e-7)]
    starts = [{}, {}, {}, {}, {"x_limit": 0.0005}, {}]
    plants = PlantFMU.instances(reference_fmu("RigidContact"), len(scs))
    # another tool's FMU in the same batch (other outputs), whose v turns nan: diverges
    scs.append(base)
    meas.append(None)
    starts.append({"nan_at": 0.05})
    plants.append(PlantFMU(twin_fmu))
    try:
        # a travel limit for one run only: its own start value, set on its own instance
        batch = run_lockstep(scs, plants, measurements=meas, start_values=starts, native=native)
        singles = [run(s, p, measurement=m, start_values=st, native=native)
                   for s, p, m, st in zip(scs, plants, meas, starts)]
    finally:
        for p in reversed(plants):
            p.close()
    statuses = [b.attrs["status"] for b in batch]
    assert statuses[3] == statuses[4] == "terminated" and statuses[6] == "diverged"
    # a sweep's records of the batch (the rigid runs measured together, the others one by one)
    from fmu_switch.sweep.worker import evaluate, evaluate_batch
    rigid = list(range(6))
    plants6 = PlantFMU.instances(reference_fmu("RigidContact"), 6)
    try:
        together = run_lockstep([scs[i] for i in rigid], plants6, measurements=[meas[i] for i in rigid],
                                start_values=[starts[i] for i in rigid], native=native, frames=None)
    finally:
        for p in reversed(plants6):
            p.close()
    assert evaluate_batch([scs[i] for i in rigid], together) == [evaluate(scs[i], singles[i]) for i in rigid]
    assert statuses.count("ok") == 4 and len(batch[0]) == 2501 and len(batch[6]) == 501
    for b, s in zip(batch, singles):
        _same(b, s)


@pytest.mark.parametrize("switch_on", ["x", "F_e"])
def test_law_in_c_equals_single_runs_through_failures(switch_on, twin_fmu):
    """The paper's law on ideal measurements runs in C between the checked rows: each run is still its
    single run bit for bit, through divergence, a stop request, another tool's FMU that turns nan,
    and a law whose output overflows to inf."""
    from fmu_switch import lockstep
    base = load_scenario("paper-fig2", overrides={"rate": 10_000, "t_end": 0.25})
    scs = [base, base.with_overrides({"b_f": 9000.0}), base.with_overrides({"k_p": 9000.0, "k_d": 150.0}),
           base.with_overrides({"M": 1e-9}), base.with_overrides({"x0": -0.0001}),
           base.with_overrides({"k_f": 1e308, "b_f": 1e308}),     # (3b) overflows at the first contact
           base]
    starts = [{}, {}, {}, {}, {"x_limit": 0.0005}, {}, {"nan_at": 0.05}]
    plants = PlantFMU.instances(reference_fmu("RigidContact"), 6) + [PlantFMU(twin_fmu)]
    try:
        batch = run_lockstep(scs, plants, start_values=starts, switch_on=switch_on)
        assert lockstep.timing["law_in_c"]
        singles = [run(s, p, start_values=st, switch_on=switch_on) for s, p, st in zip(scs, plants, starts)]
    finally:
        for p in reversed(plants):
            p.close()
    statuses = [b.attrs["status"] for b in batch]
    assert statuses[:3] == ["ok"] * 3 and statuses[3] != "ok" and statuses[4] == "terminated"
    assert statuses[5] == statuses[6] == "diverged"
    for b, s in zip(batch, singles):
        _same(b, s)


def test_wrist_batch_and_users_laws():
    base = load_scenario("paper-fig5", overrides={"rate": 5_000, "t_end": 0.2})
    scs = [base.with_overrides({"b_t": bt, "k_t": kt}) for bt in (20.0, 171.0, 600.0) for kt in (2e4, 5e4)]
    batch = simulate_batch(scs)
    for b, s in zip(batch, scs):
        _same(b, run(s, PlantFMU(reference_fmu("CompliantContact"))))
        assert "x_t" in b.columns

    def impedance(x, v, F_e, x_d, dx_d, ddx_d, F_d):           # numpy only: floats and arrays alike
        return 0.8 * ddx_d + 80.0 * (dx_d - v) + 4000.0 * (x_d - x)

    def no_contact(x, v, F_e, x_d, dx_d, ddx_d, F_d):           # raises for the runs that touch the wall
        if np.any(np.asarray(x) > 0.0):
            raise RuntimeError("no contact allowed")
        return impedance(x, v, F_e, x_d, dx_d, ddx_d, F_d)
    for law in (impedance, no_contact):
        for b, s in zip(simulate_batch(scs, controller=law), scs):
            _same(b, run(s, PlantFMU(reference_fmu("CompliantContact")), controller=law, native=False))
    stopped = [b.attrs["status"] for b in simulate_batch(scs, controller=no_contact)]
    assert set(stopped) == {"error"}                            # every wrist reaches the wall...
    assert len({b.attrs["stopped_at"] for b in simulate_batch(scs, controller=no_contact)}) == 1


GAIN = 2.0


def _impedance(M_a=0.8, K=4000, B=80.0, G=0.0, Z=0):
    """An impedance law reading its gains from its closure (K, Z ints) and GAIN from the module;
    with G = 1e200 its last term overflows to -inf at the first contact; -Z * x is 0 in Python
    for Z = 0 (an int), never -0.0."""
    def law(x, v, F_e, x_d, dx_d, ddx_d, F_d):
        return M_a * ddx_d + B * (dx_d - v) / GAIN * 2.0 + K * (x_d - x) - G * F_e * G + -Z * x
    return law


@pytest.mark.parametrize("G", [0.0, 1e200])
def test_users_law_in_c_equals_its_python_runs(G, twin_fmu):
    """A law of + - * / of its arguments and constants runs in C between the checked rows (its C
    from its Python: fastpath.user_law_c), in a batch and in a single run; each run is the Python
    master's run with floats bit for bit, through an overflow to inf, a stop request and
    another tool's FMU turning nan."""
    from fmu_switch import lockstep
    law = _impedance(G=G)
    base = load_scenario("paper-fig2", overrides={"rate": 10_000, "t_end": 0.25})
    scs = [base, base.with_overrides({"M": 2.0}), base.with_overrides({"x0": -0.0001}), base]
    starts = [{}, {}, {"x_limit": 0.0005}, {"nan_at": 0.05}]
    plants = PlantFMU.instances(reference_fmu("RigidContact"), 3) + [PlantFMU(twin_fmu)]
    try:
        batch = run_lockstep(scs, plants, start_values=starts, controller=law)
        assert lockstep.timing["law_in_c"]
        python = [run(s, p, start_values=st, controller=law, native=False) for s, p, st in zip(scs, plants, starts)]
        single = run(scs[1], plants[1], start_values=starts[1], controller=law)
        assert lockstep.timing["law_in_c"] and lockstep.timing["runs"] == 1
    finally:
        for p in reversed(plants):
            p.close()
    statuses = [b.attrs["status"] for b in batch]
    assert statuses[2] == "terminated" and statuses[3] == "diverged"
    assert statuses[:2] == (["ok", "ok"] if G == 0.0 else ["diverged", "diverged"])
    for b, s in zip(batch, python):
        _same(b, s)
    _same(single, python[1])


def test_which_users_laws_have_a_c_translation():
    import ctypes
    import functools
    from fmu_switch.fastpath import load_user_law, user_law_c

    source, values = user_law_c(_impedance(K=6000))
    assert values == (80.0, 0.0, 2.0, 6000.0, 0.8, 0.0)   # B, G, GAIN, K, M_a, Z: p[0..5]; x .. F_d: a0..a6
    assert ("return (((((p[4] * a5) + (((p[0] * (a4 - a1)) / p[2]) * 2.0)) + (p[3] * (a3 - a0))) "
            "- ((p[1] * a2) * p[1])) + ((0.0 - p[5]) * a0));") in source
    # other gains, the same compiled library: the constants are an argument
    (f1, g1), (f2, g2) = load_user_law(_impedance()), load_user_law(_impedance(K=1e5, B=1.0))
    assert ctypes.cast(f1, ctypes.c_void_p).value == ctypes.cast(f2, ctypes.c_void_p).value
    assert list(g2) == [1.0, 0.0, 2.0, 1e5, 0.8, 0.0]
    assert list(g1) == [80.0, 0.0, 2.0, 4000.0, 0.8, 0.0]
    Z, N, K = 0.0, True, 3

    class Gain(float):                                  # its own product: C would not call it
        def __mul__(self, other):
            return float(self) * other * 2.0
    H = Gain(4000.0)

    def branch(x, v, F_e, x_d, dx_d, ddx_d, F_d):
        if x > 0:
            return -F_e
        return x_d - x

    def clip(x, v, F_e, x_d, dx_d, ddx_d, F_d):
        return np.clip(x_d - x, -1.0, 1.0)

    def by_variable(x, v, F_e, x_d, dx_d, ddx_d, F_d):
        return 1.0 / (x - x_d)

    def by_zero(x, v, F_e, x_d, dx_d, ddx_d, F_d):
        return (x_d - x) / Z

    def integers(x, v, F_e, x_d, dx_d, ddx_d, F_d):
        return 2 * 3 * (x_d - x)

    def negated_integers(x, v, F_e, x_d, dx_d, ddx_d, F_d):       # exact in Python, rounded in C
        return ((-9007199254740992 - 1) - 1) * 1e-12 + (-K * K) * x

    def float_subclass(x, v, F_e, x_d, dx_d, ddx_d, F_d):
        return H * (x_d - x)

    def not_finite(x, v, F_e, x_d, dx_d, ddx_d, F_d):
        return v / 1e999

    def flag(x, v, F_e, x_d, dx_d, ddx_d, F_d):
        return N * (x_d - x)

    def six(x, v, F_e, x_d, dx_d, ddx_d):
        return x_d - x

    def default(x, v, F_e, x_d, dx_d, ddx_d, F_d=0.0):
        return x_d - x

    @functools.wraps(_impedance())
    def wrapped(*args):
        return _impedance()(*args)
    refused = {branch: "not one return", clip: "np.clip", by_variable: "a quotient by 'x - x_d'",
               by_zero: "a quotient by 'Z'", integers: r"'2 \* 3' is integer arithmetic", flag: "'N'",
               negated_integers: r"'-9007199254740992 - 1' is integer arithmetic", float_subclass: "'H'",
               not_finite: "'1e309'",
               six: "seven positional", default: "seven positional", wrapped: "not a plain function",
               (lambda x, v, F_e, x_d, dx_d, ddx_d, F_d: x_d - x): "not a plain def"}
    for law, why in refused.items():
        with pytest.raises(ValueError, match=why):
            user_law_c(law)
        assert load_user_law(law) is None


def test_a_law_whose_file_changed_or_too_deep_runs_in_numpy(tmp_path, monkeypatch):
    """The source on disk is translated only if it compiles to the running code; an expression
    too deep to translate is refused, not a RecursionError."""
    import importlib
    from fmu_switch import lockstep, simulate
    from fmu_switch.fastpath import user_law_c
    text = "def law(x, v, F_e, x_d, dx_d, ddx_d, F_d):\n    return 4000.0 * (x_d - x) - 80.0 * v\n"
    (tmp_path / "edited_law.py").write_text(text)
    (tmp_path / "deep_law.py").write_text("def law(x, v, F_e, x_d, dx_d, ddx_d, F_d):\n    return 4000.0 * (x_d - x)"
                                          + " - 1e-9 * v" * 1500 + "\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    edited, deep = importlib.import_module("edited_law").law, importlib.import_module("deep_law").law
    (tmp_path / "edited_law.py").write_text(text.replace("80.0", "90.0"))     # after the import
    for law, why in ((edited, "is not the code that runs"), (deep, "too deep")):
        with pytest.raises(ValueError, match=why):
            user_law_c(law)
        lockstep.timing.clear()
        df = simulate("paper-fig2", rate=10_000, t_end=0.05, controller=law)
        assert "law_in_c" not in lockstep.timing            # the single-run master's Python loop
        _same(df, simulate("paper-fig2", rate=10_000, t_end=0.05, controller=law, native=False))


def test_a_single_run_calls_the_law_with_floats_where_the_master_does():
    """Where a translated law runs in C, the rows the master computes still call it with floats, as
    the Python master does: an overflow is divergence, not a numpy warning turned into an error."""
    import warnings
    from fmu_switch import lockstep, simulate

    def law(x, v, F_e, x_d, dx_d, ddx_d, F_d):
        return (x + 1e308) * 10.0
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        with np.errstate(over="raise"):
            df = simulate("paper-fig2", rate=10_000, t_end=0.05, controller=law)
            assert lockstep.timing["law_in_c"]
            ref = simulate("paper-fig2", rate=10_000, t_end=0.05, controller=law, native=False)
    assert df.attrs["status"] == ref.attrs["status"] == "diverged"
    _same(df, ref)


def test_runs_of_different_families_are_refused():
    a = load_scenario("paper-fig2", overrides={"rate": 10_000})
    b = load_scenario("paper-fig2", overrides={"rate": 20_000})
    with pytest.raises(ParameterError, match="one family"):
        simulate_batch([a, b])


def test_bad_batch_input_is_named():
    from fmu_switch import FmuError
    assert simulate_batch([]) == []
    with pytest.raises(ParameterError, match=r"`n` = 0 .* integer >= 1"):
        PlantFMU.instances(reference_fmu("RigidContact"), 0)
    with pytest.raises(FmuError, match="nope.fmu does not exist"):
        PlantFMU.instances("nope.fmu", 2)
    base = load_scenario("paper-fig2", overrides={"rate": 10_000, "t_end": 0.01})
    plants = PlantFMU.instances(reference_fmu("RigidContact"), 2)
    try:
        with pytest.raises(ParameterError, match="start_values"):
            run_lockstep([base, base], plants, start_values=[{}])
    finally:
        for p in plants:
            p.close()


def test_arrays_without_pandas_are_the_frames():
    """frames=False (what a sweep evaluates) holds each frame's columns and attrs; the records agree."""
    from fmu_switch.sweep.worker import evaluate, evaluate_batch
    base = load_scenario("paper-fig5", overrides={"rate": 5_000, "t_end": 0.2})
    scs = [base.with_overrides({"b_t": bt}) for bt in (20.0, 171.0, 600.0)]
    plants = PlantFMU.instances(reference_fmu("CompliantContact"), len(scs))
    try:
        frames = run_lockstep(scs, plants)
        arrays = run_lockstep(scs, plants, frames=False)
        batch = run_lockstep(scs, plants, frames=None)
    finally:
        for p in reversed(plants):
            p.close()
    # the records measured on the batch's columns at once are each run's own, number for number
    assert evaluate_batch(scs, batch) == [evaluate(s, arr) for s, arr in zip(scs, arrays)]
    assert [r["status"] for r in evaluate_batch(scs, batch)] == ["ok"] * 3
    for s, df, arr in zip(scs, frames, arrays):
        assert arr.columns == list(df.columns) and len(arr) == len(df)
        _same(arr.to_frame(), df)
        assert evaluate(s, arr) == evaluate(s, df)
        # attrs entries are shared with every column pandas hands out, so they refuse changes
        with pytest.raises(TypeError, match="read-only"):
            df.attrs["parameters"]["M"] = 2.0
        assert df["x"].attrs["parameters"] is df.attrs["parameters"]
        assert json.loads(json.dumps(df.attrs["contact_windows"])) == [list(w) for w in df.attrs["contact_windows"]]
