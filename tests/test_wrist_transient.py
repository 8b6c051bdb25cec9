"""The wrist's early make-and-break map (Sec. V-D): what it counts, and where the paper's
behaviour does and does not appear."""

from __future__ import annotations

import numpy as np
import pytest

from fmu_switch import ParameterError
from fmu_switch.params import load_scenario, reduced_wall
from fmu_switch.reproduction import with_approach_velocity
from fmu_switch.wrist_transient import early_losses_map, wrist_variant


def test_the_paper_point_of_the_factorial_is_paper_fig5():
    s = wrist_variant(0.02, 1.0, 1.0, "full")
    ref = load_scenario("paper-fig5")
    k_bar, b_bar = reduced_wall(ref.environment, ref.wrist)
    assert s.controller.ke_hat == k_bar and s.controller.be_hat == b_bar
    assert s.profile == with_approach_velocity(ref, 0.02).profile
    assert s.wrist == ref.wrist and s.environment == ref.environment
    r = wrist_variant(0.02, 1.0, 1.0, "reduced")
    assert r.wrist is None and r.environment.k_e == pytest.approx(k_bar)


def test_a_slow_ramp_stops_short_of_the_next_knot():
    s = wrist_variant(0.01, 10.0, 1.0, "full")
    t = s.profile["segments"][1]["t"]
    assert t[0] == pytest.approx(0.1 + 0.9 * (t[1] - 0.1))


def test_no_early_loss_at_the_paper_wrist_up_to_half_a_metre_per_second():
    df = early_losses_map({"impact_velocity": (0.02, 0.5), "switch_on": ("x", "F_e")})
    assert len(df) == 4 and (df["early_losses"] == 0).all() and (df["late_losses"] == 0).all()
    assert df["certified"].all()


def test_a_heavier_tip_makes_and_breaks_contact_and_the_count_is_converged_in_the_rate():
    """M_t = 0.5 kg (b_t = 171, certified: M_t does not enter Theorem 1) at 0.1 m/s:
    the tip leaves the wall 3 times in the first 20 ms, at 100 kHz and at 400 kHz alike."""
    df = early_losses_map({"impact_velocity": (0.1,), "M_t": (0.5,), "rate": (100_000.0, 400_000.0)})
    assert list(df["early_losses"]) == [3, 3] and df["certified"].all()
    assert np.allclose(df["first_loss"], df["first_loss"].iloc[0], atol=2e-5)
    assert (df["late_losses"] == 0).all()


def test_bad_factor_is_refused_by_name():
    with pytest.raises(ParameterError, match="k_q"):
        early_losses_map({"k_q": (1.0,)})
    with pytest.raises(ParameterError, match="impact_velocity"):
        wrist_variant(-0.1, 1.0, 1.0, "full")
    with pytest.raises(ParameterError, match="model"):
        wrist_variant(0.1, 1.0, 1.0, "rigid")
