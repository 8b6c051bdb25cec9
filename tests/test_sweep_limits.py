"""A sweep states its size before it starts and refuses what it cannot hold (issue 27, part 2)."""

from __future__ import annotations

import shutil
from collections import namedtuple

import pytest

from fmu_switch.cli import main
from fmu_switch.sweep import MAX_RUNS, load_sweep
from fmu_switch.sweep.runner import RUN_SECONDS, RUN_STEP_SECONDS, STORE_BYTES_PER_RUN, estimate


def _write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_a_ten_billion_run_grid_is_refused_with_its_count_and_nothing_written(tmp_path, capsys):
    """The issue's 1e10 runs: two explicit 1e5-value lists (a 2.2 MB file)."""
    vals = ", ".join(f"{10 + i * 1e-3:.6f}" for i in range(100_000))
    p = _write(tmp_path, f'scenario = "paper-fig5"\n[grid]\nb_t = [{vals}]\nk_t = [{vals}]\n')
    out = tmp_path / "out"
    assert main(["sweep", str(p), "--out", str(out)]) == 2
    _, err = capsys.readouterr()
    assert "10,000,000,000 runs (b_t 100,000 x k_t 100,000)" in err and f"{MAX_RUNS:,}" in err
    assert "Traceback" not in err and not out.exists()


@pytest.mark.parametrize("text, words", [
    ('[grid]\nb_t = { start = 1, stop = 10, num = 300000000 }\n', ["300,000,000 runs (b_t 300,000,000)",
                                                                 "exceed the limit"]),
    ('[grid]\nb_t = { start = 1, stop = 10, num = 20000 }\nk_t = { start = 1e4, stop = 1e5, num = 20000 }\n',
     ["400,000,000 runs (b_t 20,000 x k_t 20,000)"]),
    ('[grid]\nb_t = [1.0, 2.0, 3.0]\n[random]\nsamples = 100000000\nk_t = [1e4, 1e5]\n',
     ["300,000,000 runs (b_t 3 x 100,000,000 random samples)"]),
    ('[random]\nsamples = 500000000\nk_t = [1e4, 1e5]\n', ["500,000,000 runs (500,000,000 random samples)"]),
])
def test_counts_beyond_the_limit_are_refused_before_expansion(tmp_path, text, words):
    from fmu_switch.errors import SweepFileError
    p = _write(tmp_path, 'scenario = "paper-fig5"\n' + text)
    with pytest.raises(SweepFileError) as e:
        load_sweep(p)
    for w in words:
        assert w in str(e.value)
    assert str(p) in str(e.value)


def test_dry_run_states_count_time_and_store_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["sweep", "examples/sweeps/fig5-wrist.toml", "--out", str(out), "--workers", "2",
                 "--dry-run"]) == 0
    text, _ = capsys.readouterr()
    assert "1,000 runs of up to 8,000 steps" in text and "dry run: nothing run, nothing written" in text
    assert not out.exists()
    est = estimate(load_sweep("examples/sweeps/fig5-wrist.toml"), 2)
    assert est.runs == 1000 and est.steps_per_run == 8000
    assert est.seconds == pytest.approx(1000 * (RUN_SECONDS + 8000 * RUN_STEP_SECONDS) / 2)
    assert est.store_bytes == pytest.approx(1000 * STORE_BYTES_PER_RUN, rel=0.1)


def test_a_swept_rate_estimates_the_longest_run(tmp_path):
    p = _write(tmp_path, 'scenario = "paper-fig2"\nt_end = 0.2\n[grid]\nrate = [1000.0, 50000.0]\n')
    assert estimate(load_sweep(p), 1).steps_per_run == 10_000


def test_a_store_larger_than_the_free_disk_is_refused_before_anything_is_written(tmp_path, capsys,
                                                                                 monkeypatch):
    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(shutil, "disk_usage", lambda p: usage(10**9, 10**9 - 50_000, 50_000))
    out = tmp_path / "out"
    assert main(["sweep", "examples/sweeps/fig5-wrist.toml", "--out", str(out), "--workers", "1"]) == 2
    _, err = capsys.readouterr()
    assert "needs about 1.07 MB" in err and "0.05 MB free" in err and "nothing was written" in err
    assert not out.exists()
