"""Result files: atomic writes (an interrupt never leaves a truncated file), round trips."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from fmu_switch import simulate
from fmu_switch.results import atomic_write, load_result, save_result, write_csv


@pytest.fixture(scope="module")
def short_run():
    return simulate("paper-fig2", rate=10_000, t_end=0.12)


def _interrupt_mid_write(monkeypatch):
    """to_csv writes half of its text, then Ctrl-C arrives."""
    real = pd.DataFrame.to_csv

    def half_then_interrupt(self, path, *args, **kwargs):
        text = real(self, None, *args, **kwargs)
        with open(path, "w") as f:
            f.write(text[: len(text) // 2])               # cut mid-number
        raise KeyboardInterrupt
    monkeypatch.setattr(pd.DataFrame, "to_csv", half_then_interrupt)


def test_interrupted_result_leaves_no_file(tmp_path, monkeypatch, short_run):
    import fmu_switch.results as results
    target = tmp_path / "run.csv"
    real = results.write_rows

    def half_then_interrupt(file, X):
        real(file, X[: len(X) // 2])                        # half the rows are on disk
        file.write(b"0.00012")                              # cut mid-number
        file.flush()
        raise KeyboardInterrupt
    monkeypatch.setattr(results, "write_rows", half_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        save_result(short_run, target)
    assert not target.exists()
    # the sidecar may be whole (it is written first) but no partial file is left behind
    leftovers = [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]
    assert leftovers == []


def test_interrupted_rewrite_keeps_the_old_file(tmp_path, monkeypatch):
    target = tmp_path / "table.csv"
    old = pd.DataFrame({"a": [1.0, 2.0]})
    write_csv(old, target)
    before = target.read_bytes()
    _interrupt_mid_write(monkeypatch)
    with pytest.raises(KeyboardInterrupt):
        write_csv(pd.DataFrame({"a": np.arange(1000) / 7}), target)
    assert target.read_bytes() == before


def test_atomic_write_renames_only_when_whole(tmp_path):
    target = tmp_path / "sub" / "x.txt"
    with atomic_write(target) as tmp:
        tmp.write_text("whole")
        assert not target.exists() and tmp.parent == target.parent
    assert target.read_text() == "whole"


def test_result_csv_is_what_pandas_writes(tmp_path, short_run):
    """The fast writer (numpy.savetxt) gives the bytes of to_csv(index=False, float_format="%.17g")."""
    out = short_run.copy()
    out["mode"] = (out["mode"].astype(str) == "contact").astype(int)
    path = save_result(short_run, tmp_path / "run.csv")
    assert path.read_text() == out.to_csv(index=False, float_format="%.17g")


def test_round_trip_keeps_values_and_mode_type(tmp_path, short_run):
    path = save_result(short_run, tmp_path / "run.csv")
    back = load_result(path)
    assert list(back.columns) == list(short_run.columns)
    assert back["mode"].dtype == short_run["mode"].dtype            # same categorical, same order
    assert list(back["mode"].cat.categories) == ["free", "contact"]
    assert (back["mode"] == short_run["mode"]).all()
    num = [c for c in short_run.columns if c != "mode"]
    np.testing.assert_array_equal(back[num].to_numpy(), short_run[num].to_numpy())   # %.17g: exact
    assert back.attrs["rate"] == short_run.attrs["rate"] == 10_000.0
    assert json.loads(path.with_suffix(".json").read_text())["units"]["F_e"] == "N"


def test_a_written_file_has_the_mode_open_would_give(tmp_path, short_run):
    """Written through a private temporary file, but readable as a plainly opened file is (umask)."""
    import os
    import stat
    old = os.umask(0o022)
    try:
        save_result(short_run, tmp_path / "run.csv")
    finally:
        os.umask(old)
    for name in ("run.csv", "run.json"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o644, name


@pytest.mark.parametrize("compiled", [True, False])
def test_write_rows_writes_numpys_savetxt_bytes(compiled, monkeypatch):
    """The compiled formatter (where there is one) and numpy's give the same file, value for value."""
    import io
    from fmu_switch import results
    from fmu_switch.results import _formatter, write_rows
    if not compiled:
        monkeypatch.setattr(results, "_FORMATTER", [None])
    rng = np.random.default_rng(3)
    table = rng.standard_normal((3000, 7)) * 10.0 ** rng.integers(-320, 308, (3000, 7))
    table[5, 3], table[7, 1], table[9, 2], table[11, 0], table[13, 4] = np.nan, -np.inf, -0.0, 5e-324, np.inf
    table[15, 5] = -np.nan
    ours, numpys = io.BytesIO(), io.BytesIO()
    write_rows(ours, table)
    np.savetxt(numpys, table, fmt="%.17g", delimiter=",")
    assert ours.getvalue() == numpys.getvalue()
    assert np.array_equal(np.loadtxt(io.BytesIO(ours.getvalue()), delimiter=","), table, equal_nan=True)
    import shutil
    if compiled and (shutil.which("cc") or shutil.which("gcc")):
        assert _formatter() is not None          # the compiled one was the one checked here


def test_a_result_pickles_with_its_attrs(short_run):
    """A result goes through pickle (multiprocessing, Dask, joblib) whole: rows, attrs, read-only entries."""
    import pickle
    back = pickle.loads(pickle.dumps(short_run))
    pd.testing.assert_frame_equal(back, short_run, check_exact=True)
    assert back.attrs == short_run.attrs and back.attrs["units"]["F_e"] == "N"
    with pytest.raises(TypeError, match="read-only"):
        back.attrs["units"]["F_e"] = "kN"
