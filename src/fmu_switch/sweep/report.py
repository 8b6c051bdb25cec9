"""The report of a sweep: tables, the Theorem 1 confusion table, the map."""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    pass
else:  # pragma: no cover
    pass

import numpy as np

from ..errors import ParameterError, SweepFileError
from ..results import write_csv, write_text
from ..status import RunStatus
from .store import ResultStore, load_table, scenario_from_doc
from .worker import FAILED_STATUSES

__all__ = ["SweepReport", "sweep_report", "confusion_table"]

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
    ok = table[(table["status"] == RunStatus.OK) & table["certified"].notna() & table["bouncing"].notna()]
    cert = ok["certified"].astype(bool).map({True: "certified", False: "not certified"})
    bnc = ok["bouncing"].astype(bool).map({True: "bouncing", False: "no bouncing"})
    ct = pd.crosstab(cert, bnc).reindex(index=["certified", "not certified"],
                                        columns=["bouncing", "no bouncing"], fill_value=0)
    ct = ct.fillna(0).astype(int)
    ct.index.name, ct.columns.name = "Theorem 1", "simulation"
    ct["total"] = ct.sum(axis=1)
    ct.loc["total"] = ct.sum(axis=0)
    return ct


@dataclass
class SweepReport:
    """What :func:`sweep_report` found and wrote.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per run (:func:`load_table`).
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

    table: Any
    confusion: Any
    status: Any
    aggregates: dict
    files: dict = field(default_factory=dict)
    text: str = ""


def sweep_report(out: str | Path, *, x: str | None = None, y: str | None = None,
                 folder: str | Path | None = None, n_map: int = 121) -> SweepReport:
    """Report of a sweep: CSV table, aggregates, confusion table, stability map.

    Parameters
    ----------
    out : str or Path
        Output folder of the sweep.
    x, y : str, optional
        Axes of the map; default the sweep file's ``[map]``, else the first
        two swept parameters.
    folder : str or Path, optional
        Where to write; default ``OUT/report``.
    n_map : int
        Grid points per axis of the Λ field behind the map.

    Returns
    -------
    SweepReport
        Files: ``runs.csv``, ``status.csv``, ``confusion.csv``,
        ``by_<name>.csv`` per swept parameter, ``summary.txt``, ``map.png``
        (when two swept parameters enter Theorem 1).

    Raises
    ------
    SweepFileError
        No store in ``out``, or a map axis that was not swept.
    """
    import pandas as pd
    out = Path(out)
    with ResultStore(out, create=False) as store:
        spec = json.loads(store.meta("spec") or "{}")
        base_doc = store.meta("base_scenario")
    table = load_table(out)
    folder = Path(folder) if folder is not None else out / "report"
    folder.mkdir(parents=True, exist_ok=True)
    files = {}
    swept = [*spec.get("grid", {}), *spec.get("random", {})]
    files["runs"] = folder / "runs.csv"
    write_csv(table, files["runs"])
    status = table["status"].value_counts().rename_axis("status").rename("runs")
    files["status"] = folder / "status.csv"
    write_csv(status, files["status"], index=True)
    if "certified" not in table:
        table["certified"] = None
    if "bouncing" not in table:
        table["bouncing"] = None
    ct = confusion_table(table)
    files["confusion"] = folder / "confusion.csv"
    write_csv(ct, files["confusion"], index=True)
    aggregates = {}
    ok = table[table["status"] == RunStatus.OK].copy()
    metrics = [c for c in ("peak_force", "contact_losses", "bounces", "force_rms_settled", "Lambda") if c in ok]
    for name in swept:
        if name not in ok:
            continue
        key = ok[name] if name in spec.get("grid", {}) else pd.qcut(ok[name], q=min(10, max(1, ok[name].nunique())),
                                                                      duplicates="drop")
        agg = ok.groupby(key, observed=True).agg(
            runs=(name, "size"),
            bouncing=("bouncing", lambda s: s.dropna().astype(float).mean()),
            certified=("certified", lambda s: s.dropna().astype(float).mean()),
            **{f"mean_{m}": (m, "mean") for m in metrics})
        aggregates[name] = agg
        files[f"by_{name}"] = folder / f"by_{name}.csv"
        write_csv(agg, files[f"by_{name}"], index=True)
    axes = (x, y) if x and y else tuple(spec.get("map") or swept[:2])
    if x or y:
        if not (x and y):
            raise ParameterError("x" if not x else "y", None, "both map axes x and y, or neither")
        for a in (x, y):
            if a not in swept:
                raise SweepFileError(f"map axis `{a}` is not allowed; expected one of the swept "
                                     f"parameters: {', '.join(swept) or '(none)'}")
    text = _summary_text(spec, table, status, ct)
    if len(axes) == 2 and base_doc:
        png = folder / "map.png"
        from ..plots import plot_sweep_map     # the report is a job: it draws
        _, note = plot_sweep_map(table, scenario_from_doc(json.loads(base_doc)), axes, swept, png, n_map,
                                 failed_statuses=FAILED_STATUSES)
        files["map"] = png
        if note:
            text += f"\nmap: {note}\n"
    files["summary"] = folder / "summary.txt"
    text += "\nwrote " + ", ".join(str(p) for p in files.values()) + "\n"
    write_text(files["summary"], text)
    return SweepReport(table, ct, status, aggregates, files, text)


def _summary_text(spec, table, status, ct) -> str:
    import pandas as pd
    n = len(table)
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
    ok = table[(table["status"] == RunStatus.OK) & table["bouncing"].notna()]
    if len(ok) and "condition" in ok:
        by = pd.crosstab(ok["condition"].fillna("n/a").rename("condition"),
                         ok["bouncing"].astype(bool).map({True: "bouncing", False: "no bouncing"})
                         .rename("simulation"))
        lines.append("By Theorem 1 condition (i.a, i.b.*: a visible eigenvector, bounceless; "
                     "ii: Lambda < 1, bouncing decays; none: not certified):")
        lines.append(by.to_string())
    unlabeled = int(((table["status"] == RunStatus.OK) & table["bouncing"].isna()).sum())
    if unlabeled:
        lines.append(f"  {unlabeled} ok runs without a label (no contact, or too late for a settled window)")
    failed = table[table["status"].isin(FAILED_STATUSES)]
    if len(failed):
        lines.append("")
        lines.append(f"failed runs: {len(failed)}; first errors:")
        for _, r in failed.head(5).iterrows():
            lines.append(f"  {r['run_id']} {r['status']}: {r.get('error')}")
    el = table["elapsed"].dropna() if "elapsed" in table else []
    if len(el):
        lines.append(f"\ntime per run: median {np.median(el) * 1e3:.1f} ms, "
                     f"total {np.sum(el):.1f} s of worker time")
    return "\n".join(lines) + "\n"
