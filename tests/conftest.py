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


@pytest.fixture(scope="module")
def client():
    """A local Dask cluster of two single-threaded worker processes, shared by a module's sweep tests."""
    import logging
    from distributed import Client, LocalCluster
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                           silence_logs=logging.ERROR)
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()
