"""A plant's log survives fmpy's own logging in the same process.

fmpy's proxy for the variadic FMI 2 logger keeps one target for the process:
``fmpy.simulate_fmu(logger=...)`` (or any fmpy instantiation with callbacks of
its own) points it at a callback that is freed when the call returns. A plant
opened before that call used to log its next message (RigidContact's "contact
made") through the freed callback: the process died of an illegal instruction
(a pytest worker, in CI). Each case runs in a child process, so that a
regression fails the test instead of killing the run.
"""

import subprocess
import sys

import pytest

SCRIPT = r'''
import gc, fmpy
from fmu_switch.plant import PlantFMU, reference_fmu
from fmu_switch.cosim import run
from fmu_switch.params import load_scenario
path = reference_fmu("RigidContact")
scenario = load_scenario("paper-fig2", overrides={"t_end": 0.2, "rate": 10000})
theirs = []
with PlantFMU(path) as plant:
    fmpy.simulate_fmu(str(path), stop_time=0.01, logger=lambda *a: theirs.append(a), start_values={"F_c": 1.0})
    gc.collect()
    junk = [bytearray(64) for _ in range(100000)]      # reuse the freed memory
    df = run(scenario, plant)
    print(df.attrs["status"], sum("contact made" in m for m in plant.log),
          sum("contact broken" in m for m in plant.log))
'''


@pytest.mark.parametrize("pure_python", [False, True], ids=["package proxy", "fmpy proxy reclaimed"])
def test_a_plant_opened_before_fmpys_own_simulation_still_logs_to_itself(pure_python, monkeypatch):
    if pure_python:        # no compiled proxy: each start points fmpy's proxy back at the plants' logger
        monkeypatch.setenv("FMU_SWITCH_PURE_PYTHON", "1")
    proc = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    # paper-fig2 over 0.2 s: contact made at 0.0995 and 0.158 s, broken at 0.102 and 0.161 s
    assert proc.stdout.split() == ["ok", "2", "2"], proc.stdout
