"""Running a sweep on Dask: plan, skip what is stored, submit batches, store results.

Execution: :func:`run_sweep` expands the file into runs, writes the plan to
the store, skips the runs already there, and submits the rest in batches to
a Dask cluster: a local ``distributed`` cluster with one single-threaded
worker process per core, or an existing scheduler. The FMU's bytes are
scattered to every worker once; each worker thread opens the FMU once and
reuses it for all its runs (:func:`worker_plant_loads` counts the openings).
"""

from __future__ import annotations

import contextlib
import functools
import itertools
import math
import os
import signal
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from ..errors import ParameterError, SweepFileError
from ..status import RunStatus
from .plan import Plan, plan_runs  # noqa: F401  (plan_runs: where it was)
from .spec import RunSpec, SweepSpec, load_sweep
from .store import ResultStore
from .worker import run_batch

__all__ = ["SweepSummary", "SweepEstimate", "estimate", "plan_runs", "run_sweep",
           "RUN_SECONDS", "RUN_STEP_SECONDS", "STORE_BYTES_PER_RUN"]

#: wall time per run-step per worker: the 1,000-run wrist sweep (8.0e6 run-steps) took
#: 1.5-2.6 s on 2 workers of this 2-core machine (docs/sweeps.md), 0.38-0.65 µs with the per-run
#: cost; the estimate takes the slow end
RUN_STEP_SECONDS = 0.65e-6
#: wall time per run per worker besides its steps (set-up, metrics, verdict, storing): 10,000
#: runs of 10 steps took 5.0 s on 2 workers here (2,000 runs/s)
RUN_SECONDS = 1.0e-3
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
        Estimated wall time of the runs (:data:`RUN_SECONDS` a run and :data:`RUN_STEP_SECONDS`
        a run-step, per worker).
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
                f"(at {RUN_SECONDS * 1e3:.2g} ms a run and {RUN_STEP_SECONDS * 1e6:.2g} us a run-step "
                f"per worker, this machine's) and a store "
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


def _holds_sweep(path: Path, name: str) -> bool:
    """Whether the store at ``path`` has a sweep called ``name`` (read only; a schema-2 store: its one sweep)."""
    import sqlite3
    try:
        db = sqlite3.connect(f"{path.absolute().as_uri()}?mode=ro", uri=True)
        try:
            return db.execute("SELECT 1 FROM sweeps WHERE name = ?", (name,)).fetchone() is not None
        finally:
            db.close()
    except sqlite3.Error:
        return True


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
        if existing.is_file() and _holds_sweep(existing, spec.name):   # a resume: much of it is written
            store = max(store - existing.stat().st_size, 0)
    seconds = runs * (RUN_SECONDS + steps * RUN_STEP_SECONDS) / n_workers
    return SweepEstimate(runs, steps, n_workers, seconds, store, free)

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


def _auto_batch(pending: int, threads: int) -> int:
    # ~4 tasks per worker thread keeps every worker busy to the end; up to 128
    # runs a task, because a task's runs of one family advance in lockstep
    # (fmu_switch.lockstep): the larger the batch, the less Python per run-step
    return max(1, min(128, math.ceil(pending / (4 * max(threads, 1)))))


def run_sweep(spec: SweepSpec | str | Path, out: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, client=None, batch: int | None = None,
              retry_failed: bool = False, progress: bool = True, stream=None, join: bool = False) -> SweepSummary:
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
    join : bool
        Share the remaining runs with a sweep process already writing ``out``
        (the same sweep definition): each run is taken by one of them.
        Without it a store being written by another process is refused.

    Returns
    -------
    SweepSummary

    Raises
    ------
    SweepFileError, ParameterError
        Bad sweep file or arguments, a store larger than the free disk
        (:func:`estimate`), or a store another process writes (named, with
        what to do), before anything runs or is written.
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
    plan = Plan(spec)
    store = ResultStore(out)
    try:
        with _writer(store, plan, join) as owner:
            return _run_plan(plan, store, owner, client, workers, scheduler, batch, retry_failed, progress,
                             stream)
    except KeyboardInterrupt as exc:   # Ctrl-C or SIGTERM: the cluster is closed; say what the store kept
        from ..errors import Interrupted
        kept = (f"{store.stored_in_plan():,} of {plan.size:,} runs are stored in {store.path}; "
                "the same command resumes")
        raise Interrupted(getattr(exc, "signum", signal.SIGINT), kept) from None
    finally:
        store.close()


def _run_plan(plan, store, owner, client, workers, scheduler, batch, retry_failed, progress, stream):
    """:func:`run_sweep` once the store is ours to write: plan, skip what is stored, run the rest."""
    spec = plan.spec
    planned = store.begin_plan(spec, plan.key)
    provenance = store.add_provenance(plan.provenance)
    include_failed = not retry_failed
    summary = SweepSummary(planned=plan.size, skipped=0, store=store.path)
    first = _pending(plan, store, planned, include_failed)
    head = next(first, None)
    if head is None:                       # everything is stored (or taken): no cluster to start
        summary.skipped = plan.size
        return summary
    own = None
    try:
        if client is None:
            client, own = _start_client(workers, scheduler)
        summary.workers = sum(client.nthreads().values())
        remaining = plan.size - store.stored_in_plan(include_failed=include_failed)
        n = batch or spec.batch or _auto_batch(remaining, summary.workers)
        claim = functools.partial(store.claim, owner, include_failed=include_failed)
        _execute(plan, itertools.chain([head], first), client, n, store, summary,
                 _Progress(remaining, stream, progress), provenance, claim)
    finally:
        if own is not None:
            for c in own:
                try:
                    c.close()
                except Exception:  # pragma: no cover - closing on the way out
                    pass
    summary.skipped = plan.size - summary.done
    return summary


def _pending(plan: Plan, store: ResultStore, planned: int, include_failed: bool):
    """The runs still to do, in plan order: the planned ones not stored, then the rest, planned a chunk at a time.

    Each chunk is written to the store's plan (with how far the plan goes, in
    one transaction) before its runs are handed out, so a sweep killed while it
    plans resumes where its plan stopped. A run is claimed only as it is
    submitted (:func:`_execute`), so that processes sharing the sweep
    (``--join``) split what is left.
    """
    for idx, rid, params in store.unfinished(include_failed=include_failed):
        yield RunSpec(idx, rid, params, plan.fmu)
    for chunk in plan.chunks(planned):
        store.extend_plan(chunk, chunk[-1].index + 1)
        stored = store.stored_among([r.run_id for r in chunk], include_failed=include_failed)
        yield from (r for r in chunk if r.run_id not in stored)


@contextlib.contextmanager
def _writer(store: ResultStore, plan: Plan, join: bool):
    """This process as a writer of the store for the block: registered, beating every 5 s, released."""
    owner = store.register_writer(plan.key, plan.spec.name, join=join)
    stop = threading.Event()

    def beat():                          # its own connection: SQLite connections stay in their thread
        beats = ResultStore(store.folder, create=False)
        try:
            while not stop.wait(5.0):
                beats.heartbeat(owner)
        finally:
            beats.close()
    thread = threading.Thread(target=beat, name="fmu-switch-store-heartbeat", daemon=True)
    thread.start()
    try:
        yield owner
    finally:
        stop.set()
        thread.join(timeout=10)
        store.release_writer(owner)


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
    with worker_settings(), _children_ignore_interrupts():
        # CRITICAL: Dask's own errors at shut-down (a worker's heartbeat to a scheduler that has just
        # closed) would print tracebacks after a Ctrl-C; a run's failure is recorded in the store
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.CRITICAL,
                               local_directory=tempfile.gettempdir())
    client = Client(cluster)
    client.register_plugin(_IgnoreInterrupts())    # a worker the nanny restarts, too
    return client, [client, cluster]


@contextlib.contextmanager
def _children_ignore_interrupts():
    """SIGINT and SIGTERM ignored while our cluster's worker processes are started.

    Ctrl-C goes to the whole process group: the workers would each print a
    KeyboardInterrupt traceback and die under the client, which closes them
    itself. An ignored signal stays ignored across exec (and Python then
    installs no handler for it), so the workers started now ignore both; a
    Ctrl-C within these seconds of start-up is lost, not half-handled.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.signal(s, signal.SIG_IGN) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def _ignore_interrupts() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)


def _IgnoreInterrupts():
    """A worker plugin: each worker process, a restarted one too, ignores SIGINT and SIGTERM (the client closes it)."""
    from distributed import WorkerPlugin

    class IgnoreInterrupts(WorkerPlugin):
        name = "fmu-switch-ignore-interrupts"

        def setup(self, worker) -> None:
            if threading.current_thread() is threading.main_thread():
                _ignore_interrupts()
    return IgnoreInterrupts()


def _warm() -> None:
    """Import the modules a run needs and load the compiled exchange (on a worker, before the clock starts)."""
    import fmpy  # noqa: F401  (imported by the first plant otherwise: 0.04 s of the first task)
    from .. import cosim, lockstep, metrics, stability  # noqa: F401
    from ..fastpath import load_advance_many
    load_advance_many()


def _execute(plan: Plan, pending, client, n: int, store: ResultStore, summary: SweepSummary, bar,
             provenance: str | None = None, claim=None) -> None:
    """Submit ``pending`` in tasks of ``n`` runs, at most a window of tasks ahead of the workers; store each result.

    The window (four tasks per worker thread) bounds what the submitting
    process holds: the runs in flight and their ids, whatever the run count.
    A run whose id is in flight already (a duplicate value of the expansion)
    is not submitted again; with ``claim`` (the store's, for this process) a
    batch is claimed as it is submitted, and the runs another process took
    are left to it.
    """
    from distributed import as_completed
    client.run(_warm)
    fmu = client.scatter(plan.payload, broadcast=True, hash=False)
    base, spec = plan.spec.scenario, plan.spec
    window = 4 * max(summary.workers, 1) + 2
    what: dict = {}
    in_flight: set = set()
    ahead: list = []
    queue = as_completed()

    def submit(batch_runs):
        fut = client.submit(run_batch, base, [(r.run_id, r.params) for r in batch_runs], fmu,
                            spec.switch_on, spec.controller, pure=False)
        what[fut.key] = batch_runs
        summary.batches += 1
        queue.add(fut)

    def top_up():
        while len(what) < window:
            for r in pending:
                if r.run_id not in in_flight:
                    in_flight.add(r.run_id)
                    ahead.append(r)
                    if len(ahead) >= n:
                        break
            if not ahead:
                return
            take = ahead[:n]
            del ahead[:n]
            if claim is not None:             # taken now, not at planning: a joined process shares the rest
                mine = claim([r.run_id for r in take])
                in_flight.difference_update(r.run_id for r in take if r.run_id not in mine)
                take = [r for r in take if r.run_id in mine]
            if take:
                submit(take)

    t0 = bar.t0 = time.perf_counter()      # one clock for the progress line and the summary
    top_up()
    for fut in queue:
        batch_runs = what.pop(fut.key)
        try:
            records = fut.result()
        except Exception as exc:  # the task itself died (e.g. a worker crashed in the FMU)
            if len(batch_runs) > 1:  # find the culprit: run the batch one by one
                for r in batch_runs:
                    submit([r])
                continue
            records = [{"run_id": batch_runs[0].run_id, "params": batch_runs[0].params,
                        "result": {"status": RunStatus.ERROR.value,
                                   "error": f"task failed: {type(exc).__name__}: {exc}"},
                        "elapsed": None, "worker": None}]
        store.add(records, provenance)
        in_flight.difference_update(r["run_id"] for r in records)
        summary.done += len(records)
        summary.failed += sum(r["result"]["status"] != "ok" for r in records)
        summary.wall = time.perf_counter() - t0
        bar.update(summary.done, summary.failed)
        fut.release()
        top_up()
    bar.update(summary.done, summary.failed, final=True)
