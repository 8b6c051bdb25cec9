"""One run of a sweep, on a Dask worker: co-simulation, metrics, label, verdict.

Each worker thread opens an FMU once and reuses it for all its runs
(:func:`worker_plant_loads` counts the openings); a run's id is the SHA-256 of
everything that determines its result (:func:`run_id`).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
import threading
import time
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..params import Scenario
from ..status import FAILED, RunStatus

__all__ = ["run_id", "run_id_of", "verdict", "run_one", "evaluate", "evaluate_batch", "run_batch", "worker_plant_loads",
           "FAILED_STATUSES", "RESULT_VERSION"]

#: statuses of a run that did not give a usable result (the run-status vocabulary's)
FAILED_STATUSES = tuple(sorted(s.value for s in FAILED))
#: version of what a run computes; part of every run id, so that a change of
#: the label or the metrics reruns stored runs instead of mixing definitions
RESULT_VERSION = 3

# --------------------------------------------------------------------------

def run_id(scenario: Scenario, fmu_digest: str, switch_on: str = "x",
           mapping: Mapping[str, str] | None = None, controller: str | None = None) -> str:
    """Identity of a run: SHA-256 (16 hex digits) of all that determines its result.

    All scenario parameters (floats by their exact ``repr``), the profile,
    the FMU's digest, the variable mapping, the contact criterion, the law
    (as written, with its source's hash), :data:`RESULT_VERSION` and the
    package version.

    Parameters
    ----------
    scenario : Scenario
        The run's scenario.
    fmu_digest : str
        SHA-256 of the FMU file.
    switch_on : str
        Contact criterion of the controller.
    mapping : mapping, optional
        Variable mapping of the FMU.
    controller : str, optional
        A user's law (``SweepSpec.controller_identity``: ``"module:function"``
        and its source's SHA-256); ``None``, the paper's.
    """
    return run_id_of(scenario.parameters(), scenario.profile, fmu_digest, switch_on, mapping, controller)


def run_id_of(parameters: Mapping[str, Any], profile: Mapping[str, Any], fmu_digest: str, switch_on: str = "x",
              mapping: Mapping[str, str] | None = None, controller: str | None = None) -> str:
    """:func:`run_id` from the scenario's flat parameters and profile (no scenario built).

    Parameters
    ----------
    parameters : mapping
        ``Scenario.parameters()`` of the run.
    profile : mapping
        ``Scenario.profile``.
    fmu_digest, switch_on, mapping, controller
        As :func:`run_id`.
    """
    from ..provenance import package_version
    doc = {"version": RESULT_VERSION, "package": package_version(), "parameters": dict(parameters),
           "profile": profile, "fmu": fmu_digest, "switch_on": switch_on, "mapping": dict(mapping or {})}
    if controller is not None:
        doc["controller"] = controller
    blob = json.dumps(doc, sort_keys=True, default=str, allow_nan=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def verdict(scenario: Scenario) -> dict:
    """Theorem 1 of a scenario: ``certified``, ``condition``, ``Lambda``, mode gains.

    The same verdict as :func:`fmu_switch.stability.analyze` (without its
    numerical and reduced-model checks, which cost 10 ms a run). Where the
    theorem does not apply (``K2 <= K1``) ``certified`` is None and
    ``analysis_error`` says why.

    Parameters
    ----------
    scenario : Scenario
        The run's parameters.
    """
    from ..errors import AnalysisError
    from ..modes import mode_gains
    from ..stability import theorem1
    if hasattr(scenario, "one_dof"):      # an arm: Theorem 1 with M = Lambda_n where the profile meets the wall
        scenario = scenario.one_dof()
    g = mode_gains(scenario)
    out = {"K1": g.K1, "B1": g.B1, "K2": g.K2, "B2": g.B2}
    try:
        t = theorem1(*g.as_tuple())
    except AnalysisError as exc:
        return {**out, "certified": None, "condition": None, "Lambda": None, "analysis_error": str(exc)}
    return {**out, "certified": bool(t.guas), "condition": t.condition, "Lambda": t.Lambda,
            "analysis_error": None}


_local = threading.local()
_loads_lock = threading.Lock()
_LOADS: dict[str, int] = {}
_FMU_DIR: Path | None = None


def worker_plant_loads() -> dict[str, int]:
    """How often this process extracted each FMU (by digest) for sweeps.

    Run it on the workers (``client.run(worker_plant_loads)``) to see that
    each opened its FMU once per thread (a pool of instances, grown when a
    larger batch arrives), not once per run.
    """
    with _loads_lock:
        return dict(_LOADS)


def _fmu_file(digest: str, name: str, data: bytes) -> Path:
    global _FMU_DIR
    with _loads_lock:
        if _FMU_DIR is None:
            _FMU_DIR = Path(tempfile.mkdtemp(prefix="fmu_switch_sweep_"))
            import atexit
            import shutil
            atexit.register(shutil.rmtree, _FMU_DIR, True)
        path = _FMU_DIR / digest / name
        if not path.is_file():
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(".part")
            tmp.write_bytes(data)
            os.replace(tmp, path)
    return path


def _plant(fmu: Mapping[str, Any]):
    """This thread's first open instance of ``fmu`` (opened on first use)."""
    key, plants = _plants(fmu, 1)
    return key, plants[0]


def _plants(fmu: Mapping[str, Any], n: int):
    """``n`` open instances of ``fmu`` for this thread (one shared extraction; grown on demand)."""
    from ..plant import PlantFMU
    cache = _local.__dict__.setdefault("pools", {})
    key = (fmu["digest"], tuple(sorted((fmu.get("mapping") or {}).items())))
    pool = cache.setdefault(key, [])
    if len(pool) < n:
        path = _fmu_file(fmu["digest"], fmu["name"], fmu["data"])
        pool.extend(PlantFMU.instances(path, n - len(pool), fmu.get("mapping")))
        with _loads_lock:
            _LOADS[fmu["digest"]] = _LOADS.get(fmu["digest"], 0) + 1
    return key, pool[:n]


def _evict_pool(key) -> None:
    for plant in reversed(_local.__dict__.get("pools", {}).pop(key, [])):
        plant.close()


def _clean(v):
    """JSON-safe scalar: numpy -> Python, non-finite floats -> None."""
    if isinstance(v, (np.generic,)):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def run_one(scenario: Scenario, plant, switch_on: str = "x", controller=None) -> dict:
    """Co-simulate one scenario on an open plant and evaluate it.

    Parameters
    ----------
    scenario : Scenario
        The run.
    plant : PlantFMU
        An open plant, reused across runs.
    switch_on : str
        Contact criterion of the controller.
    controller : callable, optional
        A user's law; default the paper's.

    Returns
    -------
    dict
        ``status`` (``"ok"``, ``"fmu-error"``, ``"diverged"`` from the
        co-simulation, ``"nan"`` for non-finite outputs), ``error``, the
        metrics of :class:`~fmu_switch.metrics.RunMetrics` (for ``"ok"``
        runs), :func:`~fmu_switch.metrics.bounce_label`, :func:`verdict`, ``samples``.
        Exceptions propagate; :func:`run_batch` records them.
    """
    from ..cosim import run
    return evaluate(scenario, run(scenario, plant, switch_on=switch_on, controller=controller))


def evaluate(scenario: Scenario, df) -> dict:
    """The record of one finished run: status, metrics, bouncing label, Theorem 1 verdict.

    Parameters
    ----------
    scenario : Scenario
        The run's scenario.
    df : pandas.DataFrame or fmu_switch.cosim.RunArrays
        Its co-simulation result.

    Returns
    -------
    dict
        As :func:`run_one` returns it.
    """
    from ..metrics import bounce_label, run_metrics
    status, error = RunStatus(df.attrs["status"]), df.attrs.get("error")
    out: dict[str, Any] = {}
    if status == RunStatus.OK:
        cols = [c for c in ("x", "v", "F_e", "x_t", "v_t", "F_t") if c in df]
        finite = np.logical_and.reduce([np.isfinite(np.asarray(df[c])) for c in cols])
        if not finite.all():
            k = int(np.flatnonzero(~finite)[0])
            status, error = RunStatus.NAN, f"non-finite output at t = {np.asarray(df['time'])[k]:.9g} s"
    if status == RunStatus.OK:
        out.update(run_metrics(df).to_dict())
        out.update(bounce_label(df))
    return _record(out, scenario, status, error, len(df))


def _record(measured: dict, scenario: Scenario, status: RunStatus, error, samples: int) -> dict:
    """A run's stored record: its metrics and label (if it ended well), its verdict and status, JSON-safe."""
    out = {**measured, **verdict(scenario), "status": status.value, "error": error, "samples": samples}
    return {k: _clean(v) for k, v in out.items()}


def evaluate_batch(scenarios: Sequence[Scenario], batch) -> list[dict]:
    """The records of a finished lockstep batch: :func:`evaluate` of each run, over the batch's columns.

    The runs that ended well with finite outputs are measured together
    (:func:`fmu_switch.metrics.metric_columns`, :func:`~fmu_switch.metrics.label_columns`)
    on the ``(n + 1, N)`` columns the loop wrote, with no run's result built;
    each record is :func:`evaluate` of that run's result, number for number.
    The others (stopped, failed, non-finite, other outputs) go through
    :func:`evaluate` one by one.

    Parameters
    ----------
    scenarios : sequence of Scenario
        The runs.
    batch : fmu_switch.lockstep.LockstepBatch
        Their lockstep result (``run_lockstep(..., frames=None)``).

    Returns
    -------
    list of dict
        As :func:`run_one` returns each.
    """
    from ..metrics import label_columns, metric_columns
    N = len(scenarios)
    n = len(batch.time) - 1
    names = batch.output_names
    together = []
    if names is not None and n >= 1 and {"x", "v", "F_e"} <= set(names):
        with np.errstate(over="ignore", invalid="ignore"):   # a non-finite output makes its run's sum one
            finite = np.isfinite(batch.Y_all.sum(axis=0)).all(axis=1)   # (an overflow only sends it one by one)
        together = [i for i in range(N) if batch.status[i] == RunStatus.OK and batch.last[i] == n and finite[i]]
    records: list = [None] * N
    if together:
        cols = slice(None) if len(together) == N else np.array(together)
        windows = [batch.prep[i].traj.contact_windows for i in together]
        a = np.array([w[0][0] if w else np.nan for w in windows])
        b = np.array([w[0][1] if w else np.nan for w in windows])
        t = batch.time
        # each column once into a contiguous (n + 1, runs) array: an output's column of the
        # time-major block is strided by all outputs, and each pass over it reads them all
        gap = "x_t" if "x_t" in names else "x"                   # plant_contact's
        col = {c: np.ascontiguousarray(batch.column(c)[:, cols]) for c in {"x", "F_e", "F_d", "x_d", gap}}
        contact = col[gap] > 0.0
        metrics = metric_columns(t, contact, col["F_e"], col["F_d"], col["x"], col["x_d"], a, b)
        labels = label_columns(t, contact, a, b)
        for j, i in enumerate(together):
            measured = {**{k: v[j].item() for k, v in metrics.items()}, **labels[j]}
            records[i] = _record(measured, scenarios[i], RunStatus.OK, None, n + 1)
    for i in range(N):
        if records[i] is None:
            records[i] = evaluate(scenarios[i], batch.result(i, frame=False))
    return records


def run_batch(base: Scenario, items: Sequence[tuple[str, dict]], fmu: Mapping[str, Any],
              switch_on: str = "x", controller: str | None = None) -> list[dict]:
    """Run a batch of a sweep on this worker (the Dask task).

    Parameters
    ----------
    base : Scenario
        The sweep's base scenario.
    items : sequence of (run_id, params)
        The runs, as overrides of ``base``.
    fmu : mapping
        ``{"digest", "name", "data", "mapping"}``: the FMU's bytes (scattered
        once to each worker) and variable mapping.
    switch_on : str
        Contact criterion.
    controller : str, optional
        A user's law as ``"module:function"`` (:func:`fmu_switch.controller.load_law`),
        loaded here; called with arrays in lockstep batches, with floats for single runs.

    Returns
    -------
    list of dict
        One record per run: ``run_id``, ``params``, ``result`` (see
        :func:`run_one`), ``elapsed`` [s], ``worker``. A run that raises is
        recorded with ``status = "error"`` and the exception; the batch goes on.
    """
    import socket
    from ..controller import load_law
    worker = f"{socket.gethostname()}:{os.getpid()}"
    law = None if controller is None else load_law(controller)
    out = {}
    # runs of one family (same rate, t0, t_end) advance in lockstep; each run's
    # result is its single run's (fmu_switch.lockstep), so the store's records
    # do not depend on how the runs were batched
    scenarios = {}
    for rid, params in items:
        try:
            scenarios[rid] = base.with_overrides(params)
        except Exception as exc:
            out[rid] = _failed_record(base, params, exc, 0.0)
    if hasattr(base, "one_dof"):                     # an arm scenario: its arm's master
        return _arm_batch(base, items, scenarios, out, fmu, worker)
    families = _families(items, scenarios)
    for group in families.values():
        if len(group) > 1:
            t0 = time.perf_counter()
            key = None
            try:
                from ..lockstep import run_lockstep
                key, plants = _plants(fmu, len(group))
                runs = [scenarios[rid] for rid, _ in group]
                batch = run_lockstep(runs, plants, switch_on=switch_on, controller=law, frames=None)
                records = evaluate_batch(runs, batch)
                each = (time.perf_counter() - t0) / len(group)
                for (rid, params), record in zip(group, records):
                    out[rid] = {"result": record, "elapsed": each}
                if any(st == RunStatus.FMU_ERROR for st in batch.status):
                    _evict_pool(key)           # an instance that failed (Fatal) may not reset
                continue
            except Exception:                       # find the run that breaks the batch: one by one
                if key is not None:
                    _evict_pool(key)
        for rid, params in group:
            t0 = time.perf_counter()
            key = None
            try:
                key, plant = _plant(fmu)
                out[rid] = {"result": run_one(scenarios[rid], plant, switch_on, law),
                            "elapsed": time.perf_counter() - t0}
                if out[rid]["result"]["status"] == RunStatus.FMU_ERROR:
                    _evict_pool(key)           # an instance that failed (Fatal) may not reset
            except Exception as exc:  # a failing run is data; the sweep goes on
                if key is not None:
                    _evict_pool(key)  # the instance may be unusable; reopen for the next run
                out[rid] = _failed_record(base, params, exc, time.perf_counter() - t0)
    return [{"run_id": rid, "params": params, "result": out[rid]["result"], "elapsed": out[rid]["elapsed"],
             "worker": worker} for rid, params in items]


def _families(items, scenarios) -> dict:
    """The runs (``(run_id, params)``) grouped by family: the same rate, t0 and t_end (a lockstep batch each)."""
    families: dict = {}
    for rid, params in items:
        if rid in scenarios:
            s = scenarios[rid]
            families.setdefault((s.rate, s.t0, s.t_end), []).append((rid, params))
    return families


def _arm_batch(base, items, scenarios, out, fmu, worker) -> list[dict]:
    """The runs of an arm sweep: each family (the same rate, t0, t_end) in lockstep on the arm's master.

    :meth:`fmu_switch.arm.kinds.ArmKind.simulate_batch`: the FMU's instances
    come from the process's pool and are reset between runs (``pooled``), and
    each run's rows are its single run's bit for bit, so the store's records
    do not depend on the batching. A batch that raises is run again one by
    one, to record the run that breaks it.
    """
    from ..arm.kinds import arm_kind
    kind = arm_kind(base)
    path = _fmu_file(fmu["digest"], fmu["name"], fmu["data"])
    families = _families(items, scenarios)
    for group in families.values():
        if len(group) > 1:
            t0 = time.perf_counter()
            try:
                results = kind.simulate_batch([scenarios[rid] for rid, _ in group], fmu=path, pooled=True)
                records = [evaluate(scenarios[rid], df) for (rid, _), df in zip(group, results)]
                each = (time.perf_counter() - t0) / len(group)
                for (rid, _), record in zip(group, records):
                    out[rid] = {"result": record, "elapsed": each}
                continue
            except Exception:                       # find the run that breaks the batch: one by one
                pass
        for rid, params in group:
            t0 = time.perf_counter()
            try:
                out[rid] = {"result": evaluate(scenarios[rid], kind.simulate(scenarios[rid], fmu=path, pooled=True)),
                            "elapsed": time.perf_counter() - t0}
            except Exception as exc:  # a failing run is data; the sweep goes on
                out[rid] = _failed_record(base, params, exc, time.perf_counter() - t0)
    return [{"run_id": rid, "params": params, "result": out[rid]["result"], "elapsed": out[rid]["elapsed"],
             "worker": worker} for rid, params in items]


def _failed_record(base, params, exc, elapsed) -> dict:
    result = {"status": RunStatus.ERROR.value, "error": f"{type(exc).__name__}: {exc}"}
    try:
        result.update({k: _clean(v) for k, v in verdict(base.with_overrides(params)).items()})
    except Exception:
        pass
    return {"result": result, "elapsed": elapsed}
