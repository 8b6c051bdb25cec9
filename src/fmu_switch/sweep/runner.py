"""Running a sweep on Dask: plan, skip what is stored, submit batches, store results.

Execution: :func:`run_sweep` expands the file into runs, writes the plan to
the store, skips the runs already there, and submits the rest in batches to
a Dask cluster: a local ``distributed`` cluster with one single-threaded
worker process per core, or an existing scheduler. The FMU's bytes are
scattered to every worker once; each worker thread opens the FMU once and
reuses it for all its runs (:func:`worker_plant_loads` counts the openings).
"""

from __future__ import annotations

import hashlib
import math
import os
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

if sys.version_info >= (3, 11):
    pass
else:  # pragma: no cover
    pass


from ..errors import ParameterError, SweepFileError
from ..params import Scenario
from ..status import RunStatus
from .spec import RunSpec, SweepSpec, load_sweep
from .store import ResultStore
from .worker import run_batch, run_id

__all__ = ["SweepSummary", "SweepEstimate", "estimate", "plan_runs", "run_sweep",
           "RUN_STEP_SECONDS", "STORE_BYTES_PER_RUN"]

#: wall time per run-step per worker, all included (set-up, metrics, storing): the 1,000-run
#: wrist sweep (8.0e6 run-steps) took 1.5-2.6 s on 2 workers of this 2-core machine
#: (docs/sweeps.md), 0.38-0.65 µs; the estimate takes the slow end
RUN_STEP_SECONDS = 0.65e-6
#: bytes of results.sqlite per stored run: 950 kB for the 1,000-run wrist sweep
STORE_BYTES_PER_RUN = 1_000
_STORE_FIXED_BYTES = 64 * 1024


@dataclass(frozen=True)
class SweepEstimate:
    """What a sweep will cost, before it starts (``fmu-switch sweep --dry-run``).

    Attributes
    ----------
    runs : int
        Runs planned.
    steps_per_run : int
        Controller periods of the longest run (the base scenario's, or the largest
        swept ``rate`` x ``t_end``).
    workers : int
        Worker processes the estimate assumes.
    seconds : float
        Estimated wall time of the runs (:data:`RUN_STEP_SECONDS` per run-step and worker).
    store_bytes : int
        Estimated size of ``results.sqlite`` (:data:`STORE_BYTES_PER_RUN` a run).
    free_bytes : int or None
        Free disk where the store goes (None: not known).
    """

    runs: int
    steps_per_run: int
    workers: int
    seconds: float
    store_bytes: int
    free_bytes: int | None

    def text(self) -> str:
        """One line: runs, steps, time and store size against the free disk."""
        free = "" if self.free_bytes is None else f" of {self.free_bytes / 1e9:.3g} GB free"
        return (f"{self.runs:,} runs of up to {self.steps_per_run:,} steps; estimated "
                f"{_duration(self.seconds)} on {self.workers} worker{'s' if self.workers != 1 else ''} "
                f"(at {RUN_STEP_SECONDS * 1e6:.2g} us a run-step and worker, this machine's) and a store "
                f"of about {self.store_bytes / 1e6:.3g} MB{free}")


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.3g} s"
    if seconds < 7200:
        return f"{seconds / 60:.3g} min"
    return f"{seconds / 3600:.3g} h"


def _free_bytes(out: str | Path) -> int | None:
    import shutil
    p = Path(out).absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    try:
        return shutil.disk_usage(p).free
    except OSError:   # pragma: no cover - an unreadable mount
        return None


def estimate(spec: SweepSpec, workers: int | None = None, out: str | Path | None = None) -> SweepEstimate:
    """Run count, time and store size of a sweep, without running or writing anything.

    Parameters
    ----------
    spec : SweepSpec
        The sweep.
    workers : int, optional
        Worker processes; default one per core.
    out : str or Path, optional
        The output folder, for the free disk there (and the store already in it).

    Returns
    -------
    SweepEstimate
    """
    from ..cosim import step_count
    sc = spec.scenario

    def largest(name, default):
        if name in spec.grid:
            return max(spec.grid[name])
        if name in spec.random:
            return spec.random[name][1]
        return default
    rate, t_end = largest("rate", sc.rate), largest("t_end", sc.t_end)
    steps = step_count(sc.t0, t_end, rate)
    n_workers = int(workers or os.cpu_count() or 1)
    runs = len(spec)
    store = _STORE_FIXED_BYTES + STORE_BYTES_PER_RUN * runs
    free = None
    if out is not None:
        free = _free_bytes(out)
        existing = Path(out) / "results.sqlite"
        if existing.is_file():
            store = max(store - existing.stat().st_size, 0)
    return SweepEstimate(runs, steps, n_workers, runs * steps * RUN_STEP_SECONDS / n_workers, store, free)

# --------------------------------------------------------------------------

@dataclass
class SweepSummary:
    """What :func:`run_sweep` did.

    Attributes
    ----------
    planned : int
        Runs in the sweep.
    skipped : int
        Already in the store.
    done, failed : int
        Finished in this session, and how many of them failed.
    wall : float
        Seconds from the first submission to the last result [s].
    workers : int
        Worker threads used.
    store : Path
        The result store.
    """

    planned: int
    skipped: int
    done: int = 0
    failed: int = 0
    wall: float = 0.0
    workers: int = 0
    store: Path | None = None
    batches: int = 0

    @property
    def rate(self) -> float:
        """Runs per second in this session."""
        return self.done / self.wall if self.wall > 0 else float("nan")


class _Progress:
    """One status line on stderr: done/total, failed, rate, ETA."""

    def __init__(self, total: int, stream=None, enabled: bool = True):
        self.total, self.stream, self.enabled = total, stream or sys.stderr, enabled
        self.t0 = time.perf_counter()
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self._last = 0.0

    def update(self, done: int, failed: int, final: bool = False) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if not final and not self.tty and now - self._last < 2.0:
            return
        self._last = now
        el = now - self.t0
        rate = done / el if el > 0 else 0.0
        eta = (self.total - done) / rate if rate > 0 else float("nan")
        width = 30
        fill = int(width * done / self.total) if self.total else width
        line = (f"[{'#' * fill}{'.' * (width - fill)}] {done}/{self.total} done, {failed} failed, "
                f"{rate:.1f} runs/s, {el:.0f} s" + ("" if final or math.isnan(eta) else f", ETA {eta:.0f} s"))
        self.stream.write(("\r" + line) if self.tty else (line + "\n"))
        if final and self.tty:
            self.stream.write("\n")
        self.stream.flush()


def _fmu_payloads(spec: SweepSpec, runs_scen: Sequence[Scenario]) -> tuple[dict, list[str]]:
    """The FMU of each run as ``digest -> payload``, and each run's digest."""
    from ..arm.kinds import arm_kind
    from ..interface import reference_fmu, reference_fmu_name
    paths: dict[str, Path] = {}
    if spec.fmu is not None:
        paths["user"] = spec.fmu
    keys = []
    for sc in runs_scen:
        if spec.fmu is not None:
            keys.append("user")
        else:
            arm = arm_kind(sc)
            name = f"arm:{arm.name}" if arm else reference_fmu_name(sc)
            if name not in paths:
                paths[name] = arm.fmu() if arm else reference_fmu(name)
            keys.append(name)
    payloads, digest_of = {}, {}
    for k, p in paths.items():
        data = Path(p).read_bytes()
        d = hashlib.sha256(data).hexdigest()
        digest_of[k] = d
        payloads[d] = {"digest": d, "name": Path(p).name, "data": data, "mapping": {}}
    return payloads, [digest_of[k] for k in keys]


def plan_runs(spec: SweepSpec) -> tuple[list[RunSpec], dict]:
    """Expand a sweep into :class:`RunSpec` (duplicates merged) and its FMU payloads.

    Parameters
    ----------
    spec : SweepSpec
        The sweep.

    Returns
    -------
    (list of RunSpec, dict)
        The runs in order, and ``digest -> {"digest", "name", "data", "mapping"}``.
    """
    points = spec.points()
    scens = [spec.scenario_for(p) for p in points]
    payloads, digests = _fmu_payloads(spec, scens)
    runs, seen = [], set()
    for p, sc, d in zip(points, scens, digests):
        rid = run_id(sc, d, spec.switch_on, controller=spec.controller)
        if rid in seen:
            continue
        seen.add(rid)
        runs.append(RunSpec(len(runs), rid, p, d))
    return runs, payloads


def _auto_batch(pending: int, threads: int) -> int:
    # ~4 tasks per worker thread keeps every worker busy to the end; up to 128
    # runs a task, because a task's runs of one family advance in lockstep
    # (fmu_switch.lockstep): the larger the batch, the less Python per run-step
    return max(1, min(128, math.ceil(pending / (4 * max(threads, 1)))))


def run_sweep(spec: SweepSpec | str | Path, out: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, client=None, batch: int | None = None,
              retry_failed: bool = False, progress: bool = True, stream=None) -> SweepSummary:
    """Run a sweep on Dask, storing each batch of runs as it finishes.

    Parameters
    ----------
    spec : SweepSpec, str or Path
        The sweep, or its file.
    out : str or Path
        Output folder (the store is ``OUT/results.sqlite``).
    workers : int, optional
        Worker processes of the local cluster; default one per core.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:8786``) instead
        of a local cluster. Workers need fmu_switch installed; the FMU is sent.
    client : distributed.Client, optional
        Use this client (tests, notebooks); neither cluster is started.
    batch : int, optional
        Runs per task; default the sweep file's ``batch`` or automatic.
    retry_failed : bool
        Run again the stored runs whose status is ``"error"`` (an exception).
    progress : bool
        Show the progress line on ``stream``.
    stream : file, optional
        Where the progress line goes; default stderr.

    Returns
    -------
    SweepSummary

    Raises
    ------
    SweepFileError, ParameterError
        Bad sweep file or arguments, or a store larger than the free disk
        (:func:`estimate`), before anything runs or is written.
    """
    if not isinstance(spec, SweepSpec):
        spec = load_sweep(spec)
    if workers is not None and (isinstance(workers, bool) or int(workers) != workers or workers < 1):
        raise ParameterError("workers", workers, "an integer >= 1")
    if batch is not None and (int(batch) != batch or batch < 1):
        raise ParameterError("batch", batch, "an integer >= 1")
    if scheduler is not None and workers is not None:
        raise ParameterError("workers", workers, "not given together with a scheduler "
                             "(the existing cluster has its own workers)")
    est = estimate(spec, workers, out)
    if est.free_bytes is not None and est.store_bytes > est.free_bytes:
        raise SweepFileError(f"{spec.source}: the store of {est.runs:,} runs needs about "
                             f"{est.store_bytes / 1e6:.3g} MB and {Path(out)} has "
                             f"{est.free_bytes / 1e6:.3g} MB free; free disk, another --out, or a "
                             f"smaller sweep (nothing was written)")
    runs, payloads = plan_runs(spec)
    store = ResultStore(out)
    try:
        store.write_plan(spec, runs)
        done_ids = store.finished_ids(include_failed=not retry_failed)
        pending = [r for r in runs if r.run_id not in done_ids]
        summary = SweepSummary(planned=len(runs), skipped=len(runs) - len(pending), store=store.path)
        if not pending:
            return summary
        own = None
        try:
            if client is None:
                client, own = _start_client(workers, scheduler)
            summary.workers = sum(client.nthreads().values())
            n = batch or spec.batch or _auto_batch(len(pending), summary.workers)
            _execute(spec, pending, payloads, client, n, store, summary,
                     _Progress(len(pending), stream, progress))
        finally:
            if own is not None:
                for c in own:
                    try:
                        c.close()
                    except Exception:  # pragma: no cover - closing on the way out
                        pass
        return summary
    finally:
        store.close()


def worker_settings():
    """The Dask configuration of the sweep's own local cluster (a context manager).

    Dask's statistical profiler takes every worker's stack each 10 ms; each
    sample takes the GIL from a lockstep batch's Python loop, and when every
    core has a busy worker the hand-over waits for a core. Without it a
    1,000-run fig5 sweep's tasks take 0.9x as long on 2 workers
    (``bench/bench_worker_settings.py``); the dashboard's profile page stays
    empty. A cluster of your own (``--scheduler``) keeps its settings: set
    ``DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False`` for its workers to
    the same effect.
    """
    import dask
    return dask.config.set({"distributed.worker.profile.enabled": False})


def _start_client(workers, scheduler):
    import logging
    from distributed import Client, LocalCluster
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise ParameterError("scheduler", scheduler,
                                 f"the address of a running Dask scheduler ({exc})") from None
        return client, [client]
    n = workers or os.cpu_count() or 1
    with worker_settings():
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.ERROR,
                               local_directory=tempfile.gettempdir())
    client = Client(cluster)
    return client, [client, cluster]


def _warm() -> None:
    """Import the modules a run needs and load the compiled exchange (on a worker, before the clock starts)."""
    import fmpy  # noqa: F401  (imported by the first plant otherwise: 0.04 s of the first task)
    from .. import cosim, lockstep, metrics, stability  # noqa: F401
    from ..fastpath import load_advance_many
    load_advance_many()


def _execute(spec, pending, payloads, client, n, store, summary, bar) -> None:
    from distributed import as_completed
    client.run(_warm)
    fmu_futures = {d: client.scatter(p, broadcast=True, hash=False) for d, p in payloads.items()
                   if any(r.fmu == d for r in pending)}
    by_fmu: dict[str, list[RunSpec]] = {}
    for r in pending:
        by_fmu.setdefault(r.fmu, []).append(r)
    base = spec.scenario
    what = {}

    def submit(batch_runs):
        d = batch_runs[0].fmu
        fut = client.submit(run_batch, base, [(r.run_id, r.params) for r in batch_runs],
                            fmu_futures[d], spec.switch_on, spec.controller, pure=False)
        what[fut.key] = batch_runs
        summary.batches += 1
        return fut

    futures = [submit(rs[i:i + n]) for rs in by_fmu.values() for i in range(0, len(rs), n)]
    t0 = bar.t0 = time.perf_counter()      # one clock for the progress line and the summary
    queue = as_completed(futures)
    for fut in queue:
        batch_runs = what.pop(fut.key)
        try:
            records = fut.result()
        except Exception as exc:  # the task itself died (e.g. a worker crashed in the FMU)
            if len(batch_runs) > 1:  # find the culprit: run the batch one by one
                for r in batch_runs:
                    queue.add(submit([r]))
                continue
            records = [{"run_id": batch_runs[0].run_id, "params": batch_runs[0].params,
                        "result": {"status": RunStatus.ERROR.value,
                                   "error": f"task failed: {type(exc).__name__}: {exc}"},
                        "elapsed": None, "worker": None}]
        store.add(records)
        summary.done += len(records)
        summary.failed += sum(r["result"]["status"] != "ok" for r in records)
        summary.wall = time.perf_counter() - t0
        bar.update(summary.done, summary.failed)
        fut.release()
    bar.update(summary.done, summary.failed, final=True)
