"""Theorem 1 for any scenario by name: an arm is analysed at its 1-DOF model where it meets the wall.

:func:`fmu_switch.analyze`, :func:`fmu_switch.design` and
:func:`fmu_switch.stability_map` take the arms' scenarios (``planar-press``,
``panda-press``, a TOML file with an ``[arm]`` / ``[robot]`` table) beside the
paper's: the arm's design point is its 1-DOF model at the contact point of its
profile, ``M = Lambda_n`` (the scenario's ``one_dof()``), with the overrides
applied to the arm first (so ``b_f`` or ``mass_scale`` of the arm are what
change). The functions of :mod:`fmu_switch.stability` themselves read 1-DOF
scenarios only; this module sits above them and the arms, so neither imports
the other.
"""

from __future__ import annotations

from typing import Any, Mapping

__all__ = ["design_point", "analyze", "design", "stability_map"]


def design_point(scenario, overrides: Mapping[str, Any] | None = None):
    """``(scenario, overrides)`` for Theorem 1: a 1-DOF scenario as given, an arm's at its contact point.

    Parameters
    ----------
    scenario : str, Path or scenario object
    overrides : mapping, optional
        Flat overrides (an arm's own parameters for an arm).

    Returns
    -------
    (scenario, overrides)
        For an arm, its ``one_dof()`` Scenario and ``None`` (the overrides are in it).
    """
    from .arm.kinds import arm_kind
    kind = arm_kind(scenario)
    if kind is None:
        return scenario, overrides
    return kind.load(scenario, overrides=overrides).one_dof(), None


def analyze(scenario, *, overrides: Mapping[str, Any] | None = None, check: bool = True):
    """Certify a design with Theorem 1 (:func:`fmu_switch.stability.analyze`), an arm at its contact point.

    Parameters
    ----------
    scenario : str, Path or scenario object
    overrides : mapping, optional
    check : bool
        As :func:`fmu_switch.stability.analyze`.

    Returns
    -------
    StabilityResult
    """
    from .stability import analyze as analyze_one_dof
    sc, ov = design_point(scenario, overrides)
    return analyze_one_dof(sc, overrides=ov, check=check)


def design(scenario, vary: str, target: float = 1.0, *, overrides: Mapping[str, Any] | None = None, **options):
    """The range of one parameter that Theorem 1 certifies (:func:`fmu_switch.stability.design`).

    Parameters
    ----------
    scenario : str, Path or scenario object
        An arm at its contact point.
    vary : str
    target : float
    overrides : mapping, optional
    **options
        ``lo``, ``hi``, ``largest``, ``points_per_decade``, ``box``, ``max_boxes``.

    Returns
    -------
    DesignResult or BoxDesignResult
    """
    from .stability import design as design_one_dof
    sc, ov = design_point(scenario, overrides)
    return design_one_dof(sc, vary, target, overrides=ov, **options)


def stability_map(scenario, x, y, *, overrides: Mapping[str, Any] | None = None, **options):
    """``Λ`` over two parameters (:func:`fmu_switch.stability.stability_map`), an arm at its contact point.

    Parameters
    ----------
    scenario : str, Path or scenario object
    x, y : (name, lo, hi) or str
    overrides : mapping, optional
    **options
        ``n``, ``target``, ``out``, ``box``, ``max_boxes``.

    Returns
    -------
    StabilityMap
    """
    from .stability import stability_map as map_one_dof
    sc, ov = design_point(scenario, overrides)
    return map_one_dof(sc, x, y, overrides=ov, **options)
