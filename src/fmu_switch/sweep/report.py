"""The report of a sweep: tables, the Theorem 1 confusion table, the map."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ParameterError, SweepFileError
from ..results import atomic_write, write_csv, write_text
from ..status import RunStatus
from .store import REPORT_FIELDS, ResultStore, iter_table, scenario_from_doc
from .worker import FAILED_STATUSES

__all__ = ["SweepReport", "SweepOverview", "sweep_report", "sweep_reports", "confusion_table", "report_table",
           "TABLE_RUNS"]

# --------------------------------------------------------------------------

def confusion_table(table):
    """Theorem 1 (certified / not) against the runs (bouncing / not).

    Parameters
    ----------
    table : pandas.DataFrame
        Columns ``status``, ``certified``, ``bouncing`` (:func:`load_table`).

    Counts over the runs with ``status == "ok"`` where both the verdict and
    the label are defined; rows ``certified``, ``not certified``, columns
    ``bouncing``, ``no bouncing``, with totals.
    """
    import pandas as pd
    ok = table.loc[(table["status"] == RunStatus.OK) & table["certified"].notna() & table["bouncing"].notna(),
                   ["certified", "bouncing"]]        # two columns, not a copy of the whole table
    c, b = ok["certified"].to_numpy(dtype=bool), ok["bouncing"].to_numpy(dtype=bool)
    ct = pd.DataFrame([[int(np.sum(c & b)), int(np.sum(c & ~b))], [int(np.sum(~c & b)), int(np.sum(~c & ~b))]],
                      index=["certified", "not certified"], columns=["bouncing", "no bouncing"])
    return _totals(ct)


@dataclass
class SweepReport:
    """What :func:`sweep_report` found and wrote.

    Attributes
    ----------
    out : Path
        The sweep's output folder.
    sweep : str
        Its name in the store.
    confusion : pandas.DataFrame
        :func:`confusion_table`.
    status : pandas.Series
        Runs per status.
    aggregates : dict of pandas.DataFrame
        Per swept parameter: runs, bouncing and certified fractions, mean
        metrics per value (grid parameters) or per decile bin (random ones).
    files : dict
        Name -> Path of what was written.
    text : str
        The printed summary.
    """

    out: Path
    sweep: str
    confusion: Any
    status: Any
    aggregates: dict
    files: dict = field(default_factory=dict)
    text: str = ""

    @property
    def table(self):
        """The columns the report counted, one row per planned run (:func:`report_table`, read on first use)."""
        if not hasattr(self, "_table"):
            self._table = report_table(self.out, sweep=self.sweep)
        return self._table


#: runs up to which the report writes ``runs.csv`` unless told: the table of a million runs is
#: about 600 MB of CSV and takes longer to write than the rest of the report
TABLE_RUNS = 100_000
#: planned runs up to which the map draws a marker a run; beyond, the runs are counted per cell
_MAP_MARKERS = 20_000
_METRICS = ("peak_force", "contact_losses", "bounces", "force_rms_settled", "Lambda")


def _pages(store: ResultStore, params, page: int):
    """The selected sweep's planned runs' report columns, a page at a time, as ``name -> numpy array``.

    ``index``, the swept parameters, the result's numeric
    :data:`~fmu_switch.sweep.store.REPORT_FIELDS` and ``elapsed`` as floats
    (NaN where undefined); ``status`` (``"pending"`` for runs not stored) and
    ``condition`` as object arrays.
    """
    order = ["index", *params, "status", *REPORT_FIELDS, "elapsed"]
    select = ["p.idx", *("json_extract(p.params, ?)" for _ in params), "r.status",
              *(f'r."{k}"' for k in REPORT_FIELDS), "r.elapsed"]
    paths = [f'$."{p}"' for p in params]
    last = -1
    while True:
        rows = store.db.execute(
            f"SELECT {', '.join(select)} FROM plan p LEFT JOIN runs r ON r.run_id = p.run_id "
            "WHERE p.sweep = ? AND p.idx > ? ORDER BY p.idx LIMIT ?", (*paths, store.sweep, last, page)).fetchall()
        if not rows:
            return
        last = rows[-1][0]
        cols = {}
        for j, name in enumerate(order):
            values = [r[j] for r in rows]
            if name == "status":
                cols[name] = np.array(["pending" if v is None else v for v in values], dtype=object)
            elif REPORT_FIELDS.get(name) == "TEXT":
                cols[name] = np.array(values, dtype=object)
            else:
                cols[name] = np.array(values, dtype=float)
        yield cols


def report_table(out: str | Path, *, sweep: str | None = None, page: int = 20_000):
    """The columns the report counts, one row per planned run, read in SQL.

    ``index``, the swept parameters, ``status`` (``"pending"`` for runs not
    stored), the result's :data:`~fmu_switch.sweep.store.REPORT_FIELDS`
    (``certified`` and ``bouncing`` as 1.0 / 0.0, NaN where undefined), and
    ``elapsed``: about 100 bytes a run, where
    :func:`~fmu_switch.sweep.store.load_table` holds every field (1.5 kB).
    :func:`sweep_report` itself never holds it: it counts page by page.

    Parameters
    ----------
    out : str or Path
        Output folder of the sweep.
    sweep : str, optional
        Which sweep of the store; default: the only one.
    page : int
        Rows read at a time.

    Returns
    -------
    pandas.DataFrame
    """
    import pandas as pd
    with ResultStore(out, create=False) as store:
        store.select(sweep)
        params = _swept(store)
        parts = list(_pages(store, params, page))
    cols = {k: np.concatenate([p[k] for p in parts]) if parts else np.array([]) for k in
            ["index", *params, "status", *REPORT_FIELDS, "elapsed"]}
    table = pd.DataFrame({k: (pd.Categorical(v) if v.dtype == object else v) for k, v in cols.items()})
    table["index"] = table["index"].astype(np.int64)
    return table


def _swept(store: ResultStore) -> list[str]:
    spec = store.info("spec")
    return [*spec.get("grid", {}), *spec.get("random", {})]


class _Tally:
    """The report's counts and sums, added up a page at a time (memory: the map's points, not the table)."""

    def __init__(self, spec: dict, bins: dict, cells=None):
        self.cells = cells                        # a large sweep's map: runs counted per cell
        self.grid = {k: np.unique(np.asarray(v, dtype=float)) for k, v in (spec.get("grid") or {}).items()}
        self.bins = bins                          # random parameter -> its decile edges
        self.status: dict = {}
        self.confusion = np.zeros((2, 2), dtype=np.int64)    # [certified, not] x [bouncing, no bouncing]
        self.condition: dict = {}
        self.unlabeled = 0
        self.first_failed: list = []              # plan indices of the first five failed runs
        self.elapsed: list = []
        self.points: list = []
        names = [*self.grid, *self.bins]
        size = {k: len(self.grid[k]) if k in self.grid else len(bins[k]) - 1 for k in names}
        self.sums = {k: {c: np.zeros(size[k]) for c in ("runs", *self._means())} for k in names}
        self.counts = {k: {c: np.zeros(size[k]) for c in self._means()} for k in names}

    @staticmethod
    def _means():
        return ("bouncing", "certified", *_METRICS)

    def add(self, cols: dict, axes) -> None:
        st = cols["status"]
        for v, n in zip(*np.unique(st, return_counts=True)):
            self.status[v] = self.status.get(v, 0) + int(n)
        ok = st == RunStatus.OK.value
        cert, bnc = cols["certified"], cols["bouncing"]
        both = ok & ~np.isnan(cert) & ~np.isnan(bnc)
        c, b = cert[both] == 1, bnc[both] == 1
        self.confusion += [[np.sum(c & b), np.sum(c & ~b)], [np.sum(~c & b), np.sum(~c & ~b)]]
        labeled = ok & ~np.isnan(bnc)
        self.unlabeled += int(np.sum(ok & np.isnan(bnc)))
        cond = np.array(["n/a" if v is None else v for v in cols["condition"][labeled]], dtype=object)
        for key, n in zip(*np.unique(np.char.add(cond.astype(str), np.where(bnc[labeled] == 1, "|1", "|0")),
                                     return_counts=True)):
            self.condition[key] = self.condition.get(key, 0) + int(n)
        if len(self.first_failed) < 5:
            failed = cols["index"][np.isin(st, FAILED_STATUSES)]
            self.first_failed += [int(i) for i in failed[:5 - len(self.first_failed)]]
        el = cols["elapsed"]
        self.elapsed.append(el[~np.isnan(el)])
        for name in self.sums:
            v = cols[name][ok]
            group = (np.searchsorted(self.grid[name], v) if name in self.grid
                     else np.clip(np.searchsorted(self.bins[name], v, side="left") - 1, 0, len(self.bins[name]) - 2))
            size = len(self.sums[name]["runs"])
            self.sums[name]["runs"] += np.bincount(group, minlength=size)
            for m in self._means():
                x = cols[m][ok]
                valid = ~np.isnan(x)
                self.sums[name][m] += np.bincount(group[valid], weights=x[valid], minlength=size)
                self.counts[name][m] += np.bincount(group[valid], minlength=size)
        if axes:
            code = np.full(len(st), -1, dtype=np.int8)       # -1 pending, 0 no bouncing, 1 bouncing, 2 failed
            code[ok & (bnc == 0)], code[ok & (bnc == 1)] = 0, 1
            code[np.isin(st, FAILED_STATUSES)] = 2
            if self.cells is not None:
                from ..plots.maps import count_outcomes
                count_outcomes(self.cells, cols[axes[0]], cols[axes[1]], code)
            else:
                self.points.append((cols[axes[0]], cols[axes[1]], code))

    def aggregate(self, name: str):
        """Runs, bouncing and certified fractions, mean metrics per value (or bin) of ``name``; observed only."""
        import pandas as pd
        s, n = self.sums[name], self.counts[name]
        with np.errstate(invalid="ignore", divide="ignore"):
            out = {"runs": s["runs"].astype(np.int64), "bouncing": s["bouncing"] / n["bouncing"],
                   "certified": s["certified"] / n["certified"],
                   **{f"mean_{m}": s[m] / n[m] for m in _METRICS}}
        if name in self.grid:
            index = pd.Index(self.grid[name], name=name)
        else:
            index = pd.IntervalIndex.from_breaks(self.bins[name], closed="right", name=name)
        df = pd.DataFrame(out, index=index)
        return df[df["runs"] > 0]

    def confusion_table(self):
        """:func:`confusion_table` of what was added."""
        import pandas as pd
        ct = pd.DataFrame(self.confusion, index=["certified", "not certified"], columns=["bouncing", "no bouncing"])
        return _totals(ct)

    def condition_table(self):
        """Runs per Theorem 1 condition (NaN as "n/a") and simulated bouncing, as ``pandas.crosstab`` shows it."""
        import pandas as pd
        by: dict = {}
        for key, n in self.condition.items():
            cond, flag = key.rsplit("|", 1)
            by.setdefault(cond, {})["bouncing" if flag == "1" else "no bouncing"] = n
        df = pd.DataFrame.from_dict(by, orient="index").fillna(0).astype(np.int64).sort_index()
        df = df[[c for c in ("bouncing", "no bouncing") if c in df]]
        df.index.name, df.columns.name = "condition", "simulation"
        return df

    def map_table(self, axes):
        """The runs' map coordinates and outcome, as :func:`~fmu_switch.plots.plot_sweep_map` reads a table."""
        import pandas as pd
        x, y, code = (np.concatenate(p) for p in zip(*self.points))
        status = pd.Categorical.from_codes(np.array([0, 1, 1, 2], dtype=np.int8)[code + 1],
                                           categories=["pending", RunStatus.OK.value, RunStatus.ERROR.value])
        bouncing = np.array([np.nan, 0.0, 1.0, np.nan])[code + 1]
        return pd.DataFrame({axes[0]: x, axes[1]: y, "status": status, "bouncing": bouncing})


def _totals(ct):
    ct = ct.fillna(0).astype(int)
    ct.index.name, ct.columns.name = "Theorem 1", "simulation"
    ct["total"] = ct.sum(axis=1)
    ct.loc["total"] = ct.sum(axis=0)
    return ct


def _value_range(spec: dict, name: str) -> tuple[float, float]:
    """The values a swept parameter takes: its grid's smallest and largest, or its random range."""
    if name in (spec.get("grid") or {}):
        return min(spec["grid"][name]), max(spec["grid"][name])
    lo, hi, _ = spec["random"][name]
    return lo, hi


def _decile_edges(store: ResultStore, params, spec: dict, page: int) -> dict:
    """Edges of ``pandas.qcut(values, 10)`` of each random parameter over its ok runs (a first pass)."""
    import pandas as pd
    names = list(spec.get("random") or {})
    if not names:
        return {}
    values: dict = {k: [] for k in names}
    for cols in _pages(store, params, page):
        ok = cols["status"] == RunStatus.OK.value
        for k in names:
            values[k].append(cols[k][ok])
    edges = {}
    for k in names:
        v = np.concatenate(values[k]) if values[k] else np.array([])
        if len(v) == 0:
            edges[k] = np.array([0.0, 1.0])
            continue
        _, e = pd.qcut(v, q=min(10, max(1, len(np.unique(v)))), duplicates="drop", retbins=True)
        edges[k] = e
    return edges


def sweep_report(out: str | Path, *, sweep: str | None = None, x: str | None = None, y: str | None = None,
                 folder: str | Path | None = None, n_map: int = 121, table: bool | None = None) -> SweepReport:
    """Report of a sweep: status, aggregates, confusion table, stability map, and the runs' table.

    Everything is counted in streaming passes over the store (SQL pages of the
    columns it needs; a second pass for the decile bins of random parameters),
    so that a store of a million runs is reported in seconds and in the memory
    of its map's points; ``runs.csv`` is streamed page by page.

    Parameters
    ----------
    out : str or Path
        Output folder of the sweep.
    sweep : str, optional
        Which sweep of the store (a store holds several named ones side by
        side); default: the only one. :func:`sweep_reports` reports them all.
    x, y : str, optional
        Axes of the map; default the sweep file's ``[map]``, else the first
        two swept parameters.
    folder : str or Path, optional
        Where to write; default ``OUT/report``.
    n_map : int
        Grid points per axis of the Λ field behind the map.
    table : bool, optional
        Write ``runs.csv`` (every field of every planned run); default: when
        the plan has at most :data:`TABLE_RUNS` runs.

    Returns
    -------
    SweepReport
        Files: ``runs.csv`` (see ``table``), ``status.csv``, ``confusion.csv``,
        ``by_<name>.csv`` per swept parameter, ``summary.txt``, ``map.png``
        (when two swept parameters enter Theorem 1).

    Raises
    ------
    SweepFileError
        No store in ``out``, no sweep ``sweep`` in it (or several and none
        named), or a map axis that was not swept.
    """
    import pandas as pd
    out = Path(out)
    page = 20_000
    with ResultStore(out, create=False) as store:
        this = store.select(sweep)
        spec = store.info("spec")
        base_doc = store.info("base_scenario")
        swept = _swept(store)
        axes = (x, y) if x and y else tuple(spec.get("map") or swept[:2])
        if x or y:
            if not (x and y):
                raise ParameterError("x" if not x else "y", None, "both map axes x and y, or neither")
            for a in (x, y):
                if a not in swept:
                    raise SweepFileError(f"map axis `{a}` is not allowed; expected one of the parameters "
                                         f"sweep `{this}` varies: {', '.join(swept) or '(none)'}")
        planned = store.db.execute("SELECT COUNT(*) FROM plan WHERE sweep = ?", (this,)).fetchone()[0]
        in_others, in_none = store.outside()     # stored runs of the store's other sweeps, of earlier definitions
        others = [n for n in store.sweep_names() if n != this]
        draw = len(axes) == 2 and bool(base_doc) and planned > 0     # a plan not yet written has nothing to map
        cells = None
        if draw and planned > _MAP_MARKERS:      # a marker a run would cost the memory of the table
            from ..plots.maps import outcome_cells
            cells = outcome_cells(*(_value_range(spec, a) for a in axes))
        tally = _Tally(spec, _decile_edges(store, swept, spec, page), cells)
        for cols in _pages(store, swept, page):
            tally.add(cols, axes if draw else None)
        failed_rows = store.db.execute(           # the first five failed runs, found by the pass
            "SELECT r.run_id, r.status, r.error FROM plan p JOIN runs r ON r.run_id = p.run_id "
            f"WHERE p.sweep = ? AND p.idx IN ({', '.join('?' * len(tally.first_failed))}) ORDER BY p.idx",
            (this, *tally.first_failed)).fetchall()
    folder = Path(folder) if folder is not None else out / "report"
    folder.mkdir(parents=True, exist_ok=True)
    files = {}
    write_table = planned <= TABLE_RUNS if table is None else bool(table)
    if write_table:
        files["runs"] = folder / "runs.csv"
        _write_runs_csv(out, this, files["runs"])
    status = pd.Series(tally.status, dtype=np.int64).sort_values(ascending=False, kind="stable")
    status = status.rename_axis("status").rename("runs")
    files["status"] = folder / "status.csv"
    write_csv(status, files["status"], index=True)
    ct = tally.confusion_table()
    files["confusion"] = folder / "confusion.csv"
    write_csv(ct, files["confusion"], index=True)
    aggregates = {}
    for name in swept:
        aggregates[name] = tally.aggregate(name)
        files[f"by_{name}"] = folder / f"by_{name}.csv"
        write_csv(aggregates[name], files[f"by_{name}"], index=True)
    text = _summary_text(spec, planned, status, ct, tally, failed_rows)
    if in_others:
        text += (f"\nthe store also holds {in_others:,} runs of its other sweeps "
                 f"({', '.join(f'`{n}`' for n in others)}): `fmu-switch sweep-report {out}` reports them all "
                 "side by side, --sweep NAME one of them\n")
    if in_none:
        text += (f"\nthe store also holds {in_none:,} runs that are in no sweep's plan (an earlier definition "
                 f"of a sweep into {out}): fmu_switch.sweep.load_table(out, plan_only=False) reads every stored "
                 "run\n")
    if not write_table:
        text += (f"\nruns.csv not written for {planned:,} runs (more than {TABLE_RUNS:,}): "
                 "`fmu-switch sweep-report --table` writes it, or read the store with fmu_switch.sweep.iter_table\n")
    if draw:
        png = folder / "map.png"
        from ..plots import plot_sweep_map     # the report is a job: it draws
        _, note = plot_sweep_map(None if cells is not None else tally.map_table(axes),
                                 scenario_from_doc(json.loads(base_doc)), axes, swept, png, n_map,
                                 failed_statuses=FAILED_STATUSES, cells=cells)
        files["map"] = png
        if note:
            text += f"\nmap: {note}\n"
    files["summary"] = folder / "summary.txt"
    text += "\nwrote " + ", ".join(str(p) for p in files.values()) + "\n"
    write_text(files["summary"], text)
    return SweepReport(out, this, ct, status, aggregates, files, text)


@dataclass
class SweepOverview:
    """The sweeps of one store side by side (:func:`sweep_reports`).

    Attributes
    ----------
    table : pandas.DataFrame
        One row per sweep: its planned runs, runs per status (a failed or
        pending status only where some sweep has it), and the four cells of its
        Theorem 1 confusion table (``certified & bouncing``, ...).
    reports : dict of SweepReport
        Sweep name -> its whole report (written to ``FOLDER/NAME``).
    files : dict
        Name -> Path of what was written besides the reports (``sweeps.csv``,
        ``summary.txt``).
    text : str
        The printed summary: the table, then each sweep's summary.
    """

    table: Any
    reports: dict
    files: dict
    text: str


def sweep_reports(out: str | Path, *, folder: str | Path | None = None, **options) -> SweepOverview:
    """Report every sweep of a store, each in its own folder, and the sweeps side by side.

    Parameters
    ----------
    out : str or Path
        Output folder of the sweeps.
    folder : str or Path, optional
        Where to write; default ``OUT/report``. Sweep ``NAME`` is reported to
        ``FOLDER/NAME``; ``FOLDER/sweeps.csv`` holds ``SweepOverview.table``.
    **options
        ``x``, ``y``, ``n_map``, ``table`` of :func:`sweep_report`, for every sweep.

    Returns
    -------
    SweepOverview
    """
    import pandas as pd
    with ResultStore(out, create=False) as store:
        names = store.sweep_names()
        if not names:
            store.select()                   # raises: the store holds no sweep yet
        in_none = store.unplanned()
    folder = Path(folder) if folder is not None else Path(out) / "report"
    reports = {n: sweep_report(out, sweep=n, folder=folder / n, **options) for n in names}
    rows = {}
    for n, r in reports.items():
        ct = r.confusion
        rows[n] = {"runs": int(r.status.sum()), **{k: int(r.status.get(k, 0)) for k in
                                                    ("ok", *FAILED_STATUSES, "pending")},
                   **{f"{v} & {b}": int(ct.loc[v, b]) for v in ("certified", "not certified")
                      for b in ("bouncing", "no bouncing")}}
    table = pd.DataFrame.from_dict(rows, orient="index").rename_axis("sweep")
    table = table.loc[:, (table != 0).any(axis=0) | ~table.columns.isin([*FAILED_STATUSES, "pending"])]
    files = {"sweeps": folder / "sweeps.csv", "summary": folder / "summary.txt"}
    write_csv(table, files["sweeps"], index=True)
    text = f"{out}: {len(names)} sweeps side by side\n{table.to_string()}\n"
    if in_none:
        text += (f"the store also holds {in_none:,} runs that are in no sweep's plan (earlier definitions); "
                 "fmu_switch.sweep.load_table(out, plan_only=False) reads every stored run\n")
    text += "\nwrote " + ", ".join(str(p) for p in files.values()) + "\n"
    write_text(files["summary"], text)
    text += "".join(f"\n--- sweep `{n}` ---\n{r.text}" for n, r in reports.items())
    return SweepOverview(table, reports, files, text)


def _write_runs_csv(out: Path, sweep: str, path: Path) -> None:
    """``runs.csv`` from :func:`~fmu_switch.sweep.store.iter_table`, a page at a time, atomically."""
    with atomic_write(path) as tmp, open(tmp, "w", newline="", encoding="utf-8") as fh:
        for i, page in enumerate(iter_table(out, sweep=sweep)):
            page.to_csv(fh, index=False, header=i == 0)


def _summary_text(spec, n, status, ct, tally, failed_rows) -> str:
    lines = [f"sweep {spec.get('name', '?')}: {n} runs of {spec.get('scenario', '?')} "
             f"({', '.join(f'{k} {v}' for k, v in status.items())})"]
    fixed = spec.get("fixed") or {}
    if fixed:
        lines.append("  fixed: " + ", ".join(f"{k} = {v:g}" for k, v in fixed.items()))
    for k, v in (spec.get("grid") or {}).items():
        lines.append(f"  grid {k}: {len(v)} values in [{min(v):g}, {max(v):g}]")
    for k, (lo, hi, log) in (spec.get("random") or {}).items():
        lines.append(f"  random {k}: {'log-' if log else ''}uniform on [{lo:g}, {hi:g}], "
                     f"{spec.get('samples')} samples, seed {spec.get('seed')}")
    lines.append("")
    lines.append("Theorem 1 vs simulated persistent bouncing (runs with status ok):")
    lines.append(ct.to_string())
    cb, cn = ct.loc["certified", "bouncing"], ct.loc["certified", "no bouncing"]
    nb, nn = ct.loc["not certified", "bouncing"], ct.loc["not certified", "no bouncing"]
    lines.append(f"  certified but bouncing after the transient: {cb} (Theorem 1 ii lets bouncing "
                 f"occur and decay; only i.a, i.b.* promise none)")
    if nb + nn:
        lines.append(f"  not certified yet no bouncing (conservatism): {nn} of {nb + nn} "
                     f"({100.0 * nn / (nb + nn):.1f} %)")
    if cb + cn:
        lines.append(f"  certified and no bouncing: {cn} of {cb + cn}")
    if tally.condition:
        lines.append("By Theorem 1 condition (i.a, i.b.*: a visible eigenvector, bounceless; "
                     "ii: Lambda < 1, bouncing decays; none: not certified):")
        lines.append(tally.condition_table().to_string())
    if tally.unlabeled:
        lines.append(f"  {tally.unlabeled} ok runs without a label (no contact, or too late for a settled window)")
    failed = sum(v for k, v in status.items() if k in FAILED_STATUSES)
    if failed:
        lines.append("")
        lines.append(f"failed runs: {failed}; first errors:")
        for rid, st, err in failed_rows:
            lines.append(f"  {rid} {st}: {err}")
    el = np.concatenate(tally.elapsed) if tally.elapsed else np.array([])
    if len(el):
        lines.append(f"\ntime per run: median {np.median(el) * 1e3:.1f} ms, "
                     f"total {np.sum(el):.1f} s of worker time")
    return "\n".join(lines) + "\n"
