"""Co-simulation master: sampling semantics, convergence to the continuous
loop, swapping FMUs, measurement models, failures keep what was computed."""

import numpy as np
import pandas as pd
import pytest

from fmu_switch import FmuError, ParameterError, load_scenario
from fmu_switch.controller import SwitchedController
from fmu_switch.cosim import run, simulate, step_count
from fmu_switch.measurement import MeasurementModel
from fmu_switch.plant import PlantFMU, reference_fmu
from fmu_switch.results import load_result, save_result

from closed_loop import continuous_closed_loop

COLUMNS = ["time", "x", "v", "F_e", "F_c", "x_d", "dx_d", "ddx_d", "F_d", "mode"]


def test_sampling_rows_and_controller_semantics():
    df = simulate("paper-fig2", rate=20_000, t_end=0.2)
    assert list(df.columns) == COLUMNS
    assert len(df) == 4001
    # t_k = t0 + k h from an integer counter: exact, not accumulated
    assert np.array_equal(df["time"].to_numpy(), np.arange(4001) * (1 / 20_000))
    # F_c is the controller (3a)/(3b) applied to the measurements of the same row
    s = load_scenario("paper-fig2")
    c = SwitchedController.from_params(s.controller)
    expect = c.force_array(df.x, df.v, df.F_e, df.x_d, df.dx_d, df.ddx_d, df.F_d)
    assert np.array_equal(df["F_c"].to_numpy(), expect)
    assert ((df["mode"] == "contact") == (df["x"] > 0)).all()
    a = df.attrs
    assert a["status"] == "ok" and a["rate"] == 20_000 and a["guid"] and a["model_name"] == "RigidContact"
    assert a["units"]["F_e"] == "N" and a["parameters"]["b_f"] == 5.0


def test_zero_order_hold_between_samples(twin_fmu):
    """Stepping twice at h/2 with F_c held equals one step of h: the hold is real."""
    s = load_scenario("paper-fig3", overrides={"rate": 10_000, "t_end": 0.12})
    with PlantFMU(reference_fmu()) as plant:
        df = run(s, plant)
    # rerun the same held forces through a fresh instance at half steps
    import fmpy
    from fmpy import fmi2
    from fmpy.model_description import read_model_description
    path = reference_fmu()
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    d = fmpy.extract(str(path))
    fmu = fmi2.FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.setReal([vr["x0"], vr["v0"]], [s.initial.x0, s.initial.v0])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    h = 1e-4
    xs = []
    for k in range(len(df) - 1):
        xs.append(fmu.getReal([vr["x"]])[0])
        fmu.setReal([vr["F_c"]], [df["F_c"].iloc[k]])
        fmu.doStep(k * h, h / 2)
        fmu.doStep(k * h + h / 2, h / 2)
    fmu.terminate()
    fmu.freeInstance()
    x = df["x"].to_numpy()[:-1]
    assert np.abs(np.array(xs) - x).max() <= 1e-6 * np.abs(x).max()


@pytest.mark.parametrize("name", ["paper-fig3", "paper-fig5"])
def test_converges_to_continuous_closed_loop(name):
    """As the rate grows, the sampled loop approaches the continuous one (scipy, events)."""
    s = load_scenario(name, overrides={"t_end": 0.2})
    rates = [10_000, 20_000, 40_000, 80_000]
    t_ref = np.arange(0, 0.2 + 1e-12, 1e-4)
    ts, ys = continuous_closed_loop(s, t_ref)
    x_ref = ys[:, 0]
    errors = []
    for rate in rates:
        df = simulate(s, rate=rate)
        x = np.interp(ts, df["time"], df["x"])
        errors.append(np.abs(x - x_ref).max() / np.abs(x_ref).max())
    errors = np.array(errors)
    # first-order convergence of a zero-order hold: halving h halves the error
    assert np.all(np.diff(errors) < 0), errors
    order = np.log2(errors[:-1] / errors[1:])
    assert np.all(order > 0.8), (errors, order)
    assert errors[-1] < 5e-3, errors


def test_swap_in_fmu_from_another_tool(twin_fmu):
    """The pythonfmu twin (scipy inside) gives the reference FMU's result."""
    kw = dict(rate=10_000, t_end=0.3)
    ref = simulate("paper-fig3", **kw)
    twin = simulate("paper-fig3", fmu=twin_fmu, **kw)
    assert twin.attrs["model_name"] == "RigidContactPy"
    for col in ["x", "v", "F_e", "F_c"]:
        a, b = ref[col].to_numpy(), twin[col].to_numpy()
        assert np.abs(a - b).max() <= 1e-5 * np.abs(a).max(), col
    assert (ref["mode"] == twin["mode"]).all()


def test_mapping_reports_missing_variable_before_run(twin_fmu):
    with pytest.raises(FmuError, match=r"no variable `body\.s` \(mapped from `x`\)"):
        simulate("paper-fig2", fmu=twin_fmu, mapping={"x": "body.s"}, t_end=0.01)
    with pytest.raises(FmuError, match=r"variable `x0` .* causality parameter; expected output"):
        simulate("paper-fig2", fmu=twin_fmu, mapping={"x": "x0"}, t_end=0.01)


def test_mapping_drives_fmu_with_other_names(tmp_path, twin_fmu):
    """A renamed copy of the twin runs through --map and matches the original."""
    import zipfile
    src = zipfile.ZipFile(twin_fmu)
    renamed = tmp_path / "Renamed.fmu"
    with zipfile.ZipFile(renamed, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'name="x"', b'name="body.s"').replace(b'name="F_c"', b'name="force.f"')
            dst.writestr(item, data)
    kw = dict(rate=5_000, t_end=0.05)
    a = simulate("paper-fig2", fmu=twin_fmu, **kw)
    b = simulate("paper-fig2", fmu=renamed, mapping={"x": "body.s", "F_c": "force.f"}, **kw)
    assert np.array_equal(a["x"].to_numpy(), b["x"].to_numpy())


def test_fmu_stop_request_keeps_rows_and_reports(twin_fmu):
    s = load_scenario("paper-fig3", overrides={"rate": 2_000, "t_end": 0.2})
    with PlantFMU(twin_fmu) as plant:
        df = run(s, plant, start_values={"fail_at": 0.05})
    assert df.attrs["status"] == "terminated"
    assert "fmi2DoStep" in df.attrs["error"] and "t = 0.05 s" in df.attrs["error"]
    assert any("injected fault" in m for m in df.attrs["fault"]["log"])
    assert df["time"].iloc[-1] == pytest.approx(0.05) and len(df) == 101
    assert np.isfinite(df[["x", "v", "F_c"]].to_numpy()).all()


def test_rate_must_divide_run():
    with pytest.raises(ParameterError, match=r"t_end.*rate = 3000 Hz"):
        simulate("paper-fig2", rate=3_000, t_end=0.1001)
    assert step_count(0.0, 0.4, 100_000) == 40_000


def test_measurement_models():
    q, sigma = 1e-6, 0.05
    meas = MeasurementModel(encoder_resolution=q, force_noise=sigma, seed=7)
    df = simulate("paper-fig3", rate=20_000, t_end=0.2, measurement=meas)
    xm = df["x_meas"].to_numpy()
    assert np.allclose(xm / q, np.round(xm / q), atol=1e-6)
    assert np.abs(xm - df["x"]).max() <= q / 2 + 1e-15
    h = 1 / 20_000
    assert np.allclose(df["v_meas"].to_numpy()[1:], np.diff(xm) / h, rtol=0, atol=1e-12)
    noise = df["F_e_meas"] - df["F_e"]
    assert noise.std() == pytest.approx(sigma, rel=0.05)
    again = simulate("paper-fig3", rate=20_000, t_end=0.2, measurement=meas)
    assert np.array_equal(again["F_e_meas"], df["F_e_meas"])
    # the controller saw the measured values
    c = SwitchedController.from_params(load_scenario("paper-fig3").controller)
    expect = c.force_array(xm, df.v_meas, df.F_e_meas, df.x_d, df.dx_d, df.ddx_d, df.F_d)
    assert np.allclose(df["F_c"], expect, rtol=1e-12, atol=1e-12)


def test_one_sample_delay():
    df = simulate("paper-fig3", rate=20_000, t_end=0.15, measurement=MeasurementModel(delay=1))
    c = SwitchedController.from_params(load_scenario("paper-fig3").controller)
    x, v, F = (df[k].to_numpy() for k in ("x", "v", "F_e"))
    xd, dxd, ddxd, Fd = (df[k].to_numpy()[1:] for k in ("x_d", "dx_d", "ddx_d", "F_d"))
    expect = c.force_array(x[:-1], v[:-1], F[:-1], xd, dxd, ddxd, Fd)
    assert np.array_equal(df["F_c"].to_numpy()[1:], expect)


def test_result_csv_round_trip(tmp_path):
    from fmpy.util import read_csv
    df = simulate("paper-fig5", rate=10_000, t_end=0.15)
    assert {"x_t", "v_t", "F_t"} <= set(df.columns)
    path = save_result(df, tmp_path / "run.csv")
    arr = read_csv(path)
    assert np.array_equal(arr["time"], df["time"].to_numpy())
    assert np.array_equal(arr["F_e"], df["F_e"].to_numpy())
    assert set(np.unique(arr["mode"])) <= {0.0, 1.0}
    back = load_result(path)
    pd.testing.assert_frame_equal(back, df, check_exact=True)
    assert back.attrs["guid"] == df.attrs["guid"] and back.attrs["units"]["x_t"] == "m"


@pytest.mark.parametrize("name, model", [("paper-fig2", "RigidContact"), ("paper-fig5", "CompliantContact")])
def test_fmi3_fmu_gives_the_fmi2_result(name, model):
    """The FMI 3.0 build of the same model sources drives identically."""
    a = simulate(name, rate=20_000, t_end=0.3)
    b = simulate(name, rate=20_000, t_end=0.3, fmu=reference_fmu(model, fmi_version=3))
    assert b.attrs["fmi_version"] == 3 and b.attrs["status"] == "ok"
    for col in ["x", "v", "F_e", "F_c"]:
        assert np.array_equal(a[col].to_numpy(), b[col].to_numpy()), col


@pytest.mark.parametrize("name, model, version", [("paper-fig2", "RigidContact", 2),
                                                  ("paper-fig5", "CompliantContact", 2),
                                                  ("paper-fig5", "CompliantContact", 3)])
def test_compiled_exchange_equals_python_exchange(name, model, version):
    """The compiled exchange (fastpath) and the Python fallback give the same run, bit for bit."""
    from fmu_switch.fastpath import fallback_reason, load_advance
    assert load_advance() is not None, fallback_reason
    s = load_scenario(name, overrides={"rate": 20_000, "t_end": 0.3})
    with PlantFMU(reference_fmu(model, fmi_version=version)) as plant:
        fast = run(s, plant)
        slow = run(s, plant, native=False)
    pd.testing.assert_frame_equal(fast, slow, check_exact=True)


def test_rate_below_contact_frequency_warns():
    """paper-fig2 contact mode: sqrt(K2)/2π = sqrt(2e6)/2π = 225.1 Hz; 20 Hz cannot resolve it."""
    import math
    import warnings
    from fmu_switch import FmuSwitchWarning
    f_n = math.sqrt((1 + 1.0) * 1e6 / 1.0) / (2 * math.pi)               # (8b) with k_f = 1, M = 1
    with pytest.warns(FmuSwitchWarning, match=rf"Nyquist frequency 10 Hz .* {f_n:.4g} Hz"):
        simulate("paper-fig2", rate=20)
    with warnings.catch_warnings():
        warnings.simplefilter("error", FmuSwitchWarning)
        simulate("paper-fig2", rate=1_000, t_end=0.05)                  # Nyquist 500 Hz > 225 Hz: quiet
