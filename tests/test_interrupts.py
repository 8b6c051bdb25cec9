"""Ctrl-C (SIGINT to the process group) and SIGTERM: one line that says what was kept, exit
128 + the signal, no traceback from any process, no process left, and a sweep that resumes
to the uninterrupted table."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
from sweep_tools import count_rows

from fmu_switch.sweep import load_sweep, load_table, run_sweep

CLI = [sys.executable, "-m", "fmu_switch.cli"]
TIMING = ["elapsed", "worker"]
SWEEP = """
name = "interrupt"
scenario = "paper-fig2"
rate = 2000.0
t_end = 0.1
batch = 16
[grid]
b_f = { start = 1.0, stop = 10000.0, num = 60, log = true }
k_p = { start = 1000.0, stop = 8000.0, num = 50 }
"""


def _default_signals() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _interrupt(argv, signum, *, when=lambda: True, timeout=300.0):
    """Run the CLI in its own process group, send ``signum`` to the group once ``when()``, and
    return (exit status, stderr, processes left in the group)."""
    # the signals' default actions in the child: a test run started in the background (make test
    # under `&`, a CI runner) has SIGINT ignored, and an ignored signal stays ignored across exec
    proc = subprocess.Popen([*CLI, *argv], start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, preexec_fn=_default_signals)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None and not when():
        time.sleep(0.02)
    assert proc.poll() is None, proc.stderr.read()
    os.killpg(proc.pid, signum)
    _, err = proc.communicate(timeout=120)
    left = []
    for _ in range(50):                    # the workers exit as the client closes them
        left = subprocess.run(["pgrep", "-g", str(proc.pid)], capture_output=True, text=True).stdout.split()
        if not left:
            break
        time.sleep(0.1)
    return proc.returncode, err, left


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_sweep_says_what_it_kept_and_resumes_to_the_whole_table(tmp_path, signum):
    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP)
    out = tmp_path / "out"
    at = int(np.random.default_rng().integers(16, 1500))     # a random point of the 3,000 runs
    rc, err, left = _interrupt(["sweep", str(path), "--out", str(out), "--workers", "2", "--quiet"], signum,
                               when=lambda: count_rows(out / "results.sqlite") >= at)
    kept = count_rows(out / "results.sqlite")
    assert rc == 128 + signum and not left
    assert err.strip().splitlines() == [
        f"fmu-switch sweep: interrupted by {signal.Signals(signum).name}; {kept:,} of 3,000 runs are stored in "
        f"{out / 'results.sqlite'}; the same command resumes"]
    assert at <= kept < 3000
    spec = load_sweep(path)
    s = run_sweep(spec, out, workers=1, progress=False)
    assert (s.skipped, s.done, s.failed) == (kept, 3000 - kept, 0)
    run_sweep(spec, tmp_path / "whole", workers=1, progress=False)
    pd.testing.assert_frame_equal(load_table(out).drop(columns=TIMING),
                                  load_table(tmp_path / "whole").drop(columns=TIMING))


SLOW_LAW = """
import time


def slow(pause=0.01):
    def law(x, v, F_e, x_d, dx_d, ddx_d, F_d):
        time.sleep(pause)                # a run of minutes in little memory
        return 0.8 * ddx_d + 80.0 * (dx_d - v) + 4000.0 * (x_d - x)
    return law
"""


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_simulate_writes_nothing(tmp_path, signum):
    law = tmp_path / "slow_law.py"
    law.write_text(SLOW_LAW)
    out = tmp_path / "out" / "long.csv"
    rc, err, left = _interrupt(["simulate", "paper-fig2", "--rate", "10000", "--t-end", "1", "--controller",
                                f"{law}:slow(pause=0.01)", "--out", str(out)], signum, when=lambda: False, timeout=4.0)
    assert rc == 128 + signum and not left
    assert err.strip().splitlines() == [f"fmu-switch simulate: interrupted by {signal.Signals(signum).name}; "
                                        "the files written so far are whole (each is renamed into place complete)"]
    assert not out.parent.exists() or list(out.parent.iterdir()) == []


def test_an_interrupted_reproduce_leaves_only_whole_files(tmp_path):
    """SIGTERM at a random moment of the writing (the first file there, then 0-1 s more)."""
    out = tmp_path / "rep"
    extra = float(np.random.default_rng().uniform(0.0, 1.0))
    seen: list = []

    def writing() -> bool:
        if not seen and out.is_dir() and any(out.iterdir()):
            seen.append(time.monotonic())
        return bool(seen) and time.monotonic() >= seen[0] + extra
    rc, err, left = _interrupt(["reproduce", "--out", str(out)], signal.SIGTERM, when=writing)
    assert rc == 143 and not left and "Traceback" not in err
    assert err.strip().splitlines()[-1].startswith("fmu-switch reproduce: interrupted by SIGTERM; ")
    assert not [p for p in out.rglob("*") if ".part" in p.name]       # no temporary file left behind
