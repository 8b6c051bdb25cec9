"""The result store of a sweep: ``OUT/results.sqlite``, resumable and duplicate-free.

Store: ``OUT/results.sqlite``, SQLite in WAL mode, written only by the
submitting process, one transaction per finished batch. A run's id is the
SHA-256 of everything that determines its result (all scenario parameters,
profile, FMU digest, mapping, contact criterion), so a rerun skips what is
stored, a changed base scenario or FMU gives new ids, and the primary key
makes duplicates impossible. SQLite's atomic commit means a ``kill -9`` loses
at most the batches in flight, never a committed run, and never leaves a
half-written row.
"""

from __future__ import annotations

import json
import sqlite3
import sys
import time
from pathlib import Path
from typing import Sequence

if sys.version_info >= (3, 11):
    pass
else:  # pragma: no cover
    pass


from ..errors import SweepFileError
from ..params import Scenario
from ..status import RunStatus
from .spec import RunSpec, SweepSpec

__all__ = ["ResultStore", "load_table", "scenario_doc", "scenario_from_doc", "STORE_NAME"]

#: file name of the result store inside the output folder
STORE_NAME = "results.sqlite"
_SCHEMA_VERSION = "1"

# --------------------------------------------------------------------------

class ResultStore:
    """The durable result store of a sweep: ``OUT/results.sqlite``.

    Tables: ``meta`` (key, value), ``plan`` (index, run_id, params) of the
    latest sweep written into the folder, ``runs`` (run_id primary key,
    params, status, error, result JSON, elapsed, worker, finished).

    Parameters
    ----------
    folder : str or Path
        Output folder; created if missing.
    create : bool
        ``False``: open existing results only; a folder without
        ``results.sqlite`` raises :class:`~fmu_switch.errors.SweepFileError`.
    """

    def __init__(self, folder: str | Path, *, create: bool = True):
        self.folder = Path(folder)
        self.path = self.folder / STORE_NAME
        if not create and not self.path.is_file():
            raise SweepFileError(f"{self.folder}: no sweep results here ({STORE_NAME} missing); "
                                 "run `fmu-switch sweep FILE --out DIR` first")
        self.folder.mkdir(parents=True, exist_ok=True)
        self.db = sqlite3.connect(str(self.path), timeout=30.0, isolation_level=None)
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute("PRAGMA synchronous=NORMAL")  # WAL + NORMAL: atomic and crash-safe
        with self._tx():
            self.db.execute("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT)")
            self.db.execute("CREATE TABLE IF NOT EXISTS plan (idx INTEGER PRIMARY KEY, "
                            "run_id TEXT NOT NULL, params TEXT NOT NULL)")
            self.db.execute("CREATE TABLE IF NOT EXISTS runs (run_id TEXT PRIMARY KEY, params TEXT, "
                            "status TEXT NOT NULL, error TEXT, result TEXT NOT NULL, elapsed REAL, "
                            "worker TEXT, finished REAL)")
            self.db.execute("INSERT OR IGNORE INTO meta VALUES ('schema', ?)", (_SCHEMA_VERSION,))

    def _tx(self):
        db = self.db

        class _Tx:
            def __enter__(self):
                db.execute("BEGIN IMMEDIATE")

            def __exit__(self, et, ev, tb):
                db.execute("COMMIT" if et is None else "ROLLBACK")
        return _Tx()

    def write_plan(self, spec: SweepSpec, runs: Sequence[RunSpec]) -> None:
        """Replace the plan with ``runs`` and record the sweep file (one transaction)."""
        with self._tx():
            self.db.execute("DELETE FROM plan")
            self.db.executemany("INSERT INTO plan VALUES (?, ?, ?)",
                                [(r.index, r.run_id, json.dumps(r.params)) for r in runs])
            for k, v in (("spec", json.dumps(spec.to_dict())), ("sweep_file", spec.text),
                         ("base_scenario", json.dumps(scenario_doc(spec.scenario)))):
                self.db.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (k, v))

    def finished_ids(self, *, include_failed: bool = True) -> set[str]:
        """Ids of the stored runs (without ``status = 'error'`` ones unless ``include_failed``)."""
        q = "SELECT run_id FROM runs" + ("" if include_failed else f" WHERE status != '{RunStatus.ERROR.value}'")
        return {r[0] for r in self.db.execute(q)}

    def add(self, records: Sequence[dict]) -> None:
        """Store finished runs, all in one transaction."""
        now = time.time()
        with self._tx():
            self.db.executemany(
                "INSERT OR REPLACE INTO runs VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                [(r["run_id"], json.dumps(r["params"]), r["result"]["status"], r["result"].get("error"),
                  json.dumps(r["result"], allow_nan=False), r.get("elapsed"), r.get("worker"), now)
                 for r in records])

    def count(self) -> int:
        """Number of stored runs."""
        return self.db.execute("SELECT COUNT(*) FROM runs").fetchone()[0]

    def meta(self, key: str) -> str | None:
        """A value of the meta table."""
        row = self.db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return None if row is None else row[0]

    def close(self) -> None:
        """Close the database."""
        self.db.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def scenario_doc(sc: Scenario) -> dict:
    """A Scenario as a dict that :func:`scenario_from_doc` rebuilds exactly.

    Parameters
    ----------
    sc : Scenario
        (or an arm scenario: stored as its 1-DOF model at the contact configuration,
        the scenario Theorem 1 is evaluated on)

    Returns
    -------
    dict
    """
    import dataclasses
    if hasattr(sc, "one_dof"):       # an arm: its 1-DOF model where the profile meets the wall (M = Lambda_n)
        sc = sc.one_dof()
    doc = {"name": sc.name, "description": sc.description, "profile": sc.profile,
           "simulation": {"rate": sc.rate, "t0": sc.t0, "t_end": sc.t_end}}
    for g in ("manipulator", "environment", "controller", "initial", "wrist"):
        obj = getattr(sc, g)
        if obj is not None:
            doc[g] = {k: v for k, v in dataclasses.asdict(obj).items() if v is not None}
    return doc


def scenario_from_doc(doc: dict) -> Scenario:
    """The Scenario of a :func:`scenario_doc` dict.

    Parameters
    ----------
    doc : dict

    Returns
    -------
    Scenario
    """
    from ..params import scenario_from_dict
    return scenario_from_dict(doc, doc.get("name", "<store>"))


def load_table(out: str | Path, *, plan_only: bool = True):
    """The sweep's results as one DataFrame, one row per run in plan order.

    Parameters
    ----------
    out : str or Path
        Output folder of the sweep.
    plan_only : bool
        Only the runs of the latest sweep written into the folder (with
        ``status = "pending"`` for those not finished); otherwise every
        stored run.

    Returns
    -------
    pandas.DataFrame
        ``index, run_id``, the swept parameters, ``status, error``, the
        verdict (``certified, condition, Lambda, K1, B1, K2, B2``), the
        bouncing label and the run metrics, ``elapsed, worker``.
    """
    import pandas as pd
    with ResultStore(out, create=False) as store:
        if plan_only:
            rows = store.db.execute(
                "SELECT p.idx, p.run_id, p.params, r.status, r.result, r.elapsed, r.worker "
                "FROM plan p LEFT JOIN runs r ON r.run_id = p.run_id ORDER BY p.idx").fetchall()
        else:
            rows = store.db.execute(
                "SELECT NULL, run_id, params, status, result, elapsed, worker FROM runs "
                "ORDER BY finished, run_id").fetchall()
    recs = []
    for idx, rid, params, status, result, elapsed, worker in rows:
        rec = {"index": idx, "run_id": rid, **json.loads(params)}
        res = json.loads(result) if result else {}
        rec["status"] = status or "pending"
        rec.update({k: v for k, v in res.items() if k != "status"})
        rec.update(elapsed=elapsed, worker=worker)
        recs.append(rec)
    df = pd.DataFrame(recs)
    lead = ["index", "run_id", *(json.loads(rows[0][2]) if rows else {}), "status", "error",
            "certified", "condition", "Lambda", "bouncing", "bounces", "off_wall", "settled_losses"]
    lead = [c for c in dict.fromkeys(lead) if c in df]
    tail = [c for c in ("elapsed", "worker") if c in df]
    df = df[[*lead, *[c for c in df if c not in lead and c not in tail], *tail]]
    return df
