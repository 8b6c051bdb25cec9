"""`fmu-switch simulate` from the command line: files, exit status, messages."""

import json

import numpy as np
import pandas as pd
import pytest

from fmu_switch import simulate
from fmu_switch.cli import main


@pytest.mark.parametrize("name", ["paper-fig2", "paper-fig3", "paper-fig5"])
def test_simulate_writes_columns(tmp_path, capsys, name):
    out = tmp_path / "run.csv"
    assert main(["simulate", name, "--rate", "100000", "--out", str(out), "--plot", str(tmp_path / "run.png")]) == 0
    df = pd.read_csv(out)
    cols = ["time", "x", "v", "F_e", "F_c", "x_d", "dx_d", "ddx_d", "F_d", "mode"]
    if name == "paper-fig5":
        cols += ["x_t", "v_t", "F_t"]
    assert list(df.columns) == cols
    assert len(df) == 40001
    attrs = json.loads(out.with_suffix(".json").read_text())
    assert attrs["rate"] == 100000 and attrs["status"] == "ok"
    assert (tmp_path / "run.png").stat().st_size > 10_000
    # the CSV holds the same numbers as the Python API
    ref = simulate(name, rate=100_000)
    assert np.array_equal(df["F_c"].to_numpy(), ref["F_c"].to_numpy())
    assert "40001 samples at 100000 Hz" in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [
    (["--set", "k_p=-1"], "parameter `k_p` = -1.0 is not allowed; expected a finite number > 0"),
    (["--set", "kp=3"], "parameter `kp` = '3' is not allowed; expected a parameter name"),
    (["--set", "b_f=inf"], "parameter `b_f` = 'inf' is not allowed; expected a finite number"),
    (["--map", "x"], "`--map` = 'x' is not allowed; expected the form ours=theirs"),
    (["--map", "y=body.s"], "expected a name of ours on the left"),
    (["--rate", "3000", "--t-end", "0.1001"], "parameter `t_end` = 0.1001 is not allowed"),
    (["--fmu", "nothere.fmu"], "FMU file nothere.fmu does not exist"),
])
def test_bad_input_exit_2(tmp_path, capsys, argv, message):
    out = tmp_path / "run.csv"
    assert main(["simulate", "paper-fig2", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not out.exists()


def test_other_plant_kind_is_warned(tmp_path, capsys):
    """A rigid FMU for a wrist scenario (or the reverse) runs, but says so."""
    from fmu_switch.plant import reference_fmu
    assert main(["simulate", "paper-fig5", "--fmu", str(reference_fmu("RigidContact")), "--rate", "5000",
                 "--out", str(tmp_path / "a.csv")]) == 0
    err = capsys.readouterr().err
    assert "warning: RigidContact.fmu has no parameter M_t, k_t, b_t, x_t0, v_t0" in err
    assert main(["simulate", "paper-fig2", "--fmu", str(reference_fmu("CompliantContact")), "--rate", "5000",
                 "--out", str(tmp_path / "b.csv")]) == 0
    assert "has a compliant wrist (x_t, v_t, F_t) that scenario 'paper-fig2' does not describe" in \
        capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["simulate", "paper-fig2", "--plot", "x.txt"], "`--plot` = 'x.txt' is not allowed; expected a file name ending in .png"),
    (["simulate", "paper-fig2", "--rate", "1e12", "--t-end", "1"], "at most 1e+08 samples per run"),
    (["reproduce", "--rate", "0"], "parameter `rate` = 0.0 is not allowed; expected a finite number > 0"),
])
def test_more_bad_input_exit_2(tmp_path, capsys, argv, message):
    out = tmp_path / "o.csv"
    extra = ["--out", str(out)] if argv[0] == "simulate" else ["--out", str(tmp_path / "dir")]
    assert main([*argv, *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not out.exists() and not (tmp_path / "dir").exists()


def test_unwritable_output_is_exit_2(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["reproduce", "--out", str(blocker)]) == 2
    assert "cannot write" in capsys.readouterr().err
    assert main(["simulate", "paper-fig2", "--rate", "5000", "--out", str(blocker / "run.csv")]) == 2
    assert "cannot write" in capsys.readouterr().err


def test_the_version_is_the_installed_metadata(capsys):
    """fmu_switch.__version__, `fmu-switch --version` and a run's provenance say what pip installed."""
    from importlib.metadata import version

    import fmu_switch
    from fmu_switch.cli import main
    from fmu_switch.provenance import package_version
    assert fmu_switch.__version__ == version("fmu_switch") == package_version()
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0 and capsys.readouterr().out.strip() == f"fmu-switch {version('fmu_switch')}"
