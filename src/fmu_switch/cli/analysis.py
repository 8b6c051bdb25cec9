"""Sub-commands ``analyze``, ``design`` and ``map`` of ``fmu-switch``.

* ``fmu-switch analyze SCENARIO [--set NAME=VALUE ...] [--json] [--portrait FILE.png]``
* ``fmu-switch design SCENARIO --vary NAME [--target 1.0] [--range LO:HI] [--largest] [--box NAME=LO..HI ...] [--json]``
* ``fmu-switch certify SCENARIO --box NAME=LO..HI [--box ...] [--target 1.0] [--max-boxes N] [--json]``
* ``fmu-switch map SCENARIO --x NAME:LO:HI --y NAME:LO:HI --out FILE.png [--n N] [--target T]``

Bad input raises :class:`~fmu_switch.errors.ParameterError`, which
:func:`fmu_switch.cli.main` turns into a one-line message and exit status 2.
"""

from __future__ import annotations

import argparse
import json

from .options import add_set_option, overrides_from, scenario_help
from ..errors import ParameterError
from ..params import parse_number

#: fmu_switch.stability.box.MAX_BOXES, written out: the parser is built without importing the
#: analysis (pandas, python-control), which every other sub-command would pay for (test_certify checks it)
MAX_BOXES_DEFAULT = 50_000

__all__ = ["register"]


def _json_default(o):
    try:
        import numpy as np
        if isinstance(o, np.generic):
            return o.item()
    except ImportError:  # pragma: no cover
        pass
    raise TypeError(f"not JSON serializable: {type(o).__name__}")


def _dump(obj) -> str:
    return json.dumps(obj, indent=2, default=_json_default, allow_nan=False)


def _design_point(args: argparse.Namespace):
    """``(scenario, overrides)`` for the 1-DOF analysis: an arm scenario becomes its 1-DOF model at
    the contact point (``M = Lambda_n``), with the ``--set`` values applied to the arm."""
    from ..design_point import design_point
    return design_point(args.scenario, overrides_from(args))


def _cmd_analyze(args: argparse.Namespace) -> int:
    from ..stability import analyze
    scenario, overrides = _design_point(args)
    if args.portrait:
        from ..plots import phase_portrait
        phase_portrait(scenario, args.portrait, overrides=overrides)
    result = analyze(scenario, overrides=overrides)
    if args.json:
        print(_dump(result.to_dict()))
    else:
        print(result.report())
        if args.portrait:
            print(f"  phase portrait written to {args.portrait}")
    return 0


def _cmd_design(args: argparse.Namespace) -> int:
    from ..stability import design, parse_box
    lo = hi = None
    if args.range is not None:
        parts = args.range.split(":")
        if len(parts) != 2:
            raise ParameterError("--range", args.range, "the form LO:HI with 0 < LO < HI")
        lo, hi = (parse_number("--range", p) for p in parts)
    target = parse_number("--target", args.target)
    box = parse_box(args.box) if args.box else None
    scenario, overrides = _design_point(args)
    result = design(scenario, args.vary, target, overrides=overrides,
                    lo=lo, hi=hi, largest=args.largest, box=box, max_boxes=_max_boxes(args))
    print(_dump(result.to_dict()) if args.json else result.report())
    return 0


def _max_boxes(args: argparse.Namespace) -> int:
    text = args.max_boxes
    try:
        n = int(text)
    except (TypeError, ValueError):
        raise ParameterError("--max-boxes", text, "an integer >= 1 (sub-boxes examined)") from None
    if n < 1:
        raise ParameterError("--max-boxes", text, "an integer >= 1 (sub-boxes examined)")
    return n


def _cmd_certify(args: argparse.Namespace) -> int:
    from ..stability import certify, parse_box
    from ..arm.kinds import arm_kind
    box = parse_box(args.box) if args.box else {}
    target = parse_number("--target", args.target)
    if arm_kind(args.scenario) is not None:       # an arm: M is Lambda_n over a joint region
        if not args.joints:
            raise ParameterError("--joints", None, "joint ranges for an arm scenario, e.g. "
                                 "--joints q1=-0.8..-0.5 --joints q2=1.1..1.4 [rad]")
        if target != 1.0:
            raise ParameterError("--target", args.target, "1 for an arm region")
        from ..arm.region import certify_region
        from ..stability.box import parse_ranges
        joints = parse_ranges(args.joints, "--joints", "q2=1.1..1.4")
        result = certify_region(args.scenario, joints, box,
                                overrides=overrides_from(args), max_boxes=_max_boxes(args))
    else:
        if args.joints:
            raise ParameterError("--joints", args.joints[0], "an arm scenario (planar-press, panda-press)")
        if not box:
            raise ParameterError("--box", None, "at least one range NAME=LO..HI, e.g. k_e=1e5..1e7")
        result = certify(args.scenario, box, overrides=overrides_from(args), target=target,
                         max_boxes=_max_boxes(args))
    print(_dump(result.to_dict()) if args.json else result.report())
    return 0   # every answer is an answer: certified, not certified or undecided


def _cmd_map(args: argparse.Namespace) -> int:
    from ..stability import parse_axis, parse_box, stability_map
    x, y = parse_axis(args.x), parse_axis(args.y)
    target = parse_number("--target", args.target)
    if not args.out.lower().endswith(".png"):
        raise ParameterError("--out", args.out, "a file name ending in .png (the CSV goes beside it)")
    box = parse_box(args.box) if args.box else None
    scenario, overrides = _design_point(args)
    result = stability_map(scenario, x, y, overrides=overrides, n=args.n,
                           target=target, out=args.out, box=box, max_boxes=_max_boxes(args))
    df = result.data
    n_cert = int(df["guas"].sum())
    print(f"{result.png}: Lambda over {x[0]} x {y[0]} ({len(df)} points, {n_cert} certified)")
    print(f"{result.csv}: the same as CSV")
    if result.cells is not None:
        counts = result.cells["answer"].value_counts()
        print(f"{result.png.with_name(result.png.stem + '-box.csv')}: {len(result.cells)} cells, "
              f"{int(counts.get('certified', 0))} certified for the whole box, "
              f"{int(counts.get('undecided', 0))} undecided")
    return 0


def _add_box_options(p: argparse.ArgumentParser, required: bool) -> None:
    p.add_argument("--box", action="append", default=[], required=required, metavar="NAME=LO..HI",
                   help="a range of one parameter of Theorem 1 (repeatable): "
                        "M, b, k_e, b_e, k_p, k_d, k_f, b_f, k_t, b_t; NAME=V fixes one")
    p.add_argument("--max-boxes", default=str(MAX_BOXES_DEFAULT), metavar="N",
                   help=f"sub-boxes a certificate may examine before it answers 'undecided' "
                        f"(default {MAX_BOXES_DEFAULT})")


def register(subparsers) -> None:
    """Add ``analyze``, ``design``, ``certify`` and ``map`` to the ``fmu-switch`` parser.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        As returned by ``parser.add_subparsers``.
    """
    p = subparsers.add_parser(
        "analyze", help="certify a design with Theorem 1 (Lambda, visible eigenvectors)",
        description="Theorem 1 of Heck et al. on the error dynamics (7): per-mode poles and "
                    "eigenvectors, their visibility, Lambda_1, Lambda_2, Lambda, the verdict.")
    p.add_argument("scenario", help=scenario_help(what="an arm at its contact point, M = Lambda_n"))
    add_set_option(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--portrait", metavar="FILE.png", help="also write a phase portrait (Fig. 1)")
    p.set_defaults(func=_cmd_analyze)

    p = subparsers.add_parser(
        "design", help="smallest (or largest) value of one parameter that certifies the design",
        description="Bound on one parameter for Lambda < target or a visible eigenvector.")
    p.add_argument("scenario")
    p.add_argument("--vary", required=True, metavar="NAME",
                   help="b_f, b_t, k_t, k_d, k_p, k_f, M, b, k_e, b_e")
    p.add_argument("--target", default="1.0", help="required Lambda < TARGET, 0 < TARGET <= 1")
    p.add_argument("--range", metavar="LO:HI", help="search range (default: value x 1e-4 .. 1e4)")
    p.add_argument("--largest", action="store_true", help="find the largest certified value")
    _add_box_options(p, required=False)
    add_set_option(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_design)

    p = subparsers.add_parser(
        "certify", help="prove Theorem 1 for every point of a box of uncertain parameters",
        description="Theorem 1 for every wall, payload and gain in the given ranges: outward-rounded "
                    "interval bounds of Lambda (12)-(14) on sub-boxes (a proof, never a sample). "
                    "Answers 'certified', 'not certified' (with a counterexample that analyze "
                    "confirms) or 'undecided' (the budget ran out; the open sub-boxes are listed). "
                    "Exit status 0 for any answer, 2 for a bad request.")
    p.add_argument("scenario", help=scenario_help())
    _add_box_options(p, required=False)
    p.add_argument("--joints", action="append", default=[], metavar="qN=LO..HI",
                   help="an arm: a range of contact joint angles [rad] (repeatable); M = Lambda_n over "
                        "the region, enclosed for the planar arm, bounded by sampling for the Panda")
    p.add_argument("--target", default="1.0", help="prove Lambda < TARGET, 0 < TARGET <= 1 (default 1)")
    add_set_option(p)
    p.add_argument("--json", action="store_true",
                   help="print one JSON object: answer, counterexample, bound, boxes, time_s, ...")
    p.set_defaults(func=_cmd_certify)

    p = subparsers.add_parser(
        "map", help="stability map of Lambda over two parameters (PNG + CSV)",
        description="Lambda on a log grid of two parameters with the Lambda = target contour "
                    "and the visible-eigenvector regions hatched.")
    p.add_argument("scenario")
    p.add_argument("--x", required=True, metavar="NAME:LO:HI")
    p.add_argument("--y", required=True, metavar="NAME:LO:HI")
    p.add_argument("--out", required=True, metavar="FILE.png")
    p.add_argument("--n", type=int, default=61, help="grid points per axis (default 61)")
    p.add_argument("--target", default="1.0", help="contour level (default 1)")
    p.add_argument("--box", action="append", default=[], metavar="NAME=LO..HI",
                   help="a range of another parameter (repeatable): shade the cells certified for "
                        "every point of the box too")
    p.add_argument("--max-boxes", default="300", metavar="N",
                   help="sub-boxes each cell's certificate may examine (default 300)")
    add_set_option(p)
    p.set_defaults(func=_cmd_map)
