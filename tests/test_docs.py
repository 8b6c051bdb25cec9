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
