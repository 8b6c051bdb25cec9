"""Cost of one panda-press run (0.26 s simulated, 10 kHz, b_f = 20) per plant, side by side.

In one process, interleaved, repeated: the PandaPlant FMU (pythonfmu, pinocchio
ABA, DOP853 at rtol 1e-9), the scipy reference (CRBA/RNEA, DOP853 at rtol 1e-9),
MuJoCo (Euler, 10 us, the default impedance), and the controller alone (the
same master on a plant that returns a fixed state: what the operational-space
law costs per sample). Prints the median wall time per run and the ratios.
Run: ``.venv/bin/python bench/bench_panda.py [--repeats 3]``.
"""

import argparse
import statistics
import time

from fmu_switch.arm.loop import run_arm
from fmu_switch.arm.panda.cosim import panda_fmu, simulate_panda
from fmu_switch.arm.panda.mujoco_check import simulate_mujoco
from fmu_switch.arm.panda.plant import ReferencePanda
from fmu_switch.arm.scenario import load_arm_scenario

OV = {"t_end": 0.26}


class Frozen:
    """A plant that holds its initial outputs: the master and controller alone."""

    def __init__(self, scenario):
        q0, dq0 = scenario.initial_joints()
        r = ReferencePanda(scenario.arm(), scenario.plane(), q0, dq0)
        self._y = r.outputs()

    def start(self, t0):
        pass

    def outputs(self):
        return self._y

    def step(self, tau, h):
        pass

    def close(self):
        pass


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    s = load_arm_scenario("panda-press", overrides=OV)
    panda_fmu()                                    # build once, outside the timing
    cases = {"PandaPlant FMU": lambda: simulate_panda(s),
             "scipy reference": lambda: simulate_panda(s, plant="reference"),
             "MuJoCo": lambda: simulate_mujoco(s),
             "controller only": lambda: run_arm(s, Frozen(s))}
    times = {k: [] for k in cases}
    for _ in range(args.repeats):
        for k, f in cases.items():
            t = time.perf_counter()
            f()
            times[k].append(time.perf_counter() - t)
    base = statistics.median(times["PandaPlant FMU"])
    n = 2601
    for k, v in times.items():
        m = statistics.median(v)
        print(f"{k:18s} {m:7.2f} s per run  {1e6 * m / n:7.1f} us per sample  {m / base:5.2f} x the FMU")


if __name__ == "__main__":
    main()
