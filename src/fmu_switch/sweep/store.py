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

__all__ = ["ResultStore", "load_table", "iter_table", "REPORT_FIELDS", "scenario_doc", "scenario_from_doc", "STORE_NAME"]

#: file name of the result store inside the output folder
STORE_NAME = "results.sqlite"
_SCHEMA_VERSION = "2"
#: the SQL condition of a stored run that did not raise (``--retry-failed`` runs the others again)
_NOT_FAILED = f"status != '{RunStatus.ERROR.value}'"
#: seconds without a heartbeat after which a writer of the store counts as gone (it beats every 5 s)
WRITER_STALE_S = 60.0
#: fields of a run's result kept as columns of ``runs`` beside its JSON (schema 2), so that the
#: report reads them in SQL, 1e6 runs in seconds, without parsing a million JSON records
REPORT_FIELDS = {"certified": "INTEGER", "bouncing": "INTEGER", "condition": "TEXT", "Lambda": "REAL",
                 "peak_force": "REAL", "contact_losses": "REAL", "bounces": "REAL", "force_rms_settled": "REAL"}
_RUN_COLUMNS = ("run_id", "params", "status", "error", "result", "elapsed", "worker", "finished",
                "provenance", *REPORT_FIELDS)

# --------------------------------------------------------------------------

class ResultStore:
    """The durable result store of a sweep: ``OUT/results.sqlite``.

    Tables: ``meta`` (key, value), ``plan`` (index, run_id unique, params) of
    the latest sweep written into the folder and how far it is written
    (``meta.planned``), ``runs`` (run_id primary key, params, status, error,
    result JSON, elapsed, worker, finished, and the result's
    :data:`REPORT_FIELDS` as columns).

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
            self.db.execute("CREATE TABLE IF NOT EXISTS provenance (key TEXT PRIMARY KEY, value TEXT NOT NULL)")
            # who writes the store now (one row a sweep process) and which planned runs each has taken
            self.db.execute("CREATE TABLE IF NOT EXISTS writers (owner TEXT PRIMARY KEY, host TEXT NOT NULL, "
                            "pid INTEGER NOT NULL, started REAL NOT NULL, heartbeat REAL NOT NULL, "
                            "plan_key TEXT NOT NULL, sweep TEXT NOT NULL)")
            self.db.execute("CREATE TABLE IF NOT EXISTS claims (run_id TEXT PRIMARY KEY, owner TEXT NOT NULL)")
            have = {r[1] for r in self.db.execute("PRAGMA table_info(runs)")}
            if "provenance" not in have:
                self.db.execute("ALTER TABLE runs ADD COLUMN provenance TEXT")
            for name, kind in REPORT_FIELDS.items():   # a schema-1 store: its runs' fields filled once
                if name not in have:
                    self.db.execute(f'ALTER TABLE runs ADD COLUMN "{name}" {kind}')
            if "certified" not in have:
                self.db.execute("UPDATE runs SET " + ", ".join(
                    f'"{k}" = json_extract(result, \'$.{k}\')' for k in REPORT_FIELDS))
            self.db.execute("INSERT OR REPLACE INTO meta VALUES ('schema', ?)", (_SCHEMA_VERSION,))
            # one plan row per distinct run: a duplicate of the expansion is planned (and run) once
            self.db.execute("CREATE UNIQUE INDEX IF NOT EXISTS plan_run_id ON plan (run_id)")

    def _tx(self):
        db = self.db

        class _Tx:
            def __enter__(self):
                db.execute("BEGIN IMMEDIATE")

            def __exit__(self, et, ev, tb):
                db.execute("COMMIT" if et is None else "ROLLBACK")
        return _Tx()

    def begin_plan(self, spec: SweepSpec, key: str) -> int:
        """Start or resume the plan of ``spec``; return how many of its runs are planned already.

        ``key`` identifies the sweep's definition (:attr:`~fmu_switch.sweep.plan.Plan.key`): the same
        key resumes the plan written so far; another starts it anew (the stored
        runs stay, and the ones the new plan shares are not run again).

        Parameters
        ----------
        spec : SweepSpec
            The sweep (its file and description go into the meta table).
        key : str
            Its definition's hash.
        """
        with self._tx():
            if self.meta("plan_key") != key:
                self.db.execute("DELETE FROM plan")
                self.db.execute("INSERT OR REPLACE INTO meta VALUES ('planned', '0')")
            for k, v in (("plan_key", key), ("spec", json.dumps(spec.to_dict())), ("sweep_file", spec.text),
                         ("base_scenario", json.dumps(scenario_doc(spec.scenario)))):
                self.db.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (k, v))
        return self.planned()

    def planned(self) -> int:
        """How many runs of the expansion the plan holds (0 .. the sweep's count)."""
        return int(self.meta("planned") or 0)

    def extend_plan(self, runs: Sequence[RunSpec], planned: int) -> None:
        """Add a chunk of runs to the plan (a duplicate id keeps its first index) in one transaction.

        ``planned`` only grows: two processes of one sweep (``--join``) plan the same chunks.
        """
        with self._tx():
            self.db.executemany("INSERT OR IGNORE INTO plan VALUES (?, ?, ?)",
                                [(r.index, r.run_id, json.dumps(r.params)) for r in runs])
            self.db.execute("INSERT OR REPLACE INTO meta VALUES ('planned', ?)",
                            (str(max(planned, self.planned())),))

    # ---------------------------------------------------------------- writers

    def writers(self) -> list[dict]:
        """The live processes writing this store (stale entries removed first)."""
        with self._tx():
            self._drop_stale_writers()
        rows = self.db.execute("SELECT owner, host, pid, started, heartbeat, plan_key, sweep FROM writers "
                               "ORDER BY started").fetchall()
        return [dict(zip(("owner", "host", "pid", "started", "heartbeat", "plan_key", "sweep"), r)) for r in rows]

    def _drop_stale_writers(self) -> None:
        """Forget writers that are gone: a dead process on this host, or no heartbeat for WRITER_STALE_S."""
        import os
        import socket
        host, now = socket.gethostname(), time.time()
        for owner, w_host, pid, beat in self.db.execute("SELECT owner, host, pid, heartbeat FROM writers").fetchall():
            dead = now - beat > WRITER_STALE_S
            if w_host == host and not dead:
                try:
                    os.kill(pid, 0)
                except ProcessLookupError:
                    dead = True
                except PermissionError:        # alive, someone else's
                    pass
            if dead:
                self.db.execute("DELETE FROM writers WHERE owner = ?", (owner,))
        self.db.execute("DELETE FROM claims WHERE owner NOT IN (SELECT owner FROM writers)")

    def register_writer(self, plan_key: str, sweep: str, *, join: bool = False) -> str:
        """Become a writer of this store; return the owner id for :meth:`claim` and :meth:`release_writer`.

        Parameters
        ----------
        plan_key : str
            The sweep definition's hash (:attr:`~fmu_switch.sweep.plan.Plan.key`).
        sweep : str
            Its name, for the other writers' messages.
        join : bool
            Share the remaining runs with the live writers of the *same*
            definition; otherwise a live writer is an error.

        Raises
        ------
        SweepFileError
            Another live process writes the store (without ``join``), or one of
            another definition does (with it); the message names it and what to do.
        """
        import os
        import socket
        host, pid, now = socket.gethostname(), os.getpid(), time.time()
        owner = f"{host}:{pid}:{now:.6f}"
        with self._tx():
            self._drop_stale_writers()
            others = self.db.execute("SELECT host, pid, started, plan_key, sweep FROM writers").fetchall()
            for o_host, o_pid, started, key, name in others:
                since = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(started))
                who = f"sweep `{name}` (pid {o_pid} on {o_host}, since {since})"
                if not join:
                    raise SweepFileError(
                        f"{self.path} is being written by {who}; wait for it to end, `--join` to share its "
                        "remaining runs (the same sweep file only), or give another --out")
                if key != plan_key:
                    raise SweepFileError(
                        f"{self.path} is being written by {who}, a different sweep definition: `--join` "
                        "shares the runs of the same sweep only; wait for it to end, or give another --out")
            self.db.execute("INSERT INTO writers VALUES (?, ?, ?, ?, ?, ?, ?)",
                            (owner, host, pid, now, now, plan_key, sweep))
        return owner

    def heartbeat(self, owner: str) -> None:
        """Say this writer is alive (the runner does so every few seconds from a thread)."""
        with self._tx():
            self.db.execute("UPDATE writers SET heartbeat = ? WHERE owner = ?", (time.time(), owner))

    def release_writer(self, owner: str) -> None:
        """Stop being a writer: the runs it took and did not store are free again."""
        with self._tx():
            self.db.execute("DELETE FROM claims WHERE owner = ?", (owner,))
            self.db.execute("DELETE FROM writers WHERE owner = ?", (owner,))

    def claim(self, owner: str, run_ids: Sequence[str], *, include_failed: bool = True) -> set[str]:
        """Take the runs of ``run_ids`` that are neither stored nor taken by a live writer; return them.

        One transaction, so two writers of one sweep never take the same run.

        Parameters
        ----------
        owner : str
            :meth:`register_writer`'s id.
        run_ids : sequence of str
        include_failed : bool
            ``False``: a stored run with ``status = 'error'`` may be taken again.
        """
        ids = list(dict.fromkeys(run_ids))
        with self._tx():
            stored = self.stored_among(ids, include_failed=include_failed)
            free = [r for r in ids if r not in stored]
            self.db.executemany("INSERT OR IGNORE INTO claims VALUES (?, ?)", [(r, owner) for r in free])
            mine: set[str] = set()
            for a in range(0, len(free), 900):
                part = free[a:a + 900]
                mine.update(r for (r,) in self.db.execute(
                    f"SELECT run_id FROM claims WHERE owner = ? AND run_id IN ({','.join('?' * len(part))})",
                    [owner, *part]))
        return mine

    def stored_among(self, run_ids: Sequence[str], *, include_failed: bool = True) -> set[str]:
        """Which of ``run_ids`` are stored (without ``status = 'error'`` ones unless ``include_failed``)."""
        cond = "" if include_failed else f" AND {_NOT_FAILED}"
        found: set[str] = set()
        ids = list(run_ids)
        for a in range(0, len(ids), 900):
            part = ids[a:a + 900]
            q = f"SELECT run_id FROM runs WHERE run_id IN ({','.join('?' * len(part))}){cond}"
            found.update(r[0] for r in self.db.execute(q, part))
        return found

    def unfinished(self, *, include_failed: bool = True, page: int = 4096):
        """The planned runs not stored, in plan order, a page at a time: ``(index, run_id, params)``.

        Parameters
        ----------
        include_failed : bool
            ``False``: stored runs with ``status = 'error'`` count as unfinished.
        page : int
            Rows read at a time (the store may be written between pages).
        """
        cond = "" if include_failed else f" AND r.{_NOT_FAILED}"
        last = -1
        while True:
            rows = self.db.execute(
                "SELECT p.idx, p.run_id, p.params FROM plan p WHERE p.idx > ? AND NOT EXISTS "
                f"(SELECT 1 FROM runs r WHERE r.run_id = p.run_id{cond}) ORDER BY p.idx LIMIT ?",
                (last, page)).fetchall()
            if not rows:
                return
            for idx, rid, params in rows:
                yield idx, rid, json.loads(params)
            last = rows[-1][0]

    def stored_in_plan(self, *, include_failed: bool = True) -> int:
        """How many planned runs are stored (without ``status = 'error'`` ones unless ``include_failed``)."""
        cond = "" if include_failed else f" WHERE r.{_NOT_FAILED}"
        return self.db.execute(f"SELECT COUNT(*) FROM plan p JOIN runs r ON r.run_id = p.run_id{cond}").fetchone()[0]

    def add_provenance(self, provenance: dict) -> str:
        """Keep what a sweep's runs ran (:attr:`~fmu_switch.sweep.plan.Plan.provenance`); return its key.

        Parameters
        ----------
        provenance : dict
        """
        import hashlib
        text = json.dumps(provenance, sort_keys=True)
        key = hashlib.sha256(text.encode()).hexdigest()[:16]
        with self._tx():
            self.db.execute("INSERT OR IGNORE INTO provenance VALUES (?, ?)", (key, text))
        return key

    def provenance_of(self, run_id: str) -> dict | None:
        """What a stored run ran (None for a run stored before provenance was kept).

        Parameters
        ----------
        run_id : str
        """
        row = self.db.execute("SELECT p.value FROM runs r JOIN provenance p ON p.key = r.provenance "
                              "WHERE r.run_id = ?", (run_id,)).fetchone()
        return None if row is None else json.loads(row[0])

    def add(self, records: Sequence[dict], provenance: str | None = None) -> None:
        """Store finished runs, all in one transaction.

        Parameters
        ----------
        records : sequence of dict
            ``run_id, params, result, elapsed, worker`` each.
        provenance : str, optional
            Key of what they ran (:meth:`add_provenance`).
        """
        now = time.time()
        with self._tx():
            self.db.executemany(
                f"INSERT OR REPLACE INTO runs ({', '.join(map(_quoted, _RUN_COLUMNS))}) "
                f"VALUES ({', '.join('?' * len(_RUN_COLUMNS))})",
                [(r["run_id"], json.dumps(r["params"]), r["result"]["status"], r["result"].get("error"),
                  json.dumps(r["result"], allow_nan=False), r.get("elapsed"), r.get("worker"), now, provenance,
                  *(r["result"].get(k) for k in REPORT_FIELDS))
                 for r in records])
            self.db.executemany("DELETE FROM claims WHERE run_id = ?", [(r["run_id"],) for r in records])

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


def _quoted(name: str) -> str:
    return f'"{name}"'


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


_LEAD = ("status", "error", "certified", "condition", "Lambda", "bouncing", "bounces", "off_wall",
         "settled_losses")
_PAGE = 5_000


def _page_records(rows) -> list[dict]:
    """Table records of ``(index, run_id, params, status, result, elapsed, worker)`` rows."""
    recs = []
    for idx, rid, params, status, result, elapsed, worker in rows:
        rec = {"index": idx, "run_id": rid, **json.loads(params)}
        res = json.loads(result) if result else {}
        rec["status"] = status or "pending"
        rec.update({k: v for k, v in res.items() if k != "status"})
        rec.update(elapsed=elapsed, worker=worker)
        recs.append(rec)
    return recs


def _ordered(columns, params) -> list[str]:
    lead = [c for c in dict.fromkeys(["index", "run_id", *params, *_LEAD]) if c in columns]
    tail = [c for c in ("elapsed", "worker") if c in columns]
    return [*lead, *[c for c in columns if c not in lead and c not in tail], *tail]


def iter_table(out: str | Path, *, page: int = _PAGE):
    """The sweep's table (:func:`load_table`) a page of runs at a time, every page with the same columns.

    Memory is one page whatever the run count; ``sweep-report --table`` writes
    ``runs.csv`` from it.

    Parameters
    ----------
    out : str or Path
        Output folder of the sweep.
    page : int
        Runs a page.

    Yields
    ------
    pandas.DataFrame
        Consecutive runs of the plan, in plan order.
    """
    import pandas as pd
    with ResultStore(out, create=False) as store:
        params = list(json.loads(store.db.execute("SELECT params FROM plan ORDER BY idx LIMIT 1").fetchone()[0])
                      if store.db.execute("SELECT 1 FROM plan LIMIT 1").fetchone() else [])
        keys = [k for (k,) in store.db.execute(
            "SELECT j.key FROM plan p JOIN runs r ON r.run_id = p.run_id, json_each(r.result) j "
            "WHERE j.key != 'status' GROUP BY j.key ORDER BY MIN(p.idx), MIN(j.id)")]
        columns = _ordered(["index", "run_id", *params, "status", *keys, "elapsed", "worker"], params)
        last = -1
        while True:
            rows = store.db.execute(
                "SELECT p.idx, p.run_id, p.params, r.status, r.result, r.elapsed, r.worker FROM plan p "
                "LEFT JOIN runs r ON r.run_id = p.run_id WHERE p.idx > ? ORDER BY p.idx LIMIT ?",
                (last, page)).fetchall()
            if not rows:
                return
            last = rows[-1][0]
            yield pd.DataFrame(_page_records(rows)).reindex(columns=columns)


def load_table(out: str | Path, *, plan_only: bool = True):
    """The sweep's results as one DataFrame, one row per run in plan order.

    Every run's record whole (about 1.5 kB of memory a run): for a large store
    read :func:`iter_table` page by page, or the store in SQL; the report reads
    only the columns it needs (:func:`fmu_switch.sweep.report.report_table`).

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
    df = pd.DataFrame(_page_records(rows))
    return df[_ordered(list(df), json.loads(rows[0][2]) if rows else {})]
