"""Cost per controller step of the co-simulation master, side by side.

On ``paper-fig2`` at 100 kHz (40,000 steps), in one process, interleaved:

* ``fmu_switch``: :func:`fmu_switch.cosim.run` (the paper's law and the
  exchange in C between the rows checked in full, the law's C generated from
  its Python; preallocated arrays);
* ``fmu_switch, Python exchange``: the same with ``native=False``, the law
  and the three FMI calls made from Python through the bound C functions
  (the fallback);
* ``plain fmpy``: the loop a user writes with fmpy's public API, getReal,
  setReal, doStep every step, with the same controller and references;
* ``doStep only``: the FMU's own fmi2DoStep called in a tight loop through
  the same bound C function, F_c fixed: what the plant itself costs.

Prints the median time per step of each over several repeats and the ratios.
Run: ``.venv/bin/python bench/bench_cosim.py [--repeats 7]``.
"""

import argparse
import statistics
import time

import numpy as np

from fmu_switch import load_scenario
from fmu_switch.controller import SwitchedController
from fmu_switch.cosim import run, step_count
from fmu_switch.interface import plant_start_values
from fmu_switch.plant import PlantFMU, reference_fmu
from fmu_switch.trajectory import trajectory_for


def plain_fmpy_loop(scenario, plant: PlantFMU):
    """What a user writes with fmpy's public API (same controller, same references)."""
    fmu = plant._fmu
    force = SwitchedController.from_params(scenario.controller).force_function()
    n = step_count(scenario.t0, scenario.t_end, scenario.rate)
    h = 1.0 / scenario.rate
    t = scenario.t0 + np.arange(n + 1) * h
    x_d, dx_d, ddx_d, F_d = (a.tolist() for a in trajectory_for(scenario)(t))
    plant.start(scenario.t0, plant_start_values(scenario), scenario.t_end)
    vr_out = [v.vr for v in plant.outputs]
    vr_in = [plant.input.vr]
    rows = []
    for k in range(n + 1):
        x, v, F_e = fmu.getReal(vr_out)
        F_c = force(x, v, F_e, x_d[k], dx_d[k], ddx_d[k], F_d[k])
        rows.append((t[k], x, v, F_e, F_c))
        if k < n:
            fmu.setReal(vr_in, [F_c])
            fmu.doStep(currentCommunicationPoint=t[k], communicationStepSize=h)
    return rows


def do_step_only(scenario, plant: PlantFMU):
    n = step_count(scenario.t0, scenario.t_end, scenario.rate)
    h = 1.0 / scenario.rate
    plant.start(scenario.t0, plant_start_values(scenario), scenario.t_end)
    import ctypes
    step, comp = plant.step_functions.step, plant.step_functions.component
    c_double, hh, t0 = ctypes.c_double, ctypes.c_double(h), scenario.t0
    for k in range(n):
        step(comp, c_double(t0 + k * h), hh, 1)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--scenario", default="paper-fig2")
    ap.add_argument("--rate", type=float, default=100_000.0)
    args = ap.parse_args()
    s = load_scenario(args.scenario, overrides={"rate": args.rate})
    n = step_count(s.t0, s.t_end, s.rate)
    cases = {"fmu_switch": lambda p: run(s, p), "fmu_switch, Python exchange": lambda p: run(s, p, native=False),
             "plain fmpy": lambda p: plain_fmpy_loop(s, p), "doStep only": lambda p: do_step_only(s, p)}
    times = {k: [] for k in cases}
    with PlantFMU(reference_fmu("CompliantContact" if s.compliant else "RigidContact")) as plant:
        for f in cases.values():      # warm-up
            f(plant)
        for _ in range(args.repeats):
            for name, f in cases.items():
                t = time.perf_counter()
                f(plant)
                times[name].append((time.perf_counter() - t) / n)
    med = {k: statistics.median(v) for k, v in times.items()}
    print(f"{args.scenario} at {args.rate:g} Hz, {n} steps, median of {args.repeats} repeats")
    from fmu_switch.fastpath import fallback_reason, load_advance
    if load_advance() is None:
        print(f"  (compiled exchange unavailable: {fallback_reason}; both fmu_switch rows use Python)")
    for k, v in med.items():
        print(f"  {k:28s} {v * 1e6:8.3f} us/step   (min {min(times[k]) * 1e6:.3f})")
    print(f"  plain fmpy / fmu_switch                  = {med['plain fmpy'] / med['fmu_switch']:.2f}x  (target >= 3)")
    print(f"  plain fmpy / fmu_switch, Python exchange = "
          f"{med['plain fmpy'] / med['fmu_switch, Python exchange']:.2f}x")
    print(f"  fmu_switch / doStep only                 = {med['fmu_switch'] / med['doStep only']:.2f}x")


if __name__ == "__main__":
    main()
