"""fmu-switch analyze / design / map, through fmu_switch.cli.main."""

from __future__ import annotations

import json

import pytest

from fmu_switch.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_analyze_json(capsys):
    code, out, _ = run(capsys, "analyze", "paper-fig2", "--json")
    assert code == 0
    d = json.loads(out)
    assert d["K1"] == 4000 and d["B1"] == 80 and d["K2"] == 2e6 and d["B2"] == 25
    assert d["guas"] is False and d["condition"] == "none"
    assert d["Lambda"] == pytest.approx(10.704019, rel=1e-6)
    assert d["Lambda_1"] * d["Lambda_2"] == pytest.approx(d["Lambda"])
    for m in d["modes"]:
        assert {"name", "poles", "eigenvectors", "visible"} <= set(m)


def test_analyze_json_nulls(capsys):
    code, out, _ = run(capsys, "analyze", "paper-fig2", "--set", "k_d=1000", "--set", "b_f=5000", "--json")
    d = json.loads(out)
    assert code == 0 and d["condition"] == "i.a" and d["guas"] is True
    assert d["Lambda"] is None and d["Lambda_1"] is None


@pytest.mark.parametrize("name, verdict", [
    ("paper-fig2", "NOT certified"), ("paper-fig3", "NOT certified"), ("paper-fig5", "CERTIFIED")])
def test_analyze_report(capsys, name, verdict):
    code, out, _ = run(capsys, "analyze", name)
    assert code == 0 and verdict in out and "Lambda" in out and "numerical return map" in out


def test_analyze_portrait(capsys, tmp_path):
    f = tmp_path / "p.png"
    code, out, _ = run(capsys, "analyze", "paper-fig5", "--portrait", str(f))
    assert code == 0 and f.exists()


def test_design_json(capsys):
    code, out, _ = run(capsys, "design", "paper-fig5", "--vary", "b_t", "--json")
    d = json.loads(out)
    assert code == 0 and d["parameter"] == "b_t"
    assert d["value"] == pytest.approx(163.8005, rel=1e-6) and d["Lambda"] == pytest.approx(1.0)


def test_design_text(capsys):
    code, out, _ = run(capsys, "design", "paper-fig2", "--vary", "b_f", "--range", "1:1e6")
    assert code == 0 and "b_f > 9586.1" in out


def test_map(capsys, tmp_path):
    f = tmp_path / "map.png"
    code, out, _ = run(capsys, "map", "paper-fig5", "--x", "b_t:10:1000", "--y", "k_t:1e4:1e6",
                       "--out", str(f), "--n", "6")
    assert code == 0 and f.exists() and (tmp_path / "map.csv").exists()


@pytest.mark.parametrize("argv, words", [
    (["analyze", "paper-fig2", "--set", "bogus=1"], ["bogus", "parameter name"]),
    (["analyze", "paper-fig2", "--set", "b_f=abc"], ["b_f", "'abc'", "finite number"]),
    (["analyze", "paper-fig2", "--set", "b_f=inf"], ["b_f", "inf", "finite number"]),
    (["analyze", "paper-fig2", "--set", "b_f=nan"], ["b_f", "nan", "finite number"]),
    (["analyze", "paper-fig2", "--set", "M=-1"], ["`M`", "-1", "> 0"]),
    (["analyze", "paper-fig2", "--set", "k_p=0"], ["`k_p`", "0", "> 0"]),
    (["analyze", "paper-fig2", "--set", "b_f"], ["name=value"]),
    (["analyze", "paper-fig2", "--set", "k_p=3e6"], ["K2 > K1", "K1 = 3e+06"]),
    (["analyze", "no-such-scenario"], ["unknown scenario"]),
    (["design", "paper-fig2", "--vary", "M_a"], ["M_a", "does not enter"]),
    (["design", "paper-fig2", "--vary", "b_f", "--target", "1.5"], ["target", "1.5", "<= 1"]),
    (["design", "paper-fig2", "--vary", "b_f", "--range", "1:100"], ["no value of `b_f`"]),
    (["design", "paper-fig2", "--vary", "b_f", "--range", "x:100"], ["--range", "finite number"]),
    (["map", "paper-fig2", "--x", "b_f:1", "--y", "k_d:1:10", "--out", "m.png"], ["NAME:LO:HI"]),
    (["map", "paper-fig2", "--x", "b_f:10:1", "--y", "k_d:1:10", "--out", "m.png"], ["b_f", "10:1", "0 < LO < HI"]),
    (["map", "paper-fig2", "--x", "b_f:-1:10", "--y", "k_d:1:10", "--out", "m.png"], ["b_f", "0 < LO < HI"]),
    (["map", "paper-fig2", "--x", "b_f:1:10", "--y", "k_d:1:10", "--out", "m.svg"], ["--out", ".png"]),
])
def test_bad_input_exit_2(capsys, argv, words):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.startswith(f"fmu-switch {argv[0]}: error:")
    for w in words:
        assert w in err
    assert "Traceback" not in err


def test_output_into_a_closed_pipe_is_quiet():
    """`fmu-switch analyze ... | head -2`: the reader is gone; no "Broken pipe" on stderr, exit 0."""
    import subprocess
    import sys
    proc = subprocess.Popen([sys.executable, "-m", "fmu_switch.cli", "analyze", "paper-fig2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()                  # as `head` does, before anything is written
    _, err = proc.communicate(timeout=300)
    assert err.decode() == "" and proc.returncode == 0


def test_version(capsys):
    import fmu_switch
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"fmu-switch {fmu_switch.__version__}"
