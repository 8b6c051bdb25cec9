"""Large result stores for the report's tests and bench: a plan of N runs, each given a stored record.

Running a million runs takes half an hour here; what the report's cost depends
on is the store's rows, so these stores take the records of a small real sweep
(cycled) under the ids and values of a large plan, with some runs left pending
and some marked failed. The counts the report must find are then known from
the store itself (SQL) and from the eager table (pandas).
"""

from __future__ import annotations

import json
import sqlite3

from fmu_switch.sweep.plan import Plan
from fmu_switch.sweep.store import ResultStore


def replicate_store(source_out, spec, out, *, pending_every: int = 0, failed_every: int = 0,
                    chunk: int = 20_000) -> int:
    """Write ``out/results.sqlite``: the plan of ``spec``, run ``i`` stored with record ``i % n`` of ``source_out``.

    Parameters
    ----------
    source_out : path
        Output folder of a finished sweep (its records, in run-id order).
    spec : SweepSpec
        The large sweep whose plan is written.
    out : path
        Where the store goes.
    pending_every, failed_every : int
        Every k-th run left unstored, or stored as ``status = "error"`` (0: none).

    Returns
    -------
    int
        Runs stored.
    """
    src = sqlite3.connect(str(source_out / "results.sqlite"))
    records = [json.loads(r) for (r,) in src.execute("SELECT result FROM runs ORDER BY run_id")]
    src.close()
    plan = Plan(spec)
    stored = 0
    with ResultStore(out) as store:
        store.begin_plan(spec, plan.key)
        for runs in plan.chunks(size=chunk):
            store.extend_plan(runs, runs[-1].index + 1)
            batch = []
            for r in runs:
                if pending_every and r.index % pending_every == pending_every - 1:
                    continue
                result = dict(records[r.index % len(records)])
                if failed_every and r.index % failed_every == 0:
                    result = {"status": "error", "error": f"synthetic failure of run {r.index}"}
                batch.append({"run_id": r.run_id, "params": r.params, "result": result,
                              "elapsed": 1e-3 * (1 + r.index % 7), "worker": "synthetic:0"})
            store.add(batch)
            stored += len(batch)
    return stored
