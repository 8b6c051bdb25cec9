"""Reproduce the paper: Figs. 2, 3 and 5, its stated numbers, and past it (``fmu_switch.reproduce``).

:func:`reproduce` runs the three scenarios on the reference FMUs (rigid for
``paper-fig2``/``paper-fig3``, compliant for ``paper-fig5``) and the reduced
model (17)-(18) of the wrist on the rigid FMU beside the full one, and
writes into one folder:

* ``<run>.csv`` (+ ``.json``): the full co-simulation result of each run;
* ``summary.csv``: one row per run, the :mod:`~fmu_switch.metrics` and Λ
  computed next to Λ as the paper states it;
* ``claims.csv``: each claim of Sections IV and V-D, the measured value, and
  whether it holds;
* ``approach.csv``: paper-fig2 and -fig5 at desired impact velocities
  0.01 to 0.04 m/s (the paper does not state its own);
* ``rates.csv`` / ``rates.png``: the metrics at several controller rates,
  ideal and with the measurement models on; ``lowest_rates.csv``: the lowest
  rate at which the b_f = 9000 and wrist designs still work;
* ``fig2.png``, ``fig3.png``, ``fig5.png`` laid out as the paper's figures and
  ``comparison.png`` with the three together.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from .cosim import run
from .errors import FmuSwitchError
from .measurement import MeasurementModel
from .metrics import TRANSIENT, bounce_label, contact_losses, plant_contact, run_metrics
from .modes import mode_gains
from .params import Environment, load_scenario, reduced_wall, wall_estimates
from .interface import REFERENCE_FMUS, reference_fmu
from .plant import PlantFMU
from .plots import plot_rates, plot_run, plot_runs
from .results import save_result, write_csv
from .stability import analyze, design, theorem1

__all__ = ["reproduce", "PAPER_VALUES", "REALISTIC_MEASUREMENT", "RATES", "Reproduction",
           "reduced_scenario", "with_approach_velocity", "APPROACH_VELOCITIES"]

#: what the paper states (Sections IV and V-D)
PAPER_VALUES = {"Lambda_fig2": 10.16, "Lambda_fig3": 0.98, "b_t_threshold": 170.0,
                "b_t_used": 171.0, "F_d_max": 7.0, "contact_duration": 0.15, "transient": 0.02}
#: measurement models of the "beyond the paper" study: a 1 µm encoder with
#: velocity from backward differences, 0.05 N force-sensor noise, one sample of delay
REALISTIC_MEASUREMENT = MeasurementModel(encoder_resolution=1e-6, force_noise=0.05, delay=1, seed=1)
#: controller rates of the convergence study [Hz]
RATES = (1_000, 2_000, 5_000, 10_000, 20_000, 50_000, 100_000)
#: the rate of the reproduction itself [Hz]
RATE = 100_000.0
#: desired impact velocities of the sensitivity study [m/s] (the scenarios use 0.02)
APPROACH_VELOCITIES = (0.01, 0.02, 0.03, 0.04)


def with_approach_velocity(scenario, velocity: float):
    """The paper profile with another desired impact velocity.

    The constant-velocity approach (from t = 0.04 s to the impact at 0.1 s)
    runs at ``velocity``, and the first force knot moves to where a monotone
    rise from the impact value ``be_hat velocity`` of (4) reaches it,
    ``2 (F_1 - be_hat v) / (ke_hat v)`` after the impact; nothing else changes.

    Parameters
    ----------
    scenario : Scenario
        ``paper-fig2``, ``-fig3`` or ``-fig5`` (their profile layout).
    velocity : float
        Desired impact velocity [m/s], > 0.
    """
    ke, be = wall_estimates(scenario)
    segs = [dict(seg) for seg in scenario.profile["segments"]]
    t_make = segs[0]["t"][-1]
    segs[0].update(x=[segs[0]["x"][0], -velocity * (t_make - segs[0]["t"][1]), 0.0],
                   v=[0.0, velocity, velocity])
    F1 = max(segs[1]["F"][0], be * velocity * 1.1)
    segs[1].update(t=[t_make + 2 * (F1 - be * velocity) / (ke * velocity), *segs[1]["t"][1:]],
                   F=[F1, *segs[1]["F"][1:]])
    return replace(scenario, profile={**scenario.profile, "segments": segs})


def reduced_scenario(name="paper-fig5"):
    """The wrist scenario with the wrist replaced by the reduced wall (17)-(18).

    Parameters
    ----------
    name : str or Scenario
        A scenario with a wrist (a name, a TOML path or a Scenario).
    """
    s = load_scenario(name)
    k_bar, b_bar = reduced_wall(s.environment, s.wrist)                   # (18)
    c = s.controller
    ctrl = replace(c, ke_hat=c.ke_hat if c.ke_hat is not None else k_bar,
                   be_hat=c.be_hat if c.be_hat is not None else b_bar)
    return replace(s, name=f"{name}-reduced", wrist=None, environment=Environment(k_bar, b_bar),
                   controller=ctrl)


@dataclass
class Reproduction:
    """What :func:`reproduce` produced (also written to ``out``).

    Attributes
    ----------
    out : Path
        The folder written.
    runs : dict
        Run name -> result DataFrame of each main run.
    summary, claims, rates, lowest_rates : pandas.DataFrame
        The contents of ``summary.csv``, ``claims.csv``, ``rates.csv`` and
        ``lowest_rates.csv``.
    seconds : float
        Wall-clock time of the reproduction [s].
    """

    out: Path
    runs: dict
    summary: pd.DataFrame
    claims: pd.DataFrame
    rates: pd.DataFrame
    lowest_rates: pd.DataFrame
    seconds: float


def _works_fig3(m, ref) -> bool:
    """b_f = 9000 still does what Section IV says: no contact loss, force tracked."""
    return m.contact_losses == 0 and m.force_rms_settled <= 1.5 * ref.force_rms_settled + 0.05


def _works_fig5(m, ref, window) -> bool:
    """The wrist still does what Section V-D says: settled within 20 ms, force tracked."""
    settled = m.contact_losses == 0 or (m.first_contact + m.bounce_duration <= window[0] + TRANSIENT)
    return settled and m.force_rms_settled <= 1.5 * ref.force_rms_settled + 0.05


def reproduce(out="reproduction", *, rate: float = RATE, rates=RATES,
              progress: Callable[[str], None] | None = print) -> Reproduction:
    """Redo the paper's study and write CSVs and figures into ``out``.

    Parameters
    ----------
    out : str or Path
        Output folder (created).
    rate : float
        Controller rate of the main runs [Hz].
    rates : sequence of float
        Rates of the convergence and lowest-rate study [Hz].
    progress : callable, optional
        Receives one line per run and one per phase; ``None`` for silence.

    Returns
    -------
    Reproduction
    """

    t_start = time.perf_counter()
    say = progress or (lambda _: None)

    def phase(text):
        say(f"-- {time.perf_counter() - t_start:5.1f} s: {text}")
    scenarios = {n: load_scenario(n, overrides={"rate": rate}) for n in ("paper-fig2", "paper-fig3", "paper-fig5")}
    scenarios["paper-fig5-reduced"] = reduced_scenario().with_overrides(rate=rate)
    for r in rates:
        load_scenario("paper-fig2", overrides={"rate": r})     # every rate checked before anything runs
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    # the main runs' files are written by a second process while the studies run (its start,
    # imports included, overlaps the main runs); on one core, here after them
    writer = _FileWriter() if _cores() >= 2 else None
    plants = {kind: PlantFMU(reference_fmu(name)) for kind, name in REFERENCE_FMUS.items()}
    n_runs = len(scenarios) + 2 * len(rates) * 3 + 2 * len(APPROACH_VELOCITIES)
    counter = iter(range(1, n_runs + 1))

    def simulate_one(sc, meas=None):
        t0 = time.perf_counter()
        df = run(sc, plants["compliant" if sc.compliant else "rigid"], measurement=meas)
        say(f"[{next(counter):3d}/{n_runs}] {sc.name:20s} {sc.rate:>9.0f} Hz "
            f"{'measured' if meas else 'ideal':8s} {df.attrs['status']:9s} {time.perf_counter() - t0:5.2f} s")
        return df

    try:
        phase(f"main runs at {rate:g} Hz")
        runs = {name: simulate_one(sc) for name, sc in scenarios.items()}
        titles = {name: f"{name}: {_title(scenarios[name])}" for name in ("paper-fig2", "paper-fig3", "paper-fig5")}
        if writer is not None:
            phase(f"{len(runs)} run CSVs and 5 figures of them: written by a second process from here")
            writer.submit(_main_run_files, out, runs, titles)

        # -- summary: metrics and Theorem 1 ---------------------------------
        phase("Theorem 1 and metrics of the main runs (summary.csv)")
        analyses = {n: analyze(n) for n in ("paper-fig2", "paper-fig3", "paper-fig5")}
        analyses["paper-fig5-reduced"] = analyses["paper-fig5"]
        paper_lambda = {"paper-fig2": PAPER_VALUES["Lambda_fig2"], "paper-fig3": PAPER_VALUES["Lambda_fig3"]}
        rows = []
        for name, df in runs.items():
            a = analyses[name]
            rows.append({"run": name, "plant": df.attrs["model_name"], "rate_Hz": df.attrs["rate"],
                         "Lambda": a.Lambda, "Lambda_paper": paper_lambda.get(name, np.nan),
                         "certified": a.guas, "condition": a.condition,
                         **run_metrics(df).to_dict(), **bounce_label(df)})
        summary = pd.DataFrame(rows)
        write_csv(summary, out / "summary.csv")
        metrics = {r["run"]: r for r in rows}

        # -- rates: ideal and realistic measurement ---------------------------
        phase(f"rate study: {len(rates)} rates x 3 scenarios, ideal and measured")
        rate_rows, rate_metrics = [], {}
        for name in ("paper-fig2", "paper-fig3", "paper-fig5"):
            for meas in (None, REALISTIC_MEASUREMENT):
                for r in rates:
                    df = simulate_one(replace(scenarios[name], rate=float(r)), meas)
                    m = run_metrics(df)
                    rate_metrics[(name, meas is not None, r)] = m
                    rate_rows.append({"run": name, "measurement": "realistic" if meas else "ideal",
                                      "rate_Hz": r, "status": df.attrs["status"], **m.to_dict()})
        rates_df = pd.DataFrame(rate_rows)
        write_csv(rates_df, out / "rates.csv")
        window = runs["paper-fig5"].attrs["contact_windows"][0]
        ref3, ref5 = run_metrics(runs["paper-fig3"]), run_metrics(runs["paper-fig5"])
        low_rows = []
        for name, works in (("paper-fig3", lambda m: _works_fig3(m, ref3)),
                            ("paper-fig5", lambda m: _works_fig5(m, ref5, window))):
            for measured in (False, True):
                ok = [works(rate_metrics[(name, measured, r)]) for r in rates]
                # lowest rate from which on every higher rate works too
                lowest = None
                for i in range(len(rates) - 1, -1, -1):
                    if not ok[i]:
                        break
                    lowest = rates[i]
                low_rows.append({"run": name, "measurement": "realistic" if measured else "ideal",
                                 "lowest_rate_Hz": lowest, "works_at": [r for r, o in zip(rates, ok) if o]})
        lowest_df = pd.DataFrame(low_rows)
        write_csv(lowest_df, out / "lowest_rates.csv")

        # -- sensitivity to the (unknown) impact velocity -----------------------
        phase(f"approach study: {len(APPROACH_VELOCITIES)} impact velocities x 2 scenarios")
        approach_rows = []
        for name in ("paper-fig2", "paper-fig5"):
            for vel in APPROACH_VELOCITIES:
                df = simulate_one(with_approach_velocity(scenarios[name], vel))
                m = run_metrics(df)
                approach_rows.append({"run": name, "impact_velocity": vel, **m.to_dict(), **bounce_label(df)})
        write_csv(pd.DataFrame(approach_rows), out / "approach.csv")

        # -- claims ---------------------------------------------------------
        phase("claims: Theorem 1 on a b_f grid, design of b_t (claims.csv)")
        claims = _claims(runs, analyses, metrics)
        write_csv(claims, out / "claims.csv")

        # -- figures --------------------------------------------------------
        phase("figures: rates (PNG)" if writer is not None else
              "run CSVs; figures: fig2, fig3, fig5, comparison, fig5_reduced, rates (PNG)")
        plot_rates(rates_df, out / "rates.png")
        if writer is not None:
            writer.result()
        else:
            _main_run_files(out, runs, titles)
        phase("done")
    finally:
        if writer is not None:
            writer.close()
        for p in plants.values():
            p.close()
    seconds = time.perf_counter() - t_start
    return Reproduction(out, runs, summary, claims, rates_df, lowest_df, seconds)


def _main_run_files(out: Path, runs: dict, titles: dict) -> None:
    """The main runs' CSVs and their figures fig2, fig3, fig5, comparison, fig5_reduced."""
    for name, df in runs.items():
        save_result(df, out / f"{name}.csv")
    for name, fig in (("paper-fig2", "fig2"), ("paper-fig3", "fig3"), ("paper-fig5", "fig5")):
        plot_run(runs[name], out / f"{fig}.png", title=titles[name])
    plot_runs({n: runs[n] for n in ("paper-fig2", "paper-fig3", "paper-fig5")}, out / "comparison.png")
    plot_runs({"paper-fig5 (full wrist, (15))": runs["paper-fig5"],
               "paper-fig5-reduced ((17)-(18))": runs["paper-fig5-reduced"]}, out / "fig5_reduced.png")


def _cores() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:                  # not Linux
        return os.cpu_count() or 1


class _FileWriter:
    """A second process that writes files while this one computes: one job, its result or its error.

    Spawned (not forked: this process may hold threads and open FMUs) when made, so that its
    imports overlap the work before the job. It ignores SIGINT (this process handles an
    interrupt and ends it) and turns SIGTERM into an exit that lets :func:`~fmu_switch.results.atomic_write`
    remove a half-written file; :meth:`close` ends it and waits for it.
    """

    def __init__(self):
        ctx = multiprocessing.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_file_writer_main, args=(child,), daemon=True, name="fmu_switch files")
        self._proc.start()
        child.close()

    def submit(self, fn, *args) -> None:
        """Send the job ``fn(*args)`` (picklable)."""
        self._conn.send((fn, args))

    def result(self):
        """Wait for the job; its return value, or its exception raised here."""
        try:
            kind, value = self._conn.recv()
        except EOFError:
            raise FmuSwitchError(f"the process writing the run files ended without a result "
                                 f"(exit code {self._proc.exitcode})") from None
        if kind == "error":
            raise value
        return value

    def close(self) -> None:
        """End the process (a job still running is stopped, its half file removed) and wait for it."""
        self._conn.close()
        if self._proc.is_alive():
            self._proc.join(timeout=0.5)          # it ends by itself when the pipe closes
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join(timeout=30)


def _file_writer_main(conn) -> None:
    """The writer process: warm up (imports), then one job from ``conn``."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _exit_on_term)
    try:
        job = conn.recv()
    except (EOFError, OSError):
        return
    fn, args = job
    try:
        conn.send(("ok", fn(*args)))
    except Exception as exc:  # sent back: the caller raises it
        conn.send(("error", exc))


def _exit_on_term(signum, frame):
    raise SystemExit(128 + signum)


def _title(sc) -> str:
    c = sc.controller
    if sc.wrist is not None:
        return f"wrist M_t = {sc.wrist.M_t:g}, k_t = {sc.wrist.k_t:g}, b_t = {sc.wrist.b_t:g}, b_f = {c.b_f:g}"
    return f"rigid, b_f = {c.b_f:g}"


def _claims(runs, analyses, metrics) -> pd.DataFrame:
    rows = []

    def claim(section, text, paper, measured, held, how):
        rows.append({"section": section, "claim": text, "paper": paper, "measured": measured,
                     "held": bool(held), "how_measured": how})

    a2, a3, a5 = analyses["paper-fig2"], analyses["paper-fig3"], analyses["paper-fig5"]
    m2, m3, m5, m5r = (metrics[k] for k in ("paper-fig2", "paper-fig3", "paper-fig5", "paper-fig5-reduced"))
    claim("IV", "b_f = 5: Lambda = 10.16", 10.16, round(a2.Lambda, 4), round(a2.Lambda, 2) == 10.16,
          "Theorem 1 (12) closed form, checked by the numerical return map")
    modes2 = {m.index: m for m in a2.modes}
    vis1 = any(e.visible for e in a2.eigenvectors if e.mode == 1)
    claim("IV", "b_f = 5: eigenvectors of A2 complex, of A1 real but not visible", "complex / real, not visible",
          f"A2 {modes2[2].case}, A1 {modes2[1].case}, visible: {vis1}",
          modes2[2].case == "complex" and modes2[1].case == "real" and not vis1, "eigen-case of (7), Definition 2")
    claim("IV", "b_f = 5: not certified (worst-case system unstable)", "Lambda > 1",
          f"guas = {a2.guas}", not a2.guas, "Theorem 1")
    claim("IV", "b_f = 5: the manipulator bounces, losing contact during the intended contact",
          "repeated contact loss", f"{m2['contact_losses']} losses", m2["contact_losses"] >= 2,
          "contact -> free transitions of x > 0 from the first contact to the end of the window")
    claim("IV", "b_f = 5: still bouncing after the impact transient (persistent bouncing)", "bouncing",
          f"bouncing = {m2['bouncing']} (off the wall {m2['off_wall']}, re-impacts {m2['bounces']})",
          bool(m2["bouncing"]), "metrics.bounce_label: off the wall or re-impacting 20 ms after the "
          "first contact, before the last 20 ms of the window")
    claim("IV", "b_f = 5: does not track F_d (max 7 N) during the intended contact", "no tracking",
          f"RMS(F_e - F_d) = {m2['force_rms_settled']:.3g} N", m2["force_rms_settled"] > 0.1 * 7.0,
          f"RMS after the first {TRANSIENT * 1e3:g} ms of the window; held above 10 % of 7 N")
    claim("IV", "b_f = 9000: Lambda = 0.98", 0.98, round(a3.Lambda, 4), round(a3.Lambda, 2) == 0.98,
          "Theorem 1 (12) closed form, checked by the numerical return map")
    claim("IV", "b_f = 9000: certified (GUAS of (10), ISS of (7))", "certified", f"guas = {a3.guas}",
          a3.guas, "Theorem 1")
    claim("IV", "b_f = 9000: no bouncing", "no contact loss",
          f"{m3['contact_losses']} losses, bouncing = {m3['bouncing']}",
          m3["contact_losses"] == 0 and not m3["bouncing"], "contact -> free transitions of x > 0; bounce_label")
    claim("IV", "b_f = 9000: force tracking lags (sluggish response)", "visible lag",
          f"lag {m3['force_lag'] * 1e3:.3g} ms", m3["force_lag"] >= 1e-3,
          "least-squares delay of F_e behind F_d after the transient; held from 1 ms")
    bf_grid = np.logspace(0, 7, 300)
    # Theorem 1 on the gains alone: analyze() would also build both modes (python-control) 300 times
    ib = [theorem1(*mode_gains(load_scenario("paper-fig2", overrides={"b_f": float(b)})).as_tuple())
          .condition.startswith("i.b") for b in bf_grid]
    claim("IV", "changing only b_f cannot give a visible eigenvector in S2 (i.b)", "impossible",
          f"i.b holds for {int(np.sum(ib))} of {bf_grid.size} b_f in [1, 1e7]", not any(ib),
          "Theorem 1 on a log grid of b_f")
    d = design("paper-fig5", "b_t")
    lam170 = analyze("paper-fig5", overrides={"b_t": 170.0}, check=False).Lambda
    claim("V-D", "b_t > 170 N s/m gives Lambda < 1 (M_t = 0.05 kg, k_t = 5e4 N/m, b_f = 5)", "Lambda < 1",
          f"Lambda(170) = {lam170:.4f}; certified for b_t > {d.value:.2f}", d.value <= 170.0,
          "Theorem 1 on the reduced model (18), (20)")
    claim("V-D", "b_t > 170 N s/m is required for Lambda < 1 (the threshold is 170)", 170.0,
          round(d.value, 2), abs(d.value - 170.0) <= 1.0,
          "smallest b_t with Lambda < 1: brentq on Lambda(b_t) = 1; held within 1 N s/m")
    claim("V-D", "b_t = 171: certified", "Lambda < 1", round(a5.Lambda, 4) if a5.Lambda else None,
          a5.guas, "Theorem 1 on (20)")
    claim("V-D", "wrist: peak impact force lower than Fig. 2", f"< {m2['peak_force']:.3g} N",
          f"{m5['peak_force']:.3g} N", m5["peak_force"] < m2["peak_force"], "max F_e")
    t_make = runs["paper-fig5"].attrs["contact_windows"][0][0]
    df5 = runs["paper-fig5"]
    losses = contact_losses(df5["time"].to_numpy(), plant_contact(df5), 0.0,
                            runs["paper-fig5"].attrs["contact_windows"][0][1])
    late = losses[losses > t_make + TRANSIENT]
    early = losses[losses <= t_make + TRANSIENT]
    claim("V-D", "wrist: the tip makes and breaks contact in the first 20 ms (fast dynamics of (15))",
          ">= 1 loss in 20 ms", f"{early.size} losses", early.size >= 1,
          "contact -> free transitions of the tip x_t > 0 up to 20 ms after the intended make; "
          "fmu_switch.wrist_transient maps where it appears: nowhere at the printed wrist and wall "
          "(impact 0.01-0.5 m/s, F_d ramp, criterion, estimate, rate, model), with b_t = 171 for "
          "M_t = 0.5 kg or k_e = 1e7 from 0.05 m/s")
    claim("V-D", "wrist: make and break only in the first 20 ms of intended contact", "<= 20 ms",
          f"{losses.size} losses, {late.size} after 20 ms", late.size == 0,
          "contact -> free transitions of the tip x_t > 0")
    claim("V-D", "wrist: afterwards F_e tracks F_d without the lag of Fig. 3",
          f"lag < {m3['force_lag'] * 1e3:.3g} ms",
          f"lag {m5['force_lag'] * 1e3:.3g} ms, RMS {m5['force_rms_settled']:.3g} N",
          m5["force_lag"] < 0.5 * m3["force_lag"] and m5["force_rms_settled"] < m3["force_rms_settled"],
          "least-squares delay and RMS after the transient, against paper-fig3")
    t = df5["time"].to_numpy()
    w = (t >= t_make + TRANSIENT) & (t < runs["paper-fig5"].attrs["contact_windows"][0][1])
    dF = np.sqrt(np.mean((df5["F_e"].to_numpy()[w] - runs["paper-fig5-reduced"]["F_e"].to_numpy()[w]) ** 2))
    claim("V-B", "after the fast dynamics damp out, the full wrist model (15) follows the reduced model (17)",
          "converges", f"RMS(F_e full - reduced) = {dF:.3g} N", dF < 0.05 * 7.0,
          "same controller and profile on both plants; RMS after the transient; held below 5 % of 7 N")
    return pd.DataFrame(rows)
