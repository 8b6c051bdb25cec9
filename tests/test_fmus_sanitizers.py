"""The reference FMUs' C code under AddressSanitizer and UndefinedBehaviorSanitizer.

Builds fmus/ with ``-DFMUS_SANITIZE=ON`` into ``build/fmus-asan`` and runs the
scripted call sequences of ``fmus/test/driver_fmi2.c`` and ``driver_fmi3.c``
(every API entry point, bad input, FMU state, contact-rich stepping) for
both models.  Any memory error, leak or undefined behaviour aborts the
driver; a failed expectation makes it exit non-zero.
"""
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BUILD = ROOT / "build" / "fmus-asan"
DRIVERS = [f"driver_{m}_fmi{v}" for m in ("RigidContact", "CompliantContact") for v in (2, 3)]

pytestmark = pytest.mark.skipif(shutil.which("cmake") is None or shutil.which("cc") is None,
                                reason="needs cmake and a C compiler")


@pytest.fixture(scope="module")
def drivers():
    subprocess.run(["cmake", "-S", str(ROOT / "fmus"), "-B", str(BUILD), "-DFMUS_SANITIZE=ON",
                    "-DCMAKE_BUILD_TYPE=Debug"], check=True, capture_output=True)
    res = subprocess.run(["cmake", "--build", str(BUILD), "--parallel", "2", "--target", *DRIVERS],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-4000:]
    return {d: BUILD / d for d in DRIVERS}


@pytest.mark.parametrize("driver", DRIVERS)
def test_call_sequence_is_clean_under_sanitizers(drivers, driver):
    env = dict(os.environ,
               ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:exitcode=99",
               UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:exitcode=98")
    res = subprocess.run([str(drivers[driver])], capture_output=True, text=True, env=env,
                         timeout=120)
    report = res.stdout + res.stderr
    assert res.returncode == 0, report
    assert "all expectations met" in res.stdout
    assert "AddressSanitizer" not in report and "LeakSanitizer" not in report
    assert "runtime error" not in report
