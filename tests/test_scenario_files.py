"""Scenario files: every bad document is a clear error with the key and the
allowed values, never a traceback (hypothesis feeds random documents)."""

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fmu_switch import ParameterError, ScenarioError, load_scenario
from fmu_switch.cli import main
from fmu_switch.params import PARAMETER_NAMES, scenario_from_dict
from fmu_switch.trajectory import trajectory_for


def test_syntax_error_has_line_number(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('name = "x"\n[controller]\nk_p = = 3\n')
    with pytest.raises(ScenarioError, match=r"bad\.toml: TOML syntax error: .*line 3"):
        load_scenario(p)


@pytest.mark.parametrize("doc, message", [
    ({"controler": {}}, "unknown key `controler`; allowed:"),
    ({"controller": {"kp": 1.0}}, "unknown key `kp` in [controller]; allowed: M_a, b_f, be_hat"),
    ({"controller": {"k_p": "stiff"}}, "parameter `k_p` = 'stiff' is not allowed; expected a finite number > 0"),
    ({"manipulator": {"M": -1.0}}, "parameter `M` = -1.0 is not allowed; expected a finite number > 0"),
    ({"environment": {"b_e": math.nan}}, "parameter `b_e` = nan is not allowed"),
    ({"simulation": {"rate": 0}}, "parameter `rate` = 0 is not allowed; expected a finite number > 0"),
    ({"simulation": {"dt": 1e-5}}, "unknown key `dt` in [simulation]; allowed: rate, t_end, t0"),
    ({"wrist": [1, 2]}, "[wrist] must be a table"),
])
def test_bad_documents(doc, message):
    with pytest.raises((ScenarioError, ParameterError)) as err:
        scenario_from_dict(doc, "s.toml")
    assert message in str(err.value)
    assert str(err.value).startswith("s.toml")          # the file is named, for keys and values alike
    if isinstance(err.value, ParameterError):
        table = next(iter(doc))
        assert str(err.value).startswith(f"s.toml [{table}]: parameter")


def test_cli_reports_bad_file_with_exit_2(tmp_path, capsys):
    p = tmp_path / "s.toml"
    p.write_text("[controller]\nb_f = -3\n")
    assert main(["analyze", str(p)]) == 2
    assert "parameter `b_f` = -3 is not allowed; expected a finite number >= 0" in capsys.readouterr().err


values = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6),
                   st.text(max_size=5), st.booleans(), st.lists(st.floats(-1, 1), max_size=3))
names = st.sampled_from(sorted(PARAMETER_NAMES) + ["bogus", "t", "x", "F"])
tables = st.dictionaries(names, values, max_size=4)
segments = st.lists(st.fixed_dictionaries(
    {"mode": st.sampled_from(["free", "contact", "hover"])},
    optional={"t": st.lists(st.floats(-1, 1), max_size=4), "x": st.lists(st.floats(-0.01, 0.01), max_size=4),
              "v": st.lists(st.floats(-1, 1), max_size=4), "F": st.lists(st.floats(-10, 10), max_size=4)}),
    max_size=4)
documents = st.fixed_dictionaries({}, optional={
    "manipulator": tables, "environment": tables, "controller": tables, "wrist": tables,
    "initial": tables, "simulation": st.dictionaries(st.sampled_from(["rate", "t_end", "t0", "dt"]), values),
    "profile": st.fixed_dictionaries({"segments": segments}), "extra": values})


@settings(max_examples=300, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(documents)
def test_random_documents_never_traceback(doc):
    """Either a valid scenario and trajectory, or our error with a message."""
    try:
        s = scenario_from_dict(doc, "random.toml")
        if s.profile:
            trajectory_for(s)
    except (ScenarioError, ParameterError) as exc:
        assert str(exc)
