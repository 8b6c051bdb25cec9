"""Runs of any length: every m-th sample recorded (output_interval), rows streamed to a file,
metrics from every sample, and a full record refused before it is allocated when it cannot fit.

Every thinned run is checked against the same run recorded in full, bit for bit: its rows
are the full record's rows k = 0, m, 2m, ... and the last; its metrics and bounce label
(computed online, window by window) are those of the full record.
"""

import json
import math
import os
import resource
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import fmu_switch.cosim as cosim
from fmu_switch import recording
from fmu_switch.cosim import simulate
from fmu_switch.errors import ParameterError
from fmu_switch.metrics import OnlineMetrics, bounce_label, run_metrics
from fmu_switch.results import load_result, save_result

FMU_SWITCH = Path(sys.executable).with_name("fmu-switch")


def _kept_rows(full, every):
    idx = list(range(0, len(full), every))
    if idx[-1] != len(full) - 1:
        idx.append(len(full) - 1)
    return full.iloc[idx].reset_index(drop=True)


def _same(a, b) -> bool:
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


def _assert_thinned_is_full(full, thin, every):
    expect = _kept_rows(full, every)
    assert list(thin.columns) == list(full.columns)
    assert len(thin) == len(expect)
    for c in full.columns:
        if c == "mode":
            assert (thin[c].astype(str).to_numpy() == expect[c].astype(str).to_numpy()).all()
        else:
            np.testing.assert_array_equal(thin[c].to_numpy(), expect[c].to_numpy(), strict=True)
    m_full, m_thin = run_metrics(full).to_dict(), run_metrics(thin).to_dict()
    assert all(_same(m_full[k], m_thin[k]) for k in m_full), (m_full, m_thin)
    assert bounce_label(thin) == bounce_label(full)
    for key in ("status", "error", "stopped_at", "fault"):
        assert thin.attrs[key] == full.attrs[key], key
    assert thin.attrs["output_interval"] == every / full.attrs["rate"]


# windows of 977 samples: many windows, none aligned with the recorded rows
@pytest.mark.parametrize("scenario, rate, every, native, window", [
    ("paper-fig2", 10_000, 10, True, 977),        # law in C between checked rows (a batch of one)
    ("paper-fig5", 20_000, 7, True, 977),         # the compliant wrist: its outputs span windows
    ("paper-fig3", 10_000, 10, False, 1000),      # the loop in Python, windows aligned with rows
])
def test_thinned_run_is_the_full_record_every_mth_row(monkeypatch, scenario, rate, every, native, window):
    monkeypatch.setattr(cosim, "WINDOW", window)
    full = simulate(scenario, rate=rate, native=native)
    thin = simulate(scenario, rate=rate, native=native, output_interval=every / rate)
    _assert_thinned_is_full(full, thin, every)
    assert full.attrs.get("metrics") is None          # a full record computes its metrics from its rows


def test_thinned_run_of_a_users_law_and_of_model_exchange(monkeypatch):
    monkeypatch.setattr(cosim, "WINDOW", 500)

    def law(x, v, F_e, x_d, dx_d, ddx_d, F_d):        # no C translation: called from Python
        return float(np.float64(3000.0 * (x_d - x) - 60.0 * v + (F_d if x > 0 else 0.0)))
    full = simulate("paper-fig2", rate=10_000, controller=law)
    _assert_thinned_is_full(full, simulate("paper-fig2", rate=10_000, controller=law, output_interval=2e-3), 20)
    full = simulate("paper-fig2", rate=5_000, interface="me")
    _assert_thinned_is_full(full, simulate("paper-fig2", rate=5_000, interface="me", output_interval=1e-3), 5)


def test_a_run_that_stops_keeps_its_last_row_and_fault(monkeypatch):
    """A law that returns nan at t = 0.123 s ends the run there: the thinned run ends on the same row."""
    monkeypatch.setattr(cosim, "WINDOW", 400)

    def law(x, v, F_e, x_d, dx_d, ddx_d, F_d):
        return math.nan if x_d > -0.004 else 1000.0 * (x_d - x) - 40.0 * v
    full = simulate("paper-fig2", rate=10_000, controller=law)
    assert full.attrs["status"] == "diverged"
    thin = simulate("paper-fig2", rate=10_000, controller=law, output_interval=3e-3)
    _assert_thinned_is_full(full, thin, 30)
    assert thin["time"].iloc[-1] == full["time"].iloc[-1] == full.attrs["stopped_at"]


@pytest.mark.parametrize("scenario, rate", [("paper-fig2", 10_000), ("paper-fig3", 10_000),
                                            ("paper-fig5", 20_000)])
def test_online_metrics_in_any_parts_equal_the_full_records(scenario, rate):
    full = simulate(scenario, rate=rate)
    windows = full.attrs["contact_windows"]
    rng = np.random.default_rng(7)
    for trial in range(4):
        cuts = np.sort(rng.choice(np.arange(2, len(full) - 1), size=12, replace=False))
        if trial == 0:
            cuts = np.concatenate([[1], cuts])            # a first part of one row
        online = OnlineMetrics(windows)
        for lo, hi in zip(np.concatenate([[0], cuts]), np.concatenate([cuts, [len(full)]])):
            online.add(full.iloc[lo:hi])
        want, got = run_metrics(full).to_dict(), online.metrics().to_dict()
        assert all(_same(want[k], got[k]) for k in want), (want, got)
        assert online.label() == bounce_label(full)


def test_streamed_rows_are_the_saved_file(tmp_path, monkeypatch):
    monkeypatch.setattr(cosim, "WINDOW", 1000)
    thin = simulate("paper-fig5", rate=20_000, output_interval=5e-4)
    saved = save_result(thin, tmp_path / "saved.csv")
    streamed = simulate("paper-fig5", rate=20_000, output_interval=5e-4, stream=tmp_path / "streamed.csv")
    assert len(streamed) == 0 and streamed.attrs["stream"] == str(tmp_path / "streamed.csv")
    assert (tmp_path / "streamed.csv").read_bytes() == saved.read_bytes()
    side = json.loads((tmp_path / "streamed.json").read_text())
    assert side["metrics"] == json.loads(saved.with_suffix(".json").read_text())["metrics"]
    # a run that never touches the wall: NaN metrics, through the sidecar and back
    never = simulate("paper-fig2", rate=10_000, t_end=0.05, output_interval=1e-3, stream=tmp_path / "never.csv")
    assert math.isnan(run_metrics(never).first_contact)
    assert math.isnan(run_metrics(load_result(tmp_path / "never.csv")).first_contact)
    back = load_result(tmp_path / "streamed.csv")
    m_back, m_thin = run_metrics(back).to_dict(), run_metrics(thin).to_dict()   # the sidecar's, of every sample
    assert all(_same(m_back[k], m_thin[k]) for k in m_thin)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["never.csv", "never.json", "saved.csv", "saved.json",
                                                          "streamed.csv", "streamed.json"]
    # every sample streamed, window by window: the full record's file
    monkeypatch.setattr(cosim, "WINDOW", 333)
    full = save_result(simulate("paper-fig2", rate=10_000), tmp_path / "full.csv")
    simulate("paper-fig2", rate=10_000, stream=tmp_path / "all.csv")
    assert (tmp_path / "all.csv").read_bytes() == full.read_bytes()


def test_an_interrupted_stream_leaves_no_file(tmp_path, monkeypatch):
    monkeypatch.setattr(cosim, "WINDOW", 500)
    calls = []

    def add(self, part, k0, final, _add=recording.Recorder.add):
        calls.append(k0)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return _add(self, part, k0, final)
    monkeypatch.setattr(recording.Recorder, "add", add)
    with pytest.raises(KeyboardInterrupt):
        simulate("paper-fig2", rate=10_000, stream=tmp_path / "r.csv")
    assert calls == [0, 500, 1000] and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("value", [0, -1e-3, 1.5e-4, math.nan, "often"])
def test_output_interval_not_a_multiple_of_the_period_is_refused(value):
    with pytest.raises(ParameterError) as e:
        simulate("paper-fig2", rate=10_000, output_interval=value)
    assert e.value.name == "output_interval" and "multiple of the controller period 1/rate = 0.0001 s" in str(e.value)


def test_a_measurement_model_with_output_interval_is_refused_by_name():
    from fmu_switch.measurement import MeasurementModel
    with pytest.raises(ParameterError, match="ideal measurement with output_interval"):
        simulate("paper-fig2", measurement=MeasurementModel(delay=1), output_interval=1e-3)


def test_a_full_record_that_does_not_fit_is_refused_before_it_is_allocated(monkeypatch):
    monkeypatch.setattr(recording, "available_memory", lambda: (50_000_000, "available memory"))
    need = recording.full_record_bytes(40_000, 3)        # paper-fig2 at 100 kHz: 0.4 s
    assert 7.0e6 < need < 8.0e6                         # 187 B a sample measured (recording._BYTES_PER_VALUE)
    simulate("paper-fig2", rate=100_000)                 # fits in 50 MB
    with pytest.raises(ParameterError) as e:
        simulate("paper-fig2", rate=100_000, t_end=4.0)  # 4e5 samples: 76 MB
    msg = str(e.value)
    assert e.value.name == "t_end" and "needs about 0.0764 GB, available memory leaves 0.05 GB" in msg
    assert "record one row every 5e-05 s or more (--output-interval" in msg and "--stream" in msg
    thin = simulate("paper-fig2", rate=100_000, t_end=4.0, output_interval=5e-5)   # the option it named fits
    assert len(thin) == 80_001


def test_available_memory_sees_the_address_space_limit():
    code = ("import resource; resource.setrlimit(resource.RLIMIT_AS, (3 * 2**30, resource.RLIM_INFINITY)); "
            "from fmu_switch.recording import available_memory; print(*available_memory(), sep='|')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    free, bound = out.strip().split("|")
    assert bound == "the address-space limit (ulimit -v)" and 0 < int(free) < 3 * 2**30


def test_cli_refuses_a_run_too_long_for_its_memory_limit_with_the_options(tmp_path):
    """The issue's case: 9e7 samples under a 6 GB address-space limit: exit 2, one line, nothing written."""
    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (6 * 10**9, resource.RLIM_INFINITY))
    proc = subprocess.run([str(FMU_SWITCH), "simulate", "paper-fig2", "--rate", "1000000", "--t-end", "90",
                           "--out", "r.csv"], cwd=tmp_path, capture_output=True, text=True, preexec_fn=limit,
                          timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "keeping all 9e+07 samples at 1e+06 Hz needs about 17" in proc.stderr
    assert "--output-interval" in proc.stderr and "--stream" in proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_cli_output_interval_and_stream(tmp_path):
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    run = [str(FMU_SWITCH), "simulate", "paper-fig2", "--rate", "20000", "--output-interval", "1e-3"]
    a = subprocess.run([*run, "--out", "a.csv"], cwd=tmp_path, capture_output=True, text=True, env=env)
    b = subprocess.run([*run, "--stream", "--out", "b.csv"], cwd=tmp_path, capture_output=True, text=True, env=env)
    assert a.returncode == b.returncode == 0, a.stderr + b.stderr
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    full = simulate("paper-fig2", rate=20_000)
    m = run_metrics(full)
    assert f"peak F_e {m.peak_force:.4g} N, {m.contact_losses} contact losses" in a.stdout
    assert "bouncing" in a.stdout and "streamed one row every 0.001 s" in b.stdout
    back = load_result(tmp_path / "a.csv")
    m_back = run_metrics(back).to_dict()
    assert len(back) == 401 and all(_same(m_back[k], v) for k, v in m.to_dict().items())


def test_an_arm_run_that_does_not_fit_is_refused_and_output_interval_is_refused_by_name(monkeypatch):
    from fmu_switch import simulate as simulate_any
    monkeypatch.setattr(recording, "available_memory", lambda: (50_000_000, "available memory"))
    with pytest.raises(ParameterError) as e:
        simulate_any("planar-press", rate=100_000, t_end=10.0)     # 1e6 samples of 20 columns: 0.4 GB
    assert e.value.name == "t_end" and "keeping all 1e+06 samples at 100000 Hz needs about" in str(e.value)
    with pytest.raises(ParameterError) as e:
        simulate_any("planar-press", output_interval=1e-3)
    assert e.value.name == "output_interval" and "arm scenario" in str(e.value)


def test_cli_refuses_plot_with_stream_before_running(tmp_path):
    proc = subprocess.run([str(FMU_SWITCH), "simulate", "paper-fig2", "--stream", "--out", "r.csv", "--plot", "r.png"],
                          cwd=tmp_path, capture_output=True, text=True)
    assert proc.returncode == 2 and "no --plot with --stream" in proc.stderr and "Traceback" not in proc.stderr
    assert list(tmp_path.iterdir()) == []
