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
    (["--map", "x"], "`--map` = 'x' is not allowed; expected the form name=FMU.variable"),
    (["--map", "y=body.s"], "expected a variable of ours on the left"),
    (["--rate", "3000", "--t-end", "0.1001"], "parameter `t_end` = 0.1001 is not allowed"),
    (["--fmu", "nothere.fmu"], "FMU file nothere.fmu does not exist"),
])
def test_bad_input_exit_2(tmp_path, capsys, argv, message):
    out = tmp_path / "run.csv"
    assert main(["simulate", "paper-fig2", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not out.exists()
