"""Modelica -> FMU export: time per model, and the exported FMUs' step cost beside the reference FMUs'.

In one process, for RigidContact and CompliantContact of ``modelica/FmuSwitch``:

* ``export``: wall time of :func:`fmu_switch.modelica.exporter.export_fmu` (front end
  subprocess in the Python 3.12 venv: parse, flatten, causalize, emit C, affinity check;
  then C generation, gcc, zip), median of ``--exports`` runs;
* ``doStep``: fmi2DoStep in a tight loop through the bound C function, F_c held, at the
  scenario's rate (paper-fig2 / paper-fig5 at 100 kHz), the exported FMU, the reference
  FMU and the exported FMU forced onto the adaptive integrator (``integrator="rk"``, what
  a nonlinear model gets) interleaved, median of ``--repeats``; and the whole closed loop
  (:func:`fmu_switch.cosim.run`) on each.

Prints the times and the ratios exported / reference.
Run: ``.venv/bin/python bench/bench_export.py [--repeats 7] [--exports 3]``.
"""

import argparse
import ctypes
import statistics
import tempfile
import time
from pathlib import Path

from fmu_switch import load_scenario
from fmu_switch.cosim import run, step_count
from fmu_switch.interface import plant_start_values
from fmu_switch.modelica.exporter import export_fmu, missing
from fmu_switch.plant import PlantFMU, reference_fmu

CASES = {"RigidContact": "paper-fig2", "CompliantContact": "paper-fig5"}


def do_step_only(s, plant: PlantFMU):
    n = step_count(s.t0, s.t_end, s.rate)
    h = 1.0 / s.rate
    plant.start(s.t0, plant_start_values(s), s.t_end)
    step, comp = plant.step_functions.step, plant.step_functions.component
    c_double, hh, t0 = ctypes.c_double, ctypes.c_double(h), s.t0
    for k in range(n):
        step(comp, c_double(t0 + k * h), hh, 1)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--exports", type=int, default=3)
    ap.add_argument("--rate", type=float, default=100_000.0)
    args = ap.parse_args()
    why = missing()
    if why:
        print(f"bench_export: skipped: {why}")
        return
    out = Path(tempfile.mkdtemp(prefix="bench_export_"))
    export_times = {}
    for model in CASES:
        times = []
        for _ in range(args.exports):
            t = time.perf_counter()
            export_fmu(f"Plants.{model}", out / f"{model}.fmu")
            times.append(time.perf_counter() - t)
        export_times[model] = times
    print(f"export (median of {args.exports})")
    for model, times in export_times.items():
        print(f"  {model:18s} {statistics.median(times):6.2f} s   (min {min(times):.2f})")
    # the adaptive integrator (what a nonlinear model gets) on the same affine plants
    for model in CASES:
        export_fmu(f"Plants.{model}", out / f"{model}_rk.fmu", integrator="rk")
    print(f"step cost at {args.rate:g} Hz, median of {args.repeats} repeats, interleaved")
    for model, scenario in CASES.items():
        s = load_scenario(scenario, overrides={"rate": args.rate})
        n = step_count(s.t0, s.t_end, s.rate)
        with PlantFMU(out / f"{model}.fmu") as exported, PlantFMU(reference_fmu(model, 2)) as ref, \
                PlantFMU(out / f"{model}_rk.fmu") as rk:
            plants = {"exported": exported, "reference": ref, "exported, rk": rk}
            cases = {"doStep": do_step_only, "closed loop": run}
            times = {(c, p): [] for c in cases for p in plants}
            for c, f in cases.items():           # warm-up
                for p in plants.values():
                    f(s, p)
            for _ in range(args.repeats):
                for c, f in cases.items():
                    for name, p in plants.items():
                        t = time.perf_counter()
                        f(s, p)
                        times[(c, name)].append((time.perf_counter() - t) / n)
        med = {k: statistics.median(v) for k, v in times.items()}
        print(f"  {model} on {scenario} ({n} steps)")
        for c in cases:
            e, r, k = med[(c, "exported")], med[(c, "reference")], med[(c, "exported, rk")]
            print(f"    {c:12s} exported {e * 1e6:7.3f} us/step   reference {r * 1e6:7.3f} us/step"
                  f"   exported / reference = {e / r:.2f}x")
            print(f"    {'':12s} exported with the adaptive integrator {k * 1e6:7.3f} us/step"
                  f"   rk / reference = {k / r:.2f}x")


if __name__ == "__main__":
    main()
