"""The native controller FMU against the pythonfmu one and the plant FMU: libcosim per step, and doStep alone.

In one process, side by side (each measurement repeated ``--repeats`` times,
the kinds interleaved in rounds; medians, and ratios as the median of the
ratios within a round), for a scenario (default paper-fig2, 100 kHz,
0.4 s, 40,000 steps):

* libcosim (``libcosimpy``; times and steps are integer nanoseconds),
  ``simulate_until`` the end with no observer:

  - the plant FMU alone (``from_step_size`` + ``add_local_slave``, its
    start values: free motion), and at rest in the wall pushed by
    ``F_c = 10 N`` (start values ``x0 = F_c / k_e``: in contact at every step);
  - two plant FMUs, unconnected: what libcosim spends per step on a second
    FMU whatever it does;
  - the loop as written by ``fmu_switch.ssp.export_ssp`` (controller with
    one sample of delay) with the native controller FMU, and with the
    pythonfmu one (``native=False``);

  targets: plant + native <= 2 x plant alone per step.
* doStep alone, timed in C (a small loop compiled here calls the FMU's own
  ``fmi2DoStep`` through its function pointer, clock_gettime around it): the
  native controller (delay 1: its doStep evaluates the law; feedthrough: it
  only counts the sample) against the plant FMU (in contact, F_c = 10 N).
  Also the exchange a master makes per sample: set the inputs, doStep, get
  the outputs (controller: x, v, F_e in, F_c out; plant: F_c in, x, v, F_e
  out). Target: native doStep <= plant doStep.

Prints the load average (``/proc/loadavg``) first, since every figure depends on it.
Run: ``.venv/bin/python bench/bench_controller_fmu.py [--scenario paper-fig2] [--repeats 7]``.
"""

import argparse
import ctypes
import shutil
import statistics
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import fmu_switch
from fmu_switch.controller_fmu import build_controller_fmu
from fmu_switch.interface import plant_start_values, reference_fmu_for
from fmu_switch.ssp import PLANT, export_ssp

sys.path.insert(0, str(Path(__file__).parent))
from bench_ssp import libcosim_per_step  # noqa: E402  (the libcosim timing of the SSP bench)

TIMER_C = r"""
#include <stddef.h>
#include <time.h>
typedef int (*step_t)(void *, double, double, int);
typedef int (*rw_t)(void *, const unsigned int *, size_t, double *);
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }
/* n calls of doStep from t0 in steps of h; with set/get: set n_in values, doStep, get n_out values */
/* input 0 is a + b (k & 1) at step k (the controller's x on both sides of the wall; the plant's F_c) */
double time_steps(void *c, void *step, void *set, void *get, const unsigned int *vr_in, size_t n_in,
                  const unsigned int *vr_out, size_t n_out, long n, double t0, double h, double a, double b,
                  int *status) {
    double in[8] = {0}, out[8];
    long k;
    double start = now();
    for (k = 0; k < n; k++) {
        int s;
        if (set) { in[0] = a + b * (double)(k & 1); ((rw_t)set)(c, vr_in, n_in, in); }
        s = ((step_t)step)(c, t0 + (double)k * h, h, 1);
        if (s > 1) { *status = s; return -1.0; }
        if (get) ((rw_t)get)(c, vr_out, n_out, out);
    }
    *status = 0;
    return now() - start;
}
"""


def load_timer(tmp: Path):
    cc = shutil.which("cc") or shutil.which("gcc")
    src, lib = tmp / "timer.c", tmp / "timer.so"
    src.write_text(TIMER_C)
    subprocess.run([cc, "-O2", "-shared", "-fPIC", "-o", str(lib), str(src)], check=True)
    fn = ctypes.CDLL(str(lib)).time_steps
    fn.restype = ctypes.c_double
    fn.argtypes = [ctypes.c_void_p] * 5 + [ctypes.c_size_t, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_long,
                                           ctypes.c_double, ctypes.c_double, ctypes.c_double, ctypes.c_double,
                                           ctypes.POINTER(ctypes.c_int)]
    return fn


class Opened:
    """An FMI 2.0 CS FMU instantiated and initialised with fmpy; its component and C functions for the timer."""

    def __init__(self, path, start=None, t0=0.0):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                               modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
        self.slave.instantiate()
        self.slave.setupExperiment(startTime=t0)
        for name, value in (start or {}).items():
            self.slave.setReal([self.vr[name]], [float(value)])
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()
        dll = self.slave.dll
        self.fn = {n: ctypes.cast(getattr(dll, n), ctypes.c_void_p).value
                   for n in ("fmi2DoStep", "fmi2SetReal", "fmi2GetReal")}

    def refs(self, *names):
        return (ctypes.c_uint * len(names))(*(self.vr[n] for n in names))

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()


def per_step_c(timer, opened: Opened, ins, outs, n, t0, h, exchange: bool, a: float, b: float) -> float:
    """Seconds per step of ``n`` steps of a fresh instance (its time starts at t0)."""
    status = ctypes.c_int(0)
    vin, vout = opened.refs(*ins), opened.refs(*outs)
    s = timer(opened.slave.component, opened.fn["fmi2DoStep"],
              opened.fn["fmi2SetReal"] if exchange else None, opened.fn["fmi2GetReal"] if exchange else None,
              vin, len(ins), vout, len(outs), n, t0, h, a, b, ctypes.byref(status))
    if status.value:
        raise RuntimeError(f"doStep failed with status {status.value}")
    return s / n


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper-fig2")
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimSlave import CosimLocalSlave
    log_output_level(CosimLogLevel.ERROR)
    warnings.simplefilter("ignore", fmu_switch.FmuSwitchWarning)
    with open("/proc/loadavg") as f:
        print(f"load average: {' '.join(f.read().split()[:3])} (1, 5, 15 min)")
    sc = fmu_switch.load_scenario(args.scenario)
    steps = round((sc.t_end - sc.t0) * sc.rate)
    step_ns = round(1e9 / sc.rate)
    h = 1.0 / sc.rate
    plant_fmu = reference_fmu_for(sc)
    # the plant at rest in the wall, pushed by 10 N: x0 = F_c / k_e
    contact = {"F_c": 10.0, "x0": 10.0 / sc.environment.k_e, "v0": 0.0}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        ssp = {kind: export_ssp(sc, tmp / f"{kind}.ssp", delay=1, native=(kind == "native"))
               for kind in ("native", "pythonfmu")}

        def plant_alone(push: bool):
            def make():
                ex = CosimExecution.from_step_size(step_ns)
                ex.add_local_slave(CosimLocalSlave(fmu_path=str(plant_fmu), instance_name=PLANT))
                if push:
                    ref = {v.name.decode(): v.reference for v in ex.slave_variables(0)}
                    for name, value in contact.items():
                        ex.real_initial_value(0, ref[name], value)
                return ex
            return make

        def two_plants():
            ex = CosimExecution.from_step_size(step_ns)
            for name in (PLANT, "plant2"):
                ex.add_local_slave(CosimLocalSlave(fmu_path=str(plant_fmu), instance_name=name))
            return ex

        makers = {"plant alone (free)": plant_alone(False), "plant alone (in contact)": plant_alone(True),
                  "two plants, unconnected": two_plants,
                  "plant + native controller": lambda: CosimExecution.from_ssp_file(str(ssp["native"])),
                  "plant + pythonfmu controller": lambda: CosimExecution.from_ssp_file(str(ssp["pythonfmu"]))}
        times = {k: [] for k in makers}
        for _ in range(args.repeats):                     # interleaved: the load hits every kind alike
            for name, make in makers.items():
                times[name].append(libcosim_per_step(make, steps, step_ns))
        med = {k: statistics.median(v) for k, v in times.items()}
        print(f"{sc.name} at {sc.rate:g} Hz, {steps:,} steps; libcosim simulate_until, no observer, "
              f"median of {args.repeats}:")
        for name, t in med.items():
            print(f"  {name:30s} {t * 1e6:7.2f} us/step   ({min(times[name]) * 1e6:.2f}-"
                  f"{max(times[name]) * 1e6:.2f})")

        def ratio(a, b):
            """Median over the rounds of a / b measured in the same round, and the ratio of the fastest runs."""
            r = statistics.median(x / y for x, y in zip(times[a], times[b]))
            return f"{r:.2f} (fastest runs {min(times[a]) / min(times[b]):.2f})"
        free, alone, nat, py = ("plant alone (free)", "plant alone (in contact)", "plant + native controller",
                                "plant + pythonfmu controller")
        print("  ratios, median over the rounds of the ratio within a round:")
        print(f"    plant + native / plant alone: {ratio(nat, free)} free, {ratio(nat, alone)} in contact"
              "   target <= 2")
        print(f"    two unconnected plants / plant alone: {ratio('two plants, unconnected', free)} "
              "(libcosim's cost of a second FMU, whatever it does)")
        print(f"    plant + pythonfmu / plant alone: {ratio(py, free)}; pythonfmu loop / native loop: {ratio(py, nat)}")

        # doStep alone, timed in C
        timer = load_timer(tmp)
        ctrl = {ft: build_controller_fmu(sc, tmp / f"ctrl{int(ft)}.fmu", feedthrough=ft) for ft in (True, False)}
        n = min(steps, 40_000)
        rows = {}
        for _ in range(args.repeats):
            for exchange in (False, True):
                plant = Opened(plant_fmu, start={**plant_start_values(sc), **contact}, t0=sc.t0)
                rows.setdefault(("plant FMU (in contact)", exchange), []).append(
                    per_step_c(timer, plant, ["F_c"], ["x", "v", "F_e"], n, sc.t0, h, exchange, 10.0, 0.0))
                plant.close()
                for ft in (False, True):
                    c = Opened(ctrl[ft], t0=sc.t0)
                    rows.setdefault((f"native controller, {'feedthrough' if ft else 'delay 1'}", exchange),
                                    []).append(per_step_c(timer, c, ["x", "v", "F_e"], ["F_c"], n, sc.t0, h,
                                                          exchange, 0.0, 1e-4))
                    c.close()
        med_c = {k: statistics.median(v) for k, v in rows.items()}
        print(f"doStep alone, timed in C over {n:,} steps, median of {args.repeats} (ns per call):")
        print(f"  {'':34s} {'doStep':>8s} {'set + doStep + get':>20s}")
        for name in ("plant FMU (in contact)", "native controller, delay 1", "native controller, feedthrough"):
            print(f"  {name:34s} {med_c[name, False] * 1e9:8.0f} {med_c[name, True] * 1e9:20.0f}")
        p = med_c["plant FMU (in contact)", False]
        print(f"  ratio native controller doStep / plant doStep: "
              f"{med_c['native controller, delay 1', False] / p:.3f} (delay 1), "
              f"{med_c['native controller, feedthrough', False] / p:.3f} (feedthrough)   target <= 1")
    return 0


if __name__ == "__main__":
    sys.exit(main())
