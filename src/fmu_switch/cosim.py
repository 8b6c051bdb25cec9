"""Fixed-rate co-simulation master: the switched controller against a plant FMU.

Sampling: row k is time ``t_k = t0 + k h`` from an integer
counter (never accumulated); the plant outputs x, v, F_e are measured at t_k;
the control force F_c is computed from them by (3a)/(3b) and held over
``[t_k, t_k + h)`` (zero-order hold) while the FMU steps once. The last row
holds the measurement at t_end (its F_c is computed but not applied).

The loop records straight into preallocated arrays: the FMU writes its
outputs into the result buffer, so no Python object is made per step. Per
sample the controller (the Python code of :mod:`fmu_switch.controller`)
computes F_c, then one *exchange* sets it, steps the FMU and gets the next
outputs: one call of the compiled :mod:`fmu_switch.fastpath` helper, or, as
its fallback, three calls of the FMU's C functions bound once in
:class:`~fmu_switch.plant.PlantFMU`. With the paper's law (or a law of
yours that has a C translation) and an ideal measurement a run is a lockstep
batch of one (:mod:`fmu_switch.lockstep`): between the rows it checks in
full, law and exchange run in C, the law's C generated from the same Python
(:func:`fmu_switch.fastpath.law_c_source`, :func:`~fmu_switch.fastpath.user_law_c`).

How a run ended is data: ``df.attrs["status"]`` is a
:class:`~fmu_switch.status.RunStatus` (a ``str``): ``"ok"``, ``"fmu-error"``
(an FMI call returned Discard/Error/Fatal; ``attrs["error"]`` names function,
status, time and the FMU's log), ``"terminated"`` (the FMU asked to stop:
FMI 2 doStep returned Discard with ``fmi2Terminated`` true, FMI 3 set
``terminateSimulation``, or a Model Exchange event update did) or
``"diverged"`` (``|x| > 1e3`` m, or nan/inf in x, v, F_e, the wrist outputs or
the controller's F_c); the rows computed before the stop are kept,
``attrs["stopped_at"]`` is the time of the last row and ``attrs["fault"]``
the same facts as a dict (:class:`~fmu_switch.status.Fault`: ``cause``, and
``function``, ``status``, ``status_name``, ``time``, ``log`` for an FMU error
or a stop request; ``variable``, ``value``, ``time`` for a divergence). A
failed ``GetReal`` at t_k drops row k (it is incomplete); a failed
``SetReal`` or ``doStep`` at t_k, or a stop request in the step from t_k,
keeps row k (measured, F_c computed) and ends there.

Initialisation: the scenario's plant parameters and initial state go into the
FMU's variables that may be set before initialisation; F_c in initialisation
mode is the law (3) at the scenario's initial state
(:func:`fmu_switch.interface.initial_outputs`) and the reference at t0.
A Model Exchange plant is integrated over each period by
:mod:`fmu_switch.model_exchange` (``interface="me"``).
"""

from __future__ import annotations

import ctypes
import math
from typing import Any, Callable, Mapping

import numpy as np
import pandas as pd

from .errors import FmuCallError, ParameterError
from .interface import reference_fmu_for
from .fastpath import load_advance, load_run_law, load_user_law, make_context
from .measurement import MeasurementModel
from .params import Scenario, load_scenario
from .pipeline import (DIVERGED, UNITS, RunArrays, _read_only, next_window, prepare_run,  # noqa: F401
                       reference_key, result_frame, sample_times, step_count)   # (DIVERGED, UNITS: re-exported)
from .plant import PlantFMU
from .provenance import scenario_provenance
from .recording import WINDOW, Recorder, check_memory, full_record_bytes, record_every
from .sample_loop import run_samples
from .status import RunStatus, diverged, first_non_finite, fmu_stopped, law_failed

# re-exported: the names users and the arms import from here (defined in fmu_switch.pipeline)
__all__ = ["simulate", "run", "RunArrays", "UNITS", "step_count", "sample_times", "reference_key"]


def run(scenario: Scenario, plant: PlantFMU, *, measurement: MeasurementModel | None = None,
        switch_on: str = "x", start_values: Mapping[str, float] | None = None,
        native: bool = True, controller: Callable[..., float] | None = None,
        output_interval: float | None = None, stream=None) -> pd.DataFrame:
    """Co-simulate ``scenario`` on an open plant; the FMU is (re)initialised first.

    Parameters
    ----------
    scenario : Scenario
        Parameters, profile, rate and run length.
    plant : PlantFMU
        An open plant FMU; reused across runs (sweeps open it once).
    measurement : MeasurementModel, optional
        What the controller sees; default ideal (the paper).
    switch_on : {"x", "F_e"}
        Contact criterion of the controller.
    start_values : mapping, optional
        The user's own start values, by the FMU's (or a mapped) name, e.g.
        parameters of a user's FMU that the scenario does not know; each must
        be a variable the FMU lets a master set before initialisation
        (``ParameterError`` otherwise). The scenario's values go only where
        they may (a same-named output is skipped with a warning).
    native : bool
        Use the compiled exchange (:mod:`fmu_switch.fastpath`) when it is
        available; with an ideal measurement the law runs in C too, between
        the rows checked in full (a lockstep batch of one), when it is the
        paper's (its C generated from :func:`fmu_switch.controller.motion_control`
        and ``force_control``) or a law of yours with a C translation
        (:func:`fmu_switch.fastpath.user_law_c`). ``False`` makes the law's and
        the three FMI calls of a sample from Python: the same numbers, bit for bit.
    controller : callable, optional
        Your own law ``law(x, v, F_e, x_d, dx_d, ddx_d, F_d) -> F_c`` in SI
        units, called with floats once per sample (and once for F_c during
        initialisation; where it runs in C, only at the rows checked in
        full); default the paper's (3a)/(3b) with the scenario's gains. A
        law that raises ends the run as ``"error"`` with a fault naming the
        time; one that returns nan or inf, as ``"diverged"``.
    output_interval : float, optional
        Record every m-th sample only (``output_interval = m / rate``, a
        multiple of the period), and the last; the controller still runs at
        its rate, and the metrics (:func:`fmu_switch.metrics.run_metrics`,
        :func:`~fmu_switch.metrics.bounce_label`) are computed from every
        sample as the run goes, into ``attrs["metrics"]`` and
        ``attrs["bounce"]``. The run goes window after window
        (:mod:`fmu_switch.recording`), so its memory is bounded whatever its length.
    stream : str or Path, optional
        Write the recorded rows to this CSV as the run goes (the file of
        :func:`fmu_switch.results.save_result`, with its JSON sidecar, in
        place when the run ends); the frame returned then has no rows, only
        ``attrs``.

    Returns
    -------
    pandas.DataFrame
        One row per sample (per recorded sample with ``output_interval``);
        see the module docstring for ``attrs``.

    Raises
    ------
    ParameterError
        ``output_interval`` not a positive multiple of the period, or a full
        record that does not fit in the memory this process can have (the
        message names the estimate, the memory available and the options that fit).
    """
    every = record_every(scenario, output_interval)
    law_in_c = (native and (measurement is None or measurement.ideal) and plant.step_functions.addresses is not None
                and (load_run_law() if controller is None else load_user_law(controller)) is not None)
    if every > 1 or stream is not None:
        return _run_in_windows(scenario, plant, measurement, switch_on, start_values, native, controller,
                               law_in_c, every, stream)
    if law_in_c:
        # a law with a C translation on an ideal measurement: law and exchange in C
        # between the rows checked in full, as a lockstep batch of one (the same rows,
        # bit for bit); it checks its memory itself
        from .lockstep import run_lockstep
        return run_lockstep([scenario], [plant], measurements=[measurement], switch_on=switch_on,
                            start_values=[start_values], controller=controller)[0]
    n = step_count(scenario.t0, scenario.t_end, scenario.rate)
    check_memory(full_record_bytes(n, len(plant.output_names), measured=not (measurement is None or measurement.ideal)),
                 scenario)
    p = prepare_run(scenario, plant, measurement, switch_on, start_values, controller)
    return _loop(p, plant, native).to_frame()


def _run_in_windows(scenario, plant, measurement, switch_on, start_values, native, controller, law_in_c,
                    every: int, stream) -> pd.DataFrame:
    """A run window after window (:data:`~fmu_switch.recording.WINDOW` samples each), its rows kept
    and its metrics accumulated by a :class:`~fmu_switch.recording.Recorder`: memory bounded by the
    window, whatever the run's length.

    The windows' rows are the whole run's bit for bit: one plant goes on from window to
    window, the times are the run's ``t0 + k h``, the reference is sampled at them.
    """
    if measurement is not None and not measurement.ideal:
        raise ParameterError("measurement", measurement, "an ideal measurement with output_interval or stream "
                             "(a measurement model's delay line and differences span the windows): "
                             "record every sample, or measure ideally")
    from .lockstep import run_prepared
    p = prepare_run(scenario, plant, measurement, switch_on, start_values, controller, rows=WINDOW)
    with Recorder(p.h, p.traj.contact_windows, every, stream) as recorder:
        while True:
            if law_in_c:
                res = run_prepared([p], [plant], controller=controller, frames=False)[0]
            else:
                res = _loop(p, plant, native)
            recorder.add(res, p.k0, final=p.final)
            if p.final or res.attrs["status"] != RunStatus.OK:
                return recorder.finish(res.attrs)
            p = next_window(p, WINDOW)


def _loop(p, plant: PlantFMU, native: bool) -> RunArrays:
    """One prepared run (or window) on the package's sample loop (:func:`fmu_switch.sample_loop.run_samples`),
    the law from Python, the exchange compiled when it can be."""
    scenario = p.scenario
    meas, h, n, t, force = p.meas, p.h, p.n, p.t, p.force
    x_d, dx_d, ddx_d, F_d = p.refs

    n_out = len(plant.output_names)
    Y = np.zeros((n + 1, n_out))                       # plant outputs at t_k
    F_c = np.zeros(n + 1)
    fns = plant.step_functions                         # locals: no attribute look-up per step
    get, put, step_fn, comp = fns.get, fns.set, fns.step, fns.component
    vr_out, vr_in, inp = fns.vr_out, fns.vr_in, fns.inp
    # The FMU writes its outputs straight into row k of Y through a reused
    # pointer object; ctypes views give scalar access without numpy overhead.
    y_addr, row = Y.ctypes.data, 8 * n_out
    y = (ctypes.c_double * Y.size).from_address(y_addr)
    fc = (ctypes.c_double * (n + 1)).from_address(F_c.ctypes.data)
    row_ptr, t_k, hh = ctypes.c_void_p(), ctypes.c_double(), ctypes.c_double(h)
    xd, dxd, ddxd, Fd = x_d.tolist(), dx_d.tolist(), ddx_d.tolist(), F_d.tolist()
    tl = t.tolist()
    ideal = meas.ideal
    if not ideal:
        xm_arr, vm_arr, Fm_arr = np.zeros(n + 1), np.zeros(n + 1), np.zeros(n + 1)
        noise = p.noise.tolist()
        q, delay = meas.encoder_resolution, meas.delay
    xm_prev = None
    fname = plant.function_names
    lo, hi = -plant.DIVERGED, plant.DIVERGED            # the plant's rule; locals: no look-up per step
    terminate_requested = plant.terminate_requested
    # One exchange per sample: set F_c[k], step over [t_k, t_k + h), get the
    # outputs of t_(k+1) into row k + 1 of Y; compiled when possible (fastpath).
    advance = load_advance() if native and fns.addresses is not None else None
    if advance is not None:
        ctx = make_context(plant, F_c, Y, scenario.t0, h, k0=p.k0)
        ctx_ref = ctypes.byref(ctx)
    status, error, fault = RunStatus.OK, None, None
    cur = -1                                            # the row commanded last (none yet)

    def command(k):
        """Measure row k, check it, (3a)/(3b) or the user's law: None, or how the run stops here."""
        nonlocal cur, xm_prev
        cur = k
        b = k * n_out
        x, v, Fe = y[b], y[b + 1], y[b + 2]
        if not lo < x < hi:
            fc[k] = math.nan                            # not computed: the run stops here
            return (RunStatus.DIVERGED, *diverged("x", x, tl[k], " m"))
        if not ideal:
            xm = q * round(x / q) if q > 0.0 else x
            vm = v if (q == 0.0 or xm_prev is None) else (xm - xm_prev) / h
            xm_prev = xm
            xm_arr[k], vm_arr[k], Fm_arr[k] = xm, vm, Fe + noise[k]
            j = k - delay if k >= delay else 0
            x, v, Fe = xm_arr[j], vm_arr[j], Fm_arr[j]
        try:
            f = force(x, v, Fe, xd[k], dxd[k], ddxd[k], Fd[k])   # (3a)/(3b), or the user's law
            if f.__class__ is not float:    # a user's law may return an int, a numpy scalar, ...
                f = float(f)
        except Exception as exc:            # the user's law raised (or returned no number): ends at t_k
            fc[k] = math.nan
            return (RunStatus.ERROR, *law_failed(exc, tl[k]))
        fc[k] = f                                               # held over [t_k, t_k + h)
        if (v + Fe + f) * 0.0 != 0.0:       # one test: nan or inf in v, F_e or F_c
            stopped = first_non_finite(y[b + 1], y[b + 2], f, tl[k])
            if stopped is not None:
                return (RunStatus.DIVERGED, *stopped)
        return None

    def step(k):
        """Hold F_c[k] over [t_k, t_k + h): set it, step, get the outputs of t_(k+1) into row k + 1."""
        if advance is not None:
            st = advance(ctx_ref, k)
            if st > 1:
                raise plant.exchange_error(ctx.failed, st, tl[k], tl[k + 1])
            return
        inp[0] = fc[k]
        st = put(comp, vr_in, 1, inp)
        if st > 1:
            raise FmuCallError(fname[1], st, tl[k], plant.log)
        t_k.value = tl[k]
        st = step_fn(comp, t_k, hh, 1)
        if terminate_requested(st):
            raise plant.stop_request(tl[k])
        if st > 1:
            raise FmuCallError(fname[2], st, tl[k], plant.log)
        row_ptr.value = y_addr + (k + 1) * row
        st = get(comp, vr_out, n_out, row_ptr)
        if st > 1:
            raise FmuCallError(fname[0], st, tl[k + 1], plant.log)

    try:
        row_ptr.value = y_addr
        st = get(comp, vr_out, n_out, row_ptr)          # outputs of t_0
        if st > 1:
            raise FmuCallError(fname[0], st, tl[0], plant.log)
        last, stop = run_samples(n, command, step, final=p.final)
        if stop is not None:
            status, error, fault = stop
    except FmuCallError as exc:
        # row k is whole: a failed set/step is at t_k, a failed get is of row k + 1
        # (or of row 0, before any row exists)
        last = cur
        status, error, fault = fmu_stopped(exc, fname[3], tl[max(cur, 0)])
    if ideal:
        xm_arr = vm_arr = Fm_arr = None
    return result_frame(p, plant, Y, F_c, status, error, last, fault, (xm_arr, vm_arr, Fm_arr), frame=False)


def simulate(scenario: str | Scenario = "paper-fig2", *, fmu=None, rate: float | None = None,
             t_end: float | None = None, overrides: Mapping[str, Any] | None = None,
             mapping: Mapping[str, str] | None = None, measurement: MeasurementModel | None = None,
             switch_on: str = "x", start_values: Mapping[str, float] | None = None,
             native: bool = True, interface: str | None = None, rtol: float | None = None,
             atol: float | None = None, controller: Callable[..., float] | None = None,
             output_interval: float | None = None, stream=None) -> pd.DataFrame:
    """Co-simulate a 1-DOF scenario against a plant FMU at the controller's fixed rate.

    Parameters
    ----------
    scenario : str or Scenario
        A shipped 1-DOF scenario name (``"paper-fig2"``), a TOML path, or a
        Scenario. :func:`fmu_switch.simulate` takes the arms' scenarios too.
    fmu : str or Path, optional
        The plant FMU; default the reference FMU (compliant when the scenario
        has a wrist).
    rate : float, optional
        Controller rate [Hz]; default the scenario's.
    t_end : float, optional
        End time [s]; default the scenario's.
    overrides : mapping, optional
        Flat parameter overrides, as ``--set``.
    mapping : mapping, optional
        Our variable names -> the FMU's (``{"x": "body.s"}``).
    measurement : MeasurementModel, optional
        Quantisation, noise, delay; default ideal.
    switch_on : {"x", "F_e"}
        Contact criterion of the controller.
    start_values : mapping, optional
        The user's own start values (see :func:`run`).
    native : bool
        Use the compiled exchange (set, step and get of a sample in one C
        call, :mod:`fmu_switch.fastpath`) when it can be built; ``False``
        forces the pure-Python exchange. Both give the same numbers bit for bit.
    interface : {"cs", "me"}, optional
        Drive the plant through Co-Simulation or Model Exchange (integrated
        with CVode, events located; :mod:`fmu_switch.model_exchange`);
        default Co-Simulation when the FMU has it.
    rtol : float, optional
        Relative tolerance of the Model Exchange integration (default 1e-8).
    atol : float, optional
        Its absolute tolerance per state (default ``rtol`` times the state's nominal).
    controller : callable, optional
        Your own law ``law(x, v, F_e, x_d, dx_d, ddx_d, F_d) -> F_c`` (see :func:`run`);
        default the paper's (3a)/(3b).
    output_interval : float, optional
        Record every m-th sample only, ``m = output_interval * rate`` (see
        :func:`run`); the metrics in ``attrs`` are from every sample.
    stream : str or Path, optional
        Write the recorded rows to this CSV as the run goes, not into memory (see :func:`run`).

    Returns
    -------
    pandas.DataFrame
        Columns time, x, v, F_e, F_c, x_d, dx_d, ddx_d, F_d, mode (+ x_t, v_t,
        F_t for a wrist plant); ``attrs`` with units, parameters, FMU name and
        GUID, rate, status.

    Raises
    ------
    ParameterError, ScenarioError
        Bad parameters or profile, before anything runs.
    FmuError
        The FMU cannot be opened or lacks a variable (named), before anything runs.

    Examples
    --------
    >>> df = simulate("paper-fig3", rate=20_000)          # doctest: +SKIP
    >>> df.loc[df["mode"] == "contact", "F_e"].max()      # doctest: +SKIP
    """
    extra = dict(overrides or {})
    if rate is not None:
        extra["rate"] = rate
    if t_end is not None:
        extra["t_end"] = t_end
    try:
        sc = load_scenario(scenario, overrides=extra)
        step_count(sc.t0, sc.t_end, sc.rate)            # fail before opening the FMU
        record_every(sc, output_interval)
    except ParameterError as exc:                       # name the keyword the value came in by
        given = {"rate": rate, "t_end": t_end}
        if given.get(exc.name) is not None and exc.where in (None, f"overrides[{exc.name!r}]"):
            raise ParameterError(exc.name, exc.value, exc.allowed, where=f"keyword {exc.name}=") from None
        raise
    path = fmu if fmu is not None else reference_fmu_for(sc)
    # the open plant of an earlier call when there is one (PlantFMU.borrowed): a short run costs
    # less than opening its FMU
    with PlantFMU.borrowed(path, mapping, interface=interface, rtol=rtol, atol=atol) as plant:
        df = run(sc, plant, measurement=measurement, switch_on=switch_on, start_values=start_values,
                 native=native, controller=controller, output_interval=output_interval, stream=stream)
        if df.attrs["status"] in (RunStatus.FMU_ERROR, RunStatus.TERMINATED):
            plant.close()                        # an FMU that failed or stopped is not reused
    df.attrs["provenance"] = _read_only({**df.attrs["provenance"], "scenario": scenario_provenance(scenario, extra)})
    return df
