"""Metrics against signals whose answers are known in closed form."""

import numpy as np
import pandas as pd
import pytest

from fmu_switch.metrics import contact_losses, force_lag, run_metrics


def test_contact_losses_counts_transitions_in_range():
    t = np.arange(10) * 0.1
    c = np.array([0, 1, 1, 0, 1, 0, 0, 1, 1, 0], dtype=bool)
    assert np.allclose(contact_losses(t, c, 0.0, 1.0), [0.3, 0.5, 0.9])
    assert np.allclose(contact_losses(t, c, 0.4, 0.9), [0.5])


@pytest.mark.parametrize("lag", [0.0, 1e-3, 4.37e-3])
def test_force_lag_recovers_a_known_delay(lag):
    h = 1e-5
    t = np.arange(0, 0.3, h)
    F_d = 4 + 3 * np.sin(2 * np.pi * 5 * t)
    F_e = 4 + 3 * np.sin(2 * np.pi * 5 * (t - lag))
    assert force_lag(t, F_e, F_d, 0.1, 0.25) == pytest.approx(lag, abs=h)


def test_run_metrics_on_synthetic_run():
    h = 1e-4
    t = np.arange(0, 0.4 + h / 2, h)
    x_d = np.where((t >= 0.1) & (t < 0.25), 1e-6, -1e-3)
    x = x_d.copy()
    x[(t >= 0.11) & (t < 0.115)] = -1e-6          # one bounce, 10 ms after the make
    F_d = np.where((t >= 0.1) & (t < 0.25), 5.0, 0.0)
    F_e = np.where(x > 0, 5.0 + 0.1, 0.0)
    x[(t < 0.1)] -= 2e-5                          # 20 µm free-motion error
    df = pd.DataFrame({"time": t, "x": x, "x_d": x_d, "F_e": F_e, "F_d": F_d})
    df.attrs["contact_windows"] = [[0.1, 0.25]]
    m = run_metrics(df)
    assert m.contact_losses == 1
    assert m.first_contact == pytest.approx(0.1, abs=h)
    assert m.bounce_duration == pytest.approx(0.01, abs=h)
    assert m.peak_force == pytest.approx(5.1)
    assert m.force_rms_settled == pytest.approx(0.1, rel=1e-9)
    free = (t < 0.1) | (t >= 0.25)
    assert m.position_rms_free == pytest.approx(np.sqrt(np.mean(np.where(t < 0.1, 2e-5, 0.0)[free] ** 2)))
    assert m.contact_fraction == pytest.approx(1 - 0.005 / 0.15, abs=2 * h / 0.15)


def test_run_metrics_of_a_run_without_samples():
    """A run stopped before its second sample (e.g. GetReal failed at t_0) has no metrics, not a crash."""
    df = pd.DataFrame({"time": [], "x": [], "x_d": [], "F_e": [], "F_d": []})
    df.attrs["contact_windows"] = [[0.1, 0.25]]
    m = run_metrics(df)
    assert m.contact_losses == 0 and np.isnan(m.peak_force) and np.isnan(m.force_rms)


@pytest.mark.parametrize("nx, ny", [(4000, 3000), (1001, 1000), (10, 3), (7, 7)])
def test_valid_correlation_is_scipys(nx, ny):
    """force_lag's FFT correlation against scipy.signal.correlate computed directly."""
    from scipy.signal import correlate
    from fmu_switch.metrics import _valid_correlation
    rng = np.random.default_rng(nx)
    x, y = rng.standard_normal(nx), rng.standard_normal(ny)
    ref = correlate(x, y, mode="valid", method="direct")
    got = _valid_correlation(x, y)
    assert got.shape == ref.shape
    assert np.abs(got - ref).max() <= 1e-13 * np.abs(ref).max()
