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
import time
from pathlib import Path
from typing import Sequence

from ..errors import SweepFileError
from ..params import Scenario
from ..status import RunStatus
from .spec import RunSpec, SweepSpec

__all__ = ["ResultStore", "load_table", "iter_table", "REPORT_FIELDS", "scenario_doc", "scenario_from_doc", "STORE_NAME"]

#: file name of the result store inside the output folder
STORE_NAME = "results.sqlite"
_SCHEMA_VERSION = "3"
#: what a schema-2 store kept of its one sweep in ``meta``: schema 3 keeps it per sweep in ``sweeps``
_SWEEP_META = ("plan_key", "planned", "spec", "sweep_file", "base_scenario")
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

    Tables: ``meta`` (key, value), ``sweeps`` (one row per named sweep: its
    definition's key, how far its plan is written, its file and description),
    ``plan`` (sweep, index, run_id unique within the sweep, params), ``runs``
    (run_id primary key, params, status, error, result JSON, elapsed, worker,
    finished, and the result's :data:`REPORT_FIELDS` as columns; a run that
    two sweeps share is stored once), and the writers' tables.

    The plan methods (:meth:`planned`, :meth:`extend_plan`, :meth:`unfinished`,
    :meth:`stored_in_plan`) read the sweep chosen by :meth:`begin_plan` (a
    writer) or :meth:`select` (a reader).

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
            self.db.execute("CREATE TABLE IF NOT EXISTS sweeps (name TEXT PRIMARY KEY, plan_key TEXT NOT NULL, "
                            "planned INTEGER NOT NULL, spec TEXT, sweep_file TEXT, base_scenario TEXT, "
                            "started REAL NOT NULL)")
            self._plan_per_sweep()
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
            # one plan row per distinct run of a sweep: a duplicate of the expansion is planned (and run) once
            self.db.execute("CREATE UNIQUE INDEX IF NOT EXISTS plan_sweep_run_id ON plan (sweep, run_id)")
            self.db.execute("CREATE INDEX IF NOT EXISTS plan_run_id_any ON plan (run_id)")
        names = self.sweep_names()
        #: the sweep the plan methods read: the only one of the store, else chosen by begin_plan or select
        self.sweep: str | None = names[0] if len(names) == 1 else None

    def _plan_per_sweep(self) -> None:
        """Create the plan table, or give a schema-2 store's one plan the name of its sweep (inside a transaction)."""
        have = {r[1] for r in self.db.execute("PRAGMA table_info(plan)")}
        if "sweep" in have:
            return
        self.db.execute("CREATE TABLE plan_3 (sweep TEXT NOT NULL, idx INTEGER NOT NULL, run_id TEXT NOT NULL, "
                        "params TEXT NOT NULL, PRIMARY KEY (sweep, idx))")
        if have:                                    # schema 2: one unnamed plan, its sweep in meta
            old = {k: v for k, v in self.db.execute(
                f"SELECT key, value FROM meta WHERE key IN ({', '.join('?' * len(_SWEEP_META))})", _SWEEP_META)}
            name = str(json.loads(old.get("spec") or "{}").get("name") or "sweep")
            if "plan_key" in old:
                self.db.execute("INSERT INTO sweeps VALUES (?, ?, ?, ?, ?, ?, ?)",
                                (name, old["plan_key"], int(old.get("planned") or 0), old.get("spec"),
                                 old.get("sweep_file"), old.get("base_scenario"), time.time()))
            self.db.execute("INSERT INTO plan_3 SELECT ?, idx, run_id, params FROM plan", (name,))
            self.db.execute("DROP TABLE plan")
            self.db.execute(f"DELETE FROM meta WHERE key IN ({', '.join('?' * len(_SWEEP_META))})", _SWEEP_META)
        self.db.execute("ALTER TABLE plan_3 RENAME TO plan")

    def _tx(self):
        db = self.db

        class _Tx:
            def __enter__(self):
                db.execute("BEGIN IMMEDIATE")

            def __exit__(self, et, ev, tb):
                db.execute("COMMIT" if et is None else "ROLLBACK")
        return _Tx()

    def begin_plan(self, spec: SweepSpec, key: str) -> int:
        """Start or resume the plan of the sweep named ``spec.name``; return how many of its runs are planned.

        ``key`` identifies the sweep's definition (:attr:`~fmu_switch.sweep.plan.Plan.key`): the same
        key resumes the plan written so far; another (the file was edited)
        plans that sweep anew (its stored runs stay, and the ones the new plan
        shares are not run again). Sweeps of other names keep their plans: a
        store holds several side by side. The sweep becomes the one the plan
        methods read.

        Parameters
        ----------
        spec : SweepSpec
            The sweep (its name, file and description go into the sweeps table).
        key : str
            Its definition's hash.
        """
        name = spec.name
        with self._tx():
            row = self.db.execute("SELECT plan_key FROM sweeps WHERE name = ?", (name,)).fetchone()
            docs = (json.dumps(spec.to_dict()), spec.text, json.dumps(scenario_doc(spec.scenario)))
            if row is None:
                self.db.execute("INSERT INTO sweeps VALUES (?, ?, 0, ?, ?, ?, ?)", (name, key, *docs, time.time()))
            else:
                if row[0] != key:
                    self.db.execute("DELETE FROM plan WHERE sweep = ?", (name,))
                    self.db.execute("UPDATE sweeps SET planned = 0 WHERE name = ?", (name,))
                self.db.execute("UPDATE sweeps SET plan_key = ?, spec = ?, sweep_file = ?, base_scenario = ? "
                                "WHERE name = ?", (key, *docs, name))
        self.sweep = name
        return self.planned()

    def sweep_names(self) -> list[str]:
        """The names of the sweeps the store holds, oldest first."""
        return [n for (n,) in self.db.execute("SELECT name FROM sweeps ORDER BY started, name")]

    def select(self, name: str | None = None) -> str:
        """Make ``name`` the sweep the plan methods read; return it.

        Parameters
        ----------
        name : str, optional
            A sweep of the store; default: the only one.

        Raises
        ------
        SweepFileError
            No such sweep, no sweep at all, or several and none named (the
            message lists them).
        """
        names = self.sweep_names()
        if name is None and len(names) == 1:
            name = names[0]
        elif name is None:
            raise SweepFileError(
                f"{self.path} holds no sweep yet; run `fmu-switch sweep FILE --out {self.folder}` first" if not names
                else f"{self.path} holds {len(names)} sweeps ({', '.join(f'`{n}`' for n in names)}): name one "
                     "with --sweep NAME (sweep=NAME in Python), or report them all side by side without it")
        elif name not in names:
            raise SweepFileError(f"sweep `{name}` is not in {self.path}; allowed: "
                                 f"{', '.join(f'`{n}`' for n in names) or '(none yet)'}")
        self.sweep = name
        return name

    def info(self, field: str):
        """A field of the selected sweep's row: ``plan_key``, ``planned``, ``spec``, ``sweep_file``, ``base_scenario``.

        ``spec`` comes back as a dict (``{}`` before any sweep is selected).

        Parameters
        ----------
        field : str
        """
        if field not in _SWEEP_META:
            raise ValueError(f"field {field!r} is not allowed; expected one of {', '.join(_SWEEP_META)}")
        row = None if self.sweep is None else self.db.execute(
            f"SELECT {field} FROM sweeps WHERE name = ?", (self.sweep,)).fetchone()
        value = None if row is None else row[0]
        if field == "spec":
            return json.loads(value or "{}")
        return int(value or 0) if field == "planned" else value

    def planned(self) -> int:
        """How many runs of the selected sweep's expansion its plan holds (0 .. the sweep's count)."""
        return self.info("planned")

    def extend_plan(self, runs: Sequence[RunSpec], planned: int) -> None:
        """Add a chunk of runs to the selected sweep's plan (a duplicate id keeps its first index), one transaction.

        ``planned`` only grows: two processes of one sweep (``--join``) plan the same chunks.
        """
        with self._tx():
            self.db.executemany("INSERT OR IGNORE INTO plan VALUES (?, ?, ?, ?)",
                                [(self.sweep, r.index, r.run_id, json.dumps(r.params)) for r in runs])
            self.db.execute("UPDATE sweeps SET planned = MAX(planned, ?) WHERE name = ?", (planned, self.sweep))

    def outside(self) -> tuple[int, int]:
        """Stored runs outside the selected sweep's plan: ``(in other sweeps' plans, in no plan)``.

        A run in no plan was planned by an earlier definition of a sweep (its file was edited).
        """
        n_other = self.db.execute(
            "SELECT COUNT(*) FROM runs r WHERE NOT EXISTS (SELECT 1 FROM plan p WHERE p.sweep = ? AND "
            "p.run_id = r.run_id) AND EXISTS (SELECT 1 FROM plan q WHERE q.sweep != ? AND q.run_id = r.run_id)",
            (self.sweep, self.sweep)).fetchone()[0]
        return int(n_other), self.unplanned()

    def unplanned(self) -> int:
        """Stored runs in no sweep's plan (of earlier definitions of a sweep)."""
        return int(self.db.execute("SELECT COUNT(*) FROM runs r WHERE NOT EXISTS "
                                   "(SELECT 1 FROM plan p WHERE p.run_id = r.run_id)").fetchone()[0])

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
        """The selected sweep's planned runs not stored, in plan order, a page at a time: ``(index, run_id, params)``.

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
                "SELECT p.idx, p.run_id, p.params FROM plan p WHERE p.sweep = ? AND p.idx > ? AND NOT EXISTS "
                f"(SELECT 1 FROM runs r WHERE r.run_id = p.run_id{cond}) ORDER BY p.idx LIMIT ?",
                (self.sweep, last, page)).fetchall()
            if not rows:
                return
            for idx, rid, params in rows:
                yield idx, rid, json.loads(params)
            last = rows[-1][0]

    def stored_in_plan(self, *, include_failed: bool = True) -> int:
        """How many of the selected sweep's planned runs are stored (without ``status = 'error'`` ones unless
        ``include_failed``)."""
        cond = "" if include_failed else f" AND r.{_NOT_FAILED}"
        return self.db.execute(f"SELECT COUNT(*) FROM plan p JOIN runs r ON r.run_id = p.run_id WHERE p.sweep = ?"
                               f"{cond}", (self.sweep,)).fetchone()[0]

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


def iter_table(out: str | Path, *, sweep: str | None = None, page: int = _PAGE):
    """A sweep's table (:func:`load_table`) a page of runs at a time, every page with the same columns.

    Memory is one page whatever the run count; ``sweep-report --table`` writes
    ``runs.csv`` from it.

    Parameters
    ----------
    out : str or Path
        Output folder of the sweep.
    sweep : str, optional
        Which sweep of the store (:meth:`ResultStore.select`); default: the only one.
    page : int
        Runs a page.

    Yields
    ------
    pandas.DataFrame
        Consecutive runs of the plan, in plan order.
    """
    import pandas as pd
    with ResultStore(out, create=False) as store:
        name = store.select(sweep)
        first = store.db.execute("SELECT params FROM plan WHERE sweep = ? ORDER BY idx LIMIT 1", (name,)).fetchone()
        params = list(json.loads(first[0])) if first else []
        keys = [k for (k,) in store.db.execute(
            "SELECT j.key FROM plan p JOIN runs r ON r.run_id = p.run_id, json_each(r.result) j "
            "WHERE p.sweep = ? AND j.key != 'status' GROUP BY j.key ORDER BY MIN(p.idx), MIN(j.id)", (name,))]
        columns = _ordered(["index", "run_id", *params, "status", *keys, "elapsed", "worker"], params)
        last = -1
        while True:
            rows = store.db.execute(
                "SELECT p.idx, p.run_id, p.params, r.status, r.result, r.elapsed, r.worker FROM plan p "
                "LEFT JOIN runs r ON r.run_id = p.run_id WHERE p.sweep = ? AND p.idx > ? ORDER BY p.idx LIMIT ?",
                (name, last, page)).fetchall()
            if not rows:
                return
            last = rows[-1][0]
            yield pd.DataFrame(_page_records(rows)).reindex(columns=columns)


def load_table(out: str | Path, *, sweep: str | None = None, plan_only: bool = True):
    """A sweep's results as one DataFrame, one row per run in plan order.

    Every run's record whole (about 1.5 kB of memory a run): for a large store
    read :func:`iter_table` page by page, or the store in SQL; the report reads
    only the columns it needs (:func:`fmu_switch.sweep.report.report_table`).

    Parameters
    ----------
    out : str or Path
        Output folder of the sweep.
    sweep : str, optional
        Which sweep of the store (:meth:`ResultStore.select`); default: the
        only one (a store of several asks for the name).
    plan_only : bool
        Only the runs of the sweep's plan (with ``status = "pending"`` for
        those not finished); ``False``: every stored run of every sweep
        (``index`` empty), ``sweep`` ignored.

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
                "FROM plan p LEFT JOIN runs r ON r.run_id = p.run_id WHERE p.sweep = ? ORDER BY p.idx",
                (store.select(sweep),)).fetchall()
        else:
            rows = store.db.execute(
                "SELECT NULL, run_id, params, status, result, elapsed, worker FROM runs "
                "ORDER BY finished, run_id").fetchall()
    df = pd.DataFrame(_page_records(rows))
    return df[_ordered(list(df), json.loads(rows[0][2]) if rows else {})]
