"""Parameter sweeps on Dask with a durable, resumable result store.

A sweep file (TOML) names a base scenario and the parameters to vary; every
run is one co-simulation (:func:`fmu_switch.cosim.run`) with its metrics
(:func:`fmu_switch.metrics.run_metrics`), a bouncing label read from the run
(:func:`fmu_switch.metrics.bounce_label`) and the Theorem 1 verdict of its
parameters (:func:`fmu_switch.stability.theorem1` on the mode gains
(8a)-(8b)/(20)). One module per part:

* :mod:`~fmu_switch.sweep.spec`: the sweep file and its expansion into runs, by index;
* :mod:`~fmu_switch.sweep.plan`: run ids and the FMU, a chunk of runs at a time;
* :mod:`~fmu_switch.sweep.worker`: one run (and one batch) on a worker;
* :mod:`~fmu_switch.sweep.store`: the SQLite store (resume, no duplicates);
* :mod:`~fmu_switch.sweep.runner`: the Dask cluster, a bounded window of batches, progress;
* :mod:`~fmu_switch.sweep.report`: tables, confusion table, map.

``docs/sweeps.md`` describes the file format and the measured figures.
"""

from .._lazy import lazy_exports

# Loaded on first use: a sweep file is read and checked (``fmu-switch sweep`` refusing a
# plan that is too large) without importing pandas, Dask or the master.
_LAZY = {
    "report": ("SweepReport", "SweepOverview", "confusion_table", "sweep_report", "sweep_reports"),
    "plan": ("Plan", "plan_runs", "PLAN_CHUNK"),
    "runner": ("SweepSummary", "run_sweep", "estimate", "SweepEstimate"),
    "spec": ("SWEEPABLE", "MAX_RUNS", "RunSpec", "SweepFileError", "SweepSpec", "load_sweep",
             "sweep_from_dict"),
    "store": ("STORE_NAME", "ResultStore", "load_table", "iter_table"),
    "worker": ("FAILED_STATUSES", "RESULT_VERSION", "run_batch", "run_id", "run_id_of", "run_one", "verdict",
               "worker_plant_loads"),
}

__all__ = [
    "SweepFileError", "SweepSpec", "RunSpec", "load_sweep", "sweep_from_dict", "SWEEPABLE", "MAX_RUNS",
    "run_id", "run_id_of", "verdict", "run_one", "run_batch", "worker_plant_loads", "plan_runs", "Plan", "PLAN_CHUNK",
    "RESULT_VERSION",
    "ResultStore", "SweepSummary", "run_sweep", "load_table", "iter_table", "estimate", "SweepEstimate",
    "SweepReport", "SweepOverview", "sweep_report", "sweep_reports", "confusion_table", "STORE_NAME",
    "FAILED_STATUSES",
]


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
