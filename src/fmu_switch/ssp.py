"""The closed loop as an SSP archive, and a plant taken from someone else's SSP.

SSP (System Structure and Parameterization 1.0, ssp-standard.org) is the FMI
world's file for a system of FMUs: a zip with ``SystemStructure.ssd`` (the
components, their connectors and the connections), the FMUs (here under
``resources/``) and parameter sets (``.ssv``) bound to the components.

:func:`export_ssp` (``fmu-switch export-ssp``) writes the loop of a scenario:

* component ``plant``: the scenario's reference FMU, or a user's with a
  variable mapping (connectors under the FMU's own names);
* component ``controller``: the scenario's controller FMU
  (:func:`controller_fmu`: the native one of :mod:`fmu_switch.native_controller`,
  or with ``native=False`` the pythonfmu one of
  :mod:`fmu_switch.controller_fmu`), inputs ``x, v, F_e``, output ``F_c`` and
  the reference ``x_d, dx_d, ddx_d, F_d``;
* connections plant -> controller (``x, v, F_e``) and controller -> plant
  (``F_c``);
* ``resources/plant.ssv`` (the scenario's plant parameters the FMU has) and
  ``resources/controller.ssv`` (gains, wall estimates, ``h``, ``t0``), each
  bound to its component;
* the default experiment (start ``t0``, stop ``t_end``), with the Open
  Simulation Platform's annotation of a fixed step ``h``, so that libcosim's
  ``CosimExecution.from_ssp_file("Loop.ssp")`` needs no step size.

Which delay. Both masters that read it here (libcosim's fixed-step
algorithm, ``fmpy.ssp.simulate_ssp``) are Jacobi masters: every component
steps from the inputs it had, then the outputs are read and copied to the
inputs. So ``F_c`` is read after the controller's step and before the master
has set the inputs of the new sample, whatever the variant: the feedthrough
controller (``delay=0``) then evaluates the law at the previous sample's
inputs too, and neither variant gives the run without delay. The controller
built with one sample of delay (``delay=1``) says so: it computes ``F_c``
inside its step from the inputs present then, and a Jacobi master turns it
into exactly ``fmu_switch.simulate(..., measurement=MeasurementModel(delay=1))``
(libcosim: to about 5e-11 of the peak, tests/test_ssp.py). Hence ``delay=1``
is the default here. A Gauss-Seidel master that sets the controller's inputs
before it reads ``F_c`` at each communication point (fmpy's container, see
:mod:`fmu_switch.container`) takes the feedthrough variant for the run
without delay.

:func:`plant_from_ssp` (``fmu-switch simulate --ssp Their.ssp --component
NAME``) reads the other way: the FMU of one component, the name mapping from
its connections to a controller component whose connectors carry our names
(``F_c``, ``x``, ``v``, ``F_e``, ...), and the parameter values bound to it.
Everything is checked before anything runs: the schema, every connection's
ends, the FMU in the archive, the component's connectors in the FMU.
"""

from __future__ import annotations

import posixpath
import shutil
import tempfile
import warnings
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from typing import Any, Mapping, NamedTuple

from .container import loop_plant
from .errors import FmuError, FmuSwitchWarning, ParameterError, SspError
from .interface import (BASE_UNITS, INPUT, PARAMETER_UNITS, REFERENCES, REQUIRED_OUTPUTS, SIGNAL_UNITS,
                        WRIST_OUTPUTS, parse_mapping, plant_start_values)
from .params import Scenario, wall_estimates
from .results import atomic_write

__all__ = ["export_ssp", "plant_from_ssp", "controller_fmu", "validate_ssp", "ssp_parameter_set",
           "SspPlant", "SSD_NAME", "SSD_NS", "SSC_NS", "SSV_NS", "OSP_NS", "PLANT", "CONTROLLER"]

#: the system structure file of an SSP archive
SSD_NAME = "SystemStructure.ssd"
#: namespaces of SSP 1.0: system structure, common, parameter values
SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
#: the Open Simulation Platform's annotations (libcosim's fixed-step algorithm)
OSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"
#: component names of the exported loop
PLANT, CONTROLLER = "plant", "controller"
#: the controller's own parameters besides the gains, in its FMU (see fmu_switch.controller_fmu)
_CONTROLLER_EXTRA = ("ke_hat", "be_hat", "h", "t0")
#: our signal names that a connection to a controller component can carry
_SIGNALS = (INPUT, *REQUIRED_OUTPUTS, *WRIST_OUTPUTS)

_NS = {"ssd": SSD_NS, "ssc": SSC_NS, "ssv": SSV_NS}
for _prefix, _uri in (("ssd", SSD_NS), ("ssc", SSC_NS), ("ssv", SSV_NS), ("osp", OSP_NS)):
    ET.register_namespace(_prefix, _uri)


def _q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


# --------------------------------------------------------------------------- the controller FMU

def controller_fmu(scenario: Scenario, out, *, delay: int = 1, switch_on: str = "x", native: bool = True,
                   law=None) -> Path:
    """The controller FMU of a scenario: the one place the SSP export takes it from.

    The native FMU in C (:mod:`fmu_switch.native_controller`, FMI 2.0) by
    default, the pythonfmu one with ``native=False``; both are built by
    :func:`fmu_switch.controller_fmu.build_controller_fmu` and give the same
    outputs bit for bit.

    Parameters
    ----------
    scenario : Scenario
        The scenario, overrides applied.
    out : str or Path
        The ``.fmu`` to write.
    delay : {0, 1}
        Measurement delay [samples]: 0 the feedthrough variant, 1 ``F_c``
        from the previous sample's inputs.
    switch_on : {"x", "F_e"}
        Contact criterion.
    native : bool
        C (default) or pythonfmu.
    law : callable, optional
        A user's law with a C translation instead of (3a)/(3b) (native only).

    Returns
    -------
    Path
        The FMU written.
    """
    from .controller_fmu import build_controller_fmu
    return build_controller_fmu(scenario, out, feedthrough=(delay == 0), switch_on=switch_on, native=native,
                                law=law)


# --------------------------------------------------------------------------- schema

def _schema(name: str):
    """The SSP 1.0 XSD ``name`` that fmpy's wheel ships, loaded with lxml."""
    try:
        import fmpy.ssp
        from lxml import etree
    except ImportError:  # pragma: no cover - fmpy (and its lxml) are dependencies
        raise FmuError("checking an SSP against its schema needs fmpy and lxml") from None
    path = Path(fmpy.ssp.__file__).parent / "schema" / name
    if not path.is_file():  # pragma: no cover - depends on the fmpy wheel
        raise FmuError(f"the SSP 1.0 schema {name} is not in fmpy's wheel ({path.parent})")
    return etree.XMLSchema(etree.parse(str(path)))


def _schema_errors(data: bytes, schema: str) -> list[str]:
    """Violations of ``schema`` in the XML ``data``, as ``line N: message`` (empty when valid)."""
    from lxml import etree
    try:
        root = etree.fromstring(data)
    except etree.XMLSyntaxError as exc:
        return [f"not well-formed XML: {exc}"]
    xsd = _schema(schema)
    if xsd.validate(root):
        return []
    return [f"line {e.line}: {e.message}" for e in xsd.error_log]


def validate_ssp(path) -> list[str]:
    """Check an SSP archive's ``SystemStructure.ssd`` and every ``.ssv`` in it against SSP 1.0.

    Parameters
    ----------
    path : str or Path
        The ``.ssp`` file.

    Returns
    -------
    list of str
        The files checked, ``SystemStructure.ssd`` first.

    Raises
    ------
    SspError
        Not a zip, no ``SystemStructure.ssd``, or a file that violates the
        schema (its name, line and the schema's message).
    """
    path = Path(path)
    with _open_zip(path) as z:
        names = z.namelist()
        if SSD_NAME not in names:
            raise SspError(f"{path}: no {SSD_NAME} at the top of the archive (it has: "
                           f"{', '.join(names[:8]) or 'nothing'})")
        checked = []
        for name in [SSD_NAME] + sorted(n for n in names if n.endswith(".ssv")):
            schema = "SystemStructureDescription.xsd" if name == SSD_NAME else "SystemStructureParameterValues.xsd"
            errors = _schema_errors(z.read(name), schema)
            if errors:
                raise SspError(f"{path}: {name} violates the SSP 1.0 schema ({schema}): {errors[0]}"
                               + (f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""))
            checked.append(name)
    return checked


def _open_zip(path: Path) -> zipfile.ZipFile:
    if not path.is_file():
        raise SspError(f"SSP file {path} not found")
    try:
        return zipfile.ZipFile(path)
    except zipfile.BadZipFile:
        raise SspError(f"{path} is not an SSP archive (not a zip file)") from None


# --------------------------------------------------------------------------- writing

def _real(parent, ns: str, unit: str | None, **attrs) -> ET.Element:
    el = ET.SubElement(parent, _q(ns, "Real"), {k: v for k, v in attrs.items()})
    if unit and unit != "1":
        el.set("unit", unit)
    return el


def _connector(parent, name: str, kind: str, unit: str | None) -> None:
    c = ET.SubElement(parent, _q(SSD_NS, "Connector"), name=name, kind=kind)
    _real(c, SSC_NS, unit)


def _units(parent, ns: str, used: set[str]) -> None:
    used = sorted(u for u in used if u and u != "1")
    if not used:
        return
    units = ET.SubElement(parent, _q(ns, "Units"))
    for unit in used:
        el = ET.SubElement(units, _q(SSC_NS, "Unit"), name=unit)
        ET.SubElement(el, _q(SSC_NS, "BaseUnit"), {k: str(v) for k, v in BASE_UNITS[unit].items()})


def _ssv(name: str, values: list[tuple[str, float, str | None]]) -> bytes:
    """A parameter set (SSP 1.0 ParameterValues) of ``(name, value, unit)``."""
    root = ET.Element(_q(SSV_NS, "ParameterSet"), version="1.0", name=name)
    params = ET.SubElement(root, _q(SSV_NS, "Parameters"))
    for pname, value, unit in values:
        p = ET.SubElement(params, _q(SSV_NS, "Parameter"), name=pname)
        _real(p, SSV_NS, unit, value=repr(float(value)))
    _units(root, SSV_NS, {u for _, _, u in values if u})
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True)


def export_ssp(scenario: str | Scenario = "paper-fig2", out="Loop.ssp", *, plant_fmu=None,
               mapping: Mapping[str, str] | None = None, overrides: Mapping[str, Any] | None = None,
               delay: int = 1, switch_on: str = "x", native: bool = True, law=None) -> Path:
    """Write the closed loop of a scenario as an SSP 1.0 archive.

    Parameters
    ----------
    scenario : str or Scenario
        Scenario name, TOML path or Scenario.
    out : str or Path
        The ``.ssp`` file to write (replaced only when complete).
    plant_fmu : str or Path, optional
        An FMI 2.0 Co-Simulation plant FMU; default the scenario's reference FMU.
    mapping : mapping, optional
        Our variable names -> the plant FMU's, as ``--map``.
    overrides : mapping, optional
        Flat parameter overrides, as ``--set``.
    delay : {0, 1}
        Measurement delay of the controller FMU [samples]. 1 (default): a
        Jacobi master (libcosim, ``fmpy.ssp``) then gives
        ``fmu_switch.simulate(..., measurement=MeasurementModel(delay=1))``;
        0: the feedthrough variant, for a Gauss-Seidel master that sets the
        controller's inputs before it reads ``F_c`` (in a Jacobi master it
        is one sample late all the same). See the module docstring.
    switch_on : {"x", "F_e"}
        Contact criterion of the controller.
    native : bool
        The native controller FMU (C, default: the archive needs no Python
        where it runs) or, ``False``, the pythonfmu one.
    law : callable, optional
        A user's law with a C translation instead of (3a)/(3b) (native only).

    Returns
    -------
    Path
        The archive: ``SystemStructure.ssd``, ``resources/plant.fmu``,
        ``resources/controller.fmu``, ``resources/plant.ssv``,
        ``resources/controller.ssv``.

    Raises
    ------
    ScenarioError, ParameterError
        Bad scenario, override, mapping or delay.
    FmuError
        A plant FMU that is not usable (missing variable, no Co-Simulation,
        not FMI 2.0), or the controller FMU's build failed.
    """
    from fmpy import read_model_description

    from .controller_fmu import CONTROLLER_PARAMETERS

    if delay not in (0, 1):
        raise ParameterError("delay", delay, "0 or 1 [samples]")
    sc, mapping, plant_path, outputs, has = loop_plant(
        scenario, overrides, plant_fmu, mapping, "export-ssp joins FMI 2.0 plants (libcosim and fmpy.ssp run "
        "FMI 1.0/2.0)")

    def theirs(name: str) -> str:
        return mapping.get(name, name)

    h = 1.0 / sc.rate
    plant_values = [(theirs(n), v, PARAMETER_UNITS.get(n)) for n, v in plant_start_values(sc).items() if has[n]]
    ke_hat, be_hat = wall_estimates(sc)
    ctrl_numbers = {**{n: getattr(sc.controller, n) for n in CONTROLLER_PARAMETERS},
                    "ke_hat": ke_hat, "be_hat": be_hat, "h": h, "t0": sc.t0}
    ctrl_values = [(n, v, {**PARAMETER_UNITS, "h": "s"}.get(n)) for n, v in ctrl_numbers.items()]

    with tempfile.TemporaryDirectory(prefix="fmu_switch_ssp_") as tmp:
        tmp = Path(tmp)
        ctrl_path = controller_fmu(sc, tmp / "controller.fmu", delay=delay, switch_on=switch_on, native=native,
                                   law=law)
        ctrl_vars = {v.name for v in read_model_description(str(ctrl_path)).modelVariables}
        missing = [n for n, _, _ in ctrl_values if n not in ctrl_vars]
        if missing:  # pragma: no cover - a controller FMU that lost its parameters
            raise FmuError(f"the controller FMU has no parameter {', '.join(missing)}")

        root = ET.Element(_q(SSD_NS, "SystemStructureDescription"), version="1.0", name=f"{sc.name}-loop")
        system = ET.SubElement(root, _q(SSD_NS, "System"), name="ClosedLoop",
                               description=f"fmu_switch closed loop of scenario {sc.name}: plant "
                                           f"{plant_path.name} + switched controller at {sc.rate:g} Hz, "
                                           f"measurement delay {delay}")
        elements = ET.SubElement(system, _q(SSD_NS, "Elements"))
        used_units: set[str] = set()

        comp = ET.SubElement(elements, _q(SSD_NS, "Component"), name=PLANT,
                             type="application/x-fmu-sharedlibrary", source="resources/plant.fmu")
        conns = ET.SubElement(comp, _q(SSD_NS, "Connectors"))
        _connector(conns, theirs(INPUT), "input", SIGNAL_UNITS[INPUT])
        for name in outputs:
            _connector(conns, theirs(name), "output", SIGNAL_UNITS[name])
        for pname, _, unit in plant_values:
            _connector(conns, pname, "parameter", unit)
        used_units |= {SIGNAL_UNITS[n] for n in (INPUT, *outputs)} | {u for _, _, u in plant_values if u}
        binds = ET.SubElement(comp, _q(SSD_NS, "ParameterBindings"))
        ET.SubElement(binds, _q(SSD_NS, "ParameterBinding"), type="application/x-ssp-parameter-set",
                      source="resources/plant.ssv")

        comp = ET.SubElement(elements, _q(SSD_NS, "Component"), name=CONTROLLER,
                             type="application/x-fmu-sharedlibrary", source="resources/controller.fmu")
        conns = ET.SubElement(comp, _q(SSD_NS, "Connectors"))
        for name in REQUIRED_OUTPUTS:
            _connector(conns, name, "input", SIGNAL_UNITS[name])
        for name in (INPUT, *REFERENCES):
            _connector(conns, name, "output", SIGNAL_UNITS[name])
        for pname, _, unit in ctrl_values:
            _connector(conns, pname, "parameter", unit)
        used_units |= {SIGNAL_UNITS[n] for n in (*REQUIRED_OUTPUTS, INPUT, *REFERENCES)}
        used_units |= {u for _, _, u in ctrl_values if u}
        binds = ET.SubElement(comp, _q(SSD_NS, "ParameterBindings"))
        ET.SubElement(binds, _q(SSD_NS, "ParameterBinding"), type="application/x-ssp-parameter-set",
                      source="resources/controller.ssv")

        connections = ET.SubElement(system, _q(SSD_NS, "Connections"))
        for name in REQUIRED_OUTPUTS:
            ET.SubElement(connections, _q(SSD_NS, "Connection"), startElement=PLANT,
                          startConnector=theirs(name), endElement=CONTROLLER, endConnector=name)
        ET.SubElement(connections, _q(SSD_NS, "Connection"), startElement=CONTROLLER,
                      startConnector=INPUT, endElement=PLANT, endConnector=theirs(INPUT))

        _units(root, SSD_NS, used_units)
        experiment = ET.SubElement(root, _q(SSD_NS, "DefaultExperiment"), startTime=repr(float(sc.t0)),
                                   stopTime=repr(float(sc.t_end)))
        annotations = ET.SubElement(experiment, _q(SSD_NS, "Annotations"))
        osp = ET.SubElement(annotations, _q(SSC_NS, "Annotation"), type="com.opensimulationplatform")
        ET.SubElement(ET.SubElement(osp, _q(OSP_NS, "Algorithm")), _q(OSP_NS, "FixedStepAlgorithm"),
                      baseStepSize=repr(h))
        ET.indent(root)
        files = {
            SSD_NAME: ET.tostring(root, encoding="utf-8", xml_declaration=True),
            "resources/plant.ssv": _ssv(f"{sc.name}-plant", plant_values),
            "resources/controller.ssv": _ssv(f"{sc.name}-controller", ctrl_values),
        }
        for name, data in files.items():
            schema = "SystemStructureDescription.xsd" if name == SSD_NAME else "SystemStructureParameterValues.xsd"
            errors = _schema_errors(data, schema)
            if errors:  # pragma: no cover - a bug of this writer, said as such
                raise FmuError(f"export-ssp wrote a {name} that violates the SSP 1.0 schema: {errors[0]}")
        out = Path(out)
        with atomic_write(out) as part:          # never a half-written archive at `out`
            with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
                z.writestr(SSD_NAME, files[SSD_NAME])
                z.write(plant_path, "resources/plant.fmu")
                z.write(ctrl_path, "resources/controller.fmu")
                z.writestr("resources/plant.ssv", files["resources/plant.ssv"])
                z.writestr("resources/controller.ssv", files["resources/controller.ssv"])
    return out


# --------------------------------------------------------------------------- reading

class SspPlant(NamedTuple):
    """A plant taken from an SSP archive by :func:`plant_from_ssp`.

    Attributes
    ----------
    fmu : Path
        The component's FMU, extracted from the archive.
    mapping : dict
        Our names -> the FMU's (``{"x": "body.s", ...}``), from the
        connections to the controller component and the explicit mapping.
    parameter_values : dict
        The FMU's variable name -> value [its unit], from the parameter
        sets bound to the component (and to the system, for names that
        start with the component's name and a dot).
    """

    fmu: Path
    mapping: dict
    parameter_values: dict


def _local(tag: str) -> str:
    return tag.rpartition("}")[2]


def _member(path: Path, z: zipfile.ZipFile, source: str | None, what: str) -> str:
    """The zip member a ``source`` URI of the SSD names (relative to the SSD, at the top)."""
    if not source:
        raise SspError(f"{path}: {what} has no source attribute")
    if ":" in source.split("/", 1)[0] or source.startswith("/"):
        raise SspError(f"{path}: {what} has source {source!r}; only files inside the archive "
                       "(a relative path such as resources/plant.fmu) can be read")
    member = posixpath.normpath(source)
    if member not in z.namelist():
        inside = [n for n in z.namelist() if n.startswith("resources/")]
        raise SspError(f"{path}: {what} names {source!r}, which is not in the archive (resources/ holds: "
                       f"{', '.join(inside) or 'nothing'})")
    return member


def _parameter_sets(path: Path, z: zipfile.ZipFile, element, what: str) -> list[tuple[str, dict]]:
    """``(prefix, {name: value})`` of each ParameterBinding of ``element``, in order."""
    from lxml import etree
    out = []
    for b in element.findall("ssd:ParameterBindings/ssd:ParameterBinding", _NS):
        prefix = b.get("prefix", "")
        if b.get("source"):
            member = _member(path, z, b.get("source"), f"the parameter binding of {what}")
            pset = etree.fromstring(z.read(member))
            where = member
        else:
            pset = b.find("ssd:ParameterValues/ssv:ParameterSet", _NS)
            where = f"the inline parameter set of {what}"
            if pset is None:
                continue
        values = {}
        for p in pset.findall("ssv:Parameters/ssv:Parameter", _NS):
            name = p.get("name")
            real = p.find("ssv:Real", _NS)
            if real is None:
                kind = next((_local(c.tag) for c in p if isinstance(c.tag, str)), "?")
                raise SspError(f"{path}: {where}: parameter `{name}` is {kind}; fmu_switch sets Real values "
                               "only (remove it or make it Real)")
            values[prefix + name] = float(real.get("value"))
        out.append((prefix, values))
    return out


def plant_from_ssp(path, component: str | None = None, *, mapping: Mapping[str, str] | None = None,
                   folder=None) -> SspPlant:
    """Take the plant FMU, our name mapping and its parameter values from an SSP archive.

    Parameters
    ----------
    path : str or Path
        The ``.ssp`` file.
    component : str, optional
        The component of the top-level system that is the plant; default
        ``plant`` when there is one.
    mapping : mapping, optional
        Our names -> the FMU's, as ``--map``: over the names the connections give.
    folder : str or Path, optional
        Where the FMU is extracted (default: a new temporary folder, in
        :func:`fmu_switch.scratch.scratch_folder` when one is active).

    Returns
    -------
    SspPlant
        ``(fmu, mapping, parameter_values)``.

    Raises
    ------
    SspError
        Not a zip; a schema violation; no such component; its FMU or a
        parameter file missing from the archive; a connection to an unknown
        element or connector; a connector the FMU does not have; a signal of
        ours that neither a connection nor ``mapping`` gives and that the
        FMU lacks under our name.
    ParameterError
        A bad ``mapping`` item.

    Notes
    -----
    The mapping: a connection between the component and another one whose
    connector is named as one of our signals (``F_c``, ``x``, ``v``, ``F_e``,
    ``x_t``, ``v_t``, ``F_t``) maps that name onto the component's connector
    (``plant.body.s -> controller.x`` gives ``x=body.s``). A parameter the FMU
    does not have is ignored, as SSP 1.0 allows, with a warning naming it.
    """
    from lxml import etree
    path = Path(path)
    mapping = parse_mapping(mapping)
    validate_ssp(path)
    with _open_zip(path) as z:
        root = etree.fromstring(z.read(SSD_NAME))
        system = root.find("ssd:System", _NS)
        elements = {}
        for el in system.findall("ssd:Elements/*", _NS):
            elements[el.get("name")] = el
        components = [n for n, el in elements.items() if _local(el.tag) == "Component"]
        if component is None:
            if PLANT not in components:
                raise SspError(f"{path}: no component named {PLANT!r}; say which one is the plant with "
                               f"--component, one of {', '.join(components) or '(none)'}")
            component = PLANT
        if component not in components:
            raise SspError(f"{path}: no component {component!r} in system {system.get('name')!r}; expected one "
                           f"of {', '.join(components) or '(none)'}")
        connectors = {name: {c.get("name"): c.get("kind") for c in el.findall("ssd:Connectors/ssd:Connector", _NS)}
                      for name, el in elements.items()}
        connectors[""] = {c.get("name"): c.get("kind") for c in system.findall("ssd:Connectors/ssd:Connector", _NS)}
        links = []
        for c in system.findall("ssd:Connections/ssd:Connection", _NS):
            ends = []
            for side in ("start", "end"):
                el, conn = c.get(f"{side}Element", ""), c.get(f"{side}Connector")
                label = f"{el}.{conn}" if el else conn
                if el not in connectors:
                    raise SspError(f"{path}: a connection from {c.get('startElement', '')}.{c.get('startConnector')} "
                                   f"to {c.get('endElement', '')}.{c.get('endConnector')} names the unknown element "
                                   f"{el!r}; expected one of {', '.join(sorted(elements))}")
                if conn not in connectors[el]:
                    raise SspError(f"{path}: a connection names the unknown connector {label!r}; "
                                   f"{el or 'the system'} declares {', '.join(sorted(connectors[el])) or 'none'}")
                ends.append((el, conn))
            links.append(tuple(ends))
        element = elements[component]
        member = _member(path, z, element.get("source"), f"component {component!r}")
        if not member.endswith(".fmu"):
            raise SspError(f"{path}: component {component!r} is {member!r}, not an FMU (.fmu)")
        folder = Path(folder) if folder is not None else Path(tempfile.mkdtemp(prefix="fmu_switch_ssp_"))
        folder.mkdir(parents=True, exist_ok=True)
        fmu = folder / posixpath.basename(member)
        with z.open(member) as src, open(fmu, "wb") as dst:
            shutil.copyfileobj(src, dst)
        sets = _parameter_sets(path, z, element, f"component {component!r}")
        system_sets = _parameter_sets(path, z, system, "the system")

    variables = _fmu_variables(fmu, path, component)
    unknown = [n for n in connectors[component] if n not in variables]
    if unknown:
        raise SspError(f"{path}: component {component!r} declares connector(s) {', '.join(unknown)} that its FMU "
                       f"{member} does not have")
    derived = {}
    for (a, ca), (b, cb) in links:
        for (el, conn), (other, oconn) in (((a, ca), (b, cb)), ((b, cb), (a, ca))):
            if el == component and other != component and other and oconn in _SIGNALS:
                derived[oconn] = conn
    full = {**derived, **mapping}
    for name in (INPUT, *REQUIRED_OUTPUTS):
        if full.get(name, name) not in variables:
            how = (f"a connection maps it to {full[name]!r}, which" if name in derived and name not in mapping
                   else f"{full.get(name, name)!r}")
            raise SspError(f"{path}: our `{name}` has no variable in {member}: {how} is not a variable of it; "
                           f"connect it to a controller connector named {name} or give --map {name}=THEIRS")
    values: dict[str, float] = {}
    for _, pset in sets:
        values.update(pset)
    for _, pset in system_sets:                    # system-level bindings take precedence (SSP 1.0)
        values.update({n[len(component) + 1:]: v for n, v in pset.items() if n.startswith(component + ".")})
    ignored = [n for n in values if n not in variables]
    if ignored:
        warnings.warn(f"{path}: parameter(s) {', '.join(ignored)} bound to {component!r} are not variables of "
                      f"{member}: ignored, as SSP 1.0 allows", FmuSwitchWarning, stacklevel=2)
    values = {n: v for n, v in values.items() if n in variables}
    return SspPlant(fmu, full, values)


def _fmu_variables(fmu: Path, path: Path, component: str) -> set[str]:
    from fmpy import read_model_description
    try:
        md = read_model_description(str(fmu), validate=False)
    except Exception as exc:
        raise SspError(f"{path}: the FMU of component {component!r} cannot be read: {exc}") from None
    return {v.name for v in md.modelVariables}


def ssp_parameter_set(path):
    """The parameter sets bound to the components of an SSP, as one fmpy ``ParameterSet``.

    fmpy 0.3's ``fmpy.ssp.simulate_ssp`` reads an SSD's parameter bindings but
    applies only the ``parameter_set`` it is given, whose names must carry the
    component's name (``plant.M``). This gives that set::

        simulate_ssp("Loop.ssp", stop_time=0.4, step_size=1e-5, parameter_set=ssp_parameter_set("Loop.ssp"))

    Parameters
    ----------
    path : str or Path
        The ``.ssp`` file.

    Returns
    -------
    fmpy.ssp.ssd.ParameterSet
        Every Real parameter bound to a top-level component, named
        ``component.parameter``.
    """
    from fmpy.ssp.ssd import Parameter, ParameterSet
    from lxml import etree
    path = Path(path)
    validate_ssp(path)
    out = ParameterSet(name=path.stem)
    with _open_zip(path) as z:
        system = etree.fromstring(z.read(SSD_NAME)).find("ssd:System", _NS)
        for el in system.findall("ssd:Elements/ssd:Component", _NS):
            for _, pset in _parameter_sets(path, z, el, f"component {el.get('name')!r}"):
                for name, value in pset.items():
                    out.parameters.append(Parameter(name=f"{el.get('name')}.{name}", type="Real", value=repr(value)))
    return out
