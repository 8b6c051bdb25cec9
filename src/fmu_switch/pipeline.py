"""What every run of the master shares: its samples, its preparation and its result.

A run is three steps (the pipeline :func:`fmu_switch.cosim.run` and the
lockstep batches of :mod:`fmu_switch.lockstep` both follow):

1. **prepare** (:func:`prepare_run`): the time grid of the run
   (:func:`sample_times`: row k at ``t_k = t0 + k h`` from an integer
   counter, never accumulated), the reference (4)/(5) sampled on it, the
   plant initialised with the scenario's parameters and initial state, the
   law checked, the result buffers allocated;
2. **loop**: one fixed-rate sample loop, in :mod:`fmu_switch.cosim` (one run)
   or :mod:`fmu_switch.lockstep` (N runs in step), each with its C stretch;
3. **result** (:func:`result_frame`): the columns, units, status, fault and
   provenance of the run, as :class:`RunArrays` or a DataFrame.

Kept apart from the loops so that both import it and neither imports the other's internals.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np
import pandas as pd

from .controller import SwitchedController
from .errors import FmuSwitchWarning, ParameterError
from .interface import (MEASURED, MODES, SIGNAL_UNITS, WRIST_OUTPUTS, initial_outputs, plant_start_values)
from .measurement import MeasurementModel
from .params import Scenario, wall_estimates
from .plant import PlantFMU
from .provenance import LAW_REFERENCE, fmu_provenance, law_provenance, package_version
from .status import RunStatus, diverged
from .trajectory import trajectory_for


__all__ = ["UNITS", "DIVERGED", "MAX_STEPS", "whole_periods", "step_count", "PreparedRun", "sample_times", "reference_key",
           "prepare_run", "next_window", "result_frame", "RunArrays"]

#: units of the result columns (the plant contract's table)
UNITS = SIGNAL_UNITS
#: a position beyond this is a diverged run [m] (the 1-DOF plant's rule, PlantFMU.DIVERGED)
DIVERGED = PlantFMU.DIVERGED
#: most samples of one run (1e8 samples of x, v, F_e, F_c, ... take about 10 GB)
MAX_STEPS = 100_000_000


def whole_periods(periods: float) -> int:
    """``periods`` as an integer >= 1 when it is one to 1e-9 relative, else 0.

    The one test of "a whole number of controller periods": a run's length
    (:func:`step_count`), a recording interval (:func:`fmu_switch.recording.record_every`).

    Parameters
    ----------
    periods : float
        A duration times the rate.

    Returns
    -------
    int
    """
    if not math.isfinite(periods):
        return 0
    n = int(round(periods))
    return n if n >= 1 and abs(periods - n) <= 1e-9 * max(1.0, periods) else 0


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
    n = whole_periods(n_float)
    if n == 0:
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
    """A run set up: the law, the sampled references, the plant initialised (:func:`prepare_run`).

    Attributes
    ----------
    scenario : Scenario
        The run's parameters.
    meas : MeasurementModel
        What the law sees of the plant's outputs.
    ctrl : SwitchedController
        The paper's law (3a)/(3b) with the scenario's gains.
    traj : Trajectory
        The reference (4)/(5).
    h : float
        Sample period [s].
    n : int
        Number of steps (rows ``0 .. n``).
    t : numpy.ndarray
        Sample times ``t0 + k h``.
    refs : tuple of numpy.ndarray
        ``x_d, dx_d, ddx_d, F_d`` at the samples.
    force : callable
        The law as the loop calls it.
    controller : callable or None
        A user's law, or None for the paper's.
    switch_on : str
        The contact criterion, ``"x"`` or ``"F_e"``.
    skipped : list
        Scenario parameters the FMU does not have.
    noise : numpy.ndarray or None
        The force noise of every sample, drawn once.
    k0 : int
        The run's sample at row 0: 0, or the first sample of a window of a
        long run (:func:`next_window`); ``t``, ``refs`` and ``n`` are the window's.
    final : bool
        Whether the last row is the run's last; a window's last row is the
        next window's first, measured here but not computed.
    """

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
    k0: int = 0
    final: bool = True


def sample_times(scenario: Scenario, rows: int | None = None, first: int = 0) -> tuple[float, int, np.ndarray]:
    """``(h, n, t)``: the period, the number of steps and the sample times ``t_k = t0 + k h``.

    An integer counter, never an accumulated sum (the sampling convention).

    Parameters
    ----------
    scenario : Scenario
        Its ``rate``, ``t0`` and ``t_end``.
    rows : int, optional
        A window of a long run only: at most ``rows`` steps from sample ``first``.
    first : int
        The run's sample the window starts at (``t`` is then ``t_first ..``, ``n`` its steps).
    """
    h = 1.0 / scenario.rate
    n = step_count(scenario.t0, scenario.t_end, scenario.rate) - first
    n = n if rows is None else min(n, rows)
    return h, n, scenario.t0 + np.arange(first, first + n + 1) * h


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
                references: dict | None = None, rows: int | None = None) -> PreparedRun:
    """Everything before the first sample: references, law, F_c at t0, the plant initialised.

    Shared by :func:`fmu_switch.cosim.run` and :mod:`fmu_switch.lockstep` (not public API).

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
    rows : int, optional
        Prepare the first window of a long run: rows ``0 .. rows`` only (the
        next come from :func:`next_window`); default the whole run.

    Returns
    -------
    PreparedRun
    """
    meas = measurement or MeasurementModel()
    ctrl = SwitchedController.from_params(scenario.controller, switch_on)
    h, n, t = sample_times(scenario, rows)
    final = rows is None or rows >= step_count(scenario.t0, scenario.t_end, scenario.rate)
    if not final:
        references = None              # keyed by the whole grid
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
                       switch_on, skipped, noise, 0, final)


def next_window(p: PreparedRun, rows: int) -> PreparedRun:
    """The window of a long run after ``p``: it starts at ``p``'s last row, for ``rows`` more.

    The plant is not touched (it goes on from where ``p``'s window left it);
    the time grid and the references are those of the whole run at these
    samples, bit for bit (``t0 + k h`` with the run's k; the reference is
    evaluated sample by sample).

    Parameters
    ----------
    p : PreparedRun
        The window before (not the last).
    rows : int
        Samples the new window advances (it ends early at the run's end).

    Returns
    -------
    PreparedRun
    """
    if p.final:
        raise ValueError("the run's last window has no next")
    k0 = p.k0 + p.n
    _, n, t = sample_times(p.scenario, rows, first=k0)
    final = k0 + n == step_count(p.scenario.t0, p.scenario.t_end, p.scenario.rate)
    return replace(p, n=n, t=t, refs=tuple(p.traj(t)), k0=k0, final=final)


class _ReadOnlyDict(dict):
    """A dict of a result's ``attrs`` that pandas need not copy.

    pandas deep-copies ``attrs`` into every column and slice taken from a
    frame; a run's metadata (parameters, units, windows) made that 10x the
    cost of reading the column. Read-only, so sharing it is safe; still a
    dict, so ``json.dumps`` and ``==`` work as before.
    """

    def __deepcopy__(self, memo):
        return self

    def __reduce__(self):               # pickled by value (pickle's default fills it item by item)
        return (_ReadOnlyDict, (dict(self),))

    def _refuse(self, *args, **kwargs):
        raise TypeError("a result's attrs entries are read-only; copy them with dict(...) to change them")

    __setitem__ = __delitem__ = update = pop = popitem = clear = setdefault = _refuse


class _ReadOnlyList(list):
    """A list of a result's ``attrs`` (see :class:`_ReadOnlyDict`)."""

    def __deepcopy__(self, memo):
        return self

    def __reduce__(self):
        return (_ReadOnlyList, (list(self),))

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

    Shared by :func:`fmu_switch.cosim.run` and :mod:`fmu_switch.lockstep` (not public API):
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


_MODE_DTYPE = pd.CategoricalDtype(list(MODES))


class RunArrays:
    """A run's result as plain numpy columns: what a DataFrame holds, without pandas.

    For code that reads a few columns of many runs (a sweep's metrics:
    :func:`fmu_switch.metrics.run_metrics` takes either); ``run["x"]`` is a
    numpy array, ``run.attrs`` the frame's attrs, :meth:`to_frame` the
    DataFrame :func:`fmu_switch.cosim.run` returns. ``mode`` holds the codes of :data:`MODES`.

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
        """The DataFrame :func:`fmu_switch.cosim.run` returns: ``mode`` categorical, ``attrs`` attached."""
        data = dict(self._columns)
        data["mode"] = pd.Categorical.from_codes(data["mode"], dtype=_MODE_DTYPE)
        df = pd.DataFrame(data)
        df.attrs.update(self.attrs)
        return df
