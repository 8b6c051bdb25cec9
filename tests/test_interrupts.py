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


def _interrupt(argv, signum, *, when=lambda: True, timeout=300.0, env=None, may_finish=False):
    """Run the CLI in its own process group, send ``signum`` to the group once ``when()``, and
    return (exit status, stderr, processes left in the group). ``may_finish``: a command that
    ended before the strike is no failure (its status is returned)."""
    # the signals' default actions in the child: a test run started in the background (make test
    # under `&`, a CI runner) has SIGINT ignored, and an ignored signal stays ignored across exec
    proc = subprocess.Popen([*CLI, *argv], start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, preexec_fn=_default_signals, env=env)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None and not when():
        time.sleep(0.02)
    if proc.poll() is None:
        os.killpg(proc.pid, signum)
    else:
        assert may_finish, proc.stderr.read()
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


EXPORTS = {
    "export-controller": ["export-controller", "paper-fig2", "--out"],
    "export-loop": ["export-loop", "paper-fig2", "--out"],
    "export-fmu": ["export-fmu", "Plants.RigidContact", "--out"],
}


@pytest.mark.slow
@pytest.mark.parametrize("command", list(EXPORTS))
def test_an_interrupted_export_leaves_no_file_and_no_temporary_folder(tmp_path, command):
    """SIGTERM, SIGINT, SIGTERM at random moments of an export's work (while its temporary
    folder is in TMPDIR, watched in an uninterrupted export first): one line, exit 128 + the signal, no
    process left (a compiler or the Modelica front end included), no half-written FMU (none, or a
    whole one) and no temporary folder behind, also when the strike lands in a finalizer."""
    from fmpy import read_model_description
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {**os.environ, "TMPDIR": str(tmp)}
    # the uninterrupted export, watched: how long its temporary folder is there (its work)
    whole = subprocess.Popen([*CLI, *EXPORTS[command], str(tmp_path / "whole.fmu")], env=env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    marks: list = []
    while whole.poll() is None:
        if (len(marks) == 0) == any(tmp.iterdir()):        # appears, then disappears
            marks.append(time.monotonic())
        time.sleep(0.005)
    assert whole.returncode == 0 and len(marks) >= 1, marks
    work = (marks[1] if len(marks) > 1 else time.monotonic()) - marks[0]
    rng = np.random.default_rng()
    interrupted = 0
    for k, signum in enumerate([signal.SIGTERM, signal.SIGINT, signal.SIGTERM]):
        out = tmp_path / f"try{k}" / "out.fmu"
        out.parent.mkdir()
        extra, seen = rng.uniform(0.0, 0.8) * work, []

        def working() -> bool:
            if not seen and any(tmp.iterdir()):
                seen.append(time.monotonic())
            return bool(seen) and time.monotonic() >= seen[0] + extra
        rc, err, left = _interrupt([*EXPORTS[command], str(out)], signum, when=working, env=env, may_finish=True)
        assert not left and "Traceback" not in err, err
        if rc == 0:                                    # done before the strike: the FMU is whole
            assert read_model_description(str(out)).fmiVersion
        else:
            interrupted += 1
            assert rc == 128 + signum, (command, err)
            assert err.strip().splitlines() == [f"fmu-switch {command}: interrupted by {signal.Signals(signum).name}; "
                                                "the files written so far are whole (each is renamed into place "
                                                "complete)"]
            written = list(out.parent.iterdir())       # nothing, or the whole FMU (struck after its rename)
            assert written in ([], [out]), written
            if written:
                assert read_model_description(str(out)).fmiVersion
        assert list(tmp.iterdir()) == [], command
    assert interrupted >= 1


def test_an_interrupt_in_a_finalizer_is_raised_at_the_next_line():
    """Python cannot raise in a __del__ (it prints "Exception ignored" and goes on): the guard of
    the command line sends the interrupt again, and it is raised in ordinary code."""
    from fmu_switch.cli import _Interrupts

    class StruckWhileFinalized:
        def __del__(self):
            raise KeyboardInterrupt
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)   # ignored in a background run
    guard = _Interrupts()
    try:
        with pytest.raises(KeyboardInterrupt):
            StruckWhileFinalized()
            time.sleep(5.0)                 # the re-sent signal comes 50 ms later
    finally:
        guard.undo()
        signal.signal(signal.SIGINT, previous)


def test_an_interrupt_that_an_import_turned_into_an_importerror_is_the_interrupt(capsys):
    """numpy's C API prints an interrupt that strikes its loading through sys.excepthook and
    raises ImportError instead: the guard keeps it, silently, and names it behind the ImportError."""
    from fmu_switch.cli import _Interrupts
    guard = _Interrupts()
    try:
        struck = KeyboardInterrupt()
        sys.excepthook(KeyboardInterrupt, struck, None)
        assert guard.behind(ImportError("numpy._core.multiarray failed to import")) is struck
        guard.settle()                     # main reports it: it does not come again
        time.sleep(0.2)
    finally:
        guard.undo()
    assert capsys.readouterr().err == ""
    other = _Interrupts()
    try:
        assert other.behind(ImportError("no module")) is None
    finally:
        other.undo()


def test_an_interrupt_behind_an_importerror_that_a_library_catches_comes_again():
    """An optional import that catches the ImportError numpy raised in place of Ctrl-C: the interrupt
    is not lost, it is raised again in ordinary code."""
    from fmu_switch.cli import _Interrupts
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)   # ignored in a background run
    guard = _Interrupts()
    try:
        with pytest.raises(KeyboardInterrupt):
            sys.excepthook(KeyboardInterrupt, KeyboardInterrupt(), None)
            try:
                raise ImportError("numpy._core.multiarray failed to import")
            except ImportError:
                pass                        # the library's fallback goes on
            time.sleep(5.0)                 # the interrupt comes again 50 ms later
    finally:
        guard.undo()
        signal.signal(signal.SIGINT, previous)


def test_the_program_exits_with_its_status_after_an_extensions_caught_interrupt(tmp_path):
    """CPython kills itself with SIGINT at exit (python -m, the console script) when C code's PyRun_*
    evaluation ended in an interrupt, even one caught later: the exit status stays the command's (130)."""
    (tmp_path / "struck_in_c.py").write_text(
        "import ctypes, fmu_switch.cli as cli\n"
        "def command(argv=None):\n"
        "    ctypes.pythonapi.PyRun_SimpleString(b'raise KeyboardInterrupt')   # as numpy's loading, struck\n"
        "    return 130\n"
        "cli.main = command\n"
        "cli.run()\n")
    done = subprocess.run([sys.executable, "-m", "struck_in_c"], capture_output=True, text=True, timeout=120,
                          cwd=tmp_path, preexec_fn=_default_signals)
    assert done.returncode == 130, done.stderr
