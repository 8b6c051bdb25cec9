"""``fmu-switch export-loop``: the closed loop as one fmpy container FMU.

Container semantics (fmpy 0.3.32, see :mod:`fmu_switch.container`): fixed
internal steps of h, every component stepped over [t, t + h) with the
inputs set at t, then the connections copied in order (plant -> controller
first). With the feedthrough controller the plant therefore holds
``F_c(t_k) = law(x(t_k), ..., ref(t_k))`` over ``[t_k, t_k + h)``, which is
``fmu_switch.simulate`` (delay 0); with ``--delay 1`` it is
``MeasurementModel(delay=1)``.

Tolerance: the same arithmetic runs in the same order on the same plant
binary, so the result is expected bit for bit; the tests allow 1e-12 of
each signal's peak (measured: 0.0 for every signal of paper-fig2, -fig5 and
the delayed variant). The loop's controller is the native FMU (C) by
default; with ``--python`` the pythonfmu one, and the two container runs are
compared bit for bit.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from fmu_switch import simulate
from fmu_switch.cli import main
from fmu_switch.measurement import MeasurementModel

pytest.importorskip("pythonfmu")
pytest.importorskip("fmpy.container_fmu")
FMPY = Path(sys.executable).with_name("fmpy")
#: max |container - simulate| / peak of the signal
TOL = 1e-12
SIGNALS = ["x", "v", "F_e", "F_c", "x_d", "dx_d", "ddx_d", "F_d"]


def export(tmp_path, scenario, *extra) -> Path:
    out = tmp_path / f"{scenario}{''.join(extra).replace('-', '_')}.fmu"
    assert main(["export-loop", scenario, "--out", str(out), *extra]) == 0
    return out


def fmpy_simulate(fmu: Path, interval: float) -> pd.DataFrame:
    csv = fmu.with_suffix(".csv")
    exe = str(FMPY) if FMPY.exists() else "fmpy"
    subprocess.run([exe, "simulate", str(fmu), "--output-interval", repr(interval),
                    "--output-file", str(csv)], check=True, capture_output=True, timeout=120)
    return pd.read_csv(csv)


def relative_error(loop: pd.DataFrame, ref: pd.DataFrame, signals) -> dict[str, float]:
    return {c: float(np.abs(loop[c].to_numpy() - ref[c].to_numpy()).max()
                     / max(np.abs(ref[c].to_numpy()).max(), 1e-300)) for c in signals}


@pytest.fixture(scope="module")
def fig2_loop(tmp_path_factory):
    return export(tmp_path_factory.mktemp("loop"), "paper-fig2")


def test_fmpy_simulate_runs_the_paper_scenario_as_simulate(fig2_loop):
    loop = fmpy_simulate(fig2_loop, 1e-5)
    ref = simulate("paper-fig2")
    assert len(loop) == len(ref) == 40001
    assert np.array_equal(loop["time"].to_numpy(), ref["time"].to_numpy())
    err = relative_error(loop, ref, SIGNALS)
    assert max(err.values()) <= TOL, err
    # the run is the paper's Fig. 2: the manipulator loses contact in the intended window
    from fmu_switch import run_metrics
    loop.attrs.update(ref.attrs)
    assert run_metrics(loop).contact_losses == run_metrics(ref).contact_losses == 2


def test_container_makes_fixed_internal_steps(fig2_loop):
    """Output every 10 samples: the container still steps at h inside."""
    loop = fmpy_simulate(fig2_loop, 1e-4)
    ref = simulate("paper-fig2").iloc[::10].reset_index(drop=True)
    assert len(loop) == len(ref) == 4001
    err = relative_error(loop, ref, SIGNALS)
    assert max(err.values()) <= TOL, err


def test_delay_variant_is_measurement_delay_one(tmp_path):
    loop = fmpy_simulate(export(tmp_path, "paper-fig2", "--delay", "1", "--t-end", "0.2"), 1e-5)
    delayed = simulate("paper-fig2", t_end=0.2, measurement=MeasurementModel(delay=1))
    err = relative_error(loop, delayed, SIGNALS)
    assert max(err.values()) <= TOL, err
    # and it is a different run from the undelayed one: the semantics matter
    undelayed = simulate("paper-fig2", t_end=0.2)
    assert np.abs(loop["F_e"] - undelayed["F_e"]).max() > 1.0


def test_compliant_wrist_loop(tmp_path):
    loop = fmpy_simulate(export(tmp_path, "paper-fig5", "--t-end", "0.2"), 1e-5)
    ref = simulate("paper-fig5", t_end=0.2)
    err = relative_error(loop, ref, SIGNALS + ["x_t", "v_t", "F_t"])
    assert max(err.values()) <= TOL, err


def test_loop_carries_scenario_parameters(tmp_path):
    from fmpy import read_model_description
    md = read_model_description(str(export(tmp_path, "paper-fig3", "--set", "k_p=5000")))
    start = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}
    assert start["b_f"] == 9000.0 and start["k_p"] == 5000.0 and start["k_e"] == 1e6
    assert float(md.defaultExperiment.stopTime) == 0.4 and float(md.defaultExperiment.stepSize) == 1e-5


def test_bad_plant_is_reported_before_building(tmp_path, capsys):
    rc = main(["export-loop", "paper-fig2", "--out", str(tmp_path / "L.fmu"), "--map", "x=body.s"])
    assert rc == 2
    assert "no variable `body.s` (mapped from `x`)" in capsys.readouterr().err
    assert not (tmp_path / "L.fmu").exists()


@pytest.mark.parametrize("scenario,extra", [("paper-fig2", ()), ("paper-fig3", ()), ("paper-fig5", ()),
                                            ("paper-fig2", ("--delay", "1"))])
def test_native_and_pythonfmu_controllers_give_the_same_container_run(tmp_path, scenario, extra):
    """export-loop's default controller FMU (native C) and --python's (pythonfmu): the same run, bit for bit."""
    short = ("--t-end", "0.106", *extra)                      # through the first impact at 0.1 s
    native_fmu = export(tmp_path, scenario, *short)
    native = fmpy_simulate(native_fmu, 1e-5)
    python = fmpy_simulate(export(tmp_path, scenario, *short, "--python"), 1e-5)
    cols = [c for c in native.columns if c != "time"]
    assert set(SIGNALS) <= set(cols) and len(native) == 10601
    assert np.array_equal(native[cols].to_numpy(), python[cols].to_numpy())
    assert native["F_e"].max() > 1.0                          # in contact
    import zipfile
    with zipfile.ZipFile(native_fmu) as z:                    # no Python in the container (its FMUs unpacked in it)
        names = z.namelist()
    assert "resources/controller/resources/reference.bin" in names
    assert not [n for n in names if n.endswith(".py") or "pythonfmu" in n]
