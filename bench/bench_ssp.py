"""The loop as an SSP in two masters: how far each run is from fmu_switch's, and libcosim's time per step.

In one process, for a scenario (default paper-fig2, 100 kHz, 0.4 s):

* ``fmu_switch.ssp.export_ssp`` writes the loop (controller with one sample of delay);
* our run: ``fmu_switch.simulate(..., measurement=MeasurementModel(delay=1))``;
* libcosim (``libcosimpy``): ``CosimExecution.from_ssp_file`` on the archive as written,
  stepped one step at a time with a last-value observer; its row after step k is our
  row k + 1. Then the time per step: a fresh execution of the loop, ``simulate_until``
  the end with no observer, and the plant FMU alone in libcosim the same way (median
  of ``--repeats``);
* fmpy: ``fmpy.ssp.simulate_ssp`` with the archive's parameter sets
  (:func:`fmu_switch.ssp.ssp_parameter_set`); its row k holds the values at the end of
  step k, as libcosim's.

Prints, per master, the largest difference from our run relative to the signal's peak,
the samples at which the arm leaves the wall, and the time per step.
Run: ``.venv/bin/python bench/bench_ssp.py [--scenario paper-fig2] [--repeats 3]``.
"""

import argparse
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

import fmu_switch
from fmu_switch.interface import reference_fmu_for
from fmu_switch.measurement import MeasurementModel
from fmu_switch.ssp import CONTROLLER, PLANT, export_ssp, ssp_parameter_set

COLUMNS = ("x", "v", "F_e", "F_c")


def breaks(x):
    inside = x > 0.0
    return list(np.flatnonzero(inside[:-1] & ~inside[1:]) + 1)


def libcosim_rows(path, steps):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    ex = CosimExecution.from_ssp_file(str(path))
    index = {s.name.decode(): s.index for s in ex.slave_infos()}
    refs = {n: {v.name.decode(): v.reference for v in ex.slave_variables(i)} for n, i in index.items()}
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    pr, cr = [refs[PLANT][c] for c in COLUMNS[:3]], [refs[CONTROLLER]["F_c"]]
    rows = np.empty((steps, 4))
    for k in range(steps):
        ex.step()
        rows[k, :3] = obs.last_real_values(index[PLANT], pr)
        rows[k, 3] = obs.last_real_values(index[CONTROLLER], cr)[0]
    return rows


def libcosim_per_step(make, steps, step_ns):
    ex = make()
    t = time.perf_counter()
    ex.simulate_until(steps * step_ns)
    return (time.perf_counter() - t) / steps


def report(name, got, ours, extra=""):
    far = [np.max(np.abs(got[:, i] - ours[:, i])) / np.max(np.abs(ours[:, i])) for i in range(4)]
    print(f"  max |{name} - ours| / peak: " + ", ".join(f"{c} {f:.2g}" for c, f in zip(COLUMNS, far)))
    print(f"  contact breaks at samples {', '.join(map(str, breaks(got[:, 0])))} "
          f"(ours: {', '.join(map(str, breaks(ours[:, 0])))}){extra}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper-fig2")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimSlave import CosimLocalSlave
    from fmpy.ssp.simulation import simulate_ssp
    log_output_level(CosimLogLevel.ERROR)
    warnings.simplefilter("ignore", fmu_switch.FmuSwitchWarning)
    sc = fmu_switch.load_scenario(args.scenario)
    steps = round((sc.t_end - sc.t0) * sc.rate)
    step_ns = round(1e9 / sc.rate)
    with tempfile.TemporaryDirectory() as tmp:
        path = export_ssp(sc, Path(tmp) / "Loop.ssp", delay=1)
        ours = fmu_switch.simulate(sc, measurement=MeasurementModel(delay=1))[list(COLUMNS)].to_numpy()[1:]
        print(f"{sc.name} at {sc.rate:g} Hz, {steps:,} steps, controller FMU with one sample of delay")

        print("libcosim, CosimExecution.from_ssp_file on the archive:")
        report("libcosim", libcosim_rows(path, steps), ours)

        def plant_alone():
            ex = CosimExecution.from_step_size(step_ns)
            ex.add_local_slave(CosimLocalSlave(fmu_path=str(reference_fmu_for(sc)), instance_name=PLANT))
            return ex
        loop = statistics.median(libcosim_per_step(lambda: CosimExecution.from_ssp_file(str(path)), steps, step_ns)
                                 for _ in range(args.repeats))
        alone = statistics.median(libcosim_per_step(plant_alone, steps, step_ns) for _ in range(args.repeats))
        print(f"  per step (simulate_until, no observer): loop {loop * 1e6:.0f} us, "
              f"plant FMU alone {alone * 1e6:.1f} us")

        print("fmpy.ssp.simulate_ssp on the archive, with its parameter sets:")
        t = time.perf_counter()
        r = simulate_ssp(str(path), start_time=sc.t0, stop_time=sc.t_end, step_size=1.0 / sc.rate,
                         parameter_set=ssp_parameter_set(path))
        per = (time.perf_counter() - t) / len(r)
        got = np.stack([r[f"{PLANT}.x"], r[f"{PLANT}.v"], r[f"{PLANT}.F_e"], r[f"{CONTROLLER}.F_c"]], axis=1)
        report("fmpy", got, ours)
        d = np.abs(got[:, 0] - ours[:, 0])
        impact = int(np.argmax(ours[:, 0] > 0.0))
        print(f"  |x - ours| in free motion before the impact (sample {impact + 1}): largest "
              f"{np.max(d[:impact]):.2g} m, {d[impact - 1]:.2g} m just before it")
        print(f"  first F_c {got[0, 3]:.4g} N (ours {ours[0, 3]:.4g} N): its connectors start at 0.0")
        print(f"  per step: {per * 1e6:.0f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())
