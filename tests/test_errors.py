"""The exceptions keep their fields and message across a process boundary (pickle, as Dask sends them)."""

from __future__ import annotations

import pytest

from fmu_switch import ParameterError


@pytest.mark.parametrize("make", [
    lambda: ParameterError("k_e (lower bound)", -1.0, "k_e > 0"),
    lambda: ParameterError("k_p", "4000", "a finite number > 0", where="t1.toml [controller]"),
])
def test_errors_survive_pickling_as_across_a_dask_worker(make):
    import pickle
    e = make()
    back = pickle.loads(pickle.dumps(e))
    assert type(back) is type(e) and str(back) == str(e) and back.name == e.name and back.where == e.where


def test_other_errors_with_fields_survive_pickling():
    import pickle
    from fmu_switch.errors import FmuCallError, ModelicaExportError
    for e in (FmuCallError("fmi2DoStep", 3, 0.5, ["a", "b"]), ModelicaExportError("bad", "syntax", "M.mo", 3)):
        back = pickle.loads(pickle.dumps(e))
        assert type(back) is type(e) and str(back) == str(e)


@pytest.mark.parametrize("argv, where", [
    (["simulate", "paper-fig2", "--rate", "-5"], "--rate: parameter `rate` = -5.0"),
    (["simulate", "paper-fig2", "--t-end", "0.400001"], "--t-end: parameter `t_end` = 0.400001"),
    (["simulate", "paper-fig2", "--set", "b_f=-3"], "--set b_f: parameter `b_f` = -3.0"),
    (["analyze", "paper-fig2", "--set", "k_p=-1"], "--set k_p: parameter `k_p` = -1.0"),
])
def test_a_bad_value_on_the_command_line_names_its_flag(tmp_path, capsys, argv, where):
    from fmu_switch.cli import main
    assert main([*argv, *(["--out", str(tmp_path / "r.csv")] if argv[0] == "simulate" else [])]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"fmu-switch {argv[0]}: error: {where} is not allowed") and not list(tmp_path.iterdir())


@pytest.mark.parametrize("kwargs, where", [
    ({"rate": -5}, "keyword rate=: parameter `rate` = -5"),
    ({"t_end": 0.4000001}, "keyword t_end=: parameter `t_end` = 0.4000001"),
    ({"overrides": {"b_f": -3}}, "overrides['b_f']: parameter `b_f` = -3"),
])
def test_a_bad_value_in_a_python_call_names_its_keyword(kwargs, where):
    import fmu_switch as fs
    with pytest.raises(ParameterError) as e:
        fs.simulate("paper-fig2", **kwargs)
    assert str(e.value).startswith(f"{where} is not allowed")


@pytest.mark.parametrize("call, where", [
    (lambda fs: fs.analyze("paper-fig2", overrides={"k_p": -1}), "overrides['k_p']: parameter `k_p` = -1"),
    (lambda fs: fs.design("paper-fig2", "b_f", overrides={"k_d": -1}), "overrides['k_d']: parameter `k_d` = -1"),
    (lambda fs: fs.certify("paper-fig2", {"k_e": (8e5, 1.2e6)}, overrides={"b_f": -2}),
     "overrides['b_f']: parameter `b_f` = -2"),
])
def test_the_analysis_entry_points_name_the_override(call, where):
    import fmu_switch as fs
    with pytest.raises(ParameterError) as e:
        call(fs)
    assert str(e.value).startswith(f"{where} is not allowed")


@pytest.mark.parametrize("doc, shown", [
    ({"set": {"b_f": -3.0}}, "sweep.toml: [set]: parameter `b_f` = -3.0 is not allowed"),
    ({"rate": -5.0}, "sweep.toml: `rate`: parameter `rate` = -5.0 is not allowed"),
])
def test_a_sweep_files_fixed_value_names_its_table(doc, shown):
    from fmu_switch.sweep import SweepFileError, sweep_from_dict
    with pytest.raises(SweepFileError) as e:
        sweep_from_dict({"scenario": "paper-fig5", **doc}, "sweep.toml")
    assert str(e.value).startswith(shown)
