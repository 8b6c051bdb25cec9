"""Lockstep batches: N runs of one family advance together, sample by sample.

Runs that share rate, t0 and t_end (a sweep's family: other gains, walls,
wrists) each keep their own FMU instance, references, measurement model and
result; per sample the master evaluates the law once over all runs still
going (:func:`fmu_switch.controller.batch_law`, the same (3a)/(3b) as a single
run) and makes one compiled call that sets, steps and gets every instance
(``fmu_switch_advance_many`` in ``_native/advance.c``). With ideal
measurements and the paper's law, or a law of yours that has a C
translation, the stretches of samples between the rows the master checks in
full run in C, law and exchange (``fmu_switch_run_law``, its law generated
from the same Python: :func:`fmu_switch.fastpath.law_c_source` for
(3a)/(3b), :func:`fmu_switch.fastpath.user_law_c`). Each run's result is
the single-run master's (:func:`fmu_switch.cosim.run`) bit for bit; a run
that fails, asks to stop or diverges stops alone and the others go on.

Where the compiled exchange is not available (no C compiler, or a Model
Exchange plant) the N exchanges of a sample are made from Python, with the
same results.
"""

from __future__ import annotations

import ctypes
import math
import time
from dataclasses import dataclass, replace
from typing import Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from .controller import batch_law
from .pipeline import prepare_run, reference_key, result_frame, sample_times, step_count
from .recording import check_memory, full_record_bytes
from .sample_loop import run_samples
from .errors import FmuCallError, ParameterError
from .fastpath import AdvanceContext, address, load_advance_many, load_run_law, load_user_law, make_context
from .measurement import MeasurementModel
from .params import Scenario
from .plant import PlantFMU
from .status import RunStatus, diverged, first_non_finite, fmu_stopped, law_failed
from .trajectory import sample_trajectories, trajectories_for

__all__ = ["run_lockstep", "simulate_batch", "LockstepBatch", "timing"]

#: seconds of the last :func:`run_lockstep` in its phases: ``prepare`` (references,
#: initialisation), ``loop`` (the samples), ``frames`` (the result tables); and
#: ``law_in_c``: whether its law ran in C between the checked rows
timing: dict = {}


def run_lockstep(scenarios: Sequence[Scenario], plants: Sequence[PlantFMU], *,
                 measurements: Sequence[MeasurementModel | None] | None = None, switch_on: str = "x",
                 start_values: Sequence[Mapping[str, float] | None] | None = None,
                 controller: Callable | None = None, native: bool = True,
                 frames: bool | None = True) -> "list[pd.DataFrame] | LockstepBatch":
    """Co-simulate N scenarios of one family on N open plants, in lockstep.

    Parameters
    ----------
    scenarios : sequence of Scenario
        The runs; all with the same ``rate``, ``t0`` and ``t_end``.
    plants : sequence of PlantFMU
        One open plant per run (instances of the same FMU, or not).
    measurements : sequence of MeasurementModel or None, optional
        What each run's controller sees; default ideal for all.
    switch_on : {"x", "F_e"}
        Contact criterion of the paper's law.
    start_values : sequence of mapping or None, optional
        Each run's own start values (as ``start_values`` of :func:`fmu_switch.cosim.run`).
    controller : callable, optional
        Your own law, called with arrays over the runs still going
        (``law(x, v, F_e, x_d, dx_d, ddx_d, F_d) -> F_c``, numpy operations
        only), in C between the checked rows when it has a translation
        (:func:`fmu_switch.fastpath.user_law_c`); default the paper's
        (3a)/(3b) with each run's gains.
    native : bool
        Use the compiled exchange when available.
    frames : bool or None
        DataFrames; ``False``, the same columns and attrs as
        :class:`~fmu_switch.cosim.RunArrays`; ``None``, the
        :class:`LockstepBatch` itself (a sweep's metrics read its columns).

    Returns
    -------
    list of pandas.DataFrame (or RunArrays), or LockstepBatch
        One result per run, as :func:`fmu_switch.cosim.run` returns it.

    Raises
    ------
    ParameterError
        Runs of different rate or time span, or sequences of different lengths.
    """
    N = len(scenarios)
    if N == 0:
        return []
    if len(plants) != N or (measurements is not None and len(measurements) != N):
        raise ParameterError("plants", len(plants), f"one plant (and measurement model) per run: {N}")
    key = {(s.rate, s.t0, s.t_end) for s in scenarios}
    if len(key) > 1:
        raise ParameterError("scenarios", sorted(key)[:3], "runs of one family: the same rate, t0 and t_end")
    meas = list(measurements) if measurements is not None else [None] * N
    starts = list(start_values) if start_values is not None else [None] * N
    if len(starts) != N:
        raise ParameterError("start_values", len(starts), f"one mapping (or None) per run: {N}")
    # before anything is allocated: a batch that does not fit is refused, with the options that do
    check_memory(full_record_bytes(step_count(scenarios[0].t0, scenarios[0].t_end, scenarios[0].rate),
                                   max(len(p.output_names) for p in plants), runs=N,
                                   measured=any(m is not None and not m.ideal for m in meas)), scenarios[0])
    # per run: references, law (for F_c at t0 and the scalar fallback), the plant initialised
    t_start = time.perf_counter()
    references, time_major = _family_references(scenarios)   # one trajectory per profile and wall estimate
    prep = [prepare_run(s, p, m, switch_on, sv, controller, references)
            for s, p, m, sv in zip(scenarios, plants, meas, starts)]
    return run_prepared(prep, plants, controller=controller, native=native, frames=frames,
                        time_major=time_major, t_start=t_start)


def run_prepared(prep: Sequence, plants: Sequence[PlantFMU], *, controller: Callable | None = None,
                 native: bool = True, frames: bool | None = True, time_major: list | None = None,
                 t_start: float | None = None):
    """The loop of :func:`run_lockstep` over runs already prepared (:func:`fmu_switch.pipeline.prepare_run`).

    Also one window of a long run (:func:`fmu_switch.pipeline.next_window`):
    its rows are the window's, its times the run's; a window that is not the
    run's last stops at its last row without computing it (the next window's
    first).

    Parameters
    ----------
    prep : sequence of PreparedRun
        The runs (or windows), of one family: the same grid.
    plants : sequence of PlantFMU
        Their plants, initialised.
    controller, native, frames
        As in :func:`run_lockstep`.
    time_major : list of numpy.ndarray, optional
        The references as ``(n + 1, N)`` arrays, when sampled so already.
    t_start : float, optional
        When the preparation began (for :data:`timing`).

    Returns
    -------
    list of pandas.DataFrame (or RunArrays), or LockstepBatch
    """
    N = len(prep)
    t_loop = time.perf_counter()
    t_start = t_loop if t_start is None else t_start
    scenarios = [r.scenario for r in prep]
    switch_on, final, k0 = prep[0].switch_on, prep[0].final, prep[0].k0
    n, h = prep[0].n, prep[0].h
    t = prep[0].t
    tl = t.tolist()
    n_out = [len(p.output_names) for p in plants]
    width = max(n_out)
    same_width = len(set(n_out)) == 1
    # each run's own rows, as a single run has them; when all runs have the same
    # outputs, one time-major block: sample k of every run side by side, so that
    # one sample touches one stretch of memory (run-major rows, N write streams,
    # made the exchange of 256 runs 1.3x slower and of 1,024 runs 2x)
    Y_all = np.zeros((n + 1, N, width)) if same_width else None
    Y = [Y_all[:, i, :] for i in range(N)] if same_width else [np.zeros((n + 1, w)) for w in n_out]
    strides = [N * width] * N if same_width else list(n_out)
    Yk = np.zeros((N, 3))
    F_c = np.zeros((n + 1, N))
    if time_major is None and all(r.refs[0] is prep[0].refs[0] for r in prep):
        # one trajectory for every run (a gain family): the same column N times, not N copies
        time_major = [np.broadcast_to(prep[0].refs[i][:, None], (n + 1, N)) for i in range(4)]
    refs = time_major or [np.stack([r.refs[i] for r in prep], axis=1) for i in range(4)]   # (n + 1, N) each
    law = batch_law([s.controller for s in scenarios], switch_on) if controller is None else _array_law(controller)
    measured = np.array([not r.meas.ideal for r in prep])
    # measured x, v, F_e, quanta, delays and noise of non-ideal runs (only when some
    # run has a measurement model: an ideal batch of 1,024 runs would hold 160 MB of zeros)
    if measured.any():
        M = np.zeros((n + 1, 3, N))
        q = np.array([r.meas.encoder_resolution for r in prep])
        delay = np.array([r.meas.delay for r in prep], dtype=int)
        noise = np.stack([r.noise if r.noise is not None else np.zeros(n + 1) for r in prep])
    status = [RunStatus.OK] * N
    error: list = [None] * N
    last = [n if final else n - 1] * N            # a window's last row is the next window's first
    fault: list = [None] * N
    active = np.ones(N, dtype=np.uint8)
    stopped = [0]                             # runs stopped so far (the index of those going is rebuilt then)

    fns = [p.step_functions for p in plants]
    bounds = {float(p.DIVERGED) for p in plants}       # each plant's divergence rule (one per batch)
    if len(bounds) > 1:
        raise ParameterError("plants", sorted(bounds), "plants of one divergence bound (DIVERGED) in a batch")
    limit = bounds.pop()
    many = load_advance_many() if native and all(f.addresses is not None for f in fns) else None
    if many is not None:
        ctxs = (AdvanceContext * N)(*[make_context(p, F_c[:, i], Y[i], prep[i].scenario.t0, h,
                                                   row_stride=strides[i], fc_stride=N, k0=k0)
                                      for i, p in enumerate(plants)])
        st_all = np.zeros(N, dtype=np.int32)
        st_ptr = st_all.ctypes.data_as(ctypes.c_void_p)
        act_ptr = active.ctypes.data_as(ctypes.c_void_p)
        flag = np.zeros(N, dtype=np.uint8)       # the compiled screen of each sample (fastpath)
        flag_ptr = flag.ctypes.data_as(ctypes.c_void_p)
        flagged = ctypes.c_int(0)
        flagged_ref, bound = ctypes.byref(flagged), ctypes.c_double(limit)
    # a law with a C translation on ideal measurements: stretches of samples in C,
    # law and exchange, from the same Python (the paper's (3a)/(3b):
    # fastpath.law_c_source; a user's: fastpath.user_law_c); the master takes
    # over at row 0 and at every flagged row, as before
    run_law = None
    if many is not None and not measured.any():
        if controller is None:
            run_law = load_run_law()
            gains = np.array([[getattr(s.controller, g) for s in scenarios]
                              for g in ("M_a", "k_p", "k_d", "k_f", "b_f")], dtype=float)
        else:
            run_law, gains = load_user_law(controller) or (None, None)
    if run_law is not None:
        ref_ptrs = (ctypes.c_void_p * 4)(*[address(r) for r in refs])
        ref_row = (ctypes.c_int64 * 4)(*[r.strides[0] // r.itemsize for r in refs])
        ref_col = (ctypes.c_int64 * 4)(*[r.strides[1] // r.itemsize for r in refs])
        k_out = ctypes.c_int(0)
        law_args = (gains.ctypes.data_as(ctypes.c_void_p), ref_ptrs, ref_row, ref_col, int(switch_on == "x"),
                    ctypes.byref(k_out))

    def stop(i, k, record):
        """Run i ends at row k: ``record`` is (message, fault) or the FmuCallError that ended it."""
        active[i] = 0
        last[i] = k
        stopped[0] += 1
        if isinstance(record, FmuCallError):         # an FMU call failed, or the FMU asked to stop
            status[i], error[i], fault[i] = fmu_stopped(record, plants[i].function_names[3], tl[max(k, 0)])
        else:
            error[i], fault[i] = record
            status[i] = fault[i].cause

    # outputs of t_0
    for i, f in enumerate(fns):
        st = f.get(f.component, f.vr_out, n_out[i], ctypes.c_void_p(address(Y[i])))
        if st > 1:
            stop(i, -1, FmuCallError(plants[i].function_names[0], st, tl[0], plants[i].log))
    seen = -1

    def exchanged(k, worst):
        """After the compiled exchange of sample k: the runs it stopped or flagged; whether k + 1 needs full checks."""
        if worst > 1:
            for i in np.flatnonzero(active & (st_all > 1)):
                stop(i, k, plants[i].exchange_error(ctxs[i].failed, int(st_all[i]), tl[k], tl[k + 1]))
            st_all[:] = 0
        if not flagged.value:
            return False
        for i in np.flatnonzero(flag == 2):     # F_c[k] not finite: not stepped, ends here
            row = Y[i][k]
            stop(i, k, first_non_finite(float(row[1]), float(row[2]), float(F_c[k, i]), tl[k]))
        again = bool((flag == 1).any())         # a row to check in full at k + 1
        flag[:] = 0
        return again

    # every check of the single-run master at row 0, at the last row and
    # wherever the compiled screen flagged a row; elsewhere the screen has
    # done them (fastpath)
    full_checks = True
    idx = sel = mm = None
    some_measured = False
    ALL_STOPPED = "every run stopped"               # command's stop: the batch has no run going

    def stretch(k):
        """Rows k .. with law and exchange in C (run_law) until a row to check in full, or the last."""
        nonlocal full_checks
        while run_law is not None and not full_checks and k < n and active.any():
            flagged.value = 0
            worst = run_law(ctxs, N, k, n, act_ptr, st_ptr, flag_ptr, bound, flagged_ref, *law_args)
            k = k_out.value
            if k >= n:
                return n, None                          # the last row goes on as the master's own
            # its exchange stopped or flagged a run at sample k: k + 1 is checked in full when flagged
            full_checks = exchanged(k, worst)
            k += 1
        return k, None

    def command(k):
        """Row k of every run going: the single-run master's checks, measurement and law, over the runs."""
        nonlocal seen, idx, sel, mm, some_measured
        if seen != stopped[0]:                             # a run stopped: the others go on
            seen = stopped[0]
            idx = np.flatnonzero(active)
            if idx.size == 0:
                return ALL_STOPPED
            sel = slice(None) if idx.size == N else idx    # views while every run is going
            mm = measured[sel]
            some_measured = bool(mm.any())
        if same_width:
            x, v, Fe = Y_all[k, sel, 0], Y_all[k, sel, 1], Y_all[k, sel, 2]
        else:
            for i in idx:                            # gather row k from each run's own rows
                Yk[i] = Y[i][k, :3]
            x, v, Fe = Yk[idx, 0], Yk[idx, 1], Yk[idx, 2]
        run_idx, run_sel, run_mm = idx, sel, mm
        if full_checks:
            bad = ~((-limit < x) & (x < limit))
            if bad.any():
                for j in np.flatnonzero(bad):
                    i = idx[j]
                    F_c[k, i] = math.nan
                    stop(i, k, diverged("x", float(x[j]), tl[k], " m"))
                keep = ~bad
                run_idx, x, v, Fe = idx[keep], x[keep], v[keep], Fe[keep]
                run_sel, run_mm = run_idx, mm[keep]
                if run_idx.size == 0:
                    return ALL_STOPPED
        xs, vs, Fs = x, v, Fe
        if some_measured:                             # quantisation, differences, noise, delay per run
            ri = run_idx
            with np.errstate(invalid="ignore", divide="ignore"):
                qi = q[ri]
                # + 0.0: the single run's round() gives the integer 0 where np.round gives -0.0
                xm = np.where(qi > 0.0, qi * (np.round(x / qi) + 0.0), x)
                prev = M[k - 1, 0, ri] if k > 0 else x
                vm = np.where((qi == 0.0) | (k == 0), v, (xm - prev) / h)
            Fm = Fe + noise[ri, k]
            M[k, 0, ri[run_mm]], M[k, 1, ri[run_mm]], M[k, 2, ri[run_mm]] = xm[run_mm], vm[run_mm], Fm[run_mm]
            jd = np.where(k >= delay[ri], k - delay[ri], 0)
            xs = np.where(run_mm, M[jd, 0, ri], x)
            vs = np.where(run_mm, M[jd, 1, ri], v)
            Fs = np.where(run_mm, M[jd, 2, ri], Fe)
        refs_k = [r[k, run_sel] for r in refs]
        f = None
        if controller is None or run_idx.size > 1:
            try:
                f = law(run_sel, xs, vs, Fs, *refs_k)
            except Exception:
                pass
        if f is None:
            # a user's law that raised over the runs, or for one run: each run alone, called
            # with floats as the single-run master calls it (numpy scalars warn and may raise
            # under np.seterr where floats do not)
            f = np.empty(run_idx.size)
            for j, i in enumerate(run_idx):
                try:
                    f[j] = float(prep[i].force(float(xs[j]), float(vs[j]), float(Fs[j]),
                                               *(float(r[j]) for r in refs_k)))
                except Exception as exc:
                    f[j] = math.nan
                    stop(i, k, law_failed(exc, tl[k]))
        F_c[k, run_sel] = f
        if full_checks or many is None or k == n:
            # as the single-run master: the test on what the law saw, the fault from the plant's values
            nonfinite = ~np.isfinite(vs + Fs + f)
            for j in (np.flatnonzero(nonfinite) if nonfinite.any() else ()):
                i = run_idx[j]
                if not active[i]:
                    continue
                found = first_non_finite(float(v[j]), float(Fe[j]), float(f[j]), tl[k])
                if found is not None:
                    stop(i, k, found)
        return None

    def step(k):
        """Every run going steps from t_k: one compiled call, or the Python exchange run by run."""
        nonlocal full_checks
        if many is not None:
            flagged.value = 0
            full_checks = exchanged(k, many(ctxs, N, k, act_ptr, st_ptr, flag_ptr, bound, flagged_ref))
            return
        for i in np.flatnonzero(active):
            _python_exchange(i, k, F_c, Y, n_out, strides, fns[i], plants[i], tl, h, stop)

    run_samples(n, command, step, final=final, stretch=stretch)
    t_frames = time.perf_counter()
    batch = LockstepBatch(prep, list(plants), t, Y, Y_all, F_c, refs, M if measured.any() else None, measured,
                          status, error, last, fault)
    results = batch if frames is None else batch.results(frames)
    timing.update(prepare=t_loop - t_start, loop=t_frames - t_loop, frames=time.perf_counter() - t_frames,
                  runs=N, steps=n, law_in_c=run_law is not None)
    return results


@dataclass
class LockstepBatch:
    """A finished lockstep batch, its rows where the loop wrote them (what ``frames=None`` returns).

    For code that reads a few columns of every run (a sweep's metrics,
    :func:`fmu_switch.sweep.worker.evaluate_batch`): :meth:`column` is a
    ``(n + 1, N)`` array over the runs, without copying each run's rows out
    of the batch; :meth:`result` and :meth:`results` give the runs' results
    as :func:`run_lockstep` returns them.

    Attributes
    ----------
    time : numpy.ndarray
        Sample times ``(n + 1,)`` [s].
    status, error, last : list
        Per run: how it ended, its message, the index of its last row.
    """

    prep: list
    plants: list
    time: np.ndarray
    Y: list                        # each run's output rows (views into Y_all when all have the same outputs)
    Y_all: np.ndarray | None       # (n + 1, N, outputs): sample k of every run side by side
    F_c: np.ndarray                # (n + 1, N)
    refs: list                     # x_d, dx_d, ddx_d, F_d: (n + 1, N) each (a broadcast for one trajectory)
    M: np.ndarray | None           # measured x, v, F_e: (n + 1, 3, N), when some run has a measurement model
    measured: np.ndarray
    status: list
    error: list
    last: list
    fault: list

    def __len__(self) -> int:
        return len(self.prep)

    @property
    def output_names(self) -> list[str] | None:
        """The plants' output names when every run has the same (then :meth:`column` serves them), else None."""
        names = {tuple(p.output_names) for p in self.plants}
        return list(next(iter(names))) if self.Y_all is not None and len(names) == 1 else None

    def column(self, name: str) -> np.ndarray:
        """``(n + 1, N)``: a plant output (all runs with the same outputs), F_c or a reference, over the runs."""
        if name in ("x_d", "dx_d", "ddx_d", "F_d"):
            return self.refs[("x_d", "dx_d", "ddx_d", "F_d").index(name)]
        if name == "F_c":
            return self.F_c
        names = self.output_names
        if names is None or name not in names:
            raise KeyError(f"{name!r}: not a column of every run of this batch")
        return self.Y_all[:, :, names.index(name)]

    def result(self, i: int, frame: bool = True):
        """Run ``i``'s result, as :func:`fmu_switch.cosim.run` returns it (columns are views into the batch)."""
        ms = tuple(self.M[:, :, i].T) if self.measured[i] else (None, None, None)
        return result_frame(self.prep[i], self.plants[i], self.Y[i], self.F_c[:, i], self.status[i],
                            self.error[i], self.last[i], self.fault[i], ms, frame=frame)

    def results(self, frame: bool = True) -> list:
        """Every run's result, each column one contiguous copy.

        A run's columns in the time-major block are strided by the whole
        batch, and every read of them (the frame, the metrics) would touch one
        cache line per sample; so they are copied run-major once, in blocks.
        """
        N = len(self.prep)
        if N == 1:                  # one run's columns are contiguous already: no copy (a long single run)
            return [self.result(0, frame)]
        Y = list(by_run(self.Y_all)) if self.Y_all is not None else self.Y
        F_runs = by_run(self.F_c)
        M_runs = by_run(self.M.transpose(0, 2, 1)) if self.M is not None else None
        refs = [None if r.strides[1] == 0 else by_run(r) for r in self.refs]   # a broadcast: the run's own
        out = []
        for i in range(N):
            ms = tuple(M_runs[i].T) if self.measured[i] else (None, None, None)
            own = tuple(np.ascontiguousarray(self.prep[i].refs[j]) if r is None else r[i]
                        for j, r in enumerate(refs))
            out.append(result_frame(replace(self.prep[i], refs=own), self.plants[i], Y[i], F_runs[i],
                                    self.status[i], self.error[i], self.last[i], self.fault[i], ms, frame=frame))
        return out


def by_run(a: np.ndarray, block: int = 512) -> np.ndarray:
    """A time-major array ``(n, N, ...)`` as a run-major copy ``(N, n, ...)``.

    In blocks of samples that stay in cache: numpy's plain transposing
    copy of a batch's results walked the whole array once per run (1.5-3x
    slower on 250 runs of 8,001 samples).

    Parameters
    ----------
    a : numpy.ndarray
        Samples on axis 0, runs on axis 1.
    block : int
        Samples copied at a time.
    """
    out = np.empty((a.shape[1], a.shape[0], *a.shape[2:]))
    for j in range(0, a.shape[0], block):
        out[:, j:j + block] = a[j:j + block].swapaxes(0, 1)
    return out


def _family_references(scenarios) -> tuple:
    """The batch's references, sampled at once (:func:`fmu_switch.trajectory.sample_trajectories`).

    Returns ``(references, time_major)``: the references keyed as
    :func:`fmu_switch.cosim.prepare_run` looks them up (columns of the
    sampled arrays), and the sampled
    ``(n + 1, N)`` arrays when every run has its own trajectory, in order (the
    loop's layout), else None. A run whose profile is invalid is left out, so
    that its own preparation reports it.
    """
    keys = [reference_key(s) for s in scenarios]
    first = {}
    for key, s in zip(keys, scenarios):
        first.setdefault(key, s)
    built = trajectories_for(list(first.values()))          # each profile's family at once
    found = {k: tr for k, tr in zip(first, built) if not isinstance(tr, Exception)}
    if not found:
        return {}, None
    sampled = sample_trajectories(list(found.values()), sample_times(scenarios[0])[2])
    # views, not copies: a run's columns are copied run-major only when its result is built
    references = {key: (traj, tuple(a[:, j] for a in sampled)) for j, (key, traj) in enumerate(found.items())}
    return references, (list(sampled) if list(found) == keys else None)


def _array_law(controller):
    """A user's law over the running runs: one float per run, or it raises (and each run is re-evaluated alone)."""
    def law(idx, *args):
        f = np.asarray(controller(*args))
        if f.dtype.kind not in "fiu":
            raise TypeError(f"the law returned {f.dtype} values, not numbers")
        return np.array(np.broadcast_to(f.astype(float), args[0].shape))
    return law


def _python_exchange(i, k, F_c, Y, n_out, strides, fn, plant, tl, h, stop) -> None:
    fname = plant.function_names
    fn.inp[0] = F_c[k, i]
    st = fn.set(fn.component, fn.vr_in, 1, fn.inp)
    if st > 1:
        return stop(i, k, FmuCallError(fname[1], st, tl[k], plant.log))
    st = fn.step(fn.component, ctypes.c_double(tl[k]), ctypes.c_double(h), 1)
    if plant.terminate_requested(st):
        return stop(i, k, plant.stop_request(tl[k]))
    if st > 1:
        return stop(i, k, FmuCallError(fname[2], st, tl[k], plant.log))
    row = ctypes.c_void_p(address(Y[i]) + (k + 1) * 8 * strides[i])
    st = fn.get(fn.component, fn.vr_out, n_out[i], row)
    if st > 1:
        stop(i, k, FmuCallError(fname[0], st, tl[k + 1], plant.log))


def simulate_batch(scenarios: Sequence[Scenario], fmu=None, *, mapping: Mapping[str, str] | None = None,
                   measurements=None, switch_on: str = "x", controller: Callable | None = None,
                   native: bool = True) -> list[pd.DataFrame]:
    """Open one plant per run and co-simulate the batch in lockstep (:func:`run_lockstep`).

    Parameters
    ----------
    scenarios : sequence of Scenario
        The runs, of one family (same rate, t0, t_end).
    fmu : str or Path, optional
        The plant FMU; default the reference FMU of the first scenario.
    mapping : mapping, optional
        Our names -> the FMU's.
    measurements : sequence of MeasurementModel or None, optional
        Per run.
    switch_on : {"x", "F_e"}
        Contact criterion.
    controller : callable, optional
        Your own law, called with arrays.
    native : bool
        Use the compiled exchange when available.

    Returns
    -------
    list of pandas.DataFrame
    """
    from .interface import reference_fmu_for
    if len(scenarios) == 0:
        return []
    path = fmu if fmu is not None else reference_fmu_for(scenarios[0])
    plants = PlantFMU.instances(path, len(scenarios), mapping)
    try:
        return run_lockstep(scenarios, plants, measurements=measurements, switch_on=switch_on,
                            controller=controller, native=native)
    finally:
        for p in reversed(plants):            # the first owns the extraction folder
            p.close()
