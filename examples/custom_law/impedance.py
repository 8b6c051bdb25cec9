"""Your own controller against the paper's: an impedance law on paper-fig5.

The paper switches between motion control (3a) in free motion and force
control (3b) in contact. Classical impedance control uses one law everywhere:
the motion law (3a) also in contact, tracking the x_d that (4) derives from
F_d, so the force is controlled only through the position. fmu_switch takes
any ``law(x, v, F_e, x_d, dx_d, ddx_d, F_d) -> F_c`` (SI units); written with
numpy operations only (no ``if``), the same function also serves arrays.

Run: ``.venv/bin/python examples/custom_law/impedance.py``
"""

from __future__ import annotations

import pandas as pd

import fmu_switch as fs


def impedance_law(M_a: float = 0.8, K: float = 4000.0, B: float = 80.0):
    """The law ``F_c = M_a ddx_d + B (dx_d - v) + K (x_d - x)`` everywhere.

    Parameters
    ----------
    M_a : float
        Mass estimate [kg].
    K, B : float
        Stiffness [N/m] and damping [N s/m] of the impedance.

    Returns
    -------
    callable
        ``law(x, v, F_e, x_d, dx_d, ddx_d, F_d) -> F_c``, for floats or arrays.
    """
    def law(x, v, F_e, x_d, dx_d, ddx_d, F_d):
        return M_a * ddx_d + B * (dx_d - v) + K * (x_d - x)
    return law


def compare(scenario: str = "paper-fig5", rate: float = 20_000.0) -> pd.DataFrame:
    """The paper's law and the impedance law on one scenario: the metrics side by side.

    Parameters
    ----------
    scenario : str
        Scenario name.
    rate : float
        Controller rate [Hz].

    Returns
    -------
    pandas.DataFrame
        One row per law: contact losses, peak force, force RMS after 20 ms, force lag.
    """
    rows = {}
    for name, law in (("paper (3a)/(3b)", None), ("impedance", impedance_law())):
        df = fs.simulate(scenario, rate=rate, controller=law)
        m = fs.run_metrics(df)
        rows[name] = {"status": str(df.attrs["status"]), "contact_losses": m.contact_losses,
                      "peak_force_N": m.peak_force, "force_rms_settled_N": m.force_rms_settled,
                      "force_lag_ms": 1e3 * m.force_lag}
    return pd.DataFrame(rows).T


if __name__ == "__main__":
    print(compare().to_string(float_format=lambda v: f"{v:.4g}"))
