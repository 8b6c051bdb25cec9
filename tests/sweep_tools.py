"""What the sweep tests share: a store's row counts read from outside, a law whose runs last a
known time, and large synthetic stores for the report's tests and bench.

Running a million runs takes half an hour here; what the report's cost depends
on is the store's rows, so :func:`replicate_store` takes the records of a small
real sweep (cycled) under the ids and values of a large plan, with some runs
left pending and some marked failed. The counts the report must find are then
known from the store itself (SQL) and from the eager table (pandas).
"""

from __future__ import annotations

import json
import sqlite3

from fmu_switch.sweep.plan import Plan
from fmu_switch.sweep.store import ResultStore


def count_rows(db, table: str = "runs") -> int:
    """Rows of a table of ``db`` (a results.sqlite another process writes), read-only; 0 before it exists."""
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as con:
            return con.execute(f"SELECT COUNT(*) FROM {table}").fetchone()[0]
    except sqlite3.OperationalError:
        return 0


PACED = '''
import time


def paced(pause, every=100):
    """The impedance law of examples/custom_law, pausing `pause` s every `every` calls."""
    calls = [0]

    def law(x, v, F_e, x_d, dx_d, ddx_d, F_d):
        calls[0] += 1
        if calls[0] % every == 0:
            time.sleep(pause)
        return 0.8 * ddx_d + 80.0 * (dx_d - v) + 4000.0 * (x_d - x)
    return law
'''


def paced_law(folder, pause: float, every: int = 100) -> str:
    """A sweep file's `controller` whose runs last at least a known time whatever the machine.

    A test that kills or joins a sweep "mid-way" must not race it: the paper's law in C finishes
    a small sweep between two polls of the store. The pauses do not change what a run gives.
    """
    path = folder / "paced_law.py"
    path.write_text(PACED)
    return f"{path}:paced(pause={pause!r}, every={every})"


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
