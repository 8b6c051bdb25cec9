"""Cost of a box certificate (fmu_switch.certify), side by side in one run.

* the issue's targets: a 3-parameter box around paper-fig2 (k_e, b_e, M within
  +-20 %, b_f = 2e4) and a 7-parameter box of paper-fig5 (M, k_e, b_e, k_p, k_d,
  k_t within +-5 %, b_t in [205, 226] N s/m: its worst corner is within 1 % of Λ = 1);
* growth with the number of parameters: paper-fig5 boxes of 1 .. 7 parameters,
  each +-5 % (b_t in [205, 226]);
* growth with the closeness to Λ = 1: the paper-fig2 box of k_e, b_e, M at
  +-20 % with b_f just above the box's own bound (13671.1 N s/m, at which its
  worst corner has Λ = 1) by a relative gap of 1e-1 .. 1e-5.

Prints sub-boxes examined and the median wall time of ``--repeats`` runs, and
each cost relative to the first row of its table. Run:
``.venv/bin/python bench/bench_certify.py [--repeats 3]``.
"""

import argparse
import os
import statistics
import time

from fmu_switch.stability import certify

BOX_FIG2 = {"k_e": (8e5, 1.2e6), "b_e": (8.0, 12.0), "M": (0.8, 1.2)}
NOMINAL_FIG5 = {"M": 1.0, "k_e": 1e6, "b_e": 10.0, "k_p": 4000.0, "k_d": 80.0, "k_t": 5e4}
BT = (205.0, 226.0)
BOUND_FIG2 = 13671.1   # design("paper-fig2", "b_f", box=BOX_FIG2).limit_value, rounded


def fig5_box(names):
    box = {"b_t": BT}
    for n in names:
        v = NOMINAL_FIG5[n]
        box[n] = (0.95 * v, 1.05 * v)
    return box


def measure(scenario, box, overrides, repeats):
    times, c = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        c = certify(scenario, box, overrides=overrides, max_boxes=500_000)
        times.append(time.perf_counter() - t0)
    return c, statistics.median(times)


def table(title, rows, repeats):
    print(f"\n{title}")
    print(f"{'case':<44} {'answer':<14} {'sub-boxes':>10} {'median s':>10} {'x first':>8}")
    first = None
    for label, scenario, box, overrides in rows:
        c, t = measure(scenario, box, overrides, repeats)
        first = first or t
        print(f"{label:<44} {c.answer:<14} {c.boxes:>10} {t:>10.3f} {t / first:>8.1f}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    load = os.getloadavg()[0]
    print(f"2 cores, load average {load:.2f} at the start; medians of {args.repeats}")
    certify("paper-fig2", {"b_f": (1e4, 2e4)})   # warm-up: imports, python-control
    table("targets (<= 10 s and <= 60 s)", [
        ("paper-fig2, k_e b_e M +-20 %, b_f = 2e4", "paper-fig2", BOX_FIG2, {"b_f": 2e4}),
        ("paper-fig5, 7 parameters", "paper-fig5", fig5_box(list(NOMINAL_FIG5)), None),
    ], args.repeats)
    names = list(NOMINAL_FIG5)
    table("growth with the number of parameters (paper-fig5, +-5 %, b_t in [205, 226])", [
        (f"{k + 1} parameter{'s' if k else ''}: b_t" + "".join(f", {n}" for n in names[:k]),
         "paper-fig5", fig5_box(names[:k]), None) for k in range(0, len(names) + 1)
    ], args.repeats)
    table("growth with the closeness to Lambda = 1 (paper-fig2, 3 parameters)", [
        (f"b_f = bound x (1 + {gap:g})", "paper-fig2", BOX_FIG2, {"b_f": BOUND_FIG2 * (1 + gap)})
        for gap in (1e-1, 1e-2, 1e-3, 1e-4, 1e-5)
    ], args.repeats)
    print(f"\nload average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
