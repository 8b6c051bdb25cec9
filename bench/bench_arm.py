"""Cost per controller sample of the planar arm against the 1-DOF loop, side by side.

On planar-press and paper-fig2 at 100 kHz over the first 0.15 s (15,000
samples, through the first impact), in one process, interleaved:

* ``arm master``: :func:`fmu_switch.arm.simulate_planar` (the one arm loop, its
  law and exchange compiled: ``_native/planar_arm.c``);
* ``arm master, Python``: the same loop with the compiled stretch switched
  off (fmpy calls and the law's 2 x 2 algebra from Python, as before);
* ``arm sweep batch, N = 64``: a sweep task of 64 planar-press runs (b_f
  varied, :func:`fmu_switch.sweep.worker.run_batch`: each run's set-up,
  metrics and Theorem 1 verdict included), per run-step; the family's 64
  runs advance in lockstep, one compiled call for all of them
  (:func:`fmu_switch.arm.loop.run_arm_batch`), on instances of one
  extraction of the FMU;
* ``1-DOF master``: :func:`fmu_switch.cosim.simulate` (the compiled exchange);
* ``arm doStep``: the PlanarArm FMU's fmi2DoStep alone, torques fixed
  (Dormand-Prince 5(4) with event location);
* ``1-DOF doStep``: RigidContact's fmi2DoStep alone (exact flow).

Prints the median time per sample of each and the ratios; the target of
issue 21 is the arm master within 3x its FMU's doStep alone and the batch
within 2x per run-step.
Run: ``.venv/bin/python bench/bench_arm.py [--repeats 3]``.
"""

import argparse
import statistics
import time

import numpy as np

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from fmu_switch import fastpath
from fmu_switch.arm import planar_arm_fmu, load_arm_scenario, simulate_planar
from fmu_switch.cosim import simulate
from fmu_switch.plant import reference_fmu
from fmu_switch.sweep import Plan, run_batch, sweep_from_dict

T_END = 0.15
N = int(round(T_END * 1e5))


def dostep_only(path, start, n=N, h=1e-5):
    md = read_model_description(str(path))
    d = extract(str(path))
    f = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="bench")
    vr = {v.name: v.valueReference for v in md.modelVariables}
    f.instantiate()
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.setReal([vr[k] for k in start], list(start.values()))
    f.exitInitializationMode()
    step = f.fmi2DoStep
    comp = f.component
    t0 = time.perf_counter()
    for k in range(n):
        step(comp, k * h, h, 1)
    el = time.perf_counter() - t0
    f.terminate()
    f.freeInstance()
    return el / n


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    s = load_arm_scenario("planar-press")
    q0, _ = s.initial_joints()
    tau_push = {**s.arm.to_dict(), **s.wall.to_dict(), "q1_0": q0[0], "q2_0": q0[1],
                "tau1": 0.0, "tau2": -0.3}
    times = {k: [] for k in ("arm master", "arm master, Python", "arm sweep batch, N = 64", "1-DOF master",
                             "arm doStep", "1-DOF doStep")}
    spec = sweep_from_dict({"scenario": "planar-press", "rate": 1e5, "t_end": T_END,
                            "grid": {"b_f": np.geomspace(5.0, 2e4, 64).tolist()}})
    plan = Plan(spec)
    items = [(r.run_id, r.params) for r in plan.chunk(0, 64)]
    compiled = fastpath.load_planar_arm
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        simulate_planar(s, t_end=T_END)
        times["arm master"].append((time.perf_counter() - t0) / N)
        fastpath.load_planar_arm = lambda: None
        try:
            t0 = time.perf_counter()
            simulate_planar(s, t_end=T_END)
            times["arm master, Python"].append((time.perf_counter() - t0) / N)
        finally:
            fastpath.load_planar_arm = compiled
        t0 = time.perf_counter()
        records = run_batch(spec.scenario, items, plan.payload)
        times["arm sweep batch, N = 64"].append((time.perf_counter() - t0) / (64 * N))
        assert all(r["result"]["status"] == "ok" for r in records)
        t0 = time.perf_counter()
        simulate("paper-fig2", t_end=T_END)
        times["1-DOF master"].append((time.perf_counter() - t0) / N)
        times["arm doStep"].append(dostep_only(planar_arm_fmu(), tau_push))
        times["1-DOF doStep"].append(dostep_only(reference_fmu("RigidContact"), {"F_c": 5.0}))
    med = {k: statistics.median(v) for k, v in times.items()}
    for k, v in med.items():
        print(f"{k:20s} {v * 1e6:8.2f} us/sample")
    print(f"arm master / arm doStep: {med['arm master'] / med['arm doStep']:.2f}x (target <= 3x; in Python: "
          f"{med['arm master, Python'] / med['arm doStep']:.1f}x)")
    print(f"arm sweep batch of 64 / arm doStep, per run-step: "
          f"{med['arm sweep batch, N = 64'] / med['arm doStep']:.2f}x (target <= 2x)")
    print(f"arm / 1-DOF master: {med['arm master'] / med['1-DOF master']:.1f}x;  "
          f"arm / 1-DOF doStep: {med['arm doStep'] / med['1-DOF doStep']:.1f}x;  "
          f"arm doStep share of the arm master: {med['arm doStep'] / med['arm master']:.0%}")


if __name__ == "__main__":
    main()
