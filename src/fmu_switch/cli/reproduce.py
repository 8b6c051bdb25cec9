"""``fmu-switch reproduce``: redo the paper's study into a folder."""

from __future__ import annotations

import argparse
import sys

__all__ = ["register"]


def _reproduce(args: argparse.Namespace) -> int:
    from ..reproduction import RATE, reproduce
    rate = RATE if args.rate is None else args.rate
    # progress (a line per run and per phase) on stderr as it happens; results on stdout
    r = reproduce(args.out, rate=rate, progress=lambda line: print(line, file=sys.stderr, flush=True))
    held = r.claims["held"]
    print(f"\n{len(r.claims)} claims of Sections IV and V-D: {int(held.sum())} held, "
          f"{int((~held).sum())} not held (see claims.csv and the README for why)")
    for _, c in r.claims.iterrows():
        print(f"  [{'held' if c['held'] else 'NOT '}] {c['claim']}: paper {c['paper']}, ours {c['measured']}")
    print(f"\nrate of the reproduction: {rate:g} Hz; whole run {r.seconds:.1f} s")
    print(f"results in {r.out.resolve()}")
    return 0


def register(sub) -> None:
    """Add the ``reproduce`` sub-command.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers of ``fmu-switch``.
    """
    p = sub.add_parser("reproduce", help="reproduce the paper's figures and numbers",
                       description="Run paper-fig2, -fig3, -fig5 (and the reduced wrist model) on the "
                                   "reference FMUs; write CSVs, summary, claims and figures.")
    p.add_argument("--out", default="reproduction", help="output folder (default: reproduction)")
    p.add_argument("--rate", type=float, help="controller rate of the main runs [Hz] (default 100000)")
    p.set_defaults(func=_reproduce)
