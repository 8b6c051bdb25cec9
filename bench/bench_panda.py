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
Run: ``.venv/bin/python bench/bench_panda.py [--repeats 5] [--quick]`` (``--quick``: the
compiled cases only).
"""

import argparse
import ctypes
import os
import statistics
import time

import numpy as np

from fmu_switch.arm.loop import run_arm_loop
from fmu_switch.arm.panda.cosim import panda_fmu, panda_law, simulate_panda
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
    return 0 if base <= TARGET else 1


if __name__ == "__main__":
    raise SystemExit(main())
