"""The reference FMUs under a call-sequence fuzzer, with ASan, UBSan and leak checks.

``fmus/test/fuzz_fmi2.c`` and ``fuzz_fmi3.c`` read any byte string as a
script of FMI calls (life cycle in and out of order, get/set with wild value
references and NaN/inf/huge/denormal values, doStep with bad step sizes and
communication points, FMU state get/set/free/serialize/deserialize with
corrupted, truncated and stale inputs, Model Exchange calls, NULL instances)
and check the FMU against a model of the FMI state machine: an out-of-order
call returns Error with a logged message, every non-OK status is logged,
SetReal accepts exactly the valid values, and no block the FMU allocated is
live after FreeInstance.  See ``fmus/test/fuzz_common.h``.

Each target is compiled with gcc's ``-fsanitize=address,undefined,
float-cast-overflow,float-divide-by-zero`` (nothing else needed), first runs
its named regression cases and the corpus ``fmus/test/fuzz_corpus`` (inputs
that once found a bug), then seeded random and mutated inputs for
``FUZZ_SECONDS`` of CPU time each (default 6; seed ``FUZZ_SEED``, default 1).
A failure names the input file to replay: ``build/fuzz/<target> <file>``.
"""
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FMUS = ROOT / "fmus"
CORPUS = FMUS / "test" / "fuzz_corpus"
BUILD = ROOT / "build" / "fuzz"
TARGETS = [(m, v) for v in (2, 3) for m in ("RigidContact", "CompliantContact")]
SECONDS = float(os.environ.get("FUZZ_SECONDS", "6"))
SEED = int(os.environ.get("FUZZ_SEED", "1"))
SAN = ["-fsanitize=address,undefined,float-cast-overflow,float-divide-by-zero",
       "-fno-sanitize-recover=all", "-fno-omit-frame-pointer", "-g", "-O1"]


def _name(model, version):
    return f"fuzz_{model}_fmi{version}"


def _compile_command(model, version):
    src = FMUS / "src"
    cmd = [os.environ.get("CC", "cc"), "-std=c99", "-D_DEFAULT_SOURCE", *SAN,
           "-Wall", "-Wextra", "-Wno-unused-parameter", "-Werror",
           f"-I{FMUS / 'include'}", f"-I{FMUS / model}",
           str(FMUS / "test" / f"fuzz_fmi{version}.c"), str(src / "fmu_core.c"),
           str(src / "contact_events.c"), str(src / "flow.c"), str(src / "expm.c"),
           str(src / f"fmi{version}Functions.c"), str(FMUS / model / "model.c")]
    if version == 3:     # count the FMI 3 layer's calloc/free for the leak oracle
        cmd += ["-DFUZZ_WRAP_ALLOC", "-Wl,--wrap=calloc,--wrap=free"]
    return cmd + ["-lm", "-o", str(BUILD / _name(model, version))]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Build the four targets and run them side by side; results by target."""
    cc = os.environ.get("CC", "cc")
    if shutil.which(cc) is None:
        pytest.fail(f"the fuzz test needs a C compiler with -fsanitize support ({cc!r} not found); "
                    "install gcc (Debian: apt-get install gcc)")
    BUILD.mkdir(parents=True, exist_ok=True)
    builds = {t: subprocess.Popen(_compile_command(*t), stdout=subprocess.PIPE,
                                  stderr=subprocess.STDOUT, text=True) for t in TARGETS}
    for t, p in builds.items():
        out, _ = p.communicate(timeout=300)
        assert p.returncode == 0, f"building {_name(*t)} failed:\n{out[-4000:]}"
    art = tmp_path_factory.mktemp("fuzz")
    env = dict(os.environ,
               ASAN_OPTIONS="detect_leaks=1:abort_on_error=1",
               UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:abort_on_error=1")
    procs = {}
    for t in TARGETS:
        procs[t] = subprocess.Popen(
            [str(BUILD / _name(*t)), f"-seconds={SECONDS}", f"-seed={SEED}", "-quiet", str(CORPUS)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            env=dict(env, FUZZ_ARTIFACT=str(art / f"{_name(*t)}.bin")))
    results = {}
    for t, p in procs.items():
        try:
            out, err = p.communicate(timeout=60 + 4 * SECONDS)
        except subprocess.TimeoutExpired:
            p.kill()
            out, err = p.communicate()
            err += "\n(test timeout)"
        results[t] = (p.returncode, out, err, art / f"{_name(*t)}.bin")
    return results


@pytest.mark.parametrize("target", TARGETS, ids=[_name(*t) for t in TARGETS])
def test_fuzzed_call_sequences_are_clean(runs, target):
    rc, out, err, artifact = runs[target]
    report = out + err
    replay = f"\nreplay: {BUILD / _name(*target)} {artifact}" if artifact.exists() else ""
    for bad in ("FUZZ FAILURE", "AddressSanitizer", "LeakSanitizer", "runtime error"):
        assert bad not in report, report[-6000:] + replay
    assert rc == 0, report[-6000:] + replay
    assert "fuzz: regression cases passed" in out
    n_corpus = len([p for p in CORPUS.iterdir() if not p.name.startswith(".")])
    assert n_corpus >= 3 and f"fuzz: {n_corpus} corpus inputs replayed" in out, out
    n_random = int(out.split("fuzz: ")[-1].split()[0])
    assert "all oracles held" in out and n_random >= 50, out   # the fuzzing really ran
