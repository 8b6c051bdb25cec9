"""Shared fixtures: the reference FMUs and a pythonfmu twin of the rigid plant."""

import shutil
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

HERE = Path(__file__).parent

#: test files of minutes that start first (``make test``: ``pytest -n 2 --dist loadfile``), so
#: that one worker runs them while the other shares the rest, instead of one ending the run alone
EARLY = ("test_wheel.py",)


def pytest_configure(config):
    """pytest-xdist's ``--dist loadfile`` hands out the files with most tests first
    (``--loadscope-reorder``, its default); :func:`pytest_collection_modifyitems` makes that
    order itself, with :data:`EARLY` before it, so xdist is told to keep the collection's order."""
    if getattr(config.option, "dist", "no") in ("loadfile", "loadscope"):
        config.option.loadscopereorder = False


def pytest_collection_modifyitems(config, items):
    """:data:`EARLY` first; then, in an xdist worker (whose collection the controller hands
    out), the files by their number of tests, most first, as xdist would order them; within a
    file the collection's order."""
    in_worker = hasattr(config, "workerinput")
    count = Counter(item.path for item in items)
    items.sort(key=lambda item: (item.path.name not in EARLY, -count[item.path] if in_worker else 0))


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
