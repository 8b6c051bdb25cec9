"""Every public function of every module documents every argument (numpydoc),
and every module says what it holds and what it exports."""

import importlib
import inspect
import pkgutil

import pytest

import fmu_switch

#: every module of the package and of its subpackages (``__main__`` runs the CLI on import)
MODULES = sorted(m.name for m in pkgutil.walk_packages(fmu_switch.__path__, "fmu_switch.")
                 if not m.name.endswith("__main__"))


def test_subpackages_are_walked():
    assert {"fmu_switch.stability.theorem", "fmu_switch.sweep.store", "fmu_switch.plots.maps",
            "fmu_switch.cli.options", "fmu_switch.interface"} <= set(MODULES)


@pytest.mark.parametrize("module", MODULES)
def test_public_docstrings_document_every_argument(module):
    mod = importlib.import_module(module)
    assert mod.__doc__, f"{module} has no module docstring"
    assert hasattr(mod, "__all__"), f"{module} has no __all__"
    for name in mod.__all__:
        obj = getattr(mod, name)
        if not callable(obj) or getattr(obj, "__module__", module) != module:
            continue
        doc = inspect.getdoc(obj) or ""
        assert doc, f"{module}.{name} has no docstring"
        if inspect.isclass(obj):
            continue
        params = [p for p in inspect.signature(obj).parameters if p not in ("self", "cls")]
        if params:
            assert "Parameters\n----------" in doc, f"{module}.{name}: no Parameters section"
            section = doc.split("Parameters\n----------", 1)[1]
            for p in params:
                assert p in section, f"{module}.{name}: argument `{p}` undocumented"


def test_the_sweep_file_errors_in_docs_sweeps_md_are_what_the_tool_prints(tmp_path, capsys):
    """The error block of docs/sweeps.md, line by line, from the files its note names (a line
    ending in "..." is compared up to there)."""
    from pathlib import Path

    from fmu_switch.cli import main
    page = (Path(__file__).resolve().parents[1] / "docs" / "sweeps.md").read_text()
    block = page.split("exits with status 2:\n\n```\n", 1)[1].split("```", 1)[0].splitlines()
    files = ['[grid]\nbt = [1.0]\n', '[random]\nsamples = 10\nb_t = [5.0, 1.0]\n',
             '[grid]\nb_t = [-1.0, 5.0, 10.0, 50.0, 100.0]\n', 'rate = 3000.0\nt_end = 0.4001\n']
    assert len(block) == len(files)
    for shown, body in zip(block, files):
        path = tmp_path / "sweep.toml"
        path.write_text('scenario = "paper-fig5"\n' + body)
        shown = shown.replace("sweep.toml", str(path))
        assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--dry-run"]) == 2
        err = capsys.readouterr().err.strip()
        if shown.endswith("..."):
            assert err.startswith(shown[:-3]), (err, shown)
        else:
            assert err == shown


def test_the_fmpy_batch_command_of_docs_sweeps_md_runs_as_written(tmp_path):
    """The page's `fmpy simulate` block, run by bash in an empty folder that sees the repository's
    fmus/ and examples/: it writes its CSV with the columns it asks for."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    import pandas as pd
    root = Path(__file__).resolve().parents[1]
    page = (root / "docs" / "sweeps.md").read_text()
    block = page.split("## `fmpy simulate` batch runs", 1)[1].split("```sh\n", 1)[1].split("```", 1)[0]
    for name in ("fmus", "examples"):
        (tmp_path / name).symlink_to(root / name)
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    done = subprocess.run(["bash", "-euc", block], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    df = pd.read_csv(tmp_path / "out" / "fmpy_batch" / "wrist_bt171_kt5e4.csv")
    assert list(df.columns) == ["time", "x", "v", "F_e", "x_t", "v_t", "F_t"] and df["time"].iloc[-1] == 0.05
