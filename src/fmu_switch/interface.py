"""The plant contract: what a plant FMU exchanges with the controller.

One home for what several parts agree on (the master, the closed-loop
container, the sweep, the pytest plugin, the analysis tables):

* the signal names of the paper and their SI units: input ``F_c``; outputs
  ``x``, ``v``, ``F_e`` (1); for a compliant wrist (15) also ``x_t``, ``v_t``,
  ``F_t``; the references of (3)-(5) and the measured signals of a result;
* the units of every scenario parameter;
* the start values a scenario writes into a plant before initialisation;
* which shipped reference FMU plays the plant of a scenario;
* the ``ours=theirs`` name mapping for FMUs whose names differ from ours.

Nothing here imports fmpy: the contract is plain data and small functions.
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterable, Mapping

from .errors import FmuError, ParameterError
from .params import PARAMETER_NAMES, Scenario
from .resources import candidates, shipped

__all__ = [
    "INPUT", "REQUIRED_OUTPUTS", "WRIST_OUTPUTS", "REFERENCES", "MEASURED", "MODES",
    "SIGNAL_UNITS", "PARAMETER_UNITS", "UNITS", "BASE_UNITS", "REFERENCE_FMUS",
    "plant_start_values", "initial_outputs", "reference_fmu", "reference_fmu_name", "reference_fmu_for",
    "parse_mapping", "mappable_names",
]

#: the plant's input: control force of (1) / (15a) [N]
INPUT = "F_c"
#: outputs every plant provides: position, velocity (1), contact force (2)
REQUIRED_OUTPUTS = ("x", "v", "F_e")
#: outputs of a plant with a compliant wrist (15): tip position, velocity, wrist force
WRIST_OUTPUTS = ("x_t", "v_t", "F_t")
#: the desired trajectory of (3a)/(4) at each sample
REFERENCES = ("x_d", "dx_d", "ddx_d", "F_d")
#: values of the ``mode`` column: which branch of (3) a sample used, (3a) or (3b)
MODES = ("free", "contact")
#: what the controller saw when a measurement model is active
MEASURED = ("x_meas", "v_meas", "F_e_meas")

#: SI units of every signal a result may carry
SIGNAL_UNITS: dict[str, str] = {
    "time": "s", "x": "m", "v": "m/s", "F_e": "N", "F_c": "N",
    "x_d": "m", "dx_d": "m/s", "ddx_d": "m/s2", "F_d": "N", "mode": "",
    "x_t": "m", "v_t": "m/s", "F_t": "N",
    "x_meas": "m", "v_meas": "m/s", "F_e_meas": "N",
}

#: SI units of every scenario parameter and run setting
PARAMETER_UNITS: dict[str, str] = {
    "M": "kg", "b": "N s/m", "k_e": "N/m", "b_e": "N s/m",
    "M_t": "kg", "k_t": "N/m", "b_t": "N s/m",
    "M_a": "kg", "k_p": "N/m", "k_d": "N s/m", "k_f": "1", "b_f": "N s/m",
    "ke_hat": "N/m", "be_hat": "N s/m",
    "x0": "m", "v0": "m/s", "x_t0": "m", "v_t0": "m/s",
    "rate": "Hz", "t_end": "s", "t0": "s",
}
assert set(PARAMETER_NAMES) <= set(PARAMETER_UNITS), "a parameter without a unit"

#: SI base-unit exponents of each unit above, as FMI's ``<BaseUnit>`` writes them
BASE_UNITS: dict[str, dict[str, int]] = {
    "m": {"m": 1}, "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2},
    "N": {"kg": 1, "m": 1, "s": -2}, "N/m": {"kg": 1, "s": -2}, "N s/m": {"kg": 1, "s": -1},
    "kg": {"kg": 1}, "s": {"s": 1}, "Hz": {"s": -1}, "1": {},
}
assert set(SIGNAL_UNITS.values()) - {""} <= set(BASE_UNITS) and set(PARAMETER_UNITS.values()) <= set(BASE_UNITS)

#: every name of the contract with its unit
UNITS: dict[str, str] = {**PARAMETER_UNITS, **SIGNAL_UNITS}

#: reference FMU of a rigid and of a compliant-wrist scenario
REFERENCE_FMUS = {"rigid": "RigidContact", "compliant": "CompliantContact"}


def plant_start_values(scenario: Scenario) -> dict[str, float]:
    """Values a scenario writes into the plant before initialisation.

    The plant parameters of (1), (2) and (15) and the initial state; the tip
    starts where the arm does unless the scenario says otherwise.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    dict
        Our name -> value [SI].
    """
    m, e, i = scenario.manipulator, scenario.environment, scenario.initial
    p = {"M": m.M, "b": m.b, "k_e": e.k_e, "b_e": e.b_e, "x0": i.x0, "v0": i.v0}
    if scenario.wrist is not None:
        w = scenario.wrist
        p.update(M_t=w.M_t, k_t=w.k_t, b_t=w.b_t,
                 x_t0=i.x0 if i.x_t0 is None else i.x_t0, v_t0=i.v0 if i.v_t0 is None else i.v_t0)
    return p


def initial_outputs(scenario: Scenario) -> tuple[float, float, float]:
    """``(x, v, F_e)`` that a plant started from the scenario's initial state shows at t0.

    The arm at ``x0, v0``; the contact force of the wall (2) on the contact
    point (the arm, or the tip of a wrist (15) at ``x_t0, v_t0``).

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    (float, float, float)
        [m], [m/s], [N].
    """
    p = plant_start_values(scenario)
    xc, vc = (p["x_t0"], p["v_t0"]) if scenario.wrist is not None else (p["x0"], p["v0"])
    F_e = p["k_e"] * xc + p["b_e"] * vc if xc > 0.0 else 0.0          # (2)
    return p["x0"], p["v0"], F_e


def reference_fmu(name: str = "RigidContact", fmi_version: int = 2) -> Path:
    """Path of a reference FMU shipped with the project.

    Parameters
    ----------
    name : {"RigidContact", "CompliantContact"}
        The model.
    fmi_version : {2, 3}
        FMI version of the archive.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    FmuError
        For an unknown name or version, or when the file is not there (not
        built yet: ``make fmus``).
    """
    names = tuple(REFERENCE_FMUS.values())
    if name not in names:
        raise FmuError(f"unknown reference FMU {name!r}; expected one of {', '.join(names)}")
    if fmi_version not in (2, 3):
        raise FmuError(f"fmi_version = {fmi_version!r} is not allowed; expected 2 or 3")
    sub = Path(f"{name}.fmu") if fmi_version == 2 else Path("fmi3") / f"{name}.fmu"
    path = shipped(Path("fmus", sub))         # installed wheel, else the source checkout
    if path.is_file():
        return path
    raise FmuError(f"reference FMU {sub} not found (looked in {', '.join(map(str, candidates(Path('fmus', sub))))}); "
                   "build it with `make fmus`")


def reference_fmu_name(scenario: Scenario) -> str:
    """Name of the reference FMU that plays the plant of ``scenario``.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    str
        ``"CompliantContact"`` for a scenario with a wrist (15), else ``"RigidContact"``.
    """
    return REFERENCE_FMUS["compliant" if scenario.compliant else "rigid"]


def reference_fmu_for(scenario: Scenario, fmi_version: int = 2) -> Path:
    """Path of the reference FMU that plays the plant of ``scenario``.

    Parameters
    ----------
    scenario : Scenario
    fmi_version : {2, 3}

    Returns
    -------
    pathlib.Path
    """
    return reference_fmu(reference_fmu_name(scenario), fmi_version)


def mappable_names() -> frozenset[str]:
    """Our names that a mapping may redirect to an FMU's own variable.

    Returns
    -------
    frozenset of str
        The input, the outputs and every scenario parameter.
    """
    return frozenset({INPUT, *REQUIRED_OUTPUTS, *WRIST_OUTPUTS, *PARAMETER_NAMES})


def parse_mapping(items: Iterable[str] | Mapping[str, str] | None) -> dict[str, str]:
    """Parse ``ours=theirs`` items into a name mapping.

    Parameters
    ----------
    items : iterable of str, or mapping, or None
        ``["x=body.s", ...]``; a mapping is checked and returned as a dict.

    Returns
    -------
    dict
        Our name -> the FMU's name.

    Raises
    ------
    ParameterError
        For an item without ``=``, an empty side, or a name of ours that the
        contract does not have.
    """
    if items is None:
        return {}
    pairs = (items.items() if isinstance(items, Mapping)
             else (str(item).partition("=")[::2] if "=" in str(item) else (str(item), None) for item in items))
    known = mappable_names()
    out = {}
    for ours, theirs in pairs:
        item = f"{ours}={theirs}" if theirs is not None else ours
        if theirs is None or not str(ours).strip() or not str(theirs).strip():
            raise ParameterError("mapping", item, "the form ours=theirs, e.g. x=body.s")
        ours, theirs = str(ours).strip(), str(theirs).strip()
        if ours not in known:
            raise ParameterError("mapping", item, "a name of ours on the left, one of " + ", ".join(sorted(known)))
        out[ours] = theirs
    return out
