"""The closed loop as one FMU: plant FMU + controller FMU in fmpy's container.

:func:`build_loop` (``fmu-switch export-loop``) builds the controller FMU of
a scenario (:mod:`fmu_switch.controller_fmu`), takes the plant FMU (the
reference FMU, or a user's with a variable mapping), and joins them with
``fmpy.container_fmu`` (fmpy >= 0.3.26; older fmpy called it
``fmpy.fmucontainer``) into an FMI 2.0 Co-Simulation FMU that any FMI tool
runs; with the native controller FMU (the default,
:mod:`fmu_switch.native_controller`) no Python at all, with ``native=False``
the pythonfmu controller's own Python::

    fmpy simulate ClosedLoop.fmu --output-interval 1e-5

Sampling semantics of fmpy's container (read from its source,
``native/container-fmu/container-fmu/src/lib.rs``, and confirmed by
``tests/test_export_loop.py``):

* it advances in fixed internal steps ``fixedInternalStepSize`` (here the
  controller period h); a ``doStep(t, H)`` of the container makes
  ``H / h`` of them;
* in each internal step it calls ``doStep(t, h)`` on every component with
  the inputs set at t (Jacobi: no component sees another's new outputs
  during the step), then copies every connection, in the order listed,
  by ``get`` on the source and ``set`` on the destination; at
  ``exitInitializationMode`` it copies them once the same way;
* its time is accumulated (``time += h``), not counted; the controller
  rounds it to the nearest sample, so this costs nothing.

So a connection into a component without direct feedthrough acts with one
step of delay, and one into a feedthrough component acts at once when it is
copied before the feedthrough output is read. The loop lists plant ->
controller (x, v, F_e) first, then controller -> plant (F_c). With the
default controller (``feedthrough=True``) the plant steps over
``[t_k, t_k + h)`` with ``F_c = law(x(t_k), v(t_k), F_e(t_k), ref(t_k))``:
exactly :func:`fmu_switch.simulate`. With ``feedthrough=False`` it is
``MeasurementModel(delay=1)``.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path
from typing import Any, Mapping, NamedTuple

from .errors import FmuError
from .interface import (INPUT, REQUIRED_OUTPUTS, SIGNAL_UNITS, parse_mapping, plant_start_values,
                        reference_fmu_for)
from .params import Scenario, load_scenario
from .results import atomic_write

__all__ = ["build_loop", "LOOP_OUTPUTS"]

#: outputs of the controller shown by the container
LOOP_OUTPUTS = ("F_c", "x_d", "dx_d", "ddx_d", "F_d")


def _f64(var):
    """A copy of an FMI 2 ``Real`` variable typed ``Float64``.

    fmpy 0.3.32 writes a connection's type from the component's variable as
    it is (``Real`` for FMI 2), which its container binary rejects ("unknown
    variant `Real`"); the container maps ``Float64`` onto fmi2GetReal/SetReal.
    """
    import attrs
    return attrs.evolve(var, type="Float64") if var.type == "Real" else var


class LoopPlant(NamedTuple):
    """The plant of a loop to export, checked (:func:`loop_plant`).

    Attributes
    ----------
    scenario : Scenario
        The scenario, overrides applied.
    mapping : dict
        Our names -> the plant FMU's.
    path : Path
        The plant FMU.
    outputs : list of str
        The plant's outputs, by our names.
    has : dict
        Each scenario plant parameter -> whether the FMU has it.
    """

    scenario: Scenario
    mapping: dict
    path: Path
    outputs: list
    has: dict


def loop_plant(scenario, overrides, plant_fmu, mapping, refusal: str) -> LoopPlant:
    """The scenario and its plant FMU opened once and checked, for a loop written to a file.

    Shared by :func:`build_loop` and ``fmu_switch.ssp.export_ssp``.

    Parameters
    ----------
    scenario : str, Path or Scenario
        The scenario.
    overrides : mapping or None
        As ``--set``.
    plant_fmu : str, Path or None
        The plant FMU; default the scenario's reference FMU.
    mapping : mapping or None
        As ``--map``.
    refusal : str
        What the message of a plant that is not FMI 2.0 says first (the format joins FMI 2.0 plants).

    Returns
    -------
    LoopPlant

    Raises
    ------
    ScenarioError, ParameterError
        Bad scenario, override or mapping.
    FmuError
        The plant cannot be opened, lacks a variable, or is not FMI 2.0 Co-Simulation.
    """
    from .cosim import step_count
    from .plant import PlantFMU
    sc = load_scenario(scenario, overrides=overrides)
    step_count(sc.t0, sc.t_end, sc.rate)
    mapping = parse_mapping(mapping)
    plant_path = Path(plant_fmu) if plant_fmu is not None else reference_fmu_for(sc)
    with PlantFMU(plant_path, mapping) as plant:          # checks names, causalities, CS
        if plant.fmi_version != 2:
            raise FmuError(f"{plant_path}: {refusal}; this one is FMI {plant.fmi_version}")
        return LoopPlant(sc, mapping, plant_path, list(plant.output_names),
                         {n: plant.has(n) for n in plant_start_values(sc)})


def build_loop(scenario: str | Scenario = "paper-fig2", out="ClosedLoop.fmu", *, plant_fmu=None,
               mapping: Mapping[str, str] | None = None, overrides: Mapping[str, Any] | None = None,
               feedthrough: bool = True, switch_on: str = "x", native: bool = True, law=None) -> Path:
    """Build one container FMU of plant and controller for a scenario.

    Parameters
    ----------
    scenario : str or Scenario
        Scenario name, TOML path or Scenario.
    out : str or Path
        The container ``.fmu`` to write.
    plant_fmu : str or Path, optional
        An FMI 2.0 Co-Simulation plant FMU; default the reference FMU
        (compliant when the scenario has a wrist).
    mapping : mapping, optional
        Our variable names -> the plant FMU's, as ``--map``.
    overrides : mapping, optional
        Flat parameter overrides, as ``--set``.
    feedthrough : bool
        Controller variant, see :mod:`fmu_switch.controller_fmu`: ``True`` is
        the master loop of :func:`fmu_switch.simulate` exactly, ``False`` adds
        one sample of measurement delay.
    switch_on : {"x", "F_e"}
        Contact criterion of the controller.
    native : bool
        The native controller FMU (C, default; the container then runs
        without Python) or, ``False``, the pythonfmu one (same numbers).
    law : callable, optional
        A user's law with a C translation instead of (3a)/(3b) (native only).

    Returns
    -------
    Path
        The container FMU. Its default experiment is the scenario's run
        (start, stop, step h); its parameters are the scenario's plant and
        controller parameters, its outputs x, v, F_e (+ x_t, v_t, F_t), F_c
        and the reference.

    Raises
    ------
    ScenarioError, ParameterError
        Bad scenario, override or mapping.
    FmuError
        Plant FMU not usable (missing variable, no CS, not FMI 2.0), or the
        build fails.
    """
    from fmpy import read_model_description
    from .controller_fmu import CONTROLLER_PARAMETERS, build_controller_fmu
    try:
        from fmpy.container_fmu.cli import create_container_fmu
        from fmpy.container_fmu.config import Component, Configuration, Connection
    except ImportError:  # pragma: no cover - depends on the fmpy version
        raise FmuError("export-loop needs fmpy >= 0.3.26 (module fmpy.container_fmu)") from None
    from fmpy.model_description import CoSimulation, DefaultExperiment, ModelDescription, ModelVariable

    sc, mapping, plant_path, outputs, has = loop_plant(scenario, overrides, plant_fmu, mapping,
                                                       "export-loop joins FMI 2.0 plants")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="fmu_switch_loop_") as tmp:
        tmp = Path(tmp)
        ctrl_path = build_controller_fmu(sc, tmp / "controller.fmu", feedthrough=feedthrough,
                                         switch_on=switch_on, native=native, law=law)
        plant_copy = tmp / "plant.fmu"
        shutil.copyfile(plant_path, plant_copy)
        md_p = read_model_description(str(plant_copy))
        md_c = read_model_description(str(ctrl_path))
        pv = {v.name: v for v in md_p.modelVariables}
        cv = {v.name: v for v in md_c.modelVariables}
        plant_c = Component(name="plant", filename=plant_copy, modelDescription=md_p)
        ctrl_c = Component(name="controller", filename=ctrl_path, modelDescription=md_c)

        def theirs(name):
            return pv[mapping.get(name, name)]

        h = 1.0 / sc.rate
        variables = [ModelVariable(type="Real", variability="continuous", causality="independent",
                                   name="time", description="simulation time")]
        mappings: dict = {}

        def add(var, targets):
            variables.append(var)
            mappings[var] = targets

        for name in outputs:
            add(ModelVariable(type="Real", variability="continuous", causality="output",
                              initial="calculated", name=name, unit=None,
                              description=f"plant output {mapping.get(name, name)} [{SIGNAL_UNITS[name]}]"),
                [(plant_c, theirs(name))])
        for name in LOOP_OUTPUTS:
            add(ModelVariable(type="Real", variability="discrete", causality="output",
                              initial="calculated", name=name,
                              description=f"controller output [{SIGNAL_UNITS[name]}]"),
                [(ctrl_c, cv[name])])
        for name, value in plant_start_values(sc).items():
            if has[name]:
                add(ModelVariable(type="Real", variability="fixed", causality="parameter",
                                  initial="exact", name=name, start=repr(float(value)),
                                  description=f"plant parameter {mapping.get(name, name)}"),
                    [(plant_c, theirs(name))])
        for name in CONTROLLER_PARAMETERS:
            add(ModelVariable(type="Real", variability="fixed", causality="parameter",
                              initial="exact", name=name,
                              start=repr(float(getattr(sc.controller, name))),
                              description="controller gain, (3a)/(3b)"),
                [(ctrl_c, cv[name])])
        md = ModelDescription(
            fmiVersion="2.0", modelName="ClosedLoop", instantiationToken="",
            description=f"fmu_switch closed loop, scenario {sc.name}: plant {md_p.modelName} + "
                        f"SwitchedController at {sc.rate:g} Hz",
            generationTool="fmu_switch export-loop (fmpy container)",
            defaultExperiment=DefaultExperiment(startTime=repr(sc.t0), stopTime=repr(sc.t_end),
                                                stepSize=repr(h)),
            coSimulation=CoSimulation(modelIdentifier="container_fmu", fixedInternalStepSize=h),
            modelVariables=variables,
        )
        connections = [
            # measurements first: the feedthrough controller then reads them at once
            Connection(plant_c, [_f64(theirs(n)) for n in REQUIRED_OUTPUTS], ctrl_c,
                       [_f64(cv[n]) for n in REQUIRED_OUTPUTS]),
            Connection(ctrl_c, [_f64(cv["F_c"])], plant_c, [_f64(theirs(INPUT))]),
        ]
        config = Configuration(parallelDoStep=False, modelDescription=md,
                               components=[plant_c, ctrl_c], connections=connections,
                               variableMappings=mappings)
        unzip = tmp / "container"
        unzip.mkdir()
        try:
            create_container_fmu(config, unzip, tmp / "ClosedLoop.fmu")
        except Exception as exc:
            raise FmuError(f"fmpy could not build the container FMU: {exc}") from None
        with atomic_write(out) as part:          # never a half-copied FMU at `out`
            shutil.copyfile(tmp / "ClosedLoop.fmu", part)
    return out
