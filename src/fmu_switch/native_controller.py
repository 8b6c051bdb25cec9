"""The switched controller (3a)/(3b) as a native FMI 2.0 / 3.0 Co-Simulation FMU: C, no Python at run time.

:func:`build_native_controller_fmu` (the default of
:func:`fmu_switch.controller_fmu.build_controller_fmu`, ``fmu-switch
export-controller``, ``export-loop`` and ``export-ssp``) compiles
``_native/controller/controller_fmu.c`` with the system's C compiler into an
FMU that any FMI importer loads without Python: Simulink, Dymola,
OMSimulator, libcosim, the Reference-FMUs' ``fmusim``, a real-time target.
Nothing of the law is written by hand twice:

* the law is the C that :mod:`fmu_switch.fastpath` generates from the Python
  of :func:`fmu_switch.controller.motion_control` (3a) and
  :func:`~fmu_switch.controller.force_control` (3b)
  (:func:`~fmu_switch.fastpath.law_c_source`), or a user's law through
  :func:`~fmu_switch.fastpath.user_law_c` (its constants compiled in);
* the reference (4) is ``resources/reference.bin``: ``x_d, dx_d, ddx_d, F_d``
  at every sample ``t_k = t0 + k h`` from k = 0 to the first sample at or
  after the trajectory's last knot (after which it holds its end values), as
  :func:`fmu_switch.trajectory.build_trajectory` gives them, in the same
  blocks of samples as the pythonfmu controller evaluates them, so exact at
  the samples;
* one variable list (:data:`VARIABLES`) gives both ``modelDescription.xml``
  files and the value references of the C.

The FMU's variables, their causalities, value references and the two
variants (feedthrough, one-sample delay) are those of the pythonfmu
controller (:mod:`fmu_switch.controller_fmu`), so either is a drop-in for
the other; the FMI 3.0 FMU adds the independent variable ``time``. Compiled
without FMA contraction (``-ffp-contract=off``), the C rounds each operation
of the law as Python does, so both FMUs give the same outputs bit for bit
(``tests/test_native_controller.py``).

The reference was sampled for the build's ``ke_hat, be_hat, h, t0``: those
four remain parameters (SSP parameter sets and containers set them), but
another value is refused at ``exitInitializationMode`` with a logged message
naming it and the value allowed. The gains ``M_a, k_p, k_d, k_f, b_f`` are
free parameters, as in the pythonfmu FMU (a user's law ignores them: its
constants are compiled in). The instantiation token (FMI 2.0 ``guid``) is a
hash of the C sources, the compiler flags, the reference table and the
model description.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from importlib import resources
from pathlib import Path
from typing import Callable, NamedTuple

import numpy as np

from .errors import FmuError, ParameterError
from .params import Scenario, wall_estimates
from .toolchain import c_compiler, fmu_binary_folder

__all__ = ["build_native_controller_fmu", "reference_table", "model_description", "VARIABLES",
           "MODEL_IDENTIFIER", "CFLAGS", "MAX_REFERENCE_ROWS", "law_source"]

#: the FMU's model identifier (as the pythonfmu controller's slave class)
MODEL_IDENTIFIER = "SwitchedController"
#: no fused multiply-add: every operation of the law rounds as in Python and numpy
CFLAGS = ("-O2", "-ffp-contract=off", "-shared", "-fPIC", "-fvisibility=hidden")
#: the largest reference table embedded (32 bytes a row: 128 MiB)
MAX_REFERENCE_ROWS = 1 << 22
#: samples of the reference evaluated at once: the pythonfmu controller's blocks
_BLOCK = 4096
_TABLE_MAGIC = b"FMUSWREF"


class Variable(NamedTuple):
    """One variable of the controller FMU, in value-reference order.

    Attributes
    ----------
    name : str
        As in the pythonfmu controller FMU.
    causality : str
        ``input``, ``output`` or ``parameter``.
    variability : str
        ``continuous``, ``discrete`` or ``fixed``.
    description : str
        The description in both model descriptions.
    """

    name: str
    causality: str            # input, output, parameter
    variability: str          # continuous, discrete, fixed
    description: str


#: the controller FMU's variables; the value reference is the position (as the pythonfmu FMU's)
VARIABLES = (
    Variable("x", "input", "continuous", "measured position [m]"),
    Variable("v", "input", "continuous", "measured velocity [m/s]"),
    Variable("F_e", "input", "continuous", "measured contact force [N]"),
    Variable("F_c", "output", "discrete", "control force (3a)/(3b) [N]"),
    Variable("x_d", "output", "discrete", "reference at the current sample, (4)"),
    Variable("dx_d", "output", "discrete", "reference at the current sample, (4)"),
    Variable("ddx_d", "output", "discrete", "reference at the current sample, (4)"),
    Variable("F_d", "output", "discrete", "reference at the current sample, (4)"),
    Variable("M_a", "parameter", "fixed", "estimated mass [kg]"),
    Variable("k_p", "parameter", "fixed", "motion gain [N/m]"),
    Variable("k_d", "parameter", "fixed", "motion damping gain [N.s/m]"),
    Variable("k_f", "parameter", "fixed", "force gain [-]"),
    Variable("b_f", "parameter", "fixed", "damping in contact [N.s/m]"),
    Variable("ke_hat", "parameter", "fixed", "wall stiffness estimate of (4) [N/m]; fixed by the embedded reference"),
    Variable("be_hat", "parameter", "fixed", "wall damping estimate of (4) [N.s/m]; fixed by the embedded reference"),
    Variable("h", "parameter", "fixed", "sample period [s]; fixed by the embedded reference"),
    Variable("t0", "parameter", "fixed", "time of sample 0 [s]; fixed by the embedded reference"),
)
#: value reference of the FMI 3.0 independent variable ``time``
TIME_VR = len(VARIABLES)


def _start_values(sc: Scenario) -> dict[str, float]:
    c = sc.controller
    ke_hat, be_hat = wall_estimates(sc)
    return {"x": sc.initial.x0, "v": sc.initial.v0, "F_e": 0.0, "M_a": c.M_a, "k_p": c.k_p, "k_d": c.k_d,
            "k_f": c.k_f, "b_f": c.b_f, "ke_hat": ke_hat, "be_hat": be_hat, "h": 1.0 / sc.rate, "t0": sc.t0}


# --------------------------------------------------------------------------- the reference (4)

def reference_table(sc: Scenario) -> np.ndarray:
    """The reference (4) at the samples ``t_k = t0 + k h`` the FMU embeds, ``(rows, 4)``.

    Row k holds ``x_d, dx_d, ddx_d, F_d`` at ``t_k``, evaluated by
    :func:`fmu_switch.trajectory.build_trajectory` in the blocks of 4096
    samples in which the pythonfmu controller evaluates them (the same
    arrays, hence the same numbers). The last row is the first sample at or
    after the trajectory's last knot: every later sample has its values.

    Parameters
    ----------
    sc : Scenario
        The scenario, overrides applied.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    ParameterError
        When the table would exceed :data:`MAX_REFERENCE_ROWS` rows.
    """
    from .trajectory import build_trajectory
    ke_hat, be_hat = wall_estimates(sc)
    # the profile as the pythonfmu controller reads it back from its scenario.json
    traj = build_trajectory(json.loads(json.dumps(dict(sc.profile))), ke_hat, be_hat)
    h, t0 = float(1.0 / sc.rate), float(sc.t0)
    k_stop = max(0, int(np.ceil((traj.t_stop - t0) / h)))
    while t0 + k_stop * h < traj.t_stop:                 # the first sample at or after the last knot
        k_stop += 1
    while k_stop > 0 and t0 + (k_stop - 1) * h >= traj.t_stop:
        k_stop -= 1
    rows = k_stop + 1
    if rows > MAX_REFERENCE_ROWS:
        raise ParameterError("rate", sc.rate, f"a rate that samples the reference up to its last knot at "
                             f"{traj.t_stop:g} s in at most {MAX_REFERENCE_ROWS:,} samples (it takes {rows:,}); "
                             "the pythonfmu controller (native=False, --python) embeds no table")
    out = np.empty((rows, 4))
    for start in range(0, rows, _BLOCK):
        t = t0 + (start + np.arange(_BLOCK)) * h                   # as the pythonfmu controller's _ref
        block = np.stack(traj(t), axis=1)
        n = min(_BLOCK, rows - start)
        out[start:start + n] = block[:n]
    return out


def _table_bytes(table: np.ndarray) -> bytes:
    rows = table.shape[0]
    return _TABLE_MAGIC + rows.to_bytes(8, "little") + np.ascontiguousarray(table, dtype="<f8").tobytes()


# --------------------------------------------------------------------------- the law

def law_source(law: Callable | None = None) -> str:
    """The C of the law that the FMU compiles in: the paper's (3a)/(3b), or a user's.

    Parameters
    ----------
    law : callable, optional
        A user's ``law(x, v, F_e, x_d, dx_d, ddx_d, F_d) -> F_c`` with a C
        translation (:func:`fmu_switch.fastpath.user_law_c`); default the
        paper's law, whose gains are the FMU's parameters.

    Returns
    -------
    str

    Raises
    ------
    ParameterError
        A user's law with no C translation (the message says why).
    FmuError
        The paper's law's source cannot be translated (``controller.py`` edited since the import).
    """
    from .fastpath import law_c_source, user_law_c
    if law is None:
        try:
            return law_c_source()
        except (ValueError, OSError, TypeError) as exc:    # controller.py edited since the import, say
            raise FmuError(f"the paper's law (3a)/(3b) has no C translation here ({exc}); native=False "
                           "(--python) builds the pythonfmu controller") from None
    try:
        source, values = user_law_c(law)
    except ValueError as exc:
        raise ParameterError("law", getattr(law, "__name__", law),
                             f"a law with a C translation for the native controller FMU ({exc}); "
                             "native=False (--python) builds the pythonfmu controller, which runs the "
                             "paper's law (3a)/(3b) only") from None
    constants = ", ".join(_c_double(v) for v in values) or "0.0"
    return source + f"static const double fmu_switch_p[] = {{{constants}}};\n"


def _c_double(value: float) -> str:
    """A C literal of exactly ``value`` (hexadecimal floating point)."""
    value = float(value)
    if not np.isfinite(value):
        return "(0.0 / 0.0)" if np.isnan(value) else ("(1.0 / 0.0)" if value > 0 else "(-1.0 / 0.0)")
    return value.hex()


# --------------------------------------------------------------------------- model description

def model_description(sc: Scenario, fmi_version: int, token: str, *, feedthrough: bool,
                      description: str) -> bytes:
    """``modelDescription.xml`` of the controller FMU, FMI 2.0 or 3.0, from :data:`VARIABLES`.

    Parameters
    ----------
    sc : Scenario
        Its start values and default experiment.
    fmi_version : {2, 3}
        FMI version of the description.
    token : str
        The GUID (FMI 2.0) or instantiation token (FMI 3.0).
    feedthrough : bool
        Whether ``F_c`` depends directly on the inputs (its dependencies).
    description : str
        The model's description.

    Returns
    -------
    bytes
    """
    from .interface import BASE_UNITS, UNITS
    units = {**UNITS, "h": "s"}
    start = _start_values(sc)
    v2 = fmi_version == 2
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0" if v2 else "3.0", "modelName": MODEL_IDENTIFIER,
        ("guid" if v2 else "instantiationToken"): token, "description": description,
        "author": "fmu_switch", "generationTool": "fmu_switch.native_controller",
        "variableNamingConvention": "structured", **({"numberOfEventIndicators": "0"} if v2 else {})})
    cs = {"modelIdentifier": MODEL_IDENTIFIER, "canHandleVariableCommunicationStepSize": "true"}
    if v2:
        cs.update(canBeInstantiatedOnlyOncePerProcess="false", canNotUseMemoryManagementFunctions="true",
                  canGetAndSetFMUstate="false", canSerializeFMUstate="false")
    else:
        cs.update(hasEventMode="false", canReturnEarlyAfterIntermediateUpdate="false",
                  canGetAndSetFMUState="false", canSerializeFMUState="false")
    ET.SubElement(root, "CoSimulation", cs)
    used = sorted({units[v.name] for v in VARIABLES if units.get(v.name, "1") not in ("", "1")} | {"s"})
    defs = ET.SubElement(root, "UnitDefinitions")
    for unit in used:
        ET.SubElement(ET.SubElement(defs, "Unit", name=unit), "BaseUnit",
                      {k: str(n) for k, n in BASE_UNITS[unit].items()})
    cats = ET.SubElement(root, "LogCategories")
    ET.SubElement(cats, "Category", name="logStatusError", description="Refused calls and values")
    ET.SubElement(root, "DefaultExperiment", startTime=repr(float(sc.t0)), stopTime=repr(float(sc.t_end)),
                  stepSize=repr(1.0 / sc.rate))
    mv = ET.SubElement(root, "ModelVariables")

    def attributes(var: Variable) -> dict[str, str]:
        a = {"name": var.name, "valueReference": str(VARIABLES.index(var)), "description": var.description,
             "causality": var.causality, "variability": var.variability}
        return a

    if not v2:
        ET.SubElement(mv, "Float64", name="time", valueReference=str(TIME_VR), causality="independent",
                      variability="continuous", unit="s", description="simulation time")
    for var in VARIABLES:
        unit = units.get(var.name, "")
        typed = {**({"start": repr(float(start[var.name]))} if var.name in start else {}),
                 **({"unit": unit} if unit not in ("", "1") else {})}
        if v2:
            ET.SubElement(ET.SubElement(mv, "ScalarVariable", attributes(var)), "Real", typed)
        else:
            ET.SubElement(mv, "Float64", {**attributes(var), **typed})
    structure = ET.SubElement(root, "ModelStructure")
    outputs = [i for i, var in enumerate(VARIABLES) if var.causality == "output"]
    inputs = [i for i, var in enumerate(VARIABLES) if var.causality == "input"]
    for i in outputs:
        # F_c of the feedthrough variant depends on the inputs at once; the reference on time only
        deps = inputs if (VARIABLES[i].name == "F_c" and feedthrough) else []
        if v2:
            ET.SubElement(structure.find("Outputs") if structure.find("Outputs") is not None
                          else ET.SubElement(structure, "Outputs"), "Unknown", index=str(i + 1),
                          dependencies=" ".join(str(j + 1) for j in deps))
        else:
            ET.SubElement(structure, "Output", valueReference=str(i),
                          dependencies=" ".join(str(j) for j in deps))
    if v2:
        unknowns = ET.SubElement(structure, "InitialUnknowns")
        for i in outputs:
            ET.SubElement(unknowns, "Unknown", index=str(i + 1))
    else:
        for i in outputs:
            ET.SubElement(structure, "InitialUnknown", valueReference=str(i))
    ET.indent(root, "  ")
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"


# --------------------------------------------------------------------------- compiling

def _binary_folder(fmi_version: int) -> tuple[str, str]:
    """The folder under ``binaries/`` and the library suffix of this platform."""
    try:
        return fmu_binary_folder(fmi_version)
    except ValueError as exc:  # pragma: no cover - other systems
        raise FmuError(f"the native controller FMU: {exc}") from None


def _compiler() -> str:
    cc = c_compiler()
    if cc is None:
        raise FmuError("the native controller FMU needs a C compiler (cc, gcc or clang; or $CC); "
                       "native=False (--python) builds the pythonfmu controller instead")
    return cc


def _headers() -> Path:
    from .resources import shipped
    return shipped("fmus/include")


def _compile(source_dir: Path, fmi_version: int, out: Path) -> None:
    cc = _compiler()
    cmd = [cc, *CFLAGS, f"-DFMI_VERSION={fmi_version}", f"-I{source_dir}", f"-I{_headers()}", "-o", str(out),
           str(source_dir / "controller_fmu.c"), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise FmuError(f"compiling the native controller FMU failed ({' '.join(cmd[:2])} ...): "
                       f"{proc.stderr.strip()[:800]}")


def _token(*parts: bytes) -> str:
    d = hashlib.sha256(b"\0".join(parts)).hexdigest()
    return f"{{{d[:8]}-{d[8:12]}-{d[12:16]}-{d[16:20]}-{d[20:32]}}}"


def build_native_controller_fmu(sc: Scenario, dest, *, feedthrough: bool = True, switch_on: str = "x",
                                law: Callable | None = None, fmi_version: int = 2) -> Path:
    """Compile the controller FMU of a scenario in C.

    Called by :func:`fmu_switch.controller_fmu.build_controller_fmu` (which
    checks the scenario and the options first).

    Parameters
    ----------
    sc : Scenario
        The scenario, overrides applied: its gains are the parameters' start
        values, its reference (4) the embedded table.
    dest : str or Path
        The ``.fmu`` file to write (atomically).
    feedthrough : bool
        ``True``: ``F_c`` from the inputs of the same sample; ``False``: one
        sample of delay (see :mod:`fmu_switch.controller_fmu`).
    switch_on : {"x", "F_e"}
        Contact criterion of the paper's law.
    law : callable, optional
        A user's law with a C translation instead of (3a)/(3b).
    fmi_version : {2, 3}
        FMI 2.0 or FMI 3.0 Co-Simulation.

    Returns
    -------
    Path

    Raises
    ------
    ParameterError
        A user's law with no C translation; a reference table too long.
    FmuError
        No C compiler, or the compilation failed.
    """
    from .results import atomic_write
    dest = Path(dest)
    law_c = law_source(law)
    table = _table_bytes(reference_table(sc))
    n_rows = (len(table) - 16) // 32
    start = _start_values(sc)
    values = ", ".join(_c_double(start.get(v.name, 0.0)) for v in VARIABLES)
    config = (f"/* generated by fmu_switch.native_controller for scenario {sc.name} */\n"
              f"#define FMU_SWITCH_FEEDTHROUGH {int(bool(feedthrough))}\n"
              f"#define FMU_SWITCH_SWITCH_ON_FE {int(switch_on == 'F_e')}\n"
              f"#define FMU_SWITCH_N_ROWS {n_rows}LL\n"
              f"/* start values by value reference */\nstatic const double fmu_switch_start[] = {{{values}}};\n"
              + law_c)
    c_source = (resources.files("fmu_switch") / "_native" / "controller" / "controller_fmu.c").read_bytes()
    what = "a user's law" if law is not None else f"(3a)/(3b), switching on {switch_on}"
    variant = "feedthrough" if feedthrough else "one sample of measurement delay"
    description = (f"Switched motion-force controller of Heck et al., {what}, sampled at {sc.rate:g} Hz, "
                   f"zero-order hold, {variant}; reference (4) of scenario {sc.name} embedded (native C)")
    # the token: a hash of everything that makes the FMU (the description with an empty token)
    md_blank = model_description(sc, fmi_version, "", feedthrough=feedthrough, description=description)
    token = _token(c_source, config.encode(), table, md_blank, " ".join(CFLAGS).encode(),
                   str(fmi_version).encode())
    md = model_description(sc, fmi_version, token, feedthrough=feedthrough, description=description)
    folder, suffix = _binary_folder(fmi_version)
    with tempfile.TemporaryDirectory(prefix="fmu_switch_native_ctrl_") as tmp:
        tmp = Path(tmp)
        (tmp / "controller_fmu.c").write_bytes(c_source)
        (tmp / "controller_config.h").write_text(config + f'#define FMU_SWITCH_TOKEN "{token}"\n',
                                                 encoding="utf-8")
        lib = tmp / f"{MODEL_IDENTIFIER}{suffix}"
        _compile(tmp, fmi_version, lib)
        dest.parent.mkdir(parents=True, exist_ok=True)
        with atomic_write(dest) as part:
            with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
                z.writestr("modelDescription.xml", md)
                z.write(lib, f"binaries/{folder}/{lib.name}")
                z.writestr("resources/reference.bin", table)
    return dest

