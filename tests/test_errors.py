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
