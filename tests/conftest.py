"""Shared fixtures: the reference FMUs and a pythonfmu twin of the rigid plant."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).parent


@pytest.fixture(scope="session")
def twin_fmu(tmp_path_factory) -> Path:
    """The rigid plant (1)-(2) built by another tool (pythonfmu, scipy inside)."""
    out = tmp_path_factory.mktemp("twin")
    exe = Path(sys.executable).with_name("pythonfmu")
    cmd = [str(exe) if exe.exists() else shutil.which("pythonfmu"), "build",
           "-f", str(HERE / "plants" / "RigidContactPy.py"), "-d", str(out)]
    subprocess.run(cmd, check=True, capture_output=True, cwd=out)
    return out / "RigidContactPy.fmu"
