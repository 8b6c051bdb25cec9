"""Cost of one panda-press run (0.26 s simulated, 10 kHz, b_f = 20) per plant, side by side.

In one process, interleaved, repeated: the compiled run (the PandaPlant FMU compiled from C
generated from the model, Dormand-Prince 5(4) at tol 1e-11, the C law with the exchange in C
between the loop's checked rows: the default ``simulate_panda``), its two halves alone (the
compiled FMU replaying the run's torques, set-step-get in C; the C law on the run's rows, one
ctypes call a sample), the pythonfmu PandaPlant FMU (pinocchio ABA, DOP853 at rtol 1e-9) and the scipy
reference (CRBA/RNEA, DOP853 at rtol 1e-9) under the pinocchio law, MuJoCo (Euler, 10 us, the
default impedance), and the pinocchio law alone (the same loop on a fixed state). Prints the
machine's load, the median wall time per run, per sample, the ratios to the compiled run and
whether the target of issue 21 (a run in <= 0.13 s: twice real time) is met, beside the
process's CPU time (what wall time would be on an unloaded core: the machine is shared).

Then a panda-press family of N runs (``--family``, default 16; b_f from 20 to 36000 N s/m
geometrically) in lockstep (``simulate_panda_batch``: one compiled call advances every run
sample by sample), unpooled and on pooled instances (as a sweep task runs it), per run, against
the same N runs one by one (unpooled and pooled), interleaved; medians, the ratios and ``uptime`` before
and after.
Run: ``.venv/bin/python bench/bench_panda.py [--repeats 5] [--quick] [--family 16]``
(``--quick``: the compiled cases only).
"""

import argparse
import ctypes
import os
import statistics
import subprocess
import time

import numpy as np

from fmu_switch.arm.loop import run_arm_loop
from fmu_switch.arm.panda.cosim import panda_fmu, panda_law, simulate_panda, simulate_panda_batch
from fmu_switch.arm.panda.plant import CompiledPandaFMU, ReferencePanda
from fmu_switch.arm.scenario import load_arm_scenario

OV = {"t_end": 0.26}
TARGET = 0.13        # s per run (issue 21)


class Frozen:
    """A plant that holds its initial outputs: the loop and the law alone."""

    DIVERGED = 1.0

    def __init__(self, scenario):
        q0, dq0 = scenario.initial_joints()
        self._y = ReferencePanda(scenario.arm(), scenario.plane(), q0, dq0).outputs()

    def start(self, t0):
        pass

    def outputs(self):
        return self._y

    def step(self, tau, h):
        pass

    def close(self):
        pass

    def describe(self):
        return {"model_name": "frozen", "fmi_version": None, "guid": None, "fmu": None}


def fmu_alone(scenario, q0, dq0):
    """The compiled FMU's cost alone: the run's own torques replayed, set-step-get in C
    (``_native/advance.c``, one ctypes call a sample) from a started instance to the end."""
    from fmu_switch.fastpath import load_advance
    n = len(TORQUES)
    plant = CompiledPandaFMU(scenario.plane(), q0, dq0, g=scenario.g, b=scenario.b, tol=1e-11, arm=scenario.arm())
    plant.start(scenario.t0)
    U = np.ascontiguousarray(TORQUES)
    Y = np.zeros((n + 1, 24))
    ctx = plant.native_context(U, Y, 1.0 / scenario.rate)
    advance, ref = load_advance(), ctypes.byref(ctx)
    for k in range(n):
        if advance(ref, k) > 1:
            raise RuntimeError(f"fmi2DoStep failed at sample {k}")
    plant.close()
    return Y


def law_alone(scenario, rows):
    """The C law's cost alone: ``fmu_switch_panda_command`` on each row of the run, one ctypes call a sample."""
    from fmu_switch.arm.panda.cosim import compiled_law
    c_law = compiled_law(scenario)
    y, r, tau, out = np.zeros(24), np.zeros(4), np.zeros(7), np.zeros(3)
    ptr = [a.ctypes.data_as(ctypes.c_void_p) for a in (y, r, tau, out)]
    fn, par = c_law.lib.fmu_switch_panda_command, ctypes.byref(c_law.params)
    for row, ref in rows:
        y[:], r[:] = row, ref
        fn(par, *ptr)


TORQUES: list = []


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="the compiled cases only")
    ap.add_argument("--family", type=int, default=16, help="runs of the lockstep family")
    args = ap.parse_args()
    s = load_arm_scenario("panda-press", overrides=OV)
    q0, dq0 = s.initial_joints()
    run = simulate_panda(s)                        # build and load once, outside the timing
    TORQUES[:] = run[[f"tau{i}" for i in range(1, 8)]].to_numpy()[:-1]
    Y = fmu_alone(s, q0, dq0)
    rows = list(zip(Y, run[["x_d", "dx_d", "ddx_d", "F_d"]].to_numpy()))
    cases = {"compiled (plant + law)": lambda: simulate_panda(s),
             "compiled FMU alone": lambda: fmu_alone(s, q0, dq0),
             "C law alone": lambda: law_alone(s, rows)}
    if not args.quick:
        panda_fmu()                                # build once, outside the timing
        from fmu_switch.arm.panda.mujoco_check import simulate_mujoco
        cases.update({"pythonfmu FMU": lambda: simulate_panda(s, plant="fmu", law="python"),
                      "scipy reference": lambda: simulate_panda(s, plant="reference", law="python"),
                      "MuJoCo": lambda: simulate_mujoco(s),
                      "pinocchio law alone": lambda: run_arm_loop(s, Frozen(s), panda_law(s, law="python"))})
    times = {k: [] for k in cases}
    cpu = {k: [] for k in cases}
    load_before = os.getloadavg()
    for _ in range(args.repeats):
        for k, f in cases.items():
            t, c = time.perf_counter(), time.process_time()
            df = f()
            times[k].append(time.perf_counter() - t)
            cpu[k].append(time.process_time() - c)
            assert not hasattr(df, "attrs") or df.attrs["status"] == "ok", (k, df.attrs["error"])
    load_after = os.getloadavg()
    n = 2601
    base = statistics.median(times["compiled (plant + law)"])
    print(f"panda-press, 0.26 s at 10 kHz ({n} rows), {args.repeats} repeats interleaved, {os.cpu_count()} cores; "
          f"load average {load_before[0]:.2f} before, {load_after[0]:.2f} after")
    for k, v in times.items():
        m = statistics.median(v)
        print(f"{k:24s} {m:8.3f} s per run  {1e6 * m / n:8.1f} us per sample  {m / base:7.2f} x compiled"
              f"  (min {min(v):.3f}, max {max(v):.3f}; CPU {statistics.median(cpu[k]):.3f} s)")
    print(f"target: a run in <= {TARGET} s (twice real time): {'met' if base <= TARGET else 'NOT met'} "
          f"(median {base:.3f} s, {0.26 / base:.1f} x real time; the process's CPU time "
          f"{statistics.median(cpu['compiled (plant + law)']):.3f} s: what the run costs "
          "on an unloaded core)")
    family_ok = lockstep(args.family, args.repeats)
    return 0 if base <= TARGET and family_ok else 1


def uptime() -> str:
    """``uptime``'s line (the load averages), or ``os.getloadavg``'s where there is no ``uptime``."""
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "load average: " + ", ".join(f"{v:.2f}" for v in os.getloadavg())


def lockstep(N: int, repeats: int) -> bool:
    """A panda-press family of ``N`` runs in lockstep, per run, against the same runs one by one; printed.

    Returns
    -------
    bool
        Whether every run of the family is its single run bit for bit (checked once, untimed).
    """
    b_f = np.geomspace(20.0, 36000.0, N)
    runs = [load_arm_scenario("panda-press", overrides={**OV, "b_f": float(b)}) for b in b_f]
    single = [simulate_panda(r) for r in runs]
    batch = simulate_panda_batch(runs, pooled=True)      # loads, pool filled: outside the timing
    same = all(a.drop(columns="mode").equals(b.drop(columns="mode")) and (a["mode"] == b["mode"]).all()
               and a.attrs["status"] == "ok" for a, b in zip(batch, single))
    cases = {"single runs": (lambda: [simulate_panda(r) for r in runs], N),
             "single runs, pooled": (lambda: [simulate_panda(r, pooled=True) for r in runs], N),
             f"lockstep family of {N}": (lambda: simulate_panda_batch(runs), N),
             f"lockstep family of {N}, pooled": (lambda: simulate_panda_batch(runs, pooled=True), N)}
    wall = {k: [] for k in cases}
    cpu = {k: [] for k in cases}
    before = uptime()
    for _ in range(repeats):
        for k, (f, runs_of) in cases.items():
            t, c = time.perf_counter(), time.process_time()
            f()
            wall[k].append((time.perf_counter() - t) / runs_of)
            cpu[k].append((time.process_time() - c) / runs_of)
    after = uptime()
    print(f"\npanda-press family of N = {N} (b_f {b_f[0]:g} .. {b_f[-1]:g} N s/m, 0.26 s at 10 kHz), per run, "
          f"{repeats} repeats interleaved; every run of the family its single run bit for bit: {same}")
    print(f"uptime before: {before}\nuptime after:  {after}")
    base = statistics.median(wall["single runs"])
    base_cpu = statistics.median(cpu["single runs"])
    for k, v in wall.items():
        m, c = statistics.median(v), statistics.median(cpu[k])
        print(f"{k:30s} {m:8.4f} s per run  {m / base:6.2f} x single  (min {min(v):.4f}, max {max(v):.4f}; "
              f"CPU {c:.4f} s per run, {c / base_cpu:.2f} x)")
    return same


if __name__ == "__main__":
    raise SystemExit(main())
