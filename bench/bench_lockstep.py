"""Cost per run-step of the masters, side by side, against the native limit.

paper-fig2 at 100 kHz over 0.2 s (20,000 steps a run), the reference
RigidContact FMU (or ``--scenario paper-fig5 --rate 20000 --t-end 0.4``, the
wrist sweep's family on CompliantContact), in one process, each row the median
of several repeats:

* ``native loop (C)``: the law (3a)/(3b) in C calling the FMU's fmi2SetReal,
  fmi2DoStep, fmi2GetReal (bench/native_loop.c, compiled here): the limit;
* ``single-run master``: :func:`fmu_switch.cosim.run` (a lockstep batch of one
  with the paper's law, its DataFrame included);
* ``lockstep, N = ...``: :func:`fmu_switch.lockstep.run_lockstep` over N runs
  of the family (b_f varied), per run-step, set-up (references, initialisation)
  included and excluded;
* ``plain fmpy loop``: getReal / setReal / doStep through fmpy's API with the
  same law;
* ``N = 256: exchange, no law``: the compiled exchange of the 256 instances
  alone (F_c held, no law, no checks): the floor under the lockstep loop.

Prints the ratios to the native loop and the resident memory of the process
after each lockstep size (its peak grows with N: results, references and the N
FMU instances). Run: ``.venv/bin/python bench/bench_lockstep.py [--repeats 3]``.
Targets: lockstep at N >= 256 within 3x of the native loop per run-step.
"""

import argparse
import ctypes
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from fmu_switch import load_scenario
from fmu_switch.cosim import run
from fmu_switch.interface import plant_start_values
from fmu_switch.lockstep import run_lockstep, timing
from fmu_switch.plant import PlantFMU, reference_fmu
from fmu_switch.trajectory import trajectory_for

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))
from bench_cosim import plain_fmpy_loop  # noqa: E402  (the same plain loop as the co-simulation bench)


def native_library(tmp: Path):
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    out = tmp / "native_loop.so"
    subprocess.run([cc, "-O2", "-shared", "-fPIC", "-o", str(out), str(HERE / "native_loop.c")], check=True)
    lib = ctypes.CDLL(str(out))
    vp = ctypes.c_void_p
    lib.native_run.restype = ctypes.c_int
    lib.native_run.argtypes = [vp, vp, vp, vp, vp, vp, ctypes.c_size_t, ctypes.c_long, ctypes.c_double,
                               ctypes.c_double, vp, vp, vp, vp, vp, vp, vp]
    return lib


def native(lib, sc, plant):
    n = int(round((sc.t_end - sc.t0) * sc.rate))
    h = 1.0 / sc.rate
    t = sc.t0 + np.arange(n + 1) * h
    refs = [np.ascontiguousarray(a) for a in trajectory_for(sc)(t)]
    c = sc.controller
    gains = np.array([c.M_a, c.k_p, c.k_d, c.k_f, c.b_f])
    Y = np.zeros((n + 1, len(plant.output_names)))
    F = np.zeros(n + 1)
    plant.start(sc.t0, plant_start_values(sc), sc.t_end)
    fns = plant.step_functions
    set_a, step_a, get_a = fns.addresses
    p = lambda a: a.ctypes.data_as(ctypes.c_void_p)  # noqa: E731
    t0 = time.perf_counter()
    st = lib.native_run(fns.component, set_a, step_a, get_a, ctypes.addressof(fns.vr_in),
                        ctypes.addressof(fns.vr_out), Y.shape[1], n, sc.t0, h,
                        *(p(r) for r in refs), p(gains), p(Y), p(F))
    dt = time.perf_counter() - t0
    assert st == 0
    return dt / n, Y, F


def exchange_alone(sc, plants) -> float:
    """The compiled exchange of a batch with no law and no checks (F_c held at 5 N), per run-step.

    What the N instances cost by themselves: the floor under the lockstep
    loop, against the native loop's one hot instance.
    """
    from fmu_switch.cosim import DIVERGED
    from fmu_switch.fastpath import AdvanceContext, load_advance_many, make_context
    N, h = len(plants), 1.0 / sc.rate
    n = int(round((sc.t_end - sc.t0) * sc.rate))
    for p in plants:
        p.start(sc.t0, plant_start_values(sc), sc.t_end)
    w = len(plants[0].output_names)
    Y, F = np.zeros((n + 1, N, w)), np.full((n + 1, N), 5.0)
    ctxs = (AdvanceContext * N)(*[make_context(p, F[:, i], Y[:, i, :], sc.t0, h, row_stride=N * w, fc_stride=N)
                                  for i, p in enumerate(plants)])
    many = load_advance_many()
    active, status, flag = np.ones(N, np.uint8), np.zeros(N, np.int32), np.zeros(N, np.uint8)
    ptr = [a.ctypes.data_as(ctypes.c_void_p) for a in (active, status, flag)]
    count = ctypes.c_int(0)
    bound, count_ref = ctypes.c_double(DIVERGED), ctypes.byref(count)
    t0 = time.perf_counter()
    for k in range(n):
        many(ctxs, N, k, ptr[0], ptr[1], ptr[2], bound, count_ref)
    return (time.perf_counter() - t0) / (N * n)


def plain_fmpy(sc, plant):
    """The plain fmpy loop of bench_cosim.py, timed per step."""
    t0 = time.perf_counter()
    rows = plain_fmpy_loop(sc, plant)
    return (time.perf_counter() - t0) / (len(rows) - 1)


def rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--sizes", default="1,16,256,1024")
    ap.add_argument("--scenario", default="paper-fig2", help="paper-fig2 (rigid) or paper-fig5 (wrist)")
    ap.add_argument("--rate", type=float, default=100_000.0)
    ap.add_argument("--t-end", type=float, default=0.2, dest="t_end")
    args = ap.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    base = load_scenario(args.scenario, overrides={"rate": args.rate, "t_end": args.t_end})
    n = int(round(args.t_end * args.rate))
    model = "CompliantContact" if base.compliant else "RigidContact"
    vary = "b_t" if base.compliant else "b_f"
    load0 = os.getloadavg()[0]
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        lib = native_library(Path(tmp))
        with PlantFMU(reference_fmu(model)) as plant:
            run(base, plant)                          # warm-up: imports, the compiled exchange
            nat, single, plain = [], [], []
            for _ in range(args.repeats):
                dt, Yn, Fn = native(lib, base, plant)
                nat.append(dt)
                t0 = time.perf_counter()
                df = run(base, plant)
                single.append((time.perf_counter() - t0) / n)
                plain.append(plain_fmpy(base, plant))
            # the native loop computes the same run (its law is the same arithmetic)
            assert np.array_equal(Fn, df["F_c"].to_numpy())
            rows["native loop (C)"] = statistics.median(nat)
            rows["single-run master"] = statistics.median(single)
            rows["plain fmpy loop"] = statistics.median(plain)
        mem = {}
        for N in sizes:
            scs = [base.with_overrides({vary: getattr(base.wrist if base.compliant else base.controller, vary) + i})
                   for i in range(N)]
            plants = PlantFMU.instances(reference_fmu(model), N)
            times, loops, alone = [], [], []
            for _ in range(max(1, args.repeats if N <= 256 else 1)):
                t0 = time.perf_counter()
                run_lockstep(scs, plants)
                times.append((time.perf_counter() - t0) / (N * n))
                loops.append(timing["loop"] / (N * n))
                if N == 256:
                    alone.append(exchange_alone(base, plants))
            for p in reversed(plants):
                p.close()
            rows[f"lockstep, N = {N}"] = statistics.median(times)
            rows[f"  N = {N}: sample loop alone"] = statistics.median(loops)
            if alone:
                rows[f"  N = {N}: exchange, no law"] = statistics.median(alone)
            mem[N] = rss_mb()
    load1 = os.getloadavg()[0]
    limit = rows["native loop (C)"]
    print(f"{args.scenario} at {args.rate:g} Hz, {n} steps a run ({vary} varied); {os.cpu_count()} cores, "
          f"load average {load0:.2f} before, "
          f"{load1:.2f} after; median of {args.repeats}")
    print(f"  {'loop':24s} {'us per run-step':>16s} {'/ native':>9s}")
    for name, v in rows.items():
        print(f"  {name:24s} {1e6 * v:16.3f} {v / limit:9.1f}")
    print("  peak resident memory of this process after each lockstep size: "
          + ", ".join(f"N = {N}: {m:.0f} MB" for N, m in mem.items()))
    big = [v for k, v in rows.items() if k.startswith("lockstep") and int(k.split("= ")[1]) >= 256]
    loop = [v for k, v in rows.items() if k.endswith("sample loop alone") and int(k.split("= ")[1].split(":")[0]) >= 256]
    # (the whole batch: references, initialisation, the loop and the result tables)
    if big:
        print(f"  lockstep at N >= 256 / native = {min(big) / limit:.2f}x whole batch, "
              f"{min(loop) / limit:.2f}x sample loop (target <= 3)")


if __name__ == "__main__":
    main()
