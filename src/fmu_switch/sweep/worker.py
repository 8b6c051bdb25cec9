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
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any, Mapping, Sequence

if sys.version_info >= (3, 11):
    pass
else:  # pragma: no cover
    pass

import numpy as np

from ..params import Scenario
from ..status import FAILED, RunStatus

__all__ = ["run_id", "verdict", "run_one", "run_batch", "worker_plant_loads", "FAILED_STATUSES",
           "RESULT_VERSION"]

#: statuses of a run that did not give a usable result (the run-status vocabulary's)
FAILED_STATUSES = tuple(sorted(s.value for s in FAILED))
#: version of what a run computes; part of every run id, so that a change of
#: the label or the metrics reruns stored runs instead of mixing definitions
RESULT_VERSION = 3

# --------------------------------------------------------------------------

def run_id(scenario: Scenario, fmu_digest: str, switch_on: str = "x",
           mapping: Mapping[str, str] | None = None) -> str:
    """Identity of a run: SHA-256 (16 hex digits) of all that determines its result.

    All scenario parameters (floats by their exact ``repr``), the profile,
    the FMU's digest, the variable mapping, the contact criterion and
    :data:`RESULT_VERSION`.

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
    """
    doc = {"version": RESULT_VERSION, "parameters": scenario.parameters(), "profile": scenario.profile,
           "fmu": fmu_digest, "switch_on": switch_on, "mapping": dict(mapping or {})}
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
    """How often this process opened each FMU (by digest) for sweeps.

    Run it on the workers (``client.run(worker_plant_loads)``) to see that
    each opened its FMU once per thread, not once per run.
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
    """This thread's open plant for ``fmu`` (opened on first use)."""
    from ..plant import PlantFMU
    cache = _local.__dict__.setdefault("plants", {})
    key = (fmu["digest"], tuple(sorted((fmu.get("mapping") or {}).items())))
    plant = cache.get(key)
    if plant is None:
        path = _fmu_file(fmu["digest"], fmu["name"], fmu["data"])
        plant = PlantFMU(path, fmu.get("mapping"))
        cache[key] = plant
        with _loads_lock:
            _LOADS[fmu["digest"]] = _LOADS.get(fmu["digest"], 0) + 1
    return key, plant


def _evict(key) -> None:
    plant = _local.__dict__.get("plants", {}).pop(key, None)
    if plant is not None:
        plant.close()


def _clean(v):
    """JSON-safe scalar: numpy -> Python, non-finite floats -> None."""
    if isinstance(v, (np.generic,)):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def run_one(scenario: Scenario, plant, switch_on: str = "x") -> dict:
    """Co-simulate one scenario on an open plant and evaluate it.

    Parameters
    ----------
    scenario : Scenario
        The run.
    plant : PlantFMU
        An open plant, reused across runs.
    switch_on : str
        Contact criterion of the controller.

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
    from ..metrics import bounce_label, run_metrics
    df = run(scenario, plant, switch_on=switch_on)
    status, error = RunStatus(df.attrs["status"]), df.attrs.get("error")
    out: dict[str, Any] = {}
    if status == RunStatus.OK:
        cols = [c for c in ("x", "v", "F_e", "x_t", "v_t", "F_t") if c in df]
        finite = np.isfinite(df[cols].to_numpy())
        if not finite.all():
            k = int(np.flatnonzero(~finite.all(axis=1))[0])
            status, error = RunStatus.NAN, f"non-finite output at t = {df['time'].iloc[k]:.9g} s"
    if status == RunStatus.OK:
        out.update(run_metrics(df).to_dict())
        out.update(bounce_label(df))
    out.update(verdict(scenario))
    out.update(status=status.value, error=error, samples=len(df))
    return {k: _clean(v) for k, v in out.items()}


def run_batch(base: Scenario, items: Sequence[tuple[str, dict]], fmu: Mapping[str, Any],
              switch_on: str = "x") -> list[dict]:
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

    Returns
    -------
    list of dict
        One record per run: ``run_id``, ``params``, ``result`` (see
        :func:`run_one`), ``elapsed`` [s], ``worker``. A run that raises is
        recorded with ``status = "error"`` and the exception; the batch goes on.
    """
    import socket
    worker = f"{socket.gethostname()}:{os.getpid()}"
    out = []
    for rid, params in items:
        t0 = time.perf_counter()
        key = None
        try:
            key, plant = _plant(fmu)
            result = run_one(base.with_overrides(params), plant, switch_on)
        except Exception as exc:  # a failing run is data; the sweep goes on
            if key is not None:
                _evict(key)  # the instance may be unusable; reopen for the next run
            result = {"status": RunStatus.ERROR.value, "error": f"{type(exc).__name__}: {exc}"}
            try:
                result.update({k: _clean(v) for k, v in verdict(base.with_overrides(params)).items()})
            except Exception:
                pass
        out.append({"run_id": rid, "params": params, "result": result,
                    "elapsed": time.perf_counter() - t0, "worker": worker})
    return out
