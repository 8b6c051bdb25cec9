"""``fmu-switch sweep`` and ``fmu-switch sweep-report``: parameter sweeps on Dask."""

from __future__ import annotations

import argparse
import functools
import sys

__all__ = ["register"]


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, found {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, found {v}")
    return v


def _sweep(args: argparse.Namespace) -> int:
    from ..sweep import load_sweep
    spec = load_sweep(args.file)
    where = (f"the scheduler at {args.scheduler}" if args.scheduler
             else f"a local cluster of {args.workers or 'one worker per core'}"
             + (" workers" if args.workers else ""))
    print(f"sweep {spec.name}: {len(spec)} runs of {spec.scenario.name} at {spec.scenario.rate:g} Hz, "
          f"t_end {spec.scenario.t_end:g} s; swept {', '.join(spec.swept) or 'nothing'}; on {where}",
          flush=True)
    from ..sweep.runner import estimate, run_sweep
    est = estimate(spec, args.workers, args.out)
    print(f"  {est.text()}", flush=True)
    if args.dry_run:
        print("  dry run: nothing run, nothing written")
        return 0
    s = run_sweep(spec, args.out, workers=args.workers, scheduler=args.scheduler, batch=args.batch,
                  retry_failed=args.retry_failed, progress=not args.quiet, join=args.join)
    if s.skipped:
        print(f"  {s.skipped} of {s.planned} runs already in the store, skipped")
    if s.done:
        print(f"  ran {s.done} runs ({s.failed} failed) in {s.wall:.1f} s on {s.workers} workers, "
              f"{s.rate:.1f} runs/s, {s.batches} tasks")
    print(f"  store {s.store}; report with: fmu-switch sweep-report {args.out}")
    return 0


def _report(args: argparse.Namespace) -> int:
    from ..sweep import ResultStore, sweep_report, sweep_reports
    with ResultStore(args.dir, create=False) as store:
        several = args.sweep is None and len(store.sweep_names()) > 1
    report = sweep_reports if several else functools.partial(sweep_report, sweep=args.sweep)
    r = report(args.dir, x=args.x, y=args.y, folder=args.report_dir, table=args.table)
    sys.stdout.write(r.text)
    return 0


def register(sub) -> None:
    """Add the ``sweep`` and ``sweep-report`` sub-commands.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-command table of ``fmu-switch``.
    """
    p = sub.add_parser("sweep", help="run a parameter sweep on Dask into a resumable store",
                       description="Expand a sweep file (TOML: scenario, rate, t_end, [set], [grid], "
                                   "[random]) into runs; co-simulate each, with its metrics, bouncing "
                                   "label and Theorem 1 verdict, on a Dask cluster. Each finished batch "
                                   "is committed to DIR/results.sqlite; rerunning resumes.")
    p.add_argument("file", help="sweep file (TOML)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (result store)")
    p.add_argument("--workers", type=_positive_int, metavar="N",
                   help="worker processes of the local cluster (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="submit to an existing Dask scheduler, e.g. tcp://host:8786")
    p.add_argument("--batch", type=_positive_int, metavar="N",
                   help="runs per Dask task (default: the file's `batch`, else automatic)")
    p.add_argument("--retry-failed", action="store_true",
                   help="run again the stored runs that raised an exception (status error)")
    p.add_argument("--join", action="store_true",
                   help="share the remaining runs with a sweep of the same file already writing --out "
                        "(each run is taken by one of them); without it such a store is refused")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.add_argument("--dry-run", action="store_true",
                   help="print the run count and the estimated time and store size, then exit "
                        "(nothing run, nothing written)")
    p.set_defaults(func=_sweep)

    r = sub.add_parser("sweep-report", help="table, aggregates, confusion table and map of a sweep",
                       description="Read DIR/results.sqlite and write DIR/report/: runs.csv, "
                                   "status.csv, confusion.csv (Theorem 1 certified/not vs simulated "
                                   "bouncing/not), by_<parameter>.csv, summary.txt and map.png "
                                   "(runs over the certified region and the Lambda = 1 contour). "
                                   "A store that holds several named sweeps (their files' `name`) is "
                                   "reported sweep by sweep into DIR/report/NAME/, with sweeps.csv "
                                   "side by side; --sweep NAME reports one.")
    r.add_argument("dir", help="output folder of a sweep")
    r.add_argument("--sweep", metavar="NAME", help="the sweep of the store to report (default: every one)")
    r.add_argument("--x", help="map x axis (a swept parameter)")
    r.add_argument("--y", help="map y axis (a swept parameter)")
    r.add_argument("--report-dir", metavar="DIR", help="where to write (default DIR/report)")
    r.add_argument("--table", action=argparse.BooleanOptionalAction, default=None,
                   help="write runs.csv, every field of every run (default: for plans of up to "
                        "100,000 runs; a million runs make about 600 MB of CSV)")
    r.set_defaults(func=_report)
