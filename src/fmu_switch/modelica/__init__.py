"""Modelica side of fmu_switch: the package in ``modelica/FmuSwitch`` and what
the Python package writes for it."""

from .tables import modelica_modifier, modelica_reference

__all__ = ["modelica_reference", "modelica_modifier"]
