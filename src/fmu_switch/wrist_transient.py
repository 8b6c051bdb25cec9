"""The wrist's early make-and-break (Sec. V-D, Fig. 5): where it appears and where it cannot.

The paper says that with the compliant wrist (15), ``b_t = 171`` N s/m, "during
the first 20 ms of intended contact, the tip makes and breaks contact due to
the fast dynamics of (15)". Our reproduction at the paper's profile (impact at
0.02 m/s) has no such loss. :func:`early_losses_map` runs the wrist over a
full factorial of what could bring it about, each factor at values a user
would try, nothing tuned:

* ``impact_velocity``: the desired approach velocity (0.01 .. 0.5 m/s,
  :func:`~fmu_switch.reproduction.with_approach_velocity`);
* ``ramp``: the time from the intended make to the first force knot of ``F_d``,
  as a factor of the profile's own (0.1: a steep rise of the desired force at
  impact, 10: a slow one, at most 90 % of the way to the next knot; the row's
  ``rise_time`` says what it was);
* ``switch_on``: the contact criterion of (3), ``x > 0`` or ``F_e > 0``;
* ``ke_hat_factor``: the wall estimate of (4)/(19) against the exact reduced wall
  ``k̄_e`` of (18) (0.5, 1, 2);
* ``rate``: the controller rate (10 kHz, 100 kHz);
* ``model``: the full wrist (15) (CompliantContact FMU) or the reduced model
  (17)-(18) (RigidContact with the reduced wall; its contact point is ``x``).

At the paper's wrist none of them gives an early loss (:data:`FACTORS`, 432
runs). :data:`WRIST_FACTORS` looks for where the behaviour appears: the
wrist and wall themselves (``b_t``, ``M_t``, ``k_t``, ``k_e``), with each row's
Theorem 1 verdict (``certified``).

Each run counts the contact -> free transitions of the contact point (the
tip ``x_t`` for the full model) in the first 20 ms after the intended make
(``early_losses``) and later in the intended contact (``late_losses``).
:func:`plot_early_losses` draws the map.
"""

from __future__ import annotations

import itertools
from dataclasses import replace
from typing import Iterable

import numpy as np
import pandas as pd

from .cosim import simulate
from .errors import ParameterError
from .metrics import contact_losses, plant_contact
from .modes import mode_gains
from .params import load_scenario, reduced_wall
from .reproduction import PAPER_VALUES, reduced_scenario, with_approach_velocity
from .stability import theorem1

__all__ = ["FACTORS", "WRIST_FACTORS", "early_losses_map", "wrist_variant"]

#: the factorial of :func:`early_losses_map`
FACTORS = {
    "impact_velocity": (0.01, 0.02, 0.05, 0.1, 0.2, 0.5),   # m/s
    "ramp": (0.1, 1.0, 10.0),                                 # x the profile's rise time of F_d
    "switch_on": ("x", "F_e"),
    "ke_hat_factor": (0.5, 1.0, 2.0),
    "rate": (10_000.0, 100_000.0),                            # Hz
    "model": ("full", "reduced"),
}
#: where the early make-and-break appears: the wrist and the wall (with the paper's profile otherwise)
WRIST_FACTORS = {
    "impact_velocity": (0.02, 0.05, 0.1, 0.2, 0.5),
    "b_t": (5.0, 20.0, 50.0, 171.0),         # N s/m
    "M_t": (0.05, 0.5),                       # kg
    "k_t": (5e4, 5e5),                        # N/m
    "k_e": (1e6, 1e7),                        # N/m
    "model": ("full", "reduced"),
}
#: the parameters of paper-fig5 a factorial may change (as overrides)
_PARAMETERS = ("b_t", "M_t", "k_t", "k_e", "b_e")
#: the run ends here: the first 20 ms after the make at 0.1 s, and the contact after it
T_END = 0.2


def wrist_variant(impact_velocity: float, ramp: float, ke_hat_factor: float, model: str,
                  overrides: dict | None = None):
    """paper-fig5 (or its reduced model) with one point of the factorial.

    Parameters
    ----------
    impact_velocity : float
        Desired impact velocity [m/s], > 0.
    ramp : float
        Factor on the time from the intended make to the first force knot, > 0.
    ke_hat_factor : float
        ``ke_hat = ke_hat_factor * k̄_e`` (18), > 0.
    model : {"full", "reduced"}
    overrides : dict, optional
        Parameters of paper-fig5 changed first (``{"b_t": 20, "M_t": 0.5}``); the
        reduced model is then made from the changed wrist.

    Returns
    -------
    Scenario
    """
    if model not in ("full", "reduced"):
        raise ParameterError("model", model, '"full" or "reduced"')
    for name, v in (("impact_velocity", impact_velocity), ("ramp", ramp), ("ke_hat_factor", ke_hat_factor)):
        if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
            raise ParameterError(name, v, "a finite number > 0")
    full = load_scenario("paper-fig5", overrides=overrides)
    k_bar, b_bar = reduced_wall(full.environment, full.wrist)        # (18)
    base = full if model == "full" else reduced_scenario(full)
    base = replace(base, controller=replace(base.controller, ke_hat=ke_hat_factor * k_bar, be_hat=b_bar))
    s = with_approach_velocity(base, impact_velocity)
    segs = [dict(seg) for seg in s.profile["segments"]]
    t_make = segs[0]["t"][-1]
    t_knot, t_next = segs[1]["t"][0], segs[1]["t"][1]
    # a slow rise stops short of the next knot (at 90 % of the way), where the profile goes on
    rise = min(ramp * (t_knot - t_make), 0.9 * (t_next - t_make))
    segs[1]["t"] = [t_make + rise, *segs[1]["t"][1:]]
    return replace(s, profile={**s.profile, "segments": segs})


def early_losses_map(factors: dict | None = None, *, progress: Iterable | None = None) -> pd.DataFrame:
    """Run the factorial and count the contact point's early and late losses.

    Parameters
    ----------
    factors : dict, optional
        Values per factor (default :data:`FACTORS`; :data:`WRIST_FACTORS` adds the
        wrist's and the wall's parameters ``b_t, M_t, k_t, k_e, b_e``); a factor left
        out takes the paper's value (0.02 m/s, ramp 1, ``x``, exact wall, 100 kHz,
        full model, the paper's wrist and wall).
    progress : callable, optional
        Called with the row count done, every 50 runs.

    Returns
    -------
    pandas.DataFrame
        One row per run: the factors, ``certified`` (Theorem 1), ``t_make``, ``rise_time`` (of ``F_d`` to its first
        knot, s), ``early_losses``,
        ``late_losses``, ``first_loss`` (s after the make, NaN without one),
        ``peak_force`` [N].
    """
    values = {"impact_velocity": (0.02,), "ramp": (1.0,), "switch_on": ("x",), "ke_hat_factor": (1.0,),
              "rate": (100_000.0,), "model": ("full",)}
    for k, v in (factors or FACTORS).items():
        if k not in values and k not in _PARAMETERS:
            raise ParameterError(k, v, "one of " + ", ".join([*values, *_PARAMETERS]))
        values[k] = tuple(v)
    rows = []
    transient = PAPER_VALUES["transient"]
    for combo in itertools.product(*values.values()):
        f = dict(zip(values, combo))
        over = {k: f[k] for k in _PARAMETERS if k in f}
        s = wrist_variant(f["impact_velocity"], f["ramp"], f["ke_hat_factor"], f["model"], over)
        df = simulate(s, rate=f["rate"], t_end=T_END, switch_on=f["switch_on"])
        t_make, t_break = df.attrs["contact_windows"][0]
        rise = s.profile["segments"][1]["t"][0] - t_make
        t = df["time"].to_numpy()
        losses = contact_losses(t, plant_contact(df), t_make, t_break)
        early = losses[losses <= t_make + transient]
        certified = theorem1(*mode_gains(s).as_tuple()).guas                 # as analyze's verdict
        rows.append({**f, "certified": certified, "t_make": t_make, "rise_time": rise,
                     "early_losses": int(early.size),
                     "late_losses": int(losses.size - early.size),
                     "first_loss": float(losses[0] - t_make) if losses.size else float("nan"),
                     "peak_force": float(df["F_e"].max())})
        if progress is not None and len(rows) % 50 == 0:
            progress(len(rows))
    out = pd.DataFrame(rows)
    out.attrs["units"] = {"impact_velocity": "m/s", "rate": "Hz", "t_make": "s", "first_loss": "s",
                          "peak_force": "N"}
    return out
