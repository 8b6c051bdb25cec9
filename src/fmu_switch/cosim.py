"""Fixed-rate co-simulation master: the switched controller against a plant FMU.

Sampling (DESIGN.md): row k is time ``t_k = t0 + k h`` from an integer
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
import warnings
from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np
import pandas as pd

from .controller import SwitchedController
from .errors import FmuCallError, FmuSwitchWarning, ParameterError
from .interface import (MEASURED, MODES, SIGNAL_UNITS, WRIST_OUTPUTS, initial_outputs, plant_start_values,
                        reference_fmu_for)
from .fastpath import load_advance, load_run_law, load_user_law, make_context
from .measurement import MeasurementModel
from .params import Scenario, load_scenario, wall_estimates
from .plant import PlantFMU
from .provenance import LAW_REFERENCE, fmu_provenance, law_provenance, package_version, scenario_provenance
from .status import RunStatus, diverged, first_non_finite, fmu_stopped, law_failed
from .trajectory import trajectory_for

__all__ = ["simulate", "run", "RunArrays", "UNITS", "step_count", "sample_times", "reference_key"]

#: units of the result columns (the plant contract's table)
UNITS = SIGNAL_UNITS
#: a position beyond this is a diverged run [m]
DIVERGED = 1e3
#: most samples of one run (1e8 samples of x, v, F_e, F_c, ... take about 10 GB)
MAX_STEPS = 100_000_000


def step_count(t0: float, t_end: float, rate: float) -> int:
    """Number of controller periods in ``[t0, t_end]``.

    Parameters
    ----------
    t0, t_end : float
        Start and end of the run [s].
    rate : float
        Controller rate [Hz].

    Returns
    -------
    int

    Raises
    ------
    ParameterError
        When ``(t_end - t0) * rate`` is not an integer (to 1e-9 relative):
        the run would not end on a sample.
    """
    n_float = (t_end - t0) * rate
    n = int(round(n_float))
    if n < 1 or abs(n_float - n) > 1e-9 * max(1.0, n_float):
        raise ParameterError("t_end", t_end, f"t0 + k / rate for an integer k >= 1 (rate = {rate:g} Hz, "
                             f"t0 = {t0:g} s gives {n_float:.6g} periods)")
    if n > MAX_STEPS:
        raise ParameterError("rate", rate, f"at most {MAX_STEPS:.0e} samples per run: (t_end - t0) * rate "
                             f"<= {MAX_STEPS:.0e}; this run would have {n:.3g}")
    return n


def _warn_mismatch(scenario: Scenario, plant: PlantFMU, skipped: list[str]) -> None:
    """Say when the FMU is not the plant the scenario describes (the run goes on)."""
    if skipped:
        warnings.warn(f"{plant.path.name} has no parameter {', '.join(skipped)} of scenario "
                      f"{scenario.name!r}: the FMU's own values are used"
                      + (" (a rigid plant for a wrist scenario)" if scenario.compliant and not plant.wrist_outputs
                         else ""), FmuSwitchWarning, stacklevel=3)
    if not scenario.compliant and plant.wrist_outputs:
        warnings.warn(f"{plant.path.name} has a compliant wrist ({', '.join(v.name for v in plant.wrist_outputs)}) "
                      f"that scenario {scenario.name!r} does not describe: the FMU's own wrist parameters are used",
                      FmuSwitchWarning, stacklevel=3)


def _law_name(law) -> str:
    if law is None:
        return "paper (3a)/(3b)"
    ref = getattr(law, LAW_REFERENCE, None)       # named by the user ("laws.py:impedance(K=6000.0)")
    if ref is not None:
        return ref["reference"]
    return f"{getattr(law, '__module__', '?')}.{getattr(law, '__qualname__', type(law).__name__)}"


def _checked_law(law):
    """A user's law, checked to be callable (its results are checked per sample)."""
    if not callable(law):
        raise ParameterError("controller", law, "a callable law(x, v, F_e, x_d, dx_d, ddx_d, F_d) -> F_c")
    return law


def _warn_slow_rate(scenario: Scenario) -> None:
    """Say when the controller cannot even resolve the contact oscillation (the run goes on)."""
    from .modes import mode_gains
    f_n = math.sqrt(mode_gains(scenario).K2) / (2 * math.pi)      # contact mode (8b)/(20) [Hz]
    if scenario.rate / 2 < f_n:
        warnings.warn(f"controller rate {scenario.rate:g} Hz: its Nyquist frequency {scenario.rate / 2:g} Hz "
                      f"is below the contact mode's natural frequency {f_n:.4g} Hz (sqrt(K2)/2π, "
                      f"{'(20)' if scenario.compliant else '(8b)'}); the sampled loop is far from the "
                      f"continuous one that Theorem 1 certifies: use a rate above {2 * f_n:.3g} Hz "
                      f"(the paper's loop is continuous; 100 kHz here)", FmuSwitchWarning, stacklevel=3)


@dataclass
class PreparedRun:
    """A run set up: the law, the sampled references, the plant initialised."""

    scenario: Scenario
    meas: MeasurementModel
    ctrl: SwitchedController
    traj: object
    h: float
    n: int
    t: np.ndarray
    refs: tuple
    force: Callable
    controller: Callable | None
    switch_on: str
    skipped: list
    noise: np.ndarray | None


def sample_times(scenario: Scenario) -> tuple[float, int, np.ndarray]:
    """``(h, n, t)``: the period, the number of steps and the sample times ``t_k = t0 + k h``.

    An integer counter, never an accumulated sum (the sampling convention).

    Parameters
    ----------
    scenario : Scenario
        Its ``rate``, ``t0`` and ``t_end``.
    """
    h = 1.0 / scenario.rate
    n = step_count(scenario.t0, scenario.t_end, scenario.rate)
    return h, n, scenario.t0 + np.arange(n + 1) * h


def reference_key(scenario: Scenario) -> tuple:
    """What a run's sampled references depend on: profile, wall estimates (4), time grid.

    Parameters
    ----------
    scenario : Scenario
        The run.
    """
    return (repr(scenario.profile), wall_estimates(scenario), scenario.t0, scenario.rate,
            step_count(scenario.t0, scenario.t_end, scenario.rate))


def prepare_run(scenario, plant, measurement, switch_on, start_values, controller,
                references: dict | None = None) -> PreparedRun:
    """Everything before the first sample: references, law, F_c at t0, the plant initialised.

    Shared by :func:`run` and :mod:`fmu_switch.lockstep` (not public API).

    Parameters
    ----------
    scenario : Scenario
        The run.
    plant : PlantFMU
        An open plant; it is (re)initialised here.
    measurement : MeasurementModel or None
        What the controller sees.
    switch_on : {"x", "F_e"}
        Contact criterion.
    start_values : mapping or None
        The user's own start values.
    controller : callable or None
        A user's law, or None for (3a)/(3b).
    references : dict, optional
        Cache of sampled trajectories across the runs of a batch that share
        profile, wall estimates and time grid (a b_f or gain family).

    Returns
    -------
    PreparedRun
    """
    meas = measurement or MeasurementModel()
    ctrl = SwitchedController.from_params(scenario.controller, switch_on)
    h, n, t = sample_times(scenario)
    key = reference_key(scenario)
    if references is not None and key in references:
        traj, (x_d, dx_d, ddx_d, F_d) = references[key]
    else:
        traj = trajectory_for(scenario)
        x_d, dx_d, ddx_d, F_d = traj(t)
        if references is not None:
            references[key] = (traj, (x_d, dx_d, ddx_d, F_d))
    force = ctrl.force_function() if controller is None else _checked_law(controller)
    # F_c during initialisation: the law at the scenario's initial state (the
    # first row's F_c whenever the plant starts there), as fmpy and fmusim hold
    # an input's first value
    try:
        f_init = float(force(*initial_outputs(scenario), x_d[0], dx_d[0], ddx_d[0], F_d[0]))
    except Exception as exc:
        raise ParameterError("controller", controller, "a law(x, v, F_e, x_d, dx_d, ddx_d, F_d) -> F_c "
                             f"[N]; at the initial state it raised {type(exc).__name__}: {exc}") from None
    if not math.isfinite(f_init):
        f_init = None          # not set: the first sample finds the same value and ends the run as diverged
    skipped = plant.start(scenario.t0, plant_start_values(scenario), scenario.t_end,
                          user_values=start_values, initial_input=f_init)
    _warn_mismatch(scenario, plant, skipped)
    _warn_slow_rate(scenario)
    noise = (None if meas.ideal else
             np.random.default_rng(meas.seed).standard_normal(n + 1) * meas.force_noise)
    return PreparedRun(scenario, meas, ctrl, traj, h, n, t, (x_d, dx_d, ddx_d, F_d), force, controller,
                     switch_on, skipped, noise)


class _ReadOnlyDict(dict):
    """A dict of a result's ``attrs`` that pandas need not copy.

    pandas deep-copies ``attrs`` into every column and slice taken from a
    frame; a run's metadata (parameters, units, windows) made that 10x the
    cost of reading the column. Read-only, so sharing it is safe; still a
    dict, so ``json.dumps`` and ``==`` work as before.
    """

    def __deepcopy__(self, memo):
        return self

    def _refuse(self, *args, **kwargs):
        raise TypeError("a result's attrs entries are read-only; copy them with dict(...) to change them")

    __setitem__ = __delitem__ = update = pop = popitem = clear = setdefault = _refuse


class _ReadOnlyList(list):
    """A list of a result's ``attrs`` (see :class:`_ReadOnlyDict`)."""

    def __deepcopy__(self, memo):
        return self

    def _refuse(self, *args, **kwargs):
        raise TypeError("a result's attrs entries are read-only; copy them with list(...) to change them")

    __setitem__ = __delitem__ = append = extend = insert = pop = remove = clear = sort = reverse = _refuse
    __iadd__ = __imul__ = _refuse


def _read_only(value):
    """``value`` with its dicts and lists made read-only, recursively."""
    if isinstance(value, dict):
        return _ReadOnlyDict({k: _read_only(v) for k, v in value.items()})
    if isinstance(value, list):
        return _ReadOnlyList(_read_only(v) for v in value)
    return value


def result_frame(p: PreparedRun, plant, Y, F_c, status, error, last, fault, measured,
                 frame: bool = True) -> "pd.DataFrame | RunArrays":
    """The result of a run: rows 0..last, the mode column, ``attrs``.

    Shared by :func:`run` and :mod:`fmu_switch.lockstep` (not public API):
    the wrist outputs' non-finite check, the mode of each row, the columns.

    Parameters
    ----------
    p : PreparedRun
        The run's set-up.
    plant : PlantFMU
        Its plant.
    Y : numpy.ndarray
        Plant outputs, ``(n + 1, n_out)`` (a view is fine).
    F_c : numpy.ndarray
        Control forces per sample.
    status : RunStatus
        How the loop ended.
    error : str or None
        Its message.
    last : int
        Index of the last row kept (-1: none).
    fault : Fault or None
        What stopped it.
    measured : tuple
        ``(x_meas, v_meas, F_e_meas)`` arrays, or Nones for an ideal measurement.
    frame : bool
        A DataFrame; ``False``, the same columns and attrs as :class:`RunArrays`.

    Returns
    -------
    pandas.DataFrame or RunArrays
    """
    scenario, meas, ctrl, traj, h, n, t = p.scenario, p.meas, p.ctrl, p.traj, p.h, p.n, p.t
    x_d, dx_d, ddx_d, F_d = p.refs
    xm_arr, vm_arr, Fm_arr = measured
    ideal = meas.ideal
    n_out = Y.shape[1]
    tl = t
    switch_on, controller, skipped = p.switch_on, p.controller, p.skipped
    # outputs beyond x, v, F_e (the wrist's) are checked here, once: the first
    # non-finite row ends the run if nothing ended it before
    if n_out > 3 and last >= 0:
        bad = ~np.isfinite(Y[:last + 1, 3:]).all(axis=1)
        if bad.any():
            j = int(np.argmax(bad))
            col = int(np.argmax(~np.isfinite(Y[j, 3:])))
            name = plant.output_names[3 + col]
            if j < last or status == RunStatus.OK:
                status, last = RunStatus.DIVERGED, j
                error, fault = diverged(name, float(Y[j, 3 + col]), float(tl[j]))
    # which branch of (3) each row used, from what the controller saw
    if ideal:
        seen_x, seen_F = Y[:, 0], Y[:, 2]
    else:
        idx = np.maximum(np.arange(n + 1) - meas.delay, 0)
        seen_x, seen_F = xm_arr[idx], Fm_arr[idx]
    contact = ctrl.contact_array(seen_x, seen_F)
    rows = slice(0, last + 1)
    data = {"time": t[rows]}
    for i, name in enumerate(plant.output_names):
        data[name] = Y[rows, i]
    data.update(F_c=F_c[rows], x_d=x_d[rows], dx_d=dx_d[rows], ddx_d=ddx_d[rows], F_d=F_d[rows],
                mode=contact[rows].astype(np.int8))
    if not ideal:
        data.update(x_meas=xm_arr[rows], v_meas=vm_arr[rows], F_e_meas=Fm_arr[rows])
    order = ["time", "x", "v", "F_e", "F_c", "x_d", "dx_d", "ddx_d", "F_d", "mode",
             *[c for c in WRIST_OUTPUTS if c in data], *[c for c in MEASURED if c in data]]
    attrs = {k: _read_only(v) for k, v in dict(
        units={c: UNITS[c] for c in order}, scenario=scenario.name, parameters=scenario.parameters(),
        fmu=str(plant.path), model_name=plant.model_name, guid=plant.guid,
        fmi_version=plant.fmi_version, interface=plant.interface, rate=scenario.rate, h=h,
        switch_on=switch_on, controller=_law_name(controller),
        provenance={"controller": law_provenance(controller), "fmu": fmu_provenance(plant.path, plant.guid),
                    "version": package_version()},
        measurement={"encoder_resolution": meas.encoder_resolution, "force_noise": meas.force_noise,
                     "delay": meas.delay, "seed": meas.seed},
        contact_windows=[list(w) for w in traj.contact_windows], status=status, error=error,
        stopped_at=float(t[last]) if status != RunStatus.OK and last >= 0 else None,
        fault=None if fault is None else fault.to_dict(), skipped_parameters=skipped,
    ).items()}
    arrays = RunArrays({c: data[c] for c in order}, attrs)
    return arrays.to_frame() if frame else arrays


class RunArrays:
    """A run's result as plain numpy columns: what a DataFrame holds, without pandas.

    For code that reads a few columns of many runs (a sweep's metrics:
    :func:`fmu_switch.metrics.run_metrics` takes either); ``run["x"]`` is a
    numpy array, ``run.attrs`` the frame's attrs, :meth:`to_frame` the
    DataFrame :func:`run` returns. ``mode`` holds the codes of :data:`MODES`.

    Parameters
    ----------
    columns : dict of str to numpy.ndarray
        Equal-length columns, in order.
    attrs : dict
        Metadata as in a result frame's ``attrs``.
    """

    __slots__ = ("_columns", "attrs")

    def __init__(self, columns: dict, attrs: dict):
        self._columns = columns
        self.attrs = attrs

    def __getitem__(self, name: str) -> np.ndarray:
        return self._columns[name]

    def __contains__(self, name: str) -> bool:
        return name in self._columns

    def __len__(self) -> int:
        return len(self._columns["time"])

    @property
    def columns(self) -> list[str]:
        """Column names, in order."""
        return list(self._columns)

    def to_frame(self) -> pd.DataFrame:
        """The DataFrame :func:`run` returns: ``mode`` categorical, ``attrs`` attached."""
        data = dict(self._columns)
        data["mode"] = pd.Categorical.from_codes(data["mode"], categories=list(MODES))
        df = pd.DataFrame(data)
        df.attrs.update(self.attrs)
        return df


def run(scenario: Scenario, plant: PlantFMU, *, measurement: MeasurementModel | None = None,
        switch_on: str = "x", start_values: Mapping[str, float] | None = None,
        native: bool = True, controller: Callable[..., float] | None = None) -> pd.DataFrame:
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

    Returns
    -------
    pandas.DataFrame
        One row per sample; see the module docstring for ``attrs``.
    """
    if (native and (measurement is None or measurement.ideal) and plant.step_functions.addresses is not None
            and (load_run_law() if controller is None else load_user_law(controller)) is not None):
        # a law with a C translation on an ideal measurement: law and exchange in C
        # between the rows checked in full, as a lockstep batch of one (the same rows,
        # bit for bit)
        from .lockstep import run_lockstep
        return run_lockstep([scenario], [plant], measurements=[measurement], switch_on=switch_on,
                            start_values=[start_values], controller=controller)[0]
    p = prepare_run(scenario, plant, measurement, switch_on, start_values, controller)
    meas, h, n, t, force = p.meas, p.h, p.n, p.t, p.force
    x_d, dx_d, ddx_d, F_d = p.refs

    n_out = len(plant.output_names)
    Y = np.zeros((n + 1, n_out))                       # plant outputs at t_k
    F_c = np.zeros(n + 1)
    status, error, last = RunStatus.OK, None, n
    fns = plant.step_functions                         # locals: no attribute look-up per step
    get, put, step, comp = fns.get, fns.set, fns.step, fns.component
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
    lo, hi = -DIVERGED, DIVERGED                        # locals: no global look-up per step
    terminate_requested = plant.terminate_requested
    # One exchange per sample: set F_c[k], step over [t_k, t_k + h), get the
    # outputs of t_(k+1) into row k + 1 of Y; compiled when possible (fastpath).
    advance = load_advance() if native and fns.addresses is not None else None
    if advance is not None:
        ctx = make_context(plant, F_c, Y, scenario.t0, h)
        ctx_ref = ctypes.byref(ctx)
    k = -1                                              # no row yet
    fault = None
    try:
        row_ptr.value = y_addr
        st = get(comp, vr_out, n_out, row_ptr)          # outputs of t_0
        if st > 1:
            raise FmuCallError(fname[0], st, tl[0], plant.log)
        for k in range(n + 1):
            b = k * n_out
            x, v, Fe = y[b], y[b + 1], y[b + 2]
            if not lo < x < hi:
                fc[k] = math.nan                        # not computed: the run stops here
                status, last = RunStatus.DIVERGED, k
                error, fault = diverged("x", x, tl[k], " m")
                break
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
                status, last = RunStatus.ERROR, k
                error, fault = law_failed(exc, tl[k])
                break
            fc[k] = f                                               # held over [t_k, t_k + h)
            if (v + Fe + f) * 0.0 != 0.0:       # one test: nan or inf in v, F_e or F_c
                stopped = first_non_finite(y[b + 1], y[b + 2], f, tl[k])
                if stopped is not None:
                    status, last = RunStatus.DIVERGED, k
                    error, fault = stopped
                    break
            if k == n:
                break
            if advance is not None:
                st = advance(ctx_ref, k)
                if st > 1:
                    raise plant.exchange_error(ctx.failed, st, tl[k], tl[k + 1])
                continue
            inp[0] = f
            st = put(comp, vr_in, 1, inp)
            if st > 1:
                raise FmuCallError(fname[1], st, tl[k], plant.log)
            t_k.value = tl[k]
            st = step(comp, t_k, hh, 1)
            if terminate_requested(st):
                raise plant.stop_request(tl[k])
            if st > 1:
                raise FmuCallError(fname[2], st, tl[k], plant.log)
            row_ptr.value = y_addr + (k + 1) * row
            st = get(comp, vr_out, n_out, row_ptr)
            if st > 1:
                raise FmuCallError(fname[0], st, tl[k + 1], plant.log)
    except FmuCallError as exc:
        # row k is whole: a failed set/step is at t_k, a failed get is of row k + 1
        # (or of row 0, before any row exists)
        last = k
        status, error, fault = fmu_stopped(exc, fname[3], tl[max(k, 0)])
    if ideal:
        xm_arr = vm_arr = Fm_arr = None
    return result_frame(p, plant, Y, F_c, status, error, last, fault, (xm_arr, vm_arr, Fm_arr))


def simulate(scenario: str | Scenario = "paper-fig2", *, fmu=None, rate: float | None = None,
             t_end: float | None = None, overrides: Mapping[str, Any] | None = None,
             mapping: Mapping[str, str] | None = None, measurement: MeasurementModel | None = None,
             switch_on: str = "x", start_values: Mapping[str, float] | None = None,
             native: bool = True, interface: str | None = None, rtol: float | None = None,
             atol: float | None = None, controller: Callable[..., float] | None = None) -> pd.DataFrame:
    """Co-simulate a scenario against a plant FMU at the controller's fixed rate.

    Parameters
    ----------
    scenario : str or Scenario
        A shipped scenario name (``"paper-fig2"``), a TOML path, or a Scenario.
        An arm scenario (``"planar-press"``, ``"panda-press"``, or a file with an
        ``[arm]`` / ``[robot]`` table) runs on its arm's master
        (:func:`fmu_switch.arm.simulate_arm`, ``simulate_panda``) with ``fmu``,
        ``rate``, ``t_end`` and ``overrides``; its result has the 1-DOF columns
        along the wall normal plus the arm's.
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
    from .arm.kinds import arm_kind
    arm = arm_kind(scenario)
    if arm is not None:      # planar-press, panda-press: the arm's own master, the same law along the normal
        # what the arm's master does not take, as given (None: left at its default; the command
        # line always builds an ideal measurement and empty mappings)
        given = {"mapping": mapping or None, "start_values": start_values or None, "interface": interface,
                 "measurement": None if measurement is None or measurement.ideal else measurement,
                 "rtol": rtol, "atol": atol, "controller": controller,
                 "switch_on": None if switch_on == "x" else switch_on, "native": None if native else native}
        for name, value in given.items():
            if value is not None:
                raise ParameterError(name, value, "left at its default for an arm scenario (its master takes "
                                     "fmu, rate, t_end and overrides; see fmu_switch.arm)")
        return arm.simulate(scenario, overrides=overrides, rate=rate, t_end=t_end, fmu=fmu)
    extra = dict(overrides or {})
    if rate is not None:
        extra["rate"] = rate
    if t_end is not None:
        extra["t_end"] = t_end
    try:
        sc = load_scenario(scenario, overrides=extra)
        step_count(sc.t0, sc.t_end, sc.rate)            # fail before opening the FMU
    except ParameterError as exc:                       # name the keyword the value came in by
        given = {"rate": rate, "t_end": t_end}
        if given.get(exc.name) is not None and exc.where in (None, f"overrides[{exc.name!r}]"):
            raise ParameterError(exc.name, exc.value, exc.allowed, where=f"keyword {exc.name}=") from None
        raise
    path = fmu if fmu is not None else reference_fmu_for(sc)
    with PlantFMU(path, mapping, interface=interface, rtol=rtol, atol=atol) as plant:
        df = run(sc, plant, measurement=measurement, switch_on=switch_on, start_values=start_values,
                 native=native, controller=controller)
    df.attrs["provenance"] = _read_only({**df.attrs["provenance"], "scenario": scenario_provenance(scenario, extra)})
    return df
