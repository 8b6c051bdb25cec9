"""What the tests of the Modelica exporter share (tests/test_modelica_export.py, test_modelica_events.py).

Skipped only where no Python >= 3.12 exists for the front end; a missing
``.venv-modelica`` is made here (as ``make modelica-venv`` does), so that a
bare ``pytest`` runs these tests too. In a test module::

    from modelica_exporter_setup import exporter_venv, needs_exporter  # noqa: F401
    pytestmark = needs_exporter
"""

import os

import pytest

from fmu_switch.errors import ExporterUnavailableError
from fmu_switch.modelica.exporter import missing
from fmu_switch.modelica.exporter.frontend import base_interpreter, ensure_venv

_missing = missing()
if _missing is not None and base_interpreter() is not None and "FMU_SWITCH_MODELICA_PYTHON" not in os.environ:
    _missing = None
#: the modules' skip mark, naming what is missing
needs_exporter = pytest.mark.skipif(_missing is not None, reason=f"Modelica exporter: {_missing}")


@pytest.fixture(scope="module", autouse=True)
def exporter_venv():
    """The exporter's venv, made once per test module where it is missing."""
    if "FMU_SWITCH_MODELICA_PYTHON" not in os.environ:
        try:
            ensure_venv()
        except ExporterUnavailableError as exc:      # e.g. no registry to install from
            pytest.skip(f"Modelica exporter: {exc}")
